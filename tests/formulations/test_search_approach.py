"""The goal approach of the window search (SearchSettings.approach_radius, issue 12 item 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings as hsettings
from hypothesis import strategies as st

from formulations.search import approach_window, goal_closeness, window_search
from tests.paper import ROBOT, settings, weights

OBSTACLES = np.array([[1.0, 1.0], [-0.5, 0.8]])
RADII = np.array([0.3, 0.3])


@given(d=st.floats(0.0, 3.0), v_hi=st.floats(0.0, 1.0), R=st.floats(0.1, 2.0))
def test_approach_window_caps_speed_inside_the_radius_only(d, v_hi, R):
    window = (0.0, v_hi, -1.0, 1.0)
    out = approach_window(window, [0.0, 0.0, 0.0], [d, 0.0], 1.0, R)
    if d >= R:
        assert out == window
    else:
        assert out[1] == pytest.approx(min(v_hi, d / R))
    assert out[0] <= out[1] and out[2:] == window[2:]


def test_approach_window_never_empties_the_window():
    # moving at 0.8 m/s, braking reaches 0.5 at best: the cap (0.1) cannot go below it
    assert approach_window((0.5, 1.0, -1, 1), [0, 0, 0], [0.1, 0], 1.0, 1.0)[:2] == (0.5, 0.5)


def test_goal_closeness_is_the_closest_approach():
    line = np.stack((np.linspace(0, 2, 21), np.zeros(21)), axis=-1)[None]
    assert goal_closeness(line, [1.0, 0.3], 1.0)[0] == pytest.approx(0.7)
    assert goal_closeness(line, [1.0, 5.0], 1.0)[0] == 0.0
    assert goal_closeness(line, [1.0, 0.0], 1.0)[0] == pytest.approx(1.0)


@given(x=st.floats(-2, 2), y=st.floats(-2, 2), th=st.floats(-3.1, 3.1), v0=st.floats(0, 1))
@hsettings(max_examples=20, deadline=None)
def test_far_from_the_goal_the_approach_changes_nothing(x, y, th, v0):
    goal = [x + 5.0, y]    # 5 m away, beyond R = 1
    a = window_search([x, y, th], [v0, 0], goal, [0, 0], OBSTACLES, RADII, ROBOT, weights(),
                      settings(), backend="numpy")
    b = window_search([x, y, th], [v0, 0], goal, [0, 0], OBSTACLES, RADII, ROBOT, weights(),
                      settings(approach_radius=1.0), backend="numpy")
    np.testing.assert_array_equal(a.scores, b.scores)
    assert a.chosen == b.chosen and a.window == b.window


def test_near_the_goal_the_robot_slows_and_heads_through_it():
    # 0.3 m from the goal, moving at 0.6 m/s, the goal 45° to the left
    pose, goal = [0.0, 0.0, 0.0], [0.3 * math.cos(0.8), 0.3 * math.sin(0.8)]
    r = window_search(pose, [0.6, 0.0], goal, [-5, 0], np.zeros((0, 2)), [], ROBOT, weights(),
                      settings(approach_radius=1.0), backend="numpy")
    assert r.window[1] <= 0.3 + 1e-12 + max(0.0, 0.6 - 0.3)   # capped (or at braking's reach)
    assert r.command[0] <= 0.3 + 1e-9
    assert r.command[1] > 0   # turns towards the goal
    assert np.all(r.terms["velocity"] == 0)    # no reward for speed near the goal


def test_rejects_a_non_positive_radius():
    with pytest.raises(ValueError, match="approach_radius"):
        settings(approach_radius=0.0)
