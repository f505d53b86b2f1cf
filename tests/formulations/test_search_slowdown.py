"""Speed regulation by proximity to obstacles (SearchSettings.slowdown_distance, issue 12)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings as hsettings
from hypothesis import strategies as st

from formulations.search import clearance_window, current_gap, window_search
from tests.paper import ROBOT, settings, weights


@given(gap=st.floats(-0.1, 1.0), v_lo=st.floats(-0.5, 0.5), width=st.floats(0.0, 0.6),
       D=st.floats(0.05, 1.0), floor=st.floats(0.0, 0.3))
def test_clearance_window_caps_the_upper_speed_only_inside_the_distance(gap, v_lo, width, D,
                                                                        floor):
    window = (v_lo, v_lo + width, -1.0, 1.0)
    out = clearance_window(window, gap, 1.0, D, floor)
    assert out[0] == window[0] and out[2:] == window[2:]    # braking, reversing, ω: as eq. 1-2
    if gap >= D:
        assert out == window
    else:
        cap = max(floor, max(gap, 0.0) / D)
        assert out[1] == pytest.approx(max(window[0], min(window[1], cap)))
    assert out[0] <= out[1] <= window[1]                      # never empty, never wider


def test_clearance_window_off_and_the_floor():
    w = (0.0, 0.5, -1.0, 1.0)
    assert clearance_window(w, 0.0, 0.5, None, 0.1) == w
    assert clearance_window(w, 0.0, 0.5, 0.3, 0.1) == (0.0, 0.1, -1.0, 1.0)   # touching: floor
    assert clearance_window(w, 0.15, 0.5, 0.3, 0.1) == (0.0, 0.25, -1.0, 1.0)  # v_max·d/D


def test_current_gap_is_the_nearest_surface_of_discs_and_walls():
    pose = [0.0, 0.0, 1.0]
    # disc: |(3, 4)| − 1 − 0.5 = 3.5; wall x = 2 (segment (2, -5)-(2, 5)): 2 − 0.5 = 1.5
    assert current_gap(pose, [[3.0, 4.0]], [1.0], 0.5) == pytest.approx(3.5)
    walls = np.array([[[2.0, -5.0], [2.0, 5.0]]])
    assert current_gap(pose, [[3.0, 4.0]], [1.0], 0.5, walls) == pytest.approx(1.5)
    # the wall's end point is the nearest point: (2, 1)-(2, 5) is sqrt(5) away
    assert current_gap(pose, np.zeros((0, 2)), [], 0.0, [[[2.0, 1.0], [2.0, 5.0]]]) == \
        pytest.approx(math.sqrt(5.0))
    assert current_gap(pose, np.zeros((0, 2)), [], 0.25) == math.inf


@given(x=st.floats(-2, 2), y=st.floats(-2, 2), th=st.floats(-3.1, 3.1), v0=st.floats(0, 1))
@hsettings(max_examples=20, deadline=None)
def test_far_from_obstacles_the_slowdown_changes_nothing(x, y, th, v0):
    # the nearest surface is 1.2 m away, beyond D = 1: the same search, either backend
    centers = np.array([[x + 2.0, y], [x, y - 2.5]])
    radii = np.array([0.8, 0.5])
    goal = [x + 5.0, y + 1.0]
    a = window_search([x, y, th], [v0, 0], goal, [0, 0], centers, radii, ROBOT, weights(),
                      settings())
    b = window_search([x, y, th], [v0, 0], goal, [0, 0], centers, radii, ROBOT, weights(),
                      settings(slowdown_distance=1.0, slowdown_speed=0.1))
    np.testing.assert_array_equal(a.scores, b.scores)
    assert a.chosen == b.chosen and a.window == b.window


@pytest.mark.parametrize("backend", ["auto", "numpy"])
def test_next_to_an_obstacle_the_robot_is_slowed(backend):
    # a disc 0.1 m beside the robot's path, moving at 0.8 m/s: the cap is
    # max(0.2, 1.0·0.1/0.5) = 0.2, the window's lower edge 0.5 (braking): v ≤ 0.5
    centers, radii = np.array([[1.0, 0.6]]), np.array([0.5])
    gap = current_gap([0.0, 0.0, 0.0], centers, radii)
    assert gap == pytest.approx(math.hypot(1.0, 0.6) - 0.5)
    s = settings(slowdown_distance=2.0, slowdown_speed=0.2)
    r = window_search([0.0, 0.0, 0.0], [0.8, 0.0], [5.0, 0.0], [0.0, 0.0], centers, radii,
                      ROBOT, weights(), s, backend=backend)
    cap = max(0.2, ROBOT.v_max * gap / 2.0)
    v_lo = 0.8 - ROBOT.linear_accel * s.dt
    assert r.window[1] == pytest.approx(max(v_lo, min(ROBOT.v_max, cap)))
    assert r.command[0] <= r.window[1] + 1e-12
    assert np.all(r.commands[:, 0] <= r.window[1] + 1e-12)
    free = window_search([0.0, 0.0, 0.0], [0.8, 0.0], [5.0, 0.0], [0.0, 0.0], centers, radii,
                         ROBOT, weights(), settings(), backend=backend)
    assert free.command[0] > r.window[1]      # unregulated it would drive faster


def test_both_backends_agree_when_the_cap_binds():
    centers, radii = np.array([[1.0, 0.6], [2.0, -0.7]]), np.array([0.5, 0.4])
    s = settings(slowdown_distance=1.0, slowdown_speed=0.1)
    a, b = (window_search([0.0, 0.0, 0.2], [0.4, 0.1], [5.0, 0.0], [0.0, 0.0], centers, radii,
                          ROBOT, weights(), s, backend=k) for k in ("auto", "numpy"))
    np.testing.assert_array_equal(a.commands, b.commands)
    np.testing.assert_allclose(a.scores, b.scores, rtol=0, atol=1e-12)
    assert a.chosen == b.chosen


@pytest.mark.parametrize("field, value", [("slowdown_distance", 0.0),
                                          ("slowdown_speed", -0.1)])
def test_rejects_bad_values(field, value):
    with pytest.raises(ValueError, match=field):
        settings(**{field: value})


def test_a_moving_obstacle_does_not_slow_the_robot():
    # the same disc beside the path: observed moving, it is left to the prediction (no cap)
    centers, radii = np.array([[1.0, 0.6]]), np.array([0.5])
    s = settings(slowdown_distance=2.0, slowdown_speed=0.2)
    args = ([0.0, 0.0, 0.0], [0.8, 0.0], [5.0, 0.0], [0.0, 0.0], centers, radii, ROBOT,
            weights(), s)
    moving = window_search(*args, velocities=[[0.0, 0.1]], backend="numpy")
    still = window_search(*args, velocities=[[0.0, 0.0]], backend="numpy")
    assert moving.window[1] == pytest.approx(min(ROBOT.v_max, 0.8 + ROBOT.linear_accel * s.dt))
    assert still.window[1] < moving.window[1]
