"""Dense "cylinder field" scenes and their traversal score (issue 12, item 7).

A field is a corridor ``length`` metres long between a start and a goal, filled with small
cylinders (discs of radius 0.05-0.1 m) on a jittered square lattice with some sites left
empty, walled on three sides (both long sides and behind the start; the goal side is open),
for a disc robot of about 0.25 m radius at 0.5 m/s -- the kind of scene where a local
planner has 150-200 relevant obstacles at once. Every field is drawn from its seed alone and
is accepted only when a planner that keeps its collision margin can traverse it: a path must
exist along which the robot's disc stays ``passage_margin`` (default 0.01 m, the planners'
``timing.collision_margin``) clear of every cylinder and wall (otherwise the next draw of the
same seed's stream is taken). The check is exact to that margin: a grid cell counts as free
only when its whole square is that clear (its centre by ``robot_radius + passage_margin +
resolution/√2``, :func:`passage_grid`), so a path through free cells is a continuous
collision-free path with the margin, not a sampled one.

This changed the benchmark (issue 12 item 7). Fields were first accepted when a path existed
through cell centres clear by exactly the robot's radius on a 0.05 m grid: on seeds 0-49 the
widest route's spare room per side had median 0.021 m and minimum 0.004 m, 6 of the 50 fields
had less room than the 0.01 m margin (no planner that keeps it could pass them), and only 23
kept a path on the 0.05 m grid inflated by radius + 0.01 m. Such a field measures nothing.

Traversal score (as in navigation benchmarks of this kind)::

    score = success · OT / clip(T, 2·OT, 8·OT)

with T the episode's time to the goal and OT the *optimal time*: the shortest collision-free
path length divided by v_max, the path from the grid search of
:mod:`formulations.grid_paths` on the same grid that accepted the field
(:func:`field_optimal_time`: Dijkstra on the 8-connected free cells of :func:`passage_grid`,
then line-of-sight shortcutting pulled taut, every segment through free cells only), i.e. the
shortest path a robot keeping the margin can take, to within the grid's resolution.
Reaching the goal within 2·OT scores 0.5, within 8·OT or later 0.125; a failure scores 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from formulations.grid_paths import (cumulative_length, shortcut_path, shortest_grid_path,
                                     taut_path)
from formulations.walls import as_walls

from .errors import ConfigurationError, PathPlanningError
from .obstacles import StaticObstacle
from .navigation.occupancy import OccupancyGrid
from .scenario import Scenario
from .validation import require_int, require_number

__all__ = ["CylinderFieldConfig", "cylinder_field", "passage_grid", "field_optimal_time",
           "shortest_path_length", "optimal_time", "traversal_score", "episode_traversal_score"]


@dataclass(frozen=True, slots=True)
class CylinderFieldConfig:
    """How cylinder fields are drawn.

    Parameters
    ----------
    length : float
        Start-to-goal distance, m (> 0); the start is at (0, 0) heading +x, the goal at
        (length, 0).
    width : float
        Corridor width between the side walls, m (> 0).
    spacing : float
        Lattice pitch, m (> 0). The default 0.6 m leaves 0.2-0.4 m between neighbouring
        cylinders, less than the robot's 0.5 m diameter: it passes only where sites are empty
        (about 110-125 cylinders per field with the other defaults).
    jitter : float
        Each cylinder is moved from its lattice site by up to this much in x and y, m (≥ 0).
    radius_min, radius_max : float
        Cylinder radii are uniform in [radius_min, radius_max], m (0 < min ≤ max).
    empty_fraction : float
        Share of lattice sites left empty (the gaps), in [0, 1).
    clear_radius : float
        No cylinder within this distance of the start or the goal, m (≥ 0).
    robot_radius : float
        The robot the field is made solvable for, m (≥ 0).
    passage_margin : float
        Clearance the robot's disc must be able to keep along the whole path, m (≥ 0). The
        default 0.01 m is the planners' collision margin (``timing.collision_margin`` of every
        preset): a planner that keeps its margin can pass every accepted field, and a field it
        cannot pass by construction is not drawn.
    v_max : float
        Its top speed, m/s (> 0): the optimal time and the step cap use it.
    resolution : float
        Cell side of the occupancy grid that proves a path exists and gives OT, m (> 0). A
        cell is free when its whole square keeps ``robot_radius + passage_margin``, so the
        check is conservative by at most half a cell's diagonal (0.018 m at the default
        0.025 m; the first version used 0.05 m cells tested at their centres).
    time_factor : float
        Step cap as a multiple of the optimal time (≥ 1): 8 = the score's floor.
    dt : float
        Control period of the scenario, s (> 0).
    goal_tolerance : float
        m (> 0).
    """

    length: float = 10.0
    width: float = 6.0
    spacing: float = 0.6
    jitter: float = 0.1
    radius_min: float = 0.05
    radius_max: float = 0.1
    empty_fraction: float = 0.3
    clear_radius: float = 0.6
    robot_radius: float = 0.25
    passage_margin: float = 0.01
    v_max: float = 0.5
    resolution: float = 0.025
    time_factor: float = 8.0
    dt: float = 0.1
    goal_tolerance: float = 0.3

    def __post_init__(self) -> None:
        for name in ("length", "width", "spacing", "v_max", "resolution", "dt",
                     "goal_tolerance"):
            require_number(name, getattr(self, name), lo=0.0, lo_open=True, hi=1e4)
        for name in ("jitter", "clear_radius", "robot_radius", "passage_margin"):
            require_number(name, getattr(self, name), lo=0.0, hi=1e4)
        require_number("radius_min", self.radius_min, lo=0.0, lo_open=True, hi=1e4)
        require_number("radius_max", self.radius_max, lo=self.radius_min, hi=1e4)
        require_number("empty_fraction", self.empty_fraction, lo=0.0, hi=1.0, hi_open=True)
        require_number("time_factor", self.time_factor, lo=1.0, hi=1e4)
        if 2 * (self.robot_radius + self.goal_tolerance) >= self.width:
            raise ConfigurationError(
                f"width must exceed 2·(robot_radius + goal_tolerance) = "
                f"{2 * (self.robot_radius + self.goal_tolerance):g} m, got {self.width!r}")

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Map extent: 1 m behind the start to 1 m past the goal, between the side walls."""
        return (-1.0, self.length + 1.0, -self.width / 2, self.width / 2)

    @property
    def passage_inflation(self) -> float:
        """Inflation of :func:`passage_grid`, m: ``robot_radius + passage_margin`` plus half a
        cell's diagonal, so that a cell whose centre is clear is clear all over (the
        clearance is 1-Lipschitz and no point of a square is farther than that from its
        centre)."""
        return self.robot_radius + self.passage_margin + self.resolution / math.sqrt(2.0)

    @property
    def walls(self) -> np.ndarray:
        """Both long sides and the end behind the start, shape (3, 2, 2)."""
        x0, x1, y0, y1 = self.bounds
        return as_walls([[[x0, y0], [x1, y0]], [[x0, y1], [x1, y1]], [[x0, y0], [x0, y1]]])


def _draw(rng: np.random.Generator, c: CylinderFieldConfig) -> list[StaticObstacle]:
    # lattice sites inside the corridor, away from the walls by the jitter and a radius
    margin = c.jitter + c.radius_max
    xs = np.arange(c.spacing / 2, c.length, c.spacing)
    ys = np.arange(-c.width / 2 + c.spacing / 2, c.width / 2 - margin + 1e-9, c.spacing)
    ys = ys[(ys >= -c.width / 2 + margin)]
    sites = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)
    centres = sites + rng.uniform(-c.jitter, c.jitter, sites.shape)
    radii = rng.uniform(c.radius_min, c.radius_max, len(sites))
    keep = rng.random(len(sites)) >= c.empty_fraction
    goal = np.array([c.length, 0.0])
    keep &= np.hypot(*centres.T) - radii > c.clear_radius
    keep &= np.hypot(*(centres - goal).T) - radii > c.clear_radius
    return [StaticObstacle(tuple(p), float(r)) for p, r in zip(centres[keep], radii[keep])]


def shortest_path_length(scenario: Scenario, robot_radius: float, resolution: float = 0.05
                         ) -> float:
    """Length of the shortest collision-free path from the start to the goal, m.

    On the occupancy grid of the scenario's static discs and walls inflated by
    ``robot_radius`` (cell centres, :meth:`OccupancyGrid.from_scenario`): Dijkstra on the
    8-connected free cells (:func:`formulations.grid_paths.shortest_grid_path`), then
    line-of-sight shortcutting pulled taut (:func:`~formulations.grid_paths.shortcut_path`,
    :func:`~formulations.grid_paths.taut_path`), from the exact start to the exact goal.
    ``inf`` when no path exists.
    """
    require_number("robot_radius", robot_radius, lo=0.0, hi=1e4)
    grid = OccupancyGrid.from_scenario(scenario, resolution, inflation=robot_radius)
    start, goal = np.array(scenario.start[:2]), np.array(scenario.goal)
    s_cell, g_cell = (tuple(int(v) for v in grid.cell_of(p)) for p in (start, goal))
    h, w = grid.shape
    for r, col in (s_cell, g_cell):
        if not (0 <= r < h and 0 <= col < w) or grid.occupied[r, col]:
            return math.inf
    cells, length = shortest_grid_path(grid.free, s_cell, g_cell)
    if not math.isfinite(length):
        return math.inf
    uv = np.vstack((grid.to_grid(start), cells[:, ::-1] + 0.5, grid.to_grid(goal)))
    uv = taut_path(grid.free, shortcut_path(grid.free, uv))
    return float(cumulative_length(uv)[-1]) * grid.resolution


def optimal_time(scenario: Scenario, robot_radius: float, v_max: float,
                 resolution: float = 0.05) -> float:
    """OT = :func:`shortest_path_length` / v_max, s (``inf`` when there is no path)."""
    require_number("v_max", v_max, lo=0.0, lo_open=True, hi=1e4)
    return shortest_path_length(scenario, robot_radius, resolution) / v_max


def passage_grid(scenario: Scenario, config: CylinderFieldConfig | None = None
                 ) -> OccupancyGrid:
    """The occupancy grid a field is accepted on: ``config.resolution`` cells, discs and walls
    inflated by :attr:`CylinderFieldConfig.passage_inflation`.

    Every point of a free cell keeps the robot's disc ``passage_margin`` clear of every disc
    and wall, so a chain of free cells (8-connected: diagonal neighbours share a corner, which
    belongs to both squares) holds a continuous path with that clearance, and so does every
    line-of-sight segment through free cells only. Use it with ``GlobalPlanner(grid,
    robot_radius=0)``: the inflation is in the map.
    """
    c = CylinderFieldConfig() if config is None else config
    return OccupancyGrid.from_scenario(scenario, c.resolution, inflation=c.passage_inflation)


def _passable(grid: OccupancyGrid, start, goal) -> bool:
    """Start and goal in free cells of one 8-connected component (cheaper than a path)."""
    from scipy.ndimage import label

    h, w = grid.shape
    cells = [tuple(int(v) for v in grid.cell_of(np.asarray(p, float))) for p in (start, goal)]
    if any(not (0 <= r < h and 0 <= col < w) or grid.occupied[r, col] for r, col in cells):
        return False
    labels, _ = label(grid.free, structure=np.ones((3, 3), bool))
    return bool(labels[cells[0]] == labels[cells[1]])


def field_optimal_time(scenario: Scenario, config: CylinderFieldConfig | None = None
                       ) -> float:
    """OT of a cylinder field, s: the shortest path on :func:`passage_grid` (the grid that
    accepted it) divided by ``v_max`` -- the fastest a robot keeping ``passage_margin`` can
    go, to within the grid's resolution. ``inf`` when there is no such path."""
    c = CylinderFieldConfig() if config is None else config
    return optimal_time(scenario, c.passage_inflation, c.v_max, c.resolution)


def cylinder_field(seed: int, config: CylinderFieldConfig | None = None, *,
                   max_draws: int = 200) -> Scenario:
    """The cylinder field of ``seed`` (deterministic: the same seed gives the same scene).

    Draws from ``numpy.random.default_rng(seed)`` until a field is passable on
    :func:`passage_grid`, i.e. has a continuous path keeping ``robot_radius +
    passage_margin`` from every cylinder and wall (at most ``max_draws`` draws; with the
    defaults about one draw in five is). The step cap is ``time_factor · OT / dt`` with OT
    from :func:`field_optimal_time`; the description records OT.

    Raises
    ------
    PathPlanningError
        When no draw had a path (a configuration too dense for the robot).
    """
    c = CylinderFieldConfig() if config is None else config
    if not isinstance(c, CylinderFieldConfig):
        raise ConfigurationError(f"config must be a CylinderFieldConfig, got {config!r}")
    seed = require_int("seed", seed, lo=0)
    max_draws = require_int("max_draws", max_draws, lo=1)
    rng = np.random.default_rng(seed)
    for draw in range(max_draws):
        scene = Scenario(
            name=f"cylinder_field_{seed}", bounds=c.bounds, start=(0.0, 0.0, 0.0),
            goal=(c.length, 0.0), obstacles=_draw(rng, c), walls=c.walls,
            goal_tolerance=c.goal_tolerance, dt=c.dt, max_steps=1)
        if not _passable(passage_grid(scene, c), scene.start[:2], scene.goal):
            continue
        ot = field_optimal_time(scene, c)
        if math.isfinite(ot):
            return scene.replace(
                max_steps=max(1, int(math.ceil(c.time_factor * ot / c.dt))),
                description=(f"cylinder field, seed {seed} (draw {draw}): "
                             f"{len(scene.obstacles)} cylinders, walled on three sides; "
                             f"OT = {ot:.3f} s for a robot of radius {c.robot_radius:g} m "
                             f"keeping {c.passage_margin:g} m at {c.v_max:g} m/s"))
    raise PathPlanningError(f"no cylinder field with a path for seed {seed} in {max_draws} "
                            "draws: the configuration is too dense for the robot")


def traversal_score(success, time, optimal_time):
    """``success · OT / clip(T, 2·OT, 8·OT)``, elementwise (numbers or arrays).

    Parameters
    ----------
    success : bool or array of bool
    time : float or array
        Episode time T, s (ignored where ``success`` is False).
    optimal_time : float or array
        OT, s (> 0, finite).

    Examples
    --------
    >>> traversal_score(True, 10.0, 10.0), traversal_score(True, 40.0, 10.0)
    (0.5, 0.25)
    >>> traversal_score(True, 1e3, 10.0), traversal_score(False, 10.0, 10.0)
    (0.125, 0.0)
    """
    ot = np.asarray(optimal_time, dtype=float)
    if np.any(~np.isfinite(ot) | (ot <= 0)):
        raise ConfigurationError(f"optimal_time must be finite and > 0 s, got {optimal_time!r}")
    t = np.asarray(time, dtype=float)
    ok = np.asarray(success, dtype=bool)
    score = np.where(ok, ot / np.clip(np.where(ok, t, ot), 2 * ot, 8 * ot), 0.0)
    return float(score) if score.ndim == 0 else score


def episode_traversal_score(log, optimal_time: float) -> float:
    """:func:`traversal_score` of an :class:`~edwa_opt.simulator.EpisodeLog`: T is its final
    time, success its outcome ``"goal"``."""
    return traversal_score(log.success, float(log.times[-1]), optimal_time)
