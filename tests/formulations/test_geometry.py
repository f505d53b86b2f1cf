"""Closed-form arc clearance against dense sampling of the same arcs, and the special cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from formulations.dynamics import arc_pose
from formulations.geometry import (arc_clearance, arc_gap, arc_line_distance, arc_point,
                                   local_coordinates, polyline_gap, surface_distance)

N_DENSE = 20_001


def dense_arc(k: float, length: float, n: int = N_DENSE):
    """Points of the arc at n evenly spaced arc lengths, from the unicycle's exact solution
    (formulations.dynamics.arc_pose, an independent parametrisation by time at v = 1)."""
    s = np.linspace(0.0, length, n)
    x, y, _ = arc_pose(0.0, 0.0, 0.0, 1.0, k, s)
    return s, x, y


def dense_truth(k, length, qx, qy, rho, n=N_DENSE):
    s, x, y = dense_arc(k, length, n)
    d = np.hypot(x - qx, y - qy) - rho
    inside = np.flatnonzero(d <= 0.0)
    first = s[inside[0]] if inside.size else math.inf
    return float(d.min()), first, length / (n - 1)


curvatures = st.one_of(
    st.just(0.0),
    st.floats(-1e-9, 1e-9),                       # effectively straight
    st.floats(-3.0, 3.0),                          # ordinary turns
    st.sampled_from([1e-300, -1e-14, 1e-6, 40.0, -25.0]),
)
coords = st.floats(-6.0, 6.0)


@settings(max_examples=300, deadline=None)
@given(k=curvatures, length=st.floats(0.0, 8.0), qx=coords, qy=coords, rho=st.floats(0.05, 2.0))
def test_min_gap_matches_dense_sampling(k, length, qx, qy, rho):
    gap, _ = arc_gap(k, length, qx, qy, rho)
    truth, _, ds = dense_truth(k, length, qx, qy, rho)
    # The closed form is the true minimum: never above the samples, and the samples (spaced
    # ds apart along a curve whose distance function is 1-Lipschitz in s) are within ds/2.
    assert gap <= truth + 1e-9
    assert truth - gap <= ds / 2 + 1e-9


@settings(max_examples=300, deadline=None)
@given(k=curvatures, qx=coords, qy=coords, rho=st.floats(0.05, 2.0))
def test_contact_length_matches_dense_sampling(k, qx, qy, rho):
    _, contact = arc_gap(k, 0.0, qx, qy, rho)
    # Look for the first contact along one full turn (or 30 m of a near-straight arc).
    span = min(2 * math.pi / abs(k), 30.0) if k != 0 else 30.0
    s, x, y = dense_arc(k, span, 60_001)
    d = np.hypot(x - qx, y - qy) - rho
    ds, tol = span / 60_000, 1e-9
    clearly_in = np.flatnonzero(d <= -tol)
    if clearly_in.size:  # a sample is inside: the closed form meets the disc no later
        assert contact <= s[clearly_in[0]] + tol
    if contact <= span:
        # The contact point lies on the inflated disc's surface (or the start is inside) ...
        px, py, _ = arc_pose(0.0, 0.0, 0.0, 1.0, k, contact)
        on_surface = abs(math.hypot(px - qx, py - qy) - rho) <= 1e-7
        assert on_surface or (contact == 0.0 and math.hypot(qx, qy) <= rho)
        # ... and no sample before it (by more than the spacing) is inside.
        assert not clearly_in.size or s[clearly_in[0]] >= contact - ds - tol
    else:
        assert not clearly_in.size


@pytest.mark.parametrize("k, qx, qy, rho", [
    (5.6757872143886794e-11, 0.2072747306414239, -0.5350033690107593, 0.5737520534301707),
    (4.963772364193624e-09, 0.19227402597293797, -0.29339819170030623, 0.3507873999402653),
])
def test_a_start_on_the_surface_by_rounding_touches_now_not_a_turn_later(k, qx, qy, rho):
    # |q| exceeds ρ by one ulp and the arc heads into the disc (q_x > 0): the first contact
    # is at s = 0, not after going once round a circle of radius 1/κ (> 1e8 m).
    assert math.hypot(qx, qy) > rho and math.hypot(qx, qy) - rho < 1e-15
    _, contact = arc_gap(k, 0.0, qx, qy, rho)
    assert contact == 0.0


def test_straight_segment_past_a_disc_by_hand():
    # Segment from (0, 0) to (3, 0); disc of radius 0.5 at (2, 1.2): nearest approach 1.2 m.
    gap, contact = arc_gap(0.0, 3.0, 2.0, 1.2, 0.5)
    assert gap == pytest.approx(0.7, abs=1e-12)
    assert contact == math.inf
    # Stopping short at x = 1.5 leaves the end as the nearest point: hypot(0.5, 1.2) = 1.3.
    gap, _ = arc_gap(0.0, 1.5, 2.0, 1.2, 0.5)
    assert gap == pytest.approx(0.8, abs=1e-12)


def test_straight_line_towards_a_disc_contacts_at_its_near_surface():
    gap, contact = arc_gap(0.0, 10.0, 5.0, 0.3, 0.5)
    assert contact == pytest.approx(5.0 - math.sqrt(0.25 - 0.09), abs=1e-12)
    assert gap == pytest.approx(0.3 - 0.5, abs=1e-12)


def test_disc_behind_a_straight_robot_is_never_touched():
    gap, contact = arc_gap(0.0, 3.0, -2.0, 0.1, 0.5)
    assert contact == math.inf
    assert gap == pytest.approx(math.hypot(2.0, 0.1) - 0.5, abs=1e-12)


def test_disc_behind_a_turning_robot_is_met_after_most_of_the_circle():
    # Circle of radius 1 centred at (0, 1); a disc at (-1, 1) is reached after 3/4 of a turn
    # minus the half-angle of the chord cut by the disc.
    rho = 0.2
    gap, contact = arc_gap(1.0, 1.0, -1.0, 1.0, rho)
    half = 2 * math.asin(rho / 2)
    assert contact == pytest.approx(1.5 * math.pi - half, abs=1e-12)
    # Over the first metre the robot turns away from the disc: the start is the nearest point.
    assert gap == pytest.approx(math.sqrt(2.0) - rho, abs=1e-12)


def test_start_inside_or_on_the_disc_is_contact_at_zero():
    assert arc_gap(0.7, 2.0, 0.1, 0.1, 0.5)[1] == 0.0
    assert arc_gap(0.0, 2.0, 0.5, 0.0, 0.5)[1] == 0.0      # on the surface
    assert arc_gap(0.0, 2.0, 0.5, 0.0, 0.5)[0] == pytest.approx(-0.5)


def test_tangent_line_touches_at_the_tangency_point():
    gap, contact = arc_gap(0.0, 4.0, 2.0, 0.5, 0.5)
    assert gap == pytest.approx(0.0, abs=1e-12)
    assert contact == pytest.approx(2.0, abs=1e-6)
    # Just outside the tangent: no contact at all.
    assert arc_gap(0.0, 4.0, 2.0, 0.5 + 1e-9, 0.5)[1] == math.inf


def test_tangent_circle_from_inside_and_outside():
    # Circle of radius 1 about (0, 1). A disc of radius 0.5 at (0, 2.5) touches it at the top.
    gap, contact = arc_gap(1.0, math.pi, 0.0, 2.5, 0.5)
    assert gap == pytest.approx(0.0, abs=1e-12)
    assert contact == pytest.approx(math.pi / 2 * 2, abs=1e-6)
    # A disc at the circle's centre with radius 0.5 is never touched (distance 1 - 0.5).
    gap, contact = arc_gap(1.0, 2 * math.pi, 0.0, 1.0, 0.5)
    assert gap == pytest.approx(0.5, abs=1e-12)
    assert contact == math.inf


def test_tiny_curvature_agrees_with_the_straight_line():
    for k in (1e-12, -1e-12, 1e-300, 1e-9):
        g0, c0 = arc_gap(0.0, 3.0, 2.0, 0.3, 0.5)
        g1, c1 = arc_gap(k, 3.0, 2.0, 0.3, 0.5)
        assert g1 == pytest.approx(g0, abs=1e-8)
        assert c1 == pytest.approx(c0, abs=1e-8)


def test_full_circles_are_covered_when_the_arc_is_longer_than_a_turn():
    # Radius 0.25 m, 3 m of arc (almost two turns): the minimum is the distance to the circle.
    gap, _ = arc_gap(4.0, 3.0, 1.0, 0.0, 0.1)
    d_line, _ = arc_line_distance(4.0, 1.0, 0.0)
    assert gap == pytest.approx(float(d_line) - 0.1, abs=1e-12)
    assert float(d_line) == pytest.approx(math.hypot(1.0, 0.25) - 0.25, abs=1e-12)


def test_arc_point_is_the_unicycle_solution():
    k, s = np.array([0.0, 0.5, -2.0, 1e-10]), np.array([3.0, 2.0, 1.0, 5.0])
    x, y = arc_point(k, s)
    ex, ey, _ = arc_pose(0.0, 0.0, 0.0, 1.0, k, s)
    np.testing.assert_allclose(x, ex, atol=1e-13)
    np.testing.assert_allclose(y, ey, atol=1e-13)


def test_local_coordinates_rotate_into_the_robot_frame():
    qx, qy = local_coordinates([1.0, 2.0, math.pi / 2], [[1.0, 5.0], [0.0, 2.0]])
    np.testing.assert_allclose(qx, [3.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(qy, [0.0, 1.0], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-5, 5), y=st.floats(-5, 5), th=st.floats(-4, 4),
       v=st.floats(-1.0, 1.0), w=st.floats(-2.0, 2.0), seed=st.integers(0, 2**31))
def test_arc_clearance_matches_sampled_trajectory(x, y, th, v, w, seed):
    # Forwards and in reverse (v < 0), against the unicycle's own trajectory.
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-6, 6, (5, 2))
    radii = rng.uniform(0.1, 0.8, 5)
    gap, contact = arc_clearance([x, y, th], [[v, w]], 3.0, centers, radii, robot_radius=0.1)
    t = np.linspace(0.0, 3.0, 6001)
    px, py, _ = arc_pose(x, y, th, v, w, t)
    d = surface_distance(np.stack((px, py), -1), centers, radii, 0.1)      # (T, n)
    ds = abs(v) * 3.0 / 6000
    np.testing.assert_array_less(gap[0] - 1e-9, d.min(axis=0) + 1e-12)
    np.testing.assert_array_less(d.min(axis=0) - gap[0], ds / 2 + 1e-9)
    touched = d <= 0
    for j in range(5):
        if touched[:, j].any():
            first = abs(v) * t[np.argmax(touched[:, j])]
            assert contact[0, j] <= first + 1e-9
            assert first - contact[0, j] <= ds + 1e-9


def test_standing_still_touches_only_what_it_starts_in():
    gap, contact = arc_clearance([0, 0, 0], [[0.0, 2.0], [0.0, 0.0]], 3.0,
                                 [[0.8, 0.0], [0.2, 0.0]], [0.5, 0.3])
    np.testing.assert_allclose(gap, [[0.3, -0.1]] * 2, atol=1e-12)
    assert np.all(contact[:, 0] == math.inf)
    assert np.all(contact[:, 1] == 0.0)


def test_arc_gap_broadcasts_like_its_inputs():
    gap, contact = arc_gap(np.zeros((3, 1)), np.ones((3, 1)), np.arange(4.0)[None], 0.0, 0.1)
    assert gap.shape == contact.shape == (3, 4)


# -- polyline (time grid) ----------------------------------------------------------------

def test_polyline_gap_against_dense_segments():
    rng = np.random.default_rng(3)
    for _ in range(50):
        pts = rng.uniform(-3, 3, (7, 2))
        rho = rng.uniform(0.2, 1.5)
        gap, steps = polyline_gap(pts[:, 0], pts[:, 1], rho)
        tau = np.linspace(0, 1, 2001)
        seg = pts[:-1, None, :] + tau[None, :, None] * (pts[1:] - pts[:-1])[:, None, :]
        d = np.hypot(seg[..., 0], seg[..., 1]) - rho                  # (6, 2001)
        spacing = np.linalg.norm(np.diff(pts, axis=0), axis=1).max() / 2000
        assert gap <= d.min() + 1e-12
        assert d.min() - gap <= spacing / 2 + 1e-12
        inside = np.argwhere(d <= 0)
        if inside.size:
            k, i = inside[np.lexsort((inside[:, 1], inside[:, 0]))][0]
            assert steps <= k + tau[i] + 1e-12
            assert k + tau[i] - steps <= 1 / 2000 + 1e-12
        else:
            assert steps == math.inf


def test_polyline_gap_single_instant_and_start_inside():
    gap, steps = polyline_gap(np.array([0.3]), np.array([0.4]), 1.0)
    assert gap == pytest.approx(-0.5) and steps == 0.0
    gap, steps = polyline_gap(np.array([2.0, 0.0]), np.array([0.0, 0.0]), 0.5)
    assert gap == pytest.approx(-0.5)
    assert steps == pytest.approx(0.75)


def test_surface_distance_with_a_robot_radius():
    d = surface_distance([[0.0, 0.0]], [[3.0, 4.0]], [1.0], robot_radius=0.5)
    assert d.shape == (1, 1) and d[0, 0] == pytest.approx(3.5)


# -- minimum_on_brackets (the exact step of the swept contact check) --------------------------

def test_minimum_on_brackets_finds_closed_form_minima():
    from formulations.geometry import minimum_on_brackets

    centres = np.array([0.3, -2.0, 5.0])
    lo, hi = np.array([0.0, -3.0, 0.0]), np.array([1.0, 0.0, 4.0])
    values, where = minimum_on_brackets(lambda t: (t - centres) ** 2 + 1.0, lo, hi, tol=1e-12)
    # interior minima at the centres; the third lies beyond its bracket: the end 4.0
    np.testing.assert_allclose(where, [0.3, -2.0, 4.0], atol=1e-6)
    np.testing.assert_allclose(values, [1.0, 1.0, 2.0], atol=1e-12)
