"""Obstacles: validation, reflection off the bounds, waypoint loops, the vectorised field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from edwa_opt import (BouncingObstacle, ConfigurationError, LinearObstacle, ObstacleField,
                      StaticObstacle, WaypointObstacle)
from edwa_opt.obstacles import obstacle_from_dict

BOX = (0.0, 10.0, 0.0, 10.0)
finite = dict(allow_nan=False, allow_infinity=False)


# -- validation ------------------------------------------------------------------------------

@pytest.mark.parametrize("build, match", [
    (lambda: StaticObstacle((1.0,), 0.5), r"center must be a pair of numbers"),
    (lambda: StaticObstacle(("a", "b"), 0.5), r"center must be a pair of numbers"),
    (lambda: StaticObstacle((1.0, 2.0, 3.0), 0.5), r"center must be a pair of numbers"),
    (lambda: StaticObstacle((math.nan, 0.0), 0.5), r"center must be finite"),
    (lambda: StaticObstacle((0.0, 0.0), 0.0), r"radius must be in \(0, 1e\+06\]"),
    (lambda: StaticObstacle((0.0, 0.0), -1.0), r"radius must be in \(0, 1e\+06\]"),
    (lambda: BouncingObstacle((5, 5), (1,), 0.5, BOX), r"velocity must be a pair"),
    (lambda: BouncingObstacle((5, 5), (math.inf, 0), 0.5, BOX), r"velocity must be finite"),
    (lambda: BouncingObstacle((5, 5), (1, 0), 0.0, BOX), r"radius must be in \(0, 1e\+06\]"),
    (lambda: BouncingObstacle((5, 5), (1, 0), 0.5, (0, 10, 0)), r"bounds must be \(xmin"),
    (lambda: BouncingObstacle((5, 5), (1, 0), 0.5, "box"), r"bounds must be \(xmin"),
    (lambda: BouncingObstacle((0.2, 5), (1, 0), 0.5, BOX), r"center .* must lie inside bounds"),
    (lambda: BouncingObstacle((5, 9.6), (1, 0), 0.5, BOX), r"center .* must lie inside bounds"),
    (lambda: WaypointObstacle([(0, 0)], 1.0), r"waypoints must hold at least 2 points"),
    (lambda: WaypointObstacle([(1, 1), (1, 1)], 1.0), r"waypoints must not all coincide"),
    (lambda: WaypointObstacle([(0, 0), ("a", 1)], 1.0), r"waypoints\[1\] must be a pair"),
    (lambda: WaypointObstacle(5, 1.0), r"waypoints must be a list of \(x, y\)"),
    (lambda: WaypointObstacle([(0, 0), (1, 0)], -1.0), r"speed must be in \[0, 1e\+06\]"),
    (lambda: WaypointObstacle([(0, 0), (1, 0)], 1.0, 0.0), r"radius must be in \(0, 1e\+06\]"),
    (lambda: WaypointObstacle([(0, 0), (1, 0)], 1.0, 0.5, -2.0), r"phase must be in \[0, 1e\+06\]"),
    (lambda: ObstacleField([StaticObstacle((0, 0)), (1, 2)]), r"obstacles\[1\] must be an Obstacle"),
])
def test_bad_obstacles_are_rejected_naming_the_field(build, match):
    with pytest.raises(ConfigurationError, match=match):
        build()


@pytest.mark.parametrize("data, match", [
    ({"kind": "teleporting", "center": [0, 0]}, r"obstacle kind must be one of"),
    ({"kind": "static", "center": [0, 0], "colour": "red"}, r"unknown field\(s\) \['colour'\]"),
    ({"kind": "static"}, r"static obstacle: .*'center'"),
    ({"kind": "bouncing", "center": [5, 5], "radius": 0.5, "bounds": list(BOX)},
     r"bouncing obstacle: .*'velocity'"),
    ([1, 2], r"an obstacle must be a table of fields"),
])
def test_obstacle_from_dict_rejects_bad_tables(data, match):
    with pytest.raises(ConfigurationError, match=match):
        obstacle_from_dict(data)


@pytest.mark.parametrize("obstacle", [
    StaticObstacle((1.0, 2.0), 0.5),
    BouncingObstacle((5.0, 5.0), (0.1, -0.2), 0.4, BOX),
    WaypointObstacle([(1, 1), (4, 1), (4, 3)], 0.3, 0.6, 1.5),
    LinearObstacle((5.0, 5.0), (0.1, -0.2), 0.4),
], ids=["static", "bouncing", "waypoints", "linear"])
def test_obstacle_dict_round_trip(obstacle):
    assert obstacle_from_dict(obstacle.to_dict()) == obstacle


def test_kinds_and_is_moving():
    assert not StaticObstacle((0, 0)).is_moving
    assert BouncingObstacle((5, 5), (0.1, 0), 0.5, BOX).is_moving
    assert not BouncingObstacle((5, 5), (0.0, 0.0), 0.5, BOX).is_moving
    assert WaypointObstacle([(0, 0), (1, 0)], 0.5).is_moving
    assert not WaypointObstacle([(0, 0), (1, 0)], 0.0).is_moving


# -- bouncing obstacles -------------------------------------------------------------------------

@pytest.mark.parametrize("center, velocity, t, position, vel", [
    # Centre range is [0.5, 9.5] for r = 0.5 in a 10 m box.
    ((5, 5), (1, 0), 0.0, (5, 5), (1, 0)),
    ((5, 5), (1, 0), 4.5, (9.5, 5), None),            # touching the right wall
    ((5, 5), (1, 0), 5.0, (9.0, 5), (-1, 0)),         # 4.5 m out, 0.5 m back
    ((5, 5), (1, 0), 14.0, (1.0, 5), (1, 0)),         # off the left wall at 13.5 s
    ((5, 5), (1, 0), 18.0, (5, 5), (1, 0)),           # one period: 2 × 9 m at 1 m/s
    ((2, 5), (-1, 0), 2.0, (1.0, 5), (1, 0)),         # negative velocity reflects too
    ((5, 5), (1, 2), 3.0, (8.0, 8.0), (1, -2)),       # y hits 9.5 at 2.25 s, back 1.5 m
    ((5, 5), (1, 2), 18.0, (5, 5), (1, 2)),           # x period 18 s, y period 9 s
    ((5, 5), (0, 0), 100.0, (5, 5), (0, 0)),
])
def test_bouncing_positions_by_hand(center, velocity, t, position, vel):
    o = BouncingObstacle(center, velocity, 0.5, BOX)
    np.testing.assert_allclose(o.positions([t])[0], position, atol=1e-12)
    if vel is not None:
        np.testing.assert_allclose(o.velocities([t])[0], vel, atol=1e-12)


def test_bouncing_reflection_is_mirror_symmetric_about_the_bounce():
    o = BouncingObstacle((5.0, 5.0), (0.8, 0.0), 0.5, BOX)
    t_bounce = 4.5 / 0.8
    s = np.linspace(0.01, 3.0, 30)
    np.testing.assert_allclose(o.positions(t_bounce - s), o.positions(t_bounce + s), atol=1e-12)


def test_bouncing_in_a_box_as_narrow_as_the_disc():
    o = BouncingObstacle((0.5, 5.0), (1.0, 0.3), 0.5, (0.0, 1.0, 0.0, 10.0))
    p, v = o.positions([0.0, 1.0, 7.0]), o.velocities([0.0, 1.0, 7.0])
    np.testing.assert_allclose(p[:, 0], 0.5)
    np.testing.assert_allclose(v[:, 0], 0.0)


@given(cx=st.floats(0.3, 9.7, **finite), cy=st.floats(0.3, 9.7, **finite),
       vx=st.floats(-3, 3, **finite), vy=st.floats(-3, 3, **finite),
       r=st.floats(0.05, 0.3, **finite), t0=st.floats(0, 500, **finite))
def test_bouncing_stays_inside_and_moves_at_constant_speed(cx, cy, vx, vy, r, t0):
    o = BouncingObstacle((cx, cy), (vx, vy), r, BOX)
    t = t0 + np.linspace(0.0, 20.0, 401)
    p, v = o.positions(t), o.velocities(t)
    assert np.all(p >= r - 1e-9) and np.all(p <= 10.0 - r + 1e-9)
    np.testing.assert_allclose(np.abs(v), np.broadcast_to(np.abs([vx, vy]), v.shape))
    # Lipschitz in time: never faster than its speed (no jumps at the walls).
    step = np.abs(np.diff(p, axis=0))
    assert np.all(step <= np.abs([vx, vy]) * 0.05 + 1e-9)


# -- waypoint loops ------------------------------------------------------------------------------

SQUARE = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)]   # perimeter 14 m


@pytest.mark.parametrize("t, position, velocity", [
    (0.0, (0, 0), (2, 0)),
    (1.0, (2, 0), (2, 0)),
    (2.5, (4, 1), (0, 2)),
    (4.0, (3, 3), (-2, 0)),
    (6.0, (0, 2), (0, -2)),
    (7.0, (0, 0), (2, 0)),        # the loop closes after 14 m / 2 m/s
    (8.0, (2, 0), (2, 0)),
])
def test_waypoint_square_by_hand(t, position, velocity):
    o = WaypointObstacle(SQUARE, speed=2.0)
    assert o.perimeter == pytest.approx(14.0)
    np.testing.assert_allclose(o.positions([t])[0], position, atol=1e-12)
    np.testing.assert_allclose(o.velocities([t])[0], velocity, atol=1e-12)


def test_waypoint_phase_shifts_the_start():
    o = WaypointObstacle(SQUARE, speed=1.0, phase=4.0)
    np.testing.assert_allclose(o.positions([0.0, 1.0])[:, :], [[4, 0], [4, 1]], atol=1e-12)
    o = WaypointObstacle(SQUARE, speed=1.0, phase=18.0)            # phase beyond one lap
    np.testing.assert_allclose(o.positions([0.0])[0], [4, 0], atol=1e-12)


@given(speed=st.floats(0.05, 2.0, **finite), phase=st.floats(0, 30, **finite),
       pts=st.lists(st.tuples(st.floats(0, 10, **finite), st.floats(0, 10, **finite)),
                    min_size=2, max_size=6))
def test_waypoint_loop_constant_speed_and_closes(speed, phase, pts):
    p = np.asarray(pts)
    seg = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    if seg.sum() < 1e-3 or np.any((seg > 0) & (seg < 1e-3)):
        return  # degenerate loops: validated separately
    o = WaypointObstacle(pts, speed=speed, phase=phase)
    period = o.perimeter / speed
    t = np.linspace(0.0, period, 97)
    pos, vel = o.positions(t), o.velocities(t)
    np.testing.assert_allclose(pos[-1], pos[0], atol=1e-7)            # closes
    np.testing.assert_allclose(o.positions(t + period), pos, atol=1e-7)
    np.testing.assert_allclose(np.linalg.norm(vel, axis=1), speed, rtol=1e-9)
    # Never faster than its speed between instants, and exactly its speed along a segment.
    step = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    assert np.all(step <= speed * (t[1] - t[0]) * (1 + 1e-9) + 1e-12)


def test_waypoint_back_and_forth_between_two_points():
    o = WaypointObstacle([(0.0, 0.0), (2.0, 0.0)], speed=1.0)
    np.testing.assert_allclose(o.positions([1.0, 3.0])[:, 0], [1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(o.velocities([1.0, 3.0])[:, 0], [1.0, -1.0], atol=1e-12)


# -- the vectorised field --------------------------------------------------------------------------

def test_field_matches_each_obstacle_in_order():
    obstacles = [
        StaticObstacle((1.0, 2.0), 0.5),
        WaypointObstacle([(1, 1), (3, 1)], 0.5, 0.3),                  # 2-point loop (padded)
        BouncingObstacle((5.0, 5.0), (0.3, -0.1), 0.5, BOX),
        WaypointObstacle(SQUARE + [(-1.0, 1.5)], 0.7, 0.4, 2.0),        # 5-point loop
        StaticObstacle((8.0, 8.0), 0.25),
        LinearObstacle((2.0, 3.0), (0.2, 0.1), 0.5),
    ]
    field = ObstacleField(obstacles)
    t = np.linspace(0.0, 40.0, 81)
    pos, vel = field.state(t)
    assert pos.shape == vel.shape == (81, 6, 2)
    for i, o in enumerate(obstacles):
        single = ObstacleField([o])
        np.testing.assert_allclose(pos[:, i], single.positions(t)[:, 0], atol=1e-12)
        np.testing.assert_allclose(vel[:, i], single.velocities(t)[:, 0], atol=1e-12)
    np.testing.assert_array_equal(pos[:, 0], np.broadcast_to([1.0, 2.0], (81, 2)))
    np.testing.assert_array_equal(vel[:, 0], 0.0)
    np.testing.assert_array_equal(field.radii, [0.5, 0.3, 0.5, 0.4, 0.25, 0.5])
    np.testing.assert_array_equal(field.moving_mask, [False, True, True, True, False, True])


def test_obstacle_positions_method_agrees_with_field():
    o = BouncingObstacle((5.0, 5.0), (1.0, 0.0), 0.5, BOX)
    np.testing.assert_allclose(o.positions([5.0]), [[9.0, 5.0]])
    np.testing.assert_allclose(o.velocities([5.0]), [[-1.0, 0.0]])


def test_field_container_protocol_and_round_trip():
    obstacles = [StaticObstacle((1, 2)), BouncingObstacle((5, 5), (1, 0), 0.5, BOX)]
    field = ObstacleField(obstacles)
    assert len(field) == 2 and field[1] == obstacles[1] and list(field) == obstacles
    assert field == ObstacleField(list(obstacles)) and hash(field) == hash(ObstacleField(obstacles))
    assert field != ObstacleField(obstacles[:1])
    assert ObstacleField.from_list(field.to_list()) == field
    with pytest.raises(ValueError):
        field.radii[0] = 3.0                                         # read-only


def test_empty_field():
    field = ObstacleField()
    pos, vel = field.state([0.0, 1.0])
    assert pos.shape == vel.shape == (2, 0, 2)
    assert field.radii.shape == (0,) and field.moving_mask.shape == (0,)


# -- straight lines (the classic program's obstacles) ----------------------------------------------

@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-1, 1), st.floats(-1, 1),
       st.floats(0, 100))
def test_linear_obstacle_moves_in_a_straight_line_for_ever(cx, cy, vx, vy, t):
    o = LinearObstacle((cx, cy), (vx, vy), 0.5)
    np.testing.assert_allclose(o.positions([t])[0], [cx + vx * t, cy + vy * t], atol=1e-9)
    np.testing.assert_array_equal(o.velocities([t])[0], [vx, vy])


def test_linear_obstacle_leaves_the_map_and_validates():
    o = LinearObstacle((9.0, 5.0), (0.5, 0.0), 0.5)
    assert o.positions([10.0])[0].tolist() == [14.0, 5.0]      # 4 m past the map's edge
    assert o.is_moving and not LinearObstacle((1, 1), (0, 0)).is_moving
    with pytest.raises(ConfigurationError, match=r"radius must be in \(0, 1e\+06\]"):
        LinearObstacle((1, 1), (0, 0), 0.0)
    with pytest.raises(ConfigurationError, match="velocity must be finite"):
        LinearObstacle((1, 1), (math.nan, 0))
# -- issue 15: infinite radii and out-of-workspace coordinates are rejected at construction ----

@pytest.mark.parametrize("build, match", [
    (lambda: StaticObstacle((0, 0), math.inf), r"radius must be finite, in \(0, 1e\+06\], got inf"),
    (lambda: WaypointObstacle([(0, 0), (1, 0)], 1.0, math.inf), r"radius must be finite"),
    (lambda: BouncingObstacle((5, 5), (1, 0), math.inf, (0, 10, 0, 10)), r"radius must be finite"),
    (lambda: StaticObstacle((1e155, 0), 0.5), r"center must be finite with \|value\| <= 1e\+06"),
    (lambda: BouncingObstacle((5, 5), (1e7, 0), 0.5, (0, 10, 0, 10)), r"velocity must be finite"),
    (lambda: BouncingObstacle((5, 5), (1, 0), 0.5, (0, 1e9, 0, 10)), r"bounds must be finite"),
    (lambda: WaypointObstacle([(0, 0), (1, 0)], 1e7, 0.5), r"speed must be in \[0, 1e\+06\]"),
])
def test_infinite_and_huge_values_are_rejected_at_construction(build, match):
    with pytest.raises(ConfigurationError, match=match):
        build()
