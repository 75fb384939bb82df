"""Repetitive learning control and adaptive gravity compensation, closed loop on the pure simulator (no ROS).

References: 002 §13.5-13.6 (eqs. (94)-(99)), §14.2.1 (persistent excitation), §14.3 (eqs. (114)-(117)),
§14.3.3 (reduced-state adaptive law).
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest

from rc2_control.laws import LAWS, Reference, make_law
from rc2_control.laws.learning import RepetitiveLearningGains, contraction_factor, learning_filter, predict_next_error
from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.physics import Simulation

DT = 1e-3  # [s] simulator step
URDF = load_robot_spec("planar_2r").urdf_path
Q0 = np.array([-0.5, 0.8])  # [rad] start of every trial
DELTA = np.array([1.0, -0.8])  # [rad] excursion of the back-and-forth task
PERIOD_S = 2.0
TRIALS = 6
# The decoupled linear model (eq. (98)) predicts joint 1's next error; joint coupling and the inertia
# varying along the path (M11 from 1.7 to 2.3 kg m^2) make the measured ratio differ by up to ~45 % (measured).
RATIO_TOL = 0.5
FIRST_RATIO_TOL = 0.25  # the first update (large, low-frequency error): measured 16 %


@pytest.fixture(scope="module")
def true_model() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


def _task(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    w = 2 * np.pi / PERIOD_S
    return Q0 + DELTA * (1 - np.cos(w * t)) / 2, DELTA * w * np.sin(w * t) / 2, DELTA * w**2 * np.cos(w * t) / 2


def test_learning_filter_and_contraction_closed_forms() -> None:
    """W(0) = 1 and W → K_D/(B s) at high frequency (eq. (98)); with β = α = 1, |1 − W|² < 1 for every ω iff
    K_D² + 2 F K_D >= 2 K_P B, so the check passes for damped gains and fails for a lightly damped loop."""
    kp, kd, B, F = np.array([100.0]), np.array([30.0]), np.array([2.0]), np.array([0.0])
    W = learning_filter(kp, kd, B, F, np.array([0.0, 1e6]))
    assert W[0, 0] == pytest.approx(1.0)
    assert abs(W[0, 1] - kd[0] / (B[0] * 1j * 1e6)) < 1e-9
    assert contraction_factor(kp, kd, B, F, 1.0, 1.0, DT)[0] < 1.0
    assert contraction_factor(kp, np.array([5.0]), B, F, 1.0, 1.0, DT)[0] > 1.0  # 25 < 400: fails
    model = RobotModel.from_robot("planar_2r")
    with pytest.raises(ValueError, match="contraction condition"):
        make_law("repetitive_learning", model, RepetitiveLearningGains(kp=(100.0,), kd=(5.0,)))


def test_repetitive_learning_error_shrinks_trial_by_trial_as_predicted(true_model: RobotModel) -> None:
    """planar_2r with a 20 % mass error in the believed model: v_1 from (99), then (94) with α = β = 1. The
    contraction (95) holds before the first trial; the tracking error decreases monotonically trial by
    trial, and joint 1's ratio matches the linear prediction e_{k+1} = (1 − W) e_k."""
    believed = true_model.with_mass_scale(0.8)
    law = make_law("repetitive_learning", believed,
                   RepetitiveLearningGains(kp=(100.0, 50.0), kd=(30.0, 10.0), period_s=PERIOD_S, dt=DT))
    assert np.all(law.contraction < 1.0)
    n = round(PERIOD_S / DT)
    # the linear model of the *robot* (the oracle): its mean inertia along the task
    B_true = np.mean([np.diag(true_model.inertia(_task(t)[0])) for t in np.linspace(0, PERIOD_S, 50)], axis=0)
    ref = Reference(2)
    errors = []
    with Simulation(URDF, dt=DT, initial_position=tuple(Q0)) as sim:
        for _ in range(TRIALS):
            sim.reset(Q0, np.zeros(2))
            E = np.zeros((n, 2))
            for k in range(n):
                ref.set_joint(*_task(k * DT))
                u = law.step(k * DT, sim.q, sim.qd, ref)
                E[k] = ref.q - sim.q
                sim.step(u)
            errors.append(E)
            law.end_trial()
    norms = [float(np.linalg.norm(E)) for E in errors]
    assert all(b < a for a, b in itertools.pairwise(norms)), norms
    assert norms[-1] < 0.05 * norms[0]
    for k in range(3):
        pred = predict_next_error(errors[k], DT, law.kp, law.kd, B_true, law.fv, 1.0, 1.0)
        measured = np.linalg.norm(errors[k + 1][:, 0]) / np.linalg.norm(errors[k][:, 0])
        predicted = np.linalg.norm(pred[:, 0]) / np.linalg.norm(errors[k][:, 0])
        tol = FIRST_RATIO_TOL if k == 0 else RATIO_TOL
        assert abs(measured / predicted - 1.0) < tol, (k, measured, predicted)


def _run(law_name: str, gains: Any, ref_fn: Any, duration_s: float) -> tuple[Any, np.ndarray, np.ndarray]:
    model = RobotModel.from_robot("planar_2r")
    law = make_law(law_name, model, gains)
    ref = Reference(2)
    n = round(duration_s / DT)
    E, Q = np.zeros((n, 2)), np.zeros((n, 2))
    with Simulation(URDF, dt=DT) as sim:
        for k in range(n):
            ref.set_joint(*ref_fn(k * DT))
            u = law.step(k * DT, sim.q, sim.qd, ref)
            E[k], Q[k] = ref.q - sim.q, sim.q
            sim.step(u)
    return law, E, Q


REG_TOL = 1e-4  # [rad] regulation error after 10 s: measured 2.5e-7 (exponential tail of the transient)


def test_adaptive_gravity_regulation_recovers_g_at_the_goal_not_a_g() -> None:
    """002 eqs. (116)-(117) from a zero estimate: q → q_d, G(q_d) â_g → g(q_d), but a set-point is not
    persistently exciting (4 coefficients, 2 joints): the estimate itself stays wrong and pe_ratio → 0."""
    q_goal = np.array([0.8, -0.5])
    gains = LAWS["adaptive_gravity"].Gains(kp=(100.0,), kd=(20.0,), gamma=2.0, beta=0.5)
    law, E, _Q = _run("adaptive_gravity", gains, lambda t: (q_goal, None, None), 10.0)
    model = RobotModel.from_robot("planar_2r")
    assert np.abs(E[-1]).max() < REG_TOL
    assert np.allclose(law.G(q_goal) @ law.estimate, model.gravity(q_goal), atol=1e-3)
    assert np.linalg.norm(law.estimate - law.a_model) > 0.3
    assert law.status()["pe_ratio"] < 1e-3


A = np.array([[0.6, 0.3], [0.5, 0.4]])  # [rad] multi-sine amplitudes per joint
F = np.array([[0.3, 0.7], [0.45, 0.9]])  # [Hz]


def _multisine(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    w = 2 * np.pi * F
    return (A * np.sin(w * t)).sum(1), (A * w * np.cos(w * t)).sum(1), (-A * w**2 * np.sin(w * t)).sum(1)


def test_reduced_state_adaptive_tracking_learns_gravity_with_persistent_excitation() -> None:
    """002 §14.3.3 (a_m known, a_g adapted from zero): along a multi-sine the excitation ratio stays > 0, the
    estimate approaches a_g and the tracking error is far below the same law without adaptation (γ = 0)."""
    G = LAWS["adaptive_gravity_tracking"].Gains
    law, E, _ = _run("adaptive_gravity_tracking", G(kp=(100.0,), kd=(20.0,), gamma=2.0), _multisine, 10.0)
    _, E0, _ = _run("adaptive_gravity_tracking", G(kp=(100.0,), kd=(20.0,), gamma=0.0), _multisine, 10.0)
    tail = slice(-2000, None)
    assert np.abs(E[tail]).max() < 0.1 * np.abs(E0[tail]).max()  # measured 0.0058 against 0.167 rad
    assert law.status()["pe_ratio"] > 0.01  # measured 0.057
    err0 = np.linalg.norm(law.a_model)  # the initial (zero) estimate's error
    assert np.linalg.norm(law.estimate - law.a_model) < 0.35 * err0  # measured 0.21
