"""Kinematic calibration (rc2_control.calibration): regressor, recovery of perturbed DH parameters, noise.

References: 002 §1 (eqs. (1)-(7), algorithm §1.3, example 1.3.2).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rc2_control import calibration as cal
from rc2_control import kinematics as kin

RECOVERY_TOL = 1e-6  # issue 7: perturbed DH parameters recovered from noise-free data to 1e-6
FD_TOL = 1e-8  # central differences, h = 1e-6, O(1) link lengths: ~1e-11 truncation + ~1e-10 round-off
N_EXPERIMENTS = 25  # configurations per calibration: 50-75 equations for 6-15 parameters


def spatial_arm() -> kin.DHTable:
    """A 4R spatial arm with non-trivial twists and offsets (nominal)."""
    return kin.DHTable(a=(0.05, 0.45, 0.1, 0.0), alpha=(math.pi / 2, 0.0, math.pi / 2, 0.0),
                       d=(0.35, 0.0, 0.0, 0.4), theta=(0.0, 0.0, 0.0, 0.0))


def perturb(table: kin.DHTable, idx: list[int], rng: np.random.Generator, size: float = 0.02) -> kin.DHTable:
    psi = table.parameters()
    psi[idx] += rng.uniform(-size, size, len(idx))
    return table.with_parameters(psi)


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_regressor_matches_finite_differences(convention: kin.Convention) -> None:
    """002 eq. (3): each column of Φ is ∂p/∂(parameter), here against central differences."""
    base = spatial_arm()
    table = kin.DHTable(a=base.a, alpha=base.alpha, d=base.d, theta=base.theta, joint_types="RRPR",
                        convention=convention)
    q = np.array([0.3, -0.5, 0.2, 0.9])
    Phi = cal.position_regressor(table, q)
    psi = table.parameters()
    h = 1e-6
    for k in range(psi.shape[0]):
        e = np.zeros_like(psi)
        e[k] = h
        fd = (table.with_parameters(psi + e).position(q) - table.with_parameters(psi - e).position(q)) / (2 * h)
        assert np.allclose(Phi[:, k], fd, atol=FD_TOL), k


def test_link_length_regressor_closed_form_example_1_3_2() -> None:
    """002 §1.3.2: for the 2R arm Δp = φ(q) Δl with φ(q) = [[c1, c12], [s1, s12]]."""
    table = kin.planar_dh((1.0, 0.6))
    q = np.array([0.4, 0.7])
    Phi = cal.position_regressor(table, q, coords=(0, 1))[:, cal.parameter_indices(table, ("a",))]
    assert np.allclose(Phi, [[math.cos(0.4), math.cos(1.1)], [math.sin(0.4), math.sin(1.1)]], atol=1e-14)


def test_planar_calibration_recovers_lengths_and_offsets() -> None:
    """planar 3R: a_i and theta_i offsets perturbed by up to 2 cm / 0.02 rad; (x, y) measured."""
    rng = np.random.default_rng(0)
    nominal = kin.planar_dh((0.5, 0.5, 0.5))
    idx = cal.parameter_indices(nominal, ("a", "theta"))
    true = perturb(nominal, idx, rng)
    qs = rng.uniform(-math.pi, math.pi, (N_EXPERIMENTS, 3))
    res = cal.calibrate(nominal, qs, cal.tip_positions(true, qs, (0, 1)), parameters=idx, coords=(0, 1))
    assert res.converged and res.rank == len(idx)
    assert np.abs(res.table.parameters() - true.parameters()).max() < RECOVERY_TOL
    assert res.residual_history[0] > 1e-3 and res.residual_rms < 1e-12


def test_spatial_calibration_recovers_identifiable_set() -> None:
    """4R spatial arm, 12 parameters (all a and theta, alpha_1..3, d1) perturbed; 3-D tip position measured.

    alpha_4 is left out: it turns the last frame about its own x axis through the tip, which does not
    move the tip position (a zero column of Φ, 002 §1.3.3 "fine tuning of some parameters")."""
    rng = np.random.default_rng(1)
    nominal = spatial_arm()
    idx = (cal.parameter_indices(nominal, ("a", "theta")) + cal.parameter_indices(nominal, ("alpha",), rows=(0, 1, 2))
           + cal.parameter_indices(nominal, ("d",), rows=(0,)))
    true = perturb(nominal, idx, rng)
    qs = rng.uniform(-math.pi, math.pi, (N_EXPERIMENTS, 4))
    res = cal.calibrate(nominal, qs, cal.tip_positions(true, qs), parameters=sorted(idx))
    assert res.rank == len(idx)  # identifiable
    assert res.converged
    assert np.abs(res.table.parameters() - true.parameters()).max() < RECOVERY_TOL
    assert res.iterations < 10  # Gauss-Newton: quadratic convergence from a 2 % perturbation


def test_non_identifiable_set_fits_data_with_minimum_norm_correction() -> None:
    """d1, d2 of a planar arm only move the tip along z together: rank deficiency, minimum-norm split."""
    rng = np.random.default_rng(2)
    nominal = kin.planar_dh((1.0, 0.6))
    idx = cal.parameter_indices(nominal, ("d",))
    true = nominal.with_parameters(nominal.parameters() + np.eye(8)[idx[0]] * 0.03)  # d1 += 3 cm
    qs = rng.uniform(-3, 3, (10, 2))
    res = cal.calibrate(nominal, qs, cal.tip_positions(true, qs), parameters=idx)
    assert res.rank == 1
    assert res.residual_rms < 1e-12  # the data are explained ...
    assert np.allclose(res.delta[idx], [0.015, 0.015], atol=1e-12)  # ... by the minimum-norm split (002 §1.3)


NOISE_LEVELS = (1e-5, 1e-4, 1e-3)  # [m] measurement noise std: a laser tracker to a cheap camera


def test_estimate_error_grows_linearly_with_noise() -> None:
    """Least squares: the estimate error is proportional to the noise (unbiased to first order)."""
    rng = np.random.default_rng(3)
    nominal = kin.planar_dh((0.5, 0.5, 0.5))
    idx = cal.parameter_indices(nominal, ("a", "theta"))
    true = perturb(nominal, idx, rng)
    qs = rng.uniform(-math.pi, math.pi, (N_EXPERIMENTS, 3))
    err = cal.error_vs_noise(nominal, true, qs, NOISE_LEVELS, parameters=idx, coords=(0, 1), trials=4)
    ratios = err / np.array(NOISE_LEVELS)
    # error / sigma roughly constant (linear regime): within a factor 3 across two decades
    assert ratios.max() / ratios.min() < 3.0
    # and of order sqrt(p / l): 6 parameters from 50 equations with O(1) sensitivity -> a few sigma at most
    assert ratios.max() < 10.0


LINEAR_SPREAD = 3.0  # error/sigma constant to within a factor 3 across the noise decades (5 draws each: ~±30 %)
RATIO_MAX = 10.0  # 6 parameters from 50 equations with O(1) sensitivity: the error is a few sigma at most
REPORT_TIMEOUT_S = 60.0  # the module run takes ~1 s; a generous bound on a loaded 2-core machine
ROOT = Path(__file__).resolve().parents[2]


def parse_report(text: str) -> list[tuple[float, float, float]]:
    """Rows (sigma, error, ratio) of the printed table; '-' (sigma = 0) parses as NaN."""
    lines = text.strip().splitlines()
    assert lines[0].split() == ["sigma", "[m]", "error", "error/sigma"], lines[0]
    return [tuple(math.nan if f == "-" else float(f) for f in ln.split()) for ln in lines[1:]]  # type: ignore[misc]


def check_report_rows(rows: list[tuple[float, float, float]], levels: tuple[float, ...]) -> None:
    assert [r[0] for r in rows] == pytest.approx(list(levels), rel=1e-3)  # printed with 4 significant digits
    noisy = [r for r in rows if r[0] > 0.0]
    for sigma, err, ratio in rows:
        if sigma == 0.0:
            assert err < RECOVERY_TOL and math.isnan(ratio)  # noise-free: recovered to 1e-6 (issue 7)
        else:
            assert ratio == pytest.approx(err / sigma, rel=1e-2)  # printed ratio is error/sigma (3-4 digits)
    errs = [r[1] for r in noisy]
    assert errs == sorted(errs) and errs[-1] > 10.0 * errs[0]  # the error grows with the noise ...
    ratios = [r[2] for r in noisy]
    assert max(ratios) / min(ratios) < LINEAR_SPREAD and max(ratios) < RATIO_MAX  # ... linearly


def test_noise_report_table(capsys: pytest.CaptureFixture[str]) -> None:
    """The report of python -m rc2_control.calibration: one row per sigma, noise-free row to 1e-6, error ∝ sigma."""
    levels = cal.REPORT_NOISE_LEVELS
    assert levels[0] == 0.0 and len(levels) >= 3
    rows = cal.noise_report(levels)
    assert [r.sigma for r in rows] == list(levels)
    assert cal.main([]) == 0
    printed = parse_report(capsys.readouterr().out)
    assert len(printed) == len(levels)
    check_report_rows(printed, levels)
    for row, (sigma, err, _) in zip(rows, printed):  # the table prints exactly noise_report's rows
        assert err == pytest.approx(row.error, rel=1e-3) and sigma == pytest.approx(row.sigma, rel=1e-3)


def test_noise_report_module_entry_point() -> None:
    """``python -m rc2_control.calibration --sigma ...`` runs as documented and prints the table."""
    levels = (0.0, 1e-4, 1e-2)
    out = subprocess.run([sys.executable, "-m", "rc2_control.calibration", "--sigma", *map(str, levels),
                          "--trials", "3"], cwd=ROOT, capture_output=True, text=True, timeout=REPORT_TIMEOUT_S)
    assert out.returncode == 0, out.stderr
    check_report_rows(parse_report(out.stdout), levels)
    bad = subprocess.run([sys.executable, "-m", "rc2_control.calibration", "--sigma", "-1"], cwd=ROOT,
                         capture_output=True, text=True, timeout=REPORT_TIMEOUT_S)
    assert bad.returncode == 2 and ">= 0" in bad.stderr


def test_calibrate_input_checks() -> None:
    nominal = kin.planar_dh((0.5, 0.5))
    with pytest.raises(ValueError, match="columns"):
        cal.calibrate(nominal, np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="cannot determine"):
        cal.calibrate(nominal, np.zeros((1, 2)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="unknown DH parameter"):
        cal.parameter_indices(nominal, ("length",))
