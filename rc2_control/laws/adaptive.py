"""Adaptive control (Slotine-Li) with the model's linear parametrisation.

    qd_r = qd_d + Λ e,  qdd_r = qdd_d + Λ ė,  s = qd_r - qd,  Λ = Kd⁻¹ Kp
    u = Y(q, qd, qd_r, qdd_r) â + Kd s        (= M̂ qdd_r + Ŝ qd_r + ĝ + Kp e + Kd ė, eq. (110))
    â' = Γ Yᵀ s                                (eq. (111))

Y(q, qd, qd_r, qdd_r) a = M(q) qdd_r + S(q, qd) qd_r + g(q) is built from the standard regressor
R(q, v, a) (R a_p = M a + S(q, v) v + g) by polarisation, since S(q, v) w is symmetric bilinear in
(v, w) for the Christoffel S: S(q, v) w = ½ [h(v + w) - h(v) - h(w)], h(v) = S(q, v) v.

Two parametrisations: ``all`` adapts every dynamic parameter; ``payload`` adapts only the mass
of a point payload at the end-effector frame, a = a_nominal + d m̂ with d = ∂a/∂m obtained from
the model (``with_payload(1).parameters() - parameters()``; the parameters are linear in m).

References:
    002 section 14, eqs. (110)-(111), Th. 4; 003 Problem 8.14 (adaptive control of a load mass,
    Δπ1 = a1 mL, Δπ3 = a2 mL).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_core.params import param


def slotine_li_regressor(model: RobotModel, q: Vec, qd: Vec, qd_r: Vec, qdd_r: Vec) -> Vec:
    """Y with Y a = M(q) qdd_r + S(q, qd) qd_r + g(q) (see module docstring), shape (n, p)."""
    zero = np.zeros_like(q)
    Y = model.regressor(q, zero, qdd_r)  # M qdd_r + g
    Y += 0.5 * (model.regressor(q, qd + qd_r, zero) - model.regressor(q, qd, zero)
                - model.regressor(q, qd_r, zero) + model.regressor(q, zero, zero))
    return Y


@dataclass(frozen=True)
class AdaptiveGains:
    """Gains of the Slotine-Li adaptive law."""

    kp: tuple[float, ...] = param((100.0,), "Kp per joint [N m/rad] (Λ = Kd⁻¹ Kp)", low=1e-9)
    kd: tuple[float, ...] = param((20.0,), "Kd per joint [N m s/rad]", low=1e-9)
    gamma: tuple[float, ...] = param((1.0,), "adaptation gain Γ (diagonal; one value or one per parameter)", low=0.0)
    parameters: str = param("payload", "what is adapted: payload (end-effector point mass) | all",
                            choices=("payload", "all"))
    initial_payload: float = param(0.0, "initial payload estimate [kg] (payload mode)")


@register("adaptive")
class Adaptive(Law):
    """Slotine-Li adaptive tracking law (see module docstring).

    Attributes:
        estimate: current parameter estimate â: (1,) payload mass [kg] or (p,) dynamic parameters.
    """

    Gains = AdaptiveGains
    needs_trajectory = True

    def __init__(self, model: RobotModel, gains: AdaptiveGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        self.lam = self.kp / self.kd
        self.a_nominal = model.parameters()
        if self.gains.parameters == "payload":
            self.direction = model.with_payload(1.0).parameters() - self.a_nominal
            n_par = 1
        else:
            self.direction = np.zeros(0)
            n_par = self.a_nominal.shape[0]
        g = np.asarray(self.gains.gamma, dtype=float)
        if g.shape[0] not in (1, n_par):
            raise ValueError(f"adaptive: gains.gamma: expected 1 or {n_par} values, got {g.shape[0]}")
        self.gamma = np.full(n_par, float(g[0])) if g.shape[0] == 1 else g
        self.estimate = np.zeros(n_par)
        self.reset()

    def reset(self) -> None:
        super().reset()
        if self.gains.parameters == "payload":
            self.estimate[:] = self.gains.initial_payload
        else:
            self.estimate[:] = self.a_nominal
        self._t_prev: float | None = None

    @property
    def payload_estimate(self) -> float:
        """Estimated payload mass [kg] (payload mode), else NaN."""
        return float(self.estimate[0]) if self.gains.parameters == "payload" else float("nan")

    def status(self) -> dict[str, float]:
        if self.gains.parameters == "payload":
            return {"payload_estimate": self.payload_estimate}
        return {"parameter_norm": float(np.linalg.norm(self.estimate))}

    def estimate_vector(self) -> Vec:
        return self.estimate

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        e = ref.q - q
        ed = ref.qd - qd
        qd_r = ref.qd + self.lam * e
        qdd_r = ref.qdd + self.lam * ed
        s = qd_r - qd
        Y = slotine_li_regressor(self.model, q, qd, qd_r, qdd_r)
        if self.gains.parameters == "payload":
            y_m = Y @ self.direction  # (n,) regressor of the payload mass
            ff = Y @ self.a_nominal + y_m * self.estimate[0]
            grad = np.array([y_m @ s])
        else:
            ff = Y @ self.estimate
            grad = Y.T @ s
        ff += self.fv * qd_r
        self.feedforward[:] = ff
        if self._t_prev is not None and t > self._t_prev:
            self.estimate += (t - self._t_prev) * self.gamma * grad
        self._t_prev = t
        u: Vec = ff + self.kd * s
        if ref.tau_ff is not None:
            u += ref.tau_ff
        return u
