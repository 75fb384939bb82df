"""``map_publisher`` node: an occupancy grid from parameters, published once on a latched ``map`` topic.

The grid is given as text rows, ``rows[0]`` the row at the map origin (smallest y), each character a
cell along +x: ``#`` occupied (100), ``.`` free (0), ``?`` unknown (-1). Published as
nav_msgs/OccupancyGrid (row-major from the origin, as the message defines) with LATCHED_QOS, so a
planner that starts later still gets it; the node then only reports on /diagnostics.

Malformed rows (different lengths, other characters, none) are a parameter error at start-up.

References:
    003 Fig. S12.7 (occupancy grid of the navigation function); docs/motion_planning.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node

from rc2_core import rosutil
from rc2_core.params import param

CELL_VALUES = {"#": 100, ".": 0, "?": -1}


@dataclass(frozen=True)
class MapPublisherParams:
    """Parameters of ``map_publisher``."""

    rows: tuple[str, ...] = param((), "grid rows from the origin up (+y), one character per cell along +x: "
                                  "# occupied, . free, ? unknown")
    resolution: float = param(0.5, "cell size [m]", low=1e-6, high=1e3)
    origin: tuple[float, ...] = param((0.0, 0.0), "world (x, y) of the corner of cell (0, 0) [m]")
    frame_id: str = param("map", "frame of the map")


PARAMETER_GROUPS: dict[str, type[Any]] = {"": MapPublisherParams}


def grid_from_rows(rows: tuple[str, ...] | list[str]) -> np.ndarray:
    """Occupancy values (height, width) int8 from text rows; raises ValueError on malformed rows."""
    if not rows:
        raise ValueError("rows: at least one row is needed")
    width = len(rows[0])
    if width == 0 or any(len(r) != width for r in rows):
        raise ValueError(f"rows must all have the same (non-zero) length, got {[len(r) for r in rows]}")
    bad = sorted({ch for r in rows for ch in r} - set(CELL_VALUES))
    if bad:
        raise ValueError(f"rows: unknown cell characters {bad} (use # . ?)")
    return np.array([[CELL_VALUES[ch] for ch in r] for r in rows], dtype=np.int8)


def occupancy_grid_msg(values: np.ndarray, resolution: float, origin: tuple[float, float],
                       frame_id: str) -> OccupancyGrid:
    """nav_msgs/OccupancyGrid of ``values`` (height, width), row-major from the origin."""
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    msg.info.resolution = float(resolution)
    msg.info.height, msg.info.width = (int(v) for v in values.shape)
    msg.info.origin.position.x, msg.info.origin.position.y = float(origin[0]), float(origin[1])
    msg.info.origin.orientation.w = 1.0
    msg.data = [int(v) for v in values.reshape(-1)]
    return msg


class MapPublisherNode(Node):
    """The ``map_publisher`` node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("map_publisher", **kwargs)
        self.p: MapPublisherParams = rosutil.declare_params(self, MapPublisherParams)
        try:
            values = grid_from_rows(self.p.rows)
            if len(self.p.origin) != 2:
                raise ValueError(f"origin: expected (x, y), got {list(self.p.origin)}")
        except ValueError as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.diag = rosutil.Diagnostics(self, hardware_id="map")
        self.pub = self.create_publisher(OccupancyGrid, "map", rosutil.LATCHED_QOS)
        self.pub.publish(occupancy_grid_msg(values, self.p.resolution, (self.p.origin[0], self.p.origin[1]),
                                            self.p.frame_id))
        self.diag.set("ok", f"map of {values.shape[1]} x {values.shape[0]} cells published", 0.0,
                      occupied=int(np.sum(values == 100)), unknown=int(np.sum(values < 0)))


def main(argv: list[str] | None = None) -> int:
    """Run the ``map_publisher`` node (exit 2 on invalid parameters)."""
    return rosutil.run_node(lambda: MapPublisherNode(), argv)


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
