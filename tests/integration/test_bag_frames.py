"""A launched run's bag carries the robot for Foxglove's 3-D panel (issue 17, Robot visualisation):
``rc2 launch --record`` adds /robot_description, /tf_static and /tf to the finished bag, the frames
equal RobotModel.fk of the recorded joint states, the camera optical frame is static; and the bag's
topics read as pandas DataFrames (the documented example of docs/experiments.md)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from rc2_bringup import api
from rc2_control.model import RobotModel
from rc2_sim.camera import pose_matrix

pytestmark = pytest.mark.integration

FK_TOL = 1e-9  # float64 fk, one 4x4 product and a quaternion round trip (~1e-15)
DURATION_S = 0.3  # sim s: 300 states at 1 kHz, enough to see the arm move
DOC = Path(__file__).resolve().parents[2] / "docs" / "experiments.md"


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Any:
    r = api.launch("planar_2r_computed_torque", duration=DURATION_S, record=tmp_path_factory.mktemp("ct") / "bag")
    assert r.ok, r.output[-3000:]
    yield r
    r.close()


def matrix(s: Any) -> np.ndarray:
    """A TransformStamped as a 4x4 matrix, the rotation by Pinocchio (an oracle independent of bag_tf)."""
    T = np.eye(4)
    r, p = s.transform.rotation, s.transform.translation
    T[:3, :3] = np.asarray(pin.Quaternion(r.w, r.x, r.y, r.z).toRotationMatrix())
    T[:3, 3] = [p.x, p.y, p.z]
    return T


def test_launched_bag_has_frames_equal_to_fk(run: api.Run) -> None:
    assert "bag: added /tf, /tf_static, /robot_description" in run.output
    model = RobotModel.from_robot("planar_2r")
    bag = run.bag.raw
    (_t, desc), = bag.messages("/robot_description")
    assert desc.data == Path(model.urdf_path).read_text()
    (_t, static), = bag.messages("/tf_static")
    assert [(s.header.frame_id, s.child_frame_id) for s in static.transforms] == [("world", "base_link")]
    assert np.max(np.abs(matrix(static.transforms[0]) - np.eye(4))) < FK_TOL
    # the offered QoS Foxglove and ros2 bag play need: latched description and static frames
    qos = {c.topic: c.ext.offered_qos_profiles[0].durability.name for c in bag._reader.connections
           if c.topic in ("/tf", "/tf_static", "/robot_description")}
    assert qos == {"/tf": "VOLATILE", "/tf_static": "TRANSIENT_LOCAL", "/robot_description": "TRANSIENT_LOCAL"}
    js = bag.joint_states(repeats=True)  # a lockstep state sent again gets its /tf again
    tfs = bag.messages("/tf")
    assert len(tfs) == len(js) == bag.topics["/joint_states"][1] >= round(DURATION_S * 1000) + 1
    order = [js.names.index(j) for j in model.joint_names]
    moved = 0.0
    for k, (t_tf, tf) in enumerate(tfs):
        assert t_tf == js.receive_ns[k]
        q = js.position[k][order]
        assert {s.child_frame_id for s in tf.transforms} == {"link1", "link2", "tip"}
        for s in tf.transforms:
            assert s.header.frame_id == "base_link"
            assert s.header.stamp.sec * 10**9 + s.header.stamp.nanosec == js.stamp_ns[k]
            want = np.linalg.inv(model.fk(q, "base_link")) @ model.fk(q, s.child_frame_id)
            assert np.max(np.abs(matrix(s) - want)) < FK_TOL, (k, s.child_frame_id)
        moved = max(moved, float(np.max(np.abs(q - js.position[0][order]))))
    assert moved > 0.01  # rad: the frames are those of a moving arm, not one pose repeated


def test_camera_optical_frame_is_static(tmp_path: Path) -> None:
    xyz, rpy = [0.1, -2.0, 0.3], [-1.5, 0.1, 0.2]
    r = api.launch("planar_2r_pid", duration=0.05, record=tmp_path / "bag",
                   set={"sim.camera.enabled": True, "sim.camera.rate_hz": 20.0,
                        "sim.camera.xyz": xyz, "sim.camera.rpy": rpy})
    with r:
        assert r.ok, r.output[-3000:]
        (_t, static), = r.bag.raw.messages("/tf_static")
        cam = {s.child_frame_id: s for s in static.transforms}["camera_optical"]
        assert cam.header.frame_id == "world"
        assert np.max(np.abs(matrix(cam) - pose_matrix(np.array(xyz), np.array(rpy)))) < FK_TOL


def test_no_tf_leaves_the_bag_as_recorded(tmp_path: Path) -> None:
    r = api.launch("planar_2r_pid", duration=0.05, record=tmp_path / "bag", args=["--no-tf"])
    with r:
        assert r.ok, r.output[-3000:]
        assert not {"/tf", "/tf_static", "/robot_description"} & set(r.bag.topics)


def dataframe_example() -> str:
    """The python block of docs/experiments.md that reads the bag as DataFrames (it uses ``run``)."""
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)
    code = [b for b in blocks if ".dataframe(" in b]
    assert code, "docs/experiments.md has no DataFrame example"
    return code[0]


def test_the_documented_dataframe_example(run: api.Run) -> None:
    scope: dict[str, Any] = {"run": run}
    exec(compile(dataframe_example(), str(DOC), "exec"), scope)
    df = scope["df"]
    js = run.bag["/joint_states"]
    # oracle: the NumPy reader (itself checked against rosbags' generic decoding in test_api.py)
    assert len(df) == len(js)
    assert np.array_equal(df["position[joint1]"].to_numpy(), js.position[:, js.names.index("joint1")])
    assert np.array_equal(df["effort[joint2]"].to_numpy(), js.effort[:, js.names.index("joint2")])
    assert np.allclose(df.index.to_numpy(), js.t, rtol=0, atol=1e-9)
    ref = scope["ref"]
    assert np.array_equal(ref.to_numpy(), run.bag["controller/reference"].field("position"))
    # every state of a lockstep run has its reference: the error is defined row by row
    assert scope["err"].shape == (len(js), 2) and np.all(np.isfinite(scope["err"]))
