"""What every teaching figure shares: sample categories, colours, small drawing helpers."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from formulations.window import dynamic_window

from ..plotting import GOAL_COLOR, MOVING_COLOR, STATIC_COLOR

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from formulations.search import SearchResult

    from ..protocol import Observation, PlanResult
    from ..robot import RobotLimits
    from ..simulator import EpisodeLog

__all__ = ["CATEGORIES", "CATEGORY_COLORS", "TERM_LABELS", "search_of", "sample_categories"]

CATEGORIES = ("admissible", "colliding", "too fast to brake")
CATEGORY_COLORS = {"admissible": "tab:green", "colliding": "tab:red",
                   "too fast to brake": "tab:orange"}
#: Axis and panel labels of the cost terms (keys of ``SearchResult.terms``), with their
#: equations in the paper.
TERM_LABELS = {
    "heading": "heading (eq. 7)", "clearance": "clearance dist (eq. 6)",
    "velocity": "velocity vel (eq. 8)", "goal_distance_ratio": "goal distance ratio Dist (eq. 11)",
    "weighted_heading": "weighted heading Dh (eq. 10)", "aim": "aim term (heading or Dh)",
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
    from ..plotting import _figure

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


def _is_search(result) -> bool:
    try:
        search_of(result)
    except TypeError:
        return False
    return True
