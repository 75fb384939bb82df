"""The shared test scaffolding (tests/support.py): the bounded wait must be honest, or every test that
waits with it proves nothing; per-worker domain ids stay inside their file's range."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tests.support import TEST_DOMAIN_POOL, closing_factory, domain_id, ros_env, wait_for, waiter

TIMEOUT_S = 0.2  # short enough to keep the test fast, long against the 5 ms polling period
# A condition that turns true must be seen within a few polling periods; 0.5 s leaves room for a
# descheduled thread on a loaded 2-core machine and is still far below the 2 s bound it is given.
PROMPT_S = 0.5


def test_returns_false_only_after_the_timeout() -> None:
    calls = 0

    def never() -> bool:
        nonlocal calls
        calls += 1
        return False

    t0 = time.monotonic()
    assert wait_for(never, timeout=TIMEOUT_S) is False
    assert time.monotonic() - t0 >= TIMEOUT_S
    assert calls >= 2  # it polled, and checked once more at the deadline


def test_returns_true_as_soon_as_the_condition_holds() -> None:
    box: list[int] = []
    timer = threading.Timer(0.1, lambda: box.append(1))
    t0 = time.monotonic()
    timer.start()
    try:
        assert wait_for(lambda: bool(box), timeout=2.0) is True
        elapsed = time.monotonic() - t0
    finally:
        timer.cancel()
    assert box, "returned True before the condition held"
    assert 0.1 <= elapsed < 0.1 + PROMPT_S


def test_true_condition_is_seen_at_once_and_false_never_becomes_true() -> None:
    t0 = time.monotonic()
    assert wait_for(lambda: True, timeout=10.0) is True
    assert time.monotonic() - t0 < PROMPT_S
    flips = iter([False, False, True])
    assert wait_for(lambda: next(flips), timeout=1.0) is True


def test_waiter_keeps_its_default_timeout_and_takes_another() -> None:
    wait = waiter(TIMEOUT_S, period=0.01)
    t0 = time.monotonic()
    assert wait(lambda: False) is False
    assert time.monotonic() - t0 >= TIMEOUT_S
    t0 = time.monotonic()
    assert wait(lambda: False, 2 * TIMEOUT_S) is False
    assert time.monotonic() - t0 >= 2 * TIMEOUT_S


def test_domain_id_is_locked_and_distinct_per_key() -> None:
    """The same key gives the same id, distinct keys distinct ids, each locked against other processes."""
    from rc2_bringup.launch import domain_lock_dir

    a, b = domain_id(900), domain_id(901)
    assert a == domain_id(900) and a != b
    assert TEST_DOMAIN_POOL[0] <= a <= TEST_DOMAIN_POOL[1] and TEST_DOMAIN_POOL[0] <= b <= TEST_DOMAIN_POOL[1]
    code = (f"import fcntl, os, sys; fd = os.open({str(domain_lock_dir() / f'{a}.lock')!r}, os.O_RDWR)\n"
            "try:\n    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\nexcept OSError:\n    sys.exit(3)\n")
    out = subprocess.run([sys.executable, "-c", code], timeout=30)
    assert out.returncode == 3, "another process could take the test's domain lock"


def test_domain_id_override(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("RC2_TEST_DOMAIN_X", raising=False)
    assert domain_id(30, override="RC2_TEST_DOMAIN_X") == domain_id(30)
    monkeypatch.setenv("RC2_TEST_DOMAIN_X", "33")
    assert domain_id(30, override="RC2_TEST_DOMAIN_X") == 33


def test_ros_env(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROS_LOCALHOST_ONLY", "1")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    env = ros_env(12)
    assert env["ROS_DOMAIN_ID"] == "12" and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["PYTHONUNBUFFERED"] == "1" and "ROS_LOCALHOST_ONLY" not in env


def test_closing_factory_closes_everything_it_made() -> None:
    closed: list[int] = []

    class Thing:
        def __init__(self, k: int) -> None:
            self.k = k

        def close(self) -> None:
            closed.append(self.k)

    gen = closing_factory(Thing)
    make = next(gen)
    assert [make(1).k, make(2).k] == [1, 2]
    assert not closed
    with pytest.raises(StopIteration):
        next(gen)
    assert closed == [1, 2]


def test_importing_support_does_not_load_rclpy() -> None:
    """The pure unit tests may use the wait and environment helpers without a ROS import."""
    code = "import sys, tests.support; print('rclpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                         check=True, cwd=Path(__file__).resolve().parents[2])
    assert out.stdout.strip() == "False"
