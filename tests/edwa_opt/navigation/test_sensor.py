"""The range sensor: beam layout, returns from walls and moving discs (occlusion, range
limit, field of view), and observations built from the returns only."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt import ConfigurationError, Scenario
from edwa_opt.navigation.occupancy import OccupancyGrid
from edwa_opt.navigation.sensor import RangeSensor, SensorObserver
from edwa_opt.sudden_obstacle import SuddenObstacle


@pytest.fixture
def room():
    """A 6 m × 4 m room with 0.1 m walls (inner faces at x = 0.1, 5.9 and y = 0.1, 3.9)."""
    return OccupancyGrid.from_rectangles((0, 6, 0, 4), 0.05, border=0.1)


def test_beam_angles():
    np.testing.assert_allclose(RangeSensor(n_beams=3, field_of_view=math.pi).angles(1.0),
                               [1.0 - math.pi / 2, 1.0, 1.0 + math.pi / 2])
    full = RangeSensor(n_beams=8).angles(0.0)
    assert len(np.unique(np.round(np.mod(full, 2 * math.pi), 9))) == 8  # no repeated beam


def test_walls_give_closed_form_ranges(room):
    sensor = RangeSensor(n_beams=4, max_range=10.0)       # beams at -π, -π/2, 0, π/2
    ranges = sensor.scan(room, (2.0, 1.5, 0.0))
    np.testing.assert_allclose(ranges, [1.9, 1.4, 3.9, 2.4], atol=1e-9)


def test_range_limit_and_field_of_view(room):
    short = RangeSensor(n_beams=4, max_range=2.0).scan(room, (2.0, 1.5, 0.0))
    np.testing.assert_allclose(short, [1.9, 1.4, np.inf, np.inf])
    front = RangeSensor(n_beams=31, field_of_view=math.radians(30), max_range=10.0)
    pts = front.points(room, (2.0, 1.5, 0.0))
    assert np.allclose(pts[:, 0], 5.9)                    # only the wall ahead is seen


def test_moving_disc_occludes_the_wall(room):
    sensor = RangeSensor(n_beams=4, max_range=10.0)
    ranges = sensor.scan(room, (2.0, 1.5, 0.0), centers=[[3.0, 1.5]], radii=[0.25])
    assert ranges[2] == pytest.approx(0.75)               # the disc, not the wall at 3.9
    behind = sensor.scan(room, (2.0, 1.5, 0.0), centers=[[7.0, 1.5]], radii=[0.25])
    assert behind[2] == pytest.approx(3.9)                # a disc beyond the wall is hidden


def test_observer_builds_observations_from_returns_only(room):
    ball = SuddenObstacle(start=(4.0, 1.5), end=(4.0, 3.0), speed=1.0, appear_time=1.0,
                          radius=0.2)
    sc = Scenario("room", (0, 6, 0, 4), (2.0, 1.5, 0.0), (5.0, 3.0), obstacles=[ball])
    sensor = RangeSensor(max_range=2.5, n_beams=90, point_radius=0.05)
    state = np.array([2.0, 1.5, 0.0, 0.0, 0.0])
    obs = SensorObserver(room, sensor)(sc, state, 0.0)
    assert 20 < obs.n_obstacles <= sensor.n_beams
    d = np.hypot(*(obs.obstacle_centers - state[:2]).T)
    assert np.all(d <= sensor.max_range + 1e-9)
    assert np.all(np.diff(d) >= -1e-12)                  # nearest first
    np.testing.assert_allclose(obs.obstacle_radii, 0.05)
    np.testing.assert_allclose(obs.obstacle_velocities, 0.0)
    # Every return lies on a wall face or on the ball's circle.
    on_ball = np.isclose(np.hypot(*(obs.obstacle_centers - (4.0, 1.5)).T), 0.2, atol=1e-9)
    on_wall = room.is_occupied(obs.obstacle_centers + 1e-6 * (obs.obstacle_centers - state[:2]))
    assert np.all(on_ball | on_wall)
    assert on_ball.any()
    # One return per grid cell.
    cells = room.cell_of(obs.obstacle_centers)
    assert len(np.unique(cells, axis=0)) == len(cells)


@pytest.mark.parametrize("field, value, match", [
    ("max_range", 0.0, "max_range"),
    ("field_of_view", 7.0, "field_of_view"),
    ("n_beams", 0, "n_beams"),
    ("point_radius", -1.0, "point_radius"),
])
def test_invalid_sensor_raises(field, value, match):
    with pytest.raises(ConfigurationError, match=match):
        RangeSensor(**{field: value})


def test_sector_reduction_keeps_the_nearest_return_of_each_sector(room):
    """With K sectors a far obstacle stays in view although K nearer wall returns exist."""
    ball = SuddenObstacle(start=(4.3, 1.5), end=(4.3, 3.0), speed=1.0, appear_time=1.0,
                          radius=0.2)
    sc = Scenario("room", (0, 6, 0, 4), (2.0, 1.5, 0.0), (5.0, 3.0), obstacles=[ball])
    sensor = RangeSensor(max_range=2.5, n_beams=90)
    state = np.array([2.0, 1.5, 0.0, 0.0, 0.0])
    full = SensorObserver(room, sensor)(sc, state, 0.0)
    d_full = np.hypot(*(full.obstacle_centers - state[:2]).T)
    assert np.sort(d_full)[19] < 2.1                       # the 20 nearest are all wall
    obs = SensorObserver(room, sensor, max_obstacles=20)(sc, state, 0.0)
    assert 0 < obs.n_obstacles <= 20
    rel = obs.obstacle_centers - state[:2]
    sector = np.floor(np.mod(np.arctan2(rel[:, 1], rel[:, 0]) + math.pi, 2 * math.pi)
                      / (2 * math.pi / 20)).astype(int)
    assert len(np.unique(sector)) == len(sector)
    # Each kept return is the nearest of the full scan in its sector.
    rel_full = full.obstacle_centers - state[:2]
    sector_full = np.floor(np.mod(np.arctan2(rel_full[:, 1], rel_full[:, 0]) + math.pi,
                                  2 * math.pi) / (2 * math.pi / 20)).astype(int)
    for sec, r in zip(sector, np.hypot(*rel.T)):
        assert r == pytest.approx(d_full[sector_full == sec].min())
    assert np.any(np.isclose(np.hypot(*(obs.obstacle_centers - (4.3, 1.5)).T), 0.2))


def test_tracked_velocities_only_on_returns_from_moving_obstacles(room):
    ball = SuddenObstacle(start=(3.0, 0.5), end=(3.0, 3.5), speed=0.8, appear_time=0.0,
                          radius=0.2)
    sc = Scenario("room", (0, 6, 0, 4), (2.0, 1.5, 0.0), (5.0, 3.0), obstacles=[ball])
    sensor = RangeSensor(max_range=3.0, n_beams=120)
    state = np.array([2.0, 1.5, 0.0, 0.0, 0.0])
    t = 1.25                                                   # ball at (3.0, 1.5), moving +y
    plain = SensorObserver(room, sensor)(sc, state, t)
    tracked = SensorObserver(room, sensor, track_velocities=True)(sc, state, t)
    np.testing.assert_allclose(plain.obstacle_centers, tracked.obstacle_centers)
    np.testing.assert_allclose(plain.obstacle_velocities, 0.0)
    on_ball = np.isclose(np.hypot(*(tracked.obstacle_centers - (3.0, 1.5)).T), 0.2)
    assert on_ball.any() and not on_ball.all()
    np.testing.assert_allclose(tracked.obstacle_velocities[on_ball], [[0.0, 0.8]] * on_ball.sum())
    np.testing.assert_allclose(tracked.obstacle_velocities[~on_ball], 0.0)
