"""QP redundancy resolution with slack variables (rc2_control.qp_redundancy): closed form when no bound is
active, an independent solver (scipy trust-constr) when bounds are active, and the comparison with SNS.

References: 002 §3.2 eqs. (26)-(27); §2.6.1 (SNS at acceleration level, acceleration bounds).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from rc2_control import qp_redundancy as qp
from rc2_control import redundancy as rd
from rc2_control.model import RobotModel

# Solver accuracy: quadprog (active set) and proxqp (proximal, eps 1e-10) solve these 6-variable
# problems (measured agreement ~1e-9); OSQP (ADMM + polishing) at eps 1e-9 polishes to the same active set.
SOLVER_TOL = {"quadprog": 1e-7, "proxqp": 1e-7, "osqp": 1e-6}
ORACLE_TOL = 1e-6  # trust-constr at gtol 1e-12: q̈ of O(1) agrees with quadprog to ~1e-8 (measured)
COST_TOL = 1e-8  # relative excess of the objective over the closed-form optimum (measured <= 1e-10)
ROWS = [0, 2]


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel.from_robot("planar_3r")


def _task(model: RobotModel, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-2.0, 2.0, 3)
    qd = rng.uniform(-1.0, 1.0, 3)
    J = model.jacobian(q)[:3][ROWS]
    return q, qd, J, rng.normal(scale=3.0, size=2), model.jacobian_dot_qd(q, qd)[:3][ROWS]


def _cost(J: np.ndarray, b: np.ndarray, qdd: np.ndarray, slack: np.ndarray) -> float:
    """The objective (26) with the module's damping and slack weight."""
    r = J @ qdd - b
    return float(0.5 * r @ r + 0.5 * qp.DEFAULT_DAMPING**2 * qdd @ qdd + 0.5 * qp.DEFAULT_SLACK_WEIGHT * slack @ slack)


@pytest.mark.parametrize("solver", qp.SOLVERS)
def test_unconstrained_qp_is_the_damped_least_squares_closed_form(model: RobotModel, solver: str) -> None:
    """With inactive bounds the optimum of (26) is q̈ = (JᵀJ + μ² I)⁻¹ Jᵀ (ẍ − J̇ q̇) and ω = 0."""
    for seed in range(4):
        _, _, J, xdd, jdqd = _task(model, seed)
        big = np.full(3, 1e6)
        res = qp.qp_acceleration(J, xdd, jdqd, -big, big, solver=solver)
        mu = qp.DEFAULT_DAMPING
        expected = np.linalg.solve(J.T @ J + mu**2 * np.eye(3), J.T @ (xdd - jdqd))
        b = xdd - jdqd
        no_slack = np.zeros(3)
        # The optimum is flat along the null space of J (curvature μ² = 1e-6): the iterative solvers stop on
        # the optimal *value* before they reach the minimum-norm point; quadprog (active set) reaches it.
        best = _cost(J, b, expected, no_slack)
        assert _cost(J, b, res.qdd, no_slack) - best <= COST_TOL * max(1.0, best)
        if solver == "quadprog":
            assert np.allclose(res.qdd, expected, atol=SOLVER_TOL[solver] * 10)
        assert np.allclose(J @ res.qdd, J @ expected, atol=SOLVER_TOL[solver] * 10)
        assert res.violation == 0.0
        assert np.allclose(res.slack, 0.0, atol=SOLVER_TOL[solver])


def _trust_constr(J: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray, a_max: float) -> np.ndarray:
    """Independent oracle: the same problem by scipy's trust-region interior-point method (trust-constr)."""
    n = J.shape[1]
    P = np.zeros((2 * n, 2 * n))
    P[:n, :n] = J.T @ J + qp.DEFAULT_DAMPING**2 * np.eye(n)
    P[n:, n:] = qp.DEFAULT_SLACK_WEIGHT * np.eye(n)
    c = np.concatenate([-J.T @ b, np.zeros(n)])
    eye = np.eye(n)
    soft = scipy.optimize.LinearConstraint(np.block([[eye, -eye], [-eye, -eye]]), -np.inf, np.concatenate([hi, -lo]))
    box = scipy.optimize.Bounds(np.r_[-a_max * np.ones(n), np.zeros(n)], np.r_[a_max * np.ones(n), np.full(n, np.inf)])
    out = scipy.optimize.minimize(lambda z: 0.5 * z @ P @ z + c @ z, np.zeros(2 * n), jac=lambda z: P @ z + c,
                                  hess=lambda z: P, bounds=box, constraints=[soft], method="trust-constr",
                                  options={"gtol": 1e-12, "xtol": 1e-14, "maxiter": 5000})
    assert out.status in (1, 2), out.message
    return np.asarray(out.x)


@pytest.mark.parametrize("solver", qp.SOLVERS)
def test_active_bounds_match_an_independent_solver(model: RobotModel, solver: str) -> None:
    """Tight and conflicting bounds (soft bound beyond the hard one: slack needed): same optimum as SLSQP."""
    for seed in range(4):
        _, _, J, xdd, jdqd = _task(model, seed)
        b = xdd - jdqd
        lo, hi = np.array([-0.5, -0.2, 3.0]), np.array([0.5, 0.2, 4.0])  # joint 3 must accelerate >= 3
        a_max = 2.0  # ... but cannot exceed 2: conflict, the slack of joint 3 is at least 1
        res = qp.qp_acceleration(J, xdd, jdqd, lo, hi, a_max, solver=solver)
        z = _trust_constr(J, b, lo, hi, a_max)
        tol = max(SOLVER_TOL[solver], ORACLE_TOL) * 10
        assert np.allclose(res.qdd, z[:3], atol=tol)
        assert np.allclose(res.slack, z[3:], atol=tol)
        assert res.slack[2] >= 1.0 - tol and res.violation >= 1.0 - tol
        assert np.all(np.abs(res.qdd) <= a_max + tol), "hard bounds have no slack"


def test_qp_never_has_a_larger_task_cost_than_sns(model: RobotModel) -> None:
    """SNS returns a point inside the bounds (ω = 0), so the QP optimum can only be better (or equal) in the
    objective (26); where SNS scales the task (s < 1), the QP's task error is smaller."""
    rng = np.random.default_rng(7)
    scaled = 0
    for seed in range(30):
        _, _, J, xdd, jdqd = _task(model, seed)
        lim = rng.uniform(0.5, 3.0, 3)
        lo, hi = -lim, lim
        res = qp.qp_acceleration(J, xdd, jdqd, lo, hi)
        sns = rd.sns_acceleration(J, xdd, jdqd, lo, hi)
        b = xdd - jdqd
        assert _cost(J, b, res.qdd, res.slack) <= _cost(J, b, sns.command, np.zeros(3)) + SOLVER_TOL["quadprog"]
        if sns.scale < 0.99:
            scaled += 1
            assert res.task_error < np.linalg.norm(J @ sns.command - b)
    assert scaled >= 3, "the random problems must include infeasible tasks that SNS scales"


def test_joint_acceleration_bounds_keep_one_step_inside_every_bound() -> None:
    """After one step at Q̈_max (or Q̈_min) the joint stays in range, within the velocity bound, and the
    binding bound is met with equality."""
    dt = 1e-2
    q = np.array([0.0, 0.99, -0.5])
    qd = np.array([0.5, 1.0, -1.9])
    lo, hi = qp.joint_acceleration_bounds(q, qd, [-1.0] * 3, [1.0] * 3, 2.0, 50.0, dt)
    for a in (lo, hi):
        q1 = q + qd * dt + 0.5 * a * dt**2
        qd1 = qd + a * dt
        assert np.all(q1 <= 1.0 + 1e-12) and np.all(q1 >= -1.0 - 1e-12)
        assert np.all(np.abs(qd1) <= 2.0 + 1e-12)
        assert np.all(np.abs(a) <= 50.0)
    assert hi[0] == pytest.approx(50.0)  # joint 1: only the acceleration bound binds
    assert hi[1] == pytest.approx(2.0 * (1.0 - 0.99 - 1.0 * dt) / dt**2)  # joint 2: position
    assert lo[2] == pytest.approx((-2.0 + 1.9) / dt)  # joint 3: the velocity bound binds
