"""edwa-opt: DWA, EDWA and NMPC local planners as optimisation problems, on equal footing.

The public API::

    from edwa_opt import make_planner, simulate, get_fixture, RobotLimits
    scene = get_fixture("paper_scene_1")
    log = simulate(make_planner("edwa"), scene)
"""

from .conformance import ConformanceReport, PlannerConformanceError, check_planner
from .errors import (ConfigurationError, InputError, OptionalDependencyError, ScenarioFileError,
                     UnknownNameError)
from .metrics import (METRICS, OMEGA_CHANGE_THRESHOLD, V_CHANGE_THRESHOLD, EnergyModel,
                      compute_time_stats, dramatic_changes, energy, episode_metrics,
                      mean_abs_change, min_clearance, omega_std, path_length, xi)
from .fixtures import (FIXTURES, classic, get_fixture, paper_scene_1, paper_scene_2,
                       program_population, program_scene, program_scene_1, program_scene_2,
                       random_scene)
from .obstacles import (BouncingObstacle, LinearObstacle, ObstacleField, StaticObstacle,
                        WaypointObstacle)
from .protocol import Observation, Planner, PlanResult, PlanStatus
from .presets import (DEFAULT_PRESET, PAPER, PRINTED_VALUES, ROBUST, Preset, available_presets,
                      get_preset, register_preset)
from .registry import (PlannerSpec, available_planners, make_config, make_planner,
                       make_planner_from_config, planner_spec, register_planner,
                       resolve_config, resolved_config, unregister_planner)
from .robot import PAPER_ROBOT, RobotLimits
from .scenario import Scenario, load_scenario, save_scenario
from .simulator import EpisodeLog, observe, simulate
# Registers the "sudden" obstacle kind, so scenario files that use it load without extra imports.
from .sudden_obstacle import SuddenObstacle

__version__ = "0.1.0"

# Navigation (edwa_opt.navigation) imports scipy's graph routines: its names are loaded from
# the subpackage when first used (``from edwa_opt import navigate``), not with edwa_opt.
_NAVIGATION_NAMES = (
    "OccupancyGrid", "RangeSensor", "SensorObserver", "GlobalPlanner", "NavigationConfig",
    "PathFollowingPlanner", "ReplanEvent", "NavigationExperiment", "NavigationResult",
    "NAVIGATION_FIXTURES", "get_navigation_fixture", "navigate", "run_navigation",
    "NAVIGATION_METRICS", "navigation_metrics",
)


def __getattr__(name: str):
    if name in _NAVIGATION_NAMES:
        from . import navigation

        return getattr(navigation, name)
    raise AttributeError(f"module 'edwa_opt' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_NAVIGATION_NAMES))

__all__ = [
    "check_planner", "ConformanceReport", "PlannerConformanceError",
    "SuddenObstacle",
    "ConfigurationError", "InputError", "OptionalDependencyError", "ScenarioFileError",
    "UnknownNameError", "FIXTURES", "classic", "get_fixture", "paper_scene_1", "paper_scene_2",
    "random_scene", "program_scene", "program_population", "program_scene_1", "program_scene_2",
    "BouncingObstacle", "LinearObstacle", "ObstacleField", "StaticObstacle", "WaypointObstacle",
    "Observation", "Planner", "PlanResult", "PlanStatus", "PlannerSpec", "available_planners",
    "make_config", "make_planner", "planner_spec", "register_planner", "unregister_planner",
    "make_planner_from_config", "resolve_config", "resolved_config", "Preset", "PAPER", "PRINTED_VALUES", "ROBUST",
    "DEFAULT_PRESET", "available_presets",
    "get_preset", "register_preset",
    "PAPER_ROBOT", "RobotLimits", "Scenario", "load_scenario", "save_scenario", "EpisodeLog",
    "observe", "simulate", "METRICS", "OMEGA_CHANGE_THRESHOLD", "V_CHANGE_THRESHOLD",
    "EnergyModel", "compute_time_stats", "dramatic_changes", "energy", "episode_metrics",
    "mean_abs_change", "min_clearance", "omega_std", "path_length", "xi",
    *_NAVIGATION_NAMES,
]
