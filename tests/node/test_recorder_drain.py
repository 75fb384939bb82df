"""The recorder node in-process: on stop it drains what the middleware already received, and a
SIGINT while spinning ends the loop without a KeyboardInterrupt inside a write.

a locked ROS_DOMAIN_ID (tests.support.domain_id), localhost discovery, private context, every wait bounded.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from rc2_bringup.bagio import open_bag
from rc2_bringup.recorder import RecorderNode, spin_until_signal
from rc2_core import rosutil
from tests.support import domain_id, use_domain, waiter

use_domain()  # localhost discovery; the context below takes its locked ROS_DOMAIN_ID itself

WAIT_S = 15.0  # discovery and acknowledgements on a loaded 2-core machine
N_QUEUED = 800  # below the queue depth (1000): all of them fit in the recorder's reader history
wait_for = waiter(WAIT_S, period=0.01)


@pytest.fixture
def ctx() -> Iterator[Context]:
    context = Context()
    rclpy.init(context=context, domain_id=domain_id(15))
    yield context
    rclpy.try_shutdown(context=context)  # type: ignore[attr-defined]


def make_recorder(ctx: Context, bag_dir: Path) -> RecorderNode:
    return RecorderNode(context=ctx, parameter_overrides=[
        Parameter("output", value=str(bag_dir)), Parameter("topics", value=["/joint_states"])])


def test_stop_drains_every_message_already_received(ctx: Context, tmp_path: Path) -> None:
    pub_node = Node("drain_pub", context=ctx)
    pub = pub_node.create_publisher(JointState, "/joint_states", rosutil.STATE_QOS)
    rec = make_recorder(ctx, tmp_path / "bag")
    try:
        assert wait_for(lambda: (rec.discover(), "/joint_states" in rec.counts)[1])
        assert wait_for(lambda: pub.get_subscription_count() >= 1)
        for k in range(N_QUEUED):
            msg = JointState(name=["joint1"], position=[float(k)])
            msg.header.stamp = rosutil.s_to_stamp(k * 1e-3)
            pub.publish(msg)
        assert pub.wait_for_all_acked(Duration(seconds=WAIT_S))  # all in the recorder's reader queue
        assert rec.written == 0  # nothing was spun yet: whatever gets written below is the drain's work
        spin_until_signal(rec, stop=[signal.SIGINT])  # as if SIGINT arrived before the first spin
        assert rec.written == N_QUEUED
    finally:
        rec.close()
        rec.destroy_node()
        pub_node.destroy_node()
    with open_bag(tmp_path / "bag") as bag:
        js = bag.joint_states()
        assert bag.topics["/joint_states"][1] == N_QUEUED
        assert list(js.position[:, 0]) == [float(k) for k in range(N_QUEUED)]


def test_sigint_while_spinning_ends_the_loop_cleanly(ctx: Context, tmp_path: Path) -> None:
    rec = make_recorder(ctx, tmp_path / "bag")
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    before = signal.getsignal(signal.SIGINT)
    try:
        t0 = time.monotonic()
        timer.start()
        spin_until_signal(rec)  # returns instead of raising KeyboardInterrupt
        elapsed = time.monotonic() - t0
        # 0.5 s until the signal, plus at most one 0.1 s spin timeout, the drain's 0.05 s and slack
        assert 0.5 <= elapsed < 3.0
        assert signal.getsignal(signal.SIGINT) is before  # handlers restored
    finally:
        timer.cancel()
        rec.close()
        rec.destroy_node()
    with open_bag(tmp_path / "bag") as bag:
        assert bag.message_count == 0
