"""The rules of the classic DWA sample program (with moving obstacles) that the paper's
simulation is built on, as pure vectorised functions.

``/work/shared/DESIGN.md`` ("Paper parameters") lists what the program does where the paper's
text is silent or ambiguous. Every function here is written from that rule text (not from any
program code) and sits beside the project's own reading of the same step:

============================  =================================  ===============================
step                          the program's rule (this module)   the project's default
============================  =================================  ===============================
clearance term l (eq. 6)      :func:`end_clearance`: distance    minimum gap along the swept arc
                              from the trajectory's END          (:mod:`formulations.geometry`)
                              position to the nearest obstacle
                              surface, capped at 2R = 1.0 m
admissibility (eq. 3)         :func:`braking_admissible_end`:    V_m: v² ≤ 2·a·(arc length to
                              end clearance > the discrete       first contact), plus a horizon
                              braking distance                   collision check
                              (:func:`braking_distance`)
grid over V_c ∩ V_d           :func:`program_axis`,              :func:`formulations.window.
                              :func:`program_samples`: from the  window_samples`: both edges,
                              lower edge in steps of dv (dω)     spacing at most dv (dω)
heading (eq. 7)               :func:`program_heading`:           ``1 − θ/π``
                              180° − angle, in degrees
prediction                    Euler steps (position along the    the exact arc
                              current heading, then the heading
                              turns): ``integrator="euler"`` of
                              :mod:`formulations.dynamics`
============================  =================================  ===============================

The Euler step needs nothing new: :func:`formulations.dynamics.unicycle_step` with
``integrator="euler"`` moves the position along the *current* heading and turns the heading
afterwards, which is the program's rule, and :func:`formulations.dynamics.rollout` repeats it.

:func:`evaluate_program_samples` puts the rules together for one planning step (prediction,
end clearance, admissibility, raw terms), scoring with the shared functions of
:mod:`formulations.costs`; its result has the attribute names of
:class:`formulations.search.SampleEvaluation` so that the window search can use either.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .costs import (ObjectiveWeights, floored_progress, heading_error, objective_terms,
                    running_progress, distance_weighted_heading)
from .dynamics import INTEGRATORS, rollout
from .evaluation import SampleEvaluation, frozen, frozen_terms
from .geometry import surface_distance
from .walls import as_walls, end_wall_clearance

__all__ = ["HEADING_RULES", "PROGRAM_CLEARANCE_CAP", "GRID_TOLERANCE", "end_clearance",
           "braking_distance", "braking_admissible_end", "program_axis", "program_samples",
           "program_heading", "ProgramEvaluation", "evaluate_program_samples"]

HEADING_RULES: tuple[str, ...] = ("eq7", "program")
"""How :func:`evaluate_program_samples` scores the heading: eq. 7's ``1 − θ/π``, or the
program's ``180° − θ`` in degrees (:func:`program_heading`)."""

PROGRAM_CLEARANCE_CAP = 1.0
"""The program's cap on the end clearance, 2R with R = 0.5 m the obstacles' radius, m."""

GRID_TOLERANCE = 1e-9
"""Relative slack with which :func:`program_axis` decides that the upper edge is a grid value."""


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a number in (0, inf), got {value!r}")
    return float(value)


def end_clearance(end_xy, centers, radii, cap: float = PROGRAM_CLEARANCE_CAP,
                  robot_radius: float = 0.0, walls=None) -> np.ndarray:
    """The program's clearance: distance from each trajectory's END position to the nearest
    obstacle surface, capped at ``cap``.

    ``min(min_j (‖p − c_j‖ − r_j − r_robot), cap)``: only where the trajectory ends counts, not
    how close it passes on the way (the project's default, the minimum along the swept arc, is
    never larger). Negative when the end position lies inside an obstacle; ``cap`` when there
    are no obstacles.

    Parameters
    ----------
    end_xy : array_like, shape (S, 2)
        End positions of the predicted trajectories, m.
    centers : array_like, shape (n, 2)
        Obstacle centres (the static snapshot the program plans on), m.
    radii : array_like, shape (n,)
        Obstacle radii, m.
    cap : float
        Largest value reported, m (> 0); the program's is 2R = 1.0 m
        (:data:`PROGRAM_CLEARANCE_CAP`).
    robot_radius : float
        Robot radius, m (≥ 0; the program's robot is a point).
    walls : array_like, shape (m, 2, 2), optional
        Line-segment walls (:mod:`formulations.walls`, not in the program): the end position's
        distance to the nearest wall minus ``robot_radius`` enters the minimum like an
        obstacle's surface, under the same cap. None or empty: no extra work.

    Returns
    -------
    numpy.ndarray, shape (S,)

    Examples
    --------
    An end 1.3 m from the centre of a 0.5 m disc is 0.8 m from its surface; 3 m away is capped:

    >>> end_clearance([[1.3, 0.0], [3.0, 0.0]], [[0.0, 0.0]], [0.5]).tolist()
    [0.8, 1.0]
    """
    cap = _positive("cap", cap)
    if not (math.isfinite(robot_radius) and robot_radius >= 0):
        raise ValueError(f"robot_radius must be a number in [0, inf) m, got {robot_radius!r}")
    end_xy = np.asarray(end_xy, dtype=float).reshape(-1, 2)
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    if radii.shape[0] != centers.shape[0]:
        raise ValueError(f"radii must have one entry per centre ({centers.shape[0]}), "
                         f"got {radii.shape[0]}")
    out = np.full(end_xy.shape[0], cap)
    if centers.shape[0]:
        gaps = surface_distance(end_xy, centers, radii, robot_radius)      # (S, n)
        out = np.minimum(gaps.min(axis=1), cap)
    if walls is not None and len(walls):
        out = np.minimum(out, end_wall_clearance(end_xy, as_walls(walls), robot_radius))
    return out


def braking_distance(v, decel: float, dt: float) -> np.ndarray:
    """The program's braking distance: Σ v_k·dt over the steps of braking at ``decel``.

    The speed starts at |v| and drops by ``decel·dt`` each period; every period in which it
    is still positive adds ``v_k·dt``, with v_k = |v| − k·decel·dt for k = 0, 1, …, n − 1 and
    n = ⌈|v| / (decel·dt)⌉ the number of positive terms. The sum of this arithmetic series is
    the closed form computed here (no loop)::

        d(v) = n·|v|·dt − decel·dt²·n(n − 1)/2

    When |v| is a whole number n of steps decel·dt, d = v²/(2·decel) + |v|·dt/2: the discrete
    sum exceeds the continuous braking distance of eq. 3 by half a period at the current speed
    (the first period is counted at the full speed).

    Parameters
    ----------
    v : array_like
        Linear velocities, m/s (the magnitude is used: reversing brakes the same way).
    decel : float
        Braking deceleration, m/s² (> 0; the program's a = 0.2 m/s²).
    dt : float
        Period, s (> 0).

    Returns
    -------
    numpy.ndarray
        Same shape as ``v``, m; 0 for v = 0.

    Examples
    --------
    0.05 m/s braking at 0.2 m/s² in 0.1 s periods: 0.05, 0.03, 0.01 m/s, so 0.009 m:

    >>> round(float(braking_distance(0.05, 0.2, 0.1)), 12)
    0.009
    """
    decel, dt = _positive("decel", decel), _positive("dt", dt)
    speed = np.abs(np.asarray(v, dtype=float))
    step = decel * dt
    # A term that rounding leaves at ~1e-17 m/s adds ~1e-18 m: the count's rounding is harmless.
    n = np.ceil(speed / step)
    return n * speed * dt - step * dt * n * (n - 1) / 2


def braking_admissible_end(clearance, v, decel: float, dt: float) -> np.ndarray:
    """The program's admissibility: a sample is kept when its end clearance exceeds its
    braking distance (strictly), ``end_clearance > braking_distance(v)``.

    It replaces eq. 3's V_m (stopping before the first contact along the arc) and the horizon
    collision check: a trajectory that passes through an obstacle but ends clear of it is kept.

    Parameters
    ----------
    clearance : array_like, shape (S,)
        :func:`end_clearance` of each sample, m.
    v : array_like, shape (S,)
        Linear velocity of each sample, m/s.
    decel, dt : float
        As in :func:`braking_distance`.

    Returns
    -------
    numpy.ndarray of bool, shape (S,)
    """
    return np.asarray(clearance, dtype=float) > braking_distance(v, decel, dt)


def program_axis(lo: float, hi: float, step: float) -> np.ndarray:
    """One axis of the program's grid: ``lo, lo + step, lo + 2·step, …`` up to ``hi``.

    The grid starts at the window's lower edge and advances in whole steps; the upper edge is a
    grid value only when the width is a whole number of steps ("edges included as the grid
    allows"), so unlike :func:`formulations.window.grid_axis` the spacing is exactly ``step``
    and the last value may fall short of ``hi`` by less than one step.

    Floating point: the count is ``floor(w/step + GRID_TOLERANCE·max(1, w/step)) + 1`` with
    w = hi − lo, so that a width which is a whole number of steps up to rounding (0.04/0.01 is
    4.000000000000001, 0.1/0.01 is 9.999999999999998) gets its upper edge, as the rule means,
    instead of losing it to a rounding error of 1e-16. Values are ``lo + k·step`` from the
    integer k (a running sum would accumulate error), and a last value within the tolerance
    of ``hi`` is set to ``hi`` exactly, so no value leaves ``[lo, hi]``.

    Parameters
    ----------
    lo, hi : float
        Window edges, ``lo <= hi``.
    step : float
        Grid step (> 0): the program's dv = 0.01 m/s or dω = 1°/s.

    Returns
    -------
    numpy.ndarray
        Strictly increasing values in ``[lo, hi]``; ``[lo]`` when ``lo == hi``.

    Examples
    --------
    >>> program_axis(0.0, 0.02, 0.01).tolist()
    [0.0, 0.01, 0.02]
    >>> program_axis(0.0, 0.025, 0.01).tolist()     # 0.025 is not on the grid
    [0.0, 0.01, 0.02]
    """
    step = _positive("step", step)
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
        raise ValueError(f"need finite lo <= hi, got [{lo}, {hi}]")
    ratio = (hi - lo) / step
    n = int(math.floor(ratio + GRID_TOLERANCE * max(1.0, ratio)))
    values = lo + step * np.arange(n + 1, dtype=float)
    if values[-1] > hi or math.isclose(values[-1], hi, rel_tol=0.0,
                                       abs_tol=GRID_TOLERANCE * max(1.0, ratio) * step):
        values[-1] = hi
    return values


def program_samples(window, dv: float, domega: float) -> np.ndarray:
    """The program's grid of commands over a window ``(v_lo, v_hi, ω_lo, ω_hi)`` (V_c ∩ V_d).

    The tensor product of :func:`program_axis` in v and in ω, in the layout of
    :func:`formulations.window.window_samples` (v-major: row ``i·n_ω + j`` is ``(v_i, ω_j)``).
    Unlike that grid it adds neither the current command nor the braking command: only what
    the steps from the lower edges reach.

    Parameters
    ----------
    window : (v_lo, v_hi, ω_lo, ω_hi)
        From :func:`formulations.window.dynamic_window`, m/s and rad/s.
    dv, domega : float
        Steps, m/s and rad/s (> 0); the program's are 0.01 m/s and 1°/s = π/180 rad/s.

    Returns
    -------
    numpy.ndarray, shape (n_v · n_ω, 2)

    Examples
    --------
    >>> program_samples((0.0, 0.02, -0.1, 0.1), 0.01, 0.1).shape      # 3 × 3
    (9, 2)
    """
    v_lo, v_hi, w_lo, w_hi = (float(c) for c in window)
    vs = program_axis(v_lo, v_hi, dv)
    ws = program_axis(w_lo, w_hi, domega)
    out = np.empty((vs.size, ws.size, 2))
    out[:, :, 0] = vs[:, None]
    out[:, :, 1] = ws[None, :]
    return out.reshape(-1, 2)


def program_heading(end_pose, goal, fold: bool = True) -> np.ndarray:
    """The program's heading term: 180° − the angle between the heading and the goal bearing
    at the end pose, in degrees.

    With ``fold=True`` (the angle between two directions, in [0°, 180°]) this is
    ``180·(1 − θ/π) = 180 · heading`` exactly, θ being eq. 7's angle
    (:func:`formulations.costs.heading_error`): it is proportional to eq. 7, so after eq. 12's
    sum normalisation, ``180·h_i / Σ_j 180·h_j = h_i / Σ_j h_j``, it ranks (and scores) every
    sample exactly as eq. 7 does, and under eq. 10 as printed (Dh = Dist·heading) it scales Dh
    by 180 as well. It does not under eq. 10's "error" reading, ``1 − Dist·(1 − heading)``,
    which needs a heading in [0, 1].

    With ``fold=False`` the angle is the absolute difference of the two angles as they are:
    the goal bearing from atan2 in (−180°, 180°] and the robot's heading θ as accumulated
    (never wrapped). That is where the program's heading stops being eq. 7's: when the
    difference exceeds 180° (a heading past ±180° of the bearing, or one that has turned
    through a full revolution), ``180 − |difference|`` is negative and no longer the angle
    between the directions; e.g. heading 170°, bearing −170°: folded 20° scores 160, unfolded
    340° scores −160. Negative terms also make eq. 12's sum ill-conditioned.

    Parameters
    ----------
    end_pose : array_like, shape (..., 3)
        ``[x, y, θ]`` at the trajectory end.
    goal : sequence of 2 floats
    fold : bool
        Fold the difference to the angle between the directions (default) or not.

    Returns
    -------
    numpy.ndarray, shape (...)
        Degrees; in [0, 180] with ``fold=True``.

    Examples
    --------
    Facing the goal scores 180, facing away 0, at right angles 90:

    >>> program_heading([[0, 0, 0], [0, 0, math.pi], [0, 0, -math.pi / 2]], (1, 0)).tolist()
    [180.0, 0.0, 90.0]
    """
    end_pose = np.asarray(end_pose, dtype=float)
    if fold:
        return 180.0 - np.degrees(heading_error(end_pose, goal))
    x, y, th = end_pose[..., 0], end_pose[..., 1], end_pose[..., 2]
    bearing = np.degrees(np.arctan2(goal[1] - y, goal[0] - x))
    return 180.0 - np.abs(bearing - np.degrees(th))


@dataclass(frozen=True, slots=True)
class ProgramEvaluation(SampleEvaluation):
    """Prediction, admissibility and raw terms of S commands under the program's rules.

    The attributes shared with :class:`formulations.search.SampleEvaluation` mean the same
    there and here (``min_gap`` is the clearance eq. 6 scores), so the window search can
    normalise and select from either. Arrays are read-only.

    Attributes
    ----------
    commands : ndarray (S, 2)
    end_poses : ndarray (S, 3)
        Pose at the end of each predicted trajectory.
    end_clearance : ndarray (S,)
        :func:`end_clearance`, capped, m (negative inside an obstacle).
    min_gap : ndarray (S,)
        The same values: l of eq. 6 under the program's rule.
    braking_distance : ndarray (S,)
        :func:`braking_distance` of each sample's v, m.
    contact_length : ndarray (S,)
        ``inf``: the program never asks where along the trajectory a contact happens.
    collision : ndarray (S,) of bool
        The end position lies in or on an obstacle (end clearance ≤ 0).
    braking : ndarray (S,) of bool
        Clear at the end, but not by more than the braking distance.
    terms : Mapping[str, ndarray (S,)]
        The raw terms of :func:`formulations.costs.objective_terms` (heading, Dist, Dh, dist,
        vel, progress floored at 0, aim) with the heading as ``heading_rule`` scores it, plus
        ``heading_deg``, the program's heading (:func:`program_heading`), always.
    """

    end_clearance: np.ndarray
    braking_distance: np.ndarray


def evaluate_program_samples(commands, pose, goal, start, centers, radii, limits,
                             weights: ObjectiveWeights, *, dt: float, horizon_steps: int,
                             clearance_cap: float = PROGRAM_CLEARANCE_CAP,
                             heading_rule: str = "program", fold: bool = True,
                             integrator: str = "euler", progress_mode: str = "end",
                             robot_radius: float = 0.0, walls=None) -> ProgramEvaluation:
    """Predict S constant commands, test their admissibility and compute their raw terms, all
    by the program's rules (one planning step before eq. 12-14's normalisation).

    1. Prediction: each (v, ω) held for ``horizon_steps`` periods of ``dt``
       (:func:`formulations.dynamics.rollout`, Euler steps by default), against the static
       snapshot ``centers`` (the program does not predict the obstacles' motion).
    2. Clearance: :func:`end_clearance` at the end position, capped at ``clearance_cap``.
    3. Admissibility: :func:`braking_admissible_end` with the robot's ``linear_accel``.
    4. Terms: :func:`formulations.costs.objective_terms` at the end pose with l = the end
       clearance (eq. 6 with L = ``weights.safe_distance``; with L equal to the cap, the
       program's 1.0 m, ``dist`` is the capped clearance itself), eq. 8's vel over
       [v_min, v_max], eq. 11's Dist; then, with ``heading_rule="program"``, heading in
       degrees (:func:`program_heading`) and Dh / aim recomputed from it
       (:func:`formulations.costs.distance_weighted_heading`).

    Parameters
    ----------
    commands : array_like, shape (S, 2)
        ``[v, ω]`` samples (e.g. :func:`program_samples`).
    pose : array_like, shape (3,)
        Current pose ``[x, y, θ]``.
    goal, start : array_like, shape (2,)
        Goal and episode start (eq. 11).
    centers : array_like, shape (n, 2)
        Obstacle centres now, m.
    radii : array_like, shape (n,)
        Obstacle radii, m.
    limits : Limits
        Robot limits (:class:`formulations.window.Limits`): ``linear_accel`` brakes, ``v_min``
        and ``v_max`` scale eq. 8.
    weights : ObjectiveWeights
    dt : float
        Period, s (> 0).
    horizon_steps : int
        Prediction periods (≥ 1); the program's 3.0 s at 0.1 s is 30.
    clearance_cap : float
        Cap of the end clearance, m (> 0).
    heading_rule : {"program", "eq7"}
        Heading in degrees (the program) or eq. 7's ``1 − θ/π``.
    fold : bool
        Passed to :func:`program_heading`.
    integrator : {"euler", "exact"}
        Prediction (:mod:`formulations.dynamics`); the program's is ``"euler"``.
    progress_mode : {"end", "mean"}
        Where the optional progress reward (``weights.progress``) is measured, as in
        :class:`formulations.search.SearchSettings`.
    robot_radius : float
        Robot radius, m.
    walls : array_like, shape (m, 2, 2), optional
        Line-segment walls; the end clearance counts them (:func:`end_clearance`).

    Returns
    -------
    ProgramEvaluation

    Raises
    ------
    ValueError
        For an invalid argument, and for ``heading_rule="program"`` with EDWA's "error"
        reading of eq. 10, ``1 − Dist·(1 − heading)``, which is defined for a heading in
        [0, 1], not in degrees (use ``heading_rule="eq7"``: same ranking for DWA).
    """
    if heading_rule not in HEADING_RULES:
        raise ValueError(f"heading_rule must be one of {HEADING_RULES}, got {heading_rule!r}")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    if progress_mode not in ("end", "mean"):
        raise ValueError(f"progress_mode must be one of ('end', 'mean'), got {progress_mode!r}")
    if heading_rule == "program" and weights.heading_term == "dh" and weights.reading == "error":
        raise ValueError("heading_rule='program' scores degrees; eq. 10's 'error' reading "
                         "needs eq. 7's heading in [0, 1]: use heading_rule='eq7'")
    dt = _positive("dt", dt)
    if isinstance(horizon_steps, bool) or int(horizon_steps) != horizon_steps or horizon_steps < 1:
        raise ValueError(f"horizon_steps must be an integer >= 1, got {horizon_steps!r}")
    cmds = np.array(commands, dtype=float).reshape(-1, 2)
    pose = np.asarray(pose, dtype=float).reshape(3)
    v = cmds[:, 0]
    positions = rollout(pose, cmds, dt, int(horizon_steps), integrator)      # (S, K + 1, 3)
    end_poses = positions[:, -1]
    clear = end_clearance(end_poses[:, :2], centers, radii, clearance_cap, robot_radius, walls)
    brake = braking_distance(v, limits.linear_accel, dt)
    collision = clear <= 0.0
    braking = ~collision & ~braking_admissible_end(clear, v, limits.linear_accel, dt)
    terms = dict(objective_terms(end_poses, v, clear, goal, start, limits.v_max, weights,
                                 v_min=limits.v_min))
    terms["heading_deg"] = program_heading(end_poses, goal, fold)
    if heading_rule == "program":
        terms["heading"] = terms["heading_deg"]
        terms["weighted_heading"] = distance_weighted_heading(terms["heading"], terms["goal_distance_ratio"], weights.reading)
        terms["aim"] = terms["weighted_heading"] if weights.heading_term == "dh" else terms["heading"]
    if weights.progress > 0 and progress_mode == "mean":
        terms["progress"] = running_progress(positions[:, 1:], goal, start)
    terms["progress"] = floored_progress(terms["progress"])
    shape = v.shape
    return ProgramEvaluation(commands=frozen(cmds, True), end_poses=frozen(end_poses, True),
                             end_clearance=frozen(clear, True), min_gap=frozen(clear, True),
                             braking_distance=frozen(brake, True),
                             contact_length=frozen(np.full(shape, np.inf)),
                             collision=frozen(collision, True), braking=frozen(braking, True),
                             terms=frozen_terms({key: np.array(val, dtype=float)
                                                 for key, val in terms.items()}))
