"""OMPL as a planning backend for a planar arm, behind the interface of rc2's PRM / RRT / RRT-Connect.

:class:`OMPLPlanner` solves the same query as :class:`rc2_planning.prm.PRM` and
:class:`rc2_planning.rrt.RRT` and returns the same :class:`rc2_planning.prm.PlanResult`: the
configuration space is a compound of one ``SO2StateSpace`` per joint (the torus of 003 Problem 12.2,
OMPL's SO2 distance is the short way round, so OMPL's metric is d3), the validity checker is rc2's
exact link-obstacle test (:meth:`PlanarArm.is_free`), and the motion resolution is the same dense
check step (OMPL checks its motions every ``step`` rad of the largest joint change). The path comes
back unwrapped from the start, like rc2's. The tree / roadmap is OMPL's planner data.

``ompl`` (the PyPI bindings) is optional: without it :class:`OMPLPlanner` raises
:class:`OMPLUnavailable` with what to install.

References:
    003 ch. 12 (PRM, RRT on the configuration torus); OMPL's ``PRM``, ``RRT``, ``RRTConnect``.
"""

from __future__ import annotations

import gc
from typing import Any

import numpy as np
import numpy.typing as npt

from rc2_planning.cspace import FloatArray, PlanarArm, torus_difference, unwrap_path
from rc2_planning.prm import PlanResult

__all__ = ["OMPL_PLANNERS", "OMPLPlanner", "OMPLUnavailable", "ompl_available"]

#: rc2 name -> OMPL geometric planner class name
OMPL_PLANNERS = {"prm": "PRM", "rrt": "RRT", "rrt_connect": "RRTConnect"}


class OMPLUnavailable(ImportError):
    """The ``ompl`` Python bindings are not installed."""


def _import_ompl() -> tuple[Any, Any, Any]:
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as exc:
        raise OMPLUnavailable(
            f"the OMPL backend needs the 'ompl' Python bindings (pip install ompl, or the 'test' extra of "
            f"rc2: pip install -e '.[test]'): {exc}") from exc
    return ob, og, ou


def ompl_available() -> bool:
    """The ``ompl`` bindings import."""
    try:
        _import_ompl()
    except OMPLUnavailable:
        return False
    return True


class OMPLPlanner:
    """OMPL's PRM, RRT or RRT-Connect for a planar revolute arm (all joints wrapping).

    Args:
        arm: the arm among its obstacles (rc2's collision checker is OMPL's validity checker).
        planner: ``prm``, ``rrt`` or ``rrt_connect`` (OMPL's PRM, RRT, RRTConnect).
        time_limit: OMPL solve time [s] (its budget; OMPL plans by time, rc2 by samples/iterations).
        step: motion-check resolution [rad] (largest joint change between two checked states).
        simplify_s: time for OMPL's own path simplification (0 = the raw path).

    Raises:
        OMPLUnavailable: ``ompl`` is not installed.
        ValueError: unknown planner, non-wrapping joints, or a bad budget.
    """

    def __init__(self, arm: PlanarArm, planner: str = "rrt_connect", time_limit: float = 1.0, step: float = 0.01,
                 simplify_s: float = 0.0) -> None:
        if planner not in OMPL_PLANNERS:
            raise ValueError(f"OMPL planner must be one of {sorted(OMPL_PLANNERS)}, got {planner!r}")
        if not (time_limit > 0.0 and step > 0.0 and simplify_s >= 0.0):
            raise ValueError(f"need time_limit > 0, step > 0, simplify_s >= 0 (got {time_limit}, {step}, {simplify_s})")
        if not np.all(arm.wrap):
            raise ValueError("the OMPL backend handles revolute (wrapping) joints only")
        self.ob, self.og, self.ou = _import_ompl()
        self.ou.setLogLevel(self.ou.LogLevel.LOG_NONE)
        self.arm, self.planner, self.time_limit, self.step, self.simplify_s = arm, planner, time_limit, step, simplify_s

    def plan(self, q_start: npt.ArrayLike, q_goal: npt.ArrayLike, rng: np.random.Generator) -> PlanResult:
        """Solve ``q_start`` -> ``q_goal``; OMPL's generator is seeded from ``rng`` (reproducible per seed)."""
        ob, og, ou = self.ob, self.og, self.ou
        qs, qg = np.asarray(q_start, dtype=np.float64), np.asarray(q_goal, dtype=np.float64)
        n = self.arm.n
        for name, q in (("start", qs), ("goal", qg)):
            if q.shape != (n,) or not np.all(np.isfinite(q)):
                return PlanResult(None, np.zeros((0, n)), np.zeros((0, 2), dtype=np.int64),
                                  f"{name} must be {n} finite angles")
            if not self.arm.is_free(q):
                return PlanResult(None, qs[None, :], np.zeros((0, 2), dtype=np.int64),
                                  f"{name} configuration is in collision")
        ou.RNG.setSeed(int(rng.integers(1, 2**31 - 1)))  # OMPL seeds must be > 0
        sp = ob.CompoundStateSpace()
        for _ in range(n):
            sp.addSubspace(ob.SO2StateSpace(), 1.0)
        ss = og.SimpleSetup(sp)
        arm = self.arm
        ss.setStateValidityChecker(lambda s: arm.is_free(np.array([s[i].value for i in range(n)])))
        si = ss.getSpaceInformation()
        # OMPL's resolution is a fraction of the space's extent, measured in its (d3) distance; a motion
        # of d3 length L is checked every L/ceil(L/(r extent)) >= the largest joint change per check
        si.setStateValidityCheckingResolution(self.step / sp.getMaximumExtent())
        a, b = sp.allocState(), sp.allocState()
        for i in range(n):
            a[i].value, b[i].value = float(qs[i]), float(qg[i])
        ss.setStartAndGoalStates(a, b)
        ss.setPlanner(getattr(og, OMPL_PLANNERS[self.planner])(si))
        try:
            ss.solve(self.time_limit)
            nodes, edges = self._planner_data(ss, si, n)
            if not ss.haveExactSolutionPath():
                return PlanResult(None, nodes, edges, f"OMPL {OMPL_PLANNERS[self.planner]} found no path in "
                                  f"{self.time_limit:g} s")
            if self.simplify_s > 0.0:
                ss.simplifySolution(self.simplify_s)
            p = ss.getSolutionPath()
            raw = np.array([[p.getState(k)[i].value for i in range(n)] for k in range(p.getStateCount())])
        finally:
            del ss, si, sp
            gc.collect()  # OMPL's Python callbacks keep the setup alive otherwise
        path = unwrap_path(np.vstack([qs[None, :], raw[1:]]))
        path[-1] = path[-2] + torus_difference(path[-2], qg)  # exact goal angles, continuous
        return PlanResult(path, nodes, edges)

    def _planner_data(self, ss: Any, si: Any, n: int) -> tuple[FloatArray, npt.NDArray[np.int64]]:
        ob = self.ob
        try:
            pd = ob.PlannerData(si)
            ss.getPlannerData(pd)
            m = pd.numVertices()
            nodes = np.array([[pd.getVertex(k).getState()[i].value for i in range(n)] for k in range(m)])
            edges = [(k, int(j)) for k in range(m) for j in pd.getEdges(k)]
        except (AttributeError, TypeError, RuntimeError):  # older bindings: no planner data, plots only
            return np.zeros((0, n)), np.zeros((0, 2), dtype=np.int64)
        return nodes.reshape(-1, n), np.asarray(edges, dtype=np.int64).reshape(-1, 2)

