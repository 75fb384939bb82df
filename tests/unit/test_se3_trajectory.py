"""SE(3) straight lines with SLERP orientation, timed by rc2_planning.timing (003 ch. 4; 002 eq. (189)).

Oracles: the angle-axis rotation R(σϑ, r) R0 (003 (2.25)), finite differences of the sampled poses
for the twist and acceleration, forward kinematics of the joint samples on iiwa7.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control import orientation as ori
from rc2_control.model import RobotModel
from rc2_planning.se3 import SE3Line, joint_trajectory_from_se3
from rc2_planning.timing import Cubic, Trapezoidal

EXACT = 1e-12
FD_H = 1e-5  # central differences in time [s]
FD_TOL = 1e-7  # O(h²) ~ 1e-10 times the third derivative, plus round-off 1e-16 / h ~ 1e-11

R0 = ori.rotation_from_axis_angle([0.3, -0.2, 0.9], 0.7)
R1 = ori.rotation_from_axis_angle([-0.5, 0.8, 0.1], 1.9) @ R0
T0 = ori.transform(R0, [0.5, 0.1, 0.6])
T1 = ori.transform(R1, [0.3, -0.2, 0.8])


def _log(R: np.ndarray) -> np.ndarray:
    return ori.rotation_vector(R)


@pytest.mark.parametrize("timing", [None, Trapezoidal.from_duration(0.0, 1.0, 2.0), Cubic(0.0, 1.0, 1.5)])
def test_line_ends_interpolates_by_angle_axis_and_its_twist_is_the_derivative(timing) -> None:  # type: ignore[no-untyped-def]
    line = SE3Line(T0, T1, timing)
    assert np.allclose(line.pose(line.t_start), T0, atol=EXACT) and np.allclose(line.pose(line.t_end), T1, atol=1e-12)
    r, angle = ori.axis_angle(R1 @ R0.T)
    for t in np.linspace(line.t_start + 0.1, line.t_end - 0.1, 7):
        s = float(line.timing(t)[0][0])
        T = line.pose(t)
        assert np.allclose(T[:3, :3], ori.rotation_from_axis_angle(r, s * angle) @ R0, atol=EXACT)
        assert np.allclose(T[:3, 3], T0[:3, 3] + s * (T1[:3, 3] - T0[:3, 3]), atol=EXACT)
        smp = line.evaluate([t - FD_H, t, t + FD_H])
        Tm, Tp = line.pose(t - FD_H), line.pose(t + FD_H)
        v_fd = (Tp[:3, 3] - Tm[:3, 3]) / (2 * FD_H)
        w_fd = _log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * FD_H)
        assert np.allclose(smp.twist[1], np.concatenate([v_fd, w_fd]), atol=FD_TOL)
        a_fd = (smp.twist[2] - smp.twist[0]) / (2 * FD_H)
        assert np.allclose(smp.accel[1], a_fd, atol=1e-5)  # trapezoid: σ̈ jumps; points avoid the switches


def test_pure_rotation_and_multidof_points() -> None:
    T_rot = T0.copy()
    T_rot[:3, :3] = R1
    line = SE3Line(T0, T_rot, duration=1.0)
    pts = line.multidof_points(0.01)
    assert len(pts) == 101 and math.isclose(pts[-1].time_from_start, 1.0)
    assert all(np.allclose(p.translation, T0[:3, 3], atol=EXACT) for p in pts)
    assert np.allclose(ori.matrix_from_quaternion(pts[-1].rotation), R1, atol=EXACT)
    assert np.allclose(pts[0].velocity, 0.0) and np.allclose(pts[-1].velocity, 0.0, atol=EXACT)


def test_bad_inputs_are_refused() -> None:
    with pytest.raises(ValueError, match="rotation"):
        SE3Line(np.diag([1.0, 1.0, -1.0, 1.0]), T1)
    with pytest.raises(ValueError, match="0 to 1"):
        SE3Line(T0, T1, Cubic(0.0, 2.0, 1.0))


def test_joint_trajectory_follows_the_line_on_iiwa7() -> None:
    model = RobotModel.from_robot("iiwa7")
    q0 = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1])
    Ta = model.fk(q0)
    Tb = ori.transform(ori.rotation_from_axis_angle([0, 1, 0], 0.4) @ Ta[:3, :3], Ta[:3, 3] + [0.0, 0.15, -0.1])
    line = SE3Line(Ta, Tb, duration=1.0)
    traj = joint_trajectory_from_se3(model, line, q0, 0.02)
    smp = line.sample(0.02)
    for k in range(traj.t.size):
        T = model.fk(traj.q[k])
        assert np.allclose(T[:3, 3], smp.position[k], atol=1e-9)  # IK tolerance 1e-9
        assert np.allclose(ori.quaternion_from_matrix(T[:3, :3]), smp.quaternion[k], atol=1e-9)
        assert np.allclose(model.jacobian(traj.q[k]) @ traj.qd[k], smp.twist[k], atol=1e-9)
        assert np.all(traj.q[k] >= model.lower_limit) and np.all(traj.q[k] <= model.upper_limit)
    assert np.max(np.abs(np.diff(traj.q, axis=0))) < 0.1  # warm start: no branch jumps between samples


def test_scara_pick_and_place_segments_are_followed_in_joint_space() -> None:
    """SCARA pick and place: above the pick point, down, up, across (turning the tool 90°), down.

    Every pose keeps the tool's z axis vertical (what a SCARA can do); the joint samples from the
    joint-limited IK reproduce each straight segment (position and yaw) and rest at every via pose.
    """
    from rc2_planning.se3 import SE3Segments

    scara = RobotModel.from_robot("scara")
    q0 = np.array([0.4, 0.8, 0.25, 0.0])  # d3 = 0.25 m of a 0.4 m stroke: room to go 0.15 m down
    T_start = scara.fk(q0)
    R0 = T_start[:3, :3]
    Rz90 = ori.rot_z3(math.pi / 2)

    def at(p: list[float], R: np.ndarray = R0) -> np.ndarray:
        return ori.transform(R, p)

    pick, place = T_start[:3, 3] + [0.1, -0.2, 0.0], T_start[:3, 3] + [-0.3, 0.3, 0.0]
    down = [0.0, 0.0, -0.15]
    poses = [T_start, at(list(pick)), at(list(pick + down)), at(list(pick)), at(list(place), Rz90 @ R0),
             at(list(place + down), Rz90 @ R0)]
    path = SE3Segments(poses, [1.0, 0.5, 0.5, 1.5, 0.5])
    assert math.isclose(path.t_end, 4.0)
    traj = joint_trajectory_from_se3(scara, path, q0, 0.05)
    smp = path.sample(0.05)
    for k in range(traj.t.size):
        T = scara.fk(traj.q[k])
        assert np.allclose(T[:3, 3], smp.position[k], atol=1e-9)
        assert ori.axis_angle(ori.matrix_from_quaternion(smp.quaternion[k]) @ T[:3, :3].T)[1] < 1e-9
        assert np.all(traj.q[k] >= scara.lower_limit) and np.all(traj.q[k] <= scara.upper_limit)
    for t_via in (1.0, 1.5, 2.0, 3.5):  # rest at every via pose
        k = int(np.argmin(np.abs(traj.t - t_via)))
        assert np.abs(traj.qd[k]).max() < 1e-9
    assert np.allclose(scara.fk(traj.q[-1]), poses[-1], atol=1e-9)
