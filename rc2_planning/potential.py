"""Artificial potential fields for a point (or disc) robot in the plane, off-line and reactive from a laser scan.

Attractive potential towards the goal p_g, with e = p_g - p:

- paraboloid: U_a = 1/2 k_a |e|^2, force f_a = k_a e (003: f_a(x, y) = -k_a [x, y] for the goal at the origin);
- conical: U_a = k_a |e|, force f_a = k_a e / |e|.

Repulsive potential of obstacle i, with eta_i the distance to it and eta_0 its range of influence:
U_r,i = k_r / gamma (1/eta_i - 1/eta_0)^gamma for eta_i <= eta_0, else 0; force
f_r,i = k_r / eta_i^2 (1/eta_i - 1/eta_0)^(gamma - 1) grad eta_i (003 eq. (12.15) with gamma = 2:
f_r,i = k_r,i / eta_i^2 (1/eta_i - 1/eta_0,i) grad eta_i), grad eta_i the unit vector from the closest
obstacle point to p. For a disc robot of radius rho, eta_i - rho replaces eta_i (003, text after
Fig. S12.7).

Gradient descent follows the total force, p_{k+1} = p_k + alpha f(p_k) / max(1, |f(p_k)| / f_max); a
local minimum is declared when the force is below ``force_tol`` away from the goal or the position
has not moved by more than ``stall_tol`` in ``stall_window`` steps. The randomised escape then walks
at random (steps into obstacles refused), descends again, and keeps the new point only if its
potential is lower than the minimum's; otherwise it retries from the minimum with a walk twice as long.

The reactive version computes eta_i and grad eta_i from a range scan: the scan is cut into obstacles
(runs of beams with a return, split where the range jumps), and each obstacle's nearest beam gives
eta_i = r_min - rho and grad eta_i = -(beam direction) (003 Fig. S12.6). :func:`simulate_scan`
ray-casts circles and polygons for tests and for the simulator-free scenario.

References:
    003 Fig. S12.5 (local minimum from attractive + repulsive superposition, stationary point with a
    positive definite Hessian), eq. (12.15), Fig. S12.6 (laser-based on-line planning, rho).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rc2_planning.cspace import Circle, FloatArray, Obstacle, Polygon
from rc2_planning.rrt import unicycle_arc

__all__ = [
    "DescentResult",
    "PotentialField",
    "ReactiveParams",
    "descend",
    "local_minimum_setup",
    "reactive_command",
    "scan_force",
    "simulate_reactive",
    "simulate_scan",
]


@dataclass(frozen=True)
class PotentialField:
    """Attractive + repulsive field of a disc robot among obstacles.

    Args:
        goal: (x, y) [m].
        obstacles: circles and polygons.
        ka: attractive gain. kr: repulsive gain. eta0: range of influence [m].
        attractive: "paraboloid" or "conical". gamma: repulsive exponent (2 in 003 eq. (12.15)).
        rho: robot radius [m] (distances measured to its boundary).
    """

    goal: tuple[float, float]
    obstacles: tuple[Obstacle, ...]
    ka: float = 1.0
    kr: float = 1.0
    eta0: float = 0.5
    attractive: str = "paraboloid"
    gamma: float = 2.0
    rho: float = 0.0

    def __post_init__(self) -> None:
        if self.attractive not in ("paraboloid", "conical"):
            raise ValueError(f"attractive must be 'paraboloid' or 'conical', got {self.attractive!r}")
        if not (self.eta0 > 0.0 and self.ka >= 0.0 and self.kr >= 0.0 and self.gamma >= 1.0 and self.rho >= 0.0):
            raise ValueError("need eta0 > 0, ka >= 0, kr >= 0, gamma >= 1, rho >= 0")

    def _eta(self, p: FloatArray, ob: Obstacle) -> tuple[FloatArray, FloatArray]:
        c = ob.closest_point(p)
        v = p - c
        dist = np.linalg.norm(v, axis=-1)
        grad = v / np.where(dist > 0.0, dist, 1.0)[..., None]
        return np.asarray(dist - self.rho, dtype=np.float64), np.asarray(grad, dtype=np.float64)

    def attractive_potential(self, p: npt.ArrayLike) -> FloatArray:
        """U_a at points (..., 2)."""
        e = np.asarray(self.goal) - np.asarray(p, dtype=np.float64)
        n = np.linalg.norm(e, axis=-1)
        return np.asarray(0.5 * self.ka * n**2 if self.attractive == "paraboloid" else self.ka * n, dtype=np.float64)

    def attractive_force(self, p: npt.ArrayLike) -> FloatArray:
        """f_a = -grad U_a at points (..., 2)."""
        e = np.asarray(self.goal) - np.asarray(p, dtype=np.float64)
        if self.attractive == "paraboloid":
            return np.asarray(self.ka * e, dtype=np.float64)
        n = np.linalg.norm(e, axis=-1, keepdims=True)
        return np.asarray(self.ka * e / np.where(n > 0.0, n, 1.0), dtype=np.float64)

    def repulsive_potential(self, p: npt.ArrayLike) -> FloatArray:
        """Sum of U_r,i at points (..., 2) (inf on or inside an obstacle)."""
        P = np.asarray(p, dtype=np.float64)
        U = np.zeros(P.shape[:-1])
        for ob in self.obstacles:
            eta, _ = self._eta(P, ob)
            with np.errstate(divide="ignore", over="ignore"):  # on the boundary: +inf, as it should
                term = np.where(eta <= 0.0, np.inf,
                                self.kr / self.gamma * np.maximum(1.0 / np.maximum(eta, 1e-300) - 1.0 / self.eta0, 0.0)
                                ** self.gamma)
            U = U + term
        return U

    def repulsive_force(self, p: npt.ArrayLike) -> FloatArray:
        """Sum of f_r,i at points (..., 2)."""
        P = np.asarray(p, dtype=np.float64)
        F = np.zeros(P.shape)
        for ob in self.obstacles:
            eta, grad = self._eta(P, ob)
            F = F + _repulsive(eta, grad, self.kr, self.eta0, self.gamma)
        return F

    def potential(self, p: npt.ArrayLike) -> FloatArray:
        """U = U_a + sum U_r,i."""
        return np.asarray(self.attractive_potential(p) + self.repulsive_potential(p), dtype=np.float64)

    def force(self, p: npt.ArrayLike) -> FloatArray:
        """f = -grad U."""
        return np.asarray(self.attractive_force(p) + self.repulsive_force(p), dtype=np.float64)

    def free(self, p: FloatArray) -> bool:
        """The disc at p clears every obstacle."""
        return all(float(ob.point_distance(p[None, :])[0]) > self.rho for ob in self.obstacles)


def _repulsive(eta: FloatArray, grad: FloatArray, kr: float, eta0: float, gamma: float) -> FloatArray:
    inside = (eta > 0.0) & (eta <= eta0)
    e = np.where(inside, eta, 1.0)
    mag = np.where(inside, kr / e**2 * np.maximum(1.0 / e - 1.0 / eta0, 0.0) ** (gamma - 1.0), 0.0)
    return np.asarray(mag[..., None] * grad, dtype=np.float64)


@dataclass(frozen=True)
class DescentResult:
    """Gradient-descent outcome.

    Attributes:
        path: visited points (k, 2). reached: the goal was reached within ``goal_tol``.
        minima: local minima where the descent stopped (m, 2), in order. escapes: successful escapes.
    """

    path: FloatArray
    reached: bool
    minima: FloatArray
    escapes: int


ForceFn = Callable[[FloatArray], FloatArray]


def _descend(field: PotentialField, p0: FloatArray, alpha: float, f_max: float, max_steps: int, goal_tol: float,
             force_tol: float, stall_window: int, stall_tol: float,
             force: ForceFn | None = None) -> tuple[list[FloatArray], str]:
    g = np.asarray(field.goal, dtype=np.float64)
    pts = [p0]
    p = p0
    for k in range(max_steps):
        if float(np.linalg.norm(p - g)) <= goal_tol:
            return pts, "goal"
        f = field.force(p) if force is None else force(p)
        nf = float(np.linalg.norm(f))
        if nf <= force_tol:
            return pts, "minimum"
        p = p + alpha * f / max(1.0, nf / f_max)
        pts.append(p)
        if k >= stall_window and float(np.linalg.norm(p - pts[-1 - stall_window])) <= stall_tol:
            return pts, "minimum"
    return pts, "steps"


def descend(field: PotentialField, start: npt.ArrayLike, rng: np.random.Generator | None = None,
            alpha: float = 0.01, f_max: float = 5.0, max_steps: int = 20000, goal_tol: float = 0.02,
            force_tol: float = 1e-6, stall_window: int = 50, stall_tol: float = 2e-3, escape: bool = True,
            max_escapes: int = 20, walk_steps: int = 20, walk_step: float = 0.05,
            force: ForceFn | None = None) -> DescentResult:
    """Gradient descent with local-minimum detection and (with ``rng`` and ``escape``) randomised escapes.

    ``force`` replaces ``field.force`` (e.g. the attractive force plus :func:`scan_force` of a scan
    taken at each point: the reactive planner); ``field`` still gives the potential and free space.
    """
    p = np.asarray(start, dtype=np.float64)
    path: list[FloatArray] = []
    minima: list[FloatArray] = []
    escapes = 0
    pts, why = _descend(field, p, alpha, f_max, max_steps, goal_tol, force_tol, stall_window, stall_tol, force)
    path += pts
    while why == "minimum":
        m = path[-1]
        minima.append(m)
        if not escape or rng is None:
            break
        u_min = float(field.potential(m))
        n_walk = walk_steps
        left = False
        for _ in range(max_escapes):
            q = m.copy()
            walk = [q]
            for _ in range(n_walk):
                ang = rng.uniform(0.0, 2.0 * math.pi)
                cand = q + walk_step * np.array([math.cos(ang), math.sin(ang)])
                if field.free(cand):
                    q = cand
                    walk.append(q)
            pts, why = _descend(field, q, alpha, f_max, max_steps, goal_tol, force_tol, stall_window, stall_tol,
                                force)
            if why == "goal" or float(field.potential(pts[-1])) < u_min - 1e-9:
                path += walk[1:] + pts
                escapes += 1
                left = True
                break
            n_walk *= 2
        if not left:
            why = "stuck"
    g = np.asarray(field.goal, dtype=np.float64)
    P = np.array(path)
    return DescentResult(P, bool(np.linalg.norm(P[-1] - g) <= goal_tol),
                         np.array(minima).reshape(-1, 2), escapes)


def local_minimum_setup(ka: float = 1.0, kr: float = 0.05, eta0: float = 0.5, h: float = 1.5,
                        half_side: float = 0.5) -> tuple[PotentialField, FloatArray, FloatArray]:
    """003 Fig. S12.5 re-derived: goal at the origin, a square obstacle centred at (0, h) between it and the start.

    On the axis x = 0 beyond the obstacle's far face (y = h + a) the attractive force -k_a y and the
    repulsive force k_r (1/eta - 1/eta0) / eta^2 (eta = y - h - a) balance at one point P. Along the
    face the repulsive equipotentials are straight, and the attractive potential along them is lowest
    at x = 0, so P is a minimum in x as well (the manual's argument on the line AB): a local minimum
    with a positive definite Hessian. Returns ``(field, P, start)``, start = (0, h + a + 1.5).
    """
    a = half_side
    box = Polygon.box((0.0, h), (2 * a, 2 * a))
    field = PotentialField((0.0, 0.0), (box,), ka=ka, kr=kr, eta0=eta0)
    face = h + a

    def balance(eta: float) -> float:
        return ka * (face + eta) - kr * (1.0 / eta - 1.0 / eta0) / eta**2

    lo, hi = 1e-6, eta0  # balance(lo) < 0 < balance(hi)
    for _ in range(200):  # bisection to round-off
        mid = 0.5 * (lo + hi)
        if balance(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    P = np.array([0.0, face + 0.5 * (lo + hi)])
    return field, P, np.array([0.0, face + 1.5])


# ----------------------------------------------------------------------------- laser
def simulate_scan(pose: npt.ArrayLike, obstacles: Sequence[Obstacle], angles: npt.ArrayLike,
                  range_max: float) -> FloatArray:
    """Ranges from a sensor at pose (x, y, theta) along beam angles (robot frame) [m]; inf = no return."""
    x, y, th = (float(v) for v in np.asarray(pose, dtype=np.float64))
    ang = np.asarray(angles, dtype=np.float64) + th
    dx, dy = np.cos(ang), np.sin(ang)
    r = np.full(ang.shape, np.inf)
    for ob in obstacles:
        if isinstance(ob, Circle):
            cx, cy = ob.center[0] - x, ob.center[1] - y
            b = dx * cx + dy * cy
            disc = b * b - (cx * cx + cy * cy - ob.radius**2)
            ok = disc >= 0.0
            t = np.where(ok, b - np.sqrt(np.where(ok, disc, 0.0)), np.inf)
            r = np.minimum(r, np.where(t >= 0.0, t, np.inf))
        else:
            v = np.asarray(ob.vertices, dtype=np.float64)
            for i in range(v.shape[0]):
                (ax, ay), (bx, by) = v[i] - (x, y), v[(i + 1) % v.shape[0]] - (x, y)
                ex, ey = bx - ax, by - ay
                den = dx * ey - dy * ex
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = (ax * ey - ay * ex) / den
                    s = (ax * dy - ay * dx) / den
                hit = (np.abs(den) > 1e-15) & (t >= 0.0) & (s >= 0.0) & (s <= 1.0)
                r = np.minimum(r, np.where(hit, t, np.inf))
    return np.asarray(np.where(r <= range_max, r, np.inf), dtype=np.float64)


def scan_force(pose: npt.ArrayLike, angles: npt.ArrayLike, ranges: npt.ArrayLike, rho: float, kr: float,
               eta0: float, jump: float = 0.2, gamma: float = 2.0) -> FloatArray:
    """Repulsive force (world frame, (2,)) of the obstacles seen in a scan, for a disc robot of radius rho.

    Beams with a finite range are grouped into obstacles (consecutive beams, split where the range
    jumps by more than ``jump`` m; the scan wraps if it covers the full circle); each obstacle's
    nearest beam gives eta_i = r_min - rho and grad eta_i = -(beam direction in the world).
    """
    th = float(np.asarray(pose, dtype=np.float64)[2])
    ang = np.asarray(angles, dtype=np.float64)
    r = np.asarray(ranges, dtype=np.float64)
    ok = np.isfinite(r)
    n = r.size
    if not np.any(ok):
        return np.zeros(2)
    groups: list[list[int]] = []
    cur: list[int] = []
    for i in range(n):
        if ok[i] and cur and abs(r[i] - r[cur[-1]]) <= jump:
            cur.append(i)
        else:
            if cur:
                groups.append(cur)
            cur = [i] if ok[i] else []
    if cur:
        groups.append(cur)
    full = float(ang[-1] - ang[0]) + float(ang[1] - ang[0]) if n > 1 else 0.0
    if (len(groups) > 1 and abs(full - 2 * math.pi) < 1e-9 and groups[0][0] == 0 and groups[-1][-1] == n - 1
            and abs(r[0] - r[-1]) <= jump):
        groups[0] = groups.pop() + groups[0]
    F = np.zeros(2)
    for g in groups:
        i = g[int(np.argmin(r[g]))]
        eta = np.array([r[i] - rho])
        a = ang[i] + th
        grad = -np.array([[math.cos(a), math.sin(a)]])
        F += _repulsive(eta, grad, kr, eta0, gamma)[0]
    return F


# ----------------------------------------------------------------------------- reactive unicycle
@dataclass(frozen=True)
class ReactiveParams:
    """Reactive potential-field driving of a disc unicycle from a laser scan (003 Fig. S12.6).

    Attributes:
        ka: attractive (paraboloid) gain [1/s]. kr: repulsive gain. eta0: range of influence [m].
        rho: robot radius [m] (eta_i - rho). jump: range jump that splits two obstacles in a scan [m].
        v_max: largest forward speed [m/s]. omega_max: largest turn rate [rad/s].
        k_omega: heading gain [1/s]. goal_tolerance: distance at which the robot stops [m].
    """

    ka: float = 1.0
    kr: float = 0.05
    eta0: float = 0.6
    rho: float = 0.25
    jump: float = 0.2
    v_max: float = 0.5
    omega_max: float = 2.0
    k_omega: float = 3.0
    goal_tolerance: float = 0.05

    def __post_init__(self) -> None:
        if not (self.ka > 0.0 and self.kr >= 0.0 and self.eta0 > 0.0 and self.rho >= 0.0 and self.jump > 0.0
                and self.v_max > 0.0 and self.omega_max > 0.0 and self.k_omega > 0.0 and self.goal_tolerance >= 0.0):
            raise ValueError(f"invalid reactive parameters {self}")


def reactive_command(pose: npt.ArrayLike, goal: npt.ArrayLike, angles: npt.ArrayLike, ranges: npt.ArrayLike,
                     p: ReactiveParams) -> tuple[float, float, FloatArray]:
    """(v, omega, total force) of the reactive planner for a unicycle at ``pose`` (x, y, theta).

    The total force f = k_a (p_g - p) + scan_force(...) is the reference velocity of a point robot
    (003 §12.6: the force as a velocity command); a unicycle cannot move sideways, so it turns
    towards the force, omega = k_omega wrap(atan2(f_y, f_x) - theta) (limited to omega_max), and
    drives along its heading with the force's component there, v = min(v_max, |f| cos e) (never
    backwards: it turns on the spot while the force points behind it). Zero within goal_tolerance.
    """
    q = np.asarray(pose, dtype=np.float64)
    e = np.asarray(goal, dtype=np.float64)[:2] - q[:2]
    f = p.ka * e + scan_force(q, angles, ranges, p.rho, p.kr, p.eta0, p.jump)
    if float(np.linalg.norm(e)) <= p.goal_tolerance:
        return 0.0, 0.0, f
    err = math.atan2(f[1], f[0]) - float(q[2])
    err = (err + math.pi) % (2.0 * math.pi) - math.pi
    v = min(p.v_max, max(0.0, float(np.linalg.norm(f)) * math.cos(err)))
    w = max(-p.omega_max, min(p.omega_max, p.k_omega * err))
    return v, w, f


def simulate_reactive(start: npt.ArrayLike, goal: npt.ArrayLike, obstacles: Sequence[Obstacle], p: ReactiveParams,
                      dt: float, steps: int, angles: npt.ArrayLike, range_max: float,
                      first_command_step: int = 1) -> FloatArray:
    """Closed loop of :func:`reactive_command` on the exact unicycle, a scan per step: postures (steps + 1, 3).

    The command computed at step k (from the pose and the scan there) is held over [k dt, (k + 1) dt];
    steps before ``first_command_step`` stand still (the simulator's first step is taken before the
    first command arrives).
    """
    q = np.asarray(start, dtype=np.float64).copy()
    out = [q.copy()]
    for k in range(steps):
        v = w = 0.0
        if k >= first_command_step:
            v, w, _f = reactive_command(q, goal, angles, simulate_scan(q, obstacles, angles, range_max), p)
        q = unicycle_arc(q, v, w, dt)[0]
        out.append(q.copy())
    return np.array(out)
