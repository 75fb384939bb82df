"""``rc2 view`` in a real browser (issue 17, Robot visualisation): the viewer node serves Rerun's
web viewer, a lockstep run of planar_2r_computed_torque (with the simulator's camera) streams into
it, and headless Chromium (the system's /usr/bin/chromium, driven by playwright) shows the robot:
the screenshot's 3-D panel holds the robot's colour. The PNG is kept in the test's temporary
directory and as out/test-artefacts/view.png."""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rc2_bringup import api
from rc2_bringup.view import ROBOT_COLOUR
from tests.support import domain_id

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
VIEW_READY_S = 120.0  # wall: importing rerun and serving (~6-12 s here, far more on a loaded machine)
STATES_S = 60.0  # wall: the viewer has logged its 10th state after the run
PAGE_S = 240.0  # wall: the wasm viewer loads and renders with a software rasteriser (~45 s here)
COLOUR_TOL = 40  # per channel: the stick figure is unlit, but edges are anti-aliased
ROBOT_PIXELS = 400  # a 2 m arm drawn 0.06 m thick in a ~700 x 700 px panel covers thousands


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Lines:
    """A child's stdout collected line by line, with a bounded wait for a pattern."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        self.proc, self.text, self.lock = proc, "", threading.Lock()
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            with self.lock:
                self.text += line

    def wait_for(self, pattern: str, timeout_s: float) -> re.Match[str]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self.lock:
                m = re.search(pattern, self.text)
            if m:
                return m
            if self.proc.poll() is not None:
                break
            time.sleep(0.1)
        pytest.fail(f"no {pattern!r} within {timeout_s} s (exit {self.proc.poll()}):\n{self.text[-3000:]}")


def robot_pixels(png: bytes, region: tuple[slice, slice]) -> int:
    import io

    from PIL import Image

    px = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)[region]
    return int(np.sum(np.all(np.abs(px - np.array(ROBOT_COLOUR)) <= COLOUR_TOL, axis=2)))


@pytest.fixture
def viewer(tmp_path: Path) -> Any:
    dom = domain_id(1140)
    web, grpc = free_port(), free_port()
    env = {**os.environ, "ROS_DOMAIN_ID": str(dom), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "PYTHONUNBUFFERED": "1", "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-m", "rc2_bringup.cli", "view", "--robot", "planar_2r",
                             "--web-port", str(web), "--grpc-port", str(grpc)], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    out = Lines(proc)
    try:
        url = out.wait_for(r"open (http://\S+)", VIEW_READY_S).group(1)
        yield dom, url, out
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(20.0)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(10.0)
    assert proc.returncode == 0, out.text[-3000:]  # SIGINT ends it cleanly


@pytest.mark.slow
@pytest.mark.timeout(900)  # the bounded waits below add up to ~8 min at worst on a loaded machine
def test_view_shows_the_robot_in_chromium(viewer: Any, tmp_path: Path) -> None:
    if not Path(CHROMIUM).exists():
        if os.environ.get("CI") or os.environ.get("RC2_REQUIRE_BROWSER"):
            pytest.fail(f"{CHROMIUM} is missing: .ci/run installs the Debian package 'chromium'")
        pytest.skip(f"{CHROMIUM} is missing (apt-get install chromium); CI installs it and runs this test")
    from playwright.sync_api import sync_playwright

    dom, url, out = viewer
    # 10 s of sim time: a standalone viewer is not a named participant, so the run does not wait for it; the
    # simulator's new participant may discover it only a few wall seconds into the run (seen: after 3 s of a
    # loaded machine's run), and 10 logged states must still come in
    run = api.launch("planar_2r_computed_torque", duration=10.0, record=False, env={"ROS_DOMAIN_ID": str(dom)},
                     set={"sim.camera.enabled": True, "sim.camera.rate_hz": 10.0})
    assert run.ok, run.output[-3000:]
    out.wait_for(r"\[view\] 10 states logged", STATES_S)
    shot = tmp_path / "view.png"
    w, h = 1000, 700
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox", "--disable-dev-shm-usage",  # root in a container
            "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"])  # software WebGL2
        try:
            page = browser.new_page(viewport={"width": w, "height": h})
            page.goto(url.replace("localhost", "127.0.0.1"), timeout=PAGE_S * 1000)
            page.wait_for_selector("canvas", timeout=PAGE_S * 1000)
            # the 3-D panel is the left 3/5 of the page below the top bar; poll until the robot is drawn
            left = (slice(40, h - 40), slice(0, int(0.6 * w)))
            deadline, n, png = time.monotonic() + PAGE_S, 0, b""
            while time.monotonic() < deadline:
                png = page.screenshot(timeout=PAGE_S * 1000)
                n = robot_pixels(png, left)
                if n >= ROBOT_PIXELS:
                    break
                time.sleep(2.0)
            shot.write_bytes(png)
        finally:
            browser.close()
    keep = ROOT / "out" / "test-artefacts" / "view.png"  # also where CI can collect it
    keep.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(shot, keep)
    print(f"screenshot: {shot} (and {keep})")
    assert n >= ROBOT_PIXELS, f"{n} robot-coloured pixels in the 3-D panel (see {shot})"


def test_scenario_view_key_adds_a_viewer_the_simulator_waits_for(tmp_path: Path) -> None:
    from rc2_bringup.scenario import load_scenario

    src = (ROOT / "config" / "scenarios" / "planar_2r_pid.yaml").read_text()
    (tmp_path / "pid_view.yaml").write_text(src + "\nview: true\n")
    sc = load_scenario(str(tmp_path / "pid_view.yaml"))
    (viewer,) = [n for n in sc.nodes if n.name == "viewer"]
    assert viewer.python_module == "rc2_bringup.view" and viewer.joint_states_subscriber
    # `rc2 launch --view` adds the same node; the simulator waits for it, so it logs state 0
    run = api.launch("planar_2r_pid", duration=0.2, record=False, wall_timeout=200.0,
                     args=["--view", "--set", f"viewer.web_port={free_port()}",
                           "--set", f"viewer.grpc_port={free_port()}"])
    assert run.ok, run.output[-3000:]
    assert re.search(r"\[viewer\] \[view\] robot planar_2r, namespace '/': open http://", run.output)
    assert "[view] 1 states logged (t = 0.000 s)" in run.output
    assert "process viewer" in run.output and "viewer (pid" in run.output
