"""Actuator faults: what the simulator applies instead of the commanded actuator input.

The fault model follows 002 §20.1, eq. (174), ``M qdd + c + g + F_V qd + F_S sgn(qd) = u - u_f``,
with the fault written directly as the input that reaches the joint (``u_applied = u - u_f``):

- ``total``: the actuator delivers nothing, ``u_applied = 0`` (``u_f = u``);
- ``partial``: efficiency ``eps`` in [0, 1], ``u_applied = eps * u`` (``u_f = (1 - eps) u``);
- ``saturation``: ``|u_applied| <= value``, ``u_applied = sgn(u) min(|u|, value)``;
- ``bias``: ``u_applied = u + value`` (a constant torque offset, ``u_f = -value``).

``u`` is the actuator input after the URDF limit clamp: joint torque for torque robots, joint
velocity for kinematic (``velocity``) robots.

References:
    002 §20.1 (fault types), eq. (174).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FAULT_TYPES = ("none", "total", "partial", "saturation", "bias")


@dataclass(frozen=True)
class ActuatorFault:
    """A fault of one actuator that starts at ``start_s`` and lasts to the end of the run.

    Attributes:
        joint: index of the faulty joint (0-based, in the simulator's joint order).
        type: one of :data:`FAULT_TYPES`.
        start_s: sim time at which the fault appears [s].
        value: ``partial``: efficiency eps in [0, 1]; ``saturation``: limit |u| (>= 0);
            ``bias``: added input [N m, N or rad/s]; ignored for ``total`` and ``none``.
    """

    joint: int
    type: str = "none"
    start_s: float = 0.0
    value: float = 0.0

    def __post_init__(self) -> None:
        if self.type not in FAULT_TYPES:
            raise ValueError(f"fault type {self.type!r} is not one of {list(FAULT_TYPES)}")
        if self.joint < 0:
            raise ValueError(f"fault joint index {self.joint} is negative")
        if not math.isfinite(self.value) or not math.isfinite(self.start_s):
            raise ValueError("fault value and start_s must be finite")
        if self.type == "partial" and not 0.0 <= self.value <= 1.0:
            raise ValueError(f"partial fault efficiency {self.value} is outside [0, 1]")
        if self.type == "saturation" and self.value < 0.0:
            raise ValueError(f"saturation fault limit {self.value} is negative")

    def active(self, t_s: float) -> bool:
        """True once the fault has started (sim time ``t_s`` [s] >= ``start_s``)."""
        return self.type != "none" and t_s >= self.start_s

    def apply(self, t_s: float, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return the input that actually reaches the joints at time ``t_s``.

        Args:
            t_s: sim time [s].
            u: actuator input, shape (n,).

        Returns:
            A new array, shape (n,): ``u`` with the faulty joint's entry replaced.

        References:
            002 eq. (174) and the list of fault types below it.
        """
        out = np.array(u, dtype=float)
        if not self.active(t_s):
            return out
        if self.joint >= out.shape[0]:
            raise ValueError(f"fault joint index {self.joint} out of range for {out.shape[0]} joints")
        ui = float(out[self.joint])
        if self.type == "total":
            out[self.joint] = 0.0
        elif self.type == "partial":
            out[self.joint] = self.value * ui
        elif self.type == "saturation":
            out[self.joint] = math.copysign(min(abs(ui), self.value), ui)
        elif self.type == "bias":
            out[self.joint] = ui + self.value
        return out
