"""The window search's goal-progress term (progress_mode "end"/"mean", on the NMPC's footing)
and signed terms under sum normalisation (eq. 8 over [v_min, v_max], progress floored at 0)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formulations import costs
from formulations.costs import floored_progress, objective_terms, velocity
from formulations.nmpc import build_program, obstacle_slots
from formulations.nmpc_spec import PROGRESS_MODES as NMPC_PROGRESS_MODES
from formulations.search import (SCORED_TERMS, evaluate_samples, score_samples,
                                 select_sample, window_search)
from tests import paper

PAPER = SimpleNamespace(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0, angular_accel=4.0)
REVERSING = SimpleNamespace(v_min=-0.5, v_max=1.0, omega_max=2.0, linear_accel=3.0,
                            angular_accel=4.0)


# -- the option ------------------------------------------------------------------------------

def test_progress_modes_are_the_nmpcs():
    assert costs.PROGRESS_MODES == NMPC_PROGRESS_MODES == ("end", "mean")
    assert paper.settings().progress_mode == "end"
    with pytest.raises(ValueError, match=r"progress_mode must be one of \('end', 'mean'\)"):
        paper.settings(progress_mode="start")


# -- a three-sample example, by hand ---------------------------------------------------------

def _straight(mode, normalisation="sum"):
    """Robot at the origin heading +x, goal (4, 0), start (0, 0), no obstacles, dt = 1 s and
    two steps; straight samples v = -1, 0, 1, 1.5 m/s with v ∈ [-1, 1.5]."""
    limits = SimpleNamespace(v_min=-1.0, v_max=1.5, omega_max=2.0, linear_accel=3.0,
                             angular_accel=4.0)
    weights = paper.weights(alpha=0.0, beta=0.0, gamma=0.4, progress=1.0)
    s = paper.settings(dt=1.0, horizon_steps=2, normalisation=normalisation,
                       progress_mode=mode, collision_margin=0.0)
    return window_search([0, 0, 0], [0, 0], [4, 0], [0, 0], [], [], limits, weights, s,
                         commands=[[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.5, 0.0]])


@pytest.mark.parametrize("dynamics", ["exact", "euler"])
def test_three_sample_progress_by_hand(dynamics):
    # States x_1, x_2 at x = v, 2v; Dist = |4 - x|/4.
    #   v = 0:   Dist 1, 1            mean 1      end 1     progress mean 0,     end 0
    #   v = 1:   Dist 3/4, 1/2        mean 5/8    end 1/2   progress mean 3/8,   end 1/2
    #   v = 1.5: Dist 5/8, 1/4        mean 7/16   end 1/4   progress mean 9/16,  end 3/4
    #   v = -1:  Dist 5/4, 3/2        (farther than the start: floored to 0)
    mean, end = _straight("mean"), _straight("end")
    np.testing.assert_allclose(mean.terms["progress"], [0, 0, 3 / 8, 9 / 16], atol=1e-12)
    np.testing.assert_allclose(end.terms["progress"], [0, 0, 1 / 2, 3 / 4], atol=1e-12)
    # eq. 8 over [v_min, v_max] = [-1, 1.5]: (v + 1)/2.5
    np.testing.assert_allclose(mean.terms["velocity"], [0, 0.4, 0.8, 1.0], atol=1e-12)
    # sum normalisation (eq. 12-14): progress sums 15/16 (mean) and 5/4 (end), vel 2.2
    vel_n = np.array([0, 0.4, 0.8, 1.0]) / 2.2
    np.testing.assert_allclose(mean.scores, 0.4 * vel_n + np.array([0, 0, 0.4, 0.6]),
                               atol=1e-12)
    np.testing.assert_allclose(end.scores, 0.4 * vel_n + np.array([0, 0, 0.4, 0.6]), atol=1e-12)
    assert mean.chosen == end.chosen == 3
    if dynamics == "euler":  # straight lines: the Euler rollout is the same path
        s = paper.settings(dt=1.0, horizon_steps=2, progress_mode="mean", integrator="euler",
                           collision_margin=0.0)
        ev = evaluate_samples([[1.0, 0.0], [1.5, 0.0]], [0, 0, 0], [4, 0], [0, 0], [], [],
                              PAPER, paper.weights(progress=1.0), s)
        np.testing.assert_allclose(ev.terms["progress"], [3 / 8, 9 / 16], atol=1e-12)


def test_progress_weight_zero_leaves_the_mode_without_effect():
    a, b = (window_search([1, 2, 0.3], [0.4, 0.2], [10, 10], [0, 0], [[3, 3]], [0.5], PAPER,
                          paper.weights(heading_term="dh"), paper.settings(progress_mode=m))
            for m in ("end", "mean"))
    np.testing.assert_array_equal(a.scores, b.scores)


# -- equal footing with the NMPC -------------------------------------------------------------

@pytest.mark.parametrize("command", [(0.6, 0.4), (0.9, -0.8), (-0.3, 0.5)])
def test_constant_trajectory_scores_the_same_in_edwa_and_in_the_nmpc(command):
    """A constant command's trajectory, scored by the window search (progress_mode "mean",
    the robot's v_min < 0) and by the NMPC program's own terms: same progress and vel."""
    weights = paper.weights(heading_term="dh", progress=1.0)
    spec = paper.nmpc_spec(max_obstacles=2, v_min=REVERSING.v_min, weights=weights, progress_mode="mean")
    program = build_program(spec)
    goal, start = np.array([10.0, 10.0]), np.array([0.0, 0.0])
    centers, radii = np.array([[4.0, 1.0], [1.0, 4.5]]), np.array([0.5, 0.5])
    state = np.array([2.0, 2.5, 0.7, 0.3, 0.1])
    c, v, r, _ = obstacle_slots(state[:2], centers, np.zeros_like(centers), radii, 2)
    p = program.parameters(state, goal, start, c, v, r)
    nmpc = program.terms(program.guess_from_commands(np.array(command), p), p)
    ev = evaluate_samples(np.array([command]), state[:3], goal, start, centers, radii, REVERSING,
                          weights, paper.settings(normalisation="none", progress_mode="mean",
                                                  collision_margin=0.0))
    assert nmpc["progress"] > 0   # where the window search's floor does not act
    for key in ("progress", "velocity", "heading", "goal_distance_ratio", "weighted_heading", "aim"):
        assert float(ev.terms[key][0]) == pytest.approx(nmpc[key], abs=1e-9), key
    assert nmpc["velocity"] == pytest.approx((command[0] + 0.5) / 1.5, abs=1e-12)


# -- signed terms under sum normalisation ----------------------------------------------------

def test_velocity_over_the_box():
    v = np.linspace(-0.5, 1.0, 7)
    np.testing.assert_array_equal(velocity(v, 1.0), v / 1.0)            # eq. 8 as printed
    out = velocity(v, 1.0, v_min=-0.5)
    np.testing.assert_allclose(out, (v + 0.5) / 1.5, atol=1e-15)
    assert out.min() == 0.0 and out.max() == 1.0
    with pytest.raises(ValueError, match="v_min must be < v_max"):
        velocity(v, 1.0, v_min=1.0)
    assert floored_progress([0.3, -0.2, 0.0]).tolist() == [0.3, 0.0, 0.0]
    # objective_terms' old signature still works, and keeps the signed 1 - Dist (the NMPC's)
    terms = objective_terms(np.array([[-5.0, 0.0, 0.0]]), np.array([0.5]), np.array([2.0]),
                            [10, 0], [0, 0], 1.0, paper.weights())
    assert terms["progress"][0] == pytest.approx(-0.5) and terms["velocity"][0] == 0.5


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-4, 10), y=st.floats(-4, 10), th=st.floats(-3.1, 3.1),
       v=st.floats(-0.5, 1.0), w=st.floats(-2, 2), seed=st.integers(0, 2**32 - 1),
       edwa=st.booleans(), mode=st.sampled_from(["end", "mean"]))
def test_reversing_robot_keeps_normalised_terms_in_unit_interval(x, y, th, v, w, seed, edwa,
                                                                 mode):
    """v_min < 0 and starts behind the start (Dist > 1): every normalised term lies in [0, 1]
    and sums to 1 over the admissible samples (or is 0 everywhere: no preference). The
    ``error`` reading of eq. 10 is left out: 1 - Dist·(1 - heading) is itself negative for
    Dist > 1 and a heading away from the goal."""
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-4, 10, (12, 2))
    weights = paper.weights(heading_term="dh" if edwa else "heading", progress=1.0)
    res = window_search([x, y, th], [v, w], [10, 10], [0, 0], centers, np.full(12, 0.5),
                        REVERSING, weights, paper.settings(n_v=9, n_omega=11, progress_mode=mode))
    ok = res.admissible
    if not ok.any():
        return
    assert np.all(res.terms["velocity"] >= 0) and np.all(res.terms["velocity"] <= 1)
    for key in SCORED_TERMS:
        values = res.normalised[key]
        assert np.all(values >= 0) and np.all(values <= 1 + 1e-12), key
        total = values[ok].sum()
        assert total == pytest.approx(1.0, abs=1e-9) or np.all(values == 0), key
    assert np.all(np.isfinite(res.scores[ok])) and np.nanmax(res.scores) <= 0.4 + 0.3 + 0.4 + 1


@pytest.mark.parametrize("seed", range(6))
def test_paper_robot_choice_is_unchanged(seed):
    """v_min = 0: vel is v/v_max bit for bit and every choice is the one the terms of before
    (v/v_max and the unfloored 1 - Dist) give."""
    rng = np.random.default_rng(seed)
    pose = np.array([*rng.uniform(0, 6, 2), rng.uniform(-3, 3)])
    vel = np.array([rng.uniform(0, 1), rng.uniform(-2, 2)])
    centers = rng.uniform(0, 10, (15, 2))
    for weights in (paper.weights(), paper.weights(heading_term="dh"),
                    paper.weights(heading_term="dh", reading="error"),
                    paper.weights(heading_term="dh", progress=0.5)):
        res = window_search(pose, vel, [10, 10], [0, 0], centers, np.full(15, 0.5), PAPER,
                            weights, paper.settings())
        np.testing.assert_array_equal(res.terms["velocity"], res.commands[:, 0] / PAPER.v_max)
        old = dict(res.terms, progress=1 - res.terms["goal_distance_ratio"])
        _, scores = score_samples(old, res.admissible, weights, "sum")
        np.testing.assert_allclose(res.scores, scores, atol=1e-12)
        assert res.chosen == select_sample(scores, res.commands)
