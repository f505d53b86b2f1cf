"""Metrics of a navigation episode relative to its global path (the paper's Section 5 reading:
how far the robot backs off from a sudden obstacle, how smooth its path is).

They complement :func:`edwa_opt.metrics.episode_metrics`, which :func:`navigation_metrics`
includes, and are measured against the *initial* global path (the one planned before the
obstacle appeared), so that every planner is measured against the same line. The back-off
itself (the retreat driven backwards) is :func:`edwa_opt.metrics.back_off`, defined there once;
:func:`progress_loss` is the ground lost along the path, which also counts turning away.
"""

from __future__ import annotations

import numpy as np

from formulations.backend import wrap_angle
from formulations.grid_paths import project_onto_polyline

from ..metrics import back_off, episode_metrics

__all__ = ["path_progress", "progress_loss", "path_deviation",
           "heading_variation", "moving_obstacle_gap", "navigation_metrics", "NAVIGATION_METRICS"]

NAVIGATION_METRICS = {
    "back_off": "largest retreat driven backwards (edwa_opt.metrics.back_off), m",
    "reverse_distance": "every backward step's length summed, m",
    "progress_loss": "largest loss of progress along the initial global path, m",
    "max_deviation": "largest distance from the initial global path, m",
    "heading_variation": "total turning of the driven path, Σ|Δθ|, rad",
    "min_moving_gap": "smallest gap to a moving obstacle at the sample instants, m",
    "replans": "successful global re-plans after the first (int)",
}


def path_progress(positions, path) -> tuple[np.ndarray, np.ndarray]:
    """Arc length of each position's projection on ``path`` and its distance to the path.

    Parameters
    ----------
    positions : ndarray (n, 2)
    path : ndarray (k, 2)

    Returns
    -------
    s, distance : ndarray (n,)
    """
    return project_onto_polyline(path, np.asarray(positions, float).reshape(-1, 2))


def progress_loss(positions, path) -> float:
    """Largest loss of progress along ``path``: max over t of (best progress so far − progress
    at t), m. 0 for a robot that never gives ground; unlike
    :func:`edwa_opt.metrics.back_off` it counts ground lost by turning away as well as by
    reversing."""
    s, _ = path_progress(positions, path)
    return float(np.max(np.maximum.accumulate(s) - s)) if s.size else 0.0


def path_deviation(positions, path) -> float:
    """Largest distance of the robot from ``path``, m."""
    _, d = path_progress(positions, path)
    return float(d.max()) if d.size else 0.0


def heading_variation(theta) -> float:
    """Total turning of the driven path, Σ|Δθ| with Δθ wrapped to (-π, π], rad."""
    theta = np.asarray(theta, float)
    return float(np.abs(wrap_angle(np.diff(theta))).sum()) if theta.size > 1 else 0.0


def moving_obstacle_gap(log) -> float:
    """Smallest surface gap between the robot and any obstacle of the log at the sample
    instants, m (inf without obstacles)."""
    if log.obstacle_positions.shape[1] == 0:
        return float("inf")
    d = np.hypot(*(log.states[:, None, :2] - log.obstacle_positions).transpose(2, 0, 1))
    return float((d - log.obstacle_radii - log.robot_radius).min())


def navigation_metrics(result) -> dict:
    """:func:`~edwa_opt.metrics.episode_metrics` of a
    :class:`~edwa_opt.navigation.NavigationResult` plus the keys of :data:`NAVIGATION_METRICS`."""
    log, path = result.log, result.initial_path
    xy = log.states[:, :2]
    row = episode_metrics(log)
    retreat = back_off(log.states, log.times)
    row.update({
        "back_off": retreat.distance,
        "reverse_distance": retreat.reversed_distance,
        "progress_loss": progress_loss(xy, path),
        "max_deviation": path_deviation(xy, path),
        "heading_variation": heading_variation(log.states[:, 2]),
        "min_moving_gap": moving_obstacle_gap(log),
        "replans": int(result.n_replans),
    })
    return row
