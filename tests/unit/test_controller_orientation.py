"""The orientation part of a MultiDOFJointTrajectory as the controller node samples it (SLERP, ω linear)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import Transform, Twist
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from rc2_control import orientation as ori
from rc2_control.nodes.controller_node import orientation_trajectory_from_msg, setpoint_rotation
from rc2_control.trajectory import TrajectoryError
from rc2_planning.se3 import SE3Line


def _msg(points) -> MultiDOFJointTrajectory:  # type: ignore[no-untyped-def]
    msg = MultiDOFJointTrajectory()
    for pt in points:
        tr, vel, acc = Transform(), Twist(), Twist()
        tr.translation.x, tr.translation.y, tr.translation.z = (float(v) for v in pt.translation)
        tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w = (float(v) for v in pt.rotation)
        vel.angular.x, vel.angular.y, vel.angular.z = (float(v) for v in pt.velocity[3:])
        acc.angular.x, acc.angular.y, acc.angular.z = (float(v) for v in pt.acceleration[3:])
        p = MultiDOFJointTrajectoryPoint(transforms=[tr], velocities=[vel], accelerations=[acc])
        p.time_from_start.sec = int(pt.time_from_start)
        p.time_from_start.nanosec = round((pt.time_from_start % 1.0) * 1e9)
        msg.points.append(p)
    return msg


def test_orientation_of_an_se3_line_is_reproduced_between_its_points() -> None:
    """Samples every 0.05 s of a 1 s turn of 2 rad; between them SLERP + linear ω (errors O(dt²))."""
    T0 = ori.transform(np.eye(3), [0.5, 0.0, 0.5])
    T1 = ori.transform(ori.rotation_from_axis_angle([1.0, 2.0, 0.5], 2.0), [0.5, 0.2, 0.5])
    line = SE3Line(T0, T1, duration=1.0)
    traj = orientation_trajectory_from_msg(_msg(line.multidof_points(0.05)), 3.0, np.eye(3), np.zeros(3))
    for t in [*np.linspace(0.0, line.t_end, 37), 0.35, 0.7]:
        R, w, _ = traj.sample(3.0 + t)
        exact = line.evaluate([t])
        R_exact = ori.matrix_from_quaternion(exact.quaternion[0])
        # SLERP between samples of one fixed-axis turn is linear in the angle where the line follows σ(t):
        # error <= ϑ max|σ̈| dt² / 8 = 2 rad · 5.78 s⁻² · (0.05 s)² / 8 = 3.6e-3 rad (quintic: max|σ̈| = 10/√3)
        assert ori.axis_angle(R_exact @ R.T)[1] < 4e-3
        if abs(t / 0.05 - round(t / 0.05)) < 1e-9:  # at a sample: the sample itself
            assert ori.axis_angle(R_exact @ R.T)[1] < 1e-9
        # ω linear between samples: error <= max|ω̈| dt² / 8 = (60 · 2 rad/s³)(0.05 s)² / 8 = 0.0375 rad/s
        # (quintic of duration 1 s: max |third derivative of σ| = 60)
        assert np.linalg.norm(w - exact.twist[0, 3:]) < 0.04
    R_end, w_end, wd_end = traj.sample(100.0)  # after the end: the last orientation at rest
    assert ori.axis_angle(T1[:3, :3] @ R_end.T)[1] < 1e-9 and not w_end.any() and not wd_end.any()


def test_bad_orientations_are_refused() -> None:
    line = SE3Line(np.eye(4), ori.transform(np.eye(3), [0.1, 0.0, 0.0]))
    msg = _msg(line.multidof_points(0.5))
    msg.points[1].transforms[0].rotation.w = math.nan
    with pytest.raises(TrajectoryError, match="unit quaternion"):
        orientation_trajectory_from_msg(msg, 0.0, np.eye(3), np.zeros(3))
    with pytest.raises(ValueError, match=r"setpoint\.orientation"):
        setpoint_rotation((0.0, 0.0, 0.0, 0.0))
    assert setpoint_rotation(()) is None
    np.testing.assert_allclose(setpoint_rotation((0.0, 0.0, 1.0, 0.0)), ori.rot_z3(math.pi), atol=1e-12)
