"""A lockstep participant's loop: the per-step topics taken directly from an own wait set.

``rclpy.spin`` rebuilds the executor's wait set from every entity of the node (parameter services,
subscriptions, timers, guard conditions) and hands each message through a task per callback; at a
lockstep rate of a few thousand steps per second that is the largest single cost of a controller's
step. :func:`spin_direct` splits a node's entities in two:

- the **per-step subscriptions** (named by topic) are waited on in a wait set that holds only them
  (refilled, never rebuilt, per wake-up); each message is taken from its subscription and passed
  straight to the node's callback;
- **everything else** (parameter get/set services, latched topics, timers, the node's own
  services) is served by a single-threaded executor that the same loop polls without blocking at
  least every ``SERVE_PERIOD_S`` (20 ms wall) and whenever the per-step topics are idle that long.

One thread runs every callback, so a node written for ``rclpy.spin`` keeps its single-threaded
semantics (a parameter change, a trajectory or a set-point lands between two steps, never inside
one). A second thread serving the executor, as the simulator's loop has, was measured to halve the
round-trip rate of a JointState echo (its wake-ups compete with the loop for the interpreter),
hence the polling. SIGINT/SIGTERM end the loop cleanly (the node's ``run_node`` then destroys it); an
exception raised by a callback ends the loop and is raised from :func:`spin_direct`, as from
``rclpy.spin``.

:class:`JointStateWriter` publishes a JointState of fixed joint names and field sizes from a
serialised template whose stamp and values are patched in place: no message object is converted
and no list is built per step.

Used through ``rosutil.run_node(..., spin=direct_spin("joint_states", ...))``; see
docs/architecture.md (lockstep loop).
"""

from __future__ import annotations

import signal
import struct
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from rclpy.callback_groups import CallbackGroup
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.serialization import serialize_message
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState

__all__ = ["JointStateWriter", "LoopOnly", "direct_spin", "spin_direct"]

#: how long one wait may block before the loop looks at its stop flag and the other entities again [s]
POLL_S = 0.02
#: the other entities (parameter services, trajectories, set-points, timers) are served at least this
#: often (wall) while the per-step topics flow [s]
SERVE_PERIOD_S = 0.02
#: at most this many ready callbacks of the other entities per service round (then the loop goes on)
SERVE_BUDGET = 64


class LoopOnly(CallbackGroup):
    """A callback group no executor serves: its entities are taken by a loop of their own."""

    def can_execute(self, entity: Any) -> bool:
        return False

    def beginning_execution(self, entity: Any) -> bool:
        return False

    def ending_execution(self, entity: Any) -> None:
        pass


def _serve_others(executor: SingleThreadedExecutor) -> None:
    """Run the ready callbacks of every entity except the per-step ones (none ready: return at once)."""
    for _ in range(SERVE_BUDGET):
        try:
            handler: Any = executor.wait_for_ready_callbacks(timeout_sec=0.0)[0]
        except Exception as exc:  # the executor's timeout/shutdown exceptions: nothing (more) to do
            if type(exc).__name__ in ("ShutdownException", "TimeoutException", "ConditionReachedException",
                                      "ExternalShutdownException"):
                return
            raise
        handler()
        error = handler.exception()
        if error is not None:
            raise error
        handler.result()


def _matches(sub: Subscription, topic: str) -> bool:
    name: str = sub.topic_name
    return name == topic or name.endswith("/" + topic.lstrip("/"))


def spin_direct(node: Node, topics: Sequence[str]) -> int | None:
    """Serve ``node`` until shutdown: ``topics`` from a direct wait set, the rest through an executor between steps.

    Args:
        node: the node (its subscriptions already created).
        topics: topic names (relative or absolute) of the per-step subscriptions; names the node does
            not subscribe to are ignored (optional inputs).

    Returns:
        the node's ``exit_status`` attribute when it has one (for ``rosutil.run_node``), else None.
    """
    hot = [s for s in node.subscriptions if any(_matches(s, t) for t in topics)]
    loop_group = LoopOnly()
    for sub in hot:
        sub.callback_group = loop_group  # the executor no longer waits on it
    stop = threading.Event()
    try:
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
    except Exception:
        if not node.context.ok():
            return None  # a signal arrived while the node was being built
        raise
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        # SIGINT/SIGTERM only ask the loop to stop: a KeyboardInterrupt raised inside a binding call
        # (take_message, publish) would surface as a conversion error and a non-zero exit status.
        def _on_signal(_signum: int, _frame: Any) -> None:
            stop.set()

        previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        _loop(node, hot, executor, stop)
    except (ExternalShutdownException, KeyboardInterrupt):
        pass
    except Exception:
        if node.context.ok() and not stop.is_set():
            raise
        # the context went down under a take or a wait: a normal exit
    finally:
        executor.shutdown(timeout_sec=1.0)
        for s, h in previous.items():
            signal.signal(s, h)
    status = getattr(node, "exit_status", None)
    return status if isinstance(status, int) else None


def _loop(node: Node, hot: list[Subscription], executor: SingleThreadedExecutor, stop: threading.Event) -> None:
    """Wait on the per-step subscriptions only and run their callbacks; serve the rest every SERVE_PERIOD_S."""
    ws = _rclpy.WaitSet(len(hot), 0, 0, 0, 0, 0, node.context.handle)
    entries = [(s.handle, s.msg_type, s.raw, s.callback,
                s._callback_type is Subscription.CallbackType.MessageOnly) for s in hot]
    ok = node.context.ok
    next_serve = 0.0
    while not stop.is_set() and ok():
        for handle, msg_type, raw, callback, message_only in entries:
            while True:
                with handle:
                    taken = handle.take_message(msg_type, raw)
                if taken is None:
                    break
                if message_only:
                    callback(taken[0])
                else:
                    callback(*taken)
        now = time.monotonic()
        if now >= next_serve:
            _serve_others(executor)
            now = time.monotonic()
            next_serve = now + SERVE_PERIOD_S
        if not entries:
            stop.wait(max(0.0, next_serve - now))
            continue
        ws.clear_entities()
        for handle, *_ in entries:
            with handle:
                ws.add_subscription(handle)
        ws.wait(max(0, round(min(POLL_S, next_serve - now) * 1e9)))


def direct_spin(*topics: str) -> Callable[[Node], int | None]:
    """``spin`` argument of ``rosutil.run_node``: :func:`spin_direct` with these per-step topics."""

    def _spin(node: Node) -> int | None:
        return spin_direct(node, topics)

    return _spin


# --- publishing from a serialised template ---------------------------------------------------------

FloatArray = npt.NDArray[np.float64]


def jointstate_cdr_size(frame_id: str, names: Sequence[str], sizes: tuple[int, int, int]) -> int:
    """Exact size [bytes] of a little-endian CDR ``sensor_msgs/JointState`` (encapsulation header included).

    XCDR1 rules: each primitive aligned to its size, relative to the start of the body; a sequence is a
    uint32 length, then its elements (8-byte alignment of the first double only when there is one).
    """

    def align(off: int, a: int) -> int:
        return (off + a - 1) // a * a

    off = 8  # header.stamp: int32 sec, uint32 nanosec
    off += 4 + len(frame_id.encode()) + 1  # header.frame_id
    off = align(off, 4) + 4  # name: length
    for n in names:
        off = align(off, 4) + 4 + len(n.encode()) + 1
    for k in sizes:  # position, velocity, effort
        off = align(off, 4) + 4
        if k:
            off = align(off, 8) + 8 * k
    return 4 + off


class JointStateWriter:
    """Publish JointState messages of fixed names and field sizes by patching a serialised template.

    The template is one ``serialize_message`` of a JointState with the given names, frame id and field
    sizes; the byte offsets of the stamp and of each field's values are found in it by marker values,
    so no CDR layout is assumed. :meth:`publish` writes the stamp and values into the buffer and
    publishes the bytes (``Publisher.publish`` of serialised data): the same message a subscriber
    would get from ``publish(JointState(...))``.

    Args:
        publisher: a ``sensor_msgs/JointState`` publisher.
        names: joint names (fixed for the writer's life).
        sizes: number of values in position, velocity, effort (0 = field left empty).
        frame_id: ``header.frame_id``.
    """

    def __init__(self, publisher: Publisher, names: Sequence[str], sizes: tuple[int, int, int],
                 frame_id: str = "") -> None:
        self.publisher = publisher
        self.sizes = sizes
        msg = JointState()
        msg.header.frame_id = frame_id
        msg.name = list(names)
        sec_mark, nsec_mark = 0x1A2B3C4D, 0x2B3C4D5E
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec_mark, nsec_mark
        marks = []
        for f, size in enumerate(sizes):
            # distinct values that appear nowhere else in the message
            marks.append([1.0e300 * (1.0 + 1e-3 * (f * 1000 + i)) / 3.0 for i in range(size)])
        msg.position, msg.velocity, msg.effort = marks
        # serialize_message may return a buffer longer than the message (its size estimate, with
        # uninitialised bytes after the end, when a sequence is empty): strict CDR readers such as
        # rosbags then refuse it, so the template is cut to the exact CDR size
        blob = bytes(serialize_message(msg))[:jointstate_cdr_size(frame_id, names, sizes)]
        self._buf = bytearray(blob)
        self._offsets: list[int] = []
        for vals in marks:
            if not vals:
                self._offsets.append(-1)
                continue
            at = blob.find(struct.pack("<" + "d" * len(vals), *vals))
            if at < 0 or blob.find(struct.pack("<" + "d" * len(vals), *vals), at + 1) >= 0:
                raise ValueError("JointState template: field values not found once in the serialised message")
            self._offsets.append(at)
        self._sec_at = blob.find(struct.pack("<i", sec_mark))
        self._nsec_at = blob.find(struct.pack("<I", nsec_mark))
        if self._sec_at < 0 or self._nsec_at < 0 or blob[:2] != b"\x00\x01":  # little-endian CDR only
            raise ValueError("JointState template: stamp not found (not little-endian CDR?)")
        self._views: list[FloatArray | None] = [
            None if at < 0 else np.frombuffer(self._buf, dtype="<f8", count=n, offset=at)
            for at, n in zip(self._offsets, sizes)]
        self._stamp = struct.Struct("<iI")
        if self._nsec_at != self._sec_at + 4:
            raise ValueError("JointState template: unexpected stamp layout")
        for view in self._views:
            if view is not None:
                view[:] = 0.0

    def field(self, index: int) -> FloatArray:
        """Writable view (n,) of field ``index`` (0 position, 1 velocity, 2 effort) in the template."""
        view = self._views[index]
        if view is None:
            raise ValueError(f"field {index} of this writer is empty")
        return view

    def publish(self, stamp_ns: int, position: Any = None, velocity: Any = None, effort: Any = None) -> None:
        """Publish with this stamp [integer ns] and values (None = keep the previous values of that field)."""
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        self._stamp.pack_into(self._buf, self._sec_at, sec, nsec)
        for view, values in zip(self._views, (position, velocity, effort)):
            if values is not None and view is not None:
                view[:] = values
        self.publisher.publish(bytes(self._buf))
