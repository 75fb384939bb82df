"""Bag-backed tests of the control scenarios of issue 4 (config/scenarios/planar_2r_*.yaml).

Each test runs a scenario through ``rc2 launch`` (real processes, lockstep at 1 kHz), then checks
the recorded /joint_states against the course's closed forms, computed from rc2's dynamic model
(002 sections 10-15). The simulator integrates with semi-implicit Euler at 1 kHz and holds each
command for one step, which sets the size of the tolerances below.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from rc2_control.model import RobotModel

pytestmark = pytest.mark.integration

REG_TOL = 1e-3  # issue 4: regulation to within 1e-3 rad


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


def _run(run_scenario, name, **kw):
    res = run_scenario(name, **kw)
    assert res.returncode == 0, res.stdout
    # A lockstep timeout means the simulator applied its safe behaviour for a step: not the experiment.
    # Only allowed before the controller's first answer (while it waits for a planner's trajectory).
    timeouts = [float(x) for x in re.findall(r"no /joint_commands for the state at t = ([0-9.]+) s", res.stdout)]
    if timeouts:
        stamp = res.bag.messages("/joint_commands")[0][1].header.stamp
        assert max(timeouts) < stamp.sec + 1e-9 * stamp.nanosec, res.stdout
    return res


def _aligned(bag, topic="/controller/reference"):
    """(reference, state) arrays on the stamps where both exist: (t, q_ref, qd_ref, q, qd)."""
    js, ref = bag.joint_states(), bag.joint_states(topic)
    index = {round(t * 1e9): i for i, t in enumerate(js.t)}
    keep = [k for k, t in enumerate(ref.t) if round(t * 1e9) in index]
    idx = np.array([index[round(ref.t[k] * 1e9)] for k in keep])
    keep_a = np.array(keep)
    return ref.t[keep_a], ref.position[keep_a], ref.velocity[keep_a], js.position[idx], js.velocity[idx]


def test_pd_gravity_regulates_with_non_increasing_lyapunov_function(run_scenario, model) -> None:
    """planar_2r_pd_gravity: 002 eq. (93); V = ½ qdᵀ M qd + ½ eᵀ Kp e, V̇ = -qdᵀ (Kd + Fv) qd <= 0 (eq. (70))."""
    res = _run(run_scenario, "planar_2r_pd_gravity")
    js = res.bag.joint_states()
    q_des, kp = np.array([0.8, -0.6]), np.array([200.0, 100.0])
    assert js.t.size >= 2900  # 3 s at 1 kHz: no state missing
    V = np.array([0.5 * qd @ model.inertia(q) @ qd + 0.5 * (q_des - q) @ (kp * (q_des - q))
                  for q, qd in zip(js.position, js.velocity)])
    # Semi-implicit Euler with a held command: V may rise by O(dt^2) per step; 1e-5 V0 is ~100x what
    # the exact-model unit test measures with RK4 and far below any real energy injection.
    V_RISE_TOL = 1e-5 * V[0]
    assert np.diff(V).max() < V_RISE_TOL, f"V rose by {np.diff(V).max():.3g}"
    assert V[-1] < 1e-6 * V[0]
    assert np.abs(js.position[-1] - q_des).max() < REG_TOL


def _pd_equilibrium(model: RobotModel, kp: np.ndarray, q_des: np.ndarray) -> np.ndarray:
    """Newton solve of Kp (q_d - q) = g(q) (002 section 10.2)."""
    q = q_des.copy()
    for _ in range(30):
        r = kp * (q_des - q) - model.gravity(q)
        h = 1e-7
        J = np.column_stack([(kp * (q_des - (q + h * e)) - model.gravity(q + h * e) - r) / h for e in np.eye(2)])
        q = q - np.linalg.solve(J, r)
    return q


def test_pd_without_gravity_settles_at_the_equilibrium_and_pid_removes_the_error(run_scenario, model) -> None:
    """planar_2r_pd_no_gravity: steady state solves Kp e = g(q); planar_2r_pid: the error goes to zero."""
    q_des, kp = np.array([0.5, 0.3]), np.array([400.0, 200.0])
    q_eq = _pd_equilibrium(model, kp, q_des)
    pd = _run(run_scenario, "planar_2r_pd_no_gravity", duration=2.0).bag.joint_states()
    EQ_TOL = 2e-5  # the PD transient has died out (> 10 time constants); well below |q_eq - q_d| ~ 0.02
    np.testing.assert_allclose(pd.position[-1], q_eq, atol=EQ_TOL)
    assert np.abs(q_eq - q_des).max() > 100 * EQ_TOL
    assert np.abs(pd.velocity[-1]).max() < 1e-3
    pid = _run(run_scenario, "planar_2r_pid", duration=2.0).bag.joint_states()
    assert np.abs(pid.position[-1] - q_des).max() < REG_TOL


def test_ilc_reaches_the_setpoint_with_theorem_3_gains(run_scenario, model) -> None:
    """planar_2r_ilc_gravity: 002 eqs. (82)-(83); gains meet Th. 3 with α from the model's gravity."""
    from rc2_control.laws.regulation import gravity_gradient_bound

    alpha = gravity_gradient_bound(model)
    kp, gamma = 150.0, 2.0  # config/scenarios/planar_2r_ilc_gravity.yaml
    assert kp > alpha and gamma >= 2.0
    res = _run(run_scenario, "planar_2r_ilc_gravity", duration=4.0)
    js = res.bag.joint_states()
    q_des = np.array([0.6, 0.4])
    ILC_TOL = 5e-4  # zero final error up to the rest-detection threshold (|qd| < 1e-3 rad/s)
    assert np.abs(js.position[-1] - q_des).max() < ILC_TOL
    assert np.abs(js.position[500] - q_des).max() > 10 * ILC_TOL  # the first iteration had an error
    diag = [{kv.key: kv.value for kv in st.values} for _, m in res.bag.messages("/diagnostics") for st in m.status
            if st.name == "controller"]
    iters = [float(d["ilc_iteration"]) for d in diag if "ilc_iteration" in d]
    assert iters and max(iters) >= 2
    assert any(d.get("ilc_theorem3") == "1.0" for d in diag)  # the node itself found Th. 3 satisfied


def test_computed_torque_error_follows_the_analytic_solution(run_scenario) -> None:
    """planar_2r_computed_torque: 002 eqs. (87), (90), (109): e'' + Kd e' + Kp e = 0 with Kp = 100,
    Kd = 20, i.e. e(τ) = (e0 + (ė0 + ω e0) τ) e^{-ω τ}, ω = 10 rad/s, from the trajectory start."""
    res = _run(run_scenario, "planar_2r_computed_torque")
    t, q_ref, qd_ref, q, qd = _aligned(res.bag)
    assert t.size > 2000
    assert t[0] == 0.0  # the bag holds the reference from its first sample (transient-local stream)
    e, ed = q_ref - q, qd_ref - qd
    tau = (t - t[0])[:, None]
    w = 10.0
    analytic = (e[0] + (ed[0] + w * e[0]) * tau) * np.exp(-w * tau)
    # semi-implicit Euler and a one-step command hold shift the discrete poles by ~ω dt / 2 = 0.5 %
    DISCRETE_TOL = 5e-3 * np.abs(e[0]).max()
    assert np.abs(e - analytic).max() < DISCRETE_TOL
    assert np.abs(e[0]).max() > 0.05  # the initial error of the scenario is really there


def _max_error_after(res, t_from: float) -> float:
    t, q_ref, _, q, _ = _aligned(res.bag)
    sel = (t - t[0]) >= t_from
    return float(np.abs(q_ref[sel] - q[sel]).max())


def test_robust_law_beats_computed_torque_with_a_20_percent_mass_error(run_scenario) -> None:
    """planar_2r_computed_torque_mass_error: believed masses x0.8; 003 robust control (ρ = 70, ε = 0.01)."""
    ct = _run(run_scenario, "planar_2r_computed_torque_mass_error")
    rob = _run(run_scenario, "planar_2r_computed_torque_mass_error", overrides={"controller.law": "robust"})
    T_SETTLE = 0.5  # [s] after the initial-error transient (5 time constants of ω = 10 rad/s)
    e_ct, e_rob = _max_error_after(ct, T_SETTLE), _max_error_after(rob, T_SETTLE)
    assert e_rob < 0.5 * e_ct, (e_rob, e_ct)


def test_adaptive_control_estimates_the_payload(run_scenario) -> None:
    """planar_2r_adaptive_payload: 002 eqs. (110)-(111), Th. 4; unknown 1.5 kg tip payload.

    The estimate must stay within 5 % of the true mass over the whole last 20 % of the run (not only at its
    last sample), and the tracking error's envelope - max |e| over successive 1 s windows - must shrink
    window after window, ending below the regulation tolerance.
    """
    res = _run(run_scenario, "planar_2r_adaptive_payload")
    duration = 5.0  # config/scenarios/planar_2r_adaptive_payload.yaml
    est = res.bag.messages("/controller/estimate")
    assert len(est) > 4000
    m_hat = np.array([m.data[0] for _, m in est])
    M_TRUE = 1.5  # config/robots/planar_2r_payload.urdf
    PAYLOAD_REL_TOL = 0.05  # issue 4
    # one estimate per answered state (lockstep, 1 kHz): the last 20 % of the samples = the last ~1 s of sim time
    last = np.arange(m_hat.size) >= 0.8 * m_hat.size
    dev = np.abs(m_hat[last] - M_TRUE)
    assert dev.max() < PAYLOAD_REL_TOL * M_TRUE, (m_hat[last].min(), m_hat[last].max())
    assert abs(m_hat[0] - M_TRUE) > 0.5 * M_TRUE  # it started from 0 kg: the estimate really moved
    t, q_ref, _, q, _ = _aligned(res.bag)
    e = np.abs(q_ref - q).max(axis=1)
    tr = t - t[0]
    # 1 s windows: the first four each hold a full 0.7 s segment of the multi-point trajectory (comparable
    # excitation), the last one its end and the hold. The run is deterministic (lockstep), so the order needs
    # no slack (measured: each window at most 0.6 of the one before).
    WINDOW_S = 1.0
    env = np.array([e[(tr >= k * WINDOW_S) & (tr < (k + 1) * WINDOW_S)].max() for k in range(int(duration / WINDOW_S))])
    assert (np.diff(env) < 0).all(), env  # the envelope decreases window after window
    assert env[-1] < REG_TOL, env  # the tracking error goes to zero (to the regulation tolerance)
    assert env[0] > 10 * REG_TOL, env  # there was an error to remove (the estimate starts at 0 kg)


def _ee_positions(bag) -> np.ndarray:
    return np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                     for _, m in bag.messages("/controller/ee_pose")])


@pytest.mark.parametrize("scenario", ["planar_2r_cartesian_pd", "planar_2r_cartesian_fl"])
def test_cartesian_laws_reach_a_point(run_scenario, model, scenario) -> None:
    """002 eqs. (118), (124): the tip reaches p_d = (0.9, 0, 0.8)."""
    res = _run(run_scenario, scenario)
    p = _ee_positions(res.bag)
    js = res.bag.joint_states()
    REACH_TOL = 1e-3  # [m]
    np.testing.assert_allclose(p[-1], [0.9, 0.0, 0.8], atol=REACH_TOL)
    np.testing.assert_allclose(model.fk(js.position[-1])[:3, 3], [0.9, 0.0, 0.8], atol=REACH_TOL)


def test_cartesian_fl_tracks_a_circle(run_scenario, model) -> None:
    """planar_2r_cartesian_fl with controller.circle.*: p'' = a (002 eq. (121)), error -> 0 on the circle."""
    c, r, period = np.array([0.9, 0.0, 0.5]), 0.2, 2.0
    res = _run(run_scenario, "planar_2r_cartesian_fl", duration=2.5, overrides={
        "controller.circle.center": [0.9, 0.0, 0.5], "controller.circle.radius": r,
        "controller.circle.period_s": period})
    js = res.bag.joint_states()
    w = 2 * np.pi / period
    sel = js.t > 1.0  # after the transient from the start posture (Kp = 100, Kd = 20: ~5 time constants)
    p = np.array([model.fk(q)[:3, 3] for q in js.position[sel]])
    tt = js.t[sel]
    p_des = c + r * np.column_stack([np.cos(w * tt), np.zeros_like(tt), np.sin(w * tt)])
    CIRCLE_TOL = 2e-3  # [m]: exact linearisation up to the 1 kHz hold of the command
    assert np.linalg.norm(p - p_des, axis=1).max() < CIRCLE_TOL
    assert np.ptp(p[:, 0]) > 0.3  # it really went round (diameter 0.4 m over 0.75 turn)


def _ik_2r(p: np.ndarray, l1: float = 1.0, l2: float = 0.6) -> np.ndarray:
    """Elbow-up (q2 > 0) inverse kinematics of planar_2r (link lengths from config/robots/planar_2r.urdf)."""
    x, z = p[0], p[2]
    q2 = np.arccos((x * x + z * z - l1 * l1 - l2 * l2) / (2 * l1 * l2))
    return np.array([np.arctan2(z, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2)), q2])


def test_cartesian_pd_follows_a_circle_with_its_predicted_steady_lag(run_scenario, model) -> None:
    """planar_2r_cartesian_pd with controller.circle.*: J^T PD + gravity (002 eq. (118)) on a moving target.

    (118) damps the joint velocity, not the error rate, so it cannot track a moving point exactly. On the
    circle (q ≈ q_d(t), the IK of p_d(t)) the closed loop M q̈ + C q̇ + Fv q̇ = Jᵀ Kp e - Kd q̇ gives the
    quasi-static steady lag

        e_lag(t) = Kp⁻¹ J(q_d)⁻ᵀ [M(q_d) q̈_d + C(q_d, q̇_d) q̇_d + (Kd + Fv) q̇_d]

    (Fv = the simulator's viscous friction, unknown to the law). Its maximum over the circle, B, is
    about 5.6 cm here (dominated by Kd |J⁻¹ ṗ_d| / Kp). The measured error must follow e_lag.
    """
    c, r, period, start = np.array([0.9, 0.0, 0.5]), 0.2, 2.0, 1.0
    kp, kd, fv = 1000.0, 25.0, np.array([0.1, 0.1])  # config/scenarios/planar_2r_cartesian_pd.yaml
    settle = 0.7  # [s] after the circle starts: > 5 time constants of the PD transient (2 M / Kd ~ 0.1 s)
    res = _run(run_scenario, "planar_2r_cartesian_pd", duration=start + settle + period, overrides={
        "controller.circle.center": c.tolist(), "controller.circle.radius": r,
        "controller.circle.period_s": period, "controller.circle.start_s": start})
    js = res.bag.joint_states()
    sel = js.t >= start + settle
    assert js.t[sel].size > 0.95 * period * 1000  # one full turn at 1 kHz
    from rc2_control.trajectory import circle_reference

    rows = [0, 2]
    x, xd, xdd = np.zeros(3), np.zeros(3), np.zeros(3)
    e_meas, e_lag = [], []
    for t, q in zip(js.t[sel], js.position[sel]):
        circle_reference(t - start, c, r, period, "xz", x, xd, xdd)
        e_meas.append((x - model.fk(q)[:3, 3])[rows])
        q_d = _ik_2r(x)
        J = model.jacobian(q_d)[rows]
        qd_d = np.linalg.solve(J, xd[rows])
        qdd_d = np.linalg.solve(J, xdd[rows] - model.jacobian_dot_qd(q_d, qd_d)[rows])
        tau = model.inertia(q_d) @ qdd_d + model.coriolis(q_d, qd_d) @ qd_d + (kd + fv) * qd_d
        e_lag.append(np.linalg.solve(J.T, tau) / kp)
    err, lag = np.linalg.norm(e_meas, axis=1), np.linalg.norm(e_lag, axis=1)
    B = lag.max()
    assert 0.03 < B < 0.1, B  # the prediction itself is the size stated above
    # The quasi-static prediction neglects the lag's own rate (ė ~ ω |e|, relative size |e| / r ~ 0.28)
    # and evaluates J at q_d instead of q (relative |e| / L2 ~ 0.09): together < 0.5 of B.
    LAG_MODEL_TOL = 0.5 * B
    assert np.linalg.norm(np.array(e_meas) - np.array(e_lag), axis=1).max() < LAG_MODEL_TOL
    assert err.max() < B + LAG_MODEL_TOL
    assert err.max() > 0.5 * B  # it really lags as (118) does (the variant (119) stays within ~1 cm)
    p = np.array([model.fk(q)[:3, 3] for q in js.position[sel]])
    assert np.ptp(p[:, 0]) > 0.3 and np.ptp(p[:, 2]) > 0.3  # it went round the 0.4 m wide circle
