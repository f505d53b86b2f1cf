"""Reversing robots (issue 12, item 1): with ``velocity_rule="forward"`` a robot that can drive
backwards (v_min = -0.5 m/s) reaches the goal wherever the forward-only robot does: the matrix
planner × {forward-only, reversing} × the five fixtures, under ``printed-values`` (nothing else
in the loop: no recovery, no goal approach) and under ``robust`` (the user's default: recovery,
goal approach, constant-velocity prediction and the preset's stuck outcome)."""

from __future__ import annotations

import numpy as np
import pytest

from edwa_opt import FIXTURES, get_fixture, make_planner, simulate
from edwa_opt.presets import get_preset

PRESETS = ("printed-values", "robust")
# (preset, fixture): robust on all five fixtures; printed-values on the three scenes the paper
# presets are for. Its static snapshot of the program scenes' moving obstacles ends the
# forward-only robot's own episodes in contact (dwa, edwa, edwa-error on program_scene_1),
# which says nothing about reversing (README, "Robustness": prediction is robust's fix).
MATRIX = [("robust", f) for f in sorted(FIXTURES)] + \
    [("printed-values", f) for f in ("classic", "paper_scene_1", "paper_scene_2")]
FORWARD = get_preset("printed-values").robot   # the robot both presets are for
REVERSING = FORWARD.replace(v_min=-0.5)
assert get_preset("robust").robot == FORWARD


def _run(planner: str, fixture: str, preset: str, robot):
    log = simulate(make_planner(planner, robot, preset, velocity_rule="forward"),
                   get_fixture(fixture), stuck=get_preset(preset).simulation.stuck)
    assert log.n_violations == 0
    return log


def _check(planner: str, fixture: str, preset: str) -> None:
    forward = _run(planner, fixture, preset, FORWARD)
    reversing = _run(planner, fixture, preset, REVERSING)
    if forward.success:
        assert reversing.success, reversing.message
    assert reversing.outcome != "collision"


@pytest.mark.parametrize("preset, fixture", MATRIX)
@pytest.mark.parametrize("planner", ["dwa", "edwa-error", "edwa"])
def test_window_search_reversing_reaches_goal(planner, fixture, preset):
    _check(planner, fixture, preset)


@pytest.mark.slow
@pytest.mark.parametrize("preset, fixture", MATRIX)
def test_nmpc_reversing_reaches_goal(fixture, preset):
    _check("nmpc", fixture, preset)


POCKET = np.array([(7.0, 9.0), (8.0, 9.0), (8.0, 8.0)])    # the discs' centres, radius 0.5


@pytest.mark.parametrize("v_min", [0.0, -0.5, -0.2])
def test_robust_dwa_leaves_the_classic_pocket(v_min):
    """The case that failed under robust (a strict xfail until the wedge escape): dwa noses
    into the pocket between the discs at (7, 9), (8, 9), (8, 8), which faces the goal, with the
    forward-only robot and the reversing ones. With robust's speed regulation near obstacles
    (search.slowdown_distance) it creeps in at 0.04-0.05 m/s, too fast for the progress
    trigger, until it is wedged closer than the recovery's 0.05 m backup_margin to the discs
    (0.018-0.039 m). There no straight path keeps the margin, so the rotate found no clear
    heading, turned a full turn, and dwa steered back in until the episode ended stuck. Now a
    wedged robot may take any path that brings it no closer than it is: the rotate turns until
    it faces the way out, drives on along it (RecoveryConfig.drive_on_heading) and dwa, put
    outside the cusp, reaches the goal."""
    log = _run("dwa", "classic", "robust", FORWARD.replace(v_min=v_min))
    assert log.success, log.message
    assert [b for _, b in log.recoveries] == ["rotate"]
    k = int(round(log.recoveries[0][0] / log.dt))
    x, y = log.states[k, :2]
    assert x <= 8.0 and y <= 9.0 and x + y >= 16.0            # inside the centres' triangle
    gap = np.hypot(*(POCKET - (x, y)).T).min() - 0.5           # the robot is a point
    assert gap < get_preset("robust").recovery.backup_margin   # wedged
    rec = np.flatnonzero([s == "recovery" for s in log.statuses])
    assert np.any(log.commands[rec, 0] > 0)                    # the rotate drove on
    assert log.clearance.min() > 0.0


def test_forward_only_robot_unchanged_by_the_rule():
    """v_min = 0: the forward rule is eq. 8, so the episode is the paper preset's, step for
    step."""
    scenario = get_fixture("paper_scene_1")
    a = simulate(make_planner("dwa", FORWARD, "printed-values"), scenario)
    b = simulate(make_planner("dwa", FORWARD, "printed-values", velocity_rule="forward"),
                 scenario)
    assert a.outcome == b.outcome and a.n_steps == b.n_steps
    assert (a.states == b.states).all()


def test_affine_rule_stands_still_when_reversing():
    """The failure the rule fixes: under the affine rule and eq. 12's sum normalisation the
    reversing dwa robot does not reach paper_scene_1's goal, which the forward rule reaches;
    it says so (status standstill, tests/edwa_opt/planners/test_standstill.py)."""
    scenario = get_fixture("paper_scene_1")
    affine = simulate(make_planner("dwa", REVERSING, "printed-values"), scenario,
                      max_steps=400)
    forward = simulate(make_planner("dwa", REVERSING, "printed-values", velocity_rule="forward"),
                       scenario, max_steps=400)
    assert not affine.success and forward.success
    assert affine.statuses[-1] == "standstill"
