"""Point-to-point timing laws: cubic, quintic, raised cosine, half cosine, trapezoidal (bang-coast-bang), bang-bang.

Every law is a callable ``law(t) -> (q, qd, qdd)`` (arrays of shape ``(n,)``, one entry per joint,
time ``t`` in seconds) with a sampled form ``law.sample(dt)``. Scalar end points give ``n = 1``.
Outside ``[t_start, t_end]`` a law holds its first/last position at rest. Inputs are validated when
the law is built: an impossible request raises :class:`ValueError` saying why and what would do.

References:
    003 ch. 4 (Trajectory Planning), Problems 4.1 (fifth-order polynomial, Fig. S4.1) and 4.2
    (raised-cosine velocity, Fig. S4.2); 002 §22.4 eqs. (193)-(198) (cubic and quintic, doubly normalised),
    002 §22.5 eqs. (199)-(206) (bang-bang and bang-coast-bang, minimum times).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
ArrayLike = float | Sequence[float] | FloatArray

__all__ = [
    "BangBang",
    "Cubic",
    "HalfCosine",
    "PolynomialLaw",
    "Quintic",
    "RaisedCosine",
    "SampledTrajectory",
    "TimingLaw",
    "Trapezoidal",
    "as_vector",
    "synchronized_trapezoidal",
    "trapezoidal_min_time",
]


def as_vector(x: ArrayLike, name: str, n: int | None = None, broadcast: bool = True) -> FloatArray:
    """Return ``x`` as a finite float vector of shape ``(n,)``; a scalar is broadcast to ``n`` if allowed.

    Raises:
        ValueError: not finite, or the wrong size.
    """
    if isinstance(x, (float, int)) and n is not None and broadcast:  # a plain number (the common 0.0 default)
        v = float(x)
        if not math.isfinite(v):
            raise ValueError(f"{name} must be finite, got {[v]}")
        return np.full(n, v)
    arr = np.atleast_1d(np.asarray(x, dtype=np.float64)).astype(np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a scalar or a vector, got shape {arr.shape}")
    if n is not None:
        if arr.size == 1 and n != 1 and broadcast:
            arr = np.full(n, float(arr[0]))
        elif arr.size != n:
            raise ValueError(f"{name} has {arr.size} entries, expected {n}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _check_duration(T: float, name: str = "duration") -> float:
    T = float(T)
    if not math.isfinite(T) or T <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0 s, got {T}")
    return T


@dataclass(frozen=True)
class SampledTrajectory:
    """A trajectory sampled at given times.

    Attributes:
        t: sample times, shape (N,) [s].
        q: positions, shape (N, n) [rad or m].
        qd: velocities, shape (N, n).
        qdd: accelerations, shape (N, n).
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


class TimingLaw(ABC):
    """A trajectory ``t -> (q, qd, qdd)`` defined on ``[t_start, t_end]`` for ``n`` joints.

    Subclasses implement :meth:`_evaluate` for times inside the interval; outside it the law holds
    the first/last position with zero velocity and acceleration.
    """

    t_start: float
    t_end: float
    n: int

    @property
    def duration(self) -> float:
        """Length of the motion ``t_end - t_start`` [s]."""
        return self.t_end - self.t_start

    @abstractmethod
    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions, velocities, accelerations (each (N, n)) at times ``t`` (N,) inside the interval."""

    def evaluate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Vectorised evaluation at times ``t`` (N,) [s]; returns three arrays of shape (N, n)."""
        ts = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if ts.size and (ts.min() < self.t_start or ts.max() > self.t_end):
            inside = np.clip(ts, self.t_start, self.t_end)
        else:
            return self._evaluate(ts)  # the common case (sampling the law's own interval): no clip, no mask
        q, qd, qdd = self._evaluate(inside)
        outside = (ts < self.t_start) | (ts > self.t_end)
        if np.any(outside):
            qd = qd.copy()
            qdd = qdd.copy()
            qd[outside] = 0.0
            qdd[outside] = 0.0
        return q, qd, qdd

    def breakpoints(self) -> FloatArray:
        """Interior times [s] where the acceleration may jump (phase switches, knots); shape (m,)."""
        return np.zeros(0)

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity and acceleration at time ``t`` [s], each of shape (n,)."""
        q, qd, qdd = self.evaluate(np.array([float(t)]))
        return q[0], qd[0], qdd[0]

    def sample(self, dt: float | None = None, times: ArrayLike | None = None) -> SampledTrajectory:
        """Sample every ``dt`` seconds from ``t_start`` to ``t_end`` (both included) or at ``times``.

        The last sample is always ``t_end`` exactly, so the sampled motion ends where the law does.
        """
        if times is None:
            if dt is None:
                raise ValueError("give either dt or times")
            dt = _check_duration(dt, "sample period dt")
            steps = math.floor(self.duration / dt + 1e-9)
            ts = self.t_start + dt * np.arange(steps + 1, dtype=np.float64)
            if self.t_end - ts[-1] > 1e-9 * max(1.0, abs(self.t_end)):
                ts = np.append(ts, self.t_end)
            else:
                ts[-1] = self.t_end
        else:
            ts = np.atleast_1d(np.asarray(times, dtype=np.float64))
        q, qd, qdd = self.evaluate(ts)
        return SampledTrajectory(t=ts, q=q, qd=qd, qdd=qdd)


_FACTORS: dict[int, tuple[FloatArray, FloatArray]] = {}


def _derivative_factors(d: int) -> tuple[FloatArray, FloatArray]:
    """Columns (d-1, 1) k and (d-2, 1) k (k-1) that turn power coefficients into those of the derivatives."""
    if d not in _FACTORS:
        k = np.arange(d, dtype=np.float64)
        _FACTORS[d] = (k[1:, None].copy(), (k[2:] * k[1:-1])[:, None].copy())
    return _FACTORS[d]


class PolynomialLaw(TimingLaw):
    """One polynomial per joint in local time ``tau = t - t_start``: ``q_i = sum_k c[i, k] tau^k``.

    Args:
        coeffs: shape (n, d+1), ascending powers.
        duration: length of the motion T > 0 [s].
        t_start: start time [s].
    """

    def __init__(self, coeffs: FloatArray, duration: float, t_start: float = 0.0) -> None:
        c = np.asarray(coeffs, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] < 1:
            raise ValueError(f"coefficients must have shape (n, d+1), got {c.shape}")
        if not np.isfinite(c).all():
            raise ValueError("polynomial coefficients must be finite")
        self.coeffs = c
        self.n = c.shape[0]
        self.t_start = float(t_start)
        self.t_end = self.t_start + _check_duration(duration)
        # derivative coefficients once, ascending powers down the rows: (d, n), (d-1, n), (d-2, n)
        d1, d2 = _derivative_factors(c.shape[1])
        c0 = np.ascontiguousarray(c.T)  # no copy when c is the transpose of a (d, n) array
        self._c0 = c0
        self._c1 = c0[1:] * d1
        self._c2 = c0[2:] * d2

    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        d = self._c0.shape[0]
        powers = np.empty((d, t.size))  # tau^k, one row per power (each a contiguous product of the last)
        powers[0] = 1.0
        if d > 1:
            np.subtract(t, self.t_start, out=powers[1])
            for k in range(2, d):
                np.multiply(powers[k - 1], powers[1], out=powers[k])
        P = powers.T  # (N, d); three products of width n (a single (N, 3n) one is no faster and may go threaded)
        q = P @ self._c0
        qd = P[:, : d - 1] @ self._c1 if d > 1 else np.zeros_like(q)
        qdd = P[:, : d - 2] @ self._c2 if d > 2 else np.zeros_like(q)
        return q, qd, qdd


_NEG_POWERS = -np.arange(6.0)[:, None]  # c_k = c_k(normalised) T^-k
#: normalised cubic (s in [0, 1]): coefficients of s^0..s^3 from (q0, v0 T, q1, v1 T)
_CUBIC_NORMALISED = np.array([[1.0, 0.0, 0.0, 0.0],
                              [0.0, 1.0, 0.0, 0.0],
                              [-3.0, -2.0, 3.0, -1.0],
                              [2.0, 1.0, -2.0, 1.0]])
#: normalised quintic (s in [0, 1]): coefficients of s^0..s^5 from (q0, v0 T, a0 T^2, q1, v1 T, a1 T^2)
_QUINTIC_NORMALISED = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                                [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
                                [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
                                [-10.0, -6.0, -1.5, 10.0, -4.0, 0.5],
                                [15.0, 8.0, 1.5, -15.0, 7.0, -1.0],
                                [-6.0, -3.0, -0.5, 6.0, -3.0, 0.5]])


class Cubic(PolynomialLaw):
    """Cubic polynomial from ``q0`` to ``q1`` in ``duration`` with boundary velocities ``v0``, ``v1``.

    Rest-to-rest (default) it is ``q0 + (q1 - q0)(3 s^2 - 2 s^3)``, ``s = tau / T`` (002 eq. (195)):
    peak speed 1.5 |q1 - q0| / T, peak acceleration 6 |q1 - q0| / T^2.

    References:
        002 §22.4.1 eqs. (193)-(195); 003 ch. 4 (cubic polynomial timing law).
    """

    PEAK_VELOCITY = 1.5  # rest-to-rest: max |qd| = 1.5 L / T
    PEAK_ACCELERATION = 6.0  # rest-to-rest: max |qdd| = 6 L / T^2

    def __init__(self, q0: ArrayLike, q1: ArrayLike, duration: float, v0: ArrayLike = 0.0,
                 v1: ArrayLike = 0.0, t_start: float = 0.0) -> None:
        a = as_vector(q0, "q0")
        n = a.size
        b = as_vector(q1, "q1", n, broadcast=False)
        T = _check_duration(duration)
        B = np.stack([a, as_vector(v0, "v0", n) * T, b, as_vector(v1, "v1", n) * T])  # (4, n), normalised
        # closed form of the boundary-value system in normalised time s = tau / T (002 eqs. (193)-(195)),
        # then c_k = c_k(normalised) / T^k
        coeffs = (_CUBIC_NORMALISED @ B) * (T ** _NEG_POWERS[:4])
        super().__init__(coeffs.T, T, t_start)


class Quintic(PolynomialLaw):
    """Quintic polynomial with boundary positions, velocities and accelerations.

    Rest-to-rest it is ``q0 + (q1 - q0)(6 s^5 - 15 s^4 + 10 s^3)`` (002 eq. (198)): peak speed
    1.875 L / T, peak acceleration (10 / sqrt(3)) L / T^2.

    References:
        002 §22.4.2 eqs. (196)-(198); 003 Problem 4.1 (Fig. S4.1).
    """

    PEAK_VELOCITY = 1.875  # rest-to-rest: max |qd| at s = 1/2
    PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)  # rest-to-rest: at s = 1/2 -+ sqrt(3)/6

    def __init__(self, q0: ArrayLike, q1: ArrayLike, duration: float, v0: ArrayLike = 0.0,
                 v1: ArrayLike = 0.0, a0: ArrayLike = 0.0, a1: ArrayLike = 0.0,
                 t_start: float = 0.0) -> None:
        a = as_vector(q0, "q0")
        n = a.size
        b = as_vector(q1, "q1", n, broadcast=False)
        T = _check_duration(duration)
        T2 = T * T
        if all(isinstance(x, (float, int)) and x == 0 for x in (v0, v1, a0, a1)):  # rest to rest
            B = np.zeros((6, n))
            B[0], B[3] = a, b
        else:
            B = np.stack([a, as_vector(v0, "v0", n) * T, as_vector(a0, "a0", n) * T2,
                          b, as_vector(v1, "v1", n) * T, as_vector(a1, "a1", n) * T2])  # (6, n), normalised
        # closed form of the 6 x 6 boundary-value system in normalised time s = tau / T (002 eq. (196);
        # rest to rest it is eq. (198)), then c_k = c_k(normalised) / T^k
        coeffs = (_QUINTIC_NORMALISED @ B) * (T ** _NEG_POWERS)
        super().__init__(coeffs.T, T, t_start)


class HalfCosine(TimingLaw):
    """Half-cosine position law ``q0 + (q1 - q0)(1 - cos(pi tau / T)) / 2`` (the "harmonic" law).

    Rest-to-rest with zero end velocities, but the acceleration ``(pi/T)^2 L cos(pi tau/T) / 2`` jumps at
    both ends (it is not zero there). Peak speed (pi/2) L / T, peak acceleration (pi^2/2) L / T^2. It is
    *not* the raised-cosine law of 003 Problem 4.2 (that one is :class:`RaisedCosine`).

    References:
        003 ch. 4 (timing laws; compare with Problem 4.2).
    """

    PEAK_VELOCITY = math.pi / 2.0
    PEAK_ACCELERATION = math.pi**2 / 2.0

    def __init__(self, q0: ArrayLike, q1: ArrayLike, duration: float, t_start: float = 0.0) -> None:
        self.q0 = as_vector(q0, "q0")
        self.n = self.q0.size
        self.q1 = as_vector(q1, "q1", self.n, broadcast=False)
        self.t_start = float(t_start)
        self.t_end = self.t_start + _check_duration(duration)

    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        T = self.duration
        w = math.pi / T
        phase = w * (t - self.t_start)
        delta = self.q1 - self.q0
        q = self.q0 + 0.5 * (1.0 - np.cos(phase))[:, None] * delta
        qd = 0.5 * w * np.sin(phase)[:, None] * delta
        qdd = 0.5 * w * w * np.cos(phase)[:, None] * delta
        return q, qd, qdd


class RaisedCosine(TimingLaw):
    """Raised-cosine velocity law of 003 Problem 4.2: ``qd = k (1 - cos(2 pi tau / T))``, ``k = (q1 - q0) / T``.

    Integrated from rest at q0: ``q = q0 + k (tau - T / (2 pi) sin(2 pi tau / T))`` and
    ``qdd = (2 pi k / T) sin(2 pi tau / T)``: velocity *and* acceleration are zero at both ends (no jump
    in acceleration when starting from or stopping at rest). Peak speed 2 L / T at tau = T/2, peak
    acceleration 2 pi L / T^2 at tau = T/4 and 3T/4. With 003's data (q_i = 0, q_f = 3 rad, t_f = 2 s):
    k = 1.5 rad/s (the solution's "k = 1.5, k1 = 0", k1 = q_i) and a peak speed of 3.0 rad/s.

    References:
        003 Problem 4.2 (Fig. S4.2).
    """

    PEAK_VELOCITY = 2.0
    PEAK_ACCELERATION = 2.0 * math.pi

    def __init__(self, q0: ArrayLike, q1: ArrayLike, duration: float, t_start: float = 0.0) -> None:
        self.q0 = as_vector(q0, "q0")
        self.n = self.q0.size
        self.q1 = as_vector(q1, "q1", self.n, broadcast=False)
        self.t_start = float(t_start)
        self.t_end = self.t_start + _check_duration(duration)

    @property
    def k(self) -> FloatArray:
        """(n,) k = (q1 - q0) / T, half the peak speed [unit/s] (003 Problem 4.2)."""
        return np.asarray((self.q1 - self.q0) / self.duration, dtype=np.float64)

    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        T = self.duration
        w = 2.0 * math.pi / T
        tau = t - self.t_start
        phase = w * tau
        k = self.k
        q = self.q0 + (tau - np.sin(phase) / w)[:, None] * k
        qd = (1.0 - np.cos(phase))[:, None] * k
        qdd = (w * np.sin(phase))[:, None] * k
        return q, qd, qdd


def trapezoidal_min_time(distance: float, vmax: float, amax: float) -> tuple[float, float]:
    """Minimum time of a rest-to-rest motion of length ``distance`` under ``|qd| <= vmax, |qdd| <= amax``.

    Returns ``(T, ta)``: total and acceleration time. Bang-coast-bang when the distance allows
    reaching vmax (``L >= vmax^2 / amax``): ``ta = vmax / amax`` (002 eq. (205)),
    ``T = (L amax + vmax^2) / (amax vmax)`` (002 §22.5.5); otherwise bang-bang,
    ``T = sqrt(4 L / amax)`` (002 §22.5.2), ``ta = T / 2``.

    Raises:
        ValueError: a limit is not a finite number > 0, or the distance is negative.
    """
    L = float(distance)
    if not math.isfinite(L) or L < 0.0:
        raise ValueError(f"distance must be finite and >= 0, got {L}")
    for name, v in (("vmax", vmax), ("amax", amax)):
        if not math.isfinite(v) or v <= 0.0:
            raise ValueError(f"{name} must be a finite number > 0, got {v}")
    if L >= vmax * vmax / amax:
        return (L * amax + vmax * vmax) / (amax * vmax), vmax / amax
    T = math.sqrt(4.0 * L / amax)
    return T, T / 2.0


class Trapezoidal(TimingLaw):
    """Trapezoidal velocity profile (bang-coast-bang acceleration) per joint, common duration.

    Joint i accelerates for ``ta_i`` with ``a_i = v_i / ta_i``, coasts at ``v_i = L_i / (T - ta_i)``
    and decelerates for ``ta_i``; ``ta_i = T/2`` is the bang-bang profile (no coast). Build it with
    :meth:`from_duration` (total time and acceleration fraction), :meth:`from_limits` (minimum time
    under vmax, amax), :meth:`from_duration_and_velocity` or :meth:`from_duration_and_acceleration`.

    Args:
        q0, q1: start and goal, shape (n,) or scalars.
        duration: total time T > 0 [s].
        accel_time: acceleration time ta per joint (or one for all), 0 < ta <= T/2 [s].

    References:
        002 §22.5.3 eqs. (202)-(206); 003 ch. 4, trapezoidal velocity profile (book eq. (4.8)).
    """

    def __init__(self, q0: ArrayLike, q1: ArrayLike, duration: float, accel_time: ArrayLike,
                 t_start: float = 0.0) -> None:
        self.q0 = as_vector(q0, "q0")
        self.n = self.q0.size
        self.q1 = as_vector(q1, "q1", self.n, broadcast=False)
        T = _check_duration(duration)
        ta = as_vector(accel_time, "accel_time", self.n)
        tol = 1e-12 * T
        if np.any(ta <= 0.0) or np.any(ta > T / 2.0 + tol):
            raise ValueError(f"accel_time must be in (0, T/2] = (0, {T / 2.0:.6g}] s, got {ta.tolist()}")
        self.accel_time = np.minimum(ta, T / 2.0)
        self.t_start = float(t_start)
        self.t_end = self.t_start + T
        delta = self.q1 - self.q0
        self.cruise_velocity = delta / (T - self.accel_time)  # signed [unit/s]
        self.acceleration = self.cruise_velocity / self.accel_time  # signed [unit/s^2]

    @classmethod
    def from_duration(cls, q0: ArrayLike, q1: ArrayLike, duration: float, accel_fraction: float = 0.25,
                      t_start: float = 0.0) -> Trapezoidal:
        """Profile of total time T whose acceleration phases each last ``accel_fraction * T``.

        Peak speed L / ((1 - f) T), acceleration L / (f (1 - f) T^2). ``f = 1/2`` is bang-bang.
        """
        f = float(accel_fraction)
        if not (0.0 < f <= 0.5):
            raise ValueError(f"accel_fraction must be in (0, 0.5], got {f}")
        T = _check_duration(duration)
        return cls(q0, q1, T, f * T, t_start)

    @classmethod
    def from_limits(cls, q0: ArrayLike, q1: ArrayLike, vmax: ArrayLike, amax: ArrayLike,
                    t_start: float = 0.0) -> Trapezoidal:
        """Minimum-time rest-to-rest profile under per-joint ``vmax``/``amax``, all joints ending together.

        The slowest joint sets T (002 §22.5.5); every other joint keeps its full ``amax`` and lowers its
        cruise speed to finish at T (see :func:`synchronized_trapezoidal`).
        """
        return synchronized_trapezoidal(q0, q1, vmax, amax, t_start=t_start)

    @classmethod
    def from_duration_and_velocity(cls, q0: ArrayLike, q1: ArrayLike, duration: float, vmax: ArrayLike,
                                   t_start: float = 0.0) -> Trapezoidal:
        """Profile of total time T cruising at ``vmax`` (per joint): ``ta = T - L / vmax``.

        Raises:
            ValueError: ``vmax too small: needs > L/T`` (cannot cover L in T) or ``vmax too big``
                (more than 2 L / T leaves no time to accelerate).
        """
        a = as_vector(q0, "q0")
        n = a.size
        L = np.abs(as_vector(q1, "q1", n, broadcast=False) - a)
        T = _check_duration(duration)
        v = as_vector(vmax, "vmax", n)
        ta = np.empty(n)
        for i in range(n):
            if L[i] == 0.0:
                ta[i] = T / 2.0
                continue
            if v[i] <= L[i] / T:
                raise ValueError(f"vmax too small for joint {i}: needs > L/T = {L[i] / T:.6g}, got {v[i]:.6g}")
            if v[i] > 2.0 * L[i] / T:
                raise ValueError(f"vmax too big for joint {i}: must be <= 2L/T = {2.0 * L[i] / T:.6g} "
                                 f"(else no time is left to accelerate), got {v[i]:.6g}")
            ta[i] = T - L[i] / v[i]
        return cls(a, q1, T, ta, t_start)

    @classmethod
    def from_duration_and_acceleration(cls, q0: ArrayLike, q1: ArrayLike, duration: float,
                                       amax: ArrayLike, t_start: float = 0.0) -> Trapezoidal:
        """Profile of total time T accelerating at ``amax`` (per joint), the slowest cruise that fits.

        ``ta = (T - sqrt(T^2 - 4 L / amax)) / 2``.

        Raises:
            ValueError: ``amax too small: needs >= 4L/T^2`` (even bang-bang cannot cover L in T).
        """
        a = as_vector(q0, "q0")
        n = a.size
        b = as_vector(q1, "q1", n, broadcast=False)
        L = np.abs(b - a)
        T = _check_duration(duration)
        acc = as_vector(amax, "amax", n)
        ta = np.empty(n)
        for i in range(n):
            if L[i] == 0.0:
                ta[i] = T / 2.0
                continue
            need = 4.0 * L[i] / (T * T)
            if acc[i] < need * (1.0 - 1e-12):
                raise ValueError(f"amax too small for joint {i}: needs >= 4L/T^2 = {need:.6g}, got {acc[i]:.6g}")
            ta[i] = 0.5 * (T - math.sqrt(max(T * T - 4.0 * L[i] / acc[i], 0.0)))
        return cls(a, b, T, ta, t_start)

    def breakpoints(self) -> FloatArray:
        """End of the acceleration and start of the deceleration phase of every joint [s]."""
        bp = np.concatenate((self.t_start + self.accel_time, self.t_end - self.accel_time))
        return np.unique(bp[(bp > self.t_start) & (bp < self.t_end)])

    @property
    def peak_velocity(self) -> FloatArray:
        """|cruise velocity| per joint, shape (n,)."""
        return np.abs(self.cruise_velocity)

    @property
    def peak_acceleration(self) -> FloatArray:
        """|acceleration| during the bangs per joint, shape (n,)."""
        return np.abs(self.acceleration)

    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        T = self.duration
        tau = (t - self.t_start)[:, None]  # (N, 1)
        ta = self.accel_time[None, :]
        a = self.acceleration[None, :]
        v = self.cruise_velocity[None, :]
        acc_phase = tau < ta
        dec_phase = tau >= T - ta
        rem = T - tau
        q_acc = self.q0 + 0.5 * a * tau**2
        q_coast = self.q0 + v * (tau - 0.5 * ta)
        q_dec = self.q1 - 0.5 * a * rem**2
        q = np.where(acc_phase, q_acc, np.where(dec_phase, q_dec, q_coast))
        qd = np.where(acc_phase, a * tau, np.where(dec_phase, a * rem, v))
        qdd = np.where(acc_phase, a, np.where(dec_phase, -a, 0.0))
        return q.astype(np.float64), qd.astype(np.float64), qdd.astype(np.float64)


class BangBang(Trapezoidal):
    """Bang-bang profile: accelerate for T/2, decelerate for T/2 (002 eqs. (199)-(201)).

    References:
        002 §22.5.1-22.5.2 (minimum time ``T = sqrt(4 L / amax)``).
    """

    def __init__(self, q0: ArrayLike, q1: ArrayLike, duration: float, t_start: float = 0.0) -> None:
        T = _check_duration(duration)
        super().__init__(q0, q1, T, T / 2.0, t_start)

    @classmethod
    def from_acceleration(cls, q0: ArrayLike, q1: ArrayLike, amax: ArrayLike, t_start: float = 0.0) -> BangBang:
        """Minimum-time bang-bang under per-joint ``amax``: ``T = max_i sqrt(4 L_i / amax_i)``."""
        a = as_vector(q0, "q0")
        n = a.size
        L = np.abs(as_vector(q1, "q1", n, broadcast=False) - a)
        acc = as_vector(amax, "amax", n)
        if np.any(acc <= 0.0):
            raise ValueError(f"amax must be > 0, got {acc.tolist()}")
        T = float(np.max(np.sqrt(4.0 * L / acc)))
        if T <= 0.0:
            raise ValueError("start and goal coincide: a bang-bang motion needs a nonzero distance")
        return cls(a, q1, T, t_start)


def synchronized_trapezoidal(q0: ArrayLike, q1: ArrayLike, vmax: ArrayLike, amax: ArrayLike,
                             t_start: float = 0.0) -> Trapezoidal:
    """Minimum-time trapezoidal motion under per-joint limits with every joint ending together.

    Each joint's own minimum time T_i comes from :func:`trapezoidal_min_time`; ``T = max_i T_i``
    (002 §22.5.5). Joint i then keeps its full ``amax_i`` and cruises at the lower speed
    ``(amax_i T - sqrt(amax_i^2 T^2 - 4 amax_i L_i)) / 2 <= vmax_i`` so that it finishes at T.

    Raises:
        ValueError: a limit is not > 0, or nothing moves (T would be 0).
    """
    a = as_vector(q0, "q0")
    n = a.size
    b = as_vector(q1, "q1", n, broadcast=False)
    v = as_vector(vmax, "vmax", n)
    acc = as_vector(amax, "amax", n)
    L = np.abs(b - a)
    times = [trapezoidal_min_time(float(L[i]), float(v[i]), float(acc[i]))[0] for i in range(n)]
    T = max(times)
    if T <= 0.0:
        raise ValueError("start and goal coincide on every joint: nothing to plan")
    return Trapezoidal.from_duration_and_acceleration(a, b, T, acc, t_start)
