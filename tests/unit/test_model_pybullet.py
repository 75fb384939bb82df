"""The Pinocchio model and pybullet agree on every fixed-base robot of config/robots.

pybullet is loaded the way the simulator must load it (docs/architecture.md, "Robots"):
``URDF_USE_INERTIA_FROM_FILE``, default velocity motors off (``VELOCITY_CONTROL`` with zero force),
zero link and joint damping. Then

- pybullet's ``calculateInverseDynamics`` equals ``RobotModel.inverse_dynamics`` to 1e-9 on random states;
- a 1 s free simulation under a constant torque (pybullet ``stepSimulation`` at 1 kHz) equals a
  semi-implicit Euler integration of ``RobotModel.forward_dynamics`` with the same step to 1e-9
  (pybullet's multibody integrator: qd += dt qdd, then q += dt qd).

Either check fails if pybullet recomputes inertias from the collision shapes, keeps its motors or
adds damping, or if the model's joint order, axes or frames differ from the URDF.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest

from rc2_control.model import RobotModel
from rc2_core.robots import available_robots, load_robot_spec

FIXED_BASE = [r for r in available_robots() if load_robot_spec(r).base == "fixed"]
SEED = 7
N_STATES = 5
DT = 1e-3  # [s] the simulator's default physics step (1 kHz)
SIM_STEPS = 1000  # 1 s
# Both sides are exact rigid-body algorithms in double precision; 1e-9 (the bound) is ~4 orders
# above the round-off of one evaluation and still leaves room for 1000 steps of accumulated round-off.
PYBULLET_TOL = 1e-9
START_OFFSET = 0.3  # [rad or m] largest start offset from mid-range (keeps the iiwa near upright)
START_ACCELERATION = 0.4  # [rad/s^2 or m/s^2] of the constant-torque run: visible motion, limits not reached
G0 = 9.81


@pytest.fixture
def client() -> Iterator[int]:
    cid = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -G0, physicsClientId=cid)
    yield cid
    pb.disconnect(cid)


def load_like_the_simulator(cid: int, robot: str) -> tuple[int, list[int]]:
    """Load a fixed-base robot as the simulator does; return body id and pybullet joint indices in model order."""
    spec = load_robot_spec(robot)
    body = pb.loadURDF(str(spec.urdf_path), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE,
                       physicsClientId=cid)
    model = RobotModel.from_robot(robot)
    by_name: dict[str, int] = {}
    for j in range(pb.getNumJoints(body, physicsClientId=cid)):
        info = pb.getJointInfo(body, j, physicsClientId=cid)
        if info[2] != pb.JOINT_FIXED:
            by_name[info[1].decode()] = j
    assert sorted(by_name) == sorted(model.joint_names)
    indices = [by_name[n] for n in model.joint_names]
    for link in range(-1, pb.getNumJoints(body, physicsClientId=cid)):
        pb.changeDynamics(body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, physicsClientId=cid)
    pb.setJointMotorControlArray(body, indices, pb.VELOCITY_CONTROL, forces=[0.0] * len(indices), physicsClientId=cid)
    return body, indices


def pybullet_order(indices: list[int]) -> np.ndarray:
    """Permutation p with x_pybullet = x_model[p] (pybullet's DOF order is joint-index order)."""
    return np.argsort(np.asarray(indices))


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_pybullet_inverse_dynamics_equals_model(client: int, robot: str) -> None:
    model = RobotModel.from_robot(robot)
    body, indices = load_like_the_simulator(client, robot)
    perm = pybullet_order(indices)
    rng = np.random.default_rng(SEED)
    lo = np.where(np.isfinite(model.lower_limit), model.lower_limit, -np.pi)
    hi = np.where(np.isfinite(model.upper_limit), model.upper_limit, np.pi)
    for _ in range(N_STATES):
        q, qd, qdd = rng.uniform(lo, hi), rng.normal(size=model.nv), rng.normal(size=model.nv)
        tau_pb = pb.calculateInverseDynamics(body, q[perm].tolist(), qd[perm].tolist(), qdd[perm].tolist(),
                                             physicsClientId=client)
        tau_model = model.inverse_dynamics(q, qd, qdd)[perm]
        err = float(np.max(np.abs(np.asarray(tau_pb) - tau_model)))
        assert err <= PYBULLET_TOL, f"{robot}: pybullet rnea differs by {err:.3e} at q={q}"


# Start poses where mid-range would fall over within the second: the iiwa near upright is unstable
# (its elbow falls by > 2 rad in 1 s and hits the joint limit); with the shoulder horizontal and the
# forearm hanging it moves by about 0.4 rad.
START_POSITION = {"iiwa7": (0.0, 1.57, 0.29, -1.4, -0.85, 1.6, -2.15)}


def initial_state(model: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """A start well inside the limits (mid-range, small velocity) that stays inside them for 1 s."""
    qd0 = 0.1 * np.cos(np.arange(model.nv))
    if model.name in START_POSITION:
        return np.array(START_POSITION[model.name]), qd0
    lo = np.where(np.isfinite(model.lower_limit), model.lower_limit, -np.pi)
    hi = np.where(np.isfinite(model.upper_limit), model.upper_limit, np.pi)
    offset = np.minimum(START_OFFSET, 0.1 * (hi - lo))
    mid = 0.5 * (lo + hi) + offset * np.sin(np.arange(model.nv) + 1.0)
    return mid, qd0


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_free_simulation_under_constant_torque_matches_forward_dynamics(client: int, robot: str) -> None:
    """1 s in pybullet at 1 kHz == semi-implicit Euler on forward_dynamics.

    The constant torque g(q0) + M(q0) a0 (a0 = +-0.4 rad/s^2 or m/s^2) starts the robot with a moderate
    acceleration, so that it moves visibly but stays inside its joint limits for the whole second.
    """
    model = RobotModel.from_robot(robot)
    body, indices = load_like_the_simulator(client, robot)
    q, qd = initial_state(model)
    a0 = START_ACCELERATION * np.where(np.arange(model.nv) % 2 == 0, 1.0, -1.0)
    tau = model.gravity(q) + model.inertia(q) @ a0
    for j, idx in enumerate(indices):
        pb.resetJointState(body, idx, float(q[j]), float(qd[j]), physicsClientId=client)
    pb.setTimeStep(DT, physicsClientId=client)
    qm, qdm = q.copy(), qd.copy()
    for _ in range(SIM_STEPS):
        pb.setJointMotorControlArray(body, indices, pb.TORQUE_CONTROL, forces=tau.tolist(), physicsClientId=client)
        pb.stepSimulation(physicsClientId=client)
        qdm = qdm + DT * model.forward_dynamics(qm, qdm, tau)
        qm = qm + DT * qdm
    states = pb.getJointStates(body, indices, physicsClientId=client)
    q_pb = np.array([s[0] for s in states])
    qd_pb = np.array([s[1] for s in states])
    assert np.all(qm > model.lower_limit) and np.all(qm < model.upper_limit), "motion left the joint limits"
    assert float(np.max(np.abs(qm - q))) > 1e-2, "the robot hardly moved: the comparison would prove nothing"
    err_q, err_qd = float(np.max(np.abs(q_pb - qm))), float(np.max(np.abs(qd_pb - qdm)))
    print(f"{robot}: 1 s at 1 kHz, max |q_pybullet - q_model| = {err_q:.2e}, |qd| = {err_qd:.2e}")
    assert err_q <= PYBULLET_TOL and err_qd <= PYBULLET_TOL, f"{robot}: |dq| = {err_q:.3e}, |dqd| = {err_qd:.3e}"
