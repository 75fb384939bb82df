"""Several robots in one graph, isolated by namespaces (docs/architecture.md, Topics).

Every rc2 node uses relative topic names, so ``namespace: left`` puts a robot's whole graph under
/left. Scenario ``two_arms_namespaced``: two simulators and two controllers in /left and /right.
"""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.integration

SETPOINTS = {"left": [0.8, -0.6], "right": [-0.4, 1.2]}
# PD + gravity with exact gravity compensation: the error decays with the slowest closed-loop pole
# (~ 3 rad/s for Kd = 20 on the elbow's ~ 0.3 kg m^2); after 2 s it is below 5e-3 rad
SETPOINT_TOL = 5e-3


def test_two_namespaced_arms_reach_their_own_set_points_and_never_cross(run_scenario) -> None:
    res = run_scenario("two_arms_namespaced")
    assert res.returncode == 0, res.stdout
    bag = res.bag
    topics = set(bag.topics)
    assert not {"/joint_states", "/joint_commands", "/controller/reference"} & topics  # nothing at the root
    for ns, q_d in SETPOINTS.items():
        js = bag.joint_states(f"/{ns}/joint_states")
        assert len(js.t) == 2001  # one state per step, 0..2 s at 1 kHz
        np.testing.assert_allclose(js.position[-1], q_d, atol=SETPOINT_TOL)
        # one answer per state (a repetition, if the sim asked again, is the same answer): a controller that
        # heard the other robot's states too would send two different commands for one stamp
        cmds = bag.joint_states(f"/{ns}/joint_commands", repeats=True)
        stamps = np.unique(cmds.stamp_ns)
        assert set(range(0, 2_000_000_000, 1_000_000)) <= set(stamps.tolist())
        for st in stamps:
            same = cmds.effort[cmds.stamp_ns == st]
            assert np.all(same == same[0]), f"/{ns}: different commands for the state at {st} ns"
        ref = bag.joint_states(f"/{ns}/controller/reference")
        np.testing.assert_array_equal(ref.position[-1], q_d)
