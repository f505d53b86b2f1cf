"""The NMPC's certificates against the grid, and the solvers' time per step."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from ..plotting import _figure
from ._common import _axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from formulations.search import SearchResult

    from ..protocol import Observation, PlanResult
    from ..robot import RobotLimits
    from ..simulator import EpisodeLog

__all__ = ['plot_grid_convergence', 'plot_certificate', 'plot_solver_comparison']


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
