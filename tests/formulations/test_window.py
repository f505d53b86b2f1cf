"""The admissible window: V_c, V_d (eq. 1-2), its grid, and V_m's braking condition (eq. 3)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formulations.window import (axis_count, braking_admissible, braking_command, braking_length,
                                 braking_sequence, clip_to_window, dynamic_window, grid_axis,
                                 velocity_box, window_samples)

PAPER = SimpleNamespace(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0, angular_accel=4.0)


def test_velocity_box_is_eq_1():
    assert velocity_box(PAPER) == (0.0, 1.0, -2.0, 2.0)


def test_dynamic_window_is_the_box_cut_by_one_period_of_acceleration():
    assert dynamic_window(0.5, 0.0, PAPER, 0.1) == pytest.approx((0.2, 0.8, -0.4, 0.4))
    assert dynamic_window(0.0, 1.9, PAPER, 0.1) == pytest.approx((0.0, 0.3, 1.5, 2.0))


def test_braking_command_drives_towards_rest_as_hard_as_allowed():
    np.testing.assert_allclose(braking_command(0.9, -1.0, PAPER, 0.1), [0.6, -0.6])
    np.testing.assert_allclose(braking_command(0.1, 0.2, PAPER, 0.1), [0.0, 0.0])
    np.testing.assert_allclose(clip_to_window([5.0, -5.0], 0.5, 0.0, PAPER, 0.1), [0.8, -0.4])


@settings(max_examples=200, deadline=None)
@given(v=st.floats(-0.5, 1.0), w=st.floats(-2.0, 2.0), n=st.integers(1, 40))
def test_braking_sequence_brakes_to_rest_one_window_at_a_time(v, w, n):
    """Each command is the braking command from the one before (so every step is inside
    V_d of the last), the speeds never grow, and the robot is at rest after
    ceil(|v|/(a·dt)) periods."""
    lim = SimpleNamespace(v_min=-0.5, v_max=1.0, omega_max=2.0, linear_accel=3.0,
                          angular_accel=4.0)
    seq = braking_sequence(v, w, lim, 0.1, n)
    assert seq.shape == (n, 2)
    prev = (v, w)
    for row in seq:
        np.testing.assert_allclose(row, braking_command(*prev, lim, 0.1), atol=1e-12)
        assert abs(row[0]) <= abs(prev[0]) + 1e-12 and abs(row[1]) <= abs(prev[1]) + 1e-12
        prev = tuple(row)
    stop = max(math.ceil(abs(v) / 0.3 - 1e-9), math.ceil(abs(w) / 0.4 - 1e-9))
    if stop < n:
        assert not seq[stop:].any()


@pytest.mark.parametrize("lo, hi, res, expected", [
    (0.0, 0.3, 0.1, 4),            # 0.3/0.1 = 2.9999999999999996 in floats: still 3 intervals
    (0.0, 0.3, 0.05, 7),
    (0.0, 1.0, 0.1, 11),
    (-0.4, 0.4, math.pi / 30, 9),  # 7.64 intervals -> 8, spacing 0.1 <= 6 deg/s
    (0.2, 0.2, 0.05, 1),
    (0.0, 0.31, 0.1, 5),
])
def test_axis_count_from_resolution(lo, hi, res, expected):
    assert axis_count(lo, hi, res) == expected


@settings(max_examples=200)
@given(lo=st.floats(-3, 3), width=st.floats(0, 3), res=st.floats(1e-3, 1.0))
def test_grid_axis_spacing_never_exceeds_the_resolution(lo, width, res):
    hi = lo + width
    values = grid_axis(lo, hi, resolution=res)
    assert values[0] == lo and values[-1] == hi
    assert np.all(np.diff(values) <= res * (1 + 1e-9))
    assert np.all(np.diff(values) > 0) or values.size == 1
    # The count is the smallest one that achieves the resolution.
    if values.size > 2:
        assert width / (values.size - 2) > res * (1 - 1e-9)


def test_grid_axis_by_count_and_with_included_values():
    np.testing.assert_array_equal(grid_axis(0.0, 1.0, count=5), [0.0, 0.25, 0.5, 0.75, 1.0])
    got = grid_axis(0.0, 1.0, count=5, include=[0.3, 0.25 + 1e-14, 1.5, -0.1])
    np.testing.assert_array_equal(got, [0.0, 0.25, 0.3, 0.5, 0.75, 1.0])


@pytest.mark.parametrize("kwargs, message", [
    (dict(), "exactly one of resolution and count"),
    (dict(resolution=0.1, count=3), "exactly one of resolution and count"),
    (dict(resolution=0.0), "resolution must be > 0"),
    (dict(count=0), "count must be a positive integer"),
    (dict(count=2.5), "count must be a positive integer"),
])
def test_grid_axis_errors(kwargs, message):
    with pytest.raises(ValueError, match=message):
        grid_axis(0.0, 1.0, **kwargs)


def test_grid_axis_rejects_an_inverted_interval():
    with pytest.raises(ValueError, match=r"need lo <= hi"):
        grid_axis(1.0, 0.0, resolution=0.1)


def test_window_samples_layout_is_v_major():
    g = window_samples((0.0, 0.3, -0.4, 0.4), dv=0.1, domega=0.4)
    assert g.shape == (12, 2)
    np.testing.assert_allclose(g[:3], [[0.0, -0.4], [0.0, 0.0], [0.0, 0.4]])
    np.testing.assert_allclose(g[-1], [0.3, 0.4])


@settings(max_examples=200)
@given(v=st.floats(0.0, 1.0), w=st.floats(-2.0, 2.0), dv=st.floats(0.01, 0.3),
       dw=st.floats(0.02, 1.0), counts=st.booleans())
def test_grid_holds_corners_current_and_braking_commands(v, w, dv, dw, counts):
    dt = 0.1
    window = dynamic_window(v, w, PAPER, dt)
    brake = braking_command(v, w, PAPER, dt)
    kw = dict(n_v=4, n_omega=5) if counts else dict(dv=dv, domega=dw)
    g = window_samples(window, include=((v, w), tuple(brake)), **kw)
    v_lo, v_hi, w_lo, w_hi = window

    def has(cmd):
        return bool(np.any(np.all(np.abs(g - np.asarray(cmd)) <= 1e-12, axis=1)))

    for corner in ((v_lo, w_lo), (v_lo, w_hi), (v_hi, w_lo), (v_hi, w_hi)):
        assert has(corner)
    assert has(brake)
    assert has((v, w))  # the current command is inside its own window here
    assert np.all((g[:, 0] >= v_lo) & (g[:, 0] <= v_hi) & (g[:, 1] >= w_lo) & (g[:, 1] <= w_hi))
    assert len(np.unique(g, axis=0)) == len(g)


def test_current_command_outside_the_window_is_not_added():
    g = window_samples((0.0, 0.3, -0.4, 0.4), dv=0.1, domega=0.4, include=[(0.9, 0.0)])
    assert not np.any(g[:, 0] > 0.3)


# -- V_m (eq. 3) ----------------------------------------------------------------------------

def test_braking_condition_on_v_is_the_stopping_distance():
    # v^2 / (2a) = 1 / 6 m at v = 1 m/s.
    dist = np.array([1 / 6 - 1e-9, 1 / 6, np.inf, 0.0])
    ok = braking_admissible(np.ones(4), np.zeros(4), dist, PAPER, "off")
    np.testing.assert_array_equal(ok, [False, True, True, False])
    # A robot at rest passes the v condition even when touching.
    assert braking_admissible(0.0, 0.0, 0.0, PAPER, "off")


def test_printed_omega_condition_uses_the_arc_length_as_printed():
    # |ω| <= sqrt(2 · dist · b): ω = 2 needs dist >= 0.5 (m, taken as a number).
    ok = braking_admissible([0.1, 0.1], [2.0, -2.0], [0.49, 0.5], PAPER, "printed")
    np.testing.assert_array_equal(ok, [False, True])


def test_angle_omega_condition_stops_the_rotation_before_the_contact_angle():
    # Contact after 0.1 m at v = 0.5 m/s: t_c = 0.2 s; |ω| <= 2·b·t_c = 1.6 rad/s.
    ok = braking_admissible([0.5, 0.5], [1.6, 1.7], [0.1, 0.1], PAPER, "angle")
    np.testing.assert_array_equal(ok, [True, False])
    # Turning in place without contact is always admissible, touching never (unless ω = 0).
    np.testing.assert_array_equal(
        braking_admissible([0.0, 0.0, 0.0], [2.0, 2.0, 0.0], [np.inf, 0.0, 0.0], PAPER, "angle"),
        [True, False, True])


def test_braking_rule_must_be_known():
    with pytest.raises(ValueError, match=r"omega_rule must be one of \('printed', 'angle'"):
        braking_admissible(0.0, 0.0, 1.0, PAPER, "lenient")


@settings(max_examples=200)
@given(v=st.floats(1e-6, 1.0), w=st.floats(-2.0, 2.0), dist=st.floats(0.0, 1.0),
       rule=st.sampled_from(["printed", "angle", "off"]))
def test_braking_length_is_the_threshold_of_braking_admissible(v, w, dist, rule):
    threshold = float(braking_length(v, w, PAPER, rule))
    # Away from the threshold itself (rounding), admissible exactly when dist >= threshold.
    if abs(dist - threshold) > 1e-12:
        assert bool(braking_admissible(v, w, dist, PAPER, rule)) == (dist >= threshold)
