"""Occupancy grids: image loading with resolution and origin, rasterising a scenario, exact
inflation, clearance and the obstacles handed to a local planner."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from edwa_opt import ConfigurationError, Scenario, ScenarioFileError, StaticObstacle
from edwa_opt.errors import PathPlanningError
from edwa_opt.navigation.occupancy import OccupancyGrid


def test_image_round_trip_with_resolution_and_origin(tmp_path):
    occ = np.zeros((4, 6), bool)
    occ[0, 5] = True                                   # bottom-right cell
    grid = OccupancyGrid(occ, 0.5, (-1.0, 2.0))
    for suffix in (".pgm", ".png"):
        back = OccupancyGrid.from_image(grid.save_image(tmp_path / f"map{suffix}"), 0.5, (-1.0, 2.0))
        assert np.array_equal(back.occupied, occ)
    # The image's top row is the map's top: the bottom-right cell is the last pixel row.
    pixels = np.asarray(Image.open(tmp_path / "map.pgm"))
    assert pixels[-1, -1] == 0 and pixels[0, -1] == 254
    assert back.is_occupied([[1.9, 2.1], [1.9, 3.9]]).tolist() == [True, False]
    assert back.bounds == (-1.0, 2.0, 2.0, 4.0)


def test_image_thresholds_and_unknown_cells(tmp_path):
    # grey 0 = occupied, 254 = free, 205 (ROS "unknown") is treated as occupied.
    Image.fromarray(np.array([[0, 205, 254]], dtype=np.uint8), mode="L").save(tmp_path / "m.png")
    grid = OccupancyGrid.from_image(tmp_path / "m.png", 0.1)
    assert grid.occupied.tolist() == [[True, True, False]]
    neg = OccupancyGrid.from_image(tmp_path / "m.png", 0.1, negate=True)
    assert neg.occupied.tolist() == [[False, True, True]]


def test_bad_image_and_config_raise(tmp_path):
    (tmp_path / "x.png").write_text("not an image")
    with pytest.raises(ScenarioFileError, match="cannot read the map image"):
        OccupancyGrid.from_image(tmp_path / "x.png", 0.1)
    with pytest.raises(ConfigurationError, match="resolution"):
        OccupancyGrid(np.zeros((2, 2), bool), 0.0)
    with pytest.raises(ConfigurationError, match="2-D"):
        OccupancyGrid(np.zeros(3, bool), 0.1)


def test_from_scenario_rasterises_static_discs_only():
    sc = Scenario("s", (0, 4, 0, 4), (0.2, 0.2, 0), (3.8, 3.8),
                  obstacles=[StaticObstacle((2.03, 1.96), 0.47)])
    grid = OccupancyGrid.from_scenario(sc, 0.1)
    assert grid.shape == (40, 40)
    # Occupied exactly where a cell's centre lies in the disc.
    centres = grid.cell_centers(np.argwhere(np.ones(grid.shape, bool))).reshape(40, 40, 2)
    expected = np.hypot(*(centres - (2.03, 1.96)).transpose(2, 0, 1)) <= 0.47
    assert np.array_equal(grid.occupied, expected)
    inflated = OccupancyGrid.from_scenario(sc, 0.1, inflation=0.2)
    assert np.array_equal(inflated.occupied,
                          np.hypot(*(centres - (2.03, 1.96)).transpose(2, 0, 1)) <= 0.67)


def test_a_passage_just_wider_than_a_cell_stays_open():
    from edwa_opt.navigation import GlobalPlanner
    from formulations.geometry import surface_distance

    # two discs whose gap is 0.62 m; a robot of radius 0.25 m leaves 0.12 m (1.2 cells) of
    # configuration space between them, and the map is walled above and below the discs
    sc = Scenario("gap", (0, 4, 0, 3.6), (0.5, 1.8, 0), (3.5, 1.8),
                  obstacles=[StaticObstacle((2.0, 1.0), 0.5), StaticObstacle((2.0, 2.62), 0.5)],
                  walls=[[[2.0, 0.0], [2.0, 0.5]], [[2.0, 3.12], [2.0, 3.6]]])
    exact = OccupancyGrid.from_scenario(sc, 0.1, inflation=0.25)
    path = GlobalPlanner(exact, robot_radius=0.0, smooth=False).plan((0.5, 1.8), (3.5, 1.8))
    cells = exact.cell_of(path[1:-1])
    centres = exact.cell_centers(cells)
    gaps = surface_distance(centres, np.array([[2.0, 1.0], [2.0, 2.62]]), [0.5, 0.5], 0.25)
    assert gaps.min() >= 0                                  # every cell on it is clear
    # the walls close the ways round the discs: it goes through the gap, the row at y = 1.85
    assert set(cells[np.isin(cells[:, 1], (19, 20)), 0].tolist()) == {18}
    # marking partly covered cells and inflating those closes the same passage
    covered = np.zeros(exact.shape, bool)
    all_cells = np.argwhere(np.ones(exact.shape, bool))
    sq = exact.cell_centers(all_cells).reshape(*exact.shape, 2)
    for c in ((2.0, 1.0), (2.0, 2.62)):
        g = np.maximum(np.abs(sq - c) - 0.05, 0.0)
        covered |= np.hypot(g[..., 0], g[..., 1]) < 0.5
    covered |= OccupancyGrid.from_scenario(sc, 0.1).occupied   # the walls' cells
    conservative = OccupancyGrid(covered, 0.1).inflate(0.25)
    assert conservative.occupied[:, 20].all()
    with pytest.raises(PathPlanningError, match="no collision-free path"):
        GlobalPlanner(conservative, robot_radius=0.0).plan((0.5, 1.8), (3.5, 1.8))


def test_walls_are_rasterised_even_without_inflation():
    sc = Scenario("w", (0, 2, 0, 2), (0.5, 0.5, 0), (1.5, 1.5),
                  walls=[[[0.0, 0.0], [2.0, 2.0]]])
    from formulations.grid_paths import shortest_grid_path

    from formulations.grid_paths import segments_free

    grid = OccupancyGrid.from_scenario(sc, 0.25)
    _, length = shortest_grid_path(grid.free, (0, 7), (7, 0))      # across the diagonal wall
    assert np.diag(grid.occupied).all() and length == np.inf
    # nor does a line of sight slip through the wall where it crosses a grid vertex
    a, b = np.array([[k + 1.5, k + 0.5] for k in range(6)]), np.array([[k + 0.5, k + 1.5]
                                                                      for k in range(6)])
    assert not segments_free(grid.free, a, b).any()


def test_inflate_is_exact_for_a_single_cell():
    occ = np.zeros((21, 21), bool)
    occ[10, 10] = True
    grid = OccupancyGrid(occ, 0.1)
    inflated = grid.inflate(0.25)
    # A cell stays free iff its square is ≥ 0.25 m from the occupied square.
    rc = np.argwhere(np.ones(occ.shape, bool))
    gap = np.maximum(np.abs(rc - 10) - 1, 0) * 0.1
    expected = (np.hypot(gap[:, 0], gap[:, 1]) < 0.25).reshape(occ.shape)
    assert np.array_equal(inflated.occupied, expected)
    assert grid.inflate(0.0) is grid


def test_clearance_and_swept_clearance():
    grid = OccupancyGrid.from_rectangles((0, 4, 0, 2), 0.1, [(2.0, 2.5, 0.0, 2.0)])
    np.testing.assert_allclose(grid.clearance([[1.0, 1.0], [2.2, 1.0], [3.0, 0.5]]),
                               [1.0, 0.0, 0.5])
    # Driving at 1 m/s for 0.5 s from x = 1.0 towards the wall at x = 2.0: gap 0.5 - r.
    gap = grid.swept_clearance((1.0, 1.0, 0.0), (1.0, 0.0), 0.0, 0.5, 0.2)
    assert gap == pytest.approx(0.3, abs=2e-3) and gap <= 0.3
    assert grid.swept_clearance((1.0, 1.0, 0.0), (1.0, 0.0), 0.0, 1.0, 0.2) < 0


def test_obstacles_near_are_boundary_cells_within_range():
    grid = OccupancyGrid.from_rectangles((0, 4, 0, 2), 0.1, [(2.0, 2.5, 0.0, 2.0)])
    centers, radii = grid.obstacles_near((1.0, 1.0), 1.2)
    assert len(centers) > 0
    assert np.all(np.hypot(*(centers - (1.0, 1.0)).T) <= 1.2)
    np.testing.assert_allclose(radii, 0.1 / math.sqrt(2))
    # Only the wall's face (x centre 2.05) is within range; its interior is not listed.
    assert np.allclose(centers[:, 0], 2.05)
    assert np.all(np.diff(np.hypot(*(centers - (1.0, 1.0)).T)) >= 0)  # nearest first


def test_with_points_and_nearest_free_cell():
    grid = OccupancyGrid(np.zeros((5, 5), bool), 1.0)
    marked = grid.with_points([[2.5, 2.5], [99.0, 99.0]])
    assert marked.occupied.sum() == 1 and marked.occupied[2, 2]
    full = OccupancyGrid(np.ones((3, 3), bool), 1.0)
    assert full.nearest_free_cell((1, 1)) is None
    one = np.ones((3, 3), bool)
    one[0, 2] = False
    assert OccupancyGrid(one, 1.0).nearest_free_cell((2, 2)) == (0, 2)


def test_scenario_gaps_are_the_exact_distances_to_discs_and_walls():
    from formulations.geometry import surface_distance
    from formulations.walls import point_segment_distance

    rng = np.random.default_rng(5)
    discs = [StaticObstacle(tuple(c), float(r))
             for c, r in zip(rng.uniform(0.2, 3.8, (30, 2)), rng.uniform(0.02, 0.3, 30))]
    walls = [[[0.0, 0.0], [4.0, 0.3]], [[1.0, 3.9], [3.0, 3.0]]]
    sc = Scenario("g", (0, 4, 0, 4), (0.1, 0.1, 0), (3.9, 3.9), obstacles=discs, walls=walls)
    grid = OccupancyGrid.from_scenario(sc, 0.05)
    gaps = grid.scenario_gaps(sc, inflation=0.1)
    centres = grid.cell_centers(np.argwhere(np.ones(grid.shape, bool)))
    c = np.array([o.center for o in discs])
    r = np.array([o.radius for o in discs])
    truth = np.minimum(surface_distance(centres, c, r).min(axis=1),
                       point_segment_distance(centres, sc.wall_array).min(axis=1)) - 0.1
    np.testing.assert_allclose(gaps.ravel(), truth, atol=1e-12)
    empty = Scenario("e", (0, 1, 0, 1), (0.1, 0.1, 0), (0.9, 0.9))
    assert np.isinf(OccupancyGrid.from_scenario(empty, 0.25).scenario_gaps(empty)).all()
