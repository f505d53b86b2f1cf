"""The paper's figures rebuilt from our runs: Figures 4/5 (scene, trajectories, velocities) and
6/7 (bar charts of stability, running time and dramatic changes, ours beside the paper's).

Scene and velocity panels are drawn by :mod:`edwa_opt.plotting`; this module only arranges
them and draws the bar charts. Figures are built on :class:`matplotlib.figure.Figure` without
pyplot, so nothing needs a display.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from edwa_opt.plotting import fit_limits, plot_scene, plot_velocities, save_figure
from edwa_opt.scenario import Scenario
from edwa_opt.simulator import EpisodeLog

from .paper_values import PAPER_DT, paper_value
from .stats import as_float

__all__ = ["episode_figure", "comparison_figures", "bar_chart_figure", "run_figure",
           "comparable_duration"]


def _figure(figsize):
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained")


def comparable_duration(logs: Sequence[EpisodeLog]) -> float | None:
    """The time span at which several episodes' velocities are drawn on one axis: the longest
    goal-reaching episode when some episode is more than twice as long (a timeout of 1,500
    steps would squash the others), else None (every episode whole)."""
    ends = [float(log.times[-1]) for log in logs]
    reached = [e for e, log in zip(ends, logs) if log.outcome == "goal" and e > 0]
    if not reached or max(ends) <= 2 * max(reached):
        return None
    return max(reached)


def episode_figure(scenario: Scenario, logs: Sequence[EpisodeLog], title: str = ""):
    """Figure 4/5 layout: (a) the scene at t = 0 with the legend, then one column per planner
    with its trajectory on top and its v and ω against time below, each on its own episode's
    time range; the first column's lower panels overlay every planner's velocities, on the
    range of the comparable runs (:func:`comparable_duration`)."""
    n = len(logs)
    fig = _figure((3.6 * (n + 1), 9.0))
    grid = fig.add_gridspec(3, n + 1, height_ratios=(3.2, 1.1, 1.1))
    letters = "abcdefghijklmnopqrstuvwxyz"
    ax0 = fig.add_subplot(grid[0, 0])
    plot_scene(scenario, [], ax=ax0, title=f"(a) {scenario.name}: initial state", legend=False,
               duration=max((float(log.times[-1]) for log in logs), default=None))
    maps = [ax0]
    overlay = (fig.add_subplot(grid[1, 0]), None)
    overlay = (overlay[0], fig.add_subplot(grid[2, 0], sharex=overlay[0]))
    handles = {}
    for j, log in enumerate(logs, start=1):
        ax = fig.add_subplot(grid[0, j])
        maps.append(ax)
        color = f"C{(j - 1) % 10}"  # a planner keeps its colour in every panel
        plot_scene(scenario, [log], ax=ax, legend=False, colors=[color],
                   title=f"({letters[j]}) {log.planner}: {log.outcome}, "
                         f"{log.times[-1]:.1f} s")
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
        ax_v = fig.add_subplot(grid[1, j])
        ax_w = fig.add_subplot(grid[2, j], sharex=ax_v)
        plot_velocities(log, axes=(ax_v, ax_w), color=color)
        ax_v.set_title(f"{log.planner}: v and ω", fontsize="medium")
        plot_velocities(log, axes=overlay, color=color)
    for h, lab in zip(*ax0.get_legend_handles_labels()):
        handles.setdefault(lab, h)
    # Every map panel on the limits of the widest path, so that the panels compare directly.
    for ax in maps:
        fit_limits(ax, scenario.bounds, np.asarray(scenario.start[:2]),
                   np.asarray(scenario.goal), *(log.states[:, :2] for log in logs))
    span = comparable_duration(logs)
    if span is not None:
        overlay[0].set_xlim(0.0, 1.05 * span)
        overlay[0].set_title(f"all planners: v and ω (to t = {span:.1f} s)", fontsize="medium")
    else:
        overlay[0].set_title("all planners: v and ω", fontsize="medium")
    # One legend for every map panel, below the figure (never over a map).
    fig.legend(list(handles.values()), list(handles.keys()), loc="outside lower center",
               ncols=min(len(handles), 6), fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def bar_chart_figure(rows: Sequence[Mapping], planners: Sequence[str], scenes: Sequence[str],
                     quantities: Sequence[tuple[str, str, str]], title: str):
    """Grouped bars per scene: one bar per planner (ours), and hatched bars of the paper's
    values where it has them.

    Parameters
    ----------
    rows : sequence of mapping
        Episode rows with ``scenario``, ``planner`` and the quantities' metric keys.
    quantities : sequence of (metric key, paper quantity, axis label[, paper scale])
        The paper's value is multiplied by ``paper scale`` (1 when omitted), e.g. its step
        counts by dt to compare with our seconds.

    Bars shorter than a tenth of their panel's tallest carry their value, so that a small
    bar is still read.
    """
    fig = _figure((5.2 * len(quantities), 4.2))
    axes = fig.subplots(1, len(quantities), squeeze=False)[0]
    by = {(str(r["planner"]), str(r["scenario"])): r for r in rows}
    # Each planner's bar, then the paper's beside it where the paper has the planner.
    series = []
    for p in planners:
        series.append((p, False))
        if any(paper_value(p, s, q[1]) is not None for s in scenes for q in quantities):
            series.append((p, True))
    width = 0.8 / max(len(series), 1)
    x = np.arange(len(scenes))
    colors = {p: f"C{i}" for i, p in enumerate(planners)}
    for ax, (metric, paper_key, label, *scale) in zip(axes, quantities):
        factor = float(scale[0]) if scale else 1.0
        drawn = []
        for i, (planner, is_paper) in enumerate(series):
            if is_paper:
                vals = [paper_value(planner, s, paper_key) for s in scenes]
                vals = [np.nan if v is None else factor * float(v) for v in vals]
            else:
                vals = [as_float(by.get((planner, s), {}).get(metric)) for s in scenes]
            bars = ax.bar(x + (i - (len(series) - 1) / 2) * width, vals, width,
                          color=colors[planner], alpha=0.45 if is_paper else 0.9,
                          hatch="//" if is_paper else None, edgecolor="black", lw=0.5,
                          label=f"{planner} (paper)" if is_paper else f"{planner} (ours)")
            drawn.extend(bars)
            if not is_paper:  # an episode that missed the goal: say so on its bar
                for bar, s in zip(bars, scenes):
                    outcome = by.get((planner, s), {}).get("outcome")
                    if outcome not in (None, "goal") and np.isfinite(bar.get_height()):
                        ax.annotate(str(outcome), (bar.get_x() + bar.get_width() / 2,
                                                   bar.get_height()), ha="center", va="bottom",
                                    rotation=90, fontsize="x-small")
        heights = np.array([b.get_height() for b in drawn], dtype=float)
        tallest = np.nanmax(np.abs(heights)) if np.any(np.isfinite(heights)) else 0.0
        for bar, h in zip(drawn, heights):
            if np.isfinite(h) and abs(h) < 0.1 * tallest:
                ax.annotate(f"{h:.3g}", (bar.get_x() + bar.get_width() / 2, h), ha="center",
                            va="bottom", fontsize="x-small", xytext=(0, 1),
                            textcoords="offset points")
        ax.margins(y=0.15)  # room for the outcome labels above the tallest bars
        ax.set_xticks(x, scenes)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right upper", fontsize="small")
    fig.suptitle(title)
    return fig


def comparison_figures(rows: Sequence[Mapping], planners: Sequence[str], scenes: Sequence[str],
                       out: Path) -> dict[str, Path]:
    """Figures 6 (stability and running time) and 7 (dramatic changes) as PNG files."""
    fig6 = bar_chart_figure(rows, planners, scenes,
                            (("omega_std", "omega_std", "σ(ω) (rad/s)"),
                             ("sim_time", "running_time", "running time (s)", PAPER_DT)),
                            "Figure 6: motion stability and running time")
    fig7 = bar_chart_figure(rows, planners, scenes,
                            (("omega_changes", "omega_changes", "dramatic changes of ω"),
                             ("v_changes", "v_changes", "dramatic changes of v")),
                            "Figure 7: number of dramatic changes (threshold 0.005)")
    return {"figure6": save_figure(fig6, out / "figure6_stability_time.png"),
            "figure7": save_figure(fig7, out / "figure7_changes.png")}


def run_figure(scenario: Scenario, log: EpisodeLog):
    """One episode: the scene with its trajectory (legend below it) beside v and ω against
    time."""
    fig = _figure((12.0, 6.0))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.3))
    ax = fig.add_subplot(grid[:, 0])
    plot_scene(scenario, [log], ax=ax, legend=False,
               title=f"{scenario.name}: {log.planner} ({log.outcome}, {log.times[-1]:.1f} s)")
    handles, labels = ax.get_legend_handles_labels()
    # A figure legend below everything: the layout makes room for it (never over the map).
    fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 5),
               fontsize="small")
    ax_v = fig.add_subplot(grid[0, 1])
    plot_velocities(log, axes=(ax_v, fig.add_subplot(grid[1, 1], sharex=ax_v)))
    return fig
