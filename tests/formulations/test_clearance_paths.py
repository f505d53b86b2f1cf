"""Clearance-aware grid paths against independent truth: a corridor is followed along its
centre line, a gap between two discs is crossed at its midpoint, the path never comes closer
than the inflation, and with w = 0 it is the shortest path; the weighted Dijkstra against a
plain heapq one; the clearance-keeping shortcut's guarantees."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formulations.clearance_paths import (cell_distance_field, clearance_shortcut,
                                          inflation_penalty)
from formulations.grid_paths import (cumulative_length, point_at_length, segments_free,
                                     shortcut_path, shortest_grid_path)

from .reference_dijkstra import reference_length

SQ2 = math.sqrt(2.0)


def _centres(h, w):
    rows, cols = np.mgrid[0:h, 0:w]
    return np.stack((cols + 0.5, rows + 0.5), axis=-1)            # (u, v) of every cell


def _disc_gaps(h, w, discs):
    """Exact distance from every cell centre to the nearest disc's surface, grid units."""
    c = _centres(h, w)
    return np.min([np.hypot(*(c - (u, v)).transpose(2, 0, 1)) - r for u, v, r in discs], axis=0)


# -- the penalty and the distance field ----------------------------------------------------------
def test_penalty_is_one_at_the_inflation_and_fades_to_zero_at_the_preferred_gap():
    g = np.array([-1.0, 0.0, 0.1, 0.2, 0.3, 0.5])
    p = inflation_penalty(g, 0.3)
    np.testing.assert_allclose(p, [1.0, 1.0, (2 / 3) ** 2, (1 / 3) ** 2, 0.0, 0.0])
    inner = inflation_penalty(np.linspace(0, 0.3, 50), 0.3)
    assert np.all(np.diff(inner) < 0)                               # strictly decreasing
    with pytest.raises(ValueError, match="preferred"):
        inflation_penalty(g, 0.0)


def test_distance_field_brackets_the_distance_to_the_occupied_squares():
    rng = np.random.default_rng(3)
    occ = rng.random((17, 23)) < 0.08
    d = cell_distance_field(occ)
    c = _centres(*occ.shape).reshape(-1, 2)
    sq = np.argwhere(occ)[:, ::-1] + 0.5                            # occupied squares' centres
    gap = np.maximum(np.abs(c[:, None] - sq[None]) - 0.5, 0.0)
    truth = np.hypot(gap[..., 0], gap[..., 1]).min(axis=1).reshape(occ.shape)
    assert np.all(d[occ] == 0)
    assert np.all(d >= truth - 1e-12) and np.all(d <= truth + (SQ2 - 1) / 2 + 1e-12)
    assert np.isinf(cell_distance_field(np.zeros((3, 3), bool))).all()


# -- the path ---------------------------------------------------------------------------------
def test_corridor_is_followed_along_its_centre_line():
    # free rows 1 … 19 between walls at rows 0 and 20: the centre line is row 10; start and goal
    # lie near the lower wall, where the shortest path stays
    occ = np.zeros((21, 60), bool)
    occ[[0, 20]] = True
    gaps = cell_distance_field(occ)
    cost = 4.0 * inflation_penalty(gaps, 20.0)
    cells, _ = shortest_grid_path(~occ, (3, 2), (3, 57), cell_cost=cost)
    middle = cells[(cells[:, 1] >= 20) & (cells[:, 1] <= 40)]
    assert len(middle) and np.all(middle[:, 0] == 10)
    plain, length = shortest_grid_path(~occ, (3, 2), (3, 57))
    assert length == pytest.approx(55.0) and np.all(plain[:, 0] == 3)


def test_gap_between_two_discs_is_crossed_at_its_midpoint():
    # two discs closing the map from below and above, leaving a gap round v = 20.5 at u = 30.5;
    # start and goal near the lower disc's side, where the shortest path grazes its top
    h, w = 41, 61
    discs = [(30.5, 5.5, 12.0), (30.5, 35.5, 12.0)]
    gaps = _disc_gaps(h, w, discs)                      # inflation 0: the discs are the C-space
    free = gaps > SQ2 / 2                               # every point of a free cell is clear
    cost = 4.0 * inflation_penalty(gaps, 10.0)
    cells, _ = shortest_grid_path(free, (5, 2), (5, 58), cell_cost=cost)
    uv = np.vstack((cells[:, ::-1] + 0.5))
    path = clearance_shortcut(free, gaps, uv, 10.0)
    # where the polyline crosses u = 30.5
    i = int(np.flatnonzero((path[:-1, 0] <= 30.5) & (path[1:, 0] >= 30.5))[0])
    t = (30.5 - path[i, 0]) / (path[i + 1, 0] - path[i, 0])
    assert path[i, 1] + t * (path[i + 1, 1] - path[i, 1]) == pytest.approx(20.5, abs=1e-9)
    plain, _ = shortest_grid_path(free, (5, 2), (5, 58))
    assert plain[plain[:, 1] == 30, 0].min() < 20        # the shortest one hugs the lower disc


def test_weighted_dijkstra_matches_an_independent_one():
    rng = np.random.default_rng(7)
    for _ in range(5):
        free = rng.random((12, 15)) > 0.25
        free[0, 0] = free[-1, -1] = True
        cost = rng.uniform(0, 3, free.shape)
        cells, length = shortest_grid_path(free, (0, 0), (11, 14), cell_cost=cost)
        ref = reference_length(free, (0, 0), (11, 14), cost)
        assert length == pytest.approx(ref) if math.isfinite(ref) else math.isinf(length)
        if len(cells):   # the returned cells realise the returned cost
            d = np.diff(cells, axis=0)
            step = np.where(np.abs(d).sum(1) == 2, SQ2, 1.0)
            c = cost[cells[:, 0], cells[:, 1]]
            assert np.sum(step * (1 + 0.5 * (c[:-1] + c[1:]))) == pytest.approx(length)


def test_zero_weight_is_the_shortest_path():
    rng = np.random.default_rng(11)
    free = rng.random((20, 25)) > 0.2
    free[1, 1] = free[18, 23] = True
    a = shortest_grid_path(free, (1, 1), (18, 23))
    b = shortest_grid_path(free, (1, 1), (18, 23), cell_cost=np.zeros(free.shape))
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]
    with pytest.raises(ValueError, match="cell_cost"):
        shortest_grid_path(free, (1, 1), (18, 23), cell_cost=-np.ones(free.shape))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), inflation=st.floats(0.5, 3.0))
def test_path_never_comes_closer_than_the_inflation(seed, inflation):
    """Random disc fields: the clearance-aware path, shortcut, sampled densely, keeps every
    disc at least ``inflation`` away (exact geometry), and is no shorter than the shortest
    path on the same grid (which it equals in length when w = 0)."""
    rng = np.random.default_rng(seed)
    h, w = 30, 40
    discs = [(u, v, r) for u, v, r in zip(rng.uniform(8, 32, 8), rng.uniform(0, 30, 8),
                                          rng.uniform(1, 3, 8))]
    dist = _disc_gaps(h, w, discs)
    free = dist > inflation + SQ2 / 2                   # the whole cell keeps the inflation
    start, goal = (15, 1), (15, 38)
    if not (free[start] and free[goal]):
        return
    gaps = dist - inflation
    cells, cost = shortest_grid_path(free, start, goal, cell_cost=4 * inflation_penalty(gaps, 4.0))
    if not math.isfinite(cost):
        return
    path = clearance_shortcut(free, gaps, cells[:, ::-1] + 0.5, 4.0)
    assert segments_free(free, path[:-1], path[1:]).all()
    pts = point_at_length(path, np.linspace(0, cumulative_length(path)[-1], 3000))
    truth = np.min([np.hypot(*(pts - (u, v)).T) - r for u, v, r in discs], axis=0)
    assert truth.min() >= inflation - 1e-9
    plain, length = shortest_grid_path(free, start, goal)
    assert cumulative_length(cells[:, ::-1] + 0.5)[-1] >= length - 1e-9


def test_clearance_shortcut_keeps_the_clearance_it_replaces():
    h, w = 41, 61
    discs = [(30.5, 5.5, 12.0), (30.5, 35.5, 12.0), (15.5, 22.0, 3.0)]
    gaps = _disc_gaps(h, w, discs)
    free = gaps > SQ2 / 2
    cells, _ = shortest_grid_path(free, (5, 2), (5, 58), cell_cost=4 * inflation_penalty(gaps, 8.0))
    uv = cells[:, ::-1] + 0.5
    path = clearance_shortcut(free, gaps, uv, 8.0)
    assert np.allclose(path[0], uv[0]) and np.allclose(path[-1], uv[-1])
    assert cumulative_length(path)[-1] <= cumulative_length(uv)[-1] + 1e-9
    assert segments_free(free, path[:-1], path[1:]).all()
    # sampled finely, the shortcut path's smallest gap is no less than the grid path's (capped
    # at preferred), to within the cell sampling of the test (half a cell's diagonal)
    def sampled_min(p):
        q = point_at_length(p, np.linspace(0, cumulative_length(p)[-1], 4000))
        return np.min([np.hypot(*(q - (u, v)).T) - r for u, v, r in discs])
    assert sampled_min(path) >= min(8.0, sampled_min(uv)) - SQ2 / 2
    # plain line-of-sight shortcutting pulls the same path against the discs
    assert sampled_min(shortcut_path(free, uv)) < sampled_min(path) - 1.0
    # with max_length every jump stays within reach along the path
    short = clearance_shortcut(free, gaps, uv, 8.0, max_length=10.0)
    assert segments_free(free, short[:-1], short[1:]).all()
    assert cumulative_length(short)[-1] <= cumulative_length(uv)[-1] + 1e-9


def test_a_straight_run_longer_than_max_length_is_one_segment():
    free = np.ones((5, 100), bool)
    uv = np.stack((np.arange(100) + 0.5, np.full(100, 2.5)), axis=1)
    out = clearance_shortcut(free, np.full(free.shape, 9.0), uv, 3.0, max_length=10.0)
    np.testing.assert_allclose(out, uv[[0, -1]])
