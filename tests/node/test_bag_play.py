"""``rc2 bag play`` into a live graph (issue 17, Bag play): a replay recorded by rc2's recorder (a
process) equals the original message for message, with its QoS and timing, and ``--clock``
publishes the bag's time. ROS domain key 261."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer

from rc2_bringup import bagio
from rc2_bringup.bag_play import MIN_DEPTH, rclpy_qos
from rc2_bringup.bagio import open_bag
from tests.support import domain_id, ros_env
from tests.unit.test_bag_io import T0_NS, assert_msg_equal, sample_topics

ROOT = Path(__file__).resolve().parents[2]
DOMAIN_KEY = 261
TOPICS = ["/joint_states", "/collision/wrench", "/chatter"]
PROC_TIMEOUT_S = 60.0  # imports + discovery of two processes on a loaded 2-core machine
# receive-time spacing of the replay vs the bag: the player sleeps to each due time, but a loaded
# machine delays single wake-ups by tens of ms; the whole 0.9 s span must hold within this
SPAN_TOL_S = 0.3
LATCHED = Qos(QosHistory.KEEP_LAST, 50, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, QosTime(0, 0),
              QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)
RELIABLE = Qos(QosHistory.KEEP_LAST, 20, QosReliability.RELIABLE, QosDurability.VOLATILE, QosTime(0, 0),
               QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)


def write_original(path: Path) -> dict[str, list[tuple[int, bytes]]]:
    store = bagio.typestore()
    topics = sample_topics(np.random.default_rng(3))
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = {t: writer.add_connection(t, msgs[0][1].__msgtype__, typestore=store,
                                      offered_qos_profiles=[LATCHED if t == "/chatter" else RELIABLE])
             for t, msgs in topics.items()}
    for t_ns, topic, msg in sorted((t, top, m) for top, ms in topics.items() for t, m in ms):
        writer.write(conns[topic], t_ns, store.serialize_cdr(msg, msg.__msgtype__))
    writer.close()
    with open_bag(path) as bag:
        return {t: bag.raw_messages(t) for t in TOPICS}


def test_qos_from_the_offered_profiles() -> None:
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    q = rclpy_qos([LATCHED])
    assert (q.reliability, q.durability, q.depth) == (ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL, 50)
    best = Qos(QosHistory.UNKNOWN, 0, QosReliability.BEST_EFFORT, QosDurability.VOLATILE, QosTime(0, 0),
               QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)
    q = rclpy_qos([best])
    assert (q.reliability, q.durability, q.depth) == (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE,
                                                      MIN_DEPTH)


def test_a_recorded_replay_equals_the_original(tmp_path: Path) -> None:
    original = write_original(tmp_path / "orig")
    env = ros_env(domain_id(DOMAIN_KEY))
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    rec = subprocess.Popen(
        [sys.executable, "-m", "rc2_bringup.recorder", "--ros-args", "-p", f"output:={tmp_path / 'replay'}",
         "-p", 'topics:=["/joint_states", "/collision/wrench", "/chatter", "/clock"]'],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        play = subprocess.run(
            [sys.executable, "-m", "rc2_bringup.cli", "bag", "play", str(tmp_path / "orig"), "--clock", "50",
             "--wait-for-subscribers", "30"],
            cwd=ROOT, env=env, capture_output=True, text=True, timeout=PROC_TIMEOUT_S)
        assert play.returncode == 0, play.stderr
    finally:
        rec.send_signal(signal.SIGINT)
        log, _ = rec.communicate(timeout=PROC_TIMEOUT_S)
    assert rec.returncode == 0, log
    store = bagio.typestore()
    with open_bag(tmp_path / "replay") as bag:
        for topic in TOPICS:
            got = bag.messages(topic)
            # the same messages in the same order, none lost or repeated, field by field exactly (the
            # CDR bytes match up to the 4-byte end padding that the middleware adds)
            assert len(got) == len(original[topic]), topic
            for k, ((_t, msg), (_t0, raw)) in enumerate(zip(got, original[topic])):
                assert_msg_equal(msg, store.deserialize_cdr(raw, bag.msgtype(topic)), f"{topic}[{k}]")
        # the timing: the spacing of the replay's receive times follows the bag's
        t_orig = np.array([t for t, _ in original["/joint_states"]], dtype=np.int64)
        t_rep = np.array([t for t, _ in bag.raw_messages("/joint_states")], dtype=np.int64)
        span_orig, span_rep = (t_orig[-1] - t_orig[0]) * 1e-9, (t_rep[-1] - t_rep[0]) * 1e-9
        assert abs(span_rep - span_orig) < SPAN_TOL_S, (span_orig, span_rep)
        # the recorded QoS: /chatter was offered transient-local, and is replayed so
        qos = {c.topic: c.ext.offered_qos_profiles for c in bag._reader.connections}
        assert qos["/chatter"][0].durability == QosDurability.TRANSIENT_LOCAL
        assert qos["/joint_states"][0].durability == QosDurability.VOLATILE
        # /clock carries the bag's time: from its first receive time, never backwards, about 50 Hz
        clock = [s.sec * 10**9 + s.nanosec for _t, s in ((t, m.clock) for t, m in bag.messages("/clock"))]
    assert clock == sorted(clock)
    start = min(t for ms in original.values() for t, _ in ms)
    assert start == T0_NS + 3
    assert clock[0] >= start and clock[-1] - start < 0.9e9 + SPAN_TOL_S * 1e9
    assert len(clock) >= 0.9 * 50 * 0.5  # at least half the ticks of 0.9 s at 50 Hz on a loaded machine
