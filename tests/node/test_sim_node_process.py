"""The sim node as a process (``rc2 sim``): help, bad configuration, rate seen from another process, clean exit.

ROS_DOMAIN_ID 3 or 4 (sim range 1-9, one per pytest-xdist worker), localhost discovery.
"""

from __future__ import annotations

import itertools
import json
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import rclpy
from sensor_msgs.msg import JointState

from rc2_core import rosutil
from tests.support import PrivateRos, domain_id, ros_env, use_domain, waiter

DOMAIN = domain_id(3, 2)  # one per pytest-xdist worker
use_domain(DOMAIN)
ROOT = Path(__file__).resolve().parents[2]
RC2 = [sys.executable, "-m", "rc2_bringup.cli"]
START_S = 20.0  # process start (imports, pybullet, DDS discovery) on a loaded 2-core machine
EXIT_S = 2.0  # issue 2: clean exit on SIGINT and SIGTERM within 2 s
wait_for = waiter(START_S, period=0.01)


class Listener(PrivateRos):
    """A /joint_states subscriber in this (another) process."""

    def __init__(self) -> None:
        super().__init__(DOMAIN)
        self.node = self.add(rclpy.create_node("listener", context=self.context))
        self.stamps: list[tuple[float, int]] = []  # (wall time of arrival, stamp ns)
        self.node.create_subscription(JointState, "/joint_states", self._on, rosutil.STATE_QOS)
        self.start()

    def _on(self, msg: JointState) -> None:
        self.stamps.append((time.monotonic(), rosutil.stamp_ns(msg.header.stamp)))


@pytest.fixture
def listener() -> Iterator[Listener]:
    lst = Listener()
    yield lst
    lst.close()


def start_sim(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([*RC2, "sim", *args], cwd=ROOT, env=ros_env(DOMAIN), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def assert_clean_exit_on(proc: subprocess.Popen[str], sig: signal.Signals) -> None:
    """Signal ``proc``: it exits with status 0 within EXIT_S and prints no traceback."""
    t_sig = time.monotonic()
    proc.send_signal(sig)
    rc = proc.wait(timeout=10.0)
    elapsed = time.monotonic() - t_sig
    out = proc.stdout.read() if proc.stdout else ""
    assert rc == 0, out
    assert elapsed < EXIT_S, f"exit took {elapsed:.2f} s"
    assert "Traceback" not in out, out


def test_help_lists_the_parameters() -> None:
    out = subprocess.run([*RC2, "sim", "--help"], cwd=ROOT, env=ros_env(DOMAIN), capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0
    for name in ("rate_hz", "lockstep_timeout_s", "safe_behaviour", "velocity_pd.kp", "fault.type", "camera.fx",
                 "obstacle.<name>.shape", "disturbance.frame"):
        assert name in out.stdout, name


def test_bad_configuration_is_one_error_line_and_status_2() -> None:
    out = subprocess.run([*RC2, "sim", "--robot", "no_such_robot"], cwd=ROOT, env=ros_env(DOMAIN), capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2
    errors = [ln for ln in out.stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "no_such_robot" in errors[0]
    assert "Traceback" not in out.stderr


# Free-running at real time, another process must see /joint_states at the configured rate. The sim
# catches up after a stall (it sleeps only when ahead of the wall clock), so over a 2 s window the
# rate holds; 20 % covers delivery jitter at the window's ends on a shared, loaded 2-core machine. The rate is
# 100 Hz so that the check is about pacing, not about this machine's spare CPU (the bench measures that).
RATE_TOL = 0.2
RATE_HZ = 100.0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_states_at_the_configured_rate_and_clean_exit_on_signal(listener: Listener, sig: signal.Signals) -> None:
    rate_hz = RATE_HZ
    # `rc2 sim` free-runs by default (no controller needed), as a user starts it by hand
    proc = start_sim("--robot", "planar_2r", "--ros-args", "-p", f"rate_hz:={rate_hz}", "-p", "command_timeout_s:=0.0")
    try:
        assert wait_for(lambda: len(listener.stamps) > 10, START_S), "no /joint_states from the sim process"
        n0 = len(listener.stamps)
        time.sleep(2.0)  # the measurement window itself (not a readiness wait)
        window = listener.stamps[n0:]
        wall = window[-1][0] - window[0][0]
        rate = (len(window) - 1) / wall
        assert abs(rate - rate_hz) < RATE_TOL * rate_hz, rate
        dts = {b[1] - a[1] for a, b in itertools.pairwise(window)}
        assert dts == {round(1e9 / RATE_HZ)}, "a sample was lost or the stamps are not k / rate_hz"
        assert_clean_exit_on(proc, sig)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5.0)


def test_clean_exit_while_waiting_in_lockstep() -> None:
    """SIGTERM while the sim waits for its graph (no controller) also exits at once with status 0."""
    proc = start_sim("--robot", "pendulum", "--lockstep")
    try:
        deadline = time.monotonic() + START_S
        lines: list[str] = []
        assert proc.stdout is not None
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            lines.append(line)
            if "robot pendulum" in line or not line:
                break
        assert any("robot pendulum" in ln for ln in lines), lines
        t_sig = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=10.0)
        assert rc == 0
        assert time.monotonic() - t_sig < EXIT_S
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5.0)


def test_bench_sim_prints_rates_and_a_json_line() -> None:
    """``rc2 bench sim`` on one robot, briefly: the figures exist, are positive and the node ran every step."""
    out = subprocess.run([*RC2, "bench", "sim", "--robots", "pendulum", "--steps", "200", "--sim-s", "0.2"],
                         cwd=ROOT, env=ros_env(DOMAIN), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    result = json.loads(out.stdout.strip().splitlines()[-1])
    (row,) = result["results"]
    assert row["robot"] == "pendulum" and row["node_steps"] == 200  # 0.2 s at 1 kHz, state 0 to state 200
    assert row["pybullet_steps_per_s"] > 0 and row["core_steps_per_s"] > 0 and row["node_steps_per_s"] > 0
    assert row["node_over_core"] == pytest.approx(row["node_steps_per_s"] / row["core_steps_per_s"])


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_clean_exit_while_stepping_in_lockstep(listener: Listener, sig: signal.Signals) -> None:
    """Signal while the loop waits on its own wait set for the echo controller's answers."""
    proc = start_sim("--robot", "planar_2r", "--ros-args", "-p", "expected_subscribers:=2")
    echo = subprocess.Popen([sys.executable, "-m", "rc2_sim.nodes.echo_controller", "--until", "1e6",
                             "--timeout", "60"], cwd=ROOT, env=ros_env(DOMAIN), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        assert wait_for(lambda: len(listener.stamps) > 50, START_S), "lockstep did not start"
        assert_clean_exit_on(proc, sig)
    finally:
        for p in (proc, echo):
            if p.poll() is None:
                p.kill()
                p.wait(5.0)
