"""The planner protocol: Observation validation and immutability, PlanResult's fixed fields."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt import InputError, Observation, PlanResult, PlanStatus, make_planner
from edwa_opt.protocol import Planner
from formulations.costs import TERM_KEYS


def _obs(**changes):
    fields = dict(state=[0.0, 0.0, 0.0, 0.0, 0.0], goal=[10.0, 10.0], start=[0.0, 0.0])
    fields.update(changes)
    return Observation(**fields)


@pytest.mark.parametrize("changes, match", [
    (dict(state=[0, 0, 0, 0]), r"state must have shape \(5,\), got \(4,\)"),
    (dict(state=[0, 0, math.nan, 0, 0]), r"state must be finite"),
    (dict(goal=[1, 2, 3]), r"goal must have shape \(2,\)"),
    (dict(goal=[math.inf, 0]), r"goal must be finite"),
    (dict(start=[0]), r"start must have shape \(2,\)"),
    (dict(obstacle_centers=[[1, 2, 3]], obstacle_radii=[0.5]),
     r"obstacle_centers must have shape \(-1, 2\)"),
    (dict(obstacle_centers=[[1, 2]], obstacle_radii=[0.5, 0.5]),
     r"obstacle_radii must have shape \(1,\)"),
    (dict(obstacle_centers=[[1, 2]], obstacle_radii=[-0.5]), r"obstacle_radii must be > 0"),
    (dict(obstacle_centers=[[1, 2]], obstacle_radii=[0.0]), r"obstacle_radii must be > 0"),
    (dict(obstacle_centers=[[1, math.nan]], obstacle_radii=[0.5]),
     r"obstacle_centers must be finite"),
    (dict(obstacle_centers=[[1, 2]], obstacle_radii=[0.5], obstacle_velocities=[[1, 2], [3, 4]]),
     r"obstacle_velocities must have shape \(1, 2\)"),
    (dict(time=math.nan), r"time must be a finite number of seconds"),
    (dict(time=True), r"time must be a finite number of seconds"),
    (dict(time="0"), r"time must be a finite number of seconds"),
    (dict(walls=[[0, 0, 1, 1]]), r"walls: walls must have shape \(N, 2, 2\)"),
    (dict(walls=[[[0, 0], [0, 0]]]), r"walls: walls \[0\] have zero length"),
    (dict(walls=[[[0, 0], [math.nan, 1]]]), r"walls: walls must have finite coordinates"),
    (dict(walls=[[[0, 0], [2e6, 1]]]), r"walls must be finite with \|value\| <= 1e\+06"),
])
def test_malformed_observations_are_rejected(changes, match):
    with pytest.raises(InputError, match=match):
        _obs(**changes)


def test_observation_is_a_read_only_copy():
    state = np.array([1.0, 2.0, 0.3, 0.5, -0.1])
    centers = np.array([[3.0, 4.0], [5.0, 6.0]])
    obs = _obs(state=state, obstacle_centers=centers, obstacle_radii=[0.5, 0.25], time=2)
    state[0] = 99.0
    centers[0, 0] = 99.0
    assert obs.state[0] == 1.0 and obs.obstacle_centers[0, 0] == 3.0
    with pytest.raises(ValueError):
        obs.state[0] = 5.0
    with pytest.raises(AttributeError):
        obs.time = 3.0
    assert obs.time == 2.0 and isinstance(obs.time, float)
    np.testing.assert_array_equal(obs.pose, [1.0, 2.0, 0.3])
    np.testing.assert_array_equal(obs.velocity, [0.5, -0.1])
    np.testing.assert_array_equal(obs.obstacle_velocities, np.zeros((2, 2)))  # default
    assert obs.n_obstacles == 2


def test_observation_without_obstacles():
    obs = _obs(obstacle_centers=[], obstacle_radii=[])
    assert obs.obstacle_centers.shape == (0, 2) and obs.n_obstacles == 0
    assert obs.obstacle_velocities.shape == (0, 2)
    assert obs.walls.shape == (0, 2, 2) and obs.n_walls == 0


def test_walls_are_a_read_only_copy_and_reach_the_planner_from_the_scenario():
    from edwa_opt.fixtures import get_fixture
    from edwa_opt.simulator import observe

    segment = np.array([[[0.0, 3.0], [4.0, 3.0]]])
    obs = _obs(walls=segment)
    segment[0, 0, 0] = 9.0
    assert obs.walls[0, 0, 0] == 0.0 and obs.n_walls == 1
    with pytest.raises(ValueError):
        obs.walls[0, 0, 0] = 1.0
    one = _obs(walls=[[0.0, 3.0], [4.0, 3.0]])                  # a single (2, 2) segment
    np.testing.assert_array_equal(one.walls, obs.walls)
    scene = get_fixture("classic").replace(walls=[((-1.0, -1.0), (12.0, -1.0))])
    seen = observe(scene, np.zeros(5), 0.0)
    np.testing.assert_array_equal(seen.walls, [[[-1.0, -1.0], [12.0, -1.0]]])


def test_plan_status_values():
    assert [s.value for s in PlanStatus] == ["ok", "fallback", "infeasible", "solver_failure",
                                            "recovery", "standstill"]
    assert PlanStatus("infeasible") is PlanStatus.INFEASIBLE
    assert PlanStatus.OK == "ok"


def test_plan_result_has_fixed_fields_and_defaults():
    r = PlanResult(command=[0.5, 0.1], status="ok")
    assert r.command.shape == (2,) and r.status is PlanStatus.OK and r.success
    assert r.message == "" and r.trajectory.shape == (0, 3) and math.isnan(r.objective)
    assert dict(r.terms) == {} and r.n_samples == 0 and r.n_iterations == 0
    assert r.compute_time == 0.0
    assert dict(r.config) == {}
    with pytest.raises(ValueError):
        r.command[0] = 1.0
    fields = {"command", "status", "message", "trajectory", "objective", "terms", "n_samples",
              "n_iterations", "compute_time", "info", "config"}
    assert set(PlanResult.__dataclass_fields__) == fields


def test_plan_result_normalises_and_reports_failure():
    r = PlanResult(command=np.array([[0.2], [0.0]]), status=PlanStatus.SOLVER_FAILURE,
                   trajectory=np.zeros(9))
    assert r.command.tolist() == [0.2, 0.0] and r.trajectory.shape == (3, 3)
    assert not r.success
    timed = r.with_compute_time(0.25)
    assert timed.compute_time == 0.25 and timed.status is PlanStatus.SOLVER_FAILURE
    with pytest.raises(ValueError):
        PlanResult(command=[0, 0], status="exploded")


def test_goal_seeking_follows_the_protocol():
    planner = make_planner("goal-seeking")
    assert isinstance(planner, Planner)
    obs = _obs(state=[0.0, 0.0, 0.0, 0.0, 0.0], goal=[0.0, 5.0])
    planner.reset(obs)
    result = planner.plan(obs)
    assert isinstance(result, PlanResult) and result.status is PlanStatus.OK
    # Goal straight to the left: turn left as fast as the window allows, do not drive off.
    np.testing.assert_allclose(result.command, [0.0, 0.4], atol=1e-12)
    assert result.trajectory.shape == (planner.config.horizon_steps + 1, 3)
    np.testing.assert_array_equal(result.trajectory[0], [0.0, 0.0, 0.0])
    assert result.compute_time > 0 and result.n_samples == 0 and result.n_iterations == 0


def test_goal_seeking_reports_the_shared_terms_of_its_plan():
    """Turning on the spot (command (0, 0.4) for 3 s) at the origin: the end pose is
    (0, 0, 1.2), so heading = 1 − |π/2 − 1.2|/π, Dist = 1, progress = 0, vel = 0; the
    obstacle's surface lies l = 0.8 − 0.5 m away, so dist = 0.3 (L = 1)."""
    planner = make_planner("goal-seeking")
    obs = _obs(goal=[0.0, 5.0], obstacle_centers=[[0.8, 0.0]], obstacle_radii=[0.5])
    result = planner.plan(obs)
    np.testing.assert_allclose(result.command, [0.0, 0.4], atol=1e-12)
    h = 1 - abs(math.pi / 2 - 1.2) / math.pi
    assert tuple(result.terms) == TERM_KEYS
    assert result.terms == pytest.approx(
        {"heading": h, "goal_distance_ratio": 1.0, "weighted_heading": h, "clearance": 0.3,
         "velocity": 0.0, "progress": 0.0, "aim": h}, abs=1e-9)


@pytest.mark.parametrize("name, value", [("n_samples", -1), ("n_iterations", 2.5),
                                         ("n_samples", True)])
def test_plan_result_counts_are_non_negative_integers(name, value):
    with pytest.raises(InputError, match=f"{name} must be an integer >= 0"):
        PlanResult(command=[0, 0], status="ok", **{name: value})
    assert PlanResult(command=[0, 0], status="ok", **{name: np.int64(3)}).__getattribute__(
        name) == 3


def _arrays(value, path="info"):
    """Every numpy array in an info mapping (nested dicts, lists and tuples), with its path."""
    if isinstance(value, np.ndarray):
        yield path, value
    elif isinstance(value, dict):
        for key, item in value.items():
            yield from _arrays(item, f"{path}[{key!r}]")
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            yield from _arrays(item, f"{path}[{i}]")


@pytest.fixture(scope="module")
def builtin_results():
    """Every built-in planner's result on one observation (paper_scene_1's start)."""
    from edwa_opt import get_fixture, observe
    from edwa_opt.planners import BUILTIN_SPECS

    scene = get_fixture("paper_scene_1")
    obs = observe(scene, scene.start_state, 0.0)
    return {spec.name: make_planner(spec.name).plan(obs) for spec in BUILTIN_SPECS}


def test_every_builtin_planner_reports_the_same_term_keys(builtin_results):
    assert len(builtin_results) >= 7
    for name, result in builtin_results.items():
        assert result.status is PlanStatus.OK, name
        assert tuple(result.terms) == TERM_KEYS, name
        assert all(isinstance(v, float) and math.isfinite(v) for v in result.terms.values())
        # eq. 6-8 are rewards in [0, 1] for every planner alike
        for key in ("heading", "clearance", "velocity"):
            assert 0 <= result.terms[key] <= 1, (name, key)


def test_counts_say_what_was_searched_or_iterated(builtin_results):
    for name, result in builtin_results.items():
        if name.startswith("nmpc"):
            assert result.n_iterations >= 1, name
        else:
            assert result.n_iterations == 0, name
        if name in ("dwa", "edwa", "edwa-error"):
            assert result.n_samples == result.info["search"].n_samples > 0
    seeded, nmpc = builtin_results["nmpc-seeded"], builtin_results["nmpc"]
    # the seeded NMPC scored a whole EDWA grid, the cold start only its small grid
    assert seeded.n_samples >= builtin_results["edwa"].n_samples > nmpc.n_samples > 0
    assert builtin_results["goal-seeking"].n_samples == 0


def test_info_holds_every_array_once(builtin_results):
    for name, result in builtin_results.items():
        arrays = list(_arrays(dict(result.info))) + [("trajectory", result.trajectory),
                                                    ("command", result.command)]
        for i, (path_a, a) in enumerate(arrays):
            for path_b, b in arrays[i + 1:]:
                assert not np.shares_memory(a, b), f"{name}: {path_a} and {path_b}"
    assert set(builtin_results["dwa"].info) == {"search"}


# -- Observation.from_arrays and numpy scalar times ------------------------------------------
@pytest.mark.parametrize("t", [np.float64(0.3), np.float32(0.5), np.int64(2), np.array(1.5),
                               np.array([0.7])])
def test_numpy_scalar_times_are_accepted(t):
    obs = Observation(state=np.zeros(5), goal=[1.0, 1.0], start=[0.0, 0.0], time=t)
    assert isinstance(obs.time, float) and obs.time == pytest.approx(float(np.ravel(t)[0]))


def test_from_arrays_accepts_column_vectors_lists_and_transposed_obstacles():
    state = np.array([[1.0], [2.0], [0.5], [0.3], [0.1]])
    centers_n2 = np.array([[3.0, 4.0], [5.0, 6.0], [7.0, 1.0]])
    a = Observation.from_arrays(state=state, goal=[[8.0], [9.0]], start=(0.0, 0.0, 1.0),
                                centers=centers_n2, radii=[[0.5], [0.4], [0.3]],
                                velocities=np.zeros((3, 2)), time=np.float64(0.3))
    b = Observation.from_arrays(state=state.ravel().tolist(), goal=np.array([8.0, 9.0]),
                                start=[0.0, 0.0], centers=centers_n2.T, radii=[0.5, 0.4, 0.3],
                                time=0.3)
    for obs in (a, b):
        np.testing.assert_array_equal(obs.state, state.ravel())
        np.testing.assert_array_equal(obs.obstacle_centers, centers_n2)
        np.testing.assert_array_equal(obs.obstacle_radii, [0.5, 0.4, 0.3])
        np.testing.assert_array_equal(obs.start, [0.0, 0.0])
        assert obs.time == 0.3 and obs.obstacle_velocities.shape == (3, 2)


def test_from_arrays_defaults_pose_scalar_radius_and_start_here():
    obs = Observation.from_arrays(state=[1.0, 2.0, 0.0], goal=[5.0, 5.0],
                                  centers=[3.0, 3.0, 4.0, 4.0], radii=0.25)
    np.testing.assert_array_equal(obs.state, [1.0, 2.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(obs.start, [1.0, 2.0])
    np.testing.assert_array_equal(obs.obstacle_radii, [0.25, 0.25])
    assert Observation.from_arrays(state=np.zeros(5), goal=[1, 1]).n_obstacles == 0


@pytest.mark.parametrize("kwargs, match", [
    (dict(state=np.zeros(4)), r"state must hold 5 values"),
    (dict(centers=[[1.0, 1.0]]), r"radii are needed"),
    (dict(centers=[1.0, 2.0, 3.0], radii=0.5), r"centers must hold \(x, y\) pairs"),
    (dict(centers=[[1.0, 1.0]], radii=0.5, velocities=np.zeros((2, 2))),
     r"velocities must hold 1 \(x, y\) pairs"),
    (dict(time=np.array([0.1, 0.2])), r"time must be a finite number"),
    (dict(goal=[np.nan, 1.0]), r"goal must be finite"),
])
def test_from_arrays_errors_name_the_argument(kwargs, match):
    args = {"state": np.zeros(5), "goal": [1.0, 1.0], **kwargs}
    with pytest.raises(InputError, match=match):
        Observation.from_arrays(**args)


# -- issue 15: the workspace limit, and observations that bypassed validation -----------------

@pytest.mark.parametrize("changes, field", [
    (dict(state=[1e155, 0, 0, 0, 0]), "state"),
    (dict(goal=[0, 2e6]), "goal"),
    (dict(obstacle_centers=[[1e155, 1e155]], obstacle_radii=[0.5]), "obstacle_centers"),
    (dict(obstacle_centers=[[1, 1]], obstacle_radii=[1e7]), "obstacle_radii"),
    (dict(obstacle_centers=[[1, 1]], obstacle_radii=[0.5], obstacle_velocities=[[1e9, 0]]),
     "obstacle_velocities"),
])
def test_values_beyond_the_workspace_limit_are_input_errors(changes, field):
    with pytest.raises(InputError, match=rf"{field} must be finite with \|value\| <= 1e\+06"):
        _obs(**changes)


def test_observation_fault_sees_what_validation_did_not():
    from edwa_opt.validation import observation_fault

    obs = _obs(obstacle_centers=[[3, 3]], obstacle_radii=[0.5])
    assert observation_fault(obs) == ""
    object.__setattr__(obs, "obstacle_centers", np.array([[math.nan, 3.0]]))
    assert "obstacle_centers must be finite with |value| <= 1e+06 (it has non-finite entries)" \
        in observation_fault(obs)
    object.__setattr__(obs, "obstacle_centers", np.array([[1e155, 3.0]]))
    assert "(it has out-of-workspace entries)" in observation_fault(obs)
    object.__setattr__(obs, "obstacle_centers", np.array([[3.0, 3.0]]))
    object.__setattr__(obs, "obstacle_radii", np.array([0.0]))
    assert "obstacle_radii has entries <= 0" in observation_fault(obs)


# ---------------------------------------------------------------- standstill (issue 12)
from hypothesis import given, settings, strategies as st  # noqa: E402

from edwa_opt.protocol import (STANDSTILL_SPEED, STANDSTILL_TURN_RATE, is_standstill,  # noqa: E402
                               mark_standstill, standstill_status)

_speed = st.one_of(st.just(0.0), st.floats(-2e-3, 2e-3), st.floats(-1.0, 1.0))


@settings(max_examples=200, deadline=None)
@given(v=_speed, w=_speed, v0=_speed, w0=_speed, x=st.floats(-3.0, 3.0),
       tol=st.one_of(st.none(), st.floats(0.0, 2.0)))
def test_is_standstill_is_its_definition(v, w, v0, w0, x, tol):
    """At rest (command and measured velocity within the bounds) and farther from the goal
    than its tolerance (0 when unknown): nothing else counts."""
    obs = _obs(state=[x, 0.0, 0.3, v0, w0], goal=[0.0, 0.0], goal_tolerance=tol)
    at_rest = max(abs(v), abs(v0)) <= STANDSTILL_SPEED and max(abs(w), abs(w0)) \
        <= STANDSTILL_TURN_RATE
    assert is_standstill(obs, [v, w]) == (at_rest and abs(x) > (tol or 0.0))


def test_standstill_status_rejudges_only_the_planners_own_optimum():
    still = _obs(state=[1.0, 0.0, 0.0, 0.0, 0.0], goal=[5.0, 0.0], goal_tolerance=0.5)
    reached = _obs(state=[5.2, 0.0, 0.0, 0.0, 0.0], goal=[5.0, 0.0], goal_tolerance=0.5)
    for status in (PlanStatus.OK, PlanStatus.STANDSTILL):
        assert standstill_status(still, [0.0, 0.0], status) is PlanStatus.STANDSTILL
        assert standstill_status(reached, [0.0, 0.0], status) is PlanStatus.OK
        assert standstill_status(still, [0.02, 0.0], status) is PlanStatus.OK
    for status in (PlanStatus.FALLBACK, PlanStatus.INFEASIBLE, PlanStatus.SOLVER_FAILURE,
                   PlanStatus.RECOVERY):
        assert standstill_status(still, [0.0, 0.0], status) is status
    r = PlanResult(command=[0.0, 0.0], status=PlanStatus.OK, message="best of 3")
    marked = mark_standstill(r, still)
    assert marked.status is PlanStatus.STANDSTILL and marked.success
    assert marked.message == "standstill 4.00 m from the goal: best of 3"
    again = mark_standstill(marked, reached)   # judged again (a path follower's goal)
    assert again.status is PlanStatus.OK and again.message == "best of 3"
    assert mark_standstill(r, reached) is r


@pytest.mark.parametrize("tol", [-0.1, math.nan, math.inf, True, "0.5"])
def test_goal_tolerance_is_validated(tol):
    with pytest.raises(InputError, match="goal_tolerance must be a distance"):
        _obs(goal_tolerance=tol)


def test_the_simulator_observes_the_scenarios_goal_tolerance():
    from edwa_opt import get_fixture
    from edwa_opt.simulator import observe

    scenario = get_fixture("classic")
    obs = observe(scenario, scenario.start_state, 0.0)
    assert obs.goal_tolerance == scenario.goal_tolerance
    assert Observation.from_arrays(state=[0, 0, 0], goal=[1, 1],
                                   goal_tolerance=0.2).goal_tolerance == 0.2
