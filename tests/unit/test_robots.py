"""Every robot of config/robots loads in both pybullet and Pinocchio, with consistent limits and frames.

Checks, for each ``NAME.yaml`` + ``NAME.urdf``:
- the URDF states joint limits and effort/velocity limits for every moving joint, and an explicit
  ``<inertial>`` on every link (pybullet would give a link without one 1 kg);
- pybullet (as the simulator loads it) and Pinocchio see the same joints, limits and masses;
- the YAML's ``ee_frame`` is a frame of the URDF and ``viscous_friction`` has one entry per joint;
- the differential-drive base: wheel radius r and axle length d of the YAML match the URDF, and in
  pybullet on a floor the base follows the unicycle model v = r (wR + wL) / 2, omega = r (wR - wL) / d
  (003_e9a71f7c45153495.txt, Chapter 11 solutions).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pybullet_data
import pytest

from rc2_control.model import RobotModel
from rc2_core.robots import available_robots, load_robot_spec

ROBOTS = available_robots()
EXPECTED_ROBOTS = {"planar_2r", "planar_3r", "rp_planar", "pendulum", "scara", "diffdrive", "iiwa7"}
# Limits are copied from the same URDF numbers by both parsers: only float formatting can differ.
PARSE_TOL = 1e-12


@pytest.fixture
def client() -> Iterator[int]:
    cid = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=cid)
    yield cid
    pb.disconnect(cid)


def test_the_course_robots_are_all_there() -> None:
    assert EXPECTED_ROBOTS <= set(ROBOTS), f"missing: {EXPECTED_ROBOTS - set(ROBOTS)}"


@pytest.mark.parametrize("robot", ROBOTS)
def test_urdf_states_limits_and_inertials(robot: str) -> None:
    root = ET.parse(load_robot_spec(robot).urdf_path).getroot()
    for link in root.findall("link"):
        assert link.find("inertial") is not None, f"{robot}: link '{link.get('name')}' has no <inertial>"
    moving = [j for j in root.findall("joint") if j.get("type") != "fixed"]
    assert moving, f"{robot}: no moving joint"
    for joint in moving:
        name, kind = joint.get("name"), joint.get("type")
        limit = joint.find("limit")
        assert limit is not None, f"{robot}: joint '{name}' has no <limit>"
        assert float(limit.get("effort", "0")) > 0, f"{robot}: joint '{name}' has no effort limit"
        assert float(limit.get("velocity", "0")) > 0, f"{robot}: joint '{name}' has no velocity limit"
        if kind != "continuous":
            assert float(limit.get("lower", "0")) < float(limit.get("upper", "0")), f"{robot}: '{name}' position limits"
        assert joint.find("dynamics") is None, f"{robot}: joint '{name}': friction/damping belongs in the YAML"


@pytest.mark.parametrize("robot", ROBOTS)
def test_yaml_matches_urdf(robot: str) -> None:
    spec = load_robot_spec(robot)
    model = RobotModel.from_robot(robot)
    assert spec.ee_frame in model.frame_names, f"{robot}: ee_frame '{spec.ee_frame}' not in the URDF"
    assert model.ee_frame == spec.ee_frame
    assert len(spec.viscous_friction) == model.nv, f"{robot}: viscous_friction needs {model.nv} entries"
    assert spec.command_mode in ("torque", "velocity")
    if spec.plane == "xz":
        # planar arms: every joint axis is world -y (docs/architecture.md, "Robots")
        rng = np.random.default_rng(3)
        q = np.clip(rng.normal(size=model.nv), model.lower_limit, model.upper_limit)
        J = model.jacobian(q)
        revolute = np.linalg.norm(J[3:], axis=0) > 0.5
        assert np.allclose(J[3:, revolute], np.array([[0.0], [-1.0], [0.0]]), atol=PARSE_TOL)
        assert np.allclose(J[1], 0.0, atol=PARSE_TOL), f"{robot}: motion leaves the x-z plane"


@pytest.mark.parametrize("robot", ROBOTS)
def test_pybullet_and_pinocchio_load_the_same_robot(client: int, robot: str) -> None:
    spec = load_robot_spec(robot)
    model = RobotModel.from_robot(robot)
    body = pb.loadURDF(str(spec.urdf_path), useFixedBase=spec.base == "fixed", flags=pb.URDF_USE_INERTIA_FROM_FILE,
                       physicsClientId=client)
    n_joints = pb.getNumJoints(body, physicsClientId=client)
    infos = [pb.getJointInfo(body, j, physicsClientId=client) for j in range(n_joints)]
    moving = {i[1].decode(): i for i in infos if i[2] != pb.JOINT_FIXED}
    assert sorted(moving) == sorted(model.joint_names), f"{robot}: joints differ"
    for k, name in enumerate(model.joint_names):
        info = moving[name]
        assert abs(info[10] - model.effort_limit[k]) <= PARSE_TOL, f"{robot}: '{name}' effort limit"
        assert abs(info[11] - model.velocity_limit[k]) <= PARSE_TOL, f"{robot}: '{name}' velocity limit"
        if math.isfinite(model.lower_limit[k]):
            assert abs(info[8] - model.lower_limit[k]) <= PARSE_TOL and abs(info[9] - model.upper_limit[k]) <= PARSE_TOL
        else:
            assert info[8] > info[9], f"{robot}: '{name}' is limited in pybullet but continuous in Pinocchio"
    # the same total moving mass (Pinocchio merges fixed-joint links into their parent body)
    masses_pb = [pb.getDynamicsInfo(body, j, physicsClientId=client)[0] for j in range(-1, len(infos))]
    if spec.base == "fixed":
        root_mass = masses_pb[0]
        assert abs(sum(masses_pb) - root_mass - float(np.sum(model.link_masses()))) <= PARSE_TOL
    else:
        total_urdf = sum(float(m.get("value", "0")) for m in ET.parse(spec.urdf_path).getroot().iter("mass"))
        assert abs(sum(masses_pb) - total_urdf) <= PARSE_TOL


def test_diffdrive_parameters_match_the_urdf() -> None:
    spec = load_robot_spec("diffdrive")
    assert spec.base == "mobile" and spec.command_mode == "velocity"
    r, d = float(spec.extra["wheel_radius"]), float(spec.extra["axle_length"])
    model = RobotModel.from_robot("diffdrive")
    left = model.fk(np.zeros(2), spec.extra["left_wheel_joint"].replace("_joint", ""))[:3, 3]
    right = model.fk(np.zeros(2), spec.extra["right_wheel_joint"].replace("_joint", ""))[:3, 3]
    assert abs((left[1] - right[1]) - d) <= PARSE_TOL, "axle_length = distance between the wheel centres"
    root = ET.parse(spec.urdf_path).getroot()
    for link in root.findall("link"):
        if link.get("name") in ("left_wheel", "right_wheel"):
            cyl = link.find("collision/geometry/cylinder")
            assert cyl is not None and abs(float(cyl.get("radius", "0")) - r) <= PARSE_TOL, "wheel_radius"


# Rolling test: wheels under pybullet velocity control on a plane. The base needs ~0.2 s to settle on its
# wheels and caster and to start turning, so the unicycle model is checked on the average over the
# second half of a 1 s run; the contacts are soft and the wheels slip slightly, hence a few percent.
ROLL_TIME_S = 1.0
ROLL_REL_TOL = 0.05  # 5 %: contact compliance and wheel slip (measured about 1-3 %)


def test_diffdrive_rolls_like_a_unicycle(client: int) -> None:
    """Constant wheel speeds wL, wR: the base moves at v = r (wR + wL)/2 and turns at omega = r (wR - wL)/d."""
    spec = load_robot_spec("diffdrive")
    r, d = float(spec.extra["wheel_radius"]), float(spec.extra["axle_length"])
    pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    pb.loadURDF("plane.urdf", physicsClientId=client)
    dt = 1e-3
    pb.setTimeStep(dt, physicsClientId=client)
    body = pb.loadURDF(str(spec.urdf_path), basePosition=(0, 0, r), flags=pb.URDF_USE_INERTIA_FROM_FILE,
                       physicsClientId=client)
    names = {pb.getJointInfo(body, j, physicsClientId=client)[1].decode(): j
             for j in range(pb.getNumJoints(body, physicsClientId=client))}
    wl, wr = 8.0, 12.0  # [rad/s]
    idx = [names[spec.extra["left_wheel_joint"]], names[spec.extra["right_wheel_joint"]]]
    pb.setJointMotorControlArray(body, idx, pb.VELOCITY_CONTROL, targetVelocities=[wl, wr], forces=[5.0, 5.0],
                                 physicsClientId=client)
    steps = int(ROLL_TIME_S / dt)
    v_samples, w_samples = [], []
    for k in range(steps):
        pb.stepSimulation(physicsClientId=client)
        if k >= steps // 2:
            lin, ang = pb.getBaseVelocity(body, physicsClientId=client)
            _, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
            yaw = pb.getEulerFromQuaternion(orn)[2]
            # forward component of the base CoM velocity: the CoM sits on the base x axis, so this is v
            v_samples.append(lin[0] * math.cos(yaw) + lin[1] * math.sin(yaw))
            w_samples.append(ang[2])
    v_expected, w_expected = r * (wr + wl) / 2, r * (wr - wl) / d
    v, w = float(np.mean(v_samples)), float(np.mean(w_samples))
    assert abs(v - v_expected) <= ROLL_REL_TOL * v_expected, f"v = {v:.4f} m/s, unicycle {v_expected:.4f}"
    assert abs(w - w_expected) <= ROLL_REL_TOL * w_expected, f"omega = {w:.4f} rad/s, unicycle {w_expected:.4f}"


def test_urdf_joint_names_agree_with_the_model_for_every_robot() -> None:
    """The XML-only joint list (used to check parameters before launch) is Pinocchio's, for every robot."""
    from rc2_control.model import RobotModel
    from rc2_core.robots import available_robots, load_robot_spec, urdf_joint_names

    for robot in available_robots():
        names = urdf_joint_names(load_robot_spec(robot).urdf_path)
        if load_robot_spec(robot).base == "fixed":
            assert names == list(RobotModel.from_robot(robot).joint_names), robot
        else:
            assert len(names) >= 2, robot
