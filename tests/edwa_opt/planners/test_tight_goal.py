"""Tight goals (issue 12 item 4): with the goal approach on, every planner that reaches a
fixture's goal at its 0.5 m tolerance reaches a 0.1 m one (without it dwa stalls ~0.2 m short
and the NMPC circles), and with GoalAlignment it also ends at a requested heading."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt import get_fixture, make_planner, simulate
from edwa_opt.goal_alignment import GoalAlignment

FIXTURES = ("paper_scene_1", "paper_scene_2", "classic", "program_scene_1", "program_scene_2")
PRESET = "printed-values"   # the approach is its only change (the robust preset has it on)


def _check(planner: str, fixture: str, heading: float | None = None) -> None:
    scenario = get_fixture(fixture)
    if not simulate(make_planner(planner, preset=PRESET), scenario).success:
        pytest.skip(f"{planner} does not reach {fixture}'s goal at its own tolerance either")
    tight = scenario.replace(goal_tolerance=0.1, goal_heading=heading)
    p = make_planner(planner, preset=PRESET, approach_radius=1.0)
    log = simulate(GoalAlignment(p) if heading is not None else p, tight)
    assert log.success, log.message
    assert np.hypot(*(log.states[-1, :2] - tight.goal)) <= 0.1
    if heading is not None:
        assert abs(math.remainder(log.states[-1, 2] - heading, 2 * math.pi)) <= 0.1


@pytest.mark.parametrize("fixture", FIXTURES)
@pytest.mark.parametrize("planner", ["dwa", "edwa-error"])
def test_window_search_reaches_a_tight_goal(planner, fixture):
    _check(planner, fixture)


@pytest.mark.parametrize("fixture", ["paper_scene_1", "paper_scene_2"])
def test_window_search_reaches_a_tight_goal_and_heading(fixture):
    _check("edwa-error", fixture, heading=math.pi / 2)


def test_dwa_stalls_short_of_a_tight_goal_without_the_approach():
    scenario = get_fixture("paper_scene_2").replace(goal_tolerance=0.1)
    assert not simulate(make_planner("dwa", preset=PRESET), scenario, max_steps=500).success


@pytest.mark.slow
@pytest.mark.parametrize("fixture", ["paper_scene_1", "paper_scene_2", "classic"])
def test_nmpc_reaches_a_tight_goal(fixture):
    _check("nmpc", fixture)
    _check("nmpc", fixture, heading=-math.pi / 2)
