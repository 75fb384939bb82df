"""Mobile bases through ``rc2 launch``: the sim node hosts the base, odometry and mobile_controller close the loop.

Scenarios of 003 chapter 11, each checked on its bag against the law's predicted behaviour:
posture regulation (§11.6.2, kinematic and dynamic base), Cartesian regulation backward (S11.6),
figure-eight tracking (§11.6.1), the flat-output parking manoeuvre (§11.5, Fig. S11.1) and the
wheel speed saturation (Problems 11.4, 11.7).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.integration

GOAL_POS_TOL = 0.01  # [m] issue 12: the origin within 1 cm ...
GOAL_ANGLE_TOL = math.radians(1.0)  # ... and 1 degree
# Runge-Kutta odometry against the exact per-step arc at Ts = 0.01 s: ~1e-4 m per m (rc2 bench mobile)
ODOM_TOL = 2e-3


def _poses(bag, topic: str) -> tuple[np.ndarray, np.ndarray]:
    msgs = [m for _t, m in bag.messages(topic)]
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])
    q = np.array([[m.pose.pose.position.x, m.pose.pose.position.y,
                   2.0 * math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w)] for m in msgs])
    return t, q


def test_diffdrive_posture_regulation_reaches_the_origin(run_scenario, tmp_path: Path) -> None:
    res = run_scenario("diffdrive_posture_regulation")
    assert res.returncode == 0, res.stdout
    t, truth = _poses(res.bag, "/ground_truth/odom")
    assert len(t) == 1201 and t[-1] == pytest.approx(12.0)
    # the launcher counts the base's ground truth like the states: one with every state, from state 0
    assert "/ground_truth/odom 1201/1201 steps" in res.stdout, res.stdout
    assert np.hypot(*truth[-1, :2]) < GOAL_POS_TOL
    assert abs(math.remainder(truth[-1, 2], 2 * math.pi)) < GOAL_ANGLE_TOL
    _t, odom = _poses(res.bag, "/odom")
    assert np.max(np.hypot(*(odom[:, :2] - truth[: len(odom), :2]).T)) < ODOM_TOL
    # the plot a user asks for: the path in the plane
    from rc2_bringup import bag_cli

    png = tmp_path / "path.png"
    assert bag_cli.main(["path", str(res.bag_dir), "-o", str(png)]) == 0
    assert png.stat().st_size > 10_000


# the diffdrive of config/robots: wheel radius r [m], axle length d [m], wheel speed limit [rad/s]
WHEEL_RADIUS, AXLE_LENGTH, WHEEL_LIMIT = 0.05, 0.3, 20.0


def _by_stamp(t: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """One sample per stamp (a republished state is recorded twice; keep the last), in time order."""
    _u, first_of_reversed = np.unique(t[::-1], return_index=True)
    idx = len(t) - 1 - first_of_reversed
    return (t[idx], *(a[idx] for a in arrays))


def _truth(bag) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stamps, postures and applied twists (v, omega) of ground_truth/odom, one per state."""
    msgs = [m for _t, m in bag.messages("/ground_truth/odom")]
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])
    q = np.array([[m.pose.pose.position.x, m.pose.pose.position.y,
                   2.0 * math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w)] for m in msgs])
    tw = np.array([[m.twist.twist.linear.x, m.twist.twist.angular.z] for m in msgs])
    t, q, tw = _by_stamp(t, q, tw)
    return t, q, tw


def _cmd_vel(bag) -> tuple[np.ndarray, np.ndarray]:
    """Stamps and commanded (v, omega) of cmd_vel (TwistStamped), one per state."""
    msgs = [m for _t, m in bag.messages("/cmd_vel")]
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])
    c = np.array([[m.twist.linear.x, m.twist.angular.z] for m in msgs])
    t, c = _by_stamp(t, c)
    return t, c


def _plan(bag) -> tuple[np.ndarray, np.ndarray]:
    """Stamps and postures of the (latched, single) plan."""
    plans = [m for _t, m in bag.messages("/plan")]
    assert len(plans) == 1
    t = np.array([p.header.stamp.sec + 1e-9 * p.header.stamp.nanosec for p in plans[0].poses])
    q = np.array([[p.pose.position.x, p.pose.position.y,
                   2.0 * math.atan2(p.pose.orientation.z, p.pose.orientation.w)] for p in plans[0].poses])
    return t, q


def _path_png(res, tmp_path: Path) -> None:
    from rc2_bringup import bag_cli

    png = tmp_path / "path.png"
    assert bag_cli.main(["path", str(res.bag_dir), "-o", str(png)]) == 0
    assert png.stat().st_size > 10_000


# Cartesian regulation (S11.4)-(S11.6): rho' = -k1 rho cos^2(gamma_b) with gamma_b the pointing error
# of the backward direction, which decays at the rate k2 = 3 > k1 = 1. Held over each Ts = 0.01 s,
# v = -k1 rho_k shrinks rho by at most the factor (1 - k1 Ts) per step (exactly that once aligned), so
# after the N = 600 steps rho0 (1 - k1 Ts)^N <= rho(T); the first step of a run is taken before the
# first command arrives and the initial misalignment slows the start (measured: rho(T) is 1.6 % above
# the bound), hence the law's tolerance on the final position at T = 6 s: 1.2 x the bound = 3.0 mm
BACKWARD_KS, BACKWARD_STEPS = 1.0 * 0.01, 600
BACKWARD_RATE_SLACK = 1.2
BACKWARD_POS_TOL = 1.044 * (1 - BACKWARD_KS) ** BACKWARD_STEPS * BACKWARD_RATE_SLACK


def test_diffdrive_cartesian_regulation_backward_reaches_the_origin_in_reverse(run_scenario, tmp_path: Path) -> None:
    res = run_scenario("diffdrive_cartesian_regulation_backward")
    assert res.returncode == 0, res.stdout
    t, truth, _tw = _truth(res.bag)
    assert len(t) == 601 and t[-1] == pytest.approx(6.0)
    x0, y0, th0 = truth[0]
    gamma0 = math.remainder(math.atan2(y0, x0) - th0 + math.pi, 2 * math.pi)
    assert abs(gamma0) > math.pi / 2  # an obtuse pointing error: the origin lies behind the robot
    rho0 = float(np.hypot(x0, y0))
    tc, cmd = _cmd_vel(res.bag)
    assert len(cmd) >= 600 and np.allclose(tc[:600], t[:600])  # one per state (the last one may be answered)
    assert np.all(cmd[:, 0] < 0.0)  # v < 0 throughout the approach (S11.6)
    rho = np.hypot(*truth[:, :2].T)
    assert np.all(np.diff(rho) <= 1e-12)  # rho never grows: rho' = -k1 rho cos^2(gamma_b) <= 0
    assert rho[-1] >= rho0 * (1 - BACKWARD_KS) ** BACKWARD_STEPS  # never faster than the aligned decay
    assert rho[-1] < BACKWARD_POS_TOL
    _path_png(res, tmp_path)


# tracking_io (11.76)-(11.77) with k1 = k2 = 2 /s: each coordinate of B's error decays as exp(-k t), so
# |e_B(t)| <= |e_B(t1)| exp(-2 (t - t1)) in continuous time (t1 = 0.01 s: the first step of a run is taken
# before the first command arrives); held over Ts the discrete decay (1 - k Ts)^n is faster still.
# The robot holds (v, omega) over Ts = 0.01 s: B moves on an arc, not on the commanded straight line,
# off by at most b omega^2 Ts^2 / 2 = 6e-5 m per step (omega_d up to 2.5 rad/s on this eight), which the
# loop removes at the next step: a floor of 1e-4 m (the measured residual is 3e-6 m).
EIGHT_SAMPLING_TOL = 1e-4
# while the error is large the robot turns fast (omega ~ k e3) and the same arc effect is relative,
# O(k Ts) = 2 % of the error at most (measured: 0.15 % at t = 0.14 s)
EIGHT_REL_TOL = 0.01
EIGHT_B, EIGHT_GAIN = 0.2, 2.0
# after the transient (t >= 4 s: exp(-8) |e_B(0)| = 8e-5 m) B is on the reference within the floor plus that
EIGHT_TRANSIENT_S = 4.0
EIGHT_TRACK_TOL = 2e-4


def _point_b(q: np.ndarray) -> np.ndarray:
    return q[:, :2] + EIGHT_B * np.column_stack([np.cos(q[:, 2]), np.sin(q[:, 2])])


def test_diffdrive_tracking_eight_b_error_decays_exponentially(run_scenario, tmp_path: Path) -> None:
    res = run_scenario("diffdrive_tracking_eight")
    assert res.returncode == 0, res.stdout
    t, truth, _tw = _truth(res.bag)
    tp, plan = _plan(res.bag)
    assert len(t) == 801 and len(tp) == 801
    assert np.allclose(t, tp, atol=1e-9)  # one reference pose per state
    # the figure eight of a = 0.5 m, period 8 s, centred at the origin (rc2_planning.mobile.figure_eight)
    w0 = 2 * math.pi / 8.0
    assert np.allclose(plan[:, 0], 0.5 * np.sin(w0 * tp), atol=1e-6)
    assert np.allclose(plan[:, 1], 0.25 * np.sin(2 * w0 * tp), atol=1e-6)
    err = np.hypot(*(_point_b(truth) - _point_b(plan)).T)
    assert err[0] > 0.2  # a large initial error (0.1 m aside and pi/4 off the reference heading)
    bound = err[1] * np.exp(-EIGHT_GAIN * (t[1:] - t[1]))
    assert np.all(err[1:] <= bound * (1 + EIGHT_REL_TOL) + EIGHT_SAMPLING_TOL)
    # the bound is tight: the decay is no faster than exp(-k t) either, but for the discrete
    # (1 - k Ts)^n = exp(-k t) * 0.96 at 2 s (over the first 2 s)
    early = t[1:] <= 2.0
    assert np.all(err[1:][early] >= 0.9 * bound[early] - EIGHT_SAMPLING_TOL)
    assert np.max(err[t >= EIGHT_TRANSIENT_S]) < EIGHT_TRACK_TOL
    _path_png(res, tmp_path)


# flat-output parking (11.45)-(11.48), Fig. S11.1: tracking_nonlinear follows the timed path; the exact
# per-step arc leaves only the sampling of the law (measured: 1.2e-5 m along the path, 4e-6 at the end),
# so the requested posture is reached within 1 mm and 0.1 degree (the controller's goal_tolerance
# of 5 mm / 0.01 rad only stops it once there)
PARK_POS_TOL = 1e-3
PARK_ANGLE_TOL = math.radians(0.1)
PARK_TRACK_TOL = 1e-3


def test_diffdrive_parking_flat_reaches_the_requested_posture(run_scenario, tmp_path: Path) -> None:
    res = run_scenario("diffdrive_parking_flat")
    assert res.returncode == 0, res.stdout
    t, truth, _tw = _truth(res.bag)
    tp, plan = _plan(res.bag)
    assert len(t) == 601 and tp[-1] == pytest.approx(5.0)
    goal = np.array([2.0, 1.0, math.pi / 2])
    assert np.allclose(plan[-1], goal, atol=1e-9)  # the path ends at the requested posture (11.45)
    n = len(tp)
    assert np.allclose(t[:n], tp, atol=1e-9)
    assert np.max(np.hypot(*(truth[:n, :2] - plan[:, :2]).T)) < PARK_TRACK_TOL
    # the manoeuvre of Fig. S11.1 is not a straight line: it sweeps past x = 1.9 before y reaches 0.9
    assert np.any((truth[:, 0] > 1.9) & (truth[:, 1] < 0.9))
    for k in (n - 1, len(t) - 1):  # at the end of the plan and at the end of the run
        assert np.hypot(*(truth[k, :2] - goal[:2])) < PARK_POS_TOL
        assert abs(math.remainder(truth[k, 2] - goal[2], 2 * math.pi)) < PARK_ANGLE_TOL
    _path_png(res, tmp_path)


# saturation (Problems 11.4, 11.7): (v, omega) scaled as a whole, so the ratio is kept to rounding,
# and the fastest wheel sits exactly at the limit (double-precision rounding of the scaling)
SAT_RATIO_TOL = 1e-9
SAT_WHEEL_TOL = 1e-9


def test_diffdrive_wheel_saturation_keeps_the_curvature(run_scenario, tmp_path: Path) -> None:
    res = run_scenario("diffdrive_wheel_saturation")
    assert res.returncode == 0, res.stdout
    t, _truth_q, applied = _truth(res.bag)
    tc, cmd = _cmd_vel(res.bag)
    msgs = [m for _t, m in res.bag.messages("/joint_states")]
    tj = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])
    wheels = np.array([list(m.velocity) for m in msgs])
    tj, wheels = _by_stamp(tj, wheels)
    assert len(t) == 101 and len(tc) >= 100 and np.allclose(tj, t)
    tc, cmd = tc[:100], cmd[:100]  # the commands of states 0..99 (the last state's answer is never applied)
    assert np.allclose(tc, t[:100])
    # the command of state k is applied over step k -> k+1: compare it with the twist of state k+1
    wr = (2 * cmd[:, 0] + AXLE_LENGTH * cmd[:, 1]) / (2 * WHEEL_RADIUS)
    wl = (2 * cmd[:, 0] - AXLE_LENGTH * cmd[:, 1]) / (2 * WHEEL_RADIUS)
    over = np.maximum(np.abs(wr), np.abs(wl)) > WHEEL_LIMIT
    assert np.count_nonzero(over) >= 91  # the command breaks the limit (up to ~4.5x) nearly all along
    over[0] = False  # the first step of a run is taken before the first command arrives
    nxt = np.flatnonzero(over) + 1
    assert np.all(np.abs(applied[nxt, 0]) > 0)
    np.testing.assert_allclose(applied[nxt, 1] / applied[nxt, 0], cmd[over, 1] / cmd[over, 0], rtol=SAT_RATIO_TOL)
    assert np.all(np.abs(applied[nxt, 0]) < np.abs(cmd[over, 0]))  # slowed down, same direction
    assert np.all(np.sign(applied[nxt]) == np.sign(cmd[over]))
    np.testing.assert_allclose(np.max(np.abs(wheels[nxt]), axis=1), WHEEL_LIMIT, atol=SAT_WHEEL_TOL)
    # the wheel velocities are those of the applied twist (Problem 11.7)
    np.testing.assert_allclose(wheels[nxt, 0], (2 * applied[nxt, 0] + AXLE_LENGTH * applied[nxt, 1])
                               / (2 * WHEEL_RADIUS), atol=1e-6)
    _path_png(res, tmp_path)


# dynamic base: the wheels slip, so the base follows the command only through torques and contact
# friction. Odometry, exact to ODOM_TOL without slip, drifts by decimetres here (measured: 0.37 m, a
# quarter of the 1.5 m path, most of it in the first turn on the spot): the slip is real and large.
DYN_MIN_SLIP_DRIFT = 0.05
# Closed on the true posture, the regulator still brings the slipping base to the goal; the applied
# twist differs from the commanded one by the slip, which slows the final convergence: 2 cm and
# 2 degrees (measured 5e-5 m, 0.4 degree) instead of the kinematic 1 cm and 1 degree
DYN_GOAL_POS_TOL = 0.02
DYN_GOAL_ANGLE_TOL = math.radians(2.0)


def test_diffdrive_posture_regulation_dynamic_reaches_the_origin_despite_slip(run_scenario, tmp_path: Path) -> None:
    res = run_scenario("diffdrive_posture_regulation_dynamic")
    assert res.returncode == 0, res.stdout
    t, truth, _applied = _truth(res.bag)
    assert len(t) == 1201 and t[-1] == pytest.approx(12.0)
    to, odom = _poses(res.bag, "/odom")
    to, odom = _by_stamp(to, odom)
    assert np.allclose(to, t)
    drift = np.hypot(*(odom[:, :2] - truth[:, :2]).T)
    assert drift[-1] > DYN_MIN_SLIP_DRIFT > 10 * ODOM_TOL
    assert np.hypot(*truth[-1, :2]) < DYN_GOAL_POS_TOL
    assert abs(math.remainder(truth[-1, 2], 2 * math.pi)) < DYN_GOAL_ANGLE_TOL
    _path_png(res, tmp_path)
