"""6-D Cartesian laws with a full pose reference: J-transpose PD and feedback linearisation.

The task is the pose of the believed model's ``ee_frame``: position p and orientation R_e, world
frame. The reference is ``ref.x`` (p_d), ``ref.xd``, ``ref.xdd`` and ``ref.rot`` (R_d, 3x3),
``ref.w`` (ω_d), ``ref.wd`` (ω̇_d). Without ``ref.rot`` the orientation of the first state is held;
without ``ref.x`` its position too (a law started with no reference holds the pose it starts in).

Orientation error e_O (:mod:`rc2_control.orientation`): ``axis_angle`` (r sin ϑ, 003 (3.85)) or
``quaternion`` (Δε, 003 (3.91)); both vanish only at R_e = R_d within ϑ < π.

Laws:
    pose_pd: u = Jᵀ(q) [K_P e_P; K_O e_O] − K_D q̇ + ĝ(q): 002 eq. (118) with the 6-D error; with
        V = ½ q̇ᵀ M q̇ + ½ e_Pᵀ K_P e_P + K_O-weighted orientation potential the arm settles at the pose
        (Th. 5 argument; for the quaternion the potential is 2 k_O (1 − η) with uniform k_O).
    pose_clik: 6-D CLIK as a velocity law (kinematic robots), with null-space posture / joint-range
        objectives or SNS under joint velocity bounds (003 §3.7; 002 §2.4, §2.6).
    pose_fl: resolved acceleration / Cartesian feedback linearisation, 002 eqs. (120)-(124) in 6-D:
        a = [p̈_d + K_D,P (ṗ_d − ṗ) + K_P e_P;  ω̇_d + K_D,O (ω_d − ω) + K_O e_O]
        u = M̂ J^# (a − J̇ q̇) + n̂(q, q̇) − M̂ (I − J^# J) k_null q̇
        (003 ch. 8, Cartesian inverse dynamics with quaternion / angle-axis orientation error).

Gains are given per task axis (x, y, z, rx, ry, rz), one value for all or six; default gains from the
believed model: :func:`rc2_control.gains.derive_gains`.

References:
    002 section 15, eqs. (118)-(124); 003 §3.7.3 (orientation errors), ch. 8 (operational space
    inverse dynamics control).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rc2_control import orientation as ori
from rc2_control import redundancy as rd
from rc2_control.laws.base import Law, Reference, Vec, per_joint, register
from rc2_control.model import RobotModel
from rc2_core.params import param

ORIENTATION_ERRORS = ("axis_angle", "quaternion")


@dataclass(frozen=True)
class PosePdGains:
    """Gains of the 6-D J-transpose PD law."""

    kp: tuple[float, ...] = param((500.0, 500.0, 500.0, 50.0, 50.0, 50.0),
                                  "task stiffness per axis x, y, z [N/m], rx, ry, rz [N m/rad]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "joint damping Kd per joint [N m s/rad]", low=0.0)
    orientation_error: str = param("quaternion", "orientation error: axis_angle | quaternion",
                                   choices=ORIENTATION_ERRORS)


@dataclass(frozen=True)
class PoseFlGains:
    """Gains of 6-D Cartesian feedback linearisation."""

    kp: tuple[float, ...] = param((100.0,), "task Kp per axis x, y, z, rx, ry, rz [1/s^2]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "task Kd per axis [1/s]", low=0.0)
    damping: float = param(1e-4, "damped least squares λ of J^# near singularities [m]", low=0.0)
    kd_null: float = param(5.0, "joint damping in the null space of J (redundant arms) [1/s]", low=0.0)
    orientation_error: str = param("quaternion", "orientation error: axis_angle | quaternion",
                                   choices=ORIENTATION_ERRORS)


class _PoseLaw(Law):
    cartesian = True

    def _setup(self, kp: tuple[float, ...], kd_task: tuple[float, ...] | None) -> None:
        self.kx = per_joint(kp, 6, f"{self.name}: gains.kp (per task axis x, y, z, rx, ry, rz)")
        self.kdx = per_joint(kd_task, 6, f"{self.name}: gains.kd (per task axis)") if kd_task is not None else None
        self._R_hold: Vec | None = None
        self._p_hold: Vec | None = None
        self.error = np.zeros(6)  # last [e_P; e_O]

    def reset(self) -> None:
        super().reset()
        self._R_hold = None
        self._p_hold = None

    def pose_error(self, q: Vec, ref: Reference) -> tuple[Vec, Vec, Vec]:
        """([e_P; e_O] (6,), J (6, n), current pose T (4, 4)); holds the first pose when unset."""
        T = self.model.fk(q)
        if self._R_hold is None:
            self._R_hold = T[:3, :3].copy()
            self._p_hold = T[:3, 3].copy()
        R_d = self._R_hold if ref.rot is None else ref.rot
        p_d = self._p_hold if ref.x is None else ref.x
        assert p_d is not None
        self.error[:3] = p_d - T[:3, 3]
        self.error[3:] = ori.orientation_error(R_d, T[:3, :3], self.gains.orientation_error)
        return self.error, self.model.jacobian(q), T

    def status(self) -> dict[str, float]:
        return {"position_error": float(np.linalg.norm(self.error[:3])),
                "orientation_error": float(np.linalg.norm(self.error[3:]))}


@register("pose_pd")
class PosePd(_PoseLaw):
    """u = Jᵀ [K_P e_P; K_O e_O] − K_D q̇ + ĝ(q) (002 eq. (118) with a 6-D pose error)."""

    Gains = PosePdGains

    def __init__(self, model: RobotModel, gains: PosePdGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup(self.gains.kp, None)
        self.kd = self.gain(self.gains.kd, "kd")

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        e, J, _T = self.pose_error(q, ref)
        self.feedforward[:] = self.model.gravity(q)
        u = J.T @ (self.kx * e)
        u -= self.kd * qd
        u += self.feedforward
        return u


@register("pose_fl")
class PoseFl(_PoseLaw):
    """6-D Cartesian feedback linearisation (resolved acceleration), see the module docstring."""

    Gains = PoseFlGains

    def __init__(self, model: RobotModel, gains: PoseFlGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup(self.gains.kp, self.gains.kd)
        self._eye6 = np.eye(6)
        self._eye_n = np.eye(self.n)
        self._v_d = np.zeros(6)
        self._a_d = np.zeros(6)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        e, J, _T = self.pose_error(q, ref)
        assert self.kdx is not None
        self._v_d[:3], self._v_d[3:] = ref.xd, ref.w
        self._a_d[:3], self._a_d[3:] = ref.xdd, ref.wd
        if ref.x is None:
            self._v_d[:3] = 0.0
            self._a_d[:3] = 0.0
        if ref.rot is None:
            self._v_d[3:] = 0.0
            self._a_d[3:] = 0.0
        a = self._a_d + self.kdx * (self._v_d - J @ qd) + self.kx * e
        a -= self.model.jacobian_dot_qd(q, qd)
        lam2 = self.gains.damping ** 2
        J_pinv = J.T @ np.linalg.solve(J @ J.T + lam2 * self._eye6, self._eye6)
        qdd = J_pinv @ a
        if self.n > 6:
            qdd -= (self._eye_n - J_pinv @ J) @ (self.gains.kd_null * qd)
        u = self.model.inverse_dynamics(q, qd, qdd)
        u += self.fv * qd
        self.feedforward[:] = u
        return u


# --- kinematic (velocity-output) 6-D CLIK with redundancy resolution ---------------------------------------


@dataclass(frozen=True)
class PoseClikGains:
    """Gains of the 6-D kinematic pose law (velocity commands)."""

    kp: tuple[float, ...] = param((20.0,), "CLIK gain per task axis x, y, z, rx, ry, rz [1/s]", low=0.0)
    orientation_error: str = param("quaternion", "orientation error: axis_angle | quaternion",
                                   choices=ORIENTATION_ERRORS)
    null_space: str = param("none", "redundancy: none | posture (towards gains.posture) | joint_range "
                            "(towards mid-range, 002 §2.4.1)", choices=("none", "posture", "joint_range"))
    null_gain: float = param(2.0, "gain of the null-space objective [1/s]", low=0.0)
    posture: tuple[float, ...] = param((), "posture of the null-space objective [rad] (() = the first state)")
    resolution: str = param("pinv", "pinv: J^# v + (I − J^# J) q̇_0 | sns: SNS under gains.velocity_limit and "
                            "the joint range (002 §2.6; no null-space objective)", choices=("pinv", "sns"))
    velocity_limit: tuple[float, ...] = param((1.0,), "sns: joint velocity bound per joint [rad/s]", low=1e-9)


@register("pose_clik")
class PoseClik(_PoseLaw):
    """6-D CLIK as a velocity law: q̇ = J^# v_task + (I − J^# J) q̇_0, or SNS under joint velocity bounds.

    v_task = [ṗ_d + K_P e_P; ω_d + K_O e_O] (quaternion, 003 (3.96)) or [...; L⁻¹(Lᵀ ω_d + K_O e_O)]
    (axis-angle, 003 (3.88)-(3.89)); q̇_0 = −k (q − q_posture) or −k ∇H_range (002 §2.4, eqs. (12)-(15));
    ``resolution: sns`` solves J q̇ = s v_task within the joint velocity bounds (which also keep the
    joints in their range over one step), saturating joints in the null space (002 §2.6, eq. (20)).
    """

    Gains = PoseClikGains
    command_mode = "velocity"

    def __init__(self, model: RobotModel, gains: PoseClikGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup(self.gains.kp, None)
        g: PoseClikGains = self.gains
        self.posture = None if not g.posture else np.asarray(per_joint(g.posture, self.n, "gains.posture"))
        self.vmax = per_joint(g.velocity_limit, self.n, f"{self.name}: gains.velocity_limit")
        self._t_prev: float | None = None
        self.scale = 1.0

    def reset(self) -> None:
        super().reset()
        self._t_prev = None
        self.scale = 1.0

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        dt = 1e-3 if self._t_prev is None or t <= self._t_prev else t - self._t_prev
        self._t_prev = t
        e, J, T = self.pose_error(q, ref)
        g: PoseClikGains = self.gains
        v = np.zeros(6)
        if ref.x is not None:
            v[:3] = ref.xd
        if ref.rot is not None:
            v[3:] = ref.w
        v += self.kx * e
        if g.orientation_error == "axis_angle":
            R_d = self._R_hold if ref.rot is None else ref.rot
            assert R_d is not None  # set by pose_error
            L = ori.axis_angle_L(R_d, T[:3, :3])
            v[3:] = np.linalg.solve(L, L.T @ (ref.w if ref.rot is not None else np.zeros(3)) + self.kx[3:] * e[3:])
        if g.resolution == "sns":
            lo, hi = rd.velocity_bounds(q, self.model.lower_limit, self.model.upper_limit, self.vmax, dt)
            res = rd.sns_velocity(J, v, lo, hi)
            self.scale = res.scale
            return res.command
        Jp = np.linalg.pinv(J)
        u = Jp @ v
        if g.null_space != "none":
            if g.null_space == "posture":
                if self.posture is None:
                    self.posture = q.copy()
                qd0 = -g.null_gain * (q - self.posture)
            else:
                _H, grad = rd.joint_range_objective(q, self.model.lower_limit, self.model.upper_limit)
                qd0 = -g.null_gain * grad
            u += qd0 - Jp @ (J @ qd0)
        return np.asarray(u, dtype=float)

    def status(self) -> dict[str, float]:
        out = super().status()
        out["task_scale"] = self.scale
        return out
