"""Velocity-commanded scenarios (issue 7) through ``rc2 launch`` with a recorded bag.

planar_3r_task_priority and planar_3r_sns (002 §2.5, §2.6) on the ideal velocity robot; the 001 Tasks 2-5
on planar_2r (001 eqs. (18)-(37)). Oracles: the tasks' definitions evaluated on the recorded joint states with
RobotModel (task 1 angle, tip on the circle / line, joint stops, distances), the rank test of 002 §21.0.2 for
compatibility, the pseudo-inverse velocity of the nominal path for "scaled only where needed", and for 001 Task 2
the velocity loop's tracking lag integrated along the spline with RobotModel.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from rc2_control import kinematics as kin
from rc2_control import redundancy as rd
from rc2_control.laws.kinematic import cubic_timing
from rc2_control.model import RobotModel
from rc2_sim.physics import VELOCITY_PD_KD_DEFAULT, VELOCITY_PD_KP_DEFAULT

pytestmark = pytest.mark.integration

SCENARIOS = Path(__file__).resolve().parents[2] / "config" / "scenarios"

DEG = math.pi / 180.0
# --- planar_3r_task_priority (config/scenarios/planar_3r_task_priority.yaml) ---
TP_RATE_HZ, TP_DURATION = 250.0, 4.5
CIRCLE_C, CIRCLE_R, CIRCLE_T = np.array([0.45, 0.55]), 0.3, 4.0
TASK1_TOL_RAD = 1e-3  # issue 7: link 2 vertical within 1e-3 rad throughout (J1 is constant: measured 1e-15)
# Circle at 250 Hz with K = 50: Euler lag of a 0.7 m/s peak tip speed; measured 2e-4 m (off-line 7e-4 m).
TASK2_TOL_M = 2e-3
# --- planar_3r_sns ---
SNS_START, SNS_GOAL, SNS_T = np.array([1.2, 0.3]), np.array([-0.4, 1.0]), 2.0
# The SNS bound is the controller's velocity_limit gain in planar_3r_sns.yaml, 1 rad/s on every joint, not the
# URDF's 10 rad/s (config/robots/planar_3r.urdf): the pseudo-inverse path peaks at 1.7 rad/s, so the URDF bound
# would never be active. /joint_commands is checked against exactly SNS_VMAX.
SNS_VMAX, URDF_VMAX = 1.0, 10.0
VEL_TOL = 1e-9  # SNS bounds hold to round-off (BOUND_TOL); the velocity robot applies the command exactly
LINE_TOL_M = 1e-3  # straight-line deviation at 250 Hz, K = 20: measured 2.5e-4 m off-line
# "Only where needed": where the plain pseudo-inverse of the nominal path velocity is within 95 % of the
# bound, the path must run at >= 97 % of its nominal speed (finite-difference speed estimate: ~1 % error).
FEASIBLE_MARGIN, NOMINAL_SPEED_FRACTION, MIN_NOMINAL_SPEED = 0.95, 0.97, 0.1
# --- 001 Tasks 2-5 on planar_2r ---
Q_MIN, Q_MAX = np.array([-60 * DEG, -90 * DEG]), np.array([60 * DEG, 90 * DEG])  # 001 eq. (25)
# Behind the PD velocity loop (500 Hz, default gains) a joint overshoots its stop by the loop lag:
# measured 0.12 deg; 1 deg still tells a stop from no stop (the line needs q2 ~ 100 deg).
STOP_OVERSHOOT_RAD = 1 * DEG
# 001 Task 2 has no position feedback, so q − q_d is the integral of the velocity loop's tracking lag. The loop
# tau = Kp (q̇_r − q̇) + g(q) (kd = 0, rc2_sim defaults Kp = (200, 30)) settles within M_ii / Kp_i ~ 10 ms on
# q̇_r − q̇ = Kp^-1 (M q̈ + C q̇ + F q̇), so q − q_d ≈ −∫ Kp^-1 (M q̈_d + C q̇_d + F q̇_d) dt along the reference
# (:func:`velocity_loop_lag`): peak 0.020 rad on joint 2 (Kp = 30), final 0.014 rad (friction and the Coriolis
# terms do not integrate to zero). The run matches this model within 9.5e-4 rad; LAG_MODEL_TOL_RAD leaves 2x for
# what it neglects (the 10 ms transient, the one-step command delay at 500 Hz). The bound on |q − q_d| is the
# model's peak lag plus that tolerance (~0.022 rad).
LAG_MODEL_TOL_RAD = 2e-3
SPLINE_Q0, SPLINE_GOAL, SPLINE_T = np.array([-0.5, 0.5]), np.array([0.8, 1.2]), 2.0
GOAL_TOL_M = 1e-3  # Task 4's P control settles on the goal (K = 50, 1 s after the path ends: e^-50)
LOST_PATH_M = 0.05  # Task 3 path B ends ~8 cm from its goal (001 Fig. 15); 5 cm is a clear miss
B_START, B_GOAL = np.array([1.4, -0.3]), np.array([0.6, 1.2])
P1, P2 = np.array([0.8316858327090169, 1.187770464219038]), np.array([1.444482312233031, -0.12637582698410435])
OBSTACLE, OBSTACLE_RADIUS, STOP_LIMIT = np.array([1.138084072471024, 0.5306973186174668]), 0.1, 0.01
STEP_TRAVEL_M = 0.01  # at 500 Hz the tip moves < 1 cm per step (measured off-line): the stop lands within one


def controller_status(bag) -> dict[str, float]:
    """Last value of every numeric key the controller put on /diagnostics."""
    out: dict[str, float] = {}
    for _, msg in bag.messages("/diagnostics"):
        for st in msg.status:
            if "controller" in st.name:
                for kv in st.values:
                    try:
                        out[kv.key] = float(kv.value)
                    except ValueError:
                        pass
    return out


def joint_spline(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q_d, q̇_d, q̈_d of the 001 Task 2 cubic spline (cubic_timing from SPLINE_Q0 to SPLINE_GOAL in SPLINE_T)."""
    dq = SPLINE_GOAL - SPLINE_Q0
    if t <= 0.0 or t >= SPLINE_T:
        return (SPLINE_Q0 if t <= 0.0 else SPLINE_GOAL), np.zeros(2), np.zeros(2)
    s, sd = cubic_timing(t, SPLINE_T)
    return SPLINE_Q0 + s * dq, sd * dq, (6.0 - 12.0 * t / SPLINE_T) / SPLINE_T**2 * dq


def velocity_loop_lag(model: RobotModel, t: np.ndarray, kp: np.ndarray, friction: np.ndarray) -> np.ndarray:
    """Quasi-static position lag (len(t) x 2) of the open-loop spline behind the PD velocity loop:
    −∫ Kp^-1 (M q̈_d + C q̇_d + F q̇_d) dt, trapezoidal on the sample times t (001 eqs. (18)-(23))."""
    ev = np.array([(model.inverse_dynamics(*joint_spline(tk)) - model.gravity(joint_spline(tk)[0])
                    + friction * joint_spline(tk)[1]) / kp for tk in t])
    steps = 0.5 * (ev[1:] + ev[:-1]) * np.diff(t)[:, None]
    return np.asarray(-np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)]), dtype=float)


def tip_path(model: RobotModel, q: np.ndarray) -> np.ndarray:
    return np.array([kin.planar_pose(model, qk)[:2] for qk in q])


def check_run(res, rate_hz: float, duration: float):
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states()
    assert len(js.t) >= int(duration * rate_hz), (len(js.t), duration * rate_hz)
    np.testing.assert_allclose(np.diff(js.t), 1.0 / rate_hz, atol=1e-9)  # lockstep: no step lost
    return js


def test_planar_3r_task_priority(run_scenario):
    res = run_scenario("planar_3r_task_priority")
    js = check_run(res, TP_RATE_HZ, TP_DURATION)
    model = RobotModel.from_robot("planar_3r")
    angle_err = np.abs(js.position[:, 0] + js.position[:, 1] - math.pi / 2)
    assert angle_err.max() <= TASK1_TOL_RAD, f"task 1 error {angle_err.max():.3g} rad at t = {js.t[angle_err.argmax()]}"
    x = tip_path(model, js.position)
    ang = 2 * math.pi * np.array([cubic_timing(t, CIRCLE_T)[0] for t in js.t])
    x_d = CIRCLE_C + CIRCLE_R * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    err = np.linalg.norm(x - x_d, axis=1)
    J1 = np.array([[1.0, 1.0, 0.0]])
    compatible = np.array([rd.check_tasks([J1, kin.planar_jacobian(model, q)[:2]]).parallel for q in js.position])
    assert compatible.all()  # this circle never meets the algorithmic singularity (002 §21.0.2)
    assert err[compatible].max() <= TASK2_TOL_M, f"task 2 error {err.max():.3g} m at t = {js.t[err.argmax()]}"
    assert np.linalg.norm(x - x[0], axis=1).max() > 1.9 * CIRCLE_R  # the tip did go round (diameter 0.6 m)
    assert controller_status(res.bag)["max_angle_error"] <= TASK1_TOL_RAD


def test_planar_3r_sns_bounds_and_time_scaling(run_scenario):
    scenario = yaml.safe_load((SCENARIOS / "planar_3r_sns.yaml").read_text())
    gains = next(n for n in scenario["nodes"] if n["name"] == "controller")["parameters"]["gains"]
    assert gains["velocity_limit"] == [SNS_VMAX]  # the bound SNS enforces is this controller gain ...
    model = RobotModel.from_robot("planar_3r")
    np.testing.assert_array_equal(model.velocity_limit, URDF_VMAX)  # ... not the URDF's, which is 10x looser
    res = run_scenario("planar_3r_sns")
    js = check_run(res, TP_RATE_HZ, 3.2)
    cmd = res.bag.joint_states("/joint_commands")
    assert len(cmd.t) > 0 and np.isfinite(cmd.velocity).all()
    peak = np.abs(cmd.velocity).max()
    # every commanded joint velocity within exactly SNS_VMAX, and SNS does drive joints onto it
    assert SNS_VMAX - VEL_TOL <= peak <= SNS_VMAX + VEL_TOL, peak
    assert np.abs(js.velocity).max() <= SNS_VMAX + VEL_TOL  # the ideal velocity robot moved at those commands
    x = tip_path(model, js.position)
    d = SNS_GOAL - SNS_START
    normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    assert np.abs((x - SNS_START) @ normal).max() <= LINE_TOL_M
    assert np.linalg.norm(x[-1] - SNS_GOAL) <= 1e-6  # path completed
    st = controller_status(res.bag)
    assert SNS_T < st["path_done_time"] < js.t[-1]  # later than nominal, within the run
    assert st["sns_min_scale"] < 0.9 and st["path_progress"] == 1.0
    assert cmd.t[-1] >= st["path_done_time"]  # the checked commands cover the whole path

    # scaled only where needed: at each sample, the nominal speed at the same path point
    sigma = np.clip((x - SNS_START) @ d / (d @ d), 0.0, 1.0)
    grid = np.linspace(0.0, SNS_T, 20001)
    s_grid = np.array([cubic_timing(t, SNS_T)[0] for t in grid])
    tau = np.interp(sigma, s_grid, grid)
    nominal_speed = np.array([cubic_timing(t, SNS_T)[1] for t in tau]) * np.linalg.norm(d)
    speed = np.linalg.norm(np.diff(x, axis=0), axis=1) * TP_RATE_HZ
    checked = scaled = 0
    for k in range(len(speed)):
        if nominal_speed[k] < MIN_NOMINAL_SPEED:
            continue
        J = kin.planar_jacobian(model, js.position[k])[:2]
        u_pinv = rd.pinv(J) @ (d / np.linalg.norm(d) * nominal_speed[k])
        feasible = np.abs(u_pinv).max() <= FEASIBLE_MARGIN * SNS_VMAX
        if feasible:
            checked += 1
            assert speed[k] >= NOMINAL_SPEED_FRACTION * nominal_speed[k], (js.t[k], speed[k], nominal_speed[k])
        elif speed[k] < NOMINAL_SPEED_FRACTION * nominal_speed[k]:
            scaled += 1
    assert checked > 50 and scaled > 50  # both regimes occur on this path


def test_001_task2_joint_spline_through_velocity_loop(run_scenario):
    sim = yaml.safe_load((SCENARIOS / "planar_2r_001_joint_spline.yaml").read_text())["nodes"][0]["parameters"]
    assert not any(k.startswith("velocity_pd") for k in sim)  # the simulator's default loop gains ...
    assert VELOCITY_PD_KD_DEFAULT == (0.0, 0.0)  # ... with kd = 0: the lag model below has no kd term
    res = run_scenario("planar_2r_001_joint_spline")
    js = check_run(res, 500.0, 2.5)
    model = RobotModel.from_robot("planar_2r")
    q_d = np.array([joint_spline(t)[0] for t in js.t])
    lag = velocity_loop_lag(model, js.t, np.array(VELOCITY_PD_KP_DEFAULT), np.array(sim["viscous_friction"]))
    tol = np.abs(lag).max() + LAG_MODEL_TOL_RAD  # the loop's own peak lag plus the model's error
    err = js.position - q_d
    assert np.abs(err).max() <= tol, (np.abs(err).max(), tol)
    resid = np.abs(err - lag).max(axis=0)  # the error is that lag, sample by sample
    assert resid.max() <= LAG_MODEL_TOL_RAD, resid
    ref = res.bag.joint_states("controller/reference")
    np.testing.assert_allclose(ref.position, [joint_spline(t)[0] for t in ref.t], atol=1e-12)
    g = np.array([model.gravity(q) for q in js.position])
    # a torque robot: the applied torque hovers around gravity compensation (001 Task 2.2, Fig. 10)
    assert np.abs(js.effort - g).mean() < 0.5 * np.abs(g).mean()


def test_001_task3_task_spline_loses_the_path_at_the_stop(run_scenario):
    res = run_scenario("planar_2r_001_task_spline_limits")
    js = check_run(res, 500.0, 3.0)
    assert np.all(js.position >= Q_MIN - STOP_OVERSHOOT_RAD) and np.all(js.position <= Q_MAX + STOP_OVERSHOOT_RAD)
    assert js.position[:, 1].max() >= Q_MAX[1] - STOP_OVERSHOOT_RAD  # joint 2 ran into its stop
    x = tip_path(RobotModel.from_robot("planar_2r"), js.position)
    assert np.linalg.norm(x[-1] - B_GOAL) > LOST_PATH_M  # no position feedback: the goal is missed
    assert controller_status(res.bag)["stop_hits"] > 0


def test_001_task4_task_p_control_recovers(run_scenario):
    res = run_scenario("planar_2r_001_task_p_control")
    js = check_run(res, 500.0, 3.0)
    assert np.all(js.position >= Q_MIN - STOP_OVERSHOOT_RAD) and np.all(js.position <= Q_MAX + STOP_OVERSHOOT_RAD)
    assert js.position[:, 1].max() >= Q_MAX[1] - STOP_OVERSHOOT_RAD
    x = tip_path(RobotModel.from_robot("planar_2r"), js.position)
    d = B_GOAL - B_START
    dev = np.abs((x - B_START) @ (np.array([-d[1], d[0]]) / np.linalg.norm(d)))
    assert dev.max() > 0.02  # pushed off the line while joint 2 sat on its stop ...
    assert np.linalg.norm(x[-1] - B_GOAL) <= GOAL_TOL_M  # ... and driven back to the goal (001 Fig. 20)


def test_001_task5_obstacle_avoidance_goes_around(run_scenario):
    res = run_scenario("planar_2r_001_obstacle_avoidance")
    js = check_run(res, 500.0, 3.0)
    x = tip_path(RobotModel.from_robot("planar_2r"), js.position)
    dist = np.linalg.norm(x - OBSTACLE, axis=1) - OBSTACLE_RADIUS
    assert dist.min() > STOP_LIMIT
    assert np.linalg.norm(x[-1] - P1) <= GOAL_TOL_M
    st = controller_status(res.bag)
    assert st["stop_time"] < 0 and st["avoiding_steps"] > 0


def test_001_task5_obstacle_avoidance_stops_when_blocked(run_scenario):
    overrides = {"sim.initial_position": tuple(kin.ik_planar_2r(*P1, 1.0, 0.6)), "controller.gains.goal": tuple(P2)}
    res = run_scenario("planar_2r_001_obstacle_avoidance", overrides=overrides)
    js = check_run(res, 500.0, 3.0)
    x = tip_path(RobotModel.from_robot("planar_2r"), js.position)
    dist = np.linalg.norm(x - OBSTACLE, axis=1) - OBSTACLE_RADIUS
    assert dist.min() > 0.0  # never inside the obstacle
    assert STOP_LIMIT - STEP_TRAVEL_M < dist[-1] < STOP_LIMIT  # stopped at the stop distance (001 eq. (37))
    assert np.linalg.norm(x[-1] - x[-500]) < 1e-9  # and stayed there for the last second
    assert js.position[:, 1].max() >= Q_MAX[1] - 1e-9  # 001 Fig. 23: joint 2 is on its stop
    assert controller_status(res.bag)["stop_time"] > 0
