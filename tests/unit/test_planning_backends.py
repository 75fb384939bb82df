"""OMPL as a backend of the same planner interface, the timed unicycle RRT, reactive APF driving, grid rows.

Oracles: rc2's dense check (every 0.01 rad) on the paths of both backends for the same problem; the
exact unicycle arcs; the off-line potential field's force; hand-written grids.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_planning.cspace import Circle, torus_difference
from rc2_planning.motion_problems import (
    FIG_S12_3_GOAL,
    FIG_S12_3_START,
    FIG_S12_4_BOUNDS,
    FIG_S12_4_GOAL,
    FIG_S12_4_START,
    fig_s12_3_obstacles,
    fig_s12_4_obstacles,
    planar_2r_arm,
)
from rc2_planning.potential import PotentialField, ReactiveParams, reactive_command, simulate_scan
from rc2_planning.prm import PRM, RoadmapParams
from rc2_planning.rrt import RRTConnect, TreeParams, UnicycleRRT, timed_unicycle, unicycle_arc

DENSE = 0.01  # [rad] the dense check
GOAL_EXACT = 1e-9  # the last waypoint is the goal (modulo 2 pi) up to round-off


def _assert_solution(arm, path: np.ndarray) -> None:  # type: ignore[no-untyped-def]
    assert np.allclose(path[0], FIG_S12_3_START, atol=GOAL_EXACT)
    assert np.allclose(torus_difference(path[-1], FIG_S12_3_GOAL), 0.0, atol=GOAL_EXACT)
    assert arm.path_free(path, DENSE)
    # unwrapped: consecutive waypoints differ by the short way round (|step| <= pi per joint)
    assert np.all(np.abs(np.diff(path, axis=0)) <= math.pi + 1e-12)


@pytest.mark.parametrize("planner", ["prm", "rrt_connect"])
def test_ompl_and_rc2_backends_solve_the_same_problem_collision_free(planner: str) -> None:
    pytest.importorskip("ompl")  # installed with the test extra (pyproject.toml); skipped elsewhere
    from rc2_planning.ompl_backend import OMPLPlanner

    arm = planar_2r_arm(fig_s12_3_obstacles())
    rng = np.random.default_rng(0)
    rc2 = (PRM(arm, RoadmapParams(200, 10, 1.5)).build(rng).query(FIG_S12_3_START, FIG_S12_3_GOAL)
           if planner == "prm" else RRTConnect(arm, TreeParams()).plan(FIG_S12_3_START, FIG_S12_3_GOAL, rng))
    # OMPL plans by time; 20 s is a budget a loaded 2-core machine still meets (it needs ~0.1 s idle)
    om = OMPLPlanner(arm, planner, time_limit=20.0, step=DENSE).plan(FIG_S12_3_START, FIG_S12_3_GOAL,
                                                                     np.random.default_rng(0))
    for res in (rc2, om):
        assert res.path is not None, res.reason
        _assert_solution(arm, res.path)
    assert om.nodes.shape[1] == 2 and om.nodes.shape[0] >= 2  # OMPL's planner data for the plots


def test_ompl_backend_refuses_bad_queries_and_planners() -> None:
    pytest.importorskip("ompl")
    from rc2_planning.ompl_backend import OMPLPlanner

    arm = planar_2r_arm(fig_s12_3_obstacles())
    with pytest.raises(ValueError, match="one of"):
        OMPLPlanner(arm, "rrt_star")
    inside = np.array([math.atan2(0.2, 0.5), 0.0])  # link 1 through the small disc
    res = OMPLPlanner(arm, "rrt_connect", 1.0).plan(FIG_S12_3_START, inside, np.random.default_rng(0))
    assert res.path is None and "collision" in res.reason


def test_ompl_missing_gives_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    import builtins

    from rc2_planning import ompl_backend

    real = builtins.__import__

    def no_ompl(name: str, *args, **kwargs):  # type: ignore[no-untyped-def]
        if name == "ompl" or name.startswith("ompl."):
            raise ImportError("No module named 'ompl'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ompl)
    assert not ompl_backend.ompl_available()
    with pytest.raises(ompl_backend.OMPLUnavailable, match="pip install ompl"):
        ompl_backend.OMPLPlanner(planar_2r_arm(fig_s12_3_obstacles()), "prm")


def test_timed_unicycle_path_is_the_primitives_and_collision_free() -> None:
    v, w = 0.5, 1.0
    rrt = UnicycleRRT(fig_s12_4_obstacles(), FIG_S12_4_BOUNDS, 0.3,
                      [(v, 0.0), (v, w), (v, -w), (-v, 0.0), (-v, w), (-v, -w)], 1.0, check_step=0.01)
    res = rrt.plan(FIG_S12_4_START, FIG_S12_4_GOAL, np.random.default_rng(4), 4000, 0.2, 0.1)
    assert res.states is not None
    t, q = timed_unicycle(res, 0.01)
    assert t[0] == 0.0 and np.all(np.diff(t) > 0) and t[-1] == pytest.approx(len(res.controls) * 1.0, abs=1e-12)
    # every 100th sample is a tree state (the primitive's end), positions to round-off
    assert np.allclose(q[::100, :2], res.states[:, :2], atol=1e-9)
    assert np.allclose(torus_difference(q[::100, 2], res.states[:, 2]), 0.0, atol=1e-9)
    # within a primitive the samples are its exact arc
    k = 3
    s = q[100 * k]
    arc = unicycle_arc(s, *res.controls[k], np.linspace(0.0, 1.0, 101))
    assert np.allclose(q[100 * k:100 * (k + 1) + 1], arc, atol=1e-12)
    # clear of the grown obstacles at every sample (0.5 m/s x 0.01 s = 5 mm apart)
    assert np.all(rrt.free_points(q[:, :2]))
    assert np.linalg.norm(q[-1, :2] - FIG_S12_4_GOAL) <= 0.2


def test_reactive_command_follows_the_off_line_force() -> None:
    """Far from the goal the unicycle turns towards f and drives along it; the scan force is the field's."""
    obs = (Circle((1.0, 0.3), 0.2),)
    p = ReactiveParams(ka=1.0, kr=0.05, eta0=0.6, rho=0.25)
    angles = -math.pi + 2.0 * math.pi / 1440 * np.arange(1440)  # 0.25 deg: the test_motion_planning bound
    for pose in ([0.0, 0.0, 0.0], [0.3, -0.1, 0.5], [0.5, 0.6, -1.0]):
        ranges = simulate_scan(pose, obs, angles, 10.0)
        v, w, f = reactive_command(pose, (3.0, 0.0), angles, ranges, p)
        field = PotentialField((3.0, 0.0), obs, ka=1.0, kr=0.05, eta0=0.6, rho=0.25)
        f_off = field.force(np.asarray(pose[:2]))
        assert np.linalg.norm(f - f_off) <= 0.025 * np.linalg.norm(f_off)  # 2.5 %: the beam spacing
        err = (math.atan2(f[1], f[0]) - pose[2] + math.pi) % (2 * math.pi) - math.pi
        assert w == pytest.approx(max(-p.omega_max, min(p.omega_max, p.k_omega * err)))
        assert v == pytest.approx(min(p.v_max, max(0.0, float(np.linalg.norm(f)) * math.cos(err))))
    # at the goal: stop; force behind the robot: turn on the spot, never drive backwards
    assert reactive_command([3.0, 0.0, 0.0], (3.0, 0.0), angles, np.full(1440, np.inf), p)[:2] == (0.0, 0.0)
    v, w, _ = reactive_command([0.0, 0.0, math.pi], (3.0, 0.0), angles, np.full(1440, np.inf), p)
    assert v == 0.0 and abs(w) == p.omega_max


def test_grid_rows_of_the_map_publisher() -> None:
    pytest.importorskip("nav_msgs")
    from rc2_planning.navfn import fig_s12_7_grid
    from rc2_planning.nodes.map_publisher_node import grid_from_rows, occupancy_grid_msg

    rows = [".......", "#####..", "..#....", ".......", "..#####", ".......", "......."]  # the scenario's
    values = grid_from_rows(rows)
    assert np.array_equal(values == 100, fig_s12_7_grid()[0])
    msg = occupancy_grid_msg(values, 0.5, (0.0, 0.0), "map")
    assert (msg.info.height, msg.info.width) == (7, 7) and list(msg.data[7:14]) == [100] * 5 + [0, 0]
    for bad, what in (([], "at least one"), (["..", "..."], "same"), ([".x."], "unknown")):
        with pytest.raises(ValueError, match=what):
            grid_from_rows(bad)
