"""Redundancy resolution (rc2_control.redundancy): closed forms and the properties each method promises.

References: 002 §2 (eqs. (8)-(20)), §21.0.2-3, §22.1-22.2.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from rc2_control import redundancy as rd
from rc2_control.kinematics import planar_dh

EXACT = 1e-9  # identities that hold up to round-off of a few 3x3 SVDs / solves
GRAD_TOL = 1e-6  # central differences with h = 1e-6 on O(1) functions: error ~ h² + eps/h ~ 1e-10, margin 1e4
LENGTHS = (0.5, 0.5, 0.5)  # planar_3r link lengths [m] (config/robots/planar_3r.urdf)
ARM = planar_dh(LENGTHS)


def tip_jacobian(q: np.ndarray) -> np.ndarray:
    """2x3 position Jacobian of the planar 3R tip (course plane)."""
    return ARM.jacobian(q)[:2]


def random_jacobians(rng: np.random.Generator, count: int, m: int = 2, n: int = 3) -> list[np.ndarray]:
    return [rng.normal(size=(m, n)) for _ in range(count)]


# --- generalized inverses ---------------------------------------------------------------------------


@pytest.mark.parametrize("shape", [(2, 3), (3, 3), (1, 4), (4, 2)])
def test_pinv_penrose_conditions(shape: tuple[int, int]) -> None:
    """002 §22.1: J J# J = J, J# J J# = J#, J J# and J# J symmetric; also for a rank-deficient J."""
    rng = np.random.default_rng(1)
    for J in (rng.normal(size=shape), np.outer(rng.normal(size=shape[0]), rng.normal(size=shape[1]))):
        Jp = rd.pinv(J)
        assert np.allclose(J @ Jp @ J, J, atol=EXACT)
        assert np.allclose(Jp @ J @ Jp, Jp, atol=EXACT)
        assert np.allclose((J @ Jp).T, J @ Jp, atol=EXACT)
        assert np.allclose((Jp @ J).T, Jp @ J, atol=EXACT)


def test_pinv_full_rank_closed_form() -> None:
    """002 eq. (9): J# = J^T (J J^T)^{-1} for full row rank."""
    J = tip_jacobian(np.array([0.3, 0.7, -0.4]))
    assert np.allclose(rd.pinv(J), J.T @ np.linalg.inv(J @ J.T), atol=EXACT)


def test_pinv_rank_tolerance_bounded_at_singularity() -> None:
    """At the stretched configuration the 3R tip Jacobian has rank 1; J# stays bounded there."""
    J = tip_jacobian(np.zeros(3))
    assert rd.rank(J) == 1
    assert np.abs(rd.pinv(J)).max() < 10.0  # the truncated inverse: only 1/sigma_1 ~ 1/1.9 enters


def test_weighted_pinv_closed_form_and_minimum_weighted_norm() -> None:
    """002 eq. (10) and §22.2; q̇ = J_W# ṙ has the smallest q̇^T W q̇ among all solutions of J q̇ = ṙ."""
    rng = np.random.default_rng(2)
    J = tip_jacobian(np.array([0.2, 0.9, 0.5]))
    A = rng.normal(size=(3, 3))
    W = A @ A.T + 3 * np.eye(3)
    Jw = rd.weighted_pinv(J, W)
    Wi = np.linalg.inv(W)
    assert np.allclose(Jw, Wi @ J.T @ np.linalg.inv(J @ Wi @ J.T), atol=EXACT)
    assert np.allclose(J @ Jw @ J, J, atol=EXACT)
    assert np.allclose(Jw @ J @ Jw, Jw, atol=EXACT)
    r = np.array([0.3, -0.2])
    qd = Jw @ r
    null = rd.null_space_projector(J)
    for _ in range(50):
        other = qd + null @ rng.normal(size=3)  # another exact solution
        assert np.allclose(J @ other, r, atol=EXACT)
        assert qd @ W @ qd <= other @ W @ other + EXACT


def test_dls_closed_form_and_least_squares_property() -> None:
    """002 eq. (11): J_DLS = J^T (J J^T + mu² I)^{-1}; it minimises ||J q̇ − ṙ||² + mu² ||q̇||², whose normal
    equations give q̇ = (J^T J + mu² I)^{-1} J^T ṙ (the same matrix)."""
    J = tip_jacobian(np.array([0.1, 0.05, 0.02]))  # near the stretched singularity
    mu = 0.1
    r = np.array([0.0, 1.0])
    qd = rd.dls_pinv(J, mu) @ r
    assert np.allclose(qd, np.linalg.solve(J.T @ J + mu**2 * np.eye(3), J.T @ r), atol=EXACT)
    assert np.linalg.norm(qd) < np.linalg.norm(rd.pinv(J) @ r)  # damping bounds the velocity
    assert np.linalg.norm(J @ qd - r) > 1e-3  # ... at the price of a task error (002 §2.3.3)


def test_adaptive_damping_zero_far_grows_near_singularity() -> None:
    far = tip_jacobian(np.array([0.3, 1.2, 0.8]))
    near = tip_jacobian(np.array([0.3, 0.01, 0.01]))
    assert rd.adaptive_damping(far, epsilon=0.05, mu_max=0.1) == 0.0
    assert np.allclose(rd.adaptive_dls_pinv(far), rd.pinv(far), atol=EXACT)
    mu = rd.adaptive_damping(near, epsilon=0.05, mu_max=0.1)
    s_min = np.linalg.svd(near, compute_uv=False)[-1]
    assert mu == pytest.approx(0.1 * math.sqrt(1 - (s_min / 0.05) ** 2), rel=1e-12)
    assert mu > 0.05


# --- null-space methods -------------------------------------------------------------------------------


def test_null_space_motion_does_not_move_the_task() -> None:
    """002 eq. (12): J (I − J# J) q̇_0 = 0 for any q̇_0; the projector is idempotent and symmetric."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-2, 2, 3)
        J = tip_jacobian(q)
        P = rd.null_space_projector(J)
        assert np.allclose(J @ P, 0.0, atol=EXACT)
        assert np.allclose(P @ P, P, atol=EXACT)
        r = rng.normal(size=2)
        qd = rd.projected_gradient(J, r, rng.normal(size=3))
        assert np.allclose(J @ qd, r, atol=EXACT)


def test_projected_gradient_minimises_distance_from_preferred_velocity() -> None:
    """002 eqs. (13)-(14), (22)-(25): the solution is the closest to q̇_0 (W-norm) among the exact ones."""
    rng = np.random.default_rng(4)
    J = tip_jacobian(np.array([0.4, -0.8, 1.1]))
    W = np.diag([1.0, 2.0, 5.0])
    r, q0 = np.array([0.1, 0.2]), np.array([1.0, -1.0, 0.5])
    qd = rd.projected_gradient(J, r, q0, W=W)
    assert np.allclose(J @ qd, r, atol=EXACT)
    P = np.eye(3) - rd.weighted_pinv(J, W) @ J
    for _ in range(50):
        other = qd + P @ rng.normal(size=3)
        assert (qd - q0) @ W @ (qd - q0) <= (other - q0) @ W @ (other - q0) + EXACT


def test_joint_range_objective_gradient_and_descent() -> None:
    """002 §2.4.1 H_range; q̇_0 = −k ∇H lowers H without moving the tip (self-motion, first order)."""
    lo, hi = np.array([-1.0, -2.0, -0.5]), np.array([1.0, 2.0, 1.5])
    q = np.array([0.6, 1.5, 1.2])
    H, g = rd.joint_range_objective(q, lo, hi)
    assert H == pytest.approx(((0.6 / 2) ** 2 + (1.5 / 4) ** 2 + (0.7 / 2) ** 2) / 6, rel=1e-12)
    assert np.allclose(g, rd.numerical_gradient(lambda x: rd.joint_range_objective(x, lo, hi)[0], q), atol=GRAD_TOL)
    tip0 = ARM.position(q)[:2]
    dt = 1e-3
    for _ in range(2000):
        J = tip_jacobian(q)
        q = q + dt * rd.projected_gradient(J, np.zeros(2), -200.0 * rd.joint_range_objective(q, lo, hi)[1])
    H_end, g_end = rd.joint_range_objective(q, lo, hi)
    assert H_end < 0.9 * H
    # 002 §2.4.1 necessary condition of constrained optimality: (I − J# J) ∇H = 0 at the end
    assert np.linalg.norm(rd.null_space_projector(tip_jacobian(q)) @ g_end) < 1e-3 * np.linalg.norm(g)
    assert np.linalg.norm(ARM.position(q)[:2] - tip0) < 1e-3  # Euler drift of a pure self-motion, 2 s


def test_manipulability_objective_matches_closed_form_2r() -> None:
    """For the 2R arm sqrt(det(J J^T)) = l1 l2 |sin q2| (003 (3.56) case); gradient (0, l1 l2 cos q2)."""
    arm = planar_dh((1.0, 0.6))
    q = np.array([0.3, 0.9])
    H, g = rd.manipulability_objective(lambda x: arm.jacobian(x)[:2], q)
    assert H == pytest.approx(0.6 * math.sin(0.9), rel=1e-10)
    assert np.allclose(g, [0.0, 0.6 * math.cos(0.9)], atol=GRAD_TOL)


def test_obstacle_distance_objective_and_segment_distance() -> None:
    """003 (S3.7)-(S3.8): distance of a point from a segment; 002 §2.4.1 obstacle objective."""
    d, c = rd.point_segment_distance(np.array([0.5, 1.0]), np.array([0.0, 0.0]), np.array([1.0, 0.0]))
    assert d == pytest.approx(1.0) and np.allclose(c, [0.5, 0.0])
    d, c = rd.point_segment_distance(np.array([2.0, 1.0]), np.array([0.0, 0.0]), np.array([1.0, 0.0]))
    assert d == pytest.approx(math.sqrt(2.0)) and np.allclose(c, [1.0, 0.0])  # clipped at s = 1
    obstacle = np.array([0.9, 0.3])

    def points(q: np.ndarray) -> np.ndarray:
        return np.array([f[:2, 3] for f in ARM.frames(q)])

    q = np.array([0.2, 0.4, -0.3])
    H0, g = rd.obstacle_distance_objective(points, q, obstacle)
    assert rd.obstacle_distance_objective(points, q + 1e-4 * g, obstacle)[0] > H0  # ascent direction
    tip0 = ARM.position(q)[:2]
    for _ in range(300):  # climb H in the null space of the tip task
        q = q + 1e-2 * rd.projected_gradient(tip_jacobian(q), np.zeros(2), 2.0 * rd.obstacle_distance_objective(
            points, q, obstacle)[1])
    assert rd.obstacle_distance_objective(points, q, obstacle)[0] > 1.5 * H0
    assert np.linalg.norm(ARM.position(q)[:2] - tip0) < 1e-2  # Euler drift of the self-motion


def test_reduced_gradient_executes_task_and_matches_minor_choice() -> None:
    """002 eq. (16): J q̇ = ṙ exactly, and q̇_b is the reduced gradient [−(Ja^{-1} Jb)^T I] ∇H."""
    rng = np.random.default_rng(5)
    q = np.array([0.3, 1.0, -0.6])
    J = tip_jacobian(q)
    cols = rd.best_minor(J)
    dets: dict[tuple[int, ...], float] = {c: abs(np.linalg.det(J[:, c])) for c in itertools.combinations(range(3), 2)}
    assert dets[cols] == max(dets.values())
    r, g = rng.normal(size=2), rng.normal(size=3)
    qd = rd.reduced_gradient(J, r, g)
    assert np.allclose(J @ qd, r, atol=EXACT)
    b = next(i for i in range(3) if i not in cols)
    Jab = np.linalg.solve(J[:, cols], J[:, [b]])
    assert qd[b] == pytest.approx(float(-(Jab.T @ g[list(cols)])[0] + g[b]), abs=EXACT)
    with pytest.raises(ValueError, match="rank deficient"):
        rd.best_minor(np.outer([1.0, 2.0], [1.0, 0.0, 1.0]))


def test_acceleration_resolution_and_null_space_damping() -> None:
    """002 eq. (17): J q̈ = r̈ − J̇ q̇; q̈ is the closest to q̈_0. With q̈_0 = −K_D q̇ an initial
    self-motion decays while the tip is held (§2.4.3)."""
    q = np.array([0.3, 1.0, -0.6])
    J = tip_jacobian(q)
    jdq = ARM.jacobian_dot_qd(q, np.array([0.5, -0.2, 0.1]))[:2]
    rdd, q0 = np.array([0.2, -0.1]), np.array([1.0, 2.0, 3.0])
    qdd = rd.acceleration_resolution(J, jdq, rdd, q0)
    assert np.allclose(J @ qdd, rdd - jdq, atol=EXACT)
    assert np.allclose(qdd, rd.projected_gradient(J, rdd - jdq, q0), atol=EXACT)

    def self_motion_speed(kd: float) -> float:
        qq = q.copy()
        qd = rd.null_space_projector(tip_jacobian(qq)) @ np.array([1.0, -1.0, 1.0])
        dt = 2e-3
        for _ in range(500):  # 1 s
            Jq = tip_jacobian(qq)
            a = rd.acceleration_resolution(Jq, ARM.jacobian_dot_qd(qq, qd)[:2], np.zeros(2),
                                           rd.null_space_damping(qd, kd))
            qq, qd = qq + dt * qd, qd + dt * a
        return float(np.linalg.norm(qd))

    undamped, damped = self_motion_speed(0.0), self_motion_speed(5.0)
    assert undamped > 0.3  # without damping the self-motion persists (no task velocity error though)
    assert damped < 0.02 * undamped  # e^{-5 t} at t = 1 s is 0.7 %: below 2 %


# --- task priority ----------------------------------------------------------------------------------------


def link2_angle_jacobian() -> np.ndarray:
    """Task 1 of planar_3r_task_priority: the absolute angle of link 2, q1 + q2."""
    return np.array([[1.0, 1.0, 0.0]])


def test_task_priority_two_equals_recursive() -> None:
    """002 eqs. (18)-(19) and the recursive formulation (§2.5.2) give the same q̇ for two tasks."""
    rng = np.random.default_rng(6)
    for _ in range(20):
        q = rng.uniform(-2, 2, 3)
        J1, J2 = link2_angle_jacobian(), tip_jacobian(q)
        r1, r2 = rng.normal(size=1), rng.normal(size=2)
        a = rd.task_priority_two(J1, r1, J2, r2)
        b = rd.task_priority([J1, J2], [r1, r2])
        assert np.allclose(a, b, atol=EXACT)


def test_task_priority_higher_task_exact_lower_when_compatible() -> None:
    """Task 1 always exact; task 2 exact when J2 P1 has full row rank; the projector is that of [J1; J2]."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = rng.uniform(-2, 2, 3)
        J1, J2 = link2_angle_jacobian(), tip_jacobian(q)
        r1, r2 = rng.normal(size=1), rng.normal(size=2)
        qd = rd.task_priority([J1, J2], [r1, r2])
        assert np.allclose(J1 @ qd, r1, atol=EXACT)
        if rd.rank(J2 @ rd.null_space_projector(J1)) == 2:
            assert np.allclose(J2 @ qd, r2, atol=1e-7)


def test_task_priority_conflict_lower_task_least_squares() -> None:
    """Conflicting tasks: the higher one wins, the lower error is minimum over N(J1) (least squares)."""
    rng = np.random.default_rng(8)
    for J1, J2, J3 in (random_jacobians(rng, 3, m=2, n=4) for _ in range(10)):
        r = [rng.normal(size=2) for _ in range(3)]
        qd = rd.task_priority([J1, J2, J3], r)
        assert np.allclose(J1 @ qd, r[0], atol=EXACT)
        assert np.allclose(J2 @ qd, r[1], atol=1e-7)  # 4 dofs: 2 + 2 tasks fit exactly
        P12 = rd.null_space_projector(np.vstack([J1, J2]))
        err = np.linalg.norm(J3 @ qd - r[2])
        assert err > 1e-3  # the third task cannot be met
        for _ in range(20):
            assert err <= np.linalg.norm(J3 @ (qd + P12 @ rng.normal(size=4)) - r[2]) + EXACT


def test_task_priority_input_errors() -> None:
    with pytest.raises(ValueError, match="as many"):
        rd.task_priority([np.eye(2)], [])
    with pytest.raises(ValueError, match="columns"):
        rd.task_priority([np.eye(2), np.eye(3)], [np.zeros(2), np.zeros(3)])


# --- extended Jacobian rank tests ---------------------------------------------------------------------------


def test_algorithmic_singularity_planar_3r() -> None:
    """002 §21.0.2: tasks 'link-2 angle q1 + q2' and 'tip position' of the 3R arm. By hand,
    det [1 1 0; J_tip] = −l1 l3 sin(q2 + q3): singular when link 3 is parallel to link 1, although each
    task alone has full rank there (J_tip is singular only for q2, q3 in {0, pi})."""
    q_ok, q_sing = np.array([0.2, 0.5, 0.8]), np.array([0.2, 0.5, -0.5])
    Je_ok = np.vstack([link2_angle_jacobian(), tip_jacobian(q_ok)])
    assert np.linalg.det(Je_ok) == pytest.approx(-0.25 * math.sin(1.3), rel=1e-12)
    J1 = link2_angle_jacobian()
    ok = rd.check_tasks([J1, tip_jacobian(q_ok)])
    sing = rd.check_tasks([J1, tip_jacobian(q_sing)])
    assert ok.ranks == (1, 2) and ok.rank_extended == 3 and ok.parallel
    assert sing.ranks == (1, 2) and sing.rank_extended == 2 and sing.algorithmic_singularity
    Je = np.vstack([J1, tip_jacobian(q_sing)])
    assert abs(np.linalg.det(Je)) < EXACT
    with pytest.raises(ValueError, match="algorithmic"):
        rd.extended_jacobian_solve([J1, tip_jacobian(q_sing)], [np.zeros(1), np.zeros(2)])
    qd = rd.extended_jacobian_solve([J1, tip_jacobian(q_ok)], [np.array([0.1]), np.array([0.2, 0.3])])
    assert np.allclose(np.vstack([J1, tip_jacobian(q_ok)]) @ qd, [0.1, 0.2, 0.3], atol=EXACT)


def test_conflicting_tasks_range_test() -> None:
    """002 §21.0.3: ṙ_e outside range(J_e) means conflicting tasks."""
    J1 = np.array([[1.0, 0.0, 0.0]])
    J2 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert rd.check_tasks([J1, J2], [np.array([1.0]), np.array([1.0, 0.5])]).conflict is False
    chk = rd.check_tasks([J1, J2], [np.array([1.0]), np.array([-1.0, 0.5])])
    assert chk.conflict and chk.residual == pytest.approx(math.sqrt(2.0), rel=1e-9)
    assert chk.algorithmic_singularity  # rank 2 < 1 + 2


# --- SNS --------------------------------------------------------------------------------------------------------


def lp_max_scale(J: np.ndarray, v: np.ndarray, lo: np.ndarray, hi: np.ndarray, c: np.ndarray | None = None) -> float:
    """Exact max s in [0, 1] s.t. J x = s v + c, lo <= x <= hi (vertex enumeration of the small LP in
    (x, s)); −1 when no s in [0, 1] is feasible."""
    m, n = J.shape
    rhs = np.zeros(m) if c is None else c
    A = np.hstack([J, -v[:, None]])
    cands = [(i, b) for i in range(n) for b in (lo[i], hi[i])] + [(n, 0.0), (n, 1.0)]
    best = -1.0
    for combo in itertools.combinations(cands, n + 1 - m):
        idx = [c[0] for c in combo]
        if len(set(idx)) < len(idx):
            continue
        free = [i for i in range(n + 1) if i not in idx]
        x = np.zeros(n + 1)
        for i, b in combo:
            x[i] = b
        Af = A[:, free]
        if abs(np.linalg.det(Af)) < 1e-12:
            continue
        x[free] = np.linalg.solve(Af, rhs - A[:, idx] @ x[idx])
        if np.all(x[:n] >= lo - 1e-9) and np.all(x[:n] <= hi + 1e-9) and -1e-9 <= x[n] <= 1 + 1e-9:
            best = max(best, float(x[n]))
    return best


SNS_CASES = 400  # random problems per test: ~0.2 s
SNS_NEAR_OPTIMAL = 0.7  # greedy SNS (one critical joint at a time) is not the LP optimum; measured worst 0.76


def test_sns_never_exceeds_bounds_and_scales_only_when_it_must() -> None:
    """002 §2.6: bounds always hold, J q̇ = s ẋ, s = 1 with the pseudo-inverse when that is feasible,
    s = 1 whenever *any* feasible unscaled solution exists (LP), otherwise s close to the LP optimum."""
    rng = np.random.default_rng(9)
    saturated_cases = scaled_cases = 0
    for _ in range(SNS_CASES):
        m = int(rng.integers(1, 3))
        J = rng.normal(size=(m, 3))
        v = rng.normal(size=m) * rng.uniform(0.5, 5.0)
        lo, hi = -rng.uniform(0.2, 1.5, 3), rng.uniform(0.2, 1.5, 3)
        res = rd.sns_velocity(J, v, lo, hi)
        assert np.all(res.command >= lo - rd.BOUND_TOL) and np.all(res.command <= hi + rd.BOUND_TOL)
        assert np.allclose(J @ res.command, res.scale * v, atol=1e-8)
        pinv_sol = rd.pinv(J) @ v
        if np.all(pinv_sol >= lo) and np.all(pinv_sol <= hi):
            assert res.scale == 1.0 and np.allclose(res.command, pinv_sol, atol=EXACT)
            continue
        s_opt = lp_max_scale(J, v, lo, hi)
        if s_opt >= 1.0 - 1e-9:
            saturated_cases += 1
            assert res.scale == 1.0  # saturation in the null space recovered the full task
        else:
            scaled_cases += 1
            assert SNS_NEAR_OPTIMAL * s_opt - 1e-9 <= res.scale <= s_opt + 1e-9
    assert saturated_cases > 20 and scaled_cases > 20  # both branches were exercised


def test_sns_two_joint_saturation_by_hand() -> None:
    """002 §2.6.2 by hand: J = [1 1 1], ẋ = 3, |q̇_i| <= (2, 0.5, 2): the pinv (1, 1, 1) breaks joint 2;
    saturating it at 0.5 and re-solving with joints 1, 3 gives (1.25, 0.5, 1.25), s = 1."""
    res = rd.sns_velocity(np.array([[1.0, 1.0, 1.0]]), np.array([3.0]), -np.array([2.0, 0.5, 2.0]),
                          np.array([2.0, 0.5, 2.0]))
    assert res.scale == 1.0 and np.allclose(res.command, [1.25, 0.5, 1.25], atol=EXACT)
    assert list(res.saturated) == [False, True, False]
    res = rd.sns_velocity(np.array([[1.0, 1.0, 1.0]]), np.array([6.0]), -np.array([2.0, 0.5, 2.0]),
                          np.array([2.0, 0.5, 2.0]))
    assert res.scale == pytest.approx(4.5 / 6.0) and np.allclose(res.command, [2.0, 0.5, 2.0], atol=EXACT)


SNS_ACC_CASES = 300  # random and by-design problems each: ~1 s with the LP oracle
# 2-D task, 3 joints: after one saturation the remaining 2x2 system is determined, so the greedy scale is
# close to the LP optimum (measured worst ratio 0.998 over these cases); 0.9 still flags a wrong scale.
SNS_ACC_NEAR_OPTIMAL = 0.9
TASK_TOL = 1e-7  # J q̈ = s ẍ − J̇ q̇ with |q̈| <= 10 rad/s², |J| ~ 1.5: round-off of the pseudo-inverse solves


def test_sns_acceleration_level() -> None:
    """002 §2.6.1: J q̈ = s ẍ − J̇ q̇ within the acceleration bounds (items 3-4 for the bounds), and the
    task is scaled only when it must: s = 1 on problems feasible by design and whenever the exact LP says
    an unscaled solution exists; otherwise s < 1, s <= the LP optimum and close to it."""
    rng = np.random.default_rng(10)
    lo, hi = rd.acceleration_bounds(np.array([0.9, 0.0, -0.5]), v_max=1.0, a_max=10.0, dt=0.01)
    assert np.allclose(lo, [-10.0, -10.0, -10.0]) and np.allclose(hi, [10.0, 10.0, 10.0])
    lo, hi = rd.acceleration_bounds(np.array([0.95, 0.0, -0.98]), v_max=1.0, a_max=10.0, dt=0.01)
    assert np.allclose(hi, [5.0, 10.0, 10.0]) and np.allclose(lo, [-10.0, -10.0, -2.0])

    # by hand: J = [[0.3, -0.07, -0.03], [1.3, 1, 0.5]], |q̈_i| <= 1, ẍ − J̇ q̇ = J (1, 0.9, 0.9) = (0.21, 2.65).
    # The pinv (1.005, 1.077, 0.534) breaks joints 1 and 2; the greedy order saturates joint 2 (the most
    # critical), then joint 1, and is left with one joint for a 2-D task (s = 0.997), although
    # (1, 0.9, 0.9) is inside the bounds: SNS must still return s = 1.
    J, jdq, box = np.array([[0.3, -0.07, -0.03], [1.3, 1.0, 0.5]]), np.array([0.2, -0.4]), np.ones(3)
    for level in ("velocity", "acceleration"):
        res = (rd.sns_velocity(J, np.array([0.21, 2.65]), -box, box) if level == "velocity"
               else rd.sns_acceleration(J, np.array([0.21, 2.65]) + jdq, jdq, -box, box))
        assert res.scale == 1.0, level
        assert np.allclose(J @ res.command, [0.21, 2.65], atol=TASK_TOL) and np.abs(res.command).max() <= 1.0

    def problem() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        q, qd = rng.uniform(-2, 2, 3), rng.uniform(-0.9, 0.9, 3)
        lo, hi = rd.acceleration_bounds(qd, 1.0, 10.0, 0.01)
        return tip_jacobian(q), ARM.jacobian_dot_qd(q, qd)[:2], lo, hi

    def check_bounds_and_task(res: rd.SNSResult, J: np.ndarray, xdd: np.ndarray, jdq: np.ndarray,
                              lo: np.ndarray, hi: np.ndarray) -> None:
        assert np.all(res.command >= lo - rd.BOUND_TOL) and np.all(res.command <= hi + rd.BOUND_TOL)
        assert np.allclose(J @ res.command, res.scale * xdd - jdq, atol=TASK_TOL)

    # feasible by design: ẍ = J a + J̇ q̇ for an a inside the bounds, one joint of it on its bound (so the
    # pseudo-inverse solution often is not inside and SNS must find another one)
    outside_pinv = 0
    for _ in range(SNS_ACC_CASES):
        J, jdq, lo, hi = problem()
        a = rng.uniform(lo, hi)
        k = int(rng.integers(3))
        a[k] = hi[k] if rng.random() < 0.5 else lo[k]
        xdd = J @ a + jdq
        res = rd.sns_acceleration(J, xdd, jdq, lo, hi)
        assert res.scale == 1.0, (J, jdq, lo, hi, a)
        check_bounds_and_task(res, J, xdd, jdq, lo, hi)
        p = rd.pinv(J) @ (xdd - jdq)
        outside_pinv += int(np.any(p < lo) or np.any(p > hi))
    assert outside_pinv > 50  # the pseudo-inverse alone would have failed in many of them

    # random problems against the exact LP optimum of s (independent of SNS)
    counts = {"pinv": 0, "saturated": 0, "scaled": 0, "infeasible": 0}
    for _ in range(SNS_ACC_CASES):
        J, jdq, lo, hi = problem()
        xdd = rng.normal(size=2) * rng.uniform(2.0, 30.0)
        res = rd.sns_acceleration(J, xdd, jdq, lo, hi)
        assert np.all(res.command >= lo - rd.BOUND_TOL) and np.all(res.command <= hi + rd.BOUND_TOL)
        p = rd.pinv(J) @ (xdd - jdq)
        s_opt = lp_max_scale(J, xdd, lo, hi, -jdq)
        if np.all(p >= lo) and np.all(p <= hi):
            counts["pinv"] += 1
            assert res.scale == 1.0 and np.allclose(res.command, p, atol=EXACT)
        elif s_opt >= 1.0 - 1e-9:
            counts["saturated"] += 1
            assert res.scale == 1.0  # an unscaled solution exists: SNS must not scale
            check_bounds_and_task(res, J, xdd, jdq, lo, hi)
        elif s_opt >= 0.0:
            counts["scaled"] += 1
            assert SNS_ACC_NEAR_OPTIMAL * s_opt - 1e-9 <= res.scale <= s_opt + 1e-9 and res.scale < 1.0
            check_bounds_and_task(res, J, xdd, jdq, lo, hi)
        else:  # even s = 0 is infeasible (−J̇ q̇ alone breaks a bound): no scale can help, bounds still hold
            counts["infeasible"] += 1
            assert res.scale < 1.0
    assert counts["pinv"] > 20 and counts["saturated"] > 5 and counts["scaled"] > 20, counts


def test_velocity_bounds_respect_position_range() -> None:
    lo, hi = rd.velocity_bounds(np.array([0.0, 0.99]), np.array([-1.0, -1.0]), np.array([1.0, 1.0]), 2.0, 0.01)
    assert np.allclose(lo, [-2.0, -2.0]) and np.allclose(hi, [2.0, 1.0])
