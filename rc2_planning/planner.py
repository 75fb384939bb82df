"""Goal -> trajectory planning with validation, as used by the ``trajectory_planner`` node (pure, no ROS).

A :class:`Planner` holds a robot model, the chosen timing law and the limits; ``plan_joint``,
``plan_waypoints`` and ``plan_cartesian`` return a :class:`Plan` (the timing law and its samples,
times from 0) or raise :class:`GoalRejected` saying why (wrong size, NaN, beyond joint limits,
unreachable, infeasible timing).

References:
    003 ch. 4 (timing laws, splines, Cartesian paths); 002 §21.0.1 (time scaling), §22.4-22.5.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rc2_planning.cartesian import (
    CartesianSamples,
    CartesianTrajectory,
    LinearPath,
    joint_trajectory_from_cartesian,
    quaternion_from_matrix,
    solve_position_ik,
)
from rc2_planning.mintime import TimeScaled, dense_times, min_time_torque, min_time_uniform_scaling, torques_along
from rc2_planning.multipoint import CubicSpline, ParabolicBlend
from rc2_planning.sync import SHAPES, make_point_to_point, min_duration
from rc2_planning.timing import ArrayLike, FloatArray, SampledTrajectory, TimingLaw
from rc2_planning.topp import JointPath, LinePath, SplinePath, time_optimal

__all__ = ["MULTIPOINT_LAWS", "TIMING_LAWS", "GoalRejected", "Limits", "Plan", "Planner", "PlannerModel"]

MULTIPOINT_LAWS = ("spline", "parabolic_blend")
# The fastest timing of the path itself (straight joint line for one goal, natural spline through waypoints)
# under the torque, velocity and acceleration limits (rc2_planning.topp).
TIME_OPTIMAL = "time_optimal"
TIMING_LAWS = (*SHAPES, *MULTIPOINT_LAWS, TIME_OPTIMAL)
# Relative slack when comparing a sampled peak with a limit: minimum times are found on a grid of ~2000
# samples, and a published sample between two grid points can exceed the grid's peak by
# O((T/4000)^2 |f''/f|) < 1e-6 of a smooth signal; 1e-5 leaves a margin and is invisible physically.
LIMIT_SLACK = 1e-5


class GoalRejected(ValueError):
    """A goal cannot be planned; the message says why."""


class PlannerModel(Protocol):
    """The model interface the planner uses (``rc2_control.model.RobotModel``)."""

    nv: int

    @property
    def effort_limit(self) -> FloatArray: ...

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray: ...

    def gravity(self, q: ArrayLike) -> FloatArray: ...

    def fk(self, q: ArrayLike, frame: str | None = None) -> FloatArray: ...

    def jacobian(self, q: ArrayLike, frame: str | None = None) -> FloatArray: ...

    def jacobian_dot_qd(self, q: ArrayLike, qd: ArrayLike, frame: str | None = None) -> FloatArray: ...


@dataclass(frozen=True)
class Limits:
    """Per-joint limits (n,); None = not imposed.

    Attributes:
        lower, upper: position limits [rad or m].
        velocity: |qd| limits. acceleration: |qdd| limits. effort: |tau| limits [N m or N].
    """

    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray | None = None
    acceleration: FloatArray | None = None
    effort: FloatArray | None = None


@dataclass(frozen=True)
class Plan:
    """A planned motion.

    Attributes:
        law: the joint timing law (times from 0 at the start of the motion) or None for Cartesian plans.
        samples: joint samples every sample period, ``t[0] = 0``, ``t[-1]`` = duration.
        cartesian: Cartesian samples (same times) for Cartesian goals, else None.
        duration: total time [s].
        peak_effort: max |tau_i| / tau_max_i along the samples (inverse dynamics), or NaN if not checked.
    """

    law: TimingLaw | None
    samples: SampledTrajectory
    cartesian: CartesianSamples | None
    duration: float
    peak_effort: float


def _vector(x: ArrayLike, n: int, what: str) -> FloatArray:
    arr = np.atleast_1d(np.asarray(x, dtype=np.float64))
    if arr.ndim != 1 or arr.size != n:
        raise GoalRejected(f"{what}: expected {n} values, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise GoalRejected(f"{what}: contains NaN or inf: {arr.tolist()}")
    return arr


class Planner:
    """Plans joint, waypoint and Cartesian goals for one robot.

    Args:
        model: dynamics + kinematics (``RobotModel``).
        timing_law: one of :data:`TIMING_LAWS`.
        limits: position/velocity/acceleration/effort limits.
        sample_period_s: time between published samples [s].
        minimize_time: choose the shortest duration the limits allow instead of the given one.
        accel_fraction: acceleration time / total time of trapezoidal (bang-coast-bang) profiles.
        check_effort: refuse (or, minimising, lengthen) motions whose inverse dynamics exceed the effort limits.
        blend_time_s: blend duration of ``parabolic_blend`` [s].
        start_tolerance: max distance between the start state and a first waypoint given at time 0.
        viscous_friction: (n,) viscous friction added to the torque check (not with ``time_optimal``).
        topp_intervals: grid intervals of ``time_optimal`` (its duration exceeds the continuous optimum
            by O(1/N): 3.5e-4 s of 0.936 s for the pendulum swing-up at N = 1000).
    """

    def __init__(self, model: PlannerModel, timing_law: str, limits: Limits, sample_period_s: float = 0.01,
                 minimize_time: bool = False, accel_fraction: float = 0.25, check_effort: bool = True,
                 blend_time_s: float = 0.2, start_tolerance: float = 1e-3,
                 viscous_friction: FloatArray | None = None, topp_intervals: int = 1000) -> None:
        if timing_law not in TIMING_LAWS:
            raise ValueError(f"timing_law {timing_law!r} is not one of {list(TIMING_LAWS)}")
        if not (0.0 < accel_fraction <= 0.5):
            raise ValueError(f"accel_fraction must be in (0, 0.5], got {accel_fraction}")
        if not (sample_period_s > 0.0 and math.isfinite(sample_period_s)):
            raise ValueError(f"sample_period_s must be > 0, got {sample_period_s}")
        self.model = model
        self.n = model.nv
        self.timing_law = timing_law
        self.limits = limits
        for name in ("velocity", "acceleration", "effort"):
            lim = getattr(limits, name)
            if lim is not None and (lim.shape != (self.n,) or np.any(lim <= 0.0)):
                raise ValueError(f"{name} limits must be {self.n} values > 0, got {np.asarray(lim).tolist()}")
        self.dt = float(sample_period_s)
        self.minimize_time = minimize_time
        self.accel_fraction = float(accel_fraction)
        self.check_effort = check_effort and limits.effort is not None
        self.blend_time_s = float(blend_time_s)
        self.start_tolerance = float(start_tolerance)
        self.viscous_friction = viscous_friction
        if timing_law == TIME_OPTIMAL and viscous_friction is not None and np.any(viscous_friction):
            raise ValueError("timing_law time_optimal does not model viscous friction (its torque is not linear in "
                             "sd^2): give zero viscous friction")
        if not (isinstance(topp_intervals, int) and topp_intervals >= 1):
            raise ValueError(f"topp_intervals must be an integer >= 1, got {topp_intervals}")
        self.topp_intervals = topp_intervals

    # ----------------------------------------------------------------------------- checks
    def _check_position(self, q: FloatArray, what: str) -> None:
        lo, hi = self.limits.lower, self.limits.upper
        bad = np.flatnonzero((q < lo) | (q > hi))
        if bad.size:
            j = int(bad[0])
            raise GoalRejected(f"{what} beyond the joint limits: joint {j} = {q[j]:.6g} not in "
                               f"[{lo[j]:.6g}, {hi[j]:.6g}]")

    def _ratios(self, s: SampledTrajectory) -> tuple[float, float, float]:
        """Peak |qd|/vmax, |qdd|/amax, |tau|/tau_max over the samples (0 where not imposed)."""
        rv = ra = re = 0.0
        if self.limits.velocity is not None:
            rv = float(np.max(np.abs(s.qd) / self.limits.velocity))
        if self.limits.acceleration is not None:
            ra = float(np.max(np.abs(s.qdd) / self.limits.acceleration))
        if self.check_effort and self.limits.effort is not None:
            re = float(np.max(np.abs(self._torques(s)) / self.limits.effort))
        return rv, ra, re

    def _torques(self, s: SampledTrajectory) -> FloatArray:
        tau = np.array([self.model.inverse_dynamics(s.q[j], s.qd[j], s.qdd[j]) for j in range(s.t.size)])
        if self.viscous_friction is not None:
            tau = tau + self.viscous_friction * s.qd
        return np.asarray(tau, dtype=np.float64)

    def _finish(self, law: TimingLaw | None, samples: SampledTrajectory, cart: CartesianSamples | None) -> Plan:
        for j in range(samples.t.size):
            self._check_position(samples.q[j], f"the motion at t = {samples.t[j]:.4g} s is")
        rv, ra, re = self._ratios(samples)
        names = ("velocity", "acceleration", "effort")
        for name, r in zip(names, (rv, ra, re)):
            if r > 1.0 + LIMIT_SLACK:
                fix = "use a longer duration or minimize_time" if not self.minimize_time else "limits too tight"
                raise GoalRejected(f"{name} limit exceeded by a factor {r:.4g} along the motion ({fix}; a uniform "
                                   f"slow-down by {math.sqrt(r) if name != 'velocity' else r:.4g} would do)")
        duration = float(samples.t[-1] - samples.t[0])
        return Plan(law, samples, cart, duration, re if self.check_effort else float("nan"))

    def _scale_to_limits(self, law: TimingLaw) -> TimingLaw:
        """Uniformly time-scale ``law`` to the shortest duration within velocity/acceleration/effort limits."""
        dense = law.sample(times=dense_times(law, 2001))
        k = 0.0
        if self.limits.velocity is not None:
            k = max(k, float(np.max(np.abs(dense.qd) / self.limits.velocity)))
        if self.limits.acceleration is not None:
            k = max(k, math.sqrt(float(np.max(np.abs(dense.qdd) / self.limits.acceleration))))
        if self.check_effort and self.limits.effort is not None:
            try:
                res = min_time_uniform_scaling(self.model, law, self.limits.effort)
            except ValueError as exc:
                raise GoalRejected(str(exc)) from exc
            k = max(k, res.duration / law.duration)
        if k <= 0.0:
            raise GoalRejected("minimize_time needs at least one velocity, acceleration or effort limit")
        return TimeScaled(law, k)

    def _time_optimal(self, path: JointPath, duration: float) -> Plan:
        """Time-optimal timing of ``path`` (minimize_time), or that motion slowed uniformly to ``duration``.

        Slowing down keeps every limit: qd scales by 1/k, qdd by 1/k^2, and the torque
        g + (tau - g)/k^2 (002 eq. (187)) lies between the feasible tau and g, which is feasible too.
        """
        lim = self.limits
        try:
            law: TimingLaw = time_optimal(self.model, path, lim.effort, lim.velocity, lim.acceleration,
                                          intervals=self.topp_intervals, use_effort=self.check_effort)
        except ValueError as exc:
            raise GoalRejected(f"time_optimal: {exc}") from exc
        if not self.minimize_time:
            T = float(duration)
            if not (math.isfinite(T) and T > 0.0):
                raise GoalRejected(f"goal duration must be > 0 s, got {T}")
            if T < law.duration:
                raise GoalRejected(f"the fastest motion along this path within the limits takes {law.duration:.6g} s, "
                                   f"more than the {T:.6g} s asked (use minimize_time or a longer duration)")
            law = TimeScaled(law, T / law.duration)
        return self._finish(law, law.sample(dt=self.dt), None)

    # ----------------------------------------------------------------------------- goals
    def plan_joint(self, q_start: ArrayLike, q_goal: ArrayLike, duration: float) -> Plan:
        """Rest-to-rest motion from ``q_start`` to ``q_goal`` in ``duration`` [s] (or the minimum time)."""
        q0 = _vector(q_start, self.n, "start position")
        q1 = _vector(q_goal, self.n, "goal position")
        self._check_position(q0, "start position")
        self._check_position(q1, "goal position")
        if self.timing_law in MULTIPOINT_LAWS:
            return self.plan_waypoints(q0, q1[None, :], [duration] if not self.minimize_time else None, duration)
        if np.allclose(q0, q1, rtol=0.0, atol=1e-12):
            raise GoalRejected("goal equals the start position: nothing to plan")
        if self.timing_law == TIME_OPTIMAL:
            return self._time_optimal(LinePath(q0, q1), duration)
        shape, f = self.timing_law, self.accel_fraction
        if self.minimize_time:
            T = min_duration(shape, q0, q1, self.limits.velocity, self.limits.acceleration, f)
            if self.check_effort and self.limits.effort is not None:
                try:
                    res = min_time_torque(self.model, lambda d: make_point_to_point(shape, q0, q1, d, f),
                                          self.limits.effort, t_low=max(T, 1e-3), tol=1e-6,
                                          viscous_friction=self.viscous_friction)
                except ValueError as exc:
                    raise GoalRejected(str(exc)) from exc
                T = res.duration
            if T <= 0.0:
                raise GoalRejected("minimize_time needs at least one velocity, acceleration or effort limit")
        else:
            T = float(duration)
            if not (math.isfinite(T) and T > 0.0):
                raise GoalRejected(f"goal duration must be > 0 s, got {T}")
        law = make_point_to_point(shape, q0, q1, T, f)
        return self._finish(law, law.sample(dt=self.dt), None)

    def plan_waypoints(self, q_start: ArrayLike | None, points: Sequence[ArrayLike] | FloatArray,
                       times: ArrayLike | None, duration: float = 0.0) -> Plan:
        """Motion through ``points`` (k, n) at ``times`` (k,) [s from the start] with the multi-point law.

        With ``time_optimal`` the points (with the start) define a natural cubic spline path whose knots are the
        given times (else chord length), and the path is then timed optimally (the times shape the path only).
        If ``times[0] > 0`` the start position is prepended at t = 0; if ``times[0] == 0`` the first point
        is the start and must be within ``start_tolerance`` of ``q_start``. Without times, the points are
        spread evenly over ``duration`` (minimising time: over 1 s, then time-scaled to the limits).
        """
        if self.timing_law not in (*MULTIPOINT_LAWS, TIME_OPTIMAL):
            raise GoalRejected(f"timing_law {self.timing_law} plans single goals; waypoints need spline, "
                               f"parabolic_blend or time_optimal")
        P = np.asarray(points, dtype=np.float64)
        if P.ndim != 2 or P.shape[1] != self.n or P.shape[0] < 1:
            raise GoalRejected(f"waypoints: expected k x {self.n} positions, got shape {P.shape}")
        if not np.all(np.isfinite(P)):
            raise GoalRejected("waypoints contain NaN or inf")
        for i, p in enumerate(P):
            self._check_position(p, f"waypoint {i}")
        k = P.shape[0]
        if times is None or np.asarray(times).size == 0:
            total = 1.0 if self.minimize_time else float(duration)
            if not (math.isfinite(total) and total > 0.0):
                raise GoalRejected("waypoints without times need a duration > 0 s")
            t = np.linspace(0.0, total, k + 1)[1:]
        else:
            t = np.atleast_1d(np.asarray(times, dtype=np.float64))
            if t.size != k or not np.all(np.isfinite(t)):
                raise GoalRejected(f"waypoints: {t.size} times for {k} points (or non-finite times)")
        if np.any(np.diff(t) <= 0.0) or t[0] < 0.0:
            raise GoalRejected(f"waypoint times must be >= 0 and strictly increasing, got {t.tolist()}")
        if t[0] > 0.0:
            if q_start is None:
                raise GoalRejected("no start position known (give start.position or publish /joint_states)")
            q0 = _vector(q_start, self.n, "start position")
            self._check_position(q0, "start position")
            P = np.vstack([q0, P])
            t = np.concatenate([[0.0], t])
        elif q_start is not None:
            q0 = _vector(q_start, self.n, "start position")
            gap = float(np.max(np.abs(P[0] - q0)))
            if gap > self.start_tolerance:
                raise GoalRejected(f"the first waypoint (at t = 0) is {gap:.4g} away from the start position "
                                   f"(tolerance {self.start_tolerance:.4g})")
        if P.shape[0] < 2:
            raise GoalRejected("need at least one waypoint besides the start")
        if self.timing_law == TIME_OPTIMAL:
            given = times is not None and np.asarray(times).size > 0
            try:
                path = SplinePath(P, t if given else None)
            except ValueError as exc:
                raise GoalRejected(f"waypoints: {exc}") from exc
            return self._time_optimal(path, float(t[-1]))
        try:
            law: TimingLaw
            if self.timing_law == "spline":
                law = CubicSpline(t, P, boundary="virtual")  # rest to rest, C2 (003 Problem 4.4)
            else:
                law = ParabolicBlend(t + 0.5 * self.blend_time_s, P, self.blend_time_s)  # starts at t = 0
        except ValueError as exc:
            raise GoalRejected(str(exc)) from exc
        if self.minimize_time:
            law = self._scale_to_limits(law)
        return self._finish(law, law.sample(dt=self.dt), None)

    def plan_cartesian(self, q_start: ArrayLike, p_goal: ArrayLike, duration: float) -> Plan:
        """Straight-line end-effector motion from the current position to ``p_goal`` (xyz, world) [m].

        The path coordinate follows the timing law (point-to-point shapes; the multi-point laws use a
        quintic); the orientation is kept. Joint samples come from position IK along the path;
        minimising time scales the motion uniformly to the joint limits.
        """
        q0 = _vector(q_start, self.n, "start position")
        p1 = _vector(p_goal, 3, "Cartesian goal position")
        p0 = self.model.fk(q0)[:3, 3]
        R0 = self.model.fk(q0)[:3, :3]
        try:
            q_goal = solve_position_ik(self.model, p1, q0, tol=1e-7)
        except ValueError as exc:
            raise GoalRejected(f"Cartesian goal {p1.tolist()}: {exc}") from exc
        self._check_position(q_goal, "the joint solution of the Cartesian goal is")
        try:
            path = LinearPath(p0, p1)
        except ValueError as exc:
            raise GoalRejected(f"Cartesian goal: {exc}") from exc
        shape = self.timing_law if self.timing_law in SHAPES else "quintic"
        T = 1.0 if self.minimize_time else float(duration)
        if not (math.isfinite(T) and T > 0.0):
            raise GoalRejected(f"goal duration must be > 0 s, got {T}")
        traj = CartesianTrajectory(path, make_point_to_point(shape, 0.0, path.length, T, self.accel_fraction), R0)
        try:
            joints = joint_trajectory_from_cartesian(self.model, traj, q0, self.dt, tol=1e-7)
        except ValueError as exc:
            raise GoalRejected(f"Cartesian path: {exc}") from exc
        if self.minimize_time:
            rv, ra, re = self._ratios(joints)
            k = max(rv, math.sqrt(ra), math.sqrt(re) if re > 0 else 0.0)
            if k <= 0.0:
                raise GoalRejected("minimize_time needs at least one velocity, acceleration or effort limit")
            # effort does not scale exactly as 1/k^2 with gravity: iterate until within the limits
            for _ in range(20):
                scaled = CartesianTrajectory(path, TimeScaled(make_point_to_point(shape, 0.0, path.length, T,
                                                                                  self.accel_fraction), k), R0)
                joints = joint_trajectory_from_cartesian(self.model, scaled, q0, self.dt, tol=1e-7)
                rv, ra, re = self._ratios(joints)
                worst = max(rv, ra, re)
                if worst <= 1.0 + LIMIT_SLACK:
                    break
                k *= math.sqrt(worst) * 1.001
            traj = scaled
        path_samples = traj.evaluate(joints.t)
        return self._finish(None, joints, self._with_joint_orientation(path_samples, joints))

    def _with_joint_orientation(self, c: CartesianSamples, joints: SampledTrajectory) -> CartesianSamples:
        """Cartesian samples whose orientation and angular rates are those the joint motion produces.

        Position-only IK leaves the orientation to the arm (a planar arm cannot hold it): the published
        orientation is ``fk(q)``, the angular velocity ``J_w qd`` and acceleration ``J_w qdd + Jdot_w qd``.
        """
        quats = np.empty_like(c.quaternion)
        twist, accel = c.twist.copy(), c.accel.copy()
        for j in range(joints.t.size):
            q, qd, qdd = joints.q[j], joints.qd[j], joints.qdd[j]
            quats[j] = quaternion_from_matrix(self.model.fk(q)[:3, :3])
            J = self.model.jacobian(q)
            twist[j, 3:] = J[3:] @ qd
            accel[j, 3:] = J[3:] @ qdd + self.model.jacobian_dot_qd(q, qd)[3:]
        return CartesianSamples(c.t, c.position, quats, twist, accel)


def peak_torque(model: PlannerModel, law: TimingLaw, samples: int = 2001) -> FloatArray:
    """Max |tau_i| along a law (per joint) [N m]: convenience for reports and tests."""
    _, tau = torques_along(model, law, samples)
    return np.asarray(np.max(np.abs(tau), axis=0), dtype=np.float64)
