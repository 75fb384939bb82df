"""Approximate feedback linearisation with a GP-learned correction (rc2_control.laws.learned), closed loop on
the pure simulator: eq. (105) holds on the logged data, and under a 20 % mass error the learned correction
reduces the tracking error of plain feedback linearisation.

References: 002 §13.6.1, eqs. (100)-(107).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from rc2_control.laws import Reference, make_law
from rc2_control.laws.learned import GpFlGains, perturbation_model, perturbation_samples
from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.physics import Simulation

DT = 1e-3  # [s]
DURATION_S = 3.0
A = np.array([[0.6, 0.3], [0.5, 0.4]])  # [rad] multi-sine amplitudes per joint
F = np.array([[0.3, 0.7], [0.45, 0.9]])  # [Hz]
EQ105_TOL = 1e-9  # the simulator's semi-implicit Euler step is the model's: δ agrees to round-off (2.7e-13)
IMPROVEMENT = 2.0  # measured: max error 0.083 -> 0.016 rad (5x); the test asks for half the plain error


def _ref(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    w = 2 * np.pi * F
    return (A * np.sin(w * t)).sum(1), (A * w * np.cos(w * t)).sum(1), (-A * w**2 * np.sin(w * t)).sum(1)


def _run(law: object) -> dict[str, np.ndarray]:
    n = round(DURATION_S / DT)
    log = {k: np.zeros((n, 2)) for k in ("q", "qd", "u", "a", "e")}
    ref = Reference(2)
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT, initial_velocity=tuple(_ref(0.0)[1])) as sim:
        for k in range(n):
            ref.set_joint(*_ref(k * DT))
            log["q"][k], log["qd"][k] = sim.q, sim.qd
            tau = law.step(k * DT, sim.q, sim.qd, ref)  # type: ignore[attr-defined]
            log["u"][k], log["a"][k], log["e"][k] = law.last_u, law.last_a, ref.q - sim.q  # type: ignore[attr-defined]
            sim.step(tau)
    return log


def test_gp_correction_reduces_the_tracking_error_under_a_20_percent_mass_error() -> None:
    true = RobotModel.from_robot("planar_2r")
    believed = true.with_mass_scale(0.8)
    law = make_law("fl_gp", believed, GpFlGains(kp=(100.0,), kd=(20.0,)))
    plain = _run(law)  # not fitted yet: plain feedback linearisation (eq. (103) with ε = 0)
    X, delta = perturbation_samples(plain["q"], plain["qd"], plain["u"], plain["a"], DT)
    oracle = np.array([perturbation_model(true, believed, plain["q"][k], plain["qd"][k], plain["a"][k])
                       for k in range(delta.shape[0])])
    assert np.abs(delta - oracle).max() < EQ105_TOL * max(1.0, float(np.abs(delta).max()))
    assert np.abs(delta).max() > 1.0  # the 20 % error is a real perturbation [rad/s^2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scikit-learn's notes on hyper-parameters at their bounds
        law.fit(X, delta)
    mu, std = law.predict(X[::50])
    assert np.abs(mu - delta[::50]).max() < 0.1 * np.abs(delta).max()  # the GP fits its training data
    assert np.all(std >= 0.0)
    learned = _run(law)
    e_plain, e_gp = np.abs(plain["e"]).max(), np.abs(learned["e"]).max()
    assert e_gp * IMPROVEMENT < e_plain, (e_plain, e_gp)


def test_gp_fit_rejects_bad_shapes() -> None:
    law = make_law("fl_gp", RobotModel.from_robot("planar_2r"))
    with pytest.raises(ValueError, match="X must be"):
        law.fit(np.zeros((10, 5)), np.zeros((10, 2)))  # type: ignore[attr-defined]
