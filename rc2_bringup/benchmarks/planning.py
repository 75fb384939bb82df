"""``rc2 bench planning``: rc2's PRM / RRT / RRT-Connect against OMPL's on the 2R problems of 003 Fig. S12.3.

Both libraries solve the same problems (rc2_planning.motion_problems: the Fig. S12.3 query and its
reverse) through the same planner interface (OMPL through rc2_planning.ompl_backend.OMPLPlanner) on
the same configuration torus (OMPL: a compound of two SO2 spaces) with the same collision checker
(rc2's exact link-obstacle test; OMPL calls it once per state, every 0.01 rad along its motions, as
rc2's dense check does). Measured per planner pair over ``--seeds`` seeds, side by side in one run:
success rate within the budgets, median solve time, median path length (torus distance d3 of the
unwrapped path, raw and after the same random shortcutting, rc2_planning.pathtools.shortcut, for
both), and rc2/OMPL ratios. OMPL is the optional ``ompl`` package (PyPI bindings); without it only
rc2 runs.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rc2_planning.cspace import PlanarArm
from rc2_planning.motion_problems import FIG_S12_3_GOAL, FIG_S12_3_START, fig_s12_3_obstacles, planar_2r_arm
from rc2_planning.pathtools import path_length, shortcut
from rc2_planning.prm import PRM, RoadmapParams
from rc2_planning.rrt import RRT, RRTConnect, TreeParams

PLANNERS = ("prm", "rrt", "rrt_connect")
PRM_PARAMS = RoadmapParams(samples=100, max_neighbours=10, max_distance=1.2)
TREE_PARAMS = TreeParams(max_iterations=1500, step_size=0.3, goal_bias=0.1, goal_tolerance=0.3)
CHECK_STEP = 0.01  # [rad]


@dataclass
class Stats:
    ok: int = 0
    runs: int = 0
    times: list[float] | None = None
    lengths: list[float] | None = None
    simplified: list[float] | None = None

    def add(self, t: float, path: np.ndarray | None, simple: np.ndarray | None) -> None:
        self.runs += 1
        if self.times is None:
            self.times, self.lengths, self.simplified = [], [], []
        if path is None:
            return
        self.ok += 1
        self.times.append(t)
        assert self.lengths is not None and self.simplified is not None
        self.lengths.append(path_length(path))
        self.simplified.append(path_length(simple) if simple is not None else float("nan"))

    def med(self, what: str) -> float:
        v = getattr(self, what)
        return float(np.median(v)) if v else float("nan")


def rc2_solve(arm: PlanarArm, planner: str, qs: np.ndarray, qg: np.ndarray,
              seed: int) -> tuple[float, np.ndarray | None, np.ndarray | None]:
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    if planner == "prm":
        res = PRM(arm, PRM_PARAMS).build(rng).query(qs, qg)
    elif planner == "rrt":
        res = RRT(arm, TREE_PARAMS).plan(qs, qg, rng)
    else:
        res = RRTConnect(arm, TREE_PARAMS).plan(qs, qg, rng)
    t = time.perf_counter() - t0
    if res.path is None:
        return t, None, None
    return t, res.path, shortcut(arm, res.path, rng, 100, CHECK_STEP)


def ompl_solver(arm: PlanarArm, time_limit: float) -> Callable[[str, np.ndarray, np.ndarray, int],
                                                                 tuple[float, np.ndarray | None, np.ndarray | None]]:
    """OMPL through rc2's backend (rc2_planning.ompl_backend): raw path, and the same shortcut as rc2's."""
    from rc2_planning.ompl_backend import OMPLPlanner

    planners = {name: OMPLPlanner(arm, name, time_limit, CHECK_STEP) for name in PLANNERS}

    def solve(planner: str, qs: np.ndarray, qg: np.ndarray, seed: int) -> tuple[float, np.ndarray | None,
                                                                                np.ndarray | None]:
        rng = np.random.default_rng(seed)
        t0 = time.perf_counter()
        res = planners[planner].plan(qs, qg, rng)
        t = time.perf_counter() - t0
        if res.path is None:
            return t, None, None
        return t, res.path, shortcut(arm, res.path, rng, 100, CHECK_STEP)

    return solve


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench planning", description=__doc__.splitlines()[0].split(": ", 1)[-1])
    ap.add_argument("--seeds", type=int, default=5, help="seeds per planner and problem (default 5)")
    ap.add_argument("--ompl-time", type=float, default=1.0, help="OMPL solve time limit [s] (default 1)")
    ap.add_argument("--no-ompl", action="store_true", help="rc2 only")
    args = ap.parse_args(argv)
    arm = planar_2r_arm(fig_s12_3_obstacles())
    problems = {"S12.3": (FIG_S12_3_START, FIG_S12_3_GOAL), "S12.3 reversed": (FIG_S12_3_GOAL, FIG_S12_3_START)}
    ompl = None
    if not args.no_ompl:
        try:
            ompl = ompl_solver(arm, args.ompl_time)
        except ImportError as exc:  # rc2_planning.ompl_backend.OMPLUnavailable says what to install
            print(f"ompl not available ({exc}): rc2 only")
    print(f"budgets: rc2 PRM {PRM_PARAMS.samples} samples / {PRM_PARAMS.max_neighbours} neighbours / "
          f"{PRM_PARAMS.max_distance} rad; rc2 RRT(-Connect) {TREE_PARAMS.max_iterations} iterations, step "
          f"{TREE_PARAMS.step_size} rad; OMPL {args.ompl_time} s per solve; dense check {CHECK_STEP} rad; "
          f"{args.seeds} seeds x {len(problems)} problems")
    head = (f"{'planner':12s} {'lib':5s} {'success':>8s} {'t_med[ms]':>10s} {'len_med':>8s} {'len_simpl':>9s}")
    print(head)
    for planner in PLANNERS:
        rc2, om = Stats(), Stats()
        for qs, qg in problems.values():
            for seed in range(args.seeds):
                rc2.add(*rc2_solve(arm, planner, qs, qg, seed))
                if ompl is not None:
                    om.add(*ompl(planner, qs, qg, seed))
        rows = [("rc2", rc2)] + ([("ompl", om)] if ompl is not None else [])
        for lib, s in rows:
            print(f"{planner:12s} {lib:5s} {s.ok / max(1, s.runs):8.2f} {1e3 * s.med('times'):10.2f} "
                  f"{s.med('lengths'):8.3f} {s.med('simplified'):9.3f}")
        if ompl is not None:
            def ratio(a: float, b: float) -> float:
                return a / b if b == b and b != 0.0 else float("nan")
            print(f"{planner:12s} ratio rc2/ompl: success {ratio(rc2.ok, om.ok):.2f}, time "
                  f"{ratio(rc2.med('times'), om.med('times')):.3f}, "
                  f"length {ratio(rc2.med('lengths'), om.med('lengths')):.3f}, "
                  f"simplified length {ratio(rc2.med('simplified'), om.med('simplified')):.3f}")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
