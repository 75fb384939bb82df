"""Kinematic (velocity-output) control laws: joint velocity commands from joint or task references.

Every law here has ``command_mode = "velocity"``: ``step`` returns joint velocities [rad/s] for a
velocity-commanded robot (the simulator's ``velocity`` mode, or ``velocity_pd``: a torque robot
behind the inner PD velocity loop with gravity compensation of 001 Task 2). Task coordinates are
those of the arm's plane (course (x, y) = world (x, z), ``docs/architecture.md``).

References come either from the controller (``path: reference``: its joint trajectory, or the
world x/z of its Cartesian trajectory / pose set-point) or from a path the law times itself
(``joint_cubic``, ``task_line``, ``task_line_ik``, ``circle``), which starts at the first state
and at ``start_time``; all use the cubic timing law with zero end velocities (001 Tasks 2-3).
Every task has error feedback. Joint stops ``q_min``/``q_max`` (001 eq. (25)) are enforced on the
command: a joint at a stop cannot be driven further into it.

Laws:
    kinematic_joint: q̇ = q̇_d + K (q_d − q) (001 Task 2; Task 3 with ``task_line_ik``, K = 0).
    kinematic_cartesian: q̇ = J^{-1}(ẋ_d + K (x_d − x)) (001 Task 4 eqs. (27)-(31)), with the
        inverse / damped least squares / transpose and an optional null-space objective (002 §2.3-2.4).
    kinematic_obstacle_avoidance: kinematic_cartesian plus the force field of 001 Task 5 (eqs. (32)-(37)).
    kinematic_task_priority: two tasks, a link's absolute angle above the tip position (002 §2.5).
    kinematic_sns: tip path under joint velocity bounds, SNS with time scaling (002 §2.6).

References:
    001 Tasks 2-5; 002 §2.3-§2.6; 003 (3.70), (3.76).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rc2_control import kinematics as kin
from rc2_control import redundancy as rd
from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_core.params import param

if TYPE_CHECKING:
    from rc2_control.model import RobotModel

JOINT_PATHS = ("reference", "joint_cubic", "task_line_ik")
TASK_PATHS = ("reference", "task_line", "circle")
DEFAULT_DT = 1e-3  # [s] step assumed for the first command (the simulator's default 1 kHz)


def cubic_timing(t: float, duration: float) -> tuple[float, float]:
    """Cubic timing law s(t) = 3 τ² − 2 τ³, τ = t / T clipped to [0, 1], and ṡ [1/s] (zero at both ends).

    References:
        002 §22.4.1 (cubic polynomial with zero boundary velocities); 001 Tasks 2-3.
    """
    if t <= 0.0:
        return 0.0, 0.0
    if t >= duration:
        return 1.0, 0.0
    tau = t / duration
    return 3 * tau**2 - 2 * tau**3, (6 * tau - 6 * tau**2) / duration


def _tuple_or_empty(values: tuple[float, ...], n: int, what: str) -> Vec | None:
    if len(values) == 0:
        return None
    if len(values) != n:
        raise ValueError(f"{what}: expected {n} values, got {len(values)}")
    return np.asarray(values, dtype=float)


# --- gains -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class JointKinematicGains:
    """Gains of ``kinematic_joint`` (``gains.*``)."""

    kp: tuple[float, ...] = param((0.0,), "joint position error gain K [1/s] (one value or one per joint)", low=0.0)
    path: str = param("reference", "reference: controller trajectory | joint_cubic | task_line_ik (001 Task 3)",
                      choices=JOINT_PATHS)
    goal: tuple[float, ...] = param((), "joint_cubic: goal q [rad]; task_line_ik: tip goal (x, y) [m]")
    duration: float = param(2.0, "duration of the law's own path [s]", low=1e-3)
    start_time: float = param(0.0, "sim time the law's own path starts [s]", low=0.0)
    elbow: int = param(1, "task_line_ik: elbow of the 2R inverse kinematics (+1: q2 >= 0, -1: q2 <= 0)",
                       choices=(1, -1))
    reference_dt: float = param(0.01, "task_line_ik: sampling of the reference and of its difference "
                                "quotient, 001 eq. (26) [s]", low=1e-4)
    q_min: tuple[float, ...] = param((), "joint stops, lower [rad] (() = none), 001 eq. (25)")
    q_max: tuple[float, ...] = param((), "joint stops, upper [rad] (() = none)")


@dataclass(frozen=True)
class CartesianKinematicGains:
    """Gains of ``kinematic_cartesian`` (``gains.*``)."""

    kp: tuple[float, ...] = param((50.0,), "task position error gain K [1/s] (001 eq. (28): 50)", low=0.0)
    path: str = param("reference", "reference: controller Cartesian trajectory/pose | task_line | circle",
                      choices=TASK_PATHS)
    goal: tuple[float, ...] = param((), "task_line: tip goal (x, y) in the arm's plane [m]")
    duration: float = param(2.0, "duration of the law's own path [s]", low=1e-3)
    start_time: float = param(0.0, "sim time the law's own path starts [s]", low=0.0)
    center: tuple[float, ...] = param((), "circle: centre (x, y) [m]")
    radius: float = param(0.1, "circle: radius [m]", low=0.0)
    phase: float = param(0.0, "circle: angle of the start point seen from the centre [rad]")
    turns: float = param(1.0, "circle: number of turns over the duration")
    inverse: str = param("dls", "inverse (J^-1 / J^#) | dls (exact away from singularities) | transpose "
                         "(J^T K e, 003 (3.76))", choices=("inverse", "dls", "transpose"))
    damping: float = param(0.05, "dls: maximum damping [m]", low=0.0)
    damping_epsilon: float = param(0.02, "dls: damping starts below this smallest singular value [m]", low=1e-9)
    null_space: str = param("none", "redundant arms: none | manipulability (ascent) | joint_range (descent)",
                            choices=("none", "manipulability", "joint_range"))
    null_gain: float = param(1.0, "gain of the null-space gradient step", low=0.0)
    q_min: tuple[float, ...] = param((), "joint stops, lower [rad] (() = none), 001 eq. (25)")
    q_max: tuple[float, ...] = param((), "joint stops, upper [rad] (() = none)")


@dataclass(frozen=True)
class ObstacleAvoidanceGains(CartesianKinematicGains):
    """Gains of ``kinematic_obstacle_avoidance``: 001 Task 5 (eqs. (32)-(37)) on top of Task 4."""

    obstacle: tuple[float, ...] = param((), "obstacle centre (x, y) in the arm's plane [m] (() = none)")
    obstacle_radius: float = param(0.0, "obstacle radius: distances are to its surface [m]", low=0.0)
    interact_limit: float = param(0.2, "avoidance acts when the tip is nearer than this, 001 eq. (32) [m]", low=0.0)
    force_field_limit: float = param(0.01, "bounds the field as d -> 0, 001 eq. (36) [m]", low=1e-9)
    force_field_constant: float = param(8.0, "field strength, 001 eq. (36)", low=0.0)
    stop_limit: float = param(0.01, "stop when the tip is nearer than this, 001 eq. (37) [m]", low=0.0)


@dataclass(frozen=True)
class TaskPriorityGains(CartesianKinematicGains):
    """Gains of ``kinematic_task_priority`` (task 1: a link's absolute angle; task 2: the tip path)."""

    angle_frame: str = param("link2", "task 1: frame whose absolute angle in the plane is held")
    angle: float = param(math.pi / 2, "task 1: desired absolute angle of that frame [rad]")
    angle_gain: float = param(50.0, "task 1: angle error gain [1/s]", low=0.0)


@dataclass(frozen=True)
class SnsGains(CartesianKinematicGains):
    """Gains of ``kinematic_sns``: tip path under joint velocity bounds (002 §2.6)."""

    velocity_limit: tuple[float, ...] = param((1.0,), "joint velocity bounds |q̇_i| <= V_i [rad/s] (one or per joint)",
                                              low=1e-6)


# --- shared machinery ----------------------------------------------------------------------------------


class _KinematicBase(Law):
    """Common state: first-step capture, step size, joint stops, planar task of the tip."""

    command_mode = "velocity"

    def __init__(self, model: RobotModel, gains: object = None) -> None:
        super().__init__(model, gains)
        g = self.gains
        self.q_min = _tuple_or_empty(g.q_min, self.n, f"{self.name}: gains.q_min")
        self.q_max = _tuple_or_empty(g.q_max, self.n, f"{self.name}: gains.q_max")
        if (self.q_min is None) != (self.q_max is None):
            raise ValueError(f"{self.name}: give both gains.q_min and gains.q_max, or neither")
        if self.q_min is not None and self.q_max is not None and np.any(self.q_min >= self.q_max):
            raise ValueError(f"{self.name}: gains.q_min must be below gains.q_max")
        self.kp_task = np.asarray(g.kp, dtype=float)
        self._t_prev: float | None = None
        self._started = False
        self.stop_hits = 0  # steps on which a joint stop cut the command

    def reset(self) -> None:
        super().reset()
        self._t_prev = None
        self._started = False
        self.stop_hits = 0

    def _dt(self, t: float) -> float:
        dt = DEFAULT_DT if self._t_prev is None or t <= self._t_prev else t - self._t_prev
        self._t_prev = t
        return dt

    def _stops(self, u: Vec, q: Vec, dt: float) -> Vec:
        """Clip the velocity so that no joint passes its stop within this step (001 eq. (25))."""
        if self.q_min is None or self.q_max is None:
            return u
        lo, hi = rd.velocity_bounds(q, self.q_min, self.q_max, np.inf, dt)
        out = np.clip(u, lo, hi)
        if np.any(out != u):
            self.stop_hits += 1
        return np.asarray(out, dtype=float)

    def tip(self, q: Vec) -> Vec:
        """Tip position (x, y) in the arm's plane [m]."""
        return kin.planar_pose(self.model, q)[:2]

    def tip_jacobian(self, q: Vec) -> Vec:
        """2 x n Jacobian of the tip position in the arm's plane."""
        return kin.planar_jacobian(self.model, q)[:2]


class _TaskPath:
    """A tip path in the arm's plane: the controller's reference, a straight line or a circle."""

    def __init__(self, g: CartesianKinematicGains, who: str) -> None:
        self.g = g
        self.kind = g.path
        self.start = np.zeros(2)
        if self.kind == "task_line" and len(g.goal) != 2:
            raise ValueError(f"{who}: path task_line needs gains.goal = (x, y), got {g.goal}")
        if self.kind == "circle" and len(g.center) != 2:
            raise ValueError(f"{who}: path circle needs gains.center = (x, y), got {g.center}")

    def begin(self, x0: Vec) -> None:
        self.start = x0.copy()

    def sample(self, tau: float, ref: Reference) -> tuple[Vec, Vec]:
        """Desired tip position and velocity at path time ``tau`` = time since the start [s]."""
        g = self.g
        if self.kind == "reference":
            if ref.x is None:
                return self.start.copy(), np.zeros(2)
            return np.array([ref.x[0], ref.x[2]]), np.array([ref.xd[0], ref.xd[2]])
        s, sd = cubic_timing(tau, g.duration)
        if self.kind == "task_line":
            d = np.asarray(g.goal, dtype=float) - self.start
            return self.start + s * d, sd * d
        ang = g.phase + 2 * math.pi * g.turns * s
        angd = 2 * math.pi * g.turns * sd
        c = np.asarray(g.center, dtype=float)
        return (c + g.radius * np.array([math.cos(ang), math.sin(ang)]),
                g.radius * angd * np.array([-math.sin(ang), math.cos(ang)]))


# --- kinematic_joint ---------------------------------------------------------------------------------------


@register("kinematic_joint")
class KinematicJoint(_KinematicBase):
    """q̇ = q̇_d + K (q_d − q): joint-space velocity command.

    ``path: joint_cubic`` is the joint-space cubic spline of 001 Task 2 (K = 0 there: the robot
    "does not know the actual angular position to track"); ``path: task_line_ik`` is 001 Task 3:
    a straight tip line with cubic timing, converted to joints by the 2R inverse kinematics at
    ``reference_dt`` and differentiated by eq. (26), so that a joint held at a stop loses the path
    for good (no position feedback). The law writes its own q_d, q̇_d into ``ref`` (published on
    ``controller/reference``).

    References:
        001 Task 2 (Fig. 6), Task 3 eqs. (25)-(26).
    """

    Gains = JointKinematicGains
    needs_trajectory = True

    def __init__(self, model: RobotModel, gains: JointKinematicGains | None = None) -> None:
        super().__init__(model, gains)
        g: JointKinematicGains = self.gains
        self.kp = self.gain(g.kp, "kp")
        if g.path == "joint_cubic" and len(g.goal) != self.n:
            raise ValueError(f"kinematic_joint: path joint_cubic needs gains.goal with {self.n} values, got {g.goal}")
        if g.path == "task_line_ik":
            if self.n != 2 or len(g.goal) != 2:
                raise ValueError("kinematic_joint: path task_line_ik is for 2R arms, with gains.goal = (x, y)")
            # link lengths from the URDF: joint-2 origin and tip of the stretched arm
            p2 = self._joint2_origin()
            self.l1 = float(np.linalg.norm(p2))
            self.l2 = float(np.linalg.norm(kin.planar_pose(model, np.zeros(2))[:2] - p2))
            r_goal = math.hypot(g.goal[0], g.goal[1])
            if not abs(self.l1 - self.l2) <= r_goal <= self.l1 + self.l2:
                raise ValueError(f"kinematic_joint: gains.goal {g.goal} is out of reach of the arm "
                                 f"({abs(self.l1 - self.l2):.3g} <= r <= {self.l1 + self.l2:.3g} m)")
        self.q0 = np.zeros(self.n)
        self.x0 = np.zeros(2)
        self._sample_k = -1
        self.ik_failures = 0
        self._q_ref = np.zeros(self.n)
        self._qd_ref = np.zeros(self.n)

    def _joint2_origin(self) -> Vec:
        q = np.zeros(self.n)
        if "link2" in self.model.frame_names:
            return kin.planar_pose(self.model, q, "link2")[:2]
        raise ValueError("kinematic_joint: task_line_ik needs a frame 'link2' (the second link) in the URDF")

    def reset(self) -> None:
        super().reset()
        self._sample_k = -1

    def _ik_reference(self, t: float) -> None:
        """001 Task 3: sampled q_ref by inverse kinematics, q̇_ref by eq. (26) (zero at i = 0)."""
        g: JointKinematicGains = self.gains
        k = math.floor((t - g.start_time) / g.reference_dt + 1e-9) if t >= g.start_time else -1
        if k == self._sample_k:
            return
        s, _ = cubic_timing(max(k, 0) * g.reference_dt, g.duration)
        x = self.x0 + s * (np.asarray(g.goal, dtype=float) - self.x0)
        try:
            q_new = kin.ik_planar_2r(float(x[0]), float(x[1]), self.l1, self.l2, g.elbow)
        except ValueError:  # this point of the line is out of reach: the reference waits at the last one
            self.ik_failures += 1
            q_new = self._q_ref.copy()
        q_new = self.q0 + kin.wrap_angle(q_new - self.q0)
        if self._sample_k < 0 or k <= 0:
            self._qd_ref = np.zeros(self.n)
        else:
            self._qd_ref = (q_new - self._q_ref) / g.reference_dt
        self._q_ref = q_new
        self._sample_k = k

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        g: JointKinematicGains = self.gains
        dt = self._dt(t)
        if not self._started:
            self._started = True
            self.q0 = q.copy()
            self.x0 = self.tip(q)
            self._sample_k = -1
            self._q_ref = q.copy()
        if g.path == "joint_cubic":
            s, sd = cubic_timing(t - g.start_time, g.duration)
            d = np.asarray(g.goal, dtype=float) - self.q0
            ref.set_joint(self.q0 + s * d, sd * d)
        elif g.path == "task_line_ik":
            self._ik_reference(t)
            ref.set_joint(self._q_ref, self._qd_ref)
        u = ref.qd + self.kp * (ref.q - q)
        return self._stops(np.asarray(u, dtype=float), q, dt)

    def status(self) -> dict[str, float]:
        return {"stop_hits": float(self.stop_hits), "ik_failures": float(self.ik_failures)}


# --- kinematic_cartesian --------------------------------------------------------------------------------------


@register("kinematic_cartesian")
class KinematicCartesian(_KinematicBase):
    """q̇ = K(J) (ẋ_d + K_p (x_d − x)) for the tip position in the arm's plane.

    ``inverse``: J^{-1} for a square J, J^# for a redundant arm (001 eq. (30), 003 (3.70));
    ``dls``: the damped least-squares inverse whose damping is zero away from singularities
    (002 eq. (11)); ``transpose``: q̇ = J^T K_p e (003 (3.76)). For redundant arms a null-space
    gradient step (002 eq. (15)) can raise the manipulability or centre the joints.

    References:
        001 Task 4, eqs. (27)-(31); 002 §2.3-§2.4.
    """

    Gains = CartesianKinematicGains
    cartesian = True

    def __init__(self, model: RobotModel, gains: CartesianKinematicGains | None = None) -> None:
        super().__init__(model, gains)
        g: CartesianKinematicGains = self.gains
        self.kp = per_component(g.kp, 2, f"{self.name}: gains.kp")
        self.path = _TaskPath(g, self.name)
        self.range_lo: Vec | None = self.q_min
        self.range_hi: Vec | None = self.q_max
        if g.null_space == "joint_range" and (self.q_min is None or self.q_max is None):
            self.range_lo = np.asarray(model.lower_limit, dtype=float)
            self.range_hi = np.asarray(model.upper_limit, dtype=float)
        self.x_d = np.zeros(2)
        self.error = np.zeros(2)
        self.t0 = 0.0

    def begin(self, t: float, q: Vec) -> None:
        self.path.begin(self.tip(q))
        self.t0 = self.gains.start_time

    def desired(self, t: float, ref: Reference) -> tuple[Vec, Vec]:
        return self.path.sample(t - self.t0, ref)

    def task_velocity(self, t: float, q: Vec, x: Vec, x_d: Vec, xd_d: Vec) -> Vec:
        """Commanded task velocity ẋ_c = ẋ_d + K (x_d − x), 001 eq. (27)."""
        return np.asarray(xd_d + self.kp * (x_d - x), dtype=float)

    def resolve(self, J: Vec, xc: Vec, e: Vec, q: Vec) -> Vec:
        g: CartesianKinematicGains = self.gains
        if g.inverse == "transpose":
            u = J.T @ (self.kp * e)
        elif g.inverse == "inverse":
            u = rd.pinv(J) @ xc
        else:
            u = rd.adaptive_dls_pinv(J, g.damping_epsilon, g.damping) @ xc
        if g.null_space != "none" and J.shape[1] > J.shape[0]:
            if g.null_space == "manipulability":
                _, grad = rd.manipulability_objective(self.tip_jacobian, q)
                qd0 = g.null_gain * grad
            else:
                lo = self.range_lo if self.range_lo is not None else -np.full(self.n, math.pi)
                hi = self.range_hi if self.range_hi is not None else np.full(self.n, math.pi)
                qd0 = -g.null_gain * rd.joint_range_objective(q, lo, hi)[1]
            u = u + rd.null_space_projector(J) @ qd0
        return np.asarray(u, dtype=float)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        dt = self._dt(t)
        if not self._started:
            self._started = True
            self.begin(t, q)
        x = self.tip(q)
        x_d, xd_d = self.desired(t, ref)
        self.x_d = x_d
        self.error = x_d - x
        xc = self.task_velocity(t, q, x, x_d, xd_d)
        u = self.resolve(self.tip_jacobian(q), xc, self.error, q)
        return self._stops(u, q, dt)

    def status(self) -> dict[str, float]:
        return {"task_error": float(np.linalg.norm(self.error)), "stop_hits": float(self.stop_hits)}


def per_component(values: tuple[float, ...], m: int, what: str) -> Vec:
    """A gain per task component: one value for all, or exactly ``m``."""
    arr = np.asarray(values, dtype=float).reshape(-1)
    if arr.shape[0] == 1:
        return np.full(m, float(arr[0]))
    if arr.shape[0] != m:
        raise ValueError(f"{what}: expected 1 or {m} values, got {arr.shape[0]}")
    return arr


# --- kinematic_obstacle_avoidance ------------------------------------------------------------------------------


@register("kinematic_obstacle_avoidance")
class KinematicObstacleAvoidance(KinematicCartesian):
    """001 Task 5: reactive avoidance of a point-like obstacle by a velocity force field.

    With d the distance of the tip from the obstacle's surface and θ the direction from the tip to
    the obstacle, while d < interact_limit and the obstacle is ahead (|movement_dir − θ| <= 90°,
    movement_dir = direction of ẋ_ref):

        ẋ_c = ẋ_ref + move_speed · c·l/(d + l) · ( sin θ, −cos θ )      (eq. (35))

    (move_speed = |ẋ_ref| (33), c = force_field_constant, l = force_field_limit): the tip is pushed
    sideways, to the right of the line towards the obstacle ("below" it in 001's figures), and the
    P term of Task 4 is off so that it does not pull the tip back into the obstacle. Once the
    obstacle is behind (|movement_dir − θ| > 90°) the tip merges back with the same field
    ("identical to equation (35)"), so it keeps circling the obstacle on the side it took; out of
    the interaction zone Task 4's tracking takes over again. If d < stop_limit (eq. (37)) the rest
    of the reference becomes the current point with zero velocity: the robot stops there.

    References:
        001 Task 5, eqs. (32)-(37).
    """

    Gains = ObstacleAvoidanceGains

    def __init__(self, model: RobotModel, gains: ObstacleAvoidanceGains | None = None) -> None:
        super().__init__(model, gains)
        g: ObstacleAvoidanceGains = self.gains
        if len(g.obstacle) not in (0, 2):
            raise ValueError(f"{self.name}: gains.obstacle must be () or (x, y), got {g.obstacle}")
        self.obstacle = np.asarray(g.obstacle, dtype=float) if g.obstacle else None
        self.stopped_at: Vec | None = None
        self.stop_time = -1.0
        self.avoiding_steps = 0
        self.merging_steps = 0
        self.min_distance = math.inf

    def reset(self) -> None:
        super().reset()
        self.stopped_at = None
        self.stop_time = -1.0
        self.avoiding_steps = 0
        self.merging_steps = 0
        self.min_distance = math.inf

    def desired(self, t: float, ref: Reference) -> tuple[Vec, Vec]:
        if self.stopped_at is not None:
            return self.stopped_at.copy(), np.zeros(2)
        return super().desired(t, ref)

    def task_velocity(self, t: float, q: Vec, x: Vec, x_d: Vec, xd_d: Vec) -> Vec:
        g: ObstacleAvoidanceGains = self.gains
        if self.obstacle is None or self.stopped_at is not None:
            return super().task_velocity(t, q, x, x_d, xd_d)
        to_obs = self.obstacle - x
        d = float(np.linalg.norm(to_obs)) - g.obstacle_radius
        self.min_distance = min(self.min_distance, d)
        if d < g.stop_limit:
            self.stopped_at = x.copy()
            self.stop_time = t
            self.x_d = x.copy()
            return np.zeros(2)
        speed = float(np.linalg.norm(xd_d))
        if d >= g.interact_limit or speed == 0.0:
            return super().task_velocity(t, q, x, x_d, xd_d)
        theta = math.atan2(float(to_obs[1]), float(to_obs[0]))
        movement_dir = math.atan2(float(xd_d[1]), float(xd_d[0]))
        if abs(float(kin.wrap_angle(movement_dir - theta))) > math.pi / 2:
            self.merging_steps += 1  # obstacle behind: merging back, with the same field (eq. (35))
        else:
            self.avoiding_steps += 1
        gain = speed * g.force_field_constant * g.force_field_limit / (d + g.force_field_limit)
        return np.asarray(xd_d + gain * np.array([math.sin(theta), -math.cos(theta)]), dtype=float)

    def status(self) -> dict[str, float]:
        out = super().status()
        out.update(avoiding_steps=float(self.avoiding_steps), merging_steps=float(self.merging_steps),
                   stop_time=float(self.stop_time),
                   min_obstacle_distance=float(self.min_distance) if math.isfinite(self.min_distance) else -1.0)
        return out


# --- kinematic_task_priority ---------------------------------------------------------------------------------


@register("kinematic_task_priority")
class KinematicTaskPriority(KinematicCartesian):
    """Two tasks with strict priority: a frame's absolute angle (task 1) above the tip path (task 2).

    ṙ_1 = K_1 (φ_d − φ), ṙ_2 = ẋ_d + K_2 (x_d − x), q̇ = task_priority([J_1, J_2], [ṙ_1, ṙ_2]);
    task 2 is resolved in the null space of task 1 with a damped inverse only near an algorithmic
    singularity (where the two tasks stop being compatible), so task 1 is always exact.

    References:
        002 §2.5.1-§2.5.2 (eqs. (18)-(19)), §21.0.2.
    """

    Gains = TaskPriorityGains

    def __init__(self, model: RobotModel, gains: TaskPriorityGains | None = None) -> None:
        super().__init__(model, gains)
        g: TaskPriorityGains = self.gains
        if g.angle_frame not in model.frame_names:
            raise ValueError(f"{self.name}: gains.angle_frame '{g.angle_frame}' is not a frame of the robot")
        self.angle_error = 0.0
        self.max_angle_error = 0.0

    def reset(self) -> None:
        super().reset()
        self.max_angle_error = 0.0

    def resolve(self, J: Vec, xc: Vec, e: Vec, q: Vec) -> Vec:
        g: TaskPriorityGains = self.gains
        phi = float(kin.planar_pose(self.model, q, g.angle_frame)[2])
        J1 = kin.planar_jacobian(self.model, q, g.angle_frame)[2:3]
        self.angle_error = float(kin.wrap_angle(g.angle - phi))
        self.max_angle_error = max(self.max_angle_error, abs(self.angle_error))
        r1 = np.array([g.angle_gain * self.angle_error])
        return rd.task_priority([J1, J], [r1, xc], damping=g.damping, damping_epsilon=g.damping_epsilon)

    def status(self) -> dict[str, float]:
        out = super().status()
        out.update(angle_error=abs(self.angle_error), max_angle_error=self.max_angle_error)
        return out


# --- kinematic_sns ------------------------------------------------------------------------------------------------


@register("kinematic_sns")
class KinematicSns(KinematicCartesian):
    """Tip path under hard joint velocity bounds: SNS with time scaling of the path.

    The path runs on a virtual time τ. Each step SNS solves J q̇ = s ẋ_d(τ) + K (x_d(τ) − x) within
    the bounds (002 eq. (20)); the path then advances by τ += s·dt, so the path is slowed down exactly
    where (and as much as) the bounds demand and keeps its nominal timing elsewhere.

    References:
        002 §2.6, eq. (20), §2.6.2.
    """

    Gains = SnsGains

    def __init__(self, model: RobotModel, gains: SnsGains | None = None) -> None:
        super().__init__(model, gains)
        g: SnsGains = self.gains
        if g.path == "reference":
            raise ValueError(f"{self.name}: needs its own path (task_line or circle) to scale its timing")
        self.v_max = self.gain(g.velocity_limit, "velocity_limit")
        self.tau = 0.0
        self.scale = 1.0
        self.min_scale = 1.0
        self.scaled_steps = 0
        self.done_time = -1.0

    def reset(self) -> None:
        super().reset()
        self.tau = 0.0
        self.scale = self.min_scale = 1.0
        self.scaled_steps = 0
        self.done_time = -1.0

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        g: SnsGains = self.gains
        dt = self._dt(t)
        if not self._started:
            self._started = True
            self.begin(t, q)
            self.tau = 0.0
        x = self.tip(q)
        x_d, xd_d = self.path.sample(self.tau, ref)
        self.x_d = x_d
        self.error = x_d - x
        if self.q_min is not None and self.q_max is not None:
            lo, hi = rd.velocity_bounds(q, self.q_min, self.q_max, self.v_max, dt)
        else:
            lo, hi = -self.v_max, self.v_max.copy()
        res = rd.sns_velocity(self.tip_jacobian(q), xd_d, lo, hi, bias=self.kp * self.error)
        self.scale = res.scale
        if t >= g.start_time:
            self.tau += res.scale * dt
            if res.scale < 1.0:
                self.scaled_steps += 1
                self.min_scale = min(self.min_scale, res.scale)
        if self.done_time < 0.0 and self.tau >= g.duration:
            self.done_time = t
        return res.command

    def status(self) -> dict[str, float]:
        out = super().status()
        out.update(sns_scale=self.scale, sns_min_scale=self.min_scale, sns_scaled_steps=float(self.scaled_steps),
                   path_progress=min(1.0, self.tau / self.gains.duration), path_done_time=self.done_time)
        return out
