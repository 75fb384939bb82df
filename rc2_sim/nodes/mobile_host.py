"""A mobile base hosted by a simulator node: the ROS side of :mod:`rc2_sim.mobile` (not a node by itself).

:class:`MobileBaseHost` attaches to a node (the ``sim`` node) and owns everything a wheeled base needs:

- subscribes ``cmd_vel`` (geometry_msgs/TwistStamped, or plain Twist with ``mobile.twist_stamped:
  false``): validated by :class:`rc2_sim.mobile.TwistGate` (NaN/inf/oversized rejected with a
  throttled error and /diagnostics, the last valid command kept), stamp remembered for lockstep;
- publishes the wheel ``joint_states`` (encoder positions [rad] and velocities [rad/s] by joint name),
  ``ground_truth/odom`` (nav_msgs/Odometry, frame ``odom`` -> ``base_link``, the exact kinematic
  posture and the applied twist) and, if ``scan.enabled``, ``scan`` (sensor_msgs/LaserScan from
  pybullet rayTestBatch against the simulator's obstacles) every ``scan.every`` states;
- steps the base over each step with the command in force: ``mobile.fidelity: kinematic`` integrates
  the unicycle / bicycle exactly, ``dynamic`` runs the URDF in pybullet (wheel motors, contacts);
  curvature-preserving wheel saturation counted in ``base.n_saturated``; ``cmd_vel_timeout_s`` -> stop.

A host loop (lockstep) is::

    host.publish_state(t_ns)                    # state k, stamped t_k
    wait until host.has_command(t_ns)           # the cmd_vel stamped t_k (or the lockstep timeout)
    host.step(dt)                               # apply it over [t_k, t_k+1)

Free-running, ``step`` applies the latest valid command. See docs/mobile.md.

References:
    003 chapter 11; docs/architecture.md (lockstep, bad input).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry as OdometryMsg
from rclpy.node import Node
from sensor_msgs.msg import JointState, LaserScan

from rc2_core import rosutil
from rc2_core.params import param
from rc2_sim.mobile import (
    MOBILE_KINDS,
    DynamicMobileBase,
    LaserScanner,
    MobileBase,
    MobileBaseConfig,
    TwistGate,
    diffdrive_config,
)
from rc2_sim.physics import Obstacle

FIDELITY_MODES = ("kinematic", "dynamic")


@dataclass(frozen=True)
class MobileParams:
    """A simulated mobile base (``mobile.*``)."""

    kind: str = param("diffdrive", "diffdrive (r, d from the robot YAML) | bicycle", choices=MOBILE_KINDS)
    fidelity: str = param("kinematic", "kinematic: unicycle / bicycle integrated exactly per step | dynamic: "
                          "the URDF on a ground plane in pybullet, wheel velocity motors (diffdrive only)",
                          choices=FIDELITY_MODES)
    friction: float = param(1.0, "dynamic: wheel-ground friction coefficient [-]", low=0.0, high=10.0)
    initial_pose: tuple[float, ...] = param((0.0, 0.0, 0.0), "initial posture x [m], y [m], theta [rad]",
                                            low=-1e6, high=1e6)
    cmd_vel_timeout_s: float = param(0.5, "sim time without a valid cmd_vel before stopping [s] (0 = never)",
                                     low=0.0)
    twist_stamped: bool = param(True, "cmd_vel is geometry_msgs/TwistStamped (false: plain Twist)")
    max_linear: float = param(10.0, "|v| above which a cmd_vel is rejected [m/s]", low=0.0)
    max_angular: float = param(50.0, "|omega| above which a cmd_vel is rejected [rad/s]", low=0.0)
    wheel_speed_limit: float = param(0.0, "wheel speed limit [rad/s] (0 = the URDF joint velocity limit)", low=0.0)
    wheel_radius: float = param(0.05, "bicycle wheel radius [m]", low=1e-4)
    wheelbase: float = param(0.5, "bicycle rear-to-front axle distance [m]", low=1e-4)
    steering_limit: float = param(1.0, "bicycle |phi| limit [rad]", low=1e-3, high=1.57)
    frame_id: str = param("odom", "frame of ground_truth/odom")
    child_frame_id: str = param("base_link", "child frame of ground_truth/odom and frame of scan")


@dataclass(frozen=True)
class ScanParams:
    """Planar laser scanner (``scan.*``)."""

    enabled: bool = param(False, "publish scan (sensor_msgs/LaserScan)")
    every: int = param(100, "publish a scan every N states (100 at 1 kHz = 10 Hz)", low=1, high=1_000_000)
    beams: int = param(360, "number of beams", low=1, high=100_000)
    angle_min: float = param(-math.pi, "first beam angle from the x axis of base_link [rad]", low=-math.pi,
                             high=math.pi)
    angle_max: float = param(math.pi, "end of the fan (exclusive) [rad]", low=-math.pi, high=math.pi)
    range_min: float = param(0.05, "minimum range [m]", low=0.0)
    range_max: float = param(10.0, "maximum range [m]", low=1e-3)
    height: float = param(0.1, "beam height above the ground [m]", low=0.0)


#: groups a host node adds to its own PARAMETER_GROUPS
PARAMETER_GROUPS: dict[str, type[Any]] = {"mobile.": MobileParams, "scan.": ScanParams}


def stamp_of(t_ns: int) -> TimeMsg:
    return TimeMsg(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)


class MobileBaseHost:
    """The mobile base of a simulator node (see module docstring).

    Args:
        node: the hosting node (publishers, subscriptions and parameters are made on it).
        robot: robot name of config/robots (the diffdrive geometry and wheel joints).
        obstacles: the simulator's static obstacles (for the scan).
        params, scan: parameter groups (None: declared on ``node`` under ``mobile.`` / ``scan.``).
        diag: the node's Diagnostics (None: a new one on the node).
    """

    def __init__(self, node: Node, robot: str = "diffdrive", obstacles: tuple[Obstacle, ...] = (),
                 params: MobileParams | None = None, scan: ScanParams | None = None,
                 diag: rosutil.Diagnostics | None = None) -> None:
        self.node = node
        self.p = params or rosutil.declare_params(node, MobileParams, "mobile.")
        self.sp = scan or rosutil.declare_params(node, ScanParams, "scan.")
        try:
            if len(self.p.initial_pose) != 3:
                raise ValueError(f"mobile.initial_pose: expected 3 values, got {len(self.p.initial_pose)}")
            if self.p.kind == "diffdrive":
                cfg = diffdrive_config(robot)
                if self.p.wheel_speed_limit:
                    cfg = MobileBaseConfig(kind="diffdrive", wheel_radius=cfg.wheel_radius,
                                           axle_length=cfg.axle_length, wheel_speed_limit=self.p.wheel_speed_limit,
                                           joint_names=cfg.joint_names)
            else:
                cfg = MobileBaseConfig(kind="bicycle", wheel_radius=self.p.wheel_radius, wheelbase=self.p.wheelbase,
                                       wheel_speed_limit=self.p.wheel_speed_limit or math.inf,
                                       steering_limit=self.p.steering_limit,
                                       joint_names=("rear_wheel_joint", "front_wheel_joint", "steering_joint"))
            if self.p.fidelity == "dynamic":
                if self.p.kind != "diffdrive":
                    raise ValueError("mobile.fidelity 'dynamic' needs mobile.kind 'diffdrive' (a URDF base)")
                self.base: MobileBase | DynamicMobileBase = DynamicMobileBase(
                    robot, self.p.initial_pose, friction=self.p.friction, wheel_speed_limit=self.p.wheel_speed_limit)
            else:
                self.base = MobileBase(cfg, self.p.initial_pose)
            self.scanner = (LaserScanner(obstacles, self.sp.beams, self.sp.angle_min, self.sp.angle_max,
                                         self.sp.range_min, self.sp.range_max, self.sp.height)
                            if self.sp.enabled else None)
        except (ValueError, KeyError) as exc:
            raise rosutil.ParameterError(f"node '{node.get_name()}': {exc}") from exc
        self.gate = TwistGate(self.p.cmd_vel_timeout_s, self.p.max_linear, self.p.max_angular)
        self.log = node.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.diag = diag or rosutil.Diagnostics(node, hardware_id=robot)
        self._cond = threading.Condition()
        self.last_cmd_ns = -1  # stamp of the last valid cmd_vel [ns]
        self.t_ns = 0
        self.n_states = 0
        self.state_pub = node.create_publisher(JointState, "joint_states", rosutil.STATE_QOS)
        # transient-local: a recorder that discovers them a little after the first step still gets it
        self.truth_pub = node.create_publisher(OdometryMsg, "ground_truth/odom", rosutil.RECORDED_STREAM_QOS)
        self.scan_pub = (node.create_publisher(LaserScan, "scan", rosutil.RECORDED_STREAM_QOS)
                         if self.scanner else None)
        if self.p.twist_stamped:
            node.create_subscription(TwistStamped, "cmd_vel", self.on_cmd_vel, rosutil.STATE_QOS)
        else:
            node.create_subscription(Twist, "cmd_vel", self.on_cmd_vel, rosutil.STATE_QOS)

    # ------------------------------------------------------------------------------------- commands
    def on_cmd_vel(self, msg: TwistStamped | Twist) -> None:
        tw = msg.twist if isinstance(msg, TwistStamped) else msg
        ns = rosutil.stamp_ns(msg.header.stamp) if isinstance(msg, TwistStamped) else self.t_ns
        t_s = self.t_ns * 1e-9
        with self._cond:
            why = self.gate.offer(t_s, float(tw.linear.x), float(tw.angular.z))
            if why is not None:
                rosutil.report_rejection(self.log, self.throttle, self.diag, "cmd_vel", f"cmd_vel {why}",
                                         self.gate.n_rejected, t_s)
                return
            self.last_cmd_ns = max(self.last_cmd_ns, ns)
            self._cond.notify_all()

    def has_command(self, t_ns: int, tolerance_ns: int = 0) -> bool:
        """True once a valid cmd_vel stamped ``t_ns`` (or later) has arrived (the lockstep answer).

        ``tolerance_ns``: a stamp up to this much earlier still answers t_ns (half a step, for clients that
        rebuild stamps from float seconds, as the sim node's nearest-step matching allows).
        """
        return self.last_cmd_ns >= t_ns - tolerance_ns

    def wait_command(self, t_ns: int, timeout_s: float, tolerance_ns: int = 0) -> bool:
        """Block (wall time, at most ``timeout_s``) until :meth:`has_command`; needs another spinning thread."""
        with self._cond:
            return self._cond.wait_for(lambda: self.has_command(t_ns, tolerance_ns), timeout_s)

    # ------------------------------------------------------------------------------------- stepping
    def step(self, dt: float) -> None:
        """Apply the command in force over [t, t + dt) (exact integration) and advance time."""
        with self._cond:
            v, w = self.gate.command(self.t_ns * 1e-9)
        self.base.step(v, w, dt)
        self.t_ns += round(dt * 1e9)
        self.diag.update(saturated=self.base.n_saturated, cmd_vel_rejected=self.gate.n_rejected,
                         cmd_vel_timeouts=self.gate.n_timeouts)

    def publish_state(self, t_ns: int | None = None) -> None:
        """Publish wheel joint_states, ground_truth/odom (and a due scan) stamped ``t_ns`` (default: own time)."""
        if t_ns is not None:
            self.t_ns = t_ns
        stamp = stamp_of(self.t_ns)
        b = self.base
        js = JointState()
        js.header.stamp = stamp
        js.name = list(b.config.joint_names)
        js.position = [float(x) for x in b.wheel_position]
        js.velocity = [float(x) for x in b.wheel_velocity]
        js.effort = [0.0] * len(js.name)
        self.state_pub.publish(js)
        self.truth_pub.publish(self.odometry_msg(stamp))
        if self.scanner is not None and self.scan_pub is not None and self.n_states % self.sp.every == 0:
            self.scan_pub.publish(self.scan_msg(stamp))
        self.n_states += 1
        self.diag.tick(self.t_ns * 1e-9)

    def odometry_msg(self, stamp: TimeMsg) -> OdometryMsg:
        b = self.base
        out = OdometryMsg()
        out.header.stamp = stamp
        out.header.frame_id, out.child_frame_id = self.p.frame_id, self.p.child_frame_id
        x, y, th = b.pose
        out.pose.pose.position.x, out.pose.pose.position.y = float(x), float(y)
        out.pose.pose.orientation.z, out.pose.pose.orientation.w = math.sin(th / 2), math.cos(th / 2)
        out.twist.twist.linear.x, out.twist.twist.angular.z = float(b.v), float(b.omega)
        return out  # ground truth: zero covariance

    def scan_msg(self, stamp: TimeMsg) -> LaserScan:
        assert self.scanner is not None
        sc = self.scanner
        out = LaserScan()
        out.header.stamp = stamp
        out.header.frame_id = self.p.child_frame_id
        out.angle_min = float(sc.angle_min)
        out.angle_increment = float(sc.increment)
        out.angle_max = float(sc.angle_min + sc.increment * (sc.n_beams - 1))
        out.range_min, out.range_max = float(sc.range_min), float(sc.range_max)
        out.scan_time = 0.0
        out.ranges = [float(r) for r in np.asarray(sc.scan(self.base.q))]
        return out

    def close(self) -> None:
        if self.scanner is not None:
            self.scanner.close()
        if isinstance(self.base, DynamicMobileBase):
            self.base.close()
