"""Scaffolding shared by the node tests: bounded waits, per-worker ROS_DOMAIN_IDs, localhost discovery,
subprocess environments and a private rclpy context spun by an executor thread.

Every test file keeps its own ROS_DOMAIN_ID range (see each file's docstring): the ranges keep test files,
and the engineers running them side by side, from hearing each other's topics.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

if TYPE_CHECKING:
    from rclpy.node import Node

LOCALHOST = "LOCALHOST"  # ROS_AUTOMATIC_DISCOVERY_RANGE: DDS discovery stays on this machine


def wait_for(cond: Callable[[], bool], timeout: float, period: float = 0.005) -> bool:
    """Poll ``cond`` until it holds or ``timeout`` has passed.

    The condition is checked at once, then every ``period`` seconds, and once more at the deadline, so a
    condition that holds is reported as soon as it is seen and a condition that never holds costs exactly
    the timeout. Exceptions raised by ``cond`` propagate.

    Args:
        cond: the condition; called from the waiting thread.
        timeout: bound on the wait [s].
        period: polling period [s].

    Returns:
        True as soon as ``cond()`` returned true; False only after ``timeout`` seconds in which it never did.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(period)
    return cond()


class Wait(Protocol):
    def __call__(self, cond: Callable[[], bool], timeout: float = ...) -> bool: ...


def waiter(default_timeout: float, period: float = 0.005) -> Wait:
    """A ``wait_for`` with a file's own default timeout [s] and polling period [s]."""

    def wait(cond: Callable[[], bool], timeout: float = default_timeout) -> bool:
        return wait_for(cond, timeout, period)

    return wait


def xdist_worker() -> int:
    """Index of this pytest-xdist worker ("gw3" -> 3); 0 without xdist."""
    return int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw") or 0)


TEST_DOMAIN_POOL = (101, 232)  # ROS_DOMAIN_IDs for in-process node tests; rc2 launch takes 50-100
_LOCKED: dict[int, int] = {}  # key -> locked domain id (the lock's fd stays open for the process's life)


def domain_id(base: int, span: int = 1, override: str | None = None) -> int:
    """A ROS_DOMAIN_ID that no other process on this machine uses while this one runs.

    Each distinct ``base`` (one per test file) gets its own id, locked with ``flock`` in the same
    lock directory as ``rc2 launch`` (:func:`rc2_bringup.launch.allocate_domain_id`), from
    :data:`TEST_DOMAIN_POOL`; so test files, pytest-xdist workers, and whole test runs side by side
    in other checkouts never hear each other's topics.

    Args:
        base: the file's key (its historical domain number); the same key gives the same id.
        span: unused (kept for the callers' readability: the number of ids a file once used).
        override: name of an environment variable which, when set, gives the id instead.
    """
    del span
    if override is not None and override in os.environ:
        return int(os.environ[override])
    if base not in _LOCKED:
        from rc2_bringup.launch import allocate_domain_id

        _LOCKED[base], _fd = allocate_domain_id(TEST_DOMAIN_POOL)  # fd kept open: the lock lives with us
    return _LOCKED[base]


def use_domain(domain: int | None = None) -> None:
    """Localhost-only discovery, and ROS_DOMAIN_ID ``domain`` (if given), for this process's next rclpy contexts.

    rclpy reads both when a context is initialised, so this may run after ``import rclpy``.
    """
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = LOCALHOST
    if domain is not None:
        os.environ["ROS_DOMAIN_ID"] = str(domain)


def ros_env(domain: int | str | None = None) -> dict[str, str]:
    """Environment for a ROS subprocess: this one's, localhost discovery, unbuffered output, ``domain`` if given.

    ROS_LOCALHOST_ONLY (deprecated in Jazzy) is dropped so that it cannot contradict the discovery range.
    """
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, PYTHONUNBUFFERED="1")
    env.pop("ROS_LOCALHOST_ONLY", None)
    if domain is not None:
        env["ROS_DOMAIN_ID"] = str(domain)
    return env


N = TypeVar("N", bound="Node")


class PrivateRos:
    """A private rclpy context whose nodes a SingleThreadedExecutor spins in a daemon thread.

    Usage: construct, ``add`` the nodes (made with ``context=self.context``), ``start``; ``close`` stops the
    executor, asserts its thread ended, destroys the nodes in the order they were added and shuts the
    context down. rclpy is imported here, not by the module, so that the pure unit tests can use the rest.

    Args:
        domain_id: ROS_DOMAIN_ID of the context (None: the environment's).
        stop_first: spin with ``spin_once`` until a stop event and join the thread before shutting the
            executor down (no race on the executor's handles), instead of ``spin`` ended by ``shutdown``.
    """

    def __init__(self, domain_id: int | None = None, stop_first: bool = False) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        self._rclpy: Any = rclpy
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes: list[Node] = []
        self.stop_first = stop_first
        self.closed = False
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._spin if stop_first else self.executor.spin, daemon=True)

    def _spin(self) -> None:
        while not self.stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def add(self, node: N) -> N:
        """Spin ``node`` in this context's executor; returns it."""
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def start(self) -> None:
        self.thread.start()

    def close(self) -> None:
        """Stop and destroy everything; a second call does nothing (a test may close before the fixture does)."""
        if self.closed:
            return
        self.closed = True
        self.stop_executor()
        self.destroy()

    def stop_executor(self) -> None:
        """Stop the executor and its thread (asserting that it ended)."""
        started = self.thread.ident is not None
        if self.stop_first:
            self.stop.set()
            if started:
                self.thread.join(3.0)
                assert not self.thread.is_alive(), "executor thread did not stop"
            self.executor.shutdown(timeout_sec=2.0)
        else:
            self.executor.shutdown(timeout_sec=2.0)
            if started:
                self.thread.join(3.0)
                assert not self.thread.is_alive(), "executor thread did not stop"

    def destroy(self) -> None:
        """Destroy the added nodes, in the order they were added, and shut the context down."""
        for node in self.nodes:
            node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


H = TypeVar("H", bound="Closable")


class Closable(Protocol):
    def close(self) -> None: ...


def closing_factory(make: Callable[..., H]) -> Iterator[Callable[..., H]]:
    """Body of a fixture handing out ``make(...)`` results and closing each, in order, at teardown.

    Use as ``yield from closing_factory(Harness)`` inside a ``@pytest.fixture``.
    """
    made: list[H] = []

    def factory(*args: object, **kwargs: object) -> H:
        h = make(*args, **kwargs)
        made.append(h)
        return h

    yield factory
    for h in made:
        h.close()
