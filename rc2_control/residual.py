"""Generalised-momentum residual: a first-order estimate of the external (or fault) joint torque.

With the generalised momentum p = M(q) qd (002 eq. (175)) the dynamics

    M(q) qdd + C(q, qd) qd + g(q) + tau_f(qd) = tau + tau_ext

give pdot = tau + C^T(q, qd) qd - g(q) - tau_f(qd) + tau_ext, because Mdot = C + C^T. The residual of
002 eqs. (178), (182)

    r(t) = K_I [ p(t) - p(0) - integral_0^t (tau + C^T qd - g - tau_f + r) ds ]

then obeys rdot = K_I (tau_ext - r) (002 eq. (179)): each component is a first-order low-pass of the
external torque on that joint, with no joint acceleration needed. ``tau_f`` is a known friction model
(optional: unmodelled friction shows up as a false external torque).

Discretisation (``scheme="consistent"``, the default). The simulator integrates with semi-implicit
Euler at the joint-state period dt: qdd_j = M(q_j)^-1 (tau_j + tau_ext_j - n(q_j, v_j) - tau_f(v_j)),
v_{j+1} = v_j + dt qdd_j, q_{j+1} = q_j + dt v_{j+1}. Over one sample the momentum then changes by

    p_{j+1} - p_j = dt (tau_j - n(q_j, v_j) - tau_f(v_j) + tau_ext_j) + (M(q_{j+1}) - M(q_j)) v_{j+1},

so the integrand used here is beta_j = tau_j - n(q_j, v_j) - tau_f(v_j) + (M(q_{j+1}) - M(q_j)) v_{j+1} / dt
(the discrete counterpart of tau + C^T qd - g - tau_f: n = C qd + g and (M_{j+1} - M_j)/dt -> Mdot).
With it, (p_{j+1} - p_j)/dt - beta_j equals tau_ext_j exactly for a perfect model, and the residual is
updated as

    r_{j+1} = K_d [ p_{j+1} - p_0 - sum_{i<=j} (beta_i + r_i) dt ],   K_d = (1 - exp(-K_I dt)) / dt,

which is the same as r_{j+1} = r_j + (1 - exp(-K_I dt)) (tau_ext_j - r_j): the exact zero-order-hold
discretisation of rdot = K_I (tau_ext - r). It is stable for every K_I > 0 and dt > 0 and, for a
perfect model and a collision-free run, stays at floating-point noise. It is computed incrementally
(no growing sums). ``scheme="euler"`` is the textbook rectangle rule beta_j = tau_j + C^T(q_j, v_j) v_j
- g(q_j) - tau_f(v_j); its per-sample error is O(dt) in torque and it is kept for comparison only.

Timing convention of :meth:`MomentumResidual.step`: each call gives the state at the END of an
interval and the torque applied DURING that interval (the first call only initialises).

References:
    002 §20: eqs. (175) (generalised momentum), (176)-(177) (its dynamics), (178)-(182) (residual,
    residual generator, first-order response (179)).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: Friction model: joint velocities (n,) -> friction torque acting ON the joints (n,), i.e. the torque
#: added to the actuator torque in the equations of motion (it opposes motion: -F_v qd - F_s sgn(qd)),
#: e.g. ``rc2_core.friction.Friction(...).torque``; it must be the simulator's (or the robot's) model.
FrictionTorque = Callable[[FloatArray], FloatArray]

SCHEMES = ("consistent", "euler")


class DynamicsModel(Protocol):
    """The part of :class:`rc2_control.model.RobotModel` the residual needs."""

    nv: int

    def inertia(self, q: npt.ArrayLike) -> FloatArray: ...

    def nle(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> FloatArray: ...

    def coriolis(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> FloatArray: ...

    def gravity(self, q: npt.ArrayLike) -> FloatArray: ...


def _per_joint(value: float | Sequence[float] | FloatArray, n: int, name: str) -> FloatArray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected 1 or {n} values, got {arr.size}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name}: every value must be finite and > 0, got {arr}")
    return arr


class MomentumResidual:
    """Generalised-momentum residual r (n,) of 002 eq. (178), discretised for sampled joint states.

    Usage: call :meth:`step` once per joint-state sample in order, without skipping any (a skipped
    sample makes the interval's torque wrong; pass the real ``dt`` so that at least the integration
    stays right). The first call (or the first after :meth:`reset`) sets p(0) and returns zeros.

    Attributes:
        gain: (n,) diagonal of K_I [1/s]; the residual's time constant per joint is 1/K_I.
        scheme: ``"consistent"`` (exact for a semi-implicit Euler simulator) or ``"euler"``.
        r: (n,) current residual [N m or N].
        t_samples: number of samples processed since the last reset.

    References:
        002 eqs. (175)-(182).
    """

    def __init__(self, model: DynamicsModel, gain: float | Sequence[float] | FloatArray = 100.0,
                 friction: FrictionTorque | None = None, scheme: str = "consistent") -> None:
        """Build a residual for one robot.

        Args:
            model: dynamic model (a :class:`rc2_control.model.RobotModel`, possibly with a wrong
                mass or payload to study robustness).
            gain: K_I [1/s], one value or one per joint, > 0.
            friction: known friction torque model (see :data:`FrictionTorque`), ``None`` = none.
            scheme: ``"consistent"`` or ``"euler"`` (see the module docstring).

        Raises:
            ValueError: non-positive gain, wrong number of gains, unknown scheme.
        """
        if scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
        self.model = model
        self.n = int(model.nv)
        self.gain = _per_joint(gain, self.n, "gain")
        self.friction = friction
        self.scheme = scheme
        self.reset()

    def reset(self) -> None:
        """Forget the history: the next :meth:`step` restarts the integral at p(0)."""
        self.r: FloatArray = np.zeros(self.n)
        self.t_samples = 0
        self._q: FloatArray | None = None
        self._qd: FloatArray = np.zeros(self.n)
        self._M: FloatArray = np.zeros((self.n, self.n))
        self._drift: FloatArray = np.zeros(self.n)  # model terms of the last state, see _drift_terms

    def _friction(self, qd: FloatArray) -> FloatArray:
        if self.friction is None:
            return np.zeros(self.n)
        return np.asarray(self.friction(qd), dtype=float).reshape(self.n)

    def _drift_terms(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """The part of the integrand that depends only on the interval's start state (q_j, v_j)."""
        if self.scheme == "consistent":
            out: FloatArray = -self.model.nle(q, qd) + self._friction(qd)
        else:
            out = self.model.coriolis(q, qd).T @ qd - self.model.gravity(q) + self._friction(qd)
        return out

    def step(self, q: npt.ArrayLike, qd: npt.ArrayLike, tau: npt.ArrayLike, dt: float) -> FloatArray:
        """Advance the residual by one sample.

        Args:
            q: (n,) joint positions at the end of the interval [rad or m].
            qd: (n,) joint velocities at the end of the interval [rad/s or m/s].
            tau: (n,) actuator torque applied during the interval [N m or N] (ignored on the first call).
            dt: length of the interval [s], > 0 (ignored on the first call).

        Returns:
            (n,) residual r at the end of the interval (a copy) [N m or N].

        Raises:
            ValueError: wrong size, non-finite value or dt <= 0.
        """
        qa = np.asarray(q, dtype=float).reshape(-1)
        va = np.asarray(qd, dtype=float).reshape(-1)
        if qa.shape != (self.n,) or va.shape != (self.n,):
            raise ValueError(f"q and qd must have {self.n} entries, got {qa.size} and {va.size}")
        if not (np.all(np.isfinite(qa)) and np.all(np.isfinite(va))):
            raise ValueError("q and qd must be finite")
        M = self.model.inertia(qa)
        if self._q is None:
            self._q, self._qd, self._M = qa.copy(), va.copy(), M
            self._drift = self._drift_terms(qa, va)
            self.t_samples = 1
            return self.r.copy()
        ta = np.asarray(tau, dtype=float).reshape(-1)
        if ta.shape != (self.n,) or not np.all(np.isfinite(ta)):
            raise ValueError(f"tau must be {self.n} finite values, got {ta}")
        if not (dt > 0 and np.isfinite(dt)):
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        # (p_{j+1} - p_j)/dt - beta_j, written to avoid cancellation between large momenta.
        if self.scheme == "consistent":
            # = M_j (v_{j+1} - v_j)/dt - tau_j - drift_j   (the (M_{j+1} - M_j) v_{j+1} terms cancel)
            tau_hat = self._M @ (va - self._qd) / dt - ta - self._drift
        else:
            tau_hat = (M @ va - self._M @ self._qd) / dt - ta - self._drift
        alpha = -np.expm1(-self.gain * dt)  # 1 - exp(-K_I dt)
        self.r = self.r + alpha * (tau_hat - self.r)
        self._q, self._qd, self._M = qa, va.copy(), M
        self._drift = self._drift_terms(qa, va)
        self.t_samples += 1
        return self.r.copy()
