"""Cartesian paths with timing laws (rc2_planning.cartesian): 003 Problems 4.7-4.8 and IK to joints."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_planning.cartesian import (
    CartesianTrajectory,
    CircularPath,
    LinearPath,
    joint_trajectory_from_cartesian,
    quaternion_from_matrix,
    rotation_about,
    solve_position_ik,
)
from rc2_planning.timing import Quintic, Trapezoidal

EXACT = 1e-9  # closed-form geometry on O(1) numbers: round-off only
FD_STEP = 1e-6  # [s]
FD_TOL = 1e-5  # central differences of O(10) signals with h = 1e-6 (see test_timing)
IK_TOL = 1e-9  # [m] IK tolerance asked for
JOINT_VEL_TOL = 1e-6  # J qd vs the Cartesian velocity: pinv of a well-conditioned 3x2 block, round-off


def _fd(traj: CartesianTrajectory, t: float) -> tuple[np.ndarray, np.ndarray]:
    a, b = traj.evaluate([t - FD_STEP]), traj.evaluate([t + FD_STEP])
    return (b.position[0] - a.position[0]) / (2 * FD_STEP), (b.twist[0] - a.twist[0]) / (2 * FD_STEP)


def test_003_problem_4_8_half_circle() -> None:
    """003 Problem 4.8: p(s) = [0, 0.5 cos 2s, 1 - 0.5 sin 2s], half circle, tf = 2, trapezoidal sd_c = 1."""
    path = CircularPath(center=[0.0, 0.0, 1.0], axis=[-1.0, 0.0, 0.0], start=[0.0, 0.5, 1.0], angle=math.pi)
    assert path.length == pytest.approx(math.pi / 2)  # s_f = pi/2 in 003
    timing = Trapezoidal.from_duration_and_velocity(0.0, path.length, 2.0, vmax=1.0)
    traj = CartesianTrajectory(path, timing)
    ts = np.linspace(0.0, 2.0, 21)
    out = traj.evaluate(ts)
    s = timing.evaluate(ts)[0][:, 0]
    expected = np.column_stack((np.zeros_like(s), 0.5 * np.cos(2 * s), 1.0 - 0.5 * np.sin(2 * s)))
    np.testing.assert_allclose(out.position, expected, atol=EXACT)
    np.testing.assert_allclose(out.position[-1], [0.0, -0.5, 1.0], atol=EXACT)  # half circle done
    assert np.max(np.linalg.norm(out.twist[:, :3], axis=1)) == pytest.approx(1.0, abs=EXACT)  # sd_c = 1
    for t in (0.2, 1.0, 1.8):  # velocity and acceleration consistent with the positions
        v_fd, a_fd = _fd(traj, t)
        out1 = traj.evaluate([t])
        np.testing.assert_allclose(v_fd, out1.twist[0, :3], atol=FD_TOL)
        np.testing.assert_allclose(a_fd[:3], out1.accel[0, :3], atol=10 * FD_TOL)
    # in the coast the acceleration is purely centripetal: sd^2 / rho towards the centre
    mid = traj.evaluate([1.0])
    radial = np.array([0.0, 0.0, 1.0]) - mid.position[0]
    np.testing.assert_allclose(mid.accel[0, :3], radial / np.linalg.norm(radial) * 1.0 / 0.5, atol=EXACT)


def test_circle_through_three_points() -> None:
    a, b, c = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]
    path = CircularPath.through(a, b, c)
    np.testing.assert_allclose(path.center, 0.0, atol=EXACT)
    assert path.radius == pytest.approx(1.0) and path.length == pytest.approx(math.pi)
    np.testing.assert_allclose(path.position(np.array([math.pi / 2]))[0], b, atol=EXACT)
    with pytest.raises(ValueError, match="collinear"):
        CircularPath.through([0, 0, 0], [1, 0, 0], [2, 0, 0])
    with pytest.raises(ValueError, match="orthogonal"):
        CircularPath([0, 0, 0], [0, 0, 1], [1, 0, 1], 1.0)


def test_straight_line_with_orientation() -> None:
    p0, p1 = np.array([0.5, 0.0, 0.2]), np.array([1.1, 0.0, 1.0])
    path = LinearPath(p0, p1)
    assert path.length == pytest.approx(1.0)
    R0 = np.eye(3)
    R1 = rotation_about(np.array([0.0, 1.0, 0.0]), 0.8)
    traj = CartesianTrajectory(path, Quintic(0.0, path.length, 2.0), R0, R1)
    out = traj.sample(0.01)
    np.testing.assert_allclose(out.position[0], p0, atol=EXACT)
    np.testing.assert_allclose(out.position[-1], p1, atol=EXACT)
    # every point on the segment (collinear with p0 -> p1)
    d = out.position - p0
    assert np.max(np.linalg.norm(np.cross(d, p1 - p0), axis=1)) < EXACT
    np.testing.assert_allclose(out.quaternion[-1], quaternion_from_matrix(R1), atol=EXACT)
    np.testing.assert_allclose(out.twist[[0, -1]], 0.0, atol=EXACT)  # rest to rest
    # angular velocity about y with the normalised timing: theta_dot = 0.8 * s_dot / L
    mid = traj.evaluate([1.0])
    sd = Quintic(0.0, 1.0, 2.0)(1.0)[1][0]
    np.testing.assert_allclose(mid.twist[0, 3:], [0.0, 0.8 * sd, 0.0], atol=EXACT)


def test_timing_must_cover_the_path() -> None:
    path = LinearPath([0, 0, 0], [1, 0, 0])
    with pytest.raises(ValueError, match="path length"):
        CartesianTrajectory(path, Quintic(0.0, 2.0, 1.0))
    with pytest.raises(ValueError, match="distinct"):
        LinearPath([0, 0, 0], [0, 0, 0])


def test_position_ik_and_joint_trajectory_on_planar_2r() -> None:
    """Straight line of the 2R arm tip in the x-z plane (001: task-space trajectories), back to joints."""
    arm = RobotModel.from_robot("planar_2r")
    q_init = np.array([0.3, 0.9])
    p0 = arm.fk(q_init)[:3, 3]
    p1 = p0 + np.array([0.3, 0.0, -0.4])
    traj = CartesianTrajectory(LinearPath(p0, p1), Quintic(0.0, 0.5, 1.0))
    joint = joint_trajectory_from_cartesian(arm, traj, q_init, dt=0.05, tol=IK_TOL)
    cart = traj.evaluate(joint.t)
    for j in range(joint.t.size):
        np.testing.assert_allclose(arm.fk(joint.q[j])[:3, 3], cart.position[j], atol=10 * IK_TOL)
        np.testing.assert_allclose(arm.jacobian(joint.q[j])[:3] @ joint.qd[j], cart.twist[j, :3], atol=JOINT_VEL_TOL)
        acc = arm.jacobian(joint.q[j])[:3] @ joint.qdd[j] + arm.jacobian_dot_qd(joint.q[j], joint.qd[j])[:3]
        np.testing.assert_allclose(acc, cart.accel[j, :3], atol=JOINT_VEL_TOL)
    with pytest.raises(ValueError, match="unreachable"):
        solve_position_ik(arm, [2.0, 0.0, 0.0], q_init)  # beyond the reach 1.6 m
    with pytest.raises(ValueError, match="unreachable"):
        solve_position_ik(arm, [1.0, 0.3, 0.0], q_init)  # off the arm's x-z plane
