"""The global path avoids the inflated map and is shortest; bad goals raise before any
simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt.errors import PathPlanningError
from edwa_opt.navigation import navigate
from edwa_opt.navigation.fixtures import corridor_sudden_obstacle
from formulations.grid_paths import cumulative_length, segments_free

from ._support import room


def test_global_path_on_the_experiment_avoids_inflated_cells():
    exp = corridor_sudden_obstacle()
    gp = exp.global_planner()
    path = gp.plan(exp.scenario.start[:2], exp.scenario.goal)
    np.testing.assert_allclose(path[0], exp.scenario.start[:2])
    np.testing.assert_allclose(path[-1], exp.scenario.goal)
    uv = gp.inflated.to_grid(path)
    assert segments_free(gp.inflated.free, uv[:-1], uv[1:]).all()
    # Dense samples of the path keep the robot's disc off every occupied cell.
    s = np.linspace(0, cumulative_length(path)[-1], 2000)
    from formulations.grid_paths import point_at_length
    assert exp.grid.clearance(point_at_length(path, s)).min() >= exp.robot.radius


def test_open_room_path_is_the_straight_segment():
    exp = room()
    path = exp.global_planner().plan((0.5, 1.0), (4.5, 1.0))
    assert cumulative_length(path)[-1] == pytest.approx(4.0)
    assert len(path) == 2


def test_path_round_a_wall_is_shortest_and_clear():
    """With ``clearance_weight=0`` the path is the shortest one."""
    # A wall from the floor to y = 1.2 at x ∈ [2.4, 2.6]: the robot (0.2 m, margin 0) passes
    # over its top; the shortest polygonal route touches the inflated corners.
    exp = room(rectangles=[(2.4, 2.6, 0.0, 1.2)], inflation_margin=0.0, clearance_weight=0.0)
    gp = exp.global_planner()
    path = gp.plan((0.5, 0.5), (4.5, 0.5))
    length = cumulative_length(path)[-1]
    # Lower bound: a path must rise above the inflated top (y ≥ 1.4) somewhere over the wall.
    lower = 2 * math.hypot(1.9, 0.9) + 0.2
    assert lower - 1e-9 <= length <= lower + 0.25      # within a couple of cells of it
    assert path[:, 1].max() >= 1.4


@pytest.mark.parametrize("goal, rectangles, match", [
    ((2.5, 1.0), [(2.4, 2.6, 0.0, 2.0)], "goal .* inside an obstacle"),
    ((2.25, 1.0), [(2.4, 2.6, 0.0, 2.0)], "closer than 0.25 m"),
    ((7.0, 1.0), [], "outside the map"),
    ((4.5, 1.0), [(2.4, 2.6, 0.0, 2.0)], "unreachable"),
    ((4.5, 1.0), [(2.4, 2.6, 0.0, 1.7)], "unreachable"),   # a gap narrower than the robot
], ids=["goal-in-obstacle", "goal-too-close", "goal-off-map", "walled-off", "narrow-gap"])
def test_bad_goals_raise_before_any_simulation(goal, rectangles, match, scripted_planner):
    exp = room(goal=goal, rectangles=rectangles)
    planner = scripted_planner([[0.1, 0.0]], dt=0.1)
    with pytest.raises(PathPlanningError, match=match):
        navigate(planner, exp)
    assert planner.resets == 0 and planner.observations == []


def test_start_inside_an_obstacle_raises(scripted_planner):
    exp = room(start=(2.5, 1.0), rectangles=[(2.4, 2.6, 0.0, 2.0)])
    with pytest.raises(PathPlanningError, match="start .* inside an obstacle"):
        navigate(scripted_planner([[0.0, 0.0]], dt=0.1), exp)


def test_default_path_crosses_the_gap_over_a_wall_in_its_middle():
    """The clearance-aware default: between the wall's top (y = 1.2) and the ceiling (y = 1.9)
    the path runs at the middle, y = 1.55, where the shortest path grazes the inflated top
    (1.4); both keep the robot's disc off every occupied cell."""
    from formulations.grid_paths import point_at_length

    exp = room(rectangles=[(2.4, 2.6, 0.0, 1.2)], inflation_margin=0.0)
    assert exp.navigation.clearance_weight > 0
    gp = exp.global_planner()
    path = gp.plan((0.5, 0.5), (4.5, 0.5))
    over = point_at_length(path, np.linspace(0, cumulative_length(path)[-1], 4000))
    top = over[np.abs(over[:, 0] - 2.5) < 0.1, 1]
    assert np.all(np.abs(top - 1.55) <= 0.05)                  # within a cell of the middle
    assert exp.grid.clearance(over).min() >= exp.robot.radius
    shortest = room(rectangles=[(2.4, 2.6, 0.0, 1.2)], inflation_margin=0.0,
                    clearance_weight=0.0).global_planner().plan((0.5, 0.5), (4.5, 0.5))
    s = point_at_length(shortest, np.linspace(0, cumulative_length(shortest)[-1], 4000))
    assert s[np.abs(s[:, 0] - 2.5) < 0.1, 1].min() < 1.45


def test_sensed_points_are_kept_at_a_distance_too():
    from formulations.grid_paths import point_at_length

    gp = room().global_planner()
    point = np.array([[2.5, 1.0]])
    path = gp.plan((0.5, 1.0), (4.5, 1.0), blocked_points=point)
    pts = point_at_length(path, np.linspace(0, cumulative_length(path)[-1], 4000))
    d = np.hypot(*(pts - point[0]).T)
    # off the straight line, and farther than the inflation (robot radius + margin)
    assert d.min() >= gp.inflation
    assert gp.gaps.shape == gp.grid.shape


@pytest.mark.parametrize("kwargs, match", [
    ({"clearance_weight": -1.0}, "clearance_weight"),
    ({"preferred_clearance": 0.0}, "preferred_clearance"),
    ({"gap_field": np.zeros((3, 3))}, "gap_field"),
])
def test_clearance_options_are_validated(kwargs, match):
    from edwa_opt.errors import ConfigurationError
    from edwa_opt.navigation import GlobalPlanner, NavigationConfig

    grid = room().grid
    with pytest.raises(ConfigurationError, match=match):
        GlobalPlanner(grid, 0.2, **kwargs)
    if "gap_field" not in kwargs:
        with pytest.raises(ConfigurationError, match=match):
            NavigationConfig(**kwargs)
