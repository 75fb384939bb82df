"""Fault accommodation (002 §20): after a total fault of one velocity-commanded joint of planar_3r (the joint
locks), ``kinematic_fault_tolerant`` drops it from the Jacobian and the redundant arm keeps its tip circle
with the two others; the plain law, which still counts on the locked joint, lags behind.
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control import kinematics as kin
from rc2_control.laws import LAWS, Reference, make_law
from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.faults import ActuatorFault
from rc2_sim.physics import Simulation

DT = 1e-3
Q0 = np.array([0.3, 1.0, 0.8])
FAULT_S = 1.0  # the actuator of joint 2 (index 1) stops delivering at 1 s ...
ISOLATED_S = 1.05  # ... and the residual isolates it 50 ms later
DURATION_S = 4.0
# With the healthy joints only, J_r (2 x 2) stays invertible on this circle: once the 50 ms isolation delay
# has been recovered the accommodated law tracks as well as the healthy arm (measured 2.3e-5 m for both, the
# 1 kHz Euler lag of K = 20); the plain law loses the locked joint's share (measured 3.5e-2 m).
TRACK_TOL = 1e-3  # [m]
LAG_FACTOR = 10.0


def _run(law_name: str, fault: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    model = RobotModel.from_robot("planar_3r")
    x0 = kin.planar_pose(model, Q0)[:2]
    common = dict(path="circle", center=(float(x0[0]) - 0.15, float(x0[1])), radius=0.15, duration=DURATION_S,
                  turns=1.0, phase=0.0, kp=(20.0,), inverse="inverse")
    extra = dict(faulty_joint=1, isolation_time_s=ISOLATED_S) if law_name == "kinematic_fault_tolerant" else {}
    law = make_law(law_name, model, LAWS[law_name].Gains(**common, **extra))
    ref = Reference(3)
    n = round(DURATION_S / DT)
    T, E, Q = np.zeros(n), np.zeros(n), np.zeros((n, 3))
    with Simulation(load_robot_spec("planar_3r").urdf_path, dt=DT, command_mode="velocity",
                    initial_position=tuple(Q0)) as sim:
        if fault:
            sim.add_fault(ActuatorFault(1, "total", FAULT_S))
        for k in range(n):
            u = law.step(sim.t, sim.q, sim.qd, ref)
            T[k], E[k], Q[k] = sim.t, float(np.linalg.norm(law.error)), sim.q
            sim.step(u)
    return T, E, Q


def test_locked_joint_is_dropped_and_the_redundant_arm_keeps_its_task() -> None:
    T, E_acc, Q_acc = _run("kinematic_fault_tolerant", fault=True)
    _, E_plain, _ = _run("kinematic_cartesian", fault=True)
    _, E_healthy, _ = _run("kinematic_cartesian", fault=False)
    after = T > ISOLATED_S + 0.25  # five time constants 1/K after the isolation
    assert np.ptp(Q_acc[T > FAULT_S, 1]) == 0.0  # joint 2 really is locked
    assert np.ptp(Q_acc[after, 0]) > 0.3 and np.ptp(Q_acc[after, 2]) > 0.3  # the others do the task
    assert E_acc[after].max() < TRACK_TOL
    assert E_acc[after].max() < 2.0 * E_healthy[after].max() + 1e-4  # as good as the healthy arm
    assert E_plain[after].max() > LAG_FACTOR * E_acc[after].max()


def test_accommodate_refuses_an_unknown_joint() -> None:
    model = RobotModel.from_robot("planar_3r")
    law = make_law("kinematic_fault_tolerant", model)
    with pytest.raises(ValueError, match="out of range"):
        law.accommodate(3)
    with pytest.raises(ValueError, match="faulty_joint"):
        make_law("kinematic_fault_tolerant", model, LAWS["kinematic_fault_tolerant"].Gains(faulty_joint=5))


def _run_torque(faulty_joint: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """planar_3r in a horizontal plane (no gravity), torque mode, a tip circle; joint3's actuator fails."""
    from rc2_control.trajectory import circle_reference

    model = RobotModel.from_robot("planar_3r").with_gravity((0.0, 0.0, 0.0))
    x0 = model.fk(Q0)[:3, 3]
    center = x0 - np.array([0.15, 0.0, 0.0])
    gains = LAWS["torque_fault_tolerant"].Gains(kp=(100.0,), kd=(20.0,), kd_null=5.0, faulty_joint=faulty_joint,
                                                 isolation_time_s=T_ISOLATED)
    law = make_law("torque_fault_tolerant", model, gains)
    ref = Reference(3)
    ref.x = np.zeros(3)
    n = round(T_RUN / DT)
    T, E, Q, U = np.zeros(n), np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3))
    with Simulation(load_robot_spec("planar_3r").urdf_path, dt=DT, gravity=(0.0, 0.0, 0.0),
                    initial_position=tuple(Q0)) as sim:
        sim.add_fault(ActuatorFault(2, "total", T_FAULT))
        for k in range(n):
            circle_reference(sim.t, center, 0.15, 2.0, "xz", ref.x, ref.xd, ref.xdd)
            u = law.step(sim.t, sim.q, sim.qd, ref)
            T[k], Q[k], U[k] = sim.t, sim.q, u
            E[k] = float(np.linalg.norm(model.fk(sim.q)[:3, 3] - ref.x))
            sim.step(u)
    return T, E, Q, U


T_FAULT, T_ISOLATED, T_RUN = 0.5, 0.55, 1.5
# After the isolation the task torque is exact through the floating joint (A_r square): the error left is the
# decaying start transient of the circle (a velocity step at t = 0, 1.7e-2 m) and of the 50 ms without
# accommodation: measured 3.9e-4 m from 0.3 s after the isolation; torque_lq, which still counts on joint3's
# torque, loses its share of the task (measured 0.13 m).
FLOAT_TOL = 2e-3  # [m]


def test_floating_joint_gets_no_torque_and_the_task_goes_on() -> None:
    T, E_acc, Q, U = _run_torque(faulty_joint=2)
    _, E_plain, _, _ = _run_torque(faulty_joint=-1)
    after = T > T_ISOLATED + 0.3  # the 50 ms of wrong torque decays with K_d = 20 (~6 time constants)
    assert np.all(U[T >= T_ISOLATED, 2] == 0.0)  # the law no longer commands the failed actuator
    assert np.ptp(Q[after, 2]) > 0.05  # joint3 floats (it is moved by the dynamics, not locked)
    assert E_acc[after].max() < FLOAT_TOL, E_acc[after].max()
    assert E_plain[after].max() > LAG_FACTOR * E_acc[after].max(), (E_plain[after].max(), E_acc[after].max())
