"""Global path plus local planner: the path avoids the inflated map and is shortest, errors
come before any simulation, re-planning triggers, and every obstacle-avoiding planner reaches
the goal of the Section 5 experiment on sensor readings only, without collision."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from edwa_opt import (PlanStatus, Scenario, UnknownNameError, available_planners, make_planner,
                      planner_spec)
from edwa_opt.errors import ConfigurationError, PathPlanningError
from edwa_opt.navigation import (GlobalPlanner, NavigationConfig, NavigationExperiment,
                                 navigate, run_navigation)
from edwa_opt.navigation_fixtures import (NAVIGATION_FIXTURES, corridor_sudden_obstacle,
                                          get_navigation_fixture)
from edwa_opt.occupancy import OccupancyGrid
from edwa_opt.robot import RobotLimits
from edwa_opt.scenario import load_scenario, save_scenario
from edwa_opt.sensor import RangeSensor
from edwa_opt.simulator import EpisodeLog
from edwa_opt.sudden_obstacle import SuddenObstacle
from formulations.grid_paths import cumulative_length, segments_free

# Planners that avoid obstacles (goal-seeking drives straight at the goal by design).
AVOIDING = tuple(name for name in available_planners() if name != "goal-seeking")


class Recorder:
    """Delegates to a planner and keeps every observation it is given."""

    def __init__(self, inner):
        self.inner, self.name, self.robot = inner, inner.name, inner.robot
        if hasattr(inner, "dt"):
            self.dt = inner.dt
        self.observations = []

    def reset(self, observation=None):
        self.inner.reset(observation)

    def plan(self, observation):
        self.observations.append(observation)
        return self.inner.plan(observation)


def _room(goal=(4.5, 1.0), start=(0.5, 1.0), rectangles=(), sensor=None, **nav):
    grid = OccupancyGrid.from_rectangles((0, 5, 0, 2), 0.05, rectangles, border=0.1)
    sc = Scenario("room", (0, 5, 0, 2), (*start, 0.0), goal, dt=0.1, max_steps=300)
    return NavigationExperiment("room", grid, sc, RobotLimits(radius=0.2, v_max=0.5),
                                sensor=sensor, navigation=NavigationConfig(**nav))


# -- global path ---------------------------------------------------------------------------------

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
    exp = _room()
    path = exp.global_planner().plan((0.5, 1.0), (4.5, 1.0))
    assert cumulative_length(path)[-1] == pytest.approx(4.0)
    assert len(path) == 2


def test_path_round_a_wall_is_shortest_and_clear():
    # A wall from the floor to y = 1.2 at x ∈ [2.4, 2.6]: the robot (0.2 m, margin 0) passes
    # over its top; the shortest polygonal route touches the inflated corners.
    exp = _room(rectangles=[(2.4, 2.6, 0.0, 1.2)], inflation_margin=0.0)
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
    exp = _room(goal=goal, rectangles=rectangles)
    planner = scripted_planner([[0.1, 0.0]], dt=0.1)
    with pytest.raises(PathPlanningError, match=match):
        navigate(planner, exp)
    assert planner.resets == 0 and planner.observations == []


def test_start_inside_an_obstacle_raises(scripted_planner):
    exp = _room(start=(2.5, 1.0), rectangles=[(2.4, 2.6, 0.0, 2.0)])
    with pytest.raises(PathPlanningError, match="start .* inside an obstacle"):
        navigate(scripted_planner([[0.0, 0.0]], dt=0.1), exp)


# -- re-planning -------------------------------------------------------------------------------

def test_deviation_triggers_a_replan_from_the_robot(scripted_planner):
    # Drive on an arc that leaves the straight path: a re-plan starts where the robot is.
    exp = _room(sensor=None, max_deviation=0.2)
    res = navigate(scripted_planner([[0.4, 0.6]] * 10 + [[0.4, -0.6]], dt=0.1), exp,
                   max_steps=40)
    reasons = [e.reason for e in res.events]
    assert reasons[0] == "initial" and "deviation" in reasons
    event = next(e for e in res.events if e.reason == "deviation")
    np.testing.assert_allclose(event.path[0], event.position)
    k = int(round(event.time / 0.1))
    np.testing.assert_allclose(event.position, res.log.states[k, :2])


def test_standing_still_triggers_blocked(scripted_planner):
    exp = _room(sensor=None, stall_time=1.0, min_replan_interval=0.0)
    res = navigate(scripted_planner([[0.0, 0.0]], dt=0.1), exp, max_steps=25)
    assert [e.reason for e in res.events][:2] == ["initial", "blocked"]
    assert res.events[1].time == pytest.approx(1.0)


def test_infeasible_statuses_trigger_a_replan(scripted_planner):
    exp = _room(sensor=None, infeasible_steps=3, min_replan_interval=0.0, stall_time=10.0)
    planner = scripted_planner([[0.1, 0.0]], dt=0.1, status=PlanStatus.INFEASIBLE)
    res = navigate(planner, exp, max_steps=6)
    assert [e.reason for e in res.events][:2] == ["initial", "infeasible"]
    assert res.events[1].time == pytest.approx(0.3)


def test_subgoal_runs_lookahead_ahead_along_the_path(scripted_planner):
    exp = _room(sensor=None, lookahead=1.0)
    planner = scripted_planner([[0.3, 0.0]], dt=0.1)
    res = navigate(planner, exp, max_steps=10)
    for obs in planner.observations:
        assert obs.goal[0] == pytest.approx(obs.state[0] + 1.0)
        assert obs.start[0] == pytest.approx(obs.state[0])
        assert obs.goal[1] == pytest.approx(1.0)
    np.testing.assert_allclose(res.subgoals, [o.goal for o in planner.observations])


def test_remaining_goal_distance_keeps_the_trip_scale(scripted_planner):
    """goal_distance="remaining": the goal lies towards the carrot at the distance still to go
    along the path, and start-to-goal is the trip's length (EDWA's max dist, eq. 11)."""
    exp = _room(sensor=None, lookahead=1.0, goal_distance="remaining")
    planner = scripted_planner([[0.3, 0.0]], dt=0.1)
    navigate(planner, exp, max_steps=10)
    for obs in planner.observations:
        to_go = 4.5 - obs.state[0]
        assert obs.goal[0] == pytest.approx(obs.state[0] + max(to_go, 1.0))
        assert np.hypot(*(obs.goal - obs.start)) == pytest.approx(4.0)
    with pytest.raises(ConfigurationError, match="goal_distance"):
        NavigationConfig(goal_distance="far")


def test_map_mode_gives_map_cells_near_the_robot(scripted_planner):
    exp = _room(sensor=None, map_range=0.8)
    planner = scripted_planner([[0.2, 0.0]], dt=0.1)
    navigate(planner, exp, max_steps=5)
    for obs in planner.observations:
        d = np.hypot(*(obs.obstacle_centers - obs.state[:2]).T)
        assert obs.n_obstacles > 0 and d.max() <= 0.8


# -- the Section 5 experiment --------------------------------------------------------------------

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


# -- the sudden obstacle -------------------------------------------------------------------------

def test_sudden_obstacle_motion_and_file_round_trip(tmp_path):
    ball = SuddenObstacle(start=(0.0, 0.0), end=(3.0, 4.0), speed=1.0, appear_time=2.0,
                          radius=0.1)
    pos, vel = ball.positions([0.0, 2.0, 4.5, 7.0, 9.0]), ball.velocities([1.0, 4.5, 9.0])
    np.testing.assert_allclose(pos, [[0, 0], [0, 0], [1.5, 2.0], [3, 4], [3, 4]])
    np.testing.assert_allclose(vel, [[0, 0], [0.6, 0.8], [0, 0]])
    assert ball.arrival_time == pytest.approx(7.0)
    # the start is off the ball (at t = 0 it rests on (0, 0); a start inside it is refused)
    sc = Scenario("s", (0, 5, 0, 5), (4, 0.5, 0), (5, 5), obstacles=[ball])
    for suffix in (".toml", ".json"):
        assert load_scenario(save_scenario(sc, tmp_path / f"s{suffix}")) == sc
    with pytest.raises(ConfigurationError, match="start and end must differ"):
        SuddenObstacle((1, 1), (1, 1), speed=1.0)


def test_sensor_sees_the_ball_only_once_it_has_rolled_out():
    exp = corridor_sudden_obstacle()
    observe = exp.observer()
    state = np.array([4.0, 2.75, 0.0, 0.0, 0.0])
    ball = exp.scenario.obstacles[0]

    def sees_ball(t):
        obs = observe(exp.scenario, state, t)
        centre = exp.scenario.obstacles.positions([t])[0, 0]
        return bool(np.any(np.hypot(*(obs.obstacle_centers - centre).T) < ball.radius + 1e-6))

    assert not sees_ball(0.0)                      # at rest behind the wall
    assert sees_ball(ball.appear_time + 4.0)       # in the corridor


# -- navigation metrics --------------------------------------------------------------------------

def test_back_off_and_deviation_on_a_known_trajectory():
    from edwa_opt.navigation_metrics import (back_off_distance, heading_variation,
                                             path_deviation, reverse_distance)
    path = np.array([[0.0, 0.0], [10.0, 0.0]])
    # Forward to x = 4, back to x = 2.5 (1.5 m of lost progress), then on to 6, 0.5 m aside.
    xy = np.array([[0, 0], [2, 0], [4, 0], [3, 0.2], [2.5, 0.5], [4, 0.5], [6, 0.5]], float)
    assert back_off_distance(xy, path) == pytest.approx(1.5)
    assert path_deviation(xy, path) == pytest.approx(0.5)
    assert reverse_distance([0.5, -0.2, -0.3, 0.4], 0.1) == pytest.approx(0.05)
    assert heading_variation([0.0, 3.0, -3.0]) == pytest.approx(3.0 + (2 * math.pi - 6.0))


def test_navigation_metrics_row(scripted_planner):
    from edwa_opt.navigation_metrics import NAVIGATION_METRICS, navigation_metrics

    exp = _room(sensor=None)
    res = navigate(scripted_planner([[0.4, 0.0]], dt=0.1), exp, max_steps=120)
    row = navigation_metrics(res)
    assert set(NAVIGATION_METRICS) <= set(row)
    assert row["outcome"] == "goal" and row["back_off"] == 0.0 and row["replans"] == 0
    assert row["max_deviation"] == pytest.approx(0.0, abs=1e-9)


def test_experiment_planner_defaults_apply_only_where_accepted_and_yield_to_the_caller():
    exp = get_navigation_fixture("corridor_sudden_obstacle")
    assert exp.planner_defaults == {"max_obstacles": 20}
    assert exp.build_planner("nmpc").config.max_obstacles == 20
    assert exp.build_planner("nmpc", max_obstacles=12).config.max_obstacles == 12
    dwa = exp.build_planner("dwa")                      # no such option: left out, no error
    assert dwa.robot == exp.robot
