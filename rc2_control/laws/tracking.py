"""Trajectory-tracking laws: inverse-dynamics feed-forward + PD, computed torque, passivity-based.

``e = q_d - q``, ``ė = qd_d - qd``; hats are the believed model (``self.model``) and the believed
viscous friction ``self.fv`` (n̂ = Ĉ qd + ĝ + F̂_v qd). ``ref.tau_ff``, when given, is added to
every torque command as an extra feed-forward.

References:
    002 section 13, eqs. (84)-(91).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_core.params import param


@dataclass(frozen=True)
class TrackingGains:
    """PD gains of a tracking law (per joint, or one value for all)."""

    kp: tuple[float, ...] = param((100.0,), "proportional gain Kp per joint [1/s^2 for (86)-(88), N m/rad else]",
                                  low=0.0)
    kd: tuple[float, ...] = param((20.0,), "derivative gain Kd per joint [1/s for (86)-(88), N m s/rad else]",
                                  low=0.0)


class _Tracking(Law):
    Gains = TrackingGains
    needs_trajectory = True

    def __init__(self, model: RobotModel, gains: TrackingGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        self._u = np.zeros(self.n)
        self._zero = np.zeros(self.n)

    def desired_torque(self, ref: Reference) -> Vec:
        """û_d = M̂(q_d) qdd_d + n̂(q_d, qd_d) (+ F̂_v qd_d), 002 eq. (84)."""
        ud = self.model.inverse_dynamics(ref.q, ref.qd, ref.qdd)
        ud += self.fv * ref.qd
        return ud

    def add_ff(self, u: Vec, ref: Reference) -> Vec:
        if ref.tau_ff is not None:
            u += ref.tau_ff
        return u


@register("feedforward_pd")
class FeedforwardPd(_Tracking):
    """u = û_d + Kp e + Kd ė, 002 eq. (85) (inverse-dynamics feed-forward + PD)."""

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        self.feedforward[:] = self.desired_torque(ref)
        u = self._u
        np.multiply(self.kp, ref.q - q, out=u)
        u += self.kd * (ref.qd - qd)
        u += self.feedforward
        return self.add_ff(u, ref)


@register("feedforward_variable_pd")
class FeedforwardVariablePd(_Tracking):
    """u = û_d + M̂(q_d) [Kp e + Kd ė], 002 eq. (86) (PD scaled by the inertia along the path)."""

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        self.feedforward[:] = self.desired_torque(ref)
        a = self.kp * (ref.q - q) + self.kd * (ref.qd - qd)
        u = self._u
        np.matmul(self.model.inertia(ref.q), a, out=u)
        u += self.feedforward
        return self.add_ff(u, ref)


@register("computed_torque")
class ComputedTorque(_Tracking):
    """u = M̂(q) [qdd_d + Kp e + Kd ė] + n̂(q, qd), 002 eq. (87) (feedback linearisation).

    On the exact model the error obeys ë + Kd ė + Kp e = 0 (002 eqs. (89)-(90), (109)).
    """

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        a = ref.qdd + self.kp * (ref.q - q) + self.kd * (ref.qd - qd)
        u = self.model.inverse_dynamics(q, qd, a)
        u += self.fv * qd
        self.feedforward[:] = u
        return self.add_ff(u, ref)


@dataclass(frozen=True)
class TrackingPidGains:
    """Gains of computed torque with integral action (002 eq. (88))."""

    kp: tuple[float, ...] = param((100.0,), "Kp per joint [1/s^2]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "Kd per joint [1/s]", low=0.0)
    ki: tuple[float, ...] = param((100.0,), "Ki per joint [1/s^3] (Routh: Ki < Kp Kd)", low=0.0)
    i_limit: tuple[float, ...] = param((10.0,), "anti-windup: |Ki ∫e| limit per joint [rad/s^2]", low=0.0)


@register("computed_torque_pid")
class ComputedTorquePid(Law):
    """u = M̂(q) [qdd_d + Kp e + Kd ė + Ki ∫e] + n̂(q, qd), 002 eq. (88).

    The error obeys e''' + Kd ë + Kp ė + Ki e = 0 on the exact model: stable iff Ki < Kp Kd.
    """

    Gains = TrackingPidGains
    needs_trajectory = True

    def __init__(self, model: RobotModel, gains: TrackingPidGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        self.ki = self.gain(self.gains.ki, "ki")
        self.i_limit = self.gain(self.gains.i_limit, "i_limit")
        self.integral = np.zeros(self.n)  # Ki ∫ e dt [rad/s^2]
        self._t_prev: float | None = None

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        e = ref.q - q
        if self._t_prev is not None and t > self._t_prev:
            self.integral += self.ki * e * (t - self._t_prev)
            np.clip(self.integral, -self.i_limit, self.i_limit, out=self.integral)
        self._t_prev = t
        a = ref.qdd + self.kp * e + self.kd * (ref.qd - qd) + self.integral
        u = self.model.inverse_dynamics(q, qd, a)
        u += self.fv * qd
        self.feedforward[:] = u
        if ref.tau_ff is not None:
            u += ref.tau_ff
        return u

    def reset(self) -> None:
        super().reset()
        self.integral.fill(0.0)
        self._t_prev = None


@register("passivity")
class Passivity(_Tracking):
    """u = M̂(q) qdd_d + Ŝ(q, qd) qd_d + ĝ(q) + F̂_v qd_d + Kp e + Kd ė, 002 eq. (91).

    Global asymptotic tracking without cancelling the nonlinearities (S = Christoffel C, so
    Ṁ - 2S is skew; 002 eq. (71)).
    """

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        m = self.model
        ff = m.inertia(q) @ ref.qdd
        ff += m.coriolis(q, qd) @ ref.qd
        ff += m.gravity(q)
        ff += self.fv * ref.qd
        self.feedforward[:] = ff
        u = self._u
        np.multiply(self.kp, ref.q - q, out=u)
        u += self.kd * (ref.qd - qd)
        u += ff
        return self.add_ff(u, ref)
