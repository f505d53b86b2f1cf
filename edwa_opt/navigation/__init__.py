"""Map-based navigation: a global path on an occupancy grid, followed by any local planner.

The paper's Section 5 set-up, one module per part, each importing only those below it:

- :mod:`~edwa_opt.navigation.occupancy`: :class:`OccupancyGrid`, the static map;
- :mod:`~edwa_opt.navigation.sensor`: :class:`RangeSensor` and :class:`SensorObserver`, the
  local planner's only obstacle information in sensor mode;
- :mod:`~edwa_opt.navigation.global_path`: :class:`GlobalPlanner`, the global path (clearance-aware
  by default, the shortest with ``clearance_weight=0``);
- :mod:`~edwa_opt.navigation.path_following`: :class:`NavigationConfig`,
  :class:`PathFollowingPlanner` (the moving sub-goal, re-planning) and :class:`ReplanEvent`;
- :mod:`~edwa_opt.navigation.experiment`: :class:`NavigationExperiment`;
- :mod:`~edwa_opt.navigation.fixtures`: the named experiments (:data:`NAVIGATION_FIXTURES`);
- :mod:`~edwa_opt.navigation.episode`: :func:`navigate`, :func:`run_navigation` and
  :class:`NavigationResult`;
- :mod:`~edwa_opt.navigation.metrics`: :func:`navigation_metrics` and the path-relative metrics.
"""

from .episode import NavigationResult, navigate, run_navigation
from .experiment import NavigationExperiment
from .fixtures import (NAVIGATION_FIXTURES, SECTION5_ROBOT, corridor_map, corridor_sudden_obstacle,
                       get_navigation_fixture)
from .global_path import GlobalPlanner
from .metrics import (NAVIGATION_METRICS, heading_variation, moving_obstacle_gap,
                      navigation_metrics, path_deviation, path_progress, progress_loss)
from .occupancy import OccupancyGrid
from .path_following import NavigationConfig, PathFollowingPlanner, ReplanEvent
from .sensor import RangeSensor, SensorObserver

__all__ = [
    "OccupancyGrid", "RangeSensor", "SensorObserver", "GlobalPlanner", "NavigationConfig",
    "PathFollowingPlanner", "ReplanEvent", "NavigationExperiment", "NAVIGATION_FIXTURES",
    "SECTION5_ROBOT", "corridor_map", "corridor_sudden_obstacle", "get_navigation_fixture",
    "NavigationResult", "navigate", "run_navigation", "NAVIGATION_METRICS", "progress_loss",
    "heading_variation", "moving_obstacle_gap", "navigation_metrics", "path_deviation",
    "path_progress",
]
