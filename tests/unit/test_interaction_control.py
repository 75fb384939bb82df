"""Interaction control (rc2_control.interaction, rc2_control.laws.interaction) against closed forms.

The loops are closed without ROS: law -> rc2_sim.physics.Simulation (planar_2r, explicit compliant
contact of rc2_sim.contact) -> F/T sensor at the tip -> ``Reference.wrench``, at 1 kHz, the
command held over each step (as the lockstep simulator does). The believed model is the simulated
one, so the closed forms of 002 §17-18 and 003 chapter 9 hold up to pybullet's single-precision
geometry (~4e-8 m).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from rc2_control.interaction import (
    constrained_dynamics,
    dynamically_consistent_pinv,
    expm,
    force_parameters,
    impedance_equilibrium,
    plane_stiffness,
    projector,
    rotation_log,
    rpy_matrix,
    selection_matrices,
    weighted_pinv,
)
from rc2_control.laws import LAWS, Law, Reference, make_law
from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.contact import ContactPoint, Environment, ForceTorqueSensor, Surface
from rc2_sim.physics import ExternalWrench, Simulation

URDF = load_robot_spec("planar_2r").urdf_path
ROWS = [0, 2]  # the planar arm's task rows: world x, z (the course's x, y)
DT = 1e-3
Q0 = np.array([0.3, -0.6])
K_E = 5000.0  # environment stiffness [N/m] (003 Example 9.2 / Problem 9.10 order of magnitude)
# the bound on the steady contact position; measured deviation 4e-8 m (pybullet geometry)
R_E_TOL = 1e-4
INTERACTION_LAWS = ("active_compliance", "impedance_natural", "impedance", "impedance_pose", "admittance",
                    "force_control", "parallel_force_position", "hybrid_force_velocity", "force_impedance")


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


RefFn = Callable[[float, Reference], None]


def run(law: Law, q0: np.ndarray, env: Environment | None, duration: float, ref_fn: RefFn,
        x0: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Closed loop law + Simulation with the F/T sensor at the tip; arrays of t, q, qd, u, force, point."""
    sim = Simulation(URDF, initial_position=q0, environment=env, ft_sensor=ForceTorqueSensor("tip"))
    ref = Reference(2)
    ref.x = np.zeros(3) if x0 is None else x0.copy()
    steps = round(duration / DT)
    out: dict[str, list[np.ndarray]] = {k: [] for k in ("t", "q", "qd", "u", "force")}
    try:
        for _ in range(steps):
            t = sim.t
            ref_fn(t, ref)
            ref.wrench = sim.ft_wrench()
            u = law.step(t, sim.q, sim.qd, ref).copy()
            f = sum((c.force for c in sim.current_contacts()), np.zeros(3))
            for k, v in (("t", np.array(t)), ("q", sim.q.copy()), ("qd", sim.qd.copy()), ("u", u), ("force", f)):
                out[k].append(v)
            sim.step(u)
    finally:
        sim.close()
    return {k: np.array(v) for k, v in out.items()}


def hold(x: np.ndarray) -> RefFn:
    def fn(t: float, ref: Reference) -> None:
        assert ref.x is not None
        ref.x[:] = x
    return fn


def wall(p_tip: np.ndarray, gap: float, pitch: float = -math.pi / 2 + 0.3, damping: float = 20.0) -> Surface:
    """A plane rotated about world y, outward normal towards the base, ``gap`` in front of the tip."""
    R = rpy_matrix((0.0, pitch, 0.0))
    c = p_tip - gap * R[:, 2]
    return Surface("wall", "plane", position=tuple(c), rpy=(0.0, pitch, 0.0), stiffness=K_E, damping=damping)


# ------------------------------------------------------------------ formalism
def test_weighted_pseudo_inverse_and_least_squares_force_parameters() -> None:
    """S# S = I; λ = (S_fᵀ W S_f)⁻¹ S_fᵀ W h_e minimises the W-norm; W-independent for h_e in R(S_f).

    003 ch. 9 (the least-squares force parameters).
    """
    rng = np.random.default_rng(0)
    S = rng.normal(size=(6, 2))
    A = rng.normal(size=(6, 6))
    W = A @ A.T + 6 * np.eye(6)
    Sp = weighted_pinv(S, W)
    np.testing.assert_allclose(Sp @ S, np.eye(2), atol=1e-12)
    h = rng.normal(size=6)
    lam = force_parameters(S, h, W)
    # normal equations of min ½ (h - S λ)ᵀ W (h - S λ): Sᵀ W (h - S λ) = 0
    np.testing.assert_allclose(S.T @ W @ (h - S @ lam), 0.0, atol=1e-10)
    lam_true = np.array([2.0, -3.0])
    for Wk in (None, W, np.diag(rng.uniform(0.1, 10, 6))):
        np.testing.assert_allclose(force_parameters(S, S @ lam_true, Wk), lam_true, atol=1e-12)
    P = projector(S, W)
    np.testing.assert_allclose(P @ P, P, atol=1e-12)
    with pytest.raises(ValueError, match="full column rank"):
        weighted_pinv(np.zeros((3, 1)))


def test_selection_matrices_of_a_rotated_planar_contact_frame() -> None:
    """003 P9.10 geometry: task frame rotated by α in the plane; y_c (here local z) force, x_c motion."""
    alpha = 0.7
    S_f, S_v = selection_matrices(rpy_matrix((0.0, -alpha, 0.0)), "z", ROWS)
    np.testing.assert_allclose(S_f[:, 0], [-math.sin(alpha), math.cos(alpha)], atol=1e-15)
    np.testing.assert_allclose(S_v[:, 0], [math.cos(alpha), math.sin(alpha)], atol=1e-15)
    with pytest.raises(ValueError, match="task space"):
        selection_matrices(rpy_matrix((0.3, 0.0, 0.0)), "z", ROWS)


def test_constrained_dynamics_matches_the_kkt_system_and_eq_129(model) -> None:
    """λ of 002 eq. (128) and q̈ of eq. (129) against the augmented (KKT) linear system solved directly."""
    q, qd = np.array([0.4, 0.9]), np.array([0.3, -0.7])
    u = np.array([2.0, -1.0])
    n_vec = np.array([0.0, 0.0, 1.0])  # tip constrained on a horizontal line: h(q) = z_tip - c
    A = (n_vec @ model.jacobian(q)[:3]).reshape(1, 2)
    adq = np.array([n_vec @ model.jacobian_dot_qd(q, qd)[:3]])
    M, nle = model.inertia(q), model.nle(q, qd)
    qdd, lam = constrained_dynamics(M, nle, u, A, adq)
    K = np.block([[M, -A.T], [A, np.zeros((1, 1))]])
    sol = np.linalg.solve(K, np.concatenate([u - nle, -adq]))
    np.testing.assert_allclose(qdd, sol[:2], atol=1e-12)
    np.testing.assert_allclose(lam, sol[2:], atol=1e-12)
    Ap = dynamically_consistent_pinv(A, M)
    qdd_129 = np.linalg.solve(M, (np.eye(2) - A.T @ Ap.T) @ (u - nle) - M @ Ap @ adq)
    np.testing.assert_allclose(qdd, qdd_129, atol=1e-12)


def test_impedance_equilibrium_closed_form() -> None:
    """002 eq. (149): along a wall normal r = (k_m r_d + k_e r_e)/(k_m + k_e), along the wall r = r_d."""
    n = np.array([1.0, 0.0])
    r = impedance_equilibrium(np.diag([400.0, 900.0]), plane_stiffness(n, 5000.0), [1.1, 0.2], [1.0, -3.0])
    np.testing.assert_allclose(r, [(400 * 1.1 + 5000 * 1.0) / 5400, 0.2], atol=1e-15)


def test_expm_matches_the_closed_form_of_a_damped_oscillator() -> None:
    wn, z, t = 10.0, 0.3, 0.37
    E = expm(np.array([[0.0, 1.0], [-wn**2, -2 * z * wn]]) * t)
    wd = wn * math.sqrt(1 - z * z)
    x = math.exp(-z * wn * t) * (math.cos(wd * t) + z * wn / wd * math.sin(wd * t))  # x(0) = 1, v(0) = 0
    assert abs(E[0, 0] - x) < 1e-12


# ------------------------------------------------------------------ registry
def test_interaction_laws_are_registered_cartesian_torque_laws(model) -> None:
    for name in INTERACTION_LAWS:
        law = make_law(name, model)
        assert law.command_mode == "torque" and law.cartesian
        assert law.gains.__dataclass_params__.frozen  # type: ignore[attr-defined]
    ref = Reference(2)
    ref.x = np.zeros(3)
    ref.wrench = np.zeros(5)
    with pytest.raises(ValueError, match="6 entries"):
        make_law("impedance", model).step(0.0, Q0, np.zeros(2), ref)
    ref.wrench = np.array([np.nan] * 6)
    assert not ref.is_finite()


@pytest.mark.parametrize("name", INTERACTION_LAWS)
def test_uses_wrench_says_whether_the_command_depends_on_the_measured_wrench(model, name) -> None:
    """The node pairs states with wrenches only for laws that read them: the flag must be true."""
    outs = []
    for w in (np.zeros(6), np.array([10.0, 0.0, -7.0, 0.0, 0.0, 0.0])):
        law = make_law(name, model)
        ref = Reference(2)
        ref.x = model.fk(Q0)[:3, 3] + 0.01
        ref.wrench = w
        law.step(0.0, Q0, np.zeros(2), ref)
        outs.append(law.step(DT, Q0, np.array([0.1, -0.1]), ref).copy())
    assert (not np.allclose(outs[0], outs[1], atol=1e-9)) == LAWS[name].uses_wrench  # type: ignore[attr-defined]


# ------------------------------------------------------------------ impedance: rest position r_E
@pytest.mark.parametrize("name", ["active_compliance", "impedance_natural", "impedance", "admittance"])
def test_steady_contact_position_is_r_E(model, name) -> None:
    """Against a rotated elastic wall (explicit model) the tip rests at r_E = (K_m + K_e)⁻¹ (K_m r_d + K_e r_e).

    002 eqs. (147)-(149), §17.3.5; K_m = diag(500, 800) N/m, K_e = k_e n nᵀ (stiff only along the
    wall normal), r_d 6 cm behind the wall. The admittance's K_a plays K_m.
    """
    p0 = model.fk(Q0)[:3, 3]
    w = wall(p0, -0.01)  # the tip starts 1 cm inside
    n = w.rotation[:, 2][ROWS]
    r_d = p0 - 0.06 * w.rotation[:, 2]
    km = (500.0, 800.0)
    law = make_law(name, model, LAWS[name].Gains(kp=km))
    res = run(law, Q0, Environment((w,)), 1.5, hold(r_d))
    r_end = model.fk(res["q"][-1])[:3, 3][ROWS]
    r_E = impedance_equilibrium(np.diag(km), plane_stiffness(n, K_E), r_d[ROWS], np.array(w.position)[ROWS])
    assert np.linalg.norm(res["qd"][-1]) < 1e-5  # at rest
    assert np.linalg.norm(r_end - r_E) < R_E_TOL
    # and the contact force is the environment's K_e (r_e - r_E) along the normal
    np.testing.assert_allclose(res["force"][-1][ROWS], K_E * (n @ (np.array(w.position)[ROWS] - r_E)) * n, atol=0.5)


def test_iiwa7_impedance_rests_at_r_E_on_a_table() -> None:
    """7-DOF arm, 3-D position impedance (K_m = 500 N/m each axis) pressing 5 cm into a table of 5000 N/m:
    the tool rests at r_E of 002 eq. (149) (the redundancy is damped in the null space of J)."""
    arm = RobotModel.from_robot("iiwa7")
    q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0])
    p0 = arm.fk(q0)[:3, 3]
    table = Surface("table", "plane", position=(0.0, 0.0, p0[2] - 0.01), stiffness=K_E, damping=50.0)
    r_d = p0 - np.array([0.0, 0.0, 0.05])
    law = make_law("impedance", arm, LAWS["impedance"].Gains(kp=(500.0,)))
    ref = Reference(7)
    ref.x = r_d.copy()
    env = Environment((table,), (ContactPoint(arm.ee_frame),))
    with Simulation(load_robot_spec("iiwa7").urdf_path, initial_position=q0, environment=env,
                    ft_sensor=ForceTorqueSensor(arm.ee_frame)) as sim:
        for _ in range(1200):
            ref.wrench = sim.ft_wrench()
            sim.step(law.step(sim.t, sim.q, sim.qd, ref))
        q_end = sim.q.copy()
    r_E = impedance_equilibrium(500.0 * np.eye(3), plane_stiffness([0.0, 0.0, 1.0], K_E), r_d,
                                np.array(table.position))
    assert np.linalg.norm(arm.fk(q_end)[:3, 3] - r_E) < R_E_TOL


# ------------------------------------------------------------------ impedance: free-space dynamics
def fit_second_order(e: np.ndarray, dt: float) -> tuple[float, float]:
    """ω_n, ζ of a sampled free response e_k of ë + 2ζω_n ė + ω_n² e = 0.

    Least-squares fit of e_{k+2} = a1 e_{k+1} + a2 e_k (exact for the sampled solution of a
    second-order system), poles z = roots(1, -a1, -a2), s = ln(z)/dt, ω_n = |s|, ζ = -Re(s)/|s|.
    """
    X = np.column_stack([e[1:-1], e[:-2]])
    a1, a2 = np.linalg.lstsq(X, e[2:], rcond=None)[0]
    z = np.roots([1.0, -a1, -a2]).astype(complex)
    s = np.log(z[0]) / dt
    return float(abs(s)), float(-s.real / abs(s))


def test_impedance_free_space_step_response_has_the_designed_wn_and_zeta(model) -> None:
    """002 eq. (141) in free space: M_m ë + D_m ė + K_m e = 0 per axis; fitted ω_n, ζ = the designed ones (5 %)."""
    wn, zeta = (10.0, 14.0), (0.5, 0.3)
    mass = (2.0, 3.0)
    km = tuple(m * w**2 for m, w in zip(mass, wn))
    dm = tuple(2 * z * m * w for m, w, z in zip(mass, wn, zeta))
    law = make_law("impedance", model, LAWS["impedance"].Gains(mass=mass, kp=km, kd=dm))
    p0 = model.fk(Q0)[:3, 3]
    r_d = p0 + np.array([0.02, 0.0, -0.015])
    res = run(law, Q0, None, 1.0, hold(r_d))
    r = np.array([model.fk(q)[:3, 3] for q in res["q"]])
    for i, row in enumerate(ROWS):
        w_fit, z_fit = fit_second_order(r[:, row] - r_d[row], DT)
        assert abs(w_fit - wn[i]) < 0.05 * wn[i], (row, w_fit)
        assert abs(z_fit - zeta[i]) < 0.05 * zeta[i], (row, z_fit)


# ------------------------------------------------------------------ hybrid force/velocity (003 P9.10)
def p910_start() -> np.ndarray:
    """Joint angles with the tip at o_e(0) = [1, 0] (elbow below the line), L1 = 1, L2 = 0.6 m."""
    c2 = (1.0 - 1.0 - 0.36) / (2 * 0.6)
    q2 = -math.acos(c2)
    return np.array([-math.atan2(0.6 * math.sin(q2), 1.0 + 0.6 * math.cos(q2)), q2])


P910_ALPHA = math.pi / 4  # angle of the plane (003's text lost it; its Fig. S9.6 shows about 45-50 deg)
P910_V = 0.1  # desired speed along x_c [m/s], reached with a 0.5 s cosine ramp
P910_RAMP = 0.5


def p910_velocity(t: float, ref: Reference) -> None:
    a = P910_ALPHA
    x_c = np.array([math.cos(a), 0.0, math.sin(a)])
    if t < P910_RAMP:
        v = 0.5 * P910_V * (1 - math.cos(math.pi * t / P910_RAMP))
        acc = 0.5 * P910_V * math.pi / P910_RAMP * math.sin(math.pi * t / P910_RAMP)
    else:
        v, acc = P910_V, 0.0
    ref.xd[:] = v * x_c
    ref.xdd[:] = acc * x_c


def test_hybrid_force_velocity_003_p9_10(model) -> None:
    """003 P9.10: tip on the plane at o_e(0) = [1, 0], velocity along x_c, λ_d = -50 N along y_c.

    k_Pν = 16, k_Iν = 100, k_Dλ = 16, k_Pλ = 100; plane stiffness 5000 N/m (no damping). The
    force reaches -50 N within 1 % at steady state (t >= 1.5 s), the velocity error along the
    surface stays below 2e-3 m/s after the transient (t >= 1 s), and the tip sinks into the plane
    by the environment's compliance only: δ = 50 / k_e.
    """
    q0 = p910_start()
    np.testing.assert_allclose(model.fk(q0)[:3, 3], [1.0, 0.0, 0.0], atol=1e-12)
    plane = Surface("plane", "plane", position=(1.0, 0.0, 0.0), rpy=(0.0, -P910_ALPHA, 0.0), stiffness=K_E)
    g = LAWS["hybrid_force_velocity"].Gains(contact_rpy=(0.0, -P910_ALPHA, 0.0), force_axes="z", force=(-50.0,),
                                            stiffness=K_E, kp_v=16.0, ki_v=100.0, kd_f=16.0, kp_f=100.0)
    law = make_law("hybrid_force_velocity", model, g)
    res = run(law, q0, Environment((plane,)), 2.5, p910_velocity)
    t = res["t"]
    n = plane.rotation[:, 2]
    x_c = plane.rotation[:, 0]
    lam = -(res["force"] @ n)  # h_e = -F_r along y_c
    assert np.all(np.abs(lam[t >= 1.5] + 50.0) < 0.5)
    v = np.array([model.jacobian(q)[:3] @ qd for q, qd in zip(res["q"], res["qd"])]) @ x_c
    v_d = np.array([P910_V if tt >= P910_RAMP else 0.5 * P910_V * (1 - math.cos(math.pi * tt / P910_RAMP))
                    for tt in t])
    assert np.abs(v_d - v)[t >= 1.0].max() < 2e-3
    r_end = model.fk(res["q"][-1])[:3, 3]
    depth = -float(n @ (r_end - np.array(plane.position)))
    assert abs(depth - 50.0 / K_E) < 1e-4  # 1 % of the 1 cm compliance
    assert np.abs(res["u"]).max() < 100.0  # within the URDF effort limit


def test_hybrid_velocity_from_gains_equals_velocity_from_the_reference(model) -> None:
    """gains.velocity with its cosine ramp gives the same commands as the same profile in ref.xd/xdd."""
    base = {"contact_rpy": (0.0, -P910_ALPHA, 0.0), "force": (-50.0,)}
    G = LAWS["hybrid_force_velocity"].Gains
    by_ref = make_law("hybrid_force_velocity", model, G(**base))
    by_gains = make_law("hybrid_force_velocity", model, G(**base, velocity=(P910_V,), ramp_s=P910_RAMP))
    rng = np.random.default_rng(4)
    r1, r2 = Reference(2), Reference(2)
    r1.x = r2.x = np.zeros(3)
    for k in range(700):
        t = k * DT
        q, qd = p910_start() + rng.uniform(-0.05, 0.05, 2), rng.uniform(-0.2, 0.2, 2)
        r1.wrench = r2.wrench = rng.uniform(-60, 60, 6)
        p910_velocity(t, r1)
        np.testing.assert_allclose(by_ref.step(t, q, qd, r1), by_gains.step(t, q, qd, r2), atol=1e-9)


def test_hybrid_with_a_one_sample_old_wrench_still_settles(model) -> None:
    """A controller that pairs each state with the previous state's wrench (1 ms late, no stamp match)
    still brings the force to -50 N within 1 %: the delay is 1/60 of the force loop's time constant."""
    q0 = p910_start()
    plane = Surface("plane", "plane", position=(1.0, 0.0, 0.0), rpy=(0.0, -P910_ALPHA, 0.0), stiffness=K_E)
    law = make_law("hybrid_force_velocity", model, LAWS["hybrid_force_velocity"].Gains(
        contact_rpy=(0.0, -P910_ALPHA, 0.0), force=(-50.0,), velocity=(P910_V,), ramp_s=P910_RAMP))
    ref = Reference(2)
    ref.x = np.zeros(3)
    with Simulation(URDF, initial_position=q0, environment=Environment((plane,)),
                    ft_sensor=ForceTorqueSensor("tip")) as sim:
        old = sim.ft_wrench()
        for _ in range(2000):
            ref.wrench = old
            old = sim.ft_wrench()
            sim.step(law.step(sim.t, sim.q, sim.qd, ref))
        lam = -float(sum(c.force for c in sim.current_contacts()) @ plane.rotation[:, 2])
    assert abs(lam + 50.0) < 0.5


# ------------------------------------------------------------------ admittance model
def test_admittance_reference_is_displaced_as_the_model_predicts(model) -> None:
    """A constant measured force F: e_c(t) = F/K_a [1 - e^{-ζω t} (cos ω_d t + ζω/ω_d sin ω_d t)] at every sample."""
    mass, kd, kp = (2.0, 4.0), (12.0, 20.0), (200.0, 100.0)
    law = make_law("admittance", model, LAWS["admittance"].Gains(mass=mass, kd=kd, kp=kp))
    q = Q0
    R = model.fk(q)[:3, :3]
    F_world = np.array([3.0, 0.0, -5.0])
    ref = Reference(2)
    ref.x = model.fk(q)[:3, 3].copy()
    ref.wrench = np.concatenate([R.T @ F_world, np.zeros(3)])  # sensor frame = tip frame
    for k in range(800):
        law.step(k * DT, q, np.zeros(2), ref)
        t = k * DT
        for i, row in enumerate(ROWS):
            wn = math.sqrt(kp[i] / mass[i])
            z = kd[i] / (2 * math.sqrt(kp[i] * mass[i]))
            wd = wn * math.sqrt(1 - z * z)
            e = F_world[row] / kp[i] * (1 - math.exp(-z * wn * t) * (math.cos(wd * t) + z * wn / wd * math.sin(wd * t)))
            # the model is discretised exactly (force held over each period): round-off only
            assert abs(law.e_c[i] - e) < 1e-9, (k, row)


# ------------------------------------------------------------------ force loops
@pytest.mark.parametrize("name,extra", [
    ("force_control", {"inner": "position"}),
    ("force_control", {"inner": "velocity", "kf": (0.002,), "ki": (0.0,), "kd": (50.0,)}),
    ("parallel_force_position", {}),
])
def test_force_loops_reach_the_desired_force_on_the_wall(model, name, extra) -> None:
    """PI force loop with an inner position loop, P force loop with an inner velocity loop, parallel control:
    at rest on an elastic wall the force on the environment is f_d (along the normal; zero along the wall)."""
    p0 = model.fk(Q0)[:3, 3]
    w = wall(p0, 0.01, pitch=-math.pi / 2, damping=50.0)  # wall normal -x, 1 cm ahead of the tip
    g = LAWS[name].Gains(force=(20.0, 0.0), **extra)
    law = make_law(name, model, g)
    res = run(law, Q0, Environment((w,)), 2.0, hold(p0))
    h_e = -res["force"][-1][ROWS]
    np.testing.assert_allclose(h_e, [20.0, 0.0], atol=0.2)  # 1 % of f_d
    assert np.linalg.norm(res["qd"][-1]) < 1e-3


def test_force_via_impedance_model_reaches_the_desired_force(model) -> None:
    """002 §18.3: along the normal m_m x̃̈ + d_m x̃̇ + k_e x̃ = f_d, so λ -> f_d at rest; along the wall r -> r_d."""
    p0 = model.fk(Q0)[:3, 3]
    w = wall(p0, 0.005, pitch=-math.pi / 2 + 0.3)
    g = LAWS["force_impedance"].Gains(contact_rpy=w.rpy, force=(-30.0,))
    law = make_law("force_impedance", model, g)
    res = run(law, Q0, Environment((w,)), 2.0, hold(p0))
    n = w.rotation[:, 2]
    assert abs(-(res["force"][-1] @ n) + 30.0) < 0.3  # 1 %
    r_end = model.fk(res["q"][-1])[:3, 3]
    assert abs(w.rotation[:, 0] @ (r_end - p0)) < 1e-4  # along the surface at r_d


# ------------------------------------------------------------------ contact never made
E = math.e
NEVER_MADE = [
    # (law, gains, speed bound [m/s], position drift bound [m] or None)
    # PI into an inner position loop: r_F saturates at max_offset = 0.1 m, a step the critically damped
    # inner loop (ω = 50 rad/s) follows with a peak speed of max_offset ω / e
    ("force_control", {"force": (40.0, 0.0)}, 0.1 * 50.0 / E + 0.01, 0.1 + 1e-3),
    ("parallel_force_position", {"force": (40.0, 0.0)}, 0.1 * 50.0 / E + 0.01, 0.1 + 1e-3),
    # inner velocity loop: v_F saturates at max_speed = 0.1 m/s (the position then drifts at that speed)
    ("force_control", {"force": (40.0, 0.0), "inner": "velocity", "kf": (0.01,)}, 0.1 + 1e-3, None),
    # hybrid: approach speed (k_Pλ / (k_e k_Dλ)) |λ_d| = 100 * 40 / (5000 * 16) = 0.05 m/s
    ("hybrid_force_velocity", {"contact_rpy": (0.0, -math.pi / 2, 0.0), "force": (-40.0,)}, 0.05 + 1e-3, None),
    # impedance model: approach speed |f_d| / d_m = 40 / 200 = 0.2 m/s
    ("force_impedance", {"contact_rpy": (0.0, -math.pi / 2, 0.0), "force": (-40.0,)}, 0.2 + 1e-3, None),
]


@pytest.mark.parametrize("name,gains,speed_bound,drift_bound", NEVER_MADE)
def test_contact_never_made_keeps_the_commands_bounded(model, name, gains, speed_bound, drift_bound) -> None:
    """No surface where the law pushes (+x): the force loop saturates (anti-windup) or approaches at a
    bounded speed; the commands stay within the URDF effort limit."""
    law = make_law(name, model, LAWS[name].Gains(**gains))
    q0 = p910_start()  # tip at (1, 0): 0.6 m of reach left along +x
    p0 = model.fk(q0)[:3, 3]
    res = run(law, q0, None, 1.5, hold(p0))
    assert np.all(np.isfinite(res["u"]))
    assert np.abs(res["u"]).max() < 100.0  # the URDF effort limit: never clamped
    speed = np.array([np.linalg.norm(model.jacobian(q)[:3] @ qd) for q, qd in zip(res["q"], res["qd"])])
    assert speed.max() < speed_bound
    if drift_bound is not None:
        r = np.array([model.fk(q)[:3, 3] for q in res["q"]])
        assert np.abs(r[:, 0] - p0[0]).max() < drift_bound
    if name in ("force_control", "parallel_force_position"):
        assert law.status()["saturated_steps"] > 0  # reported (the node puts it in /diagnostics)


def test_contact_lost_at_the_edge_of_a_box_keeps_the_commands_bounded(model) -> None:
    """Hybrid control sliding along the top of a box (0.1 m/s, -50 N) runs off its edge at x = 1.1 m:
    the force drops to zero and the tip then moves down at the hybrid law's bounded approach speed
    (k_Pλ / (k_e k_Dλ)) |λ_d| = 0.0625 m/s, commands within the effort limits."""
    q0 = p910_start()  # tip at (1, 0, 0), on the box's top face
    box = Surface("box", "box", position=(0.9, 0.0, -0.1), size=(0.4, 0.4, 0.2), stiffness=K_E)
    law = make_law("hybrid_force_velocity", model, LAWS["hybrid_force_velocity"].Gains(
        force=(-50.0,), velocity=(P910_V,), ramp_s=P910_RAMP))
    res = run(law, q0, Environment((box,)), 2.5, hold(model.fk(q0)[:3, 3]))
    x = np.array([model.fk(q)[0, 3] for q in res["q"]])
    off = x > 1.1 + 0.02  # well past the edge
    assert off.any() and np.all(np.linalg.norm(res["force"][off], axis=1) == 0.0)
    on = (res["t"] > 1.0) & (x < 1.09)
    assert np.all(np.abs(res["force"][on][:, 2] - 50.0) < 0.5)  # pressing with 50 N while on the box
    vz = np.array([(model.jacobian(q)[:3] @ qd)[2] for q, qd in zip(res["q"], res["qd"])])
    # off the box the normal velocity obeys v̇ = 16 (-0.0625 - v): first order, it approaches -0.0625 m/s
    # from above without overshoot (measured max 0.0624999); 1e-4 m/s for the edge's transient
    assert np.abs(vz).max() < 0.0625 + 1e-4
    assert np.abs(res["u"]).max() < 100.0


def _rodrigues(w: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(w))
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / th
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


def test_rotation_log_inverts_rodrigues() -> None:
    rng = np.random.default_rng(2)
    for th in (1e-8, 1e-3, 0.7, 2.5, math.pi - 1e-6):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        np.testing.assert_allclose(rotation_log(_rodrigues(th * u)), th * u, atol=1e-6 if th > 3 else 1e-12)


def test_pose_impedance_rests_where_stiffness_balances_the_measured_wrench() -> None:
    """iiwa7, 6-D impedance, a constant external wrench (F, μ) applied at the tool by the simulator and
    measured exactly: at rest r = r_d + F / K_m and R = exp([μ / K_o]x) R_d (002 eq. (141) in
    translation and rotation, R_d the tool's initial orientation)."""
    arm = RobotModel.from_robot("iiwa7")
    q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0])
    T0 = arm.fk(q0)
    law = make_law("impedance_pose", arm, LAWS["impedance_pose"].Gains(kp=(500.0,), kp_rot=(50.0,)))
    F, mu = np.array([10.0, -5.0, 8.0]), np.array([1.0, 2.0, -1.5])
    ref = Reference(7)
    ref.x = T0[:3, 3].copy()
    with Simulation(load_robot_spec("iiwa7").urdf_path, initial_position=q0) as sim:
        sim.set_wrench("push", ExternalWrench(arm.ee_frame, tuple(F), torque=tuple(mu)))  # world frame, at the origin
        for _ in range(1500):
            R = arm.fk(sim.q)[:3, :3]
            ref.wrench = np.concatenate([R.T @ F, R.T @ mu])  # an exact sensor in the tool frame
            sim.step(law.step(sim.t, sim.q, sim.qd, ref))
        T = arm.fk(sim.q)
        assert np.linalg.norm(sim.qd) < 1e-4
    np.testing.assert_allclose(T[:3, 3], T0[:3, 3] + F / 500.0, atol=R_E_TOL)
    np.testing.assert_allclose(T[:3, :3], _rodrigues(mu / 50.0) @ T0[:3, :3], atol=1e-4)


def test_planar_3r_force_control_with_inner_position_loop_reaches_the_desired_force() -> None:
    """Redundant planar_3r (3 joints, 2 task rows, self-motion damped): the PI force loop with an inner
    position loop brings the force on a wall to f_d (1 %) and the tip to rest (003 ch. 9)."""
    arm = RobotModel.from_robot("planar_3r")
    q0 = np.array([0.4, -0.5, -0.4])
    p0 = arm.fk(q0)[:3, 3]
    w = wall(p0, 0.01, pitch=-math.pi / 2, damping=50.0)  # wall normal -x, 1 cm ahead of the tip
    law = make_law("force_control", arm, LAWS["force_control"].Gains(force=(15.0, 0.0)))
    ref = Reference(3)
    ref.x = p0.copy()
    with Simulation(load_robot_spec("planar_3r").urdf_path, initial_position=q0, environment=Environment((w,)),
                    ft_sensor=ForceTorqueSensor(arm.ee_frame)) as sim:
        for _ in range(2000):
            ref.wrench = sim.ft_wrench()
            sim.step(law.step(sim.t, sim.q, sim.qd, ref))
        f = sum((c.force for c in sim.current_contacts()), np.zeros(3))
        qd = sim.qd.copy()
    np.testing.assert_allclose(-f[ROWS], [15.0, 0.0], atol=0.15)
    assert np.linalg.norm(qd) < 1e-3


def test_impedance_frame_rotates_the_gains_and_rejects_frames_leaving_the_task_plane(model) -> None:
    """gains.frame_rpy (003 P9.3, impedance in a rotated frame): K_m = R_i diag(kp) R_iᵀ on the task rows, an
    isotropic impedance is frame-independent, and a frame that tilts the planar arm's x-z plane is an error."""
    pitch = -math.pi / 4
    g = LAWS["impedance"].Gains(frame_rpy=(0.0, pitch, 0.0), mass=(5.0, 5.0), kp=(5000.0, 500.0), kd=(150.0, 50.0))
    law = make_law("impedance", model, g)
    R = rpy_matrix((0.0, pitch, 0.0))[np.ix_(ROWS, ROWS)]
    np.testing.assert_allclose(law.K_m, R @ np.diag([5000.0, 500.0]) @ R.T, atol=1e-9)
    # x_c = the frame's local x, in the task rows: a displacement along it meets 5000 N/m
    x_c = rpy_matrix((0.0, pitch, 0.0))[:, 0][ROWS]
    np.testing.assert_allclose(law.K_m @ x_c, 5000.0 * x_c, atol=1e-9)
    iso = {"mass": (5.0,), "kp": (500.0,), "kd": (50.0,)}
    ref = Reference(2)
    ref.x = model.fk(Q0)[:3, 3] + np.array([0.01, 0.0, -0.02])
    ref.wrench = np.array([1.0, 0.0, -2.0, 0.0, 0.0, 0.0])
    a = make_law("impedance", model, LAWS["impedance"].Gains(frame_rpy=(0.0, pitch, 0.0), **iso))
    b = make_law("impedance", model, LAWS["impedance"].Gains(**iso))
    qd = np.array([0.1, -0.2])
    np.testing.assert_allclose(a.step(0.0, Q0, qd, ref), b.step(0.0, Q0, qd, ref), atol=1e-9)
    with pytest.raises(ValueError, match="frame_rpy"):
        make_law("impedance", model, LAWS["impedance"].Gains(frame_rpy=(0.3, 0.0, 0.0)))
