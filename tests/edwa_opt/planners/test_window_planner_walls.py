"""The window planners read the observation's walls: a walled corridor without contact."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from edwa_opt import make_planner, simulate
from edwa_opt.obstacles import StaticObstacle
from edwa_opt.scenario import Scenario
from edwa_opt.simulator import observe

# A corridor 1.6 m wide, closed behind the start; the robot starts heading at the upper wall
# and a disc next to the lower wall makes it pass close to the upper one.
CORRIDOR = Scenario(
    name="walled_corridor", bounds=(-1.0, 11.0, -2.0, 2.0), start=(0.0, -0.3, 0.5),
    goal=(9.0, 0.3), obstacles=[StaticObstacle((4.0, -0.35), 0.3)],
    walls=[[[-1.0, -0.8], [10.0, -0.8]], [[-1.0, 0.8], [10.0, 0.8]], [[-1.0, -0.8], [-1.0, 0.8]]],
    max_steps=600)


def _blind(scenario, state, t):
    """The ground truth without the walls (what the planners saw before they read walls)."""
    return dataclasses.replace(observe(scenario, state, t), walls=np.zeros((0, 2, 2)))


@pytest.mark.parametrize("name", ["dwa", "edwa-error"])
def test_walled_corridor_reaches_the_goal_without_wall_contact(name):
    log = simulate(make_planner(name), CORRIDOR)
    assert log.outcome == "goal"
    assert float(log.clearance.min()) > 0.0      # discs and walls: never touched
    blind = simulate(make_planner(name), CORRIDOR, observer=_blind)
    assert blind.outcome == "collision"          # the walls are what keeps it off them


def test_planner_result_reports_the_wall_clearance():
    planner = make_planner("dwa")
    obs = observe(CORRIDOR, CORRIDOR.start_state, 0.0)
    res = planner.plan(obs).info["search"]
    blind = planner.plan(_blind(CORRIDOR, CORRIDOR.start_state, 0.0)).info["search"]
    assert np.all(res.min_gap <= blind.min_gap)
    assert np.any(res.min_gap < blind.min_gap)
