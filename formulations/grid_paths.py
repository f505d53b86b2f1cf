"""Geometry on an occupancy grid: shortest 8-connected paths, cell traversal, line of sight,
path shortcutting and polyline arc length (ray casting, on the same cell traversal, is
:mod:`formulations.ray_casting`).

Everything works in *grid units*: a point is ``(u, v)`` with ``u`` along the columns and ``v``
along the rows, and cell ``(row, col)`` covers ``u ∈ [col, col + 1)``, ``v ∈ [row, row + 1)``
(its centre is ``(col + 0.5, row + 0.5)``). Converting to metres (resolution, origin) belongs to
the caller. Grids are boolean arrays ``free[row, col]`` or ``occupied[row, col]``.

The shortest path is Dijkstra's algorithm from :mod:`scipy.sparse.csgraph` on the 8-connected
grid graph (edge costs 1 and √2, so the result is the same optimal length an A* with an
admissible heuristic would find); a diagonal step is allowed only when both cells it cuts past
are free, so that a path never squeezes between two occupied cells touching at a corner.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = [
    "grid_graph",
    "shortest_grid_path",
    "traverse_cells",
    "segments_free",
    "segments_minimum",
    "shortcut_path",
    "distance_to_cells",
    "cumulative_length",
    "point_at_length",
    "project_onto_polyline",
    "taut_path",
]

SQRT2 = math.sqrt(2.0)


# -- shortest path ------------------------------------------------------------------------------
def grid_graph(free: np.ndarray, diagonal: bool = True, cell_cost: np.ndarray | None = None
               ) -> csr_matrix:
    """The grid graph of the free cells: node ``row·W + col``, edges between free neighbours.

    Parameters
    ----------
    free : ndarray (H, W) of bool
        True where the robot's centre may be.
    diagonal : bool
        8-connected (edge cost √2 for a diagonal step, allowed only when both orthogonal
        neighbours it cuts past are free) when True, 4-connected when False.
    cell_cost : ndarray (H, W) of float ≥ 0, optional
        Extra cost per unit length at each cell: an edge of length ℓ between cells a and b
        costs ``ℓ·(1 + (cell_cost[a] + cell_cost[b]) / 2)`` (the trapezoid rule along the
        step), e.g. :func:`formulations.clearance_paths.inflation_penalty` times a weight.
        None (or all zeros) gives the plain lengths.

    Returns
    -------
    scipy.sparse.csr_matrix (H·W, H·W)
        Symmetric edge costs in cells.
    """
    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    ids = np.arange(h * w).reshape(h, w)
    extra = None
    if cell_cost is not None:
        extra = np.asarray(cell_cost, dtype=float).reshape(-1)
        if extra.size != h * w or not np.all(np.isfinite(extra) & (extra >= 0)):
            raise ValueError(f"cell_cost must be a finite, non-negative {h}×{w} array")
    rows, cols, costs = [], [], []

    def add(mask, a, b, cost):
        rows.append(a[mask])
        cols.append(b[mask])
        c = np.full(int(mask.sum()), cost)
        if extra is not None:
            c = c * (1.0 + 0.5 * (extra[a[mask]] + extra[b[mask]]))
        costs.append(c)

    # Right and up neighbours (each undirected edge once; symmetrised below).
    add(free[:, :-1] & free[:, 1:], ids[:, :-1], ids[:, 1:], 1.0)
    add(free[:-1, :] & free[1:, :], ids[:-1, :], ids[1:, :], 1.0)
    if diagonal:
        ortho = free[:-1, :-1] & free[1:, 1:] & free[:-1, 1:] & free[1:, :-1]
        add(ortho, ids[:-1, :-1], ids[1:, 1:], SQRT2)   # ↗
        add(ortho, ids[:-1, 1:], ids[1:, :-1], SQRT2)   # ↖
    a, b, c = np.concatenate(rows), np.concatenate(cols), np.concatenate(costs)
    return csr_matrix((np.concatenate((c, c)), (np.concatenate((a, b)), np.concatenate((b, a)))),
                      shape=(h * w, h * w))


def shortest_grid_path(free: np.ndarray, start, goal, diagonal: bool = True,
                       cell_cost: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Shortest (or cheapest) path between two free cells of an 8-connected (or 4-connected)
    grid.

    Parameters
    ----------
    free : ndarray (H, W) of bool
    start, goal : (int, int)
        ``(row, col)`` of free cells.
    diagonal : bool
        See :func:`grid_graph`.
    cell_cost : ndarray (H, W), optional
        Extra cost per unit length (see :func:`grid_graph`); the path then minimises the
        weighted length.

    Returns
    -------
    cells : ndarray (k, 2) of int
        ``(row, col)`` from start to goal inclusive; shape (0, 2) when the goal is unreachable.
    length : float
        Path length in cells, weighted by ``cell_cost`` when given (inf when unreachable).

    Raises
    ------
    ValueError
        When start or goal is outside the grid or not free.

    Examples
    --------
    >>> free = np.ones((3, 3), dtype=bool)
    >>> cells, length = shortest_grid_path(free, (0, 0), (2, 2))
    >>> cells.tolist(), round(length, 6)
    ([[0, 0], [1, 1], [2, 2]], 2.828427)
    """
    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    for name, (r, c) in (("start", start), ("goal", goal)):
        if not (0 <= r < h and 0 <= c < w):
            raise ValueError(f"{name} cell {(r, c)} is outside the {h}×{w} grid")
        if not free[r, c]:
            raise ValueError(f"{name} cell {(r, c)} is not free")
    s, g = start[0] * w + start[1], goal[0] * w + goal[1]
    dist, pred = dijkstra(grid_graph(free, diagonal, cell_cost), indices=s,
                          return_predecessors=True)
    if not np.isfinite(dist[g]):
        return np.zeros((0, 2), dtype=int), math.inf
    chain = [g]
    while chain[-1] != s:  # walk the predecessor tree back (path length, not a hot loop)
        chain.append(int(pred[chain[-1]]))
    nodes = np.array(chain[::-1])
    return np.stack((nodes // w, nodes % w), axis=1), float(dist[g])


# -- cell traversal, line of sight, shortcutting ------------------------------------------------
def traverse_cells(a: np.ndarray, b: np.ndarray, *, vertex_cells: bool = False
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every cell each segment ``a[i] → b[i]`` passes through, in order (exact grid traversal).

    A segment changes cell each time it crosses a grid line ``u = k`` or ``v = k``; the crossing
    parameters are computed in closed form for all segments at once and merged by sorting, so
    the sequence is exact (no sampling). A crossing exactly through a grid vertex goes
    straight to the diagonal cell: the cells that touch the segment only at that vertex hold
    none of its length and are not listed (the start cell, ``floor(a)``, always is). With
    ``vertex_cells=True`` one of them is listed there, so that the cells form a chain of
    4-neighbours: what rasterising a wall of no thickness needs, so that no segment or
    8-connected move slips through the chain at a vertex.

    Parameters
    ----------
    a, b : ndarray (m, 2)
        Segment ends in grid units.
    vertex_cells : bool
        At a crossing through a grid vertex, also list one of the cells touching the segment
        only there (a 4-connected chain; see above).

    Returns
    -------
    cells : ndarray (m, K, 2) of int
        ``(row, col)`` of the k-th cell entered by each segment (the first is the start cell).
    t_enter : ndarray (m, K)
        Segment parameter in [0, 1] at which each cell is entered (0 for the start cell).
    valid : ndarray (m, K) of bool
        False for padding beyond a segment's last cell.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    d = b - a
    start = np.floor(a).astype(int)
    n_cross = np.abs(np.floor(b).astype(int) - start)                      # (m, 2)
    k_max = int(n_cross.max(initial=0))
    j = np.arange(k_max)[None, :, None]                                    # (1, K, 1)
    step = np.sign(d).astype(int)                                          # (m, 2)
    # Grid lines crossed, in order: floor(a)+1+j going up, floor(a)-j going down.
    line = np.where(step[:, None] > 0, start[:, None] + 1 + j, start[:, None] - j)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (line - a[:, None]) / d[:, None]                               # (m, K, 2)
    t = np.where(j < n_cross[:, None], t, np.inf)
    t_all = np.concatenate((t[..., 0], t[..., 1]), axis=1)                 # u events, v events
    axis = np.concatenate((np.zeros((len(a), k_max), int), np.ones((len(a), k_max), int)), axis=1)
    order = np.argsort(t_all, axis=1, kind="stable")
    t_sorted = np.take_along_axis(t_all, order, axis=1)
    ax_sorted = np.take_along_axis(axis, order, axis=1)
    moves = np.zeros(t_sorted.shape + (2,), dtype=int)                     # (du, dv) per event
    rows_ = np.arange(len(a))[:, None]
    moves[..., 0] = np.where(ax_sorted == 0, step[rows_, 0], 0)
    moves[..., 1] = np.where(ax_sorted == 1, step[rows_, 1], 0)
    moves = np.where(np.isfinite(t_sorted)[..., None], moves, 0)
    uv = start[:, None] + np.concatenate((np.zeros((len(a), 1, 2), int),
                                          np.cumsum(moves, axis=1)), axis=1)
    t_enter = np.concatenate((np.zeros((len(a), 1)), t_sorted), axis=1)
    valid = np.isfinite(t_enter)
    # A cell entered and left at the same parameter (two crossings through one vertex) is
    # touched at that vertex only: drop it, as _entered_cells never lists it.
    if not vertex_cells:
        valid[:, 1:-1] &= t_enter[:, 1:-1] != t_enter[:, 2:]
    cells = uv[..., ::-1]                                                  # (u, v) -> (row, col)
    return cells, np.where(valid, t_enter, np.inf), valid


def _entered_cells(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cells entered at each grid-line crossing of the segments ``a[i] → b[i]``, unordered.

    The same crossings as :func:`traverse_cells`, but each entered cell is read off the
    crossing point directly instead of by ordering the crossings, which is all a first-hit or
    any-hit query needs. Returns cells (m, 2K, 2) ``(row, col)``, their entry parameters
    t ∈ [0, 1] (m, 2K) and a validity mask; the start cells are not included.
    """
    d = b - a
    start = np.floor(a).astype(int)
    n_cross = np.abs(np.floor(b).astype(int) - start)
    k_max = int(n_cross.max(initial=0))
    j = np.arange(k_max)[None, :, None]
    up = d[:, None] > 0                                                     # (m, 1, 2)
    line = np.where(up, start[:, None] + 1 + j, start[:, None] - j)        # (m, K, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (line - a[:, None]) / d[:, None]
    valid = j < n_cross[:, None]
    t = np.where(valid, t, np.inf)
    entered = line - ~up                                    # the cell past the line crossed
    # Crossing a u-line enters column `entered[..., 0]` at the row the segment is in just
    # after the crossing point, and a v-line row `entered[..., 1]` at that column: through a
    # vertex (the point on both lines) that is the diagonal cell, never one touched at the
    # vertex only, so both crossings name the same cell.
    with np.errstate(invalid="ignore"):
        v_u = a[:, None, 1] + np.where(valid[..., 0], t[..., 0], 0) * d[:, None, 1]
        u_v = a[:, None, 0] + np.where(valid[..., 1], t[..., 1], 0) * d[:, None, 0]
        row_u = np.where(d[:, None, 1] < 0, np.ceil(v_u) - 1, np.floor(v_u))
        col_v = np.where(d[:, None, 0] < 0, np.ceil(u_v) - 1, np.floor(u_v))
    rows = np.concatenate((row_u.astype(int), entered[..., 1]), axis=1)
    cols = np.concatenate((entered[..., 0], col_v.astype(int)), axis=1)
    t_all = np.concatenate((t[..., 0], t[..., 1]), axis=1)
    return np.stack((rows, cols), axis=-1), t_all, np.isfinite(t_all)


def _lookup(grid: np.ndarray, cells: np.ndarray, outside: bool) -> np.ndarray:
    h, w = grid.shape
    r, c = cells[..., 0], cells[..., 1]
    inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
    return np.where(inside, grid[np.clip(r, 0, h - 1), np.clip(c, 0, w - 1)], outside)


def segments_minimum(values: np.ndarray, a: np.ndarray, b: np.ndarray,
                     outside: float = -math.inf) -> np.ndarray:
    """The smallest of ``values[cell]`` over the cells each segment ``a[i] → b[i]`` (grid
    units) passes through (``outside`` for cells off the grid), shape (m,)."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    values = np.asarray(values, dtype=float)
    cells, _, valid = _entered_cells(a, b)
    first = _lookup(values, np.floor(a).astype(int)[:, ::-1], outside=outside)
    entered = np.where(valid, _lookup(values, cells, outside=outside), math.inf)
    return np.minimum(first, entered.min(axis=1, initial=math.inf))


def segments_free(free: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """True for each segment ``a[i] → b[i]`` (grid units) that passes through free cells only
    (cells outside the grid count as occupied)."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    free = np.asarray(free, dtype=bool)
    cells, _, valid = _entered_cells(a, b)
    start_ok = _lookup(free, np.floor(a).astype(int)[:, ::-1], outside=False)
    return start_ok & np.all(_lookup(free, cells, outside=False) | ~valid, axis=1)


def shortcut_path(free: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Line-of-sight shortcutting: from each kept vertex, jump to the farthest later vertex
    whose straight segment crosses free cells only.

    The result keeps the first and last points, is never longer than the input (triangle
    inequality) and every one of its segments is collision-free on ``free``.

    Parameters
    ----------
    free : ndarray (H, W) of bool
    points : ndarray (k, 2)
        Path vertices in grid units (e.g. the centres of :func:`shortest_grid_path`'s cells).

    Returns
    -------
    ndarray (k', 2), k' ≤ k
    """
    points = np.asarray(points, dtype=float)
    if len(points) <= 2:
        return points.copy()
    kept = [0]
    while kept[-1] < len(points) - 1:  # one iteration per kept vertex; the test is vectorised
        i = kept[-1]
        later = np.arange(i + 1, len(points))
        ok = segments_free(free, np.repeat(points[i][None], later.size, axis=0), points[later])
        ok[0] = True  # consecutive vertices of a grid path are always connected
        kept.append(int(later[np.flatnonzero(ok)[-1]]))
    return points[kept]


def distance_to_cells(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point to each cell's square, grid units (0 inside).

    Parameters
    ----------
    points : ndarray (P, 2)
        ``(u, v)`` grid units.
    cells : ndarray (C, 2) of int
        ``(row, col)``.

    Returns
    -------
    ndarray (P, C)
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    centres = np.asarray(cells, dtype=float).reshape(-1, 2)[:, ::-1] + 0.5
    gap = np.maximum(np.abs(points[:, None] - centres[None]) - 0.5, 0.0)
    return np.hypot(gap[..., 0], gap[..., 1])


# -- polylines ----------------------------------------------------------------------------------
def cumulative_length(points: np.ndarray) -> np.ndarray:
    """Arc length at each vertex of a polyline, shape (k,), starting at 0."""
    points = np.asarray(points, dtype=float)
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return np.concatenate(([0.0], np.cumsum(seg)))


def point_at_length(points: np.ndarray, s) -> np.ndarray:
    """The point(s) at arc length ``s`` along a polyline (clamped to its ends)."""
    points = np.asarray(points, dtype=float)
    cum = cumulative_length(points)
    s = np.clip(np.asarray(s, dtype=float), 0.0, cum[-1])
    return np.stack([np.interp(s, cum, points[:, 0]), np.interp(s, cum, points[:, 1])], axis=-1)


def project_onto_polyline(points: np.ndarray, p):
    """Closest point of a polyline to ``p``: its arc length and the distance to it.

    Parameters
    ----------
    points : ndarray (k, 2), k ≥ 1
    p : (float, float) or ndarray (n, 2)
        One point, or many (projected all at once).

    Returns
    -------
    s : float or ndarray (n,)
        Arc length of the closest point.
    distance : float or ndarray (n,)
    """
    points = np.asarray(points, dtype=float)
    p = np.asarray(p, dtype=float)
    q = p.reshape(-1, 2)
    if len(points) == 1:
        s, dist = np.zeros(len(q)), np.hypot(*(q - points[0]).T)
    else:
        a, seg = points[:-1], np.diff(points, axis=0)
        length2 = np.sum(seg**2, axis=1)
        frac = np.sum((q[:, None] - a[None]) * seg[None], axis=2) / np.where(length2 > 0,
                                                                              length2, 1.0)
        frac = np.clip(frac, 0.0, 1.0)                                    # (n, k-1)
        gap = a[None] + frac[..., None] * seg[None] - q[:, None]
        d_all = np.hypot(gap[..., 0], gap[..., 1])
        i = np.argmin(d_all, axis=1)
        rows = np.arange(len(q))
        s = cumulative_length(points)[i] + frac[rows, i] * np.sqrt(length2[i])
        dist = d_all[rows, i]
    if p.ndim == 1:
        return float(s[0]), float(dist[0])
    return s, dist


def taut_path(free: np.ndarray, points: np.ndarray, max_iterations: int = 8,
              tol: float = 1e-6) -> np.ndarray:
    """Pull a collision-free polyline taut: subdivide it into pieces of at most one cell and
    shortcut it again (:func:`shortcut_path`), until its length stops decreasing.

    Shortcutting alone may only jump between the vertices it is given, and greedily to the
    farthest visible one, so an 8-connected grid path comes out a few per cent longer than
    the shortest path of its homotopy class (2.6 % round a disc). Subdividing lets the next
    pass cut the corners between vertices, and the passes alternate in direction (goal to
    start every other time) so that a greedy jump that was too far one way is undone from
    the other end. The result keeps both ends, is never longer than the input and every
    segment is free.

    Parameters
    ----------
    free : ndarray (H, W) of bool
    points : ndarray (k, 2)
        A collision-free polyline in grid units (e.g. :func:`shortcut_path`'s output).
    max_iterations : int
    tol : float
        Stop after two passes in a row that shorten the path by less than this, grid units.
    """
    path = np.asarray(points, dtype=float)
    length = cumulative_length(path)[-1]
    stalled = 0
    for i in range(max_iterations):
        seg = np.diff(path, axis=0)
        pieces = np.maximum(1, np.ceil(np.linalg.norm(seg, axis=1))).astype(int)
        owner = np.repeat(np.arange(len(seg)), pieces)
        frac = (np.arange(owner.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)) \
            / np.repeat(pieces, pieces)
        dense = np.vstack((path[owner] + frac[:, None] * seg[owner], path[-1:]))
        shorter = shortcut_path(free, dense[::-1])[::-1] if i % 2 else shortcut_path(free, dense)
        new = cumulative_length(shorter)[-1]
        # a pass may gain little and the next a lot (it cuts the corners the last one made),
        # so stop after two passes without gain
        stalled = stalled + 1 if new > length - tol else 0
        if new < length:
            path, length = shorter, new
        if stalled >= 2:
            break
    return path
