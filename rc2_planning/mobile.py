"""Path and trajectory planning for the unicycle (pure): flat outputs and chained form (003 §11.5).

A path is planned in a geometric parameter s (path first, time later, 003 §11.5.1): it gives the
posture q(s) and the geometric inputs v~(s), omega~(s) with q'(s) = G(q) (v~, omega~). A timing law
s(t) then gives the inputs v(t) = v~(s) sdot, omega(t) = omega~(s) sdot. :func:`time_path` picks the
rest-to-rest cubic s(t) with the shortest duration that keeps |v| <= v_max and |omega| <= omega_max
(and, optionally, the wheel speeds of a differential drive).

- :class:`CartesianPolynomialPath`: flat outputs x, y as cubic polynomials in s in [0, 1]
  (003 eqs. (11.45)-(11.48)), the parking manoeuvre of 003 Problem 11.8 / Fig. S11.1.
- :class:`ChainedFormPath`: the (2,3) chained form of the unicycle steered by the parameterised
  inputs v~1 = sgn(Delta), v~2 = c0 + c1 s (003 eqs. (11.49)-(11.50)).

References:
    003 §11.5 (path and trajectory planning), Problems 11.8-11.10 and Fig. S11.1.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from rc2_control.mobile import chained_inputs, from_chained, to_chained, unicycle_inputs, unicycle_to_wheels

Vec = NDArray[np.float64]

#: samples of s used to bound the geometric inputs when timing a path
BOUND_SAMPLES = 4001


def _pose(q: Any, name: str) -> Vec:
    arr = np.asarray(q, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise ValueError(f"{name} must be 3 finite numbers (x, y, theta), got {arr.tolist()}")
    return arr


class GeometricPath(Protocol):
    """A path of the unicycle in the parameter s in [0, length]."""

    length: float

    def posture(self, s: Vec) -> Vec:
        """Postures (x, y, theta) at s, shape (len(s), 3)."""

    def inputs(self, s: Vec) -> tuple[Vec, Vec]:
        """Geometric inputs (v~(s), omega~(s)), each shape (len(s),)."""


class CartesianPolynomialPath:
    """Flat-output path with cubic Cartesian polynomials (003 eqs. (11.45)-(11.48)).

    x(s) = s^3 x_f - (s - 1)^3 x_i + alpha_x s^2 (s - 1) + beta_x s (s - 1)^2, y(s) alike, s in [0, 1],
    with alpha_x = k cos th_f - 3 x_f, alpha_y = k sin th_f - 3 y_f, beta_x = k cos th_i + 3 x_i,
    beta_y = k sin th_i + 3 y_i, so that x'(0) = k cos th_i, x'(1) = k cos th_f (y alike): the path
    leaves and reaches the requested postures; k > 0 is forward motion, k < 0 backward.
    Geometric inputs: v~(s) = sgn(k) sqrt(x'^2 + y'^2), th~(s) = Atan2(sgn(k) y', sgn(k) x'),
    omega~(s) = (y'' x' - x'' y') / (x'^2 + y'^2).

    Args:
        q_i, q_f: initial and final postures; k: the free parameter (nonzero) [m].

    Raises:
        ValueError: k = 0 or a non-finite posture.
    """

    length = 1.0

    def __init__(self, q_i: Any, q_f: Any, k: float = 1.0) -> None:
        if not (math.isfinite(k) and k != 0.0):
            raise ValueError(f"k must be finite and nonzero, got {k}")
        self.q_i, self.q_f, self.k = _pose(q_i, "q_i"), _pose(q_f, "q_f"), float(k)
        xi, yi, ti = self.q_i
        xf, yf, tf = self.q_f
        self.alpha = np.array([k * math.cos(tf) - 3 * xf, k * math.sin(tf) - 3 * yf])
        self.beta = np.array([k * math.cos(ti) + 3 * xi, k * math.sin(ti) + 3 * yi])

    def flat(self, s: Vec) -> tuple[Vec, Vec, Vec]:
        """(p, p', p'') of the flat outputs p = (x, y) at s, each shape (len(s), 2)."""
        s = np.asarray(s, dtype=float).reshape(-1, 1)
        pi, pf = self.q_i[:2], self.q_f[:2]
        a, b = self.alpha, self.beta
        p = s ** 3 * pf - (s - 1) ** 3 * pi + a * s ** 2 * (s - 1) + b * s * (s - 1) ** 2
        dp = 3 * s ** 2 * pf - 3 * (s - 1) ** 2 * pi + a * (3 * s ** 2 - 2 * s) + b * (3 * s ** 2 - 4 * s + 1)
        ddp = 6 * s * pf - 6 * (s - 1) * pi + a * (6 * s - 2) + b * (6 * s - 4)
        return p, dp, ddp

    def posture(self, s: Vec) -> Vec:
        p, dp, _ = self.flat(s)
        sg = math.copysign(1.0, self.k)
        th = np.arctan2(sg * dp[:, 1], sg * dp[:, 0])
        return np.column_stack([p, th])

    def inputs(self, s: Vec) -> tuple[Vec, Vec]:
        _, dp, ddp = self.flat(s)
        n2 = dp[:, 0] ** 2 + dp[:, 1] ** 2
        if np.any(n2 == 0.0):
            raise ValueError("the path has a cusp (x' = y' = 0): choose another k")
        v = math.copysign(1.0, self.k) * np.sqrt(n2)
        w = (ddp[:, 1] * dp[:, 0] - ddp[:, 0] * dp[:, 1]) / n2
        return v, w


class ChainedFormPath:
    """Path of the (2,3) chained form of the unicycle with the parameterised inputs of 003 (11.49)-(11.50).

    z = :func:`rc2_control.mobile.to_chained` (q); Delta = z1_f - z1_i (the heading change, which
    must be nonzero), s in [0, |Delta|], v~1 = sgn(Delta), v~2 = c0 + c1 s. Integrating
    z1' = v~1, z2' = v~2, z3' = z2 v~1 from z_i gives z2(s) = z2_i + c0 s + c1 s^2 / 2 and
    z3(s) = z3_i + sgn(Delta) (z2_i s + c0 s^2 / 2 + c1 s^3 / 6); z2(|Delta|) = z2_f and
    z3(|Delta|) = z3_f is the linear system D (c0, c1) = d of (11.50):
    D = [[|D|, D^2/2], [sgn(D) D^2/2, sgn(D) |D|^3/6]] (D = Delta), d = (z2_f - z2_i, z3_f - z3_i - z2_i Delta).

    Raises:
        ValueError: theta_f = theta_i (Delta = 0: this family cannot steer the chained form then).
    """

    def __init__(self, q_i: Any, q_f: Any) -> None:
        self.q_i, self.q_f = _pose(q_i, "q_i"), _pose(q_f, "q_f")
        zi, zf = to_chained(self.q_i), to_chained(self.q_f)
        delta = float(zf[0] - zi[0])
        if abs(delta) < 1e-9:
            raise ValueError("chained-form planning needs theta_f != theta_i (Delta = 0 makes (11.50) singular)")
        sg, ad = math.copysign(1.0, delta), abs(delta)
        D = np.array([[ad, delta ** 2 / 2], [sg * delta ** 2 / 2, sg * ad ** 3 / 6]])
        d = np.array([zf[1] - zi[1], zf[2] - zi[2] - zi[1] * delta])
        self.c = np.linalg.solve(D, d)
        self.zi, self.zf, self.delta, self.sign, self.length = zi, zf, delta, sg, ad

    def chained(self, s: Vec) -> Vec:
        """z(s), shape (len(s), 3)."""
        s = np.asarray(s, dtype=float).reshape(-1)
        c0, c1 = self.c
        z1 = self.zi[0] + self.sign * s
        z2 = self.zi[1] + c0 * s + c1 * s ** 2 / 2
        z3 = self.zi[2] + self.sign * (self.zi[1] * s + c0 * s ** 2 / 2 + c1 * s ** 3 / 6)
        return np.column_stack([z1, z2, z3])

    def posture(self, s: Vec) -> Vec:
        return np.array([from_chained(z) for z in self.chained(s)])

    def inputs(self, s: Vec) -> tuple[Vec, Vec]:
        s = np.asarray(s, dtype=float).reshape(-1)
        z = self.chained(s)
        v2 = self.c[0] + self.c[1] * s
        out = np.array([unicycle_inputs(z[j], self.sign, float(v2[j])) for j in range(s.size)])
        return out[:, 0], out[:, 1]

    def chained_inputs_of(self, q: Vec, v: float, omega: float) -> tuple[float, float]:
        """(v1, v2) of the unicycle inputs at q (a check of the mapping, 003 eq. (11.53))."""
        return chained_inputs(q, v, omega)


@dataclasses.dataclass(frozen=True)
class TimedPath:
    """A path sampled in time: the reference trajectory of a tracking law.

    Attributes:
        t: sample times from the start [s], shape (N,); q: postures, shape (N, 3);
        v, omega: reference inputs [m/s], [rad/s], shape (N,); duration: T [s].
    """

    t: Vec
    q: Vec
    v: Vec
    omega: Vec
    duration: float


def cubic_timing(tau: Vec) -> tuple[Vec, Vec]:
    """Rest-to-rest cubic s = 3 tau^2 - 2 tau^3 and ds/dtau = 6 tau (1 - tau), tau = t / T in [0, 1]."""
    return 3 * tau ** 2 - 2 * tau ** 3, 6 * tau * (1 - tau)


def min_duration(path: GeometricPath, v_max: float, omega_max: float,
                 wheels: tuple[float, float, float] | None = None) -> float:
    """Shortest T of the cubic timing law keeping |v| <= v_max and |omega| <= omega_max.

    With s = L sigma(tau), tau = t / T: v(t) = v~(s) L sigma'(tau) / T, so the smallest admissible T is
    L max over tau of max(|v~| sigma' / v_max, |omega~| sigma' / omega_max), evaluated on
    :data:`BOUND_SAMPLES` values of tau (the bound is attained there, not exceeded).

    Args:
        wheels: optional (r, d, omega_wheel_max) of a differential drive: also keep each wheel speed
            |2v +- d omega| / 2r <= omega_wheel_max.
    """
    if not (v_max > 0 and omega_max > 0):
        raise ValueError(f"v_max and omega_max must be > 0, got {v_max}, {omega_max}")
    tau = np.linspace(0.0, 1.0, BOUND_SAMPLES)
    sig, dsig = cubic_timing(tau)
    vt, wt = path.inputs(path.length * sig)
    need = float(np.max(np.maximum(np.abs(vt) / v_max, np.abs(wt) / omega_max) * dsig))
    if wheels is not None:
        r, d, wmax = wheels
        wr, wl = unicycle_to_wheels(vt, wt, r, d)  # type: ignore[arg-type]
        need = max(need, float(np.max(np.maximum(np.abs(wr), np.abs(wl)) * dsig)) / wmax)
    return path.length * need


def time_path(path: GeometricPath, v_max: float, omega_max: float, dt: float, duration: float = 0.0,
              wheels: tuple[float, float, float] | None = None) -> TimedPath:
    """Sample a path in time with the cubic timing law s(t) = L (3 tau^2 - 2 tau^3), tau = t / T.

    v(t) = v~(s) sdot, omega(t) = omega~(s) sdot (003 eq. (11.40)); the robot starts and stops at rest.
    ``duration`` = 0 takes the shortest T of :func:`min_duration`; a given duration shorter than it is
    refused (ValueError saying the minimum).
    """
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    t_min = min_duration(path, v_max, omega_max, wheels)
    if duration and duration < t_min * (1 - 1e-12):
        raise ValueError(f"duration {duration:.6g} s breaks the velocity limits: at least {t_min:.6g} s needed")
    T = duration or t_min
    n = max(2, math.ceil(T / dt) + 1)
    t = np.minimum(np.arange(n) * dt, T)
    tau = t / T
    sv, dsv = cubic_timing(tau)
    s = path.length * sv
    sdot = path.length * dsv / T
    vt, wt = path.inputs(s)
    return TimedPath(t=t, q=path.posture(s), v=vt * sdot, omega=wt * sdot, duration=T)


def figure_eight(a: float, period_s: float, dt: float, center: Any = (0.0, 0.0), laps: int = 1) -> TimedPath:
    """A figure-eight reference trajectory (Lissajous 1:2), the tracking benchmark of 003 §11.6.1.

    x = x_c + a sin(w0 t), y = y_c + (a / 2) sin(2 w0 t), w0 = 2 pi / period_s; the reference inputs
    are those of the unicycle along it: v_d = sqrt(xdot^2 + ydot^2) (never 0: when xdot = 0,
    |ydot| = a w0), theta_d = Atan2(ydot, xdot), omega_d = (xdot yddot - ydot xddot) / v_d^2.
    It starts at the centre heading pi/4.

    Raises:
        ValueError: a, period_s, dt or laps not positive.
    """
    if not (a > 0 and period_s > 0 and dt > 0 and laps >= 1):
        raise ValueError(f"figure_eight needs a, period_s, dt > 0 and laps >= 1, got {a}, {period_s}, {dt}, {laps}")
    c = np.asarray(center, dtype=float).reshape(2)
    w0 = 2 * math.pi / period_s
    T = laps * period_s
    t = np.minimum(np.arange(math.ceil(T / dt - 1e-9) + 1) * dt, T)
    xd, yd = a * w0 * np.cos(w0 * t), a * w0 * np.cos(2 * w0 * t)
    xdd, ydd = -a * w0 ** 2 * np.sin(w0 * t), -2 * a * w0 ** 2 * np.sin(2 * w0 * t)
    v2 = xd ** 2 + yd ** 2
    q = np.column_stack([c[0] + a * np.sin(w0 * t), c[1] + 0.5 * a * np.sin(2 * w0 * t), np.unwrap(np.arctan2(yd, xd))])
    return TimedPath(t=t, q=q, v=np.sqrt(v2), omega=(xd * ydd - yd * xdd) / v2, duration=T)
