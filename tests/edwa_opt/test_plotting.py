"""Plots and animations are written without a display and hold what they should."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from edwa_opt import get_fixture, make_planner, plotting, simulate

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def scene():
    return get_fixture("paper_scene_1")


@pytest.fixture(scope="module")
def logs(scene):
    short = scene.replace(max_steps=40)
    return [simulate(make_planner("goal-seeking"), short, record_predictions=True),
            simulate(make_planner("goal-seeking", k_omega=0.5), short)]


def test_import_edwa_opt_does_not_import_matplotlib():
    code = "import sys, edwa_opt; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_plot_scene_writes_a_png(tmp_path, scene, logs):
    fig = plotting.plot_scene(scene, logs)
    path = plotting.save_figure(fig, tmp_path / "figs" / "scene.png")
    assert path == tmp_path / "figs" / "scene.png"
    data = path.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 10_000
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(label.startswith("goal-seeking") for label in labels)
    assert {"start", "goal", "static obstacle", "moving obstacle (path dashed)"} <= set(labels)
    dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert len(dashed) == int(scene.obstacles.moving_mask.sum())   # one path per mover
    # The trajectories are drawn as given.
    drawn = [line for line in ax.get_lines() if line.get_label().startswith("goal-seeking")]
    np.testing.assert_array_equal(drawn[0].get_xydata(), logs[0].states[:, :2])


def test_plot_scene_into_given_axes_and_a_single_log(tmp_path, scene, logs):
    from matplotlib.figure import Figure

    fig = Figure()
    axes = fig.subplots(1, 2)
    out = plotting.plot_scene(scene, logs[0], ax=axes[1], title="right", legend=False)
    assert out is fig and axes[1].get_title() == "right" and axes[1].get_legend() is None
    assert plotting.save_figure(fig, tmp_path / "two.png").stat().st_size > 0


def test_plot_scene_without_logs_or_obstacles(tmp_path, scene):
    fig = plotting.plot_scene(scene.replace(obstacles=[]))
    assert fig.axes[0].get_title() == scene.name
    assert plotting.save_figure(fig, tmp_path / "empty.png").read_bytes().startswith(PNG_MAGIC)


def test_plot_velocities_holds_the_applied_commands(tmp_path, logs):
    log = logs[0]
    fig = plotting.plot_velocities(log)
    ax_v, ax_w = fig.axes
    (v_line,) = ax_v.get_lines()
    w_line = ax_w.get_lines()[0]
    # (t_0, initial velocity), then each command from t_k on, the last held to t_n.
    np.testing.assert_array_equal(v_line.get_xdata()[:2], [0.0, 0.0])
    np.testing.assert_array_equal(v_line.get_ydata()[1:-1], log.commands[:, 0])
    np.testing.assert_array_equal(w_line.get_ydata()[1:-1], log.commands[:, 1])
    assert ax_v.get_ylabel() == "v (m/s)" and ax_w.get_ylabel() == "ω (rad/s)"
    path = plotting.save_figure(fig, tmp_path / "velocities.png")
    assert path.read_bytes().startswith(PNG_MAGIC)


def test_plot_velocities_compares_logs_on_shared_axes_in_seconds(logs):
    fig = plotting.plot_velocities(logs[0])
    out = plotting.plot_velocities(logs[1], axes=fig.axes, label="slow turn")
    assert out is fig and len(fig.axes[0].get_lines()) == 2
    assert fig.axes[1].get_xlabel() == "time (s)"
    assert fig.axes[0].get_lines()[1].get_label() == "slow turn"
    # The step line ends at the last instant of its log, in seconds (steps · dt).
    for line, log in zip(fig.axes[0].get_lines(), logs):
        assert line.get_xdata()[-1] == pytest.approx(log.times[-1])


def test_plot_velocities_of_an_episode_without_steps(make_scenario, scripted_planner):
    log = simulate(scripted_planner([(0.5, 0.0)], raise_at=0), make_scenario())
    fig = plotting.plot_velocities(log)
    assert len(fig.axes) == 2


def test_animate_episode_writes_a_gif(tmp_path, scene, logs):
    from PIL import Image

    path = tmp_path / "anim" / "episode.gif"
    fig = plotting.animate_episode(logs[0], scene, path, fps=8, max_frames=12)
    assert fig is not None and path.stat().st_size > 1000
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 12
    # Every step becomes a frame when there are fewer steps than max_frames.
    short = tmp_path / "short.gif"
    plotting.animate_episode(logs[1], scene, short, max_frames=500, show_predictions=False)
    with Image.open(short) as im:
        assert im.n_frames == logs[1].n_steps + 1


def test_animate_episode_rejects_bad_arguments(tmp_path, scene, logs):
    with pytest.raises(ValueError, match="max_frames must be an integer >= 2"):
        plotting.animate_episode(logs[0], scene, tmp_path / "a.gif", max_frames=1)
    with pytest.raises(ValueError, match="fps must be > 0"):
        plotting.animate_episode(logs[0], scene, tmp_path / "a.gif", fps=0)
    with pytest.raises(ValueError, match="writes a .gif file"):
        plotting.animate_episode(logs[0], scene, tmp_path / "a.mp4")
    with pytest.raises(ValueError, match="pass the log's scenario"):
        plotting.animate_episode(logs[0], get_fixture("classic"), tmp_path / "a.gif")
