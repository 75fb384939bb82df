"""``trajectory_planner`` node: goals in, timed trajectories out (thin wrapper of rc2_planning.planner).

Goals come from parameters (scripted scenarios: ``goal.position`` + ``goal.duration_s``, or
``waypoints.positions`` (flattened, k x n) + ``waypoints.times``) or from topics:

- ``planner/joint_goal`` (sensor_msgs/JointState: names + positions; header.stamp = start time, 0 = on arrival),
- ``planner/waypoints`` (trajectory_msgs/JointTrajectory: positions, optional time_from_start),
- ``planner/cartesian_goal`` (geometry_msgs/PoseStamped in ``world``: straight line of the end effector).

Publishes ``/joint_trajectory`` (trajectory_msgs/JointTrajectory, LATCHED_QOS: positions, velocities,
accelerations, time_from_start every ``sample_period_s``; header.stamp = start time in sim seconds,
0 = the controller starts it at the first state after arrival), ``/cartesian_trajectory``
(trajectory_msgs/MultiDOFJointTrajectory, one end-effector transform per point, LATCHED_QOS),
``planner/path`` (nav_msgs/Path of the end effector, for display) and ``/diagnostics``. An invalid goal
(wrong size, NaN, beyond joint limits, unreachable, infeasible timing) is refused with a logged reason
and a diagnostics entry, and nothing is published. The start of a motion is ``start.position``, else
the latest /joint_states (subscribed only when ``start.position`` is empty), else the end of the last plan.

``timing_law: time_optimal`` times the path itself (straight joint line to a goal, natural spline through
waypoints) in the minimum time the effort, velocity and acceleration limits allow, with the limits
holding between samples too (rc2_planning.topp; grid ``time_optimal_intervals``; docs/time_optimal.md).

References:
    003 ch. 4 (trajectory planning); 002 §21.0.1, §21.0.4, §22.4-22.5; docs/architecture.md (topics, bad input).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import PoseStamped, Transform, Twist
from nav_msgs.msg import Path
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import (
    JointTrajectory,
    JointTrajectoryPoint,
    MultiDOFJointTrajectory,
    MultiDOFJointTrajectoryPoint,
)

from rc2_control.model import RobotModel
from rc2_core import rosutil
from rc2_core.params import param
from rc2_core.robots import load_robot_spec
from rc2_planning.planner import TIMING_LAWS, GoalRejected, Limits, Plan, Planner

CARTESIAN_OUTPUTS = ("cartesian", "joint", "both")


@dataclass(frozen=True)
class PlannerParams:
    """Top-level parameters of ``trajectory_planner`` (scripted goals: ``goal.*``, ``waypoints.*``, ``start.*``)."""

    robot: str = param("planar_2r", "robot name in config/robots (or a .urdf path)")
    timing_law: str = param("quintic", "timing law", choices=TIMING_LAWS)
    velocity_limit: tuple[float, ...] = param((), "|qd| limit per joint [rad/s] (() = from the URDF)", low=1e-9)
    acceleration_limit: tuple[float, ...] = param((), "|qdd| limit per joint [rad/s^2] (() = none)", low=1e-9)
    effort_limit: tuple[float, ...] = param((), "|tau| limit per joint [N m] (() = from the URDF)", low=1e-9)
    check_effort: bool = param(True, "check the inverse dynamics against the effort limits")
    sample_period_s: float = param(0.01, "time between trajectory points [s]", low=1e-4, high=10.0)
    minimize_time: bool = param(False, "use the shortest duration the limits allow (else goal.duration_s)")
    accel_fraction: float = param(0.25, "acceleration time / total time of trapezoidal, bang_coast_bang",
                                  low=0.01, high=0.5)
    blend_time_s: float = param(0.2, "blend duration of parabolic_blend [s]", low=1e-4, high=100.0)
    start_time_s: float = param(0.0, "header.stamp of scripted trajectories [sim s] (0 = on arrival)", low=0.0)
    start_tolerance: float = param(1e-3, "max |start - first waypoint| for a waypoint at t = 0 [rad]", low=0.0)
    cartesian_output: str = param("cartesian", "Cartesian goals publish /cartesian_trajectory, "
                                  "/joint_trajectory (IK) or both", choices=CARTESIAN_OUTPUTS)
    viscous_friction: tuple[float, ...] = param((), "viscous friction added to the torque check [N m s/rad] "
                                                "(() = robot YAML default)", low=0.0)
    time_optimal_intervals: int = param(1000, "grid intervals of timing_law time_optimal (the duration exceeds "
                                        "the continuous optimum by O(1/N))", low=1, high=1_000_000)


@dataclass(frozen=True)
class GoalParams:
    """Scripted joint goal (``goal.*``)."""

    position: tuple[float, ...] = param((), "goal joint position [rad] (() = none)")
    duration_s: float = param(2.0, "motion duration [s] (ignored with minimize_time)", low=1e-3)


@dataclass(frozen=True)
class WaypointParams:
    """Scripted waypoints (``waypoints.*``)."""

    positions: tuple[float, ...] = param((), "waypoints flattened point by point (k x n) [rad] (() = none)")
    times: tuple[float, ...] = param((), "time of each waypoint from the start [s] (() = evenly over goal.duration_s)",
                                     low=0.0)


@dataclass(frozen=True)
class ViaPoseParams:
    """Scripted SE(3) via poses (``via_poses.*``): rest-to-rest straight segments from the start pose."""

    poses: tuple[float, ...] = param((), "end-effector via poses flattened pose by pose (k x 7: x, y, z [m], "
                                     "quaternion qx, qy, qz, qw) in world; a pose equal to the previous one is a "
                                     "dwell (() = none)")
    durations: tuple[float, ...] = param((), "duration of each segment, the first from the start pose [s] "
                                         "(quintic timing, orientation by SLERP: rc2_planning.se3.SE3Segments)",
                                         low=1e-3)


@dataclass(frozen=True)
class StartParams:
    """Start state (``start.*``)."""

    position: tuple[float, ...] = param((), "start joint position [rad] (() = latest /joint_states)")


def _duration(t_s: float) -> Duration:
    st = rosutil.s_to_stamp(t_s)
    return Duration(sec=st.sec, nanosec=st.nanosec)


def joint_trajectory_msg(plan: Plan, joint_names: list[str], start_time_s: float) -> JointTrajectory:
    """Plan -> trajectory_msgs/JointTrajectory (every sample, positions/velocities/accelerations)."""
    msg = JointTrajectory()
    msg.header.stamp = rosutil.s_to_stamp(start_time_s)
    msg.header.frame_id = "world"
    msg.joint_names = list(joint_names)
    s = plan.samples
    t0 = float(s.t[0])
    q, qd, qdd = s.q.tolist(), s.qd.tolist(), s.qdd.tolist()
    msg.points = [JointTrajectoryPoint(positions=q[j], velocities=qd[j], accelerations=qdd[j],
                                       time_from_start=_duration(float(s.t[j]) - t0)) for j in range(s.t.size)]
    return msg


def cartesian_trajectory_msg(plan: Plan, ee_frame: str, start_time_s: float) -> MultiDOFJointTrajectory:
    """Plan (with Cartesian samples) -> MultiDOFJointTrajectory: one transform/twist/accel per point."""
    c = plan.cartesian
    assert c is not None
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = rosutil.s_to_stamp(start_time_s)
    msg.header.frame_id = "world"
    msg.joint_names = [ee_frame]
    t0 = float(c.t[0])
    for j in range(c.t.size):
        tr = Transform()
        tr.translation.x, tr.translation.y, tr.translation.z = (float(v) for v in c.position[j])
        tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w = (float(v) for v in c.quaternion[j])
        vel, acc = Twist(), Twist()
        vel.linear.x, vel.linear.y, vel.linear.z, vel.angular.x, vel.angular.y, vel.angular.z = (
            float(v) for v in c.twist[j])
        acc.linear.x, acc.linear.y, acc.linear.z, acc.angular.x, acc.angular.y, acc.angular.z = (
            float(v) for v in c.accel[j])
        msg.points.append(MultiDOFJointTrajectoryPoint(transforms=[tr], velocities=[vel], accelerations=[acc],
                                                       time_from_start=_duration(float(c.t[j]) - t0)))
    return msg


class PlannerNode(Node):
    """The ``trajectory_planner`` node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("trajectory_planner", **kwargs)
        self.p: PlannerParams = rosutil.declare_params(self, PlannerParams)
        self.gp: GoalParams = rosutil.declare_params(self, GoalParams, "goal.")
        self.wp: WaypointParams = rosutil.declare_params(self, WaypointParams, "waypoints.")
        self.sp: StartParams = rosutil.declare_params(self, StartParams, "start.")
        self.vp: ViaPoseParams = rosutil.declare_params(self, ViaPoseParams, "via_poses.")
        try:
            self.model = RobotModel.from_robot(self.p.robot)
            self.n = self.model.nv
            self.planner = Planner(
                self.model, self.p.timing_law, self._limits(), self.p.sample_period_s, self.p.minimize_time,
                self.p.accel_fraction, self.p.check_effort, self.p.blend_time_s, self.p.start_tolerance,
                self._friction(), topp_intervals=int(self.p.time_optimal_intervals))
            self.start: np.ndarray | None = (
                np.asarray(self._per_joint(self.sp.position, "start.position", broadcast=False))
                if self.sp.position else None)
            if self.gp.position and len(self.gp.position) != self.n:
                raise ValueError(f"goal.position: expected {self.n} values, got {len(self.gp.position)}")
            if self.wp.positions and len(self.wp.positions) % self.n:
                raise ValueError(f"waypoints.positions: {len(self.wp.positions)} values is not a multiple of "
                                 f"{self.n} joints")
            if self.wp.times and len(self.wp.times) * self.n != len(self.wp.positions):
                raise ValueError(f"waypoints.times: {len(self.wp.times)} times for "
                                 f"{len(self.wp.positions) // self.n} waypoints")
            if self.gp.position and self.wp.positions:
                raise ValueError("give goal.position or waypoints.positions, not both")
            if self.vp.poses and (len(self.vp.poses) % 7 or len(self.vp.durations) * 7 != len(self.vp.poses)):
                raise ValueError(f"via_poses: {len(self.vp.poses)} values and {len(self.vp.durations)} durations: "
                                 "give 7 values (x, y, z, qx, qy, qz, qw) and one duration per pose")
            if self.vp.poses and (self.gp.position or self.wp.positions):
                raise ValueError("give via_poses.poses or a joint goal, not both")
        except (ValueError, TypeError) as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.joint_names = list(self.model.joint_names)
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.n_published = 0
        self.n_rejected = 0
        self.last_reason = ""
        self.diag = rosutil.Diagnostics(self, hardware_id=self.model.name)
        self.diag.update(timing_law=self.p.timing_law, minimize_time=self.p.minimize_time)
        self.traj_pub = self.create_publisher(JointTrajectory, "joint_trajectory", rosutil.LATCHED_QOS)
        self.cart_pub = self.create_publisher(MultiDOFJointTrajectory, "cartesian_trajectory", rosutil.LATCHED_QOS)
        self.path_pub = self.create_publisher(Path, "planner/path", rosutil.LATCHED_QOS)
        self.create_subscription(JointState, "planner/joint_goal", self.on_joint_goal, 10)
        self.create_subscription(JointTrajectory, "planner/waypoints", self.on_waypoints, 10)
        self.create_subscription(PoseStamped, "planner/cartesian_goal", self.on_cartesian_goal, 10)
        self.scripted_pending = bool(self.gp.position or self.wp.positions or self.vp.poses)
        if self.start is None:
            self.create_subscription(JointState, "joint_states", self.on_joint_states, rosutil.STATE_QOS)
        if self.scripted_pending and self.start is not None:
            # a scripted goal that cannot be planned is a configuration error: refuse to start
            plan = self._plan_scripted()
            if plan is None and self.n_rejected:  # (via poses publish without a joint plan)
                raise rosutil.ParameterError(f"node '{self.get_name()}': scripted goal refused: {self.last_reason}")

    # ------------------------------------------------------------------------- helpers
    def _per_joint(self, values: tuple[float, ...], name: str, broadcast: bool = True) -> np.ndarray | None:
        if not values:
            return None
        if len(values) == 1 and broadcast:
            return np.full(self.n, float(values[0]))
        if len(values) != self.n:
            raise ValueError(f"{name}: expected {self.n} values (or one for all joints), got {len(values)}")
        return np.asarray(values, dtype=float)

    def _friction(self) -> np.ndarray | None:
        fv = self.p.viscous_friction
        if not fv and not self.p.robot.endswith(".urdf"):
            fv = load_robot_spec(self.p.robot).viscous_friction
        arr = self._per_joint(tuple(fv), "viscous_friction")
        return None if arr is None or not np.any(arr) else arr

    def _limits(self) -> Limits:
        m = self.model
        vel = self._per_joint(self.p.velocity_limit, "velocity_limit")
        eff = self._per_joint(self.p.effort_limit, "effort_limit")
        return Limits(
            lower=np.asarray(m.lower_limit, dtype=float), upper=np.asarray(m.upper_limit, dtype=float),
            velocity=np.asarray(m.velocity_limit, dtype=float) if vel is None else vel,
            acceleration=self._per_joint(self.p.acceleration_limit, "acceleration_limit"),
            effort=np.asarray(m.effort_limit, dtype=float) if eff is None else eff)

    def _order(self, names: list[str]) -> list[int]:
        """Indices into a message's arrays in the robot's joint order."""
        if not names:
            return list(range(self.n))
        unknown = [nm for nm in names if nm not in self.joint_names]
        if unknown or len(set(names)) != len(names):
            raise GoalRejected(f"unknown or repeated joint names {unknown or names} (robot joints: {self.joint_names})")
        missing = [nm for nm in self.joint_names if nm not in names]
        if missing:
            raise GoalRejected(f"goal misses joints {missing}")
        return [names.index(nm) for nm in self.joint_names]

    def _reject(self, source: str, reason: str) -> None:
        self.n_rejected += 1
        self.last_reason = f"{source} refused: {reason}"
        if self.throttle(source):
            self.log.error(self.last_reason)
        self.diag.set("warn", self.last_reason, 0.0, goals_rejected=self.n_rejected)

    def _publish(self, plan: Plan, start_time_s: float, cartesian: bool) -> None:
        if not cartesian or self.p.cartesian_output in ("joint", "both"):
            self.traj_pub.publish(joint_trajectory_msg(plan, self.joint_names, start_time_s))
        if cartesian and self.p.cartesian_output in ("cartesian", "both"):
            self.cart_pub.publish(cartesian_trajectory_msg(plan, self.model.ee_frame, start_time_s))
        path = Path()
        path.header.stamp = rosutil.s_to_stamp(start_time_s)
        path.header.frame_id = "world"
        s = plan.samples
        stride = max(1, s.t.size // 500)  # display only: at most ~500 poses
        for j in list(range(0, s.t.size, stride)) + ([s.t.size - 1] if (s.t.size - 1) % stride else []):
            T = self.model.fk(s.q[j])
            ps = PoseStamped()
            ps.header.frame_id = "world"
            ps.header.stamp = rosutil.s_to_stamp(start_time_s + float(s.t[j]))
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = (float(v) for v in T[:3, 3])
            ps.pose.orientation.w = 1.0
            path.poses.append(ps)
        self.path_pub.publish(path)
        self.start_after = s.q[-1].copy()
        self.n_published += 1
        self.diag.set("ok", f"published a {'Cartesian' if cartesian else 'joint'} trajectory: {s.t.size} points, "
                      f"{plan.duration:.4g} s", 0.0, trajectories_published=self.n_published,
                      duration_s=f"{plan.duration:.6g}", peak_effort_ratio=f"{plan.peak_effort:.6g}")
        self.log.info(f"trajectory of {plan.duration:.6g} s ({s.t.size} points, peak |tau|/limit "
                      f"{plan.peak_effort:.4g}) published")

    def _current_start(self) -> np.ndarray | None:
        """Latest /joint_states or end of the last plan, else ``start.position``."""
        after: np.ndarray | None = getattr(self, "start_after", None)
        return after if after is not None else self.start

    def _plan_scripted(self) -> Plan | None:
        self.scripted_pending = False
        q0 = self._current_start()
        try:
            if q0 is None:
                raise GoalRejected("no start position known")
            if self.vp.poses:
                return self._plan_via_poses(q0)
            if self.gp.position:
                plan = self.planner.plan_joint(q0, self.gp.position, self.gp.duration_s)
            else:
                pts = np.asarray(self.wp.positions, dtype=float).reshape(-1, self.n)
                plan = self.planner.plan_waypoints(q0, pts, self.wp.times or None, self.gp.duration_s)
        except GoalRejected as exc:
            self._reject("scripted goal", str(exc))
            return None
        self._publish(plan, self.p.start_time_s, cartesian=False)
        return plan

    def _plan_via_poses(self, q0: np.ndarray) -> Plan | None:
        """via_poses: SE(3) segments from fk(q0), published as /cartesian_trajectory with orientation."""
        from rc2_control import orientation as ori
        from rc2_planning.se3 import SE3Segments

        vals = np.asarray(self.vp.poses, dtype=float).reshape(-1, 7)
        try:
            poses = [self.model.fk(q0)] + [ori.transform(ori.matrix_from_quaternion(v[3:]), v[:3]) for v in vals]
            path = SE3Segments(poses, list(self.vp.durations))
        except ValueError as exc:
            self._reject("via poses", str(exc))
            return None
        msg = MultiDOFJointTrajectory()
        msg.header.stamp = rosutil.s_to_stamp(self.p.start_time_s)
        msg.header.frame_id = "world"
        msg.joint_names = [self.model.ee_frame]
        for pt in path.multidof_points(self.p.sample_period_s):
            tr = Transform()
            tr.translation.x, tr.translation.y, tr.translation.z = (float(v) for v in pt.translation)
            tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w = (float(v) for v in pt.rotation)
            vel, acc = Twist(), Twist()
            vel.linear.x, vel.linear.y, vel.linear.z, vel.angular.x, vel.angular.y, vel.angular.z = (
                float(v) for v in pt.velocity)
            acc.linear.x, acc.linear.y, acc.linear.z, acc.angular.x, acc.angular.y, acc.angular.z = (
                float(v) for v in pt.acceleration)
            msg.points.append(MultiDOFJointTrajectoryPoint(transforms=[tr], velocities=[vel], accelerations=[acc],
                                                           time_from_start=_duration(pt.time_from_start)))
        self.cart_pub.publish(msg)
        self.n_published += 1
        self.diag.set("ok", f"published an SE(3) trajectory through {len(vals)} via poses: {len(msg.points)} "
                      f"points, {path.t_end:.4g} s", 0.0, trajectories_published=self.n_published)
        self.log.info(f"SE(3) trajectory through {len(vals)} via poses, {path.t_end:.6g} s, published")
        return None

    # ------------------------------------------------------------------------- callbacks
    def on_joint_states(self, msg: JointState) -> None:
        try:
            idx = self._order(list(msg.name))
            q = np.asarray(msg.position, dtype=float)
            if q.shape != (len(msg.name) or self.n,) or not np.all(np.isfinite(q)):
                raise GoalRejected("joint state with wrong size or non-finite positions")
        except GoalRejected as exc:
            if self.throttle("joint_states"):
                self.log.error(f"/joint_states ignored: {exc}")
            return
        self.start_after = q[idx]
        if self.scripted_pending:
            self._plan_scripted()

    def on_joint_goal(self, msg: JointState) -> None:
        try:
            idx = self._order(list(msg.name))
            pos = np.asarray(msg.position, dtype=float)
            if pos.size != (len(msg.name) or self.n):
                raise GoalRejected(f"expected {self.n} positions, got {pos.size}")
            q0 = self._current_start()
            if q0 is None:
                raise GoalRejected("no start position known (give start.position or publish /joint_states)")
            plan = self.planner.plan_joint(q0, pos[idx], self.gp.duration_s)
        except GoalRejected as exc:
            self._reject("joint goal", str(exc))
            return
        self._publish(plan, rosutil.stamp_to_s(msg.header.stamp), cartesian=False)

    def on_waypoints(self, msg: JointTrajectory) -> None:
        try:
            idx = self._order(list(msg.joint_names))
            if not msg.points:
                raise GoalRejected("no waypoints")
            k = len(msg.joint_names) or self.n
            if any(len(pt.positions) != k for pt in msg.points):
                raise GoalRejected(f"every waypoint needs {k} positions")
            pts = np.array([list(pt.positions) for pt in msg.points], dtype=float)[:, idx]
            times = np.array([pt.time_from_start.sec + 1e-9 * pt.time_from_start.nanosec for pt in msg.points])
            plan = self.planner.plan_waypoints(self._current_start(), pts, None if not np.any(times) else times,
                                               self.gp.duration_s)
        except GoalRejected as exc:
            self._reject("waypoints", str(exc))
            return
        self._publish(plan, rosutil.stamp_to_s(msg.header.stamp), cartesian=False)

    def on_cartesian_goal(self, msg: PoseStamped) -> None:
        try:
            if msg.header.frame_id not in ("", "world"):
                raise GoalRejected(f"frame '{msg.header.frame_id}' not supported (use 'world')")
            q0 = self._current_start()
            if q0 is None:
                raise GoalRejected("no start position known (give start.position or publish /joint_states)")
            p = msg.pose.position
            plan = self.planner.plan_cartesian(q0, [p.x, p.y, p.z], self.gp.duration_s)
        except GoalRejected as exc:
            self._reject("Cartesian goal", str(exc))
            return
        self._publish(plan, rosutil.stamp_to_s(msg.header.stamp), cartesian=True)


def main(argv: list[str] | None = None) -> int:
    """Run the ``trajectory_planner`` node (exit 2 on invalid parameters or scripted goal)."""
    return rosutil.run_node(lambda: PlannerNode(), argv)


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
