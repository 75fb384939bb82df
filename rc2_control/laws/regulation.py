"""Regulation laws: zero torque, gravity compensation, PD, PID, iterative gravity learning.

The set-point is ``ref.q`` (``ref.qd`` is zero for a set-point; the laws use ``ref.qd - qd`` so
that they also damp relative to a slowly moving reference). ``e = ref.q - q``.

References:
    002 sections 10-12, eqs. (75)-(83) and (93); 001 Task 1 (gravity compensation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_core.params import param


@register("zero")
class ZeroTorque(Law):
    """u = 0 (free motion under gravity and friction; 001 Task 1 free swing)."""

    def __init__(self, model: RobotModel, gains: object = None) -> None:
        super().__init__(model, gains)
        self._u = np.zeros(self.n)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        return self._u


@register("gravity_compensation")
class GravityCompensation(Law):
    """u = ĝ(q): the believed model's gravity torque (001 Task 1; 002 eq. (79) with Kp = Kd = 0)."""

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        g = self.model.gravity(q)
        self.feedforward[:] = g
        return g


@dataclass(frozen=True)
class PdGains:
    """Joint PD gains (one value for all joints, or one per joint)."""

    kp: tuple[float, ...] = param((100.0,), "proportional gain Kp per joint [N m/rad]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "derivative gain Kd per joint [N m s/rad]", low=0.0)


class _PdBase(Law):
    Gains = PdGains

    def __init__(self, model: RobotModel, gains: PdGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        self._u = np.zeros(self.n)

    def pd(self, q: Vec, qd: Vec, ref: Reference) -> Vec:
        """Kp (q_d - q) + Kd (qd_d - qd) into a preallocated array."""
        u = self._u
        np.multiply(self.kp, ref.q - q, out=u)
        u += self.kd * (ref.qd - qd)
        return u


@register("pd")
class Pd(_PdBase):
    """u = Kp (q_d - q) - Kd qd, 002 eq. (75); globally asymptotically stable without gravity (Th. 1).

    With gravity the arm settles where Kp e = g(q) (002 sections 10 and 10.2).
    """

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        return self.pd(q, qd, ref)


@register("pd_gravity_setpoint")
class PdGravitySetpoint(_PdBase):
    """u = Kp (q_d - q) - Kd qd + ĝ(q_d), 002 eq. (78); GAS if λ_min(Kp) > α (Th. 2, eq. (76))."""

    def __init__(self, model: RobotModel, gains: PdGains | None = None) -> None:
        super().__init__(model, gains)
        self._qd_cached = np.full(self.n, np.nan)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        if not np.array_equal(ref.q, self._qd_cached):  # g(q_d) only changes with the set-point
            self._qd_cached[:] = ref.q
            self.feedforward[:] = self.model.gravity(ref.q)
        u = self.pd(q, qd, ref)
        u += self.feedforward
        return u

    def reset(self) -> None:
        super().reset()
        self._qd_cached.fill(np.nan)


@register("pd_gravity_approx")
class PdGravityApprox(_PdBase):
    """u = Kp (q_d - q) - Kd qd + ĝ(q), 002 eq. (79), ĝ from the believed (approximate) model.

    The closed-loop equilibrium solves Kp (q_d - q) = g(q) - ĝ(q); its uniqueness is not guaranteed.
    """

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        self.feedforward[:] = self.model.gravity(q)
        u = self.pd(q, qd, ref)
        u += self.feedforward
        return u


@register("pd_gravity")
class PdGravity(PdGravityApprox):
    """u = Kp (q_d - q) - Kd qd + g(q), 002 eq. (93): PD with on-line gravity cancellation.

    Same formula as (79); named for the exact-model case, where V = ½ qdᵀ M qd + ½ eᵀ Kp e has
    V̇ = -qdᵀ Kd qd <= 0 (002 eqs. (69)-(70)).
    """


@dataclass(frozen=True)
class PidGains:
    """Joint PID gains with anti-windup."""

    kp: tuple[float, ...] = param((100.0,), "proportional gain Kp per joint [N m/rad]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "derivative gain Kd per joint [N m s/rad]", low=0.0)
    ki: tuple[float, ...] = param((50.0,), "integral gain Ki per joint [N m/(rad s)]", low=0.0)
    i_limit: tuple[float, ...] = param((50.0,), "anti-windup: |Ki ∫e| limit per joint [N m]", low=0.0)


@register("pid")
class Pid(Law):
    """u = Kp e - Kd qd + Ki ∫ e dt, 002 eq. (80), with anti-windup.

    The integral term is clamped to ``i_limit`` and, while the total command exceeds the effort
    limit in the direction of the error, integration stops (conditional integration). The
    integral is a forward-Euler sum over the sim time between calls.
    """

    Gains = PidGains

    def __init__(self, model: RobotModel, gains: PidGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        self.ki = self.gain(self.gains.ki, "ki")
        self.i_limit = self.gain(self.gains.i_limit, "i_limit")
        self.limit = np.asarray(model.effort_limit, dtype=float)
        self.integral = np.zeros(self.n)  # Ki ∫ phi(e) dt [N m]
        self._t_prev: float | None = None
        self._u = np.zeros(self.n)

    def phi(self, e: Vec) -> Vec:
        """The integrated function of the error (identity for plain PID)."""
        return e

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        e = ref.q - q
        u = self._u
        np.multiply(self.kp, e, out=u)
        u += self.kd * (ref.qd - qd)
        if self._t_prev is not None and t > self._t_prev:
            dt = t - self._t_prev
            inc = self.ki * self.phi(e) * dt
            # conditional integration: do not wind up a joint that is saturated in the same direction
            saturated = (np.abs(u + self.integral) >= self.limit) & (np.sign(inc) == np.sign(u + self.integral))
            inc[saturated] = 0.0
            self.integral += inc
            np.clip(self.integral, -self.i_limit, self.i_limit, out=self.integral)
        self._t_prev = t
        u += self.integral
        return u

    def reset(self) -> None:
        super().reset()
        self.integral.fill(0.0)
        self._t_prev = None


@register("pid_saturated")
class PidSaturated(Pid):
    """u = Kp e - Kd qd + Ki ∫ tanh(e) dt, 002 eq. (81) (saturated integral action)."""

    def phi(self, e: Vec) -> Vec:
        return np.tanh(e)


@dataclass(frozen=True)
class IlcGains:
    """Iterative learning of gravity compensation (002 eqs. (82)-(83), Th. 3)."""

    kp: tuple[float, ...] = param((100.0,), "proportional gain Kp per joint, Th. 3 needs λ_min(Kp) > α", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "derivative gain Kd per joint [N m s/rad]", low=0.0)
    gamma: float = param(2.0, "learning gain γ (Th. 3 needs γ >= 2)", low=0.0)
    rest_velocity: float = param(1e-3, "the arm is at rest when max |qd| is below this [rad/s]", low=0.0)
    rest_time_s: float = param(0.2, "... for at least this long [s] (then the feed-forward is updated)", low=0.0)


@register("ilc_gravity")
class IlcGravity(Law):
    """u_i = γ Kp (q_d - q) - Kd qd + u_{i-1}, 002 eq. (82); u_0 = 0.

    Each time the arm comes to rest (|qd| below ``rest_velocity`` for ``rest_time_s``) the
    feed-forward becomes the current steady-state command u_i = γ Kp e_i + u_{i-1}, which then
    equals g(q_i) (002 eq. (83)). With λ_min(Kp) > α and γ >= 2 (Th. 3) q_i -> q_d.

    Attributes:
        iteration: number of feed-forward updates so far.
        alpha: certified gravity-gradient bound α of the believed model (:func:`gravity_gradient_bound`).
        theorem3: True when λ_min(Kp) > α and γ >= 2 (sufficient for convergence, 002 Th. 3).
    """

    Gains = IlcGains

    def __init__(self, model: RobotModel, gains: IlcGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        self.alpha = gravity_gradient_bound(model)
        self.theorem3 = bool(self.kp.min() > self.alpha and self.gains.gamma >= 2.0)
        self.iteration = 0
        self._rest_since: float | None = None
        self._u = np.zeros(self.n)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        u = self._u
        np.multiply(self.gains.gamma * self.kp, ref.q - q, out=u)
        if float(np.max(np.abs(qd))) < self.gains.rest_velocity:
            if self._rest_since is None:
                self._rest_since = t
            elif t - self._rest_since >= self.gains.rest_time_s:
                self.feedforward += u  # u_i = γ Kp e_i + u_{i-1}
                self.iteration += 1
                self._rest_since = None
                np.multiply(self.gains.gamma * self.kp, ref.q - q, out=u)  # (unchanged, recomputed)
        else:
            self._rest_since = None
        u += self.kd * (ref.qd - qd)
        u += self.feedforward
        return u

    def status(self) -> dict[str, float]:
        return {"ilc_iteration": float(self.iteration), "ilc_alpha": self.alpha,
                "ilc_theorem3": float(self.theorem3)}

    def reset(self) -> None:
        super().reset()
        self.iteration = 0
        self._rest_since = None


def gravity_gradient_bound(model: RobotModel) -> float:
    """Certified upper bound on α = max_q ||∂g/∂q||₂ (002 eq. (76)), from the model's geometry (no sampling).

    See :meth:`rc2_control.model.RobotModel.gravity_gradient_bound`: exact for planar serial arms, within a
    factor 1.5 of a global search for iiwa7. A gain condition λ_min(Kp) > α checked with it (002 Th. 2, Th. 3)
    holds for the model.

    Returns:
        α bound [N m/rad].
    """
    return model.gravity_gradient_bound()


def gravity_gradient_estimate(model: RobotModel, samples: int = 2000, seed: int = 0, h: float = 1e-6) -> float:
    """Estimate α = max_q ||∂g/∂q||₂ (002 eq. (76)) by central differences on random configurations.

    Sampling gives a *lower* estimate of the maximum (18.2099 instead of 18.2248 for planar_2r with 300
    samples): never use it to certify a gain condition; :func:`gravity_gradient_bound` is the bound. Joint
    ranges are the model's limits clipped to [-π, π] (g is 2π-periodic in a revolute joint).

    Returns:
        α estimate [N m/rad].
    """
    rng = np.random.default_rng(seed)
    lo = np.maximum(np.asarray(model.lower_limit, dtype=float), -np.pi)
    hi = np.minimum(np.asarray(model.upper_limit, dtype=float), np.pi)
    n = model.nv
    best = 0.0
    dg = np.zeros((n, n))
    for _ in range(samples):
        q = lo + (hi - lo) * rng.random(n)
        for j in range(n):
            dq = np.zeros(n)
            dq[j] = h
            dg[:, j] = (model.gravity(q + dq) - model.gravity(q - dq)) / (2 * h)
        best = max(best, float(np.linalg.norm(dg, 2)))
    return best
