"""Kinematics of 003 ch. 2-3 not covered by rc2_control.kinematics: a closed chain (the parallelogram arm)
and the error bound of CLIK with the Jacobian transpose.

**Parallelogram arm** (003 ch. 2, the closed chain of Fig. 2.20 and (S2.1)). Branch ′ is an open 3R chain
(joints ϑ1′, ϑ2′, ϑ3′, links a1, a2, and link 3′ of length a3 carrying the end effector); branch ″ is one
link of length a2 (joint ϑ1″ at the same base point O). The chain closes at the point C that lies on link
3′ at distance a1 from joint 3′ and at the tip of link 1″. With A, B the joints 2′, 3′, OABC is a
parallelogram: OA ∥ CB (length a1) and AB ∥ OC (length a2). Only ϑ1′ and ϑ1″ are actuated; the closure
gives the passive joints

    ϑ2′ = ϑ1″ − ϑ1′,   ϑ3′ = π − ϑ2′                                        (cf. 003 (S2.1))

and the end effector p_e = (a1 − a3) u(ϑ1′) + a2 u(ϑ1″), u(ϑ) = (cos ϑ, sin ϑ): a combination of the two
actuated angles only (the seed's formulas are garbled; derived again here and checked against the open
chain's forward kinematics). A general closed chain is handled the same way: constraints h(q_a, q_p) = 0
solved for the passive joints by Newton (:func:`solve_closure`), and the actuated-joint Jacobian by the
implicit function theorem, J = J_a − J_p H_p⁻¹ H_a (:func:`closed_chain_jacobian`).

**CLIK with the Jacobian transpose** (003 ch. 3, eq. (3.76), q̇ = J_Aᵀ K e): with V = ½ eᵀ K e,
V̇ = eᵀ K ẋ_d − eᵀ K J_A J_Aᵀ K e <= λmax(K) ‖e‖ ẋ_d,max − λmin²(K) σ_r²(J_A) ‖e‖², so V decreases
whenever ‖e‖ > ρ = λmax(K) ẋ_d,max / (λmin²(K) σ_r²(J_A)) (the manual: "the quadratic term in the error
prevails over the linear term as long as ..."), and the error ends within the level set of V through
that ball: ‖e‖ <= ρ sqrt(λmax(K) / λmin(K)) (:func:`clik_transpose_error_bound`).

References:
    003 ch. 2 (closed chains, the parallelogram arm, (S2.1)); 003 ch. 3 (eq. (3.76), error bound of the
    Jacobian transpose algorithm).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rc2_control.kinematics import planar_dh

Array = NDArray[np.float64]


def _u(theta: float) -> Array:
    return np.array([np.cos(theta), np.sin(theta)])


@dataclass(frozen=True)
class ParallelogramArm:
    """The parallelogram arm (module docstring): actuated q = (ϑ1′, ϑ1″), link lengths a1, a2, a3 [m]."""

    a1: float = 0.5
    a2: float = 0.6
    a3: float = 0.9

    def __post_init__(self) -> None:
        if min(self.a1, self.a2, self.a3) <= 0:
            raise ValueError("link lengths must be > 0")

    def passive(self, q: Array) -> Array:
        """(ϑ2′, ϑ3′) from the closure of the parallelogram [rad]."""
        t2 = float(q[1] - q[0])
        return np.array([t2, np.pi - t2])

    def branch_angles(self, q: Array) -> Array:
        """Joint angles (ϑ1′, ϑ2′, ϑ3′) of the open branch ′."""
        return np.concatenate([[q[0]], self.passive(q)])

    def fk(self, q: Array) -> Array:
        """End-effector position p_e = (a1 − a3) u(ϑ1′) + a2 u(ϑ1″) (2,) [m]."""
        return np.asarray((self.a1 - self.a3) * _u(float(q[0])) + self.a2 * _u(float(q[1])), dtype=float)

    def jacobian(self, q: Array) -> Array:
        """∂p_e/∂(ϑ1′, ϑ1″) (2, 2)."""
        t1, t2 = float(q[0]), float(q[1])
        d1, d2 = np.array([-np.sin(t1), np.cos(t1)]), np.array([-np.sin(t2), np.cos(t2)])
        return np.column_stack([(self.a1 - self.a3) * d1, self.a2 * d2])

    def closure(self, q_act: Array, q_passive: Array) -> Array:
        """h = C via branch ′ − C via branch ″ (2,) [m]: zero on a closed chain.

        C via branch ′ is the tip of the open 3R chain (a1, a2, a1) with joints (ϑ1′, ϑ2′, ϑ3′) (standard DH);
        via branch ″ it is a2 u(ϑ1″).
        """
        chain = planar_dh([self.a1, self.a2, self.a1])
        c1 = chain.position(np.concatenate([[q_act[0]], q_passive]))[:2]
        return np.asarray(c1 - self.a2 * _u(float(q_act[1])), dtype=float)

    def ee_open_chain(self, q_act: Array, q_passive: Array) -> Array:
        """End effector as the tip of the open branch ′ (a1, a2, a3) (2,): p_e for a closed chain."""
        return np.asarray(planar_dh([self.a1, self.a2, self.a3]).position(
            np.concatenate([[q_act[0]], q_passive]))[:2], dtype=float)


def numerical_jacobian(f: Callable[[Array], Array], x: Array, h: float = 1e-7) -> Array:
    """Central-difference Jacobian of f at x (m, n)."""
    x = np.asarray(x, dtype=float)
    cols = []
    for i in range(x.shape[0]):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.column_stack(cols)


def solve_closure(h: Callable[[Array, Array], Array], q_act: Array, q_passive0: Array, tol: float = 1e-12,
                  max_iter: int = 100, max_step: float = 0.3) -> Array:
    """Passive joints of a closed chain: Newton on h(q_a, q_p) = 0 from the guess q_p0 (numerical H_p).

    Raises:
        ValueError: no convergence (a singular closure or a guess in another assembly mode far away).
    """
    qp = np.asarray(q_passive0, dtype=float).copy()
    for _ in range(max_iter):
        r = h(q_act, qp)
        if float(np.linalg.norm(r)) < tol:
            return qp
        Hp = numerical_jacobian(lambda x: h(q_act, x), qp)
        step = np.linalg.lstsq(Hp, r, rcond=None)[0]
        size = float(np.abs(step).max())
        qp = qp - (step if size <= max_step else step * (max_step / size))  # a bounded Newton step
    raise ValueError(f"closure did not converge (|h| = {np.linalg.norm(h(q_act, qp)):.3g})")


def closed_chain_jacobian(J_a: Array, J_p: Array, H_a: Array, H_p: Array) -> Array:
    """Actuated-joint Jacobian of a closed chain, J = J_a − J_p H_p⁻¹ H_a (implicit function theorem).

    Args:
        J_a, J_p: ∂x/∂q_a, ∂x/∂q_p of the task through the open chain. H_a, H_p: ∂h/∂q_a, ∂h/∂q_p of the
            closure constraints (H_p square and invertible away from closure singularities).
    """
    return np.asarray(J_a - J_p @ np.linalg.solve(H_p, H_a), dtype=float)


def clik_transpose_error_bound(K: Array, xd_max: float, sigma_min: float) -> tuple[float, float]:
    """(ρ, ultimate bound) of the Jacobian-transpose CLIK error (module docstring).

    Args:
        K: (m, m) symmetric positive definite gain (or (m,) diagonal). xd_max: max ‖ẋ_d‖ [m/s].
        sigma_min: lower bound of the smallest singular value of J_A along the motion.

    Returns:
        ρ = λmax ẋ_max / (λmin² σ²) (V̇ < 0 outside it) and ρ sqrt(λmax/λmin) (the error's ultimate bound).

    References:
        003 ch. 3 (error bound of the Jacobian transpose algorithm, eq. (3.76)).
    """
    Km = np.diag(K) if np.ndim(K) == 1 else np.asarray(K, dtype=float)
    ev = np.linalg.eigvalsh(0.5 * (Km + Km.T))
    if ev[0] <= 0 or sigma_min <= 0:
        raise ValueError("K must be positive definite and sigma_min > 0")
    rho = float(ev[-1] * xd_max / (ev[0] ** 2 * sigma_min**2))
    return rho, float(rho * np.sqrt(ev[-1] / ev[0]))
