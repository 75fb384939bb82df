"""Pure simulator core (rc2_sim.physics) against Pinocchio: the simulator reproduces the model.

The oracle is a Pinocchio semi-implicit Euler integration of forward dynamics (ABA),
``qd += dt FD(q, qd, tau); q += dt qd``, which is pybullet's multibody integrator when the URDF
inertias are used, the default motors are off and all damping is zero (issue 2, "Simulator agreement").
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from rc2_core.friction import DEFAULT_COULOMB_SMOOTHING
from rc2_core.robots import fixed_base_robots, load_robot_spec
from rc2_sim.faults import ActuatorFault
from rc2_sim.physics import VELOCITY_PD_KD_001, VELOCITY_PD_KP_001, ExternalWrench, Obstacle, Simulation

# Both integrators perform the same floating-point operations up to reordering; over 1000 steps the
# difference stays at round-off (measured ~1e-14); 1e-9 is the bound the issue asks for.
AGREEMENT_TOL = 1e-9
DT = 1e-3
GRAVITY = (0.0, 0.0, -9.81)

FIXED_BASE_ROBOTS = fixed_base_robots()


def _pin_model(robot: str) -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromUrdf(str(load_robot_spec(robot).urdf_path))
    model.gravity.linear[:] = GRAVITY
    return model, model.createData()


def _start(robot: str, sim: Simulation) -> tuple[np.ndarray, np.ndarray]:
    """A start state near the middle of the joint ranges and a constant torque: the gravity torque
    there plus M(q0) a0 for a small alternating acceleration a0, so that the motion is clear but stays
    inside the joint limits for 1 s (checked by the test: pybullet enforces limits, ABA does not)."""
    lo, hi = sim.lower_limit, sim.upper_limit
    span = np.where(np.isfinite(hi - lo), hi - lo, 4.0)
    centre = np.where(np.isfinite(lo + hi), 0.5 * (lo + hi), 0.0)
    signs = np.array([(-1.0) ** i for i in range(sim.n)])
    q0 = centre + 0.1 * span * signs
    model, data = _pin_model(robot)
    tau = pin.rnea(model, data, q0, np.zeros(sim.n), -0.01 * span * signs)
    return q0, tau


def _semi_implicit_euler(robot: str, q0: np.ndarray, qd0: np.ndarray, tau_fn, steps: int):
    model, data = _pin_model(robot)
    q, qd = q0.copy(), qd0.copy()
    q_min, q_max = q.copy(), q.copy()
    for _ in range(steps):
        qd = qd + DT * pin.aba(model, data, q, qd, tau_fn(qd))
        q = q + DT * qd
        q_min, q_max = np.minimum(q_min, q), np.maximum(q_max, q)
    return q, qd, q_min, q_max


@pytest.mark.parametrize("robot", FIXED_BASE_ROBOTS)
def test_free_simulation_under_constant_torque_matches_pinocchio(robot: str) -> None:
    """Issue 2, simulator agreement: 1 s under constant torque, pybullet == semi-implicit Euler of ABA."""
    spec = load_robot_spec(robot)
    with Simulation(spec.urdf_path, dt=DT) as sim:
        q0, tau = _start(robot, sim)
        assert np.all(np.abs(tau) < sim.effort_limit)  # precondition: no clamping
        sim.reset(q0, np.zeros(sim.n))
        for _ in range(1000):
            res = sim.step(tau)
        np.testing.assert_array_equal(res.effort, tau)  # below the limit: applied as commanded
        q_ref, qd_ref, q_min, q_max = _semi_implicit_euler(robot, q0, np.zeros(sim.n), lambda _qd: tau, 1000)
        assert np.all(q_min > sim.lower_limit) and np.all(q_max < sim.upper_limit)  # precondition: no limit hit
        assert np.max(np.abs(sim.q - q_ref)) < AGREEMENT_TOL
        assert np.max(np.abs(sim.qd - qd_ref)) < AGREEMENT_TOL
        assert math.isclose(sim.t, 1.0)
        # the motion is not trivial: the check would catch a missing gravity or inertia
        assert np.max(np.abs(sim.q - q0)) > 0.05


def test_every_fixed_base_robot_is_covered() -> None:
    assert {"planar_2r", "planar_3r", "rp_planar", "pendulum"} <= set(FIXED_BASE_ROBOTS)


def test_viscous_and_coulomb_friction_are_explicit_torques() -> None:
    """001 Task 1 free swing with joint friction 0.1 N m s/rad (plus a Coulomb term), 002 eq. (174).

    The oracle writes the friction model out (rc2_core.friction: Coulomb as tanh(qd / v_s)).
    """
    fv, fs, vs = np.array([0.1, 0.1]), np.array([0.05, 0.02]), DEFAULT_COULOMB_SMOOTHING
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT, viscous_friction=(0.1,),
                    coulomb_friction=tuple(fs)) as sim:
        q0, qd0 = np.array([0.5, 0.2]), np.array([0.3, -0.4])
        sim.reset(q0, qd0)
        for _ in range(1000):
            res = sim.step(np.zeros(2))
        np.testing.assert_array_equal(res.effort, np.zeros(2))  # friction is not in the applied effort
        q_ref, qd_ref, _lo, _hi = _semi_implicit_euler("planar_2r", q0, qd0,
                                                       lambda qd: -fv * qd - fs * np.tanh(qd / vs), 1000)
        assert np.max(np.abs(sim.q - q_ref)) < AGREEMENT_TOL
        assert np.max(np.abs(sim.qd - qd_ref)) < AGREEMENT_TOL


def test_pybullet_inverse_dynamics_matches_rnea() -> None:
    model, data = _pin_model("planar_3r")
    rng = np.random.default_rng(3)
    with Simulation(load_robot_spec("planar_3r").urdf_path, dt=DT) as sim:
        for _ in range(5):
            q, qd, qdd = rng.uniform(-2, 2, (3, 3))
            assert np.max(np.abs(sim.inverse_dynamics(q, qd, qdd) - pin.rnea(model, data, q, qd, qdd))) < AGREEMENT_TOL


def test_effort_beyond_limit_is_clamped_and_reported() -> None:
    with Simulation(load_robot_spec("pendulum").urdf_path, dt=DT) as sim:
        limit = sim.effort_limit[0]
        assert limit == 200.0  # URDF effort limit of the pendulum (issue 2)
        res = sim.step(np.array([350.0]))
        assert res.effort[0] == limit and bool(res.clamped[0])
        res = sim.step(np.array([-1e6]))
        assert res.effort[0] == -limit and bool(res.clamped[0])
        res = sim.step(np.array([10.0]))
        assert res.effort[0] == 10.0 and not bool(res.clamped[0])


def test_two_simulations_coexist_in_one_process() -> None:
    urdf = load_robot_spec("planar_2r").urdf_path
    with Simulation(urdf, dt=DT) as a, Simulation(urdf, dt=DT) as b:
        assert a.client != b.client
        for _ in range(100):
            a.step(np.array([5.0, 0.0]))
            b.step(np.zeros(2))
        assert abs(a.q[0] - b.q[0]) > 0.01


# --- external wrenches ------------------------------------------------------------------------------


def _fd_with_wrench(model, data, q, qd, tau, frame: str, f_world: np.ndarray, p_world: np.ndarray):
    """FD with a world force at a world point on ``frame``'s body: tau_ext = J_p(q)^T f."""
    fid = model.getFrameId(frame)
    pin.framesForwardKinematics(model, data, q)
    T = data.oMf[fid]
    offset = T.rotation.T @ (p_world - T.translation)
    frame_pt = pin.Frame("pt", model.frames[fid].parentJoint, fid,
                         model.frames[fid].placement * pin.SE3(np.eye(3), offset), pin.FrameType.OP_FRAME)
    fid_pt = model.addFrame(frame_pt)
    data2 = model.createData()
    J = pin.computeFrameJacobian(model, data2, q, fid_pt, pin.LOCAL_WORLD_ALIGNED)[:3]
    return pin.aba(model, data2, q, qd, tau + J.T @ f_world)


@pytest.mark.parametrize("frame", ["world", "link"])
def test_external_force_at_link_point_matches_jacobian_transpose(frame: str) -> None:
    model, data = _pin_model("planar_2r")
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT) as sim:
        q0 = np.array([0.4, 0.7])
        sim.reset(q0, np.zeros(2))
        force, point = np.array([3.0, 0.0, 2.0]), np.array([0.4, 0.0, 0.0])
        sim.set_wrench("script", ExternalWrench("link2", tuple(force), tuple(point), frame=frame))
        T = sim.link_pose("link2")
        p_world = T[:3, :3] @ point + T[:3, 3]
        f_world = T[:3, :3] @ force if frame == "link" else force
        res = sim.step(np.zeros(2))
        qdd = _fd_with_wrench(model, data, q0, np.zeros(2), np.zeros(2), "link2", f_world, p_world)
        assert np.max(np.abs(sim.qd - DT * qdd)) < AGREEMENT_TOL
        np.testing.assert_allclose(res.wrench.force, f_world, atol=AGREEMENT_TOL)
        assert res.wrench.link == "link2"
        np.testing.assert_allclose(res.wrench.torque, np.cross(p_world - T[:3, 3], f_world), atol=AGREEMENT_TOL)


def test_wrench_time_window() -> None:
    with Simulation(load_robot_spec("pendulum").urdf_path, dt=DT) as sim:
        sim.set_wrench("script", ExternalWrench("rod", (10.0, 0.0, 0.0), (0.0, 0.0, -2.0), start_s=0.0105,
                                                end_s=0.0205))
        forces = [np.linalg.norm(sim.step(np.zeros(1)).wrench.force) for _ in range(30)]
        active = [i for i, f in enumerate(forces) if f > 0]
        assert active == list(range(11, 21))  # steps starting at t = 0.011 ... 0.020 s


# At rest against the wall the joint torques balance: motor - g(q) + tau_ext = 0 with tau_ext the
# contact moment about the joint axis (world -y). pybullet's contact solver converges to ~1e-7 N m here.
STATIC_BALANCE_TOL = 1e-5


OBSTACLES = [
    Obstacle("wall", "box", (0.9, 0.0, -1.0), size=(0.2, 0.5, 0.5)),
    Obstacle("low_wall", "box", (0.5, 0.0, -1.9), size=(0.2, 0.5, 0.2)),
    Obstacle("ball", "sphere", (0.9, 0.0, -1.0), radius=0.1),
    Obstacle("post", "cylinder", (0.9, 0.0, -1.0), radius=0.1, length=0.5),  # axis along world z
]


@pytest.mark.parametrize("obstacle", OBSTACLES, ids=[o.name for o in OBSTACLES])
def test_contact_with_obstacle_is_reported_on_the_touching_link(obstacle: Obstacle) -> None:
    """The rod of a hanging pendulum is pushed into an obstacle: the reported contact wrench holds it still."""
    model, data = _pin_model("pendulum")
    motor = 60.0
    with Simulation(load_robot_spec("pendulum").urdf_path, dt=DT, obstacles=[obstacle]) as sim:
        sim.reset(np.array([0.0]), np.array([0.0]))
        for _ in range(3000):
            res = sim.step(np.array([motor]))  # pushes the rod towards +x into the wall
        w = res.wrench
        assert w.link == "rod"
        assert w.force[0] < -1.0  # the wall pushes back towards -x
        assert abs(sim.qd[0]) < 1e-6  # at rest against the wall
        g = pin.computeGeneralizedGravity(model, data, sim.q)[0]
        tau_ext = -w.torque[1]  # moment about the joint (at the rod's origin) along the joint axis -y
        assert abs(motor - g + tau_ext) < STATIC_BALANCE_TOL


# --- command modes ----------------------------------------------------------------------------------


def test_velocity_mode_is_ideal_kinematic_tracking_with_limits() -> None:
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT, command_mode="velocity") as sim:
        sim.reset(np.array([0.1, 0.2]), np.zeros(2))
        res = sim.step(np.array([0.5, 50.0]))
        assert sim.qd[0] == 0.5 and sim.qd[1] == sim.velocity_limit[1]  # URDF velocity limit 10 rad/s
        assert bool(res.clamped[1]) and not bool(res.clamped[0])
        np.testing.assert_allclose(sim.q, [0.1 + DT * 0.5, 0.2 + DT * 10.0], atol=1e-15)
    with Simulation(load_robot_spec("rp_planar").urdf_path, dt=DT, command_mode="velocity") as sim:
        sim.reset(np.array([0.0, 1.49]), np.zeros(2))
        for _ in range(100):
            sim.step(np.array([0.0, 1.0]))
        assert sim.q[1] == sim.upper_limit[1] and sim.qd[1] == 0.0  # stopped at the 1.5 m limit


# 001 Task 2 asks the velocity loop to bring a 1 deg/s step within 2 % (its "0.98 - 1.02" band).
# With the 1 kHz default gains the slowest configuration (arm stretched) settles in 0.054 s
# (measured); 0.06 s leaves a margin of a few steps.
VELOCITY_PD_SETTLE_S = 0.06
VELOCITY_PD_BAND = 0.02


@pytest.mark.parametrize("q2", [0.0, 0.7, 1.5, 3.0])
def test_velocity_pd_loop_tracks_a_velocity_step_as_in_001_task2(q2: float) -> None:
    ref = math.radians(1.0)
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT, command_mode="velocity_pd") as sim:
        sim.reset(np.array([0.3, q2]), np.zeros(2))
        for _ in range(round(VELOCITY_PD_SETTLE_S / DT)):
            sim.step(np.array([ref, ref]))
        for _ in range(200):  # and stays in the band
            sim.step(np.array([ref, ref]))
            err = np.abs(sim.qd - ref) / ref
            assert np.all(err < VELOCITY_PD_BAND), err


def test_velocity_pd_gains_of_001_are_unstable_when_sampled_at_1khz() -> None:
    """Why the defaults differ from 001 eq. (24): those gains were tuned for a continuous-time loop."""
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT, command_mode="velocity_pd",
                    velocity_pd_kp=VELOCITY_PD_KP_001, velocity_pd_kd=VELOCITY_PD_KD_001) as sim:
        sim.reset(np.array([0.3, 0.0]), np.zeros(2))
        for _ in range(100):
            sim.step(np.array([0.01, 0.01]))
        assert np.max(np.abs(sim.qd)) > 1.0  # 100 times the reference: diverged


def test_velocity_pd_torque_is_the_pd_law_plus_gravity() -> None:
    """First step: derivative terms are zero (001 eq. (20)-(21)), tau = Kp (qd_ref - qd) + g(q)."""
    model, data = _pin_model("planar_2r")
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT, command_mode="velocity_pd",
                    velocity_pd_kp=(10.0, 5.0), velocity_pd_kd=(0.1, 0.2)) as sim:
        q0, qd0 = np.array([0.3, 0.4]), np.array([0.1, -0.1])
        sim.reset(q0, qd0)
        ref = np.array([0.2, 0.3])
        res = sim.step(ref)
        g = pin.computeGeneralizedGravity(model, data, q0)
        np.testing.assert_allclose(res.effort, np.array([10.0, 5.0]) * (ref - qd0) + g, atol=AGREEMENT_TOL)
        q1, qd1 = sim.q.copy(), sim.qd.copy()
        res = sim.step(ref)
        d_qd = (qd1 - qd0) / DT
        expected = np.array([10.0, 5.0]) * (ref - qd1) + np.array([0.1, 0.2]) * (0.0 - d_qd)
        np.testing.assert_allclose(res.effort, expected + pin.computeGeneralizedGravity(model, data, q1), atol=1e-7)


# --- safe behaviours --------------------------------------------------------------------------------


def test_safe_behaviours() -> None:
    urdf = load_robot_spec("planar_2r").urdf_path
    with Simulation(urdf, dt=DT) as sim:
        sim.reset(np.array([0.3, 0.2]), np.array([1.0, -1.0]))
        res = sim.step(np.zeros(2), safe="zero_torque")
        assert res.safe and np.all(res.effort == 0.0)
        q_hold = sim.q.copy()
        for _ in range(2000):
            sim.step(np.zeros(2), safe="hold")
        # hold: PD + gravity compensation brings the arm back to where the hold began
        assert np.max(np.abs(sim.q - q_hold)) < 0.05 and np.max(np.abs(sim.qd)) < 0.05


def test_brake_torque_opposes_velocity() -> None:
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT) as sim:
        sim.reset(np.array([0.3, 0.2]), np.array([1.0, -2.0]))
        qd = sim.qd.copy()
        res = sim.step(np.zeros(2), safe="brake")
        np.testing.assert_allclose(res.effort, -sim.safety.brake_damping * qd)


# --- faults -----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kind", "value", "expected"),
    [("total", 0.0, 0.0), ("partial", 0.3, 0.3 * 40.0), ("saturation", 15.0, 15.0), ("bias", -5.0, 35.0)],
)
def test_fault_changes_the_applied_effort(kind: str, value: float, expected: float) -> None:
    """002 §20.1 fault types; partial: u = eps u, saturation: |u| <= value, bias: u + value."""
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT) as sim:
        sim.add_fault(ActuatorFault(joint=1, type=kind, start_s=0.005, value=value))
        before = [sim.step(np.array([20.0, 40.0])).effort.copy() for _ in range(5)]
        after = [sim.step(np.array([20.0, 40.0])).effort.copy() for _ in range(5)]
        assert all(np.array_equal(e, [20.0, 40.0]) for e in before)
        assert all(np.array_equal(e, [20.0, expected]) for e in after)


def test_fault_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="efficiency"):
        ActuatorFault(joint=0, type="partial", value=1.5)
    with pytest.raises(ValueError, match="not one of"):
        ActuatorFault(joint=0, type="sticky")
    with Simulation(load_robot_spec("pendulum").urdf_path, dt=DT) as sim, pytest.raises(ValueError):
        sim.add_fault(ActuatorFault(joint=1, type="total"))


def test_bad_configuration_is_refused() -> None:
    urdf = load_robot_spec("planar_2r").urdf_path
    with pytest.raises(ValueError, match="command mode"):
        Simulation(urdf, command_mode="position")
    with pytest.raises(ValueError, match="viscous_friction"):
        Simulation(urdf, viscous_friction=(0.1, 0.1, 0.1))
    with pytest.raises(ValueError, match="shape"):
        Obstacle("o", "cone", (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="joint limits"):
        Simulation(load_robot_spec("rp_planar").urdf_path, initial_position=(0.0, 0.0))
    with Simulation(urdf) as sim, pytest.raises(ValueError, match="finite"):
        sim.step(np.array([np.nan, 0.0]))


@pytest.mark.parametrize("mode", ["torque", "velocity", "velocity_pd"])
def test_huge_finite_commands_are_clamped_not_fatal(mode: str) -> None:
    """The whole float range is a valid input: 2e154 (whose square overflows) and ±1e308 (whose sum
    overflows) are clamped to the URDF limits; only NaN/inf are refused."""
    urdf = load_robot_spec("planar_2r").urdf_path
    with Simulation(urdf, command_mode=mode) as sim:
        limit = sim.effort_limit if mode == "torque" else sim.velocity_limit
        for u in ([2.0e154, 0.0], [1e308, 1e308], [-1e308, 5e-324]):
            res = sim.step(np.array(u))
            assert bool(res.clamped[0]), u
            assert np.all(np.isfinite(sim.q)) and np.all(np.isfinite(sim.qd))
            if mode == "torque":
                assert abs(res.effort[0]) == limit[0]
        with pytest.raises(ValueError, match="finite"):
            sim.step(np.array([np.inf, 0.0]))
