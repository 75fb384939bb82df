"""Minimum time under torque limits and uniform time scaling of trajectories.

A profile *family* maps a duration T to a timing law (for example "bang-coast-bang from q0 to q1 with
acceleration phases of T/4"). :func:`min_time_torque` finds by bisection the smallest T for which the
inverse dynamics of the model, sampled densely along the motion, stays within the effort limits.
:class:`TimeScaled` runs an existing law k times slower; its torque obeys 002 eq. (187).

References:
    002 §21.0.1 eqs. (184)-(187) (uniform time scaling and the scaled torque), 002 §21.0.4 (minimum
    time of a single link under a torque bound); 003 ch. 4 (timing laws) and ch. 7 (dynamic model).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rc2_planning.timing import ArrayLike, FloatArray, TimingLaw, as_vector

__all__ = [
    "DynamicsModel",
    "MinTimeResult",
    "TimeScaled",
    "dense_times",
    "min_time_torque",
    "min_time_uniform_scaling",
    "peak_effort_ratio",
    "scaled_torque",
    "torques_along",
]


class DynamicsModel(Protocol):
    """What the planner needs of a dynamic model (``rc2_control.model.RobotModel`` provides it)."""

    nv: int

    @property
    def effort_limit(self) -> FloatArray: ...

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray: ...

    def gravity(self, q: ArrayLike) -> FloatArray: ...


class TimeScaled(TimingLaw):
    """The law ``base`` executed ``k`` times slower, uniformly: ``q_s(t) = q(t0 + (t - t0)/k)``.

    ``qd_s = qd / k``, ``qdd_s = qdd / k^2``; the duration becomes ``k T``; ``k < 1`` speeds it up.
    With 002's notation (``q_d(t) = q_s(kt)``, eqs. (184)-(186)) this ``k`` is the inverse of theirs.

    References:
        002 eqs. (184)-(187).
    """

    def __init__(self, base: TimingLaw, k: float) -> None:
        k = float(k)
        if not math.isfinite(k) or k <= 0.0:
            raise ValueError(f"time-scaling factor k must be a finite number > 0, got {k}")
        self.base = base
        self.k = k
        self.n = base.n
        self.t_start = base.t_start
        self.t_end = base.t_start + k * base.duration

    def breakpoints(self) -> FloatArray:
        """The base law's breakpoints, stretched by k [s]."""
        return self.t_start + self.k * (self.base.breakpoints() - self.t_start)

    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        q, qd, qdd = self.base.evaluate(self.t_start + (t - self.t_start) / self.k)
        return q, qd / self.k, qdd / (self.k * self.k)


def scaled_torque(tau: FloatArray, g: FloatArray, k: float) -> FloatArray:
    """Torque along a law slowed down k times, from the original torque: ``(tau - g)/k^2 + g``.

    Exact for the rigid-body model without friction (velocity-quadratic and acceleration terms both
    scale with 1/k^2, gravity does not).

    References:
        002 eq. (187) (with k there = 1/k here).
    """
    return np.asarray((tau - g) / (k * k) + g, dtype=np.float64)


def torques_along(model: DynamicsModel, law: TimingLaw, samples: int = 2001,
                  viscous_friction: ArrayLike | None = None) -> tuple[FloatArray, FloatArray]:
    """Sample ``law`` at ``samples`` evenly spaced times (ends included) and return ``(t, tau)``.

    ``tau`` (samples, n) is the inverse dynamics ``M qdd + C qd + g`` (+ ``F_v qd`` if given) [N m].
    Both sides of every breakpoint of the law (``law.breakpoints()``, where the acceleration jumps) are
    added to the grid, so the supremum of a piecewise profile's torque is not missed between samples.
    """
    ts = dense_times(law, samples)
    q, qd, qdd = law.evaluate(ts)
    fv = None if viscous_friction is None else as_vector(viscous_friction, "viscous_friction", law.n)
    tau = np.empty_like(q)
    for j in range(ts.size):
        tau[j] = model.inverse_dynamics(q[j], qd[j], qdd[j])
        if fv is not None:
            tau[j] += fv * qd[j]
    return ts, tau


def dense_times(law: TimingLaw, samples: int) -> FloatArray:
    """``samples`` evenly spaced times over the law plus both one-sided limits at its breakpoints (N,) [s]."""
    if samples < 2:
        raise ValueError(f"samples must be >= 2, got {samples}")
    grid = np.linspace(law.t_start, law.t_end, samples)
    bp = law.breakpoints()
    eps = 1e-9 * max(law.duration, 1e-9)  # one-sided limits at a switch
    extra = np.concatenate((bp - eps, bp + eps))
    return np.unique(np.concatenate((grid, np.clip(extra, law.t_start, law.t_end))))


def peak_effort_ratio(model: DynamicsModel, law: TimingLaw, effort_limit: ArrayLike | None = None,
                      samples: int = 2001, viscous_friction: ArrayLike | None = None) -> float:
    """``max_{t, i} |tau_i(t)| / tau_max_i`` along the law (<= 1 means within the limits)."""
    limit = _limits(model, law.n, effort_limit)
    _, tau = torques_along(model, law, samples, viscous_friction)
    return float(np.max(np.abs(tau) / limit))


def _limits(model: DynamicsModel, n: int, effort_limit: ArrayLike | None) -> FloatArray:
    limit = as_vector(model.effort_limit if effort_limit is None else effort_limit, "effort_limit", n)
    if np.any(limit <= 0.0):
        raise ValueError(f"effort limits must be > 0, got {limit.tolist()}")
    return limit


@dataclass(frozen=True)
class MinTimeResult:
    """Result of a minimum-time search.

    Attributes:
        duration: the minimum feasible duration T* [s] (feasible: within ``tol`` above the true one).
        law: the law of the family at T*.
        peak_ratio: ``max |tau| / tau_max`` along that law (close to, and not above, 1).
        iterations: bisection steps taken.
    """

    duration: float
    law: TimingLaw
    peak_ratio: float
    iterations: int


def min_time_torque(model: DynamicsModel, family: Callable[[float], TimingLaw],
                    effort_limit: ArrayLike | None = None, t_low: float = 1e-3, t_high: float | None = None,
                    tol: float = 1e-6, samples: int = 2001, viscous_friction: ArrayLike | None = None,
                    max_iterations: int = 200) -> MinTimeResult:
    """Smallest duration T for which ``family(T)`` keeps ``|tau_i(t)| <= tau_max_i`` along the whole motion.

    Bisection on T: a shorter motion needs larger accelerations, so feasibility is monotone in T for
    a family of uniformly time-scaled shapes (002 eq. (187): ``tau - g`` scales with 1/T^2). The
    torque is the model's inverse dynamics sampled at ``samples`` points (plus viscous friction if
    given). ``t_high`` defaults to doubling from 1 s until feasible.

    Args:
        model: dynamics (``RobotModel``), its ``effort_limit`` used unless ``effort_limit`` is given.
        family: T -> timing law of duration T.
        tol: absolute tolerance on T [s]; the returned T is feasible.

    Raises:
        ValueError: no feasible T up to 1e4 s (e.g. gravity alone exceeds a limit), or bad limits.

    References:
        002 §21.0.4 (minimum time of a single link: the acceleration term dominates), eq. (187).
    """
    n = family(1.0).n
    limit = _limits(model, n, effort_limit)

    def ratio(T: float) -> float:
        _, tau = torques_along(model, family(T), samples, viscous_friction)
        return float(np.max(np.abs(tau) / limit))

    hi = 1.0 if t_high is None else float(t_high)
    while ratio(hi) > 1.0:
        if t_high is not None:
            raise ValueError(f"t_high = {t_high} s is not feasible: peak |tau|/tau_max = {ratio(hi):.4g} > 1")
        hi *= 2.0
        if hi > 1e4:
            raise ValueError("no feasible duration up to 1e4 s: gravity alone (or friction) exceeds the effort limit")
    lo = float(t_low)
    if ratio(lo) <= 1.0:
        law = family(lo)
        return MinTimeResult(lo, law, ratio(lo), 0)
    it = 0
    while hi - lo > tol and it < max_iterations:
        mid = 0.5 * (lo + hi)
        if ratio(mid) <= 1.0:
            hi = mid
        else:
            lo = mid
        it += 1
    law = family(hi)
    return MinTimeResult(hi, law, ratio(hi), it)


def min_time_uniform_scaling(model: DynamicsModel, law: TimingLaw, effort_limit: ArrayLike | None = None,
                             samples: int = 2001) -> MinTimeResult:
    """Minimum time of ``law``'s shape in closed form by uniform time scaling (no search).

    With ``c = 1/k^2``, the scaled torque at each sample is ``g + c (tau - g)`` (002 eq. (187)); each
    sample and joint bounds c from above, and ``k* = 1/sqrt(min c)``, ``T* = k* T``. It checks the
    bisection of :func:`min_time_torque` on uniformly scaled families.

    Raises:
        ValueError: gravity alone exceeds a limit somewhere along the path.
    """
    limit = _limits(model, law.n, effort_limit)
    ts = dense_times(law, samples)
    q, qd, qdd = law.evaluate(ts)
    c_max = math.inf
    for j in range(ts.size):
        g = model.gravity(q[j])
        tau = model.inverse_dynamics(q[j], qd[j], qdd[j])
        if np.any(np.abs(g) > limit):
            raise ValueError(f"gravity alone exceeds the effort limit at t = {ts[j]:.4g} s: g = {g.tolist()}")
        a = tau - g
        for i in range(law.n):
            if a[i] > 0.0:
                c_max = min(c_max, (limit[i] - g[i]) / a[i])
            elif a[i] < 0.0:
                c_max = min(c_max, (-limit[i] - g[i]) / a[i])
    if not math.isfinite(c_max):
        raise ValueError("the law does not move: no inertial torque to scale")
    k = 1.0 / math.sqrt(c_max)
    scaled = TimeScaled(law, k)
    _, tau_s = torques_along(model, scaled, samples)
    return MinTimeResult(k * law.duration, scaled, float(np.max(np.abs(tau_s) / limit)), 0)
