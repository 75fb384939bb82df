"""Robust computed torque with a boundary layer against bounded model error.

    y = qdd_d + Kd ė + Kp e + w,      u = M̂(q) y + n̂(q, qd)
    z = Dᵀ Q ξ,  ξ = (e, ė),  D = [0; I],  Hᵀ Q + Q H = -P,  H = [[0, I], [-Kp, -Kd]]
    w = ρ z / ||z||  if ||z|| >= ε,   w = ρ z / ε  otherwise (boundary layer of thickness ε)

ρ bounds the effect of the model error on the error dynamics; inside the layer the
discontinuous term becomes linear (no chattering), leaving a bounded error of order ε.

P is free in the theory; 003's P = I gives a sliding line z = 0 far slower than the nominal
error dynamics for Kp = 100, Kd = 20 (slope ~ Kd / Kp = 0.2 1/s), so the default here is
P = blockdiag(Kp, I) (slope Kd / 2 = 10 1/s), and ε is sized for a 1 kHz loop (see RobustGains).

References:
    003 chapter 8 (motion control), robust control solution of Problem 8.13 (ρ = 70, eq. (8.89) of
    the textbook: the formulas there are garbled and rederived here from the Lyapunov function
    V = ξᵀ Q ξ); 002 section 13.6.1 (perturbation δ, eqs. (100)-(105)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_core.params import param


def lyapunov_q(kp: Vec, kd: Vec, p_position: Vec | float = 1.0, p_velocity: float = 1.0) -> NDArray[np.float64]:
    """Solve Hᵀ Q + Q H = -P for the error dynamics matrix H = [[0, I], [-diag(kp), -diag(kd)]].

    Args:
        kp, kd: (n,) positive gains.
        p_position: weight of e in P = blockdiag(diag(p_position), p_velocity I), scalar or (n,).
        p_velocity: weight of ė in P.

    Returns:
        (2n, 2n) symmetric positive definite Q. Per joint (decoupled), z_i = b e_i + c ė_i with
        b = p_e / (2 kp), c = (b + p_v / 2) / kd: the sliding line z = 0 has slope
        λ = b / c = kd p_e / (p_e + kp p_v); P = blockdiag(Kp, I) gives λ = kd / 2, the nominal
        (critically damped) rate for Kd = 2 sqrt(Kp).
    """
    n = kp.shape[0]
    H = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(kp), -np.diag(kd)]])
    m = 2 * n
    eye = np.eye(m)
    # vec(Hᵀ Q + Q H) = (I ⊗ Hᵀ + Hᵀ ⊗ I) vec(Q) with column-major vec
    A = np.kron(eye, H.T) + np.kron(H.T, eye)
    P = np.diag(np.concatenate([np.broadcast_to(np.asarray(p_position, dtype=float), (n,)), np.full(n, p_velocity)]))
    q_vec = np.linalg.solve(A, -P.reshape(-1, order="F"))
    Q = q_vec.reshape(m, m, order="F")
    return 0.5 * (Q + Q.T)


@dataclass(frozen=True)
class RobustGains:
    """Gains of the robust law."""

    kp: tuple[float, ...] = param((100.0,), "Kp per joint [1/s^2]", low=1e-9)
    kd: tuple[float, ...] = param((20.0,), "Kd per joint [1/s]", low=1e-9)
    rho: float = param(70.0, "robustness gain ρ (bound on the perturbation) [rad/s^2]", low=0.0)
    epsilon: float = param(1e-2, "boundary-layer thickness ε on ||z|| (inside: w = ρ z / ε; at 1 kHz keep "
                           "ρ c dt / ε < 1, c = 1/Kd for the default P)", low=1e-12)
    p_position: tuple[float, ...] = param((), "position weight of P per joint (() = Kp)", low=1e-12)
    p_velocity: float = param(1.0, "velocity weight of P", low=1e-12)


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
        p_e = self.kp if not self.gains.p_position else self.gain(self.gains.p_position, "p_position")
        Q = lyapunov_q(self.kp, self.kd, p_e, self.gains.p_velocity)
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
