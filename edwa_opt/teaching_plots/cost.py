"""The cost terms over the window, the sum normalisation, the Dist weight and the choices (eq. 5-14)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from formulations.costs import distance_weighted_heading, normalise
from formulations.window import dynamic_window

from ..plotting import GOAL_COLOR, _figure, place_legend
from ._common import (_CHOSEN, TERM_LABELS, _draw_obstacles, _draw_robot, _is_search, _rectangle,
                      _scatter_categories, sample_categories, search_of)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from formulations.search import SearchResult

    from ..protocol import Observation, PlanResult
    from ..robot import RobotLimits
    from ..simulator import EpisodeLog

__all__ = ['plot_cost_terms_over_window', 'plot_normalisation_effect', 'plot_dist_weight', 'plot_choices']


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


def plot_cost_terms_over_window(result, terms: Sequence[str] = ("heading", "clearance", "velocity",
                                                                 "goal_distance_ratio",
                                                                 "weighted_heading", "G"), *,
                                normalised: bool = False, axes=None, ncols: int = 3,
                                title: str | None = None) -> "Figure":
    """Each cost term as a heat map over the sampled window (v along x, ω along y).

    Values are the search's own: raw terms (``result.terms``: heading eq. 7, clearance eq. 6,
    velocity eq. 8, goal_distance_ratio (Dist) eq. 11, weighted_heading (Dh) eq. 10, ...) or,
    with ``normalised=True``, the terms after eq. 12-14 (``result.normalised``: aim,
    clearance, velocity, progress); ``"G"`` is the score of eq. 5/9. Samples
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
    aim = "weighted_heading" if weights.heading_term == "dh" else "heading"
    parts = [("aim", aim, weights.alpha), ("clearance", "clearance", weights.beta),
             ("velocity", "velocity", weights.gamma)]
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
    dist_ratio = np.asarray(res.terms["goal_distance_ratio"], dtype=float)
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
    place_legend(ax_m, "right", fontsize="x-small")  # outside: never over the trajectories
    ax_m.set_title("their predicted trajectories", fontsize="medium")
    if title:
        fig.suptitle(title)
    return fig
