"""``mobile_planner`` node: start, goal and limits in, a timed reference path out (wraps rc2_planning.mobile).

The goal comes from the parameter ``goal`` (x, y, theta; scripted scenarios) or from the topic
``planner/goal`` (geometry_msgs/PoseStamped in ``odom``; header.stamp = start time, 0 = now). The start
is ``start`` (x, y, theta), else the latest ``odom`` (nav_msgs/Odometry). ``method`` is ``flat``
(Cartesian polynomials, free parameter ``k``, 003 eqs. (11.45)-(11.48)) or ``chained`` (chained form
with the inputs of 003 (11.49)-(11.50)) or ``eight`` (a figure-eight reference centred at the start,
``eight_size``, ``eight_period_s``, ``eight_laps``; no goal; refused if it breaks a bound). A
flat or chained path is timed with the rest-to-rest cubic law of the shortest duration keeping
|v| <= ``v_max``, |omega| <= ``omega_max`` and (if > 0) each wheel speed <= ``wheel_speed_limit``
(or ``duration_s`` if given and feasible).

Publishes ``plan`` (nav_msgs/Path, LATCHED_QOS, frame ``odom``; pose j stamped start + t_j, every
``sample_period_s``; header.stamp = start time) and /diagnostics. A goal that cannot be planned
(NaN, huge, same heading for ``chained``, infeasible duration) is refused with a logged reason and
nothing is published; a scripted goal that cannot be planned stops the node at start (exit 2).

References:
    003 §11.5 (planning), Problems 11.8-11.10, Fig. S11.1; docs/mobile.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry as OdometryMsg
from nav_msgs.msg import Path
from rclpy.node import Node

from rc2_control.mobile import unicycle_to_wheels
from rc2_control.nodes._mobile_msgs import planar_pose, set_planar_pose, wheel_geometry
from rc2_core import rosutil
from rc2_core.params import param
from rc2_planning.mobile import (
    CartesianPolynomialPath,
    ChainedFormPath,
    GeometricPath,
    TimedPath,
    figure_eight,
    time_path,
)

MOBILE_PLAN_METHODS = ("flat", "chained", "eight")
HUGE = 1e6  # [m]


@dataclass(frozen=True)
class MobilePlannerParams:
    """Parameters of ``mobile_planner``."""

    robot: str = param("diffdrive", "robot name in config/robots (for the wheel speed limit)")
    method: str = param("flat", "flat (Cartesian polynomials) | chained (chained form) | eight (a figure-eight "
                        "reference centred at the start, no goal)", choices=MOBILE_PLAN_METHODS)
    eight_size: float = param(1.0, "eight: half-width a of the figure eight [m] (height a)", low=1e-3, high=1e3)
    eight_period_s: float = param(20.0, "eight: time of one lap [s]", low=1e-2, high=1e5)
    eight_laps: int = param(1, "eight: number of laps", low=1, high=1000)
    k: float = param(1.0, "free parameter of the Cartesian polynomials (< 0: backward motion) [m]",
                     low=-100.0, high=100.0)
    start: tuple[float, ...] = param((), "start posture (x, y, theta) (() = the latest odom)", low=-HUGE, high=HUGE)
    goal: tuple[float, ...] = param((), "scripted goal posture (x, y, theta) (() = wait for planner/goal)",
                                    low=-HUGE, high=HUGE)
    v_max: float = param(0.5, "driving velocity bound [m/s]", low=1e-6, high=100.0)
    omega_max: float = param(1.0, "steering velocity bound [rad/s]", low=1e-6, high=100.0)
    wheel_speed_limit: float = param(0.0, "wheel speed bound [rad/s] (0 = none)", low=0.0)
    duration_s: float = param(0.0, "duration of the motion [s] (0 = the shortest the bounds allow)", low=0.0)
    sample_period_s: float = param(0.01, "time between path poses [s]", low=1e-4, high=10.0)
    start_time_s: float = param(0.0, "sim time the scripted motion starts [s]", low=0.0)
    frame_id: str = param("odom", "frame of the plan, of odom and of the goals")


PARAMETER_GROUPS: dict[str, type[Any]] = {"": MobilePlannerParams}


class GoalRefused(ValueError):
    """A goal that cannot be planned (the message says why)."""


def plan_path(p: MobilePlannerParams, start: np.ndarray, goal: np.ndarray,
              wheels: tuple[float, float, float] | None) -> TimedPath:
    """The timed path of the node for a start and a goal (pure; raises GoalRefused)."""
    if p.method == "eight":
        if not np.isfinite(start).all():
            raise GoalRefused(f"start {start.tolist()} not finite")
        plan = figure_eight(p.eight_size, p.eight_period_s, p.sample_period_s, start[:2], p.eight_laps)
        peak_v, peak_w = float(np.max(np.abs(plan.v))), float(np.max(np.abs(plan.omega)))
        if peak_v > p.v_max or peak_w > p.omega_max:
            raise GoalRefused(f"the figure eight needs |v| up to {peak_v:.4g} m/s and |omega| up to {peak_w:.4g} "
                              f"rad/s (bounds {p.v_max}, {p.omega_max}): lengthen eight_period_s")
        if wheels is not None:
            wr, wl = unicycle_to_wheels(plan.v, plan.omega, wheels[0], wheels[1])  # type: ignore[arg-type]
            if max(float(np.max(np.abs(wr))), float(np.max(np.abs(wl)))) > wheels[2]:
                raise GoalRefused("the figure eight breaks the wheel speed limit: lengthen eight_period_s")
        return plan
    if not (np.isfinite(start).all() and np.isfinite(goal).all()):
        raise GoalRefused(f"start {start.tolist()} or goal {goal.tolist()} not finite")
    if np.any(np.abs(goal[:2]) >= HUGE):
        raise GoalRefused(f"goal {goal.tolist()} is huge")
    try:
        path: GeometricPath
        if p.method == "flat":
            if p.k == 0:
                raise ValueError("k must be nonzero")
            path = CartesianPolynomialPath(start, goal, p.k)
        else:
            path = ChainedFormPath(start, goal)
        return time_path(path, p.v_max, p.omega_max, p.sample_period_s, p.duration_s, wheels)
    except ValueError as exc:
        raise GoalRefused(str(exc)) from exc


def path_msg(plan: TimedPath, start_time_s: float, frame_id: str) -> Path:
    """TimedPath -> nav_msgs/Path, pose j stamped start_time_s + t_j."""
    msg = Path()
    msg.header.stamp = rosutil.s_to_stamp(start_time_s)
    msg.header.frame_id = frame_id
    for j in range(plan.t.size):
        ps = PoseStamped()
        ps.header.frame_id = frame_id
        ps.header.stamp = rosutil.s_to_stamp(start_time_s + float(plan.t[j]))
        set_planar_pose(ps.pose, *(float(v) for v in plan.q[j]))
        msg.poses.append(ps)
    return msg


class MobilePlannerNode(Node):
    """The ``mobile_planner`` node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("mobile_planner", **kwargs)
        self.p: MobilePlannerParams = rosutil.declare_params(self, MobilePlannerParams)
        try:
            for name in ("start", "goal"):
                val = getattr(self.p, name)
                if val and len(val) != 3:
                    raise ValueError(f"{name}: expected 3 values (x, y, theta), got {len(val)}")
            self.wheels: tuple[float, float, float] | None = None
            if self.p.wheel_speed_limit > 0:
                r, d, _, _ = wheel_geometry(self.p.robot, 0.0, 0.0)
                self.wheels = (r, d, self.p.wheel_speed_limit)
        except ValueError as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.diag = rosutil.Diagnostics(self, hardware_id=self.p.robot)
        self.n_published = self.n_rejected = 0
        self.last_reason = ""
        self.start: np.ndarray | None = np.asarray(self.p.start, float) if self.p.start else None
        self.odom_q: np.ndarray | None = None
        self.odom_t = 0.0
        self.pub = self.create_publisher(Path, "plan", rosutil.LATCHED_QOS)
        self.create_subscription(PoseStamped, "planner/goal", self.on_goal, 10)
        self.scripted_pending = bool(self.p.goal) or self.p.method == "eight"
        if self.start is None:
            self.create_subscription(OdometryMsg, "odom", self.on_odom, rosutil.STATE_QOS)
        elif self.scripted_pending and not self._plan_scripted():
            raise rosutil.ParameterError(f"node '{self.get_name()}': scripted goal refused: {self.last_reason}")

    def _reject(self, source: str, reason: str) -> None:
        self.n_rejected += 1
        self.last_reason = f"{source} refused: {reason}"
        rosutil.report_rejection(self.log, self.throttle, self.diag, source, self.last_reason, self.n_rejected)

    def _publish(self, start: np.ndarray, goal: np.ndarray, start_time_s: float, source: str) -> bool:
        try:
            plan = plan_path(self.p, start, goal, self.wheels)
        except GoalRefused as exc:
            self._reject(source, str(exc))
            return False
        self.pub.publish(path_msg(plan, start_time_s, self.p.frame_id))
        self.n_published += 1
        self.diag.set("ok", f"published a {self.p.method} plan of {plan.duration:.4g} s", start_time_s,
                      plans_published=self.n_published, duration_s=f"{plan.duration:.6g}",
                      peak_v=f"{float(np.max(np.abs(plan.v))):.6g}",
                      peak_omega=f"{float(np.max(np.abs(plan.omega))):.6g}")
        self.log.info(f"{self.p.method} plan of {plan.duration:.6g} s ({plan.t.size} poses) published")
        return True

    def _current_start(self) -> np.ndarray | None:
        return self.start if self.start is not None else self.odom_q

    def _plan_scripted(self) -> bool:
        self.scripted_pending = False
        q0 = self._current_start()
        if q0 is None:
            self._reject("scripted goal", "no start posture known")
            return False
        t0 = self.p.start_time_s if self.start is not None else max(self.p.start_time_s, self.odom_t)
        goal = np.asarray(self.p.goal if self.p.goal else q0, float)  # the eight has no goal
        return self._publish(q0, goal, t0, "scripted goal")

    def on_odom(self, msg: OdometryMsg) -> None:
        q = np.array(planar_pose(msg.pose.pose))
        if not np.isfinite(q).all():
            if self.throttle("odom"):
                self.log.error("odom ignored: non-finite posture")
            return
        self.odom_q, self.odom_t = q, rosutil.stamp_to_s(msg.header.stamp)
        if self.scripted_pending:
            self._plan_scripted()

    def on_goal(self, msg: PoseStamped) -> None:
        if msg.header.frame_id not in ("", self.p.frame_id):
            self._reject("goal", f"frame '{msg.header.frame_id}' not supported (use '{self.p.frame_id}')")
            return
        q0 = self._current_start()
        if q0 is None:
            self._reject("goal", "no start posture known (give start or publish odom)")
            return
        t0 = rosutil.stamp_to_s(msg.header.stamp) or self.odom_t
        goal = np.array(planar_pose(msg.pose))
        if not math.isfinite(t0):
            self._reject("goal", "bad stamp")
            return
        self._publish(q0, goal, t0, "goal")


def main(argv: list[str] | None = None) -> int:
    """Run the ``mobile_planner`` node (exit 2 on invalid parameters or scripted goal)."""
    return rosutil.run_node(lambda: MobilePlannerNode(), argv)


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
