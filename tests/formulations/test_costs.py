"""Cost terms (formulations.costs): the shared term keys and the terms of one trajectory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from formulations.costs import (TERM_KEYS, ObjectiveWeights, objective_terms,
                                trajectory_terms)
from formulations.nmpc_inputs import rollout_sequence
from tests import paper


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
