"""rc2_sim.mobile: the kinematic mobile-base simulator core (configs, bicycle, encoders, laser scanner)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control import mobile as mb
from rc2_sim.mobile import LaserScanner, MobileBase, MobileBaseConfig, TwistGate, arc, diffdrive_config
from rc2_sim.physics import Obstacle

GEOM_TOL = 1e-9  # [m] closed-form geometry evaluated in float64
RAY_TOL = 1e-6  # [m] pybullet reports the hit fraction in float32-ish precision along a 10 m ray


def test_diffdrive_config_from_the_robot_files() -> None:
    c = diffdrive_config("diffdrive")
    assert (c.wheel_radius, c.axle_length, c.wheel_speed_limit) == (0.05, 0.3, 20.0)  # diffdrive.yaml / .urdf
    assert c.joint_names == ("right_wheel_joint", "left_wheel_joint")


def test_arc_series_branch_is_continuous_with_the_closed_form() -> None:
    q = np.array([0.2, -0.1, 0.7])
    below, above = arc(q, 0.8, 0.99e-6 / 0.01, 0.01), arc(q, 0.8, 1.01e-6 / 0.01, 0.01)
    np.testing.assert_allclose(below[:2], above[:2], atol=1e-12)  # the two formulas meet at the threshold


def test_encoders_give_the_wheel_rotations() -> None:
    base = MobileBase(MobileBaseConfig())
    base.step(0.3, 0.5, 0.1)
    wr, wl = mb.unicycle_to_wheels(0.3, 0.5, 0.05, 0.3)
    np.testing.assert_allclose(base.wheel_velocity, [wr, wl], atol=1e-12)
    np.testing.assert_allclose(base.wheel_position, [wr * 0.1, wl * 0.1], atol=1e-12)


def test_bicycle_steers_on_the_circle_of_its_steering_angle() -> None:
    ell, v, w = 0.5, 0.6, 0.4
    base = MobileBase(MobileBaseConfig(kind="bicycle", wheelbase=ell, joint_names=("rear", "front", "steer")))
    for _ in range(300):
        base.step(v, w, 0.01)
    phi = math.atan(w * ell / v)
    assert base.phi == pytest.approx(phi, abs=1e-12)
    rho = ell / math.tan(phi)  # = v / w: the commanded curvature (003 Problem 11.5)
    assert rho == pytest.approx(v / w, rel=1e-12)
    assert math.hypot(base.q[0], base.q[1] - rho) == pytest.approx(rho, abs=GEOM_TOL)
    # rear wheel at v / r; the front wheel travels on the larger circle: v / (r cos phi)
    np.testing.assert_allclose(base.wheel_velocity[:2], [v / 0.05, v / (0.05 * math.cos(phi))], rtol=1e-12)
    assert base.wheel_position[2] == pytest.approx(phi, abs=1e-12)
    # steering limit: a sharper turn is clipped to the limit and the turn rate follows
    sharp = MobileBase(MobileBaseConfig(kind="bicycle", wheelbase=ell, steering_limit=0.3,
                                        joint_names=("rear", "front", "steer")))
    sharp.step(v, 5.0, 0.01)
    assert sharp.phi == 0.3 and sharp.omega == pytest.approx(v * math.tan(0.3) / ell, rel=1e-12)


def test_bad_steps_and_configs_refused() -> None:
    base = MobileBase()
    for bad in ((math.nan, 0.0, 0.01), (0.0, math.inf, 0.01), (0.1, 0.1, 0.0)):
        with pytest.raises(ValueError):
            base.step(*bad)
    with pytest.raises(ValueError, match="kind"):
        MobileBaseConfig(kind="omni")
    with pytest.raises(ValueError, match="wheel_radius"):
        MobileBaseConfig(wheel_radius=0.0)


def test_laser_scan_ranges_match_the_geometry() -> None:
    obstacles = [Obstacle("wall", "box", (2.0, 0.0, 0.5), size=(1.0, 2.0, 1.0)),
                 Obstacle("post", "cylinder", (0.0, 3.0, 0.5), radius=0.4, length=1.0),
                 Obstacle("ball", "sphere", (-2.0, -2.0, 0.1), radius=0.3)]
    sc = LaserScanner(obstacles, n_beams=8, range_max=10.0)
    try:
        ranges = sc.scan(np.array([0.0, 0.0, 0.0]))
        # beams at -pi, -3pi/4, ..., 3pi/4; beam 4 (0 rad) hits the box face x = 1.5, beam 6 (pi/2) the cylinder
        assert ranges[4] == pytest.approx(1.5, abs=RAY_TOL)
        assert ranges[6] == pytest.approx(3.0 - 0.4, abs=RAY_TOL)
        assert np.isinf(ranges[[0, 2]]).all()
        assert ranges[1] == pytest.approx(2 * math.sqrt(2) - 0.3, abs=RAY_TOL)  # the sphere, at -3pi/4
        # the robot turned by pi/2: the cylinder is now straight ahead (beam 4)
        assert sc.scan(np.array([0.0, 0.0, math.pi / 2]))[4] == pytest.approx(2.6, abs=RAY_TOL)
        # beam at -pi/4 from (1, 0.2) meets the box face x = 1.5 at distance 0.5 sqrt(2)
        assert sc.scan(np.array([1.0, 0.2, 0.0]))[3] == pytest.approx(0.5 * math.sqrt(2), abs=RAY_TOL)
    finally:
        sc.close()


def test_twist_gate_validates_keeps_last_and_times_out() -> None:
    gate = TwistGate(timeout_s=0.5, max_linear=2.0, max_angular=5.0)
    assert gate.command(0.0) == (0.0, 0.0)  # nothing received yet
    assert gate.offer(0.0, 0.4, -1.0) is None
    for bad in ((math.nan, 0.0), (0.0, math.inf), (3.0, 0.0), (0.0, -6.0)):
        assert gate.offer(0.1, *bad) is not None
    assert gate.n_rejected == 4 and gate.command(0.2) == (0.4, -1.0)  # bad ones never replace the last valid one
    assert gate.command(0.5) == (0.4, -1.0)  # 0.5 s old: still within the timeout
    assert gate.command(0.51) == (0.0, 0.0) and gate.command(0.6) == (0.0, 0.0)
    assert gate.n_timeouts == 1  # one silence, counted once
    assert gate.offer(0.7, 0.1, 0.0) is None and gate.command(0.7) == (0.1, 0.0)


# ------------------------------------------------------------------------------------------ dynamic mode
G = 9.81  # [m/s^2]


def test_dynamic_base_follows_the_unicycle_at_low_acceleration() -> None:
    from rc2_sim.mobile import DynamicMobileBase

    base = DynamicMobileBase("diffdrive")
    try:
        assert np.hypot(*base.q[:2]) < 1e-3  # settled on the ground near its start (the URDF's own sag)
        q_start = base.q.copy()
        for _ in range(200):  # 2 s at 0.2 m/s: wheel accel ~ motor-limited, far below mu g
            base.step(0.2, 0.0, 0.01)
        travelled = base.q[0] - q_start[0]
        encoder = 0.05 * float(np.mean(base.wheel_position))
        # no slip beyond the spin-up: encoder and true distance agree to 1 % (rolling contact in pybullet)
        assert travelled == pytest.approx(encoder, rel=0.01)
        assert travelled == pytest.approx(0.4, rel=0.03)  # commanded 0.4 m minus the spin-up transient
        th0 = base.q[2]
        for _ in range(100):  # turn on the spot at 1 rad/s for 1 s
            base.step(0.0, 1.0, 0.01)
        assert base.q[2] - th0 == pytest.approx(1.0, rel=0.05)  # omega = r (wR - wL) / d up to the transient
        assert np.hypot(*(base.q[:2] - [q_start[0] + travelled, q_start[1]])) < 0.01  # the axle midpoint stays put
    finally:
        base.close()


def test_dynamic_base_slips_when_friction_limits_the_acceleration() -> None:
    """A 1 m/s step from rest: wheels spin up faster than mu g allows the body to follow."""
    from rc2_sim.mobile import DynamicMobileBase

    mu = 0.3
    base = DynamicMobileBase("diffdrive", friction=mu)
    try:
        x0 = base.q[0]
        for _ in range(10):
            base.step(1.0, 0.0, 0.01)
        t = 0.1
        encoder = 0.05 * float(np.mean(base.wheel_position))
        # Newton: the ground can push at most mu m g, so x(t) <= mu g t^2 / 2 (+10 % for the caster's normal
        # load sharing and the contact solver's softness)
        assert base.q[0] - x0 <= 1.1 * 0.5 * mu * G * t ** 2
        assert encoder > 1.5 * (base.q[0] - x0)  # the wheels slipped
    finally:
        base.close()


def test_dynamic_base_saturates_like_the_kinematic_one() -> None:
    from rc2_sim.mobile import DynamicMobileBase

    base = DynamicMobileBase("diffdrive", wheel_speed_limit=5.0)
    try:
        base.step(1.0, 2.0, 0.01)  # wheels (2v +- d w)/2r = 26, 14 rad/s -> scaled by 5/26
        assert base.n_saturated == 1 and base.last_scale == pytest.approx(5.0 / 26.0, rel=1e-12)
        assert base.last_scale == MobileBase(MobileBaseConfig(wheel_speed_limit=5.0)).saturate(1.0, 2.0)[2]
    finally:
        base.close()
