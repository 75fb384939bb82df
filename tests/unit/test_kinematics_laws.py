"""Kinematic (velocity-output) laws of rc2_control.laws.kinematic, closed loop with an ideal velocity robot.

The plant here is the simulator's ``velocity`` mode reduced to its definition, q_{k+1} = q_k + dt u_k, so the
laws' properties are tested without ROS. References: 001 Tasks 2-5 (eqs. (25)-(37)); 002 §2.3-§2.6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control import kinematics as kin
from rc2_control import redundancy as rd
from rc2_control.laws import LAWS, Reference, make_law
from rc2_control.laws.kinematic import cubic_timing
from rc2_control.model import RobotModel

DEG = math.pi / 180.0
Q_MIN, Q_MAX = (-60 * DEG, -90 * DEG), (60 * DEG, 90 * DEG)  # 001 eq. (25)
DT = 1e-3  # [s] the simulator's default 1 kHz
DT_SLOW = 4e-3  # [s] 250 Hz (the rate of the bag-backed scenarios) for the multi-second 3R runs
EXACT = 1e-9  # one-step closed forms: round-off of a 2x2 / 3x3 solve
# Deviation from a straight tip path at 250 Hz (Euler, feedback K = 20): measured 2.5e-4 m; margin 4.
LINE_TOL = 1e-3
P1, P2 = (0.8316858327090169, 1.187770464219038), (1.444482312233031, -0.12637582698410435)  # r = 1.45 m
OBSTACLE = (1.138084072471024, 0.5306973186174668)  # midpoint of P1-P2 (r = 1.256 m), radius 0.1 m
# Tip circle at 250 Hz with K = 50: Euler lag ~ (curvature + K) dt² v ~ 1e-3 m; measured 7e-4 m, margin 2.
CIRCLE_TOL = 2e-3


@pytest.fixture(scope="module")
def arm2() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


@pytest.fixture(scope="module")
def arm3() -> RobotModel:
    return RobotModel.from_robot("planar_3r")


def run(law, q0, duration: float, v_clamp: float = 10.0, dt: float = DT) -> tuple[np.ndarray, np.ndarray]:
    """Ideal velocity robot (1 kHz default): returns q (N x n) and commands u (N x n)."""
    q = np.asarray(q0, dtype=float).copy()
    ref = Reference(q.shape[0])
    qs, us = [], []
    for k in range(round(duration / dt) + 1):
        u = np.clip(law.step(k * dt, q, np.zeros_like(q), ref), -v_clamp, v_clamp)
        qs.append(q.copy())
        us.append(u)
        q = q + dt * u
    return np.array(qs), np.array(us)


def tips(model: RobotModel, qs: np.ndarray) -> np.ndarray:
    return np.array([kin.planar_pose(model, q)[:2] for q in qs])


def test_registered_and_velocity_mode() -> None:
    names = {"kinematic_joint", "kinematic_cartesian", "kinematic_obstacle_avoidance", "kinematic_task_priority",
             "kinematic_sns"}
    assert names <= set(LAWS)
    assert all(LAWS[n].command_mode == "velocity" for n in names)


def test_cubic_timing() -> None:
    assert cubic_timing(0.0, 2.0) == (0.0, 0.0) and cubic_timing(2.0, 2.0) == (1.0, 0.0)
    s, sd = cubic_timing(1.0, 2.0)
    assert s == pytest.approx(0.5) and sd == pytest.approx(1.5 / 2.0)  # peak ṡ = 3 / (2 T)


def test_kinematic_joint_one_step_and_joint_cubic(arm2: RobotModel) -> None:
    """q̇ = q̇_d + K (q_d − q) from the controller's reference; 001 Task 2 joint cubic reaches its goal."""
    law = make_law("kinematic_joint", arm2, LAWS["kinematic_joint"].Gains(kp=(2.0, 3.0)))
    ref = Reference.hold([0.5, -0.2])
    ref.qd[:] = [0.1, 0.2]
    u = law.step(0.0, np.array([0.4, 0.0]), np.zeros(2), ref)
    assert np.allclose(u, [0.1 + 2.0 * 0.1, 0.2 - 3.0 * 0.2], atol=EXACT)
    goal = (0.8, 1.2)
    law = make_law("kinematic_joint", arm2, LAWS["kinematic_joint"].Gains(path="joint_cubic", goal=goal, duration=2.0))
    qs, _ = run(law, [-0.5, 0.5], 2.5)
    assert np.allclose(qs[-1], goal, atol=1e-3)  # open loop (K = 0): only the Euler sampling error remains


def test_task_line_ik_loses_the_path_at_a_joint_stop(arm2: RobotModel) -> None:
    """001 Task 3: path A (inside the limits) is a straight line; path B drives q2 into its 90° stop and,
    without position feedback, ends away from its goal (001 Fig. 15)."""
    for start, goal, reaches in (((1.5, -0.2), (0.9, 1.0), True), ((1.4, -0.3), (0.6, 1.2), False)):
        g = LAWS["kinematic_joint"].Gains(path="task_line_ik", goal=goal, duration=2.0, q_min=Q_MIN, q_max=Q_MAX)
        law = make_law("kinematic_joint", arm2, g)
        qs, _ = run(law, kin.ik_planar_2r(*start, 1.0, 0.6), 3.0)
        assert qs[:, 1].max() <= 90 * DEG + 1e-12
        err = np.linalg.norm(tips(arm2, qs)[-1] - goal)
        if reaches:
            assert err < 1e-3 and law.stop_hits == 0
        else:
            assert err > 0.05 and law.stop_hits > 100


def test_task_line_ik_waits_where_the_line_leaves_the_workspace(arm2: RobotModel) -> None:
    """A line through the 2R's inner hole (r < |L1 − L2| = 0.4 m): the reference holds its last reachable
    point instead of failing, and the command stays finite."""
    g = LAWS["kinematic_joint"].Gains(path="task_line_ik", goal=(-0.5, 0.05), duration=1.0)
    law = make_law("kinematic_joint", arm2, g)
    _, us = run(law, kin.ik_planar_2r(0.5, 0.0, 1.0, 0.6), 1.2)
    assert np.isfinite(us).all() and law.ik_failures > 0


def test_cartesian_p_control_recovers_after_the_stop(arm2: RobotModel) -> None:
    """001 Task 4 on path B: the stop is hit, then the P term through J^-1 brings the tip to the goal."""
    goal = (0.6, 1.2)
    g = LAWS["kinematic_cartesian"].Gains(path="task_line", goal=goal, duration=2.0, kp=(50.0,), q_min=Q_MIN,
                                          q_max=Q_MAX)
    law = make_law("kinematic_cartesian", arm2, g)
    qs, _ = run(law, kin.ik_planar_2r(1.4, -0.3, 1.0, 0.6), 3.0)
    assert law.stop_hits > 100 and qs[:, 1].max() <= 90 * DEG + 1e-12
    assert np.linalg.norm(tips(arm2, qs)[-1] - goal) < 1e-6


@pytest.mark.parametrize("inverse", ["inverse", "dls", "transpose"])
def test_cartesian_inverses_one_step(arm2: RobotModel, inverse: str) -> None:
    q = np.array([0.3, 1.1])
    ref = Reference(2)
    ref.x = np.array([1.0, 0.0, 0.9])  # world (x, z) = plane (x, y)
    ref.xd = np.array([0.1, 0.0, -0.2])
    law = make_law("kinematic_cartesian", arm2, LAWS["kinematic_cartesian"].Gains(kp=(5.0,), inverse=inverse))
    u = law.step(0.0, q, np.zeros(2), ref)
    J = kin.planar_jacobian(arm2, q)[:2]
    e = np.array([1.0, 0.9]) - kin.planar_pose(arm2, q)[:2]
    expected = J.T @ (5.0 * e) if inverse == "transpose" else np.linalg.solve(J, np.array([0.1, -0.2]) + 5.0 * e)
    assert np.allclose(u, expected, atol=EXACT)  # dls: no damping away from the singularity


def test_null_space_manipulability_objective_keeps_the_tip(arm3: RobotModel) -> None:
    """002 §2.4.1: q̇_0 = k ∇w in the null space raises w = sqrt(det J J^T) while the tip stays put."""
    q0 = np.array([0.0, 0.3, 2.6])  # link 3 folded back: poor manipulability for this tip position
    g = LAWS["kinematic_cartesian"].Gains(path="task_line", goal=tuple(kin.planar_pose(arm3, q0)[:2]), kp=(10.0,),
                                          null_space="manipulability", null_gain=5.0, inverse="inverse")
    law = make_law("kinematic_cartesian", arm3, g)
    qs, _ = run(law, q0, 1.0)
    w = [kin.manipulability(kin.planar_jacobian(arm3, q)[:2]) for q in (qs[0], qs[-1])]
    assert w[1] > 1.3 * w[0]  # measured 0.265 -> 0.386 in 1 s
    assert np.linalg.norm(tips(arm3, qs)[-1] - tips(arm3, qs)[:1]) < 1e-4


def test_obstacle_avoidance_goes_around_or_stops(arm2: RobotModel) -> None:
    """001 Task 5: from P2 to P1 the field pushes the tip outwards around the obstacle and it reaches the
    goal; from P1 to P2 it pushes towards the base, q2 reaches its stop, and the robot stops at the stop
    distance (001 Fig. 23: "for all the stopped task, the joint limit for q2 is reached")."""
    for start, goal in ((P2, P1), (P1, P2)):
        g = LAWS["kinematic_obstacle_avoidance"].Gains(path="task_line", goal=goal, duration=2.0, kp=(50.0,),
                                                       q_min=Q_MIN, q_max=Q_MAX, obstacle=OBSTACLE,
                                                       obstacle_radius=0.1)
        law = make_law("kinematic_obstacle_avoidance", arm2, g)
        qs, _ = run(law, kin.ik_planar_2r(*start, 1.0, 0.6), 4.0)
        x = tips(arm2, qs)
        d = np.linalg.norm(x - np.array(OBSTACLE), axis=1) - 0.1
        assert d.min() > 0.0  # never touches it
        if start == P2:
            assert np.linalg.norm(x[-1] - goal) < 1e-6 and law.stop_time < 0 and d.min() > 0.01
        else:
            assert law.stop_time > 0 and qs[:, 1].max() >= 90 * DEG - 1e-9
            assert 0.005 < d[-1] < 0.01  # stopped within one step of the 0.01 m stop distance
            assert np.linalg.norm(x[-1] - x[-200]) < 1e-6  # and stays there


def test_task_priority_keeps_task_one_exactly_and_tracks_compatible_circle(arm3: RobotModel) -> None:
    """Task 1 (q1 + q2 = pi/2) holds to round-off; the tip circle (compatible everywhere) is tracked."""
    c, r = np.array([0.45, 0.55]), 0.3
    w = c + np.array([r, 0.0]) - np.array([0.0, 0.5])
    q1, q13 = kin.ik_planar_2r(float(w[0]), float(w[1]), 0.5, 0.5)
    q0 = np.array([q1, math.pi / 2 - q1, q1 + q13 - math.pi / 2])
    g = LAWS["kinematic_task_priority"].Gains(path="circle", center=tuple(c), radius=r, duration=4.0, kp=(50.0,))
    law = make_law("kinematic_task_priority", arm3, g)
    qs, _ = run(law, q0, 4.5, dt=DT_SLOW)
    assert np.abs(qs[:, 0] + qs[:, 1] - math.pi / 2).max() < 1e-12  # J1 is constant: Euler keeps it exactly
    t = np.arange(qs.shape[0]) * DT_SLOW
    ang = 2 * math.pi * np.array([cubic_timing(tt, 4.0)[0] for tt in t])
    xd = c + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    assert np.linalg.norm(tips(arm3, qs) - xd, axis=1).max() < CIRCLE_TOL


def test_task_priority_incompatible_part_only_degrades_task_two(arm3: RobotModel) -> None:
    """A circle partly out of reach with link 2 vertical (|tip − (0, 0.5)| > 1): task 1 still exact,
    task 2 error grows only where incompatible (002 §2.5: priority)."""
    c, r = np.array([0.45, 0.55]), 0.7  # reaches |tip − (0, 0.5)| = 1.15 > l1 + l3 = 1
    w = c + np.array([-r, 0.0]) - np.array([0.0, 0.5])
    q1, q13 = kin.ik_planar_2r(float(w[0]), float(w[1]), 0.5, 0.5)
    q0 = np.array([q1, math.pi / 2 - q1, q1 + q13 - math.pi / 2])
    g = LAWS["kinematic_task_priority"].Gains(path="circle", center=tuple(c), radius=r, phase=math.pi, duration=4.0,
                                              kp=(50.0,), damping=0.05, damping_epsilon=0.05)
    law = make_law("kinematic_task_priority", arm3, g)
    qs, _ = run(law, q0, 4.0, dt=DT_SLOW)
    assert np.abs(qs[:, 0] + qs[:, 1] - math.pi / 2).max() < 1e-9
    t = np.arange(qs.shape[0]) * DT_SLOW
    ang = math.pi + 2 * math.pi * np.array([cubic_timing(tt, 4.0)[0] for tt in t])
    xd = c + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    err = np.linalg.norm(tips(arm3, qs) - xd, axis=1)
    far = np.linalg.norm(xd - [0.0, 0.5], axis=1) > 1.0
    assert far.any() and err[far].max() > 0.05  # out of reach: task 2 gives way


def test_sns_law_bounds_and_time_scaling(arm3: RobotModel) -> None:
    """002 §2.6: a line whose pinv solution needs 1.7 rad/s is run within 1 rad/s; the path is completed
    exactly (no geometric deviation) but later than its nominal 2 s."""
    start, goal = (1.2, 0.3), (-0.4, 1.0)
    q0 = kin.ik_planar_3r(*start, 0.0, 0.5, 0.5, 0.5)
    plain = make_law("kinematic_cartesian", arm3, LAWS["kinematic_cartesian"].Gains(
        path="task_line", goal=goal, duration=2.0, kp=(20.0,), inverse="inverse"))
    _, u_plain = run(plain, q0, 2.5, v_clamp=1e9, dt=DT_SLOW)
    assert np.abs(u_plain).max() > 1.5  # the unconstrained solution violates the bound
    g = LAWS["kinematic_sns"].Gains(path="task_line", goal=goal, duration=2.0, kp=(20.0,), velocity_limit=(1.0,))
    law = make_law("kinematic_sns", arm3, g)
    qs, us = run(law, q0, 3.2, dt=DT_SLOW)
    assert np.abs(us).max() <= 1.0 + rd.BOUND_TOL
    x = tips(arm3, qs)
    d = np.array(goal) - np.array(start)
    normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    assert np.abs((x - start) @ normal).max() < LINE_TOL
    assert np.linalg.norm(x[-1] - goal) < 1e-9
    st = law.status()
    assert 2.0 < st["path_done_time"] < 3.0 and st["sns_min_scale"] < 0.9 and st["path_progress"] == 1.0


def test_law_parameter_errors(arm2: RobotModel, arm3: RobotModel) -> None:
    with pytest.raises(ValueError, match="goal"):
        make_law("kinematic_joint", arm2, LAWS["kinematic_joint"].Gains(path="joint_cubic"))
    with pytest.raises(ValueError, match="out of reach"):
        make_law("kinematic_joint", arm2, LAWS["kinematic_joint"].Gains(path="task_line_ik", goal=(2.0, 0.0)))
    with pytest.raises(ValueError, match="q_min"):
        make_law("kinematic_cartesian", arm2, LAWS["kinematic_cartesian"].Gains(q_min=(0.0, 0.0)))
    with pytest.raises(ValueError, match="center"):
        make_law("kinematic_cartesian", arm2, LAWS["kinematic_cartesian"].Gains(path="circle"))
    with pytest.raises(ValueError, match="own path"):
        make_law("kinematic_sns", arm3, LAWS["kinematic_sns"].Gains())
    with pytest.raises(ValueError, match="angle_frame"):
        make_law("kinematic_task_priority", arm3, LAWS["kinematic_task_priority"].Gains(angle_frame="nope"))
