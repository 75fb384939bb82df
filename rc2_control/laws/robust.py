"""Robust computed torque with a boundary layer against bounded model error.

    y = qdd_d + Kd ė + Kp e + w,      u = M̂(q) y + n̂(q, qd)
    z = Dᵀ Q ξ,  ξ = (e, ė),  D = [0; I],  Hᵀ Q + Q H = -P,  H = [[0, I], [-Kp, -Kd]]
    w = ρ z / ||z||  if ||z|| >= ε,   w = ρ z / ε  otherwise (boundary layer of thickness ε)

ρ bounds the effect of the model error on the error dynamics; inside the layer the
discontinuous term becomes linear (no chattering), leaving a bounded error of order ε.

References:
    003 chapter 8 (motion control), robust control solution of Problem 8.13 (P = I, ρ = 70,
    ε = 0.001, eq. (8.89) of the textbook: the formulas there are garbled and rederived here from
    the Lyapunov function V = ξᵀ Q ξ); 002 section 13.6.1 (perturbation δ, eqs. (100)-(105)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_control.params import param


def lyapunov_q(kp: Vec, kd: Vec, p_scale: float = 1.0) -> NDArray[np.float64]:
    """Solve Hᵀ Q + Q H = -p I for the error dynamics matrix H = [[0, I], [-diag(kp), -diag(kd)]].

    Args:
        kp, kd: (n,) positive gains.
        p_scale: P = p_scale * I.

    Returns:
        (2n, 2n) symmetric positive definite Q.
    """
    n = kp.shape[0]
    H = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(kp), -np.diag(kd)]])
    m = 2 * n
    eye = np.eye(m)
    # vec(Hᵀ Q + Q H) = (I ⊗ Hᵀ + Hᵀ ⊗ I) vec(Q) with column-major vec
    A = np.kron(eye, H.T) + np.kron(H.T, eye)
    q_vec = np.linalg.solve(A, -(p_scale * eye).reshape(-1, order="F"))
    Q = q_vec.reshape(m, m, order="F")
    return 0.5 * (Q + Q.T)


@dataclass(frozen=True)
class RobustGains:
    """Gains of the robust law."""

    kp: tuple[float, ...] = param((100.0,), "Kp per joint [1/s^2]", low=1e-9)
    kd: tuple[float, ...] = param((20.0,), "Kd per joint [1/s]", low=1e-9)
    rho: float = param(70.0, "robustness gain ρ (bound on the perturbation) [rad/s^2]", low=0.0)
    epsilon: float = param(1e-3, "boundary-layer thickness ε on ||z||", low=1e-12)
    p_scale: float = param(1.0, "P = p_scale * I in the Lyapunov equation", low=1e-12)


@register("robust")
class Robust(Law):
    """Robust computed torque with boundary layer (see module docstring).

    Attributes:
        w: the last robustness term, shape (n,) [rad/s^2].
    """

    Gains = RobustGains
    needs_trajectory = True

    def __init__(self, model: RobotModel, gains: RobustGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        Q = lyapunov_q(self.kp, self.kd, self.gains.p_scale)
        n = self.n
        self.Q2T = np.ascontiguousarray(Q[n:, :n])  # Dᵀ Q = [Q21 Q22]
        self.Q22 = np.ascontiguousarray(Q[n:, n:])
        self.w = np.zeros(n)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        e = ref.q - q
        ed = ref.qd - qd
        z = self.Q2T @ e + self.Q22 @ ed
        nz = float(np.linalg.norm(z))
        rho, eps = self.gains.rho, self.gains.epsilon
        self.w[:] = z * (rho / nz if nz >= eps else rho / eps)
        y = ref.qdd + self.kd * ed + self.kp * e + self.w
        u = self.model.inverse_dynamics(q, qd, y)
        u += self.fv * qd
        self.feedforward[:] = u
        if ref.tau_ff is not None:
            u += ref.tau_ff
        return u
