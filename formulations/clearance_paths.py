"""Clearance-aware grid paths: a path that keeps away from obstacles where it can, as a
costmap planner does (Nav2's inflation layer, move_base's global costmap), instead of the
shortest path that grazes every obstacle at exactly the inflation radius.

Three pieces, all in the grid units of :mod:`formulations.grid_paths`:

- the *gap field*: at each cell centre, the free distance beyond the inflation radius
  (``distance to the nearest obstacle − inflation``), from the exact geometry when the caller
  knows it, else from the occupancy grid (:func:`cell_distance_field`);
- the *inflation penalty* of a gap (:func:`inflation_penalty`): 1 at the inflation radius,
  decaying smoothly to 0 at a preferred clearance beyond it, like Nav2's inflation cost
  between the inscribed and the inflation radius;
- the cheapest path under the edge cost ``length · (1 + w · penalty)``
  (:func:`formulations.grid_paths.shortest_grid_path` with ``cell_cost = w · penalty``), then
  shortcutting that keeps its clearance (:func:`clearance_shortcut`): line-of-sight shortcuts
  that would pull the path back against the obstacles are refused.

With ``w = 0`` the cost is the length and the path is the shortest one.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from .grid_paths import segments_minimum

__all__ = ["cell_distance_field", "inflation_penalty", "clearance_shortcut"]


def cell_distance_field(occupied: np.ndarray) -> np.ndarray:
    """Distance from each cell's centre to the nearest occupied cell, grid units.

    The Euclidean distance transform (:func:`scipy.ndimage.distance_transform_edt`) gives
    the distance ``D`` from each free cell's centre to the nearest occupied cell's *centre*;
    the distance to the occupied *squares* lies in ``[D − √2/2, D − 1/2]`` (a square holds
    the disc of radius 1/2 round its centre and lies within √2/2 of it), so ``D − 1/2`` is
    returned: exact along rows and columns, at most (√2 − 1)/2 ≈ 0.21 cell too large
    elsewhere. The same holds for a map rasterised at the cell centres, whose obstacle
    boundary lies between the last free and the first occupied centre.

    Parameters
    ----------
    occupied : ndarray (H, W) of bool

    Returns
    -------
    ndarray (H, W)
        0 on occupied cells; ``inf`` everywhere when no cell is occupied.
    """
    occupied = np.asarray(occupied, dtype=bool)
    if not occupied.any():
        return np.full(occupied.shape, math.inf)
    d = ndimage.distance_transform_edt(~occupied)
    return np.where(occupied, 0.0, np.maximum(d - 0.5, 0.0))


def inflation_penalty(gap, preferred: float) -> np.ndarray:
    """The inflation penalty of a gap: ``clip(1 − gap/preferred, 0, 1)²``.

    1 at (and inside) the inflation radius (``gap ≤ 0``), decreasing strictly to 0 at
    ``gap = preferred`` and 0 beyond, with a zero slope there, so that the cost field has no
    kink where it ends (Nav2's exponential decay is cut off with a jump at its inflation
    radius). Strictly decreasing in between, so between two obstacles the penalty is least
    where the gaps to both are equal: on the medial axis.

    Parameters
    ----------
    gap : array_like
        Free distance beyond the inflation radius, any unit (that of ``preferred``).
    preferred : float
        Gap from which on the penalty is 0 (> 0).

    Returns
    -------
    ndarray, the shape of ``gap``, values in [0, 1]
    """
    if not preferred > 0:
        raise ValueError(f"preferred must be > 0, got {preferred!r}")
    g = np.asarray(gap, dtype=float)
    return np.clip(1.0 - g / preferred, 0.0, 1.0) ** 2


def clearance_shortcut(free: np.ndarray, gap: np.ndarray, points: np.ndarray,
                       preferred: float, max_length: float | None = None) -> np.ndarray:
    """Line-of-sight shortcutting that keeps the path's clearance.

    From each kept vertex, jump to the farthest later vertex whose straight segment crosses
    free cells only (as :func:`formulations.grid_paths.shortcut_path`) *and* keeps the
    clearance the path had over the part it replaces, up to ``preferred``: the smallest
    ``gap`` of the cells the segment crosses must be at least ``min(preferred, smallest gap
    of the cells the replaced segments cross)``. So in open space (every gap ≥ preferred) it
    shortcuts freely, and next to obstacles it never brings the path closer to them than the
    clearance-aware grid path went. Consecutive vertices are always connected (the path as
    given is kept where nothing can be cut).

    Parameters
    ----------
    free : ndarray (H, W) of bool
    gap : ndarray (H, W)
        Gap field at the cell centres (same unit as ``preferred``).
    points : ndarray (k, 2)
        Path vertices in grid units (e.g. the cell centres of a grid path).
    preferred : float
    max_length : float, optional
        A first pass tries only the vertices at most this far along the path (grid units)
        from each kept vertex, which bounds its work by (path length × max_length) instead of
        the square of the path length; a second pass over the vertices it kept tries them
        all.

    Returns
    -------
    ndarray (k', 2), k' ≤ k
        The first and last points kept, never longer than the input, every segment free, no
        interior vertex on a straight line with its neighbours.
    """
    points = np.asarray(points, dtype=float)
    if len(points) <= 2:
        return points.copy()
    # one field for both tests: a segment is free iff it crosses no -inf cell
    field = np.where(np.asarray(free, dtype=bool), np.minimum(gap, preferred), -math.inf)
    out = _shortcut_pass(field, points, max_length)
    if max_length is not None:
        # a second pass over the few vertices left, without the reach limit: long straight
        # runs and jumps the window could not see (each new segment must keep the clearance
        # of the segments it replaces, which kept the original path's)
        out = _shortcut_pass(field, out, None)
    if len(out) > 2:      # merge collinear pieces
        d1, d2 = out[1:-1] - out[:-2], out[2:] - out[1:-1]
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        dot = np.sum(d1 * d2, axis=1)
        bend = (np.abs(cross) > 1e-9 * np.hypot(*d1.T) * np.hypot(*d2.T)) | (dot <= 0)
        out = out[np.concatenate(([True], bend, [True]))]
    return out


def _shortcut_pass(field: np.ndarray, points: np.ndarray, max_length: float | None
                   ) -> np.ndarray:
    own = segments_minimum(field, points[:-1], points[1:])
    cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
    kept = [0]
    while kept[-1] < len(points) - 1:  # one iteration per kept vertex; the test is vectorised
        i = kept[-1]
        n = len(points) - 1 - i
        if max_length is not None:      # candidates within max_length along the path
            n = max(1, int(np.searchsorted(cum, cum[i] + max_length, side="right")) - 1 - i)
        later = np.arange(i + 1, i + 1 + n)
        a = np.repeat(points[i][None], n, axis=0)
        need = np.minimum.accumulate(own[i:i + n])            # run i → j: segments i … j−1
        got = segments_minimum(field, a, points[later])
        ok = (got > -math.inf) & (got >= need - 1e-12)
        ok[0] = True  # consecutive vertices are always connected
        kept.append(int(later[np.flatnonzero(ok)[-1]]))
    return points[kept]
