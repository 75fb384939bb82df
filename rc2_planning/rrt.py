"""Rapidly-exploring random trees: RRT and RRT-Connect for a planar arm, RRT with motion primitives for a unicycle.

Arm trees grow on the configuration torus: the nearest node is the one closest in torus distance
d3 (003 Problem 12.2), and a node is extended by at most ``step_size`` along the short-way torus
segment towards the sample, accepted when that segment passes the dense check. RRT-Connect grows
two trees and greedily connects them (each new node of one tree pulls the other as far as it can).

The unicycle RRT (003 Fig. S12.4) extends the nearest node by the motion primitive, out of a fixed
set of constant (v, omega) inputs held for ``duration``, whose end is closest to the sample; the
unicycle kinematics x' = v cos(theta), y' = v sin(theta), theta' = omega are integrated exactly (arcs
of circle), and each primitive is checked every ``check_step`` metres against the obstacles grown by
the robot's radius.

References:
    003 Fig. S12.3 (2R arm in C), Fig. S12.4 (unicycle RRT with motion primitives), ch. 11 (unicycle model).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rc2_planning.cspace import (
    FloatArray,
    Obstacle,
    PlanarArm,
    torus_difference,
    torus_distance,
    unwrap_path,
    wrap_angle,
)
from rc2_planning.prm import PlanResult

__all__ = ["RRT", "RRTConnect", "TreeParams", "UnicycleRRT", "UnicycleResult", "timed_unicycle", "unicycle_arc"]

TRAPPED, ADVANCED, REACHED = 0, 1, 2


@dataclass(frozen=True)
class TreeParams:
    """RRT parameters.

    Attributes:
        max_iterations: samples drawn before giving up.
        step_size: largest extension [rad, torus distance].
        goal_bias: probability of sampling the goal (RRT only).
        goal_tolerance: a node this close to the goal is joined to it directly [rad].
        step: dense-check step [rad].
    """

    max_iterations: int = 3000
    step_size: float = 0.3
    goal_bias: float = 0.1
    goal_tolerance: float = 0.3
    step: float = 0.01


class _Tree:
    def __init__(self, root: FloatArray, cap: int) -> None:
        self.q = np.zeros((cap + 1, root.size))
        self.q[0] = root
        self.parent = np.full(cap + 1, -1, dtype=np.int64)
        self.size = 1

    def add(self, q: FloatArray, parent: int) -> int:
        self.q[self.size] = q
        self.parent[self.size] = parent
        self.size += 1
        return self.size - 1

    def branch(self, i: int) -> list[int]:
        out = [i]
        while self.parent[out[-1]] >= 0:
            out.append(int(self.parent[out[-1]]))
        return out[::-1]

    def edges(self) -> npt.NDArray[np.int64]:
        idx = np.arange(1, self.size)
        return np.column_stack([self.parent[1:self.size], idx]).astype(np.int64)


def _check_query(arm: PlanarArm, qs: FloatArray, qg: FloatArray) -> str:
    for name, q in (("start", qs), ("goal", qg)):
        if q.shape != (arm.n,) or not np.all(np.isfinite(q)):
            return f"{name} must be {arm.n} finite angles"
        if not arm.is_free(q):
            return f"{name} configuration is in collision"
    return ""


class _Grower:
    def __init__(self, arm: PlanarArm, p: TreeParams) -> None:
        if p.max_iterations < 1 or not p.step_size > 0.0 or not 0.0 <= p.goal_bias <= 1.0 or not p.step > 0:
            raise ValueError(f"invalid RRT parameters {p}")
        self.arm = arm
        self.p = p

    def extend(self, tree: _Tree, target: FloatArray) -> tuple[int, int]:
        """One RRT step towards ``target``: (status, index of the new node or -1)."""
        d = torus_distance(tree.q[:tree.size], target, self.arm.wrap)
        near = int(np.argmin(d))
        qn = tree.q[near]
        diff = torus_difference(qn, target, self.arm.wrap)
        dist = float(d[near])
        if dist <= self.p.step_size:
            qnew, status = qn + diff, REACHED
        else:
            qnew, status = qn + diff * (self.p.step_size / dist), ADVANCED
        if not self.arm.motion_free(qn, qnew, self.p.step):
            return TRAPPED, -1
        return status, tree.add(wrap_angle(qnew) if np.all(self.arm.wrap) else qnew, near)

    def sample(self, rng: np.random.Generator) -> FloatArray:
        return rng.uniform(-math.pi, math.pi, size=self.arm.n)


class RRT(_Grower):
    """Single-tree RRT with goal bias."""

    def __init__(self, arm: PlanarArm, params: TreeParams = TreeParams()) -> None:
        super().__init__(arm, params)

    def plan(self, q_start: npt.ArrayLike, q_goal: npt.ArrayLike, rng: np.random.Generator) -> PlanResult:
        """Grow from ``q_start`` until a node joins ``q_goal`` or the iterations run out."""
        qs, qg = np.asarray(q_start, dtype=np.float64), np.asarray(q_goal, dtype=np.float64)
        why = _check_query(self.arm, qs, qg)
        tree = _Tree(qs, self.p.max_iterations + 1)
        if why:
            return PlanResult(None, tree.q[:1], tree.edges(), why)
        for _ in range(self.p.max_iterations):
            target = qg if rng.random() < self.p.goal_bias else self.sample(rng)
            _status, i = self.extend(tree, target)
            if i < 0:
                continue
            qi = tree.q[i]
            if (torus_distance(qi, qg, self.arm.wrap) <= self.p.goal_tolerance
                    and self.arm.motion_free(qi, qg, self.p.step)):
                g = tree.add(qg, i)
                return PlanResult(unwrap_path(tree.q[tree.branch(g)], self.arm.wrap), tree.q[:tree.size].copy(),
                                  tree.edges())
        return PlanResult(None, tree.q[:tree.size].copy(), tree.edges(),
                          f"no path within {self.p.max_iterations} iterations")


class RRTConnect(_Grower):
    """Bidirectional RRT-Connect (extend one tree, connect the other greedily, swap)."""

    def __init__(self, arm: PlanarArm, params: TreeParams = TreeParams()) -> None:
        super().__init__(arm, params)

    def plan(self, q_start: npt.ArrayLike, q_goal: npt.ArrayLike, rng: np.random.Generator) -> PlanResult:
        """Grow trees from both ends until they meet or the iterations run out."""
        qs, qg = np.asarray(q_start, dtype=np.float64), np.asarray(q_goal, dtype=np.float64)
        why = _check_query(self.arm, qs, qg)
        cap = 2 * self.p.max_iterations + 2
        ta, tb = _Tree(qs, cap), _Tree(qg, cap)
        if why:
            return PlanResult(None, qs[None, :], np.zeros((0, 2), dtype=np.int64), why)
        a_is_start = True
        for _ in range(self.p.max_iterations):
            _status, i = self.extend(ta, self.sample(rng))
            if i >= 0:
                target = ta.q[i]
                while True:
                    st, j = self.extend(tb, target)
                    if st != ADVANCED:
                        break
                if st == REACHED:
                    pa = ta.q[ta.branch(i)]  # root of ta ... meeting node
                    pb = tb.q[tb.branch(j)]  # root of tb ... meeting node
                    path = np.vstack([pa, pb[::-1][1:]]) if a_is_start else np.vstack([pb, pa[::-1][1:]])
                    return PlanResult(unwrap_path(path, self.arm.wrap), *self._both(ta, tb))
            ta, tb = tb, ta
            a_is_start = not a_is_start
        return PlanResult(None, *self._both(ta, tb), reason=f"no path within {self.p.max_iterations} iterations")

    @staticmethod
    def _both(ta: _Tree, tb: _Tree) -> tuple[FloatArray, npt.NDArray[np.int64]]:
        nodes = np.vstack([ta.q[:ta.size], tb.q[:tb.size]])
        edges = np.vstack([ta.edges(), tb.edges() + ta.size])
        return nodes, edges


# ----------------------------------------------------------------------------- unicycle
def unicycle_arc(state: npt.ArrayLike, v: float, omega: float, t: npt.ArrayLike) -> FloatArray:
    """Exact unicycle motion from ``state`` = (x, y, theta) under constant (v, omega) at times t: (N, 3)."""
    x, y, th = (float(s) for s in np.asarray(state, dtype=np.float64))
    ts = np.atleast_1d(np.asarray(t, dtype=np.float64))
    if abs(omega) < 1e-12:
        return np.column_stack([x + v * ts * math.cos(th), y + v * ts * math.sin(th), np.full(ts.size, th)])
    th_t = th + omega * ts
    r = v / omega
    return np.column_stack([x + r * (np.sin(th_t) - math.sin(th)), y - r * (np.cos(th_t) - math.cos(th)), th_t])


@dataclass(frozen=True)
class UnicycleResult:
    """Unicycle RRT outcome.

    Attributes:
        states: (k, 3) tree states along the solution (x, y, theta), start first, or None.
        controls: (k-1, 2) the (v, omega) primitive applied from each state to the next.
        duration: how long each primitive is held [s].
        tree: all tree states (m, 3); parents: (m,) parent index (-1 at the root).
        reason: why it failed ("" on success).
    """

    states: FloatArray | None
    controls: FloatArray
    duration: float
    tree: FloatArray
    parents: npt.NDArray[np.int64]
    reason: str = ""

    @property
    def success(self) -> bool:
        """A path was found."""
        return self.states is not None


class UnicycleRRT:
    """RRT for a unicycle (disc of radius ``radius``) among circles and polygons in the (x, y) plane.

    Args:
        obstacles: circles and polygons.
        bounds: (x_min, x_max, y_min, y_max) of the sampling region and of the allowed workspace [m].
        radius: robot radius rho [m] (obstacles are grown by it).
        primitives: (v, omega) pairs [m/s, rad/s]; default forward/backward straight and turning.
        duration: time each primitive is held [s].
        check_step: collision-check spacing along a primitive [m].

    Samples are positions (x, y); the nearest node and the best primitive are chosen by the
    Euclidean distance of their positions to the sample (the heading is whatever the primitives give).
    """

    def __init__(self, obstacles: Sequence[Obstacle], bounds: Sequence[float], radius: float = 0.2,
                 primitives: Sequence[tuple[float, float]] = ((1.0, 0.0), (1.0, 1.0), (1.0, -1.0),
                                                               (-1.0, 0.0), (-1.0, 1.0), (-1.0, -1.0)),
                 duration: float = 0.5, check_step: float = 0.02) -> None:
        self.obstacles = tuple(obstacles)
        self.bounds = tuple(float(b) for b in bounds)
        if len(self.bounds) != 4 or self.bounds[0] >= self.bounds[1] or self.bounds[2] >= self.bounds[3]:
            raise ValueError(f"bounds must be (x_min, x_max, y_min, y_max), got {bounds}")
        self.radius = float(radius)
        self.primitives = np.asarray(primitives, dtype=np.float64)
        self.duration = float(duration)
        self.check_step = float(check_step)

    def free_points(self, P: FloatArray) -> npt.NDArray[np.bool_]:
        """Disc centres (N, 2) inside the bounds and farther than ``radius`` from every obstacle."""
        x0, x1, y0, y1 = self.bounds
        ok = (P[:, 0] >= x0) & (P[:, 0] <= x1) & (P[:, 1] >= y0) & (P[:, 1] <= y1)
        for ob in self.obstacles:
            ok &= ob.point_distance(P) > self.radius
        return np.asarray(ok, dtype=bool)

    def _rollout(self, s: FloatArray, v: float, w: float) -> FloatArray:
        m = max(2, math.ceil(abs(v) * self.duration / self.check_step) + 1)
        return unicycle_arc(s, v, w, np.linspace(0.0, self.duration, m))

    def plan(self, start: npt.ArrayLike, goal_xy: npt.ArrayLike, rng: np.random.Generator,
             max_iterations: int = 4000, goal_tolerance: float = 0.3, goal_bias: float = 0.1) -> UnicycleResult:
        """Grow from ``start`` (x, y, theta) until a state is within ``goal_tolerance`` of ``goal_xy``."""
        s0 = np.asarray(start, dtype=np.float64)
        g = np.asarray(goal_xy, dtype=np.float64)[:2]
        states = [s0]
        parents = [-1]
        controls: list[tuple[float, float]] = [(0.0, 0.0)]

        def fail(reason: str) -> UnicycleResult:
            return UnicycleResult(None, np.zeros((0, 2)), self.duration, np.array(states),
                                  np.array(parents, dtype=np.int64), reason)

        if not self.free_points(s0[None, :2])[0]:
            return fail("start is in collision")
        if not self.free_points(g[None, :])[0]:
            return fail("goal is in collision")
        x0, x1, y0, y1 = self.bounds
        for _ in range(max_iterations):
            target = g if rng.random() < goal_bias else rng.uniform((x0, y0), (x1, y1))
            S = np.array(states)
            d = np.linalg.norm(S[:, :2] - target, axis=1)
            near = int(np.argmin(d))
            rolls = [self._rollout(S[near], v, w) for v, w in self.primitives.tolist()]
            sizes = [r.shape[0] for r in rolls]
            ok = self.free_points(np.vstack(rolls)[:, :2])  # every primitive checked in one pass
            free = [bool(np.all(part)) for part in np.split(ok, np.cumsum(sizes)[:-1])]
            dist = [float(np.linalg.norm(r[-1, :2] - target)) if f else math.inf for r, f in zip(rolls, free)]
            k = int(np.argmin(dist))
            if not math.isfinite(dist[k]):
                continue
            end = rolls[k][-1]
            u = (float(self.primitives[k, 0]), float(self.primitives[k, 1]))
            end = np.array([end[0], end[1], float(wrap_angle(end[2]))])
            states.append(end)
            parents.append(near)
            controls.append(u)
            if float(np.linalg.norm(end[:2] - g)) <= goal_tolerance:
                idx = [len(states) - 1]
                while parents[idx[-1]] >= 0:
                    idx.append(parents[idx[-1]])
                idx = idx[::-1]
                return UnicycleResult(np.array([states[i] for i in idx]), np.array([controls[i] for i in idx[1:]]),
                                      self.duration, np.array(states), np.array(parents, dtype=np.int64))
        return fail(f"no path within {max_iterations} iterations")

    def trace(self, result: UnicycleResult, check_step: float | None = None) -> FloatArray:
        """The continuous motion of a solution, sampled along every primitive: (m, 3)."""
        if result.states is None:
            return np.zeros((0, 3))
        step = self.check_step if check_step is None else check_step
        out = [result.states[:1]]
        for s, (v, w) in zip(result.states[:-1], result.controls):
            m = max(2, math.ceil(abs(v) * self.duration / step) + 1)
            out.append(unicycle_arc(s, v, w, np.linspace(0.0, self.duration, m))[1:])
        return np.vstack(out)


def timed_unicycle(result: UnicycleResult, dt: float) -> tuple[FloatArray, FloatArray]:
    """The solution of a unicycle RRT as a timed posture sequence: times (m,) from 0 and postures (m, 3).

    Each primitive (v, omega) is held for ``result.duration`` and sampled every ``dt`` (its end always
    included), so a controller that applies the chord inputs of consecutive samples reproduces the
    arcs exactly (003 Fig. S12.4: the path is a concatenation of the primitives). Headings are unwrapped.

    Raises:
        ValueError: no solution or dt <= 0.
    """
    if result.states is None:
        raise ValueError(f"no unicycle solution to time: {result.reason}")
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt}")
    m = max(1, round(result.duration / dt))
    if abs(m * dt - result.duration) > 1e-9 * max(1.0, result.duration):
        m = math.ceil(result.duration / dt)
    tau = np.minimum(np.arange(1, m + 1) * dt, result.duration)
    ts, qs = [np.zeros(1)], [result.states[:1].copy()]
    s = result.states[0].copy()
    for k, (v, w) in enumerate(result.controls):
        arc = unicycle_arc(s, float(v), float(w), tau)
        ts.append(k * result.duration + tau)
        qs.append(arc)
        s = arc[-1].copy()  # continuous heading (the tree stores it wrapped)
    return np.concatenate(ts), np.vstack(qs)
