"""Piecewise-polynomial trajectory interpolation and tolerance checks (pure, no ROS).

Follows ros2_control's ``joint_trajectory_controller``: between two points the segment is
linear (positions only), cubic Hermite (positions + velocities) or quintic Hermite (positions,
velocities and accelerations); before the first point the trajectory starts from the state at
its start time (``time_from_start = 0``); after the last point it holds that point with zero
velocity and acceleration. The same class serves joint trajectories (n joints) and Cartesian
position trajectories (3 coordinates).

References:
    002 section 22.4 (cubic and quintic polynomials); ros2_control joint_trajectory_controller
    (``interpolation_methods: splines``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vec = NDArray[np.float64]


class TrajectoryError(ValueError):
    """A trajectory is malformed (message says which point/field and why)."""


def _array(x: ArrayLike | None, m: int, n: int, what: str) -> Vec | None:
    if x is None:
        return None
    arr = np.asarray(x, dtype=float)
    if arr.size == 0:
        return None
    if arr.shape != (m, n):
        raise TrajectoryError(f"{what}: expected {m} points x {n} values, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise TrajectoryError(f"{what}: contains NaN or inf")
    return arr


class Trajectory:
    """A time-parametrised trajectory through points, sampled at absolute times.

    Args:
        times: (m,) times from start of the points [s], strictly increasing, >= 0.
        positions: (m, n) point positions.
        velocities: optional (m, n) point velocities (cubic segments).
        accelerations: optional (m, n) point accelerations (quintic segments; needs velocities).
        start_time: absolute time the trajectory starts [s] (``time_from_start`` is added to it).
        start_state: optional (q, qd) at ``start_time``; used as the point at time 0 when the
            first point is later than 0 (zero acceleration).

    Raises:
        TrajectoryError: empty, mismatched array sizes, non-finite values, non-increasing or
            negative times, accelerations without velocities.
    """

    def __init__(self, times: ArrayLike, positions: ArrayLike, velocities: ArrayLike | None = None,
                 accelerations: ArrayLike | None = None, start_time: float = 0.0,
                 start_state: tuple[ArrayLike, ArrayLike] | None = None) -> None:
        t = np.asarray(times, dtype=float).reshape(-1)
        m = t.shape[0]
        if m == 0:
            raise TrajectoryError("trajectory has no points")
        p = np.asarray(positions, dtype=float)
        if p.ndim != 2 or p.shape[0] != m:
            raise TrajectoryError(f"positions: expected {m} points (one per time), got shape {p.shape}")
        n = p.shape[1]
        pos = _array(p, m, n, "positions")
        assert pos is not None
        vel = _array(velocities, m, n, "velocities")
        acc = _array(accelerations, m, n, "accelerations")
        if acc is not None and vel is None:
            raise TrajectoryError("accelerations given without velocities")
        if not np.isfinite(t).all():
            raise TrajectoryError("time_from_start contains NaN or inf")
        if t[0] < 0:
            raise TrajectoryError(f"time_from_start of point 0 is negative ({t[0]} s)")
        bad = np.nonzero(np.diff(t) <= 0)[0]
        if bad.size:
            i = int(bad[0])
            raise TrajectoryError(f"time_from_start must increase strictly: point {i + 1} at {t[i + 1]} s "
                                  f"is not after point {i} at {t[i]} s")
        if start_state is not None and t[0] > 0:
            q0 = np.asarray(start_state[0], dtype=float).reshape(n)
            qd0 = np.asarray(start_state[1], dtype=float).reshape(n)
            t = np.concatenate(([0.0], t))
            pos = np.vstack((q0, pos))
            vel = None if vel is None else np.vstack((qd0, vel))
            acc = None if acc is None else np.vstack((np.zeros(n), acc))
        self.times: Vec = t
        self.positions: Vec = pos
        self.velocities: Vec | None = vel
        self.accelerations: Vec | None = acc
        self.start_time = float(start_time)
        self.n = n
        self.kind = "quintic" if acc is not None else ("cubic" if vel is not None else "linear")
        self._seg = -1
        self._coef = np.zeros((6, n))

    @property
    def end_time(self) -> float:
        """Absolute time of the last point [s]."""
        return self.start_time + float(self.times[-1])

    @property
    def final_position(self) -> Vec:
        """Position of the last point, shape (n,)."""
        out: Vec = self.positions[-1]
        return out

    def _segment_coefficients(self, i: int) -> None:
        """Polynomial coefficients c_0..c_5 (in s = time since point i) of segment i -> i+1."""
        T = float(self.times[i + 1] - self.times[i])
        p0, p1 = self.positions[i], self.positions[i + 1]
        c = self._coef
        c.fill(0.0)
        c[0] = p0
        if self.velocities is None:
            c[1] = (p1 - p0) / T
        elif self.accelerations is None:
            v0, v1 = self.velocities[i], self.velocities[i + 1]
            c[1] = v0
            c[2] = (3 * (p1 - p0) - (2 * v0 + v1) * T) / T**2
            c[3] = (-2 * (p1 - p0) + (v0 + v1) * T) / T**3
        else:
            v0, v1 = self.velocities[i], self.velocities[i + 1]
            a0, a1 = self.accelerations[i], self.accelerations[i + 1]
            h = p1 - p0
            c[1] = v0
            c[2] = a0 / 2
            c[3] = (20 * h - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
            c[4] = (-30 * h + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (2 * T**4)
            c[5] = (12 * h - 6 * (v1 + v0) * T + (a1 - a0) * T**2) / (2 * T**5)
        self._seg = i

    def sample(self, t: float, q: Vec, qd: Vec, qdd: Vec) -> None:
        """Write the reference at absolute time ``t`` [s] into ``q``, ``qd``, ``qdd`` (each (n,)).

        Before the start the first point is held; after the end the last point (zero velocity
        and acceleration).
        """
        s = t - self.start_time
        times = self.times
        if s <= times[0]:
            q[:] = self.positions[0]
            qdd.fill(0.0)
            if self.velocities is None:
                qd.fill(0.0)
            else:
                qd[:] = self.velocities[0]
            return
        if s >= times[-1]:
            q[:] = self.positions[-1]
            qd.fill(0.0)
            qdd.fill(0.0)
            return
        i = int(np.searchsorted(times, s, side="right")) - 1
        if i != self._seg:
            self._segment_coefficients(i)
        tau = s - float(times[i])
        c = self._coef
        q[:] = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))))
        qd[:] = c[1] + tau * (2 * c[2] + tau * (3 * c[3] + tau * (4 * c[4] + tau * 5 * c[5])))
        qdd[:] = 2 * c[2] + tau * (6 * c[3] + tau * (12 * c[4] + tau * 20 * c[5]))


def order_joints(trajectory_joints: Sequence[str], robot_joints: Sequence[str]) -> list[int]:
    """Column index in the trajectory of each robot joint.

    Raises:
        TrajectoryError: unknown joint names, repeated names or missing joints (listed).
    """
    names = list(trajectory_joints)
    unknown = [j for j in names if j not in robot_joints]
    if unknown:
        raise TrajectoryError(f"unknown joints {unknown} (robot joints: {list(robot_joints)})")
    if len(set(names)) != len(names):
        raise TrajectoryError(f"repeated joint names in {names}")
    missing = [j for j in robot_joints if j not in names]
    if missing:
        raise TrajectoryError(f"trajectory lacks joints {missing}: every joint of the robot must be given")
    return [names.index(j) for j in robot_joints]


def per_joint_tolerance(values: Sequence[float], n: int, what: str) -> Vec:
    """Tolerance vector: () -> no check (inf), one value -> all joints, n values -> per joint; 0 = no check."""
    if len(values) == 0:
        return np.full(n, np.inf)
    arr = np.asarray(tuple(values), dtype=float)
    if arr.shape[0] == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape[0] != n:
        raise ValueError(f"{what}: expected 1 or {n} values, got {arr.shape[0]}")
    return np.where(arr > 0, arr, np.inf)


def violated(error: Vec, tolerance: Vec) -> int:
    """Index of the first joint with |error| > tolerance, or -1 when all are within."""
    bad = np.nonzero(np.abs(error) > tolerance)[0]
    return int(bad[0]) if bad.size else -1


AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


def circle_reference(t: float, center: Vec, radius: float, period_s: float, axes: str,
                     x: Vec, xd: Vec, xdd: Vec) -> None:
    """Point moving counter-clockwise on a circle, written into ``x``, ``xd``, ``xdd`` (each (3,)).

    p(t) = c + r (cos ωt u + sin ωt v), ω = 2π / period, u and v the two world axes named by
    ``axes`` (``"xz"``: the course's planar (x, y) plane of the planar arms). t = 0 is at c + r u.

    Args:
        t: time since the start of the circle [s].
        center: (3,) circle centre, world frame [m].
        radius: [m].
        period_s: time of one turn [s], > 0.
        axes: two distinct letters among x, y, z.
    """
    if len(axes) != 2 or axes[0] == axes[1] or any(a not in AXIS_INDEX for a in axes):
        raise ValueError(f"circle axes must be two distinct letters among x, y, z; got {axes!r}")
    if period_s <= 0:
        raise ValueError(f"circle period must be > 0, got {period_s}")
    i, j = AXIS_INDEX[axes[0]], AXIS_INDEX[axes[1]]
    w = 2.0 * np.pi / period_s
    c, s = np.cos(w * t), np.sin(w * t)
    x[:] = center
    x[i] += radius * c
    x[j] += radius * s
    xd.fill(0.0)
    xd[i], xd[j] = -radius * w * s, radius * w * c
    xdd.fill(0.0)
    xdd[i], xdd[j] = -radius * w * w * c, -radius * w * w * s
