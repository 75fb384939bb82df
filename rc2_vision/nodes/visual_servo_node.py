"""``visual_servo`` node: IBVS or PBVS, as a camera twist or as joint velocities through the arm's Jacobian.

Thin wrapper around :class:`rc2_vision.control.IBVS` / :class:`rc2_vision.control.PBVS`.

Topics in: ``vision/features`` (PolygonStamped, pixels, from feature_extractor), ``camera/camera_info``
(intrinsics: pixels -> normalised coordinates), ``vision/object_pose`` (PoseStamped, object in the
camera optical frame: PBVS, and the current depths of IBVS when ``object_points`` is set),
``joint_states`` (``output: joint_velocity`` or ``joint_torque``).

Topics out:

- ``vision/camera_twist`` (TwistStamped, camera optical frame, stamp and frame_id of the features or
  pose it answers): [v; omega] = -lambda L^+ (s - s*) (IBVS, L at the current / desired features or
  their mean, 002 eq. (171)) or [-lambda R^T t; -lambda theta u] (PBVS).
- ``joint_commands`` (JointState, ``velocity`` by name; ``output: joint_velocity``): one answer per
  joint state, with that state's stamp (lockstep): qd = -lambda (L J_c(q))^+ e (IBVS, through the
  image Jacobian of 002 eq. (170)) or J_c(q)^+ v_c (PBVS), J_c the Jacobian of the camera frame
  (``camera_frame`` + ``camera_xyz``/``camera_rpy``); scaled down uniformly to the URDF velocity limits.
  ``camera_mount: world`` (eye-to-hand): the camera is fixed at ``camera_xyz``/``camera_rpy`` in the
  world and ``camera_frame`` carries the target; J_c is then the equivalent camera twist relative to
  the target (``rc2_vision.interaction.fixed_camera_jacobian``), and the same laws apply.
  ``output: joint_torque``: ``effort`` = g(q) + J^T (K_p e - K_d J qd) (PD + gravity, 003 P10.6-10.7)
  with e = s* - s and J = L J_c (IBVS) or e = -[R^T t; theta u] and J = J_c (PBVS), clamped to the URDF
  effort limits; holding is g(q) - hold_damping qd.

Zero velocity ("hold") whenever the law cannot act, with /diagnostics saying why: no CameraInfo,
features lost (an empty polygon) or of the wrong count, features or pose older than
``feature_timeout_s`` (sim time) at a joint state, NaN/inf inputs, a singular Jacobian; and when
converged (||e||^2 < ``stop_threshold``, normalised units). The node never crashes on a message.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import PolygonStamped, PoseStamped, TwistStamped
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, JointState

from rc2_control.model import RobotModel
from rc2_core import rosutil
from rc2_core.params import param
from rc2_sim.camera import pose_matrix
from rc2_vision.camera_model import Intrinsics, transform_points
from rc2_vision.control import IBVS, IBVS_MODES, PBVS, PDGravity, pbvs_error
from rc2_vision.interaction import camera_jacobian, fixed_camera_jacobian

LAWS = ("ibvs", "pbvs")
OUTPUTS = ("camera_twist", "joint_velocity", "joint_torque")
CAMERA_MOUNTS = ("hand", "world")


@dataclass(frozen=True)
class VisualServoParams:
    """Parameters of the visual_servo node."""

    law: str = param("ibvs", "ibvs (features) or pbvs (object pose)", choices=LAWS)
    output: str = param("camera_twist", "camera_twist (vision/camera_twist only), joint_velocity (also "
                        "joint_commands velocities through the arm's Jacobian) or joint_torque (joint_commands "
                        "efforts: PD + gravity on the visual error, 003 P10.6-10.7)", choices=OUTPUTS)
    pd_kp: float = param(1.0, "joint_torque: K_p on the visual error (IBVS: normalised features; PBVS: "
                         "[m, rad])", low=0.0)
    pd_kd: float = param(1.0, "joint_torque: K_d on the error rate J qd", low=0.0)
    pd_kp_angular: float = param(0.0, "joint_torque, PBVS: K_p on the rotation error theta u (0 = pd_kp)", low=0.0)
    pd_kd_angular: float = param(0.0, "joint_torque, PBVS: K_d on the angular velocity (0 = pd_kd)", low=0.0)
    hold_damping: float = param(1.0, "joint_torque: hold = g(q) - hold_damping qd [N m s/rad]", low=0.0)
    interaction: str = param("desired", "IBVS: L at the current features, the desired ones or their mean",
                             choices=IBVS_MODES)
    gain: float = param(1.0, "lambda [1/s]", low=1e-6, high=1e4)
    desired_features: tuple[float, ...] = param((), "IBVS: s* in pixels, (u, v) per feature, in feature order [px]")
    desired_depth: tuple[float, ...] = param((0.5,), "IBVS: Z* per feature (one value = every feature) [m]",
                                             low=1e-6)
    object_points: tuple[float, ...] = param((), "IBVS: (x, y) of each feature in the target frame: current depths "
                                             "from vision/object_pose (() = use desired_depth) [m]")
    desired_pose_xyz: tuple[float, ...] = param((0.0, 0.0, 0.5), "PBVS: object position in the desired camera "
                                                "frame [m]")
    desired_pose_rpy: tuple[float, ...] = param((math.pi, 0.0, 0.0), "PBVS: object roll-pitch-yaw in the desired "
                                                "camera frame [rad]")
    stop_threshold: float = param(5e-5, "converged (zero velocity) when ||e||^2 is below this (normalised "
                                  "units; PBVS: [m^2 + rad^2])", low=0.0)
    feature_timeout_s: float = param(0.5, "features/pose older than this at a joint state: hold [s, sim time]",
                                     low=1e-6)
    image_period_s: float = param(0.0, "lockstep with the camera: a joint state whose stamp is a multiple of this "
                                  "period is answered only once the features (IBVS) or pose (PBVS) with that "
                                  "stamp are in, so each image acts from its own state on, whatever the "
                                  "processing time (0 = answer at once with the latest) [s]", low=0.0)
    image_wait_s: float = param(2.0, "image_period_s > 0: wall time after which a waiting state is answered with "
                                "zero velocity [s]", low=0.01, high=60.0)
    max_linear: float = param(0.5, "camera twist bound |v| (scaled down uniformly beyond) [m/s]", low=1e-6)
    max_angular: float = param(1.0, "camera twist bound |omega| [rad/s]", low=1e-6)
    pbvs_hold: str = param("world", "PBVS, joint_velocity: between two images hold the twist fixed in the world "
                           "(the camera origin keeps moving along the line to the goal while the camera turns) "
                           "or in the camera frame (its direction turns with the camera)", choices=("world", "camera"))
    robot: str = param("scara", "robot (joint outputs)")
    image_qos: str = param("simulator", "QoS of the camera_info subscription: simulator (reliable, transient-local, "
                           "as rc2's simulator publishes), reliable (volatile) or sensor_data (best effort)",
                           choices=rosutil.IMAGE_QOS_CHOICES)
    camera_mount: str = param("hand", "joint outputs: hand (eye-in-hand: the camera rides on camera_frame) or "
                              "world (eye-to-hand: a fixed camera watches a target carried by camera_frame)",
                              choices=CAMERA_MOUNTS)
    camera_frame: str = param("tool", "model frame carrying the camera (hand) or the target (world) (joint outputs)")
    camera_xyz: tuple[float, ...] = param((0.0, 0.0, 0.0), "optical frame position in camera_frame (hand) or in "
                                          "the world (world) [m]")
    camera_rpy: tuple[float, ...] = param((0.0, 0.0, 0.0), "optical frame roll-pitch-yaw in camera_frame (hand) "
                                          "or in the world (world) [rad]")


def _finite3(v: tuple[float, ...], name: str) -> tuple[float, float, float]:
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise ValueError(f"{name}: need 3 finite values, got {list(v)}")
    return (float(v[0]), float(v[1]), float(v[2]))


class VisualServoNode(Node):
    """The visual_servo node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("visual_servo", **kwargs)
        self.p: VisualServoParams = rosutil.declare_params(self, VisualServoParams)
        try:
            self._build()
        except (ValueError, TypeError) as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.diag = rosutil.Diagnostics(self)
        self.diag.update(law=self.p.law, output=self.p.output, gain=self.p.gain, rejected=0)
        self.intrinsics: Intrinsics | None = None
        self.s: np.ndarray | None = None  # latest normalised features (N, 2)
        self.s_t: float | None = None  # their stamp [s]
        self.lost = True
        self.T_cam_obj: np.ndarray | None = None
        self.pose_t: float | None = None
        self.twist = np.zeros(6)
        self.twist_t: float | None = None
        self.twist_world: np.ndarray | None = None  # PBVS, pbvs_hold world: the twist in world axes
        self.twist_world_t: float | None = None  # the image stamp it belongs to
        self.hold_reason = "no features yet"
        self.n_rejected = 0
        self.e2 = math.inf
        self.twist_pub = self.create_publisher(TwistStamped, "vision/camera_twist", rosutil.RECORDED_STREAM_QOS)
        self.create_subscription(CameraInfo, "camera/camera_info", self.on_info, rosutil.image_qos(self.p.image_qos))
        self.create_subscription(PolygonStamped, "vision/features", self.on_features, 10)
        self.create_subscription(PoseStamped, "vision/object_pose", self.on_pose, 10)
        if self.p.output != "camera_twist":
            # transient-local: a recorder that matched this publisher a little late still gets the first ones
            self.cmd_pub = self.create_publisher(JointState, "joint_commands", rosutil.RECORDED_STREAM_QOS)
            self.create_subscription(JointState, "joint_states", self.on_state, rosutil.STATE_QOS)
            self.cmd = JointState()
            self.cmd.name = list(self.model.joint_names)
        self.pending: JointState | None = None  # a state waiting for its image's features (image_period_s)
        self.pending_since = 0.0  # wall time [s]
        self.deferred: PolygonStamped | None = None  # features that came before the first CameraInfo
        if self.p.image_period_s > 0:
            # wall time (steady): under use_sim_time a ROS-time timer would never fire while the simulator
            # waits for this very answer (sim time stands still until the state is answered)
            self.create_timer(0.05, self.check_pending, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _build(self) -> None:
        p = self.p
        self.ibvs = IBVS(p.gain, p.interaction)
        self.pbvs = PBVS(p.gain)
        self.s_star: np.ndarray | None = None
        if p.law == "ibvs":
            if not p.desired_features or len(p.desired_features) % 2:
                raise ValueError(f"desired_features: need (u, v) per feature, got {len(p.desired_features)} values")
            self.n = len(p.desired_features) // 2
            self.s_star_px = np.asarray(p.desired_features, dtype=float).reshape(-1, 2)
            if len(p.desired_depth) not in (1, self.n):
                raise ValueError(f"desired_depth: need 1 or {self.n} values, got {len(p.desired_depth)}")
            self.Z_star = np.broadcast_to(np.asarray(p.desired_depth, dtype=float), (self.n,)).copy()
            self.object_pts: np.ndarray | None = None
            if p.object_points:
                if len(p.object_points) != 2 * self.n:
                    raise ValueError(f"object_points: need {2 * self.n} values, got {len(p.object_points)}")
                xy = np.asarray(p.object_points, dtype=float).reshape(-1, 2)
                self.object_pts = np.column_stack([xy, np.zeros(self.n)])
        self.T_camstar_obj = pose_matrix(_finite3(p.desired_pose_xyz, "desired_pose_xyz"),
                                         _finite3(p.desired_pose_rpy, "desired_pose_rpy"))
        self.T_frame_cam = pose_matrix(_finite3(p.camera_xyz, "camera_xyz"), _finite3(p.camera_rpy, "camera_rpy"))
        kp, kd = max(p.pd_kp, 1e-12), max(p.pd_kd, 1e-12)
        if p.law == "pbvs" and (p.pd_kp_angular > 0 or p.pd_kd_angular > 0):
            kpa, kda = p.pd_kp_angular or kp, p.pd_kd_angular or kd
            self.pd = PDGravity((kp,) * 3 + (kpa,) * 3, (kd,) * 3 + (kda,) * 3)
        else:
            self.pd = PDGravity(kp, kd)
        if p.output != "camera_twist":
            self.model = RobotModel.from_robot(p.robot)
            self.model.frame_id(p.camera_frame)  # raises naming the known frames
            self.vlim = np.asarray(self.model.velocity_limit, dtype=float)
            self.tau_lim = np.asarray(self.model.effort_limit, dtype=float)

    # ------------------------------------------------------------------ input
    def reject(self, key: str, text: str, t_s: float) -> None:
        self.n_rejected += 1
        rosutil.report_rejection(self.log, self.throttle, self.diag, key, text, self.n_rejected, t_s)

    def hold(self, reason: str, t_s: float, level: str = "warn") -> None:
        self.twist = np.zeros(6)
        if reason != self.hold_reason and self.throttle("hold:" + reason):
            self.log.warning(f"holding: {reason}")
        self.hold_reason = reason
        self.diag.set(level, f"hold: {reason}", t_s)

    def on_info(self, msg: CameraInfo) -> None:
        try:
            K = Intrinsics.from_K(list(msg.k), int(msg.width), int(msg.height))
        except ValueError as exc:
            self.reject("camera_info", f"camera/camera_info: {exc}", rosutil.stamp_to_s(msg.header.stamp))
            return
        if self.intrinsics is None and self.p.law == "ibvs":
            self.s_star_n = K.to_normalized(self.s_star_px)
        self.intrinsics = K
        if self.deferred is not None:
            f, self.deferred = self.deferred, None
            self.on_features(f)

    def on_pose(self, msg: PoseStamped) -> None:
        t = rosutil.stamp_to_s(msg.header.stamp)
        p, o = msg.pose.position, msg.pose.orientation
        vals = np.array([p.x, p.y, p.z, o.x, o.y, o.z, o.w], dtype=float)
        qn = float(np.linalg.norm(vals[3:]))
        if not np.all(np.isfinite(vals)) or not 0.5 < qn < 2.0:
            self.reject("pose", "vision/object_pose: non-finite position or non-unit quaternion", t)
            return
        x, y, z, w = vals[3:] / qn
        R = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, vals[:3]
        self.T_cam_obj, self.pose_t = T, t
        if self.p.law == "pbvs":
            self.update_pbvs(msg)
            self.answer_pending(t)

    def on_features(self, msg: PolygonStamped) -> None:
        if self.p.law == "ibvs" and self.intrinsics is None:
            self._on_features(msg)  # holds and defers
            return
        if self.p.law != "ibvs":
            if len(msg.polygon.points) == 0:  # PBVS: no pose will come for this image
                t = rosutil.stamp_to_s(msg.header.stamp)
                self.hold("features lost (no pose)", t)
                self.answer_pending(t)
            return
        self.s_t = rosutil.stamp_to_s(msg.header.stamp)  # this image has been seen (even if unusable)
        self._on_features(msg)
        self.answer_pending(self.s_t)

    def _on_features(self, msg: PolygonStamped) -> None:
        t = rosutil.stamp_to_s(msg.header.stamp)
        if self.intrinsics is None:
            self.hold("no camera/camera_info yet", t)
            self.publish_twist(msg.header)
            self.deferred = msg  # used as soon as the first CameraInfo arrives
            return
        pts = np.array([[q.x, q.y] for q in msg.polygon.points], dtype=float).reshape(-1, 2)
        if len(pts) == 0:
            self.lost = True
            self.hold("features lost", t)
            self.publish_twist(msg.header)
            return
        if len(pts) != self.n or not np.all(np.isfinite(pts)):
            self.lost = True
            self.reject("features", f"vision/features: expected {self.n} finite points, got {len(pts)}", t)
            self.hold("feature count mismatch" if len(pts) != self.n else "non-finite features", t)
            self.publish_twist(msg.header)
            return
        self.lost = False
        self.s, self.s_t = self.intrinsics.to_normalized(pts), t
        self.update_ibvs(msg)

    # ------------------------------------------------------------------ laws
    def current_depths(self, t: float) -> np.ndarray:
        if self.object_pts is not None and self.T_cam_obj is not None and self.pose_t is not None \
                and abs(t - self.pose_t) <= self.p.feature_timeout_s:
            Z = transform_points(self.T_cam_obj, self.object_pts)[:, 2]
            if np.all(Z > 0):
                return np.asarray(Z, dtype=float)
        return self.Z_star

    def update_ibvs(self, msg: PolygonStamped) -> None:
        assert self.s is not None
        t = rosutil.stamp_to_s(msg.header.stamp)
        e = self.s.reshape(-1) - self.s_star_n.reshape(-1)
        self.e2 = float(e @ e)
        self.diag.update(error_sq=f"{self.e2:.3g}")
        if self.e2 < self.p.stop_threshold:
            self.hold("converged", t, level="ok")
        else:
            try:
                self.twist = self.limit(self.ibvs.camera_twist(self.s, self.current_depths(t), self.s_star_n,
                                                               self.Z_star))
                self.hold_reason = ""
                self.diag.set("ok", "servoing", t)
            except (ValueError, np.linalg.LinAlgError) as exc:
                self.hold(f"IBVS failed: {exc}", t)
        self.twist_t = t
        self.publish_twist(msg.header)
        self.diag.tick(t)

    def update_pbvs(self, msg: PoseStamped) -> None:
        assert self.T_cam_obj is not None
        t = rosutil.stamp_to_s(msg.header.stamp)
        tr, tu = pbvs_error(self.T_cam_obj, self.T_camstar_obj)
        self.e2 = float(tr @ tr + tu @ tu)
        self.diag.update(error_sq=f"{self.e2:.3g}")
        if self.e2 < self.p.stop_threshold:
            self.hold("converged", t, level="ok")
        else:
            self.twist = self.limit(self.pbvs.camera_twist(self.T_cam_obj, self.T_camstar_obj))
            self.hold_reason = ""
            self.diag.set("ok", "servoing", t)
        self.twist_t = t
        self.publish_twist(msg.header)
        self.diag.tick(t)

    def limit(self, twist: np.ndarray) -> np.ndarray:
        """Scale the twist down uniformly so that |v| <= max_linear and |omega| <= max_angular."""
        if not np.all(np.isfinite(twist)):
            raise ValueError("non-finite twist")
        k = max(1.0, float(np.linalg.norm(twist[:3])) / self.p.max_linear,
                float(np.linalg.norm(twist[3:])) / self.p.max_angular)
        return twist / k

    def publish_twist(self, header: Any) -> None:
        out = TwistStamped()
        out.header = header
        v = self.twist
        out.twist.linear.x, out.twist.linear.y, out.twist.linear.z = (float(a) for a in v[:3])
        out.twist.angular.x, out.twist.angular.y, out.twist.angular.z = (float(a) for a in v[3:])
        self.twist_pub.publish(out)

    # ------------------------------------------------------------------ joint output
    def _image_state(self, t: float) -> bool:
        P = self.p.image_period_s
        return P > 0 and abs(t / P - round(t / P)) * P < 1e-7

    def on_state(self, msg: JointState) -> None:
        t = rosutil.stamp_to_s(msg.header.stamp)
        again = self.pending is not None and self.pending.header.stamp == msg.header.stamp
        self.pending = None  # a newer state: the old one was answered or given up by the simulator
        seen = self.s_t if self.p.law == "ibvs" else self.pose_t
        if self._image_state(t) and (seen is None or abs(seen - t) > 1e-7):
            self.pending = msg  # answered by on_features / on_pose when the image of this state is processed
            if not again:  # the simulator asking again for the same state does not restart the image wait
                self.pending_since = time.monotonic()
            return
        self.answer(msg)

    def check_pending(self) -> None:
        """A state whose image never gets processed (rejected, dropped) is answered with zero after image_wait_s."""
        if self.pending is not None and time.monotonic() - self.pending_since > self.p.image_wait_s:
            msg, self.pending = self.pending, None
            t = rosutil.stamp_to_s(msg.header.stamp)
            self.hold(f"no features for the image of t = {t:.3f} s within {self.p.image_wait_s} s (wall)", t)
            self.answer(msg)

    def answer_pending(self, t_image: float) -> None:
        if self.p.output != "camera_twist" and self.pending is not None \
                and abs(rosutil.stamp_to_s(self.pending.header.stamp) - t_image) < 1e-7:
            msg, self.pending = self.pending, None
            self.answer(msg)

    def answer(self, msg: JointState) -> None:
        t = rosutil.stamp_to_s(msg.header.stamp)
        u = np.zeros(self.model.nv)
        try:
            q = self.joint_positions(msg)
            if self.p.output == "joint_velocity":
                u = self.joint_velocity(q, t)
            else:
                qd = self.joint_velocities(msg)
                u = self.joint_torque(q, qd, t)
        except ValueError as exc:
            self.reject("joint_states", f"joint_states: {exc}", t)  # answered with zero velocity / torque
        self.cmd.header.stamp = msg.header.stamp
        if self.p.output == "joint_velocity":
            self.cmd.velocity = [float(v) for v in u]
        else:
            self.cmd.effort = [float(v) for v in u]
        self.cmd_pub.publish(self.cmd)

    def joint_velocities(self, msg: JointState) -> np.ndarray:
        names = list(msg.name)
        if len(msg.velocity) != len(names):
            raise ValueError(f"need velocities of {self.model.joint_names}, got {len(msg.velocity)}")
        qd = np.array([msg.velocity[names.index(j)] for j in self.model.joint_names], dtype=float)
        if not np.all(np.isfinite(qd)):
            raise ValueError("non-finite velocities")
        return qd

    def usable(self, t: float) -> bool:
        """Whether fresh features (IBVS) or a fresh pose (PBVS) are there to act on (else: hold, reported)."""
        stamp_t = self.s_t if self.p.law == "ibvs" else self.pose_t
        if stamp_t is None or self.twist_t is None:
            self.hold("no features yet" if self.p.law == "ibvs" else "no pose yet", t)
            return False
        if self.p.law == "ibvs" and self.lost:
            return False
        if t - stamp_t > self.p.feature_timeout_s:
            self.hold(f"features older than {self.p.feature_timeout_s} s", t)
            return False
        return bool(np.any(self.twist))  # zero: converged or holding for a reason already reported

    def joint_torque(self, q: np.ndarray, qd: np.ndarray, t: float) -> np.ndarray:
        """tau = g(q) + J^T (K_p e - K_d J qd) (003 P10.6-10.7); hold: g(q) - hold_damping qd; clamped."""
        g = self.model.gravity(q)
        tau = g - self.p.hold_damping * qd
        if self.usable(t):
            Jc = self.camera_jacobian(q)
            try:
                if self.p.law == "ibvs":
                    assert self.s is not None
                    L = self.ibvs.interaction(self.s, self.current_depths(t), self.s_star_n, self.Z_star)
                    J, e = L @ Jc, (self.s_star_n - self.s).reshape(-1)
                else:
                    assert self.T_cam_obj is not None
                    T = self.T_camstar_obj @ np.linalg.inv(self.T_cam_obj)
                    tr, tu = pbvs_error(self.T_cam_obj, self.T_camstar_obj)
                    J, e = Jc, -np.concatenate([T[:3, :3].T @ tr, tu])
                tau_pd = self.pd.torque(e, J, qd, g)
                if np.all(np.isfinite(tau_pd)):
                    tau = tau_pd
                else:
                    self.hold("non-finite torque", t)
            except (ValueError, np.linalg.LinAlgError) as exc:
                self.hold(f"Jacobian: {exc}", t)
        return np.clip(tau, -self.tau_lim, self.tau_lim)

    def held_twist(self, q: np.ndarray, t: float) -> np.ndarray:
        """PBVS twist for the state at ``t``: the image's twist, rotated into the current camera axes
        (``pbvs_hold: world``) so that [v; omega] stays constant in the world between images.

        The law makes the camera origin's velocity in the (fixed) desired camera frame -lambda t: a
        straight line to the goal. Held in camera axes for an image period, the commanded direction
        would turn with the camera (by omega times the period) and the path would bow out sideways.
        """
        if self.p.pbvs_hold == "camera" or self.p.camera_mount == "world" or self.twist_t is None:
            return self.twist  # (a fixed camera does not turn: nothing to hold)
        R_wc = self.model.fk(q, self.p.camera_frame)[:3, :3] @ self.T_frame_cam[:3, :3]
        if self.twist_world_t != self.twist_t:  # the first state of a new image: it fixes the world twist
            self.twist_world = np.concatenate([R_wc @ self.twist[:3], R_wc @ self.twist[3:]])
            self.twist_world_t = self.twist_t
        assert self.twist_world is not None
        return np.concatenate([R_wc.T @ self.twist_world[:3], R_wc.T @ self.twist_world[3:]])

    def camera_jacobian(self, q: np.ndarray) -> np.ndarray:
        """J_c(q): the camera twist (optical axes) per joint velocity; eye-to-hand, the equivalent twist of
        the fixed camera relative to the carried target (rc2_vision.interaction.fixed_camera_jacobian)."""
        J, T = self.model.jacobian(q, self.p.camera_frame), self.model.fk(q, self.p.camera_frame)
        if self.p.camera_mount == "world":
            return fixed_camera_jacobian(J, T, self.T_frame_cam)
        return camera_jacobian(J, T, self.T_frame_cam)

    def joint_positions(self, msg: JointState) -> np.ndarray:
        names = list(msg.name)
        if len(msg.position) != len(names) or set(self.model.joint_names) - set(names):
            raise ValueError(f"need positions of {self.model.joint_names}, got {names}")
        q = np.array([msg.position[names.index(j)] for j in self.model.joint_names], dtype=float)
        if not np.all(np.isfinite(q)):
            raise ValueError("non-finite positions")
        return q

    def joint_velocity(self, q: np.ndarray, t: float) -> np.ndarray:
        zero = np.zeros(self.model.nv)
        if not self.usable(t):
            return zero
        Jc = self.camera_jacobian(q)
        try:
            if self.p.law == "ibvs":
                assert self.s is not None
                qd = self.ibvs.joint_velocity(self.s, self.current_depths(t), self.s_star_n, self.Z_star, Jc)
            else:
                qd = np.linalg.pinv(Jc) @ self.held_twist(q, t)
        except (ValueError, np.linalg.LinAlgError) as exc:
            self.hold(f"Jacobian: {exc}", t)
            return zero
        if not np.all(np.isfinite(qd)):
            self.hold("non-finite joint velocity", t)
            return zero
        k = max(1.0, float(np.max(np.abs(qd) / self.vlim)))
        return np.asarray(qd / k, dtype=float)


PARAMETER_GROUPS: dict[str, type[Any]] = {"": VisualServoParams}


def main(argv: list[str] | None = None) -> int:
    return rosutil.run_node(VisualServoNode, argv)


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
