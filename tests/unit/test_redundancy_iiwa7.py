"""Redundancy resolution on the 7-DOF iiwa7 with a 6-D pose task first (002 §2.4-§2.6, 003 §3.7).

Oracles: the task equations themselves (J q̇ = v to round-off), the objective's own gradient
(a null-space step never increases the posture / joint-range objective to first order), and the
joint velocity bounds (SNS).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from rc2_control import redundancy as red
from rc2_control.ik import clik_pose_step, pose_task
from rc2_control.model import RobotModel

PRIORITY_TOL = 1e-9  # the figure; round-off of two SVDs of O(1) 6x7 / 3x7 matrices is ~1e-14
Q0 = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1])
ELBOW = "lbr_iiwa_link_4"


@pytest.fixture(scope="module")
def iiwa() -> RobotModel:
    return RobotModel.from_robot("iiwa7")


def test_pose_task_is_unaffected_by_the_second_task(iiwa: RobotModel) -> None:
    rng = np.random.default_rng(16)
    for _ in range(20):
        q = rng.uniform(iiwa.lower_limit, iiwa.upper_limit) * 0.8
        T_d = iiwa.fk(q + rng.normal(scale=0.05, size=7))
        J1, v1, _e = pose_task(iiwa, q, T_d, rng.normal(size=6), 5.0, 5.0)
        J2 = iiwa.jacobian(q, ELBOW)[:3]
        r2 = rng.normal(size=3)
        qd = red.task_priority([J1, J2], [v1, r2])
        assert np.linalg.norm(J1 @ qd - v1) < PRIORITY_TOL * max(1.0, float(np.linalg.norm(v1)))
        only_first = np.linalg.pinv(J1) @ v1
        # the second task uses the one free direction: never worse than ignoring it
        assert np.linalg.norm(J2 @ qd - r2) <= np.linalg.norm(J2 @ only_first - r2) + 1e-12


DT = 2e-3  # Euler integration step of the kinematic loop [s]
GAIN = 20.0  # CLIK gains kp = ko [1/s]; K dt = 0.04 keeps the discrete loop well damped
POSE_HOLD = 1e-4  # pose drift under a null-space motion of ~1 rad/s: O(dt |q̇|²)/K ~ 1e-4 [m or rad]


def test_null_space_posture_reduces_the_posture_error_and_holds_the_pose(iiwa: RobotModel) -> None:
    q = Q0.copy()
    T_d = iiwa.fk(q)
    q_rest = Q0 + np.array([0.8, 0.0, -0.8, 0.0, 0.5, 0.0, 0.0])  # not reachable with the same pose
    dist = [float(np.linalg.norm(q - q_rest))]
    for _ in range(1000):  # 2 s
        qd, err = clik_pose_step(iiwa, q, T_d, np.zeros(6), GAIN, GAIN, qd0=-2.0 * (q - q_rest))
        q = q + DT * qd
        assert np.linalg.norm(err) < POSE_HOLD
        dist.append(float(np.linalg.norm(q - q_rest)))
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(dist))  # non-increasing
    assert dist[-1] < dist[0] - 0.1  # and it moved along the self-motion


def test_reduced_gradient_lowers_the_joint_range_objective_with_the_pose_exact(iiwa: RobotModel) -> None:
    q = np.array([0.2, 1.5, 2.2, -1.6, 2.4, 1.0, -2.0])  # several joints near their limits
    T_d = iiwa.fk(q)
    H0, _g = red.joint_range_objective(q, iiwa.lower_limit, iiwa.upper_limit)
    H_prev = H0
    for _ in range(500):  # 1 s
        J, v, _err = pose_task(iiwa, q, T_d, np.zeros(6), GAIN, GAIN)
        H, grad = red.joint_range_objective(q, iiwa.lower_limit, iiwa.upper_limit)
        qd = red.reduced_gradient(J, v, -50.0 * grad)  # climb −H
        assert np.linalg.norm(J @ qd - v) < PRIORITY_TOL * max(1.0, float(np.linalg.norm(qd)))
        q = q + DT * qd
        assert H <= H_prev + 1e-12
        H_prev = H
    assert H_prev < 0.9 * H0
    assert np.linalg.norm(iiwa.fk(q)[:3, 3] - T_d[:3, 3]) < POSE_HOLD


def test_sns_meets_the_velocity_limits_and_scales_the_pose_task_only_when_needed(iiwa: RobotModel) -> None:
    rng = np.random.default_rng(5)
    vmax = 0.5 * np.ones(7)  # [rad/s], much lower than the URDF's 10 rad/s so that it binds
    scaled = 0
    for _ in range(30):
        q = rng.uniform(iiwa.lower_limit, iiwa.upper_limit) * 0.7
        J = iiwa.jacobian(q)
        x_dot = rng.normal(size=6) * rng.choice([0.05, 1.0])
        lo, hi = red.velocity_bounds(q, iiwa.lower_limit, iiwa.upper_limit, vmax, DT)
        res = red.sns_velocity(J, x_dot, lo, hi)
        assert np.all(res.command >= lo - red.BOUND_TOL) and np.all(res.command <= hi + red.BOUND_TOL)
        assert 0.0 <= res.scale <= 1.0
        # the task direction is kept: J q̇ = s ẋ
        assert np.linalg.norm(J @ res.command - res.scale * x_dot) < 1e-8 * max(1.0, float(np.linalg.norm(x_dot)))
        plain = np.linalg.pinv(J) @ x_dot
        if np.all(np.abs(plain) <= vmax):
            assert res.scale == 1.0
        scaled += res.scale < 1.0
    assert scaled > 0  # the draw includes infeasible tasks
