"""The cost terms of formulations.costs (eq. 5-14) and the additions the NMPC relies on: smooth
clearance, kink smoothing, running progress, symbolic goal and start."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from formulations.costs import (TERM_KEYS, clearance, goal_distance_ratio, heading,
                                heading_error, objective_terms, running_progress,
                                smooth_clearance, trajectory_terms)
from formulations.dynamics import rollout_sequence
from tests import paper

GOAL, START = np.array([10.0, 10.0]), np.array([0.0, 0.0])


def test_term_keys_explain_themselves():
    terms = objective_terms(np.zeros(3), 0.5, 0.5, [1.0, 0.0], [0.0, 0.0], 1.0,
                            paper.weights())
    assert tuple(terms) == TERM_KEYS
    lowered = [key.lower() for key in TERM_KEYS]
    assert len(set(lowered)) == len(lowered)   # no two keys differ only by case


@pytest.mark.parametrize("reading", ["paper", "error"])
def test_straight_run_has_closed_form_terms(reading):
    """Straight at the goal (10, 0) from the start (0, 0) at 0.5 m/s for 2 s: the end pose is
    (1, 0, 0), so heading = 1, Dist = 0.9, progress = 0.1, vel = 0.5, and l = 0.4 m gives
    dist = 0.4 (L = 1)."""
    weights = paper.weights(heading_term="dh", reading=reading)
    commands = np.tile([0.5, 0.0], (20, 1))
    poses = rollout_sequence([0.0, 0.0, 0.0], commands, 0.1)
    terms = trajectory_terms(poses, commands, 0.4, [10.0, 0.0], [0.0, 0.0], 1.0, weights)
    assert tuple(terms) == TERM_KEYS and all(isinstance(v, float) for v in terms.values())
    dh = 0.9 if reading == "paper" else 1.0
    expected = {"heading": 1.0, "goal_distance_ratio": 0.9, "weighted_heading": dh,
                "clearance": 0.4, "velocity": 0.5, "progress": 0.1, "aim": dh}
    assert terms == pytest.approx(expected, abs=1e-12)
    # progress averaged over x_1 … x_20: 1 − mean_k (10 − 0.05 k)/10 = 0.005 · 10.5
    mean = trajectory_terms(poses, commands, 0.4, [10.0, 0.0], [0.0, 0.0], 1.0, weights,
                            progress_mode="mean")
    assert mean["progress"] == pytest.approx(0.0525, abs=1e-12)
    assert {k: v for k, v in mean.items() if k != "progress"} == \
        {k: v for k, v in terms.items() if k != "progress"}


def test_velocity_is_the_mean_command_and_a_held_command_is_accepted():
    commands = np.column_stack((np.linspace(0.0, 1.0, 11), np.zeros(11)))
    poses = rollout_sequence([0.0, 0.0, 0.0], commands, 0.1)
    terms = trajectory_terms(poses, commands, math.inf, [5.0, 5.0], [0.0, 0.0], 1.0,
                             paper.weights())
    assert terms["velocity"] == pytest.approx(0.5) and terms["clearance"] == 1.0
    assert terms["aim"] == terms["heading"]          # DWA's aim
    held = trajectory_terms(poses[:2], [0.25, 0.0], 0.2, [5.0, 5.0], [0.0, 0.0], 1.0,
                            paper.weights())
    assert held["velocity"] == 0.25
    with pytest.raises(ValueError, match="progress_mode must be one of"):
        trajectory_terms(poses, commands, 1.0, [5, 5], [0, 0], 1.0, paper.weights(),
                         progress_mode="start")


def test_smooth_clearance_tends_to_eq6():
    l = np.linspace(-1.0, 3.0, 401)
    errors = [np.max(np.abs(smooth_clearance(l, 1.0, s) - clearance(l, 1.0)))
              for s in (5.0, 20.0, 100.0, 1e4)]
    assert all(e <= math.log(2) / s + 1e-12 for e, s in zip(errors, (5.0, 20.0, 100.0, 1e4)))
    assert errors == sorted(errors, reverse=True) and errors[-1] < 1e-4
    values = smooth_clearance(np.linspace(-0.5, 1.5, 201), 1.0, 20.0)  # before rounding to 1
    assert np.all(np.diff(values) > 0) and np.all((values > 0) & (values < 1))


def test_smooth_clearance_no_overflow_and_symbolic_matches_numeric():
    assert smooth_clearance(np.array([1e6, -1e6]), 1.0).tolist() == [1.0, 0.0]
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [smooth_clearance(x, 0.7, 20.0)])
    for value in (-0.3, 0.0, 0.35, 0.7, 2.0):
        assert float(f(value)) == pytest.approx(float(smooth_clearance(value, 0.7, 20.0)),
                                                abs=1e-14)


@pytest.mark.parametrize("call, match", [
    (lambda: smooth_clearance(0.5, 0.0), "safe_distance"),
    (lambda: smooth_clearance(0.5, 1.0, sharpness=0.0), "sharpness"),
    (lambda: heading([0, 0, 0], GOAL, smoothing=-1.0), "smoothing"),
    (lambda: goal_distance_ratio([0, 0, 0], GOAL, START, smoothing=-1.0), "smoothing"),
])
def test_cost_additions_reject_bad_arguments(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_kink_smoothing_is_bounded_and_zero_is_the_paper_definition():
    rng = np.random.default_rng(3)
    poses = np.column_stack((rng.uniform(0, 10, (200, 2)), rng.uniform(-4, 4, 200)))
    eps = 0.05
    assert np.array_equal(heading(poses, GOAL, 0.0), heading(poses, GOAL))
    gap = heading(poses, GOAL) - heading(poses, GOAL, eps)
    assert np.all(gap <= 1e-15) and np.all(gap >= -eps / math.pi - 1e-15)
    span = np.hypot(*(GOAL - START))
    d_gap = goal_distance_ratio(poses, GOAL, START) - goal_distance_ratio(poses, GOAL, START, eps)
    assert np.all((d_gap >= -1e-15) & (d_gap <= eps / span + 1e-15))
    # the smoothed error is 0 (not ε) when the pose points at the goal
    assert heading_error([0.0, 0.0, math.pi / 4], GOAL, eps) == pytest.approx(0.0, abs=1e-12)


def test_symbolic_goal_and_start_give_the_numeric_dist():
    pose, goal, start = ca.SX.sym("q", 3), ca.SX.sym("g", 2), ca.SX.sym("s", 2)
    f = ca.Function("f", [pose, goal, start], [goal_distance_ratio(pose, goal, start, 0.01)])
    q = np.array([3.0, 4.0, 0.2])
    assert float(f(q, GOAL, START)) == pytest.approx(
        float(goal_distance_ratio(q, GOAL, START, 0.01)), rel=1e-14)


def test_running_progress_is_one_minus_mean_dist():
    poses = np.array([[[0.0, 0.0, 0.0], [5.0, 5.0, 0.0], [10.0, 10.0, 0.0]]])
    assert running_progress(poses, GOAL, START).tolist() == pytest.approx([0.5])
    sym = [ca.SX.sym(f"q{k}", 3) for k in range(3)]
    f = ca.Function("f", sym, [running_progress(sym, GOAL, START)])
    assert float(f(*poses[0])) == pytest.approx(0.5)


def test_normalised_objective_with_window_sums_is_eq12_to_14():
    """With the sums over the masked samples, G of each sample is objective(..., "sum");
    a term whose sum is 0 carries no preference; symbols give the numbers."""
    from formulations.costs import NORMALISED_TERMS, normalised_objective, objective, window_sums

    rng = np.random.default_rng(4)
    terms = {key: rng.uniform(0.0, 1.0, 40) for key in NORMALISED_TERMS}
    terms["progress"][:] = 0.0
    mask = rng.uniform(size=40) > 0.3
    w = paper.weights(progress=0.5)
    sums = window_sums(terms, mask)
    assert sums["progress"] == 0.0
    assert sums["aim"] == pytest.approx(terms["aim"][mask].sum(), rel=1e-15)
    expected = objective(terms, w, "sum", mask)
    np.testing.assert_allclose(normalised_objective(terms, sums, w)[mask], expected[mask],
                               rtol=1e-14)
    x = ca.SX.sym("x", 4)
    s = ca.SX.sym("s", 4)
    g = ca.Function("g", [x, s], [normalised_objective(
        dict(zip(NORMALISED_TERMS, ca.vertsplit(x))), s, w)])
    i = int(np.flatnonzero(mask)[0])
    value = float(g([terms[k][i] for k in NORMALISED_TERMS],
                    [sums[k] for k in NORMALISED_TERMS]))
    assert value == pytest.approx(expected[i], rel=1e-14)
