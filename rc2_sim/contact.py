"""Compliant environment and force/torque sensing for the simulator core (pure: numpy + pybullet).

An :class:`Environment` is a set of static surfaces (:class:`Surface`: a plane, optionally
rotated, a box or a sphere) with a stiffness K_e [N/m], a damping D_e [N s/m] and a friction
coefficient, and a list of robot contact points (:class:`ContactPoint`: a point fixed on a link).
Two contact models:

- ``explicit``: at every step the simulator evaluates, at each contact point p (world) with
  velocity ṗ, the penetration δ >= 0 into each surface along its outward normal n and its rate
  δ̇ = -nᵀ ṗ, and applies through pybullet's external forces the wrench

      f = max(0, K_e δ + D_e δ̇) n + f_t,     f_t = -μ f_n v_t / sqrt(|v_t|² + v_s²)        (1)

  (unilateral: a surface pushes, never pulls; f_t a smoothed Coulomb friction along the tangential
  velocity v_t). The force is a function of the state at the start of the step and is held during
  the step, so the closed forms of 002 §17.3 (F_r = K_e (r_e - r), 002 eq. (147)) hold exactly.
- ``pybullet``: each surface is a pybullet collision body with ``contactStiffness`` = K_e,
  ``contactDamping`` = D_e and ``lateralFriction`` = μ; pybullet's solver finds the contact
  (more realistic, no closed form; the contact force is what ``getContactPoints`` reports).

A :class:`ForceTorqueSensor` at a link frame (with an optional fixed offset) measures the wrench the
environment exerts on the part of the robot beyond the sensor (the sensor's link and its
descendants), force and moment about the sensor origin in the sensor frame, with optional bias and
Gaussian noise. The inertia and weight of the links beyond the sensor are not in the reading (an
ideally compensated sensor): at a massless tip frame it is exactly the contact wrench.

Sign convention: every force here is the force the environment exerts *on the robot* (the F_r of
002 eq. (137)); Siciliano's h_e (the force the end-effector exerts on the environment, 003 ch. 9)
is its opposite.

References:
    002 §16.2-16.3 and §17.3 eq. (147) (elastic environment); 003 chapter 9 (compliant contact,
    Example 9.2-style plane with stiffness k along its normal).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rc2_core.params import param
from rc2_sim.camera import rpy_to_matrix

Vec = NDArray[np.float64]

SURFACE_SHAPES = ("plane", "box", "sphere")
CONTACT_MODELS = ("explicit", "pybullet")

#: Smoothing speed of the explicit Coulomb friction [m/s] (v_s of eq. (1)).
FRICTION_SMOOTHING = 1e-3


def _vec3(v: Sequence[float], what: str) -> tuple[float, float, float]:
    if len(v) != 3 or not all(math.isfinite(float(x)) for x in v):
        raise ValueError(f"{what} must be 3 finite numbers, got {list(v)}")
    return (float(v[0]), float(v[1]), float(v[2]))


@dataclass(frozen=True)
class Surface:
    """A static compliant surface.

    Attributes:
        name: label (reported with each contact).
        shape: ``plane`` | ``box`` | ``sphere``.
        position: plane: a point of the undeformed plane (the rest position r_e); box/sphere: centre
            in the world [m].
        rpy: orientation (URDF roll-pitch-yaw) [rad]; the plane's outward normal is its local +z, so
            rpy = (0, 0, 0) is a floor whose solid side is below z = position[2]; a box's axes.
        size: box full sizes along its local x, y, z [m].
        radius: sphere radius [m].
        stiffness: K_e along the normal [N/m].
        damping: D_e along the normal [N s/m].
        friction: Coulomb friction coefficient μ (0 = frictionless).
    """

    name: str
    shape: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, float, float] = (0.1, 0.1, 0.1)
    radius: float = 0.05
    stiffness: float = 5000.0
    damping: float = 0.0
    friction: float = 0.0

    def __post_init__(self) -> None:
        if self.shape not in SURFACE_SHAPES:
            raise ValueError(f"surface '{self.name}': shape {self.shape!r} is not one of {list(SURFACE_SHAPES)}")
        _vec3(self.position, f"surface '{self.name}' position")
        _vec3(self.rpy, f"surface '{self.name}' rpy")
        if self.shape == "box" and not all(s > 0 for s in _vec3(self.size, f"surface '{self.name}' size")):
            raise ValueError(f"surface '{self.name}': box sizes must be > 0, got {list(self.size)}")
        if self.shape == "sphere" and not (math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"surface '{self.name}': radius must be > 0, got {self.radius}")
        for what, v in (("stiffness", self.stiffness), ("damping", self.damping), ("friction", self.friction)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"surface '{self.name}': {what} must be finite and >= 0, got {v}")

    @property
    def rotation(self) -> NDArray[np.float64]:
        """World rotation of the surface frame (3x3)."""
        return rpy_to_matrix(self.rpy)

    def penetration(self, p: Vec) -> tuple[float, Vec]:
        """Penetration δ [m] of the world point ``p`` and the outward normal n there (δ <= 0: no contact).

        Plane: δ = -nᵀ (p - p_0). Sphere: δ = radius - |p - c|, n radial. Box: inside, δ is the
        distance to the nearest face and n that face's outward normal; outside, δ < 0.
        """
        R = self.rotation
        c = np.asarray(self.position, dtype=float)
        if self.shape == "plane":
            n = R[:, 2]
            return float(-(n @ (p - c))), n
        if self.shape == "sphere":
            d = p - c
            r = float(np.linalg.norm(d))
            n = d / r if r > 0 else R[:, 2]
            return self.radius - r, n
        local = R.T @ (p - c)
        half = 0.5 * np.asarray(self.size, dtype=float)
        depth = half - np.abs(local)  # > 0 on every axis <=> inside
        if np.all(depth > 0):
            i = int(np.argmin(depth))
            sign = 1.0 if local[i] >= 0 else -1.0
            return float(depth[i]), sign * R[:, i]
        outside = np.maximum(-depth, 0.0)
        return -float(np.linalg.norm(outside)), R[:, int(np.argmin(depth))]


@dataclass(frozen=True)
class ContactPoint:
    """A point of the robot that can touch the environment (explicit model).

    Attributes:
        link: URDF link name.
        offset: position in the link's URDF frame [m].
    """

    link: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        _vec3(self.offset, f"contact point on '{self.link}' offset")


@dataclass(frozen=True)
class Environment:
    """The compliant environment of a simulation.

    Attributes:
        surfaces: the surfaces.
        points: the robot's contact points (explicit model; empty = the end-effector frame ``tip``
            if the robot has one).
        model: ``explicit`` | ``pybullet``.
    """

    surfaces: tuple[Surface, ...] = ()
    points: tuple[ContactPoint, ...] = ()
    model: str = "explicit"

    def __post_init__(self) -> None:
        if self.model not in CONTACT_MODELS:
            raise ValueError(f"contact model {self.model!r} is not one of {list(CONTACT_MODELS)}")
        names = [s.name for s in self.surfaces]
        if len(set(names)) != len(names):
            raise ValueError(f"surface names must be distinct, got {names}")


@dataclass(frozen=True)
class Contact:
    """One contact (ground truth), evaluated at the current state.

    Attributes:
        surface: surface name.
        link: robot link touched.
        point: contact point in the world [m].
        force: force on the robot, world frame [N].
        normal: outward surface normal (world).
        penetration: δ [m].
        rate: δ̇ [m/s] (explicit model; 0 for pybullet).
    """

    surface: str
    link: str
    point: Vec
    force: Vec
    normal: Vec
    penetration: float
    rate: float


def explicit_force(surface: Surface, p: Vec, v: Vec) -> tuple[Vec, Vec, float, float] | None:
    """Contact force of eq. (1) on a point at ``p`` moving with ``v`` (world), or None if not touching.

    Returns:
        (force on the robot [N], normal, penetration δ [m], rate δ̇ [m/s]).
    """
    delta, n = surface.penetration(p)
    if delta <= 0.0:
        return None
    rate = float(-(n @ v))
    fn = max(0.0, surface.stiffness * delta + surface.damping * rate)
    f = fn * n
    if surface.friction > 0.0 and fn > 0.0:
        vt = v - (n @ v) * n
        f = f - surface.friction * fn * vt / math.sqrt(float(vt @ vt) + FRICTION_SMOOTHING ** 2)
    return f, n, delta, rate


@dataclass(frozen=True)
class ForceTorqueSensor:
    """A 6-axis force/torque sensor at a link frame.

    Attributes:
        link: URDF link the sensor is fixed to (it measures what acts on this link and its descendants).
        xyz, rpy: sensor frame in the link's URDF frame [m, rad].
        bias: constant offset added to the reading (fx, fy, fz, mx, my, mz) [N, N m] (empty: none).
        noise_force: standard deviation of white Gaussian noise on each force axis [N].
        noise_torque: standard deviation on each moment axis [N m].
        seed: noise generator seed.
    """

    link: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bias: tuple[float, ...] = ()
    noise_force: float = 0.0
    noise_torque: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        _vec3(self.xyz, "ft_sensor xyz")
        _vec3(self.rpy, "ft_sensor rpy")
        if len(self.bias) not in (0, 6) or not all(math.isfinite(float(b)) for b in self.bias):
            raise ValueError(f"ft_sensor bias must be 6 finite numbers (or empty), got {list(self.bias)}")
        for what, v in (("noise_force", self.noise_force), ("noise_torque", self.noise_torque)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"ft_sensor {what} must be finite and >= 0, got {v}")


def wrench_in_frame(T_world_frame: NDArray[np.float64], contacts: Sequence[Contact]) -> Vec:
    """Sum of contact forces as a wrench in a frame: (f, m) with m about the frame origin, frame axes.

    Args:
        T_world_frame: 4x4 pose of the frame.
        contacts: the contacts to sum.

    Returns:
        (6,) [fx, fy, fz, mx, my, mz] [N, N m].
    """
    R = T_world_frame[:3, :3]
    o = T_world_frame[:3, 3]
    f = np.zeros(3)
    m = np.zeros(3)
    for c in contacts:
        f += c.force
        m += np.cross(c.point - o, c.force)
    return np.concatenate([R.T @ f, R.T @ m])


# --- parameters of the simulator node (pure: dataclasses + builders; the node only declares them) --------------

@dataclass(frozen=True)
class ContactParams:
    """Compliant environment (``contact.*``); each surface is configured under ``contact.surface.<name>.*``."""

    model: str = param("explicit", "contact model: explicit (f = K_e δ + D_e δ̇ along the normal, applied as an "
                       "external force) | pybullet (pybullet's contact with contactStiffness/contactDamping)",
                       choices=CONTACT_MODELS)
    surfaces: tuple[str, ...] = param((), "names of the compliant surfaces, each under contact.surface.<name>.*")
    links: tuple[str, ...] = param((), "robot contact points (explicit model): link names (empty = the "
                                   "robot's end-effector frame)")
    offsets: tuple[float, ...] = param((), "contact point offsets in their links, 3 values per link [m] "
                                       "(empty = the link origins)")


@dataclass(frozen=True)
class SurfaceParams:
    """One compliant surface (``contact.surface.<name>.*``)."""

    shape: str = param("plane", "plane | box | sphere (a plane's outward normal is its local +z)",
                       choices=SURFACE_SHAPES)
    position: tuple[float, ...] = param((0.0, 0.0, 0.0), "plane: a point of the undeformed plane; box/sphere: "
                                        "centre, world xyz [m]")
    rpy: tuple[float, ...] = param((0.0, 0.0, 0.0), "orientation roll-pitch-yaw in the world [rad]")
    size: tuple[float, ...] = param((0.1, 0.1, 0.1), "box full sizes xyz [m]", low=0.0)
    radius: float = param(0.05, "sphere radius [m]", low=0.0)
    stiffness: float = param(5000.0, "stiffness K_e along the normal [N/m]", low=0.0)
    damping: float = param(0.0, "damping D_e along the normal [N s/m]", low=0.0)
    friction: float = param(0.0, "Coulomb friction coefficient", low=0.0)


@dataclass(frozen=True)
class FtSensorParams:
    """Force/torque sensor (``ft_sensor.*``); published on ft_sensor/wrench with every state."""

    link: str = param("", "link the sensor is fixed to ('' = no sensor)")
    xyz: tuple[float, ...] = param((0.0, 0.0, 0.0), "sensor frame position in the link [m]")
    rpy: tuple[float, ...] = param((0.0, 0.0, 0.0), "sensor frame roll-pitch-yaw in the link [rad]")
    bias: tuple[float, ...] = param((), "constant bias fx fy fz mx my mz [N, N m] (empty = none)")
    noise_force: float = param(0.0, "white noise standard deviation per force axis [N]", low=0.0)
    noise_torque: float = param(0.0, "white noise standard deviation per moment axis [N m]", low=0.0)
    seed: int = param(0, "noise seed", low=0)


def _three(values: Sequence[float], what: str) -> tuple[float, float, float]:
    if len(values) != 3:
        raise ValueError(f"{what} must have 3 values, got {list(values)}")
    return _vec3(values, what)


def build_environment(cp: ContactParams, surfaces: dict[str, SurfaceParams],
                      default_link: str = "tip") -> Environment | None:
    """The :class:`Environment` of the node's ``contact.*`` parameters (None when no surface is named).

    ``default_link`` is the contact point when ``contact.links`` is empty (the node passes the
    robot's end-effector frame, e.g. ``tool`` for iiwa7).

    Raises:
        ValueError: a surface named in ``contact.surfaces`` without parameters, bad sizes (names the key).
    """
    if not cp.surfaces:
        return None
    out = []
    for name in cp.surfaces:
        if name not in surfaces:
            raise ValueError(f"contact.surfaces names '{name}' but contact.surface.{name}.* is not configured")
        s = surfaces[name]
        pre = f"contact.surface.{name}."
        out.append(Surface(name, s.shape, _three(s.position, pre + "position"), _three(s.rpy, pre + "rpy"),
                           _three(s.size, pre + "size"), s.radius, s.stiffness, s.damping, s.friction))
    if cp.offsets and len(cp.offsets) != 3 * len(cp.links):
        raise ValueError(f"contact.offsets needs 3 values per contact link ({3 * len(cp.links)}), "
                         f"got {len(cp.offsets)}")
    points = tuple(ContactPoint(link, _three(cp.offsets[3 * i:3 * i + 3], "contact.offsets") if cp.offsets
                                else (0.0, 0.0, 0.0)) for i, link in enumerate(cp.links))
    if not points:
        points = (ContactPoint(default_link),)
    return Environment(tuple(out), points, cp.model)


def build_ft_sensor(p: FtSensorParams) -> ForceTorqueSensor | None:
    """The :class:`ForceTorqueSensor` of the node's ``ft_sensor.*`` parameters (None when ``link`` is '')."""
    if not p.link:
        return None
    return ForceTorqueSensor(p.link, _three(p.xyz, "ft_sensor.xyz"), _three(p.rpy, "ft_sensor.rpy"), tuple(p.bias),
                             p.noise_force, p.noise_torque, p.seed)


def contact_summary(contacts: Sequence[Contact]) -> tuple[str, Vec, Vec, Vec]:
    """What ``ground_truth/contact`` carries: the contact wrench reduced to the strongest contact point.

    Returns:
        (surface of the largest contact force ("" without contact), total force on the robot (world)
        [N], moment about that point Σ (p_i - p) x f_i (world; zero for a single contact) [N m],
        the point p (world) [m]).
    """
    if not contacts:
        return "", np.zeros(3), np.zeros(3), np.zeros(3)
    big = max(contacts, key=lambda c: float(np.linalg.norm(c.force)))
    p = big.point.copy()
    total = np.zeros(3)
    moment = np.zeros(3)
    for c in contacts:
        total += c.force
        moment += np.cross(c.point - p, c.force)
    return big.surface, total, moment, p
