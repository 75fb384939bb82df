"""``rc2 bench planning`` (rc2_bringup.benchmarks.planning): both libraries solve the same Fig. S12.3 problem.

OMPL is the independent oracle here: its RRT-Connect, on the same torus with the same checker, finds
the problem solvable, and its path passes rc2's dense check (the two agree on what is free). Speed is
measured by ``rc2 bench planning``, not asserted (a shared machine is noisy).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from rc2_bringup.benchmarks.planning import main, ompl_solver
from rc2_planning.cspace import torus_difference
from rc2_planning.motion_problems import FIG_S12_3_GOAL, FIG_S12_3_START, fig_s12_3_obstacles, planar_2r_arm

DENSE = 0.01  # [rad]


def test_ompl_path_passes_rc2_dense_check() -> None:
    pytest.importorskip("ompl")
    arm = planar_2r_arm(fig_s12_3_obstacles())
    solve = ompl_solver(arm, time_limit=5.0)
    _t, raw, simple = solve("rrt_connect", FIG_S12_3_START, FIG_S12_3_GOAL, 0)
    assert raw is not None and simple is not None
    for path in (raw, simple):
        assert float(np.max(np.abs(torus_difference(path[-1], FIG_S12_3_GOAL)))) < 1e-9
        assert arm.path_free(path, DENSE)


def test_bench_prints_every_planner(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--seeds", "1", "--no-ompl"]) == 0
    out = capsys.readouterr().out
    rows = re.findall(r"^(prm|rrt|rrt_connect)\s+rc2\s+([0-9.]+)\s+([0-9.]+)\s+([0-9.]+)\s+([0-9.]+)$", out, re.M)
    assert [r[0] for r in rows] == ["prm", "rrt", "rrt_connect"]
    for _name, success, t_ms, length, simplified in rows:
        assert float(success) == 1.0  # seed 0 solves both directions (the unit tests: >= 95 % of seeds)
        assert float(t_ms) > 0.0
        assert float(simplified) <= float(length) + 1e-3  # shortcutting never lengthens (3 decimals printed)
