"""Compliant environment and force/torque sensor of the simulator core (rc2_sim.contact, rc2_sim.physics).

Oracles: the contact law f = (K_e δ + D_e δ̇) n written out here from Pinocchio's kinematics,
Pinocchio's forward dynamics with Jᵀ f added (the contact acts through pybullet's external forces
exactly as a known wrench), and a wrench transformation written out here with scipy-free numpy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.contact import (
    ContactParams,
    ContactPoint,
    Environment,
    ForceTorqueSensor,
    FtSensorParams,
    Surface,
    SurfaceParams,
    build_environment,
    build_ft_sensor,
    contact_summary,
    explicit_force,
)
from rc2_sim.physics import Simulation

URDF = load_robot_spec("planar_2r").urdf_path
Q0 = np.array([0.3, -0.6])  # tip at about (1.529, 0, 0.118)
K_E = 5000.0  # environment stiffness [N/m] (003 Example 9.2 order of magnitude)
D_E = 20.0  # environment damping [N s/m]
# pybullet keeps the URDF link offsets in single precision: its tip differs from Pinocchio's by up to
# ~4e-8 m (measured), which is K_E * 4e-8 = 2e-4 N of contact force; 1e-3 N bounds it.
GEOMETRY_FORCE_TOL = 1e-3
# identities computed from the same pybullet poses: round-off only
IDENTITY_TOL = 1e-9


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


def _wall(p_tip: np.ndarray, depth: float, pitch: float = -math.pi / 2 + 0.3) -> Surface:
    """A plane rotated about world y with its outward normal towards the base, ``depth`` into the tip."""
    s = Surface("wall", "plane", position=(0.0, 0.0, 0.0), rpy=(0.0, pitch, 0.0), stiffness=K_E, damping=D_E)
    n = s.rotation[:, 2]
    c = p_tip + depth * n  # the tip is depth below the surface
    return Surface("wall", "plane", position=tuple(c), rpy=(0.0, pitch, 0.0), stiffness=K_E, damping=D_E)


def test_plane_force_is_stiffness_times_penetration_plus_damping(model) -> None:
    qd0 = np.array([0.2, -0.4])
    p = model.fk(Q0)[:3, 3]
    v = (model.jacobian(Q0)[:3] @ qd0)
    wall = _wall(p, 0.01)
    n = wall.rotation[:, 2]
    with Simulation(URDF, initial_position=Q0, initial_velocity=qd0, environment=Environment((wall,))) as sim:
        (c,) = sim.current_contacts()
    delta = 0.01
    rate = -float(n @ v)
    expected = (K_E * delta + D_E * rate) * n
    assert c.surface == "wall" and c.link == "tip"
    assert abs(c.penetration - delta) < 1e-7  # single-precision link offsets, see GEOMETRY_FORCE_TOL
    assert abs(c.rate - rate) < 1e-6
    np.testing.assert_allclose(c.force, expected, atol=GEOMETRY_FORCE_TOL)


def test_contact_force_enters_the_dynamics_as_jacobian_transpose(model) -> None:
    """One step in contact: qd_1 = dt FD(q0, 0, u + J_cᵀ f) with f the reported contact force."""
    p = model.fk(Q0)[:3, 3]
    u = model.gravity(Q0) + np.array([1.0, -0.5])
    with Simulation(URDF, initial_position=Q0, environment=Environment((_wall(p, 0.01),))) as sim:
        (c,) = sim.current_contacts()
        res = sim.step(u)
        qd1 = sim.qd.copy()
        np.testing.assert_allclose(res.wrench.force, c.force, atol=IDENTITY_TOL)
    qdd = model.forward_dynamics(Q0, np.zeros(2), u + model.jacobian(Q0)[:3].T @ c.force)
    # the Jacobian of pybullet's single-precision geometry differs by ~1e-8 relative: 50 N * 1e-8 in torque,
    # ~1e-6 rad/s^2 in qdd, 1e-9 rad/s after one 1 ms step; 1e-8 bounds it
    np.testing.assert_allclose(qd1, 1e-3 * qdd, atol=1e-8)


def test_surface_pushes_but_never_pulls() -> None:
    s = Surface("floor", "plane", position=(0.0, 0.0, 0.0), stiffness=K_E, damping=1000.0)
    # inside by 1 mm but leaving at 1 m/s: K δ + D δ̇ = 5 - 1000 < 0 -> no force
    res = explicit_force(s, np.array([0.0, 0.0, -1e-3]), np.array([0.0, 0.0, 1.0]))
    assert res is not None and np.all(res[0] == 0.0)
    assert explicit_force(s, np.array([0.0, 0.0, 1e-3]), np.zeros(3)) is None


def test_box_and_sphere_normals_and_penetrations() -> None:
    box = Surface("box", "box", position=(1.0, 0.0, 0.0), rpy=(0.0, 0.0, math.pi / 2), size=(0.2, 0.4, 0.1))
    # box rotated by 90 deg about z: its local x (0.2 long) is world y; a point 0.01 below the top face
    delta, n = box.penetration(np.array([1.0, 0.0, 0.04]))
    assert abs(delta - 0.01) < 1e-12
    np.testing.assert_allclose(n, [0.0, 0.0, 1.0], atol=1e-12)
    delta, n = box.penetration(np.array([1.0, 0.095, 0.0]))  # 0.005 inside the face at world y = +0.1
    assert abs(delta - 0.005) < 1e-12
    np.testing.assert_allclose(n, [0.0, 1.0, 0.0], atol=1e-12)
    assert box.penetration(np.array([2.0, 0.0, 0.0]))[0] < 0
    sph = Surface("ball", "sphere", position=(0.0, 0.0, 1.0), radius=0.5)
    delta, n = sph.penetration(np.array([0.0, 0.3, 1.4]))
    assert abs(delta - 0.0) < 1e-12
    delta, n = sph.penetration(np.array([0.0, 0.0, 1.4]))
    assert abs(delta - 0.1) < 1e-12
    np.testing.assert_allclose(n, [0.0, 0.0, 1.0])


def test_friction_opposes_the_tangential_velocity() -> None:
    s = Surface("floor", "plane", stiffness=K_E, friction=0.5)
    res = explicit_force(s, np.array([0.0, 0.0, -0.01]), np.array([1.0, 0.0, 0.0]))
    assert res is not None
    f = res[0]
    assert abs(f[2] - 50.0) < 1e-9
    # smoothed Coulomb: mu f_n v_t / sqrt(v_t^2 + v_s^2), v_s = 1e-3 m/s -> within 1e-6 relative of mu f_n
    assert abs(f[0] + 0.5 * 50.0) < 25.0 * 1e-6


def _pose(xyz, rpy) -> np.ndarray:
    """URDF rpy pose written out here (R = Rz Ry Rx)."""
    r, p, y = rpy
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry @ Rx
    T[:3, 3] = xyz
    return T


def test_ft_sensor_equals_the_ground_truth_contact_wrench(model) -> None:
    """Noiseless sensor on link2 with an offset frame: f_s = Rᵀ f, m_s = Rᵀ (p_c - o_s) x f, to 1e-9."""
    p = model.fk(Q0)[:3, 3]
    xyz, rpy = (0.2, 0.01, -0.02), (0.3, -0.2, 0.5)
    sensor = ForceTorqueSensor("link2", xyz=xyz, rpy=rpy)
    with Simulation(URDF, initial_position=Q0, environment=Environment((_wall(p, 0.008),)), ft_sensor=sensor) as sim:
        for _ in range(5):
            (c,) = sim.current_contacts()
            T = sim.link_pose("link2") @ _pose(xyz, rpy)
            R, o = T[:3, :3], T[:3, 3]
            expected = np.concatenate([R.T @ c.force, R.T @ np.cross(c.point - o, c.force)])
            w = sim.ft_wrench(noisy=False)
            assert np.linalg.norm(c.force) > 10.0  # really in contact
            np.testing.assert_allclose(w, expected, atol=IDENTITY_TOL)
            sim.step(model.gravity(sim.q))


def test_ft_sensor_sees_only_the_links_beyond_it(model) -> None:
    """A contact on link1 is not in the reading of a sensor on link2; both are in one on link1."""
    q = np.array([0.0, 0.5])
    ball = Surface("ball", "sphere", position=(0.5, 0.0, 0.0), radius=0.05, stiffness=K_E)  # around link1's middle
    pts = (ContactPoint("link1", (0.5, 0.0, 0.0)), ContactPoint("tip"))
    p_tip = model.fk(q)[:3, 3]
    # a ceiling (outward normal -z) 1 cm below the tip: solid above it, link1's point below is free
    ceiling = Surface("ceiling", "plane", position=(0.0, 0.0, p_tip[2] - 0.01), rpy=(math.pi, 0.0, 0.0), stiffness=K_E)
    env = Environment((ball, ceiling), pts)
    for link, n_seen in (("link2", 1), ("link1", 2)):
        with Simulation(URDF, initial_position=q, environment=env, ft_sensor=ForceTorqueSensor(link)) as sim:
            contacts = sim.current_contacts()
            assert sorted(c.link for c in contacts) == ["link1", "tip"]
            seen = [c for c in contacts if link == "link1" or c.link == "tip"]
            assert len(seen) == n_seen
            R = sim.link_pose(link)[:3, :3]
            total = sum(c.force for c in seen)
            np.testing.assert_allclose(sim.ft_wrench(noisy=False)[:3], R.T @ total, atol=IDENTITY_TOL)


def test_ft_sensor_bias_and_noise() -> None:
    bias = (1.0, -2.0, 3.0, 0.1, -0.2, 0.3)
    sensor = ForceTorqueSensor("tip", bias=bias, noise_force=0.5, noise_torque=0.05, seed=3)
    with Simulation(URDF, initial_position=Q0, ft_sensor=sensor) as sim:  # free space: true wrench 0
        W = np.array([sim.ft_wrench() for _ in range(4000)])
    # 4000 samples: the mean is within 4 standard errors (0.5 / sqrt(4000) * 4 = 0.032 N) of the bias,
    # the sample standard deviation within 5 % of the configured one
    sigma = np.array([0.5] * 3 + [0.05] * 3)
    assert np.all(np.abs(W.mean(axis=0) - np.array(bias)) < 4 * sigma / math.sqrt(4000))
    np.testing.assert_allclose(W.std(axis=0), [0.5] * 3 + [0.05] * 3, rtol=0.05)


def test_no_environment_no_contact_and_bad_configurations_are_refused() -> None:
    with Simulation(URDF, initial_position=Q0, environment=Environment(())) as sim:
        assert sim.current_contacts() == []
    with pytest.raises(ValueError, match="shape"):
        Surface("x", "cone")
    with pytest.raises(ValueError, match="stiffness"):
        Surface("x", "plane", stiffness=-1.0)
    with pytest.raises(ValueError, match="contact model"):
        Environment((), model="magic")
    with pytest.raises(ValueError, match="bias"):
        ForceTorqueSensor("tip", bias=(1.0,))
    with pytest.raises(ValueError, match="unknown link"):
        Simulation(URDF, environment=Environment((Surface("f", "plane"),), (ContactPoint("nope"),)))


def test_pybullet_contact_model_balances_the_push_with_about_its_stiffness(model) -> None:
    """pybullet's own contact (contactStiffness/contactDamping) on a wall, under a 30 N push at the tip.

    pybullet touches link2's collision box at its corners (not at the tip point) with a spring per
    contact point, so the closed forms are: static equilibrium of the joint torques,
    Σ J_ciᵀ f_i = -Jᵀ f_push (the push is gravity-compensated, a spring holds the height), and each
    point's f_i / δ_i of the order of K_E (its solver's error reduction makes it differ: measured 0.8-0.9 K_E).
    """
    p = model.fk(Q0)[:3, 3]
    # a wall (outward normal -x) 2 cm short of the tip: only the end of link2 can reach it
    wall = Surface("wall", "plane", position=(p[0] - 0.02, 0.0, 0.0), rpy=(0.0, -math.pi / 2, 0.0), stiffness=K_E,
                   damping=200.0)
    env = Environment((wall,), model="pybullet")

    def push(q: np.ndarray) -> np.ndarray:  # 30 N into the wall, a 500 N/m spring holding the height
        return np.array([30.0, 0.0, 500.0 * (p[2] - model.fk(q)[2, 3])])

    with Simulation(URDF, initial_position=Q0, environment=env, ft_sensor=ForceTorqueSensor("link2")) as sim:
        for _ in range(3000):  # the arm's slow rotation about the contact has settled by 3 s (measured)
            J = model.jacobian(sim.q)[:3]
            sim.step(model.gravity(sim.q) + J.T @ push(sim.q) - 5.0 * sim.qd)
        contacts = sim.current_contacts()
        assert contacts, "the arm must have reached the wall"
        q = sim.q
        assert np.linalg.norm(sim.qd) < 1e-3  # at rest
        R = sim.link_pose("link2")[:3, :3]  # the sensor on link2 sees pybullet's contacts too
        np.testing.assert_allclose(sim.ft_wrench(noisy=False)[:3], R.T @ sum(c.force for c in contacts),
                                   atol=IDENTITY_TOL)
    J2 = model.jacobian(q, "link2")
    o2 = model.fk(q, "link2")[:3, 3]
    tau_c = np.zeros(2)
    for c in contacts:
        Jc = J2[:3] - np.cross(c.point - o2, J2[3:].T).T  # v_p = v_o + ω x (p - o)
        tau_c += Jc.T @ c.force
        assert 0.5 * K_E < np.linalg.norm(c.force) / c.penetration < 1.5 * K_E
    # residual motion at rest (|qd| < 1e-3 rad/s through the 2 N m s/rad damping) and pybullet's
    # single-precision geometry: 0.05 N m
    np.testing.assert_allclose(tau_c, -model.jacobian(q)[:3].T @ push(q), atol=0.05)


def test_node_parameters_build_the_environment_and_the_sensor() -> None:
    """The sim node's contact.* / contact.surface.<name>.* / ft_sensor.* groups build the same objects."""
    cp = ContactParams(surfaces=("wall",), links=("tip", "link2"), offsets=(0.0, 0.0, 0.0, 0.3, 0.0, 0.0))
    sp = SurfaceParams(position=(1.5, 0.0, 0.0), rpy=(0.0, -math.pi / 2, 0.0), stiffness=3000.0, damping=5.0)
    env = build_environment(cp, {"wall": sp})
    assert env is not None and env.model == "explicit"
    assert env.surfaces[0] == Surface("wall", "plane", (1.5, 0.0, 0.0), (0.0, -math.pi / 2, 0.0), stiffness=3000.0,
                                      damping=5.0)
    assert env.points == (ContactPoint("tip"), ContactPoint("link2", (0.3, 0.0, 0.0)))
    assert build_environment(ContactParams(), {}) is None
    only = build_environment(ContactParams(surfaces=("wall",)), {"wall": sp}, default_link="tool")
    assert only is not None and only.points == (ContactPoint("tool"),)
    with pytest.raises(ValueError, match=r"contact\.surface\.nope"):
        build_environment(ContactParams(surfaces=("nope",)), {})
    with pytest.raises(ValueError, match="3 values per contact link"):
        build_environment(ContactParams(surfaces=("wall",), links=("tip",), offsets=(1.0,)), {"wall": sp})
    assert build_ft_sensor(FtSensorParams()) is None
    assert build_ft_sensor(FtSensorParams(link="tip", noise_force=0.1)) == ForceTorqueSensor("tip", noise_force=0.1)


def test_contact_summary_is_the_total_force_at_the_strongest_point(model) -> None:
    p = model.fk(Q0)[:3, 3]
    with Simulation(URDF, initial_position=Q0, environment=Environment((_wall(p, 0.01),))) as sim:
        contacts = sim.current_contacts()
    surface, force, moment, point = contact_summary(contacts)
    assert surface == "wall"
    np.testing.assert_allclose(force, contacts[0].force, atol=IDENTITY_TOL)
    np.testing.assert_allclose(moment, 0.0, atol=IDENTITY_TOL)
    np.testing.assert_allclose(point, contacts[0].point, atol=IDENTITY_TOL)
    assert contact_summary([])[0] == ""
