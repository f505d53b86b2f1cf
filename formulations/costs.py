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
    "velocity",
    "goal_distance_ratio",
    "distance_weighted_heading",
    "normalise",
    "ObjectiveWeights",
    "objective_terms",
    "objective",
]

HEADING_TERMS: tuple[str, ...] = ("heading", "dh")
READINGS: tuple[str, ...] = ("paper", "error")
NORMALISATIONS: tuple[str, ...] = ("sum", "none")


def _xyt(pose):
    if B.is_symbolic(pose):
        return pose[0], pose[1], pose[2]
    pose = np.asarray(pose, dtype=float)
    return pose[..., 0], pose[..., 1], pose[..., 2]


def heading_error(pose, goal):
    """Angle θ between the robot's heading and the bearing of the goal, in [0, π] rad.

    This is the "angle difference" of eq. 7, wrapped to [-π, π] before its magnitude is taken.
    """
    x, y, th = _xyt(pose)
    bearing = B.atan2(goal[1] - y, goal[0] - x)
    return B.fabs(B.wrap_angle(bearing - th))


def heading(pose, goal):
    """Eq. 7: ``heading = 1 - θ/π`` at the given (trajectory-end) pose; 1 points at the goal."""
    return 1 - heading_error(pose, goal) / math.pi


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


def velocity(v, v_max: float):
    """Eq. 8: ``vel = v / v_max``."""
    if v_max <= 0:
        raise ValueError(f"v_max must be > 0 m/s, got {v_max!r}")
    return v / v_max


def goal_distance_ratio(pose, goal, start):
    """Eq. 11: ``Dist`` = distance from the pose to the goal / distance from start to goal.

    ``start`` is the episode's start point (the paper's "max dist" is start-to-goal); the
    denominator is floored at 1e-9 m so that a start on the goal does not divide by zero.
    """
    x, y, _ = _xyt(pose)
    to_goal = B.sqrt((goal[0] - x) ** 2 + (goal[1] - y) ** 2)
    span = math.hypot(float(goal[0]) - float(start[0]), float(goal[1]) - float(start[1]))
    return to_goal / max(span, 1e-9)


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
        the paper; offered so that any planner that needs it has it on equal footing.
    """

    alpha: float = 0.4
    beta: float = 0.3
    gamma: float = 0.4
    heading_term: Literal["heading", "dh"] = "heading"
    reading: Literal["paper", "error"] = "paper"
    safe_distance: float = 1.0
    progress: float = 0.0

    def __post_init__(self) -> None:
        for name in ("alpha", "beta", "gamma"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0.0 <= value <= 1.0):
                raise ValueError(f"{name} must be a number in [0, 1], got {value!r}")
        if self.heading_term not in HEADING_TERMS:
            raise ValueError(f"heading_term must be one of {HEADING_TERMS}, got {self.heading_term!r}")
        if self.reading not in READINGS:
            raise ValueError(f"reading must be one of {READINGS}, got {self.reading!r}")
        if not (isinstance(self.safe_distance, (int, float)) and self.safe_distance > 0):
            raise ValueError(f"safe_distance must be > 0 m, got {self.safe_distance!r}")
        if not (isinstance(self.progress, (int, float)) and self.progress >= 0):
            raise ValueError(f"progress must be >= 0, got {self.progress!r}")


def objective_terms(end_pose, v, min_distance, goal, start, v_max: float,
                    weights: ObjectiveWeights) -> dict:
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

    Returns
    -------
    dict
        ``heading`` (eq. 7), ``Dist`` (eq. 11), ``Dh`` (eq. 10, in ``weights.reading``),
        ``dist`` (eq. 6), ``vel`` (eq. 8), ``progress`` (1 - Dist), and ``aim``: the heading-like
        term that G uses (``heading`` for DWA, ``Dh`` for EDWA).
    """
    h = heading(end_pose, goal)
    d_ratio = goal_distance_ratio(end_pose, goal, start)
    dh = distance_weighted_heading(h, d_ratio, weights.reading)
    terms = {
        "heading": h,
        "Dist": d_ratio,
        "Dh": dh,
        "dist": clearance(min_distance, weights.safe_distance),
        "vel": velocity(v, v_max),
        "progress": 1 - d_ratio,
    }
    terms["aim"] = dh if weights.heading_term == "dh" else h
    return terms


def objective(terms: Mapping, weights: ObjectiveWeights, normalisation: str = "none", mask=None):
    """G = α·aim + β·dist + γ·vel (+ progress·(1 - Dist)): eq. 5 (DWA) or eq. 9 (EDWA).

    With ``normalisation="sum"`` each term is first divided by its sum over the samples in
    ``mask`` (eq. 12-14; numpy only). With ``"none"`` the terms are combined as they are, which
    works on symbols too and is the objective the NMPC optimises.
    """
    parts = [(weights.alpha, "aim"), (weights.beta, "dist"), (weights.gamma, "vel")]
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
