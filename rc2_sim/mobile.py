"""Mobile-base simulator core (pure, no ROS): kinematic unicycle / bicycle integrated exactly per step.

The ``kinematic`` fidelity mode of the simulator for wheeled bases: a command (v, omega) held
constant over a step of length dt (zero-order hold, as a lockstep step) moves the robot along a
circular arc (a straight segment for omega = 0), which is integrated in closed form, so the
posture is the exact solution of the kinematic model (003 eq. (11.13) and Problem 11.17). This is the
ground truth for odometry and for the textbook comparisons.

- ``diffdrive`` (unicycle, 003 §11.2.1): wheel speeds omega_R,L = (2 v +- d omega) / 2r; commands
  beyond the wheel speed limit are scaled as a whole (curvature kept, 003 Problem 11.7) and counted.
- ``bicycle`` (rear-wheel drive, front wheel steered, 003 eq. (11.19)): the command (v, omega) sets
  the steering angle phi = atan(omega l / v) (held for v = 0), clipped to the steering limit; the
  rear-axle midpoint then turns at omega = v tan(phi) / l.

Encoders: the wheel angles advance by the exact wheel rotation of each step (the right and left
wheel of a diffdrive; the rear and front wheel, plus the steering angle, of a bicycle), so
odometry can be computed from them as from real encoders.

:class:`LaserScanner` casts a planar fan of rays with pybullet ``rayTestBatch`` against the
simulator's obstacles (box, sphere, cylinder) in its own DIRECT client (no GUI, no state shared
with the physics client).

References:
    003 chapter 11 (kinematic models §11.2, Problem 11.7 wheel limits, Problem 11.17 exact integration).
"""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rc2_core.robots import load_robot_spec
from rc2_sim.physics import Obstacle

Vec = NDArray[np.float64]

MOBILE_KINDS = ("diffdrive", "bicycle")
#: |omega dt| below which the arc is integrated with its 2nd-order series (the closed form divides by omega)
ARC_SERIES_BELOW = 1e-6


@dataclasses.dataclass(frozen=True)
class MobileBaseConfig:
    """Geometry and limits of a wheeled base.

    Attributes:
        kind: ``diffdrive`` or ``bicycle``.
        wheel_radius: r [m].
        axle_length: d, distance between the wheel centres of a diffdrive [m].
        wheelbase: l, rear-to-front axle distance of a bicycle [m].
        wheel_speed_limit: |wheel speed| limit [rad/s] (inf = none).
        steering_limit: |phi| limit of a bicycle [rad].
        joint_names: encoder names: (right, left) wheel of a diffdrive, (rear, front, steering) of a bicycle.
    """

    kind: str = "diffdrive"
    wheel_radius: float = 0.05
    axle_length: float = 0.3
    wheelbase: float = 0.5
    wheel_speed_limit: float = math.inf
    steering_limit: float = 1.0
    joint_names: tuple[str, ...] = ("right_wheel_joint", "left_wheel_joint")

    def __post_init__(self) -> None:
        if self.kind not in MOBILE_KINDS:
            raise ValueError(f"kind must be one of {MOBILE_KINDS}, got {self.kind!r}")
        for name in ("wheel_radius", "axle_length", "wheelbase", "wheel_speed_limit", "steering_limit"):
            val = getattr(self, name)
            if not (val > 0):
                raise ValueError(f"{name} must be > 0, got {val}")
        need = 2 if self.kind == "diffdrive" else 3
        if len(self.joint_names) != need:
            raise ValueError(f"{self.kind} needs {need} joint names, got {list(self.joint_names)}")


def _urdf_velocity_limit(urdf: str, joints: Sequence[str]) -> float:
    """Smallest ``<limit velocity=...>`` of the named joints in a URDF (inf if none is given)."""
    root = ET.parse(urdf).getroot()
    limits = []
    for j in root.iter("joint"):
        lim = j.find("limit")
        if j.get("name") in joints and lim is not None and lim.get("velocity") is not None:
            limits.append(float(lim.get("velocity", "inf")))
    return min(limits) if limits else math.inf


def diffdrive_config(robot: str = "diffdrive") -> MobileBaseConfig:
    """Config of a differential-drive robot of config/robots (r, d and wheel joints from its YAML,
    the wheel speed limit from its URDF)."""
    spec = load_robot_spec(robot)
    ex = spec.extra
    right, left = str(ex.get("right_wheel_joint", "right_wheel_joint")), str(ex.get("left_wheel_joint",
                                                                                    "left_wheel_joint"))
    return MobileBaseConfig(kind="diffdrive", wheel_radius=float(ex["wheel_radius"]),
                            axle_length=float(ex["axle_length"]),
                            wheel_speed_limit=_urdf_velocity_limit(str(spec.urdf_path), (right, left)),
                            joint_names=(right, left))


def arc(q: Vec, v: float, omega: float, dt: float) -> Vec:
    """Exact unicycle motion over dt with constant (v, omega) (003 Problem 11.17).

    theta(t) = theta_k + omega dt, x = x_k + (v / omega)(sin theta - sin theta_k),
    y = y_k - (v / omega)(cos theta - cos theta_k); for |omega dt| < ARC_SERIES_BELOW the series
    x += v dt (cos theta_k - sin(theta_k) omega dt / 2), y += v dt (sin theta_k + cos(theta_k) omega dt / 2)
    (error O(v dt (omega dt)^2) < 1e-12 v dt).
    """
    th0 = float(q[2])
    dth = omega * dt
    th1 = th0 + dth
    if abs(dth) >= ARC_SERIES_BELOW:
        rho = v / omega
        return np.array([q[0] + rho * (math.sin(th1) - math.sin(th0)), q[1] - rho * (math.cos(th1) - math.cos(th0)),
                         th1])
    s = v * dt
    return np.array([q[0] + s * (math.cos(th0) - 0.5 * dth * math.sin(th0)),
                     q[1] + s * (math.sin(th0) + 0.5 * dth * math.cos(th0)), th1])


class MobileBase:
    """Kinematic wheeled base with exact per-step integration and wheel encoders.

    Attributes:
        q: posture (x, y, theta) in ``odom`` [m, m, rad], theta unwrapped.
        phi: steering angle of a bicycle [rad] (0 for a diffdrive).
        wheel_position, wheel_velocity: encoder angles [rad] and speeds [rad/s] in ``config.joint_names``
            order (a bicycle's last entry is the steering angle and its rate).
        v, omega: the twist actually applied in the last step (after saturation) [m/s, rad/s].
        t: simulated time [s]; n_saturated: number of steps whose command was scaled.
    """

    def __init__(self, config: MobileBaseConfig | None = None, q0: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        self.config = config or MobileBaseConfig()
        arr = np.asarray(q0, dtype=float).reshape(-1)
        if arr.shape != (3,) or not np.isfinite(arr).all():
            raise ValueError(f"initial posture must be 3 finite numbers, got {arr.tolist()}")
        self.q: Vec = arr.copy()
        self.phi = 0.0
        n = len(self.config.joint_names)
        self.wheel_position: Vec = np.zeros(n)
        self.wheel_velocity: Vec = np.zeros(n)
        self.v = 0.0
        self.omega = 0.0
        self.t = 0.0
        self.n_saturated = 0
        self.last_scale = 1.0

    @classmethod
    def from_robot(cls, robot: str = "diffdrive", q0: Sequence[float] = (0.0, 0.0, 0.0)) -> MobileBase:
        """A diffdrive base of config/robots (see :func:`diffdrive_config`)."""
        return cls(diffdrive_config(robot), q0)

    # --------------------------------------------------------------------------------------------
    def saturate(self, v: float, omega: float) -> tuple[float, float, float]:
        """The command scaled as a whole (curvature kept) to the wheel speed limit: (v, omega, scale)."""
        c = self.config
        if c.kind == "diffdrive":
            peak = max(abs(2 * v + c.axle_length * omega), abs(2 * v - c.axle_length * omega)) / (2 * c.wheel_radius)
        else:
            peak = abs(v) / c.wheel_radius / max(math.cos(self.phi), 1e-9)  # the front wheel is the faster one
        if peak <= c.wheel_speed_limit:
            return v, omega, 1.0
        k = c.wheel_speed_limit / peak
        return v * k, omega * k, k

    def step(self, v: float, omega: float, dt: float) -> Vec:
        """Apply the command (v, omega) for dt seconds (zero-order hold); returns the new posture.

        Raises:
            ValueError: non-finite command or dt <= 0 (a simulator refuses them before calling).
        """
        if not (math.isfinite(v) and math.isfinite(omega) and dt > 0 and math.isfinite(dt)):
            raise ValueError(f"bad step: v={v}, omega={omega}, dt={dt}")
        c = self.config
        if c.kind == "bicycle":
            phi = self.phi if v == 0.0 else math.atan(omega * c.wheelbase / v)
            phi = min(max(phi, -c.steering_limit), c.steering_limit)
            dphi, self.phi = phi - self.phi, phi
            omega = v * math.tan(phi) / c.wheelbase
        v, omega, k = self.saturate(v, omega)
        self.last_scale = k
        if k < 1.0:
            self.n_saturated += 1
        self.q = arc(self.q, v, omega, dt)
        r = c.wheel_radius
        if c.kind == "diffdrive":
            wv = np.array([(2 * v + c.axle_length * omega) / (2 * r), (2 * v - c.axle_length * omega) / (2 * r)])
        else:
            wv = np.array([v / r, v / (r * math.cos(self.phi)), dphi / dt])
        self.wheel_velocity = wv
        self.wheel_position = self.wheel_position + wv * dt
        if c.kind == "bicycle":
            self.wheel_position[2] = self.phi
        self.v, self.omega = v, omega
        self.t += dt
        return self.q

    @property
    def pose(self) -> Vec:
        """(x, y, theta) with theta wrapped into (-pi, pi]."""
        th = math.remainder(float(self.q[2]), 2 * math.pi)
        return np.array([self.q[0], self.q[1], th])


class LaserScanner:
    """Planar laser scanner: ``n_beams`` rays from the robot at height ``z`` (pybullet rayTestBatch).

    Obstacles are the simulator's :class:`rc2_sim.physics.Obstacle` (box, sphere, or cylinder with
    its axis along z, centred at ``position``), built in the scanner's own DIRECT client.

    Ranges follow sensor_msgs/LaserScan: beam i at angle angle_min + i * increment from the robot's
    x axis; a beam that hits nothing within range_max reads ``inf``.
    """

    def __init__(self, obstacles: Sequence[Obstacle], n_beams: int = 180, angle_min: float = -math.pi,
                 angle_max: float = math.pi, range_min: float = 0.05, range_max: float = 10.0,
                 z: float = 0.1) -> None:
        from rc2_sim._pybullet import pb

        if n_beams < 1 or not (0 <= range_min < range_max):
            raise ValueError(f"bad scanner: n_beams={n_beams}, range=[{range_min}, {range_max}]")
        self.pb: Any = pb
        self.client = pb.connect(pb.DIRECT)
        self.n_beams, self.range_min, self.range_max, self.z = n_beams, range_min, range_max, z
        self.angle_min = angle_min
        self.increment = (angle_max - angle_min) / n_beams
        self.angles: Vec = angle_min + self.increment * np.arange(n_beams, dtype=np.float64)
        for ob in obstacles:
            if ob.shape == "box":
                shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.5 * c for c in ob.size],
                                                physicsClientId=self.client)
            elif ob.shape == "sphere":
                shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=ob.radius, physicsClientId=self.client)
            else:
                shape = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=ob.radius, height=ob.length,
                                                physicsClientId=self.client)
            pb.createMultiBody(0, shape, basePosition=list(ob.position), physicsClientId=self.client)

    def scan(self, q: Vec) -> Vec:
        """Ranges [m] from the posture q, shape (n_beams,)."""
        a = self.angles + float(q[2])
        dirs = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
        origin = np.array([q[0], q[1], self.z])
        starts = origin + self.range_min * dirs
        ends = origin + self.range_max * dirs
        hits = self.pb.rayTestBatch(starts.tolist(), ends.tolist(), physicsClientId=self.client)
        out: Vec = np.full(self.n_beams, np.inf)
        for i, h in enumerate(hits):
            if h[0] >= 0:
                out[i] = self.range_min + h[2] * (self.range_max - self.range_min)
        return out

    def close(self) -> None:
        if self.client >= 0:
            self.pb.disconnect(physicsClientId=self.client)
            self.client = -1


class TwistGate:
    """The command side of a mobile base: validation, last valid command, timeout (pure).

    ``offer(t, v, omega)`` accepts a finite command within (``max_linear``, ``max_angular``) and
    returns None, or returns why it refused it (the last valid command is kept, never replaced by
    a bad one). ``command(t)`` is the command to apply at sim time t: the last valid one, or zero
    once it is older than ``timeout_s`` (as diff_drive_controller's ``cmd_vel_timeout``; 0 = never).

    Attributes:
        n_rejected, n_timeouts: counters for /diagnostics (a timeout is counted once per silence).
    """

    def __init__(self, timeout_s: float = 0.5, max_linear: float = 10.0, max_angular: float = 50.0) -> None:
        self.timeout_s, self.max_linear, self.max_angular = timeout_s, max_linear, max_angular
        self.v = self.omega = 0.0
        self.t_rx: float | None = None
        self.n_rejected = 0
        self.n_timeouts = 0
        self._timed_out = False

    def offer(self, t: float, v: float, omega: float) -> str | None:
        if not (math.isfinite(v) and math.isfinite(omega) and math.isfinite(t)):
            self.n_rejected += 1
            return f"non-finite twist (v={v}, omega={omega})"
        if abs(v) > self.max_linear or abs(omega) > self.max_angular:
            self.n_rejected += 1
            return f"twist (v={v:.6g}, omega={omega:.6g}) beyond ({self.max_linear}, {self.max_angular})"
        self.v, self.omega, self.t_rx = float(v), float(omega), float(t)
        self._timed_out = False
        return None

    def command(self, t: float) -> tuple[float, float]:
        if self.t_rx is None:
            return 0.0, 0.0
        if self.timeout_s > 0 and t - self.t_rx > self.timeout_s:
            if not self._timed_out:
                self.n_timeouts += 1
                self._timed_out = True
            return 0.0, 0.0
        return self.v, self.omega


def _urdf_effort_limit(urdf: str, joints: Sequence[str]) -> float:
    root = ET.parse(urdf).getroot()
    vals = [float(lim.get("effort", "inf")) for j in root.iter("joint") if j.get("name") in joints
            for lim in [j.find("limit")] if lim is not None and lim.get("effort") is not None]
    return min(vals) if vals else math.inf


class DynamicMobileBase:
    """The ``dynamic`` fidelity mode: the URDF base as a pybullet multibody on a ground plane.

    The wheels are driven by pybullet velocity motors towards (omega_R, omega_L) of the (saturated)
    command with at most the URDF effort limit, the caster is frictionless, wheels and ground have
    Coulomb friction ``friction``: slip, torque saturation and inertia are the physics engine's.
    Same interface as :class:`MobileBase` (``q``, ``pose``, wheel encoders, ``v``, ``omega`` = the
    measured body twist, ``n_saturated``, ``step``), plus :meth:`close`. ``q`` is the pose of the
    ``base_link`` frame (the axle midpoint), not of the body's centre of mass.

    Args:
        robot: a differential drive of config/robots.
        q0: initial posture; substep_s: pybullet time step [s] (each ``step(dt)`` runs dt / substep_s of them).
        friction: wheel and ground lateral friction coefficient [-].
        wheel_speed_limit: [rad/s] (0 = the URDF joint velocity limit).
    """

    def __init__(self, robot: str = "diffdrive", q0: Sequence[float] = (0.0, 0.0, 0.0), substep_s: float = 1e-3,
                 friction: float = 1.0, wheel_speed_limit: float = 0.0) -> None:
        from rc2_sim._pybullet import pb

        self.pb: Any = pb
        self.config = diffdrive_config(robot)
        if wheel_speed_limit > 0:
            self.config = dataclasses.replace(self.config, wheel_speed_limit=wheel_speed_limit)
        spec = load_robot_spec(robot)
        self.effort_limit = _urdf_effort_limit(str(spec.urdf_path), self.config.joint_names)
        self.substep_s = substep_s
        c = self.client = pb.connect(pb.DIRECT)
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        pb.setTimeStep(substep_s, physicsClientId=c)
        self.ground = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c),
                                         physicsClientId=c)
        x0, y0, th0 = (float(v) for v in q0)
        r = self.config.wheel_radius
        self.robot = pb.loadURDF(str(spec.urdf_path), [x0, y0, r], pb.getQuaternionFromEuler([0.0, 0.0, th0]),
                                 flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        joints = {pb.getJointInfo(self.robot, j, physicsClientId=c)[1].decode(): j
                  for j in range(pb.getNumJoints(self.robot, physicsClientId=c))}
        self.wheels = [joints[n] for n in self.config.joint_names]
        pb.changeDynamics(self.ground, -1, lateralFriction=friction, physicsClientId=c)
        for name, j in joints.items():
            mu = friction if j in self.wheels else 0.0  # the caster ball is frictionless (URDF header)
            pb.changeDynamics(self.robot, j, lateralFriction=mu, linearDamping=0.0, angularDamping=0.0,
                              jointDamping=0.0, physicsClientId=c)
            del name
        pb.changeDynamics(self.robot, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=c)
        self.com_offset = np.asarray(pb.getDynamicsInfo(self.robot, -1, physicsClientId=c)[3], dtype=float)
        self.wheel_position: Vec = np.zeros(2)
        self.wheel_velocity: Vec = np.zeros(2)
        self._wheel0 = np.zeros(2)
        self.v = self.omega = 0.0
        self.t = 0.0
        self.n_saturated = 0
        self.last_scale = 1.0
        self.q: Vec = np.array([x0, y0, th0])
        self.settle(0.2)

    def settle(self, duration_s: float) -> None:
        """Let the base come to rest on the ground (wheels held), then zero the encoders."""
        pb, c = self.pb, self.client
        pb.setJointMotorControlArray(self.robot, self.wheels, pb.VELOCITY_CONTROL, targetVelocities=[0.0, 0.0],
                                     forces=[self.effort_limit] * 2, physicsClientId=c)
        for _ in range(round(duration_s / self.substep_s)):
            pb.stepSimulation(physicsClientId=c)
        self._wheel0 = np.array([s[0] for s in pb.getJointStates(self.robot, self.wheels, physicsClientId=c)])
        self._read()

    def _read(self) -> None:
        pb, c = self.pb, self.client
        pos, orn = pb.getBasePositionAndOrientation(self.robot, physicsClientId=c)
        R = np.asarray(pb.getMatrixFromQuaternion(orn), dtype=float).reshape(3, 3)
        origin = np.asarray(pos, dtype=float) - R @ self.com_offset  # base_link frame, not the COM
        yaw = math.atan2(R[1, 0], R[0, 0])
        self.q = np.array([origin[0], origin[1], self.q[2] + math.remainder(yaw - self.q[2], 2 * math.pi)])
        lin, ang = pb.getBaseVelocity(self.robot, physicsClientId=c)
        w = np.asarray(ang, dtype=float)
        v_origin = np.asarray(lin, dtype=float) - np.cross(w, R @ self.com_offset)
        self.v = float(v_origin[0] * math.cos(yaw) + v_origin[1] * math.sin(yaw))
        self.omega = float(w[2])
        js = pb.getJointStates(self.robot, self.wheels, physicsClientId=c)
        self.wheel_position = np.array([s[0] for s in js]) - self._wheel0
        self.wheel_velocity = np.array([s[1] for s in js])

    def step(self, v: float, omega: float, dt: float) -> Vec:
        """Drive the wheel motors towards the (saturated) command for dt seconds; returns the new posture."""
        if not (math.isfinite(v) and math.isfinite(omega) and dt > 0 and math.isfinite(dt)):
            raise ValueError(f"bad step: v={v}, omega={omega}, dt={dt}")
        c = self.config
        wr, wl = (2 * v + c.axle_length * omega) / (2 * c.wheel_radius), (2 * v - c.axle_length * omega) / (
            2 * c.wheel_radius)
        peak = max(abs(wr), abs(wl))
        k = 1.0 if peak <= c.wheel_speed_limit else c.wheel_speed_limit / peak
        self.last_scale = k
        self.n_saturated += k < 1.0
        pb = self.pb
        pb.setJointMotorControlArray(self.robot, self.wheels, pb.VELOCITY_CONTROL, targetVelocities=[wr * k, wl * k],
                                     forces=[self.effort_limit] * 2, physicsClientId=self.client)
        for _ in range(max(1, round(dt / self.substep_s))):
            pb.stepSimulation(physicsClientId=self.client)
        self.t += dt
        self._read()
        return self.q

    @property
    def pose(self) -> Vec:
        return np.array([self.q[0], self.q[1], math.remainder(float(self.q[2]), 2 * math.pi)])

    def close(self) -> None:
        if self.client >= 0:
            self.pb.disconnect(physicsClientId=self.client)
            self.client = -1
