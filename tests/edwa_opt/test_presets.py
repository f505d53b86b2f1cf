"""Presets: one value per idea, every planner follows the preset, configurations round-trip."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import math
import pkgutil
import tomllib

import numpy as np
import pytest
import tomli_w

import formulations
from edwa_opt import (PAPER, PAPER_ROBOT, PRINTED_VALUES, ConfigurationError, Observation, PlannerSpec,
                      RobotLimits, UnknownNameError, available_planners, available_presets,
                      get_fixture, get_preset, make_config, make_planner,
                      make_planner_from_config, register_planner, register_preset,
                      resolve_config, resolved_config, simulate, unregister_planner)
from edwa_opt.config_io import drop_none
from edwa_opt.planner_spec import option_paths
from edwa_opt.presets import unregister_preset
from formulations.checks import ConfigurationError as FormulationsConfigurationError

BUILTINS = ("dwa", "edwa", "edwa-error", "goal-seeking", "nmpc", "nmpc-dwa", "nmpc-seeded")
# Fields of formulations dataclasses that may default to None: structural options that mean
# "not used" (sample counts instead of resolutions, no move blocking, v_max/2, default cache,
# no goal approach, no normalisers in the NMPC parameter vector). (jit None: decided at run
# time from $EDWA_OPT_JIT; a default so that TOML, which drops None, round-trips it.)
STRUCTURAL_NONE = {"n_v", "n_omega", "blocks", "terminal_speed", "cache_dir", "approach_radius",
                   "slowdown_distance", "slowdown_speed",
                   "n_normalisers", "jit", "n_stages", "n_walls", "per_stage"}


# ------------------------------------------------------------------ the paper preset
def test_the_printed_values_preset_is_section_4_as_before():
    p = get_preset("printed-values")
    assert p is PRINTED_VALUES and "printed-values" in available_presets()
    assert p.description == "Section 4's numbers read as values (the project's first reading)"
    assert (p.timing.dt, p.timing.horizon_steps, p.timing.collision_margin) == (0.1, 30, 0.01)
    o = p.objective
    assert (o.alpha, o.beta, o.gamma, o.safe_distance, o.progress) == (0.4, 0.3, 0.4, 1.0, 0.0)
    assert (p.search.dv, p.search.domega) == (0.05, math.pi / 30)
    assert (p.search.clearance_rule, p.search.admissibility, p.search.grid_rule,
            p.search.heading_rule, p.simulation.plant) == ("swept", "window", "window", "eq7",
                                                           "exact")
    assert (p.nmpc.progress, p.nmpc.progress_mode, p.nmpc.max_obstacles,
            p.nmpc.solver.name) == (1.0, "mean", 10, "fatrop")
    assert RobotLimits.paper() == PAPER_ROBOT == p.robot
    assert (p.robot.v_max, p.robot.omega_max, p.robot.linear_accel) == (1.0, 2.0, 3.0)
    assert p.recovery is None and p.simulation.stuck is None      # every behaviour off


def test_the_paper_preset_is_the_program():
    p = get_preset("paper")
    assert p is PAPER
    r = p.robot
    assert (r.v_min, r.v_max, r.linear_accel, r.radius) == (0.0, 1.0, 0.2, 0.0)
    assert r.omega_max == pytest.approx(math.radians(20))
    assert r.angular_accel == pytest.approx(math.radians(50))
    assert RobotLimits.program() == r
    assert (p.timing.dt, p.timing.horizon_steps, p.timing.integrator, p.timing.prediction) == (
        0.1, 30, "euler", "static")
    o = p.objective
    assert (o.alpha, o.beta, o.gamma, o.safe_distance) == (0.4, 0.3, 0.4, 1.0)
    g = p.search
    assert (g.dv, g.domega) == (0.01, pytest.approx(math.radians(1)))
    assert (g.clearance_rule, g.clearance_cap, g.admissibility, g.grid_rule, g.heading_rule) == (
        "end", 1.0, "end_braking", "program", "program")
    # L of eq. 6 is the program's cap 2R: the clearance term is the capped end clearance.
    assert o.safe_distance == g.clearance_cap == 1.0
    assert p.simulation.plant == "euler"
    assert "index" in p.reasons["search.dv"] and "program" in p.reasons["simulation.plant"]


def test_every_value_of_every_preset_has_its_reason():
    for p in (get_preset("paper"), get_preset("printed-values"), get_preset("robust")):
        assert set(p.reasons) == set(p.paths())
        assert all(len(r) > 5 for r in p.reasons.values())
        text = p.describe()
        for path in p.paths():
            assert path in text
        assert "Fatrop" in p.reasons["nmpc.solver.name"]
    assert "Printed \"5 m/s\"" in get_preset("printed-values").reasons["search.dv"]


# ------------------------------------------------------------------ the users' default
ROBUST_CHANGES = {"timing.prediction": "constant_velocity", "objective.velocity_rule": "forward",
                  "search.approach_radius": 1.0, "nmpc.approach_radius": 1.0,
                  "search.slowdown_distance": 0.3, "search.slowdown_speed": 0.1,
                  "nmpc.slot_assignment": "per_stage", "nmpc.max_walls": 4,
                  "nmpc.grid_check": True, "nmpc.reading": "error"}


def test_the_robust_preset_is_printed_values_with_the_behaviours_on():
    """Each field that differs from printed-values is one of issue 12's behaviours, with its
    own reason; the recovery and the stuck criterion are the only new sections."""
    from edwa_opt import DEFAULT_PRESET, ROBUST
    from edwa_opt.recovery import RecoveryConfig
    from edwa_opt.stuck import StuckCriterion

    r, pv = get_preset("robust"), get_preset("printed-values")
    assert r is ROBUST and DEFAULT_PRESET == "robust"
    shared = set(r.paths()) & set(pv.paths())
    differ = {p for p in shared if r.value(p) != pv.value(p)}
    assert differ == set(ROBUST_CHANGES)
    assert {p: r.value(p) for p in differ} == ROBUST_CHANGES
    for path in differ | {p for p in r.paths() if p.startswith(("recovery.", "simulation.stuck"))}:
        assert r.reasons[path] != pv.reasons.get(path), path
    assert "Issue 12" in r.reasons["timing.prediction"]
    assert r.simulation.stuck == StuckCriterion(window=20.0, displacement=0.25, progress=0.1)
    assert r.recovery == RecoveryConfig(deadline=r.simulation.stuck)
    assert r.robot == pv.robot and r.simulation.plant == "exact"
    # the library default: make_planner("dwa") is this preset's, wrapped in its recovery
    assert make_config("dwa") == make_config("dwa", "robust")
    p = make_planner("dwa")
    assert p.preset == "robust" and p.recovery == r.recovery
    assert p.config.search.prediction == "constant_velocity"
    assert make_planner("nmpc").config.program.approach_radius == 1.0
    # the NMPC's own reading of eq. 10; edwa keeps the printed one, a flat option overrides
    assert make_planner("nmpc").config.objective.reading == "error"
    assert make_config("edwa").objective.reading == "paper"
    assert make_planner("nmpc", reading="paper").config.objective.reading == "paper"
    assert make_planner("nmpc", preset="printed-values").config.objective.reading == "paper"


def test_the_papers_presets_keep_every_behaviour_off():
    for name in ("paper", "printed-values"):
        p = get_preset(name)
        assert p.recovery is None and p.simulation.stuck is None
        assert p.timing.prediction == "static" and p.objective.velocity_rule == "affine"
        assert p.search.approach_radius is None and p.nmpc.approach_radius is None
        assert p.search.slowdown_distance is None
        assert make_planner("dwa", preset=name).name == "dwa"          # no wrapper


def test_a_presets_recovery_deadline_is_its_stuck_criterion():
    from edwa_opt.recovery import RecoveryConfig
    from edwa_opt.stuck import StuckCriterion

    r = get_preset("robust")
    with pytest.raises(ConfigurationError, match="recovery.deadline .* must be simulation.stuck"):
        dataclasses.replace(r, name="x", recovery=RecoveryConfig(
            deadline=StuckCriterion(window=30.0)))
    with pytest.raises(ConfigurationError, match="recovery must be a RecoveryConfig"):
        dataclasses.replace(r, name="x", recovery=True)


def test_a_preset_is_a_plain_dict():
    d = get_preset("paper").to_dict()
    assert json.loads(json.dumps(d)) == d
    assert d["timing"]["horizon_steps"] == 30 and d["robot"]["v_max"] == 1.0


def test_unknown_and_duplicate_presets():
    with pytest.raises(UnknownNameError, match=r"unknown preset 'papr'\. Did you mean 'paper'"):
        make_planner("dwa", preset="papr")
    with pytest.raises(ConfigurationError, match="'paper' is already registered"):
        register_preset(PAPER)
    with pytest.raises(ConfigurationError, match="reasons for unknown fields"):
        dataclasses.replace(PAPER, name="x", reasons={"timing.horizon": "gone"})


# ------------------------------------------------------------------ one value per idea
def _formulations_dataclasses():
    for info in pkgutil.iter_modules(formulations.__path__):
        module = importlib.import_module(f"formulations.{info.name}")
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if dataclasses.is_dataclass(cls) and cls.__module__ == module.__name__:
                yield cls


def test_no_formulations_configuration_has_a_default_for_a_preset_quantity():
    """Every preset value is stated once, in the preset: a formulations dataclass may default
    a field only to None, and only a structural one. (Result types are not configurations.)"""
    configs = [c for c in _formulations_dataclasses()
               if not c.__name__.endswith(("Result", "Solution", "Evaluation"))]
    names = {c.__name__ for c in configs}
    assert {"ObjectiveWeights", "SearchSettings", "NmpcSettings", "NmpcSpec",
            "SolverSettings"} <= names
    for cls in configs:
        for f in dataclasses.fields(cls):
            has_default = f.default is not dataclasses.MISSING \
                or f.default_factory is not dataclasses.MISSING
            if has_default:
                assert f.default is None and f.name in STRUCTURAL_NONE, (cls.__name__, f.name)


def test_planner_configurations_have_no_defaults_either():
    for name in BUILTINS:
        cls = make_config(name).__class__
        for f in dataclasses.fields(cls):
            assert f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING


def test_choice_tuples_are_defined_once():
    from formulations import costs, dynamics, nmpc_inputs, nmpc_solvers, nmpc_spec, search

    # one object each, imported where it is used (not a copy with the same values)
    assert search.PREDICTIONS is nmpc_spec.PREDICTIONS is nmpc_inputs.PREDICTIONS \
        is dynamics.PREDICTIONS
    assert search.PROGRESS_MODES is nmpc_spec.PROGRESS_MODES is costs.PROGRESS_MODES
    assert nmpc_solvers.SOLVERS is nmpc_spec.SOLVERS
    assert dynamics.PREDICTIONS == ("static", "constant_velocity")
    assert costs.PROGRESS_MODES == ("end", "mean") and dynamics.INTEGRATORS == ("exact", "euler")


def test_the_configuration_error_is_one_class_for_every_layer():
    assert ConfigurationError is FormulationsConfigurationError
    with pytest.raises(ConfigurationError, match="integrator must be one of"):
        dataclasses.replace(PAPER.search_settings(), integrator="rk4")  # raised in formulations


# ------------------------------------------------------------------ the flat alias table
def test_every_registered_planner_has_an_unambiguous_alias_table():
    for name in available_planners():
        config = make_config(name)
        for flat, path in option_paths(type(config)).items():
            obj = config
            for part in path.split("."):
                obj = getattr(obj, part)   # every path exists in the resolved configuration


@dataclasses.dataclass(frozen=True)
class _Timing:
    dt: float


@dataclasses.dataclass(frozen=True)
class _Twice:
    first: _Timing
    second: _Timing


def test_a_flat_name_mapping_to_two_places_is_caught():
    with pytest.raises(ConfigurationError, match="'dt' would map to both 'first.dt' and"):
        option_paths(_Twice)


@pytest.mark.parametrize("name", BUILTINS)
def test_flat_options_and_numpy_scalars_reach_the_composed_configuration(name):
    config = make_config(name, horizon_steps=np.int64(12), dt=np.float64(0.05))
    leaves = _leaves(resolve_config(name, horizon_steps=12, dt=0.05)["config"])
    assert leaves["horizon_steps"] == {12} and leaves["dt"] == {0.05}
    assert make_config(name, horizon_steps=12, dt=0.05) == config


# ------------------------------------------------------------------ shared values follow
def _leaves(tree, out=None):
    out = {} if out is None else out
    for key, value in tree.items():
        if isinstance(value, dict):
            _leaves(value, out)
        else:
            out.setdefault(key, set()).add(value if not isinstance(value, list) else tuple(value))
    return out


@pytest.fixture
def modified_preset():
    p = dataclasses.replace(
        PAPER, name="test-modified",
        robot=PAPER.robot.replace(v_max=0.8, radius=0.1),
        timing=dataclasses.replace(PAPER.timing, dt=0.05, horizon_steps=12, integrator="euler",
                                   prediction="constant_velocity", collision_margin=0.02),
        objective=dataclasses.replace(PAPER.objective, alpha=0.5, beta=0.2, gamma=0.3,
                                      safe_distance=1.5),
        search=dataclasses.replace(PAPER.search, dv=0.1),
        goal_seeking=dataclasses.replace(PAPER.goal_seeking, k_v=0.7))
    register_preset(p)
    yield p
    unregister_preset(p.name)


def test_changing_one_preset_value_changes_every_planner(modified_preset):
    p = modified_preset
    shared = {"dt": 0.05, "horizon_steps": 12, "integrator": "euler",
              "prediction": "constant_velocity", "collision_margin": 0.02, "alpha": 0.5,
              "beta": 0.2, "gamma": 0.3, "safe_distance": 1.5}
    for name in BUILTINS:
        resolved = resolve_config(name, preset=p.name)
        assert resolved["preset"] == p.name and resolved["robot"]["v_max"] == 0.8
        leaves = _leaves(resolved["config"])
        checked = [k for k in shared if k in leaves]
        assert {"dt", "horizon_steps"} <= set(checked)
        for key in checked:
            assert leaves[key] == {shared[key]}, (name, key)
        if name != "goal-seeking":
            assert set(checked) == set(shared), name
    assert make_config("goal-seeking", preset=p.name).k_v == 0.7
    assert make_config("dwa", preset=p.name).search.dv == 0.1
    seeder = make_config("nmpc-seeded", preset=p.name).seed_search()
    assert (seeder.dt, seeder.horizon_steps, seeder.dv, seeder.integrator) == \
        (0.05, 12, 0.1, "euler")
    planner = make_planner("dwa", preset=p.name)
    assert planner.robot == p.robot and planner.dt == 0.05 and planner.preset == p.name


def test_spec_defaults_are_flat_options_over_the_preset(modified_preset):
    assert make_config("edwa", preset=modified_preset.name).objective.heading_term == "dh"
    error = make_config("edwa-error", preset=modified_preset.name).objective
    assert (error.heading_term, error.reading, error.alpha) == ("dh", "error", 0.5)


# ------------------------------------------------------------------ results record config
@pytest.mark.parametrize("name", BUILTINS)
def test_resolved_config_round_trips_through_json_and_toml(name):
    planner = make_planner(name)                    # the library default: with its recovery
    d = resolved_config(planner)
    assert set(d) == {"planner", "preset", "robot", "config", "recovery"}
    assert d["planner"] == name
    assert d == resolve_config(name)
    assert json.loads(json.dumps(d)) == d
    toml_text = tomli_w.dumps(drop_none(d))
    for loaded in (json.loads(json.dumps(d)), tomllib.loads(toml_text)):
        rebuilt = make_planner_from_config(loaded)
        assert type(rebuilt) is type(planner) and rebuilt.config == planner.config
        assert rebuilt.robot == planner.robot and resolved_config(rebuilt) == d


def test_a_changed_configuration_round_trips_too():
    planner = make_planner("edwa", robot=PAPER_ROBOT.replace(radius=0.2), n_v=7, alpha=0.6,
                           integrator="euler")
    d = tomllib.loads(tomli_w.dumps(drop_none(resolved_config(planner))))
    rebuilt = make_planner_from_config(d)
    assert rebuilt.config == planner.config and rebuilt.robot.radius == 0.2


def test_plan_results_and_episode_logs_carry_the_configuration():
    planner = make_planner("edwa-error")
    obs = Observation(state=[0, 0, 0, 0, 0], goal=[5, 5], start=[0, 0])
    first, second = planner.plan(obs), planner.plan(obs)
    assert first.config.to_dict() == resolved_config(planner)   # lists frozen as tuples
    assert first.config is second.config                     # built once per planner
    with pytest.raises(TypeError):
        first.config["planner"] = "other"                    # read-only
    log = simulate(planner, get_fixture("classic"), max_steps=3)
    assert log.config == resolved_config(planner)


def test_the_recorded_configuration_pickles_and_copies():
    import copy
    import pickle

    planner = make_planner("dwa")
    view = planner.plan(Observation(state=[0, 0, 0, 0, 0], goal=[5, 5], start=[0, 0])).config
    assert pickle.loads(pickle.dumps(view)) == view == copy.deepcopy(view)
    assert view.to_dict() == resolved_config(planner)
    assert json.loads(json.dumps(view.to_dict())) == resolved_config(planner)
    with pytest.raises(TypeError):
        view["config"]["search"]["dt"] = 1.0               # nested sections are read-only too
    clone = copy.deepcopy(planner)
    assert resolved_config(clone) == resolved_config(planner)


def test_section_names_and_prefixed_names_in_errors():
    with pytest.raises(ConfigurationError, match="objective must be a ObjectiveWeights"):
        make_config("dwa", objective={"alpha": 0.5})
    with pytest.raises(ConfigurationError, match=r"seed_dv must be in \(0, inf\)"):
        make_config("nmpc-seeded", seed_dv=0.0)


def test_a_third_party_planner_gives_what_it_can():
    from edwa_opt.protocol import PlanResult, PlanStatus

    class Minimal:
        name = "minimal"
        dt = 0.1

        def reset(self, observation=None):
            pass

        def plan(self, observation):
            return PlanResult(command=[0.0, 0.0], status=PlanStatus.OK)

    log = simulate(Minimal(), get_fixture("classic"), max_steps=2)
    assert log.config == {"planner": "minimal"}


def test_a_registered_config_without_a_preset_uses_its_own_defaults():
    @dataclasses.dataclass(frozen=True)
    class Gains:
        gain: float = 1.0

    class Planner:
        def __init__(self, robot, config, name):
            self.robot, self.config, self.name = robot, config, name

    register_planner(PlannerSpec("test-own-defaults", Planner, Gains))
    try:
        p = make_planner("test-own-defaults", gain=2.0, recovery=False)
        assert resolved_config(p) == {"planner": "test-own-defaults",
                                      "robot": dataclasses.asdict(PAPER_ROBOT),
                                      "config": {"gain": 2.0}}
    finally:
        unregister_planner("test-own-defaults")
