"""Distances between the robot disc and obstacle discs."""

from __future__ import annotations

import numpy as np

__all__ = ["surface_distance"]


def surface_distance(points, centers, radii, robot_radius: float = 0.0) -> np.ndarray:
    """Gap between robot discs at ``points`` and obstacle discs (negative when they overlap).

    Parameters
    ----------
    points : array_like, shape (..., 2)
        Robot centres, m.
    centers : array_like, shape (..., n, 2)
        Obstacle centres, broadcast against ``points[..., None, :]``, m.
    radii : array_like, shape (n,)
        Obstacle radii, m.
    robot_radius : float
        Robot radius, m.

    Returns
    -------
    numpy.ndarray, shape (..., n)
        ``‖p − c‖ − r_obstacle − r_robot``.
    """
    points = np.asarray(points, dtype=float)
    diff = points[..., None, :] - np.asarray(centers, dtype=float)
    return np.hypot(diff[..., 0], diff[..., 1]) - np.asarray(radii, dtype=float) - robot_radius
