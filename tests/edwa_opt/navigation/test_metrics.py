"""Navigation metrics on known trajectories and on an episode."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt.navigation import navigate

from ._support import room


def test_progress_loss_and_deviation_on_a_known_trajectory():
    from edwa_opt.navigation.metrics import heading_variation, path_deviation, progress_loss
    path = np.array([[0.0, 0.0], [10.0, 0.0]])
    # Forward to x = 4, back to x = 2.5 (1.5 m of lost progress), then on to 6, 0.5 m aside.
    xy = np.array([[0, 0], [2, 0], [4, 0], [3, 0.2], [2.5, 0.5], [4, 0.5], [6, 0.5]], float)
    assert progress_loss(xy, path) == pytest.approx(1.5)
    assert path_deviation(xy, path) == pytest.approx(0.5)
    assert heading_variation([0.0, 3.0, -3.0]) == pytest.approx(3.0 + (2 * math.pi - 6.0))


def test_navigation_metrics_row(scripted_planner):
    from edwa_opt.navigation.metrics import NAVIGATION_METRICS, navigation_metrics

    exp = room(sensor=None)
    res = navigate(scripted_planner([[0.4, 0.0]], dt=0.1), exp, max_steps=120)
    row = navigation_metrics(res)
    assert set(NAVIGATION_METRICS) <= set(row)
    assert row["outcome"] == "goal" and row["back_off"] == 0.0 and row["replans"] == 0
    assert row["progress_loss"] == 0.0 and row["reverse_distance"] == 0.0
    assert row["max_deviation"] == pytest.approx(0.0, abs=1e-9)


def test_navigation_metrics_of_a_scripted_back_off(scripted_planner):
    from dataclasses import replace

    from edwa_opt.navigation.metrics import navigation_metrics

    exp = room(sensor=None)
    exp = replace(exp, robot=exp.robot.replace(v_min=-0.5, linear_accel=100.0))
    # 2 s forward at 0.4 m/s, 1 s back at 0.2 m/s (0.2 m straight back), then on to the goal.
    script = [[0.4, 0.0]] * 20 + [[-0.2, 0.0]] * 10 + [[0.4, 0.0]]
    row = navigation_metrics(navigate(scripted_planner(script, dt=0.1), exp, max_steps=200))
    assert row["outcome"] == "goal"
    assert row["back_off"] == pytest.approx(0.2)
    assert row["reverse_distance"] == pytest.approx(0.2)
    assert row["progress_loss"] == pytest.approx(0.2)
