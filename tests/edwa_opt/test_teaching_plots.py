"""The teaching figures are written without a display and draw the library's data as given."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt import PAPER_ROBOT, get_fixture, make_planner, observe, simulate

from edwa_opt import teaching_plots as tp
from edwa_opt.plotting import save_figure
from tests import paper

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def scene():
    return get_fixture("paper_scene_1")


@pytest.fixture(scope="module")
def planner():
    return make_planner("dwa")


@pytest.fixture(scope="module")
def obs(scene):
    return observe(scene, np.array([3.0, 3.2, math.pi / 4, 0.7, 0.3]), 0.0)


@pytest.fixture(scope="module")
def result(planner, obs):
    return planner.plan(obs)


@pytest.fixture(scope="module")
def braking_case(scene):
    """A short look-ahead and weak brakes: some samples fail only V_m (eq. 3)."""
    robot = PAPER_ROBOT.replace(linear_accel=1.0, angular_accel=2.0)
    planner = make_planner("dwa", robot=robot, horizon_steps=4, dv=0.02, domega=0.04)
    obs = observe(scene, np.array([3.25, 1.75, math.pi / 4, 0.8, 0.0]), 0.0)
    return robot, planner, obs, planner.plan(obs)


def _png(fig, path):
    out = save_figure(fig, path, dpi=60)
    data = out.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 2_000
    return out


def _legend_texts(ax):
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend is not None else []


def test_search_of_accepts_search_and_plan_results_and_rejects_others(result):
    search = result.info["search"]
    assert tp.search_of(result) is search
    assert tp.search_of(search) is search
    with pytest.raises(TypeError, match="window search"):
        tp.search_of(object())


def test_sample_categories_follow_the_search_reasons(braking_case):
    *_, result = braking_case
    search = result.info["search"]
    cats = tp.sample_categories(result)
    np.testing.assert_array_equal(cats == 0, search.admissible)
    np.testing.assert_array_equal(cats == 1, search.collision)
    np.testing.assert_array_equal(cats == 2, search.braking & ~search.collision)
    assert np.all(np.bincount(cats, minlength=3) > 0)  # the case shows all three


def test_velocity_window_draws_the_sets_and_every_sample(tmp_path, braking_case):
    robot, planner, obs, result = braking_case
    fig = tp.plot_velocity_window(obs, result, robot, planner.config)
    _png(fig, tmp_path / "window.png")
    ax = fig.axes[0]
    labels = _legend_texts(ax)
    search = result.info["search"]
    counts = np.bincount(tp.sample_categories(result), minlength=3)
    for name, n in zip(tp.CATEGORIES, counts):
        assert f"{name} ({n})" in labels
    assert any(label.startswith("V_c") for label in labels)
    assert any(label.startswith("V_d") for label in labels)
    # The scattered points are exactly the search's samples.
    drawn = np.vstack([c.get_offsets() for c in ax.collections if len(c.get_offsets())])
    assert drawn.shape[0] == search.n_samples
    assert {tuple(p) for p in np.round(drawn, 9)} == {tuple(p) for p in np.round(search.commands, 9)}
    # V_d is the box of eq. 2 around the current velocity: a = 1 m/s², b = 2 rad/s², dt = 0.1 s.
    vd = [p for p in ax.patches if p.get_label().startswith("V_d")][0]
    assert vd.get_x() == pytest.approx(0.8 - 0.1) and vd.get_width() == pytest.approx(0.2)
    assert vd.get_y() == pytest.approx(-0.2) and vd.get_height() == pytest.approx(0.4)
    chosen = [line for line in ax.get_lines() if line.get_label() == "chosen command"]
    np.testing.assert_allclose(chosen[0].get_xydata()[0], result.command)


def test_velocity_window_unzoomed_frames_the_whole_box(tmp_path, planner, obs, result):
    fig = tp.plot_velocity_window(obs, result, planner.robot, planner.config, zoom=False)
    lo, hi = fig.axes[0].get_ylim()
    assert lo < -PAPER_ROBOT.omega_max and hi > PAPER_ROBOT.omega_max


def test_sampled_arcs_are_the_rollouts_of_the_samples(tmp_path, planner, obs, result):
    from formulations.dynamics import rollout

    fig = tp.plot_sampled_arcs(obs, result, planner.config)
    _png(fig, tmp_path / "arcs.png")
    ax = fig.axes[0]
    search = result.info["search"]
    lines = [c for c in ax.collections if hasattr(c, "get_segments")]
    segments = [seg for c in lines for seg in c.get_segments()]
    assert len(segments) == search.n_samples
    ends = {tuple(np.round(seg[-1], 9)) for seg in segments}
    assert ends == {tuple(np.round(p, 9)) for p in search.end_poses[:, :2]}
    chosen = [line for line in ax.get_lines() if line.get_label() == "chosen"][0]
    expected = rollout(obs.pose, result.command[None], 0.1, 30)[0]
    np.testing.assert_allclose(chosen.get_xydata(), expected[:, :2], atol=1e-12)
    assert len(ax.patches) == obs.n_obstacles


def test_window_over_steps_draws_one_window_per_step(tmp_path, scene, planner):
    log = simulate(planner, scene.replace(max_steps=12))
    steps = [0, 1, 2, 5]
    results = [planner.plan(observe(scene, log.states[k], float(log.times[k]))) for k in steps]
    fig = tp.plot_window_over_steps(log, planner.robot, steps, results=results)
    _png(fig, tmp_path / "steps.png")
    main = fig.axes[0]
    windows = [p for p in main.patches if p.get_label().startswith("step ")]
    assert len(windows) == len(steps)
    # Step 0 starts at rest: the window is [0, a·dt] × [-b·dt, b·dt] (eq. 1-2).
    assert (windows[0].get_x(), windows[0].get_width()) == pytest.approx((0.0, 0.3))
    assert (windows[0].get_y(), windows[0].get_height()) == pytest.approx((-0.4, 0.8))
    assert [a.get_title() for a in fig.axes[1:]] == [f"step {k}" for k in steps]
    with pytest.raises(ValueError, match="steps must"):
        tp.plot_window_over_steps(log, planner.robot, [log.n_steps])
    with pytest.raises(ValueError, match="one result per step"):
        tp.plot_window_over_steps(log, planner.robot, steps, results=results[:1])


def test_cost_terms_heat_maps_hold_the_search_terms(tmp_path, result):
    search = result.info["search"]
    terms = ("heading", "clearance", "velocity", "goal_distance_ratio", "weighted_heading",
             "G")
    fig = tp.plot_cost_terms_over_window(result, terms)
    _png(fig, tmp_path / "terms.png")
    panels = [a for a in fig.axes if a.get_title()]
    assert [a.get_title() for a in panels] == [tp.TERM_LABELS[t] for t in terms]
    mesh = panels[0].collections[0]
    values = np.ma.getdata(mesh.get_array()).ravel()
    np.testing.assert_allclose(np.sort(values), np.sort(search.terms["heading"]))
    hatch = panels[0].collections[1]
    assert len(hatch.get_paths()) == int(np.count_nonzero(~search.admissible))
    with pytest.raises(KeyError, match="no normalised term 'heading'"):
        tp.plot_cost_terms_over_window(result, ("heading",), normalised=True)


def test_cost_terms_of_a_sample_list_that_is_not_a_grid_are_dots(tmp_path, result):
    from formulations.search import window_search

    obs_cmds = np.array([[0.5, 0.0], [0.6, 0.1], [0.7, 0.3]])
    res = window_search([3.0, 3.2, math.pi / 4], [0.7, 0.3], [10, 10], [0, 0], [[5, 5]], [0.5],
                        PAPER_ROBOT, paper.weights(), paper.settings(), commands=obs_cmds)
    fig = tp.plot_cost_terms_over_window(res, ("velocity",))
    np.testing.assert_allclose(fig.axes[0].collections[0].get_offsets(), obs_cmds)


def test_normalisation_effect_shares_sum_to_one(tmp_path):
    planner = make_planner("edwa")
    obs = observe(get_fixture("paper_scene_1"), np.array([3.0, 3.2, math.pi / 4, 0.7, 0.3]), 0.0)
    result = planner.plan(obs)
    fig = tp.plot_normalisation_effect(result, planner.config.objective)
    _png(fig, tmp_path / "norm.png")
    left, right = fig.axes[:2]
    n_ok = int(result.info["search"].admissible.sum())
    assert all(len(c.get_offsets()) == n_ok for c in left.collections)
    for container in right.containers:
        heights = [b.get_height() for b in container]
        assert sum(heights) == pytest.approx(1.0)
    assert [t.get_text() for t in right.get_xticklabels()] == ["weighted_heading", "clearance",
                                                               "velocity"]


def test_dist_weight_plots_both_readings(tmp_path, result):
    fig = tp.plot_dist_weight(result)
    _png(fig, tmp_path / "dist.png")
    labels = _legend_texts(fig.axes[1])
    assert len(labels) == 3 and any("'paper'" in s for s in labels) \
        and any("'error'" in s for s in labels)


def test_choices_mark_each_planner(tmp_path, planner, obs, result):
    edwa = make_planner("edwa").plan(obs)
    fig = tp.plot_choices(obs, {"dwa": result, "edwa": edwa}, planner.robot, planner.config)
    _png(fig, tmp_path / "choices.png")
    labels = _legend_texts(fig.axes[0])
    assert any(s.startswith("dwa: ") for s in labels) and any(s.startswith("edwa: ") for s in labels)
    drawn = [line for line in fig.axes[1].get_lines() if line.get_label() == "edwa"][0]
    np.testing.assert_allclose(drawn.get_xydata(), edwa.trajectory[:, :2])


def test_grid_convergence_and_certificate(tmp_path):
    n = [4, 16, 64]
    grid = [[0.5, 0.6, 0.62], [0.2, 0.25, 0.26]]
    fig = tp.plot_grid_convergence(n, grid, [0.63, 0.26], labels=["a", "b"])
    _png(fig, tmp_path / "conv.png")
    assert "0 negative" in fig.axes[1].get_title()
    with pytest.raises(ValueError, match="values per case"):
        tp.plot_grid_convergence([1, 2], grid)
    fig = tp.plot_certificate([0.62, 0.26, 0.5], [0.63, 0.26, 0.4], labels="abc")
    _png(fig, tmp_path / "cert.png")
    labels = _legend_texts(fig.axes[0])
    assert "holds (2)" in labels and "violated (1)" in labels
    with pytest.raises(ValueError, match="differ in length"):
        tp.plot_certificate([1.0], [1.0, 2.0])


def test_solver_comparison_bars(tmp_path):
    stats = {"ipopt": {"median": 0.010, "p95": 0.020}, "fatrop": {"median": 0.004, "p95": 0.006}}
    fig = tp.plot_solver_comparison(stats)
    _png(fig, tmp_path / "solvers.png")
    ax = fig.axes[0]
    heights = [[b.get_height() for b in c] for c in ax.containers]
    np.testing.assert_allclose(heights, [[10.0, 4.0], [20.0, 6.0]])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["ipopt", "fatrop"]


def test_importing_the_module_does_not_import_matplotlib():
    import subprocess
    import sys

    code = "import sys, edwa_opt.teaching_plots; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
