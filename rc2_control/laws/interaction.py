"""Interaction control laws: compliance, impedance, admittance, force, parallel and hybrid control.

Every law here is a Cartesian position law (``cartesian = True``) on the task rows ``axes`` of the
end-effector position (``""`` = every axis the arm can move: x and z for the planar arms, the
course's planar (x, y)); orientation is not controlled.

Forces. ``ref.wrench`` is the latest force/torque sensor reading (the ``ft_sensor/wrench`` of the
simulator), (6,) [fx, fy, fz, mx, my, mz] in the frame ``gains.sensor_frame`` ("" = the
end-effector frame), force the environment exerts *on the robot*: the F_r of 002 eq. (137), the
force that enters M q̈ + n = u + Jᵀ F_r. ``None`` means no measurement (zero force). Desired
forces in the gains follow Siciliano (003 ch. 9): h_e, the force the robot exerts *on the
environment*, h_e = -F_r, so "press with 50 N along the outward normal y_c" is f_d = -50 N along y_c.

Several laws linearise the arm in the task space with the measured force (002 eq. (140)):

    u = M̂ J#(a - J̇ q̇) + n̂(q, q̇) + F̂_v q̇ - Jᵀ F_r        =>   r̈ = a on the exact model,

J# a damped pseudo-inverse (joint damping in the null space of a redundant arm).

Laws (registry names):

- ``active_compliance``: u = ĝ + Jᵀ [K_m (r_d - r) + D_m (ṙ_d - ṙ)] (002 eq. (146), the RCC of
  §17.3.1); at rest against an elastic environment r = r_E (002 eq. (149)).
- ``impedance_natural``: impedance without force measurement, M_m = M_r (002 eq. (145)):
  u = M̂ q̈_r + Ĉ q̇_r + ĝ + Jᵀ [D_m (ṙ_d - ṙ) + K_m (r_d - r)], q̇_r = J# ṙ_d,
  q̈_r = J# (r̈_d - J̇ q̇_r); closed loop M_r ë + (S_r + D_m) ė + K_m e = F_r.
- ``impedance``: impedance with force measurement (002 eqs. (140)-(142)): a = r̈_d +
  M_m⁻¹ [D_m (ṙ_d - ṙ) + K_m (r_d - r) + F_r]; closed loop
  M_m (r̈ - r̈_d) + D_m (ṙ - ṙ_d) + K_m (r - r_d) = F_r (002 eq. (141)), so in free
  space ω_n = sqrt(K_m / M_m), ζ = D_m / (2 sqrt(K_m M_m)) per axis.
- ``impedance_pose``: the same in 6-D for spatial arms (translation and orientation, the
  orientation held at that of the first step), with the measured force and moment.
- ``admittance``: the admittance model M_a ë_c + D_a ė_c + K_a e_c = F_r (e_c = r_c - r_d)
  turns the measured force into a compliant reference r_c (discretised exactly for a force held
  over each period), tracked by an inner position loop a = r̈_c + K_D (ṙ_c - ṙ) + K_P (r_c - r).
- ``force_control``: force error e_f = f_d - h_e through a PI C_F (K_F + K_I/s) into an inner
  position loop (``inner: position``: a = K_P (r_d + r_F - r) - K_D ṙ, r_F = C_F e_f) or an inner
  velocity loop (``inner: velocity``: a = K_D (v_F - ṙ), v_F = C_F e_f) (003 ch. 9, force control
  with inner position/velocity loop); r_F and v_F saturate at ``max_offset`` / ``max_speed``.
- ``parallel_force_position``: a = r̈_d + K_D (ṙ_d - ṙ) + K_P (r_d - r + r_F), r_F = C_F e_f
  (PI): the force loop dominates along the constrained directions (003 ch. 9).
- ``hybrid_force_velocity``: hybrid force/velocity control on a compliant surface (002 §18.2,
  003 Problems 9.9-9.10): task frame R_c (``contact_rpy``), S_f = its ``force_axes``, S_v the
  others; ν = S_v# ṙ, λ = S_f# h_e, λ̇ = S_f# K' ṙ with the believed stiffness K' = k_e S_f S_fᵀ;
  α_ν = ν̇_d + k_Pν (ν_d - ν) + k_Iν ∫(ν_d - ν), f_λ = λ̈_d + k_Dλ (λ̇_d - λ̇) + k_Pλ (λ_d - λ),
  a = S_v α_ν + C' S_f f_λ (C' S_f = S_f / k_e), so ν̇ = α_ν and λ̈ = f_λ.
- ``force_impedance``: force control via an impedance model along the force axes (002 §18.3,
  eqs. (158)-(159)): a_λ = (f_d - λ - d_m S_fᵀ ṙ) / m_m, motion axes a PD on position.

Contact lost or never made: every force loop stays bounded: the hybrid and impedance-model laws
approach with a bounded velocity ((k_Pλ / (k_e k_Dλ)) |λ_d| and |f_d| / d_m), the PI loops are
clamped (anti-windup) and count saturated steps in :meth:`status`.

References:
    002 §16-18, eqs. (137)-(159); 003 chapter 9 (compliance, impedance, force control with inner
    position/velocity loop, parallel force/position, hybrid force/motion, Problems 9.9-9.10).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from rc2_control.interaction import expm, rotation_log, rpy_matrix, selection_matrices, weighted_pinv
from rc2_control.laws.base import Law, Reference, Vec, per_joint, register
from rc2_control.laws.cartesian import task_rows
from rc2_control.model import RobotModel
from rc2_core.params import param

_SENSOR = "frame of ref.wrench ('' = the end-effector frame)"


def _field_axes() -> Any:
    return param("", "task axes among x, y, z ('' = every axis the arm can move)")


class _Interaction(Law):
    """Shared task-space machinery: kinematics, measured force, linearisation, anti-windup counting.

    ``uses_wrench`` tells the controller node that the law reads ``ref.wrench`` (it then pairs each
    state with the ft_sensor/wrench of the same stamp).
    """

    cartesian = True
    uses_wrench: ClassVar[bool] = True

    def _setup(self) -> None:
        g = self.gains
        self.rows = task_rows(self.model, g.axes)
        self.m = len(self.rows)
        self.sensor_frame: str = str(g.sensor_frame) or self.model.ee_frame
        self.model.frame_id(self.sensor_frame)  # raises on an unknown frame
        self._eye_m = np.eye(self.m)
        self._eye_n = np.eye(self.n)
        self.force = np.zeros(self.m)  # last measured F_r on the task rows, world axes [N]
        self.n_saturated = 0
        self._t_prev: float | None = None
        self._T_ee = np.eye(4)  # end-effector pose of the current step (set by kinematics)

    def vec(self, values: tuple[float, ...], what: str) -> Vec:
        """A per-task-axis gain vector (one value = every axis)."""
        return per_joint(values, self.m, f"{self.name}: gains.{what} (per task axis)")

    def kinematics(self, q: Vec, qd: Vec) -> tuple[Vec, Vec, Vec]:
        """(r, ṙ, J) on the task rows (call it before :meth:`measured_force`: it keeps the end-effector pose)."""
        self._T_ee = self.model.fk(q)
        p = self._T_ee[:3, 3][self.rows]
        J = self.model.jacobian(q)[:3][self.rows, :]
        return p, J @ qd, J

    def measured_force(self, q: Vec, ref: Reference) -> Vec:
        """F_r on the task rows in world axes from ``ref.wrench`` (zeros without a measurement)."""
        w = ref.wrench
        if w is None:
            self.force.fill(0.0)
            return self.force
        w = np.asarray(w, dtype=float)
        if w.shape != (6,):
            raise ValueError(f"law {self.name}: ref.wrench must have 6 entries, got {w.shape}")
        if self.sensor_frame == self.model.ee_frame:
            R = self._T_ee[:3, :3]
        else:
            R = self.model.fk(q, self.sensor_frame)[:3, :3]
        self.force[:] = (R @ w[:3])[self.rows]
        return self.force

    def desired(self, ref: Reference) -> tuple[Vec, Vec, Vec]:
        if ref.x is None:
            raise ValueError(f"law {self.name} needs a Cartesian reference (ref.x)")
        return ref.x[self.rows], ref.xd[self.rows], ref.xdd[self.rows]

    def pinv(self, J: Vec) -> Vec:
        lam2 = self.gains.damping ** 2
        out: Vec = J.T @ np.linalg.solve(J @ J.T + lam2 * self._eye_m, self._eye_m)
        return out

    def linearize(self, q: Vec, qd: Vec, J: Vec, a: Vec, F: Vec) -> Vec:
        """u = M̂ J#(a - J̇ q̇) + n̂ + F̂_v q̇ - Jᵀ F (002 eq. (140)); null-space joint damping if redundant."""
        Jp = self.pinv(J)
        jdqd = self.model.jacobian_dot_qd(q, qd)[:3][self.rows]
        qdd = Jp @ (a - jdqd)
        if self.m < self.n:
            qdd -= (self._eye_n - Jp @ J) @ (self.gains.kd_null * qd)
        u = self.model.inverse_dynamics(q, qd, qdd)
        u += self.fv * qd
        self.feedforward[:] = u
        u -= J.T @ F
        return u

    def dt(self, t: float) -> float:
        """Time since the previous step (0 on the first) [s]."""
        dt = 0.0 if self._t_prev is None else max(t - self._t_prev, 0.0)
        self._t_prev = t
        return dt

    def saturate(self, x: Vec, limit: float) -> Vec:
        """Clamp |x_i| <= limit in place, counting saturated steps."""
        if np.any(np.abs(x) > limit):
            self.n_saturated += 1
            np.clip(x, -limit, limit, out=x)
        return x

    def reset(self) -> None:
        super().reset()
        self._t_prev = None
        self.n_saturated = 0

    def status(self) -> dict[str, float]:
        return {"saturated_steps": float(self.n_saturated)}


# ---------------------------------------------------------------------------------------- compliance
@dataclass(frozen=True)
class ComplianceGains:
    """Active compliance (stiffness control) gains."""

    kp: tuple[float, ...] = param((500.0,), "desired stiffness K_m per task axis [N/m]", low=0.0)
    kd: tuple[float, ...] = param((50.0,), "desired damping D_m per task axis [N s/m]", low=0.0)
    axes: str = _field_axes()
    sensor_frame: str = param("", _SENSOR)
    damping: float = param(1e-6, "damped least squares λ of J# [m]", low=0.0)
    kd_null: float = param(5.0, "joint damping in the null space of J (redundant arms) [1/s]", low=0.0)


@register("active_compliance")
class ActiveCompliance(_Interaction):
    """u = ĝ(q) + Jᵀ [K_m (r_d - r) + D_m (ṙ_d - ṙ)], 002 eq. (146) (RCC equivalent, §17.3.1).

    For a redundant arm the self-motion is damped by -(I - Jᵀ J#ᵀ) kd_null q̇ (no effect on the task).
    """

    Gains = ComplianceGains
    uses_wrench = False

    def __init__(self, model: RobotModel, gains: ComplianceGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup()
        self.km = self.vec(self.gains.kp, "kp")
        self.dm = self.vec(self.gains.kd, "kd")

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        r, rd, J = self.kinematics(q, qd)
        x, xd, _ = self.desired(ref)
        self.feedforward[:] = self.model.gravity(q)
        u = J.T @ (self.km * (x - r) + self.dm * (xd - rd))
        u += self.feedforward
        if self.m < self.n:  # damp the self-motion of a redundant arm: -(I - Jᵀ J#ᵀ) kd_null q̇
            u -= (self._eye_n - J.T @ self.pinv(J).T) @ (self.gains.kd_null * qd)
        return u


# ---------------------------------------------------------------------------------------- impedance
@dataclass(frozen=True)
class ImpedanceGains:
    """Desired impedance M_m, D_m, K_m (diagonal, per task axis)."""

    mass: tuple[float, ...] = param((5.0,), "desired apparent mass M_m per task axis [kg] (impedance only)",
                                    low=1e-9)
    kd: tuple[float, ...] = param((100.0,), "desired damping D_m per task axis [N s/m]", low=0.0)
    kp: tuple[float, ...] = param((500.0,), "desired stiffness K_m per task axis [N/m]", low=0.0)
    frame_rpy: tuple[float, ...] = param((0.0, 0.0, 0.0), "impedance frame R_i in the world (roll, pitch, yaw) "
                                         "[rad]: mass, kd, kp are per axis of R_i (impedance only)")
    axes: str = _field_axes()
    sensor_frame: str = param("", _SENSOR)
    damping: float = param(1e-6, "damped least squares λ of J# [m]", low=0.0)
    kd_null: float = param(5.0, "joint damping in the null space of J (redundant arms) [1/s]", low=0.0)


def impedance_frame(rpy: tuple[float, ...], rows: list[int], name: str) -> Vec:
    """The rotation R_i of an impedance frame restricted to the task rows (it must map them onto themselves)."""
    if len(rpy) != 3:
        raise ValueError(f"{name}: gains.frame_rpy needs 3 values, got {len(rpy)}")
    R = rpy_matrix(rpy)[np.ix_(rows, rows)]
    if not np.allclose(R @ R.T, np.eye(len(rows)), atol=1e-9):
        raise ValueError(f"{name}: gains.frame_rpy {tuple(rpy)} rotates the task axes out of the task rows {rows}")
    out: Vec = R
    return out


@register("impedance_natural")
class ImpedanceNatural(_Interaction):
    """Impedance control without force measurement (M_m = M_r), 002 eq. (145).

    u = M̂ q̈_r + Ĉ(q, q̇) q̇_r + ĝ + Jᵀ [D_m (ṙ_d - ṙ) + K_m (r_d - r)], q̇_r = J# ṙ_d,
    q̈_r = J# (r̈_d - J̇ q̇_r) (J̇ by a central difference of J along q̇). ``mass`` is unused.
    """

    Gains = ImpedanceGains
    uses_wrench = False

    def __init__(self, model: RobotModel, gains: ImpedanceGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup()
        self.km = self.vec(self.gains.kp, "kp")
        self.dm = self.vec(self.gains.kd, "kd")

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        r, rd, J = self.kinematics(q, qd)
        x, xd, xdd = self.desired(ref)
        Jp = self.pinv(J)
        qd_r = Jp @ xd
        if np.any(xd != 0.0) or np.any(xdd != 0.0):
            h = 1e-6
            Jdot = (self.model.jacobian(q + h * qd)[:3][self.rows] - self.model.jacobian(q - h * qd)[:3][self.rows]) / (
                2 * h)
            qdd_r = Jp @ (xdd - Jdot @ qd_r)
            ff = self.model.inertia(q) @ qdd_r + self.model.coriolis(q, qd) @ qd_r + self.model.gravity(q)
        else:
            ff = self.model.gravity(q)
        self.feedforward[:] = ff
        u = J.T @ (self.dm * (xd - rd) + self.km * (x - r))
        u += ff
        return u


@register("impedance")
class Impedance(_Interaction):
    """Impedance control with force measurement, 002 eqs. (140)-(143).

    a = r̈_d + M_m⁻¹ [D_m (ṙ_d - ṙ) + K_m (r_d - r) + F_r], u = M̂ J#(a - J̇ q̇) + n̂ - Jᵀ F_r;
    closed loop M_m (r̈ - r̈_d) + D_m (ṙ - ṙ_d) + K_m (r - r_d) = F_r (eq. (141)).

    ``frame_rpy`` rotates the impedance: M_m = R_i diag(mass) R_iᵀ, likewise D_m, K_m (003 P9.3, the
    impedance in the rotated frame: compliant along the surface normal, stiff along the surface);
    the closed loop then decouples along the axes of R_i.
    """

    Gains = ImpedanceGains

    def __init__(self, model: RobotModel, gains: ImpedanceGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup()
        self.mm = self.vec(self.gains.mass, "mass")
        self.km = self.vec(self.gains.kp, "kp")
        self.dm = self.vec(self.gains.kd, "kd")
        R = impedance_frame(self.gains.frame_rpy, self.rows, self.name)
        self.rotated = not np.allclose(R, self._eye_m)
        self.R_i = R
        self.K_m = R @ np.diag(self.km) @ R.T
        self.D_m = R @ np.diag(self.dm) @ R.T
        self.M_m_inv = R @ np.diag(1.0 / self.mm) @ R.T

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        r, rd, J = self.kinematics(q, qd)
        x, xd, xdd = self.desired(ref)
        F = self.measured_force(q, ref)
        if self.rotated:
            a = xdd + self.M_m_inv @ (self.D_m @ (xd - rd) + self.K_m @ (x - r) + F)
        else:
            a = xdd + (self.dm * (xd - rd) + self.km * (x - r) + F) / self.mm
        return self.linearize(q, qd, J, a, F)


@dataclass(frozen=True)
class PoseImpedanceGains:
    """Desired translational and rotational impedance (diagonal) of a 6-D pose impedance."""

    mass: tuple[float, ...] = param((5.0,), "apparent mass M_m per axis x, y, z [kg]", low=1e-9)
    kd: tuple[float, ...] = param((100.0,), "damping D_m per axis [N s/m]", low=0.0)
    kp: tuple[float, ...] = param((500.0,), "stiffness K_m per axis [N/m]", low=0.0)
    inertia: tuple[float, ...] = param((0.5,), "apparent inertia I_m per world axis [kg m^2]", low=1e-9)
    kd_rot: tuple[float, ...] = param((10.0,), "rotational damping D_o per axis [N m s/rad]", low=0.0)
    kp_rot: tuple[float, ...] = param((50.0,), "rotational stiffness K_o per axis [N m/rad]", low=0.0)
    sensor_frame: str = param("", _SENSOR)
    damping: float = param(1e-6, "damped least squares λ of J# [m]", low=0.0)
    kd_null: float = param(5.0, "joint damping in the null space of J (redundant arms) [1/s]", low=0.0)


@register("impedance_pose")
class ImpedancePose(Law):
    """6-D impedance with force/torque measurement for spatial arms (n >= 6), 002 eqs. (140)-(142) in pose.

    Translation as ``impedance`` (ref.x, ref.xd, ref.xdd); orientation held at R_d, the
    end-effector orientation of the first step (reset() forgets it), with e_o = log(R_d Rᵀ) (world):

        a_p = r̈_d + M_m⁻¹ [D_m (ṙ_d - ṙ) + K_m (r_d - r) + F_r]
        a_o = I_m⁻¹ [K_o e_o - D_o ω + μ_r]
        u = M̂ J#([a_p; a_o] - J̇ q̇) + n̂ - Jᵀ [F_r; μ_r]

    with [F_r; μ_r] the measured wrench in world axes, moment about the end-effector origin. At rest
    K_m (r_d - r) + F_r = 0 and K_o log(R_d Rᵀ) + μ_r = 0, i.e. R = exp([μ_r / K_o]x) R_d for a
    uniform K_o. Meant for arms with n >= 6 joints; with fewer the 6-D task is solved in the damped
    least-squares sense.
    """

    Gains = PoseImpedanceGains
    cartesian = True
    uses_wrench: ClassVar[bool] = True

    def __init__(self, model: RobotModel, gains: PoseImpedanceGains | None = None) -> None:
        super().__init__(model, gains)
        g = self.gains
        self.sensor_frame: str = str(g.sensor_frame) or model.ee_frame
        model.frame_id(self.sensor_frame)
        self.mm, self.dm, self.km = (per_joint(v, 3, f"impedance_pose: gains.{k}")
                                     for k, v in (("mass", g.mass), ("kd", g.kd), ("kp", g.kp)))
        self.im, self.do, self.ko = (per_joint(v, 3, f"impedance_pose: gains.{k}")
                                     for k, v in (("inertia", g.inertia), ("kd_rot", g.kd_rot),
                                                  ("kp_rot", g.kp_rot)))
        self.R_d: Vec | None = None
        self.wrench = np.zeros(6)  # last measured [F_r; μ_r] in world axes (moment about the ee origin)
        self._eye6 = np.eye(6)
        self._eye_n = np.eye(self.n)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        if ref.x is None:
            raise ValueError("law impedance_pose needs a Cartesian reference (ref.x)")
        T = self.model.fk(q)
        R, p = T[:3, :3], T[:3, 3]
        if self.R_d is None:
            self.R_d = R.copy()
        J = self.model.jacobian(q)
        v = J @ qd
        w = self.wrench
        w.fill(0.0)
        if ref.wrench is not None:
            ws = np.asarray(ref.wrench, dtype=float)
            if ws.shape != (6,):
                raise ValueError(f"law impedance_pose: ref.wrench must have 6 entries, got {ws.shape}")
            Ts = T if self.sensor_frame == self.model.ee_frame else self.model.fk(q, self.sensor_frame)
            Rs = Ts[:3, :3]
            w[:3] = Rs @ ws[:3]
            w[3:] = Rs @ ws[3:] + np.cross(Ts[:3, 3] - p, w[:3])  # moment transported to the ee origin
        e_o = rotation_log(self.R_d @ R.T)
        a = np.empty(6)
        a[:3] = ref.xdd + (self.dm * (ref.xd - v[:3]) + self.km * (ref.x - p) + w[:3]) / self.mm
        a[3:] = (self.ko * e_o - self.do * v[3:] + w[3:]) / self.im
        lam2 = self.gains.damping ** 2
        Jp = J.T @ np.linalg.solve(J @ J.T + lam2 * self._eye6, self._eye6)
        qdd = Jp @ (a - self.model.jacobian_dot_qd(q, qd))
        if self.n > 6:
            qdd -= (self._eye_n - Jp @ J) @ (self.gains.kd_null * qd)
        u = self.model.inverse_dynamics(q, qd, qdd)
        u += self.fv * qd
        self.feedforward[:] = u
        u -= J.T @ w
        return u

    def reset(self) -> None:
        super().reset()
        self.R_d = None


# ---------------------------------------------------------------------------------------- admittance
@dataclass(frozen=True)
class AdmittanceGains:
    """Admittance model M_a, D_a, K_a and the inner position loop."""

    mass: tuple[float, ...] = param((5.0,), "admittance mass M_a per task axis [kg]", low=1e-9)
    kd: tuple[float, ...] = param((100.0,), "admittance damping D_a per task axis [N s/m]", low=0.0)
    kp: tuple[float, ...] = param((500.0,), "admittance stiffness K_a per task axis [N/m]", low=0.0)
    kp_inner: tuple[float, ...] = param((2500.0,), "inner position loop K_P per task axis [1/s^2]", low=0.0)
    kd_inner: tuple[float, ...] = param((100.0,), "inner position loop K_D per task axis [1/s]", low=0.0)
    max_offset: float = param(0.2, "largest compliant displacement |r_c - r_d| per axis [m]", low=0.0)
    axes: str = _field_axes()
    sensor_frame: str = param("", _SENSOR)
    damping: float = param(1e-6, "damped least squares λ of J# [m]", low=0.0)
    kd_null: float = param(5.0, "joint damping in the null space of J (redundant arms) [1/s]", low=0.0)


@register("admittance")
class Admittance(_Interaction):
    """Admittance control: M_a ë_c + D_a ė_c + K_a e_c = F_r, r_c = r_d + e_c tracked by a position loop.

    The admittance model is integrated exactly for a force held constant over each period
    (zero-order hold, :func:`rc2_control.interaction.expm`), so that e_c at the sample times is the model's exact
    response. The inner loop is Cartesian feedback linearisation with force compensation:
    a = r̈_c + K_D (ṙ_c - ṙ) + K_P (r_c - r), u = M̂ J#(a - J̇ q̇) + n̂ - Jᵀ F_r.

    Attributes:
        e_c, ed_c: compliant displacement and its rate (task rows) [m, m/s].
    """

    Gains = AdmittanceGains

    def __init__(self, model: RobotModel, gains: AdmittanceGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup()
        self.ma = self.vec(self.gains.mass, "mass")
        self.ka = self.vec(self.gains.kp, "kp")
        self.da = self.vec(self.gains.kd, "kd")
        self.kpi = self.vec(self.gains.kp_inner, "kp_inner")
        self.kdi = self.vec(self.gains.kd_inner, "kd_inner")
        self.e_c = np.zeros(self.m)
        self.ed_c = np.zeros(self.m)
        self._disc_dt = -1.0
        self._phi = np.zeros((self.m, 2, 2))
        self._gam = np.zeros((self.m, 2))
        self._f_prev = np.zeros(self.m)  # force measured at the previous step, held over the period [N]

    def _discretise(self, dt: float) -> None:
        for i in range(self.m):
            A = np.array([[0.0, 1.0, 0.0],
                          [-self.ka[i] / self.ma[i], -self.da[i] / self.ma[i], 1.0 / self.ma[i]],
                          [0.0, 0.0, 0.0]])
            E = expm(A * dt)
            self._phi[i] = E[:2, :2]
            self._gam[i] = E[:2, 2]
        self._disc_dt = dt

    def advance(self, dt: float, F: Vec) -> None:
        """Integrate the admittance model over ``dt`` with the force ``F`` held."""
        if dt <= 0.0:
            return
        if abs(dt - self._disc_dt) > 1e-12:
            self._discretise(dt)
        for i in range(self.m):
            x = self._phi[i] @ np.array([self.e_c[i], self.ed_c[i]]) + self._gam[i] * F[i]
            self.e_c[i], self.ed_c[i] = x
        lim = self.gains.max_offset
        if np.any(np.abs(self.e_c) > lim):
            self.n_saturated += 1
            hit = np.abs(self.e_c) > lim
            np.clip(self.e_c, -lim, lim, out=self.e_c)
            self.ed_c[hit] = 0.0

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        dt = self.dt(t)
        self.advance(dt, self._f_prev)
        r, rd, J = self.kinematics(q, qd)
        x, xd, xdd = self.desired(ref)
        F = self.measured_force(q, ref)
        self._f_prev[:] = F
        edd_c = (F - self.da * self.ed_c - self.ka * self.e_c) / self.ma
        a = xdd + edd_c + self.kdi * (xd + self.ed_c - rd) + self.kpi * (x + self.e_c - r)
        return self.linearize(q, qd, J, a, F)

    def estimate_vector(self) -> Vec:
        """The compliant displacement e_c = r_c - r_d (task rows) at the last step's time [m]
        (the node publishes it on controller/estimate, so a bag shows the displaced reference)."""
        return self.e_c

    def reset(self) -> None:
        super().reset()
        self.e_c.fill(0.0)
        self.ed_c.fill(0.0)
        self._f_prev.fill(0.0)


# ---------------------------------------------------------------------------------------- force control
@dataclass(frozen=True)
class ForceGains:
    """Force control with an inner position or velocity loop, and parallel force/position control."""

    force: tuple[float, ...] = param((0.0,), "desired force on the environment f_d (= -F_r) per task axis [N]")
    kf: tuple[float, ...] = param((0.001,), "force loop K_F per task axis [m/N] (velocity loop: [m/(N s)])",
                                  low=0.0)
    ki: tuple[float, ...] = param((0.01,), "force loop K_I per task axis [m/(N s)] (velocity loop: [m/(N s^2)])",
                                  low=0.0)
    kp: tuple[float, ...] = param((2500.0,), "inner position loop K_P per task axis [1/s^2]", low=0.0)
    kd: tuple[float, ...] = param((100.0,), "inner loop K_D (velocity loop: K_V) per task axis [1/s]", low=0.0)
    inner: str = param("position", "inner loop of force_control", choices=("position", "velocity"))
    max_offset: float = param(0.1, "largest force-loop displacement |r_F| per axis [m]", low=0.0)
    max_speed: float = param(0.1, "largest force-loop velocity |v_F| per axis [m/s] (inner velocity loop)", low=0.0)
    axes: str = _field_axes()
    sensor_frame: str = param("", _SENSOR)
    damping: float = param(1e-6, "damped least squares λ of J# [m]", low=0.0)
    kd_null: float = param(5.0, "joint damping in the null space of J (redundant arms) [1/s]", low=0.0)


class _ForcePi(_Interaction):
    Gains = ForceGains

    def __init__(self, model: RobotModel, gains: ForceGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup()
        self.fd = self.vec(self.gains.force, "force")
        self.kf = self.vec(self.gains.kf, "kf")
        self.ki = self.vec(self.gains.ki, "ki")
        self.kp = self.vec(self.gains.kp, "kp")
        self.kd = self.vec(self.gains.kd, "kd")
        self.integral = np.zeros(self.m)  # K_I ∫ e_f (clamped: anti-windup)
        self.r_f = np.zeros(self.m)

    def force_loop(self, t: float, F: Vec, limit: float) -> Vec:
        """C_F e_f = K_F e_f + K_I ∫ e_f with e_f = f_d - h_e = f_d + F_r, clamped to ``limit``."""
        e_f = self.fd + F
        self.integral += self.dt(t) * self.ki * e_f
        np.clip(self.integral, -limit, limit, out=self.integral)
        np.add(self.kf * e_f, self.integral, out=self.r_f)
        return self.saturate(self.r_f, limit)

    def reset(self) -> None:
        super().reset()
        self.integral.fill(0.0)


@register("force_control")
class ForceControl(_ForcePi):
    """Force control with an inner position loop (a = K_P (r_d + r_F - r) - K_D ṙ, r_F = C_F e_f) or
    an inner velocity loop (a = K_V (v_F - ṙ), v_F = C_F e_f), with force compensation (003 ch. 9)."""

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        r, rd, J = self.kinematics(q, qd)
        F = self.measured_force(q, ref)
        if self.gains.inner == "position":
            x, _, _ = self.desired(ref)
            r_f = self.force_loop(t, F, self.gains.max_offset)
            a = self.kp * (x + r_f - r) - self.kd * rd
        else:
            v_f = self.force_loop(t, F, self.gains.max_speed)
            a = self.kd * (v_f - rd)
        return self.linearize(q, qd, J, a, F)


@register("parallel_force_position")
class ParallelForcePosition(_ForcePi):
    """Parallel force/position control: a = r̈_d + K_D (ṙ_d - ṙ) + K_P (r_d - r + r_F), r_F = C_F e_f (PI)."""

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        r, rd, J = self.kinematics(q, qd)
        x, xd, xdd = self.desired(ref)
        F = self.measured_force(q, ref)
        r_f = self.force_loop(t, F, self.gains.max_offset)
        a = xdd + self.kd * (xd - rd) + self.kp * (x - r + r_f)
        return self.linearize(q, qd, J, a, F)


# ---------------------------------------------------------------------------------------- hybrid
@dataclass(frozen=True)
class HybridGains:
    """Hybrid force/velocity control on a compliant surface (003 Problem 9.10 gains by default)."""

    contact_rpy: tuple[float, ...] = param((0.0, 0.0, 0.0), "task frame R_c in the world (roll, pitch, yaw) [rad]")
    force_axes: str = param("z", "task-frame axes with force control (the others: velocity control)")
    force: tuple[float, ...] = param((0.0,), "desired force λ_d on the environment (= -F_r) per force axis [N]")
    stiffness: float = param(5000.0, "believed environment stiffness k_e along the force axes [N/m]", low=1e-9)
    kp_v: float = param(16.0, "velocity loop k_Pν [1/s]", low=0.0)
    ki_v: float = param(100.0, "velocity loop k_Iν [1/s^2]", low=0.0)
    kd_f: float = param(16.0, "force loop k_Dλ [1/s]", low=0.0)
    kp_f: float = param(100.0, "force loop k_Pλ [1/s^2]", low=0.0)
    velocity: tuple[float, ...] = param((0.0,), "desired velocity ν_d per motion axis, added to the reference's "
                                        "[m/s] (reached with a cosine ramp of ramp_s from the first step)")
    ramp_s: float = param(0.5, "duration of the cosine ramp of gains.velocity [s]", low=0.0)
    axes: str = _field_axes()
    sensor_frame: str = param("", _SENSOR)
    damping: float = param(1e-6, "damped least squares λ of J# [m]", low=0.0)
    kd_null: float = param(5.0, "joint damping in the null space of J (redundant arms) [1/s]", low=0.0)


class _TaskFrame(_Interaction):
    def _setup_frame(self) -> None:
        g = self.gains
        if len(g.contact_rpy) != 3:
            raise ValueError(f"{self.name}: gains.contact_rpy needs 3 values, got {len(g.contact_rpy)}")
        self.R_c = rpy_matrix(g.contact_rpy)
        self.S_f, self.S_v = selection_matrices(self.R_c, g.force_axes, self.rows)
        self.Sf_pinv = weighted_pinv(self.S_f)
        self.Sv_pinv = weighted_pinv(self.S_v)
        self.k = self.S_f.shape[1]
        self.lambda_d = per_joint(g.force, self.k, f"{self.name}: gains.force (per force axis)")
        self.lam = np.zeros(self.k)  # last λ [N]
        self.nu = np.zeros(self.S_v.shape[1])  # last ν [m/s]


@register("hybrid_force_velocity")
class HybridForceVelocity(_TaskFrame):
    """Hybrid force/velocity control on a compliant surface (002 §18.2; 003 Problems 9.9-9.10), see module doc.

    ν_d = S_v# ṙ_d + ν_g and ν̇_d = S_v# r̈_d + ν̇_g come from the Cartesian reference (ref.x is
    unused) plus the task's own profile ν_g of ``velocity`` (cosine ramp over ``ramp_s``); λ_d =
    ``force`` is constant. With k_Pν = 16, k_Iν = 100 the velocity error obeys
    ë + 16 ė + 100 e = 0 (ω_n = 10 rad/s, ζ = 0.8, 003 P9.10); with k_Dλ = 16, k_Pλ = 100 the
    force error obeys the same equation on the exact model with the exact k_e.

    Attributes:
        lam: λ of the last step [N]. nu: ν of the last step [m/s]. sigma: ∫(ν_d - ν) [m].
    """

    Gains = HybridGains

    def __init__(self, model: RobotModel, gains: HybridGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup()
        self._setup_frame()
        self.sigma = np.zeros(self.S_v.shape[1])
        mv = self.S_v.shape[1]
        self.nu_task = per_joint(self.gains.velocity, mv, f"{self.name}: gains.velocity (per motion axis)") if mv \
            else np.zeros(0)
        self._t0: float | None = None

    def task_velocity(self, t: float) -> tuple[Vec, Vec]:
        """(ν_d, ν̇_d) of gains.velocity: a cosine ramp over ramp_s from the first step, then constant."""
        if self._t0 is None:
            self._t0 = t
        tau, T = t - self._t0, self.gains.ramp_s
        if T <= 0.0 or tau >= T:
            return self.nu_task, 0.0 * self.nu_task
        s = 0.5 * (1.0 - np.cos(np.pi * tau / T))
        sd = 0.5 * np.pi / T * np.sin(np.pi * tau / T)
        return s * self.nu_task, sd * self.nu_task

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        g = self.gains
        dt = self.dt(t)
        _r, rd, J = self.kinematics(q, qd)
        F = self.measured_force(q, ref)
        xd, xdd = ref.xd[self.rows], ref.xdd[self.rows]
        nu_g, nud_g = self.task_velocity(t)
        nu_d = self.Sv_pinv @ xd + nu_g
        self.nu[:] = self.Sv_pinv @ rd
        self.sigma += dt * (nu_d - self.nu)
        self.lam[:] = self.Sf_pinv @ (-F)
        lam_dot = g.stiffness * (self.Sf_pinv @ rd)
        alpha_nu = self.Sv_pinv @ xdd + nud_g + g.kp_v * (nu_d - self.nu) + g.ki_v * self.sigma
        f_lam = -g.kd_f * lam_dot + g.kp_f * (self.lambda_d - self.lam)
        a = self.S_v @ alpha_nu + self.S_f @ (f_lam / g.stiffness)
        return self.linearize(q, qd, J, a, F)

    def reset(self) -> None:
        super().reset()
        self.sigma.fill(0.0)
        self._t0 = None

    def status(self) -> dict[str, float]:
        return {"lambda": float(self.lam[0]) if self.k else 0.0, "saturated_steps": float(self.n_saturated)}


@dataclass(frozen=True)
class ForceImpedanceGains:
    """Force control via an impedance model (002 §18.3) and motion control on the other axes."""

    contact_rpy: tuple[float, ...] = param((0.0, 0.0, 0.0), "task frame R_c in the world (roll, pitch, yaw) [rad]")
    force_axes: str = param("z", "task-frame axes with force control (the others: position control)")
    force: tuple[float, ...] = param((0.0,), "desired force f_d on the environment (= -F_r) per force axis [N]")
    mass: float = param(5.0, "impedance mass m_m [kg]", low=1e-9)
    kd_f: float = param(200.0, "impedance damping d_m [N s/m]", low=1e-9)
    kp: tuple[float, ...] = param((2500.0,), "motion K_P per motion axis [1/s^2]", low=0.0)
    kd: tuple[float, ...] = param((100.0,), "motion K_D per motion axis [1/s]", low=0.0)
    axes: str = _field_axes()
    sensor_frame: str = param("", _SENSOR)
    damping: float = param(1e-6, "damped least squares λ of J# [m]", low=0.0)
    kd_null: float = param(5.0, "joint damping in the null space of J (redundant arms) [1/s]", low=0.0)


@register("force_impedance")
class ForceImpedance(_TaskFrame):
    """a_λ = (1/m_m) [(f_d - λ) - d_m S_fᵀ ṙ] (002 eq. (159)); a_ν = S_vᵀ (r̈_d + K_D (ṙ_d - ṙ) + K_P (r_d - r)).

    On an elastic surface of stiffness k the force axis obeys m_m x̃̈ + d_m x̃̇ + k x̃ = f_d
    (002 eq. (158), the environment spring in place of k_s), so λ -> f_d at rest.
    """

    Gains = ForceImpedanceGains

    def __init__(self, model: RobotModel, gains: ForceImpedanceGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup()
        self._setup_frame()
        mv = self.S_v.shape[1]
        self.kpv = per_joint(self.gains.kp, mv, f"{self.name}: gains.kp (per motion axis)") if mv else np.zeros(0)
        self.kdv = per_joint(self.gains.kd, mv, f"{self.name}: gains.kd (per motion axis)") if mv else np.zeros(0)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        g = self.gains
        r, rd, J = self.kinematics(q, qd)
        x, xd, xdd = self.desired(ref)
        F = self.measured_force(q, ref)
        self.lam[:] = self.Sf_pinv @ (-F)
        a_f = (self.lambda_d - self.lam - g.kd_f * (self.Sf_pinv @ rd)) / g.mass
        a_v = self.Sv_pinv @ xdd + self.kdv * (self.Sv_pinv @ (xd - rd)) + self.kpv * (self.Sv_pinv @ (x - r))
        a = self.S_f @ a_f + self.S_v @ a_v
        return self.linearize(q, qd, J, a, F)
