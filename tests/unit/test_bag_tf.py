"""``rc2 bag add-tf`` (issue 17, Robot visualisation): /tf frames equal RobotModel.fk, /tf_static and
/robot_description are there, every original message is kept. No ROS: rosbags writes and reads."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rc2_bringup import bag_cli
from rc2_bringup.bag_tf import quaternion_xyzw
from rc2_bringup.bagio import open_bag
from rc2_control.model import RobotModel

from .test_bag_io import T0_NS, joint_state, write_bag

FK_TOL = 1e-9  # issue 17's bound: float64 fk, one 4x4 product and a quaternion round trip (~1e-15)
N_STATES = 40


@pytest.fixture
def bag(tmp_path: Path) -> Path:
    rng = np.random.default_rng(11)
    js = [(T0_NS + k * 1_000_000, joint_state(k, rng, ["joint2", "joint1"])) for k in range(N_STATES)]
    write_bag(tmp_path / "bag", "mcap", {"/joint_states": js})
    return tmp_path / "bag"


def rotation(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Pinocchio's (Eigen's) quaternion -> matrix: an oracle independent of quaternion_xyzw."""
    return np.asarray(pin.Quaternion(w, x, y, z).toRotationMatrix())


def test_quaternion_against_pinocchio() -> None:
    rng = np.random.default_rng(3)
    mats = [np.asarray(pin.exp3(rng.uniform(-np.pi, np.pi, 3))) for _ in range(50)]
    mats += [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])]  # w = 0
    for R in mats:
        q = quaternion_xyzw(R)
        assert abs(np.linalg.norm(q) - 1.0) < 1e-12 and q[3] >= 0
        assert np.max(np.abs(rotation(*q) - R)) < 1e-12


def test_frames_equal_fk(bag: Path) -> None:
    with open_bag(bag) as b:
        before = b.raw_messages("/joint_states")
    (bag / "launch").mkdir()
    (bag / "launch" / "scenario.yaml").write_text("robot: planar_2r\n")
    assert bag_cli.main(["add-tf", str(bag), "--robot", "planar_2r"]) == 0
    # rewritten in place: the same directory and file names, nothing left beside it
    assert sorted(p.name for p in bag.parent.iterdir()) == ["bag"] and (bag / "bag.mcap").is_file()
    assert (bag / "launch" / "scenario.yaml").read_text() == "robot: planar_2r\n"  # other files kept
    model = RobotModel.from_robot("planar_2r")
    # metadata as rosbag2 Jazzy writes it, in metadata.yaml and in the MCAP's own metadata record
    assert "ros_distro: jazzy" in (bag / "metadata.yaml").read_text()
    assert b"ros_distro: jazzy" in (bag / "bag.mcap").read_bytes()
    with open_bag(bag) as b:
        assert b.raw_messages("/joint_states") == before  # every original message, byte for byte
        assert b.topics["/tf"] == ("tf2_msgs/msg/TFMessage", N_STATES)
        (_t, desc), = b.messages("/robot_description")
        assert desc.data == Path(model.urdf_path).read_text()
        (_t, static), = b.messages("/tf_static")
        assert [(s.header.frame_id, s.child_frame_id) for s in static.transforms] == [("world", "base_link")]
        js = b.joint_states()
        for k, (t_tf, tf) in enumerate(b.messages("/tf")):
            assert t_tf == js.receive_ns[k]
            q = js.position[k][[js.names.index(j) for j in model.joint_names]]  # bag order is joint2, joint1
            assert {s.child_frame_id for s in tf.transforms} == {"link1", "link2", "tip"}
            for s in tf.transforms:
                assert s.header.frame_id == "base_link"
                assert s.header.stamp.sec * 10**9 + s.header.stamp.nanosec == js.stamp_ns[k]
                T = np.eye(4)
                r, p = s.transform.rotation, s.transform.translation
                T[:3, :3] = rotation(r.x, r.y, r.z, r.w)
                T[:3, 3] = [p.x, p.y, p.z]
                want = np.linalg.inv(model.fk(q, "base_link")) @ model.fk(q, s.child_frame_id)
                assert np.max(np.abs(T - want)) < FK_TOL, (k, s.child_frame_id)


def test_a_second_add_tf_is_refused(bag: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert bag_cli.main(["add-tf", str(bag), "--robot", "planar_2r"]) == 0
    assert bag_cli.main(["add-tf", str(bag), "--robot", "planar_2r"]) == 1
    assert "already has /tf" in capsys.readouterr().err


def test_hand_serialised_tf_equals_rosbags() -> None:
    """tf_message_cdr against rosbags' serialize_cdr of the same message, byte for byte."""
    from rc2_bringup.bag_tf import _transform, tf_message_cdr
    from rc2_bringup.bagio import typestore

    store = typestore()
    rng = np.random.default_rng(5)
    for names in ([], [("base_link", "l")], [("a", "bc"), ("world", "camera_optical"), ("xyz", "link_with_long_name")]):
        items = []
        for parent, child in names:
            T = np.eye(4)
            T[:3, :3] = np.asarray(pin.exp3(rng.uniform(-3, 3, 3)))
            T[:3, 3] = rng.standard_normal(3)
            items.append((parent, child, T))
        msg = store.types["tf2_msgs/msg/TFMessage"](
            transforms=[_transform(store, p, c, T, 12, 345_000_000) for p, c, T in items])
        assert tf_message_cdr(items, 12, 345_000_000) == bytes(store.serialize_cdr(msg, "tf2_msgs/msg/TFMessage"))
