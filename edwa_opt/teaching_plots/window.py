"""The window in the (v, ω) plane, the sampled arcs in the map, and the window over steps (eq. 1-4)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Sequence

import numpy as np

from formulations.dynamics import rollout
from formulations.window import dynamic_window, velocity_box

from ..plotting import GOAL_COLOR, place_legend
from ._common import (_CHOSEN, CATEGORIES, CATEGORY_COLORS, _axes, _draw_obstacles, _draw_robot,
                      _reachable, _rectangle, _scatter_categories, sample_categories, search_of)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from formulations.search import SearchResult

    from ..protocol import Observation, PlanResult
    from ..robot import RobotLimits
    from ..simulator import EpisodeLog

__all__ = ['plot_velocity_window', 'plot_sampled_arcs', 'plot_window_over_steps']


def plot_velocity_window(observation: "Observation", result, robot: "RobotLimits", settings, *,
                         ax: "Axes | None" = None, zoom: bool = True,
                         title: str | None = None) -> "Figure":
    """V_c, V_d and V_m of one state in the (v, ω) plane, with the sampled commands.

    Draws the velocity box V_c (eq. 1, :func:`~formulations.window.velocity_box`), the
    reachable box V_d (eq. 2) around the current velocity, their intersection (the grid's
    extent, from the search), and every sample coloured by :func:`sample_categories`: in V_r,
    colliding within the horizon, or outside V_m (eq. 3, too fast to brake). The chosen command
    is a gold star, the current velocity a black cross.

    Parameters
    ----------
    observation : Observation
        The state the search was run for (its velocity is V_d's centre).
    result : SearchResult or PlanResult
        The window search of that state.
    robot : RobotLimits
    settings
        Anything with the control period ``dt`` (s): the planner's config or SearchSettings.
    ax : Axes, optional
    zoom : bool
        Frame the window (True) or the whole of V_c.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    res = search_of(result)
    fig, grid = _axes(ax)
    ax = grid.flat[0]
    v0, w0 = (float(c) for c in observation.velocity)
    vc = velocity_box(robot)
    vd = _reachable(v0, w0, robot, float(settings.dt))
    _rectangle(ax, vc, fill=False, ec="0.3", lw=1.5, ls="-", label="V_c: velocity limits (eq. 1)")
    _rectangle(ax, vd, fill=False, ec="tab:blue", lw=1.5, ls="--",
               label="V_d: reachable in one period (eq. 2)")
    _rectangle(ax, res.window, fc="tab:blue", alpha=0.08, ec="none",
               label="V_c ∩ V_d: the sampled window")
    cmds = np.asarray(res.commands)
    _scatter_categories(ax, cmds, sample_categories(res))
    ax.plot([v0], [w0], marker="x", color="black", ms=10, mew=2, ls="none",
            label="current (v, ω)", zorder=7)
    if res.feasible:
        ax.plot([res.command[0]], [res.command[1]], label="chosen command", **_CHOSEN)
    else:
        ax.plot([res.command[0]], [res.command[1]], marker="s", color="black", ls="none",
                label="braking command (nothing admissible)", zorder=8)
    if zoom:  # V_d with a margin: V_c's edges show where they cut it
        pad_v, pad_w = 0.25 * (vd[1] - vd[0]), 0.25 * (vd[3] - vd[2])
        ax.set_xlim(vd[0] - pad_v, vd[1] + pad_v)
        ax.set_ylim(vd[2] - pad_w, vd[3] + pad_w)
    else:
        ax.set_xlim(vc[0] - 0.1 * (vc[1] - vc[0]), vc[1] + 0.1 * (vc[1] - vc[0]))
        ax.set_ylim(1.1 * vc[2], 1.1 * vc[3])
    ax.set_xlabel("v (m/s)")
    ax.set_ylabel("ω (rad/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="x-small", framealpha=0.9)
    ax.set_title(title if title is not None else
                 f"the window at (v, ω) = ({v0:.2f}, {w0:.2f}): "
                 f"{int(np.count_nonzero(res.admissible))} of {res.n_samples} in V_r")
    return fig


def plot_sampled_arcs(observation: "Observation", result, settings, *, ax: "Axes | None" = None,
                      reach: float | None = None, title: str | None = None) -> "Figure":
    """Every sample's predicted trajectory in the map, coloured like :func:`plot_velocity_window`.

    Each sample (v, ω) held for the horizon is rolled out with the search's own dynamics
    (:func:`formulations.dynamics.rollout`); the chosen one is drawn thick and black.

    Parameters
    ----------
    observation : Observation
    result : SearchResult or PlanResult
    settings
        The search's :class:`~formulations.search.SearchSettings`, or the planner's config
        (its ``search`` section is used).
    ax : Axes, optional
    reach : float, optional
        Half-width of the view around the robot, m (by default 1.25 times the farthest
        point of any arc, plus 0.3 m).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.collections import LineCollection

    res = search_of(result)
    fig, grid = _axes(ax)
    ax = grid.flat[0]
    cmds = np.asarray(res.commands)
    settings = getattr(settings, "search", settings)
    paths = rollout(observation.pose, cmds, float(settings.dt), int(settings.horizon_steps),
                    settings.integrator)                                      # (S, T+1, 3)
    cats = sample_categories(res)
    _draw_obstacles(ax, observation)
    for i, name in enumerate(CATEGORIES):
        sel = cats == i
        ax.add_collection(LineCollection(paths[sel, :, :2], colors=CATEGORY_COLORS[name],
                                         lw=0.9, alpha=0.8, zorder=4,
                                         label=f"{name} ({int(np.count_nonzero(sel))})"))
    if res.feasible:
        ax.plot(paths[res.chosen, :, 0], paths[res.chosen, :, 1], color="black", lw=2.5,
                zorder=6, label="chosen")
    x, y = (float(c) for c in observation.pose[:2])
    if reach is None:
        longest = float(np.max(np.hypot(paths[:, :, 0] - x, paths[:, :, 1] - y)))
        reach = 1.25 * longest + 0.3
    _draw_robot(ax, observation, goal=False, reach=reach)
    gx, gy = (float(c) for c in observation.goal)
    if abs(gx - x) <= reach and abs(gy - y) <= reach:
        ax.plot([gx], [gy], marker="*", color=GOAL_COLOR, ms=14, ls="none", label="goal")
    else:  # the goal is off the view: point at it
        b = math.atan2(gy - y, gx - x)
        ax.annotate("goal", xy=(x + 0.95 * reach * math.cos(b), y + 0.95 * reach * math.sin(b)),
                    xytext=(x + 0.75 * reach * math.cos(b), y + 0.75 * reach * math.sin(b)),
                    color=GOAL_COLOR, fontsize="small", ha="center", va="center", zorder=10,
                    arrowprops=dict(arrowstyle="->", color=GOAL_COLOR, lw=1.5))
    ax.set_xlim(x - reach, x + reach)
    ax.set_ylim(y - reach, y + reach)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    place_legend(ax, "right", fontsize="x-small")  # outside: never over the arcs
    ax.set_title(title if title is not None else
                 f"{res.n_samples} sampled arcs over T = "
                 f"{int(settings.horizon_steps) * float(settings.dt):.1f} s")
    return fig


def plot_window_over_steps(log: "EpisodeLog", robot: "RobotLimits", steps: Sequence[int], *,
                           results: Sequence | None = None, title: str | None = None
                           ) -> "Figure":
    """How the window V_c ∩ V_d moves from step to step, in the (v, ω) plane.

    The top panel overlays, for each step k of ``steps``, the window around the velocity at
    t_k (``log.states[k]``, :func:`~formulations.window.dynamic_window`), in a colour running
    from early to late, with an arrow from the current velocity (×) to the command applied at
    that step (●, ``log.commands[k]``); the applied commands of the whole episode are the thin
    grey line. Each window is centred on the previous command, clipped by V_c: the window
    "follows" the robot's own velocity. With ``results`` a row of small panels below shows
    each step's samples coloured by category (:func:`sample_categories`).

    Parameters
    ----------
    log : EpisodeLog
    robot : RobotLimits
    steps : sequence of int
        Steps to draw (0 ≤ k < ``log.n_steps``).
    results : sequence of SearchResult or PlanResult, optional
        The search of each of ``steps`` (e.g. the planner re-run on
        :func:`edwa_opt.observe` of the logged states).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    steps = [int(k) for k in steps]
    if not steps or any(k < 0 or k >= log.n_steps for k in steps):
        raise ValueError(f"steps must be a non-empty list in [0, {log.n_steps}), got {steps}")
    if results is not None and len(results) != len(steps):
        raise ValueError(f"give one result per step: {len(results)} results, {len(steps)} steps")
    n = len(steps)
    fig = Figure(figsize=(max(8.0, 2.2 * n), 7.5 if results is not None else 4.8),
                 layout="constrained")
    if results is not None:
        gs = fig.add_gridspec(2, n, height_ratios=(2.2, 1.0))
        ax = fig.add_subplot(gs[0, :])
        small = [fig.add_subplot(gs[1, j]) for j in range(n)]
    else:
        ax, small = fig.add_subplot(1, 1, 1), []
    cmap = colormaps["viridis"]
    vc = velocity_box(robot)
    _rectangle(ax, vc, fill=False, ec="0.3", lw=1.2, label="V_c (eq. 1)")
    last = max(steps) + 1
    ax.plot(log.commands[:last, 0], log.commands[:last, 1], color="0.6", lw=0.8, zorder=1,
            label=f"applied commands, steps 0-{last - 1}")
    boxes = []
    for j, k in enumerate(steps):
        color = cmap(j / max(n - 1, 1))
        v, w = float(log.states[k, 3]), float(log.states[k, 4])
        window = dynamic_window(v, w, robot, log.dt)
        boxes.append(window)
        _rectangle(ax, window, fill=True, fc=color, alpha=0.15, ec=color, lw=1.5, zorder=2,
                   label=f"step {k} (t = {log.times[k]:.1f} s)")
        ax.plot([v], [w], marker="x", color=color, ms=8, mew=2, ls="none", zorder=6)
        ax.annotate("", xy=tuple(log.commands[k]), xytext=(v, w),
                    arrowprops=dict(arrowstyle="->", color=color, lw=1.2), zorder=6)
        ax.plot(*log.commands[k], marker="o", color=color, mec="black", ms=7, ls="none",
                zorder=7)
        if results is not None:
            a = small[j]
            res = search_of(results[j])
            _rectangle(a, res.window, fc=color, alpha=0.15, ec=color, lw=1.0)
            _scatter_categories(a, np.asarray(res.commands), sample_categories(res), size=6,
                                legend=False)
            a.plot([v], [w], marker="x", color="black", ms=6, mew=1.5, ls="none", zorder=7)
            if res.feasible:
                a.plot([res.command[0]], [res.command[1]], **{**_CHOSEN, "ms": 10})
            a.set_title(f"step {k}", fontsize="small")
            a.set_xlabel("v (m/s)", fontsize="small")
            a.tick_params(labelsize="x-small")
            if j == 0:
                a.set_ylabel("ω (rad/s)", fontsize="small")
    boxes = np.array(boxes)
    pad_v = 0.1 * max(boxes[:, 1].max() - boxes[:, 0].min(), 1e-3)
    pad_w = 0.1 * max(boxes[:, 3].max() - boxes[:, 2].min(), 1e-3)
    ax.set_xlim(boxes[:, 0].min() - pad_v, boxes[:, 1].max() + pad_v)
    ax.set_ylim(boxes[:, 2].min() - pad_w, boxes[:, 3].max() + pad_w)
    ax.set_xlabel("v (m/s)")
    ax.set_ylabel("ω (rad/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize="x-small")
    ax.set_title("the window follows the velocity (× current, ● applied)", fontsize="medium")
    if small:
        for name in CATEGORIES:
            small[-1].scatter([], [], s=8, color=CATEGORY_COLORS[name], label=name)
        small[-1].legend(fontsize="xx-small", loc="best")
    fig.suptitle(title if title is not None else f"{log.planner} on {log.scenario}")
    return fig
