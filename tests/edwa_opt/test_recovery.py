"""Recovery wrapper: pass-through when progressing, escapes a cup it is otherwise stuck in,
backs up only when it may, and never leaves V_c ∩ V_d."""

from __future__ import annotations

import numpy as np
import pytest

from edwa_opt import (ConfigurationError, RobotLimits, Scenario, StaticObstacle, get_fixture,
                      make_planner, simulate)
from edwa_opt.recovery import RecoveryConfig, RecoveryPlanner
from edwa_opt.stuck import StuckCriterion

STUCK = StuckCriterion(window=20.0)


def _robot(v_min):
    return RobotLimits(v_min=v_min, v_max=0.5, omega_max=1.5, linear_accel=1.0,
                       angular_accel=3.0, radius=0.2)


def _cup(deep: bool, goal=(4.0, 1.5)) -> Scenario:
    """Small discs in front of and beside the robot (and, when deep, beside it further back):
    open only behind."""
    cup = [(0.55, 0.0), (0.55, 0.35), (0.55, -0.35), (0.2, 0.5), (0.2, -0.5)]
    if deep:
        cup += [(-0.15, 0.5), (-0.15, -0.5), (-0.5, 0.5), (-0.5, -0.5)]
    return Scenario("cup", (-4, 6, -4, 5), (0.0, 0.0, 0.0), goal,
                    obstacles=[StaticObstacle(c, 0.1) for c in cup], max_steps=1200,
                    goal_tolerance=0.3)


@pytest.mark.parametrize("name", ["dwa", "edwa"])
def test_nosed_into_a_cup_recovery_escapes_and_the_bare_planner_is_stuck(name):
    robot, scene = _robot(0.0), _cup(deep=False)
    bare = simulate(make_planner(name, robot=robot), scene, robot, stuck=STUCK)
    assert bare.outcome == "stuck"
    wrapped = RecoveryPlanner(make_planner(name, robot=robot))
    log = simulate(wrapped, scene, robot, stuck=STUCK)
    assert log.outcome == "goal" and wrapped.history[0][1] == "rotate"
    assert "recovery" in log.statuses and log.n_violations == 0    # inside V_c ∩ V_d


def test_a_reversing_robot_backs_out_of_a_deep_cup():
    robot, scene = _robot(-0.3), _cup(deep=True)
    config = RecoveryConfig(behaviours=("back_up", "rotate", "wait", "replan"),
                            backup_distance=0.6, max_cycles=1)
    wrapped = RecoveryPlanner(make_planner("dwa", robot=robot), config)
    log = simulate(wrapped, scene, robot, stuck=STUCK)
    assert wrapped.history[0][1] == "back_up" and log.n_violations == 0
    backing = np.array([s == "recovery" for s in log.statuses])
    # it drove backwards (v < 0, straight) out of the cup, clear of every disc
    first = np.flatnonzero(backing)[0]
    assert np.all(log.commands[first:first + 5, 0] < 0)
    assert log.states[:, 0].min() < -0.5 and log.clearance.min() > 0.0
    bare = simulate(make_planner("dwa", robot=robot), scene, robot, stuck=STUCK)
    assert bare.outcome == "stuck" and bare.states[:, 0].min() > -0.05


def test_back_up_is_skipped_when_the_robot_cannot_reverse_or_the_way_back_is_blocked():
    scene = _cup(deep=True)
    blocked = scene.replace(obstacles=list(scene.obstacles) + [StaticObstacle((-0.45, 0.0), 0.1)])
    config = RecoveryConfig(behaviours=("back_up", "wait"), max_cycles=1, wait_time=1.0)
    for robot, sc in ((_robot(0.0), scene), (_robot(-0.3), blocked)):
        wrapped = RecoveryPlanner(make_planner("dwa", robot=robot), config)
        log = simulate(wrapped, sc, robot, max_steps=200)
        assert [b for _, b in wrapped.history] == ["back_up", "wait"]
        rec = np.array([s == "recovery" for s in log.statuses])
        assert np.all(log.commands[rec, 0] >= -1e-12)              # it never reversed
        assert log.clearance.min() > 0


def test_commands_are_passed_through_unchanged_while_progressing():
    scene = get_fixture("paper_scene_1")
    bare = simulate(make_planner("dwa"), scene)
    wrapped = RecoveryPlanner(make_planner("dwa"))
    log = simulate(wrapped, scene)
    assert bare.outcome == log.outcome == "goal" and wrapped.history == []
    np.testing.assert_array_equal(log.commands, bare.commands)
    assert log.statuses == bare.statuses


def test_wait_and_replan_report_what_ran():
    class Still:
        """A planner that stands still and counts its resets."""
        name, dt, robot, resets = "still", 0.1, _robot(0.0), 0

        def reset(self, observation=None):
            Still.resets += 1

        def plan(self, observation):
            from edwa_opt.protocol import PlanResult, PlanStatus
            return PlanResult(command=(0.0, 0.0), status=PlanStatus.OK)

    config = RecoveryConfig(behaviours=("wait", "replan"), wait_time=0.5, max_cycles=2,
                            trigger=StuckCriterion(window=1.0))
    wrapped = RecoveryPlanner(Still(), config)
    log = simulate(wrapped, _cup(deep=False), max_steps=100)
    assert [b for _, b in wrapped.history] == ["wait", "replan", "wait", "replan"]
    assert Still.resets == 1 + 2                                  # the episode's and 2 replans
    assert log.statuses.count("recovery") == 2 * 5                # 2 waits of 0.5 s


@pytest.mark.parametrize("kwargs, match", [
    (dict(behaviours=("spin",)), "behaviours must be"),
    (dict(behaviours=()), "behaviours must be"),
    (dict(behaviours=("wait", "wait")), "behaviours must be"),
    (dict(trigger=3.0), "trigger must be a StuckCriterion"),
    (dict(rotate_angle=7.0), "rotate_angle"),
    (dict(backup_speed=0.0), "backup_speed"),
    (dict(max_cycles=0), "max_cycles"),
])
def test_bad_configs_name_the_field(kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        RecoveryConfig(**kwargs)


def test_make_planner_wraps_in_recovery_when_asked():
    from edwa_opt import make_planner
    from edwa_opt.errors import ConfigurationError
    from edwa_opt.recovery import RecoveryConfig, RecoveryPlanner

    assert not isinstance(make_planner("dwa"), RecoveryPlanner)
    wrapped = make_planner("edwa-error", recovery=True, horizon_steps=20)
    assert isinstance(wrapped, RecoveryPlanner) and wrapped.name == "edwa-error+recovery"
    assert wrapped.inner.config.search.horizon_steps == 20
    cfg = RecoveryConfig(behaviours=("rotate", "wait"))
    assert make_planner("dwa", recovery=cfg).config is cfg
    import pytest
    with pytest.raises(ConfigurationError, match="recovery"):
        make_planner("dwa", recovery="yes")
