"""The NMPC planners (edwa_opt.planners.nmpc): configuration, one step, failure handling,
equal footing with EDWA, and closed loops on the fixtures."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from edwa_opt import (ConfigurationError, InputError, Observation, PlanStatus, get_fixture,
                      make_config,
                      make_planner, observe, random_scene, simulate)
from edwa_opt.robot import PAPER_ROBOT
from formulations.costs import TERM_KEYS, objective
from formulations.dynamics import rollout
from formulations.search import evaluate_samples
from formulations.window import braking_command, braking_sequence, dynamic_window
from tests import paper


def _in_window(command, state, dt=0.1, tol=1e-9):
    v_lo, v_hi, w_lo, w_hi = dynamic_window(state[3], state[4], PAPER_ROBOT, dt)
    return v_lo - tol <= command[0] <= v_hi + tol and w_lo - tol <= command[1] <= w_hi + tol


@pytest.fixture(scope="module")
def scene():
    return get_fixture("paper_scene_1")


@pytest.fixture(scope="module")
def first_observation(scene):
    return observe(scene, scene.start_state, 0.0)


# ------------------------------------------------------------------ configuration
@pytest.mark.parametrize("options, match", [
    ({"horizon": 3.0}, "'horizon' was renamed 'horizon_steps'"),
    ({"margin": 0.1}, "'margin' was renamed 'collision_margin'"),
    ({"method": "euler"}, "'method' was renamed 'integrator'"),
    ({"n_obstacles": 3}, "'n_obstacles' was renamed 'max_obstacles'"),
    ({"horizon_steps": 2.5}, "horizon_steps must be an integer"),
    ({"alpha": 1.5}, "alpha"),
    ({"reading": "literal"}, "reading must be one of"),
    ({"solver": "cplex"}, "solver must be one of"),
    ({"solver_options": 3}, "solver_options must be a mapping"),
    ({"blocks": 0}, "blocks must be an integer"),
    ({"blocks": 31}, r"blocks must be an integer \[1, 30\]"),
    ({"slack_weight": -1.0}, "slack_weight"),
    ({"prediction": "oracle"}, "prediction must be one of"),
    ({"seeding": "random"}, "seeding must be one of"),
    ({"warm_start": 1}, "warm_start must be True or False"),
    ({"max_obstacles": -1}, "max_obstacles"),
    ({"progress_mode": "end-ish"}, "progress_mode must be one of"),
    ({"objective_form": "edwa"}, "objective_form must be one of"),
    ({"change_weight": -0.1}, "change_weight"),
    ({"objective_form": "smooth", "change_weight": 0.0}, "change_weight must be > 0"),
    ({"objective_form": "window", "progress": 1.0, "progress_mode": "mean",
      "seed_progress_mode": "end"}, "needs progress_mode"),
    ({"jit": "yes"}, "jit must be True, False or None"),
    ({"scheme": "sqp"}, "scheme must be one of"),
    ({"rti_iterations": 0}, "rti_iterations"),
    ({"rti_options": 1}, "rti_options must be a mapping"),
])
def test_config_errors_name_the_field(options, match):
    with pytest.raises(ConfigurationError, match=match):
        make_config("nmpc", **options)


def test_solver_option_rejected_by_casadi_is_a_configuration_error():
    with pytest.raises(ConfigurationError, match="rejected its options"):
        make_planner("nmpc", solver="ipopt", solver_options={"casadi": {"no_such_option": 1}})


@pytest.mark.parametrize("solver, options, match", [
    # CasADi hands these to Fatrop only at the first solve: the probe at construction finds them
    ("fatrop", {"bogus_opt": 1}, r"Fatrop option not supported: bogus_opt"),
    ("fatrop", {"max_iter": "many"}, r"rejected solver_options"),
    ("ipopt", {"bogus_opt": 1}, r"No such IPOPT option: bogus_opt"),
    ("sqpmethod", {"bogus_opt": 1}, r"Unknown option: bogus_opt"),
])
def test_solver_options_are_checked_when_the_planner_is_built(solver, options, match):
    with pytest.raises(ConfigurationError, match=match):
        make_planner("nmpc", solver=solver, solver_options=options)


def test_valid_solver_options_pass_the_probe_and_still_solve(first_observation):
    planner = make_planner("nmpc", solver_options={"max_iter": 60})
    assert planner.plan(first_observation).status is PlanStatus.OK


@pytest.mark.parametrize("field, value", [
    ("state", np.array([0.0, 0.0, np.nan, 0.0, 0.0])),
    ("goal", np.array([np.nan, 10.0])),
    ("state", np.array([1e155, 1e155, 0.0, 0.0, 0.0])),
    ("obstacle_centers", np.full((20, 2), 1e155)),
])
def test_invalid_observations_never_reach_the_solver(first_observation, field, value):
    planner = make_planner("nmpc")
    obs = Observation(state=first_observation.state, goal=first_observation.goal,
                      start=first_observation.start,
                      obstacle_centers=first_observation.obstacle_centers,
                      obstacle_radii=first_observation.obstacle_radii)
    object.__setattr__(obs, field, value)
    calls = []
    planner.solver.solve = lambda *a, **k: calls.append(a)  # would hang Fatrop if reached
    # Malformed input is an error with a clear message (inside simulate: planner_error and
    # a recorded braking step), never a solve.
    with pytest.raises(InputError, match=f"observation.{field} must be finite with"):
        planner.plan(obs)
    assert not calls


def test_unknown_planner_option_lists_the_valid_ones():
    with pytest.raises(ConfigurationError, match="Did you mean 'solver'.*Valid options: "
                                                 ".*solver_options"):
        make_config("nmpc", solvr="ipopt")


def test_importing_edwa_opt_does_not_import_casadi():
    code = ("import sys, edwa_opt; edwa_opt.make_config('nmpc'); "
            "print('casadi' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_registered_variants_share_the_window_search_preset():
    # equal footing is the paper presets' (robust gives the NMPC its own reading of eq. 10)
    nmpc, dwa, seeded, edwa = (make_config(n, "printed-values")
                               for n in ("nmpc", "nmpc-dwa", "nmpc-seeded", "edwa"))
    assert (nmpc.objective.heading_term, dwa.objective.heading_term, seeded.seeding) == \
        ("dh", "heading", "grid")
    p, s = nmpc.program, edwa.search
    assert p.dt == s.dt and p.horizon_steps == s.horizon_steps == 30
    assert dataclasses.replace(nmpc.objective, progress=0.0) == edwa.objective
    assert (p.prediction, p.integrator, p.collision_margin) == \
        (s.prediction, s.integrator, s.collision_margin)
    # the seeding search is the window search on the NMPC's own sections
    assert seeded.seed_search() == dataclasses.replace(s, progress_mode="end")


# ------------------------------------------------------------------ one step
def test_plan_returns_u0_of_a_converged_plan(first_observation):
    planner = make_planner("nmpc", preset="printed-values")
    result = planner.plan(first_observation)
    assert result.status is PlanStatus.OK and result.success
    assert np.allclose(result.command, result.info["commands"][0], atol=1e-7)
    assert _in_window(result.command, first_observation.state)
    assert result.trajectory.shape == (31, 3)
    assert np.allclose(result.trajectory[0], first_observation.pose)
    p = planner.program.parameters(first_observation.state, first_observation.goal,
                                   first_observation.start, *_slots(planner, first_observation))
    assert result.objective == pytest.approx(-float(planner.program.cost(planner._warm[0], p)))
    assert result.n_iterations >= 1 and result.compute_time > 0
    assert result.n_samples == planner.program.constant_command_grid(p).shape[0]  # cold start
    assert tuple(result.terms) == TERM_KEYS
    parts = result.info["cost_parts"]
    assert parts["min_distance"] == pytest.approx(planner.program.node_clearance(
        result.trajectory, p))
    assert parts["G"] == pytest.approx(float(objective(result.terms, planner.spec.weights)))
    assert result.info["attempts"][-1][0] == "cold"
    assert result.n_iterations == sum(a[2] for a in result.info["attempts"])


def _slots(planner, obs):
    """The nearest-first common slots (``slot_assignment="nearest"``, printed-values')."""
    from formulations.nmpc import obstacle_reach_gaps, obstacle_slots
    key = obstacle_reach_gaps(obs.pose, obs.obstacle_centers, obs.obstacle_velocities,
                              obs.obstacle_radii, planner.spec)
    c, v, r, _ = obstacle_slots(obs.pose, obs.obstacle_centers, obs.obstacle_velocities,
                                obs.obstacle_radii, planner.spec.max_obstacles,
                                planner.spec.robot_radius, key=key,
                                cutoff=planner.spec.influence_distance)
    return c, v, r


def test_culling_reports_the_obstacles_that_matter(first_observation):
    """With enough slots every obstacle within reach is seen (exact); with too few the plan
    still converges, and the result says how many obstacles were left out."""
    from formulations.nmpc import obstacle_reach_gaps

    obs = first_observation
    planner = make_planner("nmpc", preset="printed-values")
    gaps = obstacle_reach_gaps(obs.pose, obs.obstacle_centers, obs.obstacle_velocities,
                               obs.obstacle_radii, planner.spec)
    relevant = int(np.sum(gaps < planner.spec.influence_distance))
    assert 2 < relevant <= planner.spec.max_obstacles  # paper_scene_1's start
    result = planner.plan(obs)
    assert result.info["relevant_obstacles"] == relevant
    assert result.info["culling_exact"] and result.info["dropped_obstacles"] == 0
    few = make_planner("nmpc", preset="printed-values", max_obstacles=2).plan(obs)
    assert few.status is PlanStatus.OK
    assert not few.info["culling_exact"] and few.info["dropped_obstacles"] == relevant - 2


def test_constant_command_plan_is_scored_identically_by_the_window_search(first_observation):
    """Equal footing: the K = 1 NMPC's trajectory is a constant command, and EDWA's scorer
    gives it the same raw terms (the same functions of formulations.costs)."""
    planner = make_planner("nmpc", blocks=1)
    obs = first_observation
    result = planner.plan(obs)
    assert result.status is PlanStatus.OK
    command = result.info["commands"][0]
    settings = paper.settings(normalisation="none", collision_margin=0.0)
    weights = planner.config.objective
    ev = evaluate_samples(command[None], obs.pose, obs.goal, obs.start, obs.obstacle_centers,
                          obs.obstacle_radii, PAPER_ROBOT, weights, settings)
    for key in ("heading", "goal_distance_ratio", "weighted_heading", "velocity", "aim"):
        assert result.terms[key] == pytest.approx(float(ev.terms[key][0]), abs=1e-9), key
    # clearance: EDWA's closed-form arc minimum vs the NMPC's nodes, both eq. 6 of the same l
    assert result.terms["clearance"] == pytest.approx(float(ev.terms["clearance"][0]),
                                                      abs=3e-3)


# ------------------------------------------------------------------ failures
def test_forced_solver_failure_brakes_with_a_status_and_never_raises(scene):
    planner = make_planner("nmpc", solver="ipopt", solver_options={"max_iter": 1},
                           retry=False)
    state = np.array([1.0, 1.0, 0.7, 0.8, 0.5])
    obs = observe(scene, state, 0.0)
    result = planner.plan(obs)
    assert result.status is PlanStatus.SOLVER_FAILURE and not result.success
    assert "Maximum_Iterations_Exceeded" in result.message
    assert np.allclose(result.command, braking_command(0.8, 0.5, PAPER_ROBOT, 0.1))
    assert result.info["iterate"]["commands"].shape == (30, 2)
    # the reported plan is braking to rest: its commands, its poses and its terms
    np.testing.assert_allclose(result.info["commands"],
                               braking_sequence(0.8, 0.5, PAPER_ROBOT, 0.1, 30))
    assert not result.info["commands"][-1].any()
    traj = result.trajectory
    np.testing.assert_allclose(traj[-1], traj[-2])                 # at rest at the end
    travelled = np.hypot(*np.diff(traj[:, :2], axis=0).T).sum()
    # closed form: 0.8 m/s braking at 3 m/s² in 0.1 s periods: 0.5, 0.2, 0 m/s
    assert travelled == pytest.approx((0.5 + 0.2) * 0.1, rel=1e-3)
    assert tuple(result.terms) == TERM_KEYS
    # the velocity term of the sequence: the mean planned speed over v_max (1 m/s)
    assert result.terms["velocity"] == pytest.approx(result.info["commands"][:, 0].mean())
    assert result.n_iterations == sum(a[2] for a in result.info["attempts"]) >= 1
    log = simulate(planner, scene, max_steps=5)
    assert log.outcome != "planner_error" and set(log.statuses) <= {"solver_failure",
                                                                    "fallback"}


def test_failure_after_a_converged_step_reuses_the_shifted_plan(scene):
    planner = make_planner("nmpc", preset="printed-values")   # the bare planner's internals
    obs = observe(scene, scene.start_state, 0.0)
    first = planner.plan(obs)
    assert first.status is PlanStatus.OK
    planned = first.info["commands"]
    # the robot moved as planned; now make every solve fail
    state = np.concatenate((first.trajectory[1], first.command))
    failing = make_planner("nmpc", preset="printed-values", solver_options={"max_iter": 1},
                           retry=False)
    failing._warm, failing._plan, failing._plan_age = planner._warm, planned.copy(), 0
    result = failing.plan(observe(scene, state, 0.1))
    assert result.status is PlanStatus.FALLBACK
    assert np.allclose(result.command, planned[1], atol=1e-7)
    assert "previous plan shifted by 1 step" in result.message


def test_a_plan_violating_the_margin_yields_to_a_clear_previous_plan(scene, monkeypatch):
    import dataclasses

    planner = make_planner("nmpc")
    first = planner.plan(observe(scene, scene.start_state, 0.0))
    planned = first.info["commands"]
    solve = planner.solver.solve

    def corner_cutting(*args, **kwargs):  # a converged solution whose slack is active
        return dataclasses.replace(solve(*args, **kwargs), slack=0.05)

    monkeypatch.setattr(planner.solver, "solve", corner_cutting)
    state = np.concatenate((first.trajectory[1], first.command))
    result = planner.plan(observe(scene, state, 0.1))
    assert result.status is PlanStatus.FALLBACK and "violates the margin" in result.message
    assert np.allclose(result.command, planned[1], atol=1e-7)


def test_reset_forgets_the_warm_start(first_observation):
    planner = make_planner("nmpc")
    planner.plan(first_observation)
    assert planner._warm is not None
    planner.reset()
    assert planner._warm is None and planner._plan is None


def test_invalid_observation_raises_at_construction():
    with pytest.raises(ValueError, match="state must be finite"):
        Observation(state=[np.nan, 0, 0, 0, 0], goal=[1, 1], start=[0, 0])


# ------------------------------------------------------------------ closed loop
@pytest.mark.parametrize("name", ["classic", "paper_scene_1", "paper_scene_2"])
def test_nmpc_reaches_the_goal_on_the_fixtures(name):
    log = simulate(make_planner("nmpc"), get_fixture(name))
    assert log.outcome == "goal", log.message
    assert np.min(log.clearance) > 0 and log.n_violations == 0
    assert log.statuses.count("ok") >= 0.97 * log.n_steps


@pytest.mark.parametrize("seed", [1, 2])
def test_nmpc_reaches_the_goal_on_seeded_random_scenes(seed):
    log = simulate(make_planner("nmpc"), random_scene(seed, n_static=15, n_moving=5))
    assert log.outcome == "goal", log.message
    assert np.min(log.clearance) > 0


def test_seeded_variant_reaches_the_goal():
    log = simulate(make_planner("nmpc-seeded"), get_fixture("classic"))
    assert log.outcome == "goal", log.message
    assert np.min(log.clearance) > 0


@pytest.mark.slow
def test_plain_heading_variant_is_safe_where_it_cannot_settle():
    """DWA's heading term over N free commands: near the goal the bearing turns fast and the
    plan keeps circling it; the robot stays clear and every step has a status."""
    log = simulate(make_planner("nmpc-dwa"), get_fixture("classic"), max_steps=400)
    assert log.outcome in ("goal", "timeout") and np.min(log.clearance) > 0
    assert set(log.statuses) <= {"ok", "fallback", "solver_failure", "infeasible"}


@pytest.mark.slow
@pytest.mark.xfail(reason="nmpc-dwa orbits the goal (plain heading, no Dist weighting): "
                          "timeouts on classic and both paper scenes", strict=True)
def test_plain_heading_variant_reaches_the_goal():
    log = simulate(make_planner("nmpc-dwa"), get_fixture("classic"))
    assert log.outcome == "goal", log.message


@pytest.mark.slow
@pytest.mark.parametrize("reading", ["error", "paper"])
@pytest.mark.parametrize("seed", range(3, 9))
def test_both_readings_reach_the_goal_on_more_random_scenes(reading, seed):
    log = simulate(make_planner("nmpc", reading=reading),
                   random_scene(seed, n_static=15, n_moving=5))
    assert log.outcome == "goal", log.message


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["ipopt", "sqpmethod"])
def test_other_solvers_reach_the_goal_on_classic(solver):
    log = simulate(make_planner("nmpc", solver=solver), get_fixture("classic"))
    assert log.outcome == "goal", log.message


def test_closed_loop_with_a_wrapped_heading_equals_the_unwrapped_one():
    """The plant's heading runs from π − 0.4 past π; an observer that wraps it to (−π, π]
    must not change the NMPC's path (the warm start is unwrapped against it)."""
    import math
    from dataclasses import replace

    from edwa_opt import Scenario, StaticObstacle

    scene = Scenario("wrap", (-8, 2, -4, 4), (0.0, 0.0, math.pi - 0.4), (-6.0, -1.5),
                     obstacles=[StaticObstacle((-3.0, 0.2), 0.5)], max_steps=40)

    def wrapped(scenario, state, t):
        s = np.array(state, dtype=float)
        s[2] = math.atan2(math.sin(s[2]), math.cos(s[2]))
        return replace(observe(scenario, state, t), state=s)

    plain = simulate(make_planner("nmpc"), scene)
    assert plain.states[:, 2].min() < math.pi < plain.states[:, 2].max()   # it crosses π
    wrap = simulate(make_planner("nmpc"), scene, observer=wrapped)
    assert plain.n_steps == wrap.n_steps == 40
    np.testing.assert_allclose(wrap.states, plain.states, atol=1e-7)
def test_a_guess_with_a_nan_gradient_is_not_handed_to_fatrop():
    """Robot, start and goal at one point: the cold guess (stand still) puts every node on the
    goal, where the heading's atan2 has no derivative. Fatrop never returned on that NaN; now
    the guess is refused before the call. In a child process, so that a regression fails on
    the timeout instead of hanging the suite."""
    code = ("from edwa_opt import make_planner, Observation\n"
            "r = make_planner('nmpc').plan(Observation(state=[1, 1, 0, 0, 0], goal=[1, 1], "
            "start=[1, 1]))\n"
            "print(r.status.value, '|', r.message)\n")
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=300, check=True).stdout
    except subprocess.TimeoutExpired:
        pytest.fail("the NMPC did not return on a guess whose gradient is NaN")
    status, message = out.strip().splitlines()[-1].split(" | ")
    assert status == "solver_failure" and "non-finite objective or gradient" in message


# ------------------------------------------------------------------ objective forms
@pytest.mark.parametrize("preset", ["paper"])
def test_nmpc_window_has_edwa_objective_and_window_search(preset):
    """nmpc-window optimises the edwa planner's objective, normalised by the sums of the same
    window search (grid, timing, rules) that edwa runs."""
    nmpc, edwa = make_config("nmpc-window", preset), make_config("edwa", preset)
    assert nmpc.program.objective_form == "window"
    assert nmpc.objective == edwa.objective
    assert nmpc.seed_search() == edwa.search
    assert make_config("nmpc-smooth", preset).program.objective_form == "smooth"
    assert make_config("nmpc", preset).program.objective_form == "progress"


def test_nmpc_window_passes_the_window_sums_of_edwa_search(first_observation):
    """The step's normalisers are eq. 12-14's sums of edwa's own search at that observation,
    and with one constant command the plan scores at least edwa's best by that G."""
    from formulations.costs import normalised_objective, window_sums

    obs = first_observation
    edwa = make_planner("edwa", preset="printed-values")
    search = edwa.search(obs)
    planner = make_planner("nmpc-window", preset="printed-values", blocks=1)
    result = planner.plan(obs)
    assert result.status is PlanStatus.OK
    assert result.info["normalisers"] == window_sums(search.terms, search.admissible)
    assert result.info["window_best"] == pytest.approx(search.objective, abs=1e-15)
    assert result.info["cost_parts"]["nmpc_G"] >= search.objective - 1e-9
    # the window search's own score of the returned command, with the same constants
    ev = evaluate_samples(result.command[None], obs.pose, obs.goal, obs.start,
                          obs.obstacle_centers, obs.obstacle_radii, PAPER_ROBOT,
                          edwa.config.objective, edwa.config.search)
    g = float(normalised_objective(ev.terms, result.info["normalisers"],
                                   edwa.config.objective)[0])
    assert ev.admissible[0] and g == pytest.approx(result.info["cost_parts"]["G"], abs=1e-3)
# ---------------------------------------------------------------- issue 13: speed
def test_jit_default_follows_the_environment(monkeypatch):
    monkeypatch.setenv("EDWA_OPT_JIT", "0")
    assert make_config("nmpc").solver.use_jit is False
    assert make_config("nmpc", jit=True).solver.use_jit is True
    monkeypatch.delenv("EDWA_OPT_JIT")
    assert make_config("nmpc").solver.jit is None and make_config("nmpc").solver.use_jit is True
    assert make_config("nmpc", jit=False).solver.use_jit is False


def test_lazy_mapping_computes_once_when_read_and_pickles_as_a_dict():
    import pickle

    from edwa_opt.planners.nmpc import LazyMapping

    calls = []
    lazy = LazyMapping(lambda: calls.append(1) or {"a": 1.0, "b": 2.0})
    assert calls == []
    assert lazy["a"] == 1.0 and dict(lazy) == {"a": 1.0, "b": 2.0} and len(lazy) == 2
    assert lazy == {"a": 1.0, "b": 2.0} and calls == [1]
    assert pickle.loads(pickle.dumps(lazy)) == {"a": 1.0, "b": 2.0}
    assert type(pickle.loads(pickle.dumps(lazy))) is dict


def test_terms_are_not_evaluated_unless_read(scene, first_observation, monkeypatch):
    planner = make_planner("nmpc")
    calls = []
    original = planner.program.sequence_terms
    monkeypatch.setattr(planner.program, "sequence_terms",
                        lambda *a: calls.append(1) or original(*a))
    log = simulate(planner, scene, max_steps=3)
    assert log.n_steps == 3 and calls == []
    result = planner.plan(first_observation)
    assert calls == []
    assert tuple(result.terms) == TERM_KEYS and len(calls) == 1
    assert result.info["cost_parts"]["G"] == pytest.approx(
        float(objective(result.terms, planner.spec.weights, "none")))
    assert len(calls) == 1   # the cost parts reuse the terms already computed


def _recording(planner):
    """The planner, with every (observation, result) of its plan calls appended to a list."""
    results = []
    original = planner.plan

    def record(obs):
        result = original(obs)
        results.append((obs, result))
        return result

    planner.plan = record
    return results


def test_rti_steps_are_guarded_iterates_whose_rollout_meets_every_constraint(scene):
    from formulations.dynamics import rollout_sequence

    planner = make_planner("nmpc", preset="printed-values", scheme="rti")
    results = _recording(planner)
    log = simulate(planner, scene, max_steps=25)
    assert log.n_steps == 25 and log.clearance.min() > 0
    kinds = [r.info["solve_kind"] for _, r in results]
    assert kinds[0] == "converged"          # no warm start yet: a converged solve
    assert set(kinds) <= {"converged", "guarded_iterate", "fallback", "none"}
    assert kinds.count("guarded_iterate") >= 20
    margin = planner.spec.collision_margin
    for obs, r in results:
        if r.info["solve_kind"] != "guarded_iterate":
            continue
        assert r.status is PlanStatus.OK and r.info["attempts"][0][0] == "rti"
        commands = r.info["commands"]
        np.testing.assert_allclose(r.trajectory, rollout_sequence(obs.pose, commands, 0.1),
                                   atol=1e-12)
        assert _in_window(r.command, obs.state, tol=1e-6)
        p = planner.program.parameters(obs.state, obs.goal, obs.start, *_slots(planner, obs))
        assert planner.program.node_clearance(r.trajectory, p) >= margin - 1e-6


def test_a_rejected_iterate_falls_back_to_the_converged_solve(scene, monkeypatch):
    planner = make_planner("nmpc", scheme="rti")
    simulate(planner, scene, max_steps=2)   # a warm start to iterate from
    monkeypatch.setattr(planner.program, "check_plan",
                        lambda commands, p: (False, None, "clearance -1 m below the margin"))
    results = _recording(planner)
    simulate(planner, scene, max_steps=3)
    later = [r for _, r in results[1:]]   # the first step of the new episode has no warm start
    assert later and all(r.info["solve_kind"] == "fallback" for r in later)
    for r in later:
        assert r.info["guard"] == "clearance -1 m below the margin"
        labels = [a[0] for a in r.info["attempts"]]
        assert labels[0] == "rti" and labels[1] == "shifted" and r.status is PlanStatus.OK
        assert r.n_iterations == sum(a[2] for a in r.info["attempts"])


def test_rejected_rti_options_are_a_configuration_error():
    with pytest.raises(ConfigurationError, match="rti_options were rejected"):
        make_planner("nmpc", scheme="rti", rti_options={"no_such_option": 1})
