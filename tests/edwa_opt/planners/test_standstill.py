"""Status ``standstill`` (issue 12): every built-in planner family reports a resting optimum
short of the goal as such (through :func:`edwa_opt.protocol.mark_standstill`), and nothing
else. Each log is checked against the definition recomputed from what was applied, not from
what the planner said."""

from __future__ import annotations

import numpy as np
import pytest

from edwa_opt import Scenario, StaticObstacle, get_fixture, make_planner, simulate
from edwa_opt.protocol import STANDSTILL_SPEED, STANDSTILL_TURN_RATE


def _wall() -> Scenario:
    """A wall of overlapping discs across the way (x = 2, |y| ≤ 4.3), the goal behind it."""
    wall = [StaticObstacle((2.0, y), 0.3) for y in np.arange(-4.0, 4.01, 0.4)]
    return Scenario("wall", (-2, 8, -5, 5), (0.0, 0.0, 0.0), (6.0, 0.0), obstacles=wall,
                    max_steps=300, goal_tolerance=0.3)


def _dead_end() -> Scenario:
    """A corridor of discs closed across its end, the goal behind the end."""
    wall = [StaticObstacle((2.3, y), 0.3) for y in np.arange(-1.2, 1.21, 0.3)]
    wall += [StaticObstacle((x, s * 0.9), 0.3) for x in np.arange(-1.0, 2.01, 0.3)
             for s in (-1, 1)]
    return Scenario("dead-end", (-2, 8, -5, 5), (0.0, 0.0, 0.0), (6.0, 0.0), obstacles=wall,
                    max_steps=200, goal_tolerance=0.3)


def _at_rest(log) -> np.ndarray:
    """Per step, the definition from the log: command and start-of-step velocity at rest,
    the goal farther than the tolerance."""
    cmd, vel = np.abs(log.commands), np.abs(log.states[:-1, 3:5])
    rest = (np.maximum(cmd[:, 0], vel[:, 0]) <= STANDSTILL_SPEED) \
        & (np.maximum(cmd[:, 1], vel[:, 1]) <= STANDSTILL_TURN_RATE)
    far = np.hypot(*(log.states[:-1, :2] - log.goal).T) > log.goal_tolerance
    return rest & far


def _statuses_match_the_definition(log) -> np.ndarray:
    still = np.array(log.statuses) == "standstill"
    own = np.isin(log.statuses, ("ok", "standstill"))   # the planner's optimum
    np.testing.assert_array_equal(still, _at_rest(log) & own)
    return still


@pytest.mark.parametrize("planner, steps", [("edwa", 300), ("nmpc", 170)])
def test_a_robot_stopped_by_a_wall_of_discs_reports_standstill(planner, steps):
    """The paper preset's edwa and NMPC stop before the wall for good: from the first
    standstill on, every step is one, and the robot moves by no more than the rest bounds
    allow (1 mm/s, 1 mrad/s)."""
    log = simulate(make_planner(planner, preset="paper"), _wall(), max_steps=steps)
    still = _statuses_match_the_definition(log)
    assert log.outcome == "timeout" and still.any()
    k = int(np.argmax(still))
    assert still[k:].all() and k < steps - 10
    drift = (len(log.states) - 1 - k) * log.dt * max(STANDSTILL_SPEED, STANDSTILL_TURN_RATE)
    assert np.abs(log.states[k:, :3] - log.states[k, :3]).max() <= drift + 1e-12


def test_a_crawl_is_not_a_standstill():
    """The paper preset's dwa creeps into the dead end at its grid's 0.01 m/s: moving."""
    log = simulate(make_planner("dwa", preset="paper"), _dead_end())
    still = _statuses_match_the_definition(log)
    assert not still.any() and np.abs(log.commands[-20:, 0]).max() >= 0.01


@pytest.mark.parametrize("planner", ["dwa", "goal-seeking"])
def test_an_open_scene_has_no_standstill(planner):
    log = simulate(make_planner(planner, preset="printed-values"), get_fixture("paper_scene_1"))
    assert "standstill" not in log.statuses and log.outcome in ("goal", "collision")


def test_the_issues_reversing_standstill_is_reported():
    """Issue 12: a reversing robot under the affine velocity rule "reports ok while it
    commands v = 0 forever"; now it reports standstill."""
    from edwa_opt.presets import get_preset

    robot = get_preset("printed-values").robot.replace(v_min=-0.5)
    log = simulate(make_planner("dwa", robot, "printed-values"), get_fixture("paper_scene_1"),
                   max_steps=150)
    still = _statuses_match_the_definition(log)
    k = int(np.argmax(still))
    assert still[k:].all() and 150 - k > 50
