"""Momentum residual (002 §20, eqs. (175)-(182)) on synthetic data from RobotModel.forward_dynamics.

The synthetic robot is integrated with semi-implicit Euler (the simulator's scheme), with an optional
external joint torque and viscous friction, so that every property has an exact expectation.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_control.residual import MomentumResidual
from rc2_core.friction import Friction

DT = 1e-3  # [s] joint-state period of the simulator (1 kHz)
# A perfect model and the consistent scheme leave only floating-point round-off: residual samples are
# differences of momenta of order 1 N m s divided by dt = 1e-3 s, so ~1e-16 / 1e-3 per step, growing
# to ~1e-11 over a few thousand steps; 1e-8 N m is far below any threshold (1 N m) and far above that.
NOISE_TOL = 1e-8  # [N m]


def simulate(model: RobotModel, q0: np.ndarray, v0: np.ndarray, steps: int,
             tau_fn: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
             ext_fn: Callable[[float, np.ndarray], np.ndarray] | None = None,
             friction: Callable[[np.ndarray], np.ndarray] | None = None):
    """Semi-implicit Euler: returns t (N+1,), q, v (N+1, n) and the applied torque tau (N, n) per interval."""
    n = model.nv
    q, v = np.array(q0, float), np.array(v0, float)
    Q, V, TAU = [q.copy()], [v.copy()], []
    for k in range(steps):
        t = k * DT
        tau = tau_fn(t, q, v)
        total = tau.copy()
        if ext_fn is not None:
            total = total + ext_fn(t, q)
        if friction is not None:
            total = total + friction(v)
        a = model.forward_dynamics(q, v, total)
        v = v + DT * a
        q = q + DT * v
        Q.append(q.copy())
        V.append(v.copy())
        TAU.append(tau)
    assert len(TAU) == steps and Q[0].shape == (n,)
    return np.arange(steps + 1) * DT, np.array(Q), np.array(V), np.array(TAU)


def run_residual(res: MomentumResidual, Q, V, TAU) -> np.ndarray:
    R = [res.step(Q[0], V[0], np.zeros(res.n), DT)]
    for k in range(1, len(Q)):
        R.append(res.step(Q[k], V[k], TAU[k - 1], DT))
    return np.array(R)


def pd_tracking(model: RobotModel, amp: float, freq_hz: float, center: np.ndarray | None = None):
    """A torque law that drives a fast sinusoid about ``center`` (exercises Coriolis and inertia changes)."""
    n = model.nv
    c = np.zeros(n) if center is None else center

    def tau(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        w = 2 * np.pi * freq_hz
        qd_ref = c + amp * np.sin(w * t + np.arange(n))
        vd_ref = amp * w * np.cos(w * t + np.arange(n))
        return model.gravity(q) + 200.0 * (qd_ref - q) + 20.0 * (vd_ref - v)

    return tau


@pytest.mark.parametrize("robot", ["planar_2r", "planar_3r", "rp_planar"])
def test_zero_without_contact(robot: str) -> None:
    """Perfect model, no external torque: r stays at round-off over 2 s of fast motion."""
    model = RobotModel.from_robot(robot)
    q0 = np.array([0.2, 0.5, 0.1][: model.nv])
    if robot == "rp_planar":
        q0 = np.array([0.2, 0.8])
    amp = 0.3 if robot == "rp_planar" else 1.0
    _t, Q, V, TAU = simulate(model, q0, np.zeros(model.nv), 2000, pd_tracking(model, amp, 1.0, q0))
    if robot == "rp_planar":  # keep the prismatic joint inside its stroke in this check
        assert np.all(Q[:, 1] > 0.3) and np.all(Q[:, 1] < 1.5)
    assert np.max(np.abs(V)) > 1.0, "the motion must be fast for this check to mean something"
    R = run_residual(MomentumResidual(model, gain=100.0), Q, V, TAU)
    assert np.max(np.abs(R)) < NOISE_TOL


def test_step_response_is_first_order() -> None:
    """A step external torque: r(t) = tau_ext (1 - exp(-K_I (t - t0))), 002 eq. (179)."""
    model = RobotModel.from_robot("planar_3r")
    tau_ext = np.array([1.5, -0.7, 0.4])  # [N m]
    t0, K = 0.3, np.array([50.0, 80.0, 120.0])  # onset [s], per-joint gains [1/s]
    k0 = round(t0 / DT)

    def ext(t: float, q: np.ndarray) -> np.ndarray:
        return tau_ext if t >= t0 - 1e-12 else np.zeros(3)

    t, Q, V, TAU = simulate(model, np.array([0.1, 0.4, -0.3]), np.zeros(3), 800, pd_tracking(model, 0.8, 1.5), ext)
    R = run_residual(MomentumResidual(model, gain=K), Q, V, TAU)
    # The interval starting at sample k0 carries the force: it is first seen at sample k0 + 1.
    expected = np.zeros_like(R)
    s = t[k0:] - t[k0]
    expected[k0:] = tau_ext * (1 - np.exp(-np.outer(s, K)))
    assert np.max(np.abs(R[: k0 + 1])) < NOISE_TOL
    assert np.max(np.abs(R - expected)) < NOISE_TOL
    # and it converges: after 10 time constants of the slowest joint r = tau_ext to within e^-10
    assert np.allclose(R[k0 + round(10 / K.min() / DT)], tau_ext, atol=np.exp(-10) * np.abs(tau_ext).max() * 1.01)


def test_friction_model_removes_friction() -> None:
    """Viscous friction in the plant: with the model it cancels; without, it looks like -F_v qd."""
    model = RobotModel.from_robot("planar_2r")
    fv = np.array([0.1, 0.1])  # 001 free swing friction [N m s/rad]
    fric = Friction(fv).torque
    _t, Q, V, TAU = simulate(model, np.array([0.0, 0.0]), np.zeros(2), 1500, lambda t, q, v: np.zeros(2),
                            friction=fric)
    with_model = run_residual(MomentumResidual(model, 100.0, friction=fric), Q, V, TAU)
    without = run_residual(MomentumResidual(model, 100.0), Q, V, TAU)
    assert np.max(np.abs(with_model)) < NOISE_TOL
    # Without the model the friction torque -F_v v_j is an external torque: r is exactly its
    # first-order filter r_{j+1} = r_j + (1 - exp(-K_I dt)) (-F_v v_j - r_j) (002 eq. (179)).
    alpha = 1 - np.exp(-100.0 * DT)
    expected = np.zeros_like(without)
    for j in range(len(V) - 1):
        expected[j + 1] = expected[j] + alpha * (-fv * V[j] - expected[j])
    assert np.max(np.abs(without - expected)) < NOISE_TOL
    assert np.max(np.abs(without)) > 0.1  # friction is clearly visible without the model [N m]


def test_euler_scheme_has_first_order_error() -> None:
    """The textbook rectangle rule errs by O(dt): visible, and far above the consistent scheme."""
    model = RobotModel.from_robot("planar_3r")
    _t, Q, V, TAU = simulate(model, np.array([0.1, 0.4, -0.3]), np.zeros(3), 1000, pd_tracking(model, 1.0, 1.0))
    euler = run_residual(MomentumResidual(model, 100.0, scheme="euler"), Q, V, TAU)
    consistent = run_residual(MomentumResidual(model, 100.0), Q, V, TAU)
    # With |Mdot qd| ~ 10 N m at these speeds, an O(dt) error is ~1e-2 N m: at least 1e-4 to be sure it
    # is the scheme and not round-off, and well under 1 N m.
    assert 1e-4 < np.max(np.abs(euler)) < 1.0
    assert np.max(np.abs(consistent)) < NOISE_TOL


def test_reset_and_bad_input() -> None:
    model = RobotModel.from_robot("planar_2r")
    res = MomentumResidual(model, 10.0)
    assert np.all(res.step([0.1, 0.2], [0.0, 0.0], [0.0, 0.0], DT) == 0)
    r = res.step([0.1, 0.2], [0.01, 0.0], [5.0, 0.0], DT)
    assert np.any(r != 0)
    res.reset()
    assert np.all(res.step([0.1, 0.2], [0.3, 0.0], [0.0, 0.0], DT) == 0)
    with pytest.raises(ValueError):
        res.step([0.1, np.nan], [0.0, 0.0], [0.0, 0.0], DT)
    with pytest.raises(ValueError):
        res.step([0.1], [0.0, 0.0], [0.0, 0.0], DT)
    with pytest.raises(ValueError):
        res.step([0.1, 0.2], [0.0, 0.0], [0.0, 0.0], 0.0)
    with pytest.raises(ValueError):
        MomentumResidual(model, gain=[1.0, -1.0])
    with pytest.raises(ValueError):
        MomentumResidual(model, gain=1.0, scheme="rk4")
