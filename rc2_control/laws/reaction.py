"""Reaction laws used after a collision is detected (the controller's ``reaction`` parameter).

``hold`` reuses ``pd_gravity`` at the position where the collision was detected and ``float`` is
``gravity_compensation``; ``reflex`` is here: the arm yields in the direction of the external
torque estimated by the momentum residual.

References:
    002 section 20.2-20.3 (generalized momentum residual r ≈ τ_ext); the reflex strategy
    τ = g(q) + K_R r of De Luca et al. (collision detection and safe reaction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_core.params import param


@dataclass(frozen=True)
class ReflexGains:
    """Gains of the reflex reaction."""

    k_r: tuple[float, ...] = param((1.0,), "gain on the residual K_R per joint [-]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "joint damping Kd [N m s/rad]", low=0.0)


@register("reflex")
class Reflex(Law):
    """u = ĝ(q) + K_R r - Kd qd: retract along the residual (external torque) direction.

    ``ref.residual`` carries r (the latest /collision/residual). With K_R > 0 the commanded torque
    pushes the arm the way the contact pushes it, i.e. away from the obstacle, with damping.
    """

    Gains = ReflexGains

    def __init__(self, model: RobotModel, gains: ReflexGains | None = None) -> None:
        super().__init__(model, gains)
        self.k_r = self.gain(self.gains.k_r, "k_r")
        self.kd = self.gain(self.gains.kd, "kd")
        self._u = np.zeros(self.n)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        self.feedforward[:] = self.model.gravity(q)
        u = self._u
        np.multiply(self.k_r, ref.residual, out=u)
        u -= self.kd * qd
        u += self.feedforward
        return u
