"""Kinematic calibration: regressor of the tip position error w.r.t. the DH parameters, iterative LS.

The tip position of a DH chain (``rc2_control.kinematics.DHTable``) is r = f(psi, q) with the
stacked parameters psi = [alpha; a; d; theta] (002 eq. (2)). Around the nominal values

    Δr = r − r_nom = Φ(psi, q) Δpsi,   Φ = [∂f/∂alpha  ∂f/∂a  ∂f/∂d  ∂f/∂theta]   (002 eqs. (1)-(4)),

and with l experiments stacked, Δpsi = Φ̄^# Δr̄ (eq. (5) and §1.3 step 2), repeated at the updated
parameters until the correction vanishes (§1.3 steps 3-5): a Gauss-Newton iteration. The columns
of Φ are exact (no finite differences): in the DH chain every parameter is a rotation about, or a
translation along, an axis located by the chain walk, so ∂p/∂(angle) = axis × (p − origin) and
∂p/∂(length) = axis.

Parameters that do not affect the measured coordinates, or only in combination (e.g. d1 and d2
of a planar arm), are not identifiable: the pseudo-inverse then returns the minimum-norm
correction (002 §1.3 note); calibrate an identifiable subset (``parameters=``) to recover them.

Report of the estimate error against the measurement noise (planar 3R arm, link lengths and joint
offsets perturbed, tip (x, y) measured)::

    python -m rc2_control.calibration [--sigma 0 1e-5 1e-4 1e-3] [--trials 5] [--experiments 25] [--seed 0]

prints one row per noise level: sigma [m], mean ||psi_hat − psi_true||, and their ratio (constant in the
linear regime of least squares; the noise-free row recovers the parameters to round-off).

References:
    002 §1 (eqs. (1)-(7), §1.3 algorithm and examples 1.3.1-1.3.3).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rc2_control.kinematics import PARAMETER_ORDER, DHTable, planar_dh
from rc2_control.redundancy import pinv, rank

Array = NDArray[np.float64]


def parameter_indices(table: DHTable, names: Sequence[str] = PARAMETER_ORDER,
                      rows: Sequence[int] | None = None) -> list[int]:
    """Indices in the stacked vector psi (order of ``DHTable.parameters``) of the named parameters.

    Args:
        table: the DH table.
        names: parameter kinds among ``alpha``, ``a``, ``d``, ``theta``.
        rows: rows to include (default all).
    """
    rws = range(table.n_rows) if rows is None else rows
    for nm in names:
        if nm not in PARAMETER_ORDER:
            raise ValueError(f"unknown DH parameter {nm!r} (one of {PARAMETER_ORDER})")
    return sorted(DHTable.parameter_index(nm, r, table.n_rows) for nm in names for r in rws)


def position_regressor(table: DHTable, q: Sequence[float] | Array, coords: Sequence[int] = (0, 1, 2)) -> Array:
    """Φ(psi, q) = ∂p/∂psi of the last frame's origin (len(coords) x 4 n_rows) at configuration q.

    Args:
        table: DH table at the current parameter estimate.
        q: joint variables (n_joints,).
        coords: measured coordinates of the tip position (0 = x, 1 = y, 2 = z of the base frame).

    References:
        002 eqs. (1)-(3), (6)-(7).
    """
    ops, frames = table.walk(q)
    p_e = frames[-1][:3, 3]
    Phi = np.zeros((3, 4 * table.n_rows))
    for op in ops:
        col = DHTable.parameter_index(op.parameter, op.row, table.n_rows)
        Phi[:, col] = np.cross(op.axis, p_e - op.origin) if op.rotational else op.axis
    return Phi[list(coords)]


def stacked_regressor(table: DHTable, qs: Array, coords: Sequence[int] = (0, 1, 2)) -> Array:
    """Φ̄: the regressors of l experiments stacked vertically (l len(coords) x 4 n_rows), 002 eq. (5)."""
    Q = np.atleast_2d(np.asarray(qs, dtype=float))
    return np.vstack([position_regressor(table, q, coords) for q in Q])


def tip_positions(table: DHTable, qs: Array, coords: Sequence[int] = (0, 1, 2)) -> Array:
    """Tip positions of the configurations ``qs`` (l x len(coords)) [m]."""
    Q = np.atleast_2d(np.asarray(qs, dtype=float))
    return np.array([table.position(q)[list(coords)] for q in Q])


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes:
        table: the calibrated DH table.
        delta: estimated correction psi − psi_nominal (4 n_rows,), zero outside the calibrated set.
        iterations: Gauss-Newton iterations done.
        converged: the last correction was below ``tol``.
        residual_rms: RMS of the position residual at the estimate [m].
        residual_history: RMS residual before each iteration and at the end [m].
        rank: rank of the stacked regressor restricted to the calibrated parameters (identifiability:
            equal to their number when all are identifiable).
    """

    table: DHTable
    delta: Array
    iterations: int
    converged: bool
    residual_rms: float
    residual_history: tuple[float, ...]
    rank: int


def calibrate(nominal: DHTable, qs: Array, measured: Array, *, parameters: Sequence[int] | None = None,
              coords: Sequence[int] = (0, 1, 2), max_iter: int = 50, tol: float = 1e-13) -> CalibrationResult:
    """Iterative least-squares calibration of DH parameters from (joint readings, tip positions).

    Args:
        nominal: nominal DH table (the starting estimate psi_nom).
        qs: joint readings of the l experiments (l x n_joints).
        measured: measured tip positions (l x len(coords)) [m], in the base frame.
        parameters: indices of psi to calibrate (see :func:`parameter_indices`; default all).
        coords: which tip coordinates were measured.
        max_iter: maximum iterations.
        tol: stop when the correction norm falls below ``tol``.

    Raises:
        ValueError: shapes that do not match, or fewer equations than calibrated parameters.

    References:
        002 §1.3 (steps 1-5), eq. (5); 1.3.2 (link lengths from positions and joints).
    """
    Q = np.atleast_2d(np.asarray(qs, dtype=float))
    R = np.atleast_2d(np.asarray(measured, dtype=float))
    if Q.shape[1] != nominal.n_joints:
        raise ValueError(f"qs must have {nominal.n_joints} columns, got {Q.shape[1]}")
    if R.shape != (Q.shape[0], len(coords)):
        raise ValueError(f"measured must be {(Q.shape[0], len(coords))}, got {R.shape}")
    sel = list(range(4 * nominal.n_rows)) if parameters is None else list(parameters)
    if Q.shape[0] * len(coords) < len(sel):
        raise ValueError(f"{Q.shape[0] * len(coords)} equations cannot determine {len(sel)} parameters")
    psi0 = nominal.parameters()
    psi = psi0.copy()
    table = nominal
    history: list[float] = []
    converged = False
    its = 0
    for its in range(1, max_iter + 1):  # noqa: B007 (its is reported)
        dr = (R - tip_positions(table, Q, coords)).reshape(-1)
        history.append(float(np.sqrt(np.mean(dr**2))))
        Phi = stacked_regressor(table, Q, coords)[:, sel]
        step = pinv(Phi, rtol=1e-10) @ dr
        psi[sel] += step
        table = nominal.with_parameters(psi)
        if float(np.linalg.norm(step)) < tol:
            converged = True
            break
    dr = (R - tip_positions(table, Q, coords)).reshape(-1)
    rms = float(np.sqrt(np.mean(dr**2)))
    history.append(rms)
    rk = rank(stacked_regressor(table, Q, coords)[:, sel], rtol=1e-8)
    return CalibrationResult(table, psi - psi0, its, converged, rms, tuple(history), rk)


def error_vs_noise(nominal: DHTable, true: DHTable, qs: Array, noise_levels: Sequence[float], *,
                   parameters: Sequence[int] | None = None, coords: Sequence[int] = (0, 1, 2),
                   trials: int = 5, seed: int = 0) -> Array:
    """Estimate error ||psi_hat − psi_true|| (over the calibrated set) for each measurement-noise level.

    Gaussian noise of standard deviation sigma [m] is added to every measured coordinate; the error
    is averaged over ``trials`` noise draws.

    Returns:
        (len(noise_levels),) mean estimate errors [same units as psi: m and rad mixed].
    """
    rng = np.random.default_rng(seed)
    sel = list(range(4 * nominal.n_rows)) if parameters is None else list(parameters)
    clean = tip_positions(true, qs, coords)
    out = np.zeros(len(noise_levels))
    for k, sigma in enumerate(noise_levels):
        errs = []
        for _ in range(trials):
            res = calibrate(nominal, qs, clean + sigma * rng.normal(size=clean.shape), parameters=sel,
                            coords=coords)
            errs.append(float(np.linalg.norm(res.table.parameters()[sel] - true.parameters()[sel])))
        out[k] = float(np.mean(errs))
    return out


# --- report: estimate error vs noise level -----------------------------------------------------------------

REPORT_LENGTHS = (0.5, 0.5, 0.5)  # planar_3r link lengths [m] (config/robots/planar_3r.urdf)
REPORT_NOISE_LEVELS = (0.0, 1e-5, 1e-4, 1e-3)  # [m]: noise-free, a laser tracker ... a cheap camera
REPORT_PERTURBATION = 0.02  # true − nominal DH parameters drawn in ±2 cm / ±0.02 rad


@dataclass(frozen=True)
class NoiseRow:
    """One row of :func:`noise_report`.

    Attributes:
        sigma: measurement noise standard deviation [m].
        error: mean estimate error ||psi_hat − psi_true|| over the trials [m and rad mixed].
        ratio: error / sigma (NaN for sigma = 0, printed as "-").
    """

    sigma: float
    error: float
    ratio: float


def noise_report(noise_levels: Sequence[float] = REPORT_NOISE_LEVELS, *, experiments: int = 25, trials: int = 5,
                 seed: int = 0) -> list[NoiseRow]:
    """Estimate error against noise for the planar 3R arm (a_i and theta_i calibrated, tip (x, y) measured).

    The true arm is the nominal one with every a_i, theta_i perturbed uniformly in ±REPORT_PERTURBATION;
    ``experiments`` random configurations are measured with Gaussian noise of each ``sigma``.

    Args:
        noise_levels: noise standard deviations [m].
        experiments: number of configurations (2 equations each, 6 parameters).
        trials: noise draws averaged per level.
        seed: seed of the perturbation, configurations and noise.

    Returns:
        one :class:`NoiseRow` per noise level, in the given order.

    References:
        002 §1.3 (iterative least squares), example 1.3.2 (link lengths from tip positions).
    """
    if experiments < 3 or trials < 1:
        raise ValueError("the report needs at least 3 experiments (6 parameters) and 1 trial")
    rng = np.random.default_rng(seed)
    nominal = planar_dh(REPORT_LENGTHS)
    idx = parameter_indices(nominal, ("a", "theta"))
    psi = nominal.parameters()
    psi[idx] += rng.uniform(-REPORT_PERTURBATION, REPORT_PERTURBATION, len(idx))
    true = nominal.with_parameters(psi)
    qs = rng.uniform(-math.pi, math.pi, (experiments, nominal.n_joints))
    errs = error_vs_noise(nominal, true, qs, noise_levels, parameters=idx, coords=(0, 1), trials=trials,
                          seed=seed + 1)
    return [NoiseRow(float(sg), float(e), float(e / sg) if sg > 0.0 else math.nan)
            for sg, e in zip(noise_levels, errs)]


def format_report(rows: Sequence[NoiseRow]) -> str:
    """The rows of :func:`noise_report` as a text table (header line, then one line per row)."""
    lines = [f"{'sigma [m]':>12} {'error':>12} {'error/sigma':>12}"]
    lines += [f"{r.sigma:12.3e} {r.error:12.3e} " + ("           -" if math.isnan(r.ratio) else f"{r.ratio:12.3f}")
              for r in rows]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m rc2_control.calibration``: print the estimate-error-vs-noise table."""
    ap = argparse.ArgumentParser(prog="python -m rc2_control.calibration",
                                 description="DH calibration of the planar 3R arm: estimate error vs noise level")
    ap.add_argument("--sigma", type=float, nargs="+", default=list(REPORT_NOISE_LEVELS),
                    help="measurement noise std devs [m]")
    ap.add_argument("--trials", type=int, default=5, help="noise draws per level")
    ap.add_argument("--experiments", type=int, default=25, help="measured configurations")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if any(sg < 0.0 or not math.isfinite(sg) for sg in args.sigma):
        ap.error("--sigma values must be finite and >= 0")
    try:
        rows = noise_report(args.sigma, experiments=args.experiments, trials=args.trials, seed=args.seed)
    except ValueError as exc:
        ap.error(str(exc))
    print(format_report(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
