"""``rc2 bag play BAG``: replay a bag into a live graph, like ``ros2 bag play`` (Jazzy).

Each topic is published with the QoS its publisher offered when it was recorded (the bag's
``offered_qos_profiles``: reliability, durability, history and depth of the first offer; depth
at least :data:`MIN_DEPTH`), the serialised CDR bytes as recorded (no decoding, so a replay is
byte-identical), at the recorded receive-time spacing divided by ``--rate``. With ``--clock
[HZ]`` the player publishes ``/clock`` at HZ (default 40, as ros2) with the bag's time, so that
nodes with ``use_sim_time`` follow the replay.

rc2 additions: ``--wait-for-subscribers S`` waits (at most S s) until every replayed topic has a
matched subscription before the first message, so that a recorder or a node started just before
is not missed; at the end the player waits until reliable subscribers acknowledged everything.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from rc2_bringup.bagio import BagError, open_bag

MIN_DEPTH = 10  # publisher history [messages]: a burst at a high --rate is queued, not dropped
DEFAULT_CLOCK_HZ = 40.0  # ros2 bag play --clock without a value
ACK_TIMEOUT_S = 5.0  # at the end: wait this long for reliable subscribers to acknowledge


def rclpy_qos(offered: list[Any]) -> Any:
    """An rclpy QoSProfile from the bag's offered profiles (rosbags ``Qos`` objects)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    if not offered:
        return QoSProfile(depth=MIN_DEPTH)
    q = offered[0]
    reliable = int(getattr(q.reliability, "value", q.reliability)) != int(ReliabilityPolicy.BEST_EFFORT)
    latched = int(getattr(q.durability, "value", q.durability)) == int(DurabilityPolicy.TRANSIENT_LOCAL)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(int(q.depth or 0), MIN_DEPTH),
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _messages(reader: Any, conns: list[Any]) -> Iterator[tuple[Any, int, bytes]]:
    for conn, t, data in reader.messages(connections=conns):
        yield conn, int(t), bytes(data)


def play(bag_path: str, rate: float = 1.0, loop: bool = False, topics: list[str] | None = None,
         clock_hz: float | None = None, delay_s: float = 0.0, wait_for_subscribers_s: float = 0.0,
         start_offset_s: float = 0.0) -> int:
    """Replay ``bag_path``; returns the exit status (0, or 1 when nothing could be played)."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock

    from rc2_bringup.topic_cli import ToolError, get_message

    if rate <= 0:
        raise ToolError("--rate must be > 0")
    with open_bag(bag_path) as bag:
        reader = bag._reader
        wanted = None if not topics else {t if t.startswith("/") else "/" + t for t in topics}
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if not conns:
            sys.stderr.write(f"rc2 bag play: no topic of {bag_path} to play\n")
            return 1
        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
        node = Node("rosbag2_player", start_parameter_services=False)
        try:
            pubs: dict[int, Any] = {}
            by_topic: dict[str, Any] = {}
            for c in conns:
                if c.topic in by_topic:
                    pubs[c.id] = by_topic[c.topic]
                    continue
                try:
                    cls = get_message(c.msgtype)
                except ToolError:
                    sys.stderr.write(f"rc2 bag play: skipping {c.topic}: no Python type {c.msgtype} here\n")
                    continue
                pubs[c.id] = by_topic[c.topic] = node.create_publisher(
                    cls, c.topic, rclpy_qos(list(getattr(c.ext, "offered_qos_profiles", []))))
            clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=10)) if clock_hz else None
            if wait_for_subscribers_s > 0:
                deadline = time.monotonic() + wait_for_subscribers_s
                while time.monotonic() < deadline and any(p.get_subscription_count() == 0
                                                          for p in by_topic.values()):
                    rclpy.spin_once(node, timeout_sec=0.05)
            if delay_s > 0:
                time.sleep(delay_s)
            start_ns = bag.start_ns + int(start_offset_s * 1e9)
            period = 1.0 / clock_hz if clock_hz else None
            while True:
                _play_once(reader, [c for c in conns if c.id in pubs], pubs, start_ns, rate, clock_pub, period)
                if not loop:
                    break
            for p in by_topic.values():
                p.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        finally:
            node.destroy_node()
            rclpy.try_shutdown()  # type: ignore[attr-defined]
    return 0


def _play_once(reader: Any, conns: list[Any], pubs: dict[int, Any], start_ns: int, rate: float,
               clock_pub: Any, period: float | None) -> None:
    from rosgraph_msgs.msg import Clock

    t0 = time.monotonic()
    next_clock = t0

    def publish_clock(bag_ns: int) -> None:
        m = Clock()
        m.clock.sec, m.clock.nanosec = divmod(bag_ns, 1_000_000_000)
        clock_pub.publish(m)

    for conn, t, data in _messages(reader, conns):
        if t < start_ns:
            continue
        due = t0 + (t - start_ns) * 1e-9 / rate
        while True:
            now = time.monotonic()
            if clock_pub is not None and period is not None and now >= next_clock:
                publish_clock(start_ns + int((now - t0) * rate * 1e9))
                next_clock += period
            if now >= due:
                break
            wake = due if clock_pub is None else min(due, next_clock)
            time.sleep(max(0.0, wake - now))
        pubs[conn.id].publish(data)
    if clock_pub is not None:
        publish_clock(start_ns + int((time.monotonic() - t0) * rate * 1e9))


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", metavar="DIR", help="bag directory (or one .mcap/.db3 file)")
    p.add_argument("-r", "--rate", type=float, default=1.0, help="rate at which to play back messages (default 1)")
    p.add_argument("-l", "--loop", action="store_true", help="enable loop playback")
    p.add_argument("--topics", nargs="+", default=None, metavar="TOPIC", help="topics to replay (default: all)")
    p.add_argument("--clock", nargs="?", type=float, const=DEFAULT_CLOCK_HZ, default=None, metavar="HZ",
                   help=f"publish /clock at HZ with the bag's time (default {DEFAULT_CLOCK_HZ:g} when given)")
    p.add_argument("-d", "--delay", type=float, default=0.0, help="sleep S seconds before play")
    p.add_argument("--start-offset", type=float, default=0.0, help="start S seconds into the bag")
    p.add_argument("--wait-for-subscribers", type=float, default=0.0, metavar="S",
                   help="rc2: wait at most S s until every topic has a subscriber before playing")


def main_args(ns: argparse.Namespace) -> int:
    if not Path(ns.bag).exists():
        raise BagError(f"{ns.bag}: no such bag")
    try:
        return play(ns.bag, rate=ns.rate, loop=ns.loop, topics=ns.topics, clock_hz=ns.clock, delay_s=ns.delay,
                    wait_for_subscribers_s=ns.wait_for_subscribers, start_offset_s=ns.start_offset)
    except KeyboardInterrupt:
        return 0
