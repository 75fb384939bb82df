"""Pure pybullet simulation core of rc2 (no ROS): one robot, static obstacles, actuators, disturbances.

:class:`Simulation` owns a private pybullet ``DIRECT`` client (every call passes ``physicsClientId``
so several simulations coexist in one process) and is set up so that pybullet integrates exactly
the rigid-body model Pinocchio builds from the same URDF:

- the URDF is loaded with ``URDF_USE_INERTIA_FROM_FILE`` (pybullet would otherwise recompute
  inertias from the collision shapes);
- the default velocity motors are disabled (``VELOCITY_CONTROL`` with zero force);
- link linear/angular damping and joint damping are zero;
- the time step is ``dt``; pybullet's multibody integrator is semi-implicit Euler,
  ``qd_{k+1} = qd_k + dt FD(q_k, qd_k, tau_k)``, ``q_{k+1} = q_k + dt qd_{k+1}``.

Friction is never pybullet's: it is the explicit joint torque of :class:`rc2_core.friction.Friction`,
``tau_f = -F_v qd - F_c tanh(qd / v_s)`` (002 eqs. (47)-(49), (174)), evaluated at the velocity at
the start of the step and added to the actuator torque (the same model a momentum residual uses).
The reported *applied effort* is the actuator torque after the URDF effort clamp and any actuator
fault, friction excluded.

Command modes:

- ``torque``: the command is the joint torque/force.
- ``velocity``: ideal kinematic joint-velocity tracking (a velocity-commanded robot): the command,
  clamped to the URDF velocity limit, becomes the joint velocity, ``q += dt qd`` (stopped at the
  URDF position limits). The applied effort reported is the inverse-dynamics torque of that motion.
- ``velocity_pd``: a torque robot behind an inner PD loop on joint velocity with gravity
  compensation, 001 Task 2, eqs. (18)-(23):
  ``tau = Kp (qd_ref - qd) + Kd (d qd_ref/dt - d qd/dt) + g(q)``, derivatives by backward
  differences over one step (zero on the first step, eqs. (20)-(21)); default gains in
  :data:`VELOCITY_PD_KP_DEFAULT` (see the note there on why not eq. (24)'s).

References:
    001 Task 1 (2R simulator), Task 2 eqs. (18)-(24) (velocity PD loop and its gains);
    002 eq. (174) (friction and actuator faults).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rc2_core.friction import DEFAULT_COULOMB_SMOOTHING, Friction
from rc2_sim._pybullet import pb
from rc2_sim.actuators import DcMotor, ElasticTransmission
from rc2_sim.camera import PinholeCamera, pose_matrix
from rc2_sim.contact import (
    Contact,
    ContactPoint,
    Environment,
    ForceTorqueSensor,
    Surface,
    explicit_force,
    wrench_in_frame,
)
from rc2_sim.faults import ActuatorFault
from rc2_sim.targets import PlanarTarget, TargetBodies

COMMAND_MODES = ("torque", "velocity", "velocity_pd")
SAFE_BEHAVIOURS = ("hold", "zero_torque", "brake")
OBSTACLE_SHAPES = ("box", "sphere", "cylinder")
WRENCH_FRAMES = ("world", "link")

# 001 Task 2, eq. (24) tuned the velocity loop of the 2R arm in continuous time (ode45):
# kp = (1250, 380), kd = (0.05, 0.02). Sampled at 1 kHz those gains are unstable (the eigenvalues of
# dt M^-1 Kp exceed 2 with the arm stretched, and the backward-difference derivative of the measured
# velocity adds a lag), so the simulator's defaults are kp = (200, 30), kd = 0: stable over the whole
# workspace of planar_2r at 1 kHz, a 1 deg/s step settles within 2 % in <= 0.06 s. Further joints reuse
# the joint-2 value.
VELOCITY_PD_KP_001 = (1250.0, 380.0)
VELOCITY_PD_KD_001 = (0.05, 0.02)
VELOCITY_PD_KP_DEFAULT = (200.0, 30.0)
VELOCITY_PD_KD_DEFAULT = (0.0, 0.0)

Vec = NDArray[np.float64]


def _vec3(v: Sequence[float], what: str) -> tuple[float, float, float]:
    if len(v) != 3 or not all(math.isfinite(float(x)) for x in v):
        raise ValueError(f"{what} must be 3 finite numbers, got {list(v)}")
    return (float(v[0]), float(v[1]), float(v[2]))


@dataclass(frozen=True)
class Obstacle:
    """A static obstacle (fixed in the world, with collision and a visual shape).

    Attributes:
        name: label (for messages only).
        shape: ``box`` | ``sphere`` | ``cylinder`` (cylinder axis along world z).
        position: centre in the world [m].
        size: box full sizes along x, y, z [m].
        radius: sphere/cylinder radius [m].
        length: cylinder length [m].
        rgba: colour.
    """

    name: str
    shape: str
    position: tuple[float, float, float]
    size: tuple[float, float, float] = (0.1, 0.1, 0.1)
    radius: float = 0.05
    length: float = 0.1
    rgba: tuple[float, float, float, float] = (0.8, 0.1, 0.1, 1.0)

    def __post_init__(self) -> None:
        if self.shape not in OBSTACLE_SHAPES:
            raise ValueError(f"obstacle '{self.name}': shape {self.shape!r} is not one of {list(OBSTACLE_SHAPES)}")
        _vec3(self.position, f"obstacle '{self.name}' position")
        if self.shape == "box" and not all(s > 0 for s in _vec3(self.size, f"obstacle '{self.name}' size")):
            raise ValueError(f"obstacle '{self.name}': box sizes must be > 0, got {list(self.size)}")
        if self.shape in ("sphere", "cylinder") and not self.radius > 0:
            raise ValueError(f"obstacle '{self.name}': radius must be > 0, got {self.radius}")
        if self.shape == "cylinder" and not self.length > 0:
            raise ValueError(f"obstacle '{self.name}': length must be > 0, got {self.length}")


@dataclass(frozen=True)
class ExternalWrench:
    """A wrench applied to one robot link while ``start_s <= t < end_s`` (sim time).

    Attributes:
        link: URDF link name.
        force: force [N], expressed in the world frame (``frame="world"``) or in the URDF link
            frame (``frame="link"``, i.e. rotating with the link).
        point: application point in the URDF link frame [m].
        torque: additional pure moment [N m], expressed in the same frame as ``force``.
        frame: ``world`` | ``link``.
        start_s, end_s: active time window [s].
    """

    link: str
    force: tuple[float, float, float]
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame: str = "world"
    start_s: float = 0.0
    end_s: float = math.inf

    def __post_init__(self) -> None:
        if self.frame not in WRENCH_FRAMES:
            raise ValueError(f"wrench frame {self.frame!r} is not one of {list(WRENCH_FRAMES)}")
        _vec3(self.force, "wrench force")
        _vec3(self.point, "wrench point")
        _vec3(self.torque, "wrench torque")
        if math.isnan(self.start_s) or math.isnan(self.end_s):
            raise ValueError("wrench start_s/end_s must not be NaN")

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end_s


@dataclass(frozen=True)
class WrenchReport:
    """The external wrench that acted on the robot during a step (ground truth).

    Attributes:
        link: the link that received the largest force ("" when none).
        force: total external force on the robot in the world frame [N].
        torque: total moment about the origin of ``link``'s URDF frame, world frame [N m].
    """

    link: str
    force: Vec
    torque: Vec


@dataclass
class StepResult:
    """What happened in one step.

    Attributes:
        effort: actuator torque actually applied (after clamp and fault, friction excluded), (n,).
        friction: friction torque applied, (n,).
        clamped: per joint, True where the command was clamped to the URDF limit, (n,).
        safe: True when a safe behaviour replaced the command.
        wrench: external wrench acting on the robot during the step.
    """

    effort: Vec
    friction: Vec
    clamped: NDArray[np.bool_]
    safe: bool
    wrench: WrenchReport


@dataclass(frozen=True)
class SafetyGains:
    """Gains of the safe behaviours of torque robots.

    Attributes:
        hold_kp: position gain of ``hold`` [N m/rad], ``tau = g(q) + kp (q_hold - q) - kd qd``.
        hold_kd: damping gain of ``hold`` [N m s/rad].
        brake_damping: viscous gain of ``brake`` [N m s/rad], ``tau = -b qd``.
    """

    hold_kp: float = 200.0
    hold_kd: float = 30.0
    brake_damping: float = 10.0


def _per_joint(values: Sequence[float], n: int, default: float, what: str) -> Vec:
    if len(values) == 0:
        return np.full(n, default)
    if len(values) == 1:
        return np.full(n, float(values[0]))
    if len(values) != n:
        raise ValueError(f"{what}: expected {n} values (or 1, or none), got {len(values)}")
    out = np.array([float(v) for v in values])
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{what}: values must be finite, got {list(values)}")
    return out


@dataclass
class _Joint:
    index: int
    name: str
    kind: int
    lower: float
    upper: float
    effort: float
    velocity: float


@dataclass
class Simulation:
    """A robot in a private pybullet world.

    Args:
        urdf_path: robot URDF.
        dt: time step [s].
        gravity: world gravity [m/s^2].
        command_mode: ``torque`` | ``velocity`` | ``velocity_pd``.
        viscous_friction: F_v per joint [N m s/rad or N s/m] (empty: 0; one value: every joint).
        coulomb_friction: F_c per joint [N m or N] (same rules).
        coulomb_smoothing: tanh smoothing velocity of the Coulomb term [rad/s or m/s].
        obstacles: static obstacles.
        velocity_pd_kp, velocity_pd_kd: inner velocity-loop gains (empty: VELOCITY_PD_KP/KD_DEFAULT).
        initial_position, initial_velocity: initial state (empty: zeros, clipped into the limits).
        safety: gains of the safe behaviours.
        fixed_base: load the URDF with a fixed base.
        environment: compliant environment (surfaces, robot contact points, contact model), see
            :mod:`rc2_sim.contact`; None = free space.
        ft_sensor: a force/torque sensor (:class:`rc2_sim.contact.ForceTorqueSensor`) or None.
        targets: visual targets for the camera (``rc2_sim.targets``), movable with
            ``target_bodies[i].set_pose``.
        actuator: DC motors with a current loop between the (clamped) torque and the joints
            (:class:`rc2_sim.actuators.DcMotor`, 003 ch. 5), or None = ideal (the torque acts at once).
        elastic: elastic joints (:class:`rc2_sim.actuators.ElasticTransmission`): the (motor) torque drives
            motors that reach the links through springs; None = rigid. Call :meth:`reset` after setting it.

    Raises:
        ValueError: a bad argument (message says which and why).
    """

    urdf_path: str | Path
    dt: float = 1e-3
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    command_mode: str = "torque"
    viscous_friction: Sequence[float] = ()
    coulomb_friction: Sequence[float] = ()
    coulomb_smoothing: float = DEFAULT_COULOMB_SMOOTHING
    obstacles: Sequence[Obstacle] = ()
    velocity_pd_kp: Sequence[float] = ()
    velocity_pd_kd: Sequence[float] = ()
    initial_position: Sequence[float] = ()
    initial_velocity: Sequence[float] = ()
    safety: SafetyGains = field(default_factory=SafetyGains)
    fixed_base: bool = True
    environment: Environment | None = None
    ft_sensor: ForceTorqueSensor | None = None
    targets: Sequence[PlanarTarget] = ()
    actuator: DcMotor | None = None
    elastic: ElasticTransmission | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"time step dt = {self.dt} must be > 0")
        if self.command_mode not in COMMAND_MODES:
            raise ValueError(f"command mode {self.command_mode!r} is not one of {list(COMMAND_MODES)}")
        if not Path(self.urdf_path).is_file():
            raise ValueError(f"URDF {self.urdf_path} not found")
        self.client: int = pb.connect(pb.DIRECT)
        c = self.client
        pb.setGravity(*_vec3(self.gravity, "gravity"), physicsClientId=c)
        pb.setTimeStep(self.dt, physicsClientId=c)
        self.robot: int = pb.loadURDF(str(self.urdf_path), useFixedBase=self.fixed_base,
                                      flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        self._joints: list[_Joint] = []
        self.link_names: list[str] = [pb.getBodyInfo(self.robot, physicsClientId=c)[0].decode()]
        self._link_index: dict[str, int] = {self.link_names[0]: -1}
        for j in range(pb.getNumJoints(self.robot, physicsClientId=c)):
            info = pb.getJointInfo(self.robot, j, physicsClientId=c)
            link = info[12].decode()
            self.link_names.append(link)
            self._link_index[link] = j
            if info[2] in (pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC):
                self._joints.append(_Joint(j, info[1].decode(), info[2], float(info[8]), float(info[9]),
                                           float(info[10]), float(info[11])))
        for j in range(-1, pb.getNumJoints(self.robot, physicsClientId=c)):
            pb.changeDynamics(self.robot, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                              physicsClientId=c)
        self._idx = [jt.index for jt in self._joints]
        self.n = len(self._joints)
        if self.n == 0:
            raise ValueError(f"URDF {self.urdf_path} has no revolute or prismatic joint")
        pb.setJointMotorControlArray(self.robot, self._idx, pb.VELOCITY_CONTROL, forces=[0.0] * self.n,
                                     physicsClientId=c)
        self.joint_names: list[str] = [jt.name for jt in self._joints]
        self.effort_limit: Vec = np.array([jt.effort if jt.effort > 0 else np.inf for jt in self._joints])
        self.velocity_limit: Vec = np.array([jt.velocity if jt.velocity > 0 else np.inf for jt in self._joints])
        has_limits = [jt.lower < jt.upper for jt in self._joints]
        self.lower_limit: Vec = np.array([jt.lower if ok else -np.inf for jt, ok in zip(self._joints, has_limits)])
        self.upper_limit: Vec = np.array([jt.upper if ok else np.inf for jt, ok in zip(self._joints, has_limits)])
        self.friction = Friction(_per_joint(self.viscous_friction, self.n, 0.0, "viscous_friction"),
                                 _per_joint(self.coulomb_friction, self.n, 0.0, "coulomb_friction"),
                                 self.coulomb_smoothing)
        kp_default = [VELOCITY_PD_KP_DEFAULT[min(i, 1)] for i in range(self.n)]
        kd_default = [VELOCITY_PD_KD_DEFAULT[min(i, 1)] for i in range(self.n)]
        self.kp_vel: Vec = (np.array(kp_default) if len(self.velocity_pd_kp) == 0
                            else _per_joint(self.velocity_pd_kp, self.n, 0.0, "velocity_pd.kp"))
        self.kd_vel: Vec = (np.array(kd_default) if len(self.velocity_pd_kd) == 0
                            else _per_joint(self.velocity_pd_kd, self.n, 0.0, "velocity_pd.kd"))
        self.q0: Vec = _per_joint(self.initial_position, self.n, 0.0, "initial_position")
        if len(self.initial_position) == 0:
            self.q0 = np.clip(self.q0, self.lower_limit, self.upper_limit)
        self.qd0: Vec = _per_joint(self.initial_velocity, self.n, 0.0, "initial_velocity")
        if np.any(self.q0 < self.lower_limit) or np.any(self.q0 > self.upper_limit):
            raise ValueError(f"initial_position {self.q0.tolist()} is outside the joint limits "
                             f"[{self.lower_limit.tolist()}, {self.upper_limit.tolist()}]")
        self._obstacle_ids = [self._add_obstacle(o) for o in self.obstacles]
        self._contacts: list[Contact] = []
        self._contacts_k: int = -1
        self._setup_environment()
        self.target_bodies: list[TargetBodies] = [TargetBodies(c, t) for t in self.targets]
        self._zero_n: Vec = np.zeros(self.n)
        self._friction_zero = self.friction.is_zero
        self._no_wrench = WrenchReport("", np.zeros(3), np.zeros(3))
        self.faults: list[ActuatorFault] = []
        self.wrenches: dict[str, ExternalWrench] = {}
        if self.actuator is not None and self.actuator.n != self.n:
            raise ValueError(f"actuator: built for {self.actuator.n} joints, the robot has {self.n}")
        if self.elastic is not None and self.elastic.n != self.n:
            raise ValueError(f"elastic: built for {self.elastic.n} joints, the robot has {self.n}")
        self.k = 0
        self.reset()

    # --- set-up ---------------------------------------------------------------------------------

    def _add_obstacle(self, o: Obstacle) -> int:
        c = self.client
        if o.shape == "box":
            half = [0.5 * s for s in o.size]
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=list(o.rgba), physicsClientId=c)
        elif o.shape == "sphere":
            col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=o.radius, physicsClientId=c)
            vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=o.radius, rgbaColor=list(o.rgba), physicsClientId=c)
        else:
            col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=o.radius, height=o.length, physicsClientId=c)
            vis = pb.createVisualShape(pb.GEOM_CYLINDER, radius=o.radius, length=o.length, rgbaColor=list(o.rgba),
                                       physicsClientId=c)
        return int(pb.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
                                      basePosition=list(o.position), physicsClientId=c))

    def _setup_environment(self) -> None:
        """Resolve contact points and the sensor; build pybullet bodies for the ``pybullet`` model."""
        env = self.environment
        self._explicit = env is not None and env.model == "explicit" and len(env.surfaces) > 0
        self._surface_ids: list[int] = []
        self._surface_of_body: dict[int, str] = {}
        self._points: list[tuple[str, int, Vec]] = []
        if env is not None:
            points = env.points
            if not points:
                if "tip" not in self._link_index:
                    raise ValueError("environment: no contact points given and the robot has no 'tip' link")
                points = (ContactPoint("tip"),)
            for cp in points:
                self._points.append((cp.link, self.link_index(cp.link), np.array(cp.offset, dtype=float)))
            if env.model == "pybullet":
                for s in env.surfaces:
                    body = self._add_surface_body(s)
                    self._surface_ids.append(body)
                    self._surface_of_body[body] = s.name
        self._ft_links: set[str] = set()
        self._rng = np.random.default_rng(self.ft_sensor.seed if self.ft_sensor else 0)
        if self.ft_sensor is not None:
            root = self.link_index(self.ft_sensor.link)
            parent = {j: int(pb.getJointInfo(self.robot, j, physicsClientId=self.client)[16])
                      for j in range(pb.getNumJoints(self.robot, physicsClientId=self.client))}
            for name, i in self._link_index.items():
                k = i
                while k != -1 and k != root:
                    k = parent[k]
                if k == root:
                    self._ft_links.add(name)
            self._T_link_sensor = pose_matrix(self.ft_sensor.xyz, self.ft_sensor.rpy)
            self._ft_bias = np.array(self.ft_sensor.bias, dtype=float) if self.ft_sensor.bias else np.zeros(6)

    def _add_surface_body(self, s: Surface) -> int:
        """A static pybullet body for a surface of the ``pybullet`` contact model."""
        c = self.client
        if s.shape == "plane":
            col = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        elif s.shape == "box":
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.5 * v for v in s.size], physicsClientId=c)
        else:
            col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=s.radius, physicsClientId=c)
        qx, qy, qz, qw = pb.getQuaternionFromEuler(list(s.rpy))
        body = int(pb.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col, basePosition=list(s.position),
                                      baseOrientation=[qx, qy, qz, qw], physicsClientId=c))
        pb.changeDynamics(body, -1, contactStiffness=max(s.stiffness, 1e-9), contactDamping=s.damping,
                          lateralFriction=s.friction, physicsClientId=c)
        return body

    # --- contact and force sensing ------------------------------------------------------------------

    def _point_state(self, link_i: int, offset: Vec) -> tuple[Vec, Vec]:
        """World position and velocity of a point fixed in a link (offset in the URDF link frame)."""
        c = self.client
        if link_i < 0:
            pos, orn = pb.getBasePositionAndOrientation(self.robot, physicsClientId=c)
            R = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
            return np.array(pos) + R @ offset, np.zeros(3)
        st = pb.getLinkState(self.robot, link_i, computeLinkVelocity=1, computeForwardKinematics=True,
                             physicsClientId=c)
        R = np.array(pb.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        p = np.array(st[4]) + R @ offset
        v = np.array(st[6]) + np.cross(np.array(st[7]), p - np.array(st[0]))  # st[6] is the CoM velocity
        return p, v

    def current_contacts(self) -> list[Contact]:
        """Contacts with the environment at the current state k (ground truth).

        Explicit model: the forces of :func:`rc2_sim.contact.explicit_force` evaluated at state k,
        i.e. exactly those that act during the step k -> k+1. pybullet model: the contacts pybullet
        found in the last step, with the environment's bodies only.
        """
        if self._contacts_k == self.k:
            return self._contacts
        out: list[Contact] = []
        env = self.environment
        if env is not None and self._explicit:
            for link, i, offset in self._points:
                p, v = self._point_state(i, offset)
                for s in env.surfaces:
                    res = explicit_force(s, p, v)
                    if res is not None:
                        f, n, delta, rate = res
                        out.append(Contact(s.name, link, p, f, n, delta, rate))
        elif self._surface_ids:
            for cp in pb.getContactPoints(bodyA=self.robot, physicsClientId=self.client):
                if cp[2] not in self._surface_of_body:
                    continue
                n = np.array(cp[7])  # pybullet: normal on B, pointing from B towards A (the robot)
                f = cp[9] * n + cp[10] * np.array(cp[11]) + cp[12] * np.array(cp[13])
                out.append(Contact(self._surface_of_body[cp[2]], self.link_names[cp[3] + 1], np.array(cp[5]), f, n,
                                   max(0.0, -float(cp[8])), 0.0))
        self._contacts, self._contacts_k = out, self.k
        return out

    def _apply_contact_forces(self) -> list[tuple[str, Vec, Vec, Vec]]:
        """Apply the explicit contact forces of the current state; return them as wrench items."""
        items: list[tuple[str, Vec, Vec, Vec]] = []
        for ct in self.current_contacts():
            if np.any(ct.force != 0.0):
                pb.applyExternalForce(self.robot, self.link_index(ct.link), ct.force.tolist(), ct.point.tolist(),
                                      pb.WORLD_FRAME, physicsClientId=self.client)
                items.append((ct.link, ct.force, ct.point, np.zeros(3)))
        return items

    def ft_pose(self) -> NDArray[np.float64]:
        """4x4 world pose of the force/torque sensor frame at the current state."""
        if self.ft_sensor is None:
            raise ValueError("no force/torque sensor configured")
        return self.link_pose(self.ft_sensor.link) @ self._T_link_sensor

    def ft_wrench(self, noisy: bool = True) -> Vec:
        """Force/torque sensor reading at the current state, (6,) [fx, fy, fz, mx, my, mz] in the sensor frame.

        The wrench the environment exerts on the sensor's link and its descendants, moment about
        the sensor origin; plus bias and noise when ``noisy`` (each call draws new noise).
        """
        if self.ft_sensor is None:
            raise ValueError("no force/torque sensor configured")
        beyond = [ct for ct in self.current_contacts() if ct.link in self._ft_links]
        w = wrench_in_frame(self.ft_pose(), beyond)
        if noisy:
            w += self._ft_bias
            s = self.ft_sensor
            if s.noise_force > 0 or s.noise_torque > 0:
                w += self._rng.standard_normal(6) * np.array([s.noise_force] * 3 + [s.noise_torque] * 3)
        return w

    def close(self) -> None:
        """Disconnect the pybullet client (idempotent)."""
        if self.client >= 0:
            try:
                pb.disconnect(physicsClientId=self.client)
            except pb.error:
                pass
            self.client = -1

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def reset(self, q: Sequence[float] | Vec | None = None, qd: Sequence[float] | Vec | None = None) -> None:
        """Put the robot at ``q``, ``qd`` (default: the initial state); time is not changed."""
        q_arr = self.q0 if q is None else np.asarray(q, dtype=float)
        qd_arr = self.qd0 if qd is None else np.asarray(qd, dtype=float)
        if q_arr.shape != (self.n,) or qd_arr.shape != (self.n,):
            raise ValueError(f"reset: q and qd must have {self.n} entries")
        for i, j in enumerate(self._idx):
            pb.resetJointState(self.robot, j, float(q_arr[i]), float(qd_arr[i]), physicsClientId=self.client)
        self.q: Vec = q_arr.copy()
        self.qd: Vec = qd_arr.copy()
        self._qd_ref_prev: Vec | None = None
        self._qd_prev: Vec | None = None
        self._q_hold: Vec | None = None
        self._last_wrench = self._no_wrench
        self._contacts_k = -1
        if self.actuator is not None:
            self.actuator.reset()
        if self.elastic is not None:
            self.elastic.reset(self.q, self.qd, self.gravity_torque(self.q))

    @property
    def t(self) -> float:
        """Sim time of the current state, ``k dt`` [s]."""
        return self.k * self.dt

    def link_index(self, link: str) -> int:
        """pybullet link index of a URDF link name (-1 for the base)."""
        if link not in self._link_index:
            raise ValueError(f"unknown link '{link}' (links: {', '.join(self.link_names)})")
        return self._link_index[link]

    def link_pose(self, link: str) -> NDArray[np.float64]:
        """4x4 world pose of a URDF link frame (not pybullet's inertial frame)."""
        i = self.link_index(link)
        if i < 0:
            pos, orn = pb.getBasePositionAndOrientation(self.robot, physicsClientId=self.client)
        else:
            st = pb.getLinkState(self.robot, i, computeForwardKinematics=True, physicsClientId=self.client)
            pos, orn = st[4], st[5]
        T = np.eye(4)
        T[:3, :3] = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        T[:3, 3] = pos
        return T

    # --- models used by the actuators -------------------------------------------------------------

    def inverse_dynamics(self, q: Vec, qd: Vec, qdd: Vec) -> Vec:
        """pybullet's rigid-body inverse dynamics (no friction) [N m or N], shape (n,)."""
        tau = pb.calculateInverseDynamics(self.robot, q.tolist(), qd.tolist(), qdd.tolist(),
                                          physicsClientId=self.client)
        return np.array(tau, dtype=float)

    def gravity_torque(self, q: Vec) -> Vec:
        """g(q) [N m or N], shape (n,)."""
        z = [0.0] * self.n
        return np.array(pb.calculateInverseDynamics(self.robot, q.tolist(), z, z, physicsClientId=self.client))

    def friction_torque(self, qd: Vec) -> Vec:
        """Friction torque acting on the joints, ``-F_v qd - F_c tanh(qd / v_s)`` (002 eq. (174))."""
        return self.friction.torque(qd)

    def add_fault(self, fault: ActuatorFault) -> None:
        if fault.joint >= self.n:
            raise ValueError(f"fault joint index {fault.joint} out of range ({self.n} joints)")
        self.faults.append(fault)

    def set_wrench(self, key: str, wrench: ExternalWrench | None) -> None:
        """Hold ``wrench`` under ``key`` until replaced (``None`` removes it)."""
        if wrench is None:
            self.wrenches.pop(key, None)
            return
        self.link_index(wrench.link)
        self.wrenches[key] = wrench

    def _apply_faults(self, u: Vec) -> Vec:
        for f in self.faults:
            u = f.apply(self.t, u)
        return u

    # --- stepping -----------------------------------------------------------------------------------

    def safe_command(self, behaviour: str) -> Vec:
        """Actuator command of a safe behaviour (torque, or velocity for the ``velocity`` mode).

        ``hold`` keeps the position where the safe behaviour began (velocity robots: zero velocity),
        ``zero_torque`` applies no torque (velocity robots: zero velocity), ``brake`` damps the motion
        with ``-b qd`` (velocity robots: zero velocity).
        """
        if behaviour not in SAFE_BEHAVIOURS:
            raise ValueError(f"safe behaviour {behaviour!r} is not one of {list(SAFE_BEHAVIOURS)}")
        if self.command_mode == "velocity":
            return np.zeros(self.n)
        if behaviour == "zero_torque":
            return np.zeros(self.n)
        if behaviour == "brake":
            return -self.safety.brake_damping * self.qd
        if self._q_hold is None:
            self._q_hold = self.q.copy()
        g = self.gravity_torque(self.q)
        return g + self.safety.hold_kp * (self._q_hold - self.q) - self.safety.hold_kd * self.qd

    def step(self, command: Sequence[float] | Vec, safe: str | None = None) -> StepResult:
        """Advance one step of ``dt`` from state k to k + 1.

        Args:
            command: shape (n,): joint torques (``torque``) or joint velocities (``velocity``,
                ``velocity_pd``). Ignored when ``safe`` is given.
            safe: a safe behaviour that replaces the command for this step (or None).

        Returns:
            StepResult of the step.

        Raises:
            ValueError: ``command`` has the wrong size or non-finite entries.
        """
        u = np.asarray(command, dtype=float)
        # one reduction catches NaN/inf anywhere; a sum of huge finite values may overflow, so only then
        # is each element checked (2e154 is a valid, if absurd, command: it is clamped, not fatal)
        if u.shape != (self.n,) or (not math.isfinite(float(u.sum())) and not np.isfinite(u).all()):
            raise ValueError(f"command must be {self.n} finite numbers, got {np.array2string(u, threshold=8)}")
        if safe is not None:
            u = self.safe_command(safe)
            tau_mode = self.command_mode != "velocity"
        else:
            self._q_hold = None
            tau_mode = self.command_mode == "torque"
        if self.command_mode == "velocity":
            return self._step_kinematic(u, safe is not None)
        if not tau_mode:  # velocity_pd: the inner loop turns the velocity reference into a torque
            qd_ref = np.clip(u, -self.velocity_limit, self.velocity_limit)
            vel_clamped = qd_ref != u
            if self._qd_ref_prev is None or self._qd_prev is None:
                d_ref, d_qd = np.zeros(self.n), np.zeros(self.n)
            else:
                d_ref, d_qd = (qd_ref - self._qd_ref_prev) / self.dt, (self.qd - self._qd_prev) / self.dt
            u = self.kp_vel * (qd_ref - self.qd) + self.kd_vel * (d_ref - d_qd) + self.gravity_torque(self.q)
            self._qd_ref_prev = qd_ref
            clamped = (np.minimum(np.maximum(u, -self.effort_limit), self.effort_limit) != u) | vel_clamped
        else:
            self._qd_ref_prev = None
        self._qd_prev = self.qd
        tau = np.minimum(np.maximum(u, -self.effort_limit), self.effort_limit)
        if tau_mode:
            clamped = tau != u
        if self.actuator is not None:  # the current loop lags the command (rc2_sim.actuators)
            tau, saturated = self.actuator.step(tau, self.dt)
            clamped = clamped | saturated
        if self.faults:
            tau = self._apply_faults(tau)
        tau_f = self._zero_n if self._friction_zero else self.friction_torque(self.qd)
        # elastic joints: the motors take the torque, the links get the spring's (tau stays the motor torque)
        tau_link = tau if self.elastic is None else self.elastic.step(tau, self.q, self.dt)
        c = self.client
        pb.setJointMotorControlArray(self.robot, self._idx, pb.TORQUE_CONTROL, forces=(tau_link + tau_f).tolist(),
                                     physicsClientId=c)
        scripted = self._apply_wrenches() if self.wrenches else []
        if self._explicit:
            scripted += self._apply_contact_forces()
        # link origins at the start of the step: wrench moments are taken about them (contact points
        # are found at the start of the step too); only needed when something can touch the robot
        origins = self._link_origins() if (scripted or self._obstacle_ids or self._surface_ids) else {}
        pb.stepSimulation(physicsClientId=c)
        self._read_state()
        self.k += 1
        self._last_wrench = self._wrench_report(scripted, origins) if origins else self._no_wrench
        return StepResult(tau, tau_f, clamped, safe is not None, self._last_wrench)

    def _step_kinematic(self, u: Vec, safe: bool) -> StepResult:
        qd_cmd = np.clip(u, -self.velocity_limit, self.velocity_limit)
        clamped = qd_cmd != u
        qd_cmd = self._apply_faults(qd_cmd)
        q_free = self.q + self.dt * qd_cmd
        q_new = np.clip(q_free, self.lower_limit, self.upper_limit)
        qd_new = np.where(q_new != q_free, 0.0, qd_cmd)  # a position limit stops the joint
        effort = self.inverse_dynamics(self.q, self.qd, (qd_new - self.qd) / self.dt)
        for i, j in enumerate(self._idx):
            pb.resetJointState(self.robot, j, float(q_new[i]), float(qd_new[i]), physicsClientId=self.client)
        self.q, self.qd = q_new, qd_new
        self.k += 1
        self._last_wrench = self._wrench_report([], {})
        return StepResult(effort, np.zeros(self.n), clamped, safe, self._last_wrench)

    def _read_state(self) -> None:
        states = pb.getJointStates(self.robot, self._idx, physicsClientId=self.client)
        self.q = np.fromiter((s[0] for s in states), dtype=float, count=self.n)
        self.qd = np.fromiter((s[1] for s in states), dtype=float, count=self.n)

    def _apply_wrenches(self) -> list[tuple[str, Vec, Vec, Vec]]:
        """Apply the active wrenches; return (link, world force, world point, world torque) of each."""
        applied: list[tuple[str, Vec, Vec, Vec]] = []
        c = self.client
        for w in self.wrenches.values():
            if not w.active(self.t):
                continue
            T = self.link_pose(w.link)
            R = T[:3, :3]
            f = np.array(w.force)
            m = np.array(w.torque)
            if w.frame == "link":
                f, m = R @ f, R @ m
            p = T[:3, :3] @ np.array(w.point) + T[:3, 3]
            i = self.link_index(w.link)
            if np.any(f != 0.0):
                pb.applyExternalForce(self.robot, i, f.tolist(), p.tolist(), pb.WORLD_FRAME, physicsClientId=c)
            if np.any(m != 0.0):
                pb.applyExternalTorque(self.robot, i, m.tolist(), pb.WORLD_FRAME, physicsClientId=c)
            applied.append((w.link, f, p, m))
        return applied

    def contacts(self) -> list[tuple[str, Vec, Vec]]:
        """Contacts on the robot after the last step: (link, world force on the robot [N], world point)."""
        out: list[tuple[str, Vec, Vec]] = []
        for cp in pb.getContactPoints(bodyA=self.robot, physicsClientId=self.client):
            if cp[2] == self.robot:
                continue  # self-contact exerts no net external force
            link = self.link_names[cp[3] + 1]
            normal_on_b = np.array(cp[7])  # from B towards A: the push on A
            f = cp[9] * normal_on_b + cp[10] * np.array(cp[11]) + cp[12] * np.array(cp[13])
            out.append((link, f, np.array(cp[5])))
        return out

    def _link_origins(self) -> dict[str, Vec]:
        return {name: self.link_pose(name)[:3, 3] for name in self.link_names}

    def _wrench_report(self, scripted: list[tuple[str, Vec, Vec, Vec]], origins: dict[str, Vec]) -> WrenchReport:
        items = list(scripted) + [(link, f, p, np.zeros(3)) for link, f, p in self.contacts()]
        if not items:
            return WrenchReport("", np.zeros(3), np.zeros(3))
        by_link: dict[str, float] = {}
        for link, f, _p, _m in items:
            by_link[link] = by_link.get(link, 0.0) + float(np.linalg.norm(f))
        link = max(by_link, key=lambda k: by_link[k])
        origin = origins[link] if link in origins else self.link_pose(link)[:3, 3]
        force = np.zeros(3)
        torque = np.zeros(3)
        for _l, f, p, m in items:
            force += f
            torque += np.cross(p - origin, f) + m
        return WrenchReport(link, force, torque)

    @property
    def last_wrench(self) -> WrenchReport:
        return self._last_wrench

    # --- camera -------------------------------------------------------------------------------------

    def camera_pose(self, link: str, xyz: Sequence[float], rpy: Sequence[float]) -> NDArray[np.float64]:
        """World pose of a camera optical frame at (xyz, rpy) in ``link`` ("" = world)."""
        T_parent_cam = pose_matrix(_vec3(xyz, "camera xyz"), _vec3(rpy, "camera rpy"))
        if not link:
            return T_parent_cam
        return self.link_pose(link) @ T_parent_cam

    def render(self, camera: PinholeCamera, T_world_cam: NDArray[np.float64]) -> tuple[NDArray[np.uint8],
                                                                                    NDArray[np.float32]]:
        """Render the scene (rgb uint8 (H, W, 3), depth float32 (H, W) [m])."""
        return camera.render(self.client, T_world_cam)
