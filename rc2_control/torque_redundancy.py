"""Redundancy resolution at torque level (pure numpy): the torque-optimal solutions of 002 §3.

A redundant arm (task dimension m < n joints) executing a task acceleration must satisfy

    J(q) q̈ = ẍ,   ẍ = r̈ − J̇(q) q̇                                                  (002 eq. (21))

with the dynamics M(q) q̈ + n(q, q̇) = τ (n = C q̇ + g). Substituting q̈ = M⁻¹ (τ − n) gives a linear
constraint on the torque, A τ = b with A = J M⁻¹ and b = ẍ + J M⁻¹ n, and each quadratic torque norm
½ τᵀ W τ picks one solution (the linear-quadratic problem of 002 §3.1, solution
x = x₀ + W⁻¹ Aᵀ (A W⁻¹ Aᵀ)⁻¹ (b − A x₀), :func:`lq_solve`):

* W = I, minimum ‖τ‖²:         τ = (J M⁻¹)^# (ẍ + J M⁻¹ n)            (:func:`min_torque_norm`);
* W = M⁻², minimum ‖τ‖²_{M⁻²}: τ = M J^# (ẍ + J M⁻¹ n)                (:func:`min_torque_norm_minv2`);
* W = M⁻¹, minimum ‖τ‖²_{M⁻¹}: τ = Jᵀ (J M⁻¹ Jᵀ)⁻¹ (ẍ + J M⁻¹ n)      (:func:`min_torque_norm_minv`).

The seed's printed formulas lose their minus signs ("r̈ J̇ q̇"); they are derived again here and the
tests check each one against its KKT conditions. The plain torque norm is known to build up torque
on long trajectories (the self-motion it leaves is not damped); the weighted norms behave
(002 §3, "good for short trajectories, otherwise it can lead to torque oscillations").

References:
    002 §3 (eq. (21) and the three torque norms), §3.1 and eqs. (22)-(25) (linear-quadratic problem).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from rc2_control.redundancy import pinv

Array = NDArray[np.float64]

#: Torque norms of 002 §3, by name: "I" (‖τ‖²), "Minv2" (‖τ‖²_{M⁻²}), "Minv" (‖τ‖²_{M⁻¹}).
TORQUE_NORMS = ("I", "Minv2", "Minv")


def _mat(A: Array | Sequence[Sequence[float]], name: str) -> Array:
    X = np.asarray(A, dtype=float)
    if X.ndim == 1:
        X = X.reshape(1, -1)
    if X.ndim != 2 or not np.all(np.isfinite(X)):
        raise ValueError(f"{name} must be a finite 2-D matrix, got shape {X.shape}")
    return X


def _vec(v: Array | Sequence[float], n: int, name: str) -> Array:
    x = np.asarray(v, dtype=float).reshape(-1)
    if x.shape[0] != n or not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be {n} finite numbers, got {x.tolist()}")
    return x


def lq_solve(J: Array, y: Array, W: Array | None = None, x0: Array | None = None) -> Array:
    """Solution of min ½ (x − x₀)ᵀ W (x − x₀) subject to J x = y (the linear-quadratic problem).

    x = x₀ + W⁻¹ Jᵀ (J W⁻¹ Jᵀ)⁻¹ (y − J x₀) = J_W^# y + (I − J_W^# J) x₀, J of full row rank m.

    Args:
        J: (m, n) constraint matrix. y: (m,) right-hand side.
        W: (n, n) symmetric positive definite weight (``None`` = identity).
        x0: (n,) preferred point (``None`` = zeros).

    Returns:
        (n,) x.

    Raises:
        ValueError: bad shapes, W not positive definite, or J W⁻¹ Jᵀ singular (J rank deficient).

    References:
        002 §3.1 (steps 1-4), eqs. (22)-(25) (velocity case: x = q̇, y = ṙ).
    """
    A = _mat(J, "J")
    m, n = A.shape
    yv = _vec(y, m, "y")
    xv = np.zeros(n) if x0 is None else _vec(x0, n, "x0")
    if W is None:
        W_inv = np.eye(n)
    else:
        Wm = _mat(W, "W")
        if Wm.shape != (n, n):
            raise ValueError(f"W must be {n}x{n}, got {Wm.shape}")
        Wm = 0.5 * (Wm + Wm.T)
        try:
            L = np.linalg.cholesky(Wm)
        except np.linalg.LinAlgError as exc:
            raise ValueError("W must be positive definite") from exc
        L_inv = np.linalg.inv(L)
        W_inv = L_inv.T @ L_inv
    G = A @ W_inv @ A.T
    if np.linalg.cond(G) > 1e12:
        raise ValueError("J W⁻¹ Jᵀ is singular: J must have full row rank (a singular configuration)")
    lam = np.linalg.solve(G, yv - A @ xv)
    return np.asarray(xv + W_inv @ A.T @ lam, dtype=float)


def torque_constraint(J: Array, M: Array, n_vec: Array, x_ddot: Array) -> tuple[Array, Array]:
    """The task constraint on the torque: A τ = b with A = J M⁻¹, b = ẍ + J M⁻¹ n.

    Args:
        J: (m, n) task Jacobian. M: (n, n) inertia matrix. n_vec: (n,) n(q, q̇) = C q̇ + g.
        x_ddot: (m,) ẍ = r̈ − J̇ q̇ (desired task acceleration minus the velocity term).

    Returns:
        (A (m, n), b (m,)).

    References:
        002 eq. (21) with q̈ = M⁻¹ (τ − n) (002 eq. (31)).
    """
    A = _mat(J, "J")
    m, n = A.shape
    Mm = _mat(M, "M")
    if Mm.shape != (n, n):
        raise ValueError(f"M must be {n}x{n}, got {Mm.shape}")
    Minv = np.linalg.inv(Mm)
    AM = A @ Minv
    b = _vec(x_ddot, m, "x_ddot") + AM @ _vec(n_vec, n, "n")
    return AM, b


def min_torque_norm(J: Array, M: Array, n_vec: Array, x_ddot: Array) -> Array:
    """τ minimising ½ ‖τ‖² subject to J q̈ = ẍ: τ = (J M⁻¹)^# (ẍ + J M⁻¹ n), shape (n,).

    References:
        002 §3, first torque norm ("good for short trajectories").
    """
    A, b = torque_constraint(J, M, n_vec, x_ddot)
    return np.asarray(pinv(A) @ b, dtype=float)


def min_torque_norm_minv2(J: Array, M: Array, n_vec: Array, x_ddot: Array) -> Array:
    """τ minimising ½ ‖τ‖²_{M⁻²} = ½ ‖M⁻¹ τ‖² subject to J q̈ = ẍ: τ = M J^# (ẍ + J M⁻¹ n), shape (n,).

    Equivalently M⁻¹ τ = q̈ + M⁻¹ n is the minimum-norm solution of J (M⁻¹ τ) = b.

    References:
        002 §3, second torque norm (squared inverse inertia weighted, "to be preferred").
    """
    _, b = torque_constraint(J, M, n_vec, x_ddot)
    Mm = _mat(M, "M")
    return np.asarray(Mm @ pinv(_mat(J, "J")) @ b, dtype=float)


def min_torque_norm_minv(J: Array, M: Array, n_vec: Array, x_ddot: Array) -> Array:
    """τ minimising ½ ‖τ‖²_{M⁻¹} subject to J q̈ = ẍ: τ = Jᵀ (J M⁻¹ Jᵀ)⁻¹ (ẍ + J M⁻¹ n), shape (n,).

    This is the torque of the dynamically consistent (Khatib) Cartesian control, τ = Jᵀ F with F the
    task force of the operational-space inertia Λ = (J M⁻¹ Jᵀ)⁻¹.

    References:
        002 §3, third torque norm (inverse inertia weighted).
    """
    A, b = torque_constraint(J, M, n_vec, x_ddot)
    Jm = _mat(J, "J")
    return np.asarray(Jm.T @ np.linalg.solve(A @ Jm.T, b), dtype=float)


def torque_weight(M: Array, norm: str) -> Array:
    """The weight W of the quadratic torque norm ½ τᵀ W τ named ``norm`` (one of :data:`TORQUE_NORMS`)."""
    Mm = _mat(M, "M")
    if norm == "I":
        return np.eye(Mm.shape[0])
    Minv = np.linalg.inv(Mm)
    if norm == "Minv":
        return np.asarray(Minv, dtype=float)
    if norm == "Minv2":
        return np.asarray(Minv @ Minv, dtype=float)
    raise ValueError(f"unknown torque norm {norm!r} (known: {', '.join(TORQUE_NORMS)})")


def torque_optimal(J: Array, M: Array, n_vec: Array, x_ddot: Array, norm: str = "Minv2") -> Array:
    """The torque-optimal solution for the norm named ``norm`` ("I", "Minv2" or "Minv"), shape (n,)."""
    if norm == "I":
        return min_torque_norm(J, M, n_vec, x_ddot)
    if norm == "Minv2":
        return min_torque_norm_minv2(J, M, n_vec, x_ddot)
    if norm == "Minv":
        return min_torque_norm_minv(J, M, n_vec, x_ddot)
    raise ValueError(f"unknown torque norm {norm!r} (known: {', '.join(TORQUE_NORMS)})")


def acceleration_lq(J: Array, M: Array, n_vec: Array, x_ddot: Array, qdd0: Array,
                    W: Array | None = None) -> Array:
    """Torque of the acceleration-level LQ problem min ½ (q̈ − q̈₀)ᵀ W (q̈ − q̈₀), J q̈ = ẍ.

    q̈ = q̈₀ + W⁻¹ Jᵀ (J W⁻¹ Jᵀ)⁻¹ (ẍ − J q̈₀) (002 §3.1 with x = q̈, y = r̈ − J̇ q̇), then τ = M q̈ + n.
    With q̈₀ = −K q̇ the self-motion is damped (the remedy for the torque build-up of the plain norm).

    Args:
        J, M, n_vec, x_ddot: as :func:`torque_constraint`. qdd0: (n,) preferred acceleration.
        W: (n, n) weight (``None`` = identity).

    Returns:
        (n,) τ.

    References:
        002 §3.1, eqs. (22)-(25) at acceleration level.
    """
    Mm = _mat(M, "M")
    qdd = lq_solve(J, x_ddot, W, qdd0)
    return np.asarray(Mm @ qdd + _vec(n_vec, Mm.shape[0], "n"), dtype=float)
