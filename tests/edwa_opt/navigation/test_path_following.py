"""Path following: re-planning triggers and the moving sub-goal."""

from __future__ import annotations


import numpy as np
import pytest

from edwa_opt import PlanStatus
from edwa_opt.errors import ConfigurationError
from edwa_opt.navigation import NavigationConfig, navigate

from ._support import room


def test_deviation_triggers_a_replan_from_the_robot(scripted_planner):
    # Drive on an arc that leaves the straight path: a re-plan starts where the robot is.
    exp = room(sensor=None, max_deviation=0.2)
    res = navigate(scripted_planner([[0.4, 0.6]] * 10 + [[0.4, -0.6]], dt=0.1), exp,
                   max_steps=40)
    reasons = [e.reason for e in res.events]
    assert reasons[0] == "initial" and "deviation" in reasons
    event = next(e for e in res.events if e.reason == "deviation")
    np.testing.assert_allclose(event.path[0], event.position)
    k = int(round(event.time / 0.1))
    np.testing.assert_allclose(event.position, res.log.states[k, :2])


def test_standing_still_triggers_blocked(scripted_planner):
    exp = room(sensor=None, stall_time=1.0, min_replan_interval=0.0)
    res = navigate(scripted_planner([[0.0, 0.0]], dt=0.1), exp, max_steps=25)
    assert [e.reason for e in res.events][:2] == ["initial", "blocked"]
    assert res.events[1].time == pytest.approx(1.0)


def test_infeasible_statuses_trigger_a_replan(scripted_planner):
    exp = room(sensor=None, infeasible_steps=3, min_replan_interval=0.0, stall_time=10.0)
    planner = scripted_planner([[0.1, 0.0]], dt=0.1, status=PlanStatus.INFEASIBLE)
    res = navigate(planner, exp, max_steps=6)
    assert [e.reason for e in res.events][:2] == ["initial", "infeasible"]
    assert res.events[1].time == pytest.approx(0.3)


def test_subgoal_runs_lookahead_ahead_along_the_path(scripted_planner):
    exp = room(sensor=None, lookahead=1.0)
    planner = scripted_planner([[0.3, 0.0]], dt=0.1)
    res = navigate(planner, exp, max_steps=10)
    for obs in planner.observations:
        assert obs.goal[0] == pytest.approx(obs.state[0] + 1.0)
        assert obs.start[0] == pytest.approx(obs.state[0])
        assert obs.goal[1] == pytest.approx(1.0)
    np.testing.assert_allclose(res.subgoals, [o.goal for o in planner.observations])


@pytest.mark.parametrize("command, expected_after_start", [(0.3, 0.6), (0.1, 0.4), (0.8, 1.0)])
def test_velocity_scaled_carrot(scripted_planner, command, expected_after_start):
    """lookahead_time: the carrot is clip(|v|·lookahead_time, min_lookahead, lookahead) ahead
    along the path, v the measured speed (RPP's velocity-scaled lookahead), and the start the
    same distance behind it."""
    exp = room(sensor=None, lookahead=1.0, lookahead_time=2.0, min_lookahead=0.4)
    planner = scripted_planner([[command, 0.0]], dt=0.1)
    navigate(planner, exp, max_steps=10)
    seen = []
    for obs in planner.observations:
        ahead = min(max(abs(obs.state[3]) * 2.0, 0.4), 1.0)
        assert obs.goal[0] == pytest.approx(obs.state[0] + ahead)
        assert obs.start[0] == pytest.approx(obs.state[0])
        seen.append(obs.goal[0] - obs.state[0])
    assert seen[0] == pytest.approx(0.4)                    # at rest: the shortest carrot
    assert seen[-1] == pytest.approx(expected_after_start)


def test_velocity_scaled_carrot_is_validated():
    with pytest.raises(ConfigurationError, match="min_lookahead"):
        NavigationConfig(lookahead=1.0, lookahead_time=2.0, min_lookahead=1.5)
    with pytest.raises(ConfigurationError, match="lookahead_time"):
        NavigationConfig(lookahead_time=0.0)
    NavigationConfig(lookahead=1.0, min_lookahead=1.5)      # unused without lookahead_time


def test_remaining_goal_distance_keeps_the_trip_scale(scripted_planner):
    """goal_distance="remaining": the goal lies towards the carrot at the distance still to go
    along the path, and start-to-goal is the trip's length (EDWA's max dist, eq. 11)."""
    exp = room(sensor=None, lookahead=1.0, goal_distance="remaining")
    planner = scripted_planner([[0.3, 0.0]], dt=0.1)
    navigate(planner, exp, max_steps=10)
    for obs in planner.observations:
        to_go = 4.5 - obs.state[0]
        assert obs.goal[0] == pytest.approx(obs.state[0] + max(to_go, 1.0))
        assert np.hypot(*(obs.goal - obs.start)) == pytest.approx(4.0)
    with pytest.raises(ConfigurationError, match="goal_distance"):
        NavigationConfig(goal_distance="far")


def test_map_mode_gives_map_cells_near_the_robot(scripted_planner):
    exp = room(sensor=None, map_range=0.8)
    planner = scripted_planner([[0.2, 0.0]], dt=0.1)
    navigate(planner, exp, max_steps=5)
    for obs in planner.observations:
        d = np.hypot(*(obs.obstacle_centers - obs.state[:2]).T)
        assert obs.n_obstacles > 0 and d.max() <= 0.8


def test_a_reset_inside_the_inflation_keeps_the_path_followed_so_far():
    """A recovery behaviour resets the follower mid-episode; with the robot inside the
    planning grid's inflation the global planner refuses the start, and the follower keeps
    its path instead of raising (which would end the episode as a planner error)."""
    from edwa_opt.errors import PathPlanningError
    from edwa_opt.navigation import GlobalPlanner, OccupancyGrid, PathFollowingPlanner
    from edwa_opt.obstacles import StaticObstacle
    from edwa_opt.registry import make_planner
    from edwa_opt.scenario import Scenario
    from edwa_opt.simulator import observe

    scene = Scenario(name="pocket", bounds=(-1, 6, -2, 2), start=(0.0, 0.0, 0.0),
                     goal=(5.0, 0.0), obstacles=[StaticObstacle((2.5, 0.6), 0.3)])
    grid = OccupancyGrid.from_scenario(scene, 0.05, inflation=0.3)
    follower = PathFollowingPlanner(make_planner("dwa"), GlobalPlanner(grid, 0.0, margin=0.0),
                                    NavigationConfig(lookahead=1.5))
    follower.reset(observe(scene, np.zeros(5), 0.0))
    path = follower.path.copy()
    inside = np.array([2.5, 0.25, 0.0, 0.0, 0.0])   # within 0.3 m of the disc's edge
    with pytest.raises(PathPlanningError):
        follower.global_planner.plan(inside[:2], scene.goal)
    follower.reset(observe(scene, inside, 1.0))
    np.testing.assert_array_equal(follower.path, path)


def test_line_of_sight_carrot_waits_at_a_corner():
    """A path turning 90° round a wall's end: the plain carrot lies 1.5 m along the path,
    behind the corner; with ``line_of_sight`` it is the farthest path point visible from the
    robot (every point of the robot-to-carrot segment in free cells), so it stops before the
    corner's hidden leg, and on a straight open path both carrots agree."""
    from edwa_opt.navigation import GlobalPlanner, OccupancyGrid, PathFollowingPlanner
    from edwa_opt.registry import make_planner
    from edwa_opt.scenario import Scenario
    from edwa_opt.simulator import observe
    from formulations.grid_paths import point_at_length, project_onto_polyline, segments_free

    # a wall along x = 2 from y = -2 up to y = 0.5: the path from (0, 0) to (3, 0) goes up
    # round its top end and down again
    scene = Scenario(name="corner", bounds=(-1, 4, -2, 3), start=(0.0, 0.0, 0.0),
                     goal=(3.0, 0.0), walls=[[[2.0, -2.0], [2.0, 0.5]]])
    grid = OccupancyGrid.from_scenario(scene, 0.05, inflation=0.2)
    path = [[0.0, 0.0], [2.0, 0.8], [3.0, 0.0]]

    def followers(lookahead):
        return [PathFollowingPlanner(make_planner("dwa"), GlobalPlanner(grid, 0.0, margin=0.0),
                                     NavigationConfig(lookahead=lookahead, line_of_sight=los),
                                     path=path) for los in (False, True)]

    plain, sight = followers(3.0)
    state = np.array([1.0, 0.4, 0.38, 0.0, 0.0])
    obs = observe(scene, state, 0.0)
    for f in (plain, sight):
        f.reset(None)
    far, near = (f.local_observation(obs).goal for f in (plain, sight))
    s_far, _ = project_onto_polyline(np.array(path, float), far)
    s_near, _ = project_onto_polyline(np.array(path, float), near)
    assert s_near < s_far
    to_grid = grid.to_grid
    assert segments_free(grid.free, to_grid(state[:2]), to_grid(near))[0]
    assert not segments_free(grid.free, to_grid(state[:2]), to_grid(far))[0]
    # the visible carrot is within a grid cell of the last visible path point
    beyond = point_at_length(np.array(path, float), s_near + 2 * grid.resolution)
    assert not segments_free(grid.free, to_grid(state[:2]), to_grid(beyond))[0]
    # where the carrot is in sight anyway the two agree
    plain, sight = followers(0.5)
    for f in (plain, sight):
        f.reset(None)
    np.testing.assert_allclose(plain.local_observation(obs).goal,
                               sight.local_observation(obs).goal)


def test_the_follower_judges_a_standstill_against_the_episodes_goal(scripted_planner):
    """The local planner sees the carrot; the follower passes its standstill status on,
    judged again against the episode's goal and tolerance (edwa_opt.protocol.is_standstill)."""
    exp = room(sensor=None, stall_time=100.0)
    res = navigate(scripted_planner([[0.0, 0.0]], dt=0.1), exp, max_steps=5)
    assert set(res.log.statuses) == {"standstill"}         # at rest, the goal far away
    moving = scripted_planner([[0.3, 0.0]], dt=0.1, status=PlanStatus.STANDSTILL)
    res = navigate(moving, exp, max_steps=5)
    assert set(res.log.statuses) == {"ok"}                 # a wrong claim is corrected
