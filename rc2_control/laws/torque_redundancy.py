"""Cartesian tracking of a redundant arm by the torque-optimal solutions of 002 §3.

The task is the end-effector position (rows ``axes`` of the linear Jacobian, as the Cartesian laws of
:mod:`rc2_control.laws.cartesian`). The commanded task acceleration is

    ẍ_c = ẍ_d + K_d (ẋ_d − ẋ) + K_p (x_d − x) − J̇ q̇,

and the torque is the one that realises J q̈ = ẍ_c with the smallest torque norm (002 §3):

* ``torque_min_norm``: min ‖τ‖² (plain norm; the self-motion is left undamped and torque builds up on
  long trajectories);
* ``torque_min_norm_minv2``: min ‖τ‖²_{M⁻²};
* ``torque_min_norm_minv``: min ‖τ‖²_{M⁻¹};
* ``torque_lq``: the acceleration-level linear-quadratic form min ½ (q̈ − q̈₀)ᵀ M (q̈ − q̈₀) with
  q̈₀ = −K_null q̇ (null-space damping, 002 §3.1 and eqs. (22)-(25)).

References:
    002 §3 (eq. (21), the three torque norms), §3.1 and eqs. (22)-(25).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rc2_control.laws.base import Law, Reference, Vec, per_joint, register
from rc2_control.laws.cartesian import task_rows
from rc2_control.model import RobotModel
from rc2_control.torque_redundancy import acceleration_lq, torque_optimal
from rc2_core.params import param


@dataclass(frozen=True)
class TorqueRedundancyGains:
    """Task-space PD gains of the torque-level redundancy laws."""

    kp: tuple[float, ...] = param((100.0,), "Cartesian Kp per task axis [1/s^2]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "Cartesian Kd per task axis [1/s]", low=0.0)
    axes: str = param("", "task axes among x, y, z ('' = every axis the arm can move)")
    kd_null: float = param(5.0, "null-space damping K_null of torque_lq (q̈₀ = −K_null q̇) [1/s]", low=0.0)


class _TorqueRedundancy(Law):
    Gains = TorqueRedundancyGains
    cartesian = True
    needs_trajectory = True
    norm: ClassVar[str] = "I"

    def __init__(self, model: RobotModel, gains: TorqueRedundancyGains | None = None) -> None:
        super().__init__(model, gains)
        self.rows = task_rows(model, self.gains.axes)
        m = len(self.rows)
        self.kx = per_joint(self.gains.kp, m, f"{self.name}: gains.kp (per task axis)")
        self.kdx = per_joint(self.gains.kd, m, f"{self.name}: gains.kd (per task axis)")
        #: last commanded task acceleration ẍ_c (m,) and last task position error (m,)
        self.x_ddot_cmd = np.zeros(m)
        self.task_error = np.zeros(m)

    def task_acceleration(self, q: Vec, qd: Vec, ref: Reference) -> tuple[Vec, Vec]:
        """(J on the task rows (m, n), ẍ_c − J̇ q̇ (m,))."""
        if ref.x is None:
            raise ValueError(f"law {self.name} needs a Cartesian reference (ref.x)")
        p = self.model.fk(q)[:3, 3]
        J = self.model.jacobian(q)[:3][self.rows, :]
        Jdqd = self.model.jacobian_dot_qd(q, qd)[:3][self.rows]
        e = (ref.x - p)[self.rows]
        self.task_error[:] = e
        xdd = ref.xdd[self.rows] + self.kdx * (ref.xd[self.rows] - J @ qd) + self.kx * e
        self.x_ddot_cmd[:] = xdd
        return J, xdd - Jdqd

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        J, x_ddot = self.task_acceleration(q, qd, ref)
        M = self.model.inertia(q)
        n_vec = self.model.nle(q, qd) + self.fv * qd
        u = self.solve(J, M, n_vec, x_ddot, qd)
        self.feedforward[:] = u
        return u

    def solve(self, J: Vec, M: Vec, n_vec: Vec, x_ddot: Vec, qd: Vec) -> Vec:
        return torque_optimal(J, M, n_vec, x_ddot, self.norm)

    def status(self) -> dict[str, float]:
        return {"task_error_norm": float(np.linalg.norm(self.task_error))}


@register("torque_min_norm")
class TorqueMinNorm(_TorqueRedundancy):
    """min ½ ‖τ‖² subject to J q̈ = ẍ_c: τ = (J M⁻¹)^# (ẍ_c − J̇ q̇ + J M⁻¹ n), 002 §3."""

    norm = "I"


@register("torque_min_norm_minv2")
class TorqueMinNormMinv2(_TorqueRedundancy):
    """min ½ ‖τ‖²_{M⁻²} subject to J q̈ = ẍ_c: τ = M J^# (ẍ_c − J̇ q̇ + J M⁻¹ n), 002 §3."""

    norm = "Minv2"


@register("torque_min_norm_minv")
class TorqueMinNormMinv(_TorqueRedundancy):
    """min ½ ‖τ‖²_{M⁻¹} subject to J q̈ = ẍ_c: τ = Jᵀ (J M⁻¹ Jᵀ)⁻¹ (ẍ_c − J̇ q̇ + J M⁻¹ n), 002 §3."""

    norm = "Minv"


@register("torque_lq")
class TorqueLq(_TorqueRedundancy):
    """min ½ (q̈ − q̈₀)ᵀ M (q̈ − q̈₀), J q̈ = ẍ_c, q̈₀ = −K_null q̇; τ = M q̈ + n (002 §3.1, eqs. (22)-(25))."""

    def solve(self, J: Vec, M: Vec, n_vec: Vec, x_ddot: Vec, qd: Vec) -> Vec:
        return acceleration_lq(J, M, n_vec, x_ddot, -self.gains.kd_null * qd, M)
