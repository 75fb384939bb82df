"""``reactive_apf`` node: laser scan + odometry in, ``cmd_vel`` out (reactive potential fields, 003 Fig. S12.6).

Wraps :func:`rc2_planning.potential.reactive_command`: the attractive paraboloid towards ``goal``
plus the repulsive forces of the obstacles seen in the scan (each obstacle's nearest beam gives
eta_i - rho, rho = ``rho`` the robot radius) is the reference velocity; the unicycle turns towards it
and drives along its heading with the force's component there, limited to ``v_max`` / ``omega_max``.

Subscribes ``odom`` (nav_msgs/Odometry; remap to ``ground_truth/odom`` for perfect localisation) and
``scan`` (sensor_msgs/LaserScan, frame ``base_link``: the scanner sits at the base's origin). Publishes
``cmd_vel`` (geometry_msgs/TwistStamped, stamp = the odom's, one per odom) and /diagnostics.

Odom k is answered once a scan stamped in [t_k - ``max_scan_age_s``, t_k] is held (0 = the scan of the
same state: the simulator's ``scan.every: 1``), so each command depends only on state k and the run
is reproducible under lockstep. Malformed scans (fewer than two beams, non-finite angles, a fan wider
than a turn) and non-finite odometry are rejected with a throttled error and a WARN on /diagnostics;
a command that still comes out non-finite is replaced by zero, never sent.

References:
    003 §12.6, Fig. S12.6 (on-line planning from a laser scan, eta_i - rho), eq. (12.15); docs/motion_planning.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import LaserScan

from rc2_control.nodes._mobile_msgs import planar_pose
from rc2_core import rosutil
from rc2_core.params import param
from rc2_planning.potential import ReactiveParams, reactive_command

STAMP_EPS_S = 1e-6  # [s] stamps are integer nanoseconds; half a microsecond of slack for the float seconds


@dataclass(frozen=True)
class ReactiveApfParams:
    """Parameters of ``reactive_apf``."""

    goal: tuple[float, ...] = param((), "goal (x, y) [m] in the odom frame")
    ka: float = param(1.0, "attractive paraboloid gain [1/s]", low=1e-9)
    kr: float = param(0.05, "repulsive gain [m^3/s]", low=0.0)
    eta0: float = param(0.6, "range of influence of an obstacle [m]", low=1e-6)
    rho: float = param(0.25, "robot radius: distances are eta_i - rho [m]", low=0.0)
    jump: float = param(0.2, "range jump that separates two obstacles in a scan [m]", low=1e-6)
    v_max: float = param(0.5, "largest forward speed [m/s]", low=1e-6)
    omega_max: float = param(2.0, "largest turn rate [rad/s]", low=1e-6)
    k_omega: float = param(3.0, "heading gain [1/s]", low=1e-6)
    goal_tolerance: float = param(0.05, "distance to the goal where the robot stops [m]", low=0.0)
    max_scan_age_s: float = param(0.0, "oldest scan used to answer an odom [s] (0 = same stamp)", low=0.0)


PARAMETER_GROUPS: dict[str, type[Any]] = {"": ReactiveApfParams}


class ReactiveApfNode(Node):
    """The ``reactive_apf`` node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("reactive_apf", **kwargs)
        self.p: ReactiveApfParams = rosutil.declare_params(self, ReactiveApfParams)
        try:
            if len(self.p.goal) != 2 or not all(math.isfinite(v) for v in self.p.goal):
                raise ValueError(f"goal: expected finite (x, y), got {list(self.p.goal)}")
            self.rp = ReactiveParams(self.p.ka, self.p.kr, self.p.eta0, self.p.rho, self.p.jump, self.p.v_max,
                                     self.p.omega_max, self.p.k_omega, self.p.goal_tolerance)
        except ValueError as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.goal = np.array(self.p.goal, dtype=float)
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.diag = rosutil.Diagnostics(self, hardware_id="base")
        self.n_rejected = self.n_commands = 0
        self.scan: tuple[float, np.ndarray, np.ndarray] | None = None  # (t, angles, ranges)
        self.pending: Odometry | None = None
        self.pub = self.create_publisher(TwistStamped, "cmd_vel", rosutil.RECORDED_STREAM_QOS)
        self.create_subscription(Odometry, "odom", self.on_odom, rosutil.STATE_QOS)
        self.create_subscription(LaserScan, "scan", self.on_scan, 10)

    def reject(self, key: str, text: str, t_s: float = 0.0) -> None:
        self.n_rejected += 1
        rosutil.report_rejection(self.log, self.throttle, self.diag, key, text, self.n_rejected, t_s)

    def on_scan(self, msg: LaserScan) -> None:
        t = rosutil.stamp_to_s(msg.header.stamp)
        r = np.asarray(msg.ranges, dtype=float)
        if r.size < 2 or not (math.isfinite(msg.angle_min) and abs(msg.angle_min) <= 2.0 * math.pi
                              and math.isfinite(msg.angle_increment)
                              and 0.0 < msg.angle_increment * r.size <= 2.0 * math.pi + 1e-6):
            self.reject("scan", f"scan refused: {r.size} ranges, angle_min {msg.angle_min}, increment "
                        f"{msg.angle_increment}", t)
            return
        ang = msg.angle_min + msg.angle_increment * np.arange(r.size)
        with np.errstate(invalid="ignore"):  # NaN range limits compare False: those beams read no return
            r = np.where(np.isnan(r) | ~(r >= msg.range_min) | ~(r <= msg.range_max), np.inf, r)
        self.scan = (t, ang, r)
        self._answer()

    def on_odom(self, msg: Odometry) -> None:
        t = rosutil.stamp_to_s(msg.header.stamp)
        q = np.array(planar_pose(msg.pose.pose))
        if not np.all(np.isfinite(q)):
            self.reject("odom", f"odom posture not finite: {q.tolist()}", t)
            return
        self.pending = msg
        self._answer()

    def _answer(self) -> None:
        if self.pending is None or self.scan is None:
            return
        msg = self.pending
        t = rosutil.stamp_to_s(msg.header.stamp)
        ts, ang, r = self.scan
        if not (t - self.p.max_scan_age_s - STAMP_EPS_S <= ts <= t + STAMP_EPS_S):
            return  # wait for the scan of this state
        self.pending = None
        q = np.array(planar_pose(msg.pose.pose))
        v, w, f = reactive_command(q, self.goal, ang, r, self.rp)
        if not (math.isfinite(v) and math.isfinite(w)):  # garbage in a scan must not reach the robot
            self.reject("command", f"non-finite command from the scan at t = {t:.6g} s: zero sent", t)
            v, w = 0.0, 0.0
        out = TwistStamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = msg.child_frame_id or "base_link"
        out.twist.linear.x, out.twist.angular.z = float(v), float(w)
        self.pub.publish(out)
        self.n_commands += 1
        dist = float(np.linalg.norm(self.goal - q[:2]))
        self.diag.update(commands=self.n_commands, distance_to_goal=f"{dist:.4g}",
                         force=f"{float(np.linalg.norm(f)):.4g}", nearest_return=f"{float(np.min(r)):.4g}")
        self.diag.tick(t)


def main(argv: list[str] | None = None) -> int:
    """Run the ``reactive_apf`` node (exit 2 on invalid parameters)."""
    return rosutil.run_node(lambda: ReactiveApfNode(), argv)


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
