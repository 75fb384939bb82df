"""Visual targets for the simulated camera: a planar plate carrying coloured discs and a line segment.

Target frame: the discs' top faces lie in its x-y plane (z = 0) and the plate sits just behind
them (along -z), so a feature point of the target is exactly (x_i, y_i, 0) in the target frame
and a camera looking at the target sees it along -z of the target frame. The bodies are visual
only (no collision shape, no mass), so they never touch the robot's dynamics.

References:
    003 Problems 10.4-10.5 (point and segment features of a planar object).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rc2_sim._pybullet import pb
from rc2_sim.camera import pose_matrix

Vec = NDArray[np.float64]

# Red, green, blue, yellow, magenta, cyan: hues 60 degrees apart.
DISC_COLOURS: tuple[tuple[float, float, float, float], ...] = (
    (1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0),
    (1.0, 1.0, 0.0, 1.0), (1.0, 0.0, 1.0, 1.0), (0.0, 1.0, 1.0, 1.0))

DISC_THICKNESS = 2e-4  # [m]
PLATE_THICKNESS = 2e-3  # [m]


def _finite(v: Sequence[float], n: int, what: str) -> tuple[float, ...]:
    if len(v) != n or not all(math.isfinite(float(x)) for x in v):
        raise ValueError(f"{what} must be {n} finite numbers, got {list(v)}")
    return tuple(float(x) for x in v)


@dataclass(frozen=True)
class PlanarTarget:
    """A plate with coloured discs (point features) and an optional dark line segment.

    Attributes:
        position: target frame origin in the world [m].
        rpy: target frame orientation (URDF roll-pitch-yaw) [rad].
        points: disc centres (x, y) in the target frame [m]; default: a 0.1 m square centred on
            the origin (corners in the order ++, -+, --, +- ... of the target's x-y axes).
        disc_radius: [m].
        plate_size: plate (x, y) full size [m]; 0 = no plate.
        plate_rgba, segment_rgba: colours.
        segment: indices (i, j) of two points joined by a dark bar (003 Problem 10.5), or () for none.
        segment_width: bar width [m].
    """

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    points: tuple[tuple[float, float], ...] = ((0.05, 0.05), (-0.05, 0.05), (-0.05, -0.05), (0.05, -0.05))
    disc_radius: float = 0.012
    plate_size: tuple[float, float] = (0.2, 0.2)
    plate_rgba: tuple[float, float, float, float] = (0.9, 0.9, 0.9, 1.0)
    segment: tuple[int, ...] = ()
    segment_width: float = 0.004
    segment_rgba: tuple[float, float, float, float] = (0.05, 0.05, 0.05, 1.0)

    def __post_init__(self) -> None:
        _finite(self.position, 3, "target position")
        _finite(self.rpy, 3, "target rpy")
        if not 1 <= len(self.points) <= len(DISC_COLOURS):
            raise ValueError(f"a target carries 1 to {len(DISC_COLOURS)} discs, got {len(self.points)}")
        for p in self.points:
            _finite(p, 2, "target point")
        if not self.disc_radius > 0:
            raise ValueError(f"disc radius {self.disc_radius} must be > 0")
        if len(self.plate_size) != 2 or min(self.plate_size) < 0:
            raise ValueError(f"plate size {list(self.plate_size)} must be two numbers >= 0")
        if self.segment:
            i, j = (*self.segment, -1, -1)[:2]
            if len(self.segment) != 2 or not (0 <= i < len(self.points) and 0 <= j < len(self.points)) or i == j:
                raise ValueError(f"segment {list(self.segment)} must name two different points of the target")
            if not self.segment_width > 0:
                raise ValueError(f"segment width {self.segment_width} must be > 0")

    @property
    def T_world_target(self) -> Vec:
        """4x4 pose of the target frame."""
        return pose_matrix(self.position, self.rpy)

    def points_in_target(self) -> Vec:
        """(N, 3) feature points (disc top centres) in the target frame."""
        return np.array([[x, y, 0.0] for x, y in self.points])

    def world_points(self, T_world_target: Vec | None = None) -> Vec:
        """(N, 3) feature points in the world (at the target's configured pose unless ``T_world_target``)."""
        T = self.T_world_target if T_world_target is None else T_world_target
        out: Vec = self.points_in_target() @ T[:3, :3].T + T[:3, 3]
        return out

    @property
    def colours(self) -> tuple[tuple[float, float, float, float], ...]:
        """The disc colours, in point order."""
        return DISC_COLOURS[:len(self.points)]


def quaternion_xyzw(R: Vec) -> list[float]:
    """Rotation matrix -> pybullet quaternion (x, y, z, w)."""
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0, R[1, 0] - R[0, 1])
    return [x, y, z, w]


class TargetBodies:
    """The pybullet bodies of one :class:`PlanarTarget` in a client (visual only), movable as one."""

    def __init__(self, client: int, target: PlanarTarget) -> None:
        self.client = client
        self.target = target
        self._parts: list[tuple[int, Vec]] = []  # (body id, T_target_part)
        c = client
        if min(target.plate_size) > 0:
            half = [0.5 * target.plate_size[0], 0.5 * target.plate_size[1], 0.5 * PLATE_THICKNESS]
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=list(target.plate_rgba),
                                       physicsClientId=c)
            self._add(vis, np.array([0.0, 0.0, -DISC_THICKNESS - 0.5 * PLATE_THICKNESS]), 0.0)
        for (x, y), rgba in zip(target.points, target.colours):
            vis = pb.createVisualShape(pb.GEOM_CYLINDER, radius=target.disc_radius, length=DISC_THICKNESS,
                                       rgbaColor=list(rgba), physicsClientId=c)
            self._add(vis, np.array([x, y, -0.5 * DISC_THICKNESS]), 0.0)
        if target.segment:
            (x1, y1), (x2, y2) = target.points[target.segment[0]], target.points[target.segment[1]]
            length = math.hypot(x2 - x1, y2 - y1)
            half = [0.5 * length, 0.5 * target.segment_width, 0.25 * DISC_THICKNESS]
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=list(target.segment_rgba),
                                       physicsClientId=c)
            # just below the discs' faces, above the plate: the discs cover the bar's ends
            self._add(vis, np.array([0.5 * (x1 + x2), 0.5 * (y1 + y2), -0.75 * DISC_THICKNESS]),
                      math.atan2(y2 - y1, x2 - x1))
        self.set_pose(target.T_world_target)

    def _add(self, visual: int, offset: Vec, yaw: float) -> None:
        body = int(pb.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=visual,
                                      physicsClientId=self.client))
        self._parts.append((body, pose_matrix(offset, (0.0, 0.0, yaw))))

    def set_pose(self, T_world_target: Vec) -> None:
        """Move the whole target to ``T_world_target`` (4x4)."""
        self.T_world_target = np.asarray(T_world_target, dtype=float).copy()
        for body, T_tp in self._parts:
            T = self.T_world_target @ T_tp
            pb.resetBasePositionAndOrientation(body, T[:3, 3].tolist(), quaternion_xyzw(T[:3, :3]),
                                               physicsClientId=self.client)

    def world_points(self) -> Vec:
        """(N, 3) feature points at the target's current pose."""
        return self.target.world_points(self.T_world_target)


def _rotation_exp(w: Vec) -> Vec:
    """exp([w]x): the rotation by |w| about w / |w| (Rodrigues)."""
    th = float(np.linalg.norm(w))
    if th < 1e-12:
        return np.eye(3)
    k = w / th
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    out: Vec = np.eye(3) + math.sin(th) * K + (1.0 - math.cos(th)) * (K @ K)
    return out


@dataclass(frozen=True)
class TargetMotion:
    """Where a target is at sim time t: fixed, moving in the world, or carried by a robot link.

    World (``link == ""``): the target frame's origin is p(t) = p0 + v t + a sin(2 pi f t), its
    orientation R(t) = exp([omega]x t) R0 (omega in world axes, a constant rotation rate); with
    v = omega = a = 0 the target stays at its configured pose. On a link: T_world_target(t) =
    T_world_link(q(t)) T_link_target, the configured pose being T_link_target (eye-to-hand servoing:
    a fixed camera looking at a target the arm carries).

    Attributes:
        link: robot link carrying the target ("" = the world).
        velocity: v [m/s], world axes.
        angular_velocity: omega [rad/s], world axes.
        amplitude: a [m], world axes (sinusoid).
        frequency_hz: f [Hz] of the sinusoid (0 = none).
    """

    link: str = ""
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    amplitude: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frequency_hz: float = 0.0

    def __post_init__(self) -> None:
        _finite(self.velocity, 3, "target velocity")
        _finite(self.angular_velocity, 3, "target angular_velocity")
        _finite(self.amplitude, 3, "target amplitude")
        if not (math.isfinite(self.frequency_hz) and self.frequency_hz >= 0):
            raise ValueError(f"target frequency_hz {self.frequency_hz} must be finite and >= 0")
        if self.link and self.moving:
            raise ValueError("a target on a link moves with the link: velocity, angular_velocity and amplitude "
                             "must be zero")

    @property
    def moving(self) -> bool:
        """Whether the world pose changes with time (other than through a link)."""
        return any(self.velocity) or any(self.angular_velocity) or (any(self.amplitude) and self.frequency_hz > 0)

    def pose(self, T0: Vec, t: float, T_world_link: Vec | None = None) -> Vec:
        """4x4 world pose at time ``t`` [s] of a target configured at ``T0`` (in the world, or in the link
        whose world pose is ``T_world_link``)."""
        if self.link:
            if T_world_link is None:
                raise ValueError(f"target on link {self.link!r} needs the link's pose")
            out: Vec = T_world_link @ T0
            return out
        T = np.array(T0, dtype=float)
        T[:3, 3] = T0[:3, 3] + np.asarray(self.velocity) * t \
            + np.asarray(self.amplitude) * math.sin(2.0 * math.pi * self.frequency_hz * t)
        T[:3, :3] = _rotation_exp(np.asarray(self.angular_velocity, dtype=float) * t) @ T0[:3, :3]
        return T
