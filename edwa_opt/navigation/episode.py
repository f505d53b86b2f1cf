"""Global path plus local planner: the paper's Section 5 set-up.

A global planner finds a path on the occupancy grid inflated by the robot's radius (Dijkstra on
the 8-connected grid with a cost that rises near obstacles, so the path keeps to the middle of
gaps, then shortcutting that keeps that clearance, see :mod:`formulations.clearance_paths`;
the shortest path with ``NavigationConfig.clearance_weight=0``); any registered local planner
follows it through a *moving sub-goal* ``lookahead`` metres ahead of the robot along the path;
the global path is planned again from where the robot is when it is blocked (no progress, or
the local planner reports no admissible command for several steps) or when an avoidance
manoeuvre has taken it off the path.

In sensor mode the local planner's only obstacle information is a range sensor's returns
(:class:`~edwa_opt.navigation.sensor.SensorObserver`), while the simulator checks collisions against the
ground truth: the grid's cells and the scenario's (moving) obstacles.

Entry points: :func:`navigate` (full record: episode log, global paths, re-plans, sub-goals) and
:func:`run_navigation` (the :class:`~edwa_opt.simulator.EpisodeLog` only, for the CLI).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConfigurationError
from ..simulator import EpisodeLog, simulate
from .experiment import NavigationExperiment
from .fixtures import get_navigation_fixture
from .path_following import PathFollowingPlanner, ReplanEvent

__all__ = ["NavigationResult", "navigate", "run_navigation"]


@dataclass(frozen=True, slots=True, eq=False)
class NavigationResult:
    """A navigation episode: the simulator's log, every global (re-)plan, and the sub-goal
    given to the local planner at each step (shape (n, 2))."""

    log: EpisodeLog
    events: tuple[ReplanEvent, ...]
    subgoals: np.ndarray

    @property
    def initial_path(self) -> np.ndarray:
        return self.events[0].path

    @property
    def n_replans(self) -> int:
        return sum(1 for e in self.events[1:] if e.succeeded)


def _experiment(experiment) -> NavigationExperiment:
    if isinstance(experiment, str):
        return get_navigation_fixture(experiment)
    if not isinstance(experiment, NavigationExperiment):
        raise ConfigurationError(
            f"experiment must be a NavigationExperiment or a fixture name, got {experiment!r}")
    return experiment


def navigate(planner, experiment, *, max_steps: int | None = None,
             record_predictions: bool = False, **planner_options) -> NavigationResult:
    """Run a local planner along a global path on a navigation experiment.

    Parameters
    ----------
    planner : str or Planner
        A registered planner's name (built with the experiment's robot and
        ``planner_options``) or a planner object.
    experiment : NavigationExperiment or str
        An experiment or the name of one in :data:`~edwa_opt.navigation.fixtures.NAVIGATION_FIXTURES`.
    max_steps : int, optional
        Overrides the scenario's step cap.
    record_predictions : bool
        Keep each step's predicted trajectory in the log.

    Returns
    -------
    NavigationResult

    Raises
    ------
    PathPlanningError
        Before any simulation, when the start or goal lies in an obstacle or off the map or
        the goal is unreachable.
    """
    exp = _experiment(experiment)
    scenario = exp.scenario
    gp = exp.global_planner()
    path = gp.plan(scenario.start[:2], scenario.goal)
    if isinstance(planner, str):
        local = exp.build_planner(planner, **planner_options)
    elif planner_options:
        raise ConfigurationError("planner options apply only when the planner is given by name")
    else:
        local = planner
    cfg = exp.navigation if exp.sensor is not None else replace(exp.navigation, map_obstacles=True)
    follower = PathFollowingPlanner(local, gp, cfg, path=path)
    log = simulate(follower, scenario, exp.robot, max_steps=max_steps,
                   record_predictions=record_predictions, observer=exp.observer(),
                   extra_clearance=exp.grid.swept_clearance)
    return NavigationResult(log=log, events=tuple(follower.events),
                            subgoals=np.array(follower.subgoals).reshape(-1, 2))


def run_navigation(planner, experiment, **options) -> EpisodeLog:
    """:func:`navigate`'s episode log only (what ``edwa-opt run`` needs)."""
    return navigate(planner, experiment, **options).log
