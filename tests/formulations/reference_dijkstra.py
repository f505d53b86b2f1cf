"""A plain heapq Dijkstra on the 8-connected grid, independent of scipy: the reference the
grid-path tests compare :func:`formulations.grid_paths.shortest_grid_path` against."""

from __future__ import annotations

import heapq
import math

SQ2 = math.sqrt(2.0)


def reference_length(free, start, goal, cost=None) -> float:
    """Length of the shortest 8-connected path from ``start`` to ``goal`` (row, col) over the
    free cells, no corner cutting; with ``cost`` (per cell) each step of length ℓ between
    cells a and b costs ℓ·(1 + (c_a + c_b)/2). inf when the goal cannot be reached."""
    h, w = free.shape
    best = {start: 0.0}
    queue = [(0.0, start)]
    while queue:
        d, (r, c) = heapq.heappop(queue)
        if (r, c) == goal:
            return d
        if d > best[(r, c)]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                rr, cc = r + dr, c + dc
                if (dr, dc) == (0, 0) or not (0 <= rr < h and 0 <= cc < w) or not free[rr, cc]:
                    continue
                if dr and dc and not (free[r + dr, c] and free[r, c + dc]):
                    continue  # no corner cutting
                step = SQ2 if dr and dc else 1.0
                if cost is not None:
                    step *= 1 + 0.5 * (cost[r, c] + cost[rr, cc])
                if d + step < best.get((rr, cc), math.inf):
                    best[(rr, cc)] = d + step
                    heapq.heappush(queue, (d + step, (rr, cc)))
    return math.inf
