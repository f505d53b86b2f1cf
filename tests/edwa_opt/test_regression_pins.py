"""Regression pins: outcome and step count of three planners on the three fixtures at the
``printed-values`` preset (the ``paper`` preset before it became the classic program), recorded on main before the configuration tree replaced the per-planner
defaults (/work/baseline/fixtures_main.json). A change here is a change of behaviour: it must
be deliberate, and the pins updated with the reason in the commit."""

from __future__ import annotations

import pytest

from edwa_opt import get_fixture, make_planner, simulate

PINS = {
    ("dwa", "classic"): ("timeout", 1000),
    ("dwa", "paper_scene_1"): ("goal", 221),
    ("dwa", "paper_scene_2"): ("goal", 200),
    ("edwa-error", "classic"): ("goal", 162),
    ("edwa-error", "paper_scene_1"): ("goal", 182),
    ("edwa-error", "paper_scene_2"): ("goal", 162),
    ("goal-seeking", "classic"): ("collision", 55),
    ("goal-seeking", "paper_scene_1"): ("collision", 60),
    ("goal-seeking", "paper_scene_2"): ("collision", 102),
}


@pytest.mark.parametrize("planner, fixture", sorted(PINS))
def test_regression_pin_outcome_and_steps_at_the_printed_values_preset(planner, fixture):
    log = simulate(make_planner(planner, preset="printed-values"), get_fixture(fixture))
    assert (log.outcome, log.n_steps) == PINS[planner, fixture]
