"""check_planner: every registered planner conforms; each broken rule is named."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from edwa_opt import (ConformanceReport, InputError, Observation, Planner,
                      PlannerConformanceError, PlannerSpec, PlanResult, PlanStatus,
                      available_planners, check_planner, make_planner, register_planner,
                      unregister_planner)
from edwa_opt.conformance import RULES
from edwa_opt.planners.goal_seeking import GoalSeekingConfig, GoalSeekingPlanner


@pytest.mark.parametrize("recovery", [False, None], ids=["bare", "preset"])
@pytest.mark.parametrize("name", available_planners())
def test_every_registered_planner_conforms(name, recovery):
    """Bare, and as the library default builds it (wrapped in its recovery)."""
    planner = make_planner(name, recovery=recovery)
    report = check_planner(planner)
    assert isinstance(report, ConformanceReport)
    assert report.planner == (name if recovery is False else f"{name}+recovery")
    expected = tuple(r for r in RULES if r not in report.skipped)
    assert report.passed == expected
    # Only the baseline without obstacle avoidance skips a rule, and it says why.
    assert set(report.skipped) == ({"boxed_in"} if name == "goal-seeking" else set())
    assert report.horizon_steps == 30  # the paper preset's 3 s at dt = 0.1 s


def test_planner_protocol_declares_dt_and_robot():
    assert {"name", "dt", "robot"} <= set(Planner.__annotations__)

    class NoRobot:
        name, dt = "x", 0.1

        def reset(self, observation=None):
            pass

        def plan(self, observation):
            raise AssertionError("not called")

    assert not isinstance(NoRobot(), Planner)
    assert isinstance(make_planner("dwa"), Planner)


class _Obstinate(GoalSeekingPlanner):
    """A third-party planner: goal seeking that brakes (infeasible) when it starts in contact."""

    def plan(self, observation):
        result = super().plan(observation)
        from formulations.window import braking_command
        gaps = np.hypot(*(observation.obstacle_centers - observation.pose[:2]).T) \
            - observation.obstacle_radii - self.robot.radius
        if gaps.size and gaps.min() <= 0:
            cmd = braking_command(*observation.velocity, self.robot, self.dt)
            return dataclasses.replace(result, command=cmd, status=PlanStatus.INFEASIBLE,
                                       trajectory=np.repeat(observation.pose[None], 31, axis=0))
        return result

    avoids_obstacles = True


def test_a_planner_registered_in_the_test_conforms():
    spec = PlannerSpec(name="test-obstinate", entry_point=_Obstinate, config=GoalSeekingConfig,
                       description="goal seeking that brakes in contact (test)")
    register_planner(spec)
    try:
        assert "test-obstinate" in available_planners()
        report = check_planner(make_planner("test-obstinate"))
        assert report.passed == RULES and not report.skipped
    finally:
        unregister_planner("test-obstinate")
    assert "test-obstinate" not in available_planners()


# ------------------------------------------------------------------ broken planners
class _Wrapper:
    """Delegates to the dwa planner; subclasses break one rule each."""

    def __init__(self):
        self.inner = make_planner("dwa")
        self.name, self.robot, self.config = "broken", self.inner.robot, self.inner.config

    @property
    def dt(self):
        return self.inner.dt

    def reset(self, observation=None):
        self.inner.reset(observation)

    def plan(self, observation):
        return self.inner.plan(observation)


class NoDt(_Wrapper):
    dt = None


class NegativeDt(_Wrapper):
    dt = -0.1


class NoRobot(_Wrapper):
    def __init__(self):
        super().__init__()
        self.robot = {"v_max": 1.0}


class StringStatus(_Wrapper):
    def plan(self, observation):
        result = super().plan(observation)
        object.__setattr__(result, "status", "ok")
        return result


class NegativeComputeTime(_Wrapper):
    def plan(self, observation):
        return dataclasses.replace(super().plan(observation), compute_time=-1.0)


class ShortTrajectory(_Wrapper):
    def plan(self, observation):
        result = super().plan(observation)
        return dataclasses.replace(result, trajectory=result.trajectory[:-1])


class TrajectoryElsewhere(_Wrapper):
    def plan(self, observation):
        result = super().plan(observation)
        return dataclasses.replace(result, trajectory=result.trajectory + [1.0, 0.0, 0.0])


class OutsideWindow(_Wrapper):
    def plan(self, observation):  # full speed at once, whatever the current velocity
        return dataclasses.replace(super().plan(observation), command=[self.robot.v_max, 0.0])


class NotOkInTheOpen(_Wrapper):
    def plan(self, observation):
        return dataclasses.replace(super().plan(observation), status=PlanStatus.FALLBACK)


class IgnoresObstacles(_Wrapper):
    def plan(self, observation):
        empty = Observation(state=observation.state, goal=observation.goal,
                            start=observation.start, time=observation.time)
        return super().plan(empty)


class BrakesSoftly(_Wrapper):
    def plan(self, observation):
        result = super().plan(observation)
        if result.status is PlanStatus.INFEASIBLE:  # keeps the current velocity
            return dataclasses.replace(result, command=observation.velocity)
        return result


class NanCommand(_Wrapper):
    def plan(self, observation):
        if not np.all(np.isfinite(observation.state)):
            return PlanResult(command=[math.nan, math.nan], status=PlanStatus.SOLVER_FAILURE,
                              trajectory=np.zeros((31, 3)))
        return super().plan(observation)


class WrongError(_Wrapper):
    def plan(self, observation):
        if not np.all(np.isfinite(observation.goal)):
            raise ZeroDivisionError("goal")
        return super().plan(observation)


class OkOnNan(_Wrapper):
    def plan(self, observation):
        if not np.all(np.isfinite(observation.obstacle_centers)):
            return dataclasses.replace(super().plan(Observation(
                state=observation.state, goal=observation.goal, start=observation.start)))
        return super().plan(observation)


class ClaimsStandstill(_Wrapper):
    """Reports every plan near an obstacle as a standstill, moving or not."""

    def plan(self, observation):
        result = super().plan(observation)
        if observation.n_obstacles and result.status is PlanStatus.OK:
            return dataclasses.replace(result, status=PlanStatus.STANDSTILL)
        return result


class StandstillOnTheGoal(_Wrapper):
    """Reports a rest on the goal (reached) as a standstill."""

    def plan(self, observation):
        result = super().plan(observation)
        if not np.any(observation.velocity) and result.status is PlanStatus.OK:
            return dataclasses.replace(result, command=[0.0, 0.0], status=PlanStatus.STANDSTILL)
        return result


class Noisy(_Wrapper):
    def __init__(self):
        super().__init__()
        self.rng = np.random.default_rng(0)

    def plan(self, observation):
        result = super().plan(observation)
        if result.status is not PlanStatus.OK:
            return result
        return dataclasses.replace(result, command=result.command + [0.0, 1e-3 * self.rng.random()])


class ForgetsOneStep(_Wrapper):
    """reset() forgets only the last plan: the command depends on the older history."""

    def __init__(self):
        super().__init__()
        self.history = []

    def reset(self, observation=None):
        super().reset(observation)
        if self.history:
            self.history.pop()

    def plan(self, observation):
        result = super().plan(observation)
        scale = 1.0 / (1 + len(self.history))
        self.history.append(observation.time)
        if result.status is not PlanStatus.OK:
            return result
        return dataclasses.replace(result, command=result.command * scale)


class ResetToggles(_Wrapper):
    """reset() flips a flag instead of clearing it: one reset and two differ."""

    def __init__(self):
        super().__init__()
        self.flag = False

    def reset(self, observation=None):
        super().reset(observation)
        self.flag = not self.flag

    def plan(self, observation):
        result = super().plan(observation)
        if self.flag or result.status is not PlanStatus.OK:
            return result
        return dataclasses.replace(result, command=result.command * 0.5)


class ResetRaises(_Wrapper):
    def reset(self, observation=None):
        raise RuntimeError("cannot reset")


BROKEN = [
    (NoDt, "attributes", "dt must be"),
    (NegativeDt, "attributes", "dt must be"),
    (NoRobot, "attributes", "robot must be a RobotLimits"),
    (StringStatus, "result_types", "status must be a PlanStatus"),
    (NegativeComputeTime, "result_types", "compute_time"),
    (ShortTrajectory, "trajectory", "(31, 3)"),
    (TrajectoryElsewhere, "trajectory", "start at the current pose"),
    (OutsideWindow, "open_field", "outside V_c ∩ V_d"),
    (NotOkInTheOpen, "open_field", "must be 'ok'"),
    (IgnoresObstacles, "boxed_in", "must be 'infeasible'"),
    (BrakesSoftly, "boxed_in", "braking command"),
    (NanCommand, "nan_input", "nan"),
    (WrongError, "nan_input", "ZeroDivisionError"),
    (OkOnNan, "nan_input", "status 'ok'"),
    (Noisy, "determinism", "equal observations"),
    (ForgetsOneStep, "reset", "reset() twice"),
    (ResetToggles, "determinism", "equal observations"),
    (ResetRaises, "reset", "reset() raised RuntimeError"),
    (ClaimsStandstill, "standstill", "is_standstill does not hold"),
    (StandstillOnTheGoal, "standstill", "0 m from the goal"),
]


@pytest.mark.parametrize("cls, rule, fragment", BROKEN, ids=[b[0].__name__ for b in BROKEN])
def test_a_broken_planner_fails_naming_its_rule(cls, rule, fragment):
    with pytest.raises(PlannerConformanceError) as info:
        check_planner(cls())
    err = info.value
    assert err.rule == rule
    assert f"breaks the {rule!r} rule" in str(err)
    assert fragment.lower() in str(err).lower()
    assert isinstance(err, AssertionError)


def test_every_rule_has_a_broken_planner():
    assert {rule for _, rule, _ in BROKEN} == set(RULES)


def test_robot_argument_checks_against_other_limits():
    # Against a robot that accelerates half as hard, dwa's command leaves V_d.
    planner = make_planner("dwa")
    slow = planner.robot.replace(linear_accel=planner.robot.linear_accel / 4,
                                 angular_accel=planner.robot.angular_accel / 4)
    with pytest.raises(PlannerConformanceError, match="'open_field'"):
        check_planner(planner, robot=slow)


def test_built_in_planners_reject_nan_smuggled_into_an_observation():
    obs = Observation(state=[0.0, 0.0, 0.0, 0.5, 0.0], goal=[5.0, 0.0], start=[0.0, 0.0])
    object.__setattr__(obs, "goal", np.array([math.nan, 0.0]))
    for name in ("goal-seeking", "dwa", "nmpc"):
        with pytest.raises(InputError, match="observation.goal must be finite"):
            make_planner(name).plan(obs)
