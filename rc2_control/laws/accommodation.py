"""Fault accommodation: the controller reconfigures after an isolated actuator fault (002 §20).

Once a fault of actuator f has been detected and isolated (002 §20.3: the momentum residual r_f leaves
its threshold while the others stay near zero), accommodation changes the control law so that the task
goes on without that actuator (002 §20: "the control law is modified to take into account the fault").

``kinematic_fault_tolerant`` (velocity-commanded arms): a total fault of a velocity-commanded joint
leaves it *locked* (it no longer follows its command, 002 eq. (174) with u_f = u). The law is
``kinematic_cartesian``'s q̇ = J^#(ẋ_d + K (x_d − x)), with the faulty joint's column removed from
the Jacobian after the isolation time,

    q̇_r = J_r^# (ẋ_d + K (x_d − x)),   q̇_f = 0,     J_r = J with column f set to zero,

so that the command asks only what the healthy joints can deliver: a redundant arm (planar_3r, a 2-D
task) keeps its task exactly as long as J_r has full row rank; without the reconfiguration the share of
the task given to the locked joint is lost and only the error feedback makes up for it (a lag error
∝ ‖J_f q̇_f‖ / K). ``accommodate(f)`` reconfigures at run time (an isolation signal); ``gains.faulty_joint``
with ``gains.isolation_time_s`` scripts it.

``torque_fault_tolerant`` (torque-commanded arms): a total fault of a torque actuator leaves the joint
*floating* (u_f = u, no torque, the joint moves as the dynamics make it). Before the isolation the law is
``torque_lq``; after it, the task constraint J q̈ = ẍ_c, i.e. A τ = b with A = J M⁻¹, b = ẍ_c − J̇ q̇ + J M⁻¹ n
(002 eq. (21)), is solved with τ_f = 0 imposed: τ_r = A_r^# b over the healthy columns A_r of A
(:func:`floating_joint_torque`). The task acceleration is then exact through the floating joint's own
motion (a square A_r when the healthy joints are as many as the task coordinates); that joint's motion is
the uncontrolled zero dynamics, so this suits short task segments (the arm's internal motion is not damped).

References:
    002 §20 (fault accommodation, eq. (174), fault types §20.1, isolation §20.3); 002 §2.3 (pseudo-inverse).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rc2_control.laws.base import Reference, Vec, register
from rc2_control.laws.kinematic import CartesianKinematicGains, KinematicCartesian
from rc2_control.laws.torque_redundancy import TorqueLq, TorqueRedundancyGains
from rc2_control.model import RobotModel
from rc2_control.torque_redundancy import torque_constraint
from rc2_core.params import param


@dataclass(frozen=True)
class FaultTolerantGains(CartesianKinematicGains):
    """Gains of ``kinematic_fault_tolerant``: kinematic_cartesian plus the isolated fault."""

    faulty_joint: int = param(-1, "index of the joint whose actuator fault is isolated (-1 = none)", low=-1)
    isolation_time_s: float = param(0.0, "sim time from which the fault is known (detection + isolation) [s]",
                                    low=0.0)


@register("kinematic_fault_tolerant")
class KinematicFaultTolerant(KinematicCartesian):
    """kinematic_cartesian that drops a locked joint from the Jacobian once its fault is isolated.

    Attributes:
        faulty: indices of the joints taken out of the task (empty = healthy arm).
    """

    Gains = FaultTolerantGains

    def __init__(self, model: RobotModel, gains: FaultTolerantGains | None = None) -> None:
        super().__init__(model, gains)
        g: FaultTolerantGains = self.gains
        if g.faulty_joint >= self.n:
            raise ValueError(f"{self.name}: gains.faulty_joint = {g.faulty_joint} but the arm has {self.n} joints")
        self.faulty: list[int] = []

    def accommodate(self, joint: int) -> None:
        """Take ``joint`` out of the task from now on (its actuator fault has been isolated)."""
        if not 0 <= joint < self.n:
            raise ValueError(f"{self.name}: joint index {joint} out of range ({self.n} joints)")
        if joint not in self.faulty:
            self.faulty.append(joint)

    def resolve(self, J: Vec, xc: Vec, e: Vec, q: Vec) -> Vec:
        if not self.faulty:
            return super().resolve(J, xc, e, q)
        J_r = J.copy()
        J_r[:, self.faulty] = 0.0
        u = super().resolve(J_r, xc, e, q)
        u[self.faulty] = 0.0  # the null-space term may still name the locked joint
        return u

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        g: FaultTolerantGains = self.gains
        if g.faulty_joint >= 0 and t >= g.isolation_time_s:
            self.accommodate(g.faulty_joint)
        return super().step(t, q, qd, ref)

    def reset(self) -> None:
        super().reset()
        self.faulty = []

    def status(self) -> dict[str, float]:
        return {**super().status(), "faulty_joints": float(len(self.faulty))}


def floating_joint_torque(J: Vec, M: Vec, n_vec: Vec, x_ddot: Vec, faulty: list[int]) -> Vec:
    """The least-norm torque realising J q̈ = ẍ (002 eq. (21)) with τ_f = 0 on the ``faulty`` joints.

    Args:
        J: (m, n) task Jacobian. M: (n, n) inertia. n_vec: (n,) c + g (+ friction). x_ddot: (m,) ẍ_c − J̇ q̇.
        faulty: indices of the floating joints.

    Returns:
        (n,) torque, zero on the faulty joints.
    """
    A, b = torque_constraint(J, M, n_vec, x_ddot)
    healthy = [j for j in range(A.shape[1]) if j not in faulty]
    tau = np.zeros(A.shape[1])
    tau[healthy] = np.linalg.pinv(A[:, healthy]) @ b
    return tau


@dataclass(frozen=True)
class TorqueFaultTolerantGains(TorqueRedundancyGains):
    """Gains of ``torque_fault_tolerant``: torque_lq plus the isolated fault."""

    faulty_joint: int = param(-1, "index of the joint whose actuator fault is isolated (-1 = none)", low=-1)
    isolation_time_s: float = param(0.0, "sim time from which the fault is known (detection + isolation) [s]",
                                    low=0.0)


@register("torque_fault_tolerant")
class TorqueFaultTolerant(TorqueLq):
    """torque_lq until a fault is isolated, then the task torque with the floating joint's torque held at zero.

    Attributes:
        faulty: indices of the joints whose actuators are known to have failed.
    """

    Gains = TorqueFaultTolerantGains

    def __init__(self, model: RobotModel, gains: TorqueFaultTolerantGains | None = None) -> None:
        super().__init__(model, gains)
        if self.gains.faulty_joint >= self.n:
            raise ValueError(f"{self.name}: gains.faulty_joint = {self.gains.faulty_joint} but the arm has "
                             f"{self.n} joints")
        self.faulty: list[int] = []

    def accommodate(self, joint: int) -> None:
        """Stop relying on ``joint``'s actuator from now on."""
        if not 0 <= joint < self.n:
            raise ValueError(f"{self.name}: joint index {joint} out of range ({self.n} joints)")
        if joint not in self.faulty:
            self.faulty.append(joint)

    def solve(self, J: Vec, M: Vec, n_vec: Vec, x_ddot: Vec, qd: Vec) -> Vec:
        if not self.faulty:
            return super().solve(J, M, n_vec, x_ddot, qd)
        return floating_joint_torque(J, M, n_vec, x_ddot, self.faulty)

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        g: TorqueFaultTolerantGains = self.gains
        if g.faulty_joint >= 0 and t >= g.isolation_time_s:
            self.accommodate(g.faulty_joint)
        return super().step(t, q, qd, ref)

    def reset(self) -> None:
        super().reset()
        self.faulty = []

    def status(self) -> dict[str, float]:
        return {**super().status(), "faulty_joints": float(len(self.faulty))}
