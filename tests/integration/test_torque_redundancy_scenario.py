"""Bag-backed test of config/scenarios/planar_3r_torque_redundancy.yaml: the torque-level LQ law of 002 §3
(eqs. (21)-(25)) on the redundant planar_3r through the real controller and simulator nodes.
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.model import RobotModel

pytestmark = pytest.mark.integration

CENTER, RADIUS, PERIOD = np.array([0.15899461, 0.0, 1.06114388]), 0.2, 2.0  # the scenario's circle
# The law linearises the task exactly (e'' + Kd e' + Kp e = 0) up to the 1 kHz hold of the command and the
# decaying start transient: measured 1.0e-3 m through the nodes after 0.6 s.
CIRCLE_TOL = 2e-3  # [m]
QD_BOUND = 5.0  # [rad/s]: the null-space damping keeps the self-motion small (measured 2.3 rad/s)


def test_torque_lq_tracks_the_circle_with_bounded_self_motion(run_scenario) -> None:
    res = run_scenario("planar_3r_torque_redundancy")
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states()
    assert js.t.size >= 2400  # 2.5 s at 1 kHz
    model = RobotModel.from_robot("planar_3r")
    sel = js.t > 0.6  # the circle starts at t = 0 with a velocity step: ~6 time constants of Kd = 20
    p = np.array([model.fk(q)[:3, 3] for q in js.position[sel]])
    w = 2 * np.pi / PERIOD
    tt = js.t[sel]
    p_des = CENTER + RADIUS * np.column_stack([np.cos(w * tt), np.zeros_like(tt), np.sin(w * tt)])
    assert np.linalg.norm(p - p_des, axis=1).max() < CIRCLE_TOL
    assert np.ptp(p[:, 0]) > 0.3  # it really went round
    assert np.abs(js.velocity).max() < QD_BOUND
    assert np.all(np.abs(js.effort) < model.effort_limit)  # never at the URDF clamp
