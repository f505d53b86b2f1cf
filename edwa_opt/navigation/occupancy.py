"""Occupancy-grid maps: loaded from an image or rasterised from a scenario, inflated by the
robot's radius, and queried for collisions and for the obstacles near the robot.

Convention: ``occupied[row, col]`` with row 0 at the *bottom* of the map; cell ``(row, col)``
covers ``x ∈ [x0 + col·res, x0 + (col + 1)·res)``, ``y ∈ [y0 + row·res, ...)``, where
``origin = (x0, y0)`` is the world position of the lower-left corner of cell (0, 0) (as in a
ROS ``map_server`` YAML file). Images store row 0 at the top and are flipped on loading.
The geometry itself (traversal, ray casting, distances to cells) is in
:mod:`formulations.grid_paths`, which works in grid units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import ndimage

from formulations.dynamics import rollout
from formulations.grid_paths import distance_to_cells

from ..errors import ConfigurationError, ScenarioFileError
from ..obstacles import StaticObstacle
from ..validation import require_number

__all__ = ["OccupancyGrid"]


def _frozen(array) -> np.ndarray:
    out = np.array(array, dtype=bool)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True, eq=False)
class OccupancyGrid:
    """A boolean occupancy map in metres.

    Parameters
    ----------
    occupied : array_like (H, W) of bool
        True for occupied (or unknown, treated as occupied) cells; row 0 at the bottom.
    resolution : float
        Cell side, m (> 0).
    origin : (float, float)
        World position of the lower-left corner of cell (0, 0), m.

    Examples
    --------
    >>> g = OccupancyGrid(np.zeros((4, 6), bool), resolution=0.5, origin=(-1.0, 0.0))
    >>> g.bounds
    (-1.0, 2.0, 0.0, 2.0)
    >>> g.cell_of([[0.2, 1.9]]).tolist()
    [[3, 2]]
    """

    occupied: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    _boundary: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        occ = np.asarray(self.occupied)
        if occ.ndim != 2 or min(occ.shape) < 1:
            raise ConfigurationError(f"occupied must be a non-empty 2-D array, got shape {occ.shape}")
        object.__setattr__(self, "occupied", _frozen(occ))
        require_number("resolution", self.resolution, lo=0.0, lo_open=True)
        try:
            x0, y0 = (float(c) for c in self.origin)
        except (TypeError, ValueError):
            raise ConfigurationError(f"origin must be (x0, y0), got {self.origin!r}") from None
        object.__setattr__(self, "origin", (x0, y0))
        # Occupied cells with a free 4-neighbour (or on the map edge): the nearest occupied
        # point to anything in free space lies on one of them.
        padded = np.pad(self.occupied, 1, constant_values=False)
        interior = padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
        object.__setattr__(self, "_boundary", np.argwhere(self.occupied & ~interior))

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_image(cls, path, resolution: float, origin=(0.0, 0.0), *,
                   occupied_threshold: float = 0.65, free_threshold: float = 0.196,
                   negate: bool = False) -> "OccupancyGrid":
        """Load a map image (PGM, PNG, ...) with ROS ``map_server`` semantics.

        A pixel of grey value p (0-255) has occupancy probability ``(255 - p)/255`` (``p/255``
        when ``negate``): above ``occupied_threshold`` it is occupied, below ``free_threshold``
        free, in between unknown, and unknown cells are treated as occupied.

        Raises
        ------
        ScenarioFileError
            When the file cannot be read as an image.
        """
        from PIL import Image, UnidentifiedImageError  # Pillow ships with matplotlib

        require_number("occupied_threshold", occupied_threshold, lo=0.0, hi=1.0)
        require_number("free_threshold", free_threshold, lo=0.0, hi=occupied_threshold)
        path = Path(path)
        try:
            with Image.open(path) as image:
                grey = np.asarray(image.convert("L"), dtype=float)
        except (OSError, UnidentifiedImageError) as exc:
            raise ScenarioFileError(f"{path}: cannot read the map image ({exc})") from None
        p = grey / 255.0 if negate else (255.0 - grey) / 255.0
        free = p < free_threshold
        return cls(~free[::-1], resolution, origin)

    def save_image(self, path) -> Path:
        """Write the map as an image (occupied black, free white; format from the suffix)."""
        from PIL import Image

        path = Path(path)
        pixels = np.where(self.occupied[::-1], 0, 254).astype(np.uint8)
        Image.fromarray(pixels, mode="L").save(path)
        return path

    @classmethod
    def from_scenario(cls, scenario, resolution: float, *, bounds=None,
                      inflation: float = 0.0) -> "OccupancyGrid":
        """Rasterise a scenario's static obstacles and walls exactly at the cell centres.

        A cell is occupied iff its **centre** lies within ``radius + inflation`` of a static
        disc, or within ``inflation`` of a wall, or the wall passes through the cell (a wall has
        no thickness, and must block the grid even when ``inflation`` is below half a cell).
        Moving obstacles are left to the sensor. With ``inflation`` the robot's radius (plus
        any margin) this is the configuration space sampled at the cell centres, as a costmap
        does: a passage wider than one cell in configuration space stays open, where marking
        every partly covered cell (and inflating that) would close it. Grid paths through free
        cell centres are then clear of the discs at those centres; use it with
        ``GlobalPlanner(grid, robot_radius=0)`` (the inflation is already in the map).

        Parameters
        ----------
        scenario : Scenario
        resolution : float
            Cell side, m.
        bounds : (xmin, xmax, ymin, ymax), optional
            Mapped extent; the scenario's bounds when omitted.
        inflation : float
            Added to every disc's radius and around every wall, m (≥ 0).
        """
        from scipy.spatial import cKDTree

        from formulations.grid_paths import traverse_cells
        from formulations.walls import point_segment_distance

        require_number("resolution", resolution, lo=0.0, lo_open=True)
        inflation = require_number("inflation", inflation, lo=0.0, hi=1e6)
        xmin, xmax, ymin, ymax = scenario.bounds if bounds is None else bounds
        w = max(1, int(math.ceil((xmax - xmin) / resolution - 1e-9)))
        h = max(1, int(math.ceil((ymax - ymin) / resolution - 1e-9)))
        grid = cls(np.zeros((h, w), bool), resolution, (xmin, ymin))
        occ = np.zeros(h * w, bool)
        cells = np.argwhere(np.ones((h, w), bool))              # row-major, as occ
        centres = grid.cell_centers(cells)
        discs = [o for o in scenario.obstacles if isinstance(o, StaticObstacle)]
        if discs:
            # every disc's cells at once, through a tree of the cell centres (no loop over
            # discs × cells); the radius gets a relative 1e-12 so that a centre exactly on the
            # circle counts as within it, as the rule says
            r = (np.array([o.radius for o in discs]) + inflation) * (1 + 1e-12)
            hits = cKDTree(centres).query_ball_point(np.array([o.center for o in discs]), r)
            idx = np.concatenate([np.asarray(i, dtype=int) for i in hits])
            occ[idx] = True
        walls = getattr(scenario, "wall_array", np.zeros((0, 2, 2)))
        if len(walls):
            if inflation > 0:
                occ |= (point_segment_distance(centres, walls) <= inflation).any(axis=1)
            # a 4-connected chain of cells: a wall crossing a grid vertex stays watertight
            crossed, _, valid = traverse_cells(grid.to_grid(walls[:, 0]),
                                               grid.to_grid(walls[:, 1]), vertex_cells=True)
            rc = crossed[valid]
            inside = (rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w)
            occ[rc[inside, 0] * w + rc[inside, 1]] = True
        return cls(occ.reshape(h, w), resolution, (xmin, ymin))

    def scenario_gaps(self, scenario, inflation: float = 0.0) -> np.ndarray:
        """The exact gap at each cell centre to a scenario's static discs and walls, m:
        distance to the nearest disc's surface or wall minus ``inflation`` (negative inside),
        shape :attr:`shape`; ``inf`` where the scenario has neither. A
        :class:`~edwa_opt.navigation.global_path.GlobalPlanner`'s ``gap_field`` with
        ``inflation`` its robot radius + margin.
        """
        from scipy.spatial import cKDTree

        from formulations.geometry import surface_distance
        from formulations.walls import point_segment_distance

        inflation = require_number("inflation", inflation, lo=0.0, hi=1e6)
        h, w = self.shape
        centres = self.cell_centers(np.argwhere(np.ones((h, w), bool)))
        gaps = np.full(h * w, np.inf)
        discs = [o for o in scenario.obstacles if isinstance(o, StaticObstacle)]
        if discs:
            c = np.array([o.center for o in discs], dtype=float)
            r = np.array([o.radius for o in discs], dtype=float)
            # the k nearest centres decide unless a farther disc could be nearer by its
            # radius (k-th centre distance − r_max < best): those cells take every disc
            k = min(len(discs), 8)
            d, idx = cKDTree(c).query(centres, k=k)
            d, idx = d.reshape(len(centres), k), idx.reshape(len(centres), k)
            gaps = (d - r[idx]).min(axis=1)
            if k < len(discs):
                unsure = np.flatnonzero(d[:, -1] - r.max() < gaps)
                if unsure.size:
                    gaps[unsure] = surface_distance(centres[unsure], c, r).min(axis=1)
        walls = getattr(scenario, "wall_array", np.zeros((0, 2, 2)))
        if len(walls):
            gaps = np.minimum(gaps, point_segment_distance(centres, walls).min(axis=1))
        return (gaps - inflation).reshape(h, w)

    @classmethod
    def from_rectangles(cls, bounds, resolution: float, rectangles=(), *,
                        border: float = 0.0) -> "OccupancyGrid":
        """A map of axis-aligned occupied boxes ``(xmin, xmax, ymin, ymax)`` (m), optionally
        framed by walls ``border`` metres thick along the map's edges; a cell is occupied when
        any part of it overlaps a box."""
        require_number("resolution", resolution, lo=0.0, lo_open=True)
        require_number("border", border, lo=0.0)
        xmin, xmax, ymin, ymax = (float(b) for b in bounds)
        w = max(1, int(math.ceil((xmax - xmin) / resolution - 1e-9)))
        h = max(1, int(math.ceil((ymax - ymin) / resolution - 1e-9)))
        x = xmin + resolution * np.arange(w)      # left edge of each column
        y = ymin + resolution * np.arange(h)
        occ = np.zeros((h, w), bool)
        boxes = list(rectangles)
        if border > 0:
            boxes += [(xmin, xmax, ymin, ymin + border), (xmin, xmax, ymax - border, ymax),
                      (xmin, xmin + border, ymin, ymax), (xmax - border, xmax, ymin, ymax)]
        eps = 1e-9 * resolution  # a box edge on a cell edge does not occupy the next cell
        for bx0, bx1, by0, by1 in boxes:  # a handful of boxes; each is vectorised over cells
            cols = (x + resolution > bx0 + eps) & (x < bx1 - eps)
            rows = (y + resolution > by0 + eps) & (y < by1 - eps)
            occ |= rows[:, None] & cols[None, :]
        return cls(occ, resolution, (xmin, ymin))

    # -- coordinates -------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape

    @property
    def free(self) -> np.ndarray:
        return ~self.occupied

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Mapped extent ``(xmin, xmax, ymin, ymax)``, m."""
        h, w = self.shape
        x0, y0 = self.origin
        return (x0, x0 + w * self.resolution, y0, y0 + h * self.resolution)

    @property
    def boundary_cells(self) -> np.ndarray:
        """``(row, col)`` of occupied cells next to free space or the map edge, shape (C, 2)."""
        return self._boundary

    def to_grid(self, points) -> np.ndarray:
        """World points (m) to grid units ``(u, v)`` (see :mod:`formulations.grid_paths`)."""
        return (np.asarray(points, dtype=float) - np.asarray(self.origin)) / self.resolution

    def to_world(self, uv) -> np.ndarray:
        """Grid units to world points, m."""
        return np.asarray(uv, dtype=float) * self.resolution + np.asarray(self.origin)

    def cell_of(self, points) -> np.ndarray:
        """``(row, col)`` of the cell holding each point (may lie outside the grid)."""
        uv = np.floor(self.to_grid(points)).astype(int)
        return uv[..., ::-1]

    def cell_centers(self, cells) -> np.ndarray:
        """World centres of cells ``(row, col)``, m."""
        return self.to_world(np.asarray(cells, dtype=float)[..., ::-1] + 0.5)

    def contains(self, points) -> np.ndarray:
        """True for points inside the mapped extent."""
        rc = self.cell_of(points)
        h, w = self.shape
        return (rc[..., 0] >= 0) & (rc[..., 0] < h) & (rc[..., 1] >= 0) & (rc[..., 1] < w)

    def is_occupied(self, points) -> np.ndarray:
        """True for points in an occupied cell (points outside the map are free)."""
        rc = self.cell_of(points)
        inside = self.contains(points)
        h, w = self.shape
        r, c = np.clip(rc[..., 0], 0, h - 1), np.clip(rc[..., 1], 0, w - 1)
        return inside & self.occupied[r, c]

    # -- derived maps ------------------------------------------------------------------------
    def inflate(self, radius: float) -> "OccupancyGrid":
        """The configuration space of a disc robot of ``radius`` metres.

        A cell stays free only when *every* point of it is at least ``radius`` from every
        occupied cell, so that a path through free cells' interiors is collision-free for the
        disc. Exact: a binary dilation whose structuring element holds the cell offsets whose
        squares come closer than ``radius``.
        """
        require_number("radius", radius, lo=0.0)
        if radius == 0 or not self.occupied.any():
            return self
        k = int(math.ceil(radius / self.resolution)) + 1
        d = np.arange(-k, k + 1)
        gap = np.maximum(np.abs(d) - 1, 0) * self.resolution
        kernel = np.hypot(gap[:, None], gap[None, :]) < radius
        grown = ndimage.binary_dilation(self.occupied, structure=kernel)
        return OccupancyGrid(grown, self.resolution, self.origin)

    def with_points(self, points) -> "OccupancyGrid":
        """A copy with the cells holding ``points`` (m) marked occupied (points off the map
        are ignored)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        occ = np.array(self.occupied)
        rc = self.cell_of(points[self.contains(points)])
        occ[rc[:, 0], rc[:, 1]] = True
        return OccupancyGrid(occ, self.resolution, self.origin)

    def nearest_free_cell(self, cell) -> tuple[int, int] | None:
        """The free cell nearest to ``cell`` (itself when free; None on a full map)."""
        if not self.free.any():
            return None
        r, c = int(cell[0]), int(cell[1])
        h, w = self.shape
        r, c = min(max(r, 0), h - 1), min(max(c, 0), w - 1)
        if not self.occupied[r, c]:
            return (r, c)
        _, (rows, cols) = ndimage.distance_transform_edt(self.occupied, return_indices=True)
        return (int(rows[r, c]), int(cols[r, c]))

    # -- queries -----------------------------------------------------------------------------
    def clearance(self, points) -> np.ndarray:
        """Distance from each point to the nearest occupied cell, m (0 inside one; inf on an
        empty map), exact for the cells' squares."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        if self._boundary.size == 0:
            return np.full(len(points), np.inf)
        d = distance_to_cells(self.to_grid(points), self._boundary).min(axis=1) * self.resolution
        return np.where(self.is_occupied(points), 0.0, d)

    def swept_clearance(self, pose, command, t0: float, dt: float, robot_radius: float,
                        resolution: float = 1e-3) -> float:
        """Smallest gap between the robot's disc and the occupied cells while ``command`` is
        held for ``dt`` seconds, checked continuously to within ``resolution`` metres.

        As :func:`edwa_opt.simulator.swept_clearance` does for obstacles (and usable as its
        ``extra_clearance``): poses are sampled finely enough that the robot's speed bounds the
        gap's change between samples, and that bound is subtracted, so a pass is exact.
        ``t0`` is unused (the map is static).
        """
        speed = abs(float(command[0])) + 1e-12
        m = max(8, int(math.ceil(speed * dt / (2 * resolution))))
        poses = rollout(pose, np.asarray(command, dtype=float)[None], dt / m, m)[0]
        gaps = self.clearance(poses[:, :2]) - robot_radius
        return float(gaps.min()) - speed * dt / m / 2

    def obstacles_near(self, position, radius: float, *, max_count: int | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Occupied cells within ``radius`` of ``position`` as circles for a local planner.

        Each boundary cell within range becomes the circle circumscribing it (radius
        ``resolution/√2``, which covers the whole cell), nearest first.

        Returns
        -------
        centers : ndarray (k, 2), m
        radii : ndarray (k,), m
        """
        require_number("radius", radius, lo=0.0)
        centres = self.cell_centers(self._boundary).reshape(-1, 2)
        dist = np.hypot(*(centres - np.asarray(position, dtype=float)).T)
        order = np.argsort(dist)
        order = order[dist[order] <= radius][:max_count]
        return centres[order], np.full(order.size, self.resolution / math.sqrt(2.0))
