"""Cartesian paths (straight segment, circular arc) with a timing law on the path coordinate.

A path ``p(s)`` is parametrised by its arc length ``s`` [m]; a scalar timing law ``s(t)`` (any law of
:mod:`rc2_planning.timing`, from 0 to the path length) gives ``p(t) = p(s(t))``,
``pd = p'(s) sd`` and ``pdd = p'(s) sdd + p''(s) sd^2``. The orientation goes from ``R0`` to ``R1``
about a fixed axis with the same normalised timing. :func:`joint_trajectory_from_cartesian`
turns a Cartesian trajectory into joints by inverse kinematics (position only).

References:
    003 ch. 4, Problems 4.7-4.8 (circle in space via the book's (4.39) path and (4.44) timing: half
    circle with tf = 2 s, trapezoidal path coordinate with sd_c = 1, Fig. S4.7); 002 eq. (189)
    (q = J^# (r - Jdot qd) for accelerations); 001 (task-space cubic splines).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rc2_planning.timing import ArrayLike, FloatArray, SampledTrajectory, TimingLaw, as_vector

__all__ = [
    "CartesianSamples",
    "CartesianTrajectory",
    "CircularPath",
    "KinematicModel",
    "LinearPath",
    "Path",
    "joint_trajectory_from_cartesian",
    "quaternion_from_matrix",
    "rotation_about",
    "solve_position_ik",
]


def _unit(v: FloatArray, name: str) -> FloatArray:
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise ValueError(f"{name} must be a nonzero vector")
    return np.asarray(v / norm, dtype=np.float64)


def _skew(w: FloatArray) -> FloatArray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rotation_about(axis: FloatArray, angle: float) -> FloatArray:
    """Rotation matrix of ``angle`` [rad] about the unit ``axis`` (Rodrigues), shape (3, 3)."""
    K = _skew(axis)
    R = np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)
    return np.asarray(R, dtype=np.float64)


def _axis_angle(R: FloatArray) -> tuple[FloatArray, float]:
    """Unit axis and angle in [0, pi] of a rotation matrix."""
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])  # 2 sin(angle) axis
    angle = math.atan2(0.5 * float(np.linalg.norm(v)), 0.5 * (float(np.trace(R)) - 1.0))
    if angle < 1e-12:
        return np.array([0.0, 0.0, 1.0]), 0.0
    if math.pi - angle < 1e-6:  # near pi: axis from the symmetric part
        B = 0.5 * (R + np.eye(3))
        axis = np.sqrt(np.clip(np.diag(B), 0.0, None))
        j = int(np.argmax(axis))
        axis = B[j] / axis[j]
        return _unit(axis, "axis"), angle
    return _unit(v, "axis"), angle


def quaternion_from_matrix(R: FloatArray) -> FloatArray:
    """Unit quaternion ``(x, y, z, w)`` (ROS order, w >= 0) of a rotation matrix."""
    axis, angle = _axis_angle(R)
    q = np.concatenate((axis * math.sin(angle / 2.0), [math.cos(angle / 2.0)]))
    return np.asarray(q, dtype=np.float64)


def _as_rotation(R: ArrayLike | None) -> FloatArray:
    if R is None:
        return np.eye(3)
    M = np.asarray(R, dtype=np.float64)
    if M.shape == (4,):  # quaternion x, y, z, w
        x, y, z, w = _unit(M, "quaternion")
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    if M.shape != (3, 3) or not np.allclose(M @ M.T, np.eye(3), atol=1e-6):
        raise ValueError("orientation must be a rotation matrix (3, 3) or a quaternion (x, y, z, w)")
    return M


class Path(Protocol):
    """A geometric path parametrised by arc length s in [0, length]."""

    length: float

    def position(self, s: FloatArray) -> FloatArray:
        """Points (N, 3) [m] at arc lengths s (N,)."""
        ...

    def tangent(self, s: FloatArray) -> FloatArray:
        """dp/ds (N, 3), unit vectors."""
        ...

    def curvature(self, s: FloatArray) -> FloatArray:
        """d^2p/ds^2 (N, 3) [1/m]."""
        ...


class LinearPath:
    """Straight segment ``p(s) = p0 + s (p1 - p0) / |p1 - p0|``, s in [0, |p1 - p0|].

    References:
        003 ch. 4 (rectilinear segment, book eq. (4.34)).
    """

    def __init__(self, p0: ArrayLike, p1: ArrayLike) -> None:
        self.p0 = as_vector(p0, "p0", 3, broadcast=False)
        self.p1 = as_vector(p1, "p1", 3, broadcast=False)
        self.length = float(np.linalg.norm(self.p1 - self.p0))
        if self.length < 1e-12:
            raise ValueError("a straight segment needs two distinct points")
        self.direction = (self.p1 - self.p0) / self.length

    def position(self, s: FloatArray) -> FloatArray:
        return np.asarray(self.p0 + s[:, None] * self.direction, dtype=np.float64)

    def tangent(self, s: FloatArray) -> FloatArray:
        return np.tile(self.direction, (s.size, 1))

    def curvature(self, s: FloatArray) -> FloatArray:
        return np.zeros((s.size, 3))


class CircularPath:
    """Circular arc in space: centre ``c``, start point ``p0``, rotation ``angle`` about ``axis``.

    ``p(s) = c + R [rho cos(s/rho), rho sin(s/rho), 0]`` with ``R = [x', y', z']``,
    ``x' = (p0 - c)/rho``, ``z' = axis`` (``angle > 0``: counter-clockwise about axis),
    ``y' = z' x x'``; length ``rho |angle|``.

    Raises:
        ValueError: ``p0 - c`` not orthogonal to the axis, zero radius or zero angle.

    References:
        003 Problem 4.8 (book eq. (4.39)).
    """

    def __init__(self, center: ArrayLike, axis: ArrayLike, start: ArrayLike, angle: float) -> None:
        self.center = as_vector(center, "center", 3, broadcast=False)
        z = _unit(as_vector(axis, "axis", 3, broadcast=False), "axis")
        r0 = as_vector(start, "start", 3, broadcast=False) - self.center
        self.radius = float(np.linalg.norm(r0))
        if self.radius < 1e-9:
            raise ValueError("the start point coincides with the centre: zero radius")
        if abs(float(r0 @ z)) > 1e-9 * max(1.0, self.radius):
            raise ValueError("start - center must be orthogonal to the axis (the arc lies in a plane through c)")
        if not math.isfinite(angle) or abs(angle) < 1e-12:
            raise ValueError(f"arc angle must be finite and nonzero, got {angle}")
        if angle < 0.0:
            z = -z
        x = r0 / self.radius
        self.R = np.column_stack((x, np.cross(z, x), z))
        self.angle = abs(float(angle))
        self.length = self.radius * self.angle

    @classmethod
    def through(cls, p0: ArrayLike, p_mid: ArrayLike, p1: ArrayLike) -> CircularPath:
        """The arc from ``p0`` through ``p_mid`` to ``p1``.

        Raises:
            ValueError: the three points are collinear.
        """
        a = as_vector(p0, "p0", 3, broadcast=False)
        b = as_vector(p_mid, "p_mid", 3, broadcast=False)
        c = as_vector(p1, "p1", 3, broadcast=False)
        u, v = b - a, c - a
        n = np.cross(u, v)
        nn = float(n @ n)
        if nn < 1e-18:
            raise ValueError("the three points are collinear: no circle through them")
        center = a + (np.cross(n, u) * float(v @ v) + np.cross(v, n) * float(u @ u)) / (2.0 * nn)
        axis = n / math.sqrt(nn)
        r_a, r_c = a - center, c - center
        ang = math.atan2(float(np.cross(r_a, r_c) @ axis), float(r_a @ r_c))
        if ang <= 0.0:
            ang += 2.0 * math.pi
        return cls(center, axis, a, ang)

    def position(self, s: FloatArray) -> FloatArray:
        phi = s / self.radius
        local = self.radius * np.column_stack((np.cos(phi), np.sin(phi), np.zeros_like(phi)))
        return np.asarray(self.center + local @ self.R.T, dtype=np.float64)

    def tangent(self, s: FloatArray) -> FloatArray:
        phi = s / self.radius
        local = np.column_stack((-np.sin(phi), np.cos(phi), np.zeros_like(phi)))
        return np.asarray(local @ self.R.T, dtype=np.float64)

    def curvature(self, s: FloatArray) -> FloatArray:
        phi = s / self.radius
        local = np.column_stack((-np.cos(phi), -np.sin(phi), np.zeros_like(phi))) / self.radius
        return np.asarray(local @ self.R.T, dtype=np.float64)


@dataclass(frozen=True)
class CartesianSamples:
    """A Cartesian trajectory sampled at times t.

    Attributes:
        t: (N,) [s].
        position: (N, 3) [m].
        quaternion: (N, 4) orientation (x, y, z, w).
        twist: (N, 6) linear velocity [m/s] then angular velocity [rad/s], world frame.
        accel: (N, 6) linear [m/s^2] then angular [rad/s^2] acceleration, world frame.
    """

    t: FloatArray
    position: FloatArray
    quaternion: FloatArray
    twist: FloatArray
    accel: FloatArray


class CartesianTrajectory:
    """A path with a timing law on its arc length, and an orientation interpolated from R0 to R1.

    Args:
        path: a :class:`LinearPath` or :class:`CircularPath` (anything with the :class:`Path` methods).
        timing: scalar timing law (n = 1) from s = 0 to s = path.length [m].
        R0, R1: start/end orientations (3x3 or quaternion xyzw); default identity / R0. The rotation
            ``R0^T R1`` is executed about its fixed axis with angle ``theta(t) = angle * s(t) / length``.
    """

    def __init__(self, path: Path, timing: TimingLaw, R0: ArrayLike | None = None,
                 R1: ArrayLike | None = None) -> None:
        if timing.n != 1:
            raise ValueError(f"the timing law of a path must be scalar (n = 1), got n = {timing.n}")
        s0, s1 = timing(timing.t_start)[0][0], timing(timing.t_end)[0][0]
        tol = 1e-9 * max(1.0, path.length)
        if abs(s0) > tol or abs(s1 - path.length) > tol:
            raise ValueError(f"the timing law must run from s = 0 to s = {path.length:.6g} (path length), "
                             f"got {s0:.6g} -> {s1:.6g}")
        self.path = path
        self.timing = timing
        self.R0 = _as_rotation(R0)
        self.R1 = self.R0 if R1 is None else _as_rotation(R1)
        self._axis_local, self._angle = _axis_angle(self.R0.T @ self.R1)
        self._axis_world = self.R0 @ self._axis_local

    @property
    def t_start(self) -> float:
        return self.timing.t_start

    @property
    def t_end(self) -> float:
        return self.timing.t_end

    def evaluate(self, t: ArrayLike) -> CartesianSamples:
        """Poses, twists and accelerations at times t (N,) [s]."""
        ts = np.atleast_1d(np.asarray(t, dtype=np.float64))
        s, sd, sdd = (x[:, 0] for x in self.timing.evaluate(ts))
        s = np.clip(s, 0.0, self.path.length)
        p = self.path.position(s)
        tan = self.path.tangent(s)
        v = tan * sd[:, None]
        a = tan * sdd[:, None] + self.path.curvature(s) * (sd * sd)[:, None]
        k = self._angle / self.path.length
        quats = np.array([quaternion_from_matrix(self.R0 @ rotation_about(self._axis_local, k * si)) for si in s])
        w = self._axis_world[None, :] * (k * sd)[:, None]
        wd = self._axis_world[None, :] * (k * sdd)[:, None]
        return CartesianSamples(ts, p, quats, np.hstack((v, w)), np.hstack((a, wd)))

    def sample(self, dt: float) -> CartesianSamples:
        """Samples every ``dt`` seconds, last sample at the end time exactly."""
        return self.evaluate(self.timing.sample(dt=dt).t)


class KinematicModel(Protocol):
    """What inverse kinematics needs of a model (``rc2_control.model.RobotModel`` provides it)."""

    nv: int

    def fk(self, q: ArrayLike, frame: str | None = None) -> FloatArray: ...

    def jacobian(self, q: ArrayLike, frame: str | None = None) -> FloatArray: ...

    def jacobian_dot_qd(self, q: ArrayLike, qd: ArrayLike, frame: str | None = None) -> FloatArray: ...


def solve_position_ik(model: KinematicModel, p_target: ArrayLike, q_init: ArrayLike, tol: float = 1e-9,
                      max_iterations: int = 200, damping: float = 1e-6,
                      lower: FloatArray | None = None, upper: FloatArray | None = None) -> FloatArray:
    """Joint position reaching the end-effector position ``p_target`` (damped least squares, Newton).

    Returns:
        q (n,) with ``|fk(q)[:3, 3] - p_target| <= tol`` [m].

    Raises:
        ValueError: ``unreachable`` (the residual stays above tol: outside the workspace, e.g. off the
            plane of a planar arm) or the solution breaks the joint limits ``lower``/``upper``.

    References:
        003 ch. 3 (inverse kinematics algorithms), 002 §2 (pseudo-inverse, damped least squares).
    """
    target = as_vector(p_target, "p_target", 3, broadcast=False)
    q = as_vector(q_init, "q_init", model.nv).copy()
    err = np.inf
    for _ in range(max_iterations):
        e = target - model.fk(q)[:3, 3]
        err = float(np.linalg.norm(e))
        if err <= tol:
            break
        J = model.jacobian(q)[:3]
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(3), e)
        q = q + dq
        if float(np.linalg.norm(dq)) < 1e-14:
            break
    if err > tol:
        raise ValueError(f"unreachable: position {target.tolist()} not reached (residual {err:.3g} m)")
    if lower is not None and upper is not None and (np.any(q < lower) or np.any(q > upper)):
        raise ValueError(f"the joint solution {q.tolist()} for {target.tolist()} is beyond the joint limits")
    return q


def joint_trajectory_from_cartesian(model: KinematicModel, traj: CartesianTrajectory, q_init: ArrayLike,
                                    dt: float, tol: float = 1e-9, lower: FloatArray | None = None,
                                    upper: FloatArray | None = None) -> SampledTrajectory:
    """Joint samples following the trajectory's positions (orientation ignored), every ``dt``.

    ``q`` by inverse kinematics warm-started from the previous sample, ``qd = J^# pd`` and
    ``qdd = J^# (pdd - Jdot qd)`` with the position rows of the Jacobian (002 eq. (189), q0dd = 0).

    Raises:
        ValueError: a sample is unreachable or beyond the joint limits.
    """
    samples = traj.sample(dt)
    q = as_vector(q_init, "q_init", model.nv).copy()
    Q = np.empty((samples.t.size, model.nv))
    QD = np.empty_like(Q)
    QDD = np.empty_like(Q)
    for j in range(samples.t.size):
        q = solve_position_ik(model, samples.position[j], q, tol=tol, lower=lower, upper=upper)
        Jp = np.linalg.pinv(model.jacobian(q)[:3])
        qd = Jp @ samples.twist[j, :3]
        qdd = Jp @ (samples.accel[j, :3] - model.jacobian_dot_qd(q, qd)[:3])
        Q[j], QD[j], QDD[j] = q, qd, qdd
    return SampledTrajectory(t=samples.t, q=Q, qd=QD, qdd=QDD)

