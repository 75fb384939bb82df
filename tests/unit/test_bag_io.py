"""rc2_bringup.bagio: round trips (write with rosbags, read back, compare field by field), the fast
JointState path, series for plots, and reindex of bags whose recorder died (truncated MCAP, sqlite3
with uncommitted rows). Pure: no ROS process, no DDS.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys.stores.ros2_jazzy import builtin_interfaces__msg__Time as Time
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__Vector3 as Vector3
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__Wrench as Wrench
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__WrenchStamped as WrenchStamped
from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__JointState as JointState
from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__Header as Header
from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__String as String
from ruamel.yaml import YAML

from rc2_bringup import bagio
from rc2_bringup.bagio import BagError, open_bag, reindex

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
JOINTS = ["joint1", "joint2", "joint3"]
T0_NS = 1_700_000_000_000_000_000  # receive times: an epoch-like origin, as a recorder writes them

SECONDS_TOL = 1e-12  # ns -> float s of a sim-time stamp below 1000 s: rounding only (~1e-16 relative)
EPOCH_SECONDS_TOL = 1e-6  # an epoch time (1.7e9 s) in float64 has a resolution of 2.4e-7 s

RELIABLE = Qos(QosHistory.UNKNOWN, 0, QosReliability.RELIABLE, QosDurability.VOLATILE, QosTime(0, 0),
               QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)


def stamp(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def joint_state(k: int, rng: np.random.Generator, names: list[str] = JOINTS) -> JointState:
    n = len(names)
    return JointState(header=Header(stamp=stamp(k * 1_000_000), frame_id=""), name=list(names),
                      position=rng.standard_normal(n), velocity=rng.standard_normal(n), effort=rng.standard_normal(n))


def write_bag(path: Path, storage: str, topics: dict[str, list[tuple[int, Any]]]) -> None:
    """Write ``topic -> [(receive ns, message), ...]`` with rosbags (the reference writer)."""
    store = bagio.typestore()
    writer = Writer(path, version=9, storage_plugin=STORAGES[storage])
    writer.open()
    conns = {t: writer.add_connection(t, msgs[0][1].__msgtype__, typestore=store, offered_qos_profiles=[RELIABLE])
             for t, msgs in topics.items()}
    rows = sorted((t_ns, topic, msg) for topic, msgs in topics.items() for t_ns, msg in msgs)
    for t_ns, topic, msg in rows:
        writer.write(conns[topic], t_ns, store.serialize_cdr(msg, msg.__msgtype__))
    writer.close()


def sample_topics(rng: np.random.Generator) -> dict[str, list[tuple[int, Any]]]:
    js = [(T0_NS + k * 1_000_000 + 17, joint_state(k, rng)) for k in range(500)]
    wr = [(T0_NS + k * 10_000_000 + 5, WrenchStamped(
        header=Header(stamp=stamp(k * 10_000_000), frame_id="link2"),
        wrench=Wrench(force=Vector3(x=float(k), y=-1.0, z=0.5 * k), torque=Vector3(x=0.0, y=0.0, z=-float(k)))))
        for k in range(50)]
    st = [(T0_NS + k * 100_000_000 + 3, String(data=f"message {k}")) for k in range(10)]
    return {"/joint_states": js, "/collision/wrench": wr, "/chatter": st}


def assert_msg_equal(a: Any, b: Any, where: str = "") -> None:
    """Field-by-field equality of two rosbags messages (arrays exactly, no tolerance: CDR is lossless)."""
    assert type(a).__name__ == type(b).__name__, where
    for name in a.__dataclass_fields__:
        if name.startswith("__"):
            continue
        va, vb = getattr(a, name), getattr(b, name)
        if hasattr(va, "__dataclass_fields__"):
            assert_msg_equal(va, vb, f"{where}.{name}")
        elif isinstance(va, np.ndarray):
            assert np.array_equal(va, vb), f"{where}.{name}"
        else:
            assert va == vb, f"{where}.{name}: {va!r} != {vb!r}"


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_round_trip_field_by_field(tmp_path: Path, storage: str) -> None:
    rng = np.random.default_rng(1)
    topics = sample_topics(rng)
    write_bag(tmp_path / "bag", storage, topics)
    with open_bag(tmp_path / "bag") as bag:
        assert bag.storage_id == storage
        assert bag.topics == {"/chatter": ("std_msgs/msg/String", 10),
                              "/collision/wrench": ("geometry_msgs/msg/WrenchStamped", 50),
                              "/joint_states": ("sensor_msgs/msg/JointState", 500)}
        assert bag.message_count == 560
        assert bag.start_ns == T0_NS + 3
        assert bag.end_ns == max(t for msgs in topics.values() for t, _ in msgs)
        for topic, sent in topics.items():
            got = bag.messages(topic)
            assert [t for t, _ in got] == [t for t, _ in sent]
            for i, ((_, m_got), (_, m_sent)) in enumerate(zip(got, sent)):
                assert_msg_equal(m_got, m_sent, f"{topic}[{i}]")
        js = bag.joint_states()  # default topic /joint_states
        sent_js = [m for _, m in topics["/joint_states"]]
        assert js.names == tuple(JOINTS)
        assert len(js) == 500
        assert np.array_equal(js.position, np.array([m.position for m in sent_js]))
        assert np.array_equal(js.velocity, np.array([m.velocity for m in sent_js]))
        assert np.array_equal(js.effort, np.array([m.effort for m in sent_js]))
        assert np.array_equal(js.stamp_ns, np.arange(500) * 1_000_000)
        assert np.allclose(js.t, np.arange(500) * 1e-3, rtol=0, atol=SECONDS_TOL)
        assert np.array_equal(js.receive_ns, T0_NS + np.arange(500) * 1_000_000 + 17)
        assert np.allclose(js.t_receive, js.receive_ns * 1e-9, rtol=0, atol=EPOCH_SECONDS_TOL)
        # topic names without the leading slash work as well
        assert len(bag.messages("chatter")) == 10


def test_joint_states_fast_path_equals_generic_and_handles_mixed_names(tmp_path: Path) -> None:
    rng = np.random.default_rng(2)
    same = [(T0_NS + k, joint_state(k, rng)) for k in range(200)]
    write_bag(tmp_path / "same", "mcap", {"/joint_states": same})
    with open_bag(tmp_path / "same") as bag:
        raws = [r for _, r in bag.raw_messages("/joint_states")]
        assert bagio._joint_states_fast(raws) is not None  # one shared layout: vectorised path taken
        fast = bag.joint_states()
        stamp_ns, (pos, vel, eff), names = bag._joint_states_generic("/joint_states")
        assert names == fast.names
        assert np.array_equal(stamp_ns, fast.stamp_ns)
        for a, b in ((pos, fast.position), (vel, fast.velocity), (eff, fast.effort)):
            assert np.array_equal(a, b)

    # a message with only two joints and one with an empty effort field: generic path, NaN where missing
    mixed = [(T0_NS + 1, joint_state(0, rng)), (T0_NS + 2, joint_state(1, rng, names=["joint1", "joint3"]))]
    no_effort = joint_state(2, rng)
    no_effort.effort = np.zeros(0)
    mixed.append((T0_NS + 3, no_effort))
    write_bag(tmp_path / "mixed", "mcap", {"/joint_commands": mixed})
    with open_bag(tmp_path / "mixed") as bag:
        js = bag.joint_states("/joint_commands")
        assert js.names == tuple(JOINTS)
        assert np.array_equal(js.position[1], [mixed[1][1].position[0], np.nan, mixed[1][1].position[1]],
                              equal_nan=True)
        assert np.all(np.isnan(js.effort[2]))
        assert np.array_equal(js.position[2], no_effort.position)
    # values without joint names (a valid JointState): columns named by index, both decoding paths
    unnamed = [(T0_NS + k, joint_state(k, rng, names=[])) for k in range(3)]
    for m in (m for _, m in unnamed):
        m.position, m.velocity, m.effort = rng.standard_normal(2), np.zeros(0), np.zeros(0)
    unnamed_mixed = [*unnamed, (T0_NS + 9, joint_state(9, rng, names=["a", "b"]))]
    write_bag(tmp_path / "unnamed", "mcap", {"/u": unnamed, "/m": unnamed_mixed})
    with open_bag(tmp_path / "unnamed") as bag:
        for topic in ("/u", "/m"):
            js = bag.joint_states(topic)
            assert js.names[:2] == ("0", "1")
            assert np.array_equal(js.position[:3, :2], np.array([m.position for _, m in unnamed]))
            assert np.all(np.isnan(js.velocity[:3]))
        assert bag.joint_states("/m").names == ("0", "1", "a", "b")

    write_bag(tmp_path / "str", "mcap", {"/s": [(1, String(data="x"))]})
    with open_bag(tmp_path / "str") as bag, pytest.raises(BagError, match="not sensor_msgs/msg/JointState"):
        bag.joint_states("/s")


def test_joint_states_60000_messages_load_fast(tmp_path: Path) -> None:
    n = 60_000
    rng = np.random.default_rng(3)
    store = bagio.typestore()
    template = store.serialize_cdr(joint_state(0, rng), "sensor_msgs/msg/JointState")
    layout = bagio._joint_state_layout(bytes(template))
    assert layout is not None
    p_off = layout[1][0][0]
    mat = np.tile(np.frombuffer(template, dtype=np.uint8), (n, 1))
    ks = np.arange(n)
    mat[:, 4:8] = (ks // 1000).astype("<i4").view(np.uint8).reshape(n, 4)
    mat[:, 8:12] = ((ks % 1000) * 1_000_000).astype("<u4").view(np.uint8).reshape(n, 4)
    q = rng.standard_normal((n, 3))
    mat[:, p_off:p_off + 24] = q.astype("<f8").view(np.uint8).reshape(n, 24)
    writer = Writer(tmp_path / "big", version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conn = writer.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
    for k in range(n):
        writer.write(conn, T0_NS + k * 1_000_000, mat[k].tobytes())
    writer.close()
    with open_bag(tmp_path / "big") as bag:
        js = bag.joint_states()
        # the vectorised path decodes them (its speed is a benchmark's business, not a test's)
        assert bagio._joint_states_fast([r for _, r in bag.raw_messages("/joint_states")]) is not None
    assert js.position.shape == (n, 3)
    assert np.array_equal(js.position, q)
    assert np.array_equal(js.stamp_ns, ks * 1_000_000)


def test_series_nested_fields_and_time_axes(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    topics = sample_topics(rng)
    write_bag(tmp_path / "bag", "mcap", topics)
    with open_bag(tmp_path / "bag") as bag:
        s = bag.series("/collision/wrench", "wrench.force.x")
        assert s.axis == "header"
        assert np.allclose(s.t, np.arange(50) * 0.01, rtol=0, atol=SECONDS_TOL)
        assert s.values.shape == (50, 1)
        assert np.array_equal(s.values[:, 0], np.arange(50.0))
        assert s.labels == ("wrench.force.x",)
        t, values, labels = bag.series("/collision/wrench", "wrench.force", x="receive")
        assert labels == ("wrench.force.x", "wrench.force.y", "wrench.force.z")
        assert np.allclose(values[:, 2], 0.5 * np.arange(50), rtol=0, atol=0)
        # receive time relative to the bag's first message (the String at T0 + 3 ns)
        assert np.allclose(t, (np.arange(50) * 10_000_000 + 5 - 3) * 1e-9, rtol=0, atol=SECONDS_TOL)
        js = bag.series("joint_states", "position")
        assert js.labels == ("position[joint1]", "position[joint2]", "position[joint3]")
        assert np.array_equal(js.values, np.array([m.position for _, m in topics["/joint_states"]]))
        idx = bag.series("/joint_states", "velocity[1]")
        assert np.array_equal(idx.values[:, 0], [m.velocity[1] for _, m in topics["/joint_states"]])
        with pytest.raises(BagError, match="has no header"):
            bag.series("/chatter", "data", x="header")
        with pytest.raises(BagError, match="not numeric"):
            bag.series("/chatter", "data")
        with pytest.raises(BagError, match="no field"):
            bag.series("/collision/wrench", "wrench.force.w")
        with pytest.raises(BagError, match="bad field path"):
            bag.series("/collision/wrench", "wrench..force")
        with pytest.raises(BagError, match="no topic '/nope'"):
            bag.messages("/nope")


def test_open_bag_errors(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="no such bag"):
        open_bag(tmp_path / "missing")
    (tmp_path / "dead").mkdir()
    (tmp_path / "dead" / "dead.mcap").write_bytes(bagio.MCAP_MAGIC)
    with pytest.raises(BagError, match="rc2 bag reindex"):
        open_bag(tmp_path / "dead")


# --- reindex ------------------------------------------------------------------------------------------


def write_flushed_mcap(path: Path, n_msgs: int, flush_every: int) -> tuple[list[int], list[int], list[bytes]]:
    """Write JointStates like the recorder does (close the chunk and flush every ``flush_every``), never
    close the writer (as after SIGKILL). Returns (file offsets after each flush, messages written at
    each of those offsets, every message's bytes)."""
    store = bagio.typestore()
    rng = np.random.default_rng(5)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conn = writer.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store,
                                 offered_qos_profiles=[RELIABLE])
    storage: Any = writer.storage
    offsets, counts, raws = [], [], []
    for k in range(n_msgs):
        raw = store.serialize_cdr(joint_state(k, rng), "sensor_msgs/msg/JointState")
        raws.append(bytes(raw))
        writer.write(conn, T0_NS + k * 1_000_000, raw)
        if (k + 1) % flush_every == 0:
            storage.close_chunk()
            storage.bio.flush()
            offsets.append(storage.bio.tell())
            counts.append(k + 1)
    storage.bio.flush()
    return offsets, counts, raws


def test_reindex_truncated_mcap_keeps_every_complete_chunk(tmp_path: Path) -> None:
    offsets, counts, raws = write_flushed_mcap(tmp_path / "live", n_msgs=1000, flush_every=100)
    data = (tmp_path / "live" / "live.mcap").read_bytes()
    assert len(data) == offsets[-1]  # nothing after the last flush: the writer was never closed
    # cut points: in the middle of chunk 5 (after flush 4: only 4 chunks complete), exactly at flush 7,
    # one byte short of it (chunk 7 complete, only its message index cut: its messages still count),
    # and the whole file
    chunk5 = offsets[3] + (offsets[4] - offsets[3]) // 2
    cuts = [(chunk5, counts[3]), (offsets[6], counts[6]), (offsets[6] - 1, counts[6]), (len(data), counts[-1])]
    for i, (cut, expected) in enumerate(cuts):
        bag_dir = tmp_path / f"cut{i}"
        bag_dir.mkdir()
        (bag_dir / "cut.mcap").write_bytes(data[:cut])
        with pytest.raises(BagError):
            open_bag(bag_dir)
        report = reindex(bag_dir)
        assert report.repaired == ["cut.mcap"]
        assert report.message_count == expected
        with open_bag(bag_dir) as bag:
            assert bag.topics == {"/joint_states": ("sensor_msgs/msg/JointState", expected)}
            got = bag.raw_messages("/joint_states")
            assert [r for _, r in got] == raws[:expected]
            assert [t for t, _ in got] == [T0_NS + k * 1_000_000 for k in range(expected)]
        # the rebuilt bag is complete: reindexing again changes nothing
        again = reindex(bag_dir)
        assert again.repaired == [] and again.message_count == expected


def test_reindex_mcap_with_only_a_header_and_a_complete_bag(tmp_path: Path) -> None:
    write_flushed_mcap(tmp_path / "live", n_msgs=10, flush_every=10)
    data = (tmp_path / "live" / "live.mcap").read_bytes()
    head = tmp_path / "head"
    head.mkdir()
    (head / "head.mcap").write_bytes(data[:30])  # magic + part of the header record
    report = reindex(head)
    assert report.message_count == 0 and report.topics == {}
    with open_bag(head) as bag:
        assert bag.message_count == 0

    rng = np.random.default_rng(6)
    topics = sample_topics(rng)
    write_bag(tmp_path / "full", "mcap", topics)
    before = (tmp_path / "full" / "full.mcap").read_bytes()
    (tmp_path / "full" / "metadata.yaml").unlink()
    report = reindex(tmp_path / "full")
    assert report.repaired == []  # a complete file is left as it is
    assert (tmp_path / "full" / "full.mcap").read_bytes() == before
    with open_bag(tmp_path / "full") as bag:
        assert {t: c for t, (_ty, c) in bag.topics.items()} == {t: len(m) for t, m in topics.items()}
        for topic, sent in topics.items():
            for (_, got), (_, msg) in zip(bag.messages(topic), sent):
                assert_msg_equal(got, msg, topic)
    meta = YAML(typ="safe").load((tmp_path / "full" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9
    assert meta["message_count"] == sum(len(m) for m in topics.values())
    hashes = {t["topic_metadata"]["name"]: t["topic_metadata"]["type_description_hash"]
              for t in meta["topics_with_message_count"]}
    assert hashes["/joint_states"] == bagio.typestore().hash_rihs01("sensor_msgs/msg/JointState")
    qos = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
           for t in meta["topics_with_message_count"]}
    assert qos["/joint_states"][0]["reliability"] == "reliable"  # the writer's offered QoS survives


SQLITE_KILLED_WRITER = textwrap.dedent("""
    import os, signal, sys
    sys.path.insert(0, {root!r})
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rc2_bringup import bagio
    store = bagio.typestore()
    w = Writer({path!r}, version=9, storage_plugin=StoragePlugin.SQLITE3)
    w.open()
    c = w.add_connection("/count", "std_msgs/msg/UInt32", typestore=store)
    from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__UInt32 as U
    for k in range(300):
        w.write(c, 1000 + k, store.serialize_cdr(U(data=k), "std_msgs/msg/UInt32"))
        if k == 199:
            w.storage.conn.commit()          # what the recorder's flush does
    os.kill(os.getpid(), signal.SIGKILL)     # 100 rows written but never committed
""")


def test_reindex_sqlite3_after_kill_keeps_committed_rows(tmp_path: Path) -> None:
    bag_dir = tmp_path / "killed"
    root = str(Path(__file__).resolve().parents[2])
    proc = subprocess.run([sys.executable, "-c", SQLITE_KILLED_WRITER.format(root=root, path=str(bag_dir))],
                          timeout=60, capture_output=True, text=True)
    assert proc.returncode == -9, proc.stderr
    assert not (bag_dir / "metadata.yaml").exists()
    report = reindex(bag_dir)
    assert report.topics == {"/count": ("std_msgs/msg/UInt32", 200)}
    with open_bag(bag_dir) as bag:
        assert bag.storage_id == "sqlite3"
        assert [m.data for _, m in bag.messages("/count")] == list(range(200))
        assert [t for t, _ in bag.messages("/count")] == [1000 + k for k in range(200)]


def test_reindex_errors(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="not a bag directory"):
        reindex(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match=r"no \.mcap or \.db3"):
        reindex(tmp_path / "empty")
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "junk.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(BagError, match="not an MCAP file"):
        reindex(tmp_path / "junk")
    shutil.rmtree(tmp_path / "junk")
