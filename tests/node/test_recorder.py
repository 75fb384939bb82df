"""The recorder as a real subprocess against publishers in this test: exact counts and contents after
SIGINT and SIGTERM, QoS matching (best-effort, transient-local), discovery of new topics with ``-a``,
and SIGKILL + ``rc2 bag reindex`` losing at most about one second.

Each test has its own locked ROS_DOMAIN_ID (tests.support.domain_id) and localhost discovery. Every wait is
bounded; the recorder's progress is read from its /diagnostics (``messages``, ``flushed``,
``count <topic>``).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ruamel.yaml import YAML
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from rc2_bringup import bag_cli
from rc2_bringup.bagio import BagError, open_bag
from rc2_core import rosutil
from tests.support import PrivateRos, domain_id, ros_env, use_domain, waiter

use_domain()  # localhost discovery; each test gives its contexts and processes their own ROS_DOMAIN_ID

ROOT = Path(__file__).resolve().parents[2]
START_TIMEOUT_S = 20.0  # process start (imports ~1 s) + discovery on a loaded 2-core machine
WAIT_S = 15.0  # any other condition (acks, diagnostics at 2 Hz) on a loaded machine
STOP_TIMEOUT_S = 10.0  # SIGINT/SIGTERM -> drained, closed and exited
RATE_HZ = 1000.0  # the simulator's /joint_states rate
FLUSH_PERIOD_S = 0.5  # recorder default flush_period_s
# On SIGKILL the recorder loses what arrived since its last flush (<= FLUSH_PERIOD_S) plus what
# sat in its queue; the requirement is "at most about one second".
LOSS_BOUND_S = 1.0
JOINTS = ["joint1", "joint2"]
wait_for = waiter(WAIT_S, period=0.01)  # its honesty is tested in tests/unit/test_support.py


class Harness(PrivateRos):
    """A private rclpy context with one node (publishers, /diagnostics listener) spun in a thread."""

    def __init__(self, domain_id: int) -> None:
        super().__init__(domain_id)
        self.domain_id = domain_id
        self.node = self.add(Node("bag_test", context=self.context))
        self.diag: dict[str, dict[str, str]] = {}
        self._lock = threading.Lock()
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 50)
        self.start()

    def _on_diag(self, msg: DiagnosticArray) -> None:
        with self._lock:
            for st in msg.status:
                self.diag[st.name] = {kv.key: kv.value for kv in st.values}

    def diag_int(self, node: str, key: str) -> int:
        with self._lock:
            return int(self.diag.get(node, {}).get(key, "-1"))


@pytest.fixture
def procs() -> Iterator[list[subprocess.Popen[bytes]]]:
    started: list[subprocess.Popen[bytes]] = []
    yield started
    for p in started:
        if p.poll() is None:
            p.kill()
            p.wait(5.0)
            pytest.fail("recorder still running at teardown")


def start_recorder(procs: list[subprocess.Popen[bytes]], tmp_path: Path, domain_id: int, args: list[str],
                   cli: bool = False) -> subprocess.Popen[bytes]:
    env = ros_env(domain_id)
    module = ["rc2_bringup.cli", "bag", "record"] if cli else ["rc2_bringup.recorder", "--ros-args"]
    log = (tmp_path / "recorder.log").open("wb")
    p = subprocess.Popen([sys.executable, "-m", *module, *args], cwd=ROOT, env=env, stdout=log,
                         stderr=subprocess.STDOUT)
    procs.append(p)
    return p


def log_text(tmp_path: Path) -> str:
    return (tmp_path / "recorder.log").read_text(errors="replace")


def make_joint_state(k: int) -> JointState:
    msg = JointState()
    msg.header.stamp = rosutil.s_to_stamp(k / RATE_HZ)
    msg.name = list(JOINTS)
    msg.position = [0.001 * k, -float(k)]
    msg.velocity = [np.sin(k), np.cos(k)]
    msg.effort = [1e-3 * k * k, float(k % 7)]
    return msg


def publish_paced(pub: Any, msgs: list[Any], rate_hz: float, on_index: Callable[[int], None] | None = None) -> None:
    t0 = time.perf_counter()
    for i, m in enumerate(msgs):
        if on_index is not None:
            on_index(i)
        pub.publish(m)
        delay = t0 + (i + 1) / rate_hz - time.perf_counter()
        if delay > 0:
            time.sleep(delay)


def assert_joint_state_equal(got: Any, sent: JointState, where: str) -> None:
    """A recorded (rosbags) JointState equals the published (rclpy) one field by field, exactly."""
    assert got.header.stamp.sec == sent.header.stamp.sec, where
    assert got.header.stamp.nanosec == sent.header.stamp.nanosec, where
    assert got.header.frame_id == sent.header.frame_id, where
    assert list(got.name) == list(sent.name), where
    for field in ("position", "velocity", "effort"):
        assert np.array_equal(getattr(got, field), np.asarray(getattr(sent, field))), f"{where}.{field}"


def topic_qos(bag_dir: Path) -> dict[str, dict[str, Any]]:
    meta = YAML(typ="safe").load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0]
            for t in meta["topics_with_message_count"]}


def test_sigint_records_exactly_what_was_published(tmp_path: Path, procs: list[Any]) -> None:
    h = Harness(domain_id=domain_id(10))
    try:
        js_pub = h.node.create_publisher(JointState, "/joint_states", rosutil.STATE_QOS)
        latched = h.node.create_publisher(String, "/latched", rosutil.LATCHED_QOS)
        best_effort = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        wrench_pub = h.node.create_publisher(WrenchStamped, "/ground_truth/external_wrench", best_effort)
        latched.publish(String(data="published before the recorder started"))

        bag_dir = tmp_path / "bag"
        rec = start_recorder(procs, tmp_path, domain_id(10), ["-p", f"output:={bag_dir}",
                                                   "-p", "topics:=['/joint_states', '/latched', "
                                                         "'ground_truth/external_wrench']"])
        for pub in (js_pub, latched, wrench_pub):
            assert wait_for(lambda pub=pub: pub.get_subscription_count() >= 1, START_TIMEOUT_S), log_text(tmp_path)

        n_paced, n_burst = 1500, 800  # the burst stays below the queue depth (1000), as a lockstep stream does
        n = n_paced + n_burst
        sent = [make_joint_state(k) for k in range(n)]
        wrenches = []
        for k in range(n_paced // 10):
            w = WrenchStamped()
            w.header.stamp = rosutil.s_to_stamp(10 * k / RATE_HZ)
            w.header.frame_id = "link2"
            w.wrench.force.x, w.wrench.torque.z = float(k), -0.5 * k
            wrenches.append(w)

        def side(i: int) -> None:
            if i % 10 == 0:
                wrench_pub.publish(wrenches[i // 10])

        t_start_ns = time.time_ns()
        publish_paced(js_pub, sent[:n_paced], RATE_HZ, side)
        for m in sent[n_paced:]:  # as fast as possible: the recorder falls behind
            js_pub.publish(m)
        assert js_pub.wait_for_all_acked(Duration(seconds=WAIT_S))
        # stop at once: what the recorder has received (acked) but not yet written must be drained
        rec.send_signal(signal.SIGINT)
        assert rec.wait(STOP_TIMEOUT_S) == 0, log_text(tmp_path)
        t_stop_ns = time.time_ns()
    finally:
        h.close()

    meta = YAML(typ="safe").load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"  # what Jazzy's ros2 bag reads
    assert meta["message_count"] == sum(t["message_count"] for t in meta["topics_with_message_count"])
    with open_bag(bag_dir) as bag:
        topics = bag.topics
        assert topics["/joint_states"] == ("sensor_msgs/msg/JointState", n)
        assert topics["/latched"] == ("std_msgs/msg/String", 1)
        # best effort: no retransmission, so only "a subset, in order, unchanged" is guaranteed
        n_w = topics["/ground_truth/external_wrench"][1]
        assert 1 <= n_w <= len(wrenches)
        assert bag.message_count == n + 1 + n_w  # metadata counts every message written
        recorded = bag.messages("/joint_states")
        for i, ((_t, got), want) in enumerate(zip(recorded, sent)):
            assert_joint_state_equal(got, want, f"/joint_states[{i}]")
        receive = np.array([t for t, _ in recorded])
        assert np.all(np.diff(receive) >= 0)
        assert t_start_ns <= receive[0] and receive[-1] <= t_stop_ns
        assert bag.messages("/latched")[0][1].data == "published before the recorder started"
        by_x = {w.wrench.force.x: w for w in wrenches}
        got_w = [m for _, m in bag.messages("/ground_truth/external_wrench")]
        xs = [m.wrench.force.x for m in got_w]
        assert xs == sorted(xs)
        for m in got_w:
            w = by_x[m.wrench.force.x]
            assert (m.header.frame_id, m.wrench.torque.z, m.header.stamp.nanosec) == \
                (w.header.frame_id, w.wrench.torque.z, w.header.stamp.nanosec)
        js = bag.joint_states()
        assert np.array_equal(js.position, np.array([m.position for m in sent]))
    qos = topic_qos(bag_dir)
    assert (qos["/joint_states"]["reliability"], qos["/joint_states"]["durability"]) == ("reliable", "volatile")
    assert qos["/latched"]["durability"] == "transient_local"
    assert qos["/ground_truth/external_wrench"]["reliability"] == "best_effort"
    assert f"bag closed: {n + 1 + n_w} messages" in log_text(tmp_path)


def test_sigterm_rc2_bag_record_all_discovers_new_topics_sqlite3(tmp_path: Path, procs: list[Any]) -> None:
    h = Harness(domain_id=domain_id(11))
    try:
        bag_dir = tmp_path / "bag"
        rec = start_recorder(procs, tmp_path, domain_id(11), ["-a", "-s", "sqlite3", "-o", str(bag_dir)], cli=True)
        # the recorder is up (it publishes diagnostics at every flush) before the topic exists
        assert wait_for(lambda: h.diag_int("rosbag2_recorder", "messages") >= 0, START_TIMEOUT_S), log_text(tmp_path)
        pub = h.node.create_publisher(JointState, "/late/joint_states", rosutil.STATE_QOS)
        hidden = h.node.create_publisher(String, "/_hidden/chatter", 10)
        assert wait_for(lambda: pub.get_subscription_count() >= 1), log_text(tmp_path)
        n = 500
        sent = [make_joint_state(k) for k in range(n)]
        publish_paced(pub, sent, RATE_HZ)
        hidden.publish(String(data="not recorded without --include-hidden-topics"))
        assert wait_for(lambda: h.diag_int("rosbag2_recorder", "count /late/joint_states") == n), h.diag
        rec.send_signal(signal.SIGTERM)
        assert rec.wait(STOP_TIMEOUT_S) == 0, log_text(tmp_path)
    finally:
        h.close()
    with open_bag(bag_dir) as bag:
        assert bag.storage_id == "sqlite3"
        assert bag.topics["/late/joint_states"] == ("sensor_msgs/msg/JointState", n)
        assert "/diagnostics" in bag.topics  # "all" means all, the recorder's own status included
        assert not [t for t in bag.topics if "/_" in t]
        for i, ((_t, got), want) in enumerate(zip(bag.messages("/late/joint_states"), sent)):
            assert_joint_state_equal(got, want, f"[{i}]")


@pytest.mark.parametrize(("storage", "domain_key"), [("mcap", 12), ("sqlite3", 13)])
def test_sigkill_loses_at_most_a_second_and_reindex_recovers(tmp_path: Path, procs: list[Any], storage: str,
                                                              domain_key: int) -> None:
    domain = domain_id(domain_key)
    h = Harness(domain_id=domain)
    bag_dir = tmp_path / "bag"
    # a flushed phase, then a stream killed 0.9 s in: phase 1 ends just after a flush (its count is
    # awaited), so the kill comes late in the second flush period of phase 2, near the worst case
    n1, n2, kill_at = 600, 1200, 900
    sent = [make_joint_state(k) for k in range(n1 + n2)]
    killed_at: list[int] = []
    try:
        pub = h.node.create_publisher(JointState, "/joint_states", rosutil.STATE_QOS)
        rec = start_recorder(procs, tmp_path, domain, ["-p", f"output:={bag_dir}", "-p", f"storage:={storage}",
                                                          "-p", "topics:=['/joint_states']"])
        assert wait_for(lambda: pub.get_subscription_count() >= 1, START_TIMEOUT_S), log_text(tmp_path)
        publish_paced(pub, sent[:n1], RATE_HZ)
        # everything of phase 1 written and flushed (diagnostics are published after each flush)
        assert wait_for(lambda: h.diag_int("recorder", "flushed") == n1), h.diag

        def kill(i: int) -> None:
            if i == kill_at:
                rec.send_signal(signal.SIGKILL)
                killed_at.append(n1 + i)

        publish_paced(pub, sent[n1:], RATE_HZ, kill)
        assert rec.wait(STOP_TIMEOUT_S) == -signal.SIGKILL
    finally:
        h.close()
    with pytest.raises(BagError, match="rc2 bag reindex"):
        open_bag(bag_dir)
    assert bag_cli.main(["reindex", str(bag_dir)]) == 0
    with open_bag(bag_dir) as bag:
        m = bag.topics["/joint_states"][1]
        assert n1 <= m <= killed_at[0]
        lost = killed_at[0] - m
        assert lost <= LOSS_BOUND_S * RATE_HZ, f"lost {lost} messages = {lost / RATE_HZ:.3f} s"
        for i, ((_t, got), want) in enumerate(zip(bag.messages("/joint_states"), sent[:m])):
            assert_joint_state_equal(got, want, f"[{i}]")  # a prefix of the stream, unchanged


def test_bad_parameters_exit_2_with_one_line(tmp_path: Path, procs: list[Any]) -> None:
    rec = start_recorder(procs, tmp_path, domain_id(14), ["-p", "storage:=zip", "-p", f"output:={tmp_path / 'b'}"])
    assert rec.wait(START_TIMEOUT_S) == 2
    errors = [ln for ln in log_text(tmp_path).splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "'storage' = 'zip' is not one of ['mcap', 'sqlite3']" in errors[0]
    assert not (tmp_path / "b").exists()
    (tmp_path / "exists").mkdir()
    rec = start_recorder(procs, tmp_path, domain_id(14), ["-p", f"output:={tmp_path / 'exists'}"])
    assert rec.wait(START_TIMEOUT_S) == 2
    assert "exists already" in log_text(tmp_path)


def _limited_file_size(limit_bytes: int) -> Callable[[], None]:
    """preexec_fn: files may not grow past ``limit_bytes`` (a disk that fills), writes fail with EFBIG."""
    import resource
    import signal as sig

    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
        sig.signal(sig.SIGXFSZ, sig.SIG_IGN)  # EFBIG instead of death by signal

    return apply


def test_a_disk_that_fills_is_never_a_clean_recording(tmp_path: Path, procs: list[Any]) -> None:
    """Writes that fail mid-run: the recorder logs it, says the bag is incomplete and exits non-zero."""
    h = Harness(domain_id=domain_id(16))
    try:
        pub = h.node.create_publisher(JointState, "/joint_states", rosutil.STATE_QOS)
        bag_dir = tmp_path / "bag"
        log = (tmp_path / "recorder.log").open("wb")
        rec = subprocess.Popen(
            [sys.executable, "-m", "rc2_bringup.recorder", "--ros-args", "-p", f"output:={bag_dir}",
             "-p", "topics:=['/joint_states']", "-p", "flush_period_s:=0.05"],
            cwd=ROOT, env=ros_env(domain_id(16)), stdout=log, stderr=subprocess.STDOUT,
            preexec_fn=_limited_file_size(64 * 1024))
        procs.append(rec)
        assert wait_for(lambda: pub.get_subscription_count() >= 1, START_TIMEOUT_S), log_text(tmp_path)
        publish_paced(pub, [make_joint_state(k) for k in range(3000)], 5 * RATE_HZ)  # ~ 400 kB of states
        time.sleep(0.3)  # let the flushes hit the limit (not a readiness wait: nothing signals "write failed")
        rec.send_signal(signal.SIGINT)
        code = rec.wait(STOP_TIMEOUT_S)
        text = log_text(tmp_path)
        assert code != 0, text
        assert "incomplete" in text, text
    finally:
        h.close()
