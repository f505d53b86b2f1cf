"""A map-based navigation experiment: the map, the scenario, the robot, its sensor and how
the global path is followed (what :func:`~edwa_opt.navigation.navigate` runs)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from ..registry import make_planner, planner_spec
from ..robot import RobotLimits
from ..scenario import Scenario
from ..simulator import observe
from .global_path import GlobalPlanner
from .occupancy import OccupancyGrid
from .path_following import NavigationConfig
from .sensor import RangeSensor, SensorObserver

__all__ = ["NavigationExperiment"]


@dataclass(frozen=True, slots=True, eq=False)
class NavigationExperiment:
    """A map-based navigation episode.

    Parameters
    ----------
    name : str
    grid : OccupancyGrid
        The static world: the ground truth for collisions and the robot's map.
    scenario : Scenario
        Start, goal, control period, step cap and the (moving) obstacles the map does not hold.
    robot : RobotLimits
    sensor : RangeSensor or None
        The local planner's only obstacle information; without one it is given the map's
        cells near the robot and the scenario's obstacles as they are.
    navigation : NavigationConfig
    planner_defaults : Mapping[str, Any]
        Options this experiment needs from a planner built by name (:func:`navigate`), applied
        to the planners that accept them unless the caller sets them; e.g. enough NMPC
        obstacle slots for a scan's many point returns.
    description : str
    preset : str
        Preset of the planners built by name (:func:`edwa_opt.make_planner`):
        ``"printed-values"``, the setting Section 5's experiment was measured in (no
        recovery, the obstacles a snapshot unless ``prediction`` is set); ``"robust"`` for the
        library's user default.
    """

    name: str
    grid: OccupancyGrid
    scenario: Scenario
    robot: RobotLimits
    sensor: RangeSensor | None = field(default_factory=RangeSensor)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    planner_defaults: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""
    preset: str = "printed-values"

    def build_planner(self, name: str, **options):
        """The registered planner ``name`` with this experiment's robot, its
        :attr:`planner_defaults` that the planner accepts, and ``options`` over them."""
        accepted = set(planner_spec(name).option_names())
        defaults = {k: v for k, v in self.planner_defaults.items() if k in accepted}
        return make_planner(name, robot=self.robot, preset=self.preset,
                            **{**defaults, **options})

    def global_planner(self) -> GlobalPlanner:
        nav = self.navigation
        return GlobalPlanner(self.grid, self.robot.radius, margin=nav.inflation_margin,
                             smooth=nav.smooth, clearance_weight=nav.clearance_weight,
                             preferred_clearance=nav.preferred_clearance)

    def observer(self):
        """What the robot observes: the sensor's returns, or the ground truth without one."""
        if self.sensor is None:
            return observe
        return SensorObserver(self.grid, self.sensor, self.navigation.max_obstacles,
                              self.navigation.track_velocities)
