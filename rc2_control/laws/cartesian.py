"""Cartesian (end-effector position) control: J^T PD + gravity and Cartesian feedback linearisation.

The task is the end-effector position p = f(q) of the believed model's ``ee_frame`` in world
axes, restricted to the rows ``axes`` (``""`` = every axis the arm can move: for the planar arms
x and z, the course's planar (x, y)). ``ref.x``, ``ref.xd``, ``ref.xdd`` give the desired
position, velocity and acceleration (3-vectors, world frame; unused rows ignored).

References:
    002 section 15, eqs. (118)-(124), Th. 5 and Th. 6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rc2_control.laws.base import Law, Reference, Vec, per_joint, register
from rc2_control.model import RobotModel
from rc2_core.params import param

AXES = {"x": 0, "y": 1, "z": 2}


def task_rows(model: RobotModel, axes: str) -> list[int]:
    """Rows of the linear Jacobian in the task: named (``"xz"``) or, if ``""``, every row that is not
    identically zero (checked at a few configurations)."""
    if axes:
        bad = [a for a in axes if a not in AXES]
        if bad or len(set(axes)) != len(axes):
            raise ValueError(f"axes must be distinct letters among x, y, z; got {axes!r}")
        return [AXES[a] for a in axes]
    rng = np.random.default_rng(1)
    norm = np.zeros(3)
    for _ in range(3):
        q = rng.uniform(-1.0, 1.0, model.nv)
        norm += np.linalg.norm(model.jacobian(q)[:3], axis=1)
    return [i for i in range(3) if norm[i] > 1e-9]


@dataclass(frozen=True)
class CartesianPdGains:
    """Gains of the Cartesian PD laws (task gains per task axis)."""

    kp: tuple[float, ...] = param((500.0,), "Cartesian Kp per task axis [N/m]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "damping: joint Kd [N m s/rad] in (118), Cartesian Kd [N s/m] in (119)",
                                  low=0.0)
    axes: str = param("", "task axes among x, y, z ('' = every axis the arm can move)")


class _Cartesian(Law):
    cartesian = True

    def _setup_task(self, axes: str, kp: tuple[float, ...], kd_task: tuple[float, ...] | None) -> None:
        self.rows = task_rows(self.model, axes)
        m = len(self.rows)
        self.kx = per_joint(kp, m, f"{self.name}: gains.kp (per task axis)")
        self.kdx = per_joint(kd_task, m, f"{self.name}: gains.kd (per task axis)") if kd_task is not None else None
        self.p = np.zeros(3)

    def task_error(self, q: Vec, ref: Reference) -> tuple[Vec, Vec]:
        """(e_p = p_d - p on the task rows, J on the task rows (m, n))."""
        if ref.x is None:
            raise ValueError(f"law {self.name} needs a Cartesian reference (ref.x)")
        self.p[:] = self.model.fk(q)[:3, 3]
        J = self.model.jacobian(q)[self.rows, :]
        return (ref.x - self.p)[self.rows], J


@register("cartesian_pd")
class CartesianPd(_Cartesian):
    """u = Jᵀ(q) Kp (p_d - p) - Kd qd + ĝ(q), 002 eq. (118) (Th. 5)."""

    Gains = CartesianPdGains

    def __init__(self, model: RobotModel, gains: CartesianPdGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup_task(self.gains.axes, self.gains.kp, None)
        self.kd = self.gain(self.gains.kd, "kd")

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        ep, J = self.task_error(q, ref)
        self.feedforward[:] = self.model.gravity(q)
        u = J.T @ (self.kx * ep)
        u -= self.kd * qd
        u += self.feedforward
        return u


@register("cartesian_pd_variant")
class CartesianPdVariant(_Cartesian):
    """u = Jᵀ(q) [Kp (p_d - p) + Kd (ṗ_d - ṗ)] + ĝ(q), 002 eq. (119) (ṗ_d = 0 for a set-point)."""

    Gains = CartesianPdGains

    def __init__(self, model: RobotModel, gains: CartesianPdGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup_task(self.gains.axes, self.gains.kp, self.gains.kd)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        ep, J = self.task_error(q, ref)
        assert self.kdx is not None
        self.feedforward[:] = self.model.gravity(q)
        u = J.T @ (self.kx * ep + self.kdx * (ref.xd[self.rows] - J @ qd))
        u += self.feedforward
        return u


@dataclass(frozen=True)
class CartesianFlGains:
    """Gains of Cartesian feedback linearisation."""

    kp: tuple[float, ...] = param((100.0,), "Cartesian Kp per task axis [1/s^2]", low=0.0)
    kd: tuple[float, ...] = param((20.0,), "Cartesian Kd per task axis [1/s]", low=0.0)
    axes: str = param("", "task axes among x, y, z ('' = every axis the arm can move)")
    damping: float = param(1e-6, "damped least squares λ for J⁻¹ near singularities [m]", low=0.0)
    kd_null: float = param(5.0, "joint damping in the null space of J (redundant arms) [1/s]", low=0.0)


@register("cartesian_fl")
class CartesianFl(_Cartesian):
    """Cartesian feedback linearisation, 002 eqs. (120)-(124):

        a = p̈_d + Kd (ṗ_d - ṗ) + Kp (p_d - p)                                 (123)
        u = M̂ J⁻¹ (a - J̇ qd) + n̂(q, qd)                                       (120)

    so that p̈ = a on the exact model (121) while det J != 0 (Th. 6). J⁻¹ is a damped
    pseudo-inverse Jᵀ (J Jᵀ + λ² I)⁻¹; for redundant arms the null-space motion is damped.
    """

    Gains = CartesianFlGains

    def __init__(self, model: RobotModel, gains: CartesianFlGains | None = None) -> None:
        super().__init__(model, gains)
        self._setup_task(self.gains.axes, self.gains.kp, self.gains.kd)
        self._eye_m = np.eye(len(self.rows))
        self._eye_n = np.eye(self.n)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        ep, J = self.task_error(q, ref)
        assert self.kdx is not None
        rows = self.rows
        a = ref.xdd[rows] + self.kdx * (ref.xd[rows] - J @ qd) + self.kx * ep
        jdqd = self.model.jacobian_dot_qd(q, qd)[:3][rows]
        lam2 = self.gains.damping ** 2
        J_pinv = J.T @ np.linalg.solve(J @ J.T + lam2 * self._eye_m, self._eye_m)
        qdd = J_pinv @ (a - jdqd)
        if J.shape[0] < self.n:
            qdd -= (self._eye_n - J_pinv @ J) @ (self.gains.kd_null * qd)
        u = self.model.inverse_dynamics(q, qd, qdd)
        u += self.fv * qd
        self.feedforward[:] = u
        return u
