"""Navigation metrics on known trajectories and on an episode."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt.navigation import navigate

from ._support import room


def test_back_off_and_deviation_on_a_known_trajectory():
    from edwa_opt.navigation.metrics import (back_off_distance, heading_variation,
                                             path_deviation, reverse_distance)
    path = np.array([[0.0, 0.0], [10.0, 0.0]])
    # Forward to x = 4, back to x = 2.5 (1.5 m of lost progress), then on to 6, 0.5 m aside.
    xy = np.array([[0, 0], [2, 0], [4, 0], [3, 0.2], [2.5, 0.5], [4, 0.5], [6, 0.5]], float)
    assert back_off_distance(xy, path) == pytest.approx(1.5)
    assert path_deviation(xy, path) == pytest.approx(0.5)
    assert reverse_distance([0.5, -0.2, -0.3, 0.4], 0.1) == pytest.approx(0.05)
    assert heading_variation([0.0, 3.0, -3.0]) == pytest.approx(3.0 + (2 * math.pi - 6.0))


def test_navigation_metrics_row(scripted_planner):
    from edwa_opt.navigation.metrics import NAVIGATION_METRICS, navigation_metrics

    exp = room(sensor=None)
    res = navigate(scripted_planner([[0.4, 0.0]], dt=0.1), exp, max_steps=120)
    row = navigation_metrics(res)
    assert set(NAVIGATION_METRICS) <= set(row)
    assert row["outcome"] == "goal" and row["back_off"] == 0.0 and row["replans"] == 0
    assert row["max_deviation"] == pytest.approx(0.0, abs=1e-9)
