"""Interaction control through ``rc2 launch``: compliant contact and F/T sensing in the sim node, the force
laws in the controller node (003 Problem 9.10, scenario ``planar_2r_hybrid_force_velocity``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.integration

THETA = -math.pi / 4  # the plane's pitch (rpy [0, -pi/4, 0]): contact frame axes in the world x-z plane
N_C = np.array([math.sin(THETA), 0.0, math.cos(THETA)])  # outward normal (local +z)
X_C = np.array([math.cos(THETA), 0.0, -math.sin(THETA)])  # direction of the desired motion (local +x)
FORCE_TOL = 0.01  # issue 14: -50 N within 1 % at steady state
VEL_TOL = 2e-3  # [m/s] issue 14: velocity error along the surface after the transient
STEADY_S = 1.5  # force loop: omega_n = 10 rad/s, zeta = 0.8 -> settled well before (bench: 1 % at 0.63 s)


def test_hybrid_force_velocity_holds_50_newtons_while_sliding(run_scenario) -> None:
    res = run_scenario("planar_2r_hybrid_force_velocity")
    assert res.returncode == 0, res.stdout
    contact = [m for _t, m in res.bag.messages("/ground_truth/contact")]
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in contact])
    f = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for m in contact])
    steady = t >= STEADY_S
    f_n = f[steady] @ N_C  # the environment pushes the tip back along the normal: +50 N on the robot
    assert np.all(np.abs(f_n - 50.0) <= FORCE_TOL * 50.0), (f_n.min(), f_n.max())
    poses = [m for _t, m in res.bag.messages("/controller/ee_pose")]
    tp = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in poses])
    x = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in poses])
    v = np.diff(x, axis=0) / np.diff(tp)[:, None]
    v_t = v[tp[1:] >= STEADY_S] @ X_C
    assert np.all(np.abs(v_t - 0.1) < VEL_TOL), (v_t.min(), v_t.max())
    # the F/T sensor reports with every state, stamped like it
    n_ft = len(res.bag.raw_messages("/ft_sensor/wrench"))
    assert n_ft == len(res.bag.joint_states().t)
