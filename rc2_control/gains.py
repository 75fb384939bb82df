"""Default gains derived from the believed model, and a sampled-stability check of gains.

Uniform default gains (Kp = 100, Kd = 20 on every joint) suit the planar arms but not a 7-DOF arm
whose joint inertias span three decades: on iiwa7 the wrist joint sees M_77 ≈ 1e-3 kg m², so
Kd dt / M_77 = 20 at 1 kHz and the sampled loop diverges in a few steps. Gains scaled by the
believed inertia at the initial configuration give every joint the same closed-loop bandwidth ω
and damping ζ:

    torque-unit joint gains:        Kp_i = ω² M̂_ii(q₀),  Kd_i = 2 ζ ω M̂_ii(q₀)
    acceleration-unit joint gains:  Kp_i = ω²,           Kd_i = 2 ζ ω       (computed torque, (87))
    PID (torque / acceleration):    the PD above and Ki = ω³ m / 4 (Routh for m s³ + Kd s² + Kp s + Ki:
                                    Ki < Kp Kd / m = 2 ζ ω³ m, a margin of 8 for ζ = 1)
    Cartesian stiffness:            Kp_x = ω² Λ̂_ii(q₀), Λ̂ = (J M̂⁻¹ Jᵀ)⁻¹ (task-space inertia)
    kinematic (velocity) laws:      K = ω (first-order loop ė = −K e)

The sampling rate enters through ω: the default ``omega`` is min(DEFAULT_BANDWIDTH, ω dt ≤
MAX_OMEGA_DT), so that a slower controller gets proportionally softer gains.

:func:`sampled_stability` decides, where it can, whether gains are stable at the sampling period
for the believed inertia: the closed loop linearised at rest about q₀ (gravity compensated,
Coriolis terms vanish at rest),

    M̂ ë = −K_P e − K_D ė   (torque units; K_P, K_D possibly full matrices, e.g. Jᵀ K_x J)
    ë = −K_P e − K_D ė      (acceleration units, exact model)

sampled with a zero-order hold and integrated with semi-implicit Euler (what pybullet does:
ė_{k+1} = ė_k + dt ë_k, e_{k+1} = e_k + dt ė_{k+1}), does not diverge iff the spectral radius of its
2n × 2n transition matrix is at most 1. For a scalar loop with a = ω² dt², b = 2 ζ ω dt this is
Jury's 0 < b < 2 and a + 2 b < 4. :func:`refuse_unstable_gains` raises a ValueError that says
which joint mode is unstable and what derived gains would be.

References:
    002 eqs. (75)-(93) (joint PD, PID, computed torque), (118)-(124) (Cartesian laws), 002 section
    5.3.1 (bounds of M); Jury's criterion for the second-order characteristic polynomial.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from rc2_control.laws import LAWS
from rc2_control.laws.base import per_joint
from rc2_control.laws.cartesian import task_rows

if TYPE_CHECKING:
    from rc2_control.model import RobotModel

Array = NDArray[np.float64]

#: Closed-loop bandwidth used when the user gives none [rad/s]: ~3 Hz, slow enough that a 0.1 rad
#: step on iiwa7's shoulder asks for ~140 N m (limit 300 N m), fast enough to settle in ~0.3 s.
DEFAULT_BANDWIDTH = 20.0
#: Default damping ratio (critically damped, no overshoot on a decoupled joint).
DEFAULT_ZETA = 1.0
#: ω dt never exceeds this for derived gains: ~60 samples per closed-loop period, far inside the
#: sampled-stability region (ω dt < 0.83 for ζ = 1) even when M̂ couples the joints.
MAX_OMEGA_DT = 0.1
#: Spectral radius above which :func:`refuse_unstable_gains` refuses. Eigenvalues ON the unit circle
#: come from directions without stiffness (the null space of a task stiffness Jᵀ K_x J on a redundant
#: arm, a damping-only law): the arm drifts there but does not diverge, so 1 (to round-off) passes.
MAX_SPECTRAL_RADIUS = 1.0 + 1e-9

#: How each law's ``kp``/``kd`` (and ``ki``) are scaled: law name -> unit class.
GAIN_UNITS: dict[str, str] = {
    "pd": "torque", "pd_gravity_setpoint": "torque", "pd_gravity_approx": "torque", "pd_gravity": "torque",
    "pid": "torque_pid", "pid_saturated": "torque_pid", "ilc_gravity": "torque",
    "feedforward_pd": "torque", "passivity": "torque", "adaptive": "torque", "reflex": "damping",
    "feedforward_variable_pd": "acceleration", "computed_torque": "acceleration",
    "computed_torque_pid": "acceleration_pid", "robust": "acceleration",
    "cartesian_pd": "cartesian_stiffness_joint_damping", "cartesian_pd_variant": "cartesian_stiffness",
    "cartesian_fl": "task_acceleration",
    "pose_pd": "cartesian_stiffness_joint_damping", "pose_fl": "task_acceleration",
    "kinematic_joint": "velocity", "kinematic_cartesian": "velocity", "kinematic_obstacle_avoidance": "velocity",
    "kinematic_sns": "velocity", "kinematic_task_priority": "velocity", "pose_clik": "velocity",
    "zero": "none", "gravity_compensation": "none",
}


def default_bandwidth(dt: float, omega: float | None = None) -> float:
    """ω [rad/s] for derived gains: ``omega`` (or DEFAULT_BANDWIDTH) capped at MAX_OMEGA_DT / dt."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"sampling period dt must be > 0, got {dt}")
    w = DEFAULT_BANDWIDTH if omega is None else float(omega)
    if not (math.isfinite(w) and w > 0):
        raise ValueError(f"bandwidth omega must be > 0, got {omega}")
    return min(w, MAX_OMEGA_DT / dt)


def joint_inertia_diagonal(model: RobotModel, q0: Sequence[float] | Array) -> Array:
    """M̂_ii(q₀) (n,) [kg m² or kg]."""
    return np.asarray(np.diag(model.inertia(np.asarray(q0, dtype=float))), dtype=float).copy()


#: Smallest eigenvalue kept, relative to the largest, of the scaled mobility matrix Â = D⁻¹ A D⁻¹
#: (A = J M̂⁻¹ Jᵀ; D scales the translational and the rotational rows each by the square root of their
#: largest diagonal entry, so that the two units compare) when Λ̂ = A⁻¹ is formed for derived gains. At a
#: singular configuration A is singular and Λ̂ unbounded (the outstretched 2R arm gave Kp_x = 4e11 N/m
#: along the radius). With the floor, a task direction's derived bandwidth is at most ω / sqrt(rcond) =
#: 10 ω once the arm leaves the singularity, so ω dt stays ≤ 1 under the MAX_OMEGA_DT cap; where Â is
#: better conditioned than 1 / rcond = 100, Λ̂ is the exact inverse.
TASK_INERTIA_RCOND = 1e-2


def task_inertia(model: RobotModel, q0: Sequence[float] | Array, rows: Sequence[int] | None = None,
                 frame: str | None = None, rcond: float = TASK_INERTIA_RCOND) -> Array:
    """Task-space inertia Λ̂ = (J M̂⁻¹ Jᵀ)⁻¹ at q₀ on the Jacobian rows ``rows`` (default all 6).

    Bounded at singular configurations: the eigenvalues of the unit-scaled mobility matrix are floored
    at ``rcond`` times the largest (see :data:`TASK_INERTIA_RCOND`); exact elsewhere.
    """
    q = np.asarray(q0, dtype=float)
    J = model.jacobian(q, frame)
    idx = list(range(6)) if rows is None else list(rows)
    A = J[idx] @ np.linalg.solve(model.inertia(q), J[idx].T)
    diag = np.diag(A)
    d = np.ones(len(idx))
    for group in ([k for k, r in enumerate(idx) if r < 3], [k for k, r in enumerate(idx) if r >= 3]):
        top = float(np.max(diag[group])) if group else 0.0
        if top > 0:
            d[group] = np.sqrt(top)
    scaled = A / np.outer(d, d)
    w, V = np.linalg.eigh(0.5 * (scaled + scaled.T))
    floor = rcond * max(float(w[-1]), np.finfo(float).tiny)
    inv_scaled = (V / np.maximum(w, floor)) @ V.T
    return np.asarray(inv_scaled / np.outer(d, d), dtype=float)


def _task_rows(law_name: str, model: RobotModel, gains: Any) -> list[int]:
    if law_name.startswith("pose_"):
        return list(range(6))
    return task_rows(model, getattr(gains, "axes", ""))


def derive_gains(law_name: str, model: RobotModel, q0: Sequence[float] | Array, dt: float,
                 omega: float | None = None, zeta: float = DEFAULT_ZETA) -> Any:
    """The gains dataclass of law ``law_name`` with kp/kd (ki) derived from the believed model.

    Every other field keeps its default. Laws without gains (``zero``, ``gravity_compensation``)
    get their empty gains.

    Args:
        law_name: a name of :data:`rc2_control.laws.LAWS`.
        model: the believed model.
        q0: configuration where the inertia is evaluated (the initial state) (n,).
        dt: sampling period of the controller [s].
        omega: closed-loop bandwidth [rad/s] (default :func:`default_bandwidth`).
        zeta: damping ratio.

    Raises:
        ValueError: unknown law.
    """
    if law_name not in LAWS:
        raise ValueError(f"unknown control law '{law_name}' (known: {', '.join(sorted(LAWS))})")
    cls = LAWS[law_name]
    base = cls.Gains()
    units = GAIN_UNITS.get(law_name, getattr(cls, "gain_units", "none"))
    w = default_bandwidth(dt, omega)
    if units == "none":
        return base
    m = joint_inertia_diagonal(model, q0)

    def tup(x: Array | float) -> tuple[float, ...]:
        return tuple(float(v) for v in np.atleast_1d(np.asarray(x, dtype=float)))

    changes: dict[str, Any] = {}
    if units == "torque":
        changes = {"kp": tup(w * w * m), "kd": tup(2 * zeta * w * m)}
    elif units == "torque_pid":
        changes = {"kp": tup(w * w * m), "kd": tup(2 * zeta * w * m), "ki": tup(0.25 * w ** 3 * m)}
    elif units == "damping":
        changes = {"kd": tup(2 * zeta * w * m)}
    elif units == "acceleration":
        changes = {"kp": (w * w,), "kd": (2 * zeta * w,)}
    elif units == "acceleration_pid":
        changes = {"kp": (w * w,), "kd": (2 * zeta * w,), "ki": (0.25 * w ** 3,)}
    elif units == "task_acceleration":
        changes = {"kp": (w * w,), "kd": (2 * zeta * w,), "kd_null": 2 * zeta * w}
    elif units in ("cartesian_stiffness", "cartesian_stiffness_joint_damping"):
        lam = np.diag(task_inertia(model, q0, _task_rows(law_name, model, base)))
        changes = {"kp": tup(w * w * lam)}
        changes["kd"] = tup(2 * zeta * w * (m if units.endswith("joint_damping") else lam))
    elif units == "velocity":
        changes = {"kp": (w,)}
    else:
        raise ValueError(f"law '{law_name}': unknown gain units {units!r}")
    changes = {k: v for k, v in changes.items() if k in {f.name for f in dataclasses.fields(base)}}
    return dataclasses.replace(base, **changes)


# --- sampled stability ---------------------------------------------------------------------------------


def transition_matrix(Ap: Array, Ad: Array, dt: float) -> Array:
    """Transition matrix of ë = Ap e + Ad ė under ZOH + semi-implicit Euler with step dt (2n x 2n)."""
    n = Ap.shape[0]
    eye = np.eye(n)
    top = np.hstack([eye + dt * dt * Ap, dt * eye + dt * dt * Ad])
    bottom = np.hstack([dt * Ap, eye + dt * Ad])
    return np.vstack([top, bottom])


@dataclass(frozen=True)
class StabilityCheck:
    """Result of :func:`sampled_stability`.

    Attributes:
        decidable: False when the law's loop is not covered (then ``stable`` is True by convention).
        stable: spectral radius below :data:`MAX_SPECTRAL_RADIUS`.
        spectral_radius: of the sampled closed loop (nan when undecidable).
        message: a sentence saying why.
    """

    decidable: bool
    stable: bool
    spectral_radius: float
    message: str


def _stiffness_damping(law_name: str, model: RobotModel, gains: Any, q0: Array) -> tuple[str, Array, Array] | None:
    """(units 'torque' | 'acceleration' | 'velocity', K_P, K_D) of the linearised loop, or None."""
    units = GAIN_UNITS.get(law_name, "none")
    n = model.nv
    if units in ("torque", "torque_pid"):
        return "torque", np.diag(per_joint(gains.kp, n)), np.diag(per_joint(gains.kd, n))
    if units == "damping":
        return "torque", np.zeros((n, n)), np.diag(per_joint(gains.kd, n))
    if units in ("acceleration", "acceleration_pid"):
        return "acceleration", np.diag(per_joint(gains.kp, n)), np.diag(per_joint(gains.kd, n))
    if units.startswith("cartesian_stiffness"):
        rows = _task_rows(law_name, model, gains)
        J = model.jacobian(q0)[rows]
        kx = per_joint(gains.kp, len(rows))
        Kp = J.T @ (kx[:, None] * J)
        if units.endswith("joint_damping"):
            Kd = np.diag(per_joint(gains.kd, n))
        else:
            Kd = J.T @ (per_joint(gains.kd, len(rows))[:, None] * J)
        return "torque", Kp, Kd
    if units == "velocity":
        k = np.asarray(gains.kp, dtype=float).reshape(-1)
        return "velocity", np.diag(k), np.zeros_like(np.diag(k))
    return None


def sampled_stability(law_name: str, model: RobotModel, gains: Any, q0: Sequence[float] | Array,
                      dt: float) -> StabilityCheck:
    """Whether ``gains`` of ``law_name`` give a stable sampled loop at period ``dt`` (see module docstring).

    Covered: joint PD/PID-type laws in torque units (PID: its PD part), computed-torque-type laws in
    acceleration units (exact model), the J-transpose Cartesian PD laws (Jᵀ K_x J stiffness) and
    the kinematic laws (|1 − K dt| < 1). Not covered (``decidable=False``): task-space feedback
    linearisation (the null-space motion is not a fixed linear loop) and laws without gains.
    """
    q = np.asarray(q0, dtype=float)
    sd = _stiffness_damping(law_name, model, gains, q)
    if sd is None:
        return StabilityCheck(False, True, math.nan, f"law '{law_name}': sampled stability not decidable here")
    units, Kp, Kd = sd
    if units == "velocity":
        k = float(np.max(np.diag(Kp)))
        rho = abs(1.0 - k * dt)
        ok = rho < MAX_SPECTRAL_RADIUS
        return StabilityCheck(True, ok, rho,
                              f"kinematic loop |1 − K dt| = {rho:.3g} (K = {k:.4g} 1/s, dt = {dt:.4g} s)")
    # Joint directions with neither stiffness nor damping (a J-transpose law at a singular configuration,
    # a joint with Kp = Kd = 0) are free double integrators: a Jordan block at 1 that the gains do not
    # touch, and whose computed eigenvalues scatter by ~sqrt(eps) around 1. They span an invariant subspace
    # of the transition matrix, so its spectrum is {1} plus that of the loop on the complement R.
    R, free = _acted_directions(Kp, Kd)
    if R.shape[1] == 0:
        return StabilityCheck(True, True, 1.0, f"law '{law_name}': no joint direction has stiffness or damping "
                                               f"at q0 (free motion, marginally stable)")
    if units == "torque":
        Minv = np.linalg.inv(model.inertia(q))
        Ap, Ad = -Minv @ Kp, -Minv @ Kd
    else:
        Ap, Ad = -Kp, -Kd
    Ap, Ad = R.T @ Ap @ R, R.T @ Ad @ R
    rho = float(np.max(np.abs(np.linalg.eigvals(transition_matrix(Ap, Ad, dt)))))
    ok = rho < MAX_SPECTRAL_RADIUS
    verdict = "stable" if ok else "UNSTABLE"
    note = f"; {free} free joint direction(s) without stiffness or damping at q0" if free else ""
    return StabilityCheck(True, ok, rho, f"law '{law_name}' at dt = {dt:.4g} s: sampled loop linearised at q0 is "
                                         f"{verdict} (spectral radius {rho:.4g}{note})")


def _acted_directions(Kp: Array, Kd: Array, rtol: float = 1e-8) -> tuple[Array, int]:
    """(orthonormal basis of the complement of null(K_P) ∩ null(K_D) (n x r), number of free directions)."""
    K = np.vstack([Kp, Kd])
    n = K.shape[1]
    _, s, Vt = np.linalg.svd(K)
    scale = float(s[0]) if s.size and s[0] > 0 else 0.0
    r = int(np.sum(s > rtol * scale)) if scale > 0 else 0
    return Vt[:r].T.copy(), n - r


def refuse_unstable_gains(law_name: str, model: RobotModel, gains: Any, q0: Sequence[float] | Array,
                          dt: float) -> StabilityCheck:
    """:func:`sampled_stability`, raising when the loop is decidably unstable.

    Raises:
        ValueError: with the spectral radius and the derived gains that would be stable.
    """
    check = sampled_stability(law_name, model, gains, q0, dt)
    if check.decidable and not check.stable:
        derived = derive_gains(law_name, model, q0, dt)
        hint = {k: getattr(derived, k) for k in ("kp", "kd", "ki") if hasattr(derived, k)}
        raise ValueError(f"{check.message}: these gains would diverge on {model.name} at {1.0 / dt:.4g} Hz for the "
                         f"believed inertia; derived defaults would be "
                         + ", ".join(f"{k}={tuple(round(x, 4) for x in v)}" for k, v in hint.items()))
    return check


def startup_gains(law_name: str, model: RobotModel, q0: Sequence[float] | Array, dt: float,
                  given: Any = None, omega: float | None = None, zeta: float = DEFAULT_ZETA) -> tuple[Any, str]:
    """What a controller does at start-up: derive gains when none are given, then refuse unstable ones.

    Args:
        law_name: registry name of the law.
        model: the believed model.
        q0: the first joint state (n,).
        dt: the controller's sampling period [s] (the simulator's step in lockstep).
        given: the user's gains dataclass, or ``None`` to derive them (:func:`derive_gains`).
        omega, zeta: bandwidth [rad/s] and damping ratio of derived gains.

    Returns:
        (gains, a one-line message for the log: derived or given, and the stability verdict).

    Raises:
        ValueError: the gains are decidably unstable at ``dt`` (:func:`refuse_unstable_gains`).
    """
    gains = derive_gains(law_name, model, q0, dt, omega, zeta) if given is None else given
    check = refuse_unstable_gains(law_name, model, gains, q0, dt)
    origin = (f"derived from the believed inertia at q0 (ω = {default_bandwidth(dt, omega):.4g} rad/s, ζ = {zeta:g})"
              if given is None else "given")
    return gains, f"gains of '{law_name}' {origin}; {check.message}"


#: How a controller fills the gains a scenario does not give: ``derived`` (:func:`derive_gains`) or
#: ``uniform`` (the law's dataclass defaults, e.g. Kp = 100, Kd = 20 on every joint).
DEFAULT_GAIN_MODES = ("derived", "uniform")


def resolve_gains(law_name: str, model: RobotModel, declared: Any, given: Sequence[str], q0: Sequence[float] | Array,
                  dt: float, mode: str = "derived", omega: float | None = None,
                  zeta: float = DEFAULT_ZETA) -> tuple[Any, str]:
    """The gains a controller runs with: the fields the user gave, the others derived (or uniform), checked.

    Args:
        law_name: registry name of the law.
        model: the believed model.
        declared: the law's gains dataclass as declared (user values + dataclass defaults).
        given: names of the fields the user set (the others are filled by ``mode``).
        q0: configuration of the derivation and of the linearisation (n,).
        dt: the controller's sampling period [s].
        mode: ``derived`` (Kp_i = ω² M̂_ii(q₀), Kd_i = 2ζω M̂_ii(q₀), ... see :func:`derive_gains`) or
            ``uniform`` (keep the dataclass defaults).
        omega, zeta: bandwidth [rad/s] and damping ratio of derived gains.

    Returns:
        (gains, a one-line message: which fields are derived, and the stability verdict).

    Raises:
        ValueError: unknown mode, or the resulting gains are decidably unstable at ``dt``.
    """
    if mode not in DEFAULT_GAIN_MODES:
        raise ValueError(f"default gains mode {mode!r} is not one of {list(DEFAULT_GAIN_MODES)}")
    names = [f.name for f in dataclasses.fields(declared)]
    given_set = {g for g in given if g in names}
    if mode == "derived":
        derived = derive_gains(law_name, model, q0, dt, omega, zeta)
        filled = [f for f in ("kp", "kd", "ki", "kd_null") if f in names and f not in given_set
                  and getattr(derived, f) != getattr(declared, f)]
        gains = dataclasses.replace(derived, **{f: getattr(declared, f) for f in names if f not in filled})
    else:
        filled = []
        gains = declared
    check = refuse_unstable_gains(law_name, model, gains, q0, dt)
    if filled:
        origin = (f"{', '.join(filled)} derived from the believed inertia at q0 (ω = "
                  f"{default_bandwidth(dt, omega):.4g} rad/s, ζ = {zeta:g}): "
                  + ", ".join(f"{f}={tuple(round(float(v), 4) for v in np.atleast_1d(getattr(gains, f)))}"
                              for f in filled))
    else:
        origin = "as given" if given_set else f"{mode} defaults"
    return gains, f"gains of '{law_name}' {origin}; {check.message}"
