"""A 2-D range sensor (a planar LiDAR) and the observations built from its readings only.

The sensor casts ``n_beams`` rays over its field of view, centred on the robot's heading, from
the robot's centre; each ray returns the distance to the first thing it meets, the occupancy
grid's cells or a moving obstacle's disc at time t, when that is within ``max_range``. In
sensor mode a local planner is told nothing else: each return becomes a small circle of
``point_radius`` metres, with zero velocity (a single scan measures no velocity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from formulations.ray_casting import ray_cast_circles, ray_cast_grid

from ..protocol import Observation
from ..validation import require_int, require_number
from .occupancy import OccupancyGrid

__all__ = ["RangeSensor", "SensorObserver"]


@dataclass(frozen=True, slots=True)
class RangeSensor:
    """A planar range sensor.

    Parameters
    ----------
    max_range : float
        Longest distance returned, m (> 0).
    field_of_view : float
        Angular width of the scan, rad, in (0, 2π], centred on the robot's heading.
    n_beams : int
        Number of rays (≥ 1), evenly spread over the field of view (a 2π scan does not repeat
        its first ray).
    point_radius : float
        Radius of the circle each return becomes for the local planner, m (> 0). 0.05 m: a
        return's footprint is about one cell of the 5 cm maps used here, and beams 2° apart
        at 4 m leave gaps far narrower than the robot.

    Examples
    --------
    >>> RangeSensor(n_beams=4).angles(0.0).round(3).tolist()
    [-3.142, -1.571, 0.0, 1.571]
    """

    max_range: float = 4.0
    field_of_view: float = 2 * math.pi
    n_beams: int = 180
    point_radius: float = 0.05

    def __post_init__(self) -> None:
        require_number("max_range", self.max_range, lo=0.0, lo_open=True)
        require_number("field_of_view", self.field_of_view, lo=0.0, lo_open=True,
                       hi=2 * math.pi + 1e-12)
        require_int("n_beams", self.n_beams, lo=1)
        require_number("point_radius", self.point_radius, lo=0.0, lo_open=True)

    def angles(self, heading: float) -> np.ndarray:
        """World angle of every beam, rad, shape (n_beams,)."""
        full = self.field_of_view >= 2 * math.pi - 1e-9
        if self.n_beams == 1:
            offsets = np.zeros(1)
        else:
            offsets = np.linspace(-self.field_of_view / 2, self.field_of_view / 2,
                                  self.n_beams, endpoint=not full)
        return heading + offsets

    def scan(self, grid: OccupancyGrid, pose, centers=(), radii=(), *,
             return_index: bool = False):
        """Range of every beam from ``pose = (x, y, θ)``, m (inf: no return within range);
        with ``return_index`` also the index of the disc each beam hit (-1: a wall or nothing).

        Parameters
        ----------
        grid : OccupancyGrid
            The static world.
        pose : (float, float, float)
        centers : array_like (m, 2), optional
            Moving obstacles' centres at the scan time, m.
        radii : array_like (m,), optional
        """
        x, y, th = (float(c) for c in np.asarray(pose, dtype=float)[:3])
        a = self.angles(th)
        directions = np.stack((np.cos(a), np.sin(a)), axis=1)
        walls = ray_cast_grid(grid.occupied, grid.to_grid((x, y)), directions,
                              self.max_range / grid.resolution) * grid.resolution
        discs, which = ray_cast_circles((x, y), directions, centers, radii, return_index=True)
        ranges = np.minimum(walls, discs)
        ranges = np.where(ranges <= self.max_range, ranges, np.inf)
        if not return_index:
            return ranges
        return ranges, np.where(np.isfinite(ranges) & (discs <= walls), which, -1)

    def points(self, grid: OccupancyGrid, pose, centers=(), radii=(), *,
               return_index: bool = False):
        """World positions of the returns of one scan, shape (k, 2), m (k ≤ n_beams); with
        ``return_index`` also the disc each return lies on (-1: a wall)."""
        ranges, which = self.scan(grid, pose, centers, radii, return_index=True)
        hit = np.isfinite(ranges)
        a = self.angles(float(np.asarray(pose, dtype=float)[2]))[hit]
        origin = np.asarray(pose, dtype=float)[:2]
        pts = origin + ranges[hit, None] * np.stack((np.cos(a), np.sin(a)), axis=1)
        return (pts, which[hit]) if return_index else pts


class SensorObserver:
    """``observer(scenario, state, t) -> Observation`` for :func:`edwa_opt.simulator.simulate`
    whose obstacles are the sensor's returns only.

    The sensor sees the grid and the scenario's obstacles at time t (the ground truth); the
    observation holds one circle of ``sensor.point_radius`` per grid cell that returned a hit
    (returns falling in one cell are merged, keeping the nearest), nearest first. Goal and
    start are the scenario's.

    With ``max_obstacles`` = K the field of view is cut into K equal angular sectors and only
    the nearest return of each is kept: unlike the K nearest returns, which a wall close by
    can fill entirely, this keeps an obstacle farther away in another direction in view.

    Returns carry zero velocity (one scan measures none) unless ``track_velocities``: then a
    return on a moving obstacle carries that obstacle's true velocity, as an ideal tracker of
    what the sensor sees would report, for planners with constant-velocity prediction.

    Parameters
    ----------
    grid : OccupancyGrid
        The static world the sensor sees.
    sensor : RangeSensor
    max_obstacles : int, optional
        Keep at most this many returns, the nearest of each angular sector; all when omitted.
    track_velocities : bool
        Give returns on moving obstacles their obstacle's velocity (zeros otherwise).
    """

    def __init__(self, grid: OccupancyGrid, sensor: RangeSensor, max_obstacles: int | None = None,
                 track_velocities: bool = False):
        if max_obstacles is not None:
            require_int("max_obstacles", max_obstacles, lo=1)
        self.grid, self.sensor, self.max_obstacles = grid, sensor, max_obstacles
        self.track_velocities = bool(track_velocities)

    def returns(self, scenario, state, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The merged, nearest-first returns at time ``t`` (k, 2), m, and their velocities
        (k, 2), m/s."""
        centers, velocities = scenario.obstacles.state([t])
        pts, which = self.sensor.points(self.grid, state[:3], centers[0],
                                        scenario.obstacles.radii, return_index=True)
        vel = np.zeros_like(pts)
        if self.track_velocities and len(velocities[0]):
            vel = np.where((which >= 0)[:, None], velocities[0][np.maximum(which, 0)], 0.0)
        if len(pts) == 0:
            return pts, vel
        rel = pts - np.asarray(state[:2], dtype=float)
        order = np.argsort(np.hypot(*rel.T), kind="stable")
        _, first = np.unique(self.grid.cell_of(pts[order]), axis=0, return_index=True)
        keep = order[np.sort(first)]                                  # nearest first
        k = self.max_obstacles
        if k is not None and keep.size > k:
            fov = self.sensor.field_of_view
            offset = np.mod(np.arctan2(rel[keep, 1], rel[keep, 0]) - float(state[2]) + fov / 2,
                            2 * np.pi)
            sector = np.minimum((offset / (fov / k)).astype(int), k - 1)
            _, nearest = np.unique(sector, return_index=True)         # first = nearest
            keep = keep[np.sort(nearest)]
        return pts[keep], vel[keep]

    def __call__(self, scenario, state, t: float) -> Observation:
        pts, vel = self.returns(scenario, state, t)
        return Observation(state=state, goal=scenario.goal, start=scenario.start[:2],
                           obstacle_centers=pts,
                           obstacle_radii=np.full(len(pts), self.sensor.point_radius),
                           obstacle_velocities=vel, time=t,
                           goal_tolerance=scenario.goal_tolerance)
