"""Redundancy resolution at velocity and acceleration level (pure numpy).

Everything works on matrices: a task is a Jacobian J (m x n, m < n for a redundant robot) and a
desired task velocity ṙ (m,) (or acceleration). The catalogue follows 002 §2:

* Jacobian-based generalized inverses: :func:`pinv` (SVD with rank tolerance, 002 eq. (9)),
  :func:`weighted_pinv` (eq. (10)), :func:`dls_pinv` (eq. (11)) and :func:`adaptive_dls_pinv`
  (damping that grows only near a singularity);
* null-space methods: :func:`projected_gradient` (eqs. (12)-(15)) with the objectives
  :func:`manipulability_objective`, :func:`joint_range_objective` and
  :func:`obstacle_distance_objective`; :func:`reduced_gradient` (eq. (16));
  :func:`acceleration_resolution` (eq. (17)) with null-space damping;
* task augmentation: :func:`task_priority_two` (eqs. (18)-(19)), the recursive
  :func:`task_priority` (§2.5.2), and the extended Jacobian with its rank tests
  (:func:`check_tasks`, §2.5.3 and §21.0.2-3);
* SNS under hard joint bounds with task scaling, at velocity and acceleration level
  (:func:`sns_velocity`, :func:`sns_acceleration`, §2.6 and §2.6.1).

References:
    002 §2 (eqs. (8)-(20)), §21.0.2-21.0.3, §22.1-22.2 (pseudo-inverse properties);
    003 (S3.7)-(S3.8) (minimum distance of a link from a point).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

RTOL = 1e-10  # default relative rank tolerance: singular values below RTOL * sigma_max count as zero
ATOL_PRIORITY = 1e-9  # singular values of J_k P_{k-1} below 1e-9 |J_k| are the round-off of P, not motion


def _mat(J: Array | Sequence[Sequence[float]]) -> Array:
    A = np.asarray(J, dtype=float)
    if A.ndim == 1:
        A = A.reshape(1, -1)
    if A.ndim != 2:
        raise ValueError(f"a Jacobian must be a 2-D matrix, got shape {A.shape}")
    return A


def _vec(v: Array | Sequence[float], n: int, name: str) -> Array:
    x = np.asarray(v, dtype=float).reshape(-1)
    if x.shape[0] != n:
        raise ValueError(f"{name} must have {n} elements, got {x.shape[0]}")
    return x


# --- generalized inverses (002 §2.3) -----------------------------------------------------------------


def rank(J: Array, rtol: float = RTOL) -> int:
    """Numerical rank: number of singular values above ``rtol * sigma_max`` (and above 1e-14)."""
    A = _mat(J)
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    if s.size == 0 or s[0] <= 1e-14:
        return 0
    return int(np.sum(s > max(rtol * s[0], 1e-14)))


def pinv(J: Array, rtol: float = RTOL, atol: float = 0.0) -> Array:
    """Moore-Penrose pseudo-inverse J^# (n x m) by SVD with a rank tolerance.

    Singular values below ``max(rtol * sigma_max, atol)`` are treated as zero, so at (or very near)
    a singularity J^# stays bounded and still satisfies the four Penrose conditions of 002 §22.1 for
    the truncated matrix. For full row rank J^# = J^T (J J^T)^{-1} (002 eq. (9)). Give ``atol``
    when J is a product such as J_k P whose round-off floor is set by the size of J_k, not by J_k P.
    """
    A = _mat(J)
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    floor = max(atol, 1e-14)
    if s.size == 0 or s[0] <= floor:
        return np.zeros((A.shape[1], A.shape[0]))
    keep = s > max(rtol * s[0], floor)
    inv = np.zeros_like(s)
    inv[keep] = 1.0 / s[keep]
    return np.asarray((Vt.T * inv) @ U.T, dtype=float)


def weighted_pinv(J: Array, W: Array, rtol: float = RTOL) -> Array:
    """Weighted pseudo-inverse J_W^# = W^{-1} J^T (J W^{-1} J^T)^{-1} (n x m), W symmetric positive definite.

    q̇ = J_W^# ṙ is the solution of J q̇ = ṙ with the smallest weighted norm q̇^T W q̇ (e.g. W = M(q)
    gives the minimum kinetic energy solution). Computed as W^{-1/2} (J W^{-1/2})^#, which also
    covers a rank-deficient J.

    References:
        002 eq. (10), §2.1 (W = inertia matrix minimises kinetic energy), §22.2.
    """
    A = _mat(J)
    Wm = np.asarray(W, dtype=float)
    if Wm.ndim == 1:
        Wm = np.diag(Wm)
    if Wm.shape != (A.shape[1], A.shape[1]):
        raise ValueError(f"W must be {A.shape[1]}x{A.shape[1]}, got {Wm.shape}")
    evals, evecs = np.linalg.eigh(0.5 * (Wm + Wm.T))
    if evals.min() <= 0.0:
        raise ValueError("W must be positive definite")
    W_inv_half = (evecs / np.sqrt(evals)) @ evecs.T
    return np.asarray(W_inv_half @ pinv(A @ W_inv_half, rtol), dtype=float)


def dls_pinv(J: Array, damping: float) -> Array:
    """Damped least-squares inverse J^T (J J^T + mu² I)^{-1} (n x m).

    q̇ = J_DLS ṙ minimises ||J q̇ − ṙ||² + mu² ||q̇||²: bounded joint velocities at a singularity at
    the price of a task error (002 eq. (11); 003 ch. 3, the damped least-squares inverse).
    """
    A = _mat(J)
    if damping < 0.0:
        raise ValueError(f"damping must be >= 0, got {damping}")
    m = A.shape[0]
    return np.asarray(A.T @ np.linalg.inv(A @ A.T + damping**2 * np.eye(m)), dtype=float)


def adaptive_damping(J: Array, epsilon: float, mu_max: float) -> float:
    """Damping that is zero away from singularities and grows to ``mu_max`` at one.

    mu² = (1 − (sigma_min / epsilon)²) mu_max² when sigma_min < epsilon, else 0 (sigma_min = smallest
    singular value of J among its m rows).

    References:
        002 §2.3.3 (damping as a compromise between accuracy and joint velocity near singularities).
    """
    A = _mat(J)
    if epsilon <= 0.0 or mu_max < 0.0:
        raise ValueError("epsilon must be > 0 and mu_max >= 0")
    s = np.linalg.svd(A, compute_uv=False)
    s_min = float(s[-1]) if s.size == A.shape[0] else 0.0
    if s_min >= epsilon:
        return 0.0
    return float(np.sqrt(1.0 - (s_min / epsilon) ** 2) * mu_max)


def adaptive_dls_pinv(J: Array, epsilon: float = 0.05, mu_max: float = 0.1) -> Array:
    """DLS inverse with the :func:`adaptive_damping` damping: exact J^# far from singularities."""
    mu = adaptive_damping(J, epsilon, mu_max)
    return pinv(J) if mu == 0.0 else dls_pinv(J, mu)


def null_space_projector(J: Array, J_pinv: Array | None = None, rtol: float = RTOL) -> Array:
    """Orthogonal projector I − J^# J (n x n) on the null space of J (002 eq. (12))."""
    A = _mat(J)
    Jp = pinv(A, rtol) if J_pinv is None else J_pinv
    return np.asarray(np.eye(A.shape[1]) - Jp @ A, dtype=float)


# --- null-space methods (002 §2.4) ---------------------------------------------------------------------


def projected_gradient(J: Array, r_dot: Array, qd0: Array, W: Array | None = None, rtol: float = RTOL) -> Array:
    """q̇ = J^# ṙ + (I − J^# J) q̇_0 (n,): the task plus the preferred velocity q̇_0 projected in the null space.

    With ``W`` the weighted inverse is used; the result is then the minimiser of
    ½ (q̇ − q̇_0)^T W (q̇ − q̇_0) subject to J q̇ = ṙ (002 eqs. (13), (22)-(25)). For a gradient step
    pass q̇_0 = ±k ∇H (eq. (15)).

    References:
        002 eqs. (12)-(15), (24)-(25).
    """
    A = _mat(J)
    Jp = pinv(A, rtol) if W is None else weighted_pinv(A, W, rtol)
    rd = _vec(r_dot, A.shape[0], "r_dot")
    q0 = _vec(qd0, A.shape[1], "qd0")
    return np.asarray(Jp @ rd + (np.eye(A.shape[1]) - Jp @ A) @ q0, dtype=float)


def numerical_gradient(f: Callable[[Array], float], q: Array, h: float = 1e-6) -> Array:
    """Central-difference gradient of a scalar function (n,); error O(h²)."""
    qv = np.asarray(q, dtype=float)
    g = np.zeros_like(qv)
    for i in range(qv.shape[0]):
        e = np.zeros_like(qv)
        e[i] = h
        g[i] = (f(qv + e) - f(qv - e)) / (2.0 * h)
    return g


def manipulability_objective(jacobian: Callable[[Array], Array], q: Array, h: float = 1e-6) -> tuple[float, Array]:
    """H(q) = sqrt(det(J J^T)) and its gradient (central differences), 002 §2.4.1.

    Args:
        jacobian: q -> task Jacobian (m x n).
        q: configuration (n,).
    """

    def w(x: Array) -> float:
        return float(np.prod(np.linalg.svd(jacobian(x), compute_uv=False)))

    qv = np.asarray(q, dtype=float)
    return w(qv), numerical_gradient(w, qv, h)


def joint_range_objective(q: Array, q_min: Array, q_max: Array) -> tuple[float, Array]:
    """H_range = 1/(2N) Σ ((q_i − q̄_i)/(q_max,i − q_min,i))² and its exact gradient.

    Use q̇_0 = −k ∇H_range in :func:`projected_gradient` to move towards the middle of the ranges.

    References:
        002 §2.4.1 (joint-range objective; the minus sign).
    """
    qv = np.asarray(q, dtype=float)
    lo, hi = np.asarray(q_min, dtype=float), np.asarray(q_max, dtype=float)
    if np.any(hi <= lo):
        raise ValueError("joint ranges must have q_max > q_min")
    n = qv.shape[0]
    mid, span = 0.5 * (lo + hi), hi - lo
    H = float(np.sum(((qv - mid) / span) ** 2) / (2.0 * n))
    return H, np.asarray((qv - mid) / (n * span**2), dtype=float)


def point_segment_distance(p: Array, a: Array, b: Array) -> tuple[float, Array]:
    """Distance of point ``p`` from segment [a, b] and the closest point on it.

    s* = −((a − p)·(b − a)) / |b − a|², clipped to [0, 1] (003 (S3.7)-(S3.8)).
    """
    pv, av, bv = (np.asarray(x, dtype=float) for x in (p, a, b))
    ab = bv - av
    den = float(ab @ ab)
    s = 0.0 if den == 0.0 else -float((av - pv) @ ab) / den
    s = min(1.0, max(0.0, s))
    c = av + s * ab
    return float(np.linalg.norm(pv - c)), c


def min_distance_to_point(points: Array, obstacle: Array) -> float:
    """Minimum distance between a polyline robot (k x d joint points) and a point obstacle [m]."""
    P = np.asarray(points, dtype=float)
    return min(point_segment_distance(obstacle, P[i], P[i + 1])[0] for i in range(P.shape[0] - 1))


def obstacle_distance_objective(points: Callable[[Array], Array], q: Array, obstacle: Array,
                                h: float = 1e-6) -> tuple[float, Array]:
    """H(q) = min over robot points a(q) of ||a(q) − o||² (point obstacle o) and its gradient.

    The robot is the polyline through ``points(q)`` (joint origins and tip); q̇_0 = +k ∇H moves it
    away from the obstacle in the null space.

    References:
        002 §2.4.1 (obstacle-avoidance objective); 003 (S3.7)-(S3.8) (link-obstacle distance).
    """
    o = np.asarray(obstacle, dtype=float)

    def H(x: Array) -> float:
        return min_distance_to_point(points(x), o) ** 2

    qv = np.asarray(q, dtype=float)
    return H(qv), numerical_gradient(H, qv, h)


def best_minor(J: Array) -> tuple[int, ...]:
    """Columns of the non-singular m x m minor of J with the largest |det| (002 §2.4.2).

    Raises:
        ValueError: J has no non-singular m x m minor (rank < m).
    """
    A = _mat(J)
    m, n = A.shape
    best: tuple[int, ...] = ()
    best_det = 0.0
    for cols in itertools.combinations(range(n), m):
        d = abs(float(np.linalg.det(A[:, cols])))
        if d > best_det:
            best, best_det = cols, d
    if best_det <= 1e-12 * max(1.0, float(np.abs(A).max()) ** m):
        raise ValueError("J has no non-singular minor: the task Jacobian is rank deficient")
    return tuple(best)


def reduced_gradient(J: Array, r_dot: Array, grad_H: Array, columns: Sequence[int] | None = None) -> Array:
    """Reduced-gradient solution (n,) that climbs H while executing the task exactly.

    With the joints split into a (the m columns of a non-singular minor J_a) and b (the rest),
    q̇_b = [−(J_a^{-1} J_b)^T  I] ∇_q H and q̇_a = J_a^{-1} (ṙ − J_b q̇_b).

    Args:
        J: task Jacobian (m x n).
        r_dot: task velocity (m,).
        grad_H: gradient of the objective to increase (n,) (pass −∇H to decrease it).
        columns: the a-columns; default :func:`best_minor`.

    References:
        002 eq. (16).
    """
    A = _mat(J)
    m, n = A.shape
    rd = _vec(r_dot, m, "r_dot")
    g = _vec(grad_H, n, "grad_H")
    a = list(best_minor(A) if columns is None else columns)
    b = [i for i in range(n) if i not in a]
    Ja, Jb = A[:, a], A[:, b]
    Jab = np.linalg.solve(Ja, Jb)  # J_a^{-1} J_b, (m x (n-m))
    qd_b = -Jab.T @ g[a] + g[b]
    qd_a = np.linalg.solve(Ja, rd) - Jab @ qd_b
    out = np.zeros(n)
    out[a], out[b] = qd_a, qd_b
    return out


def acceleration_resolution(J: Array, Jdot_qd: Array, r_ddot: Array, qdd0: Array | None = None,
                            rtol: float = RTOL) -> Array:
    """q̈ = J^# (r̈ − J̇ q̇) + (I − J^# J) q̈_0 (n,): minimum-norm ||q̈ − q̈_0|| joint acceleration.

    Without a q̈_0 the joint velocity drifts in the null space; pass
    :func:`null_space_damping` (q̈_0 = −∇H − K_D q̇) to damp it.

    References:
        002 eq. (17), §2.4.3.
    """
    A = _mat(J)
    m, n = A.shape
    Jp = pinv(A, rtol)
    rhs = _vec(r_ddot, m, "r_ddot") - _vec(Jdot_qd, m, "Jdot_qd")
    q0 = np.zeros(n) if qdd0 is None else _vec(qdd0, n, "qdd0")
    return np.asarray(Jp @ rhs + (np.eye(n) - Jp @ A) @ q0, dtype=float)


def null_space_damping(qd: Array, kd: float | Array, grad_H: Array | None = None) -> Array:
    """Preferred acceleration q̈_0 = −∇H − K_D q̇ of 002 §2.4.3 (∇H = 0 when not given)."""
    qv = np.asarray(qd, dtype=float)
    out = -np.asarray(kd, dtype=float) * qv
    if grad_H is not None:
        out = out - np.asarray(grad_H, dtype=float)
    return np.asarray(out, dtype=float)


# --- task augmentation (002 §2.5) --------------------------------------------------------------------------


def task_priority_two(J1: Array, r1_dot: Array, J2: Array, r2_dot: Array, v2: Array | None = None,
                      rtol: float = RTOL) -> Array:
    """Two-task priority solution (n,): task 1 exactly, task 2 as well as possible in N(J1).

    q̇ = J1^# ṙ1 + P1 v1, v1 = (J2 P1)^# (ṙ2 − J2 J1^# ṙ1) + (I − (J2 P1)^# J2 P1) v2, P1 = I − J1^# J1.
    (002 eq. (19) carries a stray "#" on the last projector; this is the formula it derives.)

    References:
        002 eqs. (18)-(19).
    """
    A1, A2 = _mat(J1), _mat(J2)
    n = A1.shape[1]
    r1 = _vec(r1_dot, A1.shape[0], "r1_dot")
    r2 = _vec(r2_dot, A2.shape[0], "r2_dot")
    J1p = pinv(A1, rtol)
    P1 = np.eye(n) - J1p @ A1
    J2P1 = A2 @ P1
    J2P1p = pinv(J2P1, rtol)
    v = np.zeros(n) if v2 is None else _vec(v2, n, "v2")
    v1 = J2P1p @ (r2 - A2 @ J1p @ r1) + (np.eye(n) - J2P1p @ J2P1) @ v
    return np.asarray(J1p @ r1 + P1 @ v1, dtype=float)


def task_priority(jacobians: Sequence[Array], task_velocities: Sequence[Array], rtol: float = RTOL,
                  damping: float = 0.0, qd0: Array | None = None, damping_epsilon: float = 0.0) -> Array:
    """Recursive task-priority solution (n,), tasks ordered from the highest priority.

    q̇_0 = 0 (or the given preferred velocity projected last), P_A,0 = I and for k = 1..p:
    q̇_k = q̇_{k−1} + (J_k P_A,k−1)^# (ṙ_k − J_k q̇_{k−1}),
    P_A,k = P_A,k−1 − (J_k P_A,k−1)^# (J_k P_A,k−1) (the projector on the null space of the augmented
    Jacobian [J_1; ...; J_k]; 002 §2.5.2 prints P_A,k inside the pseudo-inverse, a typo).

    A task k is executed exactly whenever it is compatible with the tasks above it (its
    J_k P_A,k−1 has full row rank); otherwise its error is minimised in the least-squares sense
    within the null space of the tasks above, which are never disturbed.

    Args:
        jacobians: task Jacobians J_k (m_k x n), highest priority first.
        task_velocities: ṙ_k (m_k,), same order.
        rtol: rank tolerance of the pseudo-inverses.
        damping: if > 0, the lower-priority inverses (k >= 2) are damped least squares, which
            keeps q̇ bounded near algorithmic singularities at the cost of exactness there. The
            damped inverse of J_k P still maps into N(J_1..J_{k-1}): higher tasks stay exact.
        damping_epsilon: if > 0, ``damping`` is the maximum of an :func:`adaptive_damping` that is
            zero while the smallest singular value of J_k P exceeds ``damping_epsilon``.
        qd0: optional preferred joint velocity, projected in the null space of all tasks.

    References:
        002 §2.5.1-§2.5.2, eqs. (18)-(19).
    """
    if len(jacobians) != len(task_velocities) or not jacobians:
        raise ValueError("task_priority needs as many task velocities as Jacobians (at least one)")
    mats = [_mat(J) for J in jacobians]
    n = mats[0].shape[1]
    if any(A.shape[1] != n for A in mats):
        raise ValueError("every task Jacobian must have the same number of columns")
    qd = np.zeros(n)
    P = np.eye(n)
    for k, (A, r) in enumerate(zip(mats, task_velocities)):
        rk = _vec(r, A.shape[0], f"task_velocities[{k}]")
        JP = A @ P
        # J_k P is exactly rank deficient when the tasks above use up its directions; its round-off
        # floor is relative to |J_k|, not to |J_k P|.
        atol = ATOL_PRIORITY * max(1.0, float(np.linalg.norm(A, 2)))
        JP_pinv = pinv(JP, rtol, atol)
        mu = damping
        if k > 0 and damping > 0.0 and damping_epsilon > 0.0:
            mu = adaptive_damping(JP, damping_epsilon, damping)
        JPp = JP_pinv if (k == 0 or mu == 0.0) else dls_pinv(JP, mu)
        qd = qd + JPp @ (rk - A @ qd)
        P = P - JP_pinv @ JP
        P = 0.5 * (P + P.T)
    if qd0 is not None:
        qd = qd + P @ _vec(qd0, n, "qd0")
    return np.asarray(qd, dtype=float)


def extended_jacobian(jacobians: Sequence[Array]) -> Array:
    """Extended (augmented) Jacobian J_e = [J_1; J_2; ...] (Σ m_k x n); 002 §21.0.2."""
    return np.vstack([_mat(J) for J in jacobians])


@dataclass(frozen=True)
class TaskCheck:
    """Rank tests of a set of tasks (002 §2.5.3, §21.0.2-3).

    Attributes:
        ranks: rank of each task Jacobian.
        rank_extended: rank of the extended Jacobian.
        algorithmic_singularity: rank(J_e) < Σ rank(J_k): the tasks cannot be executed in
            parallel at this configuration (each may be fine alone).
        conflict: the extended task velocity is not in the range of J_e (the tasks ask for
            incompatible motions); ``False`` when no velocities were given.
        residual: ||J_e J_e^# ṙ_e − ṙ_e|| (0 when no velocities were given).
    """

    ranks: tuple[int, ...]
    rank_extended: int
    algorithmic_singularity: bool
    conflict: bool
    residual: float

    @property
    def parallel(self) -> bool:
        """True if the tasks can be executed in parallel (002 §2.5.3 step 3)."""
        return not self.algorithmic_singularity


def check_tasks(jacobians: Sequence[Array], task_velocities: Sequence[Array] | None = None,
                rtol: float = 1e-8, conflict_tol: float = 1e-8) -> TaskCheck:
    """Rank tests on the extended Jacobian: algorithmic singularity and conflicting tasks.

    Args:
        jacobians: task Jacobians J_k (m_k x n).
        task_velocities: optional ṙ_k (m_k,); if given, ṙ_e ∉ range(J_e) means a conflict.
        rtol: rank tolerance.
        conflict_tol: conflict when the range residual exceeds conflict_tol * max(1, ||ṙ_e||).

    References:
        002 §2.5.3, §21.0.2 (algorithmic singularity), §21.0.3 (conflicting tasks).
    """
    Je = extended_jacobian(jacobians)
    ranks = tuple(rank(J, rtol) for J in jacobians)
    re = rank(Je, rtol)
    residual, conflict = 0.0, False
    if task_velocities is not None:
        rdot = np.concatenate([np.asarray(v, dtype=float).reshape(-1) for v in task_velocities])
        if rdot.shape[0] != Je.shape[0]:
            raise ValueError("task velocities do not match the Jacobians' rows")
        residual = float(np.linalg.norm(Je @ pinv(Je, rtol) @ rdot - rdot))
        conflict = residual > conflict_tol * max(1.0, float(np.linalg.norm(rdot)))
    return TaskCheck(ranks, re, re < sum(ranks), conflict, residual)


def extended_jacobian_solve(jacobians: Sequence[Array], task_velocities: Sequence[Array], rtol: float = 1e-8) -> Array:
    """Task augmentation: q̇ = J_e^{-1} ṙ_e for a square extended Jacobian (n,).

    Raises:
        ValueError: J_e is not square, or singular (algorithmic or kinematic singularity; the
            message says which, from :func:`check_tasks`).
    """
    Je = extended_jacobian(jacobians)
    if Je.shape[0] != Je.shape[1]:
        raise ValueError(f"extended Jacobian must be square, got {Je.shape}")
    chk = check_tasks(jacobians, None, rtol)
    if chk.rank_extended < Je.shape[0]:
        kind = "algorithmic" if chk.algorithmic_singularity else "kinematic"
        raise ValueError(
            f"extended Jacobian is singular ({kind} singularity, ranks {chk.ranks} -> {chk.rank_extended})")
    rdot = np.concatenate([np.asarray(v, dtype=float).reshape(-1) for v in task_velocities])
    return np.asarray(np.linalg.solve(Je, rdot), dtype=float)


# --- SNS (002 §2.6) ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SNSResult:
    """Result of the SNS algorithm.

    Attributes:
        command: joint velocity (velocity level) or acceleration (acceleration level) (n,).
        scale: task scaling factor s in [0, 1] (1 = the task is executed as asked).
        saturated: boolean mask of the joints driven at a bound (n,).
        iterations: number of pseudo-inversions done.
    """

    command: Array
    scale: float
    saturated: NDArray[np.bool_]
    iterations: int


BOUND_TOL = 1e-9  # a command within BOUND_TOL of a bound counts as inside (round-off of the inversions)


def _scaling_factor(a: Array, b: Array, lo: Array, hi: Array, free: NDArray[np.bool_]) -> tuple[float, int]:
    """Largest s <= 1 with lo <= s a + b <= hi on the free joints, and the most critical joint."""
    s_max, s_min, critical = np.inf, -np.inf, -1
    for i in np.flatnonzero(free):
        if abs(a[i]) < 1e-12:
            continue
        lo_i, hi_i = (lo[i] - b[i]) / a[i], (hi[i] - b[i]) / a[i]
        if a[i] < 0.0:
            lo_i, hi_i = hi_i, lo_i
        if hi_i < s_max:
            s_max, critical = hi_i, int(i)
        s_min = max(s_min, lo_i)
    if critical < 0:
        return 1.0, -1
    if s_min > s_max or s_max < 0.0:
        return 0.0, critical
    return min(1.0, float(s_max)), critical


def _feasible_vertex(J: Array, r: Array, lo: Array, hi: Array) -> Array | None:
    """A solution of J x = r with lo <= x <= hi, or None when there is none (J of full row rank m).

    The feasible set is a polytope; if it is not empty it has a vertex, where n − m coordinates sit at
    a bound and the other m solve a non-singular m x m minor. All C(n, m) 2^(n−m) candidates are tried
    (6 for a 2-D task of 3 joints, 14 for 6-D of 7), so this runs only when the greedy SNS scaled.
    """
    m, n = J.shape
    if m > n or rank(J) < m:
        return None
    for free in itertools.combinations(range(n), m):
        Jf = J[:, free]
        if abs(float(np.linalg.det(Jf))) <= 1e-12 * max(1.0, float(np.abs(Jf).max()) ** m):
            continue
        fixed = [i for i in range(n) if i not in free]
        for sides in itertools.product((0, 1), repeat=len(fixed)):
            x = np.zeros(n)
            for i, side in zip(fixed, sides):
                x[i] = hi[i] if side else lo[i]
            x[list(free)] = np.linalg.solve(Jf, r - J @ x)
            if np.all(x >= lo - BOUND_TOL) and np.all(x <= hi + BOUND_TOL):
                return x
    return None


def _sns(J: Array, v: Array, c: Array, lo: Array, hi: Array, rtol: float) -> SNSResult:
    """SNS core: x with J x = s v + c, lo <= x <= hi, the scale s in [0, 1] as large as the greedy
    saturation of the most critical joint finds (Flacco-De Luca-Khatib, as in 002 §2.6); s = 1
    whenever an unscaled solution exists (:func:`_feasible_vertex` when the greedy order misses it)."""
    m, n = J.shape
    if np.any(lo > hi):
        raise ValueError("SNS bounds must satisfy lower <= upper")
    free = np.ones(n, dtype=bool)
    x_n = np.zeros(n)
    best = (0.0, free.copy(), x_n.copy())
    its = 0
    for _ in range(n + 1):
        JW = J * free
        JWp = pinv(JW, rtol)
        its += 1
        x = x_n + JWp @ (v + c - J @ x_n)
        if np.all(x >= lo - BOUND_TOL) and np.all(x <= hi + BOUND_TOL):
            return SNSResult(np.clip(x, lo, hi), 1.0, ~free, its)
        a = JWp @ v
        b = x - a
        s, j = _scaling_factor(a, b, lo, hi, free)
        if s > best[0]:
            best = (s, free.copy(), x_n.copy())
        if j < 0:  # nothing left to scale: the unscaled part alone violates a bound
            viol = np.maximum(lo - x, x - hi) * free
            j = int(np.argmax(viol))
        direction_up = (a[j] > 0.0) if abs(a[j]) >= 1e-12 else (x[j] > hi[j])
        free[j] = False
        x_n[j] = hi[j] if direction_up else lo[j]
        if rank(J * free, rtol) < m:
            break
    s, free_b, xn_b = best
    if s < 1.0:
        # The greedy order can saturate a joint that an exact solution needs free and then run out of
        # rank (e.g. 2 of 3 joints saturated for a 2-D task). Scale only when no unscaled solution
        # exists: look for one among the vertices of {x : J x = v + c, lo <= x <= hi}.
        vertex = _feasible_vertex(J, v + c, lo, hi)
        if vertex is not None:
            its += 1
            at_bound = (np.abs(vertex - lo) <= BOUND_TOL) | (np.abs(vertex - hi) <= BOUND_TOL)
            return SNSResult(np.clip(vertex, lo, hi), 1.0, at_bound, its)
    JWp = pinv(J * free_b, rtol)
    its += 1
    x = xn_b + JWp @ (s * v + c - J @ xn_b)
    return SNSResult(np.clip(x, lo, hi), float(s), ~free_b, its)


def sns_velocity(J: Array, x_dot: Array, qd_min: Array, qd_max: Array, rtol: float = RTOL,
                 bias: Array | None = None) -> SNSResult:
    """Saturation in the Null Space at velocity level.

    Finds q̇ with J q̇ = s ẋ (+ ``bias``, an unscaled part such as an error-feedback term) and
    qd_min <= q̇ <= qd_max: the pseudo-inverse solution when it is
    feasible (s = 1); otherwise the most critical joint is saturated at its bound, the task is
    re-solved by the other joints (eq. (20): q̇ = (J W)^# s ẋ + (I − (J W)^# J) q̇_N), and when
    no saturation set keeps s = 1 the task is scaled by the largest factor found.

    Args:
        J: task Jacobian (m x n).
        x_dot: task velocity (m,).
        qd_min, qd_max: joint velocity bounds (n,) [rad/s] (see :func:`velocity_bounds`).

    References:
        002 §2.6, eq. (20), and §2.6.2.
    """
    A = _mat(J)
    m, n = A.shape
    c = np.zeros(m) if bias is None else _vec(bias, m, "bias")
    return _sns(A, _vec(x_dot, m, "x_dot"), c, _vec(qd_min, n, "qd_min"), _vec(qd_max, n, "qd_max"), rtol)


def sns_acceleration(J: Array, x_ddot: Array, Jdot_qd: Array, qdd_min: Array, qdd_max: Array,
                     rtol: float = RTOL) -> SNSResult:
    """Saturation in the Null Space at acceleration level.

    Finds q̈ with J q̈ = s ẍ − J̇ q̇ within qdd_min <= q̈ <= qdd_max (only the desired task
    acceleration is scaled; the velocity-dependent term J̇ q̇ is not).

    Args:
        J: task Jacobian (m x n).
        x_ddot: desired task acceleration (m,).
        Jdot_qd: J̇ q̇ (m,).
        qdd_min, qdd_max: acceleration bounds (n,) (see :func:`acceleration_bounds`).

    References:
        002 §2.6.1.
    """
    A = _mat(J)
    m, n = A.shape
    return _sns(A, _vec(x_ddot, m, "x_ddot"), -_vec(Jdot_qd, m, "Jdot_qd"), _vec(qdd_min, n, "qdd_min"),
                _vec(qdd_max, n, "qdd_max"), rtol)


def velocity_bounds(q: Array, q_min: Array, q_max: Array, v_max: float | Array, dt: float) -> tuple[Array, Array]:
    """Joint velocity bounds for one control step of ``dt`` [s] that also respect the position range.

    Q̇_min = max(−V, (q_min − q)/dt), Q̇_max = min(V, (q_max − q)/dt).
    """
    qv = np.asarray(q, dtype=float)
    V = np.broadcast_to(np.asarray(v_max, dtype=float), qv.shape)
    lo = np.maximum(-V, (np.asarray(q_min, dtype=float) - qv) / dt)
    hi = np.minimum(V, (np.asarray(q_max, dtype=float) - qv) / dt)
    return np.minimum(lo, hi), np.maximum(lo, hi)


def acceleration_bounds(qd: Array, v_max: float | Array, a_max: float | Array, dt: float) -> tuple[Array, Array]:
    """Acceleration bounds Q̈_min = max(−A, (−V − q̇)/T_c), Q̈_max = min(A, (V − q̇)/T_c) (002 §2.6.1)."""
    qv = np.asarray(qd, dtype=float)
    V = np.broadcast_to(np.asarray(v_max, dtype=float), qv.shape)
    Am = np.broadcast_to(np.asarray(a_max, dtype=float), qv.shape)
    lo = np.maximum(-Am, (-V - qv) / dt)
    hi = np.minimum(Am, (V - qv) / dt)
    return np.minimum(lo, hi), np.maximum(lo, hi)
