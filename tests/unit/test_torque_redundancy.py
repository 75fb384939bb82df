"""Redundancy at torque level (rc2_control.torque_redundancy and its laws): KKT optimality, comparison
with an independent constrained least squares, and the torque build-up of the plain torque norm in a
closed-loop simulation (law + rc2_sim.physics.Simulation, no ROS).

References: 002 §3 (eq. (21) and the three torque norms), §3.1 and eqs. (22)-(25).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from rc2_control import torque_redundancy as tr
from rc2_control.laws import LAWS, Reference, make_law
from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.physics import Simulation

EXACT = 1e-9  # identities of a few 3x3 solves / SVDs on O(1)-O(10) numbers: round-off ~1e-13, margin 1e4
ROWS = [0, 2]  # the planar arm's task rows: world x and z (the course's planar x, y)


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel.from_robot("planar_3r")


def _problem(model: RobotModel, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-2.0, 2.0, 3)
    qd = rng.uniform(-1.0, 1.0, 3)
    J = model.jacobian(q)[:3][ROWS]
    M = model.inertia(q)
    n = model.nle(q, qd)
    xdd = rng.normal(size=2) - model.jacobian_dot_qd(q, qd)[:3][ROWS]
    return q, qd, J, M, n, xdd


def _null_space_least_squares(A: np.ndarray, b: np.ndarray, W: np.ndarray) -> np.ndarray:
    """Independent oracle: min ½ τᵀ W τ s.t. A τ = b by parametrising τ = τ_p + N z (scipy null space) and
    solving the unconstrained least squares in z with a Cholesky factor of W (numpy lstsq)."""
    tau_p = np.linalg.lstsq(A, b, rcond=None)[0]
    N = scipy.linalg.null_space(A)
    L = np.linalg.cholesky(W)  # W = L Lᵀ, τᵀ W τ = ‖Lᵀ τ‖²
    z = np.linalg.lstsq(L.T @ N, -L.T @ tau_p, rcond=None)[0]
    return tau_p + N @ z


@pytest.mark.parametrize("norm", tr.TORQUE_NORMS)
def test_torque_optimal_satisfies_kkt_and_matches_independent_least_squares(model: RobotModel, norm: str) -> None:
    """002 §3: each closed form satisfies the task (J q̈ = ẍ with q̈ from the model's forward dynamics),
    the KKT stationarity W τ = Aᵀ λ, and equals an independent null-space least-squares solution."""
    for seed in range(6):
        q, qd, J, M, n, xdd = _problem(model, seed)
        tau = tr.torque_optimal(J, M, n, xdd, norm)
        qdd = model.forward_dynamics(q, qd, tau)  # Pinocchio ABA, independent of the closed form
        assert np.allclose(J @ qdd, xdd, atol=EXACT)
        A, b = tr.torque_constraint(J, M, n, xdd)
        W = tr.torque_weight(M, norm)
        lam = np.linalg.lstsq(A.T, W @ tau, rcond=None)[0]
        assert np.allclose(A.T @ lam, W @ tau, atol=EXACT), "W τ must lie in the row space of A (KKT)"
        assert np.allclose(tau, _null_space_least_squares(A, b, W), atol=EXACT)


def test_each_norm_is_smallest_in_its_own_metric(model: RobotModel) -> None:
    """Each solution has the smallest value of its own norm among the three (and never a larger one)."""
    for seed in range(6):
        _, _, J, M, n, xdd = _problem(model, seed)
        taus = {k: tr.torque_optimal(J, M, n, xdd, k) for k in tr.TORQUE_NORMS}
        for k in tr.TORQUE_NORMS:
            W = tr.torque_weight(M, k)
            own = taus[k] @ W @ taus[k]
            for other in taus.values():
                assert own <= other @ W @ other + EXACT


def test_lq_solve_closed_form_eqs_22_25() -> None:
    """002 eqs. (22)-(25): x = x₀ + J_W^# (y − J x₀) = J_W^# y + (I − J_W^# J) x₀, and it is the
    minimiser (KKT: W (x − x₀) = Jᵀ λ, J x = y)."""
    rng = np.random.default_rng(3)
    J = rng.normal(size=(2, 4))
    R = rng.normal(size=(4, 4))
    W = R @ R.T + 4 * np.eye(4)
    y, x0 = rng.normal(size=2), rng.normal(size=4)
    x = tr.lq_solve(J, y, W, x0)
    Wi = np.linalg.inv(W)
    JW = Wi @ J.T @ np.linalg.inv(J @ Wi @ J.T)
    assert np.allclose(x, JW @ y + (np.eye(4) - JW @ J) @ x0, atol=EXACT)
    assert np.allclose(J @ x, y, atol=EXACT)
    lam = np.linalg.lstsq(J.T, W @ (x - x0), rcond=None)[0]
    assert np.allclose(J.T @ lam, W @ (x - x0), atol=EXACT)
    with pytest.raises(ValueError, match="positive definite"):
        tr.lq_solve(J, y, -W)
    with pytest.raises(ValueError, match="full row rank"):
        tr.lq_solve(np.vstack([J[0], J[0]]), y)


def test_acceleration_lq_realises_the_task(model: RobotModel) -> None:
    """The LQ torque realises J q̈ = ẍ and its q̈ is the projection of q̈₀ onto the task's affine set."""
    q, qd, J, M, n, xdd = _problem(model, 11)
    qdd0 = -5.0 * qd
    tau = tr.acceleration_lq(J, M, n, xdd, qdd0, M)
    qdd = model.forward_dynamics(q, qd, tau)
    assert np.allclose(J @ qdd, xdd, atol=EXACT)
    d = qdd - qdd0
    assert np.allclose(scipy.linalg.null_space(J).T @ (M @ d), 0.0, atol=EXACT)  # M(q̈ − q̈₀) ⟂ null(J)


def test_laws_registered_and_equal_to_the_pure_functions(model: RobotModel) -> None:
    """The registered laws build ẍ_c = ẍ_d + Kd (ẋ_d − ẋ) + Kp e − J̇ q̇ and return the pure function's torque."""
    q, qd, J, M, n, _ = _problem(model, 5)
    ref = Reference(3)
    ref.x = model.fk(q)[:3, 3] + np.array([0.01, 0.0, -0.02])
    ref.xd = np.array([0.1, 0.0, 0.05])
    ref.xdd = np.array([0.3, 0.0, -0.2])
    e = (ref.x - model.fk(q)[:3, 3])[ROWS]
    xdd = ref.xdd[ROWS] + 20.0 * (ref.xd[ROWS] - J @ qd) + 100.0 * e - model.jacobian_dot_qd(q, qd)[:3][ROWS]
    for name, norm in (("torque_min_norm", "I"), ("torque_min_norm_minv2", "Minv2"),
                       ("torque_min_norm_minv", "Minv")):
        assert name in LAWS
        u = make_law(name, model).step(0.0, q, qd, ref)
        assert np.allclose(u, tr.torque_optimal(J, M, n, xdd, norm), atol=EXACT)
    u = make_law("torque_lq", model).step(0.0, q, qd, ref)
    assert np.allclose(u, tr.acceleration_lq(J, M, n, xdd, -5.0 * qd, M), atol=EXACT)


# --- closed loop: torque build-up on a long trajectory ---------------------------------------------------

DT = 1e-3  # [s], the simulator's default step
DURATION_S = 8.0  # two turns of the circle: the build-up of the plain norm shows after about 4 s
Q0 = (0.3, 1.0, 0.8)  # a non-singular start [rad]
RADIUS_M = 0.2
OMEGA = 2 * np.pi * 0.25  # one turn every 4 s [rad/s]
BUILD_UP_RATIO = 10.0  # measured ~100 (plain norm saturates at the 100 N m URDF limit, M⁻² stays < 1 N m)
TRACKING_TOL_M = 1e-3  # M⁻²-weighted law after the start transient: measured ~6e-5 m


def _run_circle(law_name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Track a circle in a horizontal plane (zero gravity: the arm of 002 §3's example lies on a table)."""
    model = RobotModel.from_robot("planar_3r").with_gravity((0.0, 0.0, 0.0))
    law = make_law(law_name, model)
    ref = Reference(3)
    p0 = model.fk(np.array(Q0))[:3, 3]
    n_steps = round(DURATION_S / DT)
    taus, errs, qds = np.zeros((n_steps, 3)), np.zeros((n_steps, 2)), np.zeros((n_steps, 3))
    with Simulation(load_robot_spec("planar_3r").urdf_path, dt=DT, gravity=(0.0, 0.0, 0.0),
                    initial_position=Q0) as sim:
        for k in range(n_steps):
            t = k * DT
            c, s = np.cos(OMEGA * t), np.sin(OMEGA * t)
            ref.x = p0 + RADIUS_M * np.array([c - 1.0, 0.0, s])
            ref.xd = RADIUS_M * OMEGA * np.array([-s, 0.0, c])
            ref.xdd = -RADIUS_M * OMEGA**2 * np.array([c, 0.0, s])
            u = law.step(t, sim.q, sim.qd, ref)
            res = sim.step(u)
            taus[k], errs[k], qds[k] = res.effort, law.task_error, sim.qd
    return taus, errs, qds


def test_plain_torque_norm_builds_up_torque_where_inverse_inertia_weighted_does_not() -> None:
    """002 §3: min ‖τ‖² is "good for short trajectories, otherwise it can lead to torque oscillations";
    min ‖τ‖²_{M⁻²} is "to be preferred". Compared on the torque envelope of the second half of the run."""
    tau_i, _, qd_i = _run_circle("torque_min_norm")
    tau_w, err_w, qd_w = _run_circle("torque_min_norm_minv2")
    half = tau_i.shape[0] // 2
    first_i = np.abs(tau_i[1000:half]).max()  # after the 1 s start transient (zero initial velocity)
    env_i, env_w = np.abs(tau_i[half:]).max(), np.abs(tau_w[half:]).max()
    assert env_i > BUILD_UP_RATIO * env_w, (env_i, env_w)
    assert env_i > first_i, "the plain norm's envelope must grow along the trajectory"
    assert np.abs(qd_i).max() > BUILD_UP_RATIO * np.abs(qd_w[1000:]).max()  # self-motion: the cause
    assert np.abs(err_w[1000:]).max() < TRACKING_TOL_M
