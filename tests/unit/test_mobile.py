"""Mobile robots, pure layer: models, odometry, saturation, control laws and planning against oracles.

Oracles: closed forms of 003 chapter 11, a fine fixed-step 4th-order Runge-Kutta integration (an
independent solution of the kinematic model, written here), matrix exponentials of the linearised
closed loops (by eigendecomposition), and the coefficients the manual prints for the parking
manoeuvre (003 Problem 11.8, Fig. S11.1).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control import mobile as mb
from rc2_planning import mobile as pm
from rc2_sim.mobile import MobileBase, MobileBaseConfig

R_WHEEL, AXLE = 0.05, 0.3  # config/robots/diffdrive.yaml
# RK4 with h = 1e-3 s on smooth right-hand sides of unit scale: local error ~h^5 = 1e-15, global ~1e-12
RK4_STEP = 1e-3
EXACT_TOL = 1e-9  # [m] exact integration vs the kinematic simulator: both closed forms, rounding only
IDENTITY_TOL = 1e-12  # algebraic identities evaluated in float64


class Sol:
    def __init__(self, y: np.ndarray) -> None:
        self.y = y  # states, shape (n, len(t_eval)) as scipy's solve_ivp


def ivp(rhs, q0, t_end, t_eval=None, h=RK4_STEP):
    """Classical RK4 from 0 to t_end, states returned at t_eval (default: the end), step <= h."""
    t_eval = [t_end] if t_eval is None else list(t_eval)
    x, t, out = np.asarray(q0, float).copy(), 0.0, []
    for te in t_eval:
        n = max(1, math.ceil((te - t) / h - 1e-9)) if te > t else 0
        dt = (te - t) / n if n else 0.0
        for _ in range(n):
            k1 = rhs(t, x)
            k2 = rhs(t + dt / 2, x + dt / 2 * k1)
            k3 = rhs(t + dt / 2, x + dt / 2 * k2)
            k4 = rhs(t + dt, x + dt * k3)
            x, t = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + dt
        t = te
        out.append(x.copy())
    return Sol(np.array(out).T)


def expm(A: np.ndarray) -> np.ndarray:
    """Matrix exponential of a diagonalisable matrix (distinct eigenvalues here)."""
    lam, V = np.linalg.eig(A)
    return np.real(V @ np.diag(np.exp(lam)) @ np.linalg.inv(V))


# ------------------------------------------------------------------------------------------ models
def test_unicycle_pfaffian_null_space_and_lie_bracket() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(-3, 3, 3)
        G = mb.unicycle_null_space(q)
        np.testing.assert_allclose(mb.unicycle_pfaffian(q) @ G, 0.0, atol=IDENTITY_TOL)
        assert np.linalg.matrix_rank(G) == 2
        # 003 Problem 11.3: [g1, g2] = (sin th, -cos th, 0), the direction the constraint forbids
        br = mb.lie_bracket(lambda x: mb.unicycle_null_space(x)[:, 0], lambda x: mb.unicycle_null_space(x)[:, 1], q)
        np.testing.assert_allclose(br, [math.sin(q[2]), -math.cos(q[2]), 0.0], atol=1e-8)  # central differences


@pytest.mark.parametrize("drive", ["rear", "front"])
def test_bicycle_fields_satisfy_both_wheel_constraints(drive: str) -> None:
    rng = np.random.default_rng(2)
    ell = 0.7
    for _ in range(20):
        q = np.append(rng.uniform(-3, 3, 3), rng.uniform(-1.2, 1.2))
        G = mb.bicycle_null_space(q, ell, drive)
        np.testing.assert_allclose(mb.bicycle_pfaffian(q, ell) @ G, 0.0, atol=IDENTITY_TOL)
        assert np.linalg.matrix_rank(G) == 2
    # rear drive: the rear wheel turns on the circle of radius l / tan(phi) (003 Problem 11.5)
    phi, v = 0.4, 0.8
    sol = ivp(lambda t, q: mb.bicycle_rhs(q, v, 0.0, ell, "rear"), [0, 0, 0, phi], 3.0)
    rho = ell / math.tan(phi)
    x, y = sol.y[0, -1], sol.y[1, -1]
    assert math.hypot(x, y - rho) == pytest.approx(rho, abs=1e-9)


def test_chained_form_round_trip_and_dynamics() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-2, 2, 3)
        np.testing.assert_allclose(mb.from_chained(mb.to_chained(q)), q, atol=IDENTITY_TOL)
        v, w = rng.uniform(-1, 1, 2)
        # along the unicycle, z' = (v1, v2, z2 v1) (003 eq. (11.53)); derivative by central differences
        h = 1e-6
        qdot = mb.unicycle_rhs(q, v, w)
        dz = (mb.to_chained(q + h * qdot) - mb.to_chained(q - h * qdot)) / (2 * h)
        v1, v2 = mb.chained_inputs(q, v, w)
        z = mb.to_chained(q)
        np.testing.assert_allclose(dz, [v1, v2, z[1] * v1], atol=1e-8)
        assert mb.unicycle_inputs(z, v1, v2) == pytest.approx((v, w), abs=IDENTITY_TOL)


# ---------------------------------------------------------------------------------- wheels, saturation
def test_wheel_maps_are_inverse() -> None:
    wr, wl = mb.unicycle_to_wheels(0.4, -1.1, R_WHEEL, AXLE)
    assert mb.wheels_to_unicycle(wr, wl, R_WHEEL, AXLE) == pytest.approx((0.4, -1.1), abs=IDENTITY_TOL)


@pytest.mark.parametrize(("v", "w"), [(2.0, 1.0), (-3.0, 5.0), (0.0, 20.0), (1.5, 0.0)])
def test_saturation_keeps_curvature_and_meets_the_limit(v: float, w: float) -> None:
    wmax = 20.0
    vs, ws, k = mb.saturate_wheel_speeds(v, w, R_WHEEL, AXLE, wmax)
    assert k < 1.0
    assert vs * w == pytest.approx(ws * v, abs=IDENTITY_TOL)  # v/omega kept (also when one is 0)
    assert np.sign(vs) == np.sign(v) and np.sign(ws) == np.sign(w)
    assert max(abs(x) for x in mb.unicycle_to_wheels(vs, ws, R_WHEEL, AXLE)) == pytest.approx(wmax, rel=1e-12)
    # the simulator's own saturation agrees and counts
    base = MobileBase(MobileBaseConfig(wheel_speed_limit=wmax))
    base.step(v, w, 0.01)
    assert (base.v, base.omega, base.n_saturated) == (pytest.approx(vs, abs=1e-12), pytest.approx(ws, abs=1e-12), 1)
    # inside the limits nothing changes
    assert mb.saturate_wheel_speeds(0.1, 0.2, R_WHEEL, AXLE, wmax) == (0.1, 0.2, 1.0)


# ------------------------------------------------------------------------------------------- odometry
def piecewise_inputs(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    cmds = np.column_stack([rng.uniform(-0.8, 0.8, n), rng.uniform(-2.0, 2.0, n)])
    cmds[::7, 1] = 0.0  # straight segments (omega = 0 exactly)
    cmds[3::11, 0] = 0.0  # turns on the spot
    return cmds


def run_odometry(method: str, cmds: np.ndarray, dt: float, hold: int = 1) -> tuple[np.ndarray, np.ndarray, float]:
    """Simulate the base under cmds (each held ``hold`` samples of dt); odometry from its encoders."""
    base = MobileBase(MobileBaseConfig(wheel_radius=R_WHEEL, axle_length=AXLE), (0.3, -0.2, 0.5))
    odo = mb.Odometry(R_WHEEL, AXLE, method, (0.3, -0.2, 0.5))
    prev = base.wheel_position.copy()
    for v, w in np.repeat(cmds, hold, axis=0):
        base.step(float(v), float(w), dt)
        d = base.wheel_position - prev
        prev = base.wheel_position.copy()
        odo.update(d[0], d[1])
    return base.q, odo.q, odo.distance


def test_exact_odometry_equals_kinematic_simulator() -> None:
    q_true, q_odo, dist = run_odometry("exact", piecewise_inputs(2000, 4), 0.01)
    assert dist > 5.0  # a real trip, not a few mm
    np.testing.assert_allclose(q_odo[:2], q_true[:2], atol=EXACT_TOL)
    assert q_odo[2] == pytest.approx(q_true[2], abs=EXACT_TOL)


def test_kinematic_simulator_matches_continuous_integration() -> None:
    """The simulator's closed-form arcs against scipy on the same zero-order-held inputs."""
    cmds, dt = piecewise_inputs(200, 5), 0.02
    base = MobileBase(MobileBaseConfig(), (0.0, 0.0, 0.0))
    q = np.zeros(3)
    for v, w in cmds:
        base.step(float(v), float(w), dt)
        q = ivp(lambda t, x, v=v, w=w: mb.unicycle_rhs(x, v, w), q, dt, h=dt / 4).y[:, -1]
    np.testing.assert_allclose(base.q, q, atol=1e-9)  # integrator accuracy, accumulated over 200 arcs


def test_euler_error_first_order_runge_kutta_second_order() -> None:
    """Halving Ts halves Euler's drift and quarters Runge-Kutta's (003 eqs. (11.83)-(11.84))."""
    cmds = piecewise_inputs(20, 6)  # each held 0.2 s, a multiple of both Ts
    err = {}
    for method in ("euler", "runge_kutta"):
        for ts in (0.02, 0.01):
            q_true, q_odo, _ = run_odometry(method, cmds, ts, hold=round(0.2 / ts))
            err[method, ts] = float(np.linalg.norm(q_odo[:2] - q_true[:2]))
    r_euler = err["euler", 0.02] / err["euler", 0.01]
    r_rk = err["runge_kutta", 0.02] / err["runge_kutta", 0.01]
    # asymptotic ratios 2 and 4; the next term of the error expansion moves them by O(Ts) (a few %)
    assert r_euler == pytest.approx(2.0, rel=0.1), err
    assert r_rk == pytest.approx(4.0, rel=0.1), err
    assert err["runge_kutta", 0.02] < err["euler", 0.02] / 10


def test_odometry_refuses_bad_configuration() -> None:
    with pytest.raises(ValueError, match="method"):
        mb.Odometry(R_WHEEL, AXLE, "midpoint")
    with pytest.raises(ValueError, match="> 0"):
        mb.Odometry(0.0, AXLE)


# --------------------------------------------------------------------------------------- tracking
VD, WD, RAD = 0.5, 0.4, 1.25  # circle: v_d = R omega_d


def circle_ref(t: float) -> mb.MobileReference:
    th = WD * t
    return mb.MobileReference((RAD * math.sin(th), RAD * (1 - math.cos(th)), th), VD, WD)


def closed_loop(law: mb.MobileLaw, q0, t_end: float, t_eval):
    def rhs(t, q):
        v, w = law.step(t, q, circle_ref(t))
        return mb.unicycle_rhs(q, v, w)

    return ivp(rhs, q0, t_end, t_eval)


@pytest.mark.parametrize("name", ["tracking_linear", "tracking_nonlinear"])
def test_tracking_error_follows_linearised_closed_loop(name: str) -> None:
    """Small initial error: e(t) = expm(A t) e(0) to second order, A with the designed poles (003 (11.71)-(11.75))."""
    law = mb.make_mobile_law(name)
    k1, k2, k3 = law.gains_at(VD, WD)  # type: ignore[attr-defined]
    k2_lin = k2 if name == "tracking_linear" else k2 * VD  # (11.74): u2 = -k2 v_d (sin e3 / e3) e2 - ...
    A = mb.linear_tracking_matrix(k1, k2_lin, k3, VD, WD)
    g = law.gains
    a = g.a if name == "tracking_linear" else math.sqrt(WD ** 2 + g.b * VD ** 2)
    z = g.zeta
    poles = sorted(np.linalg.eigvals(A), key=lambda p: (p.real, p.imag))
    want = sorted([-2 * z * a, complex(-z * a, a * math.sqrt(1 - z * z)), complex(-z * a, -a * math.sqrt(1 - z * z))],
                  key=lambda p: (p.real, p.imag))
    np.testing.assert_allclose(poles, want, atol=1e-9)
    eps = 1e-3
    e0 = eps * np.array([0.6, -0.8, 0.5])
    q_d0 = circle_ref(0.0).q
    # q0 such that R^T(th0) (q_d0 - q0) = e0
    th0 = q_d0[2] - e0[2]
    c, s = math.cos(th0), math.sin(th0)
    q0 = np.array([q_d0[0] - (c * e0[0] - s * e0[1]), q_d0[1] - (s * e0[0] + c * e0[1]), th0])
    ts = np.linspace(0.0, 8.0, 81)
    sol = closed_loop(law, q0, 8.0, ts)
    e = np.array([mb.tracking_error(sol.y[:, j], circle_ref(t)) for j, t in enumerate(ts)])
    e_lin = np.array([expm(A * t) @ e0 for t in ts])
    # neglected terms are quadratic in e: ~ |e|^2 = 1e-6, i.e. 1e-3 of the error itself
    assert np.max(np.abs(e - e_lin)) < 1e-2 * eps
    assert np.linalg.norm(e[-1]) < 0.05 * np.linalg.norm(e0)  # and it does converge


def test_io_linearisation_point_b_error_is_exactly_exponential() -> None:
    """B's error decays as exp(-k_i t) for any initial error (003 eqs. (11.76)-(11.77))."""
    law = mb.IoTracking(mb.IoTrackingGains(b=0.3, k1=1.5, k2=0.8))
    q0 = np.array([0.5, -0.4, 1.0])  # a large error
    ts = np.linspace(0.0, 5.0, 51)
    sol = closed_loop(law, q0, 5.0, ts)
    err = np.array([mb.point_b(circle_ref(t).q, 0.3) - mb.point_b(sol.y[:, j], 0.3) for j, t in enumerate(ts)])
    assert np.min(np.abs(err[0])) > 0.1  # not a trivial start
    np.testing.assert_allclose(err[:, 0], np.exp(-1.5 * ts) * err[0, 0], atol=1e-8)  # integrator accuracy
    np.testing.assert_allclose(err[:, 1], np.exp(-0.8 * ts) * err[0, 1], atol=1e-8)


def test_chained_tracking_error_follows_its_linearisation() -> None:
    """Circle about the origin, theta_d = phi + pi/2: z2d = 0, z3d = R, v1d = W, v2d = 0 are constant, so the
    linearised chained error (003 Problem 11.14) is edot = [[-k1, 0, 0], [0, -k2, -k3/v1d], [0, v1d, 0]] e."""
    k1, k2, k3 = 1.0, 2.0, 1.5
    law = mb.ChainedTracking(mb.ChainedTrackingGains(k1=k1, k2=k2, k3=k3))
    W, R = 0.5, 1.2

    def ref(t: float) -> mb.MobileReference:
        phi = W * t
        return mb.MobileReference((R * math.cos(phi), R * math.sin(phi), phi + math.pi / 2), R * W, W)

    z_d0 = mb.to_chained(ref(0.0).q)
    np.testing.assert_allclose(z_d0[1:], [0.0, R], atol=IDENTITY_TOL)
    assert mb.chained_inputs(ref(0.0).q, R * W, W) == pytest.approx((W, 0.0), abs=IDENTITY_TOL)
    A = np.array([[-k1, 0.0, 0.0], [0.0, -k2, -k3 / W], [0.0, W, 0.0]])
    eps = 1e-3
    e0 = eps * np.array([0.5, -0.7, 0.6])
    q0 = mb.from_chained(z_d0 - e0)
    ts = np.linspace(0.0, 10.0, 51)

    def rhs(t, q):
        v, w = law.step(t, q, ref(t))
        return mb.unicycle_rhs(q, v, w)

    sol = ivp(rhs, q0, 10.0, ts)
    e = np.array([mb.to_chained(ref(t).q) - mb.to_chained(sol.y[:, j]) for j, t in enumerate(ts)])
    e_lin = np.array([expm(A * t) @ e0 for t in ts])
    assert np.max(np.abs(e - e_lin)) < 1e-2 * eps  # neglected terms ~ |e|^2
    assert np.linalg.norm(e[-1]) < 0.05 * eps


# ------------------------------------------------------------------------------------- regulation
def regulate(name: str, q0, ts: float = 0.01, t_end: float = 15.0, goal=(0.0, 0.0, 0.0)):
    """Run a regulation law on the kinematic simulator (zero-order hold Ts, exact arcs)."""
    law = mb.make_mobile_law(name)
    ref = mb.MobileReference(goal)
    base = MobileBase(MobileBaseConfig(), q0)
    V, Q = [], [base.q.copy()]
    for k in range(round(t_end / ts)):
        v, w = law.step(k * ts, base.q, ref)
        base.step(v, w, ts)
        V.append(v)
        Q.append(base.q.copy())
    return np.array(Q), np.array(V)


POS_TOL, ANG_TOL = 0.01, math.radians(1.0)  # the requirement: 1 cm and 1 degree


@pytest.mark.parametrize("q0", [(-1.0, 1.0, 0.0), (1.0, 1.0, math.pi / 2), (0.5, -1.5, -2.5)])
def test_posture_regulation_reaches_the_origin(q0) -> None:
    Q, _ = regulate("posture_regulation", q0)
    assert math.hypot(Q[-1, 0], Q[-1, 1]) < POS_TOL
    assert abs(mb.wrap_angle(Q[-1, 2])) < ANG_TOL


def test_posture_regulation_to_a_goal_posture() -> None:
    goal = (1.0, -0.5, 1.0)
    Q, _ = regulate("posture_regulation", (-0.5, 0.5, 0.0), goal=goal)
    assert math.hypot(Q[-1, 0] - goal[0], Q[-1, 1] - goal[1]) < POS_TOL
    assert abs(mb.wrap_angle(Q[-1, 2] - goal[2])) < ANG_TOL


def test_cartesian_regulation_backward_variant_moves_backward() -> None:
    q0 = (1.0, 0.8, math.pi / 6)  # the origin lies behind: obtuse pointing error
    gamma0 = mb.pointing_error(np.array(q0))
    assert abs(gamma0) > math.pi / 2
    Qb, Vb = regulate("cartesian_regulation_backward", q0)
    Qf, Vf = regulate("cartesian_regulation", q0)
    for Q in (Qb, Qf):
        assert math.hypot(Q[-1, 0], Q[-1, 1]) < POS_TOL
    approach = np.hypot(Qb[:-1, 0], Qb[:-1, 1]) > POS_TOL
    assert np.all(Vb[approach] < 0.0)  # (S11.6): backward throughout the approach
    assert np.any(Vf > 0.0)  # (S11.5) turns round and goes forward
    # acute pointing error: both laws give the same motion (003 Solution 11.16)
    q_acute = (-1.0, 0.5, 0.0)
    np.testing.assert_allclose(regulate("cartesian_regulation_backward", q_acute, t_end=3.0)[0],
                               regulate("cartesian_regulation", q_acute, t_end=3.0)[0], atol=IDENTITY_TOL)


def test_unknown_law_and_bad_gains_refused() -> None:
    with pytest.raises(ValueError, match="known"):
        mb.make_mobile_law("pure_pursuit")
    with pytest.raises(ValueError, match="minimum"):
        mb.make_mobile_law("posture_regulation", mb.PostureRegulationGains(k1=-1.0))
    with pytest.raises(TypeError):
        mb.make_mobile_law("posture_regulation", mb.CartesianRegulationGains())


# ------------------------------------------------------------------------------------------ planning
Q_I, Q_F = (0.0, 0.0, 0.0), (2.0, 1.0, math.pi / 2)  # parking manoeuvre reproducing Fig. S11.1's coefficients


def test_flat_output_path_parking_manoeuvre() -> None:
    path = pm.CartesianPolynomialPath(Q_I, Q_F, k=1.0)
    # 003 Solution 11.8: alpha_x = -6, beta_x = 1, alpha_y = -2, beta_y = 0
    np.testing.assert_allclose(path.alpha, [-6.0, -2.0], atol=IDENTITY_TOL)
    np.testing.assert_allclose(path.beta, [1.0, 0.0], atol=IDENTITY_TOL)
    ends = path.posture(np.array([0.0, 1.0]))
    np.testing.assert_allclose(ends, [Q_I, Q_F], atol=EXACT_TOL)
    # the geometric inputs drive the unicycle along the path: integrate q' = G(q) (v~, w~) in s
    def rhs(s, q):
        v, w = path.inputs(np.array([s]))
        return mb.unicycle_rhs(q, float(v[0]), float(w[0]))

    s = np.linspace(0, 1, 11)
    sol = ivp(rhs, Q_I, 1.0, s)
    np.testing.assert_allclose(sol.y.T, path.posture(s), atol=1e-8)


def test_timed_path_respects_bounds_and_rests_at_the_ends() -> None:
    path = pm.CartesianPolynomialPath(Q_I, Q_F, k=1.0)
    tp = pm.time_path(path, v_max=0.5, omega_max=1.0, dt=0.01)
    assert np.max(np.abs(tp.v)) <= 0.5 * (1 + 1e-3)  # bound imposed on 4001 samples; between them O(1/4001^2)
    assert np.max(np.abs(tp.omega)) <= 1.0 * (1 + 1e-3)
    assert max(np.max(np.abs(tp.v)) / 0.5, np.max(np.abs(tp.omega)) / 1.0) > 0.99  # the shortest time: one is active
    assert tp.v[0] == 0.0 and abs(tp.v[-1]) < IDENTITY_TOL
    np.testing.assert_allclose(tp.q[[0, -1]], [Q_I, Q_F], atol=EXACT_TOL)
    # the timed inputs on the simulator retrace the path (zero-order hold: error O(dt))
    base = MobileBase(MobileBaseConfig(), Q_I)
    for v, w in zip(tp.v[:-1], tp.omega[:-1], strict=True):
        base.step(float(v), float(w), 0.01)
    assert np.linalg.norm(base.q[:2] - np.array(Q_F[:2])) < 0.01
    with pytest.raises(ValueError, match="at least"):
        pm.time_path(path, 0.5, 1.0, 0.01, duration=tp.duration / 2)


def test_chained_form_path_reaches_the_goal() -> None:
    q_f = (1.0, 0.5, math.pi / 2)
    path = pm.ChainedFormPath(Q_I, q_f)
    np.testing.assert_allclose(path.posture(np.array([0.0, path.length])), [Q_I, q_f], atol=EXACT_TOL)

    def rhs(s, q):
        v, w = path.inputs(np.array([s]))
        return mb.unicycle_rhs(q, float(v[0]), float(w[0]))

    sol = ivp(rhs, Q_I, path.length)
    np.testing.assert_allclose(sol.y[:, -1], q_f, atol=1e-8)
    with pytest.raises(ValueError, match="theta_f"):
        pm.ChainedFormPath(Q_I, (1.0, 1.0, 0.0))


def test_figure_eight_inputs_are_those_of_the_unicycle_along_it() -> None:
    dt = 1e-3
    tp = pm.figure_eight(1.0, 10.0, dt, center=(0.5, -0.2))
    np.testing.assert_allclose(tp.q[0], [0.5, -0.2, math.pi / 4], atol=IDENTITY_TOL)
    np.testing.assert_allclose(tp.q[-1, :2], [0.5, -0.2], atol=1e-12)  # one lap closes
    # central differences of the sampled posture = (v cos th, v sin th, omega), error ~ a w0^3 dt^2 / 6 ~ 1e-7
    dq = (tp.q[2:] - tp.q[:-2]) / (2 * dt)
    th = tp.q[1:-1, 2]
    np.testing.assert_allclose(dq[:, 0], tp.v[1:-1] * np.cos(th), atol=1e-6)
    np.testing.assert_allclose(dq[:, 1], tp.v[1:-1] * np.sin(th), atol=1e-6)
    np.testing.assert_allclose(dq[:, 2], tp.omega[1:-1], atol=1e-5)  # omega peaks where v is smallest
    # v^2 = (a w0)^2 (c + (2c - 1)^2), c = cos^2(w0 t): smallest at c = 3/8, v_min = a w0 sqrt(7) / 4 > 0
    assert np.min(tp.v) == pytest.approx(2 * math.pi / 10.0 * math.sqrt(7) / 4, rel=1e-5)  # sampled at 1 ms
