"""Motor inertias, gear ratios and elastic joints, and the course's regulator for elastic joints (pure numpy).

Motors (002 §5.8.2, eq. (49)): a rotor of inertia I_m behind a gear of ratio n_r adds n_r² I_m to the
joint-side inertia, (M(q) + B_m) q̈ + c + g + F_v q̇ = τ, B_m = diag(n_r² I_m) (the rotor's gyroscopic
coupling with the link it rides on is neglected: the usual assumption for high gear ratios).

Elastic joints (002 §5.8.3: "to introduce elasticity we add a term K q"): a torsional spring of
stiffness K between the motor (position θ, joint side) and the link (q), the reduced model

    M(q) q̈ + c(q, q̇) + g(q) + K (q − θ) = 0,
    B_m θ̈ + F_m θ̇ + K (θ − q) = τ,

of 2n states; as K → ∞ (θ → q) it tends to the rigid model (49). :class:`ElasticJointRobot` evaluates and
integrates it (semi-implicit Euler, as the simulator; Pinocchio's M and n = c + g for the links).

Regulation (the controller the course allows for this case, PD on the motor side with gravity
compensation): with the motor reference

    θ_d = q_d + K⁻¹ g(q_d)     (the motor position that holds the link at q_d against gravity),
    τ = K_P (θ_d − θ) − K_D θ̇ + g(q_d),

only motor-side measurements are fed back. The closed loop has the unique equilibrium (q_d, θ_d) and
it is globally asymptotically stable when the stiffness and K_P dominate the gravity gradient,

    λ_min([[K, −K], [−K, K + K_P]]) > α,   α >= max ‖∂g/∂q‖

(the Lyapunov argument of PD + constant gravity compensation applied to the 2n coordinates (q, θ);
:func:`regulation_margin`; α of 002 §5.6.2 is ``RobotModel.gravity_gradient_bound``). The link is not
damped directly: it oscillates against the spring at about ω = sqrt(K (M + B_m)/(M B_m)) (per joint,
linearised), which the rigid model does not show.

References:
    002 §5.8.2-5.8.3 (eq. (49), motor inertia and elasticity); 002 eq. (93) (PD + gravity compensation);
    002 §5.6.2 (gravity gradient bound).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rc2_control.model import RobotModel

Vec = NDArray[np.float64]


def reflected_motor_inertia(rotor_inertia: Sequence[float] | Vec, gear_ratio: Sequence[float] | Vec) -> Vec:
    """B_m = n_r² I_m per joint (002 eq. (49), the rotor inertia seen on the joint side) [kg m²]."""
    i_m = np.asarray(rotor_inertia, dtype=float)
    n_r = np.asarray(gear_ratio, dtype=float)
    if np.any(i_m < 0) or np.any(n_r <= 0):
        raise ValueError(f"rotor inertia must be >= 0 and gear ratio > 0, got {i_m.tolist()}, {n_r.tolist()}")
    return np.asarray(n_r**2 * i_m, dtype=float)


def _per_joint(v: Sequence[float] | Vec | float, n: int, what: str) -> Vec:
    arr = np.atleast_1d(np.asarray(v, dtype=float)).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,) or not np.isfinite(arr).all():
        raise ValueError(f"{what}: expected 1 or {n} finite values, got {arr.tolist()}")
    return arr


@dataclass
class ElasticJointRobot:
    """A rigid-link arm with elastic joints and motor inertias (see module docstring).

    Args:
        model: the links' rigid model (Pinocchio).
        stiffness: K per joint [N m/rad] (> 0).
        motor_inertia: B_m per joint, joint side [kg m²] (> 0; :func:`reflected_motor_inertia`).
        motor_damping: F_m per joint [N m s/rad] (>= 0).

    Raises:
        ValueError: a parameter of the wrong size or sign.
    """

    model: RobotModel
    stiffness: Sequence[float] | Vec
    motor_inertia: Sequence[float] | Vec
    motor_damping: Sequence[float] | Vec = (0.0,)

    def __post_init__(self) -> None:
        n = self.n = int(self.model.nv)
        self.K = _per_joint(self.stiffness, n, "stiffness")
        self.B = _per_joint(self.motor_inertia, n, "motor_inertia")
        self.Fm = _per_joint(self.motor_damping, n, "motor_damping")
        if np.any(self.K <= 0) or np.any(self.B <= 0) or np.any(self.Fm < 0):
            raise ValueError("stiffness and motor_inertia must be > 0, motor_damping >= 0")

    def rigid_inertia(self, q: Vec) -> Vec:
        """M(q) + B_m, the inertia of the rigid model with motors (002 eq. (49))."""
        return np.asarray(self.model.inertia(q) + np.diag(self.B), dtype=float)

    def accelerations(self, q: Vec, qd: Vec, theta: Vec, thetad: Vec, tau: Vec) -> tuple[Vec, Vec]:
        """(q̈, θ̈) of the reduced elastic-joint model for the motor torque ``tau``."""
        spring = self.K * (theta - q)
        qdd = np.linalg.solve(self.model.inertia(q), spring - self.model.nle(q, qd))
        thetadd = (tau - spring - self.Fm * thetad) / self.B
        return np.asarray(qdd, dtype=float), np.asarray(thetadd, dtype=float)

    def equilibrium_motor_position(self, q: Vec) -> Vec:
        """θ holding the link at rest at q: K (θ − q) = g(q)."""
        return np.asarray(q + self.model.gravity(q) / self.K, dtype=float)

    def step(self, state: tuple[Vec, Vec, Vec, Vec], tau: Vec, dt: float) -> tuple[Vec, Vec, Vec, Vec]:
        """One semi-implicit Euler step of (q, q̇, θ, θ̇) (velocities first, as the simulator)."""
        q, qd, th, thd = state
        qdd, thdd = self.accelerations(q, qd, th, thd, tau)
        qd = qd + dt * qdd
        thd = thd + dt * thdd
        return q + dt * qd, qd, th + dt * thd, thd

    def oscillation_frequency(self, q: Vec) -> Vec:
        """Per joint, the linearised link-against-motor frequency sqrt(K (M_ii + B)/(M_ii B)) [rad/s]."""
        m = np.diag(self.model.inertia(q))
        return np.asarray(np.sqrt(self.K * (m + self.B) / (m * self.B)), dtype=float)


def regulation_margin(stiffness: Vec, kp: Vec, alpha: float) -> float:
    """λ_min([[K, −K], [−K, K + K_P]]) − α: > 0 is the sufficient condition of the module docstring."""
    K, Kp = np.diag(stiffness), np.diag(kp)
    P = np.block([[K, -K], [-K, K + Kp]])
    return float(np.linalg.eigvalsh(P).min() - alpha)


@dataclass
class ElasticPdGravity:
    """τ = K_P (θ_d − θ) − K_D θ̇ + g(q_d), θ_d = q_d + K⁻¹ g(q_d): motor-side PD + gravity compensation.

    Args:
        robot: the elastic model the controller believes (stiffness and gravity).
        kp, kd: motor-side gains per joint.
        q_d: the link set-point.
    """

    robot: ElasticJointRobot
    kp: Sequence[float] | Vec
    kd: Sequence[float] | Vec
    q_d: Sequence[float] | Vec

    def __post_init__(self) -> None:
        n = self.robot.n
        self.Kp = _per_joint(self.kp, n, "kp")
        self.Kd = _per_joint(self.kd, n, "kd")
        self.qd_ = _per_joint(self.q_d, n, "q_d")
        self.g_d = np.asarray(self.robot.model.gravity(self.qd_), dtype=float)
        self.theta_d = self.qd_ + self.g_d / self.robot.K
        self.margin = regulation_margin(self.robot.K, self.Kp, self.robot.model.gravity_gradient_bound())

    def torque(self, theta: Vec, thetad: Vec) -> Vec:
        """The motor torque from the motor-side measurements only."""
        return np.asarray(self.Kp * (self.theta_d - theta) - self.Kd * thetad + self.g_d, dtype=float)
