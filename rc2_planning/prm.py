"""Probabilistic roadmap (PRM) on the configuration torus of a planar arm.

Samples of C_free are the roadmap's nodes; each is joined to at most ``max_neighbours`` others no
farther than ``max_distance`` (torus distance d3, 003 Problem 12.2) when the local planner's straight
torus segment between them is free under the dense check. The start and goal are added and joined
the same way, and the shortest roadmap path (Dijkstra on d3 edge lengths) is returned, unwrapped.

References:
    003 Fig. S12.3 and its text (parameters: number of samples, maximum number of neighbours, maximum
    distance between neighbours; the square C treated as a torus).
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rc2_planning.cspace import FloatArray, IntArray, PlanarArm, torus_distance, unwrap_path

__all__ = ["PRM", "PlanResult", "RoadmapParams"]


@dataclass(frozen=True)
class PlanResult:
    """Outcome of a sampling-based query.

    Attributes:
        path: waypoints (k, n), unwrapped (continuous angles from the start), or None on failure.
        nodes: the roadmap/tree configurations (m, n) (for plots).
        edges: index pairs (e, 2) into ``nodes`` (for plots).
        reason: why it failed ("" on success).
    """

    path: FloatArray | None
    nodes: FloatArray
    edges: IntArray
    reason: str = ""

    @property
    def success(self) -> bool:
        """A path was found."""
        return self.path is not None


@dataclass(frozen=True)
class RoadmapParams:
    """PRM parameters.

    Attributes:
        samples: nodes sampled in C_free.
        max_neighbours: connections tried per node (nearest first).
        max_distance: largest torus distance of an edge [rad].
        step: dense-check step of the local planner [rad].
        lazy: check an edge only when a shortest path uses it (Lazy PRM: colliding edges are
            removed and the search repeated), instead of every edge when the roadmap is built.
    """

    samples: int = 200
    max_neighbours: int = 10
    max_distance: float = 1.5
    step: float = 0.01
    lazy: bool = True


class PRM:
    """A roadmap built once (:meth:`build`) and queried many times (:meth:`query`)."""

    def __init__(self, arm: PlanarArm, params: RoadmapParams = RoadmapParams()) -> None:
        if params.samples < 1 or params.max_neighbours < 1 or not params.max_distance > 0.0 or not params.step > 0:
            raise ValueError(f"invalid PRM parameters {params}")
        self.arm = arm
        self.p = params
        self.nodes = np.zeros((0, arm.n))
        self.adj: list[dict[int, float]] = []
        self.checked: set[tuple[int, int]] = set()  # edges known free (lazy mode)

    def build(self, rng: np.random.Generator) -> PRM:
        """Sample ``samples`` free configurations and connect them."""
        self.nodes = self.arm.sample_free(rng, self.p.samples)
        self.adj = [{} for _ in range(self.nodes.shape[0])]
        self.checked = set()
        self._connect(np.arange(self.nodes.shape[0]))
        return self

    def _connect(self, new: IntArray) -> None:
        """Join each node in ``new`` to its nearest neighbours (one vectorised local-planner pass)."""
        pairs: list[tuple[int, int]] = []
        weights: list[float] = []
        seen: set[tuple[int, int]] = set()
        D = torus_distance(self.nodes[new][:, None, :], self.nodes[None, :, :], self.arm.wrap)  # (k, m)
        D[np.arange(new.size), new] = np.inf
        near = np.argsort(D, axis=1)[:, : self.p.max_neighbours]
        for r, i in enumerate(new.tolist()):
            for j in near[r].tolist():
                key = (min(i, j), max(i, j))
                if D[r, j] > self.p.max_distance or key in seen or j in self.adj[i]:
                    continue
                seen.add(key)
                pairs.append((i, j))
                weights.append(float(D[r, j]))
        if not pairs:
            return
        E = np.array(pairs)
        ok = (np.ones(len(pairs), dtype=bool) if self.p.lazy
              else self.arm.motions_free(self.nodes[E[:, 0]], self.nodes[E[:, 1]], self.p.step))
        for (i, j), w, free in zip(pairs, weights, ok.tolist()):
            if free:
                self.adj[i][j] = w
                self.adj[j].setdefault(i, w)

    def edges(self) -> IntArray:
        """Every edge once, (e, 2)."""
        e = [(i, j) for i, nb in enumerate(self.adj) for j in nb if i < j]
        return np.array(e, dtype=np.int64).reshape(-1, 2)

    def query(self, q_start: npt.ArrayLike, q_goal: npt.ArrayLike) -> PlanResult:
        """Shortest roadmap path from ``q_start`` to ``q_goal`` (both joined to the roadmap first)."""
        qs = np.asarray(q_start, dtype=np.float64)
        qg = np.asarray(q_goal, dtype=np.float64)
        for name, q in (("start", qs), ("goal", qg)):
            if q.shape != (self.arm.n,) or not np.all(np.isfinite(q)):
                return PlanResult(None, self.nodes, self.edges(), f"{name} must be {self.arm.n} finite angles")
            if not self.arm.is_free(q):
                return PlanResult(None, self.nodes, self.edges(), f"{name} configuration is in collision")
        base = self.nodes.shape[0]
        self.nodes = np.vstack([self.nodes, qs, qg])
        self.adj += [{}, {}]
        try:
            if (torus_distance(qs, qg, self.arm.wrap) <= self.p.max_distance
                    and self.arm.motion_free(qs, qg, self.p.step)):
                w = float(torus_distance(qs, qg, self.arm.wrap))
                self.adj[base][base + 1] = w
                self.adj[base + 1][base] = w
            self._connect(np.array([base, base + 1]))
            idx = self._search(base, base + 1)
            nodes, edges = self.nodes.copy(), self.edges()
        finally:  # queries leave the roadmap as built
            for nb in self.adj[:base]:
                nb.pop(base, None)
                nb.pop(base + 1, None)
            self.checked = {e for e in self.checked if e[1] < base}
            self.adj = self.adj[:base]
            self.nodes = self.nodes[:base]
        if idx is None:
            return PlanResult(None, nodes, edges, "start and goal are not connected by the roadmap")
        return PlanResult(unwrap_path(nodes[idx], self.arm.wrap), nodes, edges)


    def _search(self, s: int, g: int) -> list[int] | None:
        """Dijkstra; in lazy mode the path's unchecked edges are checked and colliding ones removed, repeatedly."""
        while True:
            idx = _dijkstra(self.adj, s, g)
            if idx is None or not self.p.lazy:
                return idx
            todo = [(min(a, b), max(a, b)) for a, b in itertools.pairwise(idx)]
            todo = [e for e in todo if e not in self.checked]
            if not todo:
                return idx
            E = np.array(todo)
            ok = self.arm.motions_free(self.nodes[E[:, 0]], self.nodes[E[:, 1]], self.p.step)
            for (a, b), free in zip(todo, ok.tolist()):
                if free:
                    self.checked.add((a, b))
                else:
                    self.adj[a].pop(b, None)
                    self.adj[b].pop(a, None)


def _dijkstra(adj: list[dict[int, float]], s: int, g: int) -> list[int] | None:
    dist = {s: 0.0}
    prev: dict[int, int] = {}
    heap = [(0.0, s)]
    done: set[int] = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u == g:
            out = [g]
            while out[-1] != s:
                out.append(prev[out[-1]])
            return out[::-1]
        for v, w in adj[u].items():
            nd = d + w
            if nd < dist.get(v, math.inf):
                dist[v] = nd
                prev[v] = u
                heapq.heappush(heap, (nd, v))
    return None
