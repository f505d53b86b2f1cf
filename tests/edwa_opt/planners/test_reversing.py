"""Reversing robots (issue 12, item 1): with ``velocity_rule="forward"`` a robot that can drive
backwards (v_min = -0.5 m/s) reaches the goal wherever the forward-only robot does. Measured at
the ``printed-values`` preset, where nothing else (recovery, goal approach) is in the loop."""

from __future__ import annotations

import pytest

from edwa_opt import get_fixture, make_planner, simulate
from edwa_opt.presets import get_preset

FIXTURES = ("classic", "paper_scene_1", "paper_scene_2")
PRESET = "printed-values"
FORWARD = get_preset(PRESET).robot   # the robot the preset is for
REVERSING = FORWARD.replace(v_min=-0.5)


def _outcomes(planner: str, fixture: str):
    scenario = get_fixture(fixture)
    out = {}
    for label, robot in (("forward", FORWARD), ("reversing", REVERSING)):
        log = simulate(make_planner(planner, robot, PRESET, velocity_rule="forward"), scenario)
        assert log.n_violations == 0
        out[label] = log
    return out


def _check(planner: str, fixture: str) -> None:
    logs = _outcomes(planner, fixture)
    if logs["forward"].success:
        assert logs["reversing"].success, logs["reversing"].message
    assert logs["reversing"].outcome != "collision"


@pytest.mark.parametrize("fixture", FIXTURES)
@pytest.mark.parametrize("planner", ["dwa", "edwa-error"])
def test_window_search_reversing_reaches_goal(planner, fixture):
    _check(planner, fixture)


@pytest.mark.slow
@pytest.mark.parametrize("fixture", FIXTURES)
def test_nmpc_reversing_reaches_goal(fixture):
    _check("nmpc", fixture)


def test_forward_only_robot_unchanged_by_the_rule():
    """v_min = 0: the forward rule is eq. 8, so the episode is the paper preset's, step for
    step."""
    scenario = get_fixture("paper_scene_1")
    a = simulate(make_planner("dwa", FORWARD, PRESET), scenario)
    b = simulate(make_planner("dwa", FORWARD, PRESET, velocity_rule="forward"), scenario)
    assert a.outcome == b.outcome and a.n_steps == b.n_steps
    assert (a.states == b.states).all()


def test_affine_rule_stands_still_when_reversing():
    """The failure the rule fixes: under the affine rule and eq. 12's sum normalisation the
    reversing dwa robot does not reach paper_scene_1's goal, which the forward rule reaches."""
    scenario = get_fixture("paper_scene_1")
    affine = simulate(make_planner("dwa", REVERSING, PRESET), scenario, max_steps=400)
    forward = simulate(make_planner("dwa", REVERSING, PRESET, velocity_rule="forward"), scenario,
                       max_steps=400)
    assert not affine.success and forward.success
