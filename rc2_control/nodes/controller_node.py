"""``controller`` node: answers every /joint_states with a /joint_commands from a control law.

Thin wrapper: parameters -> a law of ``rc2_control.laws.LAWS`` built on the believed model; each
state message -> reference at its stamp (set-point, interpolated trajectory, Cartesian target) ->
``law.step`` -> effort clamp -> /joint_commands with the same stamp (lockstep). Also publishes
``controller/reference`` (position/velocity = desired q, qd; effort = model feed-forward torque),
``controller/ee_pose`` for Cartesian laws and /diagnostics.

Topics in: /joint_states (STATE_QOS), /joint_trajectory (JointTrajectory, LATCHED_QOS),
/cartesian_trajectory (MultiDOFJointTrajectory, LATCHED_QOS), controller/setpoint (JointState
positions), controller/pose_setpoint (PoseStamped), /collision/detected (Bool, LATCHED_QOS),
/collision/residual (JointState, effort = r), /collision/isolated_joint (JointState, LATCHED_QOS, name =
[isolated joint], with ``accommodation_source: detector``).

Fault accommodation from the detector (``accommodation_source: detector``, laws with ``accommodate(j)``,
002 §20): the detector publishes the isolation decided at state k just before the residual of state k, and
the controller answers state k + 1 only once it holds the residual of state k (the answer to the first
state does not wait). The isolation of state k is therefore applied, deterministically, from the answer
to state k + 1: one step of latency, whatever the wall timing. This mode needs a collision_detector (with
``torque_source: commanded``, the only one that sees actuator faults) in the graph: without residuals the
controller answers only the first state.

References:
    002 sections 10-15 (laws), docs/architecture.md (lockstep, bad input).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from rc2_control import gains as gainlib
from rc2_control import orientation as ori
from rc2_control.believed import BelievedModelParams, believed_model
from rc2_control.laws import LAWS, Law, Reference, clamp, make_law
from rc2_control.laws.learning import TrialSchedule
from rc2_control.trajectory import (
    Trajectory,
    TrajectoryError,
    circle_reference,
    order_joints,
    per_joint_tolerance,
    violated,
)
from rc2_core import rosutil
from rc2_core.directloop import JointStateWriter, direct_spin
from rc2_core.params import param
from rc2_core.robots import load_robot_spec

REACTIONS = ("none", "hold", "float", "reflex")
ACCOMMODATION_SOURCES = ("time", "detector")
RESET_WAIT_S = 5.0  # [s, wall] longest wait for the trial reset service to be discovered
#: [s, wall] before its first wrench, a wrench law waits this long for a publisher of ft_sensor/wrench to be
#: discovered (the lockstep simulator asks for an unanswered state again every 0.1 s)
WRENCH_DISCOVERY_S = 2.0


@dataclass(frozen=True)
class ControllerParams:
    """Top-level parameters of the controller node (gains: ``gains.*``, model: ``model.*``, ``setpoint.*``)."""

    robot: str = param("planar_2r", "robot name in config/robots (or a .urdf path)")
    law: str = param("gravity_compensation", "control law name (rc2_control.laws.LAWS)")
    wait_for_trajectory: bool = param(False, "answer no state until a reference (trajectory or set-point) has "
                                      "arrived, then answer the waiting state at once (deterministic runs)")
    reaction: str = param("none", "reaction when /collision/detected becomes true", choices=REACTIONS)
    accommodation_source: str = param("time", "fault accommodation (laws with accommodate(j)): time = the law's "
                                      "gains (faulty_joint, isolation_time_s); detector = accommodate the joint "
                                      "/collision/isolated_joint names, from the next state (one step)",
                                      choices=ACCOMMODATION_SOURCES)
    path_tolerance: tuple[float, ...] = param((), "max |q - q_ref| while tracking, per joint [rad] (() or 0 = none)",
                                              low=0.0)
    goal_tolerance: tuple[float, ...] = param((), "max |q - q_goal| at goal time, per joint [rad] (() = none)",
                                              low=0.0)
    goal_time_tolerance_s: float = param(1.0, "time after the trajectory end to meet goal_tolerance [s]", low=0.0)
    clamp_effort: bool = param(True, "clamp torques to the URDF effort limits")
    hold_kp: tuple[float, ...] = param((100.0,), "Kp of the hold/abort PD + gravity law [N m/rad]", low=0.0)
    hold_kd: tuple[float, ...] = param((20.0,), "Kd of the hold/abort PD + gravity law [N m s/rad]", low=0.0)
    reflex_gain: float = param(1.0, "reflex reaction: gain on the residual, tau = g + k_r r - Kd qd", low=0.0)
    publish_reference: bool = param(True, "publish controller/reference every step")
    default_gains: str = param("derived", "gains.* the scenario does not give: 'derived' from the believed model "
                               "(Kp_i = ω² M̂_ii(q0), Kd_i = 2ζω M̂_ii(q0) in torque units; ω², 2ζω in "
                               "acceleration units; Kp_x = ω² Λ̂_ii(q0) Cartesian; K = ω kinematic; "
                               "rc2_control.gains.derive_gains) or 'uniform' (the law's dataclass defaults)",
                               choices=gainlib.DEFAULT_GAIN_MODES)
    gains_bandwidth: float = param(gainlib.DEFAULT_BANDWIDTH, "closed-loop bandwidth ω of derived gains [rad/s], "
                                   "capped at 0.1 × control_rate_hz", low=1e-6)
    gains_damping: float = param(gainlib.DEFAULT_ZETA, "damping ratio ζ of derived gains", low=1e-6)
    control_rate_hz: float = param(1000.0, "sampling rate the gains are derived for and checked at [Hz] (the "
                                   "launcher sets the simulator's rate_hz); gains whose sampled loop, linearised "
                                   "at q0 for the believed inertia, diverges at this rate are refused", low=1e-3)
    gains_q0: tuple[float, ...] = param((), "configuration where derived gains are evaluated and the stability "
                                        "check linearises [rad] (() = the first measured state; the launcher "
                                        "sets the simulator's initial_position)")


ModelParams = BelievedModelParams  # the model the controller believes (``model.*``)


@dataclass(frozen=True)
class SetpointParams:
    """Initial set-points (``setpoint.*``): empty = hold the first measured position."""

    position: tuple[float, ...] = param((), "joint set-point [rad] (() = first measured position)")
    pose: tuple[float, ...] = param((), "end-effector position set-point xyz in world [m] (() = first measured)")
    orientation: tuple[float, ...] = param((), "end-effector orientation set-point, quaternion x, y, z, w in world "
                                           "(6-D laws pose_*; () = hold the first measured orientation)")


@dataclass(frozen=True)
class CircleParams:
    """Scripted Cartesian circle for Cartesian laws (``circle.*``): radius 0 = none."""

    center: tuple[float, ...] = param((), "circle centre xyz in world [m] (() = none)")
    radius: float = param(0.0, "circle radius [m] (0 = no circle)", low=0.0)
    period_s: float = param(2.0, "time of one turn [s]", low=1e-3)
    axes: str = param("xz", "plane of the circle: two world axes (xz = the planar arms' plane)")
    start_s: float = param(0.0, "sim time the circle starts [s] (before: its first point is the set-point)",
                           low=0.0)


@dataclass(frozen=True)
class TrialParams:
    """Repeated trials of a joint trajectory (``trials.*``, 002 §13.5): period 0 = one continuous run."""

    period_s: float = param(0.0, "trial duration T [s]: at the state T after a trial's first state the "
                            "controller calls reset_service, calls the law's end_trial (the learning update) "
                            "and restarts the trajectory at the next state (0 = no trials)", low=0.0)
    reset_service: str = param("sim/reset", "std_srvs/Trigger service that puts the robot back at its initial "
                               "state (the state is answered only once it has replied: deterministic in lockstep)")


#: parameter groups of the node: prefix -> dataclass; ``gains.`` depends on the law (see all_param_classes)
PARAMETER_GROUPS: dict[str, type[Any]] = {
    "": ControllerParams, "model.": ModelParams, "setpoint.": SetpointParams, "circle.": CircleParams,
    "trials.": TrialParams,
}


class ControllerNode(Node):
    """The controller node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("controller", **kwargs)
        self.p: ControllerParams = rosutil.declare_params(self, ControllerParams)
        self.mp: ModelParams = rosutil.declare_params(self, ModelParams, "model.")
        self.sp: SetpointParams = rosutil.declare_params(self, SetpointParams, "setpoint.", dynamic=True)
        self.cp: CircleParams = rosutil.declare_params(self, CircleParams, "circle.")
        self.tp: TrialParams = rosutil.declare_params(self, TrialParams, "trials.")
        if self.p.law not in LAWS:
            raise rosutil.ParameterError(
                f"node '{self.get_name()}': parameter 'law' = {self.p.law!r} is not one of {sorted(LAWS)}")
        law_cls = LAWS[self.p.law]
        # which gains the scenario gives: the others are filled by default_gains (derived from the model)
        self.gains_given = sorted(k[len("gains."):] for k in self._parameter_overrides if k.startswith("gains."))
        note = (" (not given: default_gains = derived fills it from the believed inertia at the first state, "
                "rc2_control.gains.derive_gains)")
        self.gains = rosutil.declare_params(self, law_cls.Gains, "gains.", dynamic=True,
                                            notes={k: note for k in ("kp", "kd", "ki", "kd_null")})
        self.dt = 1.0 / self.p.control_rate_hz
        self._gains_resolved = False
        try:
            spec = load_robot_spec(self.p.robot) if not self.p.robot.endswith(".urdf") else None
            self.model = believed_model(self.p.robot, self.mp)
            self.law: Law = make_law(self.p.law, self.model, self.gains)  # (names wrong-length gains)
            if self.p.gains_q0:
                self.gains = self._resolve_gains(np.asarray(self.p.gains_q0, dtype=float))
                self.law = make_law(self.p.law, self.model, self.gains)
            self.n = self.model.nv
            fv = self.mp.viscous_friction or (spec.viscous_friction if spec else ())
            friction = np.zeros(self.n) if not fv else np.asarray(fv if len(fv) == self.n else fv * self.n, float)
            if friction.shape != (self.n,):
                raise ValueError(f"model.viscous_friction: expected {self.n} values, got {len(fv)}")
            self.law.set_friction(friction)
            self.law_friction = friction
            self.path_tol = per_joint_tolerance(self.p.path_tolerance, self.n, "path_tolerance")
            self.goal_tol = per_joint_tolerance(self.p.goal_tolerance, self.n, "goal_tolerance")
            hold_gains = LAWS["pd_gravity"].Gains(kp=self.p.hold_kp, kd=self.p.hold_kd)
            self.hold_law = make_law("pd_gravity", self.model, hold_gains)
            self.float_law = make_law("gravity_compensation", self.model)
            self.reflex_law = make_law("reflex", self.model,
                                       LAWS["reflex"].Gains(k_r=(self.p.reflex_gain,), kd=self.p.hold_kd))
            for extra in (self.hold_law, self.float_law, self.reflex_law):
                extra.set_friction(friction)
            if self.sp.position and len(self.sp.position) != self.n:
                raise ValueError(f"setpoint.position: expected {self.n} values, got {len(self.sp.position)}")
            if self.sp.pose and len(self.sp.pose) != 3:
                raise ValueError(f"setpoint.pose: expected 3 values (x, y, z), got {len(self.sp.pose)}")
            self.sp_rot = setpoint_rotation(self.sp.orientation)
            check_trial_period(self.tp, self.gains)
            self.circle_center: np.ndarray | None = None
            if self.cp.radius > 0:
                if len(self.cp.center) != 3:
                    raise ValueError(f"circle.center: expected 3 values (x, y, z), got {len(self.cp.center)}")
                if not self.law.cartesian:
                    raise ValueError(f"circle.radius > 0 needs a Cartesian law, not {self.p.law}")
                self.circle_center = np.asarray(self.cp.center, dtype=float)
                circle_reference(0.0, self.circle_center, self.cp.radius, self.cp.period_s, self.cp.axes,
                                 np.zeros(3), np.zeros(3), np.zeros(3))  # validates axes
        except (ValueError, TypeError) as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc

        self.from_detector = self.p.accommodation_source == "detector"
        if self.from_detector and not callable(getattr(self.law, "accommodate", None)):
            raise rosutil.ParameterError(f"node '{self.get_name()}': accommodation_source = detector needs a law "
                                         f"with accommodate(joint) (kinematic_fault_tolerant, torque_fault_tolerant), "
                                         f"not {self.p.law}")
        self.joint_names = list(self.model.joint_names)
        self.effort_limit = np.asarray(self.model.effort_limit, dtype=float)
        self.velocity_limit = np.asarray(self.model.velocity_limit, dtype=float)
        self.mode = self.law.command_mode
        self.ref = Reference(self.n)
        if self.law.cartesian:
            self.ref.x = np.zeros(3)
        self.active_law: Law = self.law
        self.state = "waiting"  # waiting | running | holding | aborted | reacting
        self.initialised = False
        self.traj: Trajectory | None = None
        self.traj_pending: tuple[str, Any] | None = None
        self._unanswered: JointState | None = None  # the state left unanswered until a reference arrives
        self._got_reference = False  # a set-point or pose set-point has arrived (a trajectory is self.traj)
        self._answered_ns = -1  # stamp of the last state answered: a repeated state gets the same answer again
        self.cart_traj: Trajectory | None = None
        self.cart_rot: OrientationTrajectory | None = None
        self.collision = False
        self.residual = np.zeros(self.n)
        self._residual_ns = -1  # stamp of the last residual heard
        self._isolated: tuple[int, int] | None = None  # (joint, stamp) the detector isolated, not yet accommodated
        self.accommodated: list[int] = []
        self.index: list[int] | None = None
        self._index_names: tuple[str, ...] = ()
        self.q = np.zeros(self.n)
        self.qd = np.zeros(self.n)
        self.u = np.zeros(self.n)
        self.n_clamped_steps = 0
        self.n_rejected = 0
        self.n_answered = 0
        self.throttle = rosutil.Throttle(2.0)

        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.diag = rosutil.Diagnostics(self, hardware_id=self.model.name)
        self.diag.update(law=self.p.law, command_mode=self.mode, reaction=self.p.reaction)
        # commands are a recorded stream too: transient-local, so that a recorder whose subscription this
        # publisher matched a little late still gets the first ones (the simulator's reader is volatile)
        self.cmd_pub = self.create_publisher(JointState, "joint_commands", rosutil.RECORDED_STREAM_QOS)
        # derived streams a bag must hold from their first sample (a recorder may discover them late)
        self.ref_pub = self.create_publisher(JointState, "controller/reference", rosutil.RECORDED_STREAM_QOS)
        self.pose_pub = self.create_publisher(PoseStamped, "controller/ee_pose", rosutil.RECORDED_STREAM_QOS)
        self.estimate_pub = None
        self.estimate_msg = Float64MultiArray()
        if self.law.estimate_vector().size:
            self.estimate_pub = self.create_publisher(Float64MultiArray, "controller/estimate",
                                                     rosutil.RECORDED_STREAM_QOS)  # a bag holds it from the start
        if self.from_detector:
            # created before joint_states and collision/residual: the per-step loop drains the subscriptions
            # in creation order, so an isolation is taken before the residual published after it
            self.diag.update(accommodation_source="detector", accommodated_joint="", accommodation_time_s="")
            self.create_subscription(JointState, "collision/isolated_joint", self.on_isolated_joint,
                                     rosutil.LATCHED_QOS)
        self.create_subscription(JointState, "joint_states", self.on_state, rosutil.STATE_QOS)
        self.create_subscription(JointTrajectory, "joint_trajectory", self.on_trajectory, rosutil.LATCHED_QOS)
        self.create_subscription(MultiDOFJointTrajectory, "cartesian_trajectory", self.on_cartesian_trajectory,
                                 rosutil.LATCHED_QOS)
        self.create_subscription(JointState, "controller/setpoint", self.on_setpoint, 10)
        self.create_subscription(PoseStamped, "controller/pose_setpoint", self.on_pose_setpoint, 10)
        self.create_subscription(Bool, "collision/detected", self.on_collision, rosutil.LATCHED_QOS)
        self.create_subscription(JointState, "collision/residual", self.on_residual, rosutil.STATE_QOS)
        # force/torque sensing for the interaction laws: each state is answered with the wrench of its own
        # stamp (the simulator publishes it just before the state; whichever arrives second answers). Its
        # readers (rosutil.subscribe_stream) get a wrench published before they matched; until the first
        # wrench, a state waits for it while a publisher of ft_sensor/wrench exists or has not been seen for
        # WRENCH_DISCOVERY_S (a simulator without a sensor).
        self.uses_wrench = bool(getattr(self.law, "uses_wrench", False))
        self._wrench = np.zeros(6)
        self._wrench_ns = -1
        self._wrench_search_since: float | None = None  # wall time of the first state met without any wrench
        self._wrench_missing = False  # no publisher within WRENCH_DISCOVERY_S: states answered with a zero wrench
        self._wrench_subs: list[Any] = []
        if self.uses_wrench:
            self._wrench_subs = rosutil.subscribe_stream(self, WrenchStamped, "ft_sensor/wrench", self.on_wrench)
        # motor-side laws (elastic joints): each state is answered with the motor state of its own stamp
        self.motor_side = bool(getattr(self.law, "motor_side", False))
        self._motor_ns = -1
        self._theta = np.zeros(self.n)
        self._theta_dot = np.zeros(self.n)
        if self.motor_side:
            # as for the wrench: a motor state published before this node matched still arrives (state k waits
            # for motor state k, and only the joint state is asked for again)
            rosutil.subscribe_stream(self, JointState, "motor_states", self.on_motor_state)
        # preallocated messages (the per-step path allocates as little as it can)
        self.cmd = JointState()
        self.cmd.name = self.joint_names
        # repeated trials (002 §13.5): the robot is restarted through reset_service between trials
        self.trials = TrialSchedule(self.tp.period_s) if self.tp.period_s > 0 else None
        self._reset_pending = False
        self.reset_client = self.create_client(Trigger, self.tp.reset_service) if self.trials else None
        self._reset_deadline = 0.0
        self._reset_t = 0.0
        self._retry_timer: Any = None
        if self.trials is not None:  # a steady timer: sim time stands still while a state is unanswered
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self._retry_timer = self.create_timer(0.01, self._retry_reset, clock=steady)
            self._retry_timer.cancel()
        # both per-step streams are published from serialised templates (rc2_core.directloop)
        n = self.n
        self._cmd_writer = JointStateWriter(self.cmd_pub, self.joint_names,
                                            (0, 0, n) if self.mode == "torque" else (0, n, 0))
        self._ref_writer = JointStateWriter(self.ref_pub, self.joint_names, (n, n, n))
        rosutil.watch_params(self, law_cls.Gains, "gains.", lambda: self.gains, self._apply_gains)
        rosutil.watch_params(self, SetpointParams, "setpoint.", lambda: self.sp, self._apply_setpoint)
        self.log.info(
            f"controller: robot {self.model.name}, law {self.p.law} ({self.mode}), reaction {self.p.reaction}")

    # ------------------------------------------------------------------ gains
    def _resolve_gains(self, q0: np.ndarray) -> Any:
        """Gains at q0: given fields kept, the others derived (default_gains), refused if unstable at dt."""
        if q0.shape != (self.model.nv,):
            raise ValueError(f"gains_q0: expected {self.model.nv} values, got {q0.size}")
        gains, message = gainlib.resolve_gains(
            self.p.law, self.model, self.gains, self.gains_given, q0, self.dt, self.p.default_gains,
            self.p.gains_bandwidth, self.p.gains_damping)
        self._gains_resolved = True
        self.get_logger().info(message)  # type: ignore[no-untyped-call]
        return gains

    def _resolve_gains_at_first_state(self) -> None:
        """Without gains_q0 the gains are derived (and checked) at the first measured state."""
        try:
            gains = self._resolve_gains(self.q.copy())
        except ValueError as exc:
            self.diag.set("error", f"gains refused: {exc}")
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        if gains != self.gains:
            law = make_law(self.p.law, self.model, gains)
            law.set_friction(self.law_friction)
            self.law = self.active_law = law
            self.gains = gains
            self.diag.update(law=self.p.law)

    # ------------------------------------------------------------------ run-time parameter changes
    def _apply_gains(self, gains: Any) -> None:
        """New gains: the law is rebuilt with them (ValueError refuses them; the running law is kept)."""
        law = make_law(self.p.law, self.model, gains)
        gainlib.refuse_unstable_gains(self.p.law, self.model, gains, self.q if self.initialised else
                                      np.asarray(self.p.gains_q0 or np.zeros(self.n), dtype=float), self.dt)
        law.set_friction(self.law_friction)
        was_active = self.active_law is self.law
        self.law, self.gains = law, gains
        if was_active:
            self.active_law = law
        self.log.info(f"gains changed at run time: {gains}")

    def _apply_setpoint(self, sp: SetpointParams) -> None:
        if sp.position and len(sp.position) != self.n:
            raise ValueError(f"position: expected {self.n} values, got {len(sp.position)}")
        if sp.pose and len(sp.pose) != 3:
            raise ValueError(f"pose: expected 3 values (x, y, z), got {len(sp.pose)}")
        rot = setpoint_rotation(sp.orientation)
        changed_rot = sp.orientation != self.sp.orientation
        self.sp = sp
        self.sp_rot = rot
        if changed_rot and rot is not None and self.ref.x is not None and self.p.law.startswith("pose_"):
            self.cart_traj = None
            self.cart_rot = None
            self._set_rotation(rot)
            self._got_reference = True
        if sp.position:
            self.traj = None
            self.ref.set_joint(np.asarray(sp.position, dtype=float))
            self._got_reference = True
        if sp.pose and self.ref.x is not None:
            self.cart_traj = None
            self.cart_rot = None
            self.ref.x[:] = sp.pose
            self._got_reference = True
        self._answer_unanswered()

    # ------------------------------------------------------------------ helpers
    def reject(self, key: str, text: str, t_s: float = 0.0) -> None:
        """Throttled error log + diagnostics entry for a rejected message (the node carries on)."""
        self.n_rejected += 1
        rosutil.report_rejection(self.log, self.throttle, self.diag, key, text, self.n_rejected, t_s)

    def _map_state(self, msg: JointState) -> bool:
        names = tuple(msg.name)
        if names != self._index_names:
            try:
                self.index = order_joints(names, self.joint_names) if names else None
            except TrajectoryError as exc:
                self.index = None
                self._index_names = ()
                self.reject("state_names", f"/joint_states: {exc}")
                return False
            if not names and len(msg.position) != self.n:
                return False
            self._index_names = names
        idx = self.index
        pos, vel = msg.position, msg.velocity
        if len(pos) != self.n or len(vel) != self.n:
            self.reject("state_size", f"/joint_states: expected {self.n} positions and velocities, "
                        f"got {len(pos)} and {len(vel)}")
            return False
        if idx is None:
            self.q[:] = pos
            self.qd[:] = vel
        else:
            for i, k in enumerate(idx):
                self.q[i] = pos[k]
                self.qd[i] = vel[k]
        if not (np.isfinite(self.q).all() and np.isfinite(self.qd).all()):
            self.reject("state_nan", "/joint_states: NaN or inf in position/velocity")
            return False
        return True

    def _set_rotation(self, rot: np.ndarray | None) -> None:
        """Desired orientation of the 6-D laws (None = hold the first orientation), at rest."""
        self.ref.rot = None if rot is None else rot.copy()
        self.ref.w = np.zeros(3)
        self.ref.wd = np.zeros(3)

    def _initialise(self, t: float) -> None:
        if not self._gains_resolved:
            self._resolve_gains_at_first_state()
        if not self._got_reference:  # a set-point that came before the first state is kept
            q0 = np.asarray(self.sp.position, dtype=float) if self.sp.position else self.q.copy()
            self.ref.set_joint(q0)
            if self.ref.x is not None:
                self.ref.x[:] = self.sp.pose if self.sp.pose else self.model.fk(self.q)[:3, 3]
                if self.sp_rot is not None:
                    self._set_rotation(self.sp_rot)
        self.initialised = True
        self.state = "running"
        self.diag.set("ok", "running", t)

    def _switch(self, law: Law, state: str, t: float, why: str) -> None:
        if self.active_law is not law:
            law.reset()
        self.active_law = law
        self.state = state
        self.diag.set("warn" if state != "running" else "ok", why, t)
        self.log.warning(f"t = {t:.3f} s: {why}")

    def _hold_here(self, t: float, why: str, state: str = "aborted") -> None:
        self.traj = None
        self.cart_traj = None
        self.cart_rot = None
        self.circle_center = None
        self.ref.set_joint(self.q)
        self.ref.tau_ff = None
        if self.ref.x is not None:
            T = self.model.fk(self.q)
            self.ref.x[:] = T[:3, 3]
            self.ref.xd.fill(0.0)
            self.ref.xdd.fill(0.0)
            if self.ref.rot is not None:
                self._set_rotation(T[:3, :3])
        if self.mode == "velocity":
            self.active_law = self.law
            self.state = state
            self.diag.set("warn", why, t)
            self.log.warning(f"t = {t:.3f} s: {why}")
            return
        self._switch(self.hold_law, state, t, why)

    # ------------------------------------------------------------------ callbacks
    def on_state(self, msg: JointState) -> None:
        ns = rosutil.stamp_ns(msg.header.stamp)
        if ns == self._answered_ns:
            # the simulator asked again (its state or our answer was lost in a discovery race): the same
            # answer again, the law is not stepped twice (no integrator integrates one state twice)
            self._cmd_writer.publish(ns)
            return
        t = ns * 1e-9
        if not self._map_state(msg):
            return
        if not self.initialised:
            self._initialise(t)
        if self.traj_pending is not None:
            kind, tmsg = self.traj_pending
            self.traj_pending = None
            self._start_trajectory(kind, tmsg, t)
        if self.uses_wrench and self._wrench_ns < ns and self._wrench_expected():
            self._unanswered = msg  # its wrench is still on its way: on_wrench answers
            return
        if self.motor_side and self._motor_ns < ns:
            self._unanswered = msg  # its motor state is still on its way: on_motor_state answers
            return
        if self.from_detector and 0 <= self._answered_ns and self._residual_ns < self._answered_ns:
            self._unanswered = msg  # the detector's verdict on the previous state is on its way: on_residual answers
            return
        if self.from_detector and self._isolated is not None and self._isolated[1] < ns:
            self._accommodate(self._isolated[0], t)
        if (self.p.wait_for_trajectory and self.traj is None and self.cart_traj is None and not self._got_reference
                and self.state == "running"):
            self._unanswered = msg  # answered as soon as a trajectory arrives (on_trajectory)
            return
        if self.trials is not None and self.traj is not None and self.state == "running":
            if self._reset_pending:
                self._unanswered = msg  # a repeated state while the reset is on its way: answered with it
                return
            if self.trials.start_ns < 0:
                self.trials.start(ns)
                self.traj.start_time = t  # every trial runs the same trajectory from its own start
            elif self.trials.ended(ns):
                self._end_trial(msg, t)
                return
        self._unanswered = None
        self._update_reference(t)
        if not self.ref.is_finite():
            self.reject("reference_nan", "reference became non-finite; holding the current position", t)
            self._hold_here(t, "non-finite reference: holding")
        if self.trials is not None and self.trials.start_ns >= 0:
            self.trials.add(self.ref.q - self.q)
        if self.n_answered % 100 == 0:
            status = self.active_law.status()
            if status:
                self.diag.update(**status)
        self.diag.tick(t)
        if self.motor_side and self.active_law is self.law:
            self.law.set_motor_state(self._theta, self._theta_dot)  # type: ignore[attr-defined]
        try:
            u = self.active_law.step(t, self.q, self.qd, self.ref)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
            self.reject("law", f"law {self.active_law.name} failed: {exc}", t)
            u = self.hold_law.step(t, self.q, self.qd, self.ref) if self.mode == "torque" else np.zeros(self.n)
        if not np.isfinite(u).all():
            self.reject("law_nan", f"law {self.active_law.name} produced a non-finite command; sending hold", t)
            self.ref.set_joint(self.q)
            u = self.hold_law.step(t, self.q, self.qd, self.ref) if self.mode == "torque" else np.zeros(self.n)
        limit = self.effort_limit if self.mode == "torque" else self.velocity_limit
        if self.p.clamp_effort:
            _, n_clamped = clamp(u, limit, out=self.u)
            if n_clamped:
                self.n_clamped_steps += 1
                self.diag.update(clamped_steps=self.n_clamped_steps)
                if self.n_clamped_steps == 1 or self.throttle("clamp"):
                    self.diag.set("warn", "command clamped to limits", t)
        else:
            self.u[:] = u
        self.cmd.header.stamp = msg.header.stamp
        if self.mode == "torque":
            self._cmd_writer.publish(ns, effort=self.u)
        else:
            self._cmd_writer.publish(ns, velocity=self.u)
        self._answered_ns = ns
        self.n_answered += 1
        if self.p.publish_reference:
            self._ref_writer.publish(ns, self.ref.q, self.ref.qd, self.active_law.feedforward)
        if self.law.cartesian:
            self._publish_pose(msg)
        if self.estimate_pub is not None:
            est = self.estimate_msg
            est.data = self.law.estimate_vector().tolist()
            self.estimate_pub.publish(est)

    def _end_trial(self, msg: JointState, t: float) -> None:
        """The state ``msg`` ends a trial: restart the robot, then answer it (see :meth:`_on_reset_done`)."""
        self._reset_pending = True
        self._unanswered = msg
        self._reset_deadline = time.monotonic() + RESET_WAIT_S
        self._reset_t = t
        self._request_reset(t)

    def _retry_reset(self) -> None:
        self._retry_timer.cancel()
        self._request_reset(self._reset_t)

    def _request_reset(self, t: float) -> None:
        """Call the reset service once it is discovered (a request sent before would be lost), waiting up to
        RESET_WAIT_S of wall time (a steady timer: sim time stands still while the state is unanswered)."""
        assert self.trials is not None and self.reset_client is not None
        if self.reset_client.service_is_ready():
            future = self.reset_client.call_async(Trigger.Request())
            future.add_done_callback(lambda f: self._on_reset_done(f, t))  # type: ignore[no-untyped-call]
        elif time.monotonic() > self._reset_deadline:
            self._on_reset_done(None, t)
        else:
            self._retry_timer.reset()

    def _finish_trial(self, t: float) -> None:
        assert self.trials is not None
        trial = self.trials.trial
        rms = self.trials.finish()
        end_trial = getattr(self.law, "end_trial", None)
        if callable(end_trial):
            end_trial()
        self.diag.update(trial=self.trials.trial, last_trial_rms_error=rms)
        self.log.info(f"t = {t:.3f} s: trial {trial} ended, RMS tracking error {rms:.6g} rad")

    def _on_reset_done(self, future: Any, t: float) -> None:
        """The robot is back at its initial state from the next state on: the waiting state gets the last
        command again (the step it drives is undone by the reset) and the next state starts a trial."""
        try:
            if future is None:
                raise RuntimeError(f"service {self.tp.reset_service} not available within {RESET_WAIT_S:g} s")
            resp = future.result()
            ok, why = bool(resp.success), str(resp.message)
        except Exception as exc:  # the service went away
            ok, why = False, str(exc)
        if not ok:
            self.reject("trial_reset", f"reset at the end of a trial failed ({why}): the next trial starts where "
                        "this one ended", t)
        self._finish_trial(t)
        self._reset_pending = False
        msg, self._unanswered = self._unanswered, None
        if msg is None:
            return
        self.cmd.header.stamp = msg.header.stamp
        self._cmd_writer.publish(rosutil.stamp_ns(msg.header.stamp))  # the last command again, with this stamp
        self._answered_ns = rosutil.stamp_ns(msg.header.stamp)

    def _publish_pose(self, msg: JointState) -> None:
        T = self.model.fk(self.q)
        pose = PoseStamped()
        pose.header.stamp = msg.header.stamp
        pose.header.frame_id = "world"
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in T[:3, 3])
        qw, qx, qy, qz = _rot_to_quat(T[:3, :3])
        pose.pose.orientation.w, pose.pose.orientation.x = qw, qx
        pose.pose.orientation.y, pose.pose.orientation.z = qy, qz
        self.pose_pub.publish(pose)

    def _update_reference(self, t: float) -> None:
        ref = self.ref
        if self.state == "running" and self.traj is not None:
            self.traj.sample(t, ref.q, ref.qd, ref.qdd)
            j = violated(ref.q - self.q, self.path_tol)
            if j >= 0 and t <= self.traj.end_time:
                self._hold_here(t, f"path tolerance violated on {self.joint_names[j]}: "
                                f"|e| = {abs(ref.q[j] - self.q[j]):.4g} > {self.path_tol[j]:.4g}; holding")
                return
            if t > self.traj.end_time + self.p.goal_time_tolerance_s and np.isfinite(self.goal_tol).any():
                j = violated(self.traj.final_position - self.q, self.goal_tol)
                if j >= 0:
                    self._hold_here(t, f"goal tolerance violated on {self.joint_names[j]}: |e| = "
                                    f"{abs(self.traj.final_position[j] - self.q[j]):.4g} > {self.goal_tol[j]:.4g}")
                    return
        if self.state == "running" and self.cart_traj is not None and ref.x is not None:
            self.cart_traj.sample(t, ref.x, ref.xd, ref.xdd)
            if self.cart_rot is not None:
                ref.rot, ref.w, ref.wd = self.cart_rot.sample(t)
        elif self.state == "running" and self.circle_center is not None and ref.x is not None:
            cp = self.cp
            circle_reference(max(t - cp.start_s, 0.0), self.circle_center, cp.radius, cp.period_s, cp.axes,
                             ref.x, ref.xd, ref.xdd)
            if t < cp.start_s:
                ref.xd.fill(0.0)
                ref.xdd.fill(0.0)
        if self.state == "reacting":
            ref.residual[:] = self.residual

    def _start_trajectory(self, kind: str, msg: Any, t: float) -> None:
        try:
            if kind == "joint":
                self.traj = joint_trajectory_from_msg(msg, self.joint_names, t, self.q, self.qd)
                self.diag.update(trajectory_points=len(msg.points), trajectory_kind=self.traj.kind)
            else:
                if self.ref.x is None:
                    raise TrajectoryError(f"law {self.p.law} is not Cartesian; /cartesian_trajectory ignored")
                T0 = self.model.fk(self.q)
                J0 = self.model.jacobian(self.q)
                self.cart_traj = cartesian_trajectory_from_msg(msg, t, T0[:3, 3], J0[:3] @ self.qd)
                # orientation: followed by the 6-D laws (pose_*) when the points carry one
                self.cart_rot = (orientation_trajectory_from_msg(msg, t, T0[:3, :3], J0[3:] @ self.qd)
                                 if self.p.law.startswith("pose_") else None)
                self.circle_center = None
        except TrajectoryError as exc:
            self.reject("trajectory", f"{kind} trajectory rejected: {exc}", t)
            return
        if self.state in ("aborted", "holding"):
            self.active_law = self.law
            self.law.reset()
        if self.state != "reacting":
            self.state = "running"
        self.diag.set("ok", f"following a {kind} trajectory", t)

    def on_trajectory(self, msg: JointTrajectory) -> None:
        self.traj_pending = ("joint", msg)
        self._answer_unanswered()

    def on_cartesian_trajectory(self, msg: MultiDOFJointTrajectory) -> None:
        self.traj_pending = ("cartesian", msg)
        self._answer_unanswered()

    def _answer_unanswered(self) -> None:
        """With wait_for_trajectory the simulator is waiting for the answer to the last state: give it now."""
        msg, self._unanswered = self._unanswered, None
        if msg is not None:
            self.on_state(msg)

    def on_setpoint(self, msg: JointState) -> None:
        try:
            idx = order_joints(list(msg.name), self.joint_names) if msg.name else list(range(self.n))
            pos = np.asarray(msg.position, dtype=float)
            if pos.shape != (self.n,) or not np.isfinite(pos).all():
                raise TrajectoryError(f"expected {self.n} finite positions, got {list(msg.position)}")
        except TrajectoryError as exc:
            self.reject("setpoint", f"controller/setpoint rejected: {exc}")
            return
        self.traj = None
        self.ref.set_joint(pos[idx])
        self._got_reference = True
        if self.state in ("aborted", "holding"):
            self.active_law = self.law
            self.state = "running"
        self._answer_unanswered()  # a controller waiting for a reference takes a set-point as one

    def on_pose_setpoint(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        x = np.array([p.x, p.y, p.z])
        if self.ref.x is None or not np.isfinite(x).all():
            self.reject("pose_setpoint", "controller/pose_setpoint rejected: "
                        + ("non-finite position" if self.ref.x is not None else f"law {self.p.law} is not Cartesian"))
            return
        o = msg.pose.orientation
        quat = np.array([o.x, o.y, o.z, o.w])
        norm = float(np.linalg.norm(quat)) if np.isfinite(quat).all() else math.nan
        if not (norm > 1e-6):
            self.reject("pose_setpoint", f"controller/pose_setpoint rejected: orientation {quat.tolist()} is not a "
                        "quaternion (non-finite or zero norm)")
            return
        self.cart_traj = None
        self.cart_rot = None
        self.circle_center = None
        self.ref.x[:] = x
        self.ref.xd.fill(0.0)
        self.ref.xdd.fill(0.0)
        if self.p.law.startswith("pose_"):
            self._set_rotation(ori.matrix_from_quaternion(quat / norm))
        self._got_reference = True
        self._answer_unanswered()

    def on_collision(self, msg: Bool) -> None:
        detected = bool(msg.data)
        if detected == self.collision:
            return
        self.collision = detected
        if not detected or self.p.reaction == "none" or not self.initialised:
            return
        t = rosutil.stamp_to_s(self.cmd.header.stamp)
        if self.p.reaction == "hold":
            self._hold_here(t, "collision detected: holding position", state="reacting")
        elif self.p.reaction == "float":
            self.traj = None
            self._switch(self.float_law, "reacting", t, "collision detected: floating (gravity compensation)")
        elif self.p.reaction == "reflex":
            self.traj = None
            self.ref.residual[:] = self.residual
            self._switch(self.reflex_law, "reacting", t, "collision detected: reflex along the residual")

    def _wrench_expected(self) -> bool:
        """Whether a state waits for its wrench: always once one arrived; before that, while ft_sensor/wrench has a
        publisher, or for WRENCH_DISCOVERY_S after the first state (then it is answered with a zero wrench, said once
        in the log and /diagnostics: the simulator has no F/T sensor)."""
        if self._wrench_ns >= 0 or any(sub.get_publisher_count() > 0 for sub in self._wrench_subs):
            return True
        now = time.monotonic()
        if self._wrench_search_since is None:
            self._wrench_search_since = now
        if now - self._wrench_search_since < WRENCH_DISCOVERY_S:
            return True
        if not self._wrench_missing:
            self._wrench_missing = True
            why = (f"no publisher of ft_sensor/wrench after {WRENCH_DISCOVERY_S:g} s: law '{self.p.law}' runs with a "
                   "zero measured wrench (give the simulator an F/T sensor)")
            self.log.warning(why)
            self.diag.set("warn", why)
            self.diag.update(ft_sensor="no publisher: zero wrench")
        return False

    def on_wrench(self, msg: WrenchStamped) -> None:
        f, m = msg.wrench.force, msg.wrench.torque
        w = np.array([f.x, f.y, f.z, m.x, m.y, m.z], dtype=float)
        if not np.isfinite(w).all() or np.abs(w[:3]).max() > 1e4 or np.abs(w[3:]).max() > 1e3:
            self.reject("wrench", "ft_sensor/wrench: non-finite or beyond 1e4 N / 1e3 N m; ignored")
            return
        ns = rosutil.stamp_ns(msg.header.stamp)
        if ns <= self._wrench_ns:
            return  # the same wrench through the other reader, or an older one
        self._wrench[:] = w
        self._wrench_ns = ns
        self.ref.wrench = self._wrench
        pending = self._unanswered
        if pending is not None and rosutil.stamp_ns(pending.header.stamp) <= self._wrench_ns:
            self._answer_unanswered()

    def on_motor_state(self, msg: JointState) -> None:
        th = np.asarray(msg.position, dtype=float)
        thd = np.asarray(msg.velocity, dtype=float)
        if th.shape != (self.n,) or thd.shape != (self.n,) or not (np.isfinite(th).all() and np.isfinite(thd).all()):
            self.reject("motor_state", f"motor_states: expected {self.n} finite positions and velocities, got "
                        f"{len(msg.position)} and {len(msg.velocity)}")
            return
        ns = rosutil.stamp_ns(msg.header.stamp)
        if ns <= self._motor_ns:
            return  # the same motor state through the other reader, or an older one
        self._theta[:] = th
        self._theta_dot[:] = thd
        self._motor_ns = ns
        pending = self._unanswered
        if pending is not None and rosutil.stamp_ns(pending.header.stamp) <= self._motor_ns:
            self._answer_unanswered()

    def on_residual(self, msg: JointState) -> None:
        r = np.asarray(msg.effort, dtype=float)
        if r.shape != (self.n,) or not np.isfinite(r).all():
            self.reject("residual", f"/collision/residual: expected {self.n} finite efforts, got {len(msg.effort)}")
            return
        self.residual[:] = r
        self._residual_ns = max(self._residual_ns, rosutil.stamp_ns(msg.header.stamp))
        pending = self._unanswered
        if self.from_detector and pending is not None and self._residual_ns >= self._answered_ns:
            self._answer_unanswered()

    def on_isolated_joint(self, msg: JointState) -> None:
        """The detector isolated a joint (name = [joint]) or released (name = []): applied from the next state."""
        names = list(msg.name)
        if not names:
            self._isolated = None
            return
        if len(names) != 1 or names[0] not in self.joint_names:
            self.reject("isolated_joint", f"/collision/isolated_joint: expected one of {self.joint_names}, got {names}")
            return
        self._isolated = (self.joint_names.index(names[0]), rosutil.stamp_ns(msg.header.stamp))

    def _accommodate(self, joint: int, t: float) -> None:
        self._isolated = None
        if joint in self.accommodated:
            return
        try:
            self.law.accommodate(joint)  # type: ignore[attr-defined]
        except ValueError as exc:
            self.reject("accommodate", f"accommodate({joint}) failed: {exc}", t)
            return
        self.accommodated.append(joint)
        self.diag.update(accommodated_joint=self.joint_names[joint], accommodation_time_s=f"{t:.6f}")
        self.diag.set("warn", f"actuator fault of {self.joint_names[joint]} accommodated", t)
        self.log.warning(f"t = {t:.4f} s: actuator fault of {self.joint_names[joint]} isolated by the detector: "
                         "the law no longer relies on it")


def joint_trajectory_from_msg(msg: JointTrajectory, robot_joints: list[str], t_now: float,
                              q_now: np.ndarray, qd_now: np.ndarray) -> Trajectory:
    """trajectory_msgs/JointTrajectory -> Trajectory in the robot's joint order.

    header.stamp is the absolute start time (0 = start now, at ``t_now``).

    Raises:
        TrajectoryError: unknown/missing joints, mismatched arrays, bad times.
    """
    if not msg.points:
        raise TrajectoryError("trajectory has no points")
    idx = order_joints(list(msg.joint_names), robot_joints)
    m, k = len(msg.points), len(msg.joint_names)
    times = [pt.time_from_start.sec + 1e-9 * pt.time_from_start.nanosec for pt in msg.points]
    arrays: dict[str, np.ndarray | None] = {}
    for field in ("positions", "velocities", "accelerations"):
        lens = {len(getattr(pt, field)) for pt in msg.points}
        if lens == {0}:
            arrays[field] = None
            continue
        if lens != {k}:
            bad = next(i for i, pt in enumerate(msg.points) if len(getattr(pt, field)) != k)
            raise TrajectoryError(f"point {bad}: {len(getattr(msg.points[bad], field))} {field} for {k} joints")
        arrays[field] = np.array([list(getattr(pt, field)) for pt in msg.points], dtype=float).reshape(m, k)[:, idx]
    if arrays["positions"] is None:
        raise TrajectoryError("trajectory points have no positions")
    start = rosutil.stamp_to_s(msg.header.stamp)
    start = t_now if start == 0.0 else start
    return Trajectory(times, arrays["positions"], arrays["velocities"], arrays["accelerations"], start_time=start,
                      start_state=(q_now, qd_now))


def cartesian_trajectory_from_msg(msg: MultiDOFJointTrajectory, t_now: float, x_now: np.ndarray,
                                  xd_now: np.ndarray) -> Trajectory:
    """MultiDOFJointTrajectory (first transform of each point = end-effector position) -> Trajectory (3 coords)."""
    if not msg.points:
        raise TrajectoryError("Cartesian trajectory has no points")
    times, pos, vel, acc = [], [], [], []
    for i, pt in enumerate(msg.points):
        if len(pt.transforms) != 1:
            raise TrajectoryError(f"point {i}: expected exactly one transform (the end effector), "
                                  f"got {len(pt.transforms)}")
        times.append(pt.time_from_start.sec + 1e-9 * pt.time_from_start.nanosec)
        tr = pt.transforms[0].translation
        pos.append((tr.x, tr.y, tr.z))
        if len(pt.velocities) == 1:
            v = pt.velocities[0].linear
            vel.append((v.x, v.y, v.z))
        if len(pt.accelerations) == 1:
            a = pt.accelerations[0].linear
            acc.append((a.x, a.y, a.z))
    m = len(times)
    if vel and len(vel) != m:
        raise TrajectoryError("velocities given for some points only")
    if acc and len(acc) != m:
        raise TrajectoryError("accelerations given for some points only")
    start = rosutil.stamp_to_s(msg.header.stamp)
    start = t_now if start == 0.0 else start
    return Trajectory(times, pos, vel or None, acc or None, start_time=start, start_state=(x_now, xd_now))


def setpoint_rotation(quat: tuple[float, ...]) -> np.ndarray | None:
    """``setpoint.orientation`` (x, y, z, w) -> rotation matrix (None for ()).

    Raises:
        ValueError: not 4 values, non-finite, or zero norm.
    """
    if not quat:
        return None
    q = np.asarray(quat, dtype=float)
    if q.shape != (4,) or not np.isfinite(q).all() or float(np.linalg.norm(q)) < 1e-6:
        raise ValueError(f"setpoint.orientation: expected a quaternion (x, y, z, w) of nonzero norm, got {list(quat)}")
    return ori.matrix_from_quaternion(q)


class OrientationTrajectory:
    """Orientation samples of a MultiDOFJointTrajectory, interpolated by SLERP (ω, ω̇ linearly).

    ``sample(t)`` -> (R_d, ω_d, ω̇_d) in world. Before the first point: the first point's orientation if
    it is at time 0, else SLERP from the orientation at the start (``R_now``, ``w_now``); after the
    last: the last orientation at rest.
    """

    def __init__(self, times: list[float], quats: np.ndarray, w: np.ndarray, wd: np.ndarray, start: float) -> None:
        self.times = np.asarray(times, dtype=float)
        self.quats, self.w, self.wd, self.start = quats, w, wd, start
        for i in range(1, len(self.quats)):  # one hemisphere: every step the shorter arc
            if float(self.quats[i] @ self.quats[i - 1]) < 0.0:
                self.quats[i] = -self.quats[i]

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = t - self.start
        times = self.times
        if tau >= times[-1]:
            return ori.matrix_from_quaternion(self.quats[-1]), np.zeros(3), np.zeros(3)
        if tau <= times[0]:
            return ori.matrix_from_quaternion(self.quats[0]), self.w[0].copy(), self.wd[0].copy()
        i = int(np.searchsorted(times, tau, side="right")) - 1
        s = (tau - times[i]) / (times[i + 1] - times[i])
        quat = ori.slerp(self.quats[i], self.quats[i + 1], s)
        w = (1 - s) * self.w[i] + s * self.w[i + 1]
        wd = (1 - s) * self.wd[i] + s * self.wd[i + 1]
        return ori.matrix_from_quaternion(quat), w, wd


def orientation_trajectory_from_msg(msg: MultiDOFJointTrajectory, t_now: float, R_now: np.ndarray,
                                    w_now: np.ndarray) -> OrientationTrajectory:
    """The orientation part of a MultiDOFJointTrajectory (rotation, angular velocity and acceleration).

    A first point after time 0 is reached from the current orientation (as the position part is).

    Raises:
        TrajectoryError: a rotation that is not a unit quaternion (non-finite or norm far from 1).
    """
    times, quats, ws, wds = [], [], [], []
    for i, pt in enumerate(msg.points):
        r = pt.transforms[0].rotation
        quat = np.array([r.x, r.y, r.z, r.w], dtype=float)
        norm = float(np.linalg.norm(quat)) if np.isfinite(quat).all() else math.nan
        if not (abs(norm - 1.0) < 1e-3):
            raise TrajectoryError(f"point {i}: rotation {quat.tolist()} is not a unit quaternion")
        times.append(pt.time_from_start.sec + 1e-9 * pt.time_from_start.nanosec)
        quats.append(quat / norm)
        w = pt.velocities[0].angular if len(pt.velocities) == 1 else None
        a = pt.accelerations[0].angular if len(pt.accelerations) == 1 else None
        ws.append((w.x, w.y, w.z) if w is not None else (0.0, 0.0, 0.0))
        wds.append((a.x, a.y, a.z) if a is not None else (0.0, 0.0, 0.0))
    if times[0] > 0.0:
        times.insert(0, 0.0)
        quats.insert(0, ori.quaternion_from_matrix(R_now))
        ws.insert(0, tuple(w_now))
        wds.insert(0, (0.0, 0.0, 0.0))
    start = rosutil.stamp_to_s(msg.header.stamp)
    start = t_now if start == 0.0 else start
    w_arr, wd_arr = np.array(ws, dtype=float), np.array(wds, dtype=float)
    if not (np.isfinite(w_arr).all() and np.isfinite(wd_arr).all()):
        raise TrajectoryError("non-finite angular velocity or acceleration")
    return OrientationTrajectory(times, np.array(quats), w_arr, wd_arr, start)


def _rot_to_quat(R: np.ndarray) -> tuple[float, float, float, float]:
    """Rotation matrix -> unit quaternion (w, x, y, z)."""
    tr = float(R[0, 0] + R[1, 1] + R[2, 2])
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        return 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    i = int(np.argmax([R[0, 0], R[1, 1], R[2, 2]]))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(max(1.0 + R[i, i] - R[j, j] - R[k, k], 1e-12))
    v = [0.0, 0.0, 0.0]
    v[i] = 0.25 * s
    v[j] = (R[j, i] + R[i, j]) / s
    v[k] = (R[k, i] + R[i, k]) / s
    return (R[k, j] - R[j, k]) / s, v[0], v[1], v[2]


def check_trial_period(tp: TrialParams, gains: Any) -> None:
    """A law that stores one trial (``gains.period_s``) must have the trials' period.

    Raises:
        ValueError: the two periods differ.
    """
    law_period = getattr(gains, "period_s", None)
    if tp.period_s > 0 and law_period is not None and abs(float(law_period) - tp.period_s) > 1e-9:
        raise ValueError(f"'trials.period_s' = {tp.period_s:g} s but the law's 'gains.period_s' = {law_period:g} s: "
                         "a trial is what the law learns over, give both the same value")


def validate_parameters(params: dict[str, Any], joints: list[str]) -> None:
    """Build what the node builds from its parameters, without ROS, so the launcher fails before anything starts.

    The believed model and the law with its gains are constructed (wrong-length gains, set-points and
    tolerances raise here as they would in the node).

    Raises:
        ValueError: naming the parameter and what is wrong.
    """
    from rc2_core.params import from_flat

    p: ControllerParams = from_flat(ControllerParams, params)
    if p.law not in LAWS:
        raise ValueError(f"'law' = {p.law!r} is not one of {sorted(LAWS)}")
    mp = from_flat(ModelParams, params, "model.")
    sp: SetpointParams = from_flat(SetpointParams, params, "setpoint.")
    gains = from_flat(LAWS[p.law].Gains, params, "gains.")
    model = believed_model(p.robot, mp)
    n = model.nv
    # derive and check the gains before anything starts, at the simulator's start (the launcher passes it
    # as gains_q0; without one the simulator starts at zeros)
    if p.gains_q0 and len(p.gains_q0) != n:
        raise ValueError(f"'gains_q0': expected {n} values for the joints {joints}, got {len(p.gains_q0)}")
    q0 = np.asarray(p.gains_q0, dtype=float) if p.gains_q0 else np.zeros(n)
    given = [k[len("gains."):] for k in params if k.startswith("gains.")]
    make_law(p.law, model, gains)  # wrong-length gains are named by the law first
    gains, _ = gainlib.resolve_gains(p.law, model, gains, given, q0, 1.0 / p.control_rate_hz, p.default_gains,
                                     p.gains_bandwidth, p.gains_damping)
    make_law(p.law, model, gains)
    check_trial_period(from_flat(TrialParams, params, "trials."), gains)
    setpoint_rotation(sp.orientation)
    if sp.position and len(sp.position) != n:
        raise ValueError(f"'setpoint.position': expected {n} values for the joints {joints}, got {len(sp.position)}")
    if sp.pose and len(sp.pose) != 3:
        raise ValueError(f"'setpoint.pose': expected 3 values (x, y, z), got {len(sp.pose)}")
    per_joint_tolerance(p.path_tolerance, n, "path_tolerance")
    per_joint_tolerance(p.goal_tolerance, n, "goal_tolerance")
    for key, v in (("hold_kp", p.hold_kp), ("hold_kd", p.hold_kd)):
        if len(v) not in (1, n):
            raise ValueError(f"'{key}' has {len(v)} values for {n} joints (give 1 or {n})")


def all_param_classes(law: str) -> list[tuple[str, type]]:
    """(prefix, dataclass) pairs the node declares for a given law (for config validation)."""
    return [*PARAMETER_GROUPS.items(), ("gains.", LAWS[law].Gains)]


def main(argv: list[str] | None = None) -> int:
    # /joint_states and every input that must be seen at the step it belongs to (the detector's verdict,
    # its residual and isolation, the wrench, the motor states) from the node's own wait set, in this order;
    # the rest (parameter services, trajectories, set-points) between steps (rc2_core.directloop)
    return rosutil.run_node(ControllerNode, argv,
                            spin=direct_spin("collision/detected", "collision/isolated_joint", "motor_states",
                                             "joint_states", "collision/residual", "ft_sensor/wrench"))


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())

