"""``collision_detector`` node: momentum residual, collision/fault detection, isolation, identification.

Thin wrapper around :class:`rc2_control.residual.MomentumResidual` and
:class:`rc2_control.collision.CollisionDetector`. Every /joint_states sample (STATE_QOS: reliable,
depth 1000, so none is dropped) advances the residual once, in stamp order; gaps in the stamps (a
sample lost upstream) and repeated or backward stamps are counted and reported in /diagnostics
(backward stamps mean the simulator was reset: the residual restarts).

Which torque drives the residual (``torque_source``):

- ``applied`` (default): the /joint_states ``effort`` of the sample, i.e. the actuator torque the
  simulator actually applied during the interval that ends at the sample (after its effort clamp and
  any actuator fault). The residual then sees external forces only: collisions.
- ``commanded``: the /joint_commands ``effort`` whose stamp equals the previous state's stamp (the
  command the simulator applied over the interval), clamped to the URDF effort limits as the
  simulator does. An actuator fault is a difference between commanded and applied torque, so only
  this choice makes faults visible: r ~ tau_ext + (u_applied - u_cmd) = tau_ext - u_f (002 eq. (174)).
  States wait (in order) until their command has arrived; after ``max_pending`` states without it the
  applied effort is used for that interval and the miss is counted.

Topics out: /collision/residual (JointState, effort = r, one per sample, same stamp; reliable, depth
1000, transient-local so that a late-joining recorder still gets the first samples),
/collision/detected (Bool, LATCHED_QOS, published on change), /collision/isolated_joint (JointState,
LATCHED_QOS: header.stamp = the state at which the detector isolated a joint, name = [that joint], no
values; name = [] on release; published just before that state's residual, so that a reader which waits
for the residual of state k has the isolation decided at state k: the controller's
``accommodation_source: detector``), /collision/wrench (WrenchStamped,
frame_id = isolated link, force in world axes identified as pinv(J_c^T) r at the assumed contact
point; published at detection, then every ``wrench_every`` samples while detected, once zero on
release), /diagnostics (isolated link, detection time, thresholds, gaps, compute time per sample).
Service ``~/reset`` (std_srvs/Trigger) clears a latched detection.

References:
    002 §20 eqs. (174)-(182); docs/architecture.md (lockstep, integrating subscribers, bad input).
"""

from __future__ import annotations

import array
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from rc2_control.believed import BelievedModelParams, believed_model
from rc2_control.collision import (
    CollisionDetector,
    default_contact_points,
    identify_force,
    joint_child_links,
    point_jacobian,
)
from rc2_control.residual import SCHEMES, MomentumResidual
from rc2_core import rosutil
from rc2_core.directloop import direct_spin
from rc2_core.friction import Friction
from rc2_core.params import param
from rc2_core.robots import load_robot_spec

TORQUE_SOURCES = ("applied", "commanded")
# /collision/residual: reliable and deep like STATE_QOS, and transient-local so that a subscriber that
# matches late (a recorder discovering topics one by one) still receives the first samples of the run.
RESIDUAL_QOS = rosutil.RECORDED_STREAM_QOS


@dataclass(frozen=True)
class CollisionDetectorParams:
    """Parameters of the collision_detector node (believed model under ``model.*``)."""

    robot: str = param("planar_2r", "robot name in config/robots (or a .urdf path)")
    gain: tuple[float, ...] = param((100.0,), "residual gain K_I per joint (one value = every joint) [1/s]",
                                    low=1e-3, high=1e5)
    thresholds: tuple[float, ...] = param((1.0,), "detection threshold per joint (one value = every joint) "
                                          "[N m or N]", low=1e-9)
    min_duration_s: float = param(0.0, "thresholds must be exceeded this long before detection [s]", low=0.0)
    release_ratio: float = param(0.5, "hysteresis: release when every |r_i| < ratio * threshold_i",
                                 low=0.01, high=1.0)
    latch: bool = param(True, "keep /collision/detected true until ~/reset once detected")
    torque_source: str = param("applied", "torque driving the residual: applied (/joint_states effort; "
                               "collisions) or commanded (/joint_commands; collisions and actuator faults)",
                               choices=TORQUE_SOURCES)
    scheme: str = param("consistent", "residual discretisation (see rc2_control.residual)", choices=SCHEMES)
    max_pending: int = param(200, "commanded mode: states kept waiting for their command before the "
                             "applied effort is used", low=1, high=100000)
    gap_factor: float = param(1.5, "a stamp interval longer than gap_factor * nominal period is a gap",
                              low=1.01, high=100.0)
    wrench_every: int = param(10, "while detected, publish /collision/wrench every this many samples", low=1,
                              high=100000)
    contact_frames: tuple[str, ...] = param((), "per joint: frame of the assumed contact point when that joint "
                                            "is isolated (() = the link the joint moves)")
    contact_points: tuple[float, ...] = param((), "per joint: xyz of the assumed contact point in its frame, "
                                              "3 values per joint (() = the link's distal end) [m]")


@dataclass(frozen=True)
class DetectorModelParams(BelievedModelParams):
    """The model the residual believes (``model.*``: the controller's names, plus Coulomb friction)."""

    coulomb_friction: tuple[float, ...] = param((), "believed Coulomb friction per joint (() = none)", low=0.0)


def _per_joint(values: tuple[float, ...], n: int, name: str) -> np.ndarray:
    if len(values) == 1:
        return np.full(n, float(values[0]))
    if len(values) != n:
        raise ValueError(f"{name}: expected 1 or {n} values, got {len(values)}")
    return np.asarray(values, dtype=float)


@dataclass
class _Sample:
    stamp_ns: int
    t: float
    q: np.ndarray
    qd: np.ndarray
    effort: np.ndarray | None


class CollisionDetectorNode(Node):
    """The collision_detector node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("collision_detector", **kwargs)
        self.p: CollisionDetectorParams = rosutil.declare_params(self, CollisionDetectorParams)
        self.mp: DetectorModelParams = rosutil.declare_params(self, DetectorModelParams, "model.")
        try:
            self._build()
        except (ValueError, TypeError) as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.diag = rosutil.Diagnostics(self, hardware_id=self.model.name)
        self.diag.update(thresholds=self._fmt(self.detector.thresholds), gain=self._fmt(self.residual.gain),
                         torque_source=self.p.torque_source, scheme=self.p.scheme, isolated_link="",
                         isolated_joint="", detection_time_s="", gaps=0, missing_samples=0)
        self.res_pub = self.create_publisher(JointState, "collision/residual", RESIDUAL_QOS)
        self.det_pub = self.create_publisher(Bool, "collision/detected", rosutil.LATCHED_QOS)
        self.iso_pub = self.create_publisher(JointState, "collision/isolated_joint", rosutil.LATCHED_QOS)
        self.published_isolation: int | None = None
        self.wrench_pub = self.create_publisher(WrenchStamped, "collision/wrench", 10)
        self.create_subscription(JointState, "joint_states", self.on_state, rosutil.STATE_QOS)
        if self.p.torque_source == "commanded":
            # Two readers of the same commands (a stamp is stored once, so a command heard twice counts
            # once): the controller answers state 0 as soon as the simulator sends it, and nothing checks
            # that the controller has matched this node by then (rosutil.subscribe_stream).
            rosutil.subscribe_stream(self, JointState, "joint_commands", self.on_command)
        self.create_service(Trigger, "~/reset", self.on_reset)
        self.res_msg = JointState()
        self.res_msg.name = list(self.joint_names)
        self._publish_detected(False)
        self.log.info(f"collision_detector: robot {self.model.name}, K_I {self._fmt(self.residual.gain)} 1/s, "
                      f"thresholds {self._fmt(self.detector.thresholds)}, torque {self.p.torque_source}")

    # ------------------------------------------------------------------ set-up
    def _build(self) -> None:
        p, mp = self.p, self.mp
        spec = load_robot_spec(p.robot) if not p.robot.endswith(".urdf") else None
        model = believed_model(p.robot, mp)
        self.model = model
        n = model.nv
        self.n = n
        self.joint_names = list(model.joint_names)
        self.effort_limit = np.asarray(model.effort_limit, dtype=float)
        fv = mp.viscous_friction or (spec.viscous_friction if spec else ())
        fc = mp.coulomb_friction
        friction = None
        if fv or fc:
            fv_arr = _per_joint(fv, n, "model.viscous_friction") if fv else np.zeros(n)
            fc_arr = _per_joint(fc, n, "model.coulomb_friction") if fc else np.zeros(n)
            fr = Friction(fv_arr, fc_arr)
            friction = None if fr.is_zero else fr.torque
        self.residual = MomentumResidual(model, _per_joint(p.gain, n, "gain"), friction=friction, scheme=p.scheme)
        self.detector = CollisionDetector(_per_joint(p.thresholds, n, "thresholds"), n,
                                          min_duration_s=p.min_duration_s, release_ratio=p.release_ratio,
                                          latch=p.latch)
        child = joint_child_links(model.urdf_path)
        self.links = [child.get(j, j) for j in self.joint_names]
        frames = list(p.contact_frames) if p.contact_frames else list(self.links)
        if len(frames) != n:
            raise ValueError(f"contact_frames: expected {n} frame names, got {len(frames)}")
        for f in frames:
            model.frame_id(f)  # raises ValueError naming the known frames
        if p.contact_points and len(p.contact_points) != 3 * n:
            raise ValueError(f"contact_points: expected {3 * n} values (xyz per joint), got {len(p.contact_points)}")
        self.contact_frames = frames
        self.contact_points: list[np.ndarray] | None = (
            [np.asarray(p.contact_points[3 * i:3 * i + 3], dtype=float) for i in range(n)]
            if p.contact_points else None)
        # runtime state
        self.index: list[int] | None = None
        self._index_names: tuple[str, ...] = ()
        self.pending: deque[_Sample] = deque()
        self.commands: dict[int, np.ndarray] = {}
        self.prev: _Sample | None = None
        self.last_stamp_ns: int | None = None
        self.period_ns: int | None = None
        self.n_samples = 0
        self.n_gaps = 0
        self.n_missing_samples = 0
        self.n_missing_commands = 0
        self.n_rejected = 0
        self.compute_s = 0.0  # wall time spent processing samples [s]
        self.max_abs_r = np.zeros(n)
        self.published_detected: bool | None = None
        self._last_diag_t = 0.0
        self.wrench_active = False

    @staticmethod
    def _fmt(a: np.ndarray) -> str:
        return "[" + ", ".join(f"{v:.6g}" for v in a) + "]"

    def reject(self, key: str, text: str, t_s: float = 0.0) -> None:
        """Throttled error log + diagnostics entry for a rejected message (the node carries on)."""
        self.n_rejected += 1
        rosutil.report_rejection(self.log, self.throttle, self.diag, key, text, self.n_rejected, t_s)

    # ------------------------------------------------------------------ input
    def _order(self, names: tuple[str, ...]) -> list[int] | bool | None:
        """Index mapping of message names to the model's joint order; False when unusable."""
        if not names:
            return None
        if set(names) != set(self.joint_names) or len(names) != self.n:
            return False
        return [names.index(j) for j in self.joint_names]

    def on_state(self, msg: JointState) -> None:
        t = rosutil.stamp_to_s(msg.header.stamp)
        names = tuple(msg.name)
        if names != self._index_names:
            idx = self._order(names)
            if idx is False:
                self.reject("state_names", f"/joint_states: joints {list(names)} are not {self.joint_names}", t)
                return
            self.index = idx if isinstance(idx, list) else None
            self._index_names = names
        if len(msg.position) != self.n or len(msg.velocity) != self.n:
            self.reject("state_size", f"/joint_states: expected {self.n} positions and velocities, got "
                        f"{len(msg.position)} and {len(msg.velocity)}", t)
            return
        q = np.asarray(msg.position, dtype=float)
        qd = np.asarray(msg.velocity, dtype=float)
        effort = np.asarray(msg.effort, dtype=float) if len(msg.effort) == self.n else None
        if self.index is not None:
            q, qd = q[self.index], qd[self.index]
            effort = effort[self.index] if effort is not None else None
        if not (np.isfinite(q).all() and np.isfinite(qd).all()):
            self.reject("state_nan", "/joint_states: NaN or inf in position/velocity", t)
            return
        if effort is not None and not np.isfinite(effort).all():
            effort = None
        if effort is None and self.p.torque_source == "applied":
            self.reject("state_effort", f"/joint_states: need {self.n} finite efforts (applied torque)", t)
            return
        ns = rosutil.stamp_ns(msg.header.stamp)
        if self.last_stamp_ns is not None:
            if ns == self.last_stamp_ns:
                # the simulator asked again (a state or an answer was lost): answer again, integrate nothing
                if rosutil.stamp_ns(self.res_msg.header.stamp) == ns:
                    self.res_pub.publish(self.res_msg)
                else:
                    self._drain(asked_again=True)
                return
            if ns < self.last_stamp_ns:
                self.log.warning(f"/joint_states stamp went back to {t:.6f} s: simulator reset, residual restarts")
                self._restart()
            else:
                self._check_gap(ns, t)
        self.last_stamp_ns = ns
        self.pending.append(_Sample(ns, t, q, qd, effort))
        self._drain()

    def on_command(self, msg: JointState) -> None:
        ns = rosutil.stamp_ns(msg.header.stamp)
        names = tuple(msg.name)
        u = np.asarray(msg.effort, dtype=float)
        if u.shape != (self.n,) or not np.isfinite(u).all():
            self.reject("command", f"/joint_commands: expected {self.n} finite efforts, got {len(msg.effort)}")
            return
        if names:
            idx = self._order(names)
            if idx is False:
                self.reject("command_names", f"/joint_commands: joints {list(names)} are not {self.joint_names}")
                return
            if isinstance(idx, list):
                u = u[idx]
        self.commands[ns] = np.clip(u, -self.effort_limit, self.effort_limit)
        if len(self.commands) > 4 * self.p.max_pending:  # forget commands no state will ask for
            for k in sorted(self.commands)[: len(self.commands) - 2 * self.p.max_pending]:
                del self.commands[k]
        self._drain()

    def _check_gap(self, ns: int, t: float) -> None:
        assert self.last_stamp_ns is not None
        step = ns - self.last_stamp_ns
        if self.period_ns is None:
            self.period_ns = step
            self.diag.update(period_s=f"{step * 1e-9:.6g}")
            return
        if step > self.p.gap_factor * self.period_ns:
            missing = max(1, round(step / self.period_ns) - 1)
            self.n_gaps += 1
            self.n_missing_samples += missing
            self.diag.update(gaps=self.n_gaps, missing_samples=self.n_missing_samples, last_gap_s=f"{t:.6f}")
            if self.throttle("gap"):
                self.log.error(f"gap in /joint_states at t = {t:.6f} s: {missing} sample(s) missing; the residual "
                               "integrates over the longer interval and may be wrong around it")
            self.diag.set("warn", "gap in /joint_states stamps", t)
        elif step < self.period_ns / self.p.gap_factor:
            self.period_ns = step  # a faster rate than first seen

    def _restart(self) -> None:
        self.residual.reset()
        self.detector.reset()
        self.pending.clear()
        self.commands.clear()
        self.prev = None
        self.period_ns = None
        self._publish_detected(False)
        if self.published_isolation is not None:
            self._publish_isolation(0, None)

    # ------------------------------------------------------------------ processing
    def _drain(self, asked_again: bool = False) -> None:
        """Process the pending states whose interval command is known, in order.

        Args:
            asked_again: the simulator repeated the newest state, so it still waits for this node's
                answer. A command that is missing while a later one has already arrived is then lost (one
                publisher delivers in order, and the simulator applied it, or it would not wait on us):
                the interval uses the applied effort at once, counted as a missing command, instead of
                holding the lockstep loop until ``max_pending`` states have piled up.
        """
        while self.pending:
            s = self.pending[0]
            tau: np.ndarray | None
            if self.prev is None:
                tau = np.zeros(self.n)
            elif self.p.torque_source == "applied":
                tau = s.effort
            else:
                tau = self.commands.pop(self.prev.stamp_ns, None)
                if tau is None:
                    lost = asked_again and any(k > self.prev.stamp_ns for k in self.commands)
                    if len(self.pending) <= self.p.max_pending and not lost:
                        return  # wait for the command of the interval
                    self.n_missing_commands += 1
                    self.diag.update(missing_commands=self.n_missing_commands)
                    if self.throttle("missing_command"):
                        self.log.error(f"no /joint_commands for t = {self.prev.t:.6f} s; using the applied effort")
                    tau = s.effort if s.effort is not None else np.zeros(self.n)
            self.pending.popleft()
            self._process(s, tau if tau is not None else np.zeros(self.n))

    def _process(self, s: _Sample, tau: np.ndarray) -> None:
        w0 = time.perf_counter()
        dt = 1e-9 * (s.stamp_ns - self.prev.stamp_ns) if self.prev is not None else 0.0
        try:
            r = self.residual.step(s.q, s.qd, tau, dt)
        except (ValueError, np.linalg.LinAlgError) as exc:
            self.reject("residual", f"residual step failed at t = {s.t:.6f} s: {exc}", s.t)
            return
        self.prev = s
        self.n_samples += 1
        np.maximum(self.max_abs_r, np.abs(r), out=self.max_abs_r)
        st = self.detector.step(s.t, r)
        iso = st.isolated_joint if st.detected else None
        if iso != self.published_isolation:  # before the residual of the same state (see module docstring)
            self._publish_isolation(s.stamp_ns, iso)
        msg = self.res_msg
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(s.stamp_ns, 1_000_000_000)
        msg.effort = array.array("d", r)  # the typed fast path of the message setter
        self.res_pub.publish(msg)
        if st.changed:
            self._on_change(s, st.detected, st.isolated_joint, st.first_exceed_s)
        elif st.detected and st.isolated_joint is not None and self.diag.values.get("isolated_joint") != str(
                st.isolated_joint + 1):
            self._set_isolation(s.t, st.isolated_joint)
        if st.detected and st.isolated_joint is not None:
            if st.changed or self.n_samples % self.p.wrench_every == 0:
                self._publish_wrench(s, r, st.isolated_joint)
        elif self.wrench_active:
            self._publish_wrench(s, None, None)
        self.compute_s += time.perf_counter() - w0
        if self.diag.values.get("samples") is None or s.t - self._last_diag_t >= 0.1 or st.changed:
            self._last_diag_t = s.t
            self.diag.update(samples=self.n_samples, max_abs_residual=self._fmt(self.max_abs_r),
                             compute_us_per_sample=f"{1e6 * self.compute_s / self.n_samples:.1f}")
        self.diag.tick(s.t)

    def _set_isolation(self, t: float, joint: int) -> None:
        self.diag.update(isolated_joint=joint + 1, isolated_link=self.links[joint])
        self.diag.set("warn", f"collision detected on {self.links[joint]}", t)

    def _on_change(self, s: _Sample, detected: bool, joint: int | None, first_exceed_s: float | None) -> None:
        self._publish_detected(detected)
        if detected and joint is not None:
            self.diag.update(detection_time_s=f"{s.t:.6f}", first_exceed_s=f"{first_exceed_s:.6f}")
            self._set_isolation(s.t, joint)
            self.log.warning(f"t = {s.t:.4f} s: collision detected, isolated to {self.joint_names[joint]} "
                             f"({self.links[joint]})")
        else:
            self.diag.update(isolated_joint="", isolated_link="")
            self.diag.set("ok", "no collision", s.t)

    def _publish_isolation(self, stamp_ns: int, joint: int | None) -> None:
        m = JointState()
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        m.name = [self.joint_names[joint]] if joint is not None else []
        self.iso_pub.publish(m)
        self.published_isolation = joint

    def _publish_detected(self, detected: bool) -> None:
        if self.published_detected is detected:
            return
        self.det_pub.publish(Bool(data=detected))
        self.published_detected = detected

    def _publish_wrench(self, s: _Sample, r: np.ndarray | None, joint: int | None) -> None:
        w = WrenchStamped()
        w.header.stamp.sec, w.header.stamp.nanosec = divmod(s.stamp_ns, 1_000_000_000)
        if r is not None and joint is not None:
            frame = self.contact_frames[joint]
            if self.contact_points is None:
                self.contact_points = [p for _f, p in default_contact_points(
                    self.model, self.contact_frames, self.model.ee_frame, s.q)]
            try:
                Jc = point_jacobian(self.model, s.q, frame, self.contact_points[joint])
                F = identify_force(Jc, r)
            except (ValueError, np.linalg.LinAlgError) as exc:
                self.reject("identify", f"force identification failed: {exc}", s.t)
                return
            w.header.frame_id = self.links[joint]
            w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in F)
            self.wrench_active = True
        else:
            self.wrench_active = False
        self.wrench_pub.publish(w)

    def on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        was = self.detector.detected
        self.detector.reset()
        t = self.prev.t if self.prev is not None else 0.0
        if was:
            self._publish_detected(False)
            if self.published_isolation is not None:
                self._publish_isolation(self.prev.stamp_ns if self.prev is not None else 0, None)
            self.diag.update(isolated_joint="", isolated_link="")
            self.diag.set("ok", "detection reset", t)
        response.success = True
        response.message = "detection cleared" if was else "nothing to clear"
        return response

    @property
    def exit_status(self) -> int:
        """1 when the residual missed data (a gap in the states, an interval without its command), else 0.

        A residual integrated over a lost sample or with the applied instead of the commanded torque may be
        wrong around it: the run that produced it is not a clean run.
        """
        return 1 if self.n_gaps or self.n_missing_commands else 0

    def close(self) -> None:
        """Called by run_node before destroy: one last diagnostics message, and the losses said once more."""
        if self.exit_status:
            self.log.error(f"collision_detector: {self.n_missing_samples} state(s) missing in {self.n_gaps} "
                           f"gap(s), {self.n_missing_commands} interval(s) without their command: exit 1")
        try:
            self.diag.publish(self.prev.t if self.prev is not None else 0.0)
        except Exception:  # the context may already be shutting down
            pass


def main(argv: list[str] | None = None) -> int:
    # the per-step inputs from the node's own wait set, the rest in an executor thread (rc2_core.directloop)
    return rosutil.run_node(CollisionDetectorNode, argv, spin=direct_spin("joint_states", "joint_commands"))


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
