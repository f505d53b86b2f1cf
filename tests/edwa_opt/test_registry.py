"""The planner factory: names, options, duplicate registration, the goal-seeking baseline."""

from __future__ import annotations

import dataclasses

import pytest

from edwa_opt import (PAPER_ROBOT, ConfigurationError, PlannerSpec, RobotLimits,
                      UnknownNameError, available_planners, make_config, make_planner,
                      get_preset, planner_spec, register_planner, unregister_planner)
from edwa_opt.planners.goal_seeking import GoalSeekingConfig, GoalSeekingPlanner
from edwa_opt.protocol import Planner


@dataclasses.dataclass(frozen=True, slots=True)
class _TempConfig:
    gain: float = 1.0
    dt: float = 0.1

    def __post_init__(self):
        if self.gain <= 0:
            raise ConfigurationError(f"gain must be in (0, inf], got {self.gain!r}")


class _TempPlanner:
    def __init__(self, robot, config, name):
        self.robot, self.config, self.name = robot, config, name

    def reset(self, observation=None):
        pass

    def plan(self, observation):  # pragma: no cover - not simulated here
        raise NotImplementedError


@pytest.fixture
def temp_spec():
    """A temporary planner registered for one test and removed afterwards."""
    spec = PlannerSpec(name="test-temp-planner", entry_point=_TempPlanner, config=_TempConfig,
                       defaults={"gain": 2.0}, description="temporary")
    register_planner(spec)
    yield spec
    unregister_planner(spec.name)


def test_available_planners_lists_goal_seeking_sorted():
    names = available_planners()
    assert "goal-seeking" in names
    assert list(names) == sorted(names) and len(set(names)) == len(names)


def test_make_planner_builds_goal_seeking_with_the_paper_robot():
    p = make_planner("goal-seeking", recovery=False)      # the planner itself, unwrapped
    assert isinstance(p, GoalSeekingPlanner) and isinstance(p, Planner)
    assert p.name == "goal-seeking" and p.robot == PAPER_ROBOT
    assert p.config == GoalSeekingConfig.from_preset(get_preset("robust")) and p.dt == 0.1
    robot = RobotLimits.paper().replace(v_max=0.5)
    q = make_planner("goal-seeking", robot=robot, k_v=0.5)
    assert q.robot is robot and q.config.k_v == 0.5


def test_unknown_name_suggests_the_nearest_and_lists_all():
    with pytest.raises(UnknownNameError, match=r"unknown planner 'goal-seekin'\. Did you mean "
                                               r"'goal-seeking'\?.*Valid planners: .*goal-seeking"):
        make_planner("goal-seekin")
    with pytest.raises(UnknownNameError, match=r"unknown planner 'zzz'\. Valid planners:"):
        planner_spec("zzz")
    with pytest.raises(KeyError):  # UnknownNameError is a KeyError
        make_planner("zzz")


def test_unknown_option_lists_the_valid_ones():
    with pytest.raises(ConfigurationError,
                       match=r"unknown option 'k_w' for planner 'goal-seeking'\. Did you mean "
                             r"'k_v'\? Valid options: alpha, beta, dt, gamma, heading_term, horizon_steps, "
                             r"k_omega, k_v"):
        make_planner("goal-seeking", k_w=1.0)


@pytest.mark.parametrize("options, match", [
    (dict(k_v=0.0), r"k_v must be in \(0, inf\)"),
    (dict(k_omega=-1.0), r"k_omega must be in \(0, inf\)"),
    (dict(dt="fast"), r"dt must be a number"),
    (dict(horizon_steps=0), r"horizon_steps must be an integer \[1, 10000\]"),
])
def test_option_out_of_range_names_the_field(options, match):
    with pytest.raises(ConfigurationError, match=match):
        make_planner("goal-seeking", **options)


def test_robot_must_be_robot_limits():
    with pytest.raises(ConfigurationError, match="robot must be a RobotLimits, got dict"):
        make_planner("goal-seeking", robot={"v_max": 1.0})


def test_registering_a_name_twice_raises(temp_spec):
    with pytest.raises(ConfigurationError, match="'test-temp-planner' is already registered"):
        register_planner(temp_spec)
    with pytest.raises(ConfigurationError, match="'goal-seeking' is already registered"):
        register_planner(dataclasses.replace(temp_spec, name="goal-seeking"))
    with pytest.raises(TypeError, match="expects a PlannerSpec"):
        register_planner({"name": "x"})


def test_registered_planner_is_built_with_spec_defaults_and_overrides(temp_spec):
    assert "test-temp-planner" in available_planners()
    assert temp_spec.option_names() == ("gain", "dt")
    assert make_config("test-temp-planner") == _TempConfig(gain=2.0)
    p = make_planner("test-temp-planner", gain=3.0, recovery=False)
    assert isinstance(p, _TempPlanner) and p.config.gain == 3.0 and p.name == "test-temp-planner"
    with pytest.raises(ConfigurationError, match="gain must be in"):
        make_planner("test-temp-planner", gain=-1.0)


def test_unregister_removes_and_unknown_unregister_raises():
    spec = PlannerSpec(name="test-short-lived", entry_point=_TempPlanner, config=_TempConfig)
    register_planner(spec)
    unregister_planner("test-short-lived")
    assert "test-short-lived" not in available_planners()
    with pytest.raises(UnknownNameError, match="unknown planner 'test-short-lived'"):
        unregister_planner("test-short-lived")


def test_spec_config_must_be_a_dataclass():
    spec = PlannerSpec(name="bad", entry_point=_TempPlanner, config=dict)
    with pytest.raises(ConfigurationError, match="config must be a dataclass"):
        spec.config_class()


def test_spec_defaults_are_read_only():
    spec = planner_spec("goal-seeking")
    with pytest.raises(TypeError):
        spec.defaults["k_v"] = 3.0


@pytest.mark.parametrize("name", available_planners())
def test_every_registered_planner_builds_and_has_a_description(name):
    spec = planner_spec(name)
    assert spec.description
    planner = make_planner(name, recovery=False)
    assert isinstance(planner, Planner) and planner.name == name


def test_clash_with_a_builtin_is_reported_even_before_the_builtins_load():
    """In a fresh interpreter, registering a built-in's name first must fail at once (not
    later, when the built-ins load and clash with it)."""
    import subprocess
    import sys

    code = (
        "from edwa_opt import PlannerSpec, register_planner, available_planners\n"
        "spec = PlannerSpec(name='goal-seeking', entry_point='x:y', config='x:z')\n"
        "try:\n"
        "    register_planner(spec)\n"
        "except ValueError as exc:\n"
        "    print('refused:', exc)\n"
        "print(available_planners())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert "refused: a planner named 'goal-seeking' is already registered" in out
    assert "'goal-seeking'" in out.splitlines()[-1]
