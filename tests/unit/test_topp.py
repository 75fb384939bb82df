"""Time-optimal path timing (rc2_planning.topp) and its use by the planner (``timing_law: time_optimal``).

Oracles: the pendulum swing-up of 000 Ex3 along the straight path under its 200 N m limit, whose true
minimum time is bang-bang in torque and given by quadrature (0.936288 s); a double integrator whose
bang-bang and bang-coast-bang minimum times are closed forms (002 §22.5.2, §22.5.5); the model's own
inverse dynamics of the output motion, evaluated at tens of thousands of instants between grid points
(the torque limit must hold at every one); and, if installed, the independent implementation
``toppra`` on the same path and grid.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_planning.planner import GoalRejected, Limits, Planner
from rc2_planning.topp import (
    DEFAULT_MARGIN,
    FunctionPath,
    LinePath,
    SplinePath,
    TimeOptimalLaw,
    path_coefficients,
    time_optimal,
)

# pendulum of config/robots/pendulum.urdf: m = 10 kg, l = 2 m, CoM at l/2, I about the joint m l^2 / 3
M_P, L_P, G0 = 10.0, 2.0, 9.81
I_P = M_P * L_P**2 / 3.0
MGL = M_P * G0 * L_P / 2.0  # gravity torque amplitude [N m]
TAU_MAX = 200.0  # [N m] URDF effort limit
T_ISSUE = 0.9363  # [s] issue 11: the true minimum time
ISSUE_TOL = 1e-3  # [s] issue 11: our time within 1e-3 s of it
# The output profile is conservative by O(1/N) (sdd constant per interval while the optimum varies with
# gravity): measured 3.5e-4 s at N = 1000 and 7.0e-4 s at N = 500; never below the true optimum.
GRID_EXCESS_1000 = 5e-4
DENSE = 40_001  # instants of the independent torque check (40 per grid interval at N = 1000)
EXACT_NM = 1e-9  # [N m] inverse dynamics of a 200 N m motion: float round-off only
ROUND_OFF = 1e-9  # relative: identities of float computations on O(1) numbers
SEED = 20261215


def pendulum_exact_time(n: int = 400_000) -> float:
    """Bang-bang swing-up time 0 -> pi (rest to rest) of I qdd + MGL sin q = u, |u| <= TAU_MAX, by quadrature.

    Energy along each bang: qd^2 = (2/I)(TAU q - MGL (1 - cos q)) accelerating from 0 and
    qd^2 = (2/I)(TAU (pi - q) + MGL (1 + cos q)) braking into pi; they meet at q* = pi/2 + MGL/TAU.
    T = int dq / qd with q = a + (b - a) w^2 at the singular end (midpoint rule in w).
    """
    qs = math.pi / 2.0 + MGL / TAU_MAX
    w = (np.arange(n) + 0.5) / n
    q1 = qs * w**2
    t1 = np.sum(2.0 * qs * w / np.sqrt(2.0 / I_P * (TAU_MAX * q1 - MGL * (1.0 - np.cos(q1))))) / n
    q2 = math.pi - (math.pi - qs) * w**2
    t2 = np.sum(2.0 * (math.pi - qs) * w / np.sqrt(2.0 / I_P * (TAU_MAX * (math.pi - q2) + MGL * (1.0 + np.cos(q2)))))
    return float(t1 + t2 / n)


def pendulum_ode_time(dt: float = 1e-3) -> float:
    """Same time by integrating the dynamics (RK4): u = +TAU until q = q*, then -TAU until qd = 0.

    Both events are located by secant iterations on the length of the last step, so the result carries
    only the RK4 error (dt^4 ~ 1e-12 here).
    """
    qs = math.pi / 2.0 + MGL / TAU_MAX

    def step(q: float, v: float, u: float, h: float) -> tuple[float, float]:
        def f(qq: float, vv: float) -> tuple[float, float]:
            return vv, (u - MGL * math.sin(qq)) / I_P

        k1 = f(q, v)
        k2 = f(q + 0.5 * h * k1[0], v + 0.5 * h * k1[1])
        k3 = f(q + 0.5 * h * k2[0], v + 0.5 * h * k2[1])
        k4 = f(q + h * k3[0], v + h * k3[1])
        q_next = q + h / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        return q_next, v + h / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])

    def run_until(q: float, v: float, t: float, u: float, event: int) -> tuple[float, float, float]:
        def g(qq: float, vv: float) -> float:
            return qq - qs if event == 0 else -vv

        while True:
            qn, vn = step(q, v, u, dt)
            if g(qn, vn) >= 0.0:
                h0, g0, h1, g1 = 0.0, g(q, v), dt, g(qn, vn)
                for _ in range(30):
                    h = h1 - g1 * (h1 - h0) / (g1 - g0)
                    qh, vh = step(q, v, u, h)
                    h0, g0, h1, g1 = h1, g1, h, g(qh, vh)
                    if abs(g1) < 1e-15:
                        break
                return qh, vh, t + h
            q, v, t = qn, vn, t + dt

    q, v, t = run_until(0.0, 0.0, 0.0, TAU_MAX, 0)
    _, _, t = run_until(q, v, t, -TAU_MAX, 1)
    return t


@pytest.fixture(scope="module")
def pendulum() -> RobotModel:
    return RobotModel.from_robot("pendulum")


@pytest.fixture(scope="module")
def arm() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


@pytest.fixture(scope="module")
def swing_up(pendulum: RobotModel) -> TimeOptimalLaw:
    return time_optimal(pendulum, LinePath([0.0], [math.pi]), intervals=1000)


def dense_torque_ratio(model: RobotModel, law: TimeOptimalLaw, limit: np.ndarray, samples: int = DENSE) -> float:
    """max |tau_i| / limit_i at ``samples`` instants plus both sides of every grid time (independent check)."""
    t = np.concatenate((np.linspace(law.t_start, law.t_end, samples), law.t_grid[1:-1] - 1e-12,
                        law.t_grid[1:-1] + 1e-12))
    q, qd, qdd = law.evaluate(t)
    return max(float(np.max(np.abs(model.inverse_dynamics(q[j], qd[j], qdd[j])) / limit)) for j in range(t.size))


# ----------------------------------------------------------------------------- pendulum (000 Ex3)
def test_oracles_agree() -> None:
    """The two oracles of the pendulum time (quadrature, ODE) agree with each other and with the issue."""
    T_quad, T_ode = pendulum_exact_time(), pendulum_ode_time()
    assert T_quad == pytest.approx(T_ode, abs=1e-9)  # midpoint quadrature (4e5 nodes) vs RK4 at 1 ms
    assert T_quad == pytest.approx(T_ISSUE, abs=5e-5)  # the issue rounds to 4 decimals


def test_pendulum_swing_up_time(swing_up: TimeOptimalLaw) -> None:
    """000 Ex3 / issue 11: 0.9363 s within 1e-3 s; conservative by O(1/N), never faster than the optimum."""
    T_exact = pendulum_exact_time()
    assert abs(swing_up.duration - T_ISSUE) <= ISSUE_TOL
    assert T_exact <= swing_up.duration <= T_exact + GRID_EXCESS_1000
    q, qd, _ = swing_up.evaluate(np.array([swing_up.t_start, swing_up.t_end]))
    np.testing.assert_allclose(q[:, 0], [0.0, math.pi], atol=1e-12)
    np.testing.assert_allclose(qd[:, 0], [0.0, 0.0], atol=1e-12)


def test_pendulum_torque_is_bang_bang_with_the_closed_form_switch(pendulum: RobotModel,
                                                                  swing_up: TimeOptimalLaw) -> None:
    """Torque +200 N m up to q* = pi/2 + MGL/TAU, then -200 N m (each interval holds its weakest point)."""
    t = np.linspace(0.0, swing_up.t_end, 4001)
    q, qd, qdd = swing_up.evaluate(t)
    tau = np.array([pendulum.inverse_dynamics(q[j], qd[j], qdd[j])[0] for j in range(t.size)])
    q_switch = math.pi / 2.0 + MGL / TAU_MAX
    # within an interval gravity changes by at most MGL pi / N = 0.31 N m at N = 1000 (the interval's constant
    # sdd is set by its worst point); the interval holding the switch is mixed
    BANG_TOL = 0.35
    near = np.abs(q[:, 0] - q_switch) <= 2 * math.pi / 1000
    assert np.all(tau[(q[:, 0] < q_switch) & ~near] >= TAU_MAX - BANG_TOL)
    assert np.all(tau[(q[:, 0] > q_switch) & ~near] <= -TAU_MAX + BANG_TOL)
    u = swing_up.u
    i_switch = int(np.argmax(u < 0.0))  # first braking interval
    assert abs(swing_up.s_grid[i_switch] * math.pi - q_switch) <= 2 * math.pi / 1000


def test_pendulum_torque_never_exceeds_the_limit_between_grid_points(pendulum: RobotModel,
                                                                      swing_up: TimeOptimalLaw) -> None:
    """Dense check (40 instants per interval + both sides of every grid time) with the model's RNEA."""
    ratio = dense_torque_ratio(pendulum, swing_up, np.array([TAU_MAX]))
    assert ratio <= 1.0
    assert ratio >= 1.0 - 2 * DEFAULT_MARGIN  # and the limit is used: bang-bang reaches it
    assert swing_up.peak_ratio <= 1.0


# ----------------------------------------------------------------------------- double integrator
class PointMass:
    """tau = m qdd (no gravity, no Coriolis): a double integrator with a force limit."""

    def __init__(self, n: int, mass: float, limit: float) -> None:
        self.nv = n
        self.m = mass
        self._limit = np.full(n, limit)

    @property
    def effort_limit(self) -> np.ndarray:
        return self._limit

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self.m * np.asarray(qdd, dtype=float)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return np.zeros(self.nv)


def test_double_integrator_bang_bang_closed_form() -> None:
    """|m qdd| <= F over a distance L: T = 2 sqrt(L m / F) (002 §22.5.2), exact on the grid (switch at L/2)."""
    L, m, F = 3.0, 2.0, 5.0
    law = time_optimal(PointMass(1, m, F), LinePath([0.0], [L]), intervals=200)
    T = 2.0 * math.sqrt(L * m / F) / math.sqrt(1.0 - DEFAULT_MARGIN)  # the margin keeps (1 - margin) F
    assert law.duration == pytest.approx(T, rel=ROUND_OFF)
    _, qd, qdd = law.evaluate(np.array([0.25 * T, 0.75 * T, 0.5 * T]))
    np.testing.assert_allclose(qdd[:2, 0], [F / m * (1 - DEFAULT_MARGIN), -F / m * (1 - DEFAULT_MARGIN)],
                               rtol=ROUND_OFF)
    assert qd[2, 0] == pytest.approx(math.sqrt(L * F / m * (1 - DEFAULT_MARGIN)), rel=ROUND_OFF)  # peak speed


def test_double_integrator_bang_coast_bang_closed_form() -> None:
    """|qd| <= V, |qdd| <= A: T = (L A + V^2) / (A V) (002 §22.5.5); switch points s = V^2/(2A) on the grid."""
    L, V, A = 1.0, 0.5, 1.0
    law = time_optimal(PointMass(1, 1.0, 1.0), LinePath([0.0], [L]), velocity_limit=V, acceleration_limit=A,
                       use_effort=False, intervals=1000, margin=0.0)
    assert law.duration == pytest.approx((L * A + V * V) / (A * V), rel=1e-9)
    _, qd, _ = law.evaluate(np.linspace(0.0, law.duration, 2001))
    assert np.max(np.abs(qd)) <= V * (1 + ROUND_OFF)


def test_double_integrator_with_an_initial_speed() -> None:
    """Start at v0 > 0, stop at L: peak speed vp = sqrt(A L + v0^2 / 2), T = (2 vp - v0) / A (switch at
    s = (vp^2 - v0^2) / (2 A) = L/4 for L = A = v0 = 1, a grid point)."""
    L, A, v0 = 1.0, 1.0, 1.0
    law = time_optimal(PointMass(1, 1.0, A), LinePath([0.0], [L]), intervals=400, margin=0.0, sd_start=v0 / L)
    vp = math.sqrt(A * L + v0 * v0 / 2.0)
    assert law.duration == pytest.approx((2.0 * vp - v0) / A, rel=ROUND_OFF)
    _, qd, _ = law.evaluate(np.array([law.t_start + 1e-12, law.t_end]))
    np.testing.assert_allclose(qd[:, 0], [v0, 0.0], atol=1e-9)
    with pytest.raises(ValueError, match="not controllable"):  # too fast to stop within L: v0^2 / (2 A) > L
        time_optimal(PointMass(1, 1.0, A), LinePath([0.0], [L]), intervals=100, sd_start=1.5)


def test_two_joint_straight_line_follows_the_slowest_joint() -> None:
    """A straight line in joint space with per-joint limits: the joint with the least room sets T (002 §22.5.2)."""
    L = np.array([1.0, -2.0])
    F = np.array([4.0, 2.0])  # joint 1 needs T = 2 sqrt(2 / 2) = 2, joint 0 needs 2 sqrt(1 / 4) = 1
    law = time_optimal(PointMass(2, 1.0, 1.0), LinePath([0.0, 0.0], L), effort_limit=F, intervals=100, margin=0.0)
    assert law.duration == pytest.approx(2.0, rel=ROUND_OFF)


# ----------------------------------------------------------------------------- general paths
def test_law_is_consistent_with_its_path(arm: RobotModel) -> None:
    """qd = dq/dt and qdd = dqd/dt (central differences); the path coefficients a, b, c reproduce RNEA."""
    path = SplinePath(np.array([[0.0, 0.0], [0.7, -0.4], [1.2, 0.5], [0.4, 1.0]]))
    law = time_optimal(arm, path, intervals=400)
    h = 1e-6
    t = np.linspace(law.t_start + 0.01, law.t_end - 0.01, 97)
    _, qd, qdd = law.evaluate(t)
    qp, qdp, _ = law.evaluate(t + h)
    qm, qdm, _ = law.evaluate(t - h)
    FD_TOL = 1e-6  # central difference error h^2 |q'''| ~ 1e-11 plus round-off eps |q| / h ~ 1e-10, and the
    # one-sided jump of qdd at a grid time inside [t - h, t + h] (at most |du| h ~ 1e-5 x rate): scaled below
    np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=FD_TOL)
    jump = np.abs((qdp - qdm) / (2 * h) - qdd)
    assert np.median(jump) <= 1e-4  # where no grid time falls between t - h and t + h: difference error only
    s = np.linspace(path.s_start, path.s_end, 11)
    dyn = path_coefficients(arm, path, s)
    for j in range(s.size):  # tau = a sdd + b sd^2 + c for arbitrary (sd, sdd)
        sd, sdd = 0.7, -1.3
        tau = arm.inverse_dynamics(dyn.q[j], dyn.dq[j] * sd, dyn.dq[j] * sdd + dyn.ddq[j] * sd * sd)
        np.testing.assert_allclose(dyn.a[j] * sdd + dyn.b[j] * sd * sd + dyn.c[j], tau, atol=EXACT_NM)


def test_planar_2r_spline_keeps_every_limit_densely(arm: RobotModel) -> None:
    """Torque, velocity and acceleration limits together, each checked at 40 k instants."""
    path = SplinePath(np.array([[0.0, 0.0], [0.9, -0.7], [1.5, 0.6], [0.2, 1.1]]))
    vel, acc = np.array([3.0, 4.0]), np.array([20.0, 30.0])
    tau_lim = np.asarray(arm.effort_limit, dtype=float)
    law = time_optimal(arm, path, velocity_limit=vel, acceleration_limit=acc, intervals=500)
    assert dense_torque_ratio(arm, law, tau_lim) <= 1.0
    _, qd, qdd = law.evaluate(np.linspace(law.t_start, law.t_end, DENSE))
    assert np.max(np.abs(qd) / vel) <= 1.0
    assert np.max(np.abs(qdd) / acc) <= 1.0
    # each limit is active somewhere (the timing is not slower than needed)
    assert max(np.max(np.abs(qd) / vel), np.max(np.abs(qdd) / acc), dense_torque_ratio(arm, law, tau_lim)) >= 0.999


def test_function_path_matches_line_path(pendulum: RobotModel, swing_up: TimeOptimalLaw) -> None:
    """A callable path (q = pi s with its derivatives) gives the same timing as the line."""
    def f(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return math.pi * s[:, None], np.full((s.size, 1), math.pi), np.zeros((s.size, 1))

    law = time_optimal(pendulum, FunctionPath(f, 0.0, 1.0), intervals=1000)
    assert law.duration == pytest.approx(swing_up.duration, rel=ROUND_OFF)


def test_infeasible_and_bad_requests_are_refused(pendulum: RobotModel) -> None:
    """Gravity above the limit on the path (m g l/2 = 98.1 N m > 50 N m near pi/2), a wrong model size, no limit."""
    with pytest.raises(ValueError, match="not controllable"):  # from rest it can never get past pi/2
        time_optimal(pendulum, LinePath([0.0], [math.pi]), effort_limit=50.0)
    with pytest.raises(ValueError, match="not controllable"):  # starts at rest where gravity exceeds the limit
        time_optimal(pendulum, LinePath([1.5], [1.7]), effort_limit=50.0)
    with pytest.raises(ValueError, match="joints"):
        time_optimal(pendulum, LinePath([0.0, 0.0], [1.0, 1.0]))
    with pytest.raises(ValueError, match="at least one"):
        time_optimal(pendulum, LinePath([0.0], [1.0]), use_effort=False)
    with pytest.raises(ValueError, match="no length"):
        LinePath([1.0], [1.0])


def test_dense_check_is_what_keeps_the_limit(arm: RobotModel) -> None:
    """Without the solve-check rounds (one round, limits at the sub-points only) the same problem is refused,
    so the tightening rounds are doing real work on this path."""
    path = SplinePath(np.array([[0.0, 0.0], [0.9, -0.7], [1.5, 0.6], [0.2, 1.1]]))
    law = time_optimal(arm, path, intervals=60, subdivisions=1, check_points=16)
    assert law.iterations >= 2
    assert dense_torque_ratio(arm, law, np.asarray(arm.effort_limit, dtype=float)) <= 1.0
    with pytest.raises(ValueError, match="dense limit check"):
        time_optimal(arm, path, intervals=60, subdivisions=1, check_points=16, max_rounds=1)


# ----------------------------------------------------------------------------- toppra as an oracle
def _toppra(model: RobotModel, path: SplinePath | LinePath, limit: np.ndarray, intervals: int,
            interpolation: bool) -> float:
    ta = pytest.importorskip("toppra")
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    class _Path(ta.interpolator.AbstractGeometricPath):  # type: ignore[misc]
        def __call__(self, s, order=0):  # type: ignore[no-untyped-def]
            out = path.evaluate(np.atleast_1d(np.asarray(s, dtype=float)))[order]
            return out if np.ndim(s) else out[0]

        @property
        def dof(self) -> int:
            return path.n

        @property
        def path_interval(self) -> np.ndarray:
            return np.array([path.s_start, path.s_end])

    scheme = constraint.DiscretizationType.Interpolation if interpolation else constraint.DiscretizationType.Collocation
    cons = constraint.JointTorqueConstraint(model.inverse_dynamics, np.column_stack([-limit, limit]),
                                            np.zeros(path.n), discretization_scheme=scheme)
    inst = algo.TOPPRA([cons], _Path(), gridpoints=np.linspace(path.s_start, path.s_end, intervals + 1),
                       parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0.0, 0.0)
    assert traj is not None
    return float(traj.path_interval[1])


@pytest.mark.parametrize("case", ["pendulum", "planar_2r"])
def test_agrees_with_toppra(case: str, pendulum: RobotModel, arm: RobotModel) -> None:
    """Same path and grid: toppra's interpolation scheme imposes the limits at both ends of every interval with
    the same constant-sdd motion, so it must find our time up to our margin and extra check points; its
    collocation scheme (limits at the grid points only) differs by its O(1/N) grid error."""
    pytest.importorskip("toppra")
    if case == "pendulum":
        model, path = pendulum, LinePath([0.0], [math.pi])
    else:
        model, path = arm, SplinePath(np.array([[0.0, 0.0], [0.9, -0.7], [1.5, 0.6], [0.2, 1.1]]))
    limit = np.asarray(model.effort_limit, dtype=float)
    N = 500
    ours = time_optimal(model, path, intervals=N).duration
    interp = _toppra(model, path, limit, N, interpolation=True)
    colloc = _toppra(model, path, limit, N, interpolation=False)
    # ours imposes more points per interval and keeps a 1e-7 margin (+5e-8 relative time), toppra's solver has its
    # own small slack: measured agreement 2e-7 relative (pendulum) and 1e-7 (planar_2r)
    SAME_SCHEME_TOL = 1e-5
    assert ours == pytest.approx(interp, rel=SAME_SCHEME_TOL)
    # collocation: O(1/N) grid error, 7e-4 s of 0.94 s for the pendulum at N = 500 (measured)
    GRID_TOL = 2e-3
    assert ours == pytest.approx(colloc, rel=GRID_TOL)


# ----------------------------------------------------------------------------- planner
def _limits(model: RobotModel) -> Limits:
    return Limits(lower=np.asarray(model.lower_limit, dtype=float), upper=np.asarray(model.upper_limit, dtype=float),
                  velocity=np.asarray(model.velocity_limit, dtype=float), effort=np.asarray(model.effort_limit,
                                                                                             dtype=float))


def test_planner_time_optimal_joint_goal(pendulum: RobotModel, swing_up: TimeOptimalLaw) -> None:
    """``timing_law: time_optimal``: the plan is the swing-up law sampled at the sample period."""
    planner = Planner(pendulum, "time_optimal", _limits(pendulum), sample_period_s=1e-3, minimize_time=True)
    plan = planner.plan_joint([0.0], [math.pi], 5.0)
    assert plan.duration == pytest.approx(swing_up.duration, rel=ROUND_OFF)
    assert plan.samples.t[-1] == pytest.approx(plan.duration, abs=1e-12)
    q, qd, qdd = swing_up.evaluate(plan.samples.t)
    np.testing.assert_allclose(plan.samples.q, q, atol=1e-12)
    np.testing.assert_allclose(plan.samples.qd, qd, atol=1e-12)
    np.testing.assert_allclose(plan.samples.qdd, qdd, atol=1e-9)
    assert plan.peak_effort <= 1.0


def test_planner_time_optimal_slowed_to_a_longer_duration(pendulum: RobotModel) -> None:
    """Without minimize_time a longer duration is the optimal motion slowed uniformly (limits kept, 002 eq. (187));
    a shorter one than the optimum is refused with the optimum in the message."""
    planner = Planner(pendulum, "time_optimal", _limits(pendulum), sample_period_s=1e-3)
    plan = planner.plan_joint([0.0], [math.pi], 1.5)
    assert plan.duration == pytest.approx(1.5, abs=1e-12)
    assert plan.peak_effort <= 1.0
    with pytest.raises(GoalRejected, match="fastest motion"):
        planner.plan_joint([0.0], [math.pi], 0.9)


def test_planner_time_optimal_waypoints(arm: RobotModel) -> None:
    """Waypoints become a spline path through them (and the start), timed optimally; it passes every point."""
    planner = Planner(arm, "time_optimal", _limits(arm), sample_period_s=1e-3, minimize_time=True)
    pts = np.array([[0.9, -0.7], [1.5, 0.6], [0.2, 1.1]])
    plan = planner.plan_waypoints([0.0, 0.0], pts, None)
    assert plan.peak_effort <= 1.0
    np.testing.assert_allclose(plan.samples.q[-1], pts[-1], atol=1e-12)
    for p in pts[:-1]:  # passed within one sample's motion
        assert np.min(np.linalg.norm(plan.samples.q - p, axis=1)) <= 1e-3 * 5.0
    with pytest.raises(ValueError, match="viscous friction"):
        Planner(arm, "time_optimal", _limits(arm), viscous_friction=np.array([0.1, 0.1]))
