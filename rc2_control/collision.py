"""Collision (and actuator-fault) detection, isolation and identification from the momentum residual.

The residual r of :mod:`rc2_control.residual` estimates the external joint torque tau_ext = J_c^T F
of a contact force F at a point c of link k (002 §20.3.3). Because the contact point's Jacobian J_c
has zero columns beyond joint k, the residual components of the joints after k stay at zero:

- **detection**: some |r_i| exceeds its threshold th_i (per-joint thresholds, optional minimum
  duration and hysteresis, :class:`CollisionDetector`);
- **isolation**: the collided link is the one moved by the last joint whose residual exceeds its
  threshold, and nothing beyond it (a force whose component r_k vanishes, e.g. along link k through
  joint k's axis, is detected on an earlier link: 002 §20.3.3 "wrong isolation");
- **identification**: for a contact at a known point, F = pinv(J_c^T) r (:func:`identify_force`);
  forces in the null space of J_c^T cannot be seen at all.

Actuator faults (002 §20, eq. (174)): when the residual is fed the COMMANDED torque u instead of the
torque actually applied, a fault u_f = u - u_applied on actuator i appears as r ~ -u_f, in component i
only (the residual dynamics are decoupled, 002 eq. (179)), so the same detector isolates the faulty
actuator; :func:`fit_actuator_fault` identifies efficiency and bias of the faulty actuator.

Choosing thresholds (:func:`calibrate_thresholds`): run the robot collision-free through motions at
least as fast as the task's (same model, same friction model, same residual gain), record r, and set
th_i = max(min_threshold_i, factor * max_t |r_i(t)|), factor 1.5 by default: the margin covers
unseen states of the same motion class. With an exact model the residual noise floor is at
floating-point level and the thresholds are set by the task's force sensitivity (e.g. 1 N m); with
model errors (mass, payload, friction) the collision-free maximum dominates.

References:
    002 §20: eqs. (174) (faulty dynamics and fault types), (178)-(182) (residual), §20.3.3 (collision
    detection and isolation with r ~ J_K^T F_K).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


class KinematicModel(Protocol):
    """The part of :class:`rc2_control.model.RobotModel` identification needs."""

    nv: int

    def fk(self, q: npt.ArrayLike, frame: str | None = None) -> FloatArray: ...

    def jacobian(self, q: npt.ArrayLike, frame: str | None = None) -> FloatArray: ...


def _per_joint(value: float | Sequence[float] | FloatArray, n: int, name: str, positive: bool = True) -> FloatArray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected 1 or {n} values, got {arr.size}")
    if not np.all(np.isfinite(arr)) or (positive and np.any(arr <= 0)):
        raise ValueError(f"{name}: every value must be finite{' and > 0' if positive else ''}, got {arr}")
    return arr


# --- detection and isolation -----------------------------------------------------------------------


@dataclass(frozen=True)
class DetectionState:
    """What the detector concluded after one sample.

    Attributes:
        detected: a collision (or fault) is being signalled.
        changed: ``detected`` changed at this sample.
        onset_s: time at which the current detection was declared [s], ``None`` when not detected.
        first_exceed_s: time at which the thresholds were first exceeded in the current episode [s]
            (earlier than ``onset_s`` by the minimum duration), ``None`` when not detected.
        isolated_joint: 0-based index of the last joint whose residual exceeded its threshold during
            the current episode (the collided link is the one this joint moves), ``None`` when not
            detected.
        above: (n,) which residual components exceed their thresholds at this sample.
    """

    detected: bool
    changed: bool
    onset_s: float | None
    first_exceed_s: float | None
    isolated_joint: int | None
    above: tuple[bool, ...]


class CollisionDetector:
    """Per-joint threshold detection with minimum duration, hysteresis or latching, and isolation.

    A detection is declared at the first sample at which some |r_i| > th_i has held continuously for
    ``min_duration_s``. It is released (unless ``latch``) at the first sample at which every
    |r_i| < ``release_ratio`` * th_i. While detected, the isolated joint is the highest-index joint whose
    residual has exceeded its threshold since the episode began (the residuals of the joints nearer the
    base often cross first because of their longer lever arm).

    References:
        002 §20.3.3 (isolation from the zero pattern of r ~ J_K^T F_K).
    """

    def __init__(self, thresholds: float | Sequence[float] | FloatArray, n: int | None = None,
                 min_duration_s: float = 0.0, release_ratio: float = 0.5, latch: bool = False) -> None:
        """Configure the detector.

        Args:
            thresholds: th [N m or N], one value or one per joint, > 0.
            n: number of joints (needed when ``thresholds`` is a single value).
            min_duration_s: how long the thresholds must be exceeded before detection [s], >= 0.
            release_ratio: hysteresis, release when every |r_i| < ratio * th_i; in (0, 1].
            latch: keep signalling until :meth:`reset` once detected.

        Raises:
            ValueError: bad threshold, duration or ratio.
        """
        th = np.asarray(thresholds, dtype=float).reshape(-1)
        self.n = int(n) if n is not None else th.size
        self.thresholds = _per_joint(th, self.n, "thresholds")
        if not (min_duration_s >= 0 and np.isfinite(min_duration_s)):
            raise ValueError(f"min_duration_s must be >= 0, got {min_duration_s}")
        if not 0 < release_ratio <= 1:
            raise ValueError(f"release_ratio must be in (0, 1], got {release_ratio}")
        self.min_duration_s = float(min_duration_s)
        self.release_ratio = float(release_ratio)
        self.latch = bool(latch)
        self.reset()

    def reset(self) -> None:
        """Clear any detection (and the latch)."""
        self.detected = False
        self.onset_s: float | None = None
        self.first_exceed_s: float | None = None
        self.isolated_joint: int | None = None
        self._episode_max: int | None = None

    def step(self, t: float, r: npt.ArrayLike) -> DetectionState:
        """Process one residual sample.

        Args:
            t: sample time [s].
            r: (n,) residual [N m or N].

        Returns:
            The :class:`DetectionState` after this sample.
        """
        ra = np.abs(np.asarray(r, dtype=float).reshape(-1))
        if ra.shape != (self.n,):
            raise ValueError(f"residual must have {self.n} entries, got {ra.size}")
        above = ra > self.thresholds
        above_idx = np.flatnonzero(above)
        was = self.detected
        if above_idx.size:
            last = int(above_idx[-1])
            self._episode_max = last if self._episode_max is None else max(self._episode_max, last)
        if not self.detected:
            if above_idx.size:
                if self.first_exceed_s is None:
                    self.first_exceed_s = float(t)
                # 1e-9 s slack: sample times are k * dt in floating point
                if t - self.first_exceed_s >= self.min_duration_s - 1e-9:
                    self.detected = True
                    self.onset_s = float(t)
            else:
                self.first_exceed_s = None
                self._episode_max = None
        elif not self.latch and np.all(ra < self.release_ratio * self.thresholds):
            self.detected = False
            self.onset_s = None
            self.first_exceed_s = None
            self._episode_max = None
        self.isolated_joint = self._episode_max if self.detected else None
        return DetectionState(self.detected, self.detected != was, self.onset_s,
                              self.first_exceed_s if self.detected else None, self.isolated_joint,
                              tuple(bool(a) for a in above))


def isolate(r: npt.ArrayLike, thresholds: float | Sequence[float] | FloatArray) -> int | None:
    """Isolation from one residual sample: the last joint whose |r_i| exceeds th_i.

    Args:
        r: (n,) residual. thresholds: one value or (n,).

    Returns:
        0-based joint index, or ``None`` when no component exceeds its threshold.

    References:
        002 §20.3.3.
    """
    ra = np.abs(np.asarray(r, dtype=float).reshape(-1))
    th = _per_joint(thresholds, ra.size, "thresholds")
    idx = np.flatnonzero(ra > th)
    return int(idx[-1]) if idx.size else None


def calibrate_thresholds(residuals: npt.ArrayLike, factor: float = 1.5,
                         min_threshold: float | Sequence[float] | FloatArray = 1e-3) -> FloatArray:
    """Per-joint thresholds from a collision-free calibration run.

    th_i = max(min_threshold_i, factor * max_t |r_i(t)|). Record the calibration run with the same
    model, friction model and residual gain as the detector will use, through motions at least as fast
    as the task's; ``factor`` > 1 leaves a margin for states the run did not visit.

    Args:
        residuals: (N, n) residual samples of a collision-free run [N m or N].
        factor: safety factor, >= 1.
        min_threshold: lower bound per joint (one value or (n,)) [N m or N], > 0.

    Returns:
        (n,) thresholds.

    Raises:
        ValueError: empty or non-finite data, factor < 1.
    """
    R = np.asarray(residuals, dtype=float)
    if R.ndim != 2 or R.shape[0] == 0:
        raise ValueError(f"residuals must be an (N, n) array with N >= 1, got shape {R.shape}")
    if not np.all(np.isfinite(R)):
        raise ValueError("residuals contain NaN or inf")
    if not factor >= 1:
        raise ValueError(f"factor must be >= 1, got {factor}")
    floor = _per_joint(min_threshold, R.shape[1], "min_threshold")
    out: FloatArray = np.maximum(floor, factor * np.max(np.abs(R), axis=0))
    return out


# --- identification --------------------------------------------------------------------------------


def point_jacobian(model: KinematicModel, q: npt.ArrayLike, frame: str,
                   point: Sequence[float] | FloatArray = (0.0, 0.0, 0.0)) -> FloatArray:
    """Linear Jacobian of a point fixed in a frame, world axes.

    v_c = v_o + omega x (c - o), so J_c = J_v - [c - o]_x J_omega.

    Args:
        model: kinematic model. q: (n,) joint positions. frame: frame the point is fixed in.
        point: (3,) the point in that frame [m].

    Returns:
        (3, n) J_c [m/s per joint velocity].
    """
    T = model.fk(q, frame)
    J = model.jacobian(q, frame)
    d = T[:3, :3] @ np.asarray(point, dtype=float).reshape(3)
    skew = np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])
    out: FloatArray = J[:3] - skew @ J[3:]
    return out


def identify_force(J_c: npt.ArrayLike, r: npt.ArrayLike, rcond: float = 1e-6) -> FloatArray:
    """Contact force from the residual, F = pinv(J_c^T) r (least squares, minimum norm).

    Args:
        J_c: (m, n) contact Jacobian (m = 3 for a point force in world axes, 6 for a wrench).
        r: (n,) residual [N m or N].
        rcond: relative singular-value cut-off of the pseudo-inverse (directions the joints cannot
            feel, e.g. out of the plane of a planar arm, get zero).

    Returns:
        (m,) identified force [N] (or wrench [N; N m]) in the axes of J_c.

    References:
        002 §20.3.3 (r ~ tau_K = J_K^T F_K); 002 pseudo-inverse of §(redundancy).
    """
    Jc = np.asarray(J_c, dtype=float)
    ra = np.asarray(r, dtype=float).reshape(-1)
    if Jc.ndim != 2 or Jc.shape[1] != ra.size:
        raise ValueError(f"J_c must be (m, {ra.size}), got {Jc.shape}")
    out: FloatArray = np.linalg.pinv(Jc.T, rcond=rcond) @ ra
    return out


def joint_child_links(urdf_path: str | Path) -> dict[str, str]:
    """Map every joint of a URDF to its child link (the link the joint moves).

    Raises:
        ValueError: unreadable URDF.
    """
    try:
        root = ET.parse(str(urdf_path)).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ValueError(f"{urdf_path}: cannot read URDF: {exc}") from exc
    out: dict[str, str] = {}
    for j in root.iter("joint"):
        child = j.find("child")
        if child is not None and j.get("name"):
            out[str(j.get("name"))] = str(child.get("link"))
    return out


def default_contact_points(model: KinematicModel, link_frames: Sequence[str], ee_frame: str,
                           q: npt.ArrayLike) -> list[tuple[str, FloatArray]]:
    """The contact point assumed on each link when identifying an unknown contact: its distal end.

    For link i < n the distal end is the origin of link i+1's frame, for the last link the end-effector
    frame's origin, both expressed in link i's frame (at configuration q; for revolute chains this does
    not depend on q).

    Returns:
        One (frame, point (3,)) per joint.
    """
    out: list[tuple[str, FloatArray]] = []
    for i, frame in enumerate(link_frames):
        distal = link_frames[i + 1] if i + 1 < len(link_frames) else ee_frame
        T_w_i = model.fk(q, frame)
        T_w_d = model.fk(q, distal)
        p: FloatArray = (np.linalg.inv(T_w_i) @ T_w_d)[:3, 3]
        out.append((frame, p))
    return out


# --- actuator faults -------------------------------------------------------------------------------


@dataclass(frozen=True)
class ActuatorFaultFit:
    """Fit of u_applied ~ efficiency * u_cmd + bias on one actuator (002 eq. (174) fault types).

    Attributes:
        efficiency: 1 healthy, eps for a partial fault (u_applied = eps u), 0 for a total fault.
        bias: constant added torque [N m or N] (a bias fault b).
        rms_error: rms misfit [N m or N] (large for a saturation fault, which is not affine).
    """

    efficiency: float
    bias: float
    rms_error: float


def fit_actuator_fault(u_cmd: npt.ArrayLike, r: npt.ArrayLike, alpha: float | None = None) -> ActuatorFaultFit:
    """Identify the fault of one actuator from its commanded torque and its (commanded-torque) residual.

    With the residual driven by the commanded torque, r_i low-passes u_applied_i - u_cmd_i (no contact).
    For an affine fault u_applied = eps u_cmd + b that difference is (eps - 1) u_cmd + b, so

    - ``alpha=None``: static fit r ~ (eps - 1) u_cmd + b (use samples well after the onset, where the
      residual has settled; its lag biases the fit when u_cmd changes within a time constant);
    - ``alpha = 1 - exp(-K_I dt)``: exact fit of the residual's own dynamics (:mod:`rc2_control.residual`),
      r_m = (1 - alpha)^(m+1) r_prev + F[(eps - 1) u_cmd + b]_m with F the residual's first-order filter,
      so any window works, also one starting before the residual has settled.

    Sample pairing: ``u_cmd[m]`` is the command of the interval that ends at residual sample ``r[m]``.

    Args:
        u_cmd: (N,) commanded torque samples. r: (N,) residual samples of the same joint.
        alpha: the residual's per-sample filter coefficient, or ``None`` for the static fit.

    Returns:
        :class:`ActuatorFaultFit` (efficiency eps, bias b).

    References:
        002 eq. (174) (total, partial, saturation and bias faults), eq. (179).
    """
    u = np.asarray(u_cmd, dtype=float).reshape(-1)
    ra = np.asarray(r, dtype=float).reshape(-1)
    if u.shape != ra.shape or u.size < 3:
        raise ValueError(f"u_cmd and r must have the same length >= 3, got {u.size} and {ra.size}")
    if alpha is None:
        A = np.column_stack([u, np.ones_like(u)])
    else:
        if not 0 < alpha <= 1:
            raise ValueError(f"alpha must be in (0, 1], got {alpha}")
        A = np.zeros((u.size, 3))
        fu = f1 = 0.0
        for m in range(u.size):
            fu += alpha * (u[m] - fu)
            f1 += alpha * (1.0 - f1)
            A[m] = (fu, f1, (1.0 - alpha) ** (m + 1))
    if np.ptp(u) < 1e-9:  # constant command: efficiency not observable, attribute all to a bias
        A = A[:, 1:]
        coef, *_ = np.linalg.lstsq(A, ra, rcond=None)
        misfit = ra - A @ coef
        return ActuatorFaultFit(1.0, float(coef[0]), float(np.sqrt(np.mean(misfit**2))))
    coef, *_ = np.linalg.lstsq(A, ra, rcond=None)
    misfit = ra - A @ coef
    return ActuatorFaultFit(1.0 + float(coef[0]), float(coef[1]), float(np.sqrt(np.mean(misfit**2))))
