"""The dwa and edwa planners: preset, options, results, safety and closed-loop behaviour."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from edwa_opt import (ConfigurationError, InputError, Observation, PlanStatus,
                      available_planners,
                      get_fixture, make_config, make_planner, random_scene, simulate)
from edwa_opt.planners import window_planner
from edwa_opt.planners.window_planner import WindowSearchConfig, WindowSearchPlanner
from edwa_opt.protocol import Planner
from formulations.costs import TERM_KEYS
from formulations.window import braking_command, dynamic_window

PLANNERS = ("dwa", "edwa")
# The bare planners at the preset these tests were written at (the library default, "robust",
# wraps them in recovery and turns on the goal approach and the obstacle prediction).
PRESET = "printed-values"


def _ring_observation(v=1.0):
    angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    centers = 1.5 * np.column_stack((np.cos(angles), np.sin(angles)))
    return Observation(state=[0, 0, 0, v, 0], goal=[10, 10], start=[0, 0],
                       obstacle_centers=centers, obstacle_radii=np.full(16, 0.5))


def test_both_names_are_registered_and_share_one_class():
    assert set(PLANNERS) <= set(available_planners())
    for name in PLANNERS:
        p = make_planner(name, preset=PRESET)
        assert isinstance(p, WindowSearchPlanner) and isinstance(p, Planner)
        assert p.name == name and p.dt == 0.1


def test_the_printed_values_preset():
    c = make_config("dwa", PRESET)
    o, s = c.objective, c.search
    assert (o.alpha, o.beta, o.gamma) == (0.4, 0.3, 0.4)
    assert s.dt == 0.1 and s.horizon_steps == 30
    assert s.dv == 0.05 and s.domega == pytest.approx(math.radians(6.0))
    assert o.safe_distance == 1.0 and s.normalisation == "sum"
    assert o.heading_term == "heading" and o.reading == "paper" and o.progress == 0.0
    assert s.integrator == "exact" and s.prediction == "static"
    assert make_config("edwa", PRESET) == WindowSearchConfig(
        objective=dataclasses.replace(o, heading_term="dh"), search=s)


def test_every_option_is_overridable_by_keyword():
    p = make_planner("edwa", reading="error", n_v=5, n_omega=7, prediction="constant_velocity",
                     integrator="euler", progress=0.2, horizon_steps=12, preset=PRESET)
    w, s = p.config.objective, p.config.search
    assert w.reading == "error" and w.progress == 0.2 and w.heading_term == "dh"
    assert (s.n_v, s.n_omega, s.integrator, s.horizon_steps) == (5, 7, "euler", 12)
    res = p.plan(_ring_observation(v=0.0))
    assert res.trajectory.shape == (13, 3)


@pytest.mark.parametrize("option, value, message", [
    ("alpha", 1.5, r"alpha must be in \[0, 1\], got 1.5"),
    ("gamma", "0.4", r"gamma must be a number in \[0, 1\]"),
    ("heading_term", "Dh", r"heading_term must be one of \('heading', 'dh'\)"),
    ("reading", "text", r"reading must be one of \('paper', 'error'\)"),
    ("safe_distance", 0.0, r"safe_distance must be in \(0, inf\)"),
    ("normalisation", "softmax", "normalisation must be one of"),
    ("dt", -0.1, r"dt must be in \(0, 10\]"),
    ("horizon_steps", 0, r"horizon_steps must be an integer \[1, 10000\]"),
    ("dv", 0.0, r"dv must be in \(0, inf\)"),
    ("n_omega", 1, r"n_omega must be an integer \[2, 100000\]"),
    ("integrator", "rk4", r"integrator must be one of \('exact', 'euler'\)"),
    ("horizon_steps", np.float64(20.0), "horizon_steps must be an integer"),
    ("alpha", float("nan"), r"alpha must be a number in \[0, 1\], got nan"),
    ("alpha", True, r"alpha must be a number in \[0, 1\], got True"),
    ("prediction", "oracle", "prediction must be one of"),
    ("omega_rule", "soft", r"omega_rule must be one of \('printed', 'angle', 'off'\)"),
    ("collision_margin", -0.01, r"collision_margin must be in \[0, inf\)"),
    ("progress_mode", "start", r"progress_mode must be one of \('end', 'mean'\)"),
])
def test_invalid_options_raise_at_construction(option, value, message):
    with pytest.raises(ConfigurationError, match=message):
        make_planner("dwa", **{option: value}, preset=PRESET)


def test_progress_mode_reaches_the_search_settings():
    planner = make_planner("edwa", progress=1.0, progress_mode="mean", preset=PRESET)
    assert planner.config.search.progress_mode == "mean"
    assert planner.config.objective.progress == 1.0
    assert make_planner("edwa", preset=PRESET).config.search.progress_mode == "end"


def test_numpy_scalars_are_accepted_and_stored_as_python_numbers():
    p = make_planner("dwa", horizon_steps=np.int64(20), alpha=np.float64(0.5), preset=PRESET)
    assert p.config.search.horizon_steps == 20 and type(p.config.search.horizon_steps) is int
    assert type(p.config.objective.alpha) is float
    assert p.plan(_ring_observation(v=0.0)).trajectory.shape == (21, 3)


def test_unknown_option_names_the_nearest_and_lists_the_valid_ones():
    with pytest.raises(ConfigurationError, match=r"unknown option 'horizon_step' for planner "
                                                 r"'edwa'\. Did you mean 'horizon_steps'\?"
                                                 r".*Valid options: .*omega_rule"):
        make_planner("edwa", horizon_step=3, preset=PRESET)


@pytest.mark.parametrize("old, new", [("dynamics", "integrator"), ("horizon", "horizon_steps")])
def test_old_option_names_say_what_they_were_renamed(old, new):
    with pytest.raises(ConfigurationError, match=f"'{old}' was renamed '{new}'"):
        make_planner("edwa", **{old: 3}, preset=PRESET)


def test_a_whole_section_may_be_passed():
    base = make_config("dwa", PRESET).objective
    p = make_planner("dwa", objective=dataclasses.replace(base, alpha=0.9), preset=PRESET)
    assert p.config.objective.alpha == 0.9 and p.config.search == make_config("dwa", PRESET).search
    # a flat option on top of the section wins
    q = make_planner("edwa", objective=dataclasses.replace(base, alpha=0.9), beta=0.1,
                     preset=PRESET)
    assert (q.config.objective.alpha, q.config.objective.beta) == (0.9, 0.1)


@pytest.mark.parametrize("name", PLANNERS)
def test_plan_result_carries_every_sample(name):
    scene = get_fixture("paper_scene_1")
    obs = Observation(state=[4.0, 3.2, 0.8, 0.5, 0.1], goal=scene.goal, start=scene.start[:2],
                      obstacle_centers=scene.obstacles.positions([0.0])[0],
                      obstacle_radii=scene.obstacles.radii)
    res = make_planner(name, preset=PRESET).plan(obs)
    assert set(res.info) == {"search"}   # the SearchResult once, no copies of its arrays
    search = res.info["search"]
    n = search.commands.shape[0]
    assert res.status is PlanStatus.OK and res.success
    assert res.n_samples == n == search.scores.shape[0] == search.admissible.shape[0]
    assert res.n_iterations == 0
    assert search.n_admissible == int(search.admissible.sum()) > 0
    codes = search.reason_codes
    assert codes.dtype == np.int8
    np.testing.assert_array_equal(codes == 0, search.admissible)
    np.testing.assert_array_equal(codes & 1 == 1, search.collision)
    np.testing.assert_array_equal(codes & 2 == 2, search.braking)
    np.testing.assert_array_equal(np.isnan(search.scores), ~search.admissible)
    i = search.chosen
    np.testing.assert_array_equal(res.command, search.commands[i])
    assert res.objective == search.scores[i] == np.nanmax(search.scores)
    assert tuple(res.terms) == TERM_KEYS
    for key in TERM_KEYS:
        assert res.terms[key] == search.terms[key][i]
    v_lo, v_hi, w_lo, w_hi = dynamic_window(0.5, 0.1, make_planner(name, preset=PRESET).robot, 0.1)
    assert v_lo <= res.command[0] <= v_hi and w_lo <= res.command[1] <= w_hi
    np.testing.assert_allclose(res.trajectory[0], obs.pose)
    assert res.compute_time > 0


@pytest.mark.parametrize("name", PLANNERS)
def test_boxed_in_robot_gets_the_braking_command(name):
    p = make_planner(name, preset=PRESET)
    res = p.plan(_ring_observation())
    assert res.status is PlanStatus.INFEASIBLE and not res.success
    np.testing.assert_allclose(res.command, braking_command(1.0, 0.0, p.robot, 0.1))
    assert "no admissible sample" in res.message and "collide" in res.message
    assert res.info["search"].n_admissible == 0 and res.info["search"].chosen == -1
    assert math.isnan(res.objective)
    # The reported terms are the braking command's own (it is a grid point).
    assert res.terms["velocity"] == pytest.approx(res.command[0])


def test_numerical_failure_becomes_a_braking_status(monkeypatch):
    def broken(*args, **kwargs):
        raise FloatingPointError("overflow in the search")

    monkeypatch.setattr(window_planner, "window_search", broken)
    res = make_planner("dwa", preset=PRESET).plan(_ring_observation(v=0.6))
    assert res.status is PlanStatus.SOLVER_FAILURE
    np.testing.assert_allclose(res.command, [0.3, 0.0])
    assert "overflow" in res.message and res.trajectory.shape == (31, 3)
    # the braking plan's terms: straight at 0.3 m/s for 3 s ends at x = 0.9 m, 0.1 m short of
    # the disc centred at (1.5, 0) with radius 0.5 (the ring's nearest surface)
    assert tuple(res.terms) == TERM_KEYS
    assert res.terms["velocity"] == pytest.approx(0.3)
    assert res.terms["heading"] == pytest.approx(1 - math.atan2(10.0, 9.1) / math.pi)  # eq. 7
    assert res.terms["clearance"] == pytest.approx(0.1, abs=1e-9)


def _no_collision(name, seed, max_steps):
    scene = random_scene(seed, n_static=15, n_moving=0)
    log = simulate(make_planner(name, preset=PRESET), scene, max_steps=max_steps)
    _assert_drove_safely(log, max_steps)
    return log


def _assert_drove_safely(log, max_steps):
    """The episode ran (goal reached, or every step planned until the cap) without contact.

    Asserting the positive outcome, not ``outcome != "collision"``: a planner whose plan()
    raises ends its episode as ``planner_error`` after one step with no contact either."""
    assert log.outcome in ("goal", "timeout"), (log.planner, log.outcome, log.message)
    assert log.outcome == "goal" or log.n_steps == max_steps, (log.n_steps, max_steps)
    assert log.n_steps >= 1
    assert np.all(log.clearance >= 0.0)
    assert not log.violations.any()  # every command already lay in V_c ∩ V_d


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("name", PLANNERS)
def test_never_collides_in_static_random_scenes(name, seed):
    _no_collision(name, seed, max_steps=250)


def test_the_no_collision_check_fails_when_plan_raises(monkeypatch):
    def broken(self, observation):
        raise RuntimeError("planner bug")

    monkeypatch.setattr(window_planner.WindowSearchPlanner, "plan", broken)
    with pytest.raises(AssertionError, match="planner_error"):
        _no_collision("dwa", 0, max_steps=20)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12, 112))
@pytest.mark.parametrize("name", PLANNERS)
def test_never_collides_in_static_random_scenes_sweep(name, seed):
    _no_collision(name, seed, max_steps=1500)


# Closed-loop goal reaching at the paper preset. Two combinations fail for reasons of the
# method, not of the code, and are pinned as strict xfails so that a change is noticed:
PARKS = ("eq. 10 as printed (reading='paper') rewards ending far from the goal; under sum "
         "normalisation the v = 0 sample wins near the goal and the robot parks ~0.75 m short")
TRAPPED = ("DWA's local minimum: the goal lies behind the touching discs (7, 9), (8, 9), "
           "(8, 8); the robot stops in that pocket facing the goal")
GOAL_CASES = [
    pytest.param("dwa", {}, "classic", marks=pytest.mark.xfail(strict=True, reason=TRAPPED)),
    pytest.param("dwa", {}, "paper_scene_1"),
    pytest.param("dwa", {}, "paper_scene_2"),
    *[pytest.param("edwa", {}, fx, marks=pytest.mark.xfail(strict=True, reason=PARKS))
      for fx in ("classic", "paper_scene_1", "paper_scene_2")],
    *[pytest.param("edwa", {"reading": "error"}, fx, id=f"edwa-error-{fx}")
      for fx in ("classic", "paper_scene_1", "paper_scene_2")],
]


@pytest.mark.parametrize("name, options, fixture", GOAL_CASES)
def test_reaches_the_goal_on_the_fixtures(name, options, fixture):
    scene = get_fixture(fixture)
    log = simulate(make_planner(name, **options, preset=PRESET), scene)
    assert log.outcome == "goal", log.message
    assert log.n_steps < scene.max_steps and np.all(log.clearance > 0)


def test_edwa_as_printed_parks_short_of_the_goal():
    # The failure above, measured: the robot comes to rest between 0.5 and 1 m from the goal.
    log = simulate(make_planner("edwa", preset=PRESET), get_fixture("paper_scene_2"), max_steps=600)
    d = np.hypot(*(log.states[-1, :2] - log.goal))
    assert log.outcome == "timeout" and 0.5 < d < 1.0
    np.testing.assert_allclose(log.commands[-50:], 0.0, atol=1e-12)


# -- issue 15: observations that bypassed validation, and NaN scores -----------------------------

@pytest.mark.parametrize("name", PLANNERS)
@pytest.mark.parametrize("field, value", [
    ("obstacle_centers", np.array([[np.nan, 1.0]])),
    ("obstacle_centers", np.array([[1e155, 1.0]])),
    ("state", np.array([0.0, 0.0, 0.0, np.nan, 0.0])),
    ("goal", np.array([1e155, 1e155])),
])
def test_invalid_observations_are_errors_never_searched(name, field, value, monkeypatch):
    obs = Observation(state=[0, 0, 0, 0.6, 0.5], goal=[10, 10], start=[0, 0],
                      obstacle_centers=[[3.0, 3.0]], obstacle_radii=[0.5])
    object.__setattr__(obs, field, value)  # what a caller that skips validation can do
    planner = make_planner(name, preset=PRESET)
    monkeypatch.setattr(planner, "search", lambda o: pytest.fail("searched a bad observation"))
    with pytest.raises(InputError, match=f"observation.{field} must be finite with"):
        planner.plan(obs)  # never "ok" on a NaN obstacle


def test_all_nan_scores_are_named_in_the_braking_message(monkeypatch):
    import dataclasses

    planner = make_planner("edwa", preset=PRESET)
    obs = _ring_observation(v=0.2)
    real = WindowSearchPlanner.search(planner, Observation(state=[0, 0, 0, 0.2, 0],
                                                           goal=[10, 10], start=[0, 0]))
    nan_result = dataclasses.replace(real, scores=np.full_like(real.scores, np.nan), chosen=-1,
                                     command=braking_command(0.2, 0.0, planner.robot, 0.1))
    monkeypatch.setattr(planner, "search", lambda observation: nan_result)
    result = planner.plan(obs)
    assert result.status is PlanStatus.INFEASIBLE
    n = real.n_samples
    assert f"(0 collide, 0 cannot brake, {n} have a non-finite score)" in result.message
