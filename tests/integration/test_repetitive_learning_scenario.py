"""Bag-backed test of config/scenarios/planar_2r_repetitive_learning.yaml: repetitive learning control (002
§13.5-13.6, eqs. (94)-(99)) through the real controller and simulator nodes, the trials restarted by sim/reset.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from rc2_control.laws.learning import predict_next_error
from rc2_control.model import RobotModel

pytestmark = pytest.mark.integration

Q0 = np.array([-0.5, 0.8])  # the scenario's initial state
KP, KD = np.array([100.0, 50.0]), np.array([30.0, 10.0])
DT = 1e-3
N = 1000  # samples of a 1 s trial at 1 kHz
STRIDE = N + 1  # the state ending a trial drives the step the reset undoes: trial i starts at i (N + 1) dt
TRIALS = 5
# The decoupled linear model of eq. (98) (with the true robot's mean inertia along the path) predicts joint 1's
# next error; the coupling with joint 2 and the inertia varying along the path leave a gap: measured 12 % on
# the first update (large, low-frequency error), up to 37 % after.
FIRST_RATIO_TOL = 0.25
RATIO_TOL = 0.5
SAME_REF_TOL = 1e-9  # [rad]: t − start_time rounds differently in each trial (float seconds)
FINAL_FRACTION = 0.1  # the fifth trial's error against the first's (measured 3.5 %)


def test_error_shrinks_trial_by_trial_with_exact_restarts(run_scenario, tmp_path: Path) -> None:
    res = run_scenario("planar_2r_repetitive_learning")
    assert res.returncode == 0, res.stdout
    js, ref = res.bag.joint_states(), res.bag.joint_states("controller/reference")
    assert js.t.size >= TRIALS * STRIDE
    index = {round(t * 1e9): i for i, t in enumerate(ref.t)}
    errors = []
    for i in range(TRIALS):
        k0 = i * STRIDE
        assert round(js.t[k0] * 1e9) == round(k0 * DT * 1e9)
        # sim/reset restores the initial state exactly (pybullet's resetJointState): bit for bit
        assert np.array_equal(js.position[k0], Q0), (i, js.position[k0])
        assert np.array_equal(js.velocity[k0], np.zeros(2)), (i, js.velocity[k0])
        rows = [index[round(t * 1e9)] for t in js.t[k0:k0 + N]]  # the controller's reference at each state
        errors.append(ref.position[rows] - js.position[k0:k0 + N])
    # the first trial's reference is the trajectory from the start: every trial ran the same one
    for i in range(1, TRIALS):
        rows0 = [index[round(t * 1e9)] for t in js.t[:N]]
        rows = [index[round(t * 1e9)] for t in js.t[i * STRIDE:i * STRIDE + N]]
        assert np.abs(ref.position[rows] - ref.position[rows0]).max() < SAME_REF_TOL
    norms = [float(np.linalg.norm(e)) for e in errors]
    assert all(b < a for a, b in itertools.pairwise(norms)), norms
    assert norms[-1] < FINAL_FRACTION * norms[0], norms
    # the trial-to-trial factor (β − α W) of eqs. (94)-(95) on joint 1
    model = RobotModel.from_robot("planar_2r")
    rows0 = [index[round(t * 1e9)] for t in js.t[:N]]
    B_true = np.mean([np.diag(model.inertia(q)) for q in ref.position[rows0][::20]], axis=0)
    fv_true = np.array([0.1, 0.1])  # the scenario's simulated friction
    for k in range(TRIALS - 1):
        pred = predict_next_error(errors[k], DT, KP, KD, B_true, fv_true, 1.0, 1.0)
        measured = np.linalg.norm(errors[k + 1][:, 0]) / np.linalg.norm(errors[k][:, 0])
        predicted = np.linalg.norm(pred[:, 0]) / np.linalg.norm(errors[k][:, 0])
        assert predicted < 1.0  # the contraction (95)
        assert abs(measured / predicted - 1.0) < (FIRST_RATIO_TOL if k == 0 else RATIO_TOL), (k, measured, predicted)
    assert "trial 5 ended, RMS tracking error" in res.stdout
    _plot(errors, tmp_path / "repetitive_learning_errors.png")


def _plot(errors: list[np.ndarray], png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    t = np.arange(N) * DT
    for i, e in enumerate(errors):
        ax.semilogy(t, np.linalg.norm(e, axis=1) + 1e-9, label=f"trial {i + 1}")
    ax.set_xlabel("time in the trial [s]")
    ax.set_ylabel("|q_d - q| [rad]")
    ax.set_title("planar_2r_repetitive_learning: tracking error per trial (002 eqs. (94)-(99))")
    ax.legend()
    fig.savefig(png, dpi=80)
    plt.close(fig)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
