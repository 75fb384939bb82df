"""The fixed planning problems of 003 ch. 12 for the planar_2r arm (L1 = 1.0 m, L2 = 0.6 m).

The manual's figures are lost in the text extraction, so the obstacles here are ours (stated once,
here, and used by the tests, the ``planar_2r_prm`` scenario and ``rc2 bench planning``):

- Fig. S12.3 (PRM for a 2R arm): q_s = [-pi/4, 3pi/4], q_g = [5pi/8, -pi/2] as in the manual, among
  a disc of radius 0.2 m at (1.3, 0.5), a disc of radius 0.1 m at (0.5, 0.2) (close enough to the
  base to stop link 1, so the direct torus segment is blocked and the arm has to turn joint 1 the
  other way round), a 0.3 x 0.5 m box centred at (-1.2, -0.5) and a 0.5 x 0.3 m box at (0.9, 1.35).
  Coordinates are the arm's plane (world x, world z).
- Fig. S12.2 (three configurations in disjoint components of C_free): three discs of radius 0.1 m
  at 0.5 m from the base at 90, 210 and 330 deg stop link 1 whatever q2, so C_free falls into three
  bands of q1; q_a, q_b, q_c = (30, 0), (150, 0), (270, 0) deg lie one in each.

The link clearance is 0.03 m: half the 0.04 m link thickness of the URDF plus 1 cm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rc2_control.model import RobotModel
from rc2_planning.cspace import Circle, FloatArray, Obstacle, PlanarArm, Polygon

__all__ = [
    "DIFFDRIVE_RADIUS",
    "FIG_S12_2_CONFIGS",
    "FIG_S12_3_GOAL",
    "FIG_S12_3_START",
    "FIG_S12_4_BOUNDS",
    "FIG_S12_4_GOAL",
    "FIG_S12_4_START",
    "FIG_S12_6_GOAL",
    "FIG_S12_6_START",
    "LINK_CLEARANCE",
    "fig_s12_2_obstacles",
    "fig_s12_3_obstacles",
    "fig_s12_4_obstacles",
    "fig_s12_6_obstacles",
    "planar_2r_arm",
]

LINK_CLEARANCE = 0.03  # [m] half the 0.04 m link thickness + 1 cm
FIG_S12_3_START: FloatArray = np.array([-math.pi / 4, 3 * math.pi / 4])
FIG_S12_3_GOAL: FloatArray = np.array([5 * math.pi / 8, -math.pi / 2])
FIG_S12_2_CONFIGS: tuple[FloatArray, FloatArray, FloatArray] = tuple(  # type: ignore[assignment]
    np.array([math.radians(a), 0.0]) for a in (30.0, 150.0, 270.0))


def fig_s12_3_obstacles() -> tuple[Obstacle, ...]:
    """Obstacles of the Fig. S12.3 problem (see the module docstring)."""
    return (Circle((1.3, 0.5), 0.2), Circle((0.5, 0.2), 0.1),
            Polygon.box((-1.2, -0.5), (0.3, 0.5)), Polygon.box((0.9, 1.35), (0.5, 0.3)))


def fig_s12_2_obstacles() -> tuple[Obstacle, ...]:
    """Three discs splitting C_free into three components (see the module docstring)."""
    return tuple(Circle((0.5 * math.cos(math.radians(a)), 0.5 * math.sin(math.radians(a))), 0.1)
                 for a in (90.0, 210.0, 330.0))


def planar_2r_arm(obstacles: Sequence[Obstacle], clearance: float = LINK_CLEARANCE) -> PlanarArm:
    """The planar_2r arm (links from its RobotModel forward kinematics) among ``obstacles``."""
    return PlanarArm.from_model(RobotModel.from_robot("planar_2r"), obstacles, clearance)


# ----------------------------------------------------------------------------- mobile base (top view, world x-y)
#: 003 Fig. S12.4 set-up for the diffdrive (ours; the figure's obstacles are lost): from the origin heading +x
#: to (4, 0) among three upright cylinders, sampling region (x_min, x_max, y_min, y_max).
FIG_S12_4_START: FloatArray = np.array([0.0, 0.0, 0.0])
FIG_S12_4_GOAL: FloatArray = np.array([4.0, 0.0])
FIG_S12_4_BOUNDS = (-1.0, 5.0, -2.0, 2.0)
#: [m] radius of the disc enclosing the diffdrive footprint about base_link: the chassis corner
#: (-0.225, +-0.1) m is 0.246 m away (config/robots/diffdrive.urdf), the wheels' outer rims 0.17 m
DIFFDRIVE_RADIUS = 0.25


def fig_s12_4_obstacles() -> tuple[Obstacle, ...]:
    """Top-view sections (discs) of the upright cylinders of the diffdrive problems (world x-y)."""
    return (Circle((1.5, 0.0), 0.4), Circle((2.8, 0.9), 0.35), Circle((2.8, -0.9), 0.35))


#: 003 Fig. S12.6 set-up (ours): the diffdrive from the origin heading +x to (4, 0), two upright cylinders
#: off the straight line (not symmetric about it, so the field has no saddle on the robot's way)
FIG_S12_6_START: FloatArray = np.array([0.0, 0.0, 0.0])
FIG_S12_6_GOAL: FloatArray = np.array([4.0, 0.0])


def fig_s12_6_obstacles() -> tuple[Obstacle, ...]:
    """Top-view sections (discs) of the cylinders of the reactive APF run (world x-y)."""
    return (Circle((2.0, 0.2), 0.35), Circle((3.2, -0.6), 0.2))
