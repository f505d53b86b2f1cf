"""Final heading at the goal: Scenario.goal_heading, the simulator's goal test and the
GoalAlignment wrapper (issue 12 item 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt import make_planner, simulate
from edwa_opt.errors import ConfigurationError
from edwa_opt.goal_alignment import GoalAlignment, GoalAlignmentConfig
from edwa_opt.protocol import Observation, PlanStatus
from edwa_opt.scenario import Scenario, load_scenario, save_scenario

# The wrapper on its own: under the robust default the recovery's rotation may align the robot
PRESET = "printed-values"


def _open(goal_heading=None, **kw):
    return Scenario(name="open", bounds=(-1, 6, -3, 3), start=(0, 0, 0), goal=(4, 0),
                    goal_tolerance=0.1, goal_heading=goal_heading, max_steps=400, **kw)


def test_at_goal_checks_the_heading_when_asked():
    s = _open(goal_heading=math.pi / 2, goal_heading_tolerance=0.1)
    assert s.at_goal([4.05, 0, math.pi / 2 + 0.09])
    assert s.at_goal([4.05, 0, math.pi / 2 - 2 * math.pi])     # wrapped
    assert not s.at_goal([4.05, 0, 0.0])
    assert not s.at_goal([4.2, 0, math.pi / 2])
    assert _open().at_goal([4.05, 0, 3.0])                        # no heading asked


def test_scenario_file_keeps_the_goal_heading(tmp_path):
    s = _open(goal_heading=1.0, goal_heading_tolerance=0.2)
    assert load_scenario(save_scenario(s, tmp_path / "s.json")) == s
    assert "goal_heading" not in _open().to_dict()


def test_bad_heading_tolerance_is_rejected():
    with pytest.raises(ConfigurationError, match="goal_heading_tolerance"):
        _open(goal_heading=0.0, goal_heading_tolerance=0.0)


def test_without_alignment_the_episode_does_not_end_at_the_position():
    s = _open(goal_heading=math.pi / 2)
    log = simulate(make_planner("dwa", preset=PRESET, approach_radius=1.0), s, max_steps=200)
    d = np.hypot(*(log.states[:, :2] - s.goal).T)
    assert d.min() <= 0.1 and log.outcome != "goal"


@pytest.mark.parametrize("heading", [math.pi / 2, -math.pi, -2.5])
def test_alignment_turns_in_place_to_the_heading(heading):
    s = _open(goal_heading=heading, goal_heading_tolerance=0.05)
    p = GoalAlignment(make_planner("dwa", preset=PRESET, approach_radius=1.0))
    log = simulate(p, s)
    assert log.success and log.n_violations == 0
    final = log.states[-1]
    assert abs(math.remainder(final[2] - heading, 2 * math.pi)) <= 0.05
    assert np.hypot(*(final[:2] - s.goal)) <= 0.1


def test_alignment_passes_through_without_a_goal_heading():
    inner = make_planner("dwa", preset=PRESET)
    obs = Observation(state=[3.95, 0, 0, 0, 0], goal=[4, 0], start=[0, 0])
    a, b = inner.plan(obs), GoalAlignment(inner).plan(obs)
    np.testing.assert_array_equal(a.command, b.command)


def test_alignment_command_is_inside_the_window_and_brakes():
    p = GoalAlignment(make_planner("dwa", preset=PRESET), GoalAlignmentConfig(xy_tolerance=0.08))
    obs = Observation(state=[3.97, 0, 0, 0.3, 0], goal=[4, 0], start=[0, 0], goal_heading=3.0)
    r = p.plan(obs)
    assert r.status is PlanStatus.OK and r.info["goal_alignment"]
    assert r.command[0] == pytest.approx(0.0) and r.command[1] == pytest.approx(0.4)


def test_observation_rejects_a_non_finite_heading():
    from edwa_opt.errors import InputError
    with pytest.raises(InputError, match="goal_heading"):
        Observation(state=[0] * 5, goal=[1, 0], start=[0, 0], goal_heading=math.nan)
