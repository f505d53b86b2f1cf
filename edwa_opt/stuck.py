"""Stuck detection: no progress over a window of time.

Definition (used by :func:`edwa_opt.simulator.simulate` when given a criterion, and by
:class:`edwa_opt.recovery.RecoveryPlanner`): at time t_k the robot is **stuck** when the
episode has lasted at least ``window`` seconds and, between t_k − window and t_k,

- its position moved by less than ``displacement`` metres (net, start to end of the window),
  and
- its distance to the goal shrank by less than ``progress`` metres.

Both conditions together: a robot standing still, turning in place or oscillating about a
point is stuck; one creeping towards the goal by at least ``progress`` per window is not,
and neither is one making a detour (it moves). Oscillations of an amplitude above
``displacement`` that end where they began are caught too (the displacement is net).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .validation import require_number

__all__ = ["StuckCriterion", "window_steps", "is_stuck", "stuck_steps", "may_be_stuck_next"]


@dataclass(frozen=True, slots=True)
class StuckCriterion:
    """When a robot counts as stuck (see the module docstring).

    Parameters
    ----------
    window : float
        Length of the look-back window, s, in (0, 1e4]; longer than any recovery manoeuvre, so that
        a robot rotating in place to recover is not declared stuck while it does so.
    displacement : float
        Net motion over the window below which the robot has not moved, m, in [0, 1e3].
    progress : float
        Approach to the goal over the window below which there is no progress, m, in
        [0, 1e3].
    """

    window: float = 10.0
    displacement: float = 0.25
    progress: float = 0.1

    def __post_init__(self) -> None:
        # finite upper bounds: an infinite window or distance would make every robot stuck
        require_number("window", self.window, lo=0.0, lo_open=True, hi=1e4)
        require_number("displacement", self.displacement, lo=0.0, hi=1e3)
        require_number("progress", self.progress, lo=0.0, hi=1e3)


def window_steps(criterion: StuckCriterion, dt: float) -> int:
    """The window in control periods of ``dt`` seconds (at least 1, rounded up)."""
    return max(1, int(math.ceil(criterion.window / dt - 1e-9)))


def is_stuck(positions, goal, dt: float, criterion: StuckCriterion) -> bool:
    """Whether the robot is stuck at the last of ``positions`` (one per control period).

    Parameters
    ----------
    positions : array_like (n + 1, 2)
        Robot positions at t_0 … t_n, m.
    goal : (float, float)
    dt : float
        Control period, s.
    criterion : StuckCriterion

    Returns
    -------
    bool
        False while fewer than ``window`` seconds have passed.
    """
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    n = window_steps(criterion, dt)
    if p.shape[0] <= n:
        return False
    a, b = p[-1 - n], p[-1]
    g = np.asarray(goal, dtype=float)
    moved = float(np.hypot(*(b - a)))
    approach = float(np.hypot(*(a - g)) - np.hypot(*(b - g)))
    return moved < criterion.displacement and approach < criterion.progress


def stuck_steps(positions, goal, dt: float, criterion: StuckCriterion) -> np.ndarray:
    """:func:`is_stuck` at every step of a whole history, vectorised: a bool array (n + 1,)."""
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    n = window_steps(criterion, dt)
    out = np.zeros(p.shape[0], dtype=bool)
    if p.shape[0] <= n:
        return out
    a, b = p[:-n], p[n:]
    g = np.asarray(goal, dtype=float)
    moved = np.hypot(*(b - a).T)
    approach = np.hypot(*(a - g).T) - np.hypot(*(b - g).T)
    out[n:] = (moved < criterion.displacement) & (approach < criterion.progress)
    return out


def may_be_stuck_next(positions, goal, dt: float, criterion: StuckCriterion,
                      step: float) -> bool:
    """Whether :func:`is_stuck` could hold one control period from now, when the robot moves
    by at most ``step`` metres over that period.

    With positions p_0 … p_n and a window of n_w periods, the next check compares p_{n+1}
    with a = p_{n+1-n_w}. Since |p_{n+1} − p_n| ≤ step, the net motion will be at least
    |p_n − a| − step and the approach to the goal at least (|a − g| − |p_n − g|) − step; the
    criterion can hold next only if both lower bounds are below its thresholds. The answer is
    conservative: it may be True a step early, never False before a stuck step (the recovery
    wrapper's guarantee, :mod:`edwa_opt.recovery`).

    Parameters
    ----------
    positions : array_like (n + 1, 2)
        Robot positions at t_0 … t_n (one per control period), m.
    goal : (float, float)
    dt : float
        Control period, s.
    criterion : StuckCriterion
    step : float
        Bound on the distance moved over the next period, m (≥ 0; e.g. |v|·dt).
    """
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    n = window_steps(criterion, dt)
    if p.shape[0] < n:  # after the next step the episode is still shorter than the window
        return False
    a, b = p[-n], p[-1]
    g = np.asarray(goal, dtype=float)
    moved_low = float(np.hypot(*(b - a))) - step
    approach_low = float(np.hypot(*(a - g)) - np.hypot(*(b - g))) - step
    return moved_low < criterion.displacement and approach_low < criterion.progress
