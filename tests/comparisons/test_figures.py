"""Figures of `edwa-opt paper` and `edwa-opt run`: every path point inside its axes, start and
goal in a legend of every map figure, every time axis in seconds, panels not squashed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import comparisons.figures as figures_module
import edwa_opt.plotting as plotting
from comparisons.cli import main
from comparisons.figures import (bar_chart_figure, comparable_duration, episode_figure,
                                 run_figure)
from edwa_opt import get_fixture, save_scenario


def _map_axes(fig):
    return [ax for ax in fig.axes if ax.get_xlabel() == "x (m)"]


def _legend_labels(fig) -> set[str]:
    labels = {t.get_text() for leg in fig.legends for t in leg.get_texts()}
    for ax in fig.axes:
        if ax.get_legend() is not None:
            labels |= {t.get_text() for t in ax.get_legend().get_texts()}
    return labels


def assert_paths_inside(fig) -> int:
    """Every point of every line on a map axes lies inside its limits; returns the points."""
    checked = 0
    for ax in _map_axes(fig):
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        for line in ax.get_lines():
            x = np.asarray(line.get_xdata(), dtype=float)
            y = np.asarray(line.get_ydata(), dtype=float)
            ok = np.isfinite(x) & np.isfinite(y)
            assert np.all((x[ok] >= x0) & (x[ok] <= x1) & (y[ok] >= y0) & (y[ok] <= y1)), \
                f"{line.get_label()!r} leaves {ax.get_title()!r}"
            checked += int(ok.sum())
    return checked


def assert_time_axes_in_seconds(fig) -> None:
    labels = [ax.get_xlabel() for ax in fig.axes]
    assert "step" not in labels
    omega = [ax for ax in fig.axes if ax.get_ylabel() == "ω (rad/s)"]
    assert all(ax.get_xlabel() == "time (s)" for ax in omega)


def assert_map_figure(fig, velocities: bool = True) -> None:
    assert _map_axes(fig)
    if velocities:
        assert any(ax.get_ylabel() == "ω (rad/s)" for ax in fig.axes)
    assert {"start", "goal"} <= _legend_labels(fig)
    assert assert_paths_inside(fig) > 0
    assert_time_axes_in_seconds(fig)


@pytest.fixture
def off_map_log(make_log):
    # From the origin heading +x at 1 m/s for 15 s: 15 m, 4 m past the classic map's edge.
    return make_log(np.tile([1.0, 0.0], (150, 1)), scenario="classic", planner="runaway")


def test_a_path_that_leaves_the_map_is_drawn_whole(off_map_log, make_log):
    scene = get_fixture("classic")
    assert off_map_log.states[:, 0].max() > scene.bounds[1] + 3   # really off the map
    short = make_log(np.tile([0.5, 0.1], (20, 1)), scenario="classic", planner="short",
                     outcome="goal")
    for fig in (run_figure(scene, off_map_log), episode_figure(scene, [off_map_log, short]),
                plotting.plot_scene(scene, [off_map_log])):
        assert_map_figure(fig, velocities=len(fig.axes) > 1)
    # Every map panel of the Figure 4/5 layout has the same limits, those of the widest path.
    fig = episode_figure(scene, [off_map_log, short])
    limits = {(ax.get_xlim(), ax.get_ylim()) for ax in _map_axes(fig)}
    assert len(limits) == 1


def test_per_planner_panels_keep_their_own_time_range_and_the_overlay_is_not_squashed(make_log):
    scene = get_fixture("classic")
    long = make_log(np.zeros((1500, 2)), scenario="classic", planner="stuck")      # 150 s
    quick = make_log(np.tile([0.5, 0.0], (40, 1)), scenario="classic", planner="quick",
                     outcome="goal")                                                # 4 s
    assert comparable_duration([long, quick]) == pytest.approx(4.0)
    assert comparable_duration([quick, quick]) is None
    fig = episode_figure(scene, [long, quick])
    v_axes = [ax for ax in fig.axes if ax.get_ylabel() == "v (m/s)"]
    overlay, own_long, own_quick = v_axes
    assert overlay.get_xlim()[1] == pytest.approx(4.2)
    assert own_quick.get_xlim()[1] < 10 and own_long.get_xlim()[1] > 100


def test_small_bars_carry_their_value():
    rows = [{"planner": "a", "scenario": "s", "omega_std": 1.0},
            {"planner": "b", "scenario": "s", "omega_std": 0.02}]
    fig = bar_chart_figure(rows, ("a", "b"), ("s",), (("omega_std", "omega_std", "σ"),), "t")
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert "0.02" in texts and "1" not in texts
    assert fig.legends and not fig.axes[0].get_legend()  # the legend is outside the panel


@pytest.fixture
def captured(monkeypatch):
    """Every figure the CLI saves."""
    figs = []
    original = plotting.save_figure

    def capture(fig, path, **kw):
        figs.append((path, fig))
        return original(fig, path, **kw)

    monkeypatch.setattr(plotting, "save_figure", capture)
    monkeypatch.setattr(figures_module, "save_figure", capture)
    return figs


def test_paper_figures_contain_every_path(tmp_path, captured, capsys):
    assert main(["paper", "--planners", "dwa,goal-seeking", "--no-progress", "--scenes",
                 "paper_scene_1,paper_scene_2", "--preset", "printed-values", "-K", "0",
                 "--out", str(tmp_path)]) == 0
    names = {p.name for p, _ in captured}
    assert {"figure4_paper_scene_1.png", "figure5_paper_scene_2.png"} <= names
    for path, fig in captured:
        if path.name.startswith(("figure4", "figure5")):
            assert_map_figure(fig)
        else:  # Figures 6 and 7: bars, every label in seconds or counts, never steps
            assert all("steps" not in ax.get_ylabel() for ax in fig.axes)


def test_run_figure_of_a_file_scene_contains_every_path(tmp_path, captured, capsys):
    scene = get_fixture("classic").replace(name="edge", start=(-0.9, 5.0, math.pi),
                                           start_velocity=(1.0, 0.0), obstacles=[])
    path = save_scenario(scene, tmp_path / "edge.toml")
    assert main(["run", "--planner", "goal-seeking", "--scenario", str(path), "--no-gif",
                 "--out", str(tmp_path)]) == 0
    (png, fig), = captured
    assert png.name == "edge_goal-seeking.png"
    assert_map_figure(fig)


def test_run_of_the_corridor_writes_a_gif_and_a_map_figure(tmp_path, captured, capsys):
    from PIL import Image

    assert main(["run", "--planner", "goal-seeking", "--scenario", "corridor_sudden_obstacle",
                 "--max-steps", "30", "--frames", "4", "--out", str(tmp_path)]) == 0
    (png, fig), = captured
    assert_map_figure(fig)
    with Image.open(tmp_path / "corridor_sudden_obstacle_goal-seeking.gif") as im:
        assert im.format == "GIF" and im.n_frames == 4
    assert (tmp_path / "corridor_sudden_obstacle_goal-seeking_steps.csv").exists()
    assert (tmp_path / "corridor_sudden_obstacle_goal-seeking_metrics.json").exists()
