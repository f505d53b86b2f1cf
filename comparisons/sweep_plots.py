"""Figures drawn from a sweep's episode rows (:func:`comparisons.sweep.run_sweep`, or its CSV
read back, whose cells are text): the paired episodes of two planners, scene by scene.

Like :mod:`edwa_opt.plotting`, matplotlib is imported only when a function is called and
figures are :class:`matplotlib.figure.Figure` objects built without pyplot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from .stats import as_float

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["plot_paired"]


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
                if str(r.get("planner")) == name and as_float(r.get("success")) == 1.0}

    mine, base = solved(planner), solved(baseline)
    scenes = sorted(set(mine) & set(base))
    metrics = list(metrics)
    if axes is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4.2 * len(metrics), 4.0), layout="constrained")
        axes = list(fig.subplots(1, len(metrics), squeeze=False).flat)
    else:
        axes = list(np.atleast_1d(np.asarray(axes, dtype=object)).flat)
        fig = axes[0].figure
    labels = dict(labels or {})
    for ax, metric in zip(axes, metrics):
        x = np.array([as_float(base[s].get(metric)) for s in scenes])
        y = np.array([as_float(mine[s].get(metric)) for s in scenes])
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
