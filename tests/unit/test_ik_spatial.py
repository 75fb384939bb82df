"""Inverse kinematics and 6-D CLIK on iiwa7 (003 ch. 3 §3.7; 002 eq. (11)).

Oracles: forward kinematics of the returned q (a solution is checked against the pose, not against
the solver's own error), the joint limits of the URDF, and closed-form error dynamics of CLIK
(e_O(t) = e_O(0) e^{−K t} for the angle-axis and Euler errors, tan(ϑ/4) = tan(ϑ_0/4) e^{−K t/2}
for the quaternion error), integrated with RK4 so that the integration error is negligible.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control import orientation as ori
from rc2_control.ik import POSE_TOL, LevenbergMarquardtIK, clik_pose_step
from rc2_control.model import RobotModel

N_POSES = 200
SUCCESS_RATE = 0.99  # the acceptance figure
LIMIT_SLACK = 0.0  # limits are enforced by projection: not even round-off outside
# Position [m] and angle [rad] of FK(q_solution) against the target: POSE_TOL on |e| bounds both.
CHECK_TOL = 1.01 * POSE_TOL


@pytest.fixture(scope="module")
def iiwa() -> RobotModel:
    return RobotModel.from_robot("iiwa7")


def reachable_poses(model: RobotModel, n: int, seed: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Poses from FK of random configurations inside the limits (reachable by construction)."""
    rng = np.random.default_rng(seed)
    qs = rng.uniform(model.lower_limit, model.upper_limit, size=(n, model.nv))
    return qs, [model.fk(q) for q in qs]


def test_lm_solves_200_random_reachable_poses_inside_the_limits(iiwa: RobotModel) -> None:
    _qs, poses = reachable_poses(iiwa, N_POSES, seed=2016)
    ik = LevenbergMarquardtIK(iiwa, seed=1)
    successes = 0
    for T_d in poses:
        sol = ik.solve(T_d)
        assert np.all(sol.q >= iiwa.lower_limit - LIMIT_SLACK) and np.all(sol.q <= iiwa.upper_limit + LIMIT_SLACK)
        if sol.success:
            T = iiwa.fk(sol.q)
            assert np.linalg.norm(T[:3, 3] - T_d[:3, 3]) < CHECK_TOL
            assert ori.axis_angle(T_d[:3, :3] @ T[:3, :3].T)[1] < CHECK_TOL
            successes += 1
    assert successes >= SUCCESS_RATE * N_POSES


def test_lm_is_reproducible_with_a_seed(iiwa: RobotModel) -> None:
    _qs, poses = reachable_poses(iiwa, 5, seed=7)
    a = [LevenbergMarquardtIK(iiwa, seed=3).solve(T).q for T in poses]
    b = [LevenbergMarquardtIK(iiwa, seed=3).solve(T).q for T in poses]
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_lm_keeps_a_start_outside_the_limits_inside_and_reports_an_unreachable_pose(iiwa: RobotModel) -> None:
    T_far = np.eye(4)
    T_far[:3, 3] = [3.0, 0.0, 0.5]  # iiwa7 reaches ~1.3 m from its base
    ik = LevenbergMarquardtIK(iiwa, seed=0, max_restarts=2)
    sol = ik.solve(T_far, q0=np.full(7, 4.0))  # every joint beyond its upper limit
    assert not sol.success and sol.error > 1.0
    assert np.all(sol.q >= iiwa.lower_limit) and np.all(sol.q <= iiwa.upper_limit)


def _rk4(f, q: np.ndarray, dt: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    k1 = f(q)
    k2 = f(q + 0.5 * dt * k1)
    k3 = f(q + 0.5 * dt * k2)
    k4 = f(q + dt * k3)
    return np.asarray(q + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))


Q0 = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1])
Q1 = np.array([0.4, 0.3, 0.1, -1.5, -0.1, 1.1, 0.5])  # target: FK(Q1), error angle ~0.6 rad from FK(Q0)
K = 8.0  # [1/s]
DT = 2e-3  # RK4 with step 2 ms on a ~1/8 s time constant: local error O((K dt)^5) ~ 1e-11
STEPS = 250  # 0.5 s = 4 time constants
RATE_TOL = 1e-6  # relative to the initial error; far above the RK4 error, far below any wrong rate


@pytest.mark.parametrize("kind", ["axis_angle", "euler_zyz", "euler_rpy"])
def test_clik_orientation_error_decays_exponentially_at_rate_K(iiwa: RobotModel, kind: str) -> None:
    T_d = iiwa.fk(Q1)
    v_d = np.zeros(6)

    def f(q: np.ndarray) -> np.ndarray:
        return clik_pose_step(iiwa, q, T_d, v_d, K, K, kind)[0]  # type: ignore[arg-type]

    q = Q0.copy()
    e0 = clik_pose_step(iiwa, q, T_d, v_d, K, K, kind)[1]  # type: ignore[arg-type]
    assert np.linalg.norm(e0[3:]) > 0.2
    for k in range(1, STEPS + 1):
        q = _rk4(f, q, DT)
        if k % 50 == 0:
            e = clik_pose_step(iiwa, q, T_d, v_d, K, K, kind)[1]  # type: ignore[arg-type]
            predicted = e0 * math.exp(-K * k * DT)
            assert np.linalg.norm(e - predicted) < RATE_TOL * np.linalg.norm(e0)


def test_clik_quaternion_error_angle_follows_tan_quarter_law(iiwa: RobotModel) -> None:
    T_d = iiwa.fk(Q1)
    v_d = np.zeros(6)
    q = Q0.copy()
    theta0 = ori.axis_angle(T_d[:3, :3] @ iiwa.fk(q)[:3, :3].T)[1]
    for k in range(1, STEPS + 1):
        q = _rk4(lambda x: clik_pose_step(iiwa, x, T_d, v_d, K, K, "quaternion")[0], q, DT)
        if k % 50 == 0:
            theta = ori.axis_angle(T_d[:3, :3] @ iiwa.fk(q)[:3, :3].T)[1]
            predicted = 4.0 * math.atan(math.tan(theta0 / 4.0) * math.exp(-K * k * DT / 2.0))
            assert abs(theta - predicted) < RATE_TOL * theta0


def test_ik_error_fast_path_equals_the_rotation_logarithm() -> None:
    from rc2_control.ik import ik_error

    rng = np.random.default_rng(9)
    for scale in (1e-9, 0.5, 1.5, 3.1):  # angles from ~0 to beyond the fast path's ~172° switch
        for _ in range(50):
            A = ori.transform(ori.rotation_from_vector(rng.normal(size=3) * scale), rng.normal(size=3))
            B = ori.transform(np.eye(3), rng.normal(size=3))
            expected = np.concatenate([A[:3, 3] - B[:3, 3], ori.rotation_vector(A[:3, :3])])
            assert np.allclose(ik_error(A, B), expected, atol=1e-9)  # near π the axis is known to ~1e-9


def test_lm_solves_scara_poses_with_its_prismatic_joint_inside_the_stroke() -> None:
    # 4 DOF: a FK pose fixes x, y, z and the yaw; the other two orientation rows are identically zero
    # in J (the damping handles the rank deficiency), the error there is zero by construction
    scara = RobotModel.from_robot("scara")
    _qs, poses = reachable_poses(scara, 50, seed=4)
    ik = LevenbergMarquardtIK(scara, seed=2)
    sols = [ik.solve(T) for T in poses]
    assert sum(s.success for s in sols) >= SUCCESS_RATE * len(sols)
    for s, T_d in zip(sols, poses, strict=True):
        assert np.all(s.q >= scara.lower_limit) and np.all(s.q <= scara.upper_limit)
        if s.success:
            assert np.linalg.norm(scara.fk(s.q)[:3, 3] - T_d[:3, 3]) < CHECK_TOL


def test_decoupled_srs_solution_recovers_the_configuration_and_only_valid_ones(iiwa: RobotModel) -> None:
    from rc2_control.ik import SphericalWristIK

    ik = SphericalWristIK(iiwa)
    qs, poses = reachable_poses(iiwa, N_POSES, seed=33)
    for q, T_d in zip(qs, poses, strict=True):
        sols = ik.solve_all(T_d, float(q[2]), q_ref=q)  # joint 3 = the redundancy parameter
        assert sols and np.linalg.norm(sols[0] - q) < 1e-6  # the original is one of the (up to 8) solutions
        assert len(sols) <= 8
        for s in sols:
            assert np.all(s >= iiwa.lower_limit) and np.all(s <= iiwa.upper_limit)
            assert np.linalg.norm(iiwa.fk(s)[:3, 3] - T_d[:3, 3]) < CHECK_TOL
    far = np.eye(4)
    far[:3, 3] = [2.0, 0.0, 0.4]
    assert ik.solve_all(far, 0.0) == []  # out of reach: no elbow angle


def test_decoupled_solution_refuses_arms_it_does_not_fit(iiwa: RobotModel) -> None:
    from rc2_control.ik import SphericalWristIK

    with pytest.raises(ValueError, match="7-joint"):
        SphericalWristIK(RobotModel.from_robot("scara"))
    # link 5's origin in place of link 6's: not where the wrist axes meet (it moves with q6 in the tool frame)
    frames = [f"lbr_iiwa_link_{k}" for k in (1, 2, 3, 4, 5, 5, 7)]
    with pytest.raises(ValueError, match="not S-R-S"):
        SphericalWristIK(iiwa, frames)


def test_fk_jacobian_is_fk_and_jacobian_from_one_pass_and_not_aliased(iiwa: RobotModel) -> None:
    qa, qb = Q0, Q1
    Ta, Ja = iiwa.fk_jacobian(qa)
    Ta_copy, Ja_copy = Ta.copy(), Ja.copy()
    Tb, Jb = iiwa.fk_jacobian(qb, "lbr_iiwa_link_4")
    assert np.array_equal(Ta, Ta_copy) and np.array_equal(Ja, Ja_copy)  # a later call does not overwrite
    assert np.array_equal(Ta, iiwa.fk(qa)) and np.array_equal(Ja, iiwa.jacobian(qa))
    assert np.array_equal(Tb, iiwa.fk(qb, "lbr_iiwa_link_4"))
    assert np.array_equal(Jb, iiwa.jacobian(qb, "lbr_iiwa_link_4"))
