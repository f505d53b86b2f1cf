"""The global path: the shortest collision-free path on an occupancy grid for a disc robot
(Dijkstra on the 8-connected grid of :mod:`formulations.grid_paths`, then line-of-sight
shortcutting)."""

from __future__ import annotations

import math

import numpy as np

from formulations.grid_paths import shortcut_path, shortest_grid_path

from ..errors import PathPlanningError
from ..validation import require_number
from .occupancy import OccupancyGrid

__all__ = ["GlobalPlanner"]


def _fmt(p) -> str:
    return f"({float(p[0]):.3g}, {float(p[1]):.3g})"


class GlobalPlanner:
    """Shortest collision-free path on an occupancy grid for a disc robot.

    Parameters
    ----------
    grid : OccupancyGrid
        The static map.
    robot_radius : float
        m; the grid is inflated by ``robot_radius + margin`` (see :meth:`OccupancyGrid.inflate`).
    margin : float
        Extra clearance, m.
    smooth : bool
        Line-of-sight shortcutting of the grid path.

    Examples
    --------
    >>> grid = OccupancyGrid.from_rectangles((0, 4, 0, 2), 0.1, [(1.9, 2.1, 0.0, 1.4)])
    >>> path = GlobalPlanner(grid, robot_radius=0.2).plan((0.5, 0.5), (3.5, 0.5))
    >>> bool(path[1:-1, 1].min() > 1.4 + 0.2)      # goes over the wall's top, clear of it
    True
    """

    def __init__(self, grid: OccupancyGrid, robot_radius: float, *, margin: float = 0.0,
                 smooth: bool = True):
        self.grid = grid
        self.inflation = require_number("robot_radius", robot_radius, lo=0.0) \
            + require_number("margin", margin, lo=0.0)
        self.smooth = bool(smooth)
        self.inflated = grid.inflate(self.inflation)

    def check_goal(self, goal) -> None:
        """Raise :class:`PathPlanningError` when the goal is off the map, inside an obstacle or
        closer to one than the inflation radius."""
        goal = np.asarray(goal, dtype=float)
        if not self.grid.contains(goal):
            raise PathPlanningError(f"goal {_fmt(goal)} is outside the map {self.grid.bounds}")
        if self.grid.is_occupied(goal):
            raise PathPlanningError(f"goal {_fmt(goal)} is inside an obstacle of the map")
        if self.inflated.is_occupied(goal):
            raise PathPlanningError(
                f"goal {_fmt(goal)} is closer than {self.inflation:g} m (robot radius + margin) "
                "to an obstacle: the robot cannot stand there without contact")

    def check_start(self, start) -> None:
        """Raise :class:`PathPlanningError` when the start is off the map or in an obstacle."""
        start = np.asarray(start, dtype=float)
        if not self.grid.contains(start):
            raise PathPlanningError(f"start {_fmt(start)} is outside the map {self.grid.bounds}")
        if self.grid.is_occupied(start):
            raise PathPlanningError(f"start {_fmt(start)} is inside an obstacle of the map")

    def plan(self, start, goal, *, blocked_points=None) -> np.ndarray:
        """The path from ``start`` to ``goal`` as world points (k, 2), m, both ends included.

        A start inside the inflated margin (the robot pushed near a wall) leaves through the
        nearest free cell.

        Parameters
        ----------
        start, goal : (float, float)
        blocked_points : array_like (n, 2), optional
            Extra occupied points (sensor returns), inflated like the map.

        Raises
        ------
        PathPlanningError
            Start or goal invalid (see :meth:`check_start`, :meth:`check_goal`), or no path.
        """
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        self.check_start(start)
        self.check_goal(goal)
        free_map = self.inflated
        if blocked_points is not None and len(blocked_points):
            free_map = self.grid.with_points(blocked_points).inflate(self.inflation)
            if free_map.is_occupied(goal):
                raise PathPlanningError(f"goal {_fmt(goal)} is blocked by sensed obstacles")
        s_cell = free_map.nearest_free_cell(free_map.cell_of(start))
        if s_cell is None:
            raise PathPlanningError("the inflated map has no free cell")
        g_cell = tuple(int(c) for c in free_map.cell_of(goal))
        cells, length = shortest_grid_path(free_map.free, s_cell, g_cell)
        if not math.isfinite(length):
            raise PathPlanningError(
                f"no collision-free path from {_fmt(start)} to {_fmt(goal)} on the map inflated "
                f"by {self.inflation:g} m: the goal is unreachable (enclosed, or behind a gap "
                "narrower than the robot)")
        uv = np.vstack((free_map.to_grid(start), cells[:, ::-1] + 0.5, free_map.to_grid(goal)))
        if self.smooth:
            uv = shortcut_path(free_map.free, uv)
        path = free_map.to_world(uv)
        keep = np.concatenate(([True], np.hypot(*np.diff(path, axis=0).T) > 1e-9))
        return path[keep]
