"""Repetitive learning control: a PD plus a feed-forward learned from trial to trial (002 §13.5-13.6).

The robot repeats a task of fixed duration T, restarted at the same initial state before every trial.
In trial k the command is

    u_k(t) = K_P (q_d − q) + K_D (q̇_d − q̇) + v_k(t),                                   (002 eq. (97))

with the first feed-forward the best model estimate along the desired motion

    v_1 = M̂(q_d) q̈_d + Ŝ(q_d, q̇_d) q̇_d + F̂_v q̇_d + ĝ(q_d)                             (002 eq. (99))

(evaluated on q_d, since it is computed ahead of the motion), and between trials the update

    v_{k+1} = α u′_k + β v_k,   u′_k = K_P e_k + K_D ė_k (the feedback part of trial k). (002 eq. (94))

Why u′ is the feedback part: for joint i linearised as B̂_i q̈ + F̂_i q̇ = u (gravity and coupling in the
feed-forward), q = W q_d + (v − v*)/(B̂ s² + (F̂ + K_D) s + K_P) with the closed-loop filter

    W_i(s) = (K_Pi + K_Di s) / (B̂_i s² + (F̂_vi + K_Di) s + K_Pi)                       (002 eq. (98))

and the ideal feed-forward v* (the one giving q = q_d); then u′_k = W (v* − v_k), so
v_{k+1} − v* = (β − α W)(v_k − v*) + (β − 1) v*: the trials converge iff ‖β − α W‖ < 1 (eq. (95)), to zero
error when β = 1, in one trial when α = 1/W. The same factor maps the tracking error of one trial to
the next, e_{k+1} = (β − α W) e_k (β = 1), which :func:`predict_next_error` applies in the frequency
domain. The condition is checked on the frequencies a sampled trial can hold, 0 < ω <= π/dt, before
the first trial: the law refuses to start when it fails.

References:
    002 §13.5 (eqs. (94)-(95)), §13.6 (eqs. (96)-(99)).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_core.params import param


@dataclass(frozen=True)
class RepetitiveLearningGains:
    """Gains of the repetitive learning law."""

    kp: tuple[float, ...] = param((100.0,), "K_P per joint [N m/rad]", low=0.0)
    kd: tuple[float, ...] = param((30.0,), "K_D per joint [N m s/rad]", low=0.0)
    alpha: float = param(1.0, "learning gain α of eq. (94)", low=0.0)
    beta: float = param(1.0, "forgetting factor β of eq. (94) (1 = zero final error)", low=0.0, high=1.0)
    period_s: float = param(2.0, "trial duration T [s]", low=1e-3)
    dt: float = param(1e-3, "sample period of the stored feed-forward [s]", low=1e-5)
    inertia: tuple[float, ...] = param((), "B̂ per joint for W(s) of eq. (98) [kg m^2] (() = max of diag M̂ "
                                           "over the joint range)", low=0.0)


def learning_filter(kp: Vec, kd: Vec, inertia: Vec, fv: Vec, omega: Vec) -> Vec:
    """W_i(jω) of 002 eq. (98) per joint: (n, len(ω)) complex."""
    s = 1j * np.asarray(omega, dtype=float)[None, :]
    num = kp[:, None] + kd[:, None] * s
    den = inertia[:, None] * s**2 + (fv + kd)[:, None] * s + kp[:, None]
    return np.asarray(num / den)


def contraction_factor(kp: Vec, kd: Vec, inertia: Vec, fv: Vec, alpha: float, beta: float, dt: float,
                       n_freq: int = 4000) -> Vec:
    """max over 0 < ω <= π/dt of |β − α W_i(jω)| per joint (eq. (95): < 1 for convergence)."""
    omega = np.geomspace(1e-3, np.pi / dt, n_freq)
    W = learning_filter(kp, kd, inertia, fv, omega)
    return np.asarray(np.abs(beta - alpha * W).max(axis=1), dtype=float)


def predict_next_error(e: Vec, dt: float, kp: Vec, kd: Vec, inertia: Vec, fv: Vec, alpha: float,
                       beta: float) -> Vec:
    """The linear model's prediction of the next trial's error, e_{k+1} = (β − α W) e_k, per joint.

    Args:
        e: (N, n) tracking error of trial k sampled every ``dt``.

    Returns:
        (N, n) predicted error of trial k + 1 (the trial is zero-padded to twice its length so that the
        circular FFT convolution does not wrap the end of the trial onto its start).
    """
    N = e.shape[0]
    E = np.fft.rfft(e, n=2 * N, axis=0)
    omega = np.asarray(2 * np.pi * np.fft.rfftfreq(2 * N, dt), dtype=float)
    H = (beta - alpha * learning_filter(kp, kd, inertia, fv, omega)).T  # (F, n)
    return np.asarray(np.fft.irfft(E * H, n=2 * N, axis=0)[:N], dtype=float)


@register("repetitive_learning")
class RepetitiveLearning(Law):
    """Repetitive learning control, 002 eqs. (94)-(99) (see module docstring).

    Call :meth:`end_trial` between trials (after restarting the robot); the time of the first step of a
    trial is its time origin.

    Attributes:
        trial: number of the current trial (1 = the model-based feed-forward (99)).
        contraction: (n,) max |β − α W_i(jω)|, checked < 1 at construction.
        inertia: (n,) B̂ used in W (eq. (98)).
    """

    Gains = RepetitiveLearningGains
    needs_trajectory = True

    def __init__(self, model: RobotModel, gains: RepetitiveLearningGains | None = None) -> None:
        super().__init__(model, gains)
        g = self.gains
        self.kp = self.gain(g.kp, "kp")
        self.kd = self.gain(g.kd, "kd")
        if len(g.inertia):
            self.inertia = self.gain(g.inertia, "inertia")
        else:
            rng = np.random.default_rng(0)
            lo, hi = np.maximum(model.lower_limit, -np.pi), np.minimum(model.upper_limit, np.pi)
            self.inertia = np.max([np.diag(model.inertia(rng.uniform(lo, hi))) for _ in range(50)], axis=0)
        self.samples: int = round(float(g.period_s) / float(g.dt))
        self.v = np.zeros((self.samples, self.n))  # feed-forward of the current trial
        self.u_fb = np.zeros((self.samples, self.n))  # feedback part u′ of the current trial
        self.filled = np.zeros(self.samples, dtype=bool)
        self.trial = 1
        self.contraction = np.zeros(self.n)
        self.check_contraction()
        self._t0: float | None = None

    def check_contraction(self) -> None:
        """Evaluate eq. (95) with the current believed friction; raise ValueError when it fails."""
        g = self.gains
        self.contraction = contraction_factor(self.kp, self.kd, self.inertia, self.fv, g.alpha, g.beta, g.dt)
        if np.any(self.contraction >= 1.0):
            raise ValueError(f"repetitive_learning: contraction condition (002 eq. (95)) fails: max |β − α W| = "
                             f"{self.contraction.round(4).tolist()} >= 1 (raise K_D or lower α)")

    def set_friction(self, fv: Sequence[float] | Vec) -> None:
        super().set_friction(fv)
        self.check_contraction()

    def _index(self, t: float) -> int:
        if self._t0 is None:
            self._t0 = t
        dt: float = self.gains.dt
        k: int = round((t - self._t0) / dt)
        return min(self.samples - 1, max(0, k))

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        k = self._index(t)
        if self.trial == 1 and not self.filled[k]:
            self.v[k] = self.model.inverse_dynamics(ref.q, ref.qd, ref.qdd) + self.fv * ref.qd  # eq. (99)
        fb = self.kp * (ref.q - q) + self.kd * (ref.qd - qd)
        self.u_fb[k] = fb
        self.filled[k] = True
        self.feedforward[:] = self.v[k]
        u: Vec = fb + self.v[k]
        return u

    def end_trial(self) -> None:
        """v_{k+1} = α u′_k + β v_k (eq. (94)); samples the trial did not reach keep their feed-forward."""
        g = self.gains
        self.v[self.filled] = g.alpha * self.u_fb[self.filled] + g.beta * self.v[self.filled]
        self.filled[:] = False
        self.trial += 1
        self._t0 = None

    def reset(self) -> None:
        super().reset()
        self.v.fill(0.0)
        self.u_fb.fill(0.0)
        self.filled[:] = False
        self.trial = 1
        self._t0 = None

    def status(self) -> dict[str, float]:
        return {"trial": float(self.trial), "contraction_max": float(self.contraction.max())}


class TrialSchedule:
    """Trials of fixed duration on integer-nanosecond state stamps (002 §13.5: the robot is restarted at its
    initial state before every trial).

    A trial starts at the first state handed to :meth:`start`; the state whose stamp is ``period_s`` after
    it is the end of that trial (the law has then seen ``period_s / dt`` samples): the caller restarts the
    robot, calls the law's ``end_trial`` and starts the next trial at the next state. :meth:`add` accumulates
    the squared tracking error so that each trial's RMS error can be reported.

    Attributes:
        trial: number of the current trial (1-based).
        start_ns: stamp of the current trial's first state (-1 = the next state starts a trial).
        history: RMS tracking error (over joints and samples) of every finished trial [rad].
    """

    def __init__(self, period_s: float) -> None:
        if not (np.isfinite(period_s) and period_s > 0):
            raise ValueError(f"trial period must be > 0, got {period_s}")
        self.period_ns = round(period_s * 1e9)
        self.trial = 1
        self.start_ns = -1
        self.history: list[float] = []
        self._sq = 0.0
        self._count = 0

    def start(self, ns: int) -> None:
        self.start_ns = ns

    def ended(self, ns: int) -> bool:
        """True when the state stamped ``ns`` is the end of the current trial."""
        return self.start_ns >= 0 and ns - self.start_ns >= self.period_ns

    def add(self, e: Vec) -> None:
        self._sq += float(np.dot(e, e))
        self._count += int(e.size)

    def finish(self) -> float:
        """Close the current trial; its RMS error (0 when it saw no sample)."""
        rms = float(np.sqrt(self._sq / self._count)) if self._count else 0.0
        self.history.append(rms)
        self._sq, self._count = 0.0, 0
        self.trial += 1
        self.start_ns = -1
        return rms
