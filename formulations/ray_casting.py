"""Ray casting for a range sensor: the distance along each ray to the first occupied cell of an
occupancy grid, or to the nearest of a set of circles.

Grid rays work in the grid units of :mod:`formulations.grid_paths` (cell ``(row, col)`` covers
``u ∈ [col, col + 1)``, ``v ∈ [row, row + 1)``) and use its cell traversal; circle rays work in
any unit. Every ray of a scan is cast at once (no loop over rays or obstacles).
"""

from __future__ import annotations

import numpy as np

from .grid_paths import _entered_cells, _lookup

__all__ = ["ray_cast_grid", "ray_cast_circles"]


def ray_cast_grid(occupied: np.ndarray, origin, directions: np.ndarray, max_range: float
                  ) -> np.ndarray:
    """Distance along each ray to the first occupied cell, in grid units (inf when none is
    met within ``max_range``; cells outside the grid return nothing).

    Parameters
    ----------
    occupied : ndarray (H, W) of bool
    origin : (float, float)
        Ray origin, grid units.
    directions : ndarray (B, 2)
        Unit direction of each ray.
    max_range : float
        Longest distance sensed, grid units.

    Returns
    -------
    ndarray (B,)
        0 when the origin's own cell is occupied.
    """
    directions = np.atleast_2d(np.asarray(directions, dtype=float))
    occupied = np.asarray(occupied, dtype=bool)
    a = np.broadcast_to(np.asarray(origin, dtype=float), directions.shape)
    cells, t_enter, valid = _entered_cells(a, a + max_range * directions)
    hit = _lookup(occupied, cells, outside=False) & valid
    first = np.where(hit, t_enter, np.inf).min(axis=1, initial=np.inf) * max_range
    inside = _lookup(occupied, np.floor(a[:1]).astype(int)[:, ::-1], outside=False)[0]
    return np.zeros(len(a)) if inside else first


def ray_cast_circles(origin, directions: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                     return_index: bool = False):
    """Distance along each ray to the nearest circle it meets (inf when it meets none).

    Solves ``|o + t·d - c|² = r²`` for every ray-circle pair at once and keeps the smallest
    root ``t ≥ 0``; a ray starting inside a circle hits it at 0.

    Parameters
    ----------
    origin : (float, float)
    directions : ndarray (B, 2)
        Unit directions.
    centers : ndarray (M, 2)
    radii : ndarray (M,)
    return_index : bool
        Also return which circle each ray met (-1 for none).

    Returns
    -------
    ndarray (B,), or (ndarray (B,), ndarray (B,) of int) with ``return_index``
    """
    directions = np.atleast_2d(np.asarray(directions, dtype=float))
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    if centers.shape[0] == 0:
        none = np.full(directions.shape[0], np.inf)
        return (none, np.full(none.shape, -1)) if return_index else none
    rel = centers - np.asarray(origin, dtype=float)                        # (M, 2)
    proj = directions @ rel.T                                              # (B, M)
    c = np.sum(rel**2, axis=1) - radii**2                                  # (M,)
    disc = proj**2 - c[None]
    with np.errstate(invalid="ignore"):
        t = proj - np.sqrt(disc)
    t = np.where(c[None] <= 0, 0.0, t)                                     # origin inside
    t = np.where((disc >= 0) & (t >= 0), t, np.inf)
    if not return_index:
        return t.min(axis=1)
    idx = np.argmin(t, axis=1)
    best = t[np.arange(t.shape[0]), idx]
    return best, np.where(np.isfinite(best), idx, -1)
