"""The time-optimal pendulum swing-up (scenario pendulum_time_optimal_swing_up) through ``rc2 launch``, with a bag.

Oracles: the planned duration against the bang-bang minimum time of 000 Ex3 (quadrature, 0.936288 s;
issue 11: within 1e-3 s), the published samples against the same law computed here (rc2_planning.topp),
the torque limit of the URDF (200 N m) on the feed-forward and the commanded torque, and the goal
(upright, at rest) at the end of the run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_planning.topp import LinePath, time_optimal
from tests.unit.test_topp import pendulum_exact_time

pytestmark = pytest.mark.integration

TAU_MAX = 200.0  # [N m] URDF effort limit of the pendulum
ISSUE_TOL = 1e-3  # [s] issue 11: the duration within 1e-3 s of the true minimum time
# published samples vs the same law evaluated here at the recorded time_from_start: float64 round-off, plus
# the rounding of time_from_start to integer ns (0.5 ns) times the peak speed (5.7 rad/s)
PLAN_EXACT = 1e-9 + 0.5e-9 * 6.0
# The feed-forward is the controller's inverse dynamics of the published samples (exactly the plan's q, qd,
# qdd at the 1 ms states): the plan keeps a 1e-7 margin below 200 N m, so only float round-off may remain.
FF_EXACT_NM = 1e-9
# Bang-bang: the feed-forward sits at the limit almost all the time; 0.35 N m covers the interval's
# conservative sdd (gravity changes by <= m g l/2 * pi / N = 0.31 N m across one of the 1000 grid intervals).
FF_REACH_NM = 0.35
CLAMP_EXACT = 1e-9  # the controller clamps its command to the URDF limit: never above it
# The command adds the PD correction Kp e + Kd de to the feed-forward. The simulator's semi-implicit Euler
# runs ahead of the planned motion by O(a dt t / 2) until the PD pulls it back; measured |Kp e + Kd de| <=
# 1.7 N m (at the end of the plan). 4 N m (2 % of the limit) allows for that; a real tracking failure is
# far larger (starting one 1 ms step late alone costs Kp qd dt = 2000 x 5.7 x 1e-3 = 11 N m).
FEEDBACK_TOL_NM = 4.0
# Tracking: |q - q_plan| measured 1.3e-3 rad at most (the Euler lead, see above); 3e-3 rad is far below a
# failure (the bang-coast-bang plan of the other scenario differs from this one by 0.3 rad mid-way).
TRACK_TOL_RAD = 3e-3
# Goal at the end (0.56 s after the plan): PD (omega 12 rad/s, zeta 0.9 on I = 13.3 kg m^2) has settled.
END_TOL_RAD = 1e-3
END_VEL_TOL = 1e-2  # [rad/s]


def test_pendulum_time_optimal_swing_up(run_scenario) -> None:  # type: ignore[no-untyped-def]
    res = run_scenario("pendulum_time_optimal_swing_up")
    assert res.returncode == 0, res.stdout
    msgs = res.bag.messages("/joint_trajectory")
    assert len(msgs) == 1, f"expected one planned trajectory, got {len(msgs)}"
    pts = msgs[0][1].points
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in pts])
    q = np.array([list(p.positions) for p in pts])
    law = time_optimal(RobotModel.from_robot("pendulum"), LinePath([0.0], [math.pi]), intervals=1000)
    assert abs(t[-1] - pendulum_exact_time()) <= ISSUE_TOL
    assert t[-1] == pytest.approx(law.duration, abs=1e-6)  # time_from_start is stored in integer ns
    np.testing.assert_allclose(q, law.evaluate(t)[0], atol=PLAN_EXACT)

    js = res.bag.joint_states()
    assert js.t[-1] >= 1.49
    assert abs(js.position[-1, 0] - math.pi) <= END_TOL_RAD, js.position[-1]
    assert abs(js.velocity[-1, 0]) <= END_VEL_TOL, js.velocity[-1]
    err = np.abs(js.position[:, 0] - law.evaluate(js.t)[0][:, 0])
    assert err.max() <= TRACK_TOL_RAD, f"max |q - q_plan| = {err.max():.3g} rad at t = {js.t[err.argmax()]:.3f}"

    ref = res.bag.joint_states("/controller/reference")  # effort = model feed-forward along the plan
    ff = np.abs(ref.effort[:, 0])
    assert ff.max() <= TAU_MAX + FF_EXACT_NM, ff.max()
    moving = ref.t < t[-1] - 2e-3
    assert np.mean(ff[moving] >= TAU_MAX - FF_REACH_NM) >= 0.99, "the feed-forward is not bang-bang at the limit"

    cmd = res.bag.joint_states("/joint_commands")
    assert np.abs(cmd.effort).max() <= TAU_MAX + CLAMP_EXACT
    stamps_cmd = np.round(cmd.t * 1e9).astype(np.int64)
    stamps_ref = np.round(ref.t * 1e9).astype(np.int64)
    _, ic, ir = np.intersect1d(stamps_cmd, stamps_ref, return_indices=True)
    assert ic.size >= 0.99 * cmd.t.size  # one reference per command (same stamps)
    feedback = cmd.effort[ic, 0] - ref.effort[ir, 0]
    worst = int(np.abs(feedback).argmax())
    assert abs(feedback[worst]) <= FEEDBACK_TOL_NM, (
        f"|command - feed-forward| = {abs(feedback[worst]):.3f} N m at t = {cmd.t[ic][worst]:.3f}")
    applied = np.abs(js.effort[:, 0]).max()  # what the simulated actuator applied (after its own clamp)
    assert applied <= TAU_MAX + CLAMP_EXACT
