"""rc2_core.directloop: the serialised-template JointState writer and the direct-wait lockstep loop.

The writer's bytes must deserialise to exactly the equivalent message (the padding bytes of a CDR
buffer are not defined, so bytes are not compared). The loop is run
in a thread on a private context with an echo node (per-step topic ``ping`` answered on ``pong``); a
peer node checks that every ping is answered with its stamp, that the parameter services are served
while the loop runs, that a topic outside the loop still reaches its callback, that no two callbacks
ever overlap, and that shutting the context down ends the loop. Every wait is bounded.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest
import rclpy
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.context import Context
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from rc2_core import rosutil
from rc2_core.directloop import JointStateWriter, spin_direct
from tests.support import PrivateRos, domain_id, use_domain, waiter

DOMAIN = domain_id(1150)
use_domain(DOMAIN)
WAIT_S = 15.0  # discovery and replies on a loaded 2-core machine
wait_for = waiter(WAIT_S)


class _Capture:
    """Stands in for a publisher: keeps what is published."""

    def __init__(self) -> None:
        self.sent: list[Any] = []

    def publish(self, data: Any) -> None:
        self.sent.append(data)


@pytest.mark.parametrize("sizes", [(0, 0, 2), (0, 0, 3), (0, 7, 0), (3, 3, 3), (0, 0, 7)])
def test_writer_bytes_equal_the_serialised_message(sizes: tuple[int, int, int]) -> None:
    names = [f"joint{i}" for i in range(max(sizes))]
    cap = _Capture()
    w = JointStateWriter(cap, names, sizes, frame_id="world")  # type: ignore[arg-type]
    rng = np.random.default_rng(0)
    values = [rng.normal(size=s) if s else None for s in sizes]
    stamp = 12_345_678_901_234
    w.publish(stamp, *values)
    want = JointState(name=names)
    want.header.frame_id = "world"
    want.header.stamp = rosutil.stamp_ns_to_msg(stamp)
    want.position, want.velocity, want.effort = ([] if v is None else v.tolist() for v in values)
    # exactly the CDR of the message, no byte more: rclpy's serialize_message may return a longer buffer
    # (uninitialised bytes after the end when a sequence is empty), which a strict reader refuses
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    bagged = store.deserialize_cdr(cap.sent[-1], "sensor_msgs/msg/JointState")  # raises on a size mismatch
    assert len(cap.sent[-1]) == len(store.serialize_cdr(bagged, "sensor_msgs/msg/JointState"))
    assert [list(bagged.position), list(bagged.velocity), list(bagged.effort)] == [
        list(want.position), list(want.velocity), list(want.effort)]
    assert len(cap.sent[-1]) <= len(serialize_message(want))
    assert _fields(deserialize_message(cap.sent[-1], JointState)) == _fields(want)  # exact, every field
    w.publish(stamp + 1)  # values kept, stamp changed
    want.header.stamp = rosutil.stamp_ns_to_msg(stamp + 1)
    assert _fields(deserialize_message(cap.sent[-1], JointState)) == _fields(want)


def _fields(m: JointState) -> tuple[Any, ...]:
    return (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id, list(m.name), list(m.position),
            list(m.velocity), list(m.effort))


class Echo(Node):
    """Answers ``ping`` on ``pong`` (same stamp); records ``side``; one parameter; checks callbacks never overlap."""

    def __init__(self, context: Context) -> None:
        super().__init__("echo", context=context)
        self.declare_parameter("gain", 1.0)
        self.pong = JointStateWriter(self.create_publisher(JointState, "pong", rosutil.STATE_QOS), ["j"], (1, 0, 0))
        self.create_subscription(JointState, "ping", self.on_ping, rosutil.STATE_QOS)
        self.create_subscription(String, "side", self.on_side, 10)
        self.side: list[str] = []
        self.busy = False
        self.overlaps = 0

    def _enter(self) -> None:
        if self.busy:
            self.overlaps += 1
        self.busy = True

    def on_ping(self, msg: JointState) -> None:
        self._enter()
        self.pong.publish(rosutil.stamp_ns(msg.header.stamp), position=[self.get_parameter("gain").value])
        self.busy = False

    def on_side(self, msg: String) -> None:
        self._enter()
        self.side.append(msg.data)
        self.busy = False


def test_direct_loop_answers_serves_parameters_and_ends_with_the_context() -> None:
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    echo = Echo(ctx)
    status: list[Any] = []
    loop = threading.Thread(target=lambda: status.append(spin_direct(echo, ["ping"])), daemon=True)
    loop.start()
    peer_ros = PrivateRos(DOMAIN)
    peer = peer_ros.add(Node("peer", context=peer_ros.context))
    got: list[JointState] = []
    ping = peer.create_publisher(JointState, "ping", rosutil.STATE_QOS)
    side = peer.create_publisher(String, "side", 10)
    peer.create_subscription(JointState, "pong", got.append, rosutil.STATE_QOS)
    get_client = peer.create_client(GetParameters, "/echo/get_parameters")
    set_client = peer.create_client(SetParameters, "/echo/set_parameters")
    peer_ros.start()
    try:
        assert wait_for(lambda: ping.get_subscription_count() >= 1 and side.get_subscription_count() >= 1
                        and peer.count_publishers("pong") >= 1 and get_client.service_is_ready()
                        and set_client.service_is_ready()), "graph not ready"
        stamps = [k * 1_000_000 for k in range(1, 51)]
        for k, ns in enumerate(stamps):
            msg = JointState(name=["j"], position=[0.0])
            msg.header.stamp = rosutil.stamp_ns_to_msg(ns)
            ping.publish(msg)
            if k % 10 == 0:
                side.publish(String(data=f"s{k}"))
        assert wait_for(lambda: len(got) >= len(stamps)), f"{len(got)} of {len(stamps)} pings answered"
        assert [rosutil.stamp_ns(m.header.stamp) for m in got] == stamps
        assert wait_for(lambda: len(echo.side) == 5), f"side topic: {echo.side}"
        # the parameter services are served between the pings (the loop polls the executor)
        req = SetParameters.Request(parameters=[ParameterMsg(
            name="gain", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=2.5))])
        fut = set_client.call_async(req)
        assert wait_for(fut.done) and fut.result().results[0].successful
        fut = get_client.call_async(GetParameters.Request(names=["gain"]))
        assert wait_for(fut.done) and fut.result().values[0].double_value == 2.5
        msg = JointState(name=["j"], position=[0.0])
        msg.header.stamp = rosutil.stamp_ns_to_msg(99_000_000)
        ping.publish(msg)
        assert wait_for(lambda: got and rosutil.stamp_ns(got[-1].header.stamp) == 99_000_000)
        assert list(got[-1].position) == [2.5]  # the new value reached the loop's callback
        assert echo.overlaps == 0
    finally:
        rclpy.try_shutdown(context=ctx)  # type: ignore[attr-defined]
        loop.join(WAIT_S)
        ended = not loop.is_alive()
        echo.destroy_node()
        peer_ros.close()
    assert ended, "spin_direct did not return after the context was shut down"
    assert status == [None]
