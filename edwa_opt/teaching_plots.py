"""Teaching figures: the dynamic window, the cost terms over it, and the NMPC's certificates.

The figures of the teaching notebooks (``notebooks/``), kept in the library so that no notebook
cell holds plotting or mathematics. Every function *draws* data that the library computed —
a window search (:class:`formulations.search.SearchResult`, or the :class:`PlanResult` of a
``dwa``/``edwa`` planner, whose ``info["search"]`` holds it), an episode log of
:func:`edwa_opt.simulate`, or numbers measured by the caller — and calls library functions
(:func:`formulations.window.dynamic_window`, :func:`formulations.dynamics.rollout`,
:func:`formulations.costs.normalise`, ...) where a drawing needs a derived quantity, so that
the mathematics stays written once.

Like :mod:`edwa_opt.plotting` (whose helpers it reuses), matplotlib is imported only when a
function is called, figures are :class:`matplotlib.figure.Figure` objects built without
pyplot, and every function returns the Figure; pass ``ax``/``axes`` to draw into existing ones.

Samples are coloured by why they are (not) in V_r = V_c ∩ V_d ∩ V_m (eq. 1-4), the same way in
every figure: :data:`CATEGORY_COLORS`.

Examples
--------
>>> import math
>>> from edwa_opt import get_fixture, make_planner, observe
>>> from edwa_opt import teaching_plots as tp
>>> scene = get_fixture("paper_scene_1")
>>> planner = make_planner("dwa")
>>> obs = observe(scene, [3.0, 3.2, math.pi / 4, 0.7, 0.3], 0.0)
>>> result = planner.plan(obs)
>>> fig = tp.plot_velocity_window(obs, result, planner.robot, planner.config)
>>> fig = tp.plot_sampled_arcs(obs, result, planner.config)
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from formulations.costs import distance_weighted_heading, normalise
from formulations.dynamics import rollout
from formulations.window import dynamic_window, velocity_box

from .plotting import GOAL_COLOR, MOVING_COLOR, STATIC_COLOR, _figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from formulations.search import SearchResult

    from .protocol import Observation, PlanResult
    from .robot import RobotLimits
    from .simulator import EpisodeLog

__all__ = [
    "CATEGORIES", "CATEGORY_COLORS", "TERM_LABELS", "search_of", "sample_categories",
    "plot_velocity_window", "plot_sampled_arcs", "plot_window_over_steps",
    "plot_cost_terms_over_window", "plot_normalisation_effect", "plot_dist_weight",
    "plot_choices", "plot_grid_convergence", "plot_certificate", "plot_solver_comparison",
    "plot_paired",
]

#: Sample categories, in drawing order: in V_r; its trajectory meets an obstacle within the
#: horizon; it does not, but the robot could not brake before the first contact (fails V_m).
CATEGORIES = ("admissible", "colliding", "too fast to brake")
CATEGORY_COLORS = {"admissible": "tab:green", "colliding": "tab:red",
                   "too fast to brake": "tab:orange"}
#: Axis and panel labels of the cost terms (keys of ``SearchResult.terms``), with their
#: equations in the paper.
TERM_LABELS = {
    "heading": "heading (eq. 7)", "dist": "clearance dist (eq. 6)", "vel": "velocity vel (eq. 8)",
    "Dist": "Dist (eq. 11)", "Dh": "Dh (eq. 10)", "aim": "aim term (heading or Dh)",
    "progress": "progress 1 − Dist", "G": "G (eq. 5 / 9)",
}
_CHOSEN = dict(marker="*", ms=16, mfc="gold", mec="black", mew=1.0, ls="none", zorder=8)


def search_of(result) -> "SearchResult":
    """The :class:`~formulations.search.SearchResult` behind ``result``.

    Parameters
    ----------
    result : SearchResult or PlanResult
        A window search, or the PlanResult of a ``dwa``/``edwa`` planner.

    Raises
    ------
    TypeError
        For a PlanResult that holds no window search (e.g. an NMPC's).
    """
    if hasattr(result, "commands") and hasattr(result, "collision"):
        return result
    info = getattr(result, "info", None) or {}
    if "search" in info:
        return info["search"]
    raise TypeError("expected a window search: a formulations.search.SearchResult or the "
                    f"PlanResult of a 'dwa'/'edwa' planner, got {type(result).__name__}")


def sample_categories(result) -> np.ndarray:
    """Index into :data:`CATEGORIES` of every sample of a window search.

    A sample that collides within the horizon is *colliding* whether or not it also fails V_m;
    one that fails only V_m (eq. 3) is *too fast to brake*.
    """
    res = search_of(result)
    collision = np.asarray(res.collision, bool)
    braking = np.asarray(res.braking, bool)
    return np.where(collision, 1, np.where(braking, 2, 0))


def _axes(ax, nrows=1, ncols=1, figsize=(6.0, 5.0)):
    if ax is None:
        fig, grid = _figure(nrows, ncols, figsize=figsize)
        return fig, grid
    axes = np.atleast_1d(np.asarray(ax, dtype=object))
    return axes.flat[0].figure, axes.reshape(nrows, ncols) if axes.size == nrows * ncols else axes


def _rectangle(ax, box, **kw):
    from matplotlib.patches import Rectangle

    v_lo, v_hi, w_lo, w_hi = box
    return ax.add_patch(Rectangle((v_lo, w_lo), v_hi - v_lo, w_hi - w_lo, **kw))


def _reachable(v, omega, robot, dt):
    """V_d alone (eq. 2): :func:`dynamic_window` with the velocity box V_c lifted."""
    unbounded = SimpleNamespace(v_min=-math.inf, v_max=math.inf, omega_max=math.inf,
                                linear_accel=robot.linear_accel,
                                angular_accel=robot.angular_accel)
    return dynamic_window(v, omega, unbounded, dt)


def _scatter_categories(ax, commands, cats, *, size=22, legend=True):
    for i, name in enumerate(CATEGORIES):
        sel = cats == i
        if np.any(sel) or legend:
            ax.scatter(commands[sel, 0], commands[sel, 1], s=size, color=CATEGORY_COLORS[name],
                       edgecolors="none", zorder=5,
                       label=f"{name} ({int(np.count_nonzero(sel))})" if legend else None)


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


def _draw_obstacles(ax, observation, *, label=True):
    from matplotlib.patches import Circle

    centers = np.asarray(observation.obstacle_centers)
    radii = np.asarray(observation.obstacle_radii)
    moving = np.any(np.asarray(observation.obstacle_velocities) != 0.0, axis=1)
    for c, r, m in zip(centers, radii, moving):
        ax.add_patch(Circle(c, r, color=MOVING_COLOR if m else STATIC_COLOR, alpha=0.8, lw=0,
                            zorder=2))
    if label:
        if np.any(~moving):
            ax.plot([], [], ls="none", marker="o", ms=9, color=STATIC_COLOR, label="obstacle")
        if np.any(moving):
            ax.plot([], [], ls="none", marker="o", ms=9, color=MOVING_COLOR,
                    label="moving obstacle (snapshot)")


def _draw_robot(ax, observation, *, goal=True, reach=None):
    x, y, th = (float(c) for c in observation.pose)
    ax.plot([x], [y], marker="o", color="black", ms=6, ls="none", zorder=9, label="robot")
    arrow = 0.3 if reach is None else 0.15 * reach
    ax.annotate("", xy=(x + arrow * math.cos(th), y + arrow * math.sin(th)), xytext=(x, y),
                arrowprops=dict(arrowstyle="->", lw=1.5, color="black"), zorder=9)
    if goal:
        gx, gy = (float(c) for c in observation.goal)
        ax.plot([gx], [gy], marker="*", color=GOAL_COLOR, ms=14, ls="none", label="goal",
                zorder=9)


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
        Anything with ``dt`` (s), ``horizon_steps`` and ``dynamics`` (the planner's config).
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
    paths = rollout(observation.pose, cmds, float(settings.dt), int(settings.horizon_steps),
                    getattr(settings, "dynamics", "exact"))                  # (S, T+1, 3)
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
    ax.legend(loc="upper left", fontsize="x-small", framealpha=0.9)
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


def _grid_shape(commands):
    """(vs, ws, index) when ``commands`` is a full tensor grid, else None."""
    vs = np.unique(commands[:, 0])
    ws = np.unique(commands[:, 1])
    if vs.size * ws.size != commands.shape[0]:
        return None
    iv = np.searchsorted(vs, commands[:, 0])
    iw = np.searchsorted(ws, commands[:, 1])
    table = np.full((vs.size, ws.size), -1)
    table[iv, iw] = np.arange(commands.shape[0])
    if np.any(table < 0):
        return None
    return vs, ws, table


def _edges(values):
    if values.size == 1:
        return np.array([values[0] - 0.5, values[0] + 0.5]) if values[0] == 0 else \
            np.array([values[0] * 0.95, values[0] * 1.05])
    mid = 0.5 * (values[1:] + values[:-1])
    return np.concatenate(([2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]))


def _hatch_cells(ax, v_edges, w_edges, out):
    """Hatch the grid cells where ``out[i_v, i_ω]`` (the samples outside V_r)."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    iv, iw = np.nonzero(out)
    boxes = [Rectangle((v_edges[i], w_edges[j]), v_edges[i + 1] - v_edges[i],
                       w_edges[j + 1] - w_edges[j]) for i, j in zip(iv, iw)]
    if boxes:
        ax.add_collection(PatchCollection(boxes, facecolor=(1, 1, 1, 0.55), edgecolor="0.25",
                                          hatch="///", lw=0.0, zorder=3))


def _term_values(res, key: str, normalised: bool) -> np.ndarray:
    if key == "G":
        return np.asarray(res.scores, dtype=float)
    source = res.normalised if normalised else res.terms
    if key not in source:
        raise KeyError(f"no {'normalised ' if normalised else ''}term {key!r}; available: "
                       f"{sorted(source)} and 'G'")
    return np.asarray(source[key], dtype=float)


def plot_cost_terms_over_window(result, terms: Sequence[str] = ("heading", "dist", "vel", "Dist",
                                                                 "Dh", "G"), *,
                                normalised: bool = False, axes=None, ncols: int = 3,
                                title: str | None = None) -> "Figure":
    """Each cost term as a heat map over the sampled window (v along x, ω along y).

    Values are the search's own: raw terms (``result.terms``: heading eq. 7, dist eq. 6, vel
    eq. 8, Dist eq. 11, Dh eq. 10, ...) or, with ``normalised=True``, the terms after eq. 12-14
    (``result.normalised``: aim, dist, vel, progress); ``"G"`` is the score of eq. 5/9. Samples
    outside V_r are hatched out (their raw terms are drawn, but they take no part in the
    normalisation or the choice); the chosen sample is a gold star.

    Parameters
    ----------
    result : SearchResult or PlanResult
        A search over a tensor grid (the planners' own); other sample sets are drawn as dots.
    terms : sequence of str
        Keys of ``result.terms`` (or ``result.normalised``), and ``"G"``.
    normalised : bool
    axes : array of Axes, optional
        One per term.
    ncols : int
        Columns of the new figure.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    res = search_of(result)
    terms = list(terms)
    cmds = np.asarray(res.commands)
    shape = _grid_shape(cmds)
    admissible = np.asarray(res.admissible, bool)
    if axes is None:
        ncols = min(ncols, len(terms))
        nrows = int(math.ceil(len(terms) / ncols))
        fig, grid = _figure(nrows, ncols, figsize=(3.6 * ncols, 3.1 * nrows))
        flat = list(grid.flat)
        for extra in flat[len(terms):]:
            extra.set_visible(False)
    else:
        flat = list(np.atleast_1d(np.asarray(axes, dtype=object)).flat)
        if len(flat) < len(terms):
            raise ValueError(f"need {len(terms)} axes, got {len(flat)}")
        fig = flat[0].figure
    for ax, key in zip(flat, terms):
        values = _term_values(res, key, normalised)
        if shape is not None:
            vs, ws, table = shape
            z = np.ma.masked_invalid(values[table].T)        # rows: ω, columns: v
            mesh = ax.pcolormesh(_edges(vs), _edges(ws), z, cmap="viridis", shading="flat")
            _hatch_cells(ax, _edges(vs), _edges(ws), ~admissible[table])
        else:
            mesh = ax.scatter(cmds[:, 0], cmds[:, 1], c=values, cmap="viridis", s=25)
            ax.scatter(cmds[~admissible, 0], cmds[~admissible, 1], marker="x", color="0.3", s=20)
        fig.colorbar(mesh, ax=ax, shrink=0.85)
        if res.feasible:
            ax.plot([res.command[0]], [res.command[1]], **{**_CHOSEN, "ms": 12})
        label = TERM_LABELS.get(key, key)
        ax.set_title(("normalised " if normalised and key != "G" else "") + label,
                     fontsize="medium")
        ax.set_xlabel("v (m/s)")
        ax.set_ylabel("ω (rad/s)")
    fig.suptitle(title if title is not None else
                 "cost terms over the window (hatched: outside V_r; ★ chosen)")
    return fig


def _spread(values, mask) -> float:
    x = np.asarray(values, dtype=float)[mask]
    return float(x.max() - x.min()) if x.size else math.nan


def plot_normalisation_effect(result, weights, *, axes=None, title: str | None = None) -> "Figure":
    """What eq. 12-14's sum normalisation does to the terms of one search.

    Left: each scored term's raw value against its normalised value over the admissible
    samples. Dividing by the sum is a rescaling by one factor per term, so the points of a term
    lie on a line through the origin: the *order* of the samples within a term is kept, and a
    factor common to all samples cancels. Right: the weighted spread (max − min over V_r) of
    each term, which is how far the term can move G from one sample to another, raw and after
    normalisation: normalisation replaces each term's scale by its relative variation across
    the samples, so a term that hardly varies (e.g. a Dist that is nearly the same for every
    sample) stops mattering.

    Parameters
    ----------
    result : SearchResult or PlanResult
    weights : ObjectiveWeights
        The objective of the search (α, β, γ, progress).
    axes : pair of Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    res = search_of(result)
    mask = np.asarray(res.admissible, bool)
    if axes is None:
        fig, grid = _figure(1, 2, figsize=(10.0, 4.2))
        ax_l, ax_r = grid.flat
    else:
        ax_l, ax_r = axes
        fig = ax_l.figure
    aim = "Dh" if weights.heading_term == "dh" else "heading"
    parts = [("aim", aim, weights.alpha), ("dist", "dist", weights.beta),
             ("vel", "vel", weights.gamma)]
    if weights.progress > 0:
        parts.append(("progress", "progress", weights.progress))
    raw_spread, norm_spread, labels = [], [], []
    for key, name, w in parts:
        raw = np.asarray(res.terms[key], dtype=float)
        norm = np.asarray(res.normalised[key], dtype=float)
        ax_l.scatter(raw[mask], norm[mask], s=10, label=TERM_LABELS.get(name, name))
        raw_spread.append(w * _spread(raw, mask))
        norm_spread.append(w * _spread(norm, mask))
        labels.append(name)
    ax_l.set_xlabel("raw term over V_r")
    ax_l.set_ylabel("normalised term (eq. 12-14)")
    ax_l.set_xlim(left=0.0)
    ax_l.set_ylim(bottom=0.0)
    ax_l.grid(True, alpha=0.3)
    ax_l.legend(fontsize="x-small")
    ax_l.set_title("one factor per term: lines through 0", fontsize="medium")
    x = np.arange(len(labels))
    raw_spread, norm_spread = np.array(raw_spread), np.array(norm_spread)
    # Shares of the total swing, so that raw and normalised sit on one scale.
    ax_r.bar(x - 0.2, raw_spread / np.nansum(raw_spread), 0.4, label="raw terms (normalisation 'none')")
    ax_r.bar(x + 0.2, norm_spread / np.nansum(norm_spread), 0.4,
             label="sum-normalised (eq. 12-14)")
    ax_r.set_xticks(x, labels)
    ax_r.set_ylabel("share of the weighted spread of G")
    ax_r.legend(fontsize="x-small")
    ax_r.grid(True, axis="y", alpha=0.3)
    ax_r.set_title("which term can move the choice", fontsize="medium")
    fig.suptitle(title if title is not None else
                 f"sum normalisation over {int(np.count_nonzero(mask))} admissible samples")
    return fig


def plot_dist_weight(result, *, v: float | None = None, axes=None,
                     title: str | None = None) -> "Figure":
    """The per-sample Dist weight of eq. 10-11 and what it does to the heading term.

    Along the row of samples with linear velocity ``v`` (the chosen sample's by default),
    left: Dist (eq. 11) of every sample, the weight EDWA puts on its heading; right: the heading
    term (eq. 7) and Dh (eq. 10) in both readings (:func:`formulations.costs.distance_weighted_heading`,
    ``"paper"``: Dist·heading, ``"error"``: 1 − Dist·(1 − heading)), each normalised over V_r
    by :func:`formulations.costs.normalise` as the search does, against ω. Far from the goal,
    Dist is nearly the same for every sample and the three curves peak together; near it, Dist
    varies a lot from sample to sample relative to its size, and the readings part ways.

    Parameters
    ----------
    result : SearchResult or PlanResult
        Any window search (the heading and Dist terms do not depend on the heading term used).
    v : float, optional
        The row of samples to draw, m/s (the nearest grid value is taken).
    axes : pair of Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    res = search_of(result)
    cmds = np.asarray(res.commands)
    mask = np.asarray(res.admissible, bool)
    if v is None:
        v = float(res.command[0]) if res.feasible else float(cmds[np.argmax(cmds[:, 0]), 0])
    row_v = cmds[np.argmin(np.abs(cmds[:, 0] - v)), 0]
    row = np.flatnonzero(cmds[:, 0] == row_v)
    row = row[np.argsort(cmds[row, 1])]
    heading = np.asarray(res.terms["heading"], dtype=float)
    dist_ratio = np.asarray(res.terms["Dist"], dtype=float)
    curves = {
        "heading (eq. 7)": heading,
        "Dh 'paper' = Dist·heading": distance_weighted_heading(heading, dist_ratio, "paper"),
        "Dh 'error' = 1 − Dist·(1 − heading)": distance_weighted_heading(heading, dist_ratio,
                                                                         "error"),
    }
    if axes is None:
        fig, grid = _figure(1, 2, figsize=(10.0, 3.8))
        ax_l, ax_r = grid.flat
    else:
        ax_l, ax_r = axes
        fig = ax_l.figure
    w = cmds[row, 1]
    ok = mask[row]
    ax_l.plot(w, dist_ratio[row], color="tab:purple", marker="o", ms=3)
    ax_l.plot(w[~ok], dist_ratio[row][~ok], ls="none", marker="x", color="tab:red",
              label="outside V_r")
    ax_l.set_xlabel("ω (rad/s)")
    ax_l.set_ylabel("Dist (eq. 11)")
    ax_l.grid(True, alpha=0.3)
    spread = dist_ratio[mask]
    if spread.size:
        ax_l.set_title(f"Dist over V_r: {spread.min():.3f}–{spread.max():.3f} "
                       f"(relative spread {(spread.max() - spread.min()) / spread.mean():.1%})",
                       fontsize="medium")
    if np.any(~ok):
        ax_l.legend(fontsize="x-small")
    for (label, values), style in zip(curves.items(), ("-", "--", ":")):
        norm = normalise(values, "sum", mask)
        line, = ax_r.plot(w[ok], norm[row][ok], ls=style, lw=1.8, label=label)
        best = np.argmax(np.where(mask, norm, -np.inf)[row])
        ax_r.plot([w[best]], [norm[row][best]], marker="o", color=line.get_color(), ms=7)
    ax_r.set_xlabel("ω (rad/s)")
    ax_r.set_ylabel("normalised over V_r (eq. 12)")
    ax_r.grid(True, alpha=0.3)
    ax_r.legend(fontsize="x-small")
    ax_r.set_title("the heading term and Dh's two readings (● their maxima)", fontsize="medium")
    fig.suptitle(title if title is not None else f"samples with v = {row_v:.2f} m/s")
    return fig


def plot_choices(observation: "Observation", results: Mapping[str, object], robot: "RobotLimits",
                 settings, *, axes=None, title: str | None = None) -> "Figure":
    """Several planners' choices for the same state: in the (v, ω) window and in the map.

    Parameters
    ----------
    observation : Observation
    results : mapping of label to PlanResult (or SearchResult)
        Each planner's result for ``observation``; the first one that is a window search gives
        the samples drawn in the window. Predicted trajectories (``PlanResult.trajectory``, or
        the search's) are drawn in the map.
    robot : RobotLimits
    settings
        Anything with ``dt`` (s).
    axes : pair of Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if axes is None:
        fig, grid = _figure(1, 2, figsize=(11.0, 4.8))
        ax_w, ax_m = grid.flat
    else:
        ax_w, ax_m = axes
        fig = ax_w.figure
    v0, w0 = (float(c) for c in observation.velocity)
    searches = [r for r in results.values() if _is_search(r)]
    if searches:
        res = search_of(searches[0])
        _rectangle(ax_w, res.window, fc="tab:blue", alpha=0.08, ec="tab:blue", lw=1.0,
                   label="V_c ∩ V_d")
        _scatter_categories(ax_w, np.asarray(res.commands), sample_categories(res), size=10)
    else:
        _rectangle(ax_w, dynamic_window(v0, w0, robot, float(settings.dt)), fc="tab:blue",
                   alpha=0.08, ec="tab:blue", lw=1.0, label="V_c ∩ V_d")
    ax_w.plot([v0], [w0], marker="x", color="black", ms=10, mew=2, ls="none",
              label="current (v, ω)")
    markers = "*PDXsv^<>"
    _draw_obstacles(ax_m, observation)
    reach = 0.5
    for (label, r), marker in zip(results.items(), markers):
        cmd = np.asarray(r.command, dtype=float)
        (pt,) = ax_w.plot([cmd[0]], [cmd[1]], marker=marker, ms=13, mec="black", ls="none",
                          label=f"{label}: ({cmd[0]:.2f}, {cmd[1]:+.2f})", zorder=8)
        traj = np.asarray(r.trajectory) if hasattr(r, "trajectory") else np.zeros((0, 3))
        if traj.size:
            ax_m.plot(traj[:, 0], traj[:, 1], lw=2.0, color=pt.get_markerfacecolor(),
                      label=label, zorder=5)
            reach = max(reach, float(np.max(np.hypot(*(traj[:, :2] - observation.pose[:2]).T))))
    ax_w.set_xlabel("v (m/s)")
    ax_w.set_ylabel("ω (rad/s)")
    ax_w.grid(True, alpha=0.3)
    ax_w.legend(fontsize="x-small", loc="best")
    ax_w.set_title("chosen commands in the window", fontsize="medium")
    reach += 1.0
    _draw_robot(ax_m, observation, goal=False, reach=reach)
    x, y = (float(c) for c in observation.pose[:2])
    gx, gy = (float(c) for c in observation.goal)
    if abs(gx - x) <= reach and abs(gy - y) <= reach:
        ax_m.plot([gx], [gy], marker="*", color=GOAL_COLOR, ms=14, ls="none", label="goal")
    ax_m.set_xlim(x - reach, x + reach)
    ax_m.set_ylim(y - reach, y + reach)
    ax_m.set_aspect("equal")
    ax_m.set_xlabel("x (m)")
    ax_m.set_ylabel("y (m)")
    ax_m.legend(fontsize="x-small", loc="upper left")
    ax_m.set_title("their predicted trajectories", fontsize="medium")
    if title:
        fig.suptitle(title)
    return fig


def _is_search(result) -> bool:
    try:
        search_of(result)
    except TypeError:
        return False
    return True


# ---------------------------------------------------------------------------------- NMPC
def plot_grid_convergence(n_samples, grid_best, continuous_best=None, *, axes=None,
                          labels: Sequence[str] | None = None, ylabel: str = "objective",
                          title: str | None = None) -> "Figure":
    """The grid's best objective as the grid is refined, beside a continuous optimum.

    Left: the best value over grids of ``n_samples`` commands (one curve per case), with the
    continuous optimiser's value (e.g. the K = 1 NMPC's) as a dashed line of the same colour.
    Right: the gap ``continuous_best − grid_best`` on log-log axes: it should shrink as the
    grid is refined, and never be negative (the certificate).

    Parameters
    ----------
    n_samples : array_like, shape (R,)
        Samples per grid, increasing.
    grid_best : array_like, shape (R,) or (C, R)
        Best objective on each grid, for C cases (larger is better).
    continuous_best : array_like, shape () or (C,), optional
        Continuous optimum of each case.
    axes : pair of Axes, optional
    labels : sequence of str, optional
        One per case.
    ylabel, title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = np.asarray(n_samples, dtype=float).reshape(-1)
    grid = np.atleast_2d(np.asarray(grid_best, dtype=float))
    if grid.shape[1] != n.size:
        raise ValueError(f"grid_best has {grid.shape[1]} values per case but n_samples has "
                         f"{n.size}")
    cont = None if continuous_best is None else \
        np.asarray(continuous_best, dtype=float).reshape(-1)
    if cont is not None and cont.size != grid.shape[0]:
        raise ValueError(f"continuous_best has {cont.size} values for {grid.shape[0]} cases")
    labels = list(labels) if labels is not None else [f"case {i}" for i in range(grid.shape[0])]
    ncols = 2 if cont is not None else 1
    if axes is None:
        fig, g = _figure(1, ncols, figsize=(5.2 * ncols, 4.0))
        axes = list(g.flat)
    else:
        axes = list(np.atleast_1d(np.asarray(axes, dtype=object)).flat)
        fig = axes[0].figure
    ax = axes[0]
    for i in range(grid.shape[0]):
        (line,) = ax.plot(n, grid[i], marker="o", ms=4, label=f"{labels[i]}: grid best")
        if cont is not None:
            ax.axhline(cont[i], color=line.get_color(), ls="--", lw=1.0,
                       label=f"{labels[i]}: continuous optimum")
    ax.set_xscale("log")
    ax.set_xlabel("samples in the grid")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small")
    ax.set_title("refining the grid", fontsize="medium")
    if cont is not None:
        ax2 = axes[1]
        gap = cont[:, None] - grid
        for i in range(grid.shape[0]):
            pos = gap[i] > 0
            ax2.plot(n[pos], gap[i][pos], marker="o", ms=4, label=labels[i])
            if np.any(gap[i] <= 0):
                ax2.plot(n[~pos], np.full(np.count_nonzero(~pos), np.nan))
        ax2.set_xscale("log")
        ax2.set_yscale("log")
        ax2.set_xlabel("samples in the grid")
        ax2.set_ylabel("continuous optimum − grid best")
        ax2.grid(True, which="both", alpha=0.3)
        ax2.legend(fontsize="x-small")
        n_neg = int(np.count_nonzero(gap < 0))
        ax2.set_title(f"gap to the continuous optimum ({n_neg} negative)", fontsize="medium")
    if title:
        fig.suptitle(title)
    return fig


def plot_certificate(grid_values, continuous_values, *, labels: Sequence[str] | None = None,
                     tolerance: float = 0.0, ax: "Axes | None" = None,
                     xlabel: str = "best grid sample", ylabel: str = "K = 1 NMPC",
                     title: str | None = None) -> "Figure":
    """The optimality certificate: a continuous optimum never below the grid's best sample.

    One point per case (state), continuous value against grid value, both of the same
    objective (larger is better), with the diagonal: every point on or above it is a case where
    the certificate holds; points below it (by more than ``tolerance``) are drawn in red.

    Parameters
    ----------
    grid_values, continuous_values : array_like, shape (C,)
    labels : sequence of str, optional
        Case names, written next to the points.
    tolerance : float
        Slack allowed below the diagonal (solver tolerance), in objective units (≥ 0).
    ax : Axes, optional
    xlabel, ylabel, title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    g = np.asarray(grid_values, dtype=float).reshape(-1)
    c = np.asarray(continuous_values, dtype=float).reshape(-1)
    if g.shape != c.shape:
        raise ValueError(f"grid_values and continuous_values differ in length: {g.size} vs {c.size}")
    fig, grid = _axes(ax, figsize=(5.0, 4.6))
    ax = grid.flat[0]
    holds = c >= g - tolerance
    ax.scatter(g[holds], c[holds], color="tab:green", zorder=3,
               label=f"holds ({int(np.count_nonzero(holds))})")
    ax.scatter(g[~holds], c[~holds], color="tab:red", marker="X", s=60, zorder=4,
               label=f"violated ({int(np.count_nonzero(~holds))})")
    finite = np.concatenate((g, c))
    finite = finite[np.isfinite(finite)]
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        pad = 0.05 * max(hi - lo, 1e-9)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="0.4", ls="--", lw=1.0,
                label="equal")
    if labels is not None:
        for x, y, text in zip(g, c, labels):
            ax.annotate(str(text), (x, y), xytext=(4, 4), textcoords="offset points",
                        fontsize="x-small")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", loc="upper left")
    ax.set_title(title if title is not None else "certificate: continuous ≥ grid",
                 fontsize="medium")
    return fig


def plot_solver_comparison(stats: Mapping[str, Mapping[str, float]], *,
                           keys: Sequence[str] = ("median", "p95"), scale: float = 1e3,
                           unit: str = "ms", ax: "Axes | None" = None,
                           title: str | None = None) -> "Figure":
    """Grouped bars of per-step solve times (or any statistics) for several configurations.

    Parameters
    ----------
    stats : mapping of label to mapping
        E.g. ``{"ipopt, warm": compute_time_stats(log.compute_times), ...}``
        (:func:`edwa_opt.metrics.compute_time_stats`).
    keys : sequence of str
        Statistics to draw as bars, side by side.
    scale : float
        Factor applied before drawing (1e3: seconds to milliseconds).
    unit : str
        Axis unit.
    ax : Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    labels = list(stats)
    keys = list(keys)
    fig, grid = _axes(ax, figsize=(max(5.0, 1.4 * len(labels) + 2), 4.0))
    ax = grid.flat[0]
    x = np.arange(len(labels))
    width = 0.8 / max(len(keys), 1)
    for j, key in enumerate(keys):
        values = np.array([float(stats[label].get(key, math.nan)) for label in labels]) * scale
        bars = ax.bar(x + (j - (len(keys) - 1) / 2) * width, values, width, label=key)
        ax.bar_label(bars, fmt="%.3g", fontsize="x-small")
    ax.set_xticks(x, labels, rotation=20, ha="right")
    ax.set_ylabel(unit)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="x-small")
    ax.set_title(title if title is not None else "per-step solve time", fontsize="medium")
    return fig


# ---------------------------------------------------------------------------- comparisons
def _number(value) -> float:
    """A row cell as a float (rows read back from CSV hold text; '' and None are NaN)."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("true", "false"):
            return float(text == "true")
        try:
            return float(text)
        except ValueError:
            return math.nan
    try:
        return math.nan if value is None else float(value)
    except (TypeError, ValueError):
        return math.nan


def plot_paired(rows: Sequence[Mapping], planner: str, baseline: str,
                metrics: Sequence[str] = ("omega_std", "omega_changes", "sim_time"), *,
                scene_key: str = "scene_id", labels: Mapping[str, str] | None = None,
                axes=None, title: str | None = None) -> "Figure":
    """Paired episodes of two planners, one point per scene, for a few metrics.

    Each panel puts the baseline's value (x) against the planner's (y) on the scenes where
    *both* reached the goal, the pairs a paired test (e.g. the Wilcoxon signed-rank test of
    ``comparisons.stats``) uses; points below the diagonal are scenes where the planner's
    value is lower. The title of each panel counts the pairs on either side.

    Parameters
    ----------
    rows : sequence of mapping
        Episode rows (``planner``, ``success``, ``scene_key`` and the metrics), as a sweep
        writes them (text cells are read as numbers).
    planner, baseline : str
    metrics : sequence of str
    scene_key : str
    labels : mapping of metric to axis label, optional
    axes : sequence of Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    def solved(name):
        return {str(r[scene_key]): r for r in rows
                if str(r.get("planner")) == name and _number(r.get("success")) == 1.0}

    mine, base = solved(planner), solved(baseline)
    scenes = sorted(set(mine) & set(base))
    metrics = list(metrics)
    if axes is None:
        fig, grid = _figure(1, len(metrics), figsize=(4.2 * len(metrics), 4.0))
        axes = list(grid.flat)
    else:
        axes = list(np.atleast_1d(np.asarray(axes, dtype=object)).flat)
        fig = axes[0].figure
    labels = dict(labels or {})
    for ax, metric in zip(axes, metrics):
        x = np.array([_number(base[s].get(metric)) for s in scenes])
        y = np.array([_number(mine[s].get(metric)) for s in scenes])
        keep = np.isfinite(x) & np.isfinite(y)
        x, y = x[keep], y[keep]
        lower, higher = int(np.count_nonzero(y < x)), int(np.count_nonzero(y > x))
        ax.scatter(x, y, s=25, color="tab:blue", zorder=3)
        if x.size:
            lo, hi = float(min(x.min(), y.min())), float(max(x.max(), y.max()))
            pad = 0.05 * max(hi - lo, 1e-9)
            ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="0.4", ls="--", lw=1.0)
        name = labels.get(metric, metric)
        ax.set_xlabel(f"{baseline}: {name}")
        ax.set_ylabel(f"{planner}: {name}")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"{x.size} pair{'s' if x.size != 1 else ''}: {lower} lower, {higher} higher, "
                     f"{x.size - lower - higher} equal", fontsize="medium")
    fig.suptitle(title if title is not None else
                 f"{planner} against {baseline}, scenes both solved")
    return fig
