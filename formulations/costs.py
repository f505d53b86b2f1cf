"""Cost terms of DWA (eq. 5-8) and EDWA (eq. 9-14), written once for numpy and CasADi.

Every planner scores trajectories with these functions: the window search evaluates them on
arrays of samples, the NMPC on CasADi symbols. Each term is a *reward* in [0, 1] (higher is
better), as in the paper; the NMPC minimises the negated objective.

Poses follow :mod:`formulations.dynamics`: ``[x, y, θ]`` along the last axis (numpy) or a
CasADi column of length 3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Mapping

import numpy as np

from . import backend as B

__all__ = [
    "HEADING_TERMS",
    "READINGS",
    "NORMALISATIONS",
    "heading_error",
    "heading",
    "clearance",
    "smooth_clearance",
    "velocity",
    "VELOCITY_RULES",
    "goal_distance_ratio",
    "PROGRESS_MODES",
    "running_progress",
    "floored_progress",
    "distance_weighted_heading",
    "normalise",
    "ObjectiveWeights",
    "TERM_KEYS",
    "objective_terms",
    "trajectory_terms",
    "objective",
    "NORMALISED_TERMS",
    "window_sums",
    "normalised_objective",
]

HEADING_TERMS: tuple[str, ...] = ("heading", "dh")
READINGS: tuple[str, ...] = ("paper", "error")
NORMALISATIONS: tuple[str, ...] = ("sum", "none")
VELOCITY_RULES: tuple[str, ...] = ("affine", "forward")
"""How eq. 8's vel scores a velocity box that allows reversing (:func:`velocity`)."""
PROGRESS_MODES: tuple[str, ...] = ("end", "mean")
"""Where the goal-progress reward is measured: 1 − Dist at the trajectory's end, or
:func:`running_progress` over its predicted states (the same names as the NMPC's spec)."""


def _xyt(pose):
    if B.is_symbolic(pose):
        return pose[0], pose[1], pose[2]
    pose = np.asarray(pose, dtype=float)
    return pose[..., 0], pose[..., 1], pose[..., 2]


def _smooth_abs(x, smoothing: float):
    # |x| itself, or sqrt(x² + ε²) - ε: smooth, within ε of |x|, and 0 at x = 0.
    if smoothing == 0:
        return B.fabs(x)
    if smoothing < 0:
        raise ValueError(f"smoothing must be >= 0, got {smoothing!r}")
    return B.sqrt(x * x + smoothing**2) - smoothing


def heading_error(pose, goal, smoothing: float = 0.0):
    """Angle θ between the robot's heading and the bearing of the goal, in [0, π] rad.

    This is the "angle difference" of eq. 7, wrapped to [-π, π] before its magnitude is taken.
    ``smoothing`` ε ≥ 0 (rad) replaces the magnitude's kink at θ = 0, where a heading that
    points at the goal sits, by sqrt(θ² + ε²) - ε (within ε of |θ|) for gradient-based
    optimisers; 0, the default, is the paper's definition.
    """
    x, y, th = _xyt(pose)
    bearing = B.atan2(goal[1] - y, goal[0] - x)
    return _smooth_abs(B.wrap_angle(bearing - th), smoothing)


def heading(pose, goal, smoothing: float = 0.0):
    """Eq. 7: ``heading = 1 - θ/π`` at the given (trajectory-end) pose; 1 points at the goal.

    ``smoothing`` as in :func:`heading_error`.
    """
    return 1 - heading_error(pose, goal, smoothing) / math.pi


def clearance(distance, safe_distance: float):
    """Eq. 6: ``dist = l/L`` for 0 < l < L, 1 for l ≥ L, and 0 for contact (l ≤ 0).

    Parameters
    ----------
    distance : array_like or symbol
        l, the smallest surface-to-surface distance to an obstacle along the trajectory, m.
    safe_distance : float
        L > 0, the distance beyond which clearance no longer matters, m.
    """
    if safe_distance <= 0:
        raise ValueError(f"safe_distance must be > 0 m, got {safe_distance!r}")
    return B.fmin(B.fmax(distance / safe_distance, 0.0), 1.0)


def _softplus(a):
    # log(1 + e^a) written so that it never overflows: max(a, 0) + log1p(e^-|a|). The two
    # kinks cancel, so value, gradient and Hessian are those of the smooth function.
    return B.fmax(a, 0.0) + B.log1p(B.exp(-B.fabs(a)))


def smooth_clearance(distance, safe_distance: float, sharpness: float = 20.0):
    """A smooth, strictly increasing clearance that tends to eq. 6 as ``sharpness`` grows.

    With z = l/L and s = ``sharpness``::

        dist_s(l) = (softplus(s·z) - softplus(s·(z - 1))) / s,   softplus(a) = log(1 + e^a)

    Since softplus(s·a)/s differs from max(a, 0) by at most log(2)/s (at a = 0), dist_s tends
    uniformly to max(z, 0) - max(z - 1, 0) = min(max(z, 0), 1), the clearance of eq. 6, with
    ``|dist_s - dist| ≤ log(2)/s``. Unlike eq. 6 it has a gradient everywhere, which is what
    a continuous optimiser (the NMPC) needs; it lies in (0, 1).

    Parameters
    ----------
    distance : array_like or symbol
        l, the smallest surface-to-surface distance along the trajectory, m.
    safe_distance : float
        L > 0 of eq. 6, m.
    sharpness : float
        s > 0, dimensionless; 20 keeps the error below 0.035 (in units of the term).

    Examples
    --------
    >>> import numpy as np
    >>> np.round(smooth_clearance([0.0, 0.5, 2.0], 1.0, sharpness=1e4), 4).tolist()
    [0.0001, 0.5, 1.0]
    """
    if safe_distance <= 0:
        raise ValueError(f"safe_distance must be > 0 m, got {safe_distance!r}")
    if not sharpness > 0:
        raise ValueError(f"sharpness must be > 0, got {sharpness!r}")
    if not B.is_symbolic(distance):
        distance = np.asarray(distance, dtype=float)
    z = distance / safe_distance
    return (_softplus(sharpness * z) - _softplus(sharpness * (z - 1))) / sharpness


def velocity(v, v_max: float, v_min: float = 0.0, rule: str = "affine",
             smoothing: float = 0.0):
    """Eq. 8's velocity reward ``vel``, for a box [v_min, v_max] that may allow reversing.

    ``rule="affine"``
        ``vel = (v - v_min)/(v_max - v_min)``: every v ∈ [v_min, v_max] in [0, 1], increasing in
        v. With v_min = 0 (the paper's robot) this is eq. 8 exactly, ``v / v_max``.
    ``rule="forward"``
        ``vel = max(v, 0)/v_max``: eq. 8 for forward motion, no reward (and no penalty) for
        reversing. Equal to eq. 8, hence to ``"affine"``, whenever v_min = 0.

    Why ``"forward"`` exists: under eq. 12-14's sum normalisation only a term's *differences*
    across the samples divided by its *sum* matter. The affine form gives standing still
    ``-v_min/(v_max - v_min)`` (1/3 for v_min = -0.5, v_max = 1) and every sample that much
    on top of its forward reward, so the sum grows and the normalised advantage of driving
    forwards shrinks; the clearance gained by backing off (or standing) then outweighs it and
    a reversing robot stands still (issue 12). ``max(v, 0)`` keeps the velocity term
    non-negative (eq. 12's sum stays well defined, unlike the signed ``v / v_max``) and its
    contrast that of the forward-only robot, so forward progress is preferred; reversing is
    chosen only when heading and clearance favour it (escape, back-off when every forward arc
    is inadmissible: then the velocity term is zero on every admissible sample and carries no
    preference).

    Parameters
    ----------
    v : array_like or symbol
        Linear velocity, m/s.
    v_max : float
        > 0 m/s.
    v_min : float
        < v_max, m/s (0, the default, is eq. 8 as printed).
    rule : {"affine", "forward"}
        See above (:data:`VELOCITY_RULES`).
    smoothing : float
        ε ≥ 0, m/s: with ``"forward"``, max(v, 0) is replaced by (v + sqrt(v² + ε²) − ε)/2
        (0 at v = 0, within ε/2 of max(v, 0), smooth) for gradient-based optimisers; 0 is the
        kink.

    Examples
    --------
    >>> velocity(0.5, 1.0), velocity(0.0, 1.0, v_min=-0.5)
    (0.5, 0.3333333333333333)
    >>> velocity(np.array([-0.2, 0.5]), 1.0, v_min=-0.5, rule="forward").tolist()
    [0.0, 0.5]
    """
    if v_max <= 0:
        raise ValueError(f"v_max must be > 0 m/s, got {v_max!r}")
    if not v_min < v_max:
        raise ValueError(f"v_min must be < v_max = {v_max!r} m/s, got {v_min!r}")
    if rule not in VELOCITY_RULES:
        raise ValueError(f"velocity_rule must be one of {VELOCITY_RULES}, got {rule!r}")
    if v_min == 0:
        return v / v_max
    if rule == "affine":
        return (v - v_min) / (v_max - v_min)
    if smoothing < 0:
        raise ValueError(f"smoothing must be >= 0, got {smoothing!r}")
    if smoothing == 0:
        forward = B.fmax(v, 0.0) if B.is_symbolic(v) else np.maximum(v, 0.0)
    else:
        forward = (v + B.sqrt(v * v + smoothing**2) - smoothing) / 2
    return forward / v_max


def goal_distance_ratio(pose, goal, start, smoothing: float = 0.0):
    """Eq. 11: ``Dist`` = distance from the pose to the goal / distance from start to goal.

    ``start`` is the episode's start point (the paper's "max dist" is start-to-goal); the
    denominator is floored at 1e-9 m so that a start on the goal does not divide by zero.
    ``goal`` and ``start`` may be CasADi symbols (NLP parameters) as well as numbers.
    ``smoothing`` ε ≥ 0 (m) replaces the distance's kink at the goal by sqrt(d² + ε²) - ε;
    0, the default, is the paper's definition.
    """
    x, y, _ = _xyt(pose)
    if smoothing < 0:
        raise ValueError(f"smoothing must be >= 0, got {smoothing!r}")
    to_goal = B.sqrt((goal[0] - x) ** 2 + (goal[1] - y) ** 2 + smoothing**2) - smoothing
    if B.is_symbolic(goal[0], goal[1], start[0], start[1]):
        # Goal and start as NLP parameters (the NMPC builds its program once).
        span = B.sqrt((goal[0] - start[0]) ** 2 + (goal[1] - start[1]) ** 2)
        return to_goal / B.fmax(span, 1e-9)
    span = math.hypot(float(goal[0]) - float(start[0]), float(goal[1]) - float(start[1]))
    return to_goal / max(span, 1e-9)


def running_progress(poses, goal, start, smoothing: float = 0.0):
    """Goal progress measured along the whole trajectory: ``1 - mean_k Dist(x_k)``.

    Not in the paper. The progress reward ``1 - Dist`` measured at the trajectory's end only
    (``progress_mode="end"``) lets a continuous optimiser postpone the approach (it parks
    short of the goal or orbits it, see the NMPC issue), so both planners may instead average
    eq. 11's Dist over the predicted states (``progress_mode="mean"``). Signed, like
    ``1 - Dist``; the window search floors it (:func:`floored_progress`).

    Parameters
    ----------
    poses : array_like, shape (..., T, 3), or a sequence of CasADi poses
        The predicted states x_1 … x_T (the current pose excluded).
    goal, start : sequence of 2 (numbers or symbols)
    smoothing : float
        As in :func:`goal_distance_ratio`.

    Returns
    -------
    numpy.ndarray of shape (...) or a symbol
    """
    if isinstance(poses, (list, tuple)) and poses and B.is_symbolic(poses[0]):
        return 1 - sum(goal_distance_ratio(q, goal, start, smoothing) for q in poses) / len(poses)
    poses = np.asarray(poses, dtype=float)
    return 1 - goal_distance_ratio(poses, goal, start, smoothing).mean(axis=-1)


def floored_progress(progress):
    """``max(progress, 0)``: the goal-progress reward (``1 - Dist`` or :func:`running_progress`)
    floored at 0, the form the window search scores.

    ``1 - Dist`` is negative where the trajectory ends (or, on average, stays) farther from the
    goal than the episode start was (Dist > 1, eq. 11). Sum normalisation (eq. 12-14) needs
    non-negative terms: with signed values the sum over the samples can come arbitrarily
    close to zero and the normalised scores explode (values ~1e12 were seen). The floor keeps
    the term in [0, 1]; it ranks every sample with Dist ≤ 1 as before and gives the others no
    progress reward. The NMPC keeps the signed term: it does not normalise, and beyond the
    start's distance the signed term still pulls towards the goal where the floor is flat
    (no gradient).

    Examples
    --------
    >>> floored_progress([0.25, -0.5]).tolist()
    [0.25, 0.0]
    """
    return np.maximum(np.asarray(progress, dtype=float), 0.0)


def distance_weighted_heading(heading_value, dist_ratio, reading: str = "paper"):
    """Eq. 10, EDWA's distance-weighted heading ``Dh``, in one of two readings.

    ``"paper"``
        ``Dh = Dist · heading``, exactly as printed: a reward that grows with the trajectory
        end's distance from the goal. Under eq. 12's sum normalisation only how it varies
        across samples matters.
    ``"error"``
        ``Dh = 1 - Dist · (1 - heading)``: Dist weights the heading *error*, so the pull towards
        the goal's bearing fades as the robot nears the goal, which is what the paper's text
        says it intends.
    """
    if reading == "paper":
        return dist_ratio * heading_value
    if reading == "error":
        return 1 - dist_ratio * (1 - heading_value)
    raise ValueError(f"reading must be one of {READINGS}, got {reading!r}")


def normalise(values, mode: str = "sum", mask=None) -> np.ndarray:
    """Eq. 12-14: divide a term by its sum over the (admissible) samples; or leave it ("none").

    Parameters
    ----------
    values : array_like, shape (S,)
        One term for every sample.
    mode : {"sum", "none"}
    mask : array_like of bool, shape (S,), optional
        Samples that take part. Excluded samples get 0 and do not enter the sum.

    Returns
    -------
    numpy.ndarray, shape (S,)
        With ``"sum"``, the entries over the mask add up to 1; when the term is zero on every
        sample in the mask it carries no preference and is returned as zeros.
    """
    values = np.asarray(values, dtype=float)
    if mode not in NORMALISATIONS:
        raise ValueError(f"normalisation must be one of {NORMALISATIONS}, got {mode!r}")
    keep = np.ones(values.shape, bool) if mask is None else np.asarray(mask, bool)
    out = np.where(keep, values, 0.0)
    if mode == "none":
        return out
    total = out.sum(axis=-1, keepdims=True)
    safe = np.where(total == 0.0, 1.0, total)
    return np.where(total == 0.0, 0.0, out / safe)


@dataclass(frozen=True, slots=True)
class ObjectiveWeights:
    """Weights and variant of the objective G (eq. 5 for DWA, eq. 9 for EDWA).

    No defaults: the values come from a preset (:mod:`edwa_opt.presets`, with their reasons).

    Parameters
    ----------
    alpha, beta, gamma : float
        Weights of the heading (or Dh), clearance and velocity terms, each in [0, 1].
    heading_term : {"heading", "dh"}
        ``"heading"`` gives DWA's eq. 5, ``"dh"`` EDWA's eq. 9.
    reading : {"paper", "error"}
        Reading of eq. 10 used when ``heading_term == "dh"``.
    safe_distance : float
        L of eq. 6, m (> 0).
    progress : float
        Weight (≥ 0) of an optional goal-progress reward ``1 - Dist`` (0 disables it). Not in
        the paper; offered so that any planner that needs it has it on equal footing. Where
        it is measured (trajectory end, or averaged over the predicted states, see
        :data:`PROGRESS_MODES`) is the planner's ``progress_mode`` setting.
    velocity_rule : {"affine", "forward"}
        How eq. 8's vel scores a box with v_min < 0 (:func:`velocity`); both give eq. 8 when
        v_min = 0. ``"affine"`` is the behaviour before the option existed.
    """

    alpha: float
    beta: float
    gamma: float
    heading_term: Literal["heading", "dh"]
    reading: Literal["paper", "error"]
    safe_distance: float
    progress: float
    velocity_rule: Literal["affine", "forward"]

    def __post_init__(self) -> None:
        from .checks import require_choice, require_number

        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        for name in ("alpha", "beta", "gamma"):
            put(name, require_number(name, getattr(self, name), 0.0, 1.0))
        put("heading_term", require_choice("heading_term", self.heading_term, HEADING_TERMS))
        put("reading", require_choice("reading", self.reading, READINGS))
        put("safe_distance", require_number("safe_distance", self.safe_distance, 0.0,
                                            lo_open=True))
        put("progress", require_number("progress", self.progress, 0.0))
        put("velocity_rule", require_choice("velocity_rule", self.velocity_rule,
                                            VELOCITY_RULES))


TERM_KEYS: tuple[str, ...] = ("heading", "goal_distance_ratio", "weighted_heading", "clearance",
                              "velocity", "progress", "aim")
"""Keys of :func:`objective_terms`, the same for every planner's ``PlanResult.terms``:
``heading`` (eq. 7), ``goal_distance_ratio`` (Dist, eq. 11), ``weighted_heading`` (Dh,
eq. 10), ``clearance`` (eq. 6's dist), ``velocity`` (eq. 8's vel), ``progress`` (1 − Dist) and
``aim`` (the heading-like term G uses: heading for DWA, Dh for EDWA)."""


def objective_terms(end_pose, v, min_distance, goal, start, v_max: float,
                    weights: ObjectiveWeights, smoothing: float = 0.0,
                    v_min: float = 0.0, heading_error=None) -> dict:
    """Raw (un-normalised) terms of G for trajectories ending at ``end_pose``.

    Parameters
    ----------
    end_pose : array (..., 3) or symbol
        Pose at the end of each predicted trajectory (where heading and Dist are measured).
    v : array (...) or symbol
        Linear velocity scored by eq. 8 (the sample's constant v; for the NMPC, its mean v).
    min_distance : array (...) or symbol
        l of eq. 6, m.
    goal, start : sequence of 2 floats
        Goal and episode start.
    v_max : float
        Robot's maximum linear velocity, m/s.
    weights : ObjectiveWeights
    smoothing : float
        ε ≥ 0 passed to :func:`heading` and :func:`goal_distance_ratio` (0: the paper's
        definitions; the NMPC uses a small ε so that its objective has gradients everywhere).
    v_min : float
        Robot's minimum linear velocity, m/s (< v_max); :func:`velocity` scores it by
        ``weights.velocity_rule`` (0, the default, is eq. 8 as printed). Both planners pass
        the robot's. ``smoothing`` (as m/s) also smooths the ``"forward"`` rule's kink.
    heading_error : array or symbol, optional
        θ of eq. 7 given instead of computed from ``end_pose`` (the NMPC's window form
        carries it as an epigraph variable e ≥ |θ|, exact at its optimum because G decreases
        in |θ|, and smooth where |θ| has its kink).

    Returns
    -------
    dict
        The :data:`TERM_KEYS`: ``heading`` (eq. 7), ``goal_distance_ratio`` (Dist, eq. 11),
        ``weighted_heading`` (Dh, eq. 10, in ``weights.reading``), ``clearance`` (dist,
        eq. 6), ``velocity`` (vel, eq. 8), ``progress`` (1 - Dist, signed: the window search
        floors it with :func:`floored_progress`), and ``aim``: the heading-like term that G
        uses (``heading`` for DWA, ``weighted_heading`` for EDWA).
    """
    h = heading(end_pose, goal, smoothing) if heading_error is None \
        else 1 - heading_error / math.pi
    d_ratio = goal_distance_ratio(end_pose, goal, start, smoothing)
    dh = distance_weighted_heading(h, d_ratio, weights.reading)
    terms = {
        "heading": h,
        "goal_distance_ratio": d_ratio,
        "weighted_heading": dh,
        "clearance": clearance(min_distance, weights.safe_distance),
        "velocity": velocity(v, v_max, v_min, weights.velocity_rule, smoothing),
        "progress": 1 - d_ratio,
    }
    terms["aim"] = dh if weights.heading_term == "dh" else h
    return terms


def trajectory_terms(poses, commands, min_distance: float, goal, start, v_max: float,
                     weights: ObjectiveWeights, v_min: float = 0.0,
                     progress_mode: str = "end") -> dict[str, float]:
    """The raw terms of :func:`objective_terms` of one predicted trajectory, as floats.

    What a planner reports as ``PlanResult.terms`` for the plan it returns, so that every
    planner's terms are the same quantities under the same names (:data:`TERM_KEYS`), with the
    paper's definitions (no smoothing).

    Parameters
    ----------
    poses : array_like, shape (T + 1, 3)
        Predicted poses x_0 … x_T, from the current pose; heading and Dist at x_T.
    commands : array_like, shape (T, 2) or (2,)
        The commands of the plan (one held command, or one per period); eq. 8 scores their
        mean linear velocity (the NMPC's reading; a held command's own v).
    min_distance : float
        l of eq. 6 along the trajectory, m (inf without obstacles).
    goal, start : sequence of 2 floats
    v_max, v_min : float
        The robot's linear velocity box, m/s.
    weights : ObjectiveWeights
    progress_mode : {"end", "mean"}
        ``progress`` as 1 − Dist at x_T, or :func:`running_progress` over x_1 … x_T (signed).

    Returns
    -------
    dict[str, float]
    """
    if progress_mode not in PROGRESS_MODES:
        raise ValueError(f"progress_mode must be one of {PROGRESS_MODES}, got {progress_mode!r}")
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    v_mean = float(np.asarray(commands, dtype=float).reshape(-1, 2)[:, 0].mean())
    terms = objective_terms(poses[-1], v_mean, min_distance, goal, start, v_max, weights,
                            v_min=v_min)
    if progress_mode == "mean" and poses.shape[0] > 1:
        terms["progress"] = running_progress(poses[1:], goal, start)
    return {key: float(terms[key]) for key in TERM_KEYS}


def objective(terms: Mapping, weights: ObjectiveWeights, normalisation: str = "none", mask=None):
    """G = α·aim + β·clearance + γ·velocity (+ progress·(1 - Dist)): eq. 5 (DWA) or eq. 9
    (EDWA).

    With ``normalisation="sum"`` each term is first divided by its sum over the samples in
    ``mask`` (eq. 12-14; numpy only). With ``"none"`` the terms are combined as they are, which
    works on symbols too and is the objective the NMPC optimises.
    """
    parts = [(weights.alpha, "aim"), (weights.beta, "clearance"), (weights.gamma, "velocity")]
    if weights.progress > 0:
        parts.append((weights.progress, "progress"))
    if normalisation == "none" and (mask is None or B.is_symbolic(terms["aim"])):
        total = 0
        for w, key in parts:
            total = total + w * terms[key]
        return total
    total = 0.0
    for w, key in parts:
        total = total + w * normalise(terms[key], normalisation, mask)
    return total


NORMALISED_TERMS: tuple[str, ...] = ("aim", "clearance", "velocity", "progress")
"""The terms eq. 12-14 normalise, in the order their sums are stored (the window search's
``SCORED_TERMS``)."""


def window_sums(terms: Mapping, mask=None) -> dict[str, float]:
    """The denominators of eq. 12-14: each normalised term summed over the samples in ``mask``.

    ``normalise(values, "sum", mask)`` is ``values / S`` (0 where S = 0) with exactly these
    S; with them fixed, :func:`normalised_objective` is the window search's G as a function
    of one trajectory's raw terms, which is what the NMPC's ``"window"`` form optimises.

    Parameters
    ----------
    terms : Mapping[str, array (S,)]
        Raw terms of the samples (:func:`objective_terms`, progress floored as the window
        search scores it).
    mask : array_like of bool, shape (S,), optional
        The samples that take part (the admissible ones); all when None.

    Returns
    -------
    dict[str, float]
        One sum per key of :data:`NORMALISED_TERMS`.
    """
    out = {}
    for key in NORMALISED_TERMS:
        values = np.asarray(terms[key], dtype=float)
        keep = np.ones(values.shape, bool) if mask is None else np.asarray(mask, bool)
        out[key] = float(np.where(keep, values, 0.0).sum(axis=-1))
    return out


def normalised_objective(terms: Mapping, sums, weights: ObjectiveWeights):
    """G of eq. 5 / 9 after eq. 12-14 with the denominators given as constants.

    ``G = α·aim/S_aim + β·clearance/S_clearance + γ·velocity/S_velocity
    (+ progress·progress/S_progress)``; a term whose sum is 0 carries no preference and
    contributes 0, as in :func:`normalise`. With the sums of :func:`window_sums` over a
    window's admissible samples this is, sample by sample, the score the window search gives
    (the same divisions in the same order), and it is defined for any trajectory: numbers or
    CasADi symbols (the sums may be NLP parameters).

    Parameters
    ----------
    terms : Mapping
        Raw terms (numbers, arrays or symbols) with the keys of :data:`NORMALISED_TERMS`.
    sums : Mapping or sequence
        S per key of :data:`NORMALISED_TERMS` (a sequence in that order).
    weights : ObjectiveWeights
    """
    if not isinstance(sums, Mapping):
        sums = dict(zip(NORMALISED_TERMS, (sums[i] for i in range(len(NORMALISED_TERMS)))))
    parts = [(weights.alpha, "aim"), (weights.beta, "clearance"), (weights.gamma, "velocity")]
    if weights.progress > 0:
        parts.append((weights.progress, "progress"))
    total = 0
    for w, key in parts:
        s, value = sums[key], terms[key]
        if B.is_symbolic(s, value):
            share = B.if_else(s == 0, 0.0, value / B.if_else(s == 0, 1.0, s))
        else:
            s = np.asarray(s, dtype=float)
            share = np.where(s == 0.0, 0.0, np.asarray(value, dtype=float)
                             / np.where(s == 0.0, 1.0, s))
        total = total + w * share
    return total
