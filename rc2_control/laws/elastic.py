"""The regulator of robots with elastic joints: PD on the motor side with gravity compensation (002 §5.8.3).

    θ_d = q_d + K⁻¹ g(q_d),     τ = K_P (θ_d − θ) − K_D θ̇ + g(q_d),

fed back from the motor positions θ and velocities θ̇ only (``motor_side = True``: the controller node
hands them over with :meth:`ElasticPdGravityLaw.set_motor_state` before each step, from the simulator's
``motor_states``). The analysis, the stability condition and the pure model: :mod:`rc2_control.elastic`.
Without a motor state (a rigid robot) θ = q; without a stiffness (gains or robot description) K = ∞, θ_d = q_d.

References:
    002 §5.8.3 (elastic joints), eq. (93) (PD + gravity compensation), §5.6.2 (gravity gradient bound).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rc2_control.elastic import regulation_margin
from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_core.params import param
from rc2_core.robots import load_robot_spec


@dataclass(frozen=True)
class ElasticPdGravityGains:
    """Gains of ``elastic_pd_gravity`` (``gains.*``)."""

    kp: tuple[float, ...] = param((200.0,), "motor-side K_P per joint [N m/rad]", low=0.0)
    kd: tuple[float, ...] = param((30.0,), "motor-side K_D per joint [N m s/rad]", low=0.0)
    stiffness: tuple[float, ...] = param((), "believed joint stiffness K per joint [N m/rad] (() = the robot "
                                         "description's elastic.stiffness)", low=1e-9)


def _described_stiffness(model: RobotModel) -> tuple[float, ...]:
    """K of the robot description's ``elastic:`` block (config/robots/NAME.yaml); (inf,) = rigid joints."""
    try:
        block = load_robot_spec(model.name).extra.get("elastic")
    except ValueError:
        block = None
    if not isinstance(block, dict) or "stiffness" not in block:
        return (math.inf,)  # rigid: θ = q, θ_d = q_d, the law is PD + g(q_d) (002 eq. (93) with g at the goal)
    return tuple(float(k) for k in block["stiffness"])


@register("elastic_pd_gravity")
class ElasticPdGravityLaw(Law):
    """Motor-side PD + gravity compensation for elastic joints (see module docstring).

    Attributes:
        margin: λ_min([[K, −K], [−K, K + K_P]]) − α (> 0: the sufficient stability condition holds).
    """

    Gains = ElasticPdGravityGains
    motor_side = True

    def __init__(self, model: RobotModel, gains: ElasticPdGravityGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        self.K = self.gain(self.gains.stiffness or _described_stiffness(model), "stiffness")
        alpha = model.gravity_gradient_bound()
        # rigid joints (K = inf): the PD + constant gravity compensation condition λ_min(K_P) > α
        self.margin = (regulation_margin(self.K, self.kp, alpha) if np.isfinite(self.K).all()
                       else float(self.kp.min() - alpha))
        self.theta: Vec | None = None
        self.theta_dot: Vec | None = None
        self.theta_d = np.zeros(self.n)

    def set_motor_state(self, theta: Vec, theta_dot: Vec) -> None:
        self.theta, self.theta_dot = theta, theta_dot

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        th = q if self.theta is None else self.theta
        thd = qd if self.theta_dot is None else self.theta_dot
        g_d = self.model.gravity(ref.q)
        self.theta_d = ref.q + g_d / self.K
        self.feedforward[:] = g_d
        return np.asarray(self.kp * (self.theta_d - th) - self.kd * thd + g_d, dtype=float)

    def status(self) -> dict[str, float]:
        return {"stability_margin": self.margin}
