"""Geometric paths in C: length, shortcutting, and timing through the existing rest-to-rest laws.

A path is a list of waypoints joined by straight (torus) segments. :func:`shortcut` removes detours
by replacing sub-paths with one segment wherever the dense check allows it. :class:`PathTrajectory`
times a path segment by segment with a rest-to-rest law of :mod:`rc2_planning.sync` (cubic,
quintic, raised cosine, trapezoidal, bang-bang): every joint of a segment follows the same normalised
profile, so the motion stays *on* the straight segment, and the collision-free path stays
collision-free whatever the timing. The segment durations are the minimum ones the velocity and
acceleration limits allow (002 §22.5.5, via :func:`rc2_planning.sync.min_duration`), or proportional
to the segment lengths at a given total.

References:
    003 ch. 12 (path planning, then timing: ch. 4); 002 §22.4-22.5 (timing laws and minimum times);
    003 Problem 4.4 (cubic spline with virtual points, used by :func:`timed_spline`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from rc2_planning.cspace import FloatArray, PlanarArm, torus_difference, unwrap_path
from rc2_planning.mintime import TimeScaled
from rc2_planning.multipoint import CubicSpline
from rc2_planning.sync import SHAPES, make_point_to_point, min_duration
from rc2_planning.timing import ArrayLike, TimingLaw, as_vector

__all__ = ["PathTrajectory", "path_length", "shortcut", "timed_spline"]


def path_length(path: npt.ArrayLike, wrap: npt.NDArray[np.bool_] | None = None) -> float:
    """Sum of the torus distances between consecutive waypoints [rad]."""
    P = np.asarray(path, dtype=np.float64)
    if P.shape[0] < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(torus_difference(P[:-1], P[1:], wrap), axis=1)))


def shortcut(arm: PlanarArm, path: npt.ArrayLike, rng: np.random.Generator, attempts: int = 100,
             step: float = 0.01) -> FloatArray:
    """Random shortcutting followed by one greedy pass; the result is free under the same dense check.

    Each attempt picks two waypoints i < j at random and, if the straight torus segment between them
    is free, drops the waypoints in between. The greedy pass then joins each kept waypoint to the
    farthest later one it sees. Returns the unwrapped path (never longer than the input).
    """
    P = unwrap_path(np.asarray(path, dtype=np.float64), arm.wrap)
    for _ in range(attempts):
        if P.shape[0] <= 2:
            break
        i, j = sorted(rng.choice(P.shape[0], size=2, replace=False).tolist())
        if j - i < 2:
            continue
        if arm.motion_free(P[i], P[j], step):
            P = np.vstack([P[: i + 1], P[j:]])
    keep = [0]
    while keep[-1] < P.shape[0] - 1:
        i = keep[-1]
        nxt = i + 1
        for j in range(P.shape[0] - 1, i + 1, -1):
            if arm.motion_free(P[i], P[j], step):
                nxt = j
                break
        keep.append(nxt)
    return unwrap_path(P[keep], arm.wrap)


class PathTrajectory(TimingLaw):
    """A waypoint path timed rest-to-rest on every segment with one of :data:`rc2_planning.sync.SHAPES`.

    Args:
        path: waypoints (k, n), already unwrapped (as the planners return them).
        shape: timing law name.
        velocity, acceleration: per-joint limits (n,) (None = not imposed); with at least one, each
            segment gets its minimum duration.
        duration: total duration [s] used when no limit is given (split by segment length).
        accel_fraction: acceleration phase fraction of the trapezoidal shapes.
    """

    def __init__(self, path: npt.ArrayLike, shape: str = "quintic", velocity: ArrayLike | None = None,
                 acceleration: ArrayLike | None = None, duration: float | None = None,
                 accel_fraction: float = 0.25) -> None:
        if shape not in SHAPES:
            raise ValueError(f"shape {shape!r} is not one of {list(SHAPES)}")
        P = np.asarray(path, dtype=np.float64)
        if P.ndim != 2 or P.shape[0] < 2 or not np.all(np.isfinite(P)):
            raise ValueError(f"a path needs at least two finite waypoints, got shape {P.shape}")
        seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
        P = np.vstack([P[:1], P[1:][seg > 0.0]])  # drop repeated waypoints
        if P.shape[0] < 2:
            raise ValueError("the path does not move")
        self.path = P
        self.n = P.shape[1]
        if velocity is None and acceleration is None:
            if duration is None or not (duration > 0.0 and math.isfinite(duration)):
                raise ValueError("give velocity/acceleration limits or a total duration > 0")
            lengths = np.linalg.norm(np.diff(P, axis=0), axis=1)
            T = duration * lengths / float(np.sum(lengths))
        else:
            T = np.array([min_duration(shape, P[i], P[i + 1], velocity, acceleration, accel_fraction)
                          for i in range(P.shape[0] - 1)])
        self.knots = np.concatenate([[0.0], np.cumsum(T)])
        self.laws = [make_point_to_point(shape, P[i], P[i + 1], float(T[i]), accel_fraction, float(self.knots[i]))
                     for i in range(P.shape[0] - 1)]
        self.t_start = 0.0
        self.t_end = float(self.knots[-1])

    def breakpoints(self) -> FloatArray:
        """Waypoint arrival times (interior) [s]."""
        return np.asarray(self.knots[1:-1], dtype=np.float64)

    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        seg = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.laws) - 1)
        q = np.zeros((t.size, self.n))
        qd = np.zeros_like(q)
        qdd = np.zeros_like(q)
        for k in np.unique(seg).tolist():
            m = seg == k
            a, b, c = self.laws[k].evaluate(t[m])
            q[m], qd[m], qdd[m] = a, b, c
        return q, qd, qdd


def timed_spline(arm: PlanarArm, path: npt.ArrayLike, velocity: ArrayLike, acceleration: ArrayLike,
                 step: float = 0.01, max_refinements: int = 6) -> TimingLaw:
    """A C2 cubic spline through the waypoints (no stops), checked against the obstacles and refined until free.

    The knot times are the rest-to-rest quintic minimum times of the segments (a conservative start);
    the spline (003 Problem 4.4, rest to rest) is then uniformly time-scaled to the velocity and
    acceleration limits (002 eqs. (184)-(187)) and sampled densely enough that no joint moves more
    than ``step`` between two samples, every sample collision-checked. A spline cuts the corners of
    the piecewise-linear path, so where a sample collides the midpoints of the segments around it are
    added as waypoints (the spline is pulled back towards the checked path) and the spline rebuilt.

    Raises:
        ValueError: still colliding after ``max_refinements`` refinements, or an invalid path.
    """
    P = np.asarray(path, dtype=np.float64)
    if P.ndim != 2 or P.shape[0] < 2:
        raise ValueError(f"a path needs at least two waypoints, got shape {P.shape}")
    v = as_vector(velocity, "velocity", P.shape[1])
    a = as_vector(acceleration, "acceleration", P.shape[1])
    for _ in range(max_refinements + 1):
        T = np.array([max(min_duration("quintic", P[i], P[i + 1], v, a), 1e-3) for i in range(P.shape[0] - 1)])
        knots = np.concatenate([[0.0], np.cumsum(T)])
        base = CubicSpline(knots, P, boundary="virtual")
        dense = base.sample(dt=float(knots[-1]) / 4000.0)
        k = max(float(np.max(np.abs(dense.qd) / v)), math.sqrt(float(np.max(np.abs(dense.qdd) / a))), 1e-9)
        law: TimingLaw = TimeScaled(base, k)
        move = float(np.max(np.abs(np.diff(dense.q, axis=0))))
        m = max(4000, math.ceil(4000 * move / step))
        s = base.sample(dt=float(knots[-1]) / m)
        hit = arm.in_collision(s.q)
        if not np.any(hit):
            return law
        bad = np.unique(np.clip(np.searchsorted(knots, s.t[hit], side="right") - 1, 0, P.shape[0] - 2))
        mids = {int(i): 0.5 * (P[i] + P[i + 1]) for i in bad.tolist()}
        rows: list[FloatArray] = []
        for i in range(P.shape[0]):
            rows.append(P[i])
            if i in mids:
                rows.append(mids[i])
        P = np.array(rows)
    raise ValueError(f"the spline through the path still collides after {max_refinements} refinements")
