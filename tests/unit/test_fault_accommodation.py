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
