"""Stuck criterion: hand cases of the definition, the vectorised form equals the per-step one."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from edwa_opt.errors import ConfigurationError
from edwa_opt.stuck import (StuckCriterion, is_stuck, may_be_stuck_next, stuck_steps,
                          window_steps)

C = StuckCriterion(window=1.0, displacement=0.2, progress=0.1)


def test_window_in_steps():
    assert window_steps(C, 0.1) == 10 and window_steps(C, 0.3) == 4


def test_too_short_a_history_is_never_stuck():
    assert not is_stuck(np.zeros((10, 2)), (5, 0), 0.1, C)      # 0.9 s
    assert is_stuck(np.zeros((11, 2)), (5, 0), 0.1, C)          # 1.0 s at a standstill


def test_hand_cases():
    t = np.arange(11)[:, None]
    towards = np.hstack((0.015 * t, 0 * t))       # 0.15 m closer: slow but progressing
    assert not is_stuck(towards, (5, 0), 0.1, C)
    sideways = np.hstack((0 * t, 0.015 * t))      # 0.15 m sideways, no approach: stuck
    assert is_stuck(sideways, (5, 0), 0.1, C)
    away = np.hstack((-0.03 * t, 0 * t))          # 0.3 m away from the goal: moving, not stuck
    assert not is_stuck(away, (5, 0), 0.1, C)
    back_and_forth = np.hstack((0.5 * np.sin(np.pi * t / 10), 0 * t))  # returns to the start
    assert is_stuck(back_and_forth, (5, 0), 0.1, C)


@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=40))
def test_vectorised_equals_per_step(steps):
    p = np.cumsum(np.array(steps) * 0.05, axis=0)
    flags = stuck_steps(p, (1.0, 2.0), 0.1, C)
    expected = [is_stuck(p[:k + 1], (1.0, 2.0), 0.1, C) for k in range(len(p))]
    assert flags.tolist() == expected


@pytest.mark.parametrize("field, value", [("window", 0.0), ("window", float("inf")),
                                          ("displacement", -0.1), ("progress", "x")])
def test_bad_criteria_name_the_field(field, value):
    with pytest.raises(ConfigurationError, match=field):
        StuckCriterion(**{field: value})


@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=14),
       st.floats(0.0, 0.3), st.floats(0, 2 * np.pi), st.floats(0.0, 1.0),
       st.sampled_from([(5.0, 0.0), (0.0, 0.3), (-0.2, -0.1)]))
def test_may_be_stuck_next_is_never_false_before_a_stuck_step(points, step, angle, frac, goal):
    """Whatever the next position within ``step`` of the last, if the criterion holds there,
    the look-ahead said so one step before (the recovery deadline's guarantee)."""
    history = 0.05 * np.cumsum(np.array(points, dtype=float), axis=0)
    move = frac * step * np.array([np.cos(angle), np.sin(angle)])
    after = np.vstack((history, history[-1] + move))
    if is_stuck(after, goal, 0.1, C):
        assert may_be_stuck_next(history, goal, 0.1, C, step)


def test_may_be_stuck_next_hand_cases():
    still = np.zeros((10, 2))                       # 0.9 s at a standstill
    assert may_be_stuck_next(still, (5, 0), 0.1, C, 0.0)          # stuck at the next step
    assert not may_be_stuck_next(still[:9], (5, 0), 0.1, C, 0.0)  # the window not full yet
    t = np.arange(10)[:, None]
    towards = np.hstack((0.03 * t, 0 * t))          # 0.27 m closer in 0.9 s
    assert not may_be_stuck_next(towards, (5, 0), 0.1, C, 0.0)
    # a step of 0.3 m could bring it back within the thresholds
    assert may_be_stuck_next(towards, (5, 0), 0.1, C, 0.3)
