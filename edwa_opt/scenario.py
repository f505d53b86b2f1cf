"""Scenarios: map bounds, start, goal, obstacles, control period and step cap; TOML/JSON files."""

from __future__ import annotations

import json
import math
import tomllib
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from formulations.walls import as_walls, map_bounds_walls

from .errors import ConfigurationError, ScenarioFileError
from .obstacles import ObstacleField, obstacle_from_dict
from .validation import require_in_workspace, require_int, require_number

__all__ = ["Scenario", "load_scenario", "save_scenario"]


def _floats(name: str, value, n: int) -> tuple[float, ...]:
    try:
        out = tuple(float(c) for c in value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be {n} numbers, got {value!r}") from None
    if len(out) != n or not all(math.isfinite(c) for c in out):
        raise ConfigurationError(f"{name} must be {n} finite numbers, got {value!r}")
    require_in_workspace(name, out)
    return out


@dataclass(frozen=True, slots=True)
class Scenario:
    """One closed-loop episode's world.

    Parameters
    ----------
    name : str
        Identifier (fixture name or file stem).
    bounds : (xmin, xmax, ymin, ymax)
        Map extent, m. Bouncing obstacles stay inside it (straight-line ones may leave it); the
        robot is not confined to it unless ``bounds_as_walls``.
    start : (x, y, θ)
        Initial pose, m, m, rad.
    goal : (x, y)
        Goal position, m.
    obstacles : ObstacleField or sequence of Obstacle
    start_velocity : (v, ω)
        Initial linear and angular velocity, m/s and rad/s.
    goal_tolerance : float
        The goal counts as reached within this distance, m (> 0).
    dt : float
        Control period, s (> 0).
    max_steps : int
        Step cap (≥ 1): the episode is truncated after this many control periods.
    description : str
        Free text: how the scene was built and why.
    walls : sequence of ((ax, ay), (bx, by))
        Static line-segment walls, m (see :mod:`formulations.walls`); stored as a tuple of
        pairs of points. The simulator counts a robot disc touching or crossing one as a
        collision. No walls by default (the paper's map has none).
    bounds_as_walls : bool
        True: the map's four edges are walls too (:func:`formulations.walls.map_bounds_walls`),
        appended to ``walls`` in :attr:`wall_array`, so that the planners see them (the
        observation's walls), the simulator counts touching them as a collision and the
        occupancy grid of :meth:`~edwa_opt.navigation.OccupancyGrid.from_scenario` marks them.
        False by default (the paper's robot is not confined to the map). Stored in files as
        the flag, not as four extra walls.
    allow_blocked : bool
        False (the default): a start inside an obstacle's disc at t = 0, or a goal inside a
        static obstacle's disc, is a :class:`ConfigurationError` (the episode would collide at
        step 0 or time out next to the disc). True: a :class:`UserWarning` instead, for users
        who mean to test such a goal. The check treats the robot as a point: discs that merely
        touch the robot's own radius are the planners' business.

    Raises
    ------
    ConfigurationError
        For a field outside its range, coordinates beyond the workspace limit
        (:data:`edwa_opt.validation.WORKSPACE_LIMIT`), or a blocked start or goal.
    """

    name: str
    bounds: tuple[float, float, float, float]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    obstacles: ObstacleField = field(default_factory=ObstacleField)
    start_velocity: tuple[float, float] = (0.0, 0.0)
    goal_tolerance: float = 0.5
    dt: float = 0.1
    max_steps: int = 1000
    description: str = ""
    walls: tuple = ()
    allow_blocked: bool = False
    bounds_as_walls: bool = False
    goal_heading: float | None = None
    goal_heading_tolerance: float = 0.1

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigurationError(f"name must be a non-empty string, got {self.name!r}")
        b = _floats("bounds", self.bounds, 4)
        if not (b[0] < b[1] and b[2] < b[3]):
            raise ConfigurationError(f"bounds must satisfy xmin < xmax and ymin < ymax, got {b}")
        object.__setattr__(self, "bounds", b)
        object.__setattr__(self, "start", _floats("start", self.start, 3))
        object.__setattr__(self, "goal", _floats("goal", self.goal, 2))
        object.__setattr__(self, "start_velocity", _floats("start_velocity", self.start_velocity, 2))
        if not isinstance(self.obstacles, ObstacleField):
            object.__setattr__(self, "obstacles", ObstacleField(self.obstacles))
        require_number("goal_tolerance", self.goal_tolerance, lo=0.0, lo_open=True)
        require_number("dt", self.dt, lo=0.0, lo_open=True, hi=10.0)
        if self.goal_heading is not None:
            object.__setattr__(self, "goal_heading",
                               require_number("goal_heading", self.goal_heading))
        object.__setattr__(self, "goal_heading_tolerance",
                           require_number("goal_heading_tolerance", self.goal_heading_tolerance,
                                          lo=0.0, lo_open=True, hi=math.pi))
        object.__setattr__(self, "max_steps", require_int("max_steps", self.max_steps, lo=1))
        try:
            walls = as_walls(self.walls)
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(f"walls: {exc}") from None
        require_in_workspace("walls", walls)
        object.__setattr__(self, "walls", tuple(tuple(tuple(float(c) for c in p) for p in w)
                                                for w in walls))
        if not isinstance(self.bounds_as_walls, bool):
            raise ConfigurationError(f"bounds_as_walls must be True or False, got "
                                     f"{self.bounds_as_walls!r}")
        if not isinstance(self.allow_blocked, bool):
            raise ConfigurationError(f"allow_blocked must be True or False, got "
                                     f"{self.allow_blocked!r}")
        self._check_blocked()

    def _check_blocked(self) -> None:
        """Start inside any disc at t = 0, or goal inside a static disc: error or warning."""
        if not len(self.obstacles):
            return
        centers = self.obstacles.positions([0.0])[0]
        radii = self.obstacles.radii
        static = ~self.obstacles.moving_mask
        problems = []
        for what, point, mask in (("start", self.start[:2], np.ones_like(static)),
                                  ("goal", self.goal, static)):
            inside = mask & (np.hypot(*(centers - np.asarray(point)).T) < radii)
            if np.any(inside):
                i = int(np.flatnonzero(inside)[0])
                problems.append(f"{what} {tuple(point)} lies inside obstacles[{i}] (centre "
                                f"{tuple(centers[i].tolist())}, radius {radii[i]:g})")
        if not problems:
            return
        message = "; ".join(problems)
        if self.allow_blocked:
            warnings.warn(f"scenario {self.name!r}: {message} (allow_blocked=True)",
                          UserWarning, stacklevel=4)
        else:
            raise ConfigurationError(f"{message}; pass allow_blocked=True to run it anyway")

    @property
    def wall_array(self) -> np.ndarray:
        """Every wall as an array of shape (N, 2, 2), m: ``walls``, then the map's four edges
        when ``bounds_as_walls``."""
        walls = as_walls(self.walls)
        if self.bounds_as_walls:
            walls = np.concatenate((walls, map_bounds_walls(*self.bounds)))
        return walls

    @property
    def has_walls(self) -> bool:
        """True when :attr:`wall_array` is not empty."""
        return bool(self.walls) or self.bounds_as_walls

    def at_goal(self, pose) -> bool:
        """Whether ``pose`` (x, y[, θ]) reaches the goal: within ``goal_tolerance`` and, with a
        ``goal_heading``, with θ within ``goal_heading_tolerance`` of it (wrapped)."""
        pose = np.asarray(pose, dtype=float).reshape(-1)
        if math.hypot(pose[0] - self.goal[0], pose[1] - self.goal[1]) > self.goal_tolerance:
            return False
        if self.goal_heading is None:
            return True
        err = math.remainder(float(pose[2]) - self.goal_heading, 2 * math.pi)
        return abs(err) <= self.goal_heading_tolerance

    @property
    def start_xy(self) -> np.ndarray:
        return np.array(self.start[:2])

    @property
    def goal_xy(self) -> np.ndarray:
        return np.array(self.goal)

    @property
    def start_state(self) -> np.ndarray:
        """Initial (x, y, θ, v, ω)."""
        return np.array(self.start + self.start_velocity)

    def replace(self, **changes) -> "Scenario":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    # -- files ----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "description": self.description,
            "bounds": list(self.bounds),
            "start": list(self.start),
            "start_velocity": list(self.start_velocity),
            "goal": list(self.goal),
            "goal_tolerance": self.goal_tolerance,
            "dt": self.dt,
            "max_steps": self.max_steps,
            "obstacles": self.obstacles.to_list(),
            # only when there are walls: files of wall-less scenes stay as they were
            **({"walls": [[list(p) for p in w] for w in self.walls]} if self.walls else {}),
            **({"allow_blocked": True} if self.allow_blocked else {}),
            **({"bounds_as_walls": True} if self.bounds_as_walls else {}),
            **({"goal_heading": self.goal_heading,
                "goal_heading_tolerance": self.goal_heading_tolerance}
               if self.goal_heading is not None else {}),
        }

    @classmethod
    def from_dict(cls, data: dict, *, source: str = "<dict>") -> "Scenario":
        """Build a scenario from :meth:`to_dict` output; errors name ``source`` and the field."""
        if not isinstance(data, dict):
            raise ScenarioFileError(f"{source}: expected a table of scenario fields")
        allowed = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise ScenarioFileError(f"{source}: unknown field(s) {unknown}; valid: {sorted(allowed)}")
        missing = sorted({"name", "bounds", "start", "goal"} - set(data))
        if missing:
            raise ScenarioFileError(f"{source}: missing field(s) {missing}")
        kwargs = dict(data)
        raw_obs = kwargs.pop("obstacles", [])
        if not isinstance(raw_obs, list):
            raise ScenarioFileError(f"{source}: field 'obstacles' must be a list of tables")
        obs = []
        for i, item in enumerate(raw_obs):
            try:
                obs.append(obstacle_from_dict(item))
            except ConfigurationError as exc:
                raise ScenarioFileError(f"{source}: field 'obstacles[{i}]': {exc}") from None
        try:
            return cls(obstacles=ObstacleField(obs), **kwargs)
        except ConfigurationError as exc:
            raise ScenarioFileError(f"{source}: {exc}") from None


def save_scenario(scenario: Scenario, path) -> Path:
    """Write a scenario to ``path`` as TOML (``.toml``) or JSON (``.json``)."""
    path = Path(path)
    data = scenario.to_dict()
    if path.suffix == ".toml":
        import tomli_w

        path.write_text(tomli_w.dumps(data), encoding="utf-8")
    elif path.suffix == ".json":
        path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    else:
        raise ScenarioFileError(f"{path}: scenario files must end in .toml or .json")
    return path


def load_scenario(path) -> Scenario:
    """Read a scenario written by :func:`save_scenario` (or by hand).

    Raises
    ------
    ScenarioFileError
        When the file is missing, cannot be parsed, or a field is missing or invalid; the
        message names the file and the field.
    """
    path = Path(path)
    if path.suffix not in (".toml", ".json"):
        raise ScenarioFileError(f"{path}: scenario files must end in .toml or .json")
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioFileError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ScenarioFileError(f"{path}: not UTF-8 text (byte {exc.start}: "
                                f"{exc.reason})") from None
    try:
        data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ScenarioFileError(f"{path}: not valid {path.suffix[1:].upper()}: {exc}") from None
    return Scenario.from_dict(data, source=str(path))
