"""Closed-chain kinematics (the parallelogram arm) and the error bound of Jacobian-transpose CLIK.

References: 003 ch. 2 (closed chains, (S2.1)); 003 ch. 3 (eq. (3.76) and its error bound).
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control import kinematics_extras as kx
from rc2_control.kinematics import clik_track, planar_dh

EXACT = 1e-12  # a few trigonometric products on O(1) lengths
FD_TOL = 1e-7  # central differences h = 1e-7: error ~ h² + eps/h ~ 1e-9, margin 100


def test_parallelogram_closure_and_forward_kinematics() -> None:
    """The passive joints of (S2.1) close the chain (h = 0), the open branch's DH tip equals the closed form
    p_e, and Newton on the constraints from a perturbed guess finds the same passive joints."""
    arm = kx.ParallelogramArm(0.5, 0.6, 0.9)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, 2)
        qp = arm.passive(q)
        assert qp[0] + qp[1] == pytest.approx(np.pi)  # ϑ2′ + ϑ3′ = π
        assert np.abs(arm.closure(q, qp)).max() < EXACT
        assert np.allclose(arm.ee_open_chain(q, qp), arm.fk(q), atol=EXACT)
        solved = kx.solve_closure(arm.closure, q, qp + rng.normal(scale=0.2, size=2))
        assert np.allclose(np.angle(np.exp(1j * (solved - qp))), 0.0, atol=1e-9)  # same angles modulo 2π
        assert np.abs(arm.closure(q, qp + np.array([0.1, 0.0]))).max() > 1e-3  # an open chain is not closed


def test_parallelogram_jacobian_closed_form_fd_and_implicit_function() -> None:
    """∂p_e/∂q_a: closed form = finite differences of p_e = J_a − J_p H_p⁻¹ H_a from the open branch."""
    arm = kx.ParallelogramArm(0.5, 0.6, 0.9)
    q = np.array([0.4, 1.3])
    qp = arm.passive(q)
    J = arm.jacobian(q)
    assert np.allclose(J, kx.numerical_jacobian(arm.fk, q), atol=FD_TOL)
    J_a = kx.numerical_jacobian(lambda a: arm.ee_open_chain(a, qp), q)
    J_p = kx.numerical_jacobian(lambda p: arm.ee_open_chain(q, p), qp)
    H_a = kx.numerical_jacobian(lambda a: arm.closure(a, qp), q)
    H_p = kx.numerical_jacobian(lambda p: arm.closure(q, p), qp)
    assert np.allclose(kx.closed_chain_jacobian(J_a, J_p, H_a, H_p), J, atol=1e-6)


def test_clik_transpose_error_stays_within_the_bound() -> None:
    """003 eq. (3.76) on a 2R arm tracking a circle: the error of q̇ = Jᵀ K e stays below the bound
    ρ sqrt(λmax/λmin), ρ = λmax ẋ_max / (λmin² σ_min²), and the bound scales as 1/K (checked twice)."""
    arm = planar_dh([1.0, 0.6])
    task = lambda q: arm.position(q)[:2]  # noqa: E731
    jac = lambda q: arm.jacobian(q)[:2]  # noqa: E731
    c, R, w = np.array([0.9, 0.5]), 0.2, 2.0  # circle centre [m], radius [m], angular rate [rad/s]
    x_d = lambda t: c + R * np.array([np.cos(w * t), np.sin(w * t)])  # noqa: E731
    xd_dot = lambda t: R * w * np.array([-np.sin(w * t), np.cos(w * t)])  # noqa: E731
    from rc2_control.kinematics import ik_planar_2r

    q0 = ik_planar_2r(*x_d(0.0), 1.0, 0.6)
    times = np.arange(0.0, 6.0, 1e-3)
    for k_gain in (200.0, 800.0):
        K = np.array([k_gain, 0.5 * k_gain])
        qs, errs = clik_track(task, jac, q0, times, x_d, xd_dot, method="transpose", gain=K)
        sigma = min(np.linalg.svd(jac(q), compute_uv=False)[-1] for q in qs)
        _, bound = kx.clik_transpose_error_bound(K, R * w, sigma)
        steady = errs[times > 1.0].max()
        assert 0 < steady <= bound, (k_gain, steady, bound)
        assert steady > 0.05 * bound  # not vacuous: measured steady error ~ 0.2 of the bound
    assert kx.clik_transpose_error_bound(np.array([800.0, 400.0]), 0.4, 0.3)[0] == pytest.approx(
        kx.clik_transpose_error_bound(np.array([200.0, 100.0]), 0.4, 0.3)[0] / 4)
