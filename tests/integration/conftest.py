"""Integration fixtures: run a scenario through ``rc2 launch`` (a real subprocess) and read its bag.

``run_scenario(name_or_path, duration=None, overrides={"controller.law": "pd"})`` runs the
orchestrator with a temporary ``--record`` directory and returns a :class:`ScenarioResult`
(``returncode``, ``stdout``, ``bag_dir``, ``bag`` = an ``rc2_bringup.bagio`` reader, ``pids``).
``launch`` starts the orchestrator without waiting, for tests that signal it mid-run.

Every wait has a deadline; at teardown every process the orchestrator started (its whole process
group) must have exited, or the test fails.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
FAKE_NODE = "tests.integration.fake_nodes.fake_node"
# Children must be gone this long after the orchestrator exited: it reaps them itself before it
# exits, so this only covers process-table latency on a loaded 2-core machine.
CHILD_EXIT_GRACE_S = 5.0
STARTED_RE = re.compile(r"^\[launch\] started (\S+) \(pid (\d+)\)", re.M)


def launch_env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("ROS_DOMAIN_ID", None)  # the orchestrator allocates a free one from its pool
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env["PYTHONUNBUFFERED"] = "1"
    return env


def overrides_to_args(overrides: Mapping[str, Any] | None) -> list[str]:
    args: list[str] = []
    for key, value in (overrides or {}).items():
        args += ["--set", f"{key}={json.dumps(list(value) if isinstance(value, tuple) else value)}"]
    return args


class LaunchHandle:
    """A running ``rc2 launch`` subprocess whose output is collected line by line."""

    def __init__(self, argv: Sequence[str], env: Mapping[str, str] | None = None) -> None:
        self.argv = list(argv)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "rc2_bringup.cli", "launch", *self.argv], cwd=ROOT,
            env=dict(env or launch_env()), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )
        self._lines: list[str] = []
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._pump, daemon=True)
        self._reader.start()

    def _pump(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            with self._lock:
                self._lines.append(line)

    @property
    def stdout(self) -> str:
        with self._lock:
            return "".join(self._lines)

    def wait_for(self, pattern: str, timeout_s: float) -> re.Match[str]:
        """Block until a line matches ``pattern`` (regex); fail the test after ``timeout_s``."""
        rx = re.compile(pattern, re.M)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = rx.search(self.stdout)
            if m:
                return m
            if self.proc.poll() is not None:
                self._reader.join(2.0)
                m = rx.search(self.stdout)
                if m:
                    return m
                pytest.fail(f"rc2 launch exited ({self.proc.returncode}) before printing {pattern!r}:\n{self.stdout}")
            time.sleep(0.02)
        pytest.fail(f"no line matching {pattern!r} within {timeout_s} s:\n{self.stdout}")

    def wait(self, timeout_s: float) -> int:
        try:
            code = self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.kill_all()
            pytest.fail(f"rc2 launch did not exit within {timeout_s} s:\n{self.stdout}")
        self._reader.join(5.0)
        return code

    def signal(self, sig: int) -> None:
        self.proc.send_signal(sig)

    def pids(self) -> dict[str, list[int]]:
        out: dict[str, list[int]] = {}
        for name, pid in STARTED_RE.findall(self.stdout):
            out.setdefault(name, []).append(int(pid))
        return out

    def alive_children(self) -> list[tuple[str, int]]:
        """(name, pid) of every started child whose process group still has a live process."""
        from rc2_bringup.procs import group_alive

        return [(n, p) for n, ps in self.pids().items() for p in ps if group_alive(p)]

    def kill_all(self) -> None:
        """Last-resort cleanup so that a failing test leaves nothing behind."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)
        for _name, pid in self.alive_children():
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

    def assert_no_children_left(self) -> None:
        deadline = time.monotonic() + CHILD_EXIT_GRACE_S
        while self.alive_children() and time.monotonic() < deadline:
            time.sleep(0.05)
        alive = self.alive_children()
        if alive:
            self.kill_all()
            pytest.fail(f"processes outlived rc2 launch: {alive}\n{self.stdout}")


@dataclass
class ScenarioResult:
    """Outcome of one ``rc2 launch`` run."""

    returncode: int
    stdout: str
    bag_dir: Path
    pids: dict[str, list[int]]
    wall_s: float
    _bag: Any = field(default=None, repr=False)

    @property
    def bag(self) -> Any:
        """``rc2_bringup.bagio`` reader of the run's bag (opened once, closed at teardown)."""
        if self._bag is None:
            from rc2_bringup import bagio

            if not self.bag_dir.is_dir():
                pytest.fail(f"no bag at {self.bag_dir}:\n{self.stdout}")
            self._bag = bagio.open_bag(self.bag_dir)
        return self._bag

    def close(self) -> None:
        if self._bag is not None and hasattr(self._bag, "close"):
            self._bag.close()


def _resolve(name_or_path: str | Path) -> str:
    p = Path(name_or_path)
    return str(p) if p.suffix in (".yaml", ".yml") else str(name_or_path)


@pytest.fixture
def launch(tmp_path: Path) -> Iterator[Any]:
    """Start ``rc2 launch ARGS...`` without waiting; every child is checked gone at teardown."""
    handles: list[LaunchHandle] = []

    def start(*args: str) -> LaunchHandle:
        h = LaunchHandle(list(args))
        handles.append(h)
        return h

    yield start
    for h in handles:
        if h.proc.poll() is None:
            h.kill_all()
            pytest.fail(f"rc2 launch still running at teardown:\n{h.stdout}")
        h.assert_no_children_left()


@pytest.fixture
def run_scenario(tmp_path: Path) -> Iterator[Any]:
    """``run_scenario(name_or_path, duration=None, overrides=None, record=True, args=(), timeout_s=None)``."""
    results: list[ScenarioResult] = []
    handles: list[LaunchHandle] = []

    def run(name_or_path: str | Path, duration: float | None = None, overrides: Mapping[str, Any] | None = None,
            record: bool = True, args: Sequence[str] = (), timeout_s: float | None = None) -> ScenarioResult:
        bag_dir = tmp_path / f"bag{len(results)}"
        argv = [_resolve(name_or_path), *(["--record", str(bag_dir)] if record else ["--no-record"])]
        if duration is not None:
            argv += ["--duration", repr(float(duration))]
        argv += overrides_to_args(overrides) + list(args)
        # the orchestrator enforces its own wall timeout (60 s + 8 x duration); this one only
        # catches an orchestrator that hangs in spite of it
        limit = timeout_s if timeout_s is not None else 120.0 + 10.0 * (duration or 30.0)
        t0 = time.monotonic()
        h = LaunchHandle(argv)
        handles.append(h)
        code = h.wait(limit)
        res = ScenarioResult(returncode=code, stdout=h.stdout, bag_dir=bag_dir, pids=h.pids(),
                             wall_s=time.monotonic() - t0)
        results.append(res)
        h.assert_no_children_left()
        return res

    yield run
    for r in results:
        r.close()
    for h in handles:
        h.assert_no_children_left()


def write_scenario(path: Path, text: str) -> Path:
    path.write_text(text)
    return path
