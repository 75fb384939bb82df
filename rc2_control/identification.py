"""Dynamic parameter identification on the base parameters (pure numpy/scipy + the model).

The pipeline of 002 §6: the model is linear in its parameters, τ = Y(q, q̇, q̈) π (002 eq. (52)), and
only the base parameters π_b (:func:`rc2_control.dynamics_extras.base_parameters`) are identifiable:
τ = Y_b π_b. From an experiment along an exciting trajectory,

1. an excitation trajectory: a finite Fourier series per joint, scaled into the joint position and
   velocity bounds (:class:`FourierTrajectory`);
2. measured (q, τ) (and q̇ when available) with sensor noise; q̇, q̈ by filtered differentiation: a
   zero-phase Butterworth low-pass (``scipy.signal.filtfilt``) of q and τ, then finite differences
   (:func:`filtered_derivatives`);
3. the stacked regressor W = [Y_b(t_1); ...; Y_b(t_N)] (optionally with viscous-friction columns),
   its condition number (how well the trajectory excites the parameters), and weighted least squares:
   ordinary least squares first, then each joint's equations weighted by the inverse of its residual
   standard deviation (:func:`weighted_least_squares`);
4. the estimate against the true base parameters and the torque prediction error on a validation
   trajectory (:func:`prediction_error`).

References:
    002 §6 (eqs. (50)-(53), §6.1 minimal parametrisation); the identification procedure of the course.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from rc2_control.dynamics_extras import BaseParameters, base_parameters
from rc2_control.model import RobotModel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class FourierTrajectory:
    """q_i(t) = q0_i + Σ_{l=1..L} [a_il / (l ω_f) sin(l ω_f t) − b_il / (l ω_f) cos(l ω_f t)].

    Periodic with period 2π/ω_f, so that the data of several periods can be averaged and the
    derivatives are known in closed form.

    Attributes:
        q0: (n,) offsets [rad or m]. a, b: (n, L) coefficients [rad/s]. omega_f: base pulsation [rad/s].
    """

    q0: Array
    a: Array
    b: Array
    omega_f: float

    def eval(self, t: float | Array) -> tuple[Array, Array, Array]:
        """(q, q̇, q̈) at the times ``t``: each (len(t), n) (or (n,) for a scalar t)."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        L = self.a.shape[1]
        w = self.omega_f * np.arange(1, L + 1)  # (L,)
        s, c = np.sin(np.outer(tt, w)), np.cos(np.outer(tt, w))  # (T, L)
        q = self.q0 + s @ (self.a / w).T - c @ (self.b / w).T
        qd = c @ self.a.T + s @ self.b.T
        qdd = -s @ (self.a * w).T + c @ (self.b * w).T
        if np.ndim(t) == 0:
            return q[0], qd[0], qdd[0]
        return q, qd, qdd

    @property
    def period(self) -> float:
        return float(2 * np.pi / self.omega_f)

    @classmethod
    def random(cls, q_center: Sequence[float] | Array, q_range: Sequence[float] | Array,
               qd_max: Sequence[float] | Array, harmonics: int = 5, period_s: float = 10.0,
               seed: int = 0, draws: int = 20, model: RobotModel | None = None) -> FourierTrajectory:
        """A random Fourier excitation inside |q − q_center| <= q_range and |q̇| <= qd_max.

        Coefficients are drawn at random and scaled per joint so that the sampled trajectory touches the
        tighter of its two bounds. With a ``model``, the best of ``draws`` draws by the condition number of
        the base regressor along the trajectory is returned (a cheap stand-in for optimising it).

        Args:
            q_center, q_range: (n,) centre and half-width of the allowed joint range [rad or m].
            qd_max: (n,) joint speed bound [rad/s or m/s].
            harmonics: L. period_s: 2π/ω_f [s]. seed: random seed. draws: candidates (with a model).

        References:
            002 §6 (exciting trajectories for identification).
        """
        c, r, v = (np.asarray(x, dtype=float) for x in (q_center, q_range, qd_max))
        n = c.shape[0]
        rng = np.random.default_rng(seed)
        w_f = 2 * np.pi / period_s
        t = np.linspace(0.0, period_s, 2001)
        best: tuple[float, FourierTrajectory] | None = None
        base = base_parameters(model) if model is not None else None
        for _ in range(max(1, draws if model is not None else 1)):
            a = rng.normal(size=(n, harmonics))
            b = rng.normal(size=(n, harmonics))
            traj = cls(np.zeros(n), a, b, w_f)
            q, qd, _ = traj.eval(t)
            q_mean = q.mean(axis=0)
            k = np.minimum(r / np.abs(q - q_mean).max(axis=0), v / np.abs(qd).max(axis=0))
            traj = cls(c - k * q_mean, a * k[:, None], b * k[:, None], w_f)
            if model is None or base is None:
                return traj
            qs, qds, qdds = traj.eval(t[::20])
            W = np.vstack([base.regressor(model.regressor(x, y, z)) for x, y, z in zip(qs, qds, qdds)])
            cond = float(np.linalg.cond(W))
            if best is None or cond < best[0]:
                best = (cond, traj)
        assert best is not None
        return best[1]


def lowpass(x: Array, dt: float, cutoff_hz: float, order: int = 4) -> Array:
    """Zero-phase Butterworth low-pass of the columns of ``x`` (``scipy.signal.filtfilt``)."""
    nyq = 0.5 / dt
    if not 0 < cutoff_hz < nyq:
        raise ValueError(f"cutoff {cutoff_hz} Hz must be in (0, {nyq}) Hz")
    b, a = scipy.signal.butter(order, cutoff_hz / nyq)
    return np.asarray(scipy.signal.filtfilt(b, a, np.asarray(x, dtype=float), axis=0), dtype=float)


def filtered_derivatives(q: Array, dt: float, cutoff_hz: float, order: int = 4) -> tuple[Array, Array, Array]:
    """(q_f, q̇, q̈) from sampled positions: zero-phase low-pass, then central differences.

    q̈_k = (q_{k+1} − 2 q_k + q_{k−1}) / dt² is the acceleration of step k → k+1 exactly for data of a
    semi-implicit Euler simulator (q_{k+1} = q_k + dt q̇_{k+1}); q̇_k = (q_{k+1} − q_{k−1}) / (2 dt). The two
    end samples are copies of their neighbours (drop them, and the filter's edge transients, before use).

    Args:
        q: (N, n) positions sampled every ``dt`` [s]. cutoff_hz: low-pass cut-off [Hz]. order: filter order.

    Returns:
        (q_f, q̇, q̈), each (N, n).
    """
    qf = lowpass(q, dt, cutoff_hz, order)
    qd = np.empty_like(qf)
    qdd = np.empty_like(qf)
    qd[1:-1] = (qf[2:] - qf[:-2]) / (2 * dt)
    qdd[1:-1] = (qf[2:] - 2 * qf[1:-1] + qf[:-2]) / dt**2
    qd[0], qd[-1], qdd[0], qdd[-1] = qd[1], qd[-2], qdd[1], qdd[-2]
    return qf, qd, qdd


def stacked_regressor(model: RobotModel, base: BaseParameters, q: Array, qd: Array, qdd: Array,
                      friction: bool = False) -> Array:
    """W = [Y_b(q_k, q̇_k, q̈_k)] stacked sample by sample ((N n, p_b) or (N n, p_b + n) with friction).

    With ``friction`` the columns diag(q̇_k) of the viscous coefficients F_v are appended: the measured
    actuator torque is τ = Y π + F_v q̇ (friction opposes the motion, 002 eq. (47)).
    """
    n = model.nv
    rows = []
    for x, y, z in zip(q, qd, qdd):
        Yb = base.regressor(model.regressor(x, y, z))
        rows.append(np.hstack([Yb, np.diag(y)]) if friction else Yb)
    return np.vstack(rows) if rows else np.zeros((0, base.count + (n if friction else 0)))


@dataclass(frozen=True)
class LeastSquaresResult:
    """Weighted least-squares estimate.

    Attributes:
        estimate: (p,) π̂.
        covariance: (p, p) covariance of π̂ under the residual's noise model.
        sigma: (n,) per-joint residual standard deviation [N m] (the weights are 1/σ_j).
        condition_number: of the weighted regressor.
    """

    estimate: Array
    covariance: Array
    sigma: Array
    condition_number: float

    @property
    def std(self) -> Array:
        """(p,) standard deviations of the estimate."""
        return np.asarray(np.sqrt(np.diag(self.covariance)), dtype=float)


def weighted_least_squares(W: Array, tau: Array, n_joints: int) -> LeastSquaresResult:
    """π̂ = argmin Σ_j Σ_k (τ_jk − W_jk π)² / σ_j²: OLS first, σ_j from its residuals, then WLS.

    Args:
        W: (N n, p) stacked regressor (rows sample by sample, joint by joint within a sample).
        tau: (N, n) or (N n,) measured torques.
        n_joints: n.

    Returns:
        :class:`LeastSquaresResult` (covariance (Wᵀ Σ⁻¹ W)⁻¹).
    """
    y = np.asarray(tau, dtype=float).reshape(-1)
    if W.shape[0] != y.shape[0]:
        raise ValueError(f"W has {W.shape[0]} rows, tau {y.shape[0]} entries")
    p = W.shape[1]
    if W.shape[0] < 2 * p:
        raise ValueError(f"too few samples: {W.shape[0]} equations for {p} parameters")
    x0 = np.linalg.lstsq(W, y, rcond=None)[0]
    res = (y - W @ x0).reshape(-1, n_joints)
    dof = max(1, res.shape[0] - int(np.ceil(p / n_joints)))
    sigma = np.sqrt(np.sum(res**2, axis=0) / dof)
    sigma = np.maximum(sigma, 1e-12 * max(1.0, float(np.abs(y).max())))
    w = np.tile(1.0 / sigma, y.shape[0] // n_joints)
    Ww = W * w[:, None]
    x = np.linalg.lstsq(Ww, y * w, rcond=None)[0]
    cov = np.linalg.inv(Ww.T @ Ww)
    return LeastSquaresResult(x, cov, sigma, float(np.linalg.cond(Ww)))


@dataclass(frozen=True)
class Identification:
    """Result of :func:`identify`.

    Attributes:
        base: the base parametrisation used.
        names: names of the estimated parameters (base parameters, then ``Fv<j>`` with friction).
        fit: the least-squares result.
        friction: whether viscous friction was identified.
        samples: number of samples used.
    """

    base: BaseParameters
    names: tuple[str, ...]
    fit: LeastSquaresResult
    friction: bool
    samples: int

    def predict(self, model: RobotModel, q: Array, qd: Array, qdd: Array) -> Array:
        """(N, n) torques predicted by the estimate."""
        W = stacked_regressor(model, self.base, q, qd, qdd, self.friction)
        return np.asarray((W @ self.fit.estimate).reshape(-1, model.nv), dtype=float)


def identify(model: RobotModel, dt: float, q: Array, tau: Array, *, cutoff_hz: float = 5.0,
             trim: int | None = None, friction: bool = False, decimate: int = 5,
             base: BaseParameters | None = None) -> Identification:
    """Identify the base parameters from positions and actuator torques sampled every ``dt``.

    q and τ pass through the same zero-phase low-pass (so that they stay consistent); q̇, q̈ come from
    :func:`filtered_derivatives`; ``trim`` samples at each end (default: 3/cutoff seconds) drop the
    filter's edge transients; every ``decimate``-th sample is kept (neighbouring samples of a 1 kHz log
    carry the same information once filtered).

    Args:
        model: structure of the robot (its parameter *values* are not used).
        dt: sample period [s]. q: (N, n) positions. tau: (N, n) actuator torques, τ_k acting from k to k+1.
        cutoff_hz: low-pass cut-off [Hz] (a few times the excitation's highest frequency).
        friction: also identify viscous friction F_v per joint.
        base: base parametrisation (default :func:`base_parameters` of ``model``).

    Returns:
        :class:`Identification`.

    References:
        002 §6.
    """
    qa, ta = np.asarray(q, dtype=float), np.asarray(tau, dtype=float)
    if qa.shape != ta.shape or qa.ndim != 2 or qa.shape[1] != model.nv:
        raise ValueError(f"q and tau must both be (N, {model.nv}), got {qa.shape} and {ta.shape}")
    base = base or base_parameters(model)
    k0 = int(np.ceil(3.0 / (cutoff_hz * dt))) if trim is None else trim
    if qa.shape[0] <= 2 * k0 + 10:
        raise ValueError(f"too few samples ({qa.shape[0]}) for a trim of {k0} at each end")
    qf, qd, qdd = filtered_derivatives(qa, dt, cutoff_hz)
    tf = lowpass(ta, dt, cutoff_hz)
    sel = slice(k0, qa.shape[0] - k0, max(1, decimate))
    W = stacked_regressor(model, base, qf[sel], qd[sel], qdd[sel], friction)
    fit = weighted_least_squares(W, tf[sel], model.nv)
    names = base.names + (tuple(f"Fv{j + 1}" for j in range(model.nv)) if friction else ())
    return Identification(base, names, fit, friction, int(W.shape[0] // model.nv))


def prediction_error(ident: Identification, model: RobotModel, dt: float, q: Array, tau: Array,
                     cutoff_hz: float = 5.0) -> tuple[Array, Array]:
    """Torque prediction on validation data: (RMS error per joint [N m], RMS torque per joint [N m]).

    The validation data go through the same filtering as the identification data.
    """
    qa, ta = np.asarray(q, dtype=float), np.asarray(tau, dtype=float)
    k0 = int(np.ceil(3.0 / (cutoff_hz * dt)))
    qf, qd, qdd = filtered_derivatives(qa, dt, cutoff_hz)
    tf = lowpass(ta, dt, cutoff_hz)
    sel = slice(k0, qa.shape[0] - k0, 5)
    pred = ident.predict(model, qf[sel], qd[sel], qdd[sel])
    err = np.sqrt(np.mean((pred - tf[sel]) ** 2, axis=0))
    return np.asarray(err, dtype=float), np.asarray(np.sqrt(np.mean(tf[sel] ** 2, axis=0)), dtype=float)
