"""``sim`` node: the pybullet simulator of rc2 over ROS 2 (thin wrapper of :mod:`rc2_sim.physics`).

Publishes ``/joint_states`` (stamp t_k = k / rate_hz; effort = actuator torque actually applied
during the step that ended at t_k, after the URDF clamp and any fault, friction excluded),
``/clock`` (every ``clock_every`` steps, about 100 Hz), ``ground_truth/external_wrench`` (every
step: the external wrench that acted during [t_k, t_k+1), stamped t_k, frame_id = link, force in
the world frame, torque about that link's origin; zero and frame_id "" when none),
``camera/image_raw`` (rgb8), ``camera/camera_info``, ``camera/depth/image_raw`` (32FC1, optional)
and ``/diagnostics``. Subscribes ``/joint_commands`` (JointState by joint name: ``effort`` in torque
mode, ``velocity`` in the velocity modes) and ``sim/external_wrench`` (WrenchStamped: frame_id =
link, force in world frame at the link origin plus torque; held until replaced; all zero = remove).
Services ``sim/reset`` (std_srvs/Trigger: back to the initial state, time runs on) and ``sim/pause``
(std_srvs/SetBool).

Lockstep (default): state k goes out, the node waits for the /joint_commands whose stamp equals
state k's stamp (integer ns), applies it, steps, publishes k + 1. A wait longer than
``lockstep_timeout_s`` (wall) is logged, counted in /diagnostics and handled by the safe
behaviour for that step. Before step 0 the node waits until ``expected_subscribers`` /joint_states
subscribers and (lockstep) one /joint_commands publisher are matched. Free-running mode
(``lockstep:=false``) paces the steps at ``real_time_factor`` and applies the latest valid command.

References:
    docs/architecture.md (time, lockstep, bad input); 001 Task 2 eqs. (18)-(23) (velocity_pd);
    002 eq. (174) (friction, actuator faults).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import signal
import sys
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped, WrenchStamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerGuardCondition
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_srvs.srv import SetBool, Trigger

from rc2_core import rosutil
from rc2_core.directloop import JointStateWriter, LoopOnly
from rc2_core.params import param
from rc2_core.robots import load_robot_spec, resolve_urdf
from rc2_core.timebase import final_step, nearest_step
from rc2_sim.actuators import ACTUATOR_MODELS, DcMotor, ElasticTransmission, elastic_from_description
from rc2_sim.camera import PinholeCamera
from rc2_sim.contact import (
    ContactParams,
    FtSensorParams,
    SurfaceParams,
    build_environment,
    build_ft_sensor,
    contact_summary,
)
from rc2_sim.faults import FAULT_TYPES, ActuatorFault
from rc2_sim.nodes.mobile_host import PARAMETER_GROUPS as MOBILE_PARAMETER_GROUPS
from rc2_sim.nodes.sim_params import GraphError, ObstacleParams, SimParams, TargetParams
from rc2_sim.physics import (
    WRENCH_FRAMES,
    ExternalWrench,
    Obstacle,
    SafetyGains,
    Simulation,
    StepResult,
)
from rc2_sim.targets import PlanarTarget, TargetMotion, quaternion_xyzw


@dataclass(frozen=True)
class VelocityPdParams:
    """Inner velocity loop of ``command_mode: velocity_pd`` (``velocity_pd.*``), 001 eqs. (18)-(23)."""

    kp: tuple[float, ...] = param((), "Kp per joint [N m s/rad] (() = (200, 30, 30...): stable at 1 kHz for the "
                                  "planar arms; tune for others)", low=0.0)
    kd: tuple[float, ...] = param((), "Kd per joint [N m s^2/rad] (() = 0)", low=0.0)


@dataclass(frozen=True)
class DisturbanceParams:
    """A scripted external force (``disturbance.*``)."""

    link: str = param("", "link the force acts on ('' = none)")
    force: tuple[float, ...] = param((0.0, 0.0, 0.0), "force xyz [N]")
    point: tuple[float, ...] = param((0.0, 0.0, 0.0), "application point xyz in the link frame [m]")
    frame: str = param("world", "force expressed in 'world' or 'link' (rotating with the link)",
                       choices=WRENCH_FRAMES)
    start_s: float = param(0.0, "sim time the force starts [s]", low=0.0)
    end_s: float = param(1e9, "sim time the force ends [s]", low=0.0)


@dataclass(frozen=True)
class FaultParams:
    """An actuator fault (``fault.*``), 002 §20.1."""

    joint: str = param("", "faulty joint name ('' = none)")
    type: str = param("none", "none | total | partial (u = eps u) | saturation (|u| <= value) | bias (u + value)",
                      choices=FAULT_TYPES)
    start_s: float = param(0.0, "sim time the fault appears [s]", low=0.0)
    value: float = param(0.0, "partial: efficiency eps in [0, 1]; saturation: |u| limit; bias: added input")


@dataclass(frozen=True)
class CameraParams:
    """Pinhole camera (``camera.*``); pose = optical frame (z forward, x right, y down) in the parent."""

    enabled: bool = param(False, "render and publish camera/image_raw and camera/camera_info")
    rate_hz: float = param(30.0, "image rate [Hz] (sim time)", low=0.01, high=1e4)
    width: int = param(320, "image width [px]", low=1, high=4096)
    height: int = param(240, "image height [px]", low=1, high=4096)
    fx: float = param(300.0, "focal length x [px]", low=1e-6)
    fy: float = param(300.0, "focal length y [px]", low=1e-6)
    cx: float = param(160.0, "principal point x [px]")
    cy: float = param(120.0, "principal point y [px]")
    link: str = param("", "parent link ('' = fixed in the world)")
    xyz: tuple[float, ...] = param((0.0, -3.0, 0.0), "optical frame position in the parent [m]")
    rpy: tuple[float, ...] = param((-math.pi / 2, 0.0, 0.0), "optical frame roll-pitch-yaw in the parent [rad] "
                                   "(default: looking along world +y at the x-z plane)")
    depth: bool = param(False, "also publish camera/depth/image_raw (32FC1, metres)")


@dataclass(frozen=True)
class ActuatorParams:
    """Actuator dynamics (``actuator.*``): DC motors behind a current loop, 003 ch. 5 (rc2_sim.actuators)."""

    model: str = param("ideal", "ideal (the torque acts at once) | dc_motor (first-order current loop)",
                       choices=ACTUATOR_MODELS)
    time_constant_s: tuple[float, ...] = param((0.005,), "dc_motor: current-loop time constant per joint [s]",
                                               low=1e-9)
    torque_constant: tuple[float, ...] = param((1.0,), "dc_motor: joint-side torque constant per joint "
                                               "(gear ratio included) [N m/A]", low=1e-12)
    current_limit: tuple[float, ...] = param((1e9,), "dc_motor: current limit per joint [A]", low=1e-12)


def build_actuator(ap: ActuatorParams, n: int) -> DcMotor | None:
    """The actuator of ``actuator.*`` for ``n`` joints (None = ideal).

    Raises:
        ValueError: a parameter with neither 1 nor n values, or not positive.
    """
    if ap.model == "ideal":
        return None
    return DcMotor(n, ap.time_constant_s, ap.torque_constant, ap.current_limit)


@dataclass(frozen=True)
class ElasticParams:
    """Elastic joints (``elastic.*``, 002 §5.8.3): motors reach the links through springs; publishes motor_states."""

    stiffness: tuple[float, ...] = param((), "joint stiffness K per joint [N m/rad] (() = the robot description's "
                                         "elastic: block, or rigid joints)", low=1e-9)
    motor_inertia: tuple[float, ...] = param((0.1,), "motor inertia B_m = n_r^2 I_m per joint, joint side [kg m^2]",
                                             low=1e-12)
    motor_damping: tuple[float, ...] = param((0.0,), "motor viscous friction F_m per joint [N m s/rad]", low=0.0)


def build_elastic(ep: ElasticParams, n: int) -> ElasticTransmission | None:
    """The elastic transmission of ``elastic.*`` for ``n`` joints (None = rigid)."""
    if not ep.stiffness:
        return None
    return ElasticTransmission(n, ep.stiffness, ep.motor_inertia, ep.motor_damping)


#: parameter groups of the node: prefix -> dataclass (``obstacle.<name>.`` uses ObstacleParams)
PARAMETER_GROUPS: dict[str, type[Any]] = {
    "": SimParams, "velocity_pd.": VelocityPdParams, "disturbance.": DisturbanceParams, "fault.": FaultParams,
    "camera.": CameraParams, "obstacle.<name>.": ObstacleParams, "target.<name>.": TargetParams,
    "actuator.": ActuatorParams, "elastic.": ElasticParams,
    "contact.": ContactParams, "contact.surface.<name>.": SurfaceParams, "ft_sensor.": FtSensorParams,
    **MOBILE_PARAMETER_GROUPS,  # a mobile base (rc2_sim.nodes.mobile_sim)
}


PER_JOINT_PARAMETERS = ("initial_position", "initial_velocity", "viscous_friction", "coulomb_friction",
                        "velocity_pd.kp", "velocity_pd.kd", "actuator.time_constant_s", "actuator.torque_constant",
                        "actuator.current_limit", "elastic.stiffness", "elastic.motor_inertia",
                        "elastic.motor_damping")


def validate_parameters(params: dict[str, Any], joints: list[str]) -> None:
    """Checks the launcher runs before anything starts (what would otherwise fail only inside the node).

    Args:
        params: the node's flat ROS parameters.
        joints: the robot's movable joints (``rc2_core.robots.urdf_joint_names``).

    Raises:
        ValueError: naming the parameter and what is wrong.
    """
    n = len(joints)
    for key in PER_JOINT_PARAMETERS:
        v = params.get(key)
        if isinstance(v, list) and v and len(v) not in (1, n):
            raise ValueError(f"'{key}' has {len(v)} values for the {n} joints {joints} (give 1 or {n})")
    fault = params.get("fault.joint", "")
    if fault and fault not in joints:
        raise ValueError(f"'fault.joint' = {fault!r} is not one of the joints {joints}")
    if params.get("disturbance.link") and len(params.get("disturbance.force", [0.0] * 3)) != 3:
        raise ValueError("'disturbance.force' needs 3 values (x, y, z)")
    for key in ("gravity", "camera.xyz", "camera.rpy"):
        v = params.get(key)
        if isinstance(v, list) and len(v) != 3:
            raise ValueError(f"'{key}' needs 3 values, got {len(v)}")
    for name in params.get("obstacles", []):
        for field in ("position", "size"):
            v = params.get(f"obstacle.{name}.{field}")
            if isinstance(v, list) and len(v) != 3:
                raise ValueError(f"'obstacle.{name}.{field}' needs 3 values, got {len(v)}")
    for name in params.get("targets", []):
        for field, n_values in (("position", 3), ("rpy", 3), ("velocity", 3), ("angular_velocity", 3),
                                ("amplitude", 3), ("plate_size", 2)):
            v = params.get(f"target.{name}.{field}")
            if isinstance(v, list) and len(v) != n_values:
                raise ValueError(f"'target.{name}.{field}' needs {n_values} values, got {len(v)}")
        v = params.get(f"target.{name}.points")
        if isinstance(v, list) and (len(v) % 2 or not 2 <= len(v) <= 12):
            raise ValueError(f"'target.{name}.points' needs (x, y) pairs for 1 to 6 discs, got {len(v)} values")


def build_target(name: str, tp: TargetParams) -> tuple[PlanarTarget, TargetMotion]:
    """The target and its motion of ``target.<name>.*``; ValueError naming the parameter."""
    try:
        if len(tp.points) % 2:
            raise ValueError(f"points needs (x, y) pairs, got {len(tp.points)} values")
        for field in ("position", "rpy", "velocity", "angular_velocity", "amplitude"):
            if len(getattr(tp, field)) != 3:
                raise ValueError(f"{field} needs 3 values, got {list(getattr(tp, field))}")
        if len(tp.plate_size) != 2:
            raise ValueError(f"plate_size needs 2 values, got {list(tp.plate_size)}")
        pts = tuple((tp.points[2 * i], tp.points[2 * i + 1]) for i in range(len(tp.points) // 2))
        target = PlanarTarget(
            position=(tp.position[0], tp.position[1], tp.position[2]), rpy=(tp.rpy[0], tp.rpy[1], tp.rpy[2]),
            points=pts, disc_radius=tp.disc_radius, plate_size=(tp.plate_size[0], tp.plate_size[1]),
            segment=tuple(int(i) for i in tp.segment), segment_width=tp.segment_width)
        motion = TargetMotion(tp.link, (tp.velocity[0], tp.velocity[1], tp.velocity[2]),
                              (tp.angular_velocity[0], tp.angular_velocity[1], tp.angular_velocity[2]),
                              (tp.amplitude[0], tp.amplitude[1], tp.amplitude[2]), tp.frequency_hz)
    except ValueError as exc:
        raise ValueError(f"target.{name}: {exc}") from exc
    return target, motion


def _pose_msg(T: np.ndarray, stamp: Any, frame: str) -> PoseStamped:
    """PoseStamped of a 4x4 transform (quaternion x, y, z, w from the rotation)."""
    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(a) for a in T[:3, 3])
    q = quaternion_xyzw(T[:3, :3])
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = (
        float(a) for a in q)
    return msg


class _Stopped(Exception):
    """The node is shutting down while the loop waits."""


class SimNode(Node):
    """The simulator node; the stepping loop runs in :meth:`run` (main thread), callbacks in an executor thread."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("sim", **kwargs)
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.p: SimParams = rosutil.declare_params(self, SimParams)
        self.vp: VelocityPdParams = rosutil.declare_params(self, VelocityPdParams, "velocity_pd.")
        self.dp: DisturbanceParams = rosutil.declare_params(self, DisturbanceParams, "disturbance.")
        self.fp: FaultParams = rosutil.declare_params(self, FaultParams, "fault.")
        self.cp: CameraParams = rosutil.declare_params(self, CameraParams, "camera.")
        self.ap: ActuatorParams = rosutil.declare_params(self, ActuatorParams, "actuator.")
        self.ep: ElasticParams = rosutil.declare_params(self, ElasticParams, "elastic.")
        obstacles = []
        for name in self.p.obstacles:
            op: ObstacleParams = rosutil.declare_params(self, ObstacleParams, f"obstacle.{name}.")
            obstacles.append((name, op))
        self.target_names = list(self.p.targets)
        self.targets: list[tuple[PlanarTarget, TargetMotion]] = []
        for name in self.target_names:
            tp: TargetParams = rosutil.declare_params(self, TargetParams, f"target.{name}.")
            try:
                self.targets.append(build_target(name, tp))
            except ValueError as exc:
                raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.ctp: ContactParams = rosutil.declare_params(self, ContactParams, "contact.")
        self.surfaces: dict[str, SurfaceParams] = {
            name: rosutil.declare_params(self, SurfaceParams, f"contact.surface.{name}.") for name in self.ctp.surfaces}
        self.ftp: FtSensorParams = rosutil.declare_params(self, FtSensorParams, "ft_sensor.")
        self.sim = self._build_sim(obstacles)
        self.dt = 1.0 / self.p.rate_hz
        self.clock_every = self.p.clock_every or max(1, round(self.p.rate_hz / 100.0))
        n = self.sim.n
        self.n = n
        self.mode = self.sim.command_mode
        self.joint_index = {name: i for i, name in enumerate(self.sim.joint_names)}

        self.throttle = rosutil.Throttle(2.0)
        self.diag = rosutil.Diagnostics(self, hardware_id=f"pybullet:{self.p.robot}")
        self._diag_lock = threading.Lock()
        self.counts: dict[str, int] = {"lockstep_timeouts": 0, "rejected": 0, "clamped_steps": 0, "safe_steps": 0,
                                       "stale_commands": 0, "rejected_wrenches": 0, "republished_states": 0,
                                       "mismatched_stamps": 0, "orphaned_steps": 0}
        self.exit_status = 0
        self._t_start = time.monotonic()
        self._step_ns = round(1e9 / self.p.rate_hz)
        self._final_k = final_step(self.p.max_time_s, self.p.rate_hz) if self.p.max_time_s > 0 else -1
        self._answered_once = False  # the start-up handshake: some answer to a state has arrived
        self._orphaned = False  # lockstep with no command publisher left: safe behaviour at full rate
        self.last_reject = ""

        self.state_pub = self.create_publisher(JointState, "joint_states", rosutil.STATE_QOS)
        self.clock_pub = self.create_publisher(Clock, self.p.clock_topic, rosutil.CLOCK_QOS)
        # Per-step streams are transient-local (RECORDED_STREAM_QOS): a recorder that discovers them a little
        # after the first step still gets that step (the simulator waits only for its named participants).
        self.wrench_pub = self.create_publisher(WrenchStamped, "ground_truth/external_wrench",
                                                rosutil.RECORDED_STREAM_QOS)
        # contact and force sensing (docs/interaction.md): with every state, stamped like it
        self.ft_pub = (self.create_publisher(WrenchStamped, "ft_sensor/wrench", rosutil.RECORDED_STREAM_QOS)
                       if self.ftp.link else None)
        # elastic joints: the motor side (position θ, velocity θ̇, effort = motor torque), just before each state
        self.motor_pub = (self.create_publisher(JointState, "motor_states", rosutil.RECORDED_STREAM_QOS)
                          if self.sim.elastic is not None else None)
        self.contact_pub = self.contact_point_pub = None
        if self.ctp.surfaces:
            self.contact_pub = self.create_publisher(WrenchStamped, "ground_truth/contact",
                                                     rosutil.RECORDED_STREAM_QOS)
            self.contact_point_pub = self.create_publisher(PointStamped, "ground_truth/contact_point",
                                                           rosutil.RECORDED_STREAM_QOS)
        # In lockstep the stepping loop takes /joint_commands itself (its own wait set, no executor
        # hop and no thread hand-over per step); free-running, the executor thread delivers them.
        self._direct = self.p.lockstep
        self.cmd_sub = self.create_subscription(JointState, "joint_commands", self.on_command, rosutil.STATE_QOS,
                                                callback_group=LoopOnly() if self._direct else None)
        if self._direct:
            self._wait_set = _rclpy.WaitSet(1, 1, 0, 0, 0, 0, self.context.handle)
            self._signal_gc = SignalHandlerGuardCondition(context=self.context)  # type: ignore[no-untyped-call]
        # further lockstep participants (e.g. the collision detector): latest answered stamp per topic
        self._peer_cond = threading.Condition()
        self._peer_ns: dict[str, int] = {}
        self._peer_subs = []
        for topic in self.p.lockstep_peers if self.p.lockstep else ():
            self._peer_ns[topic] = -1
            self._peer_subs.append(self.create_subscription(
                JointState, topic, functools.partial(self.on_peer, topic), rosutil.STATE_QOS))
        self.create_subscription(WrenchStamped, "sim/external_wrench", self.on_wrench, 10)
        self.create_service(Trigger, "sim/reset", self.on_reset)
        self.create_service(SetBool, "sim/pause", self.on_pause)
        self.camera: PinholeCamera | None = None
        if self.cp.enabled:
            self.camera = PinholeCamera(self.cp.width, self.cp.height, self.cp.fx, self.cp.fy, self.cp.cx, self.cp.cy)
            # transient-local (rosutil.CAMERA_QOS): an extractor that matched after the first images still gets them
            self.image_pub = self.create_publisher(Image, "camera/image_raw", rosutil.CAMERA_QOS)
            self.info_pub = self.create_publisher(CameraInfo, "camera/camera_info", rosutil.CAMERA_QOS)
            self.depth_pub = (self.create_publisher(Image, "camera/depth/image_raw", rosutil.CAMERA_QOS)
                              if self.cp.depth else None)
            self.camera_every = max(1, round(self.p.rate_hz / self.cp.rate_hz))
            # the first target's pose in the camera optical frame, stamped like the image rendered with it
            self.target_truth_pub = (self.create_publisher(PoseStamped, "ground_truth/object_pose", 10)
                                     if self.targets else None)

        # lockstep hand-over between the command callback (executor thread) and the loop (main thread)
        self._lock = threading.Lock()
        self._answered = threading.Event()
        self._expected_ns = -1
        self._latest: np.ndarray = np.zeros(n)  # last valid command
        self._latest_t = 0.0  # sim time at which the last valid command arrived
        self._have_command = False
        self._reset_requested = False
        self._paused = False
        self._stop = threading.Event()
        self._next_diag_t = -1.0

        # pre-allocated messages
        # /joint_states goes out from a serialised template patched in place (rc2_core.directloop)
        self._state_writer = JointStateWriter(self.state_pub, self.sim.joint_names, (n, n, n))
        self.clock_msg = Clock()
        self.wrench_msg = WrenchStamped()
        rosutil.watch_params(self, SimParams, "", lambda: self.p, self._apply_params)
        self.log.info(
            f"robot {self.p.robot}: {n} joints {self.sim.joint_names}, mode {self.mode}, {self.p.rate_hz:g} Hz, "
            f"{'lockstep' if self.p.lockstep else f'free-running x{self.p.real_time_factor:g}'}")

    # --- construction ------------------------------------------------------------------------------

    def _build_sim(self, obstacles: list[tuple[str, ObstacleParams]]) -> Simulation:
        p = self.p
        name = self.get_name()
        try:
            urdf = resolve_urdf(p.robot)
            spec = None if p.robot.endswith(".urdf") else load_robot_spec(p.robot)
            if spec is not None and spec.base != "fixed":
                raise ValueError(f"robot '{p.robot}' has a {spec.base} base: the simulator runs fixed-base robots only "
                                 "(no ground contact, /cmd_vel or odometry yet)")
            mode = p.command_mode or (spec.command_mode if spec else "torque")
            viscous = p.viscous_friction or (spec.viscous_friction if spec else ())
            obs = []
            for o_name, o in obstacles:
                if len(o.position) != 3:
                    raise ValueError(f"obstacle.{o_name}.position must have 3 values, got {list(o.position)}")
                if len(o.size) != 3:
                    raise ValueError(f"obstacle.{o_name}.size must have 3 values, got {list(o.size)}")
                obs.append(Obstacle(o_name, o.shape, (o.position[0], o.position[1], o.position[2]),
                                    size=(o.size[0], o.size[1], o.size[2]), radius=o.radius, length=o.length))
            if len(p.gravity) != 3:
                raise ValueError(f"gravity must have 3 values, got {list(p.gravity)}")
            environment = build_environment(self.ctp, self.surfaces, spec.ee_frame if spec else "tip")
            ft_sensor = build_ft_sensor(self.ftp)
            sim = Simulation(
                urdf, dt=1.0 / p.rate_hz, gravity=(p.gravity[0], p.gravity[1], p.gravity[2]), command_mode=mode,
                environment=environment, ft_sensor=ft_sensor,
                viscous_friction=viscous, coulomb_friction=p.coulomb_friction, obstacles=obs,
                targets=[t for t, _m in self.targets],
                velocity_pd_kp=self.vp.kp, velocity_pd_kd=self.vp.kd, initial_position=p.initial_position,
                initial_velocity=p.initial_velocity,
                safety=SafetyGains(p.hold_kp, p.hold_kd, p.brake_damping),
            )
        except ValueError as exc:
            raise rosutil.ParameterError(f"node '{name}': {exc}") from exc
        try:
            sim.actuator = build_actuator(self.ap, sim.n)  # actuator.*: the current loop lags the torque
            sim.elastic = build_elastic(self.ep, sim.n)  # elastic.*: springs between motors and links
            if sim.elastic is None and spec is not None and "elastic" in spec.extra:
                sim.elastic = elastic_from_description(spec.extra["elastic"], sim.n)
            if sim.elastic is not None:
                if sim.command_mode != "torque":
                    raise ValueError(f"elastic joints need command_mode torque, not {sim.command_mode}")
                sim.reset()
            d = self.dp
            if d.link:
                if len(d.force) != 3 or len(d.point) != 3:
                    raise ValueError("disturbance.force and disturbance.point need 3 values each")
                sim.set_wrench("parameters", ExternalWrench(
                    d.link, (d.force[0], d.force[1], d.force[2]), (d.point[0], d.point[1], d.point[2]),
                    frame=d.frame, start_s=d.start_s, end_s=d.end_s))
            f = self.fp
            if f.joint or f.type != "none":
                if f.joint not in sim.joint_names:
                    raise ValueError(f"fault.joint {f.joint!r} is not one of {sim.joint_names}")
                sim.add_fault(ActuatorFault(sim.joint_names.index(f.joint), f.type, f.start_s, f.value))
            if self.cp.enabled:
                if len(self.cp.xyz) != 3 or len(self.cp.rpy) != 3:
                    raise ValueError("camera.xyz and camera.rpy need 3 values each")
                if self.cp.link:
                    sim.link_index(self.cp.link)
            for t_name, (_t, motion) in zip(self.target_names, self.targets):
                if motion.link:
                    try:
                        sim.link_index(motion.link)
                    except ValueError as exc:
                        raise ValueError(f"target.{t_name}.link: {exc}") from exc
        except ValueError as exc:
            sim.close()
            raise rosutil.ParameterError(f"node '{name}': {exc}") from exc
        return sim

    def _apply_params(self, new: SimParams) -> None:
        """Run-time change of the dynamic parameters (validated by rosutil.watch_params)."""
        with self._lock:
            self.sim.safety = SafetyGains(new.hold_kp, new.hold_kd, new.brake_damping)
            self.p = new
        self.log.info("parameters changed at run time: safe behaviour "
                      f"'{new.safe_behaviour}', lockstep timeout {new.lockstep_timeout_s:g} s")

    def close(self) -> None:
        """Release pybullet and the loop's guard condition (run_node calls it before destroying the node)."""
        self._stop.set()
        self.sim.close()
        if self._direct:
            try:
                self._signal_gc.destroy()  # type: ignore[no-untyped-call]
            except Exception:  # already destroyed with the context
                pass

    # --- callbacks (executor thread) ----------------------------------------------------------------

    def _reject(self, what: str, t_s: float) -> None:
        what = rosutil.clip_text(what)
        self.counts["rejected"] += 1
        self.last_reject = what
        if self.throttle("reject"):
            self.log.error(f"/joint_commands rejected ({self.counts['rejected']} so far): {what}; "
                                    "keeping the last valid command")
        self._diag_set("warn", f"command rejected: {what}", t_s, rejected=self.counts["rejected"])

    def parse_command(self, msg: JointState) -> np.ndarray:
        """The command vector of a /joint_commands message, in joint order.

        Raises:
            ValueError: naming what is wrong (field, size, names, non-finite values).
        """
        field = "effort" if self.mode == "torque" else "velocity"
        values = getattr(msg, field)
        names = list(msg.name)
        if len(values) == 0:
            raise ValueError(f"empty '{field}' field ({self.mode} mode)")
        if names:
            if len(names) != len(values):
                raise ValueError(f"{len(names)} names but {len(values)} {field} values")
            unknown = [nm for nm in names if nm not in self.joint_index]
            if unknown:
                raise ValueError(f"unknown joint names {unknown} (joints: {self.sim.joint_names})")
            if len(set(names)) != len(names):
                raise ValueError(f"duplicate joint names {names}")
            # A subset of the joints may be named (as `rc2 topic pub /joint_commands ... "{name: [joint1],
            # effort: [1.0]}"`): the joints it does not name keep their last valid command.
            with self._lock:
                u = self._latest.copy()
            for nm, v in zip(names, values):
                u[self.joint_index[nm]] = v
        else:
            if len(values) != self.n:
                raise ValueError(f"wrong length: {len(values)} {field} values for {self.n} joints (and no names)")
            u = np.array(values, dtype=float)
        if not np.all(np.isfinite(u)):
            raise ValueError(f"non-finite {field} values {u.tolist()}")
        return u

    def _stamp_matches(self, stamp: int) -> bool:
        """True when ``stamp`` names the current state's step (within half a step, see rc2_core.timebase)."""
        return 2 * abs(stamp - self._expected_ns) < self._step_ns

    def on_command(self, msg: JointState) -> None:
        stamp = rosutil.stamp_ns(msg.header.stamp)
        t_s = self.sim.t
        if self.p.lockstep and not self._stamp_matches(stamp):
            k, err = nearest_step(stamp, self.p.rate_hz)
            if 2 * abs(err) < self._step_ns and k < self.sim.k:
                with self._lock:
                    self.counts["stale_commands"] += 1  # a late or repeated answer to a step already taken
                return
            self.counts["mismatched_stamps"] += 1
            if self.counts["mismatched_stamps"] == 1 or self.throttle("mismatched_stamp"):
                self.log.error(
                    f"/joint_commands are stamped {stamp * 1e-9:.9f} s, the state is stamped "
                    f"{self._expected_ns * 1e-9:.9f} s: a lockstep controller copies the state's header.stamp "
                    f"({self.counts['mismatched_stamps']} such commands so far)")
            self._diag_set("warn", "commands stamped for no state", t_s,
                           mismatched_stamps=self.counts["mismatched_stamps"])
            return
        try:
            u: np.ndarray | None = self.parse_command(msg)
        except ValueError as exc:
            self._reject(str(exc), t_s)
            u = None
        with self._lock:
            if u is not None:
                self._latest = u
                self._latest_t = t_s
                self._have_command = True
            if self.p.lockstep:
                self._answered_once = True
                self._answered.set()

    def on_peer(self, topic: str, msg: JointState) -> None:
        with self._peer_cond:
            self._peer_ns[topic] = max(self._peer_ns[topic], rosutil.stamp_ns(msg.header.stamp))
            self._peer_cond.notify_all()

    def _peers_answered(self) -> bool:
        half = self._step_ns // 2
        return all(ns >= self._expected_ns - half for ns in self._peer_ns.values())

    def on_wrench(self, msg: WrenchStamped) -> None:
        f, m = msg.wrench.force, msg.wrench.torque
        force = (float(f.x), float(f.y), float(f.z))
        torque = (float(m.x), float(m.y), float(m.z))
        try:
            if not all(math.isfinite(v) for v in force + torque):
                raise ValueError(f"non-finite wrench {force + torque}")
            if not any(force + torque):
                with self._lock:
                    self.sim.set_wrench("topic", None)
                return
            w = ExternalWrench(msg.header.frame_id, force, torque=torque)
            self.sim.link_index(w.link)
        except ValueError as exc:
            exc = ValueError(rosutil.clip_text(str(exc)))
            self.counts["rejected_wrenches"] += 1
            if self.throttle("wrench"):
                self.log.error(f"sim/external_wrench rejected: {exc}")
            self._diag_set("warn", f"external wrench rejected: {exc}", self.sim.t,
                          rejected_wrenches=self.counts["rejected_wrenches"])
            return
        with self._lock:
            self.sim.set_wrench("topic", w)

    def on_reset(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        self._reset_requested = True
        resp.success = True
        resp.message = "state reset to the initial state at the next step"
        return resp

    def on_pause(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        self._paused = bool(req.data)
        resp.success = True
        resp.message = "paused" if self._paused else "running"
        return resp

    # --- publishing ---------------------------------------------------------------------------------

    def publish_contact(self) -> None:
        """ft_sensor/wrench (sensor frame) and ground_truth/contact (+ _point), stamped like the state."""
        stamp = rosutil.s_to_stamp(self.sim.t)
        if self.ft_pub is not None:
            w = WrenchStamped()
            w.header.stamp, w.header.frame_id = stamp, self.ftp.link
            ft = np.asarray(self.sim.ft_wrench(), dtype=float)
            (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z,
             w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z) = (float(v) for v in ft[:6])
            self.ft_pub.publish(w)
        if self.contact_pub is not None and self.contact_point_pub is not None:
            surface, f, m, point = contact_summary(self.sim.current_contacts())
            c = WrenchStamped()
            c.header.stamp, c.header.frame_id = stamp, surface
            c.wrench.force.x, c.wrench.force.y, c.wrench.force.z = (float(v) for v in f)
            c.wrench.torque.x, c.wrench.torque.y, c.wrench.torque.z = (float(v) for v in m)
            self.contact_pub.publish(c)
            pt = PointStamped()
            pt.header.stamp, pt.header.frame_id = stamp, "world"
            pt.point.x, pt.point.y, pt.point.z = (float(v) for v in point)
            self.contact_point_pub.publish(pt)

    def publish_state(self, effort: np.ndarray) -> None:
        if self.ft_pub is not None or self.contact_pub is not None:
            self.publish_contact()  # before the state: a controller answering it has its wrench
        if self.motor_pub is not None and self.sim.elastic is not None:
            m = JointState()  # before the state: a motor-side controller answering it has its motor state
            m.header.stamp = rosutil.s_to_stamp(self.sim.t)
            m.name = list(self.sim.joint_names)
            m.position = self.sim.elastic.theta.tolist()
            m.velocity = self.sim.elastic.theta_dot.tolist()
            m.effort = np.asarray(effort, dtype=float).tolist()
            self.motor_pub.publish(m)
        self._state_writer.publish(round(self.sim.t * 1e9), self.sim.q, self.sim.qd, effort)

    def publish_wrench(self, t_s: float, res: StepResult) -> None:
        w = self.wrench_msg
        w.header.stamp = rosutil.s_to_stamp(t_s)
        w.header.frame_id = res.wrench.link
        f, m = res.wrench.force, res.wrench.torque
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = float(f[0]), float(f[1]), float(f[2])
        w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = float(m[0]), float(m[1]), float(m[2])
        self.wrench_pub.publish(w)

    def publish_clock(self) -> None:
        self.clock_msg.clock = rosutil.s_to_stamp(self.sim.t)
        self.clock_pub.publish(self.clock_msg)

    def publish_camera(self) -> None:
        assert self.camera is not None
        cam, cp = self.camera, self.cp
        T = self.sim.camera_pose(cp.link, cp.xyz, cp.rpy)
        self.place_targets()
        rgb, depth = self.sim.render(cam, T)
        stamp = rosutil.s_to_stamp(self.sim.t)
        frame = "camera_optical"
        img = Image()
        img.header.stamp, img.header.frame_id = stamp, frame
        img.height, img.width, img.encoding = cam.height, cam.width, "rgb8"
        img.is_bigendian, img.step = 0, 3 * cam.width
        img.data = rgb.tobytes()
        info = CameraInfo()
        info.header.stamp, info.header.frame_id = stamp, frame
        info.height, info.width = cam.height, cam.width
        info.distortion_model = "plumb_bob"
        info.d = [0.0] * 5
        info.k = cam.K.reshape(-1).tolist()
        info.r = np.eye(3).reshape(-1).tolist()
        info.p = np.hstack([cam.K, np.zeros((3, 1))]).reshape(-1).tolist()
        self.info_pub.publish(info)  # first: a node that needs both never sees an image without its intrinsics
        self.image_pub.publish(img)
        if self.target_truth_pub is not None:
            self.target_truth_pub.publish(_pose_msg(np.linalg.inv(T) @ self.sim.target_bodies[0].T_world_target,
                                                    stamp, frame))
        if self.depth_pub is not None:
            d = Image()
            d.header.stamp, d.header.frame_id = stamp, frame
            d.height, d.width, d.encoding, d.is_bigendian, d.step = cam.height, cam.width, "32FC1", 0, 4 * cam.width
            d.data = depth.astype("<f4").tobytes()
            self.depth_pub.publish(d)

    def place_targets(self) -> None:
        """Put every target where its motion says for the current state (sim time, link poses)."""
        for (target, motion), bodies in zip(self.targets, self.sim.target_bodies):
            if motion.link:
                bodies.set_pose(motion.pose(target.T_world_target, self.sim.t, self.sim.link_pose(motion.link)))
            elif motion.moving:
                bodies.set_pose(motion.pose(target.T_world_target, self.sim.t))

    def update_diagnostics(self, t_s: float) -> None:
        """Refresh and republish /diagnostics about once per second of sim time (cheap otherwise)."""
        if t_s < self._next_diag_t:
            return
        self._next_diag_t = t_s + 1.0
        self.check_exclusive()
        with self._diag_lock:
            self.diag.update(t_s=f"{t_s:.6f}", steps=self.sim.k, mode=self.mode, **self.counts,
                             last_reject=self.last_reject, faults=[f"{self.sim.joint_names[f.joint]}:{f.type}"
                                                                   for f in self.sim.faults if f.active(t_s)])
            self.diag.publish(t_s)

    def _count_warning(self, counter: str, text: str, diag_message: str, t_s: float) -> None:
        """Count an event in ``counts[counter]``, log ``text`` (throttled per counter) and put it in /diagnostics."""
        self.counts[counter] += 1
        if self.throttle(counter):
            self.log.warning(f"{text} ({self.counts[counter]} so far)")
        self._diag_set("warn", diag_message, t_s, **{counter: self.counts[counter]})

    def _diag_set(self, level: str, message: str, t_s: float, **values: Any) -> None:
        """Thread-safe ``Diagnostics.set`` (callbacks run in the executor thread, the loop in the main one)."""
        with self._diag_lock:
            self.diag.set(level, message, t_s, **values)

    # --- the stepping loop (main thread) --------------------------------------------------------------

    def _running(self) -> bool:
        return self.context.ok() and not self._stop.is_set()

    def _startup_deadline(self) -> float:
        return self._t_start + self.p.startup_timeout_s if self.p.startup_timeout_s > 0 else math.inf

    def _graph_missing(self) -> list[str]:
        """What the start-up still waits for (empty when the graph is ready), for a person to read."""
        missing: list[str] = []
        topic = self.state_pub.topic_name
        subs = self.state_pub.get_subscription_count()
        if subs < self.p.expected_subscribers:
            missing.append(f"{self.p.expected_subscribers} {topic} subscribers (have {subs})")
        if self.p.expected_nodes:
            readers = {rosutil.fq_node_name(i.node_name, i.node_namespace)
                       for i in self.get_subscriptions_info_by_topic(topic)}
            absent = [n for n in self.p.expected_nodes if n not in readers]
            if absent:
                missing.append(f"a {topic} subscription of {', '.join(absent)}")
        # every subscriber the graph knows of is matched by our publisher, so that nothing sent is lost
        for pub in (self.state_pub, self.clock_pub, self.wrench_pub):
            known = self.count_subscribers(pub.topic_name)
            if pub.get_subscription_count() < known:
                missing.append(f"matching of {pub.topic_name} to its {known} subscribers")
        if self.p.lockstep and self.cmd_sub.get_publisher_count() < 1:
            missing.append(f"a {self.cmd_sub.topic_name} publisher (set lockstep:=false to free-run)")
        missing += [f"a publisher on lockstep peer topic {s.topic_name}" for s in self._peer_subs
                    if s.get_publisher_count() < 1]
        return missing

    def check_exclusive(self) -> None:
        """Stop with an error when another node publishes this simulator's state or clock topic."""
        if not self.p.exclusive:
            return
        for topic in (self.state_pub.topic_name, self.clock_pub.topic_name):
            if self.count_publishers(topic) > 1:
                others = sorted({rosutil.fq_node_name(i.node_name, i.node_namespace)
                                 for i in self.get_publishers_info_by_topic(topic)} - {self.get_fully_qualified_name()})
                raise GraphError(
                    f"another node also publishes {topic} ({', '.join(others) or 'unknown'}): two simulators in one "
                    "ROS graph would drive each other's robots; use another ROS_DOMAIN_ID or a namespace "
                    "(and clock_topic:=clock for the second simulator), or set exclusive:=false")

    def wait_for_graph(self) -> bool:
        """Block until the expected subscribers (and, in lockstep, a command publisher) are matched.

        Raises:
            GraphError: not ready within ``startup_timeout_s``; names what is missing.
        """
        deadline = self._startup_deadline()
        t0 = time.monotonic()
        next_log = t0 + 5.0
        while self._running():
            missing = self._graph_missing()
            if not missing:
                self.check_exclusive()
                self.log.info(f"graph ready ({self.state_pub.get_subscription_count()} "
                              f"{self.state_pub.topic_name} subscribers, {self.cmd_sub.get_publisher_count()} "
                              f"command publishers) after {time.monotonic() - t0:.2f} s")
                return True
            now = time.monotonic()
            if now > deadline:
                raise GraphError(f"start-up timeout ({self.p.startup_timeout_s:g} s): still waiting for "
                                   + "; ".join(missing))
            if now > next_log:
                next_log += 10.0
                self.log.info("waiting for " + "; ".join(missing))
            time.sleep(0.005)
        return False

    def _wait_answer(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` (wall) for the command answering the current state."""
        if not self._direct:
            return self._answered.wait(timeout_s)
        sub, ws = self.cmd_sub, self._wait_set
        end = time.monotonic() + timeout_s
        while True:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is not None:
                self.on_command(taken[0])
                if self._answered.is_set():
                    return True
                continue
            remaining = end - time.monotonic()
            if remaining <= 0 or not self._running():
                return self._answered.is_set()
            ws.clear_entities()
            with sub.handle, self._signal_gc.handle:
                ws.add_subscription(sub.handle)
                ws.add_guard_condition(self._signal_gc.handle)
                ws.wait(round(remaining * 1e9))

    def _republish_if_due(self, due: list[float]) -> None:
        """Publish the unanswered state again (same stamp) once ``due[0]`` has passed: a lost state or answer is
        asked for again; every participant answers a repeated stamp idempotently."""
        now = time.monotonic()
        if now >= due[0]:
            due[0] = now + self.p.republish_period_s
            self._state_writer.publish(self._expected_ns)  # the same state again
            self.counts["republished_states"] += 1

    def _wait_peers(self, deadline: float) -> bool:
        """Wait (wall deadline) until every lockstep peer has answered the current state."""
        due = [time.monotonic() + self.p.republish_period_s]
        with self._peer_cond:
            while not self._peers_answered():
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                if not self._running():
                    raise _Stopped()
                self._peer_cond.wait(min(remaining, 0.05))
                self._republish_if_due(due)
        return True

    def _no_command_publisher(self, t_s: float) -> bool:
        """Lockstep with no /joint_commands publisher left (a non-required controller died): True, said once."""
        if self.cmd_sub.get_publisher_count() > 0:
            if self._orphaned:
                self._orphaned = False
                self.log.info(f"a {self.cmd_sub.topic_name} publisher is back at t = {t_s:.4f} s: lockstep resumes")
            return False
        if not self._orphaned:
            self._orphaned = True
            self.log.error(f"no {self.cmd_sub.topic_name} publisher left at t = {t_s:.4f} s: safe behaviour "
                           f"'{self.p.safe_behaviour}' at full rate until one appears")
            self._diag_set("error", "no command publisher: safe behaviour", t_s)
        self.counts["orphaned_steps"] += 1
        return True

    def _command_for_step(self) -> tuple[np.ndarray, str | None]:
        """The command to apply this step, and the safe behaviour replacing it (or None)."""
        t_s = self.sim.t
        if self.p.lockstep:
            if self._orphaned and self._no_command_publisher(t_s):
                return self._latest, self.p.safe_behaviour
            # Start-up handshake: until the first answer arrives (a controller may wait for its
            # trajectory before answering state 0) there is no lockstep timeout, only the start-up one.
            deadline = time.monotonic() + self.p.lockstep_timeout_s
            due = [time.monotonic() + self.p.republish_period_s]
            next_log = time.monotonic() + 5.0
            while not self._wait_answer(0.05):
                if not self._running():
                    raise _Stopped()
                self._republish_if_due(due)
                now = time.monotonic()
                if not self._answered_once:
                    if now > self._startup_deadline():
                        pubs = self.cmd_sub.get_publisher_count()
                        raise GraphError(
                            f"start-up timeout ({self.p.startup_timeout_s:g} s): no {self.cmd_sub.topic_name} answered "
                            f"the state at t = {t_s:.4f} s ({pubs} publishers on that topic; a lockstep controller "
                            "answers every joint_states with a command stamped with the state's header.stamp)")
                    if now >= next_log:
                        next_log += 10.0
                        self.log.info(f"waiting for the first {self.cmd_sub.topic_name} answering t = {t_s:.4f} s")
                    deadline = now + self.p.lockstep_timeout_s
                    continue
                if self._no_command_publisher(t_s):
                    return self._latest, self.p.safe_behaviour
                if now >= deadline:
                    self._count_warning(
                        "lockstep_timeouts",
                        f"no /joint_commands for the state at t = {t_s:.4f} s within {self.p.lockstep_timeout_s} s: "
                        f"safe behaviour '{self.p.safe_behaviour}' for this step",
                        "lockstep timeout: safe behaviour", t_s)
                    with self._diag_lock:
                        self.diag.publish(t_s)  # at most once per lockstep_timeout_s of wall time
                    return self._latest, self.p.safe_behaviour
            if self._peer_ns and not self._wait_peers(deadline):
                late = [tp for tp, ns in self._peer_ns.items() if ns < self._expected_ns - self._step_ns // 2]
                self._count_warning(
                    "lockstep_timeouts",
                    f"lockstep peers {late} did not answer t = {t_s:.4f} s within {self.p.lockstep_timeout_s} s: "
                    "stepping on without them", f"lockstep peer timeout: {late}", t_s)
        with self._lock:
            u = self._latest
            stale = t_s - self._latest_t if self._have_command else t_s
        if self.p.command_timeout_s > 0 and stale > self.p.command_timeout_s + 0.5 * self.dt:
            if self.throttle("command_timeout"):
                self.log.warning(f"no valid command for {stale:.3f} s (> command_timeout_s "
                                 f"{self.p.command_timeout_s}): safe behaviour '{self.p.safe_behaviour}'")
            self._diag_set("warn", f"command timeout: {self.p.safe_behaviour}", t_s)
            return u, self.p.safe_behaviour
        return u, None

    def run(self) -> int:
        """Publish state 0, then step until shutdown (or ``max_time_s``); the exit status."""
        try:
            self._run()
        except _Stopped:
            pass
        except GraphError as exc:
            self.log.error(str(exc))
            self.exit_status = 1
        except Exception:
            if self._running():
                raise
            # SIGTERM shut the context down under a publish or a wait: that is a normal exit
        return self.exit_status

    def _run(self) -> None:
        if not self.wait_for_graph():
            return
        p = self.p
        res: StepResult | None = None
        effort = np.zeros(self.n)
        wall0 = time.monotonic()
        t_wall_origin = 0.0
        safe_active = False
        while self._running():
            t_s = self.sim.t
            if self._reset_requested:
                with self._lock:
                    self.sim.reset()
                self._reset_requested = False
            with self._lock:
                self._answered.clear()
                self._expected_ns = rosutil.stamp_ns(rosutil.s_to_stamp(t_s))
            self.publish_state(effort)
            if res is not None:
                self.publish_wrench(t_s - self.dt, res)
            if self.sim.k % self.clock_every == 0:
                self.publish_clock()
            if self.camera is not None and self.sim.k % self.camera_every == 0:
                self.publish_camera()
            self.update_diagnostics(t_s)
            if self._final_k >= 0 and self.sim.k >= self._final_k:  # the last step (rc2_core.timebase.final_step)
                self.publish_clock()
                self.log.info(f"max_time_s {p.max_time_s} reached after {self.sim.k} steps"
                              + (": idle until shut down" if p.at_max_time == "idle" else ""))
                while p.at_max_time == "idle" and self._running():
                    self._stop.wait(0.2)
                    self.publish_clock()  # for a /clock subscriber that joined late
                return
            while self._paused and self._running():
                time.sleep(0.01)
                wall0, t_wall_origin = time.monotonic(), t_s
            u, safe = self._command_for_step()
            if safe is not None:
                self.counts["safe_steps"] += 1
                safe_active = True
            elif safe_active:
                safe_active = False
                self._diag_set("ok", "commands flowing", t_s)
            with self._lock:
                res = self.sim.step(u, safe)
            effort = res.effort
            if bool(np.any(res.clamped)):
                clamped = [nm for nm, c in zip(self.sim.joint_names, res.clamped) if c]
                self._count_warning("clamped_steps",
                                    f"command beyond the URDF limits clamped at t = {t_s:.4f} s on {clamped}",
                                    "command clamped to the URDF limits", t_s)
            if not p.lockstep and p.real_time_factor > 0:
                target = wall0 + (self.sim.t - t_wall_origin) / p.real_time_factor
                delay = target - time.monotonic()
                if delay > 0:
                    time.sleep(delay)


def spin(node: Node) -> int:
    """Run the executor in a thread (callbacks, services) and the stepping loop here; the exit status."""
    assert isinstance(node, SimNode)
    try:
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
    except Exception:
        if not node.context.ok():
            return 0  # a signal arrived while the node was being built: exit cleanly
        raise

    def _spin() -> None:
        try:
            executor.spin()
        except (ExternalShutdownException, KeyboardInterrupt):
            pass
        except Exception as exc:  # keep the loop from hanging on an unexpected executor error
            node.log.error(f"executor stopped: {exc!r}")
            node._stop.set()

    thread = threading.Thread(target=_spin, name="sim-executor", daemon=True)
    thread.start()
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        # SIGINT/SIGTERM only ask the loop to stop: a KeyboardInterrupt raised inside a binding call
        # (take_message, publish) would surface as an error and a non-zero exit status.
        def _on_signal(_signum: int, _frame: Any) -> None:
            node._stop.set()

        previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return node.run()
    finally:
        node._stop.set()
        executor.shutdown(timeout_sec=1.0)
        thread.join(timeout=1.0)
        for s, h in previous.items():
            signal.signal(s, h)


def _help() -> str:
    lines = ["usage: rc2 sim [--robot NAME] [--lockstep] [--ros-args -p NAME:=VALUE ...]", "",
             "The pybullet simulator node 'sim' (see rc2_sim/nodes/sim_node.py). 'rc2 sim' free-runs at real",
             "time (real_time_factor) so that /joint_states flows without a controller; --lockstep (the node's",
             "own default, used by scenarios and 'python -m rc2_sim.nodes.sim_node') waits for a /joint_commands",
             "publisher and steps once per answered state.", "",
             "Parameters:"]
    for prefix, cls in PARAMETER_GROUPS.items():
        lines.append("")
        lines.append(f"  [{prefix.rstrip('.') or 'sim'}] {(cls.__doc__ or '').splitlines()[0]}")
        for f in dataclasses.fields(cls):
            default = list(f.default) if isinstance(f.default, tuple) else f.default
            lines.append(f"    {prefix + f.name:28s} {default!r:24s} {f.metadata.get('description', '')}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None, *, interactive: bool = False) -> int:
    """``python -m rc2_sim.nodes.sim_node [--robot NAME] [--ros-args ...]`` (lockstep by default).

    ``interactive`` is the ``rc2 sim`` command: free-running at real time unless ``--lockstep`` is
    given (or ``lockstep`` is set in the ROS arguments), so that a user sees ``/joint_states`` at the
    configured rate without a controller.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    ros_args_at = args.index("--ros-args") if "--ros-args" in args else len(args)
    head, tail = args[:ros_args_at], args[ros_args_at:]
    if "-h" in head or "--help" in head:
        sys.stdout.write(_help())
        return 0
    extra: list[str] = []
    i = 0
    while i < len(head):
        a = head[i]
        if a == "--robot" and i + 1 < len(head):
            extra += ["-p", f"robot:={head[i + 1]}"]
            i += 2
        elif a.startswith("--robot="):
            extra += ["-p", f"robot:={a.split('=', 1)[1]}"]
            i += 1
        elif a == "--lockstep":
            extra += ["-p", "lockstep:=true"]
            i += 1
        else:
            sys.stderr.write(f"rc2 sim: unknown argument {a!r} (try --help)\n")
            return 2
    if interactive and not any(x.startswith("lockstep:=") for x in extra + tail) and not any(
            x.startswith("--params-file") for x in tail):
        extra += ["-p", "lockstep:=false"]
    if extra:
        tail = (tail or ["--ros-args"]) + extra
    ros_args = ["rc2_sim", *tail]
    robot = _robot_from_args(tail)
    try:
        mobile = not robot.endswith(".urdf") and load_robot_spec(robot).base != "fixed"
    except ValueError:
        mobile = False  # the node itself reports an unknown robot
    if mobile:  # a wheeled base: the same node name and parameters, another loop (rc2_sim.nodes.mobile_sim)
        from rc2_sim.nodes import mobile_sim

        return rosutil.run_node(mobile_sim.MobileSimNode, ros_args, spin=mobile_sim.spin)
    return rosutil.run_node(SimNode, ros_args, spin=spin)


def _robot_from_args(ros_args: list[str]) -> str:
    """The ``robot`` parameter as the ROS arguments will set it (``-p robot:=X`` wins over a params file)."""
    robot = SimParams.robot if isinstance(SimParams.robot, str) else "planar_2r"
    for i, a in enumerate(ros_args):
        if a == "--params-file" and i + 1 < len(ros_args):
            try:
                import yaml

                data = yaml.safe_load(open(ros_args[i + 1]).read()) or {}
                for section in data.values():
                    value = (section or {}).get("ros__parameters", {}).get("robot")
                    if isinstance(value, str):
                        robot = value
            except (OSError, ValueError, AttributeError):
                pass
    for i, a in enumerate(ros_args):
        if a == "-p" and i + 1 < len(ros_args) and ros_args[i + 1].startswith("robot:="):
            robot = ros_args[i + 1].split(":=", 1)[1]
    return robot


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
