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

References:
    002 §20 (fault accommodation, eq. (174), fault types §20.1, isolation §20.3); 002 §2.3 (pseudo-inverse).
"""

from __future__ import annotations

from dataclasses import dataclass

from rc2_control.laws.base import Reference, Vec, register
from rc2_control.laws.kinematic import CartesianKinematicGains, KinematicCartesian
from rc2_control.model import RobotModel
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
