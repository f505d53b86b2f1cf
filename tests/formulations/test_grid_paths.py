"""Grid geometry: shortest paths against hand-checked lengths and an independent Dijkstra,
exact cell traversal, line-of-sight shortcutting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from formulations.grid_paths import (cumulative_length, distance_to_cells, point_at_length,
                                     project_onto_polyline, segments_free, shortcut_path,
                                     shortest_grid_path, traverse_cells)

from .reference_dijkstra import reference_length

SQ2 = math.sqrt(2.0)


def _valid_path(free, cells):
    steps = np.abs(np.diff(cells, axis=0))
    assert np.all(steps.max(axis=1) == 1), "consecutive cells are 8-neighbours"
    assert np.all(free[cells[:, 0], cells[:, 1]]), "every cell on the path is free"
    for (r, c), (dr, dc) in zip(cells[:-1], np.diff(cells, axis=0)):
        if dr and dc:
            assert free[r + dr, c] and free[r, c + dc], "no corner cutting"


# -- shortest paths: known answers --------------------------------------------------------------

@pytest.mark.parametrize("start, goal, length", [
    ((0, 0), (0, 9), 9.0),                      # straight along a row
    ((0, 0), (4, 4), 4 * SQ2),                  # pure diagonal
    ((0, 0), (2, 9), 7 + 2 * SQ2),              # 2 diagonal + 7 straight
], ids=["straight", "diagonal", "mixed"])
def test_open_grid_lengths(start, goal, length):
    free = np.ones((5, 10), bool)
    cells, got = shortest_grid_path(free, start, goal)
    assert got == pytest.approx(length)
    assert tuple(cells[0]) == start and tuple(cells[-1]) == goal
    _valid_path(free, cells)


def test_corridor_between_walls_is_straight():
    free = np.zeros((3, 12), bool)
    free[1] = True                               # a one-cell-wide corridor
    cells, length = shortest_grid_path(free, (1, 0), (1, 11))
    assert length == 11.0
    assert np.all(cells[:, 0] == 1)


def test_wall_with_one_gap():
    # Row 2 is a wall except column 4: from (0,0) to (4,0) the path must go through (2,4):
    # (0,0)->(1,3): 3 straight... hand count: 3 + √2 to (1,4), 2 down to (3,4), √2 + 3 back.
    free = np.ones((5, 5), bool)
    free[2, :4] = False
    cells, length = shortest_grid_path(free, (0, 0), (4, 0))
    assert length == pytest.approx(8 + 2 * SQ2)
    assert [2, 4] in cells.tolist()
    _valid_path(free, cells)


def test_no_corner_cutting_between_diagonal_blocks():
    free = np.ones((2, 2), bool)
    free[0, 1] = free[1, 0] = False              # (0,0) and (1,1) touch only at a corner
    cells, length = shortest_grid_path(free, (0, 0), (1, 1))
    assert length == math.inf and cells.shape == (0, 2)


def test_four_connected_option():
    free = np.ones((4, 4), bool)
    _, length = shortest_grid_path(free, (0, 0), (3, 3), diagonal=False)
    assert length == 6.0


def test_unreachable_goal_gives_inf():
    free = np.ones((5, 5), bool)
    free[:, 2] = False
    cells, length = shortest_grid_path(free, (0, 0), (0, 4))
    assert math.isinf(length) and len(cells) == 0


@pytest.mark.parametrize("start, goal, match", [
    ((0, 0), (9, 9), "goal cell .* outside"),
    ((1, 1), (0, 0), "start cell .* not free"),
])
def test_bad_endpoints_raise(start, goal, match):
    free = np.ones((3, 3), bool)
    free[1, 1] = False
    with pytest.raises(ValueError, match=match):
        shortest_grid_path(free, start, goal)


@settings(max_examples=40)
@given(seed=st.integers(0, 10_000), density=st.floats(0.0, 0.4))
def test_random_grids_match_reference_dijkstra(seed, density):
    rng = np.random.default_rng(seed)
    free = rng.random((8, 9)) >= density
    free[0, 0] = free[7, 8] = True
    cells, length = shortest_grid_path(free, (0, 0), (7, 8))
    assert length == pytest.approx(reference_length(free, (0, 0), (7, 8)))
    if math.isfinite(length):
        _valid_path(free, cells)
        steps = np.abs(np.diff(cells, axis=0)).sum(axis=1)
        assert length == pytest.approx(np.where(steps == 2, SQ2, 1.0).sum())


# -- traversal and line of sight ----------------------------------------------------------------

def test_traverse_cells_hand_checked():
    cells, t, valid = traverse_cells(np.array([[0.5, 0.5]]), np.array([[3.5, 1.25]]))
    # u crosses 1, 2, 3 at t = 1/6, 1/2, 5/6; v crosses 1 at t = 2/3.
    assert cells[0][valid[0]].tolist() == [[0, 0], [0, 1], [0, 2], [1, 2], [1, 3]]
    np.testing.assert_allclose(t[0][valid[0]], [0, 1 / 6, 1 / 2, 2 / 3, 5 / 6])


@settings(max_examples=50)
@given(a=st.tuples(st.floats(0.01, 9.99), st.floats(0.01, 9.99)),
       b=st.tuples(st.floats(0.01, 9.99), st.floats(0.01, 9.99)))
@example(a=(1.0, 1.0), b=(2.0, 2.0))          # through grid vertices (found by hypothesis)
def test_traversal_covers_dense_samples(a, b):
    """Every point sampled along the segment lies in a listed cell, and the list is a chain of
    4-neighbours except through a grid vertex, where it steps to the diagonal cell."""
    a, b = np.array(a), np.array(b)
    cells, t, valid = traverse_cells(a[None], b[None])
    listed = {tuple(c) for c in cells[0][valid[0]]}
    s = np.linspace(0, 1, 2001)[:, None]
    sampled = {tuple(c) for c in np.floor(a + s * (b - a)).astype(int)[:, ::-1]}
    assert sampled <= listed
    chain, t_chain = cells[0][valid[0]], t[0][valid[0]]
    step = np.abs(np.diff(chain, axis=0)).sum(axis=1)
    at = a + t_chain[1:, None] * (b - a)          # where each later cell is entered
    on_vertex = np.all(np.isclose(at, np.round(at), atol=1e-9), axis=1)
    assert np.all((step == 1) | ((step == 2) & on_vertex))


def test_vertex_cells_make_a_four_connected_chain():
    a, b = np.array([[0.5, 0.5]]), np.array([[2.5, 2.5]])       # through vertices (1, 1), (2, 2)
    cells, _, valid = traverse_cells(a, b)
    assert cells[0][valid[0]].tolist() == [[0, 0], [1, 1], [2, 2]]
    cells, _, valid = traverse_cells(a, b, vertex_cells=True)
    chain = cells[0][valid[0]]
    assert len(chain) == 5 and np.all(np.abs(np.diff(chain, axis=0)).sum(axis=1) == 1)


def test_segments_free_and_shortcut():
    free = np.ones((5, 5), bool)
    free[2, :4] = False
    a = np.array([[0.5, 0.5], [0.5, 0.5]])
    b = np.array([[4.5, 0.5], [0.5, 4.5]])
    assert segments_free(free, a, b).tolist() == [True, False]
    cells, _ = shortest_grid_path(free, (0, 0), (4, 0))
    pts = cells[:, ::-1] + 0.5
    short = shortcut_path(free, pts)
    assert np.array_equal(short[0], pts[0]) and np.array_equal(short[-1], pts[-1])
    assert len(short) < len(pts)
    assert cumulative_length(short)[-1] <= cumulative_length(pts)[-1] + 1e-12
    assert segments_free(free, short[:-1], short[1:]).all()


# -- ray casting -------------------------------------------------------------------------------

def test_distance_to_cells():
    d = distance_to_cells(np.array([[0.5, 0.5], [3.0, 0.5], [3.0, 3.0]]), np.array([[0, 1]]))
    # cell (0, 1) covers u ∈ [1, 2], v ∈ [0, 1]
    np.testing.assert_allclose(d[:, 0], [0.5, 1.0, math.hypot(1.0, 2.0)])


def test_polyline_helpers():
    pts = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    np.testing.assert_allclose(cumulative_length(pts), [0, 3, 7])
    np.testing.assert_allclose(point_at_length(pts, [1.0, 5.0, 99.0]), [[1, 0], [3, 2], [3, 4]])
    s, dist = project_onto_polyline(pts, (4.0, 1.0))
    assert (s, dist) == pytest.approx((4.0, 1.0))
    s, dist = project_onto_polyline(pts, np.array([[4.0, 1.0], [-1.0, 0.0], [1.0, -2.0]]))
    np.testing.assert_allclose(s, [4.0, 0.0, 1.0])
    np.testing.assert_allclose(dist, [1.0, 1.0, 2.0])


def test_taut_path_approaches_the_shortest_path_round_a_disc():
    from formulations.grid_paths import (cumulative_length, segments_free, shortcut_path,
                                         shortest_grid_path, taut_path)

    # a disc of radius 50 cells centred 250 cells ahead: tangents and arc, in grid units
    h, w = 300, 600
    v, u = np.mgrid[0:h, 0:w] + 0.5
    free = np.hypot(u - 300.0, v - 150.0) > 50.0
    cells, _ = shortest_grid_path(free, (150, 50), (150, 549))
    pts = np.vstack(([50.0, 150.5], cells[:, ::-1] + 0.5, [549.0, 150.5]))
    rough = shortcut_path(free, pts)
    taut = taut_path(free, rough)
    exact = 2 * np.sqrt(250.0 ** 2 - 50.0 ** 2) + 50.0 * (np.pi - 2 * np.arccos(50 / 250))
    assert cumulative_length(taut)[-1] <= cumulative_length(rough)[-1]
    assert abs(cumulative_length(taut)[-1] - exact) < 1.5          # within 1.5 cells of 510
    assert np.all(segments_free(free, taut[:-1], taut[1:]))
    np.testing.assert_array_equal(taut[[0, -1]], rough[[0, -1]])
