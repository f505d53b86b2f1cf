"""The global path on an occupancy grid for a disc robot: by default the clearance-aware path
of :mod:`formulations.clearance_paths` (Dijkstra on the 8-connected grid with a cost that
rises near obstacles, as a costmap planner's, then shortcutting that keeps the clearance), or
the shortest path (``clearance_weight=0``: Dijkstra on lengths, then line-of-sight
shortcutting)."""

from __future__ import annotations

import math

import numpy as np

from formulations.clearance_paths import (cell_distance_field, clearance_shortcut,
                                          inflation_penalty)
from formulations.grid_paths import shortcut_path, shortest_grid_path

from ..errors import ConfigurationError, PathPlanningError
from ..validation import require_number
from .occupancy import OccupancyGrid

__all__ = ["GlobalPlanner", "CLEARANCE_WEIGHT", "PREFERRED_CLEARANCE"]

CLEARANCE_WEIGHT = 4.0
"""Default ``clearance_weight``: a step at the inflation radius costs 1 + 4 = 5 times its
length, about what Nav2's NavFn makes of its inflation layer next to an obstacle (neutral cost
50, lethal-adjacent cells about 250)."""
PREFERRED_CLEARANCE = 0.3
"""Default ``preferred_clearance``, m: beyond the inflation radius the penalty fades out over
0.3 m (Nav2's default inflation radius 0.55 m of a 0.22 m robot leaves 0.33 m)."""


def _fmt(p) -> str:
    return f"({float(p[0]):.3g}, {float(p[1]):.3g})"


SHORTCUT_CELLS = 64
"""How far along the path (cells) the first clearance-keeping shortcut pass reaches
(``max_length`` of :func:`~formulations.clearance_paths.clearance_shortcut`): it bounds that
pass to about path length × 64 cell tests, and a second pass over the vertices it kept tries
them all (a plan took 0.4-0.8 s on a 12 m × 6 m map of 0.025 m cells, on a loaded machine)."""


class GlobalPlanner:
    """Collision-free path on an occupancy grid for a disc robot, away from obstacles where
    there is room.

    Every step of the grid path costs ``length · (1 + clearance_weight · penalty)``, the
    penalty (:func:`formulations.clearance_paths.inflation_penalty`) being 1 at the inflation
    radius and fading to 0 at ``preferred_clearance`` beyond it, so the path runs through the
    middle of gaps narrower than twice that and keeps ``preferred_clearance`` elsewhere when a
    detour is worth it; it is then shortcut by line of sight only where the shortcut keeps the
    clearance (:func:`~formulations.clearance_paths.clearance_shortcut`). With
    ``clearance_weight=0`` it is the shortest path, which grazes every obstacle at exactly the
    inflation radius (the first version, and what ``smooth`` shortcutting then gives).

    Parameters
    ----------
    grid : OccupancyGrid
        The static map.
    robot_radius : float
        m; the grid is inflated by ``robot_radius + margin`` (see :meth:`OccupancyGrid.inflate`).
    margin : float
        Extra clearance, m.
    smooth : bool
        Line-of-sight shortcutting of the grid path (clearance-keeping when
        ``clearance_weight`` > 0).
    clearance_weight : float
        w of the edge cost (≥ 0); 0 gives the shortest path. Default :data:`CLEARANCE_WEIGHT`.
    preferred_clearance : float
        Gap beyond the inflation radius from which on a cell costs no more than its length, m
        (> 0). Default :data:`PREFERRED_CLEARANCE`.
    gap_field : array_like (H, W), optional
        The gap at each cell centre of ``grid``, m: distance to the nearest obstacle minus the
        inflation (robot radius + margin), e.g. exact from a scenario's discs and walls
        (:meth:`OccupancyGrid.scenario_gaps`). From the grid when omitted: the distance to its
        occupied cells (:func:`formulations.clearance_paths.cell_distance_field`, at most 0.21
        of a cell too large) minus the inflation.

    Examples
    --------
    >>> grid = OccupancyGrid.from_rectangles((0, 4, 0, 2), 0.1, [(1.9, 2.1, 0.0, 1.4)])
    >>> path = GlobalPlanner(grid, robot_radius=0.2).plan((0.5, 0.5), (3.5, 0.5))
    >>> bool(path[1:-1, 1].min() > 1.4 + 0.2)      # goes over the wall's top, clear of it
    True
    """

    def __init__(self, grid: OccupancyGrid, robot_radius: float, *, margin: float = 0.0,
                 smooth: bool = True, clearance_weight: float = CLEARANCE_WEIGHT,
                 preferred_clearance: float = PREFERRED_CLEARANCE, gap_field=None):
        self.grid = grid
        self.inflation = require_number("robot_radius", robot_radius, lo=0.0) \
            + require_number("margin", margin, lo=0.0)
        self.smooth = bool(smooth)
        self.clearance_weight = require_number("clearance_weight", clearance_weight, lo=0.0,
                                               hi=1e6)
        self.preferred_clearance = require_number("preferred_clearance", preferred_clearance,
                                                  lo=0.0, lo_open=True, hi=1e6)
        self.inflated = grid.inflate(self.inflation)
        if gap_field is None:
            gaps = cell_distance_field(grid.occupied) * grid.resolution - self.inflation
        else:
            gaps = np.array(gap_field, dtype=float)
            if gaps.shape != grid.shape or np.isnan(gaps).any():
                raise ConfigurationError(
                    f"gap_field must be an array of the grid's shape {grid.shape} without NaN, "
                    f"got shape {gaps.shape}")
        self.gaps = gaps
        self.gaps.flags.writeable = False

    def _gaps_with(self, blocked_points) -> np.ndarray:
        """The gap field with sensed points as extra obstacles (their distance minus the
        inflation, as the points are inflated on the map)."""
        from scipy.spatial import cKDTree

        h, w = self.grid.shape
        centres = self.grid.cell_centers(np.argwhere(np.ones((h, w), bool)))
        d, _ = cKDTree(np.asarray(blocked_points, dtype=float).reshape(-1, 2)).query(centres)
        return np.minimum(self.gaps, d.reshape(h, w) - self.inflation)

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
        free_map, gaps = self.inflated, self.gaps
        if blocked_points is not None and len(blocked_points):
            free_map = self.grid.with_points(blocked_points).inflate(self.inflation)
            if free_map.is_occupied(goal):
                raise PathPlanningError(f"goal {_fmt(goal)} is blocked by sensed obstacles")
            if self.clearance_weight > 0:
                gaps = self._gaps_with(blocked_points)
        cost = None
        if self.clearance_weight > 0:
            cost = self.clearance_weight * inflation_penalty(gaps, self.preferred_clearance)
        s_cell = free_map.nearest_free_cell(free_map.cell_of(start))
        if s_cell is None:
            raise PathPlanningError("the inflated map has no free cell")
        g_cell = tuple(int(c) for c in free_map.cell_of(goal))
        cells, length = shortest_grid_path(free_map.free, s_cell, g_cell, cell_cost=cost)
        if not math.isfinite(length):
            raise PathPlanningError(
                f"no collision-free path from {_fmt(start)} to {_fmt(goal)} on the map inflated "
                f"by {self.inflation:g} m: the goal is unreachable (enclosed, or behind a gap "
                "narrower than the robot)")
        uv = np.vstack((free_map.to_grid(start), cells[:, ::-1] + 0.5, free_map.to_grid(goal)))
        if self.smooth and cost is not None:
            uv = clearance_shortcut(free_map.free, gaps, uv, self.preferred_clearance,
                                    max_length=SHORTCUT_CELLS)
        elif self.smooth:
            uv = shortcut_path(free_map.free, uv)
        path = free_map.to_world(uv)
        keep = np.concatenate(([True], np.hypot(*np.diff(path, axis=0).T) > 1e-9))
        return path[keep]
