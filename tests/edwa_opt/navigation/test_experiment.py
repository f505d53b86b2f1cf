"""NavigationExperiment: the planner it builds by name."""

from __future__ import annotations

from edwa_opt.navigation.fixtures import get_navigation_fixture


def test_experiment_planner_defaults_apply_only_where_accepted_and_yield_to_the_caller():
    exp = get_navigation_fixture("corridor_sudden_obstacle")
    assert exp.planner_defaults == {"max_obstacles": 20}
    assert exp.build_planner("nmpc").config.program.max_obstacles == 20
    assert exp.build_planner("nmpc", max_obstacles=12).config.program.max_obstacles == 12
    dwa = exp.build_planner("dwa")                      # no such option: left out, no error
    assert dwa.robot == exp.robot
