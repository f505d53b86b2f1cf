"""The planner protocol: Observation validation and immutability, PlanResult's fixed fields."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt import InputError, Observation, PlanResult, PlanStatus, make_planner
from edwa_opt.protocol import Planner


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


def test_plan_status_values():
    assert [s.value for s in PlanStatus] == ["ok", "fallback", "infeasible", "solver_failure"]
    assert PlanStatus("infeasible") is PlanStatus.INFEASIBLE
    assert PlanStatus.OK == "ok"


def test_plan_result_has_fixed_fields_and_defaults():
    r = PlanResult(command=[0.5, 0.1], status="ok")
    assert r.command.shape == (2,) and r.status is PlanStatus.OK and r.success
    assert r.message == "" and r.trajectory.shape == (0, 3) and math.isnan(r.objective)
    assert dict(r.terms) == {} and r.n_evaluated == 0 and r.compute_time == 0.0
    with pytest.raises(ValueError):
        r.command[0] = 1.0
    fields = {"command", "status", "message", "trajectory", "objective", "terms", "n_evaluated",
              "compute_time", "info"}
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
    assert result.compute_time > 0 and result.n_evaluated == 1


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
    from edwa_opt.protocol import observation_fault

    obs = _obs(obstacle_centers=[[3, 3]], obstacle_radii=[0.5])
    assert observation_fault(obs) == ""
    object.__setattr__(obs, "obstacle_centers", np.array([[math.nan, 3.0]]))
    assert "obstacle_centers has non-finite entries" in observation_fault(obs)
    object.__setattr__(obs, "obstacle_centers", np.array([[1e155, 3.0]]))
    assert "obstacle_centers has out-of-workspace entries" in observation_fault(obs)
    object.__setattr__(obs, "obstacle_centers", np.array([[3.0, 3.0]]))
    object.__setattr__(obs, "obstacle_radii", np.array([0.0]))
    assert "obstacle_radii has entries <= 0" in observation_fault(obs)
