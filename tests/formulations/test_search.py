"""The discrete window search: scores by hand, normalisation, choice, admissibility."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formulations.costs import distance_weighted_heading
from formulations.dynamics import rollout
from formulations.geometry import arc_clearance
from formulations.search import (TIE_TOLERANCE, evaluate_samples, score_samples,
                                 select_sample, window_search)
from formulations.window import braking_admissible, braking_command, dynamic_window
from tests import paper

PAPER = SimpleNamespace(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0, angular_accel=4.0)
DWA = paper.weights()
EDWA = paper.weights(heading_term="dh")


# -- a three-sample example, scored by hand ------------------------------------------------

def _three_samples():
    """Robot at the origin heading +x, goal (3, 3), start (0, 0), one disc of radius 0.5 at
    (2, 1.2); straight samples at v = 0, 0.5, 1 held 3 s end at x = 0, 1.5, 3."""
    heading = np.array([1 - (math.pi / 4) / math.pi,
                        1 - math.atan2(3.0, 1.5) / math.pi,
                        1 - (math.pi / 2) / math.pi])
    span = math.hypot(3.0, 3.0)
    dist_ratio = np.array([span, math.hypot(1.5, 3.0), 3.0]) / span
    # Nearest approach: the start (hypot(2, 1.2)), the end (hypot(0.5, 1.2) = 1.3), abeam (1.2).
    gap = np.array([math.hypot(2.0, 1.2), 1.3, 1.2]) - 0.5
    clearance = np.minimum(gap / 1.0, 1.0)
    vel = np.array([0.0, 0.5, 1.0])
    return heading, dist_ratio, clearance, vel


def _search(weights, normalisation):
    s = paper.settings(normalisation=normalisation, collision_margin=0.0)
    return window_search([0, 0, 0], [0.5, 0.0], [3, 3], [0, 0], [[2.0, 1.2]], [0.5], PAPER,
                         weights, s, commands=[[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])


@pytest.mark.parametrize("edwa", [False, True], ids=["dwa", "edwa"])
@pytest.mark.parametrize("normalisation", ["sum", "none"])
def test_three_sample_scores_by_hand(edwa, normalisation):
    heading, dist_ratio, clearance, vel = _three_samples()
    aim = dist_ratio * heading if edwa else heading          # eq. 10 as printed, or eq. 7
    if normalisation == "sum":                               # eq. 12-14
        aim, clearance, vel = aim / aim.sum(), clearance / clearance.sum(), vel / vel.sum()
    expected = 0.4 * aim + 0.3 * clearance + 0.4 * vel       # eq. 5 / eq. 9
    res = _search(EDWA if edwa else DWA, normalisation)
    np.testing.assert_allclose(res.terms["heading"], heading, atol=1e-12)
    np.testing.assert_allclose(res.terms["goal_distance_ratio"], dist_ratio, atol=1e-12)
    np.testing.assert_allclose(res.terms["clearance"], _three_samples()[2], atol=1e-12)
    np.testing.assert_allclose(res.scores, expected, atol=1e-12)
    assert res.chosen == int(np.argmax(expected))
    np.testing.assert_array_equal(res.command, res.commands[res.chosen])


def test_three_sample_hand_values_pin_the_choice():
    # The printed numbers, so that a reader can check the arithmetic: DWA without
    # normalisation, G = 0.4·h + 0.3·dist + 0.4·v.
    res = _search(DWA, "none")
    np.testing.assert_allclose(res.scores, [0.6, 0.699033, 0.81], atol=5e-7)
    assert res.chosen == 2


# -- normalisation ---------------------------------------------------------------------------

@settings(max_examples=150)
@given(seed=st.integers(0, 2**32 - 1), c=st.floats(1e-3, 10.0), n=st.integers(2, 60))
def test_sum_normalisation_cancels_a_common_factor(seed, c, n):
    # With Dist equal across the samples, EDWA's Dh = Dist·heading (as printed) is heading times
    # a common factor, which eq. 12 divides out: EDWA picks exactly what DWA picks.
    rng = np.random.default_rng(seed)
    terms = {"heading": rng.uniform(0, 1, n), "clearance": rng.uniform(0, 1, n),
             "velocity": rng.uniform(0, 1, n), "progress": np.full(n, 1 - c)}
    admissible = rng.uniform(size=n) < 0.8
    commands = np.column_stack((rng.uniform(0, 1, n), rng.uniform(-2, 2, n)))
    dwa_terms = {**terms, "aim": terms["heading"]}
    edwa_terms = {**terms, "aim": distance_weighted_heading(terms["heading"], c, "paper")}
    _, s_dwa = score_samples(dwa_terms, admissible, DWA, "sum")
    _, s_edwa = score_samples(edwa_terms, admissible, EDWA, "sum")
    assert select_sample(s_edwa, commands) == select_sample(s_dwa, commands)


@settings(max_examples=40)
@given(x=st.floats(0, 6), y=st.floats(0, 6), th=st.floats(-3.1, 3.1), v=st.floats(0, 1),
       w=st.floats(-2, 2), seed=st.integers(0, 2**32 - 1))
def test_edwa_with_equal_dist_picks_what_dwa_picks_on_real_samples(x, y, th, v, w, seed):
    rng = np.random.default_rng(seed)
    centers, radii = rng.uniform(0, 10, (8, 2)), np.full(8, 0.5)
    s = paper.settings()
    cmds = window_search([x, y, th], [v, w], [10, 10], [0, 0], centers, radii, PAPER, DWA,
                         s).commands
    ev = evaluate_samples(cmds, [x, y, th], [10, 10], [0, 0], centers, radii, PAPER, DWA, s)
    c = float(rng.uniform(0.05, 2.0))
    _, s_dwa = score_samples(ev.terms, ev.admissible, DWA, "sum")
    edwa_terms = {**ev.terms, "aim": distance_weighted_heading(ev.terms["heading"], c, "paper")}
    _, s_edwa = score_samples(edwa_terms, ev.admissible, EDWA, "sum")
    assert select_sample(s_edwa, cmds) == select_sample(s_dwa, cmds)


def test_normalisation_runs_over_admissible_samples_only():
    # The v = 1 sample runs into a disc placed on its path: it is not scored and not summed.
    s = paper.settings()
    res = window_search([0, 0, 0], [0.5, 0.0], [3, 3], [0, 0], [[2.8, 0.0]], [0.5], PAPER, DWA,
                        s, commands=[[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    np.testing.assert_array_equal(res.admissible, [True, True, False])
    assert math.isnan(res.scores[2])
    for key in ("aim", "clearance", "velocity"):
        assert res.normalised[key][res.admissible].sum() == pytest.approx(1.0)
        assert res.normalised[key][2] == 0.0
    assert res.reasons() == ("", "", "collision")


# -- choice ---------------------------------------------------------------------------------

def test_ties_prefer_larger_v_then_smaller_turn_then_lower_index():
    cmds = np.array([[0.2, 0.0], [0.5, 0.3], [0.5, -0.1], [0.5, 0.1], [0.4, 0.0]])
    assert select_sample(np.ones(5), cmds) == 2
    assert select_sample(np.array([1.0, 1.0, 1.0 - 1e-6, 1.0, 1.0]), cmds) == 3
    assert select_sample(np.array([1.0, 1.0 + 1e-15, 0.0, 0.0, 1.0]), cmds) == 1
    assert select_sample(np.full(5, np.nan), cmds) == -1


def test_boxed_in_robot_brakes_and_reports_infeasible():
    # Fast (v = 1) in the middle of a closed ring of discs 1.5 m away: every arc the window
    # allows (v >= 0.7, |ω| <= 0.4, radius >= 1.75 m) leaves the ring within the horizon.
    angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    centers = 1.5 * np.column_stack((np.cos(angles), np.sin(angles)))
    res = window_search([0, 0, 0], [1.0, 0.0], [10, 10], [0, 0], centers, np.full(16, 0.5),
                        PAPER, DWA, paper.settings())
    assert not res.feasible and res.chosen == -1
    assert np.all(res.collision)
    np.testing.assert_allclose(res.command, braking_command(1.0, 0.0, PAPER, 0.1))
    np.testing.assert_allclose(res.command, [0.7, 0.0])
    assert math.isnan(res.objective)
    assert res.trajectory.shape == (31, 3)


def test_starting_inside_an_obstacle_is_infeasible():
    res = window_search([0, 0, 0], [0.0, 0.0], [10, 10], [0, 0], [[0.2, 0.0]], [0.5], PAPER,
                        EDWA, paper.settings())
    assert not res.feasible
    np.testing.assert_allclose(res.command, [0.0, 0.0])


def test_braking_reason_appears_when_the_horizon_is_shorter_than_the_stop():
    # One step of prediction (0.1 m at 1 m/s) stops short of a disc entered after 0.12 m, but
    # stopping from 1 m/s takes 1/6 m: V_m removes the sample, the horizon check does not.
    s = paper.settings(horizon_steps=1, collision_margin=0.0)
    res = window_search([0, 0, 0], [1.0, 0.0], [10, 0], [0, 0], [[0.62, 0.0]], [0.5], PAPER,
                        DWA, s, commands=[[1.0, 0.0], [0.7, 0.0]])
    np.testing.assert_allclose(res.contact_length, [0.12, 0.12])
    np.testing.assert_array_equal(res.collision, [False, False])
    np.testing.assert_array_equal(res.braking, [True, False])
    assert res.reasons() == ("braking", "")
    assert res.chosen == 1


def test_long_horizon_makes_braking_redundant():
    # With T = 3 s >= v_max / (2 a), a sample that cannot brake already collides.
    rng = np.random.default_rng(7)
    for _ in range(20):
        centers = rng.uniform(-4, 4, (12, 2))
        res = window_search([0, 0, 0], [rng.uniform(0, 1), rng.uniform(-2, 2)], [10, 10],
                            [0, 0], centers, np.full(12, 0.5), PAPER, DWA, paper.settings())
        assert not np.any(res.braking & ~res.collision)


@settings(max_examples=60)
@given(x=st.floats(0, 10), y=st.floats(0, 10), th=st.floats(-3.1, 3.1), v=st.floats(0, 1),
       w=st.floats(-2, 2), seed=st.integers(0, 2**32 - 1), edwa=st.booleans(),
       rule=st.sampled_from(["printed", "angle", "off"]), steps=st.sampled_from([1, 5, 30]),
       reverse=st.booleans())
def test_chosen_command_lies_in_the_window_and_is_admissible(x, y, th, v, w, seed, edwa, rule,
                                                            steps, reverse):
    rng = np.random.default_rng(seed)
    centers, radii = rng.uniform(0, 10, (15, 2)), rng.uniform(0.2, 0.8, 15)
    limits = SimpleNamespace(**{**vars(PAPER), "v_min": -0.5}) if reverse else PAPER
    s = paper.settings(omega_rule=rule, horizon_steps=steps)
    res = window_search([x, y, th], [v, w], [10, 10], [0, 0], centers, radii, limits,
                        EDWA if edwa else DWA, s)
    v_lo, v_hi, w_lo, w_hi = dynamic_window(v, w, limits, 0.1)
    cv, cw = res.command
    assert v_lo - 1e-12 <= cv <= v_hi + 1e-12 and w_lo - 1e-12 <= cw <= w_hi + 1e-12
    gap, contact = arc_clearance([x, y, th], [res.command], s.horizon, centers, radii)
    if res.feasible:
        assert res.admissible[res.chosen]
        assert gap.min() > s.collision_margin                     # clear over the horizon
        assert braking_admissible(cv, cw, contact.min(), limits, rule)
        best = np.nanmax(res.scores)   # the choice is the best, up to the tie tolerance
        assert res.scores[res.chosen] >= best - TIE_TOLERANCE * max(1.0, abs(best))
    else:
        np.testing.assert_allclose(res.command, braking_command(v, w, limits, 0.1))
    np.testing.assert_allclose(res.trajectory, rollout([x, y, th], [res.command], 0.1, steps)[0])


# -- prediction options ----------------------------------------------------------------------

def test_constant_velocity_prediction_sees_a_crossing_obstacle():
    # A disc 2 m to the right of the path moves across it at 1 m/s and reaches (2, 0) at
    # t = 2 s, when the robot driving straight at 1 m/s gets there too.
    common = dict(commands=[[1.0, 0.0]], velocities=[[0.0, 1.0]])
    args = ([0, 0, 0], [1.0, 0.0], [10, 0], [0, 0], [[2.0, -2.0]], [0.3], PAPER, DWA)
    static = window_search(*args, paper.settings(prediction="static"), **common)
    moving = window_search(*args, paper.settings(prediction="constant_velocity"), **common)
    assert static.feasible and not moving.feasible
    assert moving.contact_length[0] == pytest.approx(2.0 - 0.31 / math.sqrt(2), abs=0.02)


def test_euler_prediction_scores_the_euler_rollout():
    s = paper.settings(integrator="euler")
    cmds = [[0.5, 1.0], [0.8, -0.6]]
    res = window_search([1, 2, 0.3], [0.6, 0.0], [10, 10], [0, 0], [[3.0, 3.0]], [0.5], PAPER,
                        DWA, s, commands=cmds)
    traj = rollout([1, 2, 0.3], cmds, 0.1, 30, "euler")
    np.testing.assert_allclose(res.end_poses, traj[:, -1])
    d = np.hypot(traj[..., 0] - 3.0, traj[..., 1] - 3.0) - 0.5
    # The polyline's clearance is at most the vertices' and within a chord's sagitta of it.
    assert np.all(res.min_gap <= np.minimum(d.min(axis=1), 1.0) + 1e-12)
    assert np.all(np.minimum(d.min(axis=1), 1.0) - res.min_gap < 0.01)


def test_no_obstacles_gives_full_clearance_and_heads_for_the_goal():
    res = window_search([0, 0, 0], [1.0, 0.0], [10, 0], [0, 0], [], [], PAPER, EDWA,
                        paper.settings())
    assert np.all(res.terms["clearance"] == 1.0) and res.feasible
    np.testing.assert_allclose(res.command, [1.0, 0.0])


@pytest.mark.parametrize("field, value, message", [
    ("dt", 0.0, r"dt must be in \(0, 10\]"),
    ("dt", float("nan"), "dt must be a number"),
    ("dt", True, "dt must be a number"),
    ("horizon_steps", 0, r"horizon_steps must be an integer \[1, 10000\]"),
    ("horizon_steps", 2.0, "horizon_steps must be an integer"),
    ("dv", -0.1, r"dv must be in \(0, inf\)"),
    ("dv", float("inf"), "dv must be finite"),
    ("n_v", 1, r"n_v must be an integer \[2, 100000\]"),
    ("normalisation", "max", r"normalisation must be one of \('sum', 'none'\)"),
    ("integrator", "rk4", r"integrator must be one of \('exact', 'euler'\)"),
    ("prediction", "oracle", "prediction must be one of"),
    ("omega_rule", "x", "omega_rule must be one of"),
    ("collision_margin", -1.0, r"collision_margin must be in \[0, inf\)"),
])
def test_settings_are_validated(field, value, message):
    with pytest.raises(ValueError, match=message):
        paper.settings(**{field: value})


def test_reversing_samples_see_the_obstacles_behind():
    # A robot that may reverse (v >= -0.5 m/s), at rest, with a disc 0.8 m behind it: the
    # backward samples run into it within the horizon, the forward ones do not.
    limits = SimpleNamespace(v_min=-0.5, v_max=1.0, omega_max=2.0, linear_accel=3.0,
                             angular_accel=4.0)
    res = window_search([0, 0, 0], [0.0, 0.0], [-10, 0], [0, 0], [[-0.8, 0.0]], [0.3], limits,
                        DWA, paper.settings(), commands=[[-0.3, 0.0], [-0.2, 0.0], [0.3, 0.0]])
    np.testing.assert_array_equal(res.collision, [True, True, False])
    np.testing.assert_allclose(res.contact_length[:2], 0.8 - 0.31)
    # A reversing turn that just misses the disc: the exact arc and the Euler polyline agree
    # to within the Euler step's error (the searched gap includes the 1 cm margin's offset).
    gap, _ = arc_clearance([0, 0, 0], [[-0.3, 0.4]], 3.0, [[-0.8, 0.0]], [0.3])
    euler = window_search([0, 0, 0], [0.0, 0.0], [-10, 0], [0, 0], [[-0.8, 0.0]], [0.3], limits,
                          DWA, paper.settings(integrator="euler"), commands=[[-0.3, 0.4]])
    assert 0 < gap[0, 0] < 0.1 and not euler.collision[0]
    assert euler.min_gap[0] == pytest.approx(gap[0, 0], abs=0.02)


@settings(max_examples=60)
@given(x=st.floats(0, 10), y=st.floats(0, 10), th=st.floats(-3.1, 3.1), v=st.floats(-0.5, 1),
       w=st.floats(-2, 2), seed=st.integers(0, 2**32 - 1), steps=st.sampled_from([1, 3, 30]))
def test_culled_evaluation_agrees_with_the_full_closed_form(x, y, th, v, w, seed, steps):
    # The search skips (sample, obstacle) pairs that cannot matter; what it reports must be
    # what the closed form over every pair says: gaps saturated at L, collisions, V_m.
    rng = np.random.default_rng(seed)
    centers, radii = rng.uniform(0, 10, (25, 2)), rng.uniform(0.2, 0.8, 25)
    limits = SimpleNamespace(**{**vars(PAPER), "v_min": -0.5})
    s = paper.settings(horizon_steps=steps)
    cmds = window_search([x, y, th], [v, w], [10, 10], [0, 0], centers, radii, limits, DWA,
                         s).commands
    ev = evaluate_samples(cmds, [x, y, th], [10, 10], [0, 0], centers, radii, limits, DWA, s)
    gap, contact = arc_clearance([x, y, th], cmds, s.horizon, centers, radii + s.collision_margin)
    true_gap = gap.min(axis=1) + s.collision_margin
    np.testing.assert_allclose(ev.min_gap, np.minimum(true_gap, 1.0), atol=1e-9)
    np.testing.assert_array_equal(ev.collision, gap.min(axis=1) <= 0.0)
    expected_braking = ~braking_admissible(cmds[:, 0], cmds[:, 1], contact.min(axis=1), limits)
    np.testing.assert_array_equal(ev.braking, expected_braking)
