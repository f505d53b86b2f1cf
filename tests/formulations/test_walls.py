"""Walls: point and arc clearances against dense sampling and hand-computed cases."""

import math

import casadi as ca
import numpy as np
import pytest

from formulations.dynamics import rollout
from formulations.geometry import arc_point
from formulations.walls import (arc_segment_clearance, arc_segment_gap, as_walls,
                                half_plane_gap, map_bounds_walls, point_segment_distance,
                                segment_distance)


def _random_cases(seed, n):
    rng = np.random.default_rng(seed)
    kind = rng.integers(0, 4, n)
    k = np.choose(kind, [np.zeros(n), rng.normal(0, 2, n), rng.normal(0, 1e-9, n),
                         rng.normal(0, 20, n)])
    S = rng.uniform(0, 8, n)
    a = rng.uniform(-4, 4, (n, 2))
    b = a + rng.normal(size=(n, 2)) * rng.uniform(0.1, 3, (n, 1))
    rho = rng.uniform(0, 0.5, n)
    return k, S, a, b, rho


def _dense(k, S, a, b, m=40001):
    s = S[:, None] * np.linspace(0, 1, m)[None]
    px, py = arc_point(k[:, None], s)
    p = np.stack((px, py), -1)                               # (n, m, 2)
    d = np.stack([point_segment_distance(p[i], [[a[i], b[i]]])[:, 0] for i in range(len(k))])
    return s, d


def test_min_gap_matches_dense_sampling_of_the_arc():
    k, S, a, b, rho = _random_cases(1, 300)
    gap, _ = arc_segment_gap(k, S, a[:, 0], a[:, 1], b[:, 0], b[:, 1], rho)
    s, d = _dense(k, S, a, b)
    sampled = d.min(axis=1) - rho
    spacing = S / (s.shape[1] - 1)
    assert np.all(gap <= sampled + 1e-9)                     # a true minimum is never above
    assert np.all(gap >= sampled - spacing / 2 - 1e-9)       # ... and within half a sample


def test_contact_length_matches_dense_sampling():
    k, S, a, b, rho = _random_cases(2, 300)
    _, contact = arc_segment_gap(k, S, a[:, 0], a[:, 1], b[:, 0], b[:, 1], rho)
    s, d = _dense(k, S, a, b)
    inside = d <= rho[:, None]
    first = np.where(inside.any(axis=1), s[np.arange(len(k)), inside.argmax(axis=1)], np.inf)
    spacing = S / (s.shape[1] - 1)
    hit = np.isfinite(first)
    assert np.all(np.abs(contact[hit] - first[hit]) <= spacing[hit] + 1e-9)
    assert np.all(contact[~hit] >= S[~hit] - spacing[~hit])  # no contact on the sampled arc


def test_straight_line_hand_cases():
    # a wall across the path 2 m ahead: crossed, so the distance is 0; touched at 2 - rho
    gap, c = arc_segment_gap(0.0, 3.0, 2.0, -1.0, 2.0, 1.0, 0.25)
    assert gap == -0.25 and c == pytest.approx(1.75, abs=1e-12)
    # a wall parallel to the path, 0.7 m to the left: gap 0.7 - rho, never touched
    gap, c = arc_segment_gap(0.0, 5.0, -1.0, 0.7, 6.0, 0.7, 0.2)
    assert gap == pytest.approx(0.5, abs=1e-12) and c == math.inf
    # a wall behind the robot: the distance is the start's, contact never (going ahead)
    gap, c = arc_segment_gap(0.0, 1.0, -1.0, -1.0, -1.0, 1.0, 0.1)
    assert gap == pytest.approx(0.9, abs=1e-12) and c == math.inf
    # the wall's end point is the nearest: arc passes beside the end of a short wall
    gap, c = arc_segment_gap(0.0, 4.0, 2.0, 0.5, 2.0, 2.0, 0.0)
    assert gap == pytest.approx(0.5, abs=1e-12)


def test_circle_hand_case_inside_a_box():
    # curvature 1 (radius 1, centre (0, 1)); a wall y = 2.5: nearest circle point (0, 2),
    # reached after half a turn, s = π
    gap, c = arc_segment_gap(1.0, 4.0, -5.0, 2.5, 5.0, 2.5, 0.1)
    assert gap == pytest.approx(0.4, abs=1e-12) and c == math.inf
    gap, _ = arc_segment_gap(1.0, 3.0, -5.0, 2.5, 5.0, 2.5, 0.1)   # not reached yet
    x, y = arc_point(1.0, 3.0)
    assert gap == pytest.approx(2.5 - y - 0.1, abs=1e-12)
    # a wall y = 1.5 is crossed where 1 - cos s = 1.5, s = 2π/3
    _, c = arc_segment_gap(1.0, 4.0, -5.0, 1.5, 5.0, 1.5, 0.0)
    assert c == pytest.approx(2 * math.pi / 3, abs=1e-12)


def test_straight_limit_is_continuous():
    args = (3.0, 2.0, -1.0, 2.5, 1.5, 0.2)
    g0, c0 = arc_segment_gap(0.0, *args)
    for k in (1e-12, -1e-12, 1e-300):
        g, c = arc_segment_gap(k, *args)
        assert g == pytest.approx(g0, abs=1e-10) and c == pytest.approx(c0, abs=1e-10)


def test_clearance_of_commands_matches_rollout_including_reversing():
    rng = np.random.default_rng(3)
    pose = np.array([0.3, -0.2, 0.7])
    cmds = np.column_stack((rng.uniform(-0.5, 1.0, 40), rng.uniform(-2, 2, 40)))
    cmds[0] = (-0.5, 0.0)   # straight back
    cmds[1] = (0.0, 1.0)    # turning in place
    walls = rng.uniform(-3, 3, (6, 2, 2))
    gap, contact = arc_segment_clearance(pose, cmds, 3.0, walls, 0.25)
    traj = rollout(pose, cmds, 3.0 / 20000, 20000)              # (S, m+1, 3), exact arcs
    d = point_segment_distance(traj[..., :2], walls) - 0.25     # (S, m+1, N)
    spacing = np.abs(cmds[:, 0]) * 3.0 / 20000
    assert np.all(gap <= d.min(axis=1) + 1e-9)
    assert np.all(gap >= d.min(axis=1) - spacing[:, None] / 2 - 1e-9)
    touched = (d <= 0).any(axis=1)
    first = np.where(touched, (d <= 0).argmax(axis=1) * spacing[:, None], np.inf)
    assert np.all(np.abs(contact[touched] - first[touched])
                  <= np.broadcast_to(spacing[:, None], first.shape)[touched] + 1e-9)
    assert np.all(np.isinf(contact[1]) | (contact[1] == 0))     # in place: only what it touches


def test_point_robot_crossing_a_wall_has_zero_distance():
    gap, _ = arc_segment_clearance([0, 0, 0], [[1.0, 0.3]], 1.0, [[[0.5, -1], [0.5, 1]]], 0.0)
    assert gap[0, 0] == 0.0


def test_point_segment_distance_hand_cases():
    walls = [[[0, 0], [2, 0]]]
    d = point_segment_distance([[1, 1], [-3, 4], [2, -0.5], [1, 0]], walls)[:, 0]
    np.testing.assert_allclose(d, [1.0, 5.0, 0.5, 0.0])


def test_segment_distance_numpy_equals_casadi_and_exact():
    rng = np.random.default_rng(4)
    pts = rng.uniform(-3, 3, (50, 2))
    a, b = (0.2, -1.0), (1.5, 2.0)
    exact = point_segment_distance(pts, [[a, b]])[:, 0]
    np.testing.assert_allclose(segment_distance(pts[:, 0], pts[:, 1], a, b), exact, atol=1e-12)
    x = ca.SX.sym("x")
    y = ca.SX.sym("y")
    f = ca.Function("d", [x, y], [segment_distance(x, y, a, b), half_plane_gap(x, y, a, b)])
    for p, e in zip(pts[:5], exact[:5]):
        d, h = (float(v) for v in f(*p))
        assert d == pytest.approx(e, abs=1e-12)
        assert h == pytest.approx(float(half_plane_gap(p[0], p[1], a, b)), abs=1e-12)


def test_map_bounds_walls_are_positive_inside():
    walls = map_bounds_walls(-1.0, 11.0, -2.0, 12.0)
    assert walls.shape == (4, 2, 2)
    inside = np.array([[0.0, 0.0], [10.9, 11.9], [5, 5]])
    gaps = np.array([[half_plane_gap(p[0], p[1], w[0], w[1]) for w in walls] for p in inside])
    assert np.all(gaps > 0)
    np.testing.assert_allclose(gaps.min(axis=1), point_segment_distance(inside, walls).min(1))
    assert half_plane_gap(12.0, 0.0, walls[1, 0], walls[1, 1]) == pytest.approx(-1.0)
    with pytest.raises(ValueError, match="xmin < xmax"):
        map_bounds_walls(1, 0, 0, 1)


def test_as_walls_validates():
    assert as_walls([]).shape == (0, 2, 2)
    assert as_walls([[0, 0], [1, 0]]).shape == (1, 2, 2)
    with pytest.raises(ValueError, match="shape"):
        as_walls([[0, 0, 1]])
    with pytest.raises(ValueError, match="zero length"):
        as_walls([[[1, 1], [1, 1]]])
    with pytest.raises(ValueError, match="finite"):
        as_walls([[[0, 0], [np.nan, 1]]])


def test_polyline_segment_gap_hand_cases():
    from formulations.walls import polyline_segment_gap
    wall = [[[1.5, -1.0], [1.5, 1.0]]]
    # crossing between two poses (neither pose is near the wall): distance 0
    g, c = polyline_segment_gap([[[0.0, 0.0], [3.0, 0.0]]], wall, 0.0)
    assert g[0] == 0.0 and c[0] == pytest.approx(0.5)
    # passing the wall's end point 0.3 m away: gap from the end point, contact through its disc
    g, c = polyline_segment_gap([[[0.0, 1.3], [3.0, 1.3]]], wall, 0.5)
    assert g[0] == pytest.approx(-0.2)
    assert c[0] == pytest.approx((1.5 - math.sqrt(0.5**2 - 0.3**2)) / 3.0)
    # parallel to the wall, 0.4 m beside it: never within 0.3
    g, c = polyline_segment_gap([[[1.9, -2.0], [1.9, 0.0], [1.9, 2.0]]], wall, 0.3)
    assert g[0] == pytest.approx(0.1) and math.isinf(c[0])
    # standing still inside the margin: contact at once; a single pose
    g, c = polyline_segment_gap([[[1.6, 0.0], [1.6, 0.0]]], wall, 0.2)
    assert c[0] == 0.0 and g[0] == pytest.approx(-0.1)
    g, c = polyline_segment_gap([[[1.6, 0.0]]], wall, 0.05)
    assert math.isinf(c[0]) and g[0] == pytest.approx(0.05)
    g, c = polyline_segment_gap([[[0.0, 0.0], [1.0, 0.0]]], np.zeros((0, 2, 2)), 0.1)
    assert math.isinf(g[0]) and math.isinf(c[0])
