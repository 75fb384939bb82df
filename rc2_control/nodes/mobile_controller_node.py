"""``mobile_controller`` node: odometry and a goal or a timed path in, ``cmd_vel`` out (wraps rc2_control.mobile).

Subscribes ``odom`` (nav_msgs/Odometry; remap to ``ground_truth/odom`` for perfect localisation),
``goal_pose`` (geometry_msgs/PoseStamped in ``odom``: the goal of a regulation law) and ``plan``
(nav_msgs/Path, each pose stamped with its sim time: the reference of a tracking law; a regulation
law takes its last pose as the goal). Publishes ``cmd_vel`` (geometry_msgs/TwistStamped,
header.stamp = the odom message's stamp, frame_id = its child frame) for every odom message, and
/diagnostics.

The law is ``law`` (one of :data:`rc2_control.mobile.MOBILE_LAWS`) with its gains under
``gains.*`` (validated like the arm laws). Without a goal or plan the command is zero. A tracking law
past the end of its plan (``hold_at_end``) switches to posture regulation of the plan's last
posture. With ``wheel_speed_limit`` > 0 the command is scaled as a whole so that no wheel exceeds it
(curvature kept, 003 Problem 11.7). Within ``goal_tolerance`` / ``goal_angle_tolerance`` of a goal
the command is zero. Bad input (NaN/inf, |value| > 1e6, an unknown frame, non-increasing path
stamps, a goal for a tracking law) is rejected with a throttled error and /diagnostics, never applied.

References:
    003 §11.6 (motion control), eqs. (11.68)-(11.82), (S11.4)-(S11.6); docs/mobile.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry as OdometryMsg
from nav_msgs.msg import Path
from rclpy.node import Node

from rc2_control.mobile import (
    MOBILE_LAWS,
    MobileLaw,
    MobileReference,
    PathReference,
    goal_frame_pose,
    make_mobile_law,
    saturate_wheel_speeds,
)
from rc2_control.nodes._mobile_msgs import planar_pose, wheel_geometry
from rc2_core import rosutil
from rc2_core.params import param

HUGE = 1e6  # [m] larger coordinates are refused as garbage


@dataclass(frozen=True)
class MobileControllerParams:
    """Top-level parameters of ``mobile_controller`` (gains: ``gains.*``, depending on ``law``)."""

    law: str = param("posture_regulation", "mobile control law", choices=tuple(sorted(MOBILE_LAWS)))
    robot: str = param("diffdrive", "robot name in config/robots (wheel radius and axle length)")
    goal: tuple[float, ...] = param((), "scripted goal posture (x [m], y [m], theta [rad]) (() = none)",
                                    low=-HUGE, high=HUGE)
    wheel_speed_limit: float = param(0.0, "wheel speed limit of the command [rad/s] (0 = none)", low=0.0)
    hold_at_end: bool = param(True, "after the plan ends, regulate the posture to its last pose")
    wait_for_plan: bool = param(False, "leave odometry unanswered until a plan or goal has arrived (lockstep: the "
                                "simulator waits, so a plan that arrives late does not start the robot late)")
    goal_tolerance: float = param(0.0, "distance to the goal below which the command is zero [m] (0 = never)",
                                  low=0.0)
    goal_angle_tolerance: float = param(0.0, "heading error also required for the zero command [rad]",
                                        low=0.0, high=math.pi)
    frame_id: str = param("odom", "frame of odom, goal_pose and plan ('' is accepted as this frame)")


PARAMETER_GROUPS: dict[str, type[Any]] = {"": MobileControllerParams}


def all_param_classes(law: str) -> list[tuple[str, type]]:
    """(prefix, dataclass) pairs the node declares for a given law (for config validation)."""
    return [*PARAMETER_GROUPS.items(), ("gains.", MOBILE_LAWS[law].Gains)]


class MobileControllerNode(Node):
    """The ``mobile_controller`` node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("mobile_controller", **kwargs)
        self.p: MobileControllerParams = rosutil.declare_params(self, MobileControllerParams)
        law_cls = MOBILE_LAWS[self.p.law]
        self.gains = rosutil.declare_params(self, law_cls.Gains, "gains.")
        try:
            self.law: MobileLaw = make_mobile_law(self.p.law, self.gains)
            self.hold_law = make_mobile_law("posture_regulation")
            self.r, self.d, _, _ = wheel_geometry(self.p.robot, 0.0, 0.0)
            if self.p.goal and len(self.p.goal) != 3:
                raise ValueError(f"goal: expected 3 values (x, y, theta), got {len(self.p.goal)}")
            if self.p.goal and self.law.needs_trajectory:
                raise ValueError(f"law '{self.p.law}' tracks a plan: a scripted goal needs a regulation law")
        except (ValueError, TypeError) as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.diag = rosutil.Diagnostics(self, hardware_id=self.p.robot)
        self.diag.update(law=self.p.law)
        self.goal: np.ndarray | None = np.asarray(self.p.goal, float) if self.p.goal else None
        self.path: PathReference | None = None
        self.ref = MobileReference()
        self.n_rejected = self.n_saturated = self.n_commands = 0
        self.last_cmd = (0.0, 0.0)
        self._unanswered: OdometryMsg | None = None  # an odometry sample waiting for the plan (wait_for_plan)
        # transient-local: a recorder that matched this publisher a little late still gets the first ones
        self.pub = self.create_publisher(TwistStamped, "cmd_vel", rosutil.RECORDED_STREAM_QOS)
        self.create_subscription(OdometryMsg, "odom", self.on_odom, rosutil.STATE_QOS)
        self.create_subscription(PoseStamped, "goal_pose", self.on_goal, 10)
        self.create_subscription(Path, "plan", self.on_plan, rosutil.LATCHED_QOS)

    def reject(self, key: str, text: str, t_s: float = 0.0) -> None:
        self.n_rejected += 1
        rosutil.report_rejection(self.log, self.throttle, self.diag, key, text, self.n_rejected, t_s)

    def _frame_ok(self, frame: str) -> bool:
        return frame in ("", self.p.frame_id)

    # ------------------------------------------------------------------------------------- inputs
    def on_goal(self, msg: PoseStamped) -> None:
        q = np.array(planar_pose(msg.pose))
        if not self._frame_ok(msg.header.frame_id):
            self.reject("goal_frame", f"goal_pose in frame '{msg.header.frame_id}', expected '{self.p.frame_id}'")
        elif not (np.isfinite(q).all() and np.all(np.abs(q[:2]) < HUGE)):
            self.reject("goal_value", f"goal_pose not finite or huge: {q.tolist()}")
        elif self.law.needs_trajectory:
            self.reject("goal_for_tracking", f"law '{self.p.law}' tracks a plan; goal_pose ignored")
        else:
            self.goal, self.path = q, None
            self.diag.update(goal=f"{q[0]:.4g} {q[1]:.4g} {q[2]:.4g}")

    def on_plan(self, msg: Path) -> None:
        try:
            if not self._frame_ok(msg.header.frame_id):
                raise ValueError(f"plan in frame '{msg.header.frame_id}', expected '{self.p.frame_id}'")
            t = [rosutil.stamp_to_s(ps.header.stamp) for ps in msg.poses]
            q = np.array([planar_pose(ps.pose) for ps in msg.poses], float).reshape(-1, 3)
            if q.size and not np.all(np.abs(q[:, :2]) < HUGE):
                raise ValueError("plan coordinates are huge")
            path = PathReference(t, q)
        except ValueError as exc:
            self.reject("plan", f"plan refused: {exc}")
            return
        if self.law.needs_trajectory:
            self.path, self.goal = path, None
        else:
            self.goal, self.path = path.final, None
        self.diag.update(plan_poses=len(t), plan_end_s=f"{path.end_time:.6g}")
        waiting, self._unanswered = self._unanswered, None
        if waiting is not None:
            self.on_odom(waiting)

    # ------------------------------------------------------------------------------------- control
    def command(self, t: float, q: np.ndarray) -> tuple[float, float]:
        """(v, omega) for the posture q at sim time t (pure: the law on the current reference)."""
        law = self.law
        if self.path is not None:
            inside = self.path.at(t, self.ref)
            if not inside and t >= self.path.end_time and self.p.hold_at_end:
                law = self.hold_law
        elif self.goal is not None:
            self.ref.q[:] = self.goal
            self.ref.v = self.ref.omega = 0.0
            if law.needs_trajectory:
                return 0.0, 0.0
        else:
            return 0.0, 0.0
        if self.p.goal_tolerance > 0 and (self.goal is not None or law is self.hold_law):
            e = goal_frame_pose(q, self.ref.q)
            if math.hypot(e[0], e[1]) < self.p.goal_tolerance and (
                    self.p.goal_angle_tolerance == 0 or abs(e[2]) < self.p.goal_angle_tolerance):
                return 0.0, 0.0
        v, w = law.step(t, q, self.ref)
        if self.p.wheel_speed_limit > 0:
            v, w, k = saturate_wheel_speeds(v, w, self.r, self.d, self.p.wheel_speed_limit)
            self.n_saturated += k < 1.0
        return v, w

    def on_odom(self, msg: OdometryMsg) -> None:
        t_s = rosutil.stamp_to_s(msg.header.stamp)
        q = np.array(planar_pose(msg.pose.pose))
        if not self._frame_ok(msg.header.frame_id):
            self.reject("odom_frame", f"odom in frame '{msg.header.frame_id}', expected '{self.p.frame_id}'", t_s)
            return
        if not (np.isfinite(q).all() and np.all(np.abs(q[:2]) < HUGE)):
            self.reject("odom_value", f"odom posture not finite or huge: {q.tolist()}", t_s)
            return
        if self.p.wait_for_plan and self.path is None and self.goal is None:
            self._unanswered = msg  # answered when the plan comes (on_plan)
            return
        v, w = self.command(t_s, q)
        if not (math.isfinite(v) and math.isfinite(w)):  # a law singularity must not reach the robot
            self.reject("command", f"law '{self.p.law}' gave a non-finite command at t = {t_s:.6g} s", t_s)
            v, w = 0.0, 0.0
        out = TwistStamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = msg.child_frame_id or "base_link"
        out.twist.linear.x, out.twist.angular.z = float(v), float(w)
        self.pub.publish(out)
        self.last_cmd = (v, w)
        self.n_commands += 1
        self.diag.update(commands=self.n_commands, saturated=self.n_saturated)
        self.diag.tick(t_s)


def main(argv: list[str] | None = None) -> int:
    """Run the ``mobile_controller`` node (exit 2 on invalid parameters)."""
    return rosutil.run_node(lambda: MobileControllerNode(), argv)


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
