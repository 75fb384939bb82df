"""Bag-backed test of config/scenarios/planar_3r_fault_accommodation.yaml: after a total actuator fault of joint2
(locked from 1 s), the controller takes the joint out of the Jacobian (002 §20, fault accommodation) and the
redundant planar_3r keeps its tip circle with joint1 and joint3; without the reconfiguration it lags.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control import kinematics as kin
from rc2_control.laws.kinematic import cubic_timing
from rc2_control.model import RobotModel

pytestmark = pytest.mark.integration

CENTER, RADIUS, DURATION = np.array([0.20899461, 1.06114388]), 0.15, 4.0  # the scenario's circle
FAULT_S, ISOLATED_S = 1.0, 1.05
SETTLE_S = 0.25  # five time constants 1/K after the isolation
# Accommodated: the 1 kHz Euler lag of K = 20 (measured through the nodes: 1.0e-5 m before the fault, 2.9e-3 m
# during the 50 ms isolation delay, 2.3e-5 m after); the plain law loses the locked joint's share of the task
# (measured 3.5e-2 m in the pure loop of tests/unit/test_fault_accommodation.py).
TRACK_TOL = 1e-3  # [m]
LAG_FACTOR = 10.0
RUN_S = 2.5  # [sim s]: the fault, the isolation and 1.2 s of the reconfigured task (the circle runs 4 s)


def _tip_error(res, model: RobotModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    js = res.bag.joint_states()
    err = np.zeros(js.t.size)
    for k, (t, q) in enumerate(zip(js.t, js.position)):
        s, _ = cubic_timing(float(t), DURATION)
        ang = 2 * math.pi * s
        x_d = CENTER + RADIUS * np.array([math.cos(ang), math.sin(ang)])
        err[k] = np.linalg.norm(kin.planar_pose(model, q)[:2] - x_d)
    return js.t, js.position, err


def test_locked_joint_is_taken_out_and_the_task_goes_on(run_scenario) -> None:
    model = RobotModel.from_robot("planar_3r")
    res = run_scenario("planar_3r_fault_accommodation", duration=RUN_S)
    assert res.returncode == 0, res.stdout
    t, Q, err = _tip_error(res, model)
    assert t.size >= 2400
    after = t > ISOLATED_S + SETTLE_S
    locked = t > FAULT_S + 1e-3
    assert np.ptp(Q[locked, 1]) == 0.0  # joint2 does not move once its actuator has failed
    assert np.ptp(Q[after, 0]) > 0.1 and np.ptp(Q[after, 2]) > 0.3  # joint1 and joint3 do the task
    assert err[t < FAULT_S].max() < TRACK_TOL
    assert err[after].max() < TRACK_TOL
    # the same run without the reconfiguration (faulty_joint -1: the law is kinematic_cartesian)
    plain = run_scenario("planar_3r_fault_accommodation", duration=RUN_S,
                         overrides={"controller.gains.faulty_joint": -1})
    assert plain.returncode == 0, plain.stdout
    t_p, _, err_p = _tip_error(plain, model)
    assert err_p[t_p > ISOLATED_S + SETTLE_S].max() > LAG_FACTOR * err[after].max()
