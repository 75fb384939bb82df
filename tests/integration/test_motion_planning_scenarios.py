"""Motion-planning scenarios through ``rc2 launch``: ``planar_2r_prm`` / ``planar_2r_rrt`` (003 Fig. S12.3),
``diffdrive_rrt`` (Fig. S12.4), ``diffdrive_apf_laser`` (Fig. S12.6), ``grid_navigation_function`` (Fig. S12.7).

Oracles: the pure layer's exact link-obstacle distance on every recorded joint state (1 kHz: the
arm moves at most 0.01 rad between two states, so the samples are a dense check), the goal angles
modulo 2 pi, the published trajectory checked against the same obstacles, and pybullet's own contact
report (``ground_truth/external_wrench`` names no link at any step). Bases: the ground-truth posture
of every state against the obstacles' discs (clear by the radius of the disc enclosing the footprint),
the plan against the pure layer's for the same seed, and the reactive run against the pure closed loop.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_bringup.plots_planning import mobile_plots_from_bag, plots_from_bag
from rc2_control.nodes._mobile_msgs import planar_pose
from rc2_planning.cspace import torus_difference
from rc2_planning.motion_problems import (
    DIFFDRIVE_RADIUS,
    FIG_S12_3_GOAL,
    FIG_S12_3_START,
    FIG_S12_4_BOUNDS,
    FIG_S12_4_GOAL,
    FIG_S12_4_START,
    FIG_S12_6_GOAL,
    FIG_S12_6_START,
    fig_s12_3_obstacles,
    fig_s12_4_obstacles,
    fig_s12_6_obstacles,
    planar_2r_arm,
)
from rc2_planning.navfn import descend_grid, fig_s12_7_grid, navigation_function
from rc2_planning.potential import ReactiveParams, simulate_reactive
from rc2_planning.rrt import UnicycleRRT, timed_unicycle

pytestmark = pytest.mark.integration

DENSE = 0.01  # [rad]
# Physical contact: the URDF links are 0.04 m thick, so a link penetrates an obstacle when its centre
# line comes within 0.02 m; the planner keeps 0.03 m, which leaves 1 cm for the tracking error.
LINK_HALF_THICKNESS = 0.02
# Computed torque with Kp = 400, Kd = 40 on the exact model tracks to ~1e-4 rad (measured 2e-8 rad at
# the end of the run), so 0.1 s after the motion the arm is on the goal far below this.
GOAL_TOL_RAD = 1e-3
SETTLE_S = 0.1  # [s] five time constants 1/omega of the Kp = 400 error dynamics (omega = 20 rad/s)


@pytest.mark.parametrize(("scenario", "planner"), [("planar_2r_prm", "prm"), ("planar_2r_rrt", "rrt")])
def test_planned_motion_collision_free_and_reaches_goal(run_scenario, tmp_path, scenario: str,  # type: ignore[no-untyped-def]
                                                         planner: str) -> None:
    res = run_scenario(scenario)
    assert res.returncode == 0, res.stdout
    bag = res.bag
    traj = bag.messages("/joint_trajectory")
    assert len(traj) == 1, "expected one planned trajectory"
    q_plan = np.array([list(p.positions) for p in traj[0][1].points])
    arm = planar_2r_arm(fig_s12_3_obstacles())
    assert arm.path_free(q_plan, DENSE)
    assert np.allclose(q_plan[0], FIG_S12_3_START, atol=1e-9)
    pts = traj[0][1].points
    t_plan = pts[-1].time_from_start.sec + 1e-9 * pts[-1].time_from_start.nanosec
    js = bag.joint_states()
    # the recorded states cover the motion and SETTLE_S after it (the bag may lose its last flush period
    # of 0.5 s when a loaded machine ends the recorder hard, so the full 2 s are not required)
    assert js.t[-1] >= t_plan + SETTLE_S, f"states end at {js.t[-1]:.3f} s, the motion at {t_plan:.3f} s"
    assert np.max(np.abs(np.diff(js.position, axis=0))) <= DENSE  # recorded states are a dense check
    contact = planar_2r_arm(fig_s12_3_obstacles(), clearance=LINK_HALF_THICKNESS)
    clear = contact.clearance_of(js.position)
    assert not np.any(contact.in_collision(js.position)), f"min clearance {clear.min():.4f} m"
    # pybullet itself saw no contact: the simulator's ground-truth wrench names no link at any step
    wrenches = bag.messages("/ground_truth/external_wrench")
    assert len(wrenches) >= 0.9 * js.t.size  # one per step, like the states (the tail of a hard stop aside)
    touched = [m.header.frame_id for _, m in wrenches if m.header.frame_id]
    assert not touched, f"pybullet contacts on {sorted(set(touched))}"
    err = np.abs(torus_difference(js.position[-1], FIG_S12_3_GOAL))
    assert np.all(err <= GOAL_TOL_RAD), js.position[-1]
    # the plots of the run are drawn (PNG files)
    for png in plots_from_bag(res.bag_dir, tmp_path, planner):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ----------------------------------------------------------------------------- mobile base scenarios
def _stamp(h) -> float:  # type: ignore[no-untyped-def]
    return float(h.stamp.sec + 1e-9 * h.stamp.nanosec)


def _truth(bag) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
    """Stamps and postures (x, y, theta) of ground_truth/odom, one per state (a republished state: the last)."""
    msgs = [m for _t, m in bag.messages("/ground_truth/odom")]
    t = np.array([_stamp(m.header) for m in msgs])
    q = np.array([planar_pose(m.pose.pose) for m in msgs])
    _u, first_rev = np.unique(t[::-1], return_index=True)
    idx = len(t) - 1 - first_rev
    return t[idx], q[idx]


def _clearance(xy: np.ndarray, obstacles) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Distance from each position to the nearest obstacle boundary [m]."""
    return np.min(np.stack([ob.point_distance(xy) for ob in obstacles]), axis=0)


BASE_DT = 0.02  # [s] the base scenarios run at 50 Hz
# The kinematic base integrates each step's command exactly, and the plan's chord inputs between
# samples 0.02 s apart are the primitive's (v, omega) to 2e-5 relative (chord vs arc of 0.02 rad), so
# the tracked posture stays on the plan far below this (measured 3.5e-6 m); the planned margin is 5 cm.
RRT_TRACK_TOL = 0.01  # [m]


def test_diffdrive_rrt_follows_the_unicycle_plan_without_collision(run_scenario, tmp_path) -> None:  # type: ignore[no-untyped-def]
    res = run_scenario("diffdrive_rrt")
    assert res.returncode == 0, res.stdout
    bag = res.bag
    plans = bag.messages("/plan")
    assert len(plans) == 1, "expected one plan"
    poses = plans[0][1].poses
    tp = np.array([_stamp(ps.header) for ps in poses])
    qp = np.array([planar_pose(ps.pose) for ps in poses])
    # the plan is the pure layer's: same problem, seed 4, sampled every step from t = one step
    v, w = 0.5, 1.0
    rrt = UnicycleRRT(fig_s12_4_obstacles(), FIG_S12_4_BOUNDS, 0.3,
                      [(v, 0.0), (v, w), (v, -w), (-v, 0.0), (-v, w), (-v, -w)], 1.0, check_step=0.01)
    pure = rrt.plan(FIG_S12_4_START, FIG_S12_4_GOAL, np.random.default_rng(4), 4000, 0.2, 0.1)
    t_ref, q_ref = timed_unicycle(pure, BASE_DT)
    assert tp.shape == t_ref.shape and np.allclose(tp, BASE_DT + t_ref, atol=1e-9)
    assert np.allclose(qp[:, :2], q_ref[:, :2], atol=1e-9)
    assert np.allclose(torus_difference(qp[:, 2], q_ref[:, 2]), 0.0, atol=1e-9)
    assert np.any(pure.controls[:, 0] < 0.0), "the tree's branch reverses (motion primitives both ways)"
    assert np.linalg.norm(qp[-1, :2] - FIG_S12_4_GOAL) <= 0.2
    # executed: on the plan, clear of the cylinders by the footprint's radius, at the goal
    t, q = _truth(bag)
    assert t[-1] >= tp[-1], f"states end at {t[-1]:.2f} s, the plan at {tp[-1]:.2f} s"
    ref = np.column_stack([np.interp(t, tp, qp[:, k]) for k in range(2)])
    track = np.linalg.norm(q[:, :2] - ref, axis=1)
    assert track.max() <= RRT_TRACK_TOL, f"tracking error {track.max():.4g} m"
    clear = _clearance(q[:, :2], fig_s12_4_obstacles())
    assert clear.min() > DIFFDRIVE_RADIUS, f"closest approach {clear.min():.4f} m"
    assert np.linalg.norm(q[-1, :2] - FIG_S12_4_GOAL) <= 0.2 + RRT_TRACK_TOL
    for png in mobile_plots_from_bag(res.bag_dir, tmp_path, "unicycle"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# The scan comes from pybullet's ray tests against the same cylinders (float32 ranges in LaserScan)
# and the pure loop from the exact ray-circle intersection; the closed loop carries their difference
# along 13 s to about a millimetre (measured 1.0e-3 m, near the first cylinder), ten times below this.
APF_PURE_TOL = 0.01  # [m]
APF_GOAL_TOL = 0.05 + 0.005  # [m] the node stops within goal_tolerance; 5 mm for the last step's motion


def test_diffdrive_apf_laser_reaches_the_goal_without_collision(run_scenario, tmp_path) -> None:  # type: ignore[no-untyped-def]
    res = run_scenario("diffdrive_apf_laser")
    assert res.returncode == 0, res.stdout
    t, q = _truth(res.bag)
    obstacles = fig_s12_6_obstacles()
    clear = _clearance(q[:, :2], obstacles)
    assert clear.min() > DIFFDRIVE_RADIUS, f"closest approach {clear.min():.4f} m"
    assert np.linalg.norm(q[-1, :2] - FIG_S12_6_GOAL) <= APF_GOAL_TOL, q[-1]
    # the obstacle on the straight line was felt: the robot left the line by more than its radius
    assert np.max(np.abs(q[:, 1])) > DIFFDRIVE_RADIUS
    # the same law in the pure layer (scan ray-cast there) gives the same motion
    angles = -math.pi + 2.0 * math.pi / 360 * np.arange(360)
    k = round(float(t[-1]) / BASE_DT)
    pure = simulate_reactive(FIG_S12_6_START, FIG_S12_6_GOAL, obstacles,
                             ReactiveParams(ka=1.0, kr=0.02, eta0=0.6, rho=DIFFDRIVE_RADIUS), BASE_DT, k, angles, 10.0)
    steps = np.round(t / BASE_DT).astype(int)
    dev = np.linalg.norm(q[:, :2] - pure[steps, :2], axis=1)
    assert dev.max() <= APF_PURE_TOL, f"deviation from the pure loop {dev.max():.4g} m"
    for png in mobile_plots_from_bag(res.bag_dir, tmp_path, "apf"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_grid_navigation_function_plans_match_the_pure_layer(run_scenario, tmp_path) -> None:  # type: ignore[no-untyped-def]
    res = run_scenario("grid_navigation_function")
    assert res.returncode == 0, res.stdout
    bag = res.bag
    _t, grid = bag.messages("/map")[-1]
    occ, start, goal = fig_s12_7_grid()
    assert (grid.info.height, grid.info.width) == occ.shape
    assert np.array_equal(np.asarray(grid.data).reshape(occ.shape) == 100, occ)
    for topic, adj, moves in (("/plan_adjacency_1", 1, 20), ("/plan", 2, 14)):
        msgs = bag.messages(topic)
        assert len(msgs) == 1, topic
        xy = np.array([[ps.pose.position.x, ps.pose.position.y] for ps in msgs[0][1].poses])
        cells = [(int(r), int(c)) for c, r in np.floor(xy / 0.5).astype(int)]
        assert cells == descend_grid(navigation_function(occ, goal, adj), start, adj), topic
        assert len(cells) - 1 == moves
        assert np.allclose(xy - 0.5 * np.floor(xy / 0.5), 0.25)  # cell centres
        assert not any(occ[c] for c in cells)
    for png in mobile_plots_from_bag(res.bag_dir, tmp_path, "grid"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
