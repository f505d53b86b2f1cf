"""Ray casting against hand-checked distances, the ordered cell traversal and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from formulations.grid_paths import segments_free, traverse_cells
from formulations.ray_casting import ray_cast_circles, ray_cast_grid


def test_ray_cast_grid_hand_checked():
    occ = np.zeros((10, 10), bool)
    occ[:, 7] = True                             # a wall at u ∈ [7, 8)
    d = np.array([[1.0, 0.0], [-1.0, 0.0], [math.cos(0.5), math.sin(0.5)]])
    r = ray_cast_grid(occ, (2.5, 3.5), d, 20.0)
    assert r[0] == pytest.approx(4.5)
    assert math.isinf(r[1])                      # leaves the grid, no return
    assert r[2] == pytest.approx(4.5 / math.cos(0.5))
    assert ray_cast_grid(occ, (2.5, 3.5), d[:1], 4.0)[0] == math.inf  # beyond range


@settings(max_examples=40)
@given(seed=st.integers(0, 10_000), origin=st.tuples(st.floats(0.0, 11.99), st.floats(0.0, 9.99)))
@example(seed=10, origin=(6.0, 2.0))        # an origin on a grid vertex (found by hypothesis)
def test_ray_cast_and_line_of_sight_agree_with_the_ordered_traversal(seed, origin):
    """First hits and free segments from the fast crossing lookup equal those read off the
    ordered traversal (two independent constructions of the crossed cells)."""
    rng = np.random.default_rng(seed)
    occ = rng.random((10, 12)) < 0.15
    ang = rng.uniform(-math.pi, math.pi, 16)
    d = np.stack((np.cos(ang), np.sin(ang)), axis=1)
    a = np.broadcast_to(np.array(origin), d.shape)
    cells, t, valid = traverse_cells(a, a + 6.0 * d)
    h, w = occ.shape
    inside = (cells[..., 0] >= 0) & (cells[..., 0] < h) & (cells[..., 1] >= 0) & (cells[..., 1] < w)
    hit = valid & inside & occ[np.clip(cells[..., 0], 0, h - 1), np.clip(cells[..., 1], 0, w - 1)]
    expected = np.where(hit, t, np.inf).min(axis=1) * 6.0
    # The documented rule for the origin's own cell (u ∈ [col, col + 1), v ∈ [row, row + 1)):
    # occupied, every ray returns 0, also a ray that leaves it at once from a cell boundary
    # (where the traversal does not list the cell it starts on the edge of).
    col, row = int(math.floor(origin[0])), int(math.floor(origin[1]))
    if 0 <= row < h and 0 <= col < w and occ[row, col]:
        expected = np.zeros_like(expected)
    np.testing.assert_allclose(ray_cast_grid(occ, origin, d, 6.0), expected)
    free_expected = ~np.any(valid & ~(inside & ~occ[np.clip(cells[..., 0], 0, h - 1),
                                                      np.clip(cells[..., 1], 0, w - 1)]), axis=1)
    assert segments_free(~occ, a, a + 6.0 * d).tolist() == free_expected.tolist()


def test_a_ray_through_a_grid_vertex_skips_the_cells_touching_it_only_there():
    # From the vertex (6, 2) down-left into cell (row 1, col 5): cells (1, 6) and (2, 5)
    # touch the ray only at the vertex, so neither blocks it; nor do they mid-ray.
    occ = np.zeros((10, 12), bool)
    occ[1, 6] = occ[2, 5] = True
    d = np.array([[-math.sqrt(0.5), -math.sqrt(0.5)], [-0.6, -0.8]])
    assert np.isinf(ray_cast_grid(occ, (6.0, 2.0), d, 1.0)).all()
    assert segments_free(~occ, np.array([[6.0, 2.0], [4.5, 0.5]]),
                         np.array([[5.5, 1.5], [7.5, 3.5]])).tolist() == [True, True]
    cells, _, valid = traverse_cells(np.array([[4.5, 0.5]]), np.array([[7.5, 3.5]]))
    assert cells[0][valid[0]].tolist() == [[0, 4], [1, 5], [2, 6], [3, 7]]
    occ[1, 5] = True                            # the diagonal cell itself does block
    assert ray_cast_grid(occ, (6.0, 2.0), d[:1], 1.0)[0] == pytest.approx(0.0)


def test_ray_cast_circles_closed_form():
    d = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    r = ray_cast_circles((0.0, 0.0), d, np.array([[3.0, 0.0], [0.0, 5.0]]), np.array([1.0, 2.0]))
    np.testing.assert_allclose(r, [2.0, 3.0, np.inf])
    inside = ray_cast_circles((3.0, 0.0), d, np.array([[3.0, 0.0]]), np.array([1.0]))
    np.testing.assert_allclose(inside, 0.0)
    two = np.array([[3.0, 0.0], [6.0, 0.0]])
    t, which = ray_cast_circles((0.0, 0.0), d, two, np.array([1.0, 1.0]), return_index=True)
    np.testing.assert_allclose(t, [2.0, np.inf, np.inf])
    assert which.tolist() == [0, -1, -1]
