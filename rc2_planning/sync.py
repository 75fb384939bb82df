"""Multi-joint synchronisation and minimum time under per-joint velocity/acceleration limits.

All joints start and finish together; the slowest joint (the largest of the single-joint minimum
times) sets the duration, and the others are slowed down to match it.

References:
    002 §22.5.2 and §22.5.5 (minimum time of bang-bang / bang-coast-bang as the maximum over the
    joints of the single-joint times); 003 ch. 4 (trapezoidal velocity profile).
"""

from __future__ import annotations

import numpy as np

from rc2_planning.timing import (
    ArrayLike,
    BangBang,
    Cubic,
    HalfCosine,
    Quintic,
    RaisedCosine,
    TimingLaw,
    Trapezoidal,
    as_vector,
    synchronized_trapezoidal,
)

__all__ = [
    "SHAPES",
    "make_point_to_point",
    "min_duration",
    "peak_factors",
    "synchronized_trapezoidal",
]

# raised_cosine is 003 Problem 4.2's law (velocity k (1 - cos 2 pi t / T)); half_cosine the position law
# (1 - cos pi t / T) / 2, whose acceleration jumps at both ends.
SHAPES = ("cubic", "quintic", "raised_cosine", "half_cosine", "trapezoidal", "bang_coast_bang", "bang_bang")


def peak_factors(shape: str, accel_fraction: float = 0.25) -> tuple[float, float]:
    """``(cv, ca)`` of a rest-to-rest shape: peak speed ``cv L / T``, peak acceleration ``ca L / T^2``.

    For a trapezoidal/bang-coast-bang shape with acceleration phases ``f T``: ``cv = 1/(1-f)``,
    ``ca = 1/(f(1-f))``; bang-bang is ``f = 1/2`` (``ca = 4``, 002 §22.5.2).
    """
    if shape == "cubic":
        return Cubic.PEAK_VELOCITY, Cubic.PEAK_ACCELERATION
    if shape == "quintic":
        return Quintic.PEAK_VELOCITY, Quintic.PEAK_ACCELERATION
    if shape == "raised_cosine":
        return RaisedCosine.PEAK_VELOCITY, RaisedCosine.PEAK_ACCELERATION
    if shape == "half_cosine":
        return HalfCosine.PEAK_VELOCITY, HalfCosine.PEAK_ACCELERATION
    if shape in ("trapezoidal", "bang_coast_bang", "bang_bang"):
        f = 0.5 if shape == "bang_bang" else float(accel_fraction)
        if not (0.0 < f <= 0.5):
            raise ValueError(f"accel_fraction must be in (0, 0.5], got {f}")
        return 1.0 / (1.0 - f), 1.0 / (f * (1.0 - f))
    raise ValueError(f"unknown timing shape {shape!r}: expected one of {list(SHAPES)}")


def min_duration(shape: str, q0: ArrayLike, q1: ArrayLike, vmax: ArrayLike | None = None,
                 amax: ArrayLike | None = None, accel_fraction: float = 0.25) -> float:
    """Smallest T for which a rest-to-rest ``shape`` from q0 to q1 respects the limits on every joint.

    ``T = max_i max(cv L_i / vmax_i, sqrt(ca L_i / amax_i))`` with :func:`peak_factors`; a limit given
    as None is not imposed. Returns 0 when no limit is given or nothing moves.

    Raises:
        ValueError: a limit is not > 0 or has the wrong size.
    """
    a = as_vector(q0, "q0")
    n = a.size
    L = np.abs(as_vector(q1, "q1", n, broadcast=False) - a)
    cv, ca = peak_factors(shape, accel_fraction)
    T = 0.0
    if vmax is not None:
        v = as_vector(vmax, "vmax", n)
        if np.any(v <= 0.0):
            raise ValueError(f"vmax must be > 0 on every joint, got {v.tolist()}")
        T = max(T, float(np.max(cv * L / v)))
    if amax is not None:
        acc = as_vector(amax, "amax", n)
        if np.any(acc <= 0.0):
            raise ValueError(f"amax must be > 0 on every joint, got {acc.tolist()}")
        T = max(T, float(np.max(np.sqrt(ca * L / acc))))
    return T


def make_point_to_point(shape: str, q0: ArrayLike, q1: ArrayLike, duration: float,
                        accel_fraction: float = 0.25, t_start: float = 0.0) -> TimingLaw:
    """Rest-to-rest law of a named ``shape`` (one of :data:`SHAPES`) with a common duration."""
    if shape == "cubic":
        return Cubic(q0, q1, duration, t_start=t_start)
    if shape == "quintic":
        return Quintic(q0, q1, duration, t_start=t_start)
    if shape == "raised_cosine":
        return RaisedCosine(q0, q1, duration, t_start=t_start)
    if shape == "half_cosine":
        return HalfCosine(q0, q1, duration, t_start=t_start)
    if shape in ("trapezoidal", "bang_coast_bang"):
        return Trapezoidal.from_duration(q0, q1, duration, accel_fraction, t_start)
    if shape == "bang_bang":
        return BangBang(q0, q1, duration, t_start)
    raise ValueError(f"unknown timing shape {shape!r}: expected one of {list(SHAPES)}")

