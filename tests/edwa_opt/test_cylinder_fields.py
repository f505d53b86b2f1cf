"""Cylinder fields: deterministic, solvable, as configured; optimal time and traversal score
against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt import ConfigurationError, Scenario, StaticObstacle
from edwa_opt.cylinder_fields import (CylinderFieldConfig, cylinder_field,
                                      episode_traversal_score, field_optimal_time,
                                      optimal_time, passage_grid, shortest_path_length,
                                      traversal_score)
from edwa_opt.navigation import GlobalPlanner
from edwa_opt.navigation.occupancy import OccupancyGrid
from formulations.geometry import surface_distance
from formulations.grid_paths import cumulative_length, point_at_length
from formulations.walls import point_segment_distance

SEEDS = range(6)


@pytest.fixture(scope="module")
def fields():
    return {s: cylinder_field(s) for s in SEEDS}


def test_the_same_seed_gives_the_same_field(fields):
    assert cylinder_field(3) == fields[3]
    assert fields[3] != fields[4]
    assert fields[3].obstacles != fields[4].obstacles


def test_fields_are_as_configured(fields):
    c = CylinderFieldConfig()
    for scene in fields.values():
        centres = np.array([o.center for o in scene.obstacles])
        radii = scene.obstacles.radii
        assert 100 <= len(radii) <= 140
        assert np.all((radii >= 0.05) & (radii <= 0.1))
        assert np.all(np.abs(centres[:, 1]) + radii < c.width / 2)      # inside the walls
        for p in (scene.start[:2], scene.goal):
            assert surface_distance(np.array(p), centres, radii).min() > c.clear_radius
        assert math.dist(scene.start[:2], scene.goal) == 10.0
        assert len(scene.walls) == 3 and not any(o.is_moving for o in scene.obstacles)


def test_every_field_has_a_path_keeping_radius_plus_margin(fields):
    """Independent check of the generator's promise: the global path on the passage grid,
    sampled every 5 mm against the exact discs and walls, keeps the robot's radius plus the
    passage margin everywhere (no tolerance of a cell: the grid is conservative)."""
    c = CylinderFieldConfig()
    assert c.passage_margin == 0.01
    for scene in fields.values():
        path = GlobalPlanner(passage_grid(scene), robot_radius=0.0).plan(scene.start[:2],
                                                                         scene.goal)
        s = np.linspace(0.0, cumulative_length(path)[-1], 4000)
        pts = point_at_length(path, s)
        centres = np.array([o.center for o in scene.obstacles])
        gaps = np.min(np.hypot(*(pts[:, None, :] - centres[None]).transpose(2, 0, 1))
                      - scene.obstacles.radii[None], axis=1)
        walls = point_segment_distance(pts, scene.wall_array).min(axis=1)
        assert np.minimum(gaps, walls).min() >= c.robot_radius + c.passage_margin - 1e-9
        assert np.allclose(path[0], scene.start[:2]) and np.allclose(path[-1], scene.goal)
        ot = field_optimal_time(scene)
        # OT: no longer than this margin-keeping path, no shorter than the straight line
        assert 20.0 <= ot <= cumulative_length(path)[-1] / c.v_max * (1 + 1e-9)
        assert ot < 40.0
        assert scene.max_steps == math.ceil(8 * ot / scene.dt)


def test_the_margin_rejects_a_gap_the_robot_alone_fits_through():
    """A single gap 2·(0.25 + 0.005) m wide between two walls: passable for the bare radius,
    not with the 0.01 m margin; 2·(0.25 + 0.02) m passes with it."""
    c = CylinderFieldConfig()

    def gap_scene(half):
        walls = [[[5.0, -3.0], [5.0, -half]], [[5.0, half], [5.0, 3.0]]]
        return Scenario("g", c.bounds, (0, 0, 0), (10, 0), walls=walls)

    assert shortest_path_length(gap_scene(0.255), c.robot_radius, 0.005) < math.inf
    assert field_optimal_time(gap_scene(0.255)) == math.inf
    assert field_optimal_time(gap_scene(0.25 + 0.01 + 0.025 / math.sqrt(2) + 0.02)) < math.inf
    # 0.285 m per side: closed with the 0.01 m margin (plus half a cell's diagonal), open
    # without it
    assert field_optimal_time(gap_scene(0.285)) == math.inf
    assert field_optimal_time(gap_scene(0.285), CylinderFieldConfig(passage_margin=0.0)) \
        < math.inf


def test_shortest_path_of_hand_scenes():
    empty = Scenario("e", (-1, 11, -2, 2), (0, 0, 0), (10, 0))
    assert shortest_path_length(empty, 0.25) == pytest.approx(10.0, abs=1e-9)
    assert optimal_time(empty, 0.25, 0.5) == pytest.approx(20.0, abs=1e-9)
    # round a disc of radius 1: two tangents √(5² − 1) and the arc between them
    disc = empty.replace(bounds=(-1, 11, -3, 3), obstacles=[StaticObstacle((5.0, 0.0), 1.0)])
    exact = 2 * math.sqrt(24.0) + (math.pi - 2 * math.acos(0.2))
    assert shortest_path_length(disc, 0.0, 0.02) == pytest.approx(exact, abs=0.05)
    # the same disc grown by a 0.5 m robot
    grown = 2 * math.sqrt(25 - 1.5 ** 2) + 1.5 * (math.pi - 2 * math.acos(1.5 / 5))
    assert shortest_path_length(disc, 0.5, 0.02) == pytest.approx(grown, abs=0.05)
    # a wall across the corridor: no path
    closed = empty.replace(walls=[[[5.0, -2.0], [5.0, 2.0]]])
    assert shortest_path_length(closed, 0.0) == math.inf


@pytest.mark.parametrize("success, t, ot, expected", [
    (True, 5.0, 10.0, 0.5),        # faster than 2·OT is clipped to 2·OT
    (True, 20.0, 10.0, 0.5),
    (True, 40.0, 10.0, 0.25),
    (True, 80.0, 10.0, 0.125),
    (True, 500.0, 10.0, 0.125),    # slower than 8·OT is clipped to 8·OT
    (False, 20.0, 10.0, 0.0),
    (False, math.inf, 10.0, 0.0),
])
def test_traversal_score_closed_form(success, t, ot, expected):
    assert traversal_score(success, t, ot) == pytest.approx(expected, abs=1e-15)


def test_traversal_score_vectorised_and_validated(make_scenario, scripted_planner):
    from edwa_opt import simulate

    out = traversal_score([True, True, False], [30.0, 60.0, 1.0], 10.0)
    np.testing.assert_allclose(out, [1 / 3, 1 / 6, 0.0])
    with pytest.raises(ConfigurationError, match="optimal_time"):
        traversal_score(True, 1.0, 0.0)
    with pytest.raises(ConfigurationError, match="optimal_time"):
        traversal_score(True, 1.0, math.inf)
    log = simulate(scripted_planner([[1.0, 0.0]]), make_scenario(goal=(5.0, 0.0)))
    assert log.success
    assert episode_traversal_score(log, 1.0) == pytest.approx(1.0 / log.times[-1])


def test_bad_configs_name_the_field():
    with pytest.raises(ConfigurationError, match="radius_max"):
        CylinderFieldConfig(radius_min=0.2, radius_max=0.1)
    with pytest.raises(ConfigurationError, match="empty_fraction"):
        CylinderFieldConfig(empty_fraction=1.0)
    with pytest.raises(ConfigurationError, match="width must exceed"):
        CylinderFieldConfig(width=1.0)
    with pytest.raises(ConfigurationError, match="seed"):
        cylinder_field(-1)
    with pytest.raises(ConfigurationError, match="passage_margin"):
        CylinderFieldConfig(passage_margin=-0.01)
