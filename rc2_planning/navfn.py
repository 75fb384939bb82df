"""Navigation function on an occupancy grid (1- and 2-adjacency) and the path that descends it.

The navigation function is built by a wavefront (breadth-first) expansion from the goal cell: the
goal gets 0, each free neighbour of a cell with value k gets k + 1. With 1-adjacency two cells are
neighbours when they share a side (4 neighbours); with 2-adjacency when they share at least a
corner (8 neighbours). From the start cell the path moves to a neighbour whose value is one less,
so it is a shortest path in the adjacency graph; cells with no value are not connected to the goal.

Cells are (row, column) from 0; the manual numbers them from 1 (003 Fig. S12.7: from cell (1, 1) to
cell (7, 7)), so :func:`fig_s12_7_grid` returns the grid and the 0-based start and goal.

References:
    003 Fig. S12.7 (occupancy grid, navigation function, 1- and 2-adjacency solutions).
"""

from __future__ import annotations

from collections import deque

import numpy as np
import numpy.typing as npt

__all__ = ["UNREACHED", "descend_grid", "fig_s12_7_grid", "navigation_function", "neighbours"]

UNREACHED = -1

_N1 = ((1, 0), (-1, 0), (0, 1), (0, -1))
_N2 = (*_N1, (1, 1), (1, -1), (-1, 1), (-1, -1))


def neighbours(adjacency: int) -> tuple[tuple[int, int], ...]:
    """Neighbour offsets of 1-adjacency (sides) or 2-adjacency (sides and corners)."""
    if adjacency == 1:
        return _N1
    if adjacency == 2:
        return _N2
    raise ValueError(f"adjacency must be 1 or 2, got {adjacency}")


def navigation_function(occupied: npt.ArrayLike, goal: tuple[int, int], adjacency: int = 1) -> npt.NDArray[np.int64]:
    """Wavefront values (rows, cols): 0 at the goal, steps to it elsewhere, UNREACHED on obstacles/unconnected cells.

    Raises:
        ValueError: goal outside the grid or on an occupied cell.
    """
    occ = np.asarray(occupied, dtype=bool)
    rows, cols = occ.shape
    gr, gc = goal
    if not (0 <= gr < rows and 0 <= gc < cols):
        raise ValueError(f"goal cell {goal} is outside the {rows} x {cols} grid")
    if occ[gr, gc]:
        raise ValueError(f"goal cell {goal} is occupied")
    nb = neighbours(adjacency)
    val = np.full(occ.shape, UNREACHED, dtype=np.int64)
    val[gr, gc] = 0
    queue = deque([(gr, gc)])
    while queue:
        r, c = queue.popleft()
        for dr, dc in nb:
            rr, cc = r + dr, c + dc
            if 0 <= rr < rows and 0 <= cc < cols and not occ[rr, cc] and val[rr, cc] == UNREACHED:
                val[rr, cc] = val[r, c] + 1
                queue.append((rr, cc))
    return val


def descend_grid(values: npt.NDArray[np.int64], start: tuple[int, int], adjacency: int = 1) -> list[tuple[int, int]]:
    """Cells from ``start`` to the goal, each step to a neighbour with value one less (first in offset order).

    Raises:
        ValueError: start outside the grid, occupied or not connected to the goal.
    """
    rows, cols = values.shape
    r, c = start
    if not (0 <= r < rows and 0 <= c < cols):
        raise ValueError(f"start cell {start} is outside the {rows} x {cols} grid")
    if values[r, c] == UNREACHED:
        raise ValueError(f"start cell {start} is occupied or not connected to the goal")
    nb = neighbours(adjacency)
    path = [(r, c)]
    while values[r, c] > 0:
        for dr, dc in nb:
            rr, cc = r + dr, c + dc
            if 0 <= rr < rows and 0 <= cc < cols and values[rr, cc] == values[r, c] - 1:
                r, c = rr, cc
                break
        path.append((r, c))
    return path


def fig_s12_7_grid() -> tuple[npt.NDArray[np.bool_], tuple[int, int], tuple[int, int]]:
    """A 7 x 7 occupancy grid for 003 Fig. S12.7 (the figure's grid is lost in the text; this one is ours).

    Two walls force a detour; cells (1, 1) and (7, 7) of the manual (1-based) are free. Returns
    ``(occupied, start, goal)`` with 0-based cells (0, 0) and (6, 6).
    """
    occ = np.zeros((7, 7), dtype=bool)
    occ[1, 0:5] = True   # wall along row 2 (1-based), open at its right end
    occ[4, 2:7] = True   # wall along row 5, open at its left end
    occ[2, 2] = True     # a block in the corridor between the walls
    return occ, (0, 0), (6, 6)
