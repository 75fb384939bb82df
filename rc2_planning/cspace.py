"""Configuration space of a planar arm among circles and polygons: exact link tests, torus metric, C-obstacles.

A planar arm with revolute joints (``planar_2r``, ``planar_3r``) moves in the world x-z plane
(docs/architecture.md: every joint axis is world -y, a positive angle turns a link from +x towards
+z, q = 0 puts every link along +x). :class:`PlanarArm` takes its link lengths from the forward
kinematics of :class:`rc2_control.model.RobotModel` and checks at construction that the closed-form
chain reproduces that forward kinematics; the links are then straight segments, and a configuration
collides when a link segment comes closer than ``clearance`` to an obstacle (exact segment-circle
and segment-polygon distances, no sampling of the links).

The configuration space of revolute joints is a torus: angles are compared with the distance d3 of
003 Problem 12.2 (each coordinate difference taken the short way round, ``Delta_i = min(|a_i - b_i|,
2 pi - |a_i - b_i|)``, ``d3 = sqrt(sum Delta_i^2)``), and the straight segment between two
configurations (the local planner) runs the short way round too. Paths are returned *unwrapped*
(continuous angles starting at the start configuration), so a controller tracks them without jumps.

References:
    003 Problem 12.2 (torus distance d3, eq. (12.2) d2), Fig. S12.1 (C-obstacles), Fig. S12.2 (three
    configurations of a 2R arm in disjoint components of C_free), Fig. S12.3 (2R planning problem).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]

__all__ = [
    "CSpaceGrid",
    "Circle",
    "PlanarArm",
    "Polygon",
    "interpolate",
    "label_components",
    "point_segment_distance",
    "segment_segment_distance",
    "torus_difference",
    "torus_distance",
    "unwrap_path",
    "wrap_angle",
]

TWO_PI = 2.0 * math.pi
# Closed-form chain vs Pinocchio's forward kinematics at the construction check: float64 round-off of a
# few products of sines and cosines, far below any geometric tolerance (1e-9 m).
FK_CHECK_TOL = 1e-9


def wrap_angle(a: npt.ArrayLike) -> FloatArray:
    """Angles mapped to [-pi, pi)."""
    return np.asarray((np.asarray(a, dtype=np.float64) + math.pi) % TWO_PI - math.pi, dtype=np.float64)


def torus_difference(qa: npt.ArrayLike, qb: npt.ArrayLike, wrap: BoolArray | None = None) -> FloatArray:
    """Shortest signed difference ``qb - qa`` per coordinate (wrapped where ``wrap``; all by default)."""
    d = np.asarray(qb, dtype=np.float64) - np.asarray(qa, dtype=np.float64)
    if wrap is None:
        return wrap_angle(d)
    return np.where(wrap, wrap_angle(d), d)


def torus_distance(qa: npt.ArrayLike, qb: npt.ArrayLike, wrap: BoolArray | None = None) -> FloatArray:
    """d3 of 003 Problem 12.2: ``sqrt(sum_i min(|a_i - b_i|, 2 pi - |a_i - b_i|)^2)`` over the last axis."""
    return np.asarray(np.linalg.norm(torus_difference(qa, qb, wrap), axis=-1), dtype=np.float64)


def interpolate(qa: npt.ArrayLike, qb: npt.ArrayLike, step: float, wrap: BoolArray | None = None) -> FloatArray:
    """Points of the torus segment qa -> qb (the short way round), no joint moving more than ``step`` between two.

    Returns (m, n), first row ``qa``, last row ``qa + torus_difference(qa, qb)`` (unwrapped).
    """
    a = np.asarray(qa, dtype=np.float64)
    d = torus_difference(a, qb, wrap)
    m = max(1, math.ceil(float(np.max(np.abs(d))) / step - 1e-12))
    s = np.linspace(0.0, 1.0, m + 1)[:, None]
    return np.asarray(a + s * d, dtype=np.float64)


def unwrap_path(path: Sequence[npt.ArrayLike] | FloatArray, wrap: BoolArray | None = None) -> FloatArray:
    """Waypoints made continuous: each one is its predecessor plus the short-way difference."""
    P = np.asarray(path, dtype=np.float64)
    out = P.copy()
    for i in range(1, P.shape[0]):
        out[i] = out[i - 1] + torus_difference(out[i - 1], P[i], wrap)
    return out


# ----------------------------------------------------------------------------- geometry
def point_segment_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance from points p to segments ab (broadcast over leading axes, last axis 2)."""
    ab = b - a
    den = np.sum(ab * ab, axis=-1)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.where(den > 0.0, den, 1.0), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.asarray(np.linalg.norm(p - closest, axis=-1), dtype=np.float64)


def _point_segment_d2(px: FloatArray, py: FloatArray, ax: FloatArray, ay: FloatArray, bx: FloatArray,
                      by: FloatArray) -> FloatArray:
    """Squared distance from points (px, py) to segments a-b, coordinates as separate broadcast arrays."""
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / np.where(den > 0.0, den, 1.0), 0.0, 1.0)
    ex, ey = ax + t * dx - px, ay + t * dy - py
    return np.asarray(ex * ex + ey * ey, dtype=np.float64)


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    return np.asarray(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0], dtype=np.float64)


def segment_segment_distance(p0: FloatArray, p1: FloatArray, q0: FloatArray, q1: FloatArray) -> FloatArray:
    """Exact distance between segments p0p1 and q0q1 (0 when they cross); broadcast, last axis 2."""
    r, s = p1 - p0, q1 - q0
    d1 = _cross(r, q0 - p0)
    d2 = _cross(r, q1 - p0)
    d3 = _cross(s, p0 - q0)
    d4 = _cross(s, p1 - q0)
    crossing = (d1 * d2 < 0.0) & (d3 * d4 < 0.0)
    dist = np.minimum(np.minimum(point_segment_distance(p0, q0, q1), point_segment_distance(p1, q0, q1)),
                      np.minimum(point_segment_distance(q0, p0, p1), point_segment_distance(q1, p0, p1)))
    return np.asarray(np.where(crossing, 0.0, dist), dtype=np.float64)


@dataclass(frozen=True)
class Circle:
    """A disc in the plane of the arm: centre (x, z) [m] and radius [m]."""

    center: tuple[float, float]
    radius: float

    def segment_distance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Distance from segments ab (..., 2) to the disc (0 inside)."""
        c = np.asarray(self.center, dtype=np.float64)
        return np.maximum(point_segment_distance(c, a, b) - self.radius, 0.0)

    def point_distance(self, p: FloatArray) -> FloatArray:
        """Distance of points (..., 2) to the disc (0 inside)."""
        c = np.asarray(self.center, dtype=np.float64)
        return np.asarray(np.maximum(np.linalg.norm(p - c, axis=-1) - self.radius, 0.0), dtype=np.float64)

    def closest_point(self, p: FloatArray) -> FloatArray:
        """Closest point of the disc to each point p (..., 2)."""
        c = np.asarray(self.center, dtype=np.float64)
        v = p - c
        n = np.linalg.norm(v, axis=-1, keepdims=True)
        return np.asarray(np.where(n > self.radius, c + v * (self.radius / np.where(n > 0, n, 1.0)), p),
                          dtype=np.float64)


@dataclass(frozen=True)
class Polygon:
    """A simple polygon in the plane of the arm: vertices (x, z) [m] in order (either orientation)."""

    vertices: tuple[tuple[float, float], ...]
    _v: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3 or not np.all(np.isfinite(v)):
            raise ValueError(f"a polygon needs at least 3 finite (x, z) vertices, got {self.vertices}")
        object.__setattr__(self, "_v", v)

    @classmethod
    def box(cls, center: Sequence[float], size: Sequence[float]) -> Polygon:
        """Axis-aligned rectangle with centre (x, z) and full sizes (sx, sz) [m]."""
        cx, cz = float(center[0]), float(center[1])
        hx, hz = 0.5 * float(size[0]), 0.5 * float(size[1])
        return cls(((cx - hx, cz - hz), (cx + hx, cz - hz), (cx + hx, cz + hz), (cx - hx, cz + hz)))

    def contains(self, p: FloatArray) -> BoolArray:
        """Even-odd rule point-in-polygon for points (..., 2)."""
        v = self._v
        x, y = p[..., 0], p[..., 1]
        inside = np.zeros(x.shape, dtype=bool)
        for i in range(v.shape[0]):
            (x1, y1), (x2, y2) = v[i], v[(i + 1) % v.shape[0]]
            cond = (y1 > y) != (y2 > y)
            with np.errstate(divide="ignore", invalid="ignore"):
                xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            inside ^= cond & (x < xc)
        return inside

    def segment_distance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Exact distance from segments ab (..., 2) to the polygon region (0 when touching or inside)."""
        v = self._v
        d = np.full(a.shape[:-1], np.inf)
        for i in range(v.shape[0]):
            d = np.minimum(d, segment_segment_distance(a, b, v[i], v[(i + 1) % v.shape[0]]))
        return np.asarray(np.where(self.contains(a), 0.0, d), dtype=np.float64)

    def point_distance(self, p: FloatArray) -> FloatArray:
        """Distance of points (..., 2) to the polygon region (0 inside)."""
        return self.segment_distance(p, p)

    def closest_point(self, p: FloatArray) -> FloatArray:
        """Closest point of the polygon region to each point p (..., 2) (p itself inside)."""
        v = self._v
        best = np.full(p.shape[:-1], np.inf)
        out = np.array(p, dtype=np.float64, copy=True)
        for i in range(v.shape[0]):
            a, b = v[i], v[(i + 1) % v.shape[0]]
            ab = b - a
            t = np.clip(np.sum((p - a) * ab, axis=-1) / float(ab @ ab), 0.0, 1.0)
            c = a + t[..., None] * ab
            dist = np.linalg.norm(p - c, axis=-1)
            better = dist < best
            best = np.where(better, dist, best)
            out = np.where(better[..., None], c, out)
        return np.asarray(np.where(self.contains(p)[..., None], p, out), dtype=np.float64)


Obstacle = Circle | Polygon


class PlanarArm:
    """An open chain of revolute joints in the x-z plane, links as segments, and its obstacles.

    Args:
        lengths: link lengths [m] (joint i to joint i+1, the last to the end effector).
        obstacles: circles and polygons in the (x, z) plane.
        clearance: a configuration collides when a link is closer than this to an obstacle [m]
            (half the link thickness plus a safety margin).
        base: (x, z) of the first joint [m].
        wrap: per joint, whether its angle lives on the circle (all True for revolute arms).
    """

    def __init__(self, lengths: npt.ArrayLike, obstacles: Sequence[Obstacle] = (), clearance: float = 0.0,
                 base: npt.ArrayLike = (0.0, 0.0), wrap: npt.ArrayLike | None = None) -> None:
        self.lengths = np.asarray(lengths, dtype=np.float64)
        if self.lengths.ndim != 1 or self.lengths.size < 1 or np.any(self.lengths <= 0.0):
            raise ValueError(f"link lengths must be > 0, got {self.lengths.tolist()}")
        if not (clearance >= 0.0 and math.isfinite(clearance)):
            raise ValueError(f"clearance must be a finite number >= 0, got {clearance}")
        self.n = int(self.lengths.size)
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        self.clearance = float(clearance)
        self.base = np.asarray(base, dtype=np.float64)
        self.wrap: BoolArray = np.ones(self.n, dtype=bool) if wrap is None else np.asarray(wrap, dtype=bool)
        self.n_checks = 0  # configurations checked so far (for benchmarks)
        circles = [o for o in self.obstacles if isinstance(o, Circle)]
        polys = [o for o in self.obstacles if isinstance(o, Polygon)]
        # all circles and all polygon edges stacked, so one broadcast pass checks every obstacle
        self._cc = np.array([c.center for c in circles], dtype=np.float64).reshape(-1, 2)
        self._cr = np.array([c.radius for c in circles], dtype=np.float64) + self.clearance
        e0, e1, owner = [], [], []
        for k, pg in enumerate(polys):
            v = pg._v
            e0.append(v)
            e1.append(np.roll(v, -1, axis=0))
            owner += [k] * v.shape[0]
        self._e0 = np.concatenate(e0) if e0 else np.zeros((0, 2))
        self._e1 = np.concatenate(e1) if e1 else np.zeros((0, 2))
        self._owner = np.asarray(owner, dtype=np.int64)
        self._npoly = len(polys)
        self._onehot = np.zeros((self._owner.size, self._npoly))
        # bounding discs of the polygons: links farther than radius + clearance skip the exact test
        self._pc = np.array([pg._v.mean(axis=0) for pg in polys]).reshape(-1, 2)
        self._pr = np.array([np.max(np.linalg.norm(pg._v - pg._v.mean(axis=0), axis=1)) for pg in polys]) \
            + self.clearance
        self._onehot[np.arange(self._owner.size), self._owner] = 1.0

    @classmethod
    def from_model(cls, model: Any, obstacles: Sequence[Obstacle] = (), clearance: float = 0.0) -> PlanarArm:
        """Link lengths from ``RobotModel`` forward kinematics (joint origins and the end-effector frame).

        Raises:
            ValueError: the model is not a planar revolute chain in the x-z plane with q = 0 along +x.
        """
        nv = int(model.nv)
        names = list(model.joint_names)
        ee = str(model.ee_frame)
        fk = model.fk
        zero = np.zeros(nv)
        pts = [np.asarray(fk(zero, nm), dtype=np.float64)[:3, 3] for nm in names]
        pts.append(np.asarray(fk(zero, ee), dtype=np.float64)[:3, 3])
        P = np.array(pts)
        lengths = np.linalg.norm(np.diff(P, axis=0), axis=1)
        arm = cls(lengths, obstacles, clearance, base=(float(P[0, 0]), float(P[0, 2])))
        rng = np.random.default_rng(0)
        for q in rng.uniform(-math.pi, math.pi, size=(3, nv)):
            want = np.array([np.asarray(fk(q, nm), dtype=np.float64)[:3, 3] for nm in [*names[1:], ee]])
            got = arm.points(q[None, :])[0, 1:]
            if (np.max(np.abs(want[:, 1] - P[0, 1])) > FK_CHECK_TOL
                    or np.max(np.abs(want[:, [0, 2]] - got)) > FK_CHECK_TOL):
                raise ValueError("the robot is not a planar revolute chain in the x-z plane (q = 0 along +x)")
        return arm

    def with_obstacles(self, obstacles: Sequence[Obstacle], clearance: float | None = None) -> PlanarArm:
        """The same arm among other obstacles."""
        return PlanarArm(self.lengths, obstacles, self.clearance if clearance is None else clearance,
                         self.base, self.wrap)

    # ------------------------------------------------------------------------- kinematics
    def points(self, Q: npt.ArrayLike) -> FloatArray:
        """Joint positions and end effector in the plane: (N, n+1, 2) for configurations Q (N, n)."""
        Qa = np.atleast_2d(np.asarray(Q, dtype=np.float64))
        phi = np.cumsum(Qa, axis=1)
        steps = self.lengths * np.stack([np.cos(phi), np.sin(phi)], axis=-1).transpose(2, 0, 1)  # (2, N, n)
        pts = np.concatenate([np.zeros((2, Qa.shape[0], 1)), np.cumsum(steps, axis=2)], axis=2)
        return np.asarray(pts.transpose(1, 2, 0) + self.base, dtype=np.float64)

    def clearance_of(self, Q: npt.ArrayLike) -> FloatArray:
        """Smallest link-obstacle distance per configuration (N,) [m] (inf without obstacles)."""
        P = self.points(Q)
        a, b = P[:, :-1], P[:, 1:]
        d = np.full(P.shape[0], np.inf)
        for ob in self.obstacles:
            d = np.minimum(d, np.min(ob.segment_distance(a, b), axis=1))
        return d

    def in_collision(self, Q: npt.ArrayLike) -> BoolArray:
        """True where a link is closer than ``clearance`` to an obstacle (touching counts): (N,).

        Exact: a link collides with a disc when its segment comes within radius + clearance of the
        centre; with a polygon when it crosses an edge, comes within clearance of one (end point to
        segment distances), or lies inside it (then its first end point is inside: even-odd rule).
        """
        Qa = np.atleast_2d(np.asarray(Q, dtype=np.float64))
        self.n_checks += Qa.shape[0]
        hit = np.zeros(Qa.shape[0], dtype=bool)
        if not self.obstacles:
            return hit
        P = self.points(Qa)
        ax, ay = P[:, :-1, 0, None], P[:, :-1, 1, None]  # (N, L, 1)
        bx, by = P[:, 1:, 0, None], P[:, 1:, 1, None]
        if self._cc.shape[0]:
            d2 = _point_segment_d2(self._cc[:, 0], self._cc[:, 1], ax, ay, bx, by)
            hit |= np.any(d2 <= self._cr**2, axis=(1, 2))
        if self._npoly and np.any(_point_segment_d2(self._pc[:, 0], self._pc[:, 1], ax, ay, bx, by) <= self._pr**2):
            ex0, ey0, ex1, ey1 = self._e0[:, 0], self._e0[:, 1], self._e1[:, 0], self._e1[:, 1]
            c2 = self.clearance**2
            near = ((_point_segment_d2(ax, ay, ex0, ey0, ex1, ey1) <= c2)
                    | (_point_segment_d2(bx, by, ex0, ey0, ex1, ey1) <= c2)
                    | (_point_segment_d2(ex0, ey0, ax, ay, bx, by) <= c2)
                    | (_point_segment_d2(ex1, ey1, ax, ay, bx, by) <= c2))
            rx, ry, sx, sy = bx - ax, by - ay, ex1 - ex0, ey1 - ey0
            d1 = rx * (ey0 - ay) - ry * (ex0 - ax)
            d2_ = rx * (ey1 - ay) - ry * (ex1 - ax)
            d3 = sx * (ay - ey0) - sy * (ax - ex0)
            d4 = sx * (by - ey0) - sy * (bx - ex0)
            crossing = (d1 * d2_ <= 0.0) & (d3 * d4 <= 0.0)
            up = (ey0 > ay) != (ey1 > ay)
            xc = ex0 + (ay - ey0) * sx / np.where(sy != 0.0, sy, 1.0)
            ray = (up & (ax < xc)).astype(np.float64) @ self._onehot  # (N, L, polygons)
            inside = np.any(np.mod(ray, 2.0) > 0.5, axis=(1, 2))
            hit |= np.any(near | crossing, axis=(1, 2)) | inside
        return hit

    def is_free(self, q: npt.ArrayLike) -> bool:
        """One configuration outside every C-obstacle."""
        return not bool(self.in_collision(np.asarray(q, dtype=np.float64)[None, :])[0])

    def motion_free(self, qa: npt.ArrayLike, qb: npt.ArrayLike, step: float = 0.01) -> bool:
        """The torus segment qa -> qb checked every ``step`` rad (max over joints) [rad]."""
        return not bool(np.any(self.in_collision(interpolate(qa, qb, step, self.wrap))))

    def motions_free(self, A: FloatArray, B: FloatArray, step: float = 0.01) -> BoolArray:
        """Many torus segments A[k] -> B[k] checked in one vectorised pass: (K,) True where free."""
        if A.shape[0] == 0:
            return np.zeros(0, dtype=bool)
        D = torus_difference(A, B, self.wrap)
        m = np.maximum(1, np.ceil(np.max(np.abs(D), axis=1) / step - 1e-12).astype(np.int64))
        starts = np.concatenate([[0], np.cumsum(m + 1)[:-1]])
        idx = np.repeat(np.arange(A.shape[0]), m + 1)
        s = (np.arange(int(np.sum(m + 1))) - starts[idx]) / m[idx]
        pts = A[idx] + s[:, None] * D[idx]
        hit = self.in_collision(pts)
        return ~np.logical_or.reduceat(hit, starts)

    def path_free(self, path: FloatArray, step: float = 0.01) -> bool:
        """Every segment of a waypoint path free under the dense check."""
        P = np.asarray(path, dtype=np.float64)
        return bool(np.all(self.motions_free(P[:-1], P[1:], step))) and self.is_free(P[0])

    def sample_free(self, rng: np.random.Generator, count: int, lower: FloatArray | None = None,
                    upper: FloatArray | None = None, max_batches: int = 100) -> FloatArray:
        """``count`` uniform samples of C_free (rejection sampling in batches); fewer if C_free is tiny."""
        lo = np.full(self.n, -math.pi) if lower is None else lower
        hi = np.full(self.n, math.pi) if upper is None else upper
        out: list[FloatArray] = []
        got = 0
        for _ in range(max_batches):
            Q = rng.uniform(lo, hi, size=(max(2 * (count - got), 16), self.n))
            Q = Q[~self.in_collision(Q)]
            out.append(Q)
            got += Q.shape[0]
            if got >= count:
                break
        return np.concatenate(out)[:count] if out else np.zeros((0, self.n))


# ----------------------------------------------------------------------------- C-obstacle raster
def label_components(free: BoolArray, periodic: bool = True) -> tuple[IntArray, int]:
    """Connected components (4-adjacency) of a 2-D boolean grid, wrapping at the edges on a torus.

    Returns ``(labels, count)``: labels -1 on occupied cells, 0..count-1 on free ones.
    """
    rows, cols = free.shape
    labels = np.full(free.shape, -1, dtype=np.int64)
    count = 0
    for r0 in range(rows):
        for c0 in range(cols):
            if not free[r0, c0] or labels[r0, c0] >= 0:
                continue
            labels[r0, c0] = count
            stack = [(r0, c0)]
            while stack:
                r, c = stack.pop()
                for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    rr, cc = r + dr, c + dc
                    if periodic:
                        rr, cc = rr % rows, cc % cols
                    elif not (0 <= rr < rows and 0 <= cc < cols):
                        continue
                    if free[rr, cc] and labels[rr, cc] < 0:
                        labels[rr, cc] = count
                        stack.append((rr, cc))
            count += 1
    return labels, count


@dataclass(frozen=True)
class CSpaceGrid:
    """The C-obstacle of a 2-joint arm rasterised on [-pi, pi)^2 (cell centres checked exactly).

    Attributes:
        occupied: (m, m) bool, ``occupied[i, j]`` for q1 = centres[i], q2 = centres[j].
        centres: (m,) cell-centre angles [rad].
        labels, count: components of C_free on the torus (see :func:`label_components`).
    """

    occupied: BoolArray
    centres: FloatArray
    labels: IntArray
    count: int

    @classmethod
    def build(cls, arm: PlanarArm, cells: int = 180) -> CSpaceGrid:
        """Rasterise with ``cells`` per joint (2-joint arms only)."""
        if arm.n != 2:
            raise ValueError(f"C-obstacle rasterisation is for 2-joint arms, got {arm.n} joints")
        c = -math.pi + (np.arange(cells) + 0.5) * TWO_PI / cells
        Q1, Q2 = np.meshgrid(c, c, indexing="ij")
        occ = arm.in_collision(np.column_stack([Q1.ravel(), Q2.ravel()])).reshape(cells, cells)
        labels, count = label_components(~occ, periodic=True)
        return cls(occ, c, labels, count)

    def cell_of(self, q: npt.ArrayLike) -> tuple[int, int]:
        """Grid indices of the cell containing q (wrapped)."""
        m = self.centres.size
        w = wrap_angle(q)
        i = math.floor((float(w[0]) + math.pi) / TWO_PI * m) % m
        j = math.floor((float(w[1]) + math.pi) / TWO_PI * m) % m
        return i, j

    def component_of(self, q: npt.ArrayLike) -> int:
        """Component label of the cell containing q (-1 if that cell is occupied)."""
        i, j = self.cell_of(q)
        return int(self.labels[i, j])
