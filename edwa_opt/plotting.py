"""Figures of scenes, trajectories and velocity profiles, and animated episodes (matplotlib).

Import it as a submodule (``from edwa_opt import plotting``): ``import edwa_opt`` alone never
imports matplotlib. Figures are built with :class:`matplotlib.figure.Figure` directly, not
through ``pyplot``, so nothing here needs a display or touches global figure state, and a
figure is freed as soon as it is no longer referenced. Every plotting function returns the
Figure; pass ``ax``/``axes`` to draw into an existing one.

Examples
--------
>>> from edwa_opt import get_fixture, make_planner, simulate
>>> from edwa_opt.plotting import plot_scene, plot_velocities
>>> scene = get_fixture("paper_scene_1")
>>> log = simulate(make_planner("goal-seeking"), scene.replace(max_steps=50))
>>> fig = plot_scene(scene, [log])          # the scene and the trajectory (Figure 4 (b)/(c))
>>> fig = plot_velocities(log)              # v and ω against time (Figure 4 (d)/(e))
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Sequence

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .scenario import Scenario
    from .simulator import EpisodeLog

__all__ = ["plot_scene", "plot_velocities", "animate_episode", "save_figure", "draw_start_goal",
           "fit_limits", "place_legend"]

STATIC_COLOR = "0.35"
MOVING_COLOR = "tab:purple"   # the paper draws its moving obstacles in purple
GOAL_COLOR = "tab:green"
START_COLOR = "black"
#: Longest stretch of a moving obstacle's path drawn when no log sets the duration, s.
DEFAULT_DURATION = 60.0


def _figure(nrows: int = 1, ncols: int = 1, figsize=(6.0, 6.0), **subplot_kw):
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False, **subplot_kw)


def _as_logs(logs) -> list:
    if logs is None:
        return []
    if hasattr(logs, "states"):  # a single EpisodeLog
        return [logs]
    return list(logs)


def draw_start_goal(ax: "Axes", start, goal, goal_tolerance: float, *,
                    span: float | None = None) -> None:
    """The start (a dot with its heading when ``start`` is a pose) and the goal (a star inside
    its tolerance circle), both labelled for the legend."""
    from matplotlib.patches import Circle

    start = np.asarray(start, dtype=float).reshape(-1)
    x, y = start[:2]
    ax.plot([x], [y], marker="o", color=START_COLOR, ms=6, ls="none", label="start", zorder=5)
    if start.size >= 3 and span:
        th = start[2]
        ax.annotate("", xy=(x + 0.06 * span * np.cos(th), y + 0.06 * span * np.sin(th)),
                    xytext=(x, y), arrowprops=dict(arrowstyle="->", color=START_COLOR, lw=1.2),
                    zorder=5)
    gx, gy = np.asarray(goal, dtype=float).reshape(2)
    ax.add_patch(Circle((gx, gy), goal_tolerance, fill=False, ls="--", lw=1.0, ec=GOAL_COLOR,
                        zorder=4))
    ax.plot([gx], [gy], marker="*", color=GOAL_COLOR, ms=14, ls="none",
            label="goal", zorder=5)


def fit_limits(ax: "Axes", box, *points, margin: float = 0.05) -> None:
    """Set equal-aspect limits that contain the map ``box`` (xmin, xmax, ymin, ymax) and every
    point of ``points`` (arrays of shape (..., 2)), with ``margin`` of the span around them,
    so that no path leaving the map is clipped."""
    xmin, xmax, ymin, ymax = (float(b) for b in box)
    for p in points:
        p = np.asarray(p, dtype=float).reshape(-1, 2)
        p = p[np.all(np.isfinite(p), axis=1)]
        if p.size:
            xmin, xmax = min(xmin, p[:, 0].min()), max(xmax, p[:, 0].max())
            ymin, ymax = min(ymin, p[:, 1].min()), max(ymax, p[:, 1].max())
    pad = margin * max(xmax - xmin, ymax - ymin, 1e-9)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    # Keep the limits: equal aspect changes the box, not the data limits.
    ax.set_aspect("equal", adjustable="box")


def place_legend(ax: "Axes", where: str = "right", **kwargs):
    """A legend outside the axes, so that it never covers the map: ``"right"`` of it or
    ``"below"`` it."""
    if where == "right":
        kw = dict(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    elif where == "below":
        kw = dict(loc="upper center", bbox_to_anchor=(0.5, -0.12), borderaxespad=0.0, ncols=2)
    else:
        raise ValueError(f"where must be 'right' or 'below', got {where!r}")
    return ax.legend(**{**kw, "fontsize": "small", "framealpha": 0.9, **kwargs})


def _draw_static_world(ax: "Axes", scenario: "Scenario", *paths) -> None:
    """Map bounds, start (with its heading) and goal with its tolerance circle; limits that
    contain the map and every one of ``paths``."""
    from matplotlib.patches import Rectangle

    xmin, xmax, ymin, ymax = scenario.bounds
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, lw=1.0,
                           ec="0.6", zorder=0))
    span = max(xmax - xmin, ymax - ymin)
    draw_start_goal(ax, scenario.start, scenario.goal, scenario.goal_tolerance, span=span)
    fit_limits(ax, scenario.bounds, np.asarray(scenario.start[:2]), np.asarray(scenario.goal),
               *paths)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_scene(scenario: "Scenario", logs: "EpisodeLog | Iterable[EpisodeLog]" = (),
               ax: "Axes | None" = None, *, duration: float | None = None, n_ghosts: int = 4,
               title: str | None = None, legend: bool | str = True,
               colors: Sequence | None = None) -> "Figure":
    """The scene and the robot's trajectories, like the paper's Figures 4 and 5 (a)-(c).

    Obstacles are drawn at t = 0: static ones in grey, moving ones in purple with their path
    over the episode (dashed) and faded discs where they are at a few later instants.

    Parameters
    ----------
    scenario : Scenario
    logs : EpisodeLog or iterable of EpisodeLog
        Trajectories to draw, one line each, labelled by planner name; a collision is marked
        with a red cross.
    ax : matplotlib Axes, optional
        Draw into it instead of a new figure.
    duration : float, optional
        Time span of the moving obstacles' paths, s: the longest log's, or
        min(max_steps·dt, :data:`DEFAULT_DURATION`) without logs.
    n_ghosts : int
        Faded discs per moving obstacle along its path (0 for none).
    title : str, optional
        Axes title; the scenario's name by default.
    legend : bool or {"right", "below"}
        A legend outside the map (True: to its right).
    colors : sequence of matplotlib colours, optional
        One per log (the property cycle by default), e.g. to keep a planner's colour across
        panels.

    The limits contain the map and every trajectory point, so a path that leaves the map is
    drawn whole.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.patches import Circle

    logs = _as_logs(logs)
    if ax is None:
        fig, axes = _figure(figsize=(7.6, 6.0))
        ax = axes[0, 0]
    fig = ax.figure
    _draw_static_world(ax, scenario, *(log.states[:, :2] for log in logs))
    obstacles = scenario.obstacles
    if duration is None:
        duration = (max(float(log.times[-1]) for log in logs) if logs
                    else min(scenario.max_steps * scenario.dt, DEFAULT_DURATION))
    if len(obstacles):
        moving = obstacles.moving_mask
        t = np.linspace(0.0, max(duration, 0.0), 241)
        paths = obstacles.positions(t)                                  # (T, n, 2)
        ghost_idx = np.linspace(0, t.size - 1, n_ghosts + 1).round().astype(int)[1:]
        for i, (obstacle, r) in enumerate(zip(obstacles, obstacles.radii)):
            color = MOVING_COLOR if moving[i] else STATIC_COLOR
            ax.add_patch(Circle(paths[0, i], r, color=color, alpha=0.85, lw=0, zorder=2))
            if not moving[i]:
                continue
            ax.plot(paths[:, i, 0], paths[:, i, 1], ls="--", lw=0.9, color=color, alpha=0.7,
                    zorder=1)
            for j, k in enumerate(ghost_idx):
                alpha = 0.25 * (1 - j / max(len(ghost_idx), 1)) + 0.05
                ax.add_patch(Circle(paths[k, i], r, color=color, alpha=alpha, lw=0, zorder=1))
        # Proxy artists so that the legend explains the obstacle colours.
        if np.any(~moving):
            ax.plot([], [], ls="none", marker="o", ms=9, color=STATIC_COLOR, label="static obstacle")
        if np.any(moving):
            ax.plot([], [], ls="none", marker="o", ms=9, color=MOVING_COLOR,
                    label="moving obstacle (path dashed)")
    for i, log in enumerate(logs):
        xy = log.states[:, :2]
        style = {} if colors is None else {"color": colors[i]}
        (line,) = ax.plot(xy[:, 0], xy[:, 1], lw=1.8, label=f"{log.planner} ({log.outcome})",
                          zorder=3, **style)
        if log.outcome == "collision":
            ax.plot(xy[-1, 0], xy[-1, 1], marker="x", color="red", ms=10, mew=2.5, zorder=6)
        elif log.outcome != "goal":
            ax.plot(xy[-1, 0], xy[-1, 1], marker="s", color=line.get_color(), ms=5, zorder=6)
    ax.set_title(scenario.name if title is None else title)
    if legend:
        place_legend(ax, "right" if legend is True else legend)
    return fig


def plot_velocities(log: "EpisodeLog", axes: "Sequence[Axes] | None" = None, *,
                    label: str | None = None, color=None) -> "Figure":
    """Linear and angular velocity against time, like the paper's Figures 4 and 5 (d)/(e).

    The applied commands are drawn as steps (each is held over one control period),
    starting from the initial velocity.

    Parameters
    ----------
    log : EpisodeLog
    axes : pair of matplotlib Axes, optional
        Axes for v and ω; a new figure with two stacked panels by default. Draw several logs
        into the same pair to compare planners. The horizontal axis is simulated time in
        seconds (steps × dt) in every figure.
    label : str, optional
        Legend label; the planner's name by default.
    color : matplotlib colour, optional
        The lines' colour (the property cycle by default).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if axes is None:
        fig, grid = _figure(2, 1, figsize=(7.0, 4.8), sharex=True)
        axes = grid[:, 0]
    ax_v, ax_w = axes
    fig = ax_v.figure
    # k = 0 holds the initial velocity; command k is applied over [t_k, t_{k+1}].
    horizontal = log.times  # seconds, in every figure
    vel = log.states[:, 3:5]
    label = log.planner if label is None else label
    if log.n_steps:
        # (t_0, initial), then command k held from t_k to t_{k+1}.
        h = np.concatenate((horizontal[:1], horizontal))
        c = np.vstack((vel[:1], log.commands, log.commands[-1:]))
        ax_v.step(h, c[:, 0], where="post", lw=1.3, label=label, color=color)
        ax_w.step(h, c[:, 1], where="post", lw=1.3, label=label, color=color)
    else:
        ax_v.plot(horizontal, vel[:, 0], marker="o", label=label, color=color)
        ax_w.plot(horizontal, vel[:, 1], marker="o", label=label, color=color)
    ax_v.set_ylabel("v (m/s)")
    ax_w.set_ylabel("ω (rad/s)")
    ax_w.axhline(0.0, color="0.7", lw=0.8, zorder=0)
    ax_w.set_xlabel("time (s)")
    for a in (ax_v, ax_w):
        a.grid(True, alpha=0.3)
    ax_v.legend(loc="best", fontsize="small")
    ax_v.set_title(f"{log.scenario}: velocities")
    return fig


def animate_episode(log: "EpisodeLog", scenario: "Scenario", path, *, fps: int = 10,
                    max_frames: int = 80, dpi: int = 80, show_predictions: bool = True,
                    robot_draw_radius: float = 0.15, background=None,
                    bounds=None) -> "Figure":
    """Write an animated GIF of an episode.

    At most ``max_frames`` evenly spaced instants are drawn (the first and last always). The
    static background is rendered once and each frame redraws only what moves (blitting), so
    a 400-step run renders in a second or two. Each frame shows the obstacles where they are,
    the trail driven so far, the robot with its heading and, when the log holds them
    (``simulate(..., record_predictions=True)``) and ``show_predictions``, the trajectory the
    planner predicted at that step. Frames are written with Pillow, as matplotlib's
    ``PillowWriter`` does, without its full redraw per frame.

    Parameters
    ----------
    log : EpisodeLog
    scenario : Scenario
        The scenario the log was recorded on (for bounds, start, goal and which obstacles move).
    path : str or Path
        Output file (``.gif``); parent folders are created.
    fps : int
        Frames per second of the GIF (> 0).
    max_frames : int
        Upper bound on the number of frames (≥ 2).
    dpi : int
        Resolution of the 6.8 × 5 inch frames.
    show_predictions : bool
    robot_draw_radius : float
        Radius the robot is drawn with when its own radius is smaller (a point robot), m.
    background : callable, optional
        ``background(ax)`` draws what does not move and the scenario does not hold (e.g. an
        occupancy map of a navigation experiment), once, under everything else.
    bounds : (xmin, xmax, ymin, ymax), optional
        The map box the view must contain; the scenario's bounds by default.

    Returns
    -------
    matplotlib.figure.Figure
        The figure in the state of the last frame.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.patches import Circle
    from PIL import Image

    if isinstance(max_frames, bool) or int(max_frames) != max_frames or max_frames < 2:
        raise ValueError(f"max_frames must be an integer >= 2, got {max_frames!r}")
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps!r}")
    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise ValueError(f"animate_episode writes a .gif file, got {path.name!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = _figure(figsize=(6.8, 5.0))
    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    ax = axes[0, 0]
    if background is not None:
        background(ax)
    if bounds is not None:
        scenario = scenario.replace(bounds=tuple(bounds))
    _draw_static_world(ax, scenario, log.states[:, :2])
    positions = log.obstacle_positions                                   # (n+1, m, 2)
    moving = scenario.obstacles.moving_mask if len(scenario.obstacles) else np.zeros(0, bool)
    if moving.size != log.obstacle_radii.size:
        raise ValueError(f"log has {log.obstacle_radii.size} obstacles but scenario "
                         f"{scenario.name!r} has {moving.size}: pass the log's scenario")
    animated = []

    def dynamic(artist):
        artist.set_animated(True)
        animated.append(artist)
        return artist

    discs = []
    for i, r in enumerate(log.obstacle_radii):
        disc = ax.add_patch(Circle(positions[0, i], r, lw=0, alpha=0.85,
                                   color=MOVING_COLOR if moving[i] else STATIC_COLOR))
        if moving[i]:
            discs.append((i, dynamic(disc)))
    xy = log.states[:, :2]
    (trail,) = ax.plot([], [], lw=1.8, color="tab:blue", label=log.planner)
    (prediction,) = ax.plot([], [], lw=1.0, ls="--", color="tab:orange", label="prediction")
    robot = ax.add_patch(Circle(xy[0], max(log.robot_radius, robot_draw_radius), fc="tab:blue",
                                ec="black", lw=0.8, zorder=6))
    (heading,) = ax.plot([], [], color="black", lw=1.2, zorder=7)
    clock = ax.text(0.98, 0.02, "", transform=ax.transAxes, ha="right", va="bottom",
                    fontsize="small", bbox=dict(fc="white", ec="none", alpha=0.8))
    for artist in (trail, prediction, robot, heading, clock):
        dynamic(artist)
    place_legend(ax, "right")
    ax.set_title(f"{log.scenario} · {log.planner} · {log.outcome}")
    canvas.draw()                     # everything but the animated artists
    background = canvas.copy_from_bbox(fig.bbox)
    n = log.n_steps
    frames = np.unique(np.linspace(0, n, min(n + 1, int(max_frames))).round().astype(int))
    predictions = log.predictions if show_predictions else ()
    images, palette = [], None
    for k in frames:
        canvas.restore_region(background)
        for i, disc in discs:
            disc.set_center(positions[k, i])
        trail.set_data(xy[: k + 1, 0], xy[: k + 1, 1])
        robot.set_center(xy[k])
        th, reach = log.states[k, 2], 2 * robot.get_radius()
        heading.set_data([xy[k, 0], xy[k, 0] + reach * np.cos(th)],
                         [xy[k, 1], xy[k, 1] + reach * np.sin(th)])
        if predictions:
            p = np.asarray(predictions[min(k, len(predictions) - 1)]).reshape(-1, 3)
            prediction.set_data(p[:, 0], p[:, 1])
        clock.set_text(f"t = {log.times[k]:.1f} s, step {k}")
        for artist in animated:
            ax.draw_artist(artist)
        canvas.blit(fig.bbox)
        rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy())
        # One palette for the whole GIF (every colour is on screen from the first frame):
        # quantising each frame adaptively would dominate the run time.
        palette = palette or rgb.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
        images.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
    images[0].save(path, save_all=True, append_images=images[1:], loop=0,
                   duration=max(1, int(round(1000 / fps))))
    return fig


def save_figure(fig: "Figure", path, *, dpi: int = 150) -> Path:
    """Save a figure (format from the suffix: .png, .pdf, .svg), creating parent folders.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path
