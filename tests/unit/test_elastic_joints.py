"""Motor inertias, gear ratios and elastic joints (rc2_control.elastic, 002 §5.8.2-5.8.3, eq. (49)) and the
motor-side PD + gravity compensation regulator, against closed forms and the rigid model.
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.elastic import (
    ElasticJointRobot,
    ElasticPdGravity,
    reflected_motor_inertia,
    regulation_margin,
)
from rc2_control.model import RobotModel

I_PENDULUM = 10.0 * 1.0**2 + 3.3333333333333335  # [kg m²] about the joint: m d² + I_c (pendulum.urdf)


def test_reflected_motor_inertia_is_gear_ratio_squared_times_rotor_inertia() -> None:
    assert np.allclose(reflected_motor_inertia([1e-4, 2e-4], [100.0, 50.0]), [1.0, 0.5])
    with pytest.raises(ValueError):
        reflected_motor_inertia([1e-4], [0.0])


def _zero_crossings(x: np.ndarray) -> np.ndarray:
    s = np.signbit(x)
    return np.nonzero(s[1:] != s[:-1])[0]


def test_free_link_motor_oscillation_has_the_two_mass_spring_period_and_keeps_momentum() -> None:
    """No gravity, no torque: the deflection θ − q oscillates at ω = sqrt(K (I + B)/(I B)) and the total
    momentum I q̇ + B θ̇ is an invariant (the semi-implicit Euler step keeps linear invariants exactly)."""
    model = RobotModel.from_robot("pendulum").with_gravity((0.0, 0.0, 0.0))
    robot = ElasticJointRobot(model, stiffness=(500.0,), motor_inertia=(2.0,))
    assert np.isclose(model.inertia(np.zeros(1))[0, 0], I_PENDULUM)
    omega = np.sqrt(500.0 * (I_PENDULUM + 2.0) / (I_PENDULUM * 2.0))
    assert robot.oscillation_frequency(np.zeros(1))[0] == pytest.approx(omega)
    dt, steps = 1e-4, 20000  # about 5 periods of 0.39 s; ω dt = 1.6e-3
    state = (np.zeros(1), np.zeros(1), np.array([0.01]), np.array([0.3]))
    p0 = I_PENDULUM * state[1][0] + 2.0 * state[3][0]
    defl = np.zeros(steps)
    for k in range(steps):
        state = robot.step(state, np.zeros(1), dt)
        defl[k] = state[2][0] - state[0][0]
        assert I_PENDULUM * state[1][0] + 2.0 * state[3][0] == pytest.approx(p0, abs=1e-12)
    zc = _zero_crossings(defl)
    period = 2 * np.mean(np.diff(zc)) * dt
    # symplectic Euler shifts the frequency by O((ω dt)²) ~ 1e-6; the crossing grid adds dt / period ~ 3e-4
    assert period == pytest.approx(2 * np.pi / omega, rel=1e-3)


def test_stiff_joints_tend_to_the_rigid_model_with_motor_inertia() -> None:
    """K → ∞: the elastic arm follows (M + B_m) q̈ + n = τ (002 eq. (49)): the largest gap over 0.3 s of a
    0.7 rad motion shrinks with K (measured 9.3e-3, 2.3e-3, 2.2e-5 rad for K = 2e2, 2e3, 2e4)."""
    model = RobotModel.from_robot("planar_2r")
    B = reflected_motor_inertia([5e-5, 5e-5], [100.0, 60.0])  # 0.5, 0.18 kg m²
    tau = np.array([30.0, 8.0])
    dt, steps = 1e-4, 3000
    gaps = []
    for K in (2e2, 2e3, 2e4):
        robot = ElasticJointRobot(model, stiffness=(K,), motor_inertia=B)
        q0 = np.array([0.2, 0.4])
        th0 = robot.equilibrium_motor_position(q0)
        state = (q0, np.zeros(2), th0, np.zeros(2))
        q_r, qd_r = q0.copy(), np.zeros(2)
        for _ in range(steps):
            state = robot.step(state, tau, dt)
            qdd_r = np.linalg.solve(robot.rigid_inertia(q_r), tau - model.nle(q_r, qd_r))
            qd_r = qd_r + dt * qdd_r
            q_r = q_r + dt * qd_r
        assert np.ptp(q_r) > 0.1  # it moved
        gaps.append(float(np.abs(state[0] - q_r).max()))
    assert gaps[0] > gaps[1] > gaps[2], gaps
    assert gaps[2] < 1e-4  # [rad]: against 0.7 rad of motion


def _regulate(robot: ElasticJointRobot, law: ElasticPdGravity, q0: np.ndarray, seconds: float,
              dt: float = 5e-4) -> tuple[np.ndarray, np.ndarray]:
    state = (q0, np.zeros(2), robot.equilibrium_motor_position(q0), np.zeros(2))
    Q = np.zeros((round(seconds / dt), 2))
    for k in range(Q.shape[0]):
        state = robot.step(state, law.torque(state[2], state[3]), dt)
        Q[k] = state[0]
    return Q, state[2]


KP, KD = (200.0, 200.0), (30.0, 15.0)
STIFF = (400.0, 400.0)
B_M = (0.5, 0.2)
Q_D = np.array([0.8, -0.5])


def test_motor_side_pd_with_gravity_compensation_regulates_the_link_and_the_link_oscillates() -> None:
    """The condition λ_min([[K, −K], [−K, K + K_P]]) > α holds; the link reaches q_d and θ reaches
    q_d + K⁻¹ g(q_d) from the motor-side feedback alone. The link, undamped but through the spring, rings
    at the link-against-motor frequency: its velocity changes sign many more times than the rigid arm's
    (M + B_m) under the same PD + gravity compensation (002 eq. (93))."""
    model = RobotModel.from_robot("planar_2r")
    robot = ElasticJointRobot(model, stiffness=STIFF, motor_inertia=B_M)
    law = ElasticPdGravity(robot, KP, KD, Q_D)
    assert law.margin > 0, law.margin
    assert regulation_margin(np.array([10.0, 10.0]), np.array([5.0, 5.0]), model.gravity_gradient_bound()) < 0
    Q, theta = _regulate(robot, law, np.zeros(2), 12.0)
    assert np.abs(Q[-1] - Q_D).max() < 1e-3  # [rad]: measured 2e-15 after 12 s (exponential convergence)
    assert np.allclose(theta, Q_D + model.gravity(Q_D) / np.array(STIFF), atol=1e-3)
    # the rigid model with the same motor-side gains and inertia (θ ≡ q)
    dt = 5e-4
    q, qd = np.zeros(2), np.zeros(2)
    g_d = model.gravity(Q_D)
    Qr = np.zeros_like(Q)
    for k in range(Q.shape[0]):
        u = np.array(KP) * (Q_D - q) - np.array(KD) * qd + g_d
        qd = qd + dt * np.linalg.solve(robot.rigid_inertia(q), u - model.nle(q, qd))
        q = q + dt * qd
        Qr[k] = q
    first = slice(0, round(3.0 / dt))
    vel_e, vel_r = np.diff(Q[first], axis=0), np.diff(Qr[first], axis=0)
    big = 1e-4 * np.abs(vel_e).max()  # ignore sign changes of a velocity that is numerically zero
    flips_e = sum(len(_zero_crossings(np.where(np.abs(v) > big, v, 0.0) + 0.0)) for v in vel_e.T)
    flips_r = sum(len(_zero_crossings(np.where(np.abs(v) > big, v, 0.0) + 0.0)) for v in vel_r.T)
    assert flips_e >= 4 * max(flips_r, 1), (flips_e, flips_r)  # measured 29 against the rigid arm's few


def test_simulator_elastic_joints_integrate_the_reduced_model_exactly() -> None:
    """rc2_sim's ElasticTransmission over pybullet's links = ElasticJointRobot.step over Pinocchio's (the same
    semi-implicit Euler): the link and motor trajectories agree to round-off under the motor-side law."""
    from rc2_core.robots import load_robot_spec
    from rc2_sim.actuators import ElasticTransmission
    from rc2_sim.physics import Simulation

    model = RobotModel.from_robot("planar_2r")
    robot = ElasticJointRobot(model, stiffness=STIFF, motor_inertia=B_M)
    law = ElasticPdGravity(robot, KP, KD, Q_D)
    dt, steps = 1e-3, 1500
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=dt,
                    elastic=ElasticTransmission(2, STIFF, B_M)) as sim:
        el = sim.elastic
        assert el is not None
        state = (np.zeros(2), np.zeros(2), el.theta.copy(), el.theta_dot.copy())
        assert np.allclose(state[2], robot.equilibrium_motor_position(np.zeros(2)), atol=1e-12)
        for _ in range(steps):
            tau = np.clip(law.torque(el.theta, el.theta_dot), -sim.effort_limit, sim.effort_limit)
            res = sim.step(tau)
            assert np.array_equal(res.effort, tau)  # the effort reported is the motor torque
            state = robot.step(state, tau, dt)
        assert np.abs(sim.q - state[0]).max() < 1e-8
        assert np.abs(el.theta - state[2]).max() < 1e-8
        assert np.ptp(sim.q) > 0.5


def test_robot_description_of_the_elastic_variant() -> None:
    """config/robots/planar_2r_elastic.yaml: planar_2r's links with an elastic: block; B_m = n_r² I_m (002 eq.
    (49)) = (0.5, 0.2) kg m²; the law takes K from it, and on a rigid robot it is PD + g(q_d) (K = ∞)."""
    from rc2_control.laws import Reference, make_law
    from rc2_core.robots import load_robot_spec
    from rc2_sim.actuators import elastic_from_description

    spec = load_robot_spec("planar_2r_elastic")
    el = elastic_from_description(spec.extra["elastic"], 2)
    assert np.allclose(el.K, STIFF) and np.allclose(el.B, B_M)
    with pytest.raises(ValueError, match="needs stiffness"):
        elastic_from_description({"stiffness": [1.0]}, 2)
    law = make_law("elastic_pd_gravity", RobotModel.from_robot("planar_2r_elastic"))
    assert np.allclose(law.K, STIFF) and law.margin > 0
    rigid = make_law("elastic_pd_gravity", RobotModel.from_robot("planar_2r"))
    assert np.all(np.isinf(rigid.K))
    model = RobotModel.from_robot("planar_2r")
    q, qd = np.array([0.1, 0.2]), np.array([0.3, -0.1])
    tau = rigid.step(0.0, q, qd, Reference.hold(Q_D))
    assert np.allclose(tau, 200.0 * (Q_D - q) - 30.0 * qd + model.gravity(Q_D))
