"""Every law of the registry on iiwa7 in a pure closed loop (law + rc2_sim.physics.Simulation, 1 kHz),
with default gains derived from the believed model (rc2_control.gains), for 2 s.

What is checked for each law: the state stays finite, the command stays within the URDF limits
(effort 300 N m, velocity 10 rad/s: no clamping ever needed), and the error to the law's
reference is below a stated tolerance (``TOL`` below, with the reason for its size). The believed
model is the exact one, so the oracles are the laws' own closed-loop predictions: exact
set-point regulation (PD + gravity, PID, ILC), the PD equilibrium K_P e = g(q) for plain PD, exact
linear error dynamics for the computed-torque family (error ~ the 1 kHz sampling), exact pose
regulation for the Cartesian laws.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rc2_control import gains as G
from rc2_control import kinematics as kin
from rc2_control import orientation as ori
from rc2_control.laws import LAWS, Reference, make_law
from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.physics import Simulation

DT = 1e-3
DURATION = 2.0
Q0 = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1])
DELTA = np.array([0.1, -0.1, 0.1, 0.1, -0.1, 0.1, 0.1])  # set-point step / tracking amplitude [rad]
KIN_SCALE = 0.3

# Tolerances at the end of the 2 s (regulation) or over t in [0.5, 2] s (tracking) [rad, m or rad].
REGULATE = 1e-6  # ω = 20 rad/s, ζ = 1: e^{-ωt}(1 + ωt) at 2 s ~ 1e-16; 1e-6 leaves room for the coupling
TRACK = 2e-3  # computed-torque family at 1 kHz on a 0.1 rad, 0.5 Hz sine: sampling lag ~ |q̇_d| dt ~ 3e-4
PD_EQUILIBRIUM = 1e-4  # plain PD settles where K_P e = g(q): compared with the solved equilibrium
TJ_POSE_POSITION, TJ_POSE_ANGLE = 5e-3, 5e-2  # J-transpose PD with joint damping 2ζωM_ii is overdamped in
# the tasks of small task inertia, so after 2 s it is still converging (measured 1e-3 m, 0.02 rad)
SLOW_NULL = 5e-3  # cartesian_pd_variant (002 (119)) damps only the task: the null-space motion of the
# 7-DOF arm is undamped and couples back, so after 2 s the tip is still within ~1 mm of the goal
PID = 1e-4  # Ki = ω³ m / 4 puts the integral pole near ω/8 = 2.5 1/s: e^{-5} of the 0.1 rad step at 2 s
ILC = 1e-3  # ILC learns g at each rest (0.2 s rest windows): a few iterations in 2 s, Th. 3 rate
ADAPTIVE = 3e-2  # the payload estimate (Γ = 1, not derived) moves during the start transient and
# shows as tracking error (measured 1.6e-2 rad); Slotine-Li only guarantees e -> 0, not a rate
HOLD = 1e-6  # gravity compensation / reflex without residual on the exact model: the arm stays still
PLANAR = 1e-3  # kinematic laws (task: world x-z of the tip, 001 Task 4): 1 kHz CLIK, K = ω = 20 1/s

SPECS: dict[str, str] = {  # law -> what the test checks
    "zero": "free", "gravity_compensation": "hold", "reflex": "hold",
    "pd": "pd_equilibrium",
    "pd_gravity": "regulate", "pd_gravity_approx": "regulate", "pd_gravity_setpoint": "regulate",
    "pid": "pid", "pid_saturated": "pid", "ilc_gravity": "ilc",
    "feedforward_pd": "track", "feedforward_variable_pd": "track", "computed_torque": "track",
    "computed_torque_pid": "track", "passivity": "track", "adaptive": "track_adaptive", "robust": "track",
    "cartesian_pd": "position", "cartesian_pd_variant": "position_slow", "cartesian_fl": "position",
    "pose_pd": "pose_tj", "pose_fl": "pose", "pose_clik": "pose",
    "kinematic_joint": "track", "kinematic_cartesian": "planar", "kinematic_obstacle_avoidance": "planar",
    "kinematic_task_priority": "planar", "kinematic_sns": "planar_own_path",
}


@pytest.fixture(scope="module")
def iiwa() -> RobotModel:
    return RobotModel.from_robot("iiwa7")


# laws whose closed-loop check needs a contact (the interaction laws: a compliant environment of the
# simulator, tests/unit/test_interaction_control.py, iiwa7 included for impedance_pose), a redundant
# planar arm (the torque-level redundancy laws: tests/unit/test_torque_redundancy.py on planar_3r),
# trials, elastic joints or an actuator fault
CHECKED_ELSEWHERE: dict[str, str] = {
    **{law: "tests/unit/test_interaction_control.py" for law in (
        "active_compliance", "impedance_natural", "impedance", "impedance_pose", "admittance", "force_control",
        "parallel_force_position", "hybrid_force_velocity", "force_impedance")},
    **{law: "tests/unit/test_torque_redundancy.py" for law in (
        "torque_min_norm", "torque_min_norm_minv2", "torque_min_norm_minv", "torque_lq")},
    **{law: "tests/unit/test_learning_laws.py" for law in (
        "repetitive_learning", "adaptive_gravity", "adaptive_gravity_tracking", "fl_gp")},
    # an elastic-joint robot (motor-side states: planar_2r_elastic), a fault to accommodate (planar_3r)
    "elastic_pd_gravity": "tests/unit/test_elastic_joints.py",
    **{law: "tests/unit/test_fault_accommodation.py" for law in (
        "kinematic_fault_tolerant", "torque_fault_tolerant")},
}


def test_every_registered_law_has_a_closed_loop_check() -> None:
    """Every law of the registry is run in closed loop: here on iiwa7, or in the test file named for it."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    assert set(SPECS) <= set(LAWS) and not set(SPECS) & set(CHECKED_ELSEWHERE)
    unchecked = set(LAWS) - set(SPECS) - {k for k, f in CHECKED_ELSEWHERE.items() if (root / f).is_file()}
    assert not unchecked, f"laws without a closed-loop check: {sorted(unchecked)}"


def test_uniform_gains_are_refused_on_iiwa7_and_derived_ones_accepted(iiwa: RobotModel) -> None:
    # the failure a new user meets: Kd = 20 on the wrist (M_77 ~ 1e-3) gives Kd dt / M ~ 20 > 2
    for name in ("pd_gravity", "passivity", "pid"):
        with pytest.raises(ValueError, match="UNSTABLE"):
            G.refuse_unstable_gains(name, iiwa, LAWS[name].Gains(), Q0, DT)
        assert G.refuse_unstable_gains(name, iiwa, G.derive_gains(name, iiwa, Q0, DT), Q0, DT).stable


def test_derived_gains_are_omega_squared_times_the_inertia_diagonal(iiwa: RobotModel) -> None:
    g = G.derive_gains("pd_gravity", iiwa, Q0, DT, omega=15.0, zeta=0.7)
    M = np.diag(iiwa.inertia(Q0))
    assert np.allclose(g.kp, 15.0**2 * M, rtol=1e-12) and np.allclose(g.kd, 2 * 0.7 * 15.0 * M, rtol=1e-12)
    slow = G.derive_gains("computed_torque", iiwa, Q0, 0.05, omega=15.0)  # 20 Hz: ω capped at 0.1/dt = 2
    assert slow.kp == (4.0,) and slow.kd == (4.0,)


def test_scalar_sampled_check_matches_jury() -> None:
    # m ë = −kp e − kd ė, semi-implicit Euler: stable iff 0 < b < 2 and a + 2 b < 4 (a = kp dt²/m, b = kd dt/m)
    for a, b in [(0.5, 0.5), (1.0, 1.4), (3.9, 0.01), (0.1, 1.99)]:
        rho = max(abs(np.linalg.eigvals(G.transition_matrix(np.array([[-a]]), np.array([[-b]]), 1.0))))
        assert (rho < 1.0) == (0 < b < 2 and a + 2 * b < 4)


def _pd_equilibrium(model: RobotModel, kp: np.ndarray, q_d: np.ndarray) -> np.ndarray:
    """Solve K_P (q_d − q) = g(q) by Newton's method (numerical Jacobian of g)."""
    q = q_d.copy()
    for _ in range(50):
        f = kp * (q_d - q) - model.gravity(q)
        h = 1e-7
        dg = np.column_stack([(model.gravity(q + h * e) - model.gravity(q - h * e)) / (2 * h) for e in np.eye(7)])
        q = q + np.linalg.solve(np.diag(kp) + dg, f)
    return q


@pytest.mark.parametrize("name", sorted(SPECS))
def test_law_runs_two_seconds_on_iiwa7_with_derived_gains(iiwa: RobotModel, name: str) -> None:
    spec = SPECS[name]
    cls = LAWS[name]
    gains = G.derive_gains(name, iiwa, Q0, DT)
    G.refuse_unstable_gains(name, iiwa, gains, Q0, DT)
    # kinematic laws command K e straight away (K = ω = 20 1/s): a 0.1 m step asks 2 m/s of the tip and
    # up to 12 rad/s of the joints (limit 10), so their goal is a third as far
    T_goal = iiwa.fk(Q0 + (DELTA if cls.command_mode == "torque" else KIN_SCALE * DELTA))
    planar_goal = kin.planar_pose_from_transform(T_goal)[:2]
    if name == "kinematic_task_priority":  # its angle task is planar: hold link 4's angle where it starts
        gains = dataclasses.replace(gains, angle_frame="lbr_iiwa_link_4",
                                    angle=float(kin.planar_pose(iiwa, Q0, "lbr_iiwa_link_4")[2]))
    if spec == "planar_own_path":
        gains = dataclasses.replace(gains, path="task_line", goal=tuple(planar_goal), duration=1.0)
    law = make_law(name, iiwa, gains)
    limit = iiwa.effort_limit if cls.command_mode == "torque" else iiwa.velocity_limit
    ref = Reference.hold(Q0)
    if cls.cartesian:
        ref.x = T_goal[:3, 3].copy()
        if spec.startswith("pose"):
            ref.rot = T_goal[:3, :3].copy()
    elif spec in ("regulate", "pd_equilibrium", "pid", "ilc"):
        ref.q[:] = Q0 + DELTA
    track_err = 0.0
    with Simulation(load_robot_spec("iiwa7").urdf_path, dt=DT, command_mode=cls.command_mode,
                    initial_position=tuple(Q0)) as sim:
        for k in range(round(DURATION / DT)):
            t = k * DT
            if spec.startswith("track"):
                s, c = math.sin(math.pi * t), math.cos(math.pi * t)
                ref.set_joint(Q0 + DELTA * s, DELTA * math.pi * c, -DELTA * math.pi**2 * s)
                if t >= 0.5:
                    track_err = max(track_err, float(np.max(np.abs(ref.q - sim.q))))
            u = law.step(t, sim.q, sim.qd, ref)
            assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= limit), f"{name}: command {u} at t = {t}"
            sim.step(u)
        q, qd = sim.q.copy(), sim.qd.copy()
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd))
    T = iiwa.fk(q)
    if spec == "free":
        assert np.all(q >= iiwa.lower_limit - 1e-2) and np.all(q <= iiwa.upper_limit + 1e-2)
    elif spec == "hold":
        assert np.max(np.abs(q - Q0)) < HOLD
    elif spec in ("regulate", "pid", "ilc"):
        assert np.max(np.abs(q - (Q0 + DELTA))) < {"regulate": REGULATE, "pid": PID, "ilc": ILC}[spec]
    elif spec == "pd_equilibrium":
        q_eq = _pd_equilibrium(iiwa, law.kp, Q0 + DELTA)  # type: ignore[attr-defined]
        assert np.max(np.abs(q - q_eq)) < PD_EQUILIBRIUM
        assert np.max(np.abs(q_eq - (Q0 + DELTA))) > 10 * PD_EQUILIBRIUM  # gravity does bend plain PD
    elif spec.startswith("track"):
        assert track_err < (ADAPTIVE if spec == "track_adaptive" else TRACK)
    elif spec.startswith("position"):
        assert np.linalg.norm(T[:3, 3] - T_goal[:3, 3]) < (SLOW_NULL if spec == "position_slow" else REGULATE)
    elif spec == "pose":
        assert np.linalg.norm(T[:3, 3] - T_goal[:3, 3]) < REGULATE
        assert ori.axis_angle(T_goal[:3, :3] @ T[:3, :3].T)[1] < 1e-5  # 1e-6 in 2 s at the ~20 rad/s rate
    elif spec == "pose_tj":
        assert np.linalg.norm(T[:3, 3] - T_goal[:3, 3]) < TJ_POSE_POSITION
        assert ori.axis_angle(T_goal[:3, :3] @ T[:3, :3].T)[1] < TJ_POSE_ANGLE
    elif spec.startswith("planar"):
        assert np.linalg.norm(kin.planar_pose_from_transform(T)[:2] - planar_goal) < PLANAR
    else:  # pragma: no cover
        raise AssertionError(spec)


def test_startup_gains_derive_when_none_are_given_and_refuse_unstable_ones(iiwa: RobotModel) -> None:
    gains, msg = G.startup_gains("computed_torque", iiwa, Q0, DT)
    assert gains == G.derive_gains("computed_torque", iiwa, Q0, DT) and "derived" in msg
    _same, msg = G.startup_gains("pd_gravity", iiwa, Q0, DT, given=G.derive_gains("pd_gravity", iiwa, Q0, DT))
    assert "given" in msg and "stable" in msg
    with pytest.raises(ValueError, match="derived defaults would be"):
        G.startup_gains("pd_gravity", iiwa, Q0, DT, given=LAWS["pd_gravity"].Gains())
    # the same scenario (no gains given) on the planar arm: derived there too, and stable
    planar = RobotModel.from_robot("planar_2r")
    g2, _msg = G.startup_gains("pd_gravity", planar, np.array([0.3, 0.2]), DT)
    assert len(g2.kp) == 2


CLIK_DURATION = 1.0  # [s]
# quaternion CLIK: the error angle decays at K/2 = 10 1/s (tan(ϑ/4) law, tests/unit/test_ik_spatial.py), so
# ~e^{-10} x 0.1 rad = 5e-6 rad are left at 1 s (the position part, at K = 20 1/s, is ~1e-10)
CLIK_1S = 2e-5


def _run_pose_clik(iiwa: RobotModel, **changes: object) -> tuple[np.ndarray, float, list[float]]:
    """pose_clik on the velocity-commanded iiwa7 for 1 s towards FK(Q0 + 0.3 Δ): (q, max |q̇ cmd|, pose errors
    every 10 ms)."""
    gains = dataclasses.replace(G.derive_gains("pose_clik", iiwa, Q0, DT), **changes)
    law = make_law("pose_clik", iiwa, gains)
    T_goal = iiwa.fk(Q0 + KIN_SCALE * DELTA)
    ref = Reference.hold(Q0)
    ref.x, ref.rot = T_goal[:3, 3].copy(), T_goal[:3, :3].copy()
    umax, errs = 0.0, []
    with Simulation(load_robot_spec("iiwa7").urdf_path, dt=DT, command_mode="velocity",
                    initial_position=tuple(Q0)) as sim:
        for k in range(round(CLIK_DURATION / DT)):
            u = law.step(k * DT, sim.q, sim.qd, ref)
            umax = max(umax, float(np.max(np.abs(u))))
            sim.step(u)
            if k % 10 == 9:  # every 10 ms
                errs.append(float(np.linalg.norm(ori.pose_error(T_goal, iiwa.fk(sim.q)))))
        return sim.q.copy(), umax, errs


def test_pose_clik_posture_objective_moves_the_arm_towards_the_posture_at_the_same_pose(iiwa: RobotModel) -> None:
    posture = Q0 + np.array([0.6, 0.0, -0.6, 0.0, 0.4, 0.0, 0.0])
    q_none, _u, e_none = _run_pose_clik(iiwa)
    q_post, _u, e_post = _run_pose_clik(iiwa, null_space="posture", posture=tuple(posture))
    assert e_none[-1] < CLIK_1S and e_post[-1] < CLIK_1S  # the pose task is reached either way
    assert np.linalg.norm(q_post - posture) < np.linalg.norm(q_none - posture) - 0.1  # self-motion used
    q_rng, _u, e_rng = _run_pose_clik(iiwa, null_space="joint_range")
    H = [_range_objective(iiwa, q) for q in (q_none, q_rng)]
    assert e_rng[-1] < CLIK_1S and H[1] < H[0]


def _range_objective(model: RobotModel, q: np.ndarray) -> float:
    from rc2_control.redundancy import joint_range_objective

    return joint_range_objective(q, model.lower_limit, model.upper_limit)[0]


def test_pose_clik_sns_respects_the_velocity_bound_and_still_reaches_the_pose(iiwa: RobotModel) -> None:
    VMAX = 0.2  # [rad/s]: the unbounded law asks up to ~1 rad/s at the start (measured below)
    _q, u_free, _e = _run_pose_clik(iiwa)
    _q_sns, u_sns, e = _run_pose_clik(iiwa, resolution="sns", velocity_limit=(VMAX,))
    assert u_free > 2 * VMAX  # the bound is active
    assert u_sns <= VMAX + 1e-9
    assert e[-1] < 1e-4  # slower (scaled) but it gets there within the 1 s [m + rad]
    assert e[10] > 1.5 * _e[10]  # at 0.1 s it is behind the unbounded law: the task was scaled
