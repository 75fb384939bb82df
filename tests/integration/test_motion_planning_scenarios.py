"""``planar_2r_prm`` (003 Fig. S12.3) through ``rc2 launch``: the executed motion is collision-free and reaches q_g.

Oracles: the pure layer's exact link-obstacle distance on every recorded joint state (1 kHz: the
arm moves at most 0.01 rad between two states, so the samples are a dense check), the goal angles
modulo 2 pi, and the published trajectory checked against the same obstacles.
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
# Computed torque with Kp = 400, Kd = 40 on the exact model tracks to ~1e-4 rad; 0.6 s after the
# 1.35 s motion the arm is at rest on the goal far below this.
GOAL_TOL_RAD = 1e-3


def test_planar_2r_prm_collision_free_and_reaches_goal(run_scenario, tmp_path) -> None:  # type: ignore[no-untyped-def]
    res = run_scenario("planar_2r_prm")
    assert res.returncode == 0, res.stdout
    bag = res.bag
    traj = bag.messages("/joint_trajectory")
    assert len(traj) == 1, "expected one planned trajectory"
    q_plan = np.array([list(p.positions) for p in traj[0][1].points])
    arm = planar_2r_arm(fig_s12_3_obstacles())
    assert arm.path_free(q_plan, DENSE)
    assert np.allclose(q_plan[0], FIG_S12_3_START, atol=1e-9)
    js = bag.joint_states()
    assert js.t[-1] >= 1.9
    assert np.max(np.abs(np.diff(js.position, axis=0))) <= DENSE  # recorded states are a dense check
    contact = planar_2r_arm(fig_s12_3_obstacles(), clearance=LINK_HALF_THICKNESS)
    clear = contact.clearance_of(js.position)
    assert not np.any(contact.in_collision(js.position)), f"min clearance {clear.min():.4f} m"
    err = np.abs(torus_difference(js.position[-1], FIG_S12_3_GOAL))
    assert np.all(err <= GOAL_TOL_RAD), js.position[-1]
    # the plots of the run are drawn (PNG files)
    for png in plots_from_bag(res.bag_dir, tmp_path):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
