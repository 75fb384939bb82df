"""The model a node believes, which may differ from the simulated robot (``model.*`` parameters).

The controller and the collision detector both build their RobotModel from the robot's URDF and these
parameters: a mass error (``mass_scale``), an unknown payload (``payload_mass``) or a friction
estimate make the course's "approximate model" experiments (002 eq. (79), Task 1.3 of 001, the 5 %
mass error of the residual) a matter of configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

from rc2_control.model import RobotModel
from rc2_core.params import param


@dataclass(frozen=True)
class BelievedModelParams:
    """The believed model (``model.*``)."""

    mass_scale: tuple[float, ...] = param((1.0,), "believed mass scale: one factor or one per link", low=1e-6)
    payload_mass: float = param(0.0, "believed payload at the end-effector frame [kg]", low=0.0)
    viscous_friction: tuple[float, ...] = param((), "believed viscous friction per joint (() = robot YAML)",
                                                low=0.0)


def believed_model(robot: str, p: BelievedModelParams) -> RobotModel:
    """``RobotModel.from_robot(robot).with_mass_scale(...).with_payload(...)`` for the given parameters.

    Raises:
        ValueError: unknown robot, or a mass scale whose size is neither 1 nor the number of links.
    """
    model = RobotModel.from_robot(robot)
    scale = p.mass_scale
    if len(scale) != 1 or scale[0] != 1.0:
        model = model.with_mass_scale(scale[0] if len(scale) == 1 else scale)
    if p.payload_mass > 0:
        model = model.with_payload(p.payload_mass)
    return model
