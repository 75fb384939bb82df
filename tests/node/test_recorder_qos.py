"""The recorder's QoS rules (rclpy profiles, no process): the weakest offer decides, offers are kept
for the bag's metadata, and default output names look like ros2 bag's."""

from __future__ import annotations

import datetime

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from rc2_bringup.recorder import adapted_qos, default_output, is_hidden, to_rosbags_qos
from rc2_core import rosutil

BEST_EFFORT = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)


def test_weakest_offer_decides_and_depth_is_ours() -> None:
    q = adapted_qos([rosutil.STATE_QOS], depth=1000)
    assert (q.reliability, q.durability, q.history, q.depth) == (
        ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE, HistoryPolicy.KEEP_LAST, 1000)
    q = adapted_qos([rosutil.LATCHED_QOS], depth=1000)
    assert (q.reliability, q.durability) == (ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)
    # one best-effort publisher among reliable ones: a reliable subscription would not match it
    q = adapted_qos([rosutil.STATE_QOS, BEST_EFFORT], depth=10)
    assert q.reliability == ReliabilityPolicy.BEST_EFFORT
    # one volatile publisher among latched ones: transient-local would not match it
    q = adapted_qos([rosutil.LATCHED_QOS, rosutil.STATE_QOS], depth=10)
    assert (q.reliability, q.durability) == (ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)


def test_offered_profile_kept_for_metadata() -> None:
    p = QoSProfile(depth=7, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                   deadline=Duration(seconds=1, nanoseconds=5), liveliness=LivelinessPolicy.AUTOMATIC)
    q = to_rosbags_qos(p)
    assert (q.history, q.depth, q.reliability, q.durability, q.liveliness) == (
        QosHistory.KEEP_LAST, 7, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, QosLiveliness.AUTOMATIC)
    assert q.deadline == QosTime(1, 5)


def test_names() -> None:
    assert default_output(datetime.datetime(2026, 3, 4, 5, 6, 7)) == "rosbag2_2026_03_04-05_06_07"
    assert is_hidden("/_private/x") and is_hidden("/a/_b")
    assert not is_hidden("/joint_states") and not is_hidden("/controller/reference")
