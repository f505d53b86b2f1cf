"""The closed loop: continuous collision, termination vs truncation, planner failures,
limit saturation, and the log's consistency with the shared dynamics."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from edwa_opt import (ConfigurationError, PlanResult, PlanStatus, RobotLimits, Scenario,
                      StaticObstacle,
                      WaypointObstacle, make_planner, observe, simulate)
from edwa_opt.simulator import OUTCOMES, swept_clearance
from formulations.dynamics import unicycle_step

finite = dict(allow_nan=False, allow_infinity=False)


def _sample_gaps(log):
    """Robot-obstacle gaps at the sample instants only (what a discrete check would see)."""
    diff = log.states[:, None, :2] - log.obstacle_positions
    return np.hypot(diff[..., 0], diff[..., 1]) - log.obstacle_radii - log.robot_radius


# -- collision ---------------------------------------------------------------------------------

def test_thin_static_obstacle_between_sample_instants_is_caught(make_scenario,
                                                                scripted_planner):
    # At 1 m/s the robot is at x = 0.5 and x = 0.6 at t = 0.5 s and 0.6 s; a 2 cm obstacle
    # at x = 0.55 lies between those instants, 3 cm from both.
    scene = make_scenario(start_velocity=(1.0, 0.0), goal=(5.0, 0.0),
                          obstacles=[StaticObstacle((0.55, 0.0), 0.02)])
    log = simulate(scripted_planner([(1.0, 0.0)]), scene)
    assert log.outcome == "collision" and log.terminated and not log.truncated
    assert log.n_steps == 6 and "step 5" in log.message
    assert np.all(_sample_gaps(log) > 0.029)         # every sample instant is clear
    assert log.clearance[-1] < 0 and np.all(log.clearance[:-1] > 0)


def test_fast_obstacle_crossing_between_instants_is_caught(make_scenario, scripted_planner):
    # The robot stands still at (5, 5); a 5 cm obstacle at 10 m/s crosses it at t = 0.05 s,
    # 0.45 m away at both t = 0 and t = 0.1 s.
    crossing = WaypointObstacle([(4.5, 5.0), (9.5, 5.0)], speed=10.0, radius=0.05)
    scene = make_scenario(start=(5.0, 5.0, 0.0), bounds=(0, 10, 0, 10), obstacles=[crossing])
    log = simulate(scripted_planner([(0.0, 0.0)]), scene)
    assert log.outcome == "collision" and log.n_steps == 1
    assert np.all(_sample_gaps(log) > 0.4)


@given(offset=st.floats(0.0, 0.5, **finite), v=st.floats(0.05, 1.0, **finite),
       x_obs=st.floats(-0.2, 0.3, **finite))
def test_swept_clearance_brackets_the_true_minimum(offset, v, x_obs):
    """Driving straight along y = 0 past a point obstacle at (x_obs, offset): the true
    minimum gap over the step is known in closed form."""
    r, dt, res = 0.1, 0.1, 1e-3
    with warnings.catch_warnings():  # the obstacle may cover the start: only the check runs
        warnings.simplefilter("ignore")
        scene = Scenario(name="pass-by", bounds=(-1, 1, -1, 1), start=(0, 0, 0), goal=(1, 0),
                         obstacles=[StaticObstacle((x_obs, offset), r)], allow_blocked=True)
    closest_x = min(max(x_obs, 0.0), v * dt)          # nearest point of the segment
    true_min = math.hypot(x_obs - closest_x, offset) - r
    got = swept_clearance(np.zeros(3), np.array([v, 0.0]), 0.0, dt, scene, 0.0, res)
    assert true_min - res - 1e-12 <= got <= true_min + 1e-12


def test_swept_clearance_without_obstacles_is_infinite(make_scenario):
    assert swept_clearance(np.zeros(3), np.array([1.0, 0.0]), 0.0, 0.1, make_scenario(), 0.0) \
        == math.inf


def test_robot_radius_counts(make_scenario, scripted_planner):
    scene = make_scenario(start_velocity=(0.5, 0.0), goal=(9.0, 0.0),
                          obstacles=[StaticObstacle((2.0, 0.6), 0.5)])
    point = simulate(scripted_planner([(0.5, 0.0)]), scene, max_steps=60)
    assert point.outcome == "timeout"
    assert point.clearance.min() == pytest.approx(0.1, abs=1.1e-3)
    disc = simulate(scripted_planner([(0.5, 0.0)]), scene, RobotLimits.paper().replace(radius=0.2),
                    max_steps=60)
    assert disc.outcome == "collision" and disc.robot_radius == 0.2


# -- how episodes end ------------------------------------------------------------------------

def test_step_cap_truncates(make_scenario, scripted_planner):
    log = simulate(scripted_planner([(0.5, 0.0)]), make_scenario(max_steps=7))
    assert log.outcome == "timeout" and log.truncated and not log.terminated
    assert log.n_steps == 7 and "step cap of 7" in log.message
    assert simulate(scripted_planner([(0.5, 0.0)]), make_scenario(), max_steps=3).n_steps == 3
    # Integers drawn by numpy (as in a sweep) are integers too.
    assert simulate(scripted_planner([(0.5, 0.0)]), make_scenario(),
                    max_steps=np.int64(4)).n_steps == 4


def test_goal_terminates(make_scenario, scripted_planner):
    scene = make_scenario(goal=(1.0, 0.0), goal_tolerance=0.25)
    log = simulate(scripted_planner([(0.5, 0.0)]), scene)
    # v = 0.3, 0.5, 0.5, ...: x = 0.03, 0.08, 0.13, ... reaches 0.75 after 16 steps.
    x = np.cumsum(np.r_[0.3, np.full(30, 0.5)] * 0.1)
    expected = int(np.argmax(x >= 0.75)) + 1
    assert log.outcome == "goal" and log.success and log.terminated and not log.truncated
    assert log.n_steps == expected
    assert math.hypot(*(log.states[-1, :2] - [1.0, 0.0])) <= 0.25
    assert math.hypot(*(log.states[-2, :2] - [1.0, 0.0])) > 0.25


def test_start_inside_the_goal_takes_no_step(make_scenario, scripted_planner):
    log = simulate(scripted_planner([(1.0, 0.0)]), make_scenario(goal=(0.1, 0.0)))
    assert log.outcome == "goal" and log.n_steps == 0 and log.states.shape == (1, 5)


@pytest.mark.parametrize("kwargs, match", [
    (dict(raise_at=3), "RuntimeError: scripted failure"),
    (dict(raise_at=0, error=ValueError("bad state")), "ValueError: bad state"),
])
def test_planner_exception_ends_the_episode_not_the_sweep(make_scenario, scripted_planner,
                                                          kwargs, match):
    planner = scripted_planner([(0.5, 0.0)], **kwargs)
    log = simulate(planner, make_scenario())
    assert log.outcome == "planner_error" and log.terminated and not log.success
    assert match in log.message
    n = kwargs["raise_at"]
    # the n planned steps, then one recorded braking step (the robot does not coast on)
    assert log.n_steps == n + 1 and log.states.shape == (n + 2, 5) and len(log.statuses) == n + 1
    assert log.compute_times.shape == log.clearance.shape == (n + 1,)
    assert log.statuses[-1] == "solver_failure" and "braking step" in log.message


def test_non_finite_command_and_wrong_return_type_are_planner_errors(make_scenario,
                                                                     scripted_planner):
    log = simulate(scripted_planner([(0.5, 0.0), (math.nan, 0.0)]), make_scenario())
    assert log.outcome == "planner_error" and log.n_steps == 2 and "non-finite" in log.message

    class Sloppy:
        name = "sloppy"

        def reset(self, observation=None):
            pass

        def plan(self, observation):
            return (0.5, 0.0)

    log = simulate(Sloppy(), make_scenario())
    assert log.outcome == "planner_error" and "not PlanResult" in log.message


def test_reset_failure_is_a_planner_error(make_scenario, scripted_planner):
    class BrokenReset:
        name = "broken-reset"

        def reset(self, observation=None):
            raise RuntimeError("cannot reset")

        def plan(self, observation):  # pragma: no cover - never reached
            raise AssertionError

    log = simulate(BrokenReset(), make_scenario())
    assert log.outcome == "planner_error" and "cannot reset" in log.message
    assert log.n_steps == 1 and log.statuses == ("solver_failure",)  # the braking step


def test_outcomes_are_the_documented_ones():
    assert OUTCOMES == ("goal", "collision", "timeout", "planner_error", "observer_error",
                        "metric_error", "stuck")


# -- limits ------------------------------------------------------------------------------------

def test_out_of_window_requests_are_saturated_and_counted(make_scenario, scripted_planner,
                                                          robot):
    # From rest with a = 3 m/s², δ = 4 rad/s², dt = 0.1: |Δv| ≤ 0.3, |Δω| ≤ 0.4 per step.
    requests = [(0.2, 0.0), (0.5, 0.0), (0.5, 0.0), (0.5, -0.5), (0.5, -0.5), (2.0, 0.0)]
    log = simulate(scripted_planner(requests), make_scenario(max_steps=6), robot)
    np.testing.assert_array_equal(log.requested, requests)
    np.testing.assert_allclose(log.commands, [(0.2, 0.0), (0.5, 0.0), (0.5, 0.0), (0.5, -0.4),
                                              (0.5, -0.5), (0.8, -0.1)], atol=1e-12)
    np.testing.assert_array_equal(log.violations, [False, False, False, True, False, True])
    assert log.n_violations == 2


def test_velocity_box_is_enforced(make_scenario, scripted_planner, robot):
    log = simulate(scripted_planner([(5.0, 9.0)]), make_scenario(max_steps=40), robot)
    assert log.n_violations == 40
    assert np.all(log.commands[:, 0] <= robot.v_max) and np.all(log.commands[:, 0] >= 0)
    assert np.all(np.abs(log.commands[:, 1]) <= robot.omega_max)
    dv = np.abs(np.diff(log.states[:, 3:5], axis=0))
    assert np.all(dv[:, 0] <= robot.linear_accel * 0.1 + 1e-12)
    assert np.all(dv[:, 1] <= robot.angular_accel * 0.1 + 1e-12)
    np.testing.assert_allclose(log.commands[-1], [1.0, 2.0])


def test_dt_mismatch_raises(make_scenario, scripted_planner):
    with pytest.raises(ConfigurationError, match=r"has dt=0.2 but scenario 'test' has dt=0.1"):
        simulate(scripted_planner([(0.5, 0.0)], dt=0.2), make_scenario())
    with pytest.raises(ConfigurationError, match="must match"):
        simulate(make_planner("goal-seeking", dt=0.05), make_scenario())


@pytest.mark.parametrize("kwargs, match", [
    (dict(max_steps=0), r"max_steps must be an integer >= 1"),
    (dict(max_steps=2.5), r"max_steps must be an integer >= 1, got 2.5"),
    (dict(collision_resolution=0.0), r"collision_resolution must be in \(0, inf\)"),
])
def test_bad_simulate_arguments(make_scenario, scripted_planner, kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        simulate(scripted_planner([(0.5, 0.0)]), make_scenario(), **kwargs)


# -- the log and the observations ---------------------------------------------------------------

def test_goal_seeking_reaches_the_goal_in_a_free_scene(make_scenario):
    scene = make_scenario(start=(0.0, 0.0, 0.1 * math.pi))
    log = simulate(make_planner("goal-seeking", preset="printed-values"), scene)
    assert log.outcome == "goal" and log.planner == "goal-seeking"
    assert log.n_violations == 0 and set(log.statuses) == {"ok"}
    assert math.hypot(*(log.states[-1, :2] - scene.goal_xy)) <= scene.goal_tolerance
    # The straight-line distance 14.1 m at ≤ 1 m/s takes at least 141 steps.
    assert 136 <= log.n_steps <= 250


def test_log_is_consistent_with_the_shared_dynamics(make_scenario, scripted_planner):
    scene = make_scenario(obstacles=[StaticObstacle((8.0, 2.0), 0.4),
                                     WaypointObstacle([(6, 6), (9, 6), (9, 9)], 0.3, 0.3)])
    requests = [(0.4, 0.3), (0.7, 0.5), (0.9, -0.2), (1.0, 0.0)]
    log = simulate(scripted_planner(requests), scene, max_steps=30, record_predictions=True)
    n = log.n_steps
    assert n == 30 and log.times.shape == (31,) and log.states.shape == (31, 5)
    np.testing.assert_allclose(log.times, 0.1 * np.arange(31))
    for k in range(n):
        np.testing.assert_allclose(log.states[k + 1, :3],
                                   unicycle_step(log.states[k, :3], log.commands[k], 0.1),
                                   atol=1e-14)
    np.testing.assert_array_equal(log.states[1:, 3:], log.commands)
    np.testing.assert_array_equal(log.states[0], scene.start_state)
    np.testing.assert_allclose(log.obstacle_positions, scene.obstacles.positions(log.times))
    np.testing.assert_array_equal(log.obstacle_radii, [0.4, 0.3])
    np.testing.assert_allclose(log.compute_times, 1e-3 * np.arange(1, n + 1))  # planner's own
    np.testing.assert_array_equal(log.objectives, np.arange(n))
    assert len(log.predictions) == n and log.predictions[0].shape == (1, 3)
    assert log.statuses == ("ok",) * n
    assert simulate(scripted_planner(requests), scene, max_steps=3).predictions == ()


def test_observations_hold_the_state_obstacles_and_time(make_scenario, scripted_planner):
    scene = make_scenario(start=(1.0, 2.0, 0.3), start_velocity=(0.2, 0.1),
                          obstacles=[WaypointObstacle([(6, 6), (9, 6)], 0.5, 0.3)])
    planner = scripted_planner([(0.4, 0.2)])
    log = simulate(planner, scene, max_steps=5)
    assert len(planner.observations) == 5 and planner.resets == 1
    for k, obs in enumerate(planner.observations):
        np.testing.assert_array_equal(obs.state, log.states[k])
        assert obs.time == pytest.approx(0.1 * k)
        np.testing.assert_array_equal(obs.goal, scene.goal_xy)
        np.testing.assert_array_equal(obs.start, [1.0, 2.0])
        pos, vel = scene.obstacles.state([0.1 * k])
        np.testing.assert_allclose(obs.obstacle_centers, pos[0])
        np.testing.assert_allclose(obs.obstacle_velocities, vel[0])
        np.testing.assert_array_equal(obs.obstacle_radii, [0.3])
    direct = observe(scene, scene.start_state, 0.0)
    np.testing.assert_array_equal(direct.state, planner.observations[0].state)


def test_statuses_are_recorded(make_scenario, scripted_planner):
    planner = scripted_planner([(0.3, 0.0)], status=PlanStatus.INFEASIBLE)
    log = simulate(planner, make_scenario(max_steps=4))
    assert log.statuses == ("infeasible",) * 4


def test_a_sweep_survives_a_failing_planner(make_scenario, scripted_planner):
    planners = [scripted_planner([(0.5, 0.0)], raise_at=2), make_planner("goal-seeking")]
    outcomes = [simulate(p, make_scenario()).outcome for p in planners]
    assert outcomes == ["planner_error", "goal"]


# -- the plant ----------------------------------------------------------------------------------

def test_euler_plant_steps_like_the_shared_euler_step(make_scenario, scripted_planner):
    scene = make_scenario(obstacles=[StaticObstacle((8.0, 2.0), 0.4)])
    requests = [(0.4, 0.3), (0.7, 0.5), (0.9, -0.2), (1.0, 0.0)]
    log = simulate(scripted_planner(requests), scene, max_steps=20, plant="euler")
    assert log.plant == "euler" and log.n_steps == 20
    for k in range(log.n_steps):
        np.testing.assert_array_equal(
            log.states[k + 1, :3],
            unicycle_step(log.states[k, :3], log.commands[k], 0.1, integrator="euler"))
    # By hand, the first step from (0, 0, 0) at (0.3, 2.0) after saturation: the robot moves
    # 0.03 m along its current heading (x), then turns by 0.2 rad.
    assert log.commands[0].tolist() == pytest.approx([0.3, 0.3])
    np.testing.assert_allclose(log.states[1, :3], [0.03, 0.0, 0.03], atol=1e-15)


def test_default_plant_is_the_exact_arc(make_scenario, scripted_planner):
    scene = make_scenario()
    log = simulate(scripted_planner([(0.5, 0.4)]), scene, max_steps=5)
    assert log.plant == "exact"
    np.testing.assert_array_equal(log.states[1, :3],
                                  unicycle_step(log.states[0, :3], log.commands[0], 0.1))
    assert not np.allclose(log.states[-1, :3],
                           simulate(scripted_planner([(0.5, 0.4)]), scene, max_steps=5,
                                    plant="euler").states[-1, :3])


def test_euler_plant_sweeps_the_straight_segment(make_scenario, scripted_planner):
    # (1 m/s, 2 rad/s) from (0, 0, 0): the Euler robot drives the segment (0, 0)-(0.1, 0), the
    # exact robot the arc of radius 0.5 m ending at (0.5 sin 0.2, 0.5 (1 - cos 0.2)) =
    # (0.0993, 0.0100). A 3 mm disc at (0.1, -0.002) overlaps the segment's end by 1 mm and
    # stays about 8 mm clear of the arc.
    scene = make_scenario(start_velocity=(1.0, 2.0), goal=(5.0, 5.0),
                          obstacles=[StaticObstacle((0.1, -0.002), 0.003)])
    euler = simulate(scripted_planner([(1.0, 2.0)]), scene, max_steps=1, plant="euler")
    exact = simulate(scripted_planner([(1.0, 2.0)]), scene, max_steps=1)
    assert euler.outcome == "collision"
    assert exact.outcome == "timeout" and exact.clearance[0] > 0.007


def test_unknown_plant_is_an_error(make_scenario, scripted_planner):
    with pytest.raises(ConfigurationError, match="plant must be one of"):
        simulate(scripted_planner([(0.5, 0.0)]), make_scenario(), plant="rk4")
# -- walls -------------------------------------------------------------------------------------
def test_crossing_a_wall_is_a_collision_even_for_a_point_robot(make_scenario, scripted_planner):
    scene = make_scenario(goal=(9.0, 0.0), walls=[[[1.0, -1.0], [1.0, 1.0]]])
    point = RobotLimits.paper().replace(radius=0.0)
    log = simulate(scripted_planner([[1.0, 0.0]]), scene, point)
    # the episode ends in the step during which the robot's centre reaches the wall
    assert log.outcome == "collision" and "wall" in log.message
    assert log.states[-2, 0] < 1.0 <= log.states[-1, 0]
    disc = RobotLimits.paper().replace(radius=0.3)
    log = simulate(scripted_planner([[1.0, 0.0]]), scene, disc)
    assert log.outcome == "collision" and log.states[-2, 0] < 0.7 <= log.states[-1, 0]
    assert log.clearance[-1] < 0 <= log.clearance[-2]


def test_walls_beside_the_path_leave_the_episode_unchanged(make_scenario, scripted_planner):
    scene = make_scenario(goal=(5.0, 0.0))
    walled = scene.replace(walls=[[[0.0, 1.0], [6.0, 1.0]], [[0.0, -1.0], [6.0, -1.0]]])
    a = simulate(scripted_planner([[1.0, 0.0]]), scene)
    b = simulate(scripted_planner([[1.0, 0.0]]), walled)
    assert a.outcome == b.outcome == "goal"
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_allclose(b.clearance, 1.0, atol=1e-12)   # point robot, walls 1 m away


# -- stuck -------------------------------------------------------------------------------------
def test_standing_still_is_stuck_only_when_asked(make_scenario, scripted_planner):
    from edwa_opt.stuck import StuckCriterion

    scene = make_scenario(max_steps=300)
    log = simulate(scripted_planner([[0.0, 0.0]]), scene)
    assert log.outcome == "timeout" and log.n_steps == 300
    log = simulate(scripted_planner([[0.0, 0.5]]), scene, stuck=StuckCriterion(window=5.0))
    # turning in place: stuck as soon as 5 s (50 steps) have passed
    assert log.outcome == "stuck" and log.n_steps == 50 and log.terminated
    assert not log.truncated and "no progress" in log.message


def test_driving_to_the_goal_is_never_stuck(make_scenario, scripted_planner):
    from edwa_opt.stuck import StuckCriterion

    log = simulate(scripted_planner([[0.2, 0.0]]), make_scenario(goal=(5.0, 0.0), max_steps=400),
                   stuck=StuckCriterion(window=2.0, displacement=0.3, progress=0.3))
    assert log.outcome == "goal"


def test_stuck_must_be_a_criterion(make_scenario, scripted_planner):
    with pytest.raises(ConfigurationError, match="stuck must be a StuckCriterion"):
        simulate(scripted_planner([[0.0, 0.0]]), make_scenario(), stuck=10.0)
# -- issue 15: exact contact ---------------------------------------------------------------------

@pytest.mark.parametrize("gap", [1e-4, 3e-4, 7e-4])
def test_a_near_miss_is_not_a_collision_and_its_gap_is_exact(make_scenario, gap):
    """Driving straight along y = 0 past a disc whose surface comes ``gap`` metres from the
    path at the middle of the step: the 1 mm Lipschitz bound alone counted these as contact."""
    r, v, dt = 0.3, 1.0, 0.1
    scene = make_scenario(bounds=(-1, 2, -1, 2), goal=(1.5, 1.5),
                          obstacles=[StaticObstacle((0.05, r + gap), r)])
    got = swept_clearance(np.zeros(3), np.array([v, 0.0]), 0.0, dt, scene, 0.0)
    assert got == pytest.approx(gap, abs=1e-9)
    # and in closed loop: the step that passes by is recorded, not a collision
    log = simulate(scripted := _Const((v, 0.0)), scene.replace(start_velocity=(v, 0.0)),
                   max_steps=1)
    assert scripted.calls == 1 and log.outcome == "timeout"
    assert log.clearance[0] == pytest.approx(gap, abs=1e-9)


def test_a_grazing_arc_past_a_moving_disc_has_its_exact_gap(make_scenario):
    """A turning robot and a disc moving across its path: the exact minimum over the step
    (a dense brute-force evaluation of the same motion) is what is reported."""
    from formulations.dynamics import arc_pose

    obstacle = WaypointObstacle([(0.2, -0.5), (0.2, 1.5)], speed=0.3, radius=0.2, phase=0.45)
    scene = make_scenario(bounds=(-1, 2, -1, 2), goal=(1.5, 1.5), obstacles=[obstacle])
    command = np.array([0.8, 1.5])
    t = np.linspace(0.0, 0.1, 2_000_001)
    x, y, _ = arc_pose(0.0, 0.0, 0.0, command[0], command[1], t)
    c = scene.obstacles.positions(t)[:, 0]
    truth = float(np.min(np.hypot(x - c[:, 0], y - c[:, 1]) - 0.2))
    shifted = scene.replace(obstacles=[WaypointObstacle(
        [(0.2, -0.5), (0.2, 1.5)], speed=0.3, radius=0.2 + truth - 1e-4, phase=0.45)])
    got = swept_clearance(np.zeros(3), command, 0.0, 0.1, shifted, 0.0)
    assert got == pytest.approx(1e-4, abs=1e-8)


class _Const:
    name = "const"

    def __init__(self, command):
        self.command, self.calls = command, 0

    def reset(self, observation=None):
        pass

    def plan(self, observation):
        self.calls += 1
        return PlanResult(command=self.command, status=PlanStatus.OK)


# -- issue 15: nothing escapes the loop ----------------------------------------------------------

def test_an_observer_error_is_a_recorded_outcome_not_a_crash(make_scenario, scripted_planner):
    def observer(scenario, state, t):
        if t > 0.25:
            obs = observe(scenario, state, t)
            object.__setattr__(obs, "obstacle_centers", np.array([[math.nan, 0.0]]))
            raise ValueError(f"sensor failed at t = {t:.1f}")
        return observe(scenario, state, t)

    log = simulate(scripted_planner([(0.5, 0.0)]), make_scenario(start_velocity=(0.5, 0.0)),
                   observer=observer)
    assert log.outcome == "observer_error" and log.terminated
    assert "Traceback" in log.message and "ValueError: sensor failed at t = 0.3" in log.message
    # three planned steps, then one braking step inside V_d (a_max·dt = 0.3 m/s below 0.5)
    assert log.n_steps == 4 and log.statuses[-1] == "solver_failure"
    np.testing.assert_allclose(log.commands[-1], [0.5 - RobotLimits.paper().linear_accel * 0.1,
                                                  0.0])


def test_the_first_observation_failing_is_an_observer_error(make_scenario, scripted_planner):
    def observer(scenario, state, t):
        raise RuntimeError("no sensor")

    log = simulate(scripted_planner([(0.5, 0.0)]), make_scenario(), observer=observer)
    assert log.outcome == "observer_error" and "RuntimeError: no sensor" in log.message


def test_a_clearance_check_error_is_a_metric_error(make_scenario, scripted_planner):
    def extra(*args):
        raise FloatingPointError("grid lookup overflowed")

    log = simulate(scripted_planner([(0.5, 0.0)]), make_scenario(), extra_clearance=extra)
    assert log.outcome == "metric_error" and "FloatingPointError" in log.message
    nan_log = simulate(scripted_planner([(0.5, 0.0)]), make_scenario(),
                       extra_clearance=lambda *a: math.nan)
    assert nan_log.outcome == "metric_error" and "NaN" in nan_log.message


def test_after_a_planner_error_the_robot_brakes_within_v_d(make_scenario, scripted_planner):
    robot = RobotLimits.paper()
    scene = make_scenario(start_velocity=(1.0, 1.5))
    log = simulate(scripted_planner([(1.0, 1.5)], raise_at=5), scene, robot)
    assert log.outcome == "planner_error" and log.n_steps == 6
    before, braking = log.commands[-2], log.commands[-1]
    dv, dw = robot.linear_accel * scene.dt, robot.angular_accel * scene.dt
    np.testing.assert_allclose(braking, [max(before[0] - dv, 0.0), max(before[1] - dw, 0.0)])
    assert log.statuses[-1] == "solver_failure" and not log.violations[-1]
    # the braking step is integrated and its clearance recorded like any other
    np.testing.assert_allclose(log.states[-1, :3], unicycle_step(log.states[-2, :3], braking, 0.1))
    assert log.clearance.shape == (6,)


@pytest.mark.parametrize("velocity, match", [
    ((5.0, 0.0), r"v must be in \[0, 1\] m/s"),
    ((-0.5, 0.0), r"v must be in \[0, 1\] m/s"),
    ((0.5, 3.0), r"omega in \[-2, 2\] rad/s"),
])
def test_start_velocity_outside_the_robot_limits_is_an_error(make_scenario, scripted_planner,
                                                             velocity, match):
    with pytest.raises(ConfigurationError, match=r"start_velocity .* outside the robot's limits"):
        simulate(scripted_planner([(0.5, 0.0)]), make_scenario(start_velocity=velocity))
    with pytest.raises(ConfigurationError, match=match):
        simulate(scripted_planner([(0.5, 0.0)]), make_scenario(start_velocity=velocity))
