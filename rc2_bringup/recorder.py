"""The ``recorder`` node: records topics, as raw CDR, into a rosbag2 bag (MCAP or sqlite3).

Like ``ros2 bag record``: it subscribes *raw* (serialized bytes, never deserialized) to the chosen
topics, or to every topic (discovering new ones every ``discovery_period_s``), with the QoS its
publishers offer (reliable only if every publisher is reliable, transient-local only if every
publisher is; a deep ``queue_depth`` so that a 1 kHz stream is never dropped), and writes each
message with its receive time as the bag timestamp (header stamps stay inside the messages).

Durability of the bag:
- SIGINT / SIGTERM: the node stops taking new work, drains what the middleware already received,
  and *closes* the writer explicitly (rosbags' ``Writer.__exit__`` aborts when an exception passes
  through it, so no ``with``): metadata.yaml then counts every message written.
- SIGKILL: every ``flush_period_s`` the pending MCAP chunk is closed and the file flushed (rosbags
  would otherwise buffer up to 1 MiB per chunk, seconds of a 1 kHz stream), or the sqlite3
  transaction is committed; at most about that much is lost and ``rc2 bag reindex DIR`` rebuilds
  metadata.yaml (see :func:`rc2_bringup.bagio.reindex`).

Run: ``python -m rc2_bringup.recorder --ros-args -p output:=DIR -p "topics:=['/joint_states']"``
or ``rc2 bag record -o DIR /joint_states``.

References: issue 3 (recorder); rosbag2 QoS adaptation (``adapt_request_to_offers``).
"""

from __future__ import annotations

import dataclasses
import datetime
import importlib
import signal
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.experimental import EventsExecutor  # type: ignore[attr-defined]
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError

from rc2_bringup.bagcheck import header_stamp_ns
from rc2_bringup.bagio import METADATA_VERSION, JazzyWriter, typestore
from rc2_core import rosutil
from rc2_core.rosutil import param

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


@dataclasses.dataclass(frozen=True)
class RecorderParams:
    """Parameters of the ``recorder`` node."""

    output: str = param("", "bag directory to create (must not exist); empty = ./rosbag2_YYYY_MM_DD-HH_MM_SS")
    topics: tuple[str, ...] = param((), "topics to record (relative names resolve in the node's namespace); "
                                        "empty = every topic, discovered continuously")
    storage: str = param("mcap", "storage plugin", choices=("mcap", "sqlite3"))
    include_hidden: bool = param(False, "with topics empty: also record hidden topics (a '_'-prefixed name part)")
    queue_depth: int = param(1000, "subscription queue depth [messages] (keep-last); deep so nothing is dropped",
                             low=1, high=1_000_000)
    discovery_period_s: float = param(0.25, "period of topic discovery [s, wall]", low=0.01, high=60.0)
    flush_period_s: float = param(0.5, "period of chunk close + flush / commit [s, wall]: the most lost on SIGKILL",
                                  low=0.01, high=60.0)
    drain_timeout_s: float = param(3.0, "on stop, keep taking already received messages for at most this [s]",
                                   low=0.0, high=60.0)
    subscribe_last: tuple[str, ...] = param(("joint_states",), "recorded topics subscribed only once every other "
                                            "recorded topic that has a publisher is subscribed and matched (() = no "
                                            "order): a simulator waits for the recorder's subscription to its state "
                                            "topic before state 0, so no first message of any recorded topic is missed")
    subscribe_last_grace_s: float = param(20.0, "with a topic list, wait at most this long for every listed topic "
                                          "to have a publisher before subscribing the subscribe_last topics anyway "
                                          "[s, wall]", low=0.0, high=3600.0)
    track_topics: tuple[str, ...] = param((), "recorded topics whose latest header stamp is reported in /diagnostics "
                                          "('last_stamp_ns TOPIC'), with the subscribe_last ones: rc2 launch waits "
                                          "for the last step of each before it stops the nodes")
    final_stamp_s: float = param(-1.0, "on stop, drain until each subscribe_last topic has delivered a message "
                                 "stamped at least this (the run's last step, set by rc2 launch) or drain_timeout_s "
                                 "passed [s] (< 0 = no such wait)")


def default_output(now: datetime.datetime | None = None) -> str:
    """``rosbag2_YYYY_MM_DD-HH_MM_SS`` like ros2 bag record."""
    return (now or datetime.datetime.now()).strftime("rosbag2_%Y_%m_%d-%H_%M_%S")


def message_class(msgtype: str) -> Any:
    """Import the rclpy message class of ``pkg/msg/Name`` (raises ValueError when unavailable)."""
    parts = msgtype.split("/")
    if len(parts) != 3:
        raise ValueError(f"bad message type '{msgtype}'")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"message type '{msgtype}' is not installed: {exc}") from exc


def _duration_qos(d: Any) -> QosTime:
    ns = int(d.nanoseconds) if hasattr(d, "nanoseconds") else 0
    sec, nsec = divmod(ns, 1_000_000_000)
    return QosTime(sec, nsec)


def to_rosbags_qos(profile: QoSProfile) -> Qos:
    """rclpy QoSProfile (as offered by a publisher) -> rosbags Qos for the bag's metadata."""
    return Qos(
        QosHistory(int(profile.history)), int(profile.depth), QosReliability(int(profile.reliability)),
        QosDurability(int(profile.durability)), _duration_qos(profile.deadline), _duration_qos(profile.lifespan),
        QosLiveliness(int(profile.liveliness)), _duration_qos(profile.liveliness_lease_duration),
        bool(profile.avoid_ros_namespace_conventions),
    )


def adapted_qos(offered: Sequence[QoSProfile], depth: int) -> QoSProfile:
    """The subscription QoS matching every offer: reliable / transient-local only if all offers are.

    A reliable subscription would not match a best-effort publisher, and a transient-local one not
    a volatile publisher, so the weakest offer decides (as rosbag2 does).
    """
    reliable = bool(offered) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def is_hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/") if part)


class RecorderNode(Node):
    """Subscribes raw to topics and writes them to a rosbag2 bag; see the module docstring."""

    def __init__(self, node_name: str = "recorder", **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)  # e.g. context=, parameter_overrides= in tests
        self.params: RecorderParams = rosutil.declare_params(self, RecorderParams)
        p = self.params
        self.output = Path(p.output or default_output()).absolute()
        self._wanted = {self._resolve(t) for t in p.topics}
        self._last_topics = {self._resolve(t) for t in p.subscribe_last if t}
        self._tracked = self._last_topics | {self._resolve(t) for t in p.track_topics if t}
        self._quiet_discoveries = 0  # record-all mode: discoveries in a row that found no new topic
        self._t0 = time.monotonic()
        self.last_stamp_ns: dict[str, int] = {}  # latest header stamp seen per subscribe_last topic
        self.write_errors: dict[str, int] = {}
        self.exit_status = 0
        self._writer: Writer | None = None
        try:
            writer = JazzyWriter(self.output, version=METADATA_VERSION, storage_plugin=STORAGES[p.storage])
            writer.open()
            self._writer = writer
        except (WriterError, OSError) as exc:
            raise ValueError(f"node '{self.get_name()}': cannot create bag: {exc}") from exc
        self._connections: dict[str, Any] = {}
        self._subs: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self.written = 0
        self.flushed = 0
        self._bad: set[str] = set()
        self._throttle = rosutil.Throttle(5.0)
        self._diag = rosutil.Diagnostics(self, hardware_id="rosbag2")
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # wall timers even under use_sim_time
        self._discovery_timer = self.create_timer(p.discovery_period_s, self.discover, clock=steady)
        self._flush_timer = self.create_timer(p.flush_period_s, self.flush, clock=steady)
        what = ", ".join(sorted(self._wanted)) if self._wanted else "all topics"
        self.get_logger().info(f"recording {what} to {self.output} ({p.storage})")
        self.discover()

    def _resolve(self, topic: str) -> str:
        try:
            return self.resolve_topic_name(topic)
        except Exception as exc:  # rclpy raises its own validation errors
            raise ValueError(f"node '{self.get_name()}': bad topic name '{topic}': {exc}") from exc

    # --- discovery and subscriptions ----------------------------------------------------------

    def _others_ready(self, found: set[str]) -> bool:
        """Every other recorded topic that has a publisher is subscribed and matched to all its publishers."""
        if self._wanted:
            others = self._wanted - self._last_topics - self._bad
            if time.monotonic() - self._t0 < self.params.subscribe_last_grace_s and not others <= found:
                return False  # a listed topic has no publisher yet (its node is still starting)
            pending = [t for t in others if t in found]
        else:
            pending = [t for t in found if t not in self._last_topics and t not in self._bad]
            if self._quiet_discoveries < 2:  # record-all: the set of topics has settled first
                return False
        for t in pending:
            sub = self._subs.get(t)
            if sub is None or sub.get_publisher_count() < self.count_publishers(t):
                return False
        return True

    def discover(self) -> None:
        """Subscribe to every wanted topic that now has a publisher and a known type."""
        if self._writer is None:
            return
        n_before = len(self._subs)
        published = {t for t, types in self.get_topic_names_and_types() if types and self.count_publishers(t) > 0}
        candidates = {t for t in published if (not self._wanted or t in self._wanted)
                      and (self._wanted or self.params.include_hidden or not is_hidden(t))}
        for topic, types in self.get_topic_names_and_types():
            if topic in self._last_topics and topic not in self._subs and not self._others_ready(candidates):
                continue  # subscribed last, see RecorderParams.subscribe_last
            if topic in self._subs or topic in self._bad or not types:
                continue
            if self._wanted and topic not in self._wanted:
                continue
            if not self._wanted and not self.params.include_hidden and is_hidden(topic):
                continue
            offered = [i for i in self.get_publishers_info_by_topic(topic) if i.topic_type == types[0]]
            if not offered:
                continue  # only subscribers so far: wait until someone publishes
            self._subscribe(topic, types[0], offered)
        self._quiet_discoveries = self._quiet_discoveries + 1 if len(self._subs) == n_before else 0

    def _subscribe(self, topic: str, msgtype: str, offered: list[Any]) -> None:
        assert self._writer is not None
        try:
            cls = message_class(msgtype)
            qos_list = [to_rosbags_qos(i.qos_profile) for i in offered]
            store = typestore()
            if msgtype in store.types:
                conn = self._writer.add_connection(topic, msgtype, typestore=store, offered_qos_profiles=qos_list)
            else:  # no definition known: keep the raw data and the graph's type hash
                th = offered[0].topic_type_hash
                conn = self._writer.add_connection(topic, msgtype, msgdef="", rihs01=str(th),
                                                   offered_qos_profiles=qos_list)
        except (ValueError, WriterError) as exc:
            self._bad.add(topic)
            self.get_logger().error(f"not recording '{topic}' ({msgtype}): {exc}")
            self._diag.set("warn", f"not recording {topic}", time.time(), **{f"skipped {topic}": str(exc)})
            return
        qos = adapted_qos([i.qos_profile for i in offered], self.params.queue_depth)
        self._connections[topic] = conn
        self.counts[topic] = 0
        self._subs[topic] = self.create_subscription(cls, topic, self._callback_for(topic, conn), qos, raw=True)
        self.get_logger().info(f"subscribed to '{topic}' ({msgtype}, {qos.reliability.name.lower()}, "
                               f"{qos.durability.name.lower()})")

    def _callback_for(self, topic: str, conn: Any) -> Callable[[bytes], None]:
        if topic in self._tracked:
            self.last_stamp_ns[topic] = -1

            def tracked(data: bytes) -> None:
                self.write(topic, conn, data, time.time_ns())
                stamp = header_stamp_ns(data)
                if stamp > self.last_stamp_ns[topic]:
                    self.last_stamp_ns[topic] = stamp
            return tracked

        def callback(data: bytes) -> None:
            self.write(topic, conn, data, time.time_ns())
        return callback

    # --- writing --------------------------------------------------------------------------------

    def write(self, topic: str, conn: Any, data: bytes, receive_ns: int) -> None:
        """Write one received message with its receive time [ns since the epoch]."""
        if self._writer is None:
            return
        try:
            self._writer.write(conn, receive_ns, data)
        except Exception as exc:  # never crash on a message, but never call the bag complete either
            self.write_errors[topic] = self.write_errors.get(topic, 0) + 1
            if self._throttle(f"write {topic}"):
                self.get_logger().error(f"cannot write a message of '{topic}' "
                                        f"({self.write_errors[topic]} lost so far): {exc}")
            return
        self.counts[topic] += 1
        self.written += 1

    def flush(self) -> None:
        """Make everything written so far survive a SIGKILL (close MCAP chunk + flush / commit)."""
        writer = self._writer
        if writer is None or writer.storage is None:
            return
        storage: Any = writer.storage
        try:
            if hasattr(storage, "close_chunk"):  # rosbags McapWriter
                if storage.chunk.msgs:
                    storage.close_chunk()
                storage.bio.flush()
            elif hasattr(storage, "conn"):  # rosbags Sqlite3Writer
                storage.conn.commit()
        except Exception as exc:
            if self._throttle("flush"):
                self.get_logger().error(f"flush failed: {exc}")
            return
        self.flushed = self.written
        self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        values = {"messages": self.written, "flushed": self.flushed, "topics": len(self._subs),
                  "output": str(self.output)}
        values.update({f"count {t}": n for t, n in sorted(self.counts.items())})
        values.update({f"last_stamp_ns {t}": ns for t, ns in sorted(self.last_stamp_ns.items())})
        self._diag.update(**values)
        self._diag.publish(time.time())

    def close(self) -> None:
        """Close the bag (metadata.yaml with every message written); idempotent."""
        writer, self._writer = self._writer, None
        if writer is None:
            return
        try:
            writer.close()
        except Exception as exc:
            self.get_logger().error(f"closing {self.output} failed: {exc}: the bag is incomplete "
                                    "(rc2 bag reindex DIR may recover what was flushed)")
            self.exit_status = 1
            return
        never = sorted(self._wanted - set(self._subs))
        note = f"; never published: {', '.join(never)}" if never else ""
        if self.write_errors:
            lost = ", ".join(f"{t}: {n}" for t, n in sorted(self.write_errors.items()))
            self.get_logger().error(f"bag {self.output} is incomplete: messages that could not be written ({lost})")
            self.exit_status = 1
        self.get_logger().info(f"bag closed: {self.written} messages on {len(self._subs)} topics in "
                               f"{self.output}{note}")


DRAIN_IDLE_S = 0.3  # [s] wall time without a message that ends the drain on stop


def spin_until_signal(node: Node, stop: list[int] | None = None) -> None:
    """Spin until SIGINT/SIGTERM, then drain the messages already received.

    Python-level handlers only set a flag, so a signal can never interrupt a write half way
    (the default SIGINT handler raises KeyboardInterrupt anywhere, even inside the writer).

    Args:
        node: the node to spin (a RecorderNode is drained on stop).
        stop: signals received so far; the loop ends when it is non-empty (pre-filled in tests).
    """
    stop = [] if stop is None else stop

    def on_signal(signum: int, _frame: Any) -> None:
        stop.append(signum)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    executor = EventsExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not stop and node.context.ok():
            executor.spin_once(timeout_sec=0.1)
        if isinstance(node, RecorderNode) and node.context.ok():
            node.destroy_timer(node._discovery_timer)  # only subscriptions left: each spin is a message
            node.destroy_timer(node._flush_timer)
            # Drain until the queues have been idle for DRAIN_IDLE_S (one empty 50 ms spin is not
            # enough on a loaded machine: the executor may simply not have been scheduled yet).
            # With final_stamp_s, not before the state topic has delivered the run's last step.
            now = time.monotonic()
            deadline, idle_since = now + node.params.drain_timeout_s, now
            final_ns = round(node.params.final_stamp_s * 1e9) if node.params.final_stamp_s >= 0 else -1
            while time.monotonic() < deadline:
                before = node.written
                executor.spin_once(timeout_sec=0.05)
                if node.written != before:
                    idle_since = time.monotonic()
                elif time.monotonic() - idle_since >= DRAIN_IDLE_S and all(
                        ns >= final_ns for t, ns in node.last_stamp_ns.items() if t in node._last_topics):
                    break
    finally:
        executor.remove_node(node)
        executor.shutdown(timeout_sec=1.0)
        for s, h in previous.items():
            signal.signal(s, h)


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``python -m rc2_bringup.recorder --ros-args -p output:=DIR ...``."""
    return rosutil.run_node(lambda: RecorderNode(), argv, spin=spin_until_signal)


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
