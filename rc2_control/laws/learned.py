"""Approximate feedback linearisation with a learned correction (Gaussian-process regression).

With the nominal model (M̂, n̂) the feedback-linearising torque τ = M̂(q) a + n̂(q, q̇) (002 eq. (103)) leaves

    q̈ = a + δ(q, q̇, a),   δ = (M⁻¹ M̂ − I) a + M⁻¹ (n̂ − n)                     (002 eqs. (104)-(105))

on the real robot (M = M̂ + ΔM, n = n̂ + Δn, eqs. (100)-(102)). The tracking law adds a learned term,

    a = u + ε,  u = K_P (q_d − q) + K_D (q̇_d − q̇) + q̈_d,  ε = −μ(X)              (002 eq. (106))

where μ is the posterior mean of a Gaussian process fitted on X = (q, q̇, u) -> δ from recorded data
(eq. (107): ε ~ N(μ(X), σ²(X))). Data come from a run of the plain law (ε = 0): δ_k = q̈_k − a_k, with
q̈_k = (q̇_{k+1} − q̇_k)/dt the acceleration of step k of the simulator (:func:`perturbation_samples`).
The GP is scikit-learn's ``GaussianProcessRegressor`` (isotropic RBF on standardised inputs + white noise,
hyper-parameters by marginal likelihood), one output per joint; it is imported when a model is fitted, not with the law.

References:
    002 §13.6.1, eqs. (100)-(107).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rc2_control.laws.base import Law, Reference, Vec, register
from rc2_control.model import RobotModel
from rc2_core.params import param


def perturbation_samples(q: Vec, qd: Vec, u: Vec, a: Vec, dt: float) -> tuple[Vec, Vec]:
    """Training data (X = [q, q̇, u], δ = q̈ − a) from a logged run sampled every ``dt``.

    Args:
        q, qd: (N, n) states k = 0..N−1. u: (N, n) nominal commands. a: (N, n) applied accelerations.

    Returns:
        (X (N−1, 3n), δ (N−1, n)).
    """
    qdd = (qd[1:] - qd[:-1]) / dt
    X = np.hstack([q[:-1], qd[:-1], u[:-1]])
    return np.asarray(X, dtype=float), np.asarray(qdd - a[:-1], dtype=float)


def perturbation_model(true: RobotModel, believed: RobotModel, q: Vec, qd: Vec, a: Vec) -> Vec:
    """δ of eq. (105) from the two models (the oracle for what the GP learns), shape (n,)."""
    M = true.inertia(q)
    d = np.linalg.solve(M, believed.inertia(q) @ a + believed.nle(q, qd) - true.nle(q, qd)) - a
    return np.asarray(d, dtype=float)


@dataclass(frozen=True)
class GpFlGains:
    """Gains of approximate feedback linearisation with a GP correction."""

    kp: tuple[float, ...] = param((100.0,), "K_P per joint [1/s^2]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "K_D per joint [1/s]", low=0.0)
    max_samples: int = param(150, "training points kept (evenly spaced) for the GP fit (cost ~ N^3)", low=10)


@register("fl_gp")
class GpFeedbackLinearisation(Law):
    """τ = M̂ (u + ε) + n̂, ε = −μ_GP(q, q̇, u) once :meth:`fit` has been called (ε = 0 before), 002 eq. (106).

    Attributes:
        last_u, last_a: the nominal command u and the applied a of the last step (n,) (log them to build
            training data with :func:`perturbation_samples`).
    """

    Gains = GpFlGains
    needs_trajectory = True

    def __init__(self, model: RobotModel, gains: GpFlGains | None = None) -> None:
        super().__init__(model, gains)
        self.kp = self.gain(self.gains.kp, "kp")
        self.kd = self.gain(self.gains.kd, "kd")
        self.gps: list[Any] = []
        self.last_u = np.zeros(self.n)
        self.last_a = np.zeros(self.n)
        self._x = np.zeros((1, 3 * self.n))
        self._x_mean = np.zeros(3 * self.n)
        self._x_scale = np.ones(3 * self.n)

    @property
    def fitted(self) -> bool:
        return bool(self.gps)

    def fit(self, X: Vec, delta: Vec, seed: int = 0) -> None:
        """Fit one GP per joint on X (N, 3n) -> δ (N, n) (at most ``max_samples`` evenly spaced points)."""
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

        Xa, Da = np.asarray(X, dtype=float), np.asarray(delta, dtype=float)
        if Xa.ndim != 2 or Xa.shape[1] != 3 * self.n or Da.shape != (Xa.shape[0], self.n):
            raise ValueError(f"fl_gp: X must be (N, {3 * self.n}) and delta (N, {self.n})")
        idx = np.linspace(0, Xa.shape[0] - 1, min(Xa.shape[0], int(self.gains.max_samples))).astype(int)
        self.gps = []
        self._x_mean = Xa.mean(axis=0)
        self._x_scale = np.maximum(Xa.std(axis=0), 1e-9)
        Xs = (Xa[idx] - self._x_mean) / self._x_scale
        for j in range(self.n):
            kernel = ConstantKernel(1.0) * RBF(length_scale=1.0, length_scale_bounds=(1e-2, 1e3)) + \
                WhiteKernel(1e-3, noise_level_bounds=(1e-10, 1e1))
            gp = GaussianProcessRegressor(kernel=kernel, normalize_y=True, random_state=seed, n_restarts_optimizer=0)
            gp.fit(Xs, Da[idx, j])
            self.gps.append(gp)

    def predict(self, X: Vec) -> tuple[Vec, Vec]:
        """GP posterior (mean, std) of δ at X (N, 3n): each (N, n)."""
        Xa = (np.atleast_2d(np.asarray(X, dtype=float)) - self._x_mean) / self._x_scale
        out = [gp.predict(Xa, return_std=True) for gp in self.gps]
        return (np.asarray(np.column_stack([m for m, _ in out]), dtype=float),
                np.asarray(np.column_stack([s for _, s in out]), dtype=float))

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        u = ref.qdd + self.kp * (ref.q - q) + self.kd * (ref.qd - qd)
        a = u.copy()
        if self.gps:
            self._x[0, : self.n], self._x[0, self.n : 2 * self.n], self._x[0, 2 * self.n :] = q, qd, u
            xs = (self._x - self._x_mean) / self._x_scale
            a -= np.array([float(gp.predict(xs)[0]) for gp in self.gps])
        self.last_u[:], self.last_a[:] = u, a
        tau = self.model.inverse_dynamics(q, qd, a) + self.fv * qd
        self.feedforward[:] = tau
        return tau

    def reset(self) -> None:
        super().reset()
        self.gps = []
