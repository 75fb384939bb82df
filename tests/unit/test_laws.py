"""Control laws against closed forms, on a pure closed-loop simulation with the model's forward dynamics.

The plant is the exact planar_2r model integrated with RK4 at 1 kHz, the command held constant
over each step (zero-order hold, like the lockstep simulator). Equations: 002 sections 10-15.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest

from rc2_control.laws import LAWS, Law, Reference, clamp, make_law, per_joint, register
from rc2_control.laws.adaptive import slotine_li_regressor
from rc2_control.laws.regulation import IlcGains, PdGains, PidGains, gravity_gradient_bound, gravity_gradient_estimate
from rc2_control.laws.robust import RobustGains, lyapunov_q
from rc2_control.laws.tracking import TrackingGains
from rc2_control.model import RobotModel

DT = 1e-3  # control and integration period [s] (1 kHz, as in the scenarios)
ISSUE_LAWS = ("zero", "gravity_compensation", "pd", "pd_gravity_setpoint", "pd_gravity_approx", "pd_gravity", "pid",
              "pid_saturated", "ilc_gravity", "feedforward_pd", "feedforward_variable_pd", "computed_torque",
              "computed_torque_pid", "passivity", "robust", "adaptive", "cartesian_pd", "cartesian_pd_variant",
              "cartesian_fl")


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


RefFn = Callable[[float, Reference], None]


def simulate(plant: RobotModel, law: Law, ref_fn: RefFn, q0, qd0, duration: float, friction=(0.0, 0.0),
             limit: np.ndarray | None = None):
    """Closed loop: law at each step k (t = k DT), command held, plant RK4. Returns t, q, qd, u arrays."""
    n = plant.nv
    fv = np.asarray(friction, dtype=float)
    q, qd = np.array(q0, dtype=float), np.array(qd0, dtype=float)
    ref = Reference(n)
    steps = round(duration / DT)
    T, Q, QD, U = np.zeros(steps + 1), np.zeros((steps + 1, n)), np.zeros((steps + 1, n)), np.zeros((steps + 1, n))

    def f(x_q, x_qd, u):
        return x_qd, plant.forward_dynamics(x_q, x_qd, u - fv * x_qd)

    for k in range(steps + 1):
        t = k * DT
        ref_fn(t, ref)
        u = law.step(t, q, qd, ref).copy()
        if limit is not None:
            u, _ = clamp(u, limit)
        T[k], Q[k], QD[k], U[k] = t, q, qd, u
        if k == steps:
            break
        k1 = f(q, qd, u)
        k2 = f(q + 0.5 * DT * k1[0], qd + 0.5 * DT * k1[1], u)
        k3 = f(q + 0.5 * DT * k2[0], qd + 0.5 * DT * k2[1], u)
        k4 = f(q + DT * k3[0], qd + DT * k3[1], u)
        q = q + DT / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + DT / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return T, Q, QD, U


def setpoint(qd_: np.ndarray) -> RefFn:
    def fn(t: float, ref: Reference) -> None:
        ref.set_joint(qd_)
    return fn


def sinusoid(amp=(0.5, 0.4), freq=(0.5, 0.8), offset=(0.2, 0.3)) -> RefFn:
    a, w, c = np.array(amp), 2 * np.pi * np.array(freq), np.array(offset)

    def fn(t: float, ref: Reference) -> None:
        ref.set_joint(c + a * np.sin(w * t), a * w * np.cos(w * t), -a * w**2 * np.sin(w * t))
    return fn


# ------------------------------------------------------------------ registry and interface
def test_every_issue_law_is_registered_with_valid_default_gains(model) -> None:
    missing = [n for n in ISSUE_LAWS if n not in LAWS]
    assert not missing
    for name in ISSUE_LAWS:
        law = make_law(name, model)
        assert law.name == name
        assert law.command_mode == "torque"
        assert dataclasses.is_dataclass(law.Gains)
        assert law.gains.__dataclass_params__.frozen  # type: ignore[attr-defined]


def test_registry_refuses_a_second_class_under_a_taken_name() -> None:
    with pytest.raises(ValueError, match="registered twice"):
        @register("pd")
        class Other(Law):
            pass


def test_unknown_law_and_bad_gain_sizes_are_clear_errors(model) -> None:
    with pytest.raises(ValueError, match="unknown control law 'nope'"):
        make_law("nope", model)
    with pytest.raises(ValueError, match=r"gains\.kp: expected 1 or 2"):
        make_law("pd", model, PdGains(kp=(1.0, 2.0, 3.0)))
    with pytest.raises(ValueError, match="below its minimum"):
        make_law("pd", model, PdGains(kp=(-1.0,)))
    with pytest.raises(TypeError, match="needs gains of type"):
        make_law("pd", model, PidGains())
    np.testing.assert_array_equal(per_joint((3.0,), 4), [3.0] * 4)


@pytest.mark.parametrize("name", [n for n in ISSUE_LAWS if n not in ("zero", "gravity_compensation")])
def test_wrong_size_reference_raises(model, name) -> None:
    """A reference of the wrong size is a ValueError inside the law (the node validates references before;
    zero and gravity compensation use no reference)."""
    law = make_law(name, model)
    ref = Reference(3)
    ref.x = np.zeros(2)
    with pytest.raises(ValueError):
        law.step(0.0, np.zeros(2), np.zeros(2), ref)


@pytest.mark.parametrize("name", [n for n in ISSUE_LAWS if n != "zero"])
def test_wrong_size_state_raises(model, name) -> None:
    law = make_law(name, model)
    ref = Reference(2)
    ref.x = np.zeros(3)
    with pytest.raises(ValueError):
        law.step(0.0, np.zeros(3), np.zeros(3), ref)


def test_reference_finiteness_check() -> None:
    ref = Reference.hold([0.0, 1.0])
    assert ref.is_finite()
    ref.qd[1] = np.nan
    assert not ref.is_finite()
    ref = Reference.hold([0.0, 1.0])
    ref.x = np.array([np.inf, 0, 0])
    assert not ref.is_finite()


def test_clamp_counts_and_saturates() -> None:
    u, n = clamp(np.array([150.0, -20.0, -300.0]), np.array([100.0, 100.0, 100.0]))
    np.testing.assert_array_equal(u, [100.0, -20.0, -100.0])
    assert n == 2


# ------------------------------------------------------------------ regulation
GRAVITY_TOL = 1e-12  # same model, same formula: exact up to rounding


def test_gravity_compensation_keeps_the_arm_still(model) -> None:
    """001 Task 1: exact gravity compensation from q = (0, 0) at rest: the arm does not move."""
    law = make_law("gravity_compensation", model)
    _, Q, _, U = simulate(model, law, setpoint(np.zeros(2)), [0.0, 0.0], [0.0, 0.0], 1.0)
    STILL_TOL = 1e-9  # RK4 of an exactly balanced arm: only rounding drifts [rad]
    assert np.abs(Q).max() < STILL_TOL
    np.testing.assert_allclose(U[0], model.gravity(np.zeros(2)), atol=GRAVITY_TOL)


def test_pd_gravity_lyapunov_function_is_non_increasing(model) -> None:
    """002 eqs. (69)-(70), (93): V = ½ qdᵀ M qd + ½ eᵀ Kp e has V̇ = -qdᵀ Kd qd <= 0; regulation to q_d."""
    kp, kd = np.array([100.0, 100.0]), np.array([20.0, 20.0])
    law = make_law("pd_gravity", model, PdGains(kp=tuple(kp), kd=tuple(kd)))
    q_des = np.array([0.8, -0.6])
    _, Q, QD, _ = simulate(model, law, setpoint(q_des), [0.0, 0.0], [0.0, 0.0], 4.0)
    V = np.array([0.5 * qd @ model.inertia(q) @ qd + 0.5 * (q_des - q) @ (kp * (q_des - q)) for q, qd in zip(Q, QD)])
    # Zero-order hold adds at most ~ |qd| |Δu| per step; measured increases are < 1e-6 V0.
    V_INCREASE_TOL = 1e-5 * V[0]
    assert np.diff(V).max() < V_INCREASE_TOL
    REG_TOL = 1e-3  # issue 4: regulation to within 1e-3 rad
    assert np.abs(Q[-1] - q_des).max() < REG_TOL


def test_pd_gravity_setpoint_converges_when_kp_exceeds_alpha(model) -> None:
    """002 eq. (78), Th. 2: λ_min(Kp) > α gives GAS of (q_d, 0)."""
    alpha = gravity_gradient_bound(model)
    kp = 3.0 * alpha
    law = make_law("pd_gravity_setpoint", model, PdGains(kp=(kp,), kd=(12.0,)))
    q_des = np.array([1.0, 0.5])
    _, Q, _, _ = simulate(model, law, setpoint(q_des), [-1.0, 0.0], [0.0, 0.0], 5.0)
    REG_TOL = 1e-3  # exponential convergence; 5 s are > 10 time constants here [rad]
    assert np.abs(Q[-1] - q_des).max() < REG_TOL


def _pd_equilibrium(model: RobotModel, kp: np.ndarray, q_des: np.ndarray, gravity_of) -> np.ndarray:
    """Newton solve of Kp (q_d - q) = g(q) - ĝ(q) (002 sections 10 and 10.2)."""
    q = q_des.copy()
    for _ in range(50):
        r = kp * (q_des - q) - gravity_of(q)
        h = 1e-7
        Jr = np.column_stack([(kp * (q_des - (q + h * e)) - gravity_of(q + h * e) - r) / h for e in np.eye(2)])
        q = q - np.linalg.solve(Jr, r)
    return q


def test_pd_without_gravity_settles_where_kp_e_equals_g(model) -> None:
    """002 eq. (75): with gravity, the PD steady state solves Kp e = g(q) (numerically, from the model)."""
    kp = np.array([200.0, 100.0])
    law = make_law("pd", model, PdGains(kp=tuple(kp), kd=(30.0,)))
    q_des = np.array([0.5, 0.3])
    _, Q, _, _ = simulate(model, law, setpoint(q_des), [0.5, 0.3], [0.0, 0.0], 6.0)
    q_eq = _pd_equilibrium(model, kp, q_des, model.gravity)
    EQ_TOL = 1e-4  # after 6 s the residual transient is e^-(~10) of the initial offset [rad]
    np.testing.assert_allclose(Q[-1], q_eq, atol=EQ_TOL)
    assert np.abs(q_eq - q_des).min() > 10 * EQ_TOL  # the error is real, not a tolerance artefact


def test_pd_gravity_approx_settles_where_kp_e_equals_the_gravity_estimate_error(model) -> None:
    """002 eq. (79): with an approximate ĝ (believed masses x0.7) the equilibrium solves Kp e = g(q) - ĝ(q);
    with the exact ĝ = g the same law (eq. (93)) settles at q_d."""
    kp = np.array([200.0, 100.0])
    gains = PdGains(kp=tuple(kp), kd=(30.0,))
    believed = model.with_mass_scale(0.7)
    q_des = np.array([0.5, 0.3])
    _, Q_approx, _, _ = simulate(model, make_law("pd_gravity_approx", believed, gains), setpoint(q_des),
                                 q_des, [0.0, 0.0], 6.0)
    _, Q_exact, _, _ = simulate(model, make_law("pd_gravity_approx", model, gains), setpoint(q_des),
                                q_des, [0.0, 0.0], 6.0)
    q_eq = _pd_equilibrium(model, kp, q_des, lambda q: model.gravity(q) - believed.gravity(q))
    EQ_TOL = 1e-4  # as in the PD test: after 6 s the transient is e^-(~10) of the initial offset [rad]
    np.testing.assert_allclose(Q_approx[-1], q_eq, atol=EQ_TOL)
    np.testing.assert_allclose(Q_exact[-1], q_des, atol=EQ_TOL)
    assert np.abs(q_eq - q_des).max() > 30 * EQ_TOL  # 30 % of g uncompensated: a real offset, ~0.3 of the PD one
    q_pd = _pd_equilibrium(model, kp, q_des, model.gravity)
    np.testing.assert_allclose(q_eq - q_des, 0.3 * (q_pd - q_des), rtol=0.1)  # g - ĝ = 0.3 g: ~linear in Kp⁻¹ g


@pytest.mark.parametrize("name", ["pid", "pid_saturated"])
def test_pid_removes_the_gravity_error(model, name) -> None:
    """002 eqs. (80)-(81): the integral term recovers the error of an uncompensated PD."""
    law = make_law(name, model, PidGains(kp=(200.0, 100.0), kd=(30.0,), ki=(200.0,), i_limit=(50.0,)))
    q_des = np.array([0.5, 0.3])
    _, Q, _, _ = simulate(model, law, setpoint(q_des), [0.5, 0.3], [0.0, 0.0], 8.0)
    PID_TOL = 1e-3  # issue 4: the PID removes the error (to the regulation tolerance) [rad]
    assert np.abs(Q[-1] - q_des).max() < PID_TOL


def test_pid_anti_windup_bounds_the_integral(model) -> None:
    """Saturated actuators: the integral term stays within i_limit and stops growing while saturated."""
    law = make_law("pid", model, PidGains(kp=(1.0,), kd=(1.0,), ki=(1e4,), i_limit=(30.0,)))
    limit = model.effort_limit
    simulate(model, law, setpoint(np.array([3.0, 3.0])), [0.0, 0.0], [0.0, 0.0], 0.2, limit=limit)
    assert np.abs(law.integral).max() <= 30.0


def test_pid_conditional_integration_stops_winding_up_a_saturated_joint(model) -> None:
    """With the clamp out of the way (huge i_limit), only conditional integration can keep the integral
    from growing while Kp e alone already exceeds the effort limit in the direction of the error."""
    law = make_law("pid", model, PidGains(kp=(1000.0,), kd=(0.0,), ki=(1e4,), i_limit=(1e12,)))
    q = np.array([0.0, 0.0])
    ref = Reference(2)
    ref.set_joint(np.array([3.0, 3.0]))  # Kp e = 3000 N m >> 100 N m effort limit
    for k in range(100):
        law.step(k * 1e-3, q, np.zeros(2), ref)
    # without it the integral would be Ki e t = 1e4 * 3 * 0.1 = 3000 N m
    assert np.abs(law.integral).max() == 0.0


def test_gravity_gradient_bound_matches_closed_form_for_planar_2r(model) -> None:
    """α = max ||∂g/∂q|| (002 eq. (76)); planar_2r: g1 = a c1 + b c12, g2 = b c12, a = (m1 rc1 + m2 L1) g0,
    b = m2 rc2 g0 (parameters from config/robots/planar_2r.urdf). The maximum is at s1 = s12 = ±1, where
    ||[[a + b, b], [b, b]]||₂ = 18.2248; the certified bound equals it, the sampled estimate falls short."""
    g0 = 9.81
    a, b = (1.0 * 0.5 + 1.0 * 1.0) * g0, 1.0 * 0.3 * g0
    grid = np.linspace(-np.pi, np.pi, 181)
    best = 0.0
    for q1 in grid:
        for q2 in grid:
            s1, s12 = np.sin(q1), np.sin(q1 + q2)
            best = max(best, np.linalg.norm([[-a * s1 - b * s12, -b * s12], [-b * s12, -b * s12]], 2))
    closed = float(np.linalg.norm([[a + b, b], [b, b]], 2))
    assert best == pytest.approx(closed, rel=1e-12)  # the grid holds the maximiser (q1 = pi/2, q2 = 0)
    assert closed == pytest.approx(18.2248, abs=1e-4)  # issue 11
    bound = gravity_gradient_bound(model)
    assert bound >= closed * (1 - 1e-12)  # certified: never below the true maximum
    assert bound <= closed * (1 + 1e-12)  # and exact for a planar arm
    SAMPLING_TOL = 0.02  # random sampling of a smooth maximum: within 2 % below the grid value
    est = gravity_gradient_estimate(model, samples=300)
    assert closed * (1 - SAMPLING_TOL) <= est < closed  # the estimate underestimates (18.2099 in issue 11)


def test_ilc_converges_with_theorem_3_gains(model) -> None:
    """002 eqs. (82)-(83), Th. 3: λ_min(Kp) > α and γ >= 2 give q_i -> q_d with zero final error."""
    alpha = gravity_gradient_bound(model)
    kp = 3.0 * alpha
    gains = IlcGains(kp=(kp,), kd=(10.0,), gamma=2.0, rest_velocity=1e-3, rest_time_s=0.05)
    assert min(gains.kp) > alpha and gains.gamma >= 2.0  # Th. 3 sufficient conditions
    law = make_law("ilc_gravity", model, gains)
    assert law.theorem3
    assert not make_law("ilc_gravity", model, IlcGains(kp=(0.5 * alpha,))).theorem3
    q_des = np.array([0.6, 0.4])
    _, Q, _, _ = simulate(model, law, setpoint(q_des), [0.0, 0.0], [0.0, 0.0], 10.0)
    assert law.iteration >= 3
    ILC_TOL = 1e-3  # "zero final error" up to the rest-detection threshold after a few iterations [rad]
    assert np.abs(Q[-1] - q_des).max() < ILC_TOL
    GRAVITY_LEARNED_TOL = 0.05  # the learned feed-forward approaches g(q_d) [N m]
    np.testing.assert_allclose(law.feedforward, model.gravity(q_des), atol=GRAVITY_LEARNED_TOL)


# ------------------------------------------------------------------ tracking
def test_computed_torque_error_follows_the_linear_second_order_solution(model) -> None:
    """002 eqs. (87), (90), (109): exact model -> ë + Kd ė + Kp e = 0. Kp = 100, Kd = 20: critically
    damped, e(t) = (e0 + (ė0 + ω e0) t) e^{-ω t}, ω = 10 rad/s."""
    law = make_law("computed_torque", model, TrackingGains(kp=(100.0,), kd=(20.0,)))
    ref_fn = sinusoid()
    ref0 = Reference(2)
    ref_fn(0.0, ref0)
    e0 = np.array([0.1, -0.05])
    T, Q, _, _ = simulate(model, law, ref_fn, ref0.q - e0, ref0.qd, 1.5)
    r = Reference(2)
    E = np.zeros_like(Q)
    for k, (t, q) in enumerate(zip(T, Q)):
        ref_fn(t, r)
        E[k] = r.q - q
    w = 10.0
    analytic = (e0 + (0.0 + w * e0) * T[:, None]) * np.exp(-w * T[:, None])
    # A 1 ms hold of the command perturbs the linear dynamics by O(dt): in the transient ~2e-3 |e0|, and in
    # steady tracking a lag of the held reference acceleration, |e| <= (DT / 2) max|q_d'''| / Kp.
    jerk = np.max(np.array([0.5, 0.4]) * (2 * np.pi * np.array([0.5, 0.8])) ** 3)
    ZOH_TOL = 2e-3 * np.abs(e0).max() + 1.5 * (DT / 2) * jerk / 100.0
    assert np.abs(E - analytic).max() < ZOH_TOL


def test_computed_torque_with_the_believed_viscous_friction(model) -> None:
    """002 eq. (87) with F̂v (Law.set_friction): the plant has Fv = diag(2, 1.5) N m s/rad; joint 1 turns at
    ω = 1 rad/s, joint 2 is held. With F̂v = Fv the error dynamics stay ë + Kd ė + Kp e = 0 (e -> 0); with
    F̂v = 0 they become ë + Kd ė + Kp e = M(q)⁻¹ Fv q̇, whose steady state (q2 and q̇ constant, so M is
    constant) is e = Kp⁻¹ M(q)⁻¹ Fv q̇."""
    fv, w, q2, kp = np.array([2.0, 1.5]), 1.0, 0.7, 100.0

    def ramp(t: float, ref: Reference) -> None:
        ref.set_joint(np.array([w * t, q2]), np.array([w, 0.0]), np.zeros(2))

    def final_error(believed_fv):
        law = make_law("computed_torque", model, TrackingGains(kp=(kp,), kd=(20.0,)))
        law.set_friction(believed_fv)
        T, Q, QD, _ = simulate(model, law, ramp, [0.0, q2], [w, 0.0], 3.0, friction=fv)
        r = Reference(2)
        ramp(T[-1], r)
        return r.q - Q[-1], Q[-1], QD[-1]

    # The 1 ms command hold lags the torque by dt/2 of its rate, dominated by the gravity torque turning with
    # joint 1 (~15 N m/s): |Δe| ~ ||M⁻¹|| 15 (dt/2) / Kp ~ 1e-4 rad (measured 1.5e-4). 3 s: the uncompensated
    # friction also adds the damping M⁻¹ Fv to the error dynamics, whose slow pole (~ -3 1/s) has then died out.
    ZOH_TOL = 3e-4
    e_exact, _, _ = final_error(fv)
    assert np.abs(e_exact).max() < ZOH_TOL
    e_none, q, qd = final_error(np.zeros(2))
    predicted = np.linalg.solve(model.inertia(q), fv * qd) / kp
    assert np.abs(predicted).max() > 100 * ZOH_TOL  # the friction error is real (~0.06 rad on joint 2)
    np.testing.assert_allclose(e_none, predicted, atol=ZOH_TOL + 1e-3 * np.abs(predicted).max())


@pytest.mark.parametrize("name", ["feedforward_pd", "feedforward_variable_pd", "computed_torque_pid", "passivity"])
def test_tracking_laws_converge_on_the_exact_model(model, name) -> None:
    gains = {"feedforward_pd": TrackingGains(kp=(400.0,), kd=(40.0,)),
             "passivity": TrackingGains(kp=(400.0,), kd=(40.0,))}.get(name)
    law = make_law(name, model, gains)
    ref_fn = sinusoid()
    T, Q, _, _ = simulate(model, law, ref_fn, [0.0, 0.0], [0.0, 0.0], 4.0)
    r = Reference(2)
    errs = []
    for t, q in zip(T, Q):
        ref_fn(t, r)
        errs.append(np.abs(r.q - q).max())
    TRACK_TOL = 2e-3  # converged tracking error on the exact model after 4 s [rad]
    assert max(errs[-500:]) < TRACK_TOL
    assert errs[0] > 10 * TRACK_TOL


def test_lyapunov_solution_of_the_robust_law() -> None:
    kp, kd = np.array([100.0, 50.0]), np.array([20.0, 15.0])
    n = 2
    H = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(kp), -np.diag(kd)]])
    LYAP_TOL = 1e-9  # linear solve of a 16x16 system
    for p_e, p_v in ((1.0, 1.0), (kp, 1.0), (np.array([3.0, 4.0]), 0.5)):
        Q = lyapunov_q(kp, kd, p_e, p_v)
        P = np.diag(np.concatenate([np.broadcast_to(p_e, (2,)), [p_v, p_v]]))
        np.testing.assert_allclose(H.T @ Q + Q @ H, -P, atol=LYAP_TOL)
        assert np.linalg.eigvalsh(Q).min() > 0
    # closed form of the sliding line per joint: b = p_e / (2 kp), c = (b + p_v / 2) / kd
    Q = lyapunov_q(kp, kd, kp, 1.0)
    np.testing.assert_allclose(np.diag(Q[n:, :n]), 0.5, atol=LYAP_TOL)
    np.testing.assert_allclose(np.diag(Q[n:, n:]), 1.0 / kd, atol=LYAP_TOL)


def _max_tracking_error(model, law, plant, duration=4.0) -> float:
    ref_fn = sinusoid(amp=(0.8, 0.6), freq=(0.4, 0.6))
    r = Reference(2)
    ref_fn(0.0, r)
    T, Q, _, _ = simulate(plant, law, ref_fn, r.q, r.qd, duration)
    errs = []
    for t, q in zip(T, Q):
        ref_fn(t, r)
        errs.append(np.abs(r.q - q).max())
    return float(max(errs))


def test_robust_law_beats_computed_torque_with_20_percent_mass_error(model) -> None:
    """Issue 4 / 003 Problem 8.13: with a 20 % mass error the robust law keeps a smaller error."""
    plant = model
    believed = model.with_mass_scale(0.8)
    gains = TrackingGains(kp=(100.0,), kd=(20.0,))
    e_ct = _max_tracking_error(model, make_law("computed_torque", believed, gains), plant)
    robust = make_law("robust", believed, RobustGains(kp=(100.0,), kd=(20.0,), rho=70.0, epsilon=1e-2))
    e_rob = _max_tracking_error(model, robust, plant)
    assert e_rob < 0.5 * e_ct, (e_rob, e_ct)


def test_slotine_li_regressor_identity(model) -> None:
    """Y(q, qd, qd_r, qdd_r) a = M qdd_r + C(q, qd) qd_r + g (C: Christoffel, as RobotModel.coriolis)."""
    rng = np.random.default_rng(3)
    REG_TOL = 1e-9  # polarisation identity, exact up to rounding
    for _ in range(5):
        q, qd, qdr, qddr = (rng.uniform(-2, 2, 2) for _ in range(4))
        lhs = slotine_li_regressor(model, q, qd, qdr, qddr) @ model.parameters()
        rhs = model.inertia(q) @ qddr + model.coriolis(q, qd) @ qdr + model.gravity(q)
        np.testing.assert_allclose(lhs, rhs, atol=REG_TOL)


def test_adaptive_estimates_an_unknown_tip_payload(model) -> None:
    """002 eqs. (110)-(111), Th. 4: unknown tip payload (1.5 kg); estimate within 5 %, error -> 0."""
    m_true = 1.5
    plant = model.with_payload(m_true)
    law = make_law("adaptive", model, LAWS["adaptive"].Gains(kp=(100.0,), kd=(20.0,), gamma=(2.0,)))
    ref_fn = sinusoid(amp=(0.8, 0.6), freq=(0.4, 0.7))
    r = Reference(2)
    ref_fn(0.0, r)
    T, Q, _, _ = simulate(plant, law, ref_fn, r.q, r.qd, 8.0)
    PAYLOAD_REL_TOL = 0.05  # issue 4: within 5 % of the true mass
    assert abs(law.payload_estimate - m_true) < PAYLOAD_REL_TOL * m_true
    errs = []
    for t, q in zip(T, Q):
        ref_fn(t, r)
        errs.append(np.abs(r.q - q).max())
    FINAL_TOL = 2e-3  # tracking error after adaptation [rad]
    assert max(errs[-1000:]) < FINAL_TOL
    assert max(errs) > 5 * FINAL_TOL  # there was an error to remove


# ------------------------------------------------------------------ Cartesian
def _cart_setpoint(x: np.ndarray) -> RefFn:
    def fn(t: float, ref: Reference) -> None:
        if ref.x is None:
            ref.x = np.zeros(3)
        ref.x[:] = x
    return fn


@pytest.mark.parametrize("name", ["cartesian_pd", "cartesian_pd_variant", "cartesian_fl"])
def test_cartesian_laws_reach_a_point(model, name) -> None:
    """002 eqs. (118), (119), (124): the end effector reaches p_d (no singularity on the way)."""
    law = make_law(name, model)
    assert law.rows == [0, 2]  # planar_2r: world x and z (course x, y)
    x_des = np.array([0.9, 0.0, 0.8])
    _, Q, _, _ = simulate(model, law, _cart_setpoint(x_des), [0.3, 0.6], [0.0, 0.0], 5.0)
    REACH_TOL = 1e-3  # [m]
    np.testing.assert_allclose(model.fk(Q[-1])[:3, 3], x_des, atol=REACH_TOL)


def test_cartesian_fl_tracks_a_circle_with_linear_error_dynamics(model) -> None:
    """002 eqs. (120)-(123): p̈ = a exactly, so a circle is tracked with a vanishing error."""
    law = make_law("cartesian_fl", model)
    c, rad, w = np.array([0.9, 0.0, 0.5]), 0.2, 2 * np.pi * 0.5

    def circle(t: float, ref: Reference) -> None:
        if ref.x is None:
            ref.x = np.zeros(3)
        ref.x[:] = c + rad * np.array([np.cos(w * t), 0.0, np.sin(w * t)])
        ref.xd[:] = rad * w * np.array([-np.sin(w * t), 0.0, np.cos(w * t)])
        ref.xdd[:] = -rad * w**2 * np.array([np.cos(w * t), 0.0, np.sin(w * t)])

    # start on the circle's first point via inverse kinematics of the 2R arm (elbow up)
    x0 = c + np.array([rad, 0, 0])
    L1, L2 = 1.0, 0.6
    d = x0[[0, 2]]
    c2 = (d @ d - L1**2 - L2**2) / (2 * L1 * L2)
    q2 = np.arccos(c2)
    q1 = np.arctan2(d[1], d[0]) - np.arctan2(L2 * np.sin(q2), L1 + L2 * np.cos(q2))
    T, Q, _, _ = simulate(model, law, circle, [q1, q2], [0.0, 0.0], 3.0)
    r = Reference(2)
    err = []
    for t, q in zip(T, Q):
        circle(t, r)
        assert r.x is not None
        err.append(np.linalg.norm(model.fk(q)[:3, 3] - r.x))
    CIRCLE_TOL = 1e-3  # [m] after the initial-velocity transient (Kp = 100, Kd = 20: ~0.5 s)
    assert max(err[1000:]) < CIRCLE_TOL


# ------------------------------------------------------------------ saturation
@pytest.mark.parametrize("name", [n for n in ISSUE_LAWS if n != "zero"])
def test_heavy_believed_model_demands_torque_beyond_the_effort_limit(model, name) -> None:
    """The set-up of the node's saturation test (tests/node/test_controller_node.py, which checks that the node's
    clamp brings each command exactly to the limit): a believed model 100x heavier than the robot (or Kp = 1e4 for
    the model-free laws) makes every law ask for more than the URDF limit (100 N m) - the laws themselves do not
    clamp, so the node's clamp is really exercised."""
    gains_cls = LAWS[name].Gains
    gains = gains_cls(kp=(1e4,)) if name in ("pd", "pid", "pid_saturated") else None
    law = make_law(name, model.with_mass_scale(100.0), gains)
    ref = Reference.hold([1.0, 0.5])
    ref.x = np.array([0.5, 0.0, 1.0])
    u = law.step(0.0, np.array([0.0, 0.0]), np.array([0.0, 0.0]), ref)
    assert np.abs(u).max() > model.effort_limit.max()


@pytest.mark.parametrize(("name", "tol"), [
    # (118) damps qd, not the error rate: it lags a moving target by ~ Kd |ṗ_d| / Kp (~5 cm here)
    ("cartesian_pd", 0.08),
    # (119) with ṗ_d in the derivative term follows within a few mm
    ("cartesian_pd_variant", 0.01),
])
def test_cartesian_pd_laws_follow_a_circle(model, name, tol) -> None:
    """planar_2r_cartesian_pd with a circle: J^T PD laws (002 eqs. (118), (119)) follow a 0.2 m circle in 2 s."""
    from rc2_control.trajectory import circle_reference

    c = np.array([0.9, 0.0, 0.5])

    def circle(t: float, ref: Reference) -> None:
        if ref.x is None:
            ref.x = np.zeros(3)
        circle_reference(t, c, 0.2, 2.0, "xz", ref.x, ref.xd, ref.xdd)

    law = make_law(name, model, LAWS[name].Gains(kp=(1000.0,), kd=(25.0,)))
    T, Q, _, _ = simulate(model, law, circle, [-0.2, 1.6], [0.0, 0.0], 3.0)
    r = Reference(2)
    err = []
    for t, q in zip(T, Q):
        circle(t, r)
        assert r.x is not None
        err.append(np.linalg.norm(model.fk(q)[:3, 3] - r.x))
    assert max(err[1000:]) < tol
    assert err[0] > tol  # it started off the circle
