"""The sim node's DC-motor actuator (``actuator.*``, rc2_sim.actuators, 003 ch. 5) end to end: on a recorded run
the applied effort of /joint_states follows the commands of /joint_commands through the current loop's exact
first-order recursion."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.integration

T_I = 0.02  # [s] current-loop time constant set on the command line
DT = 1e-3
EXACT = 1e-9  # [N m]: the recursion is the simulator's own arithmetic (float64 messages)


def test_applied_effort_lags_the_command_as_the_current_loop(run_scenario) -> None:
    res = run_scenario("planar_2r_pd_gravity", duration=0.5,
                       overrides={"sim.actuator.model": "dc_motor", "sim.actuator.time_constant_s": [T_I]})
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states()
    cmds = {round(m.header.stamp.sec * 1e9 + m.header.stamp.nanosec): np.array(m.effort)
            for _, m in res.bag.messages("/joint_commands")}
    decay = math.exp(-DT / T_I)
    mean = T_I / DT * (1 - decay)
    i = np.zeros(2)  # torque constant 1 N m/A: current = torque
    checked = 0
    gaps = []
    for k in range(js.t.size - 1):
        u = np.clip(cmds[round(js.t[k] * 1e9)], -100.0, 100.0)  # planar_2r's URDF effort limit first
        tau = u + (i - u) * mean
        i = u + (i - u) * decay
        assert np.abs(js.effort[k + 1] - tau).max() < EXACT, k
        gaps.append(float(np.abs(u - tau).max()))
        checked += 1
    assert checked >= 490
    assert max(gaps) > 1.0  # the lag is real: the applied torque trails the command by more than 1 N m
