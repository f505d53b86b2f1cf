"""The compiled window-search backend (formulations.search_kernel) against the numpy reference.

The numpy path of formulations.search is the reference: on every step of the fixture episodes
and on random observations the compiled path must choose the identical command, find the same
samples admissible (and for the same reasons), and give the same gaps, contact lengths and
scores to 1e-12. The culling of the time-grid path is checked against the unculled
polyline_gap, and numpy's pairwise summation (which the compiled eq. 12-14 reproduces) bit for
bit.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formulations import search, search_kernel
from formulations.costs import ObjectiveWeights
from formulations.dynamics import PREDICTIONS, rollout
from formulations.geometry import polyline_gap
from formulations.search import SearchSettings, window_search
from tests import paper

needs_numba = pytest.mark.skipif(not search_kernel.available(),
                                 reason="numba is not installed (pip install 'edwa-opt[fast]'): "
                                        "the compiled backend cannot be compared")


def _assert_same(a, b, where=""):
    """Two SearchResults agree: identical command, choice and admissibility; numbers to 1e-12."""
    assert a.chosen == b.chosen, where
    np.testing.assert_array_equal(a.command, b.command, err_msg=where)
    np.testing.assert_array_equal(a.collision, b.collision, err_msg=where)
    np.testing.assert_array_equal(a.braking, b.braking, err_msg=where)
    for key in ("min_gap", "contact_length", "scores"):
        x, y = getattr(a, key), getattr(b, key)
        np.testing.assert_array_equal(np.isfinite(x), np.isfinite(y), err_msg=f"{where} {key}")
        np.testing.assert_array_equal(np.isnan(x), np.isnan(y), err_msg=f"{where} {key}")
        fin = np.isfinite(x)
        np.testing.assert_allclose(y[fin], x[fin], rtol=0, atol=1e-12, err_msg=f"{where} {key}")
    for key in search.SCORED_TERMS:
        np.testing.assert_allclose(b.normalised[key], a.normalised[key], rtol=0, atol=1e-12,
                                   err_msg=f"{where} {key}")
    assert tuple(a.terms) == tuple(b.terms), where
    # Raw terms and poses to 1e-12 of their scale, max(1, max |value|): degrees (heading_deg
    # and the program's heading, up to 180) and accumulated headings carry numpy's own
    # rounding at that scale.
    for key in a.terms:
        scale = max(1.0, float(np.max(np.abs(a.terms[key]), initial=0.0)))
        np.testing.assert_allclose(b.terms[key], a.terms[key], rtol=0, atol=1e-12 * scale,
                                   err_msg=f"{where} term {key}")
    if a.feasible:
        assert abs(a.objective - b.objective) <= 1e-12, where
    assert a.window == b.window, where
    np.testing.assert_array_equal(a.commands, b.commands, err_msg=where)
    np.testing.assert_array_equal(a.braking_command, b.braking_command, err_msg=where)
    for key in ("end_poses", "trajectory"):
        np.testing.assert_allclose(getattr(b, key), getattr(a, key), rtol=1e-12, atol=1e-12,
                                   err_msg=f"{where} {key}")


def _both(*args, **kwargs):
    return (window_search(*args, backend="numpy", **kwargs),
            window_search(*args, backend="numba", **kwargs))


# -- dispatch ---------------------------------------------------------------------------------

def test_unknown_backend_is_refused():
    with pytest.raises(ValueError, match="backend must be one of"):
        window_search([0, 0, 0], [0, 0], [1, 0], [0, 0], [], [], SimpleNamespace(
            v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0, angular_accel=4.0),
            paper.weights(), paper.settings(), backend="fortran")


def test_without_numba_auto_is_numpy_and_numba_is_an_error(monkeypatch):
    monkeypatch.setattr(search_kernel, "available", lambda: False)
    assert search._kernel("auto") is None
    assert search._kernel("numpy") is None
    with pytest.raises(ImportError, match="numba"):
        search._kernel("numba")
    assert search_kernel.warmup() is False


@needs_numba
def test_auto_uses_the_compiled_kernels_when_numba_is_installed():
    assert search._kernel("auto") is search_kernel
    assert search_kernel.warmup() is True


# -- the fixture episodes, replayed through both paths ---------------------------------------

class _Recorder:
    def __init__(self, planner):
        self.planner, self.observations = planner, []
        self.name, self.robot, self.dt = planner.name, planner.robot, planner.dt

    def reset(self, observation=None):
        self.planner.reset(observation)

    def plan(self, observation):
        self.observations.append(observation)
        return self.planner.plan(observation)


@needs_numba
@pytest.mark.parametrize("planner, preset", [("dwa", "printed-values"),
                                             ("edwa-error", "printed-values"),
                                             ("edwa", "paper"), ("edwa-error", "paper")])
@pytest.mark.parametrize("fixture", ["classic", "paper_scene_1", "paper_scene_2"])
def test_fixture_episodes_choose_identical_commands(planner, preset, fixture, monkeypatch):
    from edwa_opt import get_fixture, make_planner, simulate
    from edwa_opt.planners import window_planner

    # The episode is driven by the numpy reference; every observation is then searched by both.
    monkeypatch.setattr(window_planner, "window_search",
                        functools.partial(window_search, backend="numpy"))
    # "paper": the program's rules (numpy) with the compiled scoring; edwa-error under it
    # mixes them with eq. 7's heading.
    p = make_planner(planner, preset=preset)
    rec = _Recorder(p)
    simulate(rec, get_fixture(fixture))
    assert rec.observations
    for step, o in enumerate(rec.observations):
        a, b = _both(o.pose, o.velocity, o.goal, o.start, o.obstacle_centers,
                     o.obstacle_radii, p.robot, p._weights, p._settings,
                     velocities=o.obstacle_velocities, robot_radius=p.robot.radius)
        _assert_same(a, b, f"{planner}/{fixture} step {step}")


# -- random observations ------------------------------------------------------------------

RULES = {"project": dict(clearance_rule="swept", admissibility="window", heading_rule="eq7"),
         "program": dict(clearance_rule="end", admissibility="end_braking",
                         heading_rule="program"),
         "program-eq7": dict(clearance_rule="end", admissibility="end_braking",
                             heading_rule="eq7"),
         "mixed": dict(clearance_rule="swept", admissibility="end_braking",
                       heading_rule="program")}


def _random_case(seed, reverse, prediction, dynamics, omega_rule, normalisation, progress,
                 edwa, rules="project", grid="window", velocity_rule="affine", approach=False):
    rng = np.random.default_rng(seed)
    v_min = -float(rng.uniform(0.1, 0.6)) if reverse else 0.0
    lim = SimpleNamespace(v_min=v_min, v_max=float(rng.uniform(0.5, 1.5)),
                          omega_max=float(rng.uniform(0.5, 3.0)),
                          linear_accel=float(rng.uniform(0.5, 4.0)),
                          angular_accel=float(rng.uniform(0.5, 5.0)))
    pose = [*rng.uniform(0, 10, 2), float(rng.uniform(-np.pi, np.pi))]
    velocity = [float(rng.uniform(lim.v_min, lim.v_max)),
                float(rng.uniform(-lim.omega_max, lim.omega_max))]
    n = int(rng.integers(0, 12))
    # Some discs around the robot (near, touching or overlapping it), the rest anywhere.
    near = rng.random(n) < 0.5
    centers = np.where(near[:, None], np.asarray(pose[:2]) + rng.normal(0, 2.0, (n, 2)),
                       rng.uniform(-2, 12, (n, 2)))
    radii = rng.uniform(0.05, 0.8, n)
    velocities = rng.normal(0, 0.4, (n, 2)) * (rng.random(n) < 0.6)[:, None]
    program = rules != "project"
    reading = "paper" if program and RULES[rules]["heading_rule"] == "program" and edwa \
        else ("paper", "error")[int(rng.integers(2))]
    weights = paper.weights(alpha=float(rng.uniform(0, 1)), beta=float(rng.uniform(0, 1)),
                            gamma=float(rng.uniform(0, 1)),
                            heading_term="dh" if edwa else "heading", reading=reading,
                            safe_distance=float(rng.uniform(0.2, 2.0)),
                            progress=float(rng.uniform(0, 1)) if progress else 0.0,
                            velocity_rule=velocity_rule)
    goal = rng.uniform(0, 10, 2)
    if approach and rng.random() < 0.5:   # within the approach radius half of the time
        goal = np.asarray(pose[:2]) + rng.normal(0, 0.3, 2)
    grid_counts = {} if grid == "program" else dict(n_v=int(rng.integers(2, 30)),
                                                    n_omega=int(rng.integers(2, 40)))
    s = paper.settings(dt=0.1, horizon_steps=int(rng.integers(1, 40)),
                       normalisation=normalisation, integrator=dynamics, prediction=prediction,
                       omega_rule=omega_rule, collision_margin=float(rng.uniform(0, 0.1)),
                       progress_mode=("end", "mean")[int(rng.integers(2))], grid_rule=grid,
                       dv=float(rng.uniform(0.02, 0.3)), domega=float(rng.uniform(0.05, 0.6)),
                       clearance_cap=float(rng.uniform(0.3, 2.0)),
                       approach_radius=float(rng.uniform(0.2, 1.5)) if approach else None,
                       **RULES[rules], **grid_counts)
    return (pose, velocity, goal, rng.uniform(0, 10, 2), centers, radii, lim,
            weights, s), dict(velocities=velocities, robot_radius=float(rng.uniform(0, 0.4)))


@needs_numba
@settings(max_examples=250)
@given(seed=st.integers(0, 2**32 - 1), reverse=st.booleans(),
       prediction=st.sampled_from(PREDICTIONS), dynamics=st.sampled_from(("exact", "euler")),
       omega_rule=st.sampled_from(("printed", "angle", "off")),
       normalisation=st.sampled_from(("sum", "none")), progress=st.booleans(), edwa=st.booleans(),
       rules=st.sampled_from(tuple(RULES)), grid=st.sampled_from(("window", "program")),
       velocity_rule=st.sampled_from(("affine", "forward")), approach=st.booleans())
def test_random_observations_choose_identical_commands(seed, reverse, prediction, dynamics,
                                                       omega_rule, normalisation, progress, edwa,
                                                       rules, grid, velocity_rule, approach):
    """Every option combination: the fused step where it covers it (the rest falls back to
    the numpy assembly with compiled gaps), the numpy reference's result."""
    args, kwargs = _random_case(seed, reverse, prediction, dynamics, omega_rule, normalisation,
                                progress, edwa, rules, grid, velocity_rule, approach)
    a, b = _both(*args, **kwargs)
    _assert_same(a, b, f"seed {seed}")


@needs_numba
def test_ties_break_alike():
    """Symmetric samples (equal scores): both paths take the larger v, then the smaller |ω|,
    then the lower index."""
    lim = SimpleNamespace(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0,
                          angular_accel=4.0)
    cmds = [[0.5, 0.3], [0.5, -0.3], [0.5, 0.0], [0.2, 0.0], [0.5, 0.0]]
    for weights in (paper.weights(alpha=0.0, beta=0.0, gamma=1.0), paper.weights()):
        a, b = _both([0, 0, 0], [0.5, 0], [5, 0], [0, 0], [], [], lim, weights,
                     paper.settings(), commands=cmds)
        _assert_same(a, b)
    assert b.chosen == 2


# -- the closed-form pair and the time-grid culling are exact, numpy's summation order kept --

@needs_numba
@settings(max_examples=60)
@given(seed=st.integers(0, 2**32 - 1))
def test_arc_pair_is_arc_gap_pair_by_pair(seed):
    """The compiled pair (its atan2-free test of the nearest point for arcs turning < 3 rad
    without contact, atan2 otherwise) gives arc_gap's gap and contact length to 1e-12, for
    straight, short, long and zero-length arcs and discs ahead, behind, beside, on the arc's
    start or end ray and around the circle."""
    from formulations.geometry import arc_gap, arc_point
    rng = np.random.default_rng(seed)
    n = 200
    k = rng.choice([0.0, 1e-201, -1e-201, 1.0], n) * rng.uniform(-4, 4, n)
    k[: n // 4] = rng.choice([0.0, 1e-201, -1e-250], n // 4)
    S = rng.uniform(0, 6, n) * (rng.random(n) > 0.1)
    ex, ey = arc_point(k, S)
    q = rng.normal(0, 2.0, (n, 2))
    on_ray = rng.random(n) < 0.2     # on the end's radial line (the nearest point at the end)
    t = rng.uniform(0.5, 1.5, n)
    q[on_ray] = np.column_stack((ex, ey))[on_ray] * t[on_ray, None]
    q[rng.random(n) < 0.1, 0] = 0.0  # abreast of the start
    rho = rng.uniform(0.05, 1.5, n)
    gap, contact = arc_gap(k, S, q[:, 0], q[:, 1], rho)
    for i in range(n):
        g, c = search_kernel.arc_pair(k[i], S[i], q[i, 0], q[i, 1], rho[i], ex[i], ey[i],
                                      1e300)
        assert abs(g - gap[i]) <= 1e-12, (i, g, gap[i])
        assert np.isinf(c) == np.isinf(contact[i]), (i, c, contact[i])
        if np.isfinite(c):
            assert abs(c - contact[i]) <= 1e-12, (i, c, contact[i])


@pytest.mark.parametrize("kernel", [False, pytest.param(True, marks=needs_numba)],
                         ids=["numpy", "numba"])
@settings(max_examples=60)
@given(seed=st.integers(0, 2**32 - 1))
def test_time_grid_culling_changes_nothing(kernel, seed):
    """Culled time-grid gaps equal polyline_gap over every obstacle (saturated at the cap),
    with numpy and with the compiled kernel."""
    rng = np.random.default_rng(seed)
    n, S, K, dt, cap = int(rng.integers(1, 15)), int(rng.integers(1, 20)), int(
        rng.integers(1, 30)), 0.1, float(rng.uniform(1e-9, 1.5))
    cmds = np.column_stack((rng.uniform(-1, 1, S), rng.uniform(-2, 2, S)))
    pose = [*rng.uniform(0, 10, 2), float(rng.uniform(-np.pi, np.pi))]
    positions = rollout(pose, cmds, dt, K, ("exact", "euler")[int(rng.integers(2))])
    centers = rng.uniform(-5, 15, (n, 2))
    velocities = rng.normal(0, 0.5, (n, 2))
    rho = rng.uniform(0.1, 1.0, n)
    t = dt * np.arange(K + 1)
    rx = positions[None, :, :, 0] - (centers[:, 0:1] + velocities[:, 0:1] * t)[:, None, :]
    ry = positions[None, :, :, 1] - (centers[:, 1:2] + velocities[:, 1:2] * t)[:, None, :]
    g, steps = polyline_gap(rx, ry, rho[:, None])
    steps = steps.min(axis=0)
    with np.errstate(invalid="ignore"):
        want_contact = np.where(np.isinf(steps), np.inf, np.abs(cmds[:, 0]) * dt * steps)
    fn = search_kernel.sampled_gaps if kernel else search._sampled_gaps
    gap, contact = fn(positions, cmds[:, 0], dt, centers, velocities, rho, cap)
    np.testing.assert_allclose(gap, np.minimum(g.min(axis=0), cap), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(np.isinf(contact), np.isinf(want_contact))
    fin = np.isfinite(want_contact)
    np.testing.assert_allclose(contact[fin], want_contact[fin], rtol=0, atol=1e-12)


@needs_numba
def test_the_compiled_atan2_is_within_two_ulp_of_the_libms():
    """atan2 (fdlibm's atan, branch-free) against the correctly rounded libm: 2 ulp at most
    over every quadrant and scale, signed zeros, infinite ratios and NaN."""
    rng = np.random.default_rng(5)
    n = 200_000
    y = rng.normal(size=n) * 10.0 ** rng.uniform(-30, 30, n)
    x = rng.normal(size=n) * 10.0 ** rng.uniform(-30, 30, n)
    y[: n // 2], x[: n // 2] = rng.uniform(-3, 3, n // 2), rng.uniform(-3, 3, n // 2)
    special = np.array([0.0, -0.0, 1.0, -1.0, 1e-300, -1e-300, 5e-324, 1e300, np.nan])
    y = np.concatenate((y, np.repeat(special, special.size)))
    x = np.concatenate((x, np.tile(special, special.size)))
    got = np.array([search_kernel.atan2(a, b) for a, b in zip(y, x)])
    want = np.arctan2(y, x)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    fin = ~np.isnan(want)
    ulp = np.spacing(np.abs(want[fin]))
    assert np.all(np.abs(got[fin] - want[fin]) <= 2 * ulp)
    assert np.array_equal(np.signbit(got[fin]), np.signbit(want[fin]))


@needs_numba
def test_pairwise_sum_is_numpys_bit_for_bit():
    """Every block shape (below 8, up to 128, the halvings above) and a reduction numpy
    buffers (> 8192): the same bits as numpy's sum over the sample axis."""
    for n in [*range(0, 140), 255, 256, 257, 819, 1024, 4097, 8193, 20_000]:
        a = np.random.default_rng(n).standard_normal(n) * 1e3
        a[a > 500] = 0.0    # the masked zeros of eq. 12-14 take part in the sum
        rows = np.stack((a, -a))
        assert search_kernel.pairwise_sum(a, 0, n) == rows.sum(axis=-1)[0], n


@needs_numba
def test_warmup_compiles_every_specialisation_a_search_uses():
    """No search compiles a new specialisation after warmup() (no compile in a timed step)."""
    search_kernel.warmup()
    kernels = (search_kernel.static_kernel, search_kernel.sampled_kernel,
               search_kernel.score_kernel, search_kernel.fused_kernel)
    before = [len(k.signatures) for k in kernels]
    assert before[-1] == 1 and min(before) >= 1
    for seed, combo in enumerate([(False, "static", "exact", "printed", "sum", False, False),
                                  (True, "constant_velocity", "exact", "angle", "none", True,
                                   True),
                                  (True, "static", "euler", "off", "sum", True, False)]):
        args, kwargs = _random_case(seed, *combo)
        window_search(*args, backend="numba", **kwargs)
    assert [len(k.signatures) for k in kernels] == before


# -- per-sample caps of the gap (clearances computed outside the disc pipeline, e.g. walls) --

@settings(max_examples=60)
@given(seed=st.integers(0, 2**32 - 1), reverse=st.booleans(),
       prediction=st.sampled_from(PREDICTIONS), dynamics=st.sampled_from(("exact", "euler")))
def test_per_sample_caps_bound_the_gap_on_both_paths(seed, reverse, prediction, dynamics):
    """A per-sample cap c_i gives min_gap = min(uncapped min_gap, c_i + margin), a collision
    exactly where the uncapped search has one or c_i <= 0, the same V_m, and the compiled
    path the numpy path's result with the same caps."""
    args, kwargs = _random_case(seed, reverse, prediction, dynamics, "printed", "sum", True,
                                bool(seed % 2))
    base = window_search(*args, backend="numpy", **kwargs)
    rng = np.random.default_rng(seed)
    caps = rng.uniform(-0.3, 2.5, base.n_samples)
    caps[rng.random(base.n_samples) < 0.1] = 0.0
    a = window_search(*args, backend="numpy", gap_cap=caps, **kwargs)
    margin = args[-1].collision_margin
    np.testing.assert_array_equal(a.min_gap, np.minimum(base.min_gap, caps + margin))
    np.testing.assert_array_equal(a.collision, base.collision | (caps <= 0.0))
    np.testing.assert_array_equal(a.braking, base.braking)
    if search_kernel.available():
        _assert_same(a, window_search(*args, backend="numba", gap_cap=caps, **kwargs),
                     f"seed {seed}")


def test_a_scalar_cap_is_broadcast_and_a_wrong_shape_is_refused():
    args, kwargs = _random_case(3, False, "static", "exact", "printed", "sum", False, False)
    n = window_search(*args, backend="numpy", **kwargs).n_samples
    one = window_search(*args, backend="numpy", gap_cap=0.2, **kwargs)
    many = window_search(*args, backend="numpy", gap_cap=np.full(n, 0.2), **kwargs)
    _assert_same(one, many)
    with pytest.raises(ValueError, match="gap_cap must be a scalar or one value per sample"):
        window_search(*args, backend="numpy", gap_cap=np.zeros(n + 1), **kwargs)


@needs_numba
@pytest.mark.parametrize("preset", ["paper", "printed-values"])
@pytest.mark.parametrize("planner", ["dwa", "edwa", "edwa-error"])
def test_the_fused_step_covers_the_presets(preset, planner):
    """Both presets' planners take the one-call compiled step (not the numpy assembly)."""
    from edwa_opt import make_planner
    p = make_planner(planner, preset=preset)
    assert search_kernel._config(p._weights, p._settings) is not None


@needs_numba
def test_the_fused_result_is_a_full_read_only_search_result():
    """The fused step's result (fields made on first access) has every field of the numpy
    path's, read-only, and pickles, copies and replaces into a plain SearchResult with the
    same contents."""
    import copy
    import dataclasses
    import pickle
    args, kwargs = _random_case(11, False, "constant_velocity", "exact", "printed", "sum",
                                False, True)
    a, b = _both(*args, **kwargs)
    assert isinstance(b, search.SearchResult) and type(b) is not search.SearchResult
    _assert_same(a, b)
    for f in dataclasses.fields(search.SearchResult):
        value = getattr(b, f.name)
        assert getattr(b, f.name) is value, f.name       # made once, then kept
        arrays = value.values() if isinstance(value, search.Mapping) else [value]
        for arr in arrays:
            if isinstance(arr, np.ndarray):
                assert not arr.flags.writeable, f.name
    with pytest.raises(dataclasses.FrozenInstanceError):
        b.chosen = 0
    for c in (pickle.loads(pickle.dumps(b)), copy.copy(b), copy.deepcopy(b),
              dataclasses.replace(b)):
        assert type(c) is search.SearchResult
        _assert_same(a, c)
    assert dataclasses.replace(b, chosen=-1).chosen == -1
