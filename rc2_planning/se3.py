"""Straight-line trajectories in SE(3): position along a segment, orientation by SLERP, one timing law.

A normalised timing law σ(t) from 0 to 1 (any scalar law of :mod:`rc2_planning.timing`: cubic,
quintic, trapezoidal, ...) drives both parts at once, so that position and orientation start and
stop together:

    p(t) = p0 + σ(t) (p1 − p0)                      ṗ = σ̇ Δp,     p̈ = σ̈ Δp
    R(t) = R(σ(t) ϑ, r) R0, with R(ϑ, r) = R1 R0ᵀ   ω = σ̇ ϑ r,    ω̇ = σ̈ ϑ r   (world frame)

which is SLERP between the unit quaternions of R0 and R1 (the shorter arc, ϑ ≤ π). Unlike
:class:`rc2_planning.cartesian.CartesianTrajectory` (arc-length timing of a path) it also carries a
pure rotation (Δp = 0). Samples are the fields of a ``trajectory_msgs/MultiDOFJointTrajectoryPoint``
(one transform, twist and acceleration per point; :meth:`SE3Line.multidof_points`), and
:func:`joint_trajectory_from_se3` turns them into joints with the 6-D IK of
:mod:`rc2_control.ik` (q̇ = J^# V, q̈ = J^# (A − J̇ q̇), 002 eq. (189)).

References:
    003 ch. 4 (operational-space trajectories: segment, orientation by angle and axis), 003 (2.27)-(2.33);
    002 eq. (189).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rc2_control import orientation as ori
from rc2_control.ik import LevenbergMarquardtIK, PoseModel
from rc2_planning.cartesian import CartesianSamples
from rc2_planning.timing import ArrayLike, FloatArray, Quintic, SampledTrajectory, TimingLaw

__all__ = ["MultiDofPoint", "SE3Line", "SE3Segments", "joint_trajectory_from_se3"]


@dataclass(frozen=True)
class MultiDofPoint:
    """One point of a MultiDOFJointTrajectory (one joint: the end effector), world frame.

    Attributes:
        time_from_start: [s].
        translation: (3,) [m]. rotation: (4,) quaternion (x, y, z, w).
        velocity: (6,) twist [m/s; rad/s]. acceleration: (6,) [m/s²; rad/s²].
    """

    time_from_start: float
    translation: FloatArray
    rotation: FloatArray
    velocity: FloatArray
    acceleration: FloatArray


class SE3Line:
    """Straight line from pose T0 to pose T1 (4x4) under a normalised timing law.

    Args:
        T0, T1: start and end poses (4x4 homogeneous, world frame).
        timing: scalar timing law from 0 to 1 (default: a quintic of ``duration`` with zero end
            velocities and accelerations).
        duration: used for the default timing [s].

    Raises:
        ValueError: the poses are not rigid transforms, or the timing law is not a 0 -> 1 scalar law.
    """

    def __init__(self, T0: ArrayLike, T1: ArrayLike, timing: TimingLaw | None = None,
                 duration: float = 2.0) -> None:
        self.T0 = self._pose(T0, "T0")
        self.T1 = self._pose(T1, "T1")
        self.timing = Quintic(0.0, 1.0, duration) if timing is None else timing
        if self.timing.n != 1:
            raise ValueError(f"the timing law must be scalar (n = 1), got n = {self.timing.n}")
        s0 = float(self.timing(self.timing.t_start)[0][0])
        s1 = float(self.timing(self.timing.t_end)[0][0])
        if abs(s0) > 1e-9 or abs(s1 - 1.0) > 1e-9:
            raise ValueError(f"the timing law must run from 0 to 1, got {s0:.6g} -> {s1:.6g}")
        self.dp = self.T1[:3, 3] - self.T0[:3, 3]
        self.q0 = ori.quaternion_from_matrix(self.T0[:3, :3])
        self.q1 = ori.quaternion_from_matrix(self.T1[:3, :3])
        axis, angle = ori.axis_angle(self.T1[:3, :3] @ self.T0[:3, :3].T)
        self.axis, self.angle = axis, angle

    @staticmethod
    def _pose(T: ArrayLike, name: str) -> FloatArray:
        M = np.asarray(T, dtype=np.float64)
        if M.shape != (4, 4) or not np.all(np.isfinite(M)):
            raise ValueError(f"{name} must be a finite 4x4 homogeneous transform")
        R = M[:3, :3]
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise ValueError(f"{name}: the rotation part is not a rotation matrix")
        return M

    @property
    def t_start(self) -> float:
        return self.timing.t_start

    @property
    def t_end(self) -> float:
        return self.timing.t_end

    def pose(self, t: float) -> FloatArray:
        """T(t) (4x4)."""
        s = float(self.timing(t)[0][0])
        R = ori.matrix_from_quaternion(ori.slerp(self.q0, self.q1, s))
        return ori.transform(R, self.T0[:3, 3] + s * self.dp)

    def evaluate(self, t: ArrayLike) -> CartesianSamples:
        """Poses, twists and accelerations at times t (N,) [s] (orientation by SLERP)."""
        ts = np.atleast_1d(np.asarray(t, dtype=np.float64))
        s, sd, sdd = (x[:, 0] for x in self.timing.evaluate(ts))
        p = self.T0[:3, 3][None, :] + s[:, None] * self.dp[None, :]
        quats = np.array([ori.slerp(self.q0, self.q1, float(si)) for si in s])
        w_dir = self.angle * self.axis
        twist = np.hstack((sd[:, None] * self.dp[None, :], sd[:, None] * w_dir[None, :]))
        accel = np.hstack((sdd[:, None] * self.dp[None, :], sdd[:, None] * w_dir[None, :]))
        return CartesianSamples(ts, p, quats, twist, accel)

    def sample(self, dt: float) -> CartesianSamples:
        """Samples every ``dt`` seconds, the last one at the end time exactly."""
        return self.evaluate(self.timing.sample(dt=dt).t)

    def multidof_points(self, dt: float) -> list[MultiDofPoint]:
        """The samples as MultiDOFJointTrajectory points, ``time_from_start`` from ``t_start``."""
        smp = self.sample(dt)
        return [MultiDofPoint(float(smp.t[k] - self.t_start), smp.position[k].copy(), smp.quaternion[k].copy(),
                              smp.twist[k].copy(), smp.accel[k].copy()) for k in range(smp.t.size)]


class SE3Segments:
    """Rest-to-rest straight SE(3) segments through a list of poses, one quintic timing per segment.

    The pick-and-place pattern (approach, descend, grasp, lift, transfer, descend): segment k goes from
    ``poses[k]`` to ``poses[k + 1]`` in ``durations[k]`` seconds, starting when segment k − 1 ends
    (velocity and acceleration are zero at every via pose). It has the interface of
    :class:`SE3Line` (``t_start``, ``t_end``, ``pose``, ``evaluate``, ``sample``, ``multidof_points``),
    so :func:`joint_trajectory_from_se3` takes it too.

    Raises:
        ValueError: fewer than two poses, or not one positive duration per segment.
    """

    def __init__(self, poses: list[FloatArray], durations: list[float], t_start: float = 0.0) -> None:
        if len(poses) < 2 or len(durations) != len(poses) - 1:
            raise ValueError(f"need >= 2 poses and one duration per segment, got {len(poses)} poses and "
                             f"{len(durations)} durations")
        self.segments: list[SE3Line] = []
        t = float(t_start)
        for k, d in enumerate(durations):
            if not (math.isfinite(d) and d > 0):
                raise ValueError(f"segment {k}: duration must be > 0, got {d}")
            self.segments.append(SE3Line(poses[k], poses[k + 1], Quintic(0.0, 1.0, d, t_start=t)))
            t += d

    @property
    def t_start(self) -> float:
        return self.segments[0].t_start

    @property
    def t_end(self) -> float:
        return self.segments[-1].t_end

    def _segment(self, t: float) -> SE3Line:
        for seg in self.segments:
            if t < seg.t_end:
                return seg
        return self.segments[-1]

    def pose(self, t: float) -> FloatArray:
        """T(t) (4x4)."""
        return self._segment(t).pose(t)

    def evaluate(self, t: ArrayLike) -> CartesianSamples:
        """Samples at times t (N,) [s], each from the segment running at that time."""
        ts = np.atleast_1d(np.asarray(t, dtype=np.float64))
        parts = [self._segment(float(tk)).evaluate([tk]) for tk in ts]
        return CartesianSamples(ts, np.vstack([p.position for p in parts]), np.vstack([p.quaternion for p in parts]),
                                np.vstack([p.twist for p in parts]), np.vstack([p.accel for p in parts]))

    def sample(self, dt: float) -> CartesianSamples:
        """Samples every ``dt`` seconds from t_start, the last one at t_end exactly."""
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be > 0, got {dt}")
        n = math.floor((self.t_end - self.t_start) / dt + 1e-9)
        ts: FloatArray = self.t_start + dt * np.arange(n + 1, dtype=np.float64)
        if self.t_end - ts[-1] > 1e-12:
            ts = np.append(ts, self.t_end)
        return self.evaluate(ts)

    def multidof_points(self, dt: float) -> list[MultiDofPoint]:
        """The samples as MultiDOFJointTrajectory points, ``time_from_start`` from ``t_start``."""
        smp = self.sample(dt)
        return [MultiDofPoint(float(smp.t[k] - self.t_start), smp.position[k].copy(), smp.quaternion[k].copy(),
                              smp.twist[k].copy(), smp.accel[k].copy()) for k in range(smp.t.size)]


class _JointModel(PoseModel, Protocol):
    def jacobian_dot_qd(self, q: FloatArray, qd: FloatArray, frame: str | None = None) -> FloatArray: ...


def joint_trajectory_from_se3(model: _JointModel, line: SE3Line | SE3Segments, q_init: ArrayLike, dt: float,
                              tol: float = 1e-9) -> SampledTrajectory:
    """Joint samples along an SE(3) line: IK (warm-started, limits enforced), q̇ = J^# V, q̈ = J^# (A − J̇ q̇).

    Raises:
        ValueError: a sample has no IK solution within ``tol`` inside the joint limits.
    """
    smp = line.sample(dt)
    ik = LevenbergMarquardtIK(model, tol=tol, max_iter=100, max_restarts=0)
    q = np.asarray(q_init, dtype=np.float64).copy()
    n = q.shape[0]
    Q = np.empty((smp.t.size, n))
    QD = np.empty_like(Q)
    QDD = np.empty_like(Q)
    for k in range(smp.t.size):
        T_d = ori.transform(ori.matrix_from_quaternion(smp.quaternion[k]), smp.position[k])
        sol = ik.solve(T_d, q0=q)
        if not sol.success:
            raise ValueError(f"SE(3) sample {k} at t = {smp.t[k]:.4g} s has no IK solution inside the limits "
                             f"(error {sol.error:.3g})")
        q = sol.q
        Jp = np.linalg.pinv(model.jacobian(q))
        qd = Jp @ smp.twist[k]
        Q[k], QD[k] = q, qd
        QDD[k] = Jp @ (smp.accel[k] - model.jacobian_dot_qd(q, qd))
    return SampledTrajectory(t=smp.t, q=Q, qd=QD, qdd=QDD)
