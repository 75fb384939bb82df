"""Redundancy resolution at acceleration level by quadratic programming with slack variables.

The problem of 002 eqs. (26)-(27), with the joint bounds written as linear inequalities on q̈:

    min_{q̈, ω}  ½ ‖J q̈ − ẍ‖² + ½ μ² ‖q̈‖² + ½ w ‖ω‖²          (ẍ = r̈ − J̇ q̇; eq. (26))
    s.t.        Q̈_min − ω ≤ q̈ ≤ Q̈_max + ω,  ω ≥ 0             (C q̈ − ω ≤ d with C = [I; −I]; eq. (27))
                A_min ≤ q̈ ≤ A_max                                (hard actuator bounds, no slack)

Q̈_min/max (:func:`joint_acceleration_bounds`) gather what one control step of ``dt`` may do without
leaving the joint position range, exceeding the velocity bound or the acceleration bound; the slack
ω keeps the problem feasible when they conflict (e.g. a joint too fast to stop before its limit).
The seed's (26) weighs task and slack equally (w = 1); a large w (default 1e4) makes the bounds
nearly hard while the problem stays feasible. μ is a small regulariser that makes the Hessian
positive definite (a redundant J has a null space) and picks the minimum-norm q̈ among the optima.

Unlike SNS (:func:`rc2_control.redundancy.sns_acceleration`), which keeps the task direction and
scales its size, the QP returns the least-squares task error: the direction may change.

The QP is solved by ``qpsolvers`` over a maintained solver (default ``quadprog``, a dense
Goldfarb-Idnani active-set method: the fastest of quadprog / proxqp / osqp here, measured by
``rc2 bench qp``).

References:
    002 §3.2, eqs. (26)-(27); §2.6.1 (acceleration bounds from velocity bounds, Q̈ = (V − q̇)/T_c).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import qpsolvers
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: QP solvers this module is tested with (``qpsolvers`` names).
SOLVERS = ("quadprog", "proxqp", "osqp")
DEFAULT_SOLVER = "quadprog"
DEFAULT_SLACK_WEIGHT = 1e4
DEFAULT_DAMPING = 1e-3
#: Tolerances per solver: the null-space direction of a redundant J is weighted only by μ², so the iterative
#: solvers (OSQP's ADMM, ProxQP) need tight stopping tolerances to find the same q̈ as the active-set quadprog.
SOLVER_OPTIONS: dict[str, dict[str, Any]] = {
    "osqp": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 200000, "polishing": True},
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
    "quadprog": {},
}


class QPError(RuntimeError):
    """The QP solver failed to return a solution."""


@dataclass(frozen=True)
class QPResult:
    """Result of :func:`qp_acceleration`.

    Attributes:
        qdd: joint accelerations (n,).
        slack: slack ω (n,) >= 0 (zero where the soft bounds hold).
        task_error: ‖J q̈ − ẍ‖ (m-norm) [m/s^2].
        violation: largest violation of the soft bounds, max(0, Q̈_min − q̈, q̈ − Q̈_max).
    """

    qdd: Array
    slack: Array
    task_error: float
    violation: float


def _vec(v: Array | Sequence[float] | float, n: int, name: str) -> Array:
    x = np.broadcast_to(np.asarray(v, dtype=float), (n,)).astype(float)
    if np.any(np.isnan(x)):
        raise ValueError(f"{name} must not contain NaN: {x.tolist()}")
    return x


def joint_acceleration_bounds(q: Array, qd: Array, q_min: Array | Sequence[float], q_max: Array | Sequence[float],
                              v_max: Array | Sequence[float] | float, a_max: Array | Sequence[float] | float,
                              dt: float) -> tuple[Array, Array]:
    """Bounds on q̈ for one step of ``dt`` from position, velocity and acceleration bounds.

    Q̈_max = min(A, (V − q̇)/dt, 2 (q_max − q − q̇ dt)/dt²), Q̈_min likewise (a constant q̈ over the step
    moves q by q̇ dt + ½ q̈ dt²). The result may be empty (Q̈_min > Q̈_max) when a joint cannot stop in
    time: the QP's slack covers that case.

    Returns:
        (Q̈_min, Q̈_max), each (n,).

    References:
        002 §2.6.1 (Q̈_min = max(A_min, (V_min − q̇)/T_c)), extended with the position range.
    """
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    qv = np.asarray(q, dtype=float)
    n = qv.shape[0]
    qdv = _vec(qd, n, "qd")
    V, A = _vec(v_max, n, "v_max"), _vec(a_max, n, "a_max")
    lo_q, hi_q = _vec(q_min, n, "q_min"), _vec(q_max, n, "q_max")
    with np.errstate(invalid="ignore"):
        hi = np.minimum.reduce([A, (V - qdv) / dt, 2.0 * (hi_q - qv - qdv * dt) / dt**2])
        lo = np.maximum.reduce([-A, (-V - qdv) / dt, 2.0 * (lo_q - qv - qdv * dt) / dt**2])
    return lo, hi


def qp_acceleration(J: Array, x_ddot: Array, Jdot_qd: Array, qdd_min: Array, qdd_max: Array,
                    a_max: Array | Sequence[float] | float | None = None, *,
                    slack_weight: float = DEFAULT_SLACK_WEIGHT, damping: float = DEFAULT_DAMPING,
                    solver: str = DEFAULT_SOLVER) -> QPResult:
    """Acceleration-level redundancy resolution by the slack QP of 002 eqs. (26)-(27) (module docstring).

    Args:
        J: (m, n) task Jacobian. x_ddot: (m,) desired task acceleration r̈. Jdot_qd: (m,) J̇ q̇.
        qdd_min, qdd_max: (n,) soft bounds Q̈_min, Q̈_max (:func:`joint_acceleration_bounds`).
        a_max: hard bound |q̈| <= a_max (``None`` = none).
        slack_weight: w > 0, weight of ½ ‖ω‖² (1 = the seed's eq. (26)).
        damping: μ > 0, regulariser ½ μ² ‖q̈‖².
        solver: a ``qpsolvers`` solver name (see :data:`SOLVERS`).

    Returns:
        :class:`QPResult`.

    Raises:
        ValueError: bad shapes or weights. QPError: the solver found no solution.
    """
    A = np.asarray(J, dtype=float)
    if A.ndim != 2:
        raise ValueError(f"J must be a 2-D matrix, got shape {A.shape}")
    m, n = A.shape
    if not (slack_weight > 0 and damping > 0):
        raise ValueError("slack_weight and damping must be > 0")
    b = _vec(x_ddot, m, "x_ddot") - _vec(Jdot_qd, m, "Jdot_qd")
    lo, hi = _vec(qdd_min, n, "qdd_min"), _vec(qdd_max, n, "qdd_max")
    P = np.zeros((2 * n, 2 * n))
    P[:n, :n] = A.T @ A + damping**2 * np.eye(n)
    P[n:, n:] = slack_weight * np.eye(n)
    c = np.concatenate([-A.T @ b, np.zeros(n)])
    eye = np.eye(n)
    G = np.block([[eye, -eye], [-eye, -eye]])
    h = np.concatenate([hi, -lo])
    finite = np.isfinite(h)
    lb = np.concatenate([np.full(n, -np.inf) if a_max is None else -_vec(a_max, n, "a_max"), np.zeros(n)])
    ub = np.concatenate([np.full(n, np.inf) if a_max is None else _vec(a_max, n, "a_max"), np.full(n, np.inf)])
    big = 1e12  # quadprog needs finite bounds; an "infinite" bound is this large
    lb, ub = np.maximum(lb, -big), np.minimum(ub, big)
    z = qpsolvers.solve_qp(P, c, G[finite], h[finite], lb=lb, ub=ub, solver=solver,
                           **SOLVER_OPTIONS.get(solver, {}))
    if z is None or not np.all(np.isfinite(z)):
        raise QPError(f"QP solver {solver} found no solution")
    qdd, slack = np.asarray(z[:n], dtype=float), np.maximum(np.asarray(z[n:], dtype=float), 0.0)
    viol = float(np.max(np.concatenate([[0.0], lo - qdd, qdd - hi])))
    return QPResult(qdd, slack, float(np.linalg.norm(A @ qdd - b)), viol)
