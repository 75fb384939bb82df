"""``planar_2r_prm`` / ``planar_2r_rrt`` (003 Fig. S12.3) through ``rc2 launch``: collision-free motion reaching q_g.

Oracles: the pure layer's exact link-obstacle distance on every recorded joint state (1 kHz: the
arm moves at most 0.01 rad between two states, so the samples are a dense check), the goal angles
modulo 2 pi, the published trajectory checked against the same obstacles, and pybullet's own contact
report (``ground_truth/external_wrench`` names no link at any step).
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_bringup.plots_planning import plots_from_bag
from rc2_planning.cspace import torus_difference
from rc2_planning.motion_problems import FIG_S12_3_GOAL, FIG_S12_3_START, fig_s12_3_obstacles, planar_2r_arm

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
