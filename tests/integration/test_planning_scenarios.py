"""Planned motions followed in closed loop (issue 5 scenarios), run through ``rc2 launch`` with a bag.

Oracles: the recorded /joint_trajectory equals the closed-form law (002 eq. (198) quintic, 003 Problem
4.4 spline, 002 §22.5.3 bang-coast-bang at the closed-form minimum time of 002 §21.0.4), and the
recorded motion of the simulated robot under inverse-dynamics feed-forward + PD (002 eq. (85)) stays
on that plan.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_planning.multipoint import CubicSpline
from rc2_planning.timing import Quintic, Trapezoidal

pytestmark = pytest.mark.integration

PLAN_EXACT = 1e-9  # published samples vs the closed-form law: float64 round-off only
# Issue 5: the recorded motion is within 1e-3 rad of the plan (feed-forward of the exact model + PD;
# what remains is the 1 kHz discretisation of the simulator, measured ~1e-4 rad).
TRACK_TOL_RAD = 1e-3
# Pendulum: m = 10 kg, l = 2 m, I = m l^2 / 3 about the joint, gravity torque m g (l/2) sin q.
INERTIA = 10.0 * 2.0**2 / 3.0
GRAVITY_ARM = 10.0 * 9.81 * 1.0
TAU_MAX = 200.0  # [N m] URDF effort limit
F = 0.25  # acceleration phases of T/4 each
T_STAR = math.sqrt(math.pi * INERTIA / (F * (1 - F) * (TAU_MAX - GRAVITY_ARM * math.sin(math.pi / 6))))
T_STAR_TOL = 1e-5  # [s] bisection tolerance 1e-6 s + one-sided sampling of the phase switch
# The feed-forward torque peaks at t = T*/4, between two 1 ms samples; before the switch it rises by at most
# m g (l/2) cos(pi/6) qd_max ~ 300 N m/s, so the largest sample is within 0.3 N m of 200 N m.
REACH_TOL_NM = 0.5
# The commanded torque adds the PD correction Kp e: the simulator's semi-implicit Euler runs ahead of a
# constant-acceleration motion by a dt t / 2 (1.7e-3 rad at T*/4 for a = 11.3 rad/s^2) until the PD pulls it
# back (measured lead 7e-4 rad at T*/4), so the command peaks about Kp e = 2000 x 7e-4 = 1.4 N m below the
# feed-forward. 2.5 N m (1.25 % of the limit) covers that and the sampling above.
CMD_REACH_TOL_NM = 2.5
# Along the swing-up the same lead bounds |q - q_plan| (measured 8e-4 rad); 2e-3 rad is the a dt t / 2 bound
# at T*/4 with margin, far below any real tracking failure (a 1 ms late start alone gives 3.4e-3 rad).
PENDULUM_TRACK_TOL_RAD = 2e-3
CLAMP_EXACT = 1e-9  # the controller clamps commands to the URDF limit: never above it
# End at pi at rest: 0.78 s after the plan ends, PD (kp 2000, kd 300 on I = 13.3 kg m^2: omega 12 rad/s,
# zeta 0.9) has removed any residual error far below these.
END_TOL_RAD = 1e-3
END_VEL_TOL = 1e-2  # [rad/s]


def _plan(bag):  # type: ignore[no-untyped-def]
    msgs = bag.messages("/joint_trajectory")
    assert len(msgs) == 1, f"expected one planned trajectory, got {len(msgs)}"
    m = msgs[0][1]
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in m.points])
    q = np.array([list(p.positions) for p in m.points])
    qd = np.array([list(p.velocities) for p in m.points])
    return m, t, q, qd


def test_planar_2r_quintic_tracking(run_scenario) -> None:  # type: ignore[no-untyped-def]
    res = run_scenario("planar_2r_quintic_tracking")
    assert res.returncode == 0, res.stdout
    _msg, t, q, qd = _plan(res.bag)
    law = Quintic([0.0, 0.0], [1.0, -0.5], 2.0)
    assert t[-1] == pytest.approx(2.0, abs=PLAN_EXACT)
    np.testing.assert_allclose(q, law.evaluate(t)[0], atol=PLAN_EXACT)
    np.testing.assert_allclose(qd, law.evaluate(t)[1], atol=PLAN_EXACT)
    js = res.bag.joint_states()
    assert js.t[-1] >= 2.9  # the whole motion and the rest after it were recorded
    err = np.abs(js.position - law.evaluate(js.t)[0])
    assert err.max() <= TRACK_TOL_RAD, f"max |q - q_plan| = {err.max():.3g} rad at t = {js.t[err.max(1).argmax()]:.3f}"


def test_planar_2r_spline_waypoints(run_scenario) -> None:  # type: ignore[no-untyped-def]
    res = run_scenario("planar_2r_spline_waypoints")
    assert res.returncode == 0, res.stdout
    _, t, q, _ = _plan(res.bag)
    times = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    points = np.array([[0.0, 0.0], [0.6, 0.4], [1.2, -0.3], [0.5, -0.8], [0.9, 0.2]])
    law = CubicSpline(times, points, boundary="virtual")
    np.testing.assert_allclose(q, law.evaluate(t)[0], atol=PLAN_EXACT)
    js = res.bag.joint_states()
    for tk, pk in zip(times[1:], points[1:]):
        j = int(np.argmin(np.abs(js.t - tk)))
        assert js.t[j] == pytest.approx(tk, abs=1e-9)  # a state exactly at the waypoint time (1 kHz)
        np.testing.assert_allclose(js.position[j], pk, atol=TRACK_TOL_RAD,
                                   err_msg=f"waypoint at t = {tk} s not passed within {TRACK_TOL_RAD} rad")
    err = np.abs(js.position - law.evaluate(js.t)[0])
    assert err.max() <= TRACK_TOL_RAD, f"max |q - q_plan| = {err.max():.3g} rad"


def test_pendulum_min_time_swing_up(run_scenario) -> None:  # type: ignore[no-untyped-def]
    res = run_scenario("pendulum_min_time_swing_up")
    assert res.returncode == 0, res.stdout
    _, t, q, _ = _plan(res.bag)
    assert t[-1] == pytest.approx(T_STAR, abs=T_STAR_TOL)
    law = Trapezoidal.from_duration(0.0, math.pi, float(t[-1]), accel_fraction=F)
    np.testing.assert_allclose(q, law.evaluate(t)[0], atol=PLAN_EXACT)
    js = res.bag.joint_states()
    assert js.t[-1] >= 1.9
    assert abs(js.position[-1, 0] - math.pi) <= END_TOL_RAD, js.position[-1]
    assert abs(js.velocity[-1, 0]) <= END_VEL_TOL, js.velocity[-1]
    err = np.abs(js.position[:, 0] - law.evaluate(js.t)[0][:, 0])
    assert err.max() <= PENDULUM_TRACK_TOL_RAD, (
        f"max |q - q_plan| = {err.max():.3g} rad at t = {js.t[err.argmax()]:.3f}"
    )
    cmd = res.bag.joint_states("/joint_commands")
    peak_cmd = float(np.abs(cmd.effort).max())
    assert peak_cmd <= TAU_MAX + CLAMP_EXACT
    assert peak_cmd >= TAU_MAX - CMD_REACH_TOL_NM, f"commanded torque peaks at {peak_cmd:.3f} N m only"
    applied = float(np.abs(js.effort).max())  # what the simulated actuator applied (after its own clamp)
    assert TAU_MAX - CMD_REACH_TOL_NM <= applied <= TAU_MAX + CLAMP_EXACT, applied
    ref = res.bag.joint_states("/controller/reference")  # effort = model feed-forward along the plan
    peak_ff = float(np.abs(ref.effort).max())
    assert TAU_MAX - REACH_TOL_NM <= peak_ff <= TAU_MAX + CLAMP_EXACT, peak_ff
    # the peak is at the end of the first acceleration phase (002 §21.0.4: inertia and gravity add up)
    t_peak = ref.t[int(np.abs(ref.effort[:, 0]).argmax())]
    assert abs(t_peak - T_STAR * F) <= 2e-3, t_peak  # within two 1 ms samples of T*/4
