"""Helpers shared by the navigation tests: a recording planner and a small room."""

from __future__ import annotations

from edwa_opt import Scenario, available_planners
from edwa_opt.navigation import NavigationConfig, NavigationExperiment
from edwa_opt.navigation.occupancy import OccupancyGrid
from edwa_opt.robot import RobotLimits


# Planners that avoid obstacles (goal-seeking drives straight at the goal by design) and are
# meant to reach the goal. The NMPC objective variants are comparison partners measured by the
# experiments, not navigators: nmpc-window optimises EDWA's G as it is (no progress reward; it
# times out on the fixtures) and nmpc-smooth trades reaching for smooth commands.
OBJECTIVE_VARIANTS = ("nmpc-window", "nmpc-smooth")
AVOIDING = tuple(name for name in available_planners()
                 if name != "goal-seeking" and name not in OBJECTIVE_VARIANTS)


class Recorder:
    """Delegates to a planner and keeps every observation it is given."""

    def __init__(self, inner):
        self.inner, self.name, self.robot = inner, inner.name, inner.robot
        if hasattr(inner, "dt"):
            self.dt = inner.dt
        self.observations = []

    def reset(self, observation=None):
        self.inner.reset(observation)

    def plan(self, observation):
        self.observations.append(observation)
        return self.inner.plan(observation)


def room(goal=(4.5, 1.0), start=(0.5, 1.0), rectangles=(), sensor=None, **nav):
    grid = OccupancyGrid.from_rectangles((0, 5, 0, 2), 0.05, rectangles, border=0.1)
    sc = Scenario("room", (0, 5, 0, 2), (*start, 0.0), goal, dt=0.1, max_steps=300)
    return NavigationExperiment("room", grid, sc,
                                RobotLimits.paper().replace(radius=0.2, v_max=0.5),
                                sensor=sensor, navigation=NavigationConfig(**nav))
