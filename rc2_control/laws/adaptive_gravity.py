"""Adaptive gravity compensation: regulation (002 eqs. (115)-(117)) and the reduced-state tracking law
(002 §14.3.3), with the persistent-excitation condition reported.

The gravity term is linear in a few coefficients, g(q) = G(q) a_g (002 eq. (115)); G is the gravity part
of the regressor, Y(q, 0, 0), reduced to its independent columns (:func:`gravity_basis`). Two laws:

* ``adaptive_gravity`` (regulation to a constant q_d, e = q_d − q):

      u = G(q) â_g + K_P e − K_D q̇                                          (002 eq. (116))
      â̇_g = γ Gᵀ(q) (2 e / (1 + 2 ‖e‖²) − β q̇)                                (002 eq. (117))

* ``adaptive_gravity_tracking`` (the inertial coefficients a_m known, only a_g adapted: the reduced-state
  version of the Slotine-Li law, q̇_r = q̇_d + Λ e, Λ = K_D⁻¹ K_P):

      u = M(q) q̈_r + S(q, q̇) q̇_r + F̂_v q̇_r + G(q) â_g + K_P e + K_D ė
      â̇_g = Γ Gᵀ(q) (q̇_r − q̇)

Persistent excitation: the estimate converges to the true a_g only if the motion keeps ∫ Gᵀ G dt
positive definite (002 §14.2.1: "a squared motion integral should always be positive bounded from
below"). Each law keeps the windowed average Φ = ⟨Gᵀ(q) G(q)⟩ (exponential window ``pe_window_s``) and
reports λ_min(Φ) / λ_max(Φ) in :meth:`status` (``pe_ratio``): 0 at a set-point whenever a_g has more
entries than the robot has joints, so regulation recovers g(q_d), not a_g.

References:
    002 §14.2.1 (persistent excitation), §14.3 (eqs. (114)-(117)), §14.3.3 (reduced-state law).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rc2_control.dynamics_extras import BaseParameters, base_parameters
from rc2_control.laws.adaptive import slotine_li_regressor
from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_core.params import param


def gravity_basis(model: RobotModel) -> BaseParameters:
    """The independent gravity coefficients: g(q) = G(q) a_g with G = Y(q, 0, 0)[:, independent]."""
    zero = np.zeros(model.nv)
    lo, hi = np.maximum(model.lower_limit, -np.pi), np.minimum(model.upper_limit, np.pi)
    return base_parameters(model, sampler=lambda r: (r.uniform(lo, hi), zero, zero))


@dataclass(frozen=True)
class AdaptiveGravityGains:
    """Gains of the adaptive gravity laws."""

    kp: tuple[float, ...] = param((100.0,), "K_P per joint [N m/rad]", low=1e-9)
    kd: tuple[float, ...] = param((20.0,), "K_D per joint [N m s/rad]", low=1e-9)
    gamma: float = param(1.0, "adaptation gain γ (Γ = γ I)", low=0.0)
    beta: float = param(0.5, "velocity weight β of eq. (117) (regulation law only)", low=0.0)
    initial: str = param("zero", "initial estimate: zero | model (the believed model's a_g)",
                         choices=("zero", "model"))
    pe_window_s: float = param(2.0, "window of the persistent-excitation average [s]", low=1e-3)


class _AdaptiveGravity(Law):
    Gains = AdaptiveGravityGains

    def __init__(self, model: RobotModel, gains: AdaptiveGravityGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        self.basis = gravity_basis(model)
        self.a_model = self.basis.values(model.parameters())
        self.estimate = np.zeros(self.basis.count)
        self.pe = np.zeros((self.basis.count, self.basis.count))
        self._zero = np.zeros(self.n)
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.estimate = self.a_model.copy() if self.gains.initial == "model" else np.zeros(self.basis.count)
        self.pe = np.zeros((self.basis.count, self.basis.count))
        self._t_prev: float | None = None

    def G(self, q: Vec) -> Vec:
        """G(q) (n, p_g) with g(q) = G(q) a_g."""
        return self.basis.regressor(self.model.regressor(q, self._zero, self._zero))

    def _dt(self, t: float) -> float:
        dt = 0.0 if self._t_prev is None or t <= self._t_prev else t - self._t_prev
        self._t_prev = t
        return dt

    def _update_pe(self, G: Vec, dt: float) -> None:
        w = min(1.0, dt / self.gains.pe_window_s) if self.pe.any() else 1.0
        self.pe += w * (G.T @ G - self.pe)

    def pe_ratio(self) -> float:
        """λ_min / λ_max of the windowed ⟨Gᵀ G⟩ (0 = not persistently exciting)."""
        ev = np.linalg.eigvalsh(self.pe)
        return float(max(ev[0], 0.0) / ev[-1]) if ev[-1] > 0 else 0.0

    def estimate_vector(self) -> Vec:
        return self.estimate

    def status(self) -> dict[str, float]:
        return {"pe_ratio": self.pe_ratio(), "estimate_error_norm": float(np.linalg.norm(self.estimate - self.a_model))}


@register("adaptive_gravity")
class AdaptiveGravity(_AdaptiveGravity):
    """u = G(q) â_g + K_P e − K_D q̇, â̇_g = γ Gᵀ (2e / (1 + 2‖e‖²) − β q̇), 002 eqs. (116)-(117)."""

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        dt = self._dt(t)
        G = self.G(q)
        e = ref.q - q
        self._update_pe(G, dt)
        self.estimate += dt * self.gains.gamma * (G.T @ (2.0 * e / (1.0 + 2.0 * float(e @ e)) - self.gains.beta * qd))
        self.feedforward[:] = G @ self.estimate
        return self.feedforward + self.kp * e - self.kd * qd


@register("adaptive_gravity_tracking")
class AdaptiveGravityTracking(_AdaptiveGravity):
    """Reduced-state adaptive tracking (a_m known, a_g adapted), 002 §14.3.3 (module docstring)."""

    needs_trajectory = True

    def __init__(self, model: RobotModel, gains: AdaptiveGravityGains | None = None) -> None:
        super().__init__(model, gains)
        self.inertial = model.with_gravity((0.0, 0.0, 0.0))
        self.a_m = self.inertial.parameters()
        self.lam = self.kp / self.kd

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        dt = self._dt(t)
        e, ed = ref.q - q, ref.qd - qd
        qd_r = ref.qd + self.lam * e
        qdd_r = ref.qdd + self.lam * ed
        G = self.G(q)
        self._update_pe(G, dt)
        self.estimate += dt * self.gains.gamma * (G.T @ (qd_r - qd))
        known = slotine_li_regressor(self.inertial, q, qd, qd_r, qdd_r) @ self.a_m + self.fv * qd_r
        self.feedforward[:] = known + G @ self.estimate
        return self.feedforward + self.kp * e + self.kd * ed
