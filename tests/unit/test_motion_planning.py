"""Motion planning (003 ch. 12): C-space of the 2R arm, PRM, RRT, RRT-Connect, unicycle RRT, potential fields, navfn.

Oracles: Pinocchio forward kinematics (RobotModel) for the link segments; brute-force sampled
segment-obstacle distances and matplotlib's point-in-polygon for the exact collision tests; the
definition of d3 (003 Problem 12.2); a dense check every 0.01 rad for every returned path; an
independent Bellman-Ford relaxation for the navigation function; finite differences for forces and
the Hessian at the local minimum of 003 Fig. S12.5.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from matplotlib.path import Path as MplPath

from rc2_control.model import RobotModel
from rc2_planning.cspace import (
    Circle,
    CSpaceGrid,
    PlanarArm,
    Polygon,
    torus_difference,
    torus_distance,
)
from rc2_planning.motion_problems import (
    FIG_S12_2_CONFIGS,
    FIG_S12_3_GOAL,
    FIG_S12_3_START,
    fig_s12_2_obstacles,
    fig_s12_3_obstacles,
    planar_2r_arm,
)
from rc2_planning.navfn import UNREACHED, descend_grid, fig_s12_7_grid, navigation_function, neighbours
from rc2_planning.pathtools import PathTrajectory, path_length, shortcut, timed_spline
from rc2_planning.potential import PotentialField, descend, local_minimum_setup, scan_force, simulate_scan
from rc2_planning.prm import PRM, RoadmapParams
from rc2_planning.rrt import RRT, RRTConnect, TreeParams, UnicycleRRT, unicycle_arc

DENSE = 0.01  # [rad] the dense check of every returned path (issue 15: step <= 0.01 rad)
FK_TOL = 1e-9  # closed-form chain vs Pinocchio: float64 round-off
SUCCESS_RATE = 0.95  # issue 15: >= 95 % of 100 seeds within the budgets
SEEDS = 100
PRM_BUDGET = RoadmapParams(samples=100, max_neighbours=10, max_distance=1.2)
RRT_BUDGET = TreeParams(max_iterations=1500, step_size=0.3, goal_bias=0.1, goal_tolerance=0.3)
# brute-force segment distance: 4001 samples per segment of <= 1.6 m are 0.4 mm apart, so a sampled
# minimum exceeds the exact one by at most 0.2 mm (half the spacing).
SAMPLED_DIST_TOL = 2e-4


@pytest.fixture(scope="module")
def arm() -> PlanarArm:
    return planar_2r_arm(fig_s12_3_obstacles())


# ----------------------------------------------------------------------------- C-space
def test_link_segments_follow_pinocchio_fk() -> None:
    model = RobotModel.from_robot("planar_2r")
    arm = PlanarArm.from_model(model)
    assert np.allclose(arm.lengths, [1.0, 0.6], atol=FK_TOL, rtol=0)
    for q in np.random.default_rng(3).uniform(-2 * math.pi, 2 * math.pi, size=(20, 2)):
        pts = arm.points(q[None, :])[0]
        for k, frame in enumerate(["joint2", model.ee_frame], start=1):
            p = model.fk(q, frame)[:3, 3]
            assert abs(p[1]) < FK_TOL  # the arm's plane is world y = 0
            assert np.allclose(pts[k], [p[0], p[2]], atol=FK_TOL, rtol=0)


def _sampled_distance(a: np.ndarray, b: np.ndarray, ob: Circle | Polygon) -> float:
    s = np.linspace(0.0, 1.0, 4001)[:, None]
    pts = a + s * (b - a)
    if isinstance(ob, Circle):
        return float(max(0.0, np.min(np.linalg.norm(pts - ob.center, axis=1)) - ob.radius))
    v = np.asarray(ob.vertices)
    if np.any(MplPath(v).contains_points(pts)):
        return 0.0
    d = np.inf
    for i in range(len(v)):
        e0, e1 = v[i], v[(i + 1) % len(v)]
        t = np.clip((pts - e0) @ (e1 - e0) / ((e1 - e0) @ (e1 - e0)), 0, 1)
        d = min(d, float(np.min(np.linalg.norm(pts - (e0 + t[:, None] * (e1 - e0)), axis=1))))
    return d


def test_exact_segment_distances_match_brute_force() -> None:
    rng = np.random.default_rng(7)
    obs = [Circle((0.3, 0.2), 0.25), Polygon(((0.0, 0.0), (1.0, 0.1), (0.8, 0.9), (0.4, 0.5), (0.1, 0.8)))]
    for _ in range(200):
        a, b = rng.uniform(-1.0, 1.5, size=(2, 2))
        for ob in obs:
            exact = float(ob.segment_distance(a[None], b[None])[0])
            assert exact == pytest.approx(_sampled_distance(a, b, ob), abs=SAMPLED_DIST_TOL)


def test_collision_check_matches_brute_force(arm: PlanarArm) -> None:
    Q = np.random.default_rng(11).uniform(-math.pi, math.pi, size=(150, 2))
    hit = arm.in_collision(Q)
    P = arm.points(Q)
    for k in range(Q.shape[0]):
        d = min(_sampled_distance(P[k, i], P[k, i + 1], ob) for i in range(2) for ob in arm.obstacles)
        if abs(d - arm.clearance) > SAMPLED_DIST_TOL:  # away from the boundary the verdicts must agree
            assert bool(hit[k]) == (d <= arm.clearance), (Q[k], d)
    assert 0 < int(hit.sum()) < Q.shape[0]


def test_torus_distance_d3() -> None:
    # 003 Problem 12.2: Delta_i = min(|a_i - b_i|, 2 pi - |a_i - b_i|), d3 = sqrt(sum Delta_i^2)
    rng = np.random.default_rng(5)
    A, B = rng.uniform(-math.pi, math.pi, size=(2, 500, 2))
    raw = np.abs(A - B)
    want = np.sqrt(np.sum(np.minimum(raw, 2 * math.pi - raw) ** 2, axis=1))
    assert np.allclose(torus_distance(A, B), want, atol=1e-12, rtol=0)
    assert float(torus_distance([math.pi - 0.1, 0.0], [-math.pi + 0.1, 0.0])) == pytest.approx(0.2, abs=1e-12)
    # d3 equals the Euclidean distance when that is at most pi (the manual: "not larger than ...")
    close = np.linalg.norm(A - B, axis=1) <= math.pi
    assert np.allclose(torus_distance(A[close], B[close]), np.linalg.norm(A[close] - B[close], axis=1))
    C = rng.uniform(-math.pi, math.pi, size=(500, 2))
    assert np.all(torus_distance(A, C) <= torus_distance(A, B) + torus_distance(B, C) + 1e-12)


def test_three_configurations_in_disjoint_components() -> None:
    # 003 Fig. S12.2 (figure lost; our obstacles): three discs near the base cut the q1 circle in three arcs
    arm = planar_2r_arm(fig_s12_2_obstacles())
    grid = CSpaceGrid.build(arm, cells=120)
    labels = [grid.component_of(q) for q in FIG_S12_2_CONFIGS]
    assert all(lab >= 0 for lab in labels)
    assert len(set(labels)) == 3
    # and no planner connects two of them
    res = PRM(arm, RoadmapParams(samples=300)).build(np.random.default_rng(0)).query(*FIG_S12_2_CONFIGS[:2])
    assert not res.success and "not connected" in res.reason


def test_fig_s12_3_problem_is_nontrivial(arm: PlanarArm) -> None:
    grid = CSpaceGrid.build(arm, cells=120)
    assert grid.component_of(FIG_S12_3_START) == grid.component_of(FIG_S12_3_GOAL) >= 0
    assert not arm.motion_free(FIG_S12_3_START, FIG_S12_3_GOAL, DENSE)  # the direct torus segment collides


# ----------------------------------------------------------------------------- sampling planners
def _check_path(arm: PlanarArm, path: np.ndarray) -> None:
    assert np.allclose(path[0], FIG_S12_3_START, atol=1e-12)
    assert np.allclose(torus_difference(path[-1], FIG_S12_3_GOAL), 0.0, atol=1e-12)
    assert arm.path_free(path, DENSE)
    # unwrapped waypoints take every segment the short way round the torus
    assert np.all(np.abs(np.diff(path, axis=0)) <= math.pi + 1e-12)


@pytest.mark.parametrize("planner", ["prm", "rrt", "rrt_connect"])
def test_planners_succeed_on_fig_s12_3(arm: PlanarArm, planner: str) -> None:
    ok = 0
    for seed in range(SEEDS):
        rng = np.random.default_rng(seed)
        if planner == "prm":
            res = PRM(arm, PRM_BUDGET).build(rng).query(FIG_S12_3_START, FIG_S12_3_GOAL)
        elif planner == "rrt":
            res = RRT(arm, RRT_BUDGET).plan(FIG_S12_3_START, FIG_S12_3_GOAL, rng)
        else:
            res = RRTConnect(arm, RRT_BUDGET).plan(FIG_S12_3_START, FIG_S12_3_GOAL, rng)
        if res.path is not None:
            _check_path(arm, res.path)
            ok += 1
    assert ok >= SUCCESS_RATE * SEEDS


def test_lazy_prm_finds_the_eager_prm_path(arm: PlanarArm) -> None:
    # Lazy PRM removes colliding edges until the shortest path is free: the shortest free roadmap path
    for seed in range(3):
        paths = [PRM(arm, RoadmapParams(samples=100, max_neighbours=10, max_distance=1.2, lazy=lazy))
                 .build(np.random.default_rng(seed)).query(FIG_S12_3_START, FIG_S12_3_GOAL).path
                 for lazy in (True, False)]
        assert paths[0] is not None and paths[1] is not None
        assert np.array_equal(paths[0], paths[1])


def test_planners_use_the_wrap_in_free_space() -> None:
    arm = planar_2r_arm(())
    qs, qg = np.array([3.0, -3.0]), np.array([-3.0, 3.0])  # 0.283 rad apart per joint the short way
    d3 = float(torus_distance(qs, qg))
    prm = PRM(arm, RoadmapParams(samples=50)).build(np.random.default_rng(1)).query(qs, qg)
    rrt = RRTConnect(arm).plan(qs, qg, np.random.default_rng(1))
    assert prm.path is not None and rrt.path is not None
    # the roadmap joins start and goal directly; the tree's detours are removed by shortcutting
    for path in (prm.path, shortcut(arm, rrt.path, np.random.default_rng(1))):
        assert path_length(path) == pytest.approx(d3, abs=1e-9)
        assert np.allclose(path[-1], qs + torus_difference(qs, qg), atol=1e-12)  # went across pi


def test_refusals(arm: PlanarArm) -> None:
    inside = np.array([math.atan2(0.5, 1.3), 0.0])  # link 1 pointing at the disc of radius 0.2 at 1.39 m
    assert not arm.is_free(inside)
    for res in (PRM(arm, PRM_BUDGET).build(np.random.default_rng(0)).query(FIG_S12_3_START, inside),
                RRT(arm).plan(inside, FIG_S12_3_GOAL, np.random.default_rng(0)),
                RRTConnect(arm).plan(FIG_S12_3_START, [np.nan, 0.0], np.random.default_rng(0))):
        assert not res.success and res.reason


def test_shortcut_and_timing(arm: PlanarArm) -> None:
    res = RRT(arm, RRT_BUDGET).plan(FIG_S12_3_START, FIG_S12_3_GOAL, np.random.default_rng(2))
    assert res.path is not None
    short = shortcut(arm, res.path, np.random.default_rng(2))
    assert path_length(short) <= path_length(res.path) + 1e-12
    assert short.shape[0] <= res.path.shape[0]
    _check_path(arm, short)
    vmax, amax = np.array([2.0, 3.0]), np.array([4.0, 5.0])
    law = PathTrajectory(short, "quintic", vmax, amax)
    s = law.sample(dt=1e-3)
    assert np.all(np.abs(s.qd) <= vmax * (1 + 1e-6)) and np.all(np.abs(s.qdd) <= amax * (1 + 1e-6))
    # every timed sample lies on the geometric path: rest at each waypoint, straight in between
    for k, tk in enumerate(law.knots):
        q, qd, _ = law(float(tk))
        assert np.allclose(q, short[k], atol=1e-12) and np.allclose(qd, 0.0, atol=1e-12)
    assert not np.any(arm.in_collision(s.q))
    assert np.max(np.abs(np.diff(s.q, axis=0))) <= DENSE  # 1 ms samples are denser than the check
    # the C2 spline through the waypoints (no stops) cuts corners: refined until its samples are free
    spl = timed_spline(arm, short, vmax, amax)
    s = spl.sample(dt=1e-3)
    assert np.max(np.abs(np.diff(s.q, axis=0))) <= DENSE and not np.any(arm.in_collision(s.q))
    assert np.allclose(s.q[0], short[0], atol=1e-12) and np.allclose(s.q[-1], short[-1], atol=1e-12)
    assert np.allclose(s.qd[[0, -1]], 0.0, atol=1e-9)
    # limits met on the 4000-point grid the scaling used; between grid points a smooth peak rises by
    # O((T/4000)^2) relative: 1e-3 is ample
    assert np.all(np.abs(s.qd) <= vmax * (1 + 1e-3)) and np.all(np.abs(s.qdd) <= amax * (1 + 1e-3))


# ----------------------------------------------------------------------------- unicycle
def test_unicycle_rrt_with_motion_primitives() -> None:
    obs = (Circle((0.0, 0.0), 1.0), Polygon.box((2.5, -2.0), (1.0, 2.0)))
    rrt = UnicycleRRT(obs, (-5.0, 5.0, -5.0, 5.0), radius=0.2)
    ok = 0
    for seed in range(2):
        res = rrt.plan((-4.0, -4.0, 0.0), (4.0, 4.0), np.random.default_rng(seed))
        if res.states is None:
            continue
        ok += 1
        for s, s1, (v, w) in zip(res.states[:-1], res.states[1:], res.controls):  # exact unicycle arcs
            end = unicycle_arc(s, v, w, [rrt.duration])[0]
            assert np.allclose(end[:2], s1[:2], atol=1e-12) and abs(math.remainder(end[2] - s1[2], 2 * math.pi)) < 1e-12
        tr = rrt.trace(res, check_step=0.01)  # dense check every 1 cm
        assert np.all(rrt.free_points(tr[:, :2]))
        assert np.linalg.norm(tr[-1, :2] - (4.0, 4.0)) <= 0.3
    assert ok == 2


# ----------------------------------------------------------------------------- potential fields
def test_forces_are_minus_gradients() -> None:
    obs = (Circle((1.0, 1.0), 0.3), Polygon.box((-1.0, 0.5), (0.4, 0.4)))
    h = 1e-6
    for kind in ("paraboloid", "conical"):
        f = PotentialField((0.2, -0.3), obs, ka=1.5, kr=0.2, eta0=0.6, attractive=kind, rho=0.1)
        for p in np.random.default_rng(4).uniform(-2, 2, size=(50, 2)):
            if not f.free(p) or min(float(o.point_distance(p[None])[0]) for o in obs) < f.rho + 0.05:
                continue
            grad = np.array([(f.potential(p + h * e) - f.potential(p - h * e)) / (2 * h) for e in np.eye(2)])
            assert np.allclose(f.force(p), -grad, atol=1e-5 * max(1.0, float(np.linalg.norm(grad))))


def test_local_minimum_of_fig_s12_5_and_escape() -> None:
    field, P, start = local_minimum_setup()
    assert np.linalg.norm(field.force(P)) < 1e-9  # stationary (the bisection root of the axis balance)
    h = 1e-4
    H = np.array([[(field.potential(P + h * (ei + ej)) - field.potential(P + h * (ei - ej))
                    - field.potential(P - h * (ei - ej)) + field.potential(P - h * (ei + ej))) / (4 * h * h)
                   for ej in np.eye(2)] for ei in np.eye(2)])
    assert np.all(np.linalg.eigvalsh(H) > 0.1)  # positive definite: a true local minimum
    plain = descend(field, start, rng=None)
    assert not plain.reached
    assert np.linalg.norm(plain.minima[0] - P) < 0.01  # the descent stalls where predicted
    for seed in range(3):
        res = descend(field, start, rng=np.random.default_rng(seed))
        assert res.reached and res.escapes >= 1
        assert np.linalg.norm(res.minima[0] - P) < 0.01


def test_reactive_scan_force_equals_off_line_force() -> None:
    obs = (Circle((1.0, 0.5), 0.3), Polygon.box((-0.8, 0.6), (0.6, 0.4)))
    angles = np.linspace(-math.pi, math.pi, 1440, endpoint=False)
    rho = 0.2
    field = PotentialField((0.0, 0.0), obs, kr=0.5, eta0=0.8, rho=rho)
    for pose in ([0.2, 0.1, 0.3], [0.0, 0.0, -1.0], [-0.5, -0.1, 2.0]):
        ranges = simulate_scan(pose, obs, angles, 5.0)
        f_scan = scan_force(pose, angles, ranges, rho, field.kr, field.eta0)
        f_off = field.repulsive_force(np.asarray(pose[:2]))
        # beams 0.25 deg apart (delta = 4.4e-3 rad): the nearest beam is within delta/2 of the true
        # direction (0.2 % of |f|); at a box corner it hits a face up to r delta/2 tan(45 deg) = 1.4 mm
        # farther than the corner (r = 0.64 m), and |f| ~ eta^-2 (1/eta - 1/eta0) changes by up to
        # 3 d_eta / eta = 1 % at eta = 0.44 m. 2.5 % of |f| bounds the sum with margin.
        assert np.linalg.norm(f_scan - f_off) <= 0.025 * np.linalg.norm(f_off) + 1e-12
        assert np.linalg.norm(f_off) > 0.0


def test_reactive_descent_moves_like_the_off_line_one() -> None:
    # 003 (text after Fig. S12.6): scanning at every step, the reactive method moves as the off-line one
    obs = (Circle((1.0, 0.9), 0.3), Polygon.box((-0.3, 1.8), (0.6, 0.3)))
    angles = np.linspace(-math.pi, math.pi, 1440, endpoint=False)
    field = PotentialField((0.2, 3.0), obs, ka=1.0, kr=0.05, eta0=0.5, rho=0.15)

    def reactive(p: np.ndarray) -> np.ndarray:
        pose = np.array([p[0], p[1], 0.0])
        ranges = simulate_scan(pose, obs, angles, 3.0)
        return field.attractive_force(p) + scan_force(pose, angles, ranges, field.rho, field.kr, field.eta0)

    start = np.array([0.7, 0.0])
    off = descend(field, start, escape=False)
    on = descend(field, start, escape=False, force=reactive)
    assert off.reached and on.reached
    # how far the repulsion bends the path away from the straight line to the goal
    u = (np.asarray(field.goal) - start) / np.linalg.norm(np.asarray(field.goal) - start)
    rel = off.path - start
    bend = float(np.max(np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])))
    assert bend > 0.05
    n = min(len(off.path), len(on.path))
    # the scan force is within 2.5 % of the off-line repulsion (test above), so the paths differ by at most
    # that fraction of the bend the repulsion causes
    assert float(np.max(np.linalg.norm(off.path[:n] - on.path[:n], axis=1))) <= 0.025 * bend
    assert abs(len(off.path) - len(on.path)) <= 2


# ----------------------------------------------------------------------------- navigation function
def _bellman_ford(occ: np.ndarray, goal: tuple[int, int], adjacency: int) -> np.ndarray:
    d = np.full(occ.shape, np.inf)
    d[goal] = 0
    changed = True
    while changed:
        changed = False
        for r in range(occ.shape[0]):
            for c in range(occ.shape[1]):
                if occ[r, c]:
                    continue
                for dr, dc in neighbours(adjacency):
                    rr, cc = r + dr, c + dc
                    if 0 <= rr < occ.shape[0] and 0 <= cc < occ.shape[1] and d[rr, cc] + 1 < d[r, c]:
                        d[r, c] = d[rr, cc] + 1
                        changed = True
    return d


def test_navigation_function_equals_bfs_distances() -> None:
    grids = [fig_s12_7_grid()]
    rng = np.random.default_rng(9)
    for _ in range(20):
        occ = rng.random((9, 11)) < 0.3
        occ[0, 0] = occ[8, 10] = False
        grids.append((occ, (0, 0), (8, 10)))
    for occ, start, goal in grids:
        lengths = {}
        for adj in (1, 2):
            val = navigation_function(occ, goal, adj)
            ref = _bellman_ford(occ, goal, adj)
            assert np.array_equal(val == UNREACHED, ~np.isfinite(ref))
            assert np.array_equal(val[np.isfinite(ref)], ref[np.isfinite(ref)])
            if val[start] != UNREACHED:
                path = descend_grid(val, start, adj)
                assert path[0] == start and path[-1] == goal and len(path) - 1 == val[start]
                for (r, c), (r1, c1) in itertools.pairwise(path):
                    assert (r1 - r, c1 - c) in neighbours(adj) and not occ[r1, c1]
                lengths[adj] = len(path) - 1
        if 1 in lengths:
            assert lengths[2] <= lengths[1]  # 2-adjacency paths are never longer


def test_fig_s12_7_paths() -> None:
    occ, start, goal = fig_s12_7_grid()
    assert (start, goal) == ((0, 0), (6, 6))  # the manual's cells (1, 1) and (7, 7)
    assert navigation_function(occ, goal, 1)[start] == 20  # our grid: counted by hand around both walls
    assert navigation_function(occ, goal, 2)[start] == 14
    with pytest.raises(ValueError, match="occupied"):
        navigation_function(occ, (1, 0), 1)
