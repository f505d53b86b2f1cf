"""navigate: every obstacle-avoiding planner reaches the goal of the Section 5 experiment on
sensor readings only, without collision."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from edwa_opt import UnknownNameError, make_planner, planner_spec
from edwa_opt.errors import ConfigurationError
from edwa_opt.navigation import navigate, run_navigation
from edwa_opt.navigation.fixtures import (NAVIGATION_FIXTURES, corridor_sudden_obstacle,
                                          get_navigation_fixture)
from edwa_opt.simulator import EpisodeLog

from ._support import AVOIDING, Recorder


def _check_episode(exp, name, **options):
    """Run ``name`` on ``exp`` and check: goal, no contact, the ball crossed the robot's way,
    and the local planner was given the sensor's returns within range only."""
    planner = Recorder(exp.build_planner(name, **options))
    log = navigate(planner, exp).log
    assert log.outcome == "goal", log.message
    assert np.min(log.clearance) >= 0.0
    ball = log.obstacle_positions[:, 0]
    assert np.ptp(ball[:, 1]) > 3.0
    assert len(planner.observations) == log.n_steps
    for obs in planner.observations:
        d = np.hypot(*(obs.obstacle_centers - obs.state[:2]).T)
        assert np.all(d <= exp.sensor.max_range + 1e-9)
        assert np.all(obs.obstacle_radii == exp.sensor.point_radius)
        assert obs.n_obstacles <= exp.sensor.n_beams
    return planner


@pytest.mark.parametrize("name", AVOIDING)
def test_experiment_reaches_the_goal_on_sensor_readings_only(name):
    """Every obstacle-avoiding planner, predicting the returns at constant velocity from an
    ideal tracker of what the sensor sees (``track_velocities``)."""
    exp = get_navigation_fixture("corridor_sudden_obstacle")
    exp = replace(exp, navigation=replace(exp.navigation, track_velocities=True))
    options = {"prediction": "constant_velocity"} \
        if "prediction" in planner_spec(name).option_names() else {}
    planner = _check_episode(exp, name, **options)
    moving = [np.any(o.obstacle_velocities != 0, axis=1) for o in planner.observations]
    assert any(m.any() for m in moving)                  # the ball's returns carried velocity


@pytest.mark.parametrize("name", [n for n in ("dwa", "edwa") if n in AVOIDING])
def test_window_planners_reach_the_goal_on_a_static_snapshot(name):
    """The paper's setting: a scan is a snapshot (returns carry no velocity). (NMPC, which
    keeps full speed past the ball, is measured by comparisons.section5 in this setting.)"""
    planner = _check_episode(get_navigation_fixture("corridor_sudden_obstacle"), name)
    assert all(np.all(o.obstacle_velocities == 0) for o in planner.observations)


def test_run_navigation_by_name_returns_the_log():
    log = run_navigation("goal-seeking", "corridor_sudden_obstacle", max_steps=20)
    assert isinstance(log, EpisodeLog) and log.n_steps == 20
    assert log.obstacle_positions.shape == (21, 1, 2)
    assert set(NAVIGATION_FIXTURES) == {"corridor_sudden_obstacle"}
    with pytest.raises(UnknownNameError, match="corridor_sudden_obstacle"):
        get_navigation_fixture("corridor")
    with pytest.raises(ConfigurationError, match="by name"):
        navigate(make_planner("goal-seeking"), "corridor_sudden_obstacle", k_v=2.0)


def test_goal_seeking_hits_the_ball_ground_truth_is_checked():
    """The collision check uses the ground truth: a planner that ignores obstacles meets the
    ball (which the sensor saw) and the episode ends in a collision."""
    log = run_navigation("goal-seeking", corridor_sudden_obstacle())
    assert log.outcome == "collision"
