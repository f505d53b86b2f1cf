"""Property-based fuzzing of everything a user can hand the library (issue 15).

The property: random scenarios, observations, planner options and episodes give either a
clear error (ConfigurationError, InputError, ScenarioFileError, UnknownNameError) or a valid
result, never a hang or another exception, and never a command outside V_c ∩ V_d (eq. 1-2).
Hangs are caught by running every registered planner on adversarial inputs in a subprocess
with a timeout (a solver stuck in C code cannot be interrupted from Python in-process).

Examples are few and the NMPC is fuzzed with a handful only, so that the whole file runs in
well under a minute; under ``CI`` the examples are derandomised (tests/conftest.py).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from edwa_opt import (ConfigurationError, InputError, Observation, Scenario,
                      ScenarioFileError, StaticObstacle, UnknownNameError, available_planners,
                      make_planner, simulate)
from edwa_opt.robot import PAPER_ROBOT
from edwa_opt.simulator import OUTCOMES
from edwa_opt.validation import WORKSPACE_LIMIT
from formulations.window import dynamic_window

CLEAR_ERRORS = (ConfigurationError, InputError, ScenarioFileError, UnknownNameError)
WINDOW_PLANNERS = ("dwa", "edwa", "edwa-error", "goal-seeking")
_FAST = settings(max_examples=40, deadline=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

# Any float, weighted towards the values that break things.
nasty = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                  st.sampled_from([0.0, -0.0, 1e-300, 1e155, -1e155, WORKSPACE_LIMIT,
                                   WORKSPACE_LIMIT * (1 + 1e-15), math.nan, math.inf]),
                  st.floats(-20.0, 20.0))
reasonable = st.floats(-12.0, 12.0, allow_nan=False, allow_infinity=False)


def _in_v_c_and_v_d(command, v, w, robot=PAPER_ROBOT, dt=0.1, tol=1e-9):
    v_lo, v_hi, w_lo, w_hi = dynamic_window(v, w, robot, dt)
    return bool(v_lo - tol <= command[0] <= v_hi + tol and w_lo - tol <= command[1] <= w_hi + tol)


@st.composite
def observations(draw, values=nasty):
    """Keyword arguments of an Observation, with any values (half the draws keep to
    moderate ones, which validation accepts)."""
    radii = values
    if draw(st.booleans()):
        values, radii = st.floats(-1.0, 1.0), st.floats(0.05, 1.0)
    n = draw(st.integers(0, 4))
    vec = lambda k, v=values: draw(st.lists(v, min_size=k, max_size=k))  # noqa: E731
    return dict(state=vec(5), goal=vec(2), start=vec(2),
                obstacle_centers=np.array(vec(2 * n)).reshape(n, 2),
                obstacle_radii=vec(n, radii), obstacle_velocities=np.array(vec(2 * n)).reshape(n, 2),
                time=draw(values))


def _valid_state(draw):
    """A state whose velocity is inside V_c (so that V_c ∩ V_d is not empty)."""
    return [draw(reasonable), draw(reasonable), draw(st.floats(-10, 10)),
            draw(st.floats(PAPER_ROBOT.v_min, PAPER_ROBOT.v_max)),
            draw(st.floats(-PAPER_ROBOT.omega_max, PAPER_ROBOT.omega_max))]


@st.composite
def valid_observations(draw):
    n = draw(st.integers(0, 6))
    centers = [[draw(reasonable), draw(reasonable)] for _ in range(n)]
    return Observation(state=_valid_state(draw), goal=[draw(reasonable), draw(reasonable)],
                       start=[draw(reasonable), draw(reasonable)], obstacle_centers=centers,
                       obstacle_radii=[draw(st.floats(1e-6, 3.0)) for _ in range(n)],
                       obstacle_velocities=[[draw(st.floats(-1, 1)), draw(st.floats(-1, 1))]
                                            for _ in range(n)])


# -- observations -------------------------------------------------------------------------------

@_FAST
@given(fields=observations())
def test_any_observation_is_rejected_clearly_or_planned_inside_the_window(fields):
    try:
        obs = Observation(**fields)
    except InputError:
        event("rejected")
        return
    event("planned")
    state = np.asarray(fields["state"], dtype=float)
    assert np.all(np.abs(state) <= WORKSPACE_LIMIT)  # what passed validation is in range
    for name in WINDOW_PLANNERS:
        result = make_planner(name).plan(obs)
        assert np.all(np.isfinite(result.command))
        v, w = obs.velocity
        if PAPER_ROBOT.v_min <= v <= PAPER_ROBOT.v_max and abs(w) <= PAPER_ROBOT.omega_max:
            assert _in_v_c_and_v_d(result.command, v, w), (name, result)


@_FAST
@given(obs=valid_observations(), field=st.sampled_from(
    ["state", "goal", "start", "obstacle_centers", "obstacle_radii", "obstacle_velocities"]),
       bad=st.sampled_from([math.nan, math.inf, -math.inf, 1e155, -1e300]))
def test_values_set_past_validation_are_input_errors(obs, field, bad):
    value = np.array(getattr(obs, field), dtype=float)
    if value.size == 0:
        return
    value.flat[0] = bad
    object.__setattr__(obs, field, value)
    for name in WINDOW_PLANNERS:
        # every bad value is non-finite or beyond the workspace limit: a clear error naming
        # the field, never a command computed from it
        with pytest.raises(InputError, match=f"observation.{field} must be finite with"):
            make_planner(name).plan(obs)


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(obs=valid_observations())
def test_the_nmpc_plans_inside_the_window_on_random_observations(obs):
    result = _nmpc().plan(obs)
    assert np.all(np.isfinite(result.command))
    assert _in_v_c_and_v_d(result.command, *obs.velocity), result.message


_NMPC = []


def _nmpc():
    if not _NMPC:
        _NMPC.append(make_planner("nmpc"))
    _NMPC[0].reset()
    return _NMPC[0]


# -- options ------------------------------------------------------------------------------------

option_values = st.one_of(nasty, st.integers(-3, 200), st.booleans(), st.text(max_size=6),
                          st.none(), st.sampled_from(["paper", "error", "sum", "max", "angle"]))


@_FAST
@given(name=st.sampled_from(WINDOW_PLANNERS), obs=valid_observations(),
       options=st.dictionaries(st.sampled_from(
           ["dv", "dw", "horizon_steps", "alpha", "beta", "gamma", "safe_distance",
            "reading", "normalisation", "omega_rule", "progress", "collision_margin",
            "k_v", "k_omega", "not_an_option"]), option_values, max_size=3))
def test_any_options_give_a_clear_error_or_a_planner_that_stays_in_the_window(name, obs,
                                                                               options):
    try:
        planner = make_planner(name, **options)
    except CLEAR_ERRORS:
        event("rejected")
        return
    event("planned")
    result = planner.plan(obs)
    assert np.all(np.isfinite(result.command))
    assert _in_v_c_and_v_d(result.command, *obs.velocity, dt=planner.dt), (options, result)


# -- scenarios and episodes ---------------------------------------------------------------------

def _mostly(valid):
    """Usually ``valid`` (two branches of three), sometimes anything."""
    return st.one_of(valid, valid, nasty)


@st.composite
def scenario_fields(draw):
    """Half the draws are valid values throughout (so that episodes run), half mix in
    anything at any field (so that every check is reached)."""
    clean = draw(st.booleans())
    pick = (lambda valid: valid) if clean else _mostly  # noqa: E731
    n = draw(st.integers(0, 4))
    coord = pick(st.floats(0.0, 10.0))
    return dict(name="fuzz",
                bounds=draw(st.just([0.0, 10.0, 0.0, 10.0]) if clean
                            else st.lists(_mostly(st.floats(0, 10)), min_size=4, max_size=4)),
                start=[draw(coord), draw(coord), draw(pick(st.floats(-4, 4)))],
                goal=[draw(coord), draw(coord)],
                obstacles=[(draw(coord), draw(coord), draw(pick(st.floats(0.05, 1.5))))
                           for _ in range(n)],
                start_velocity=[draw(pick(st.floats(0, 1))), draw(pick(st.floats(-2, 2)))],
                goal_tolerance=draw(pick(st.floats(0.1, 1))),
                dt=0.1, max_steps=draw(st.integers(1, 15) if clean else st.integers(-1, 15)))


@_FAST
@given(fields=scenario_fields(), name=st.sampled_from(WINDOW_PLANNERS))
def test_any_scenario_is_rejected_clearly_or_simulated_to_a_documented_end(fields, name):
    try:
        obstacles = [StaticObstacle((x, y), r) for x, y, r in fields.pop("obstacles")]
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            scene = Scenario(obstacles=obstacles, **fields)
        log = simulate(make_planner(name), scene)
    except CLEAR_ERRORS as exc:
        event(f"rejected: {type(exc).__name__}")
        return
    event(f"simulated: {log.outcome}")
    assert log.outcome in OUTCOMES and log.outcome not in ("planner_error", "observer_error",
                                                           "metric_error"), log.message
    velocities = log.states[:, 3:5]
    for k, command in enumerate(log.commands):
        assert _in_v_c_and_v_d(command, *velocities[k])
    assert not log.violations.any()


@_FAST
@given(fields=scenario_fields())
def test_any_scenario_file_is_read_or_rejected_with_a_scenario_file_error(tmp_path_factory,
                                                                          fields):
    from edwa_opt import load_scenario

    data = {**fields, "obstacles": [{"kind": "static", "center": [x, y], "radius": r}
                                    for x, y, r in fields["obstacles"]]}
    path = tmp_path_factory.mktemp("files") / "scene.json"
    path.write_text(json.dumps(data))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = load_scenario(path)
    except ScenarioFileError:
        event("rejected")
        return
    event("read")
    assert np.all(np.abs(scene.start) <= WORKSPACE_LIMIT)


# -- no hang, ever ------------------------------------------------------------------------------

_ADVERSARIAL = textwrap.dedent("""
    import json, math, sys
    import numpy as np
    from edwa_opt import InputError, Observation, available_planners, make_planner
    from formulations.window import dynamic_window

    def base(**changes):
        fields = dict(state=[0.0, 0.0, 0.3, 0.4, 0.2], goal=[10.0, 10.0], start=[0.0, 0.0],
                      obstacle_centers=[[2.0, 2.0], [0.4, 0.0]], obstacle_radii=[0.5, 0.3])
        fields.update(changes)
        return Observation(**fields)

    def bypass(field, value):
        obs = base()
        object.__setattr__(obs, field, np.array(value, dtype=float))
        return obs

    cases = {
        "nan_state": bypass("state", [math.nan, 0, 0, 0.4, 0.2]),
        "nan_goal": bypass("goal", [math.nan, math.nan]),
        "nan_obstacle": bypass("obstacle_centers", [[math.nan, 2.0], [0.4, 0.0]]),
        "inf_radius": bypass("obstacle_radii", [math.inf, 0.3]),
        "coords_1e155": bypass("state", [1e155, 1e155, 0, 0.4, 0.2]),
        "goal_1e155": bypass("goal", [1e155, -1e155]),
        "obstacles_1e155": bypass("obstacle_centers", [[1e155, 1e155], [-1e155, 1e155]]),
        "huge_velocity": base(state=[0.0, 0.0, 0.0, 1e5, -1e5]),
        "zero_radius_ish": base(obstacle_centers=[[0.3, 0.0]], obstacle_radii=[1e-300]),
        "inside_obstacle": base(obstacle_centers=[[0.0, 0.0]], obstacle_radii=[1.0]),
        "workspace_edge": base(state=[1e6, -1e6, 0.0, 0.4, 0.2], goal=[-1e6, 1e6],
                               start=[1e6, -1e6]),
    }
    out = []
    for name in available_planners():
        planner = make_planner(name)
        for label, obs in cases.items():
            planner.reset()
            try:
                r = planner.plan(obs)
            except InputError as exc:  # malformed input: a clear error, never a solve
                out.append(dict(planner=name, case=label, status="input_error",
                                finite=True, window=None, message=str(exc)[:200]))
                print(name, label, "input_error", file=sys.stderr, flush=True)
                continue
            v, w = (float(x) for x in np.asarray(obs.state)[3:5])
            ok_window = None
            if math.isfinite(v) and 0 <= v <= 1 and abs(w) <= 2:
                lo_v, hi_v, lo_w, hi_w = dynamic_window(v, w, planner.robot, planner.dt)
                c = r.command
                ok_window = bool(lo_v - 1e-9 <= c[0] <= hi_v + 1e-9
                                 and lo_w - 1e-9 <= c[1] <= hi_w + 1e-9)
            out.append(dict(planner=name, case=label, status=r.status.value,
                            finite=bool(np.all(np.isfinite(r.command))), window=ok_window,
                            message=r.message[:200]))
            print(name, label, r.status.value, file=sys.stderr, flush=True)
    print(json.dumps(out))
""")

BYPASSED = ("nan_state", "nan_goal", "nan_obstacle", "inf_radius", "coords_1e155", "goal_1e155",
            "obstacles_1e155")


def test_every_registered_planner_returns_on_adversarial_inputs_within_a_timeout():
    """Each planner on NaN (set past validation), 1e155 coordinates, huge velocities and
    near-zero radii, in a child process killed after the timeout: a hang fails this test
    instead of hanging the suite. Before issue 15, Fatrop never returned on the NaN cases."""
    try:
        proc = subprocess.run([sys.executable, "-c", _ADVERSARIAL], capture_output=True,
                              text=True, timeout=600)
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"a planner hung; last cases reached:\n{(exc.stderr or b'')[-2000:]}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = json.loads(proc.stdout.strip().splitlines()[-1])
    assert {r["planner"] for r in rows} == set(available_planners())
    for r in rows:
        assert r["finite"], r
        assert r["window"] in (None, True), r
        if r["case"] in BYPASSED:  # never reaches a search or solver, never "ok"
            assert r["status"] == "input_error" and "must be finite with" in r["message"], r
        else:
            assert r["status"] != "input_error", r
