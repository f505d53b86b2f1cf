"""The planner protocol: what a planner is given (Observation) and returns (PlanResult)."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol, runtime_checkable

import numpy as np

from .errors import InputError
from .validation import WORKSPACE_LIMIT, require_in_workspace

__all__ = ["PlanStatus", "Observation", "PlanResult", "Planner", "observation_fault",
           "safe_braking_command"]


class PlanStatus(str, enum.Enum):
    """Why a command was chosen.

    ``OK``
        The planner's own optimum.
    ``FALLBACK``
        The optimisation did not give a usable answer; a still-valid earlier plan was reused.
    ``INFEASIBLE``
        No admissible command exists (every sample collides or cannot brake); braking command.
    ``SOLVER_FAILURE``
        A numerical solver failed and nothing earlier was reusable; braking command.
    """

    OK = "ok"
    FALLBACK = "fallback"
    INFEASIBLE = "infeasible"
    SOLVER_FAILURE = "solver_failure"


def _array(name: str, value, shape: tuple) -> np.ndarray:
    arr = np.array(value, dtype=float)  # a copy: the observation never aliases caller data
    if arr.shape != shape and not (len(shape) == 2 and shape[0] == -1 and arr.ndim == 2
                                   and arr.shape[1] == shape[1]):
        if len(shape) == 2 and shape[0] in (-1, 0) and arr.size == 0:  # [] for no rows
            arr = arr.reshape(0, shape[1])
        else:
            raise InputError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite, got {arr.tolist()}")
    require_in_workspace(name, arr, InputError)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class Observation:
    """What a planner sees at one control step.

    Parameters
    ----------
    state : array_like, shape (5,)
        Robot state ``[x, y, θ, v, ω]`` (m, m, rad, m/s, rad/s): pose and current velocities.
    goal : array_like, shape (2,)
        Goal position, m.
    start : array_like, shape (2,)
        Episode start position, m (EDWA's "max dist" of eq. 11 is start-to-goal).
    obstacle_centers : array_like, shape (n, 2)
        Obstacle centres at ``time``, m.
    obstacle_radii : array_like, shape (n,)
        Obstacle radii, m (> 0).
    obstacle_velocities : array_like, shape (n, 2), optional
        Obstacle velocities at ``time``, m/s (zeros when omitted).
    time : float
        Simulated time, s.

    Raises
    ------
    InputError
        For NaN or infinite values, magnitudes above the workspace limit
        (:data:`edwa_opt.validation.WORKSPACE_LIMIT`, 1e6), wrong shapes, or non-positive
        radii.
    """

    state: np.ndarray
    goal: np.ndarray
    start: np.ndarray
    obstacle_centers: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    obstacle_radii: np.ndarray = field(default_factory=lambda: np.zeros(0))
    obstacle_velocities: np.ndarray | None = None
    time: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "state", _array("state", self.state, (5,)))
        set_(self, "goal", _array("goal", self.goal, (2,)))
        set_(self, "start", _array("start", self.start, (2,)))
        centers = _array("obstacle_centers", self.obstacle_centers, (-1, 2))
        n = centers.shape[0]
        set_(self, "obstacle_centers", centers)
        set_(self, "obstacle_radii", _array("obstacle_radii", self.obstacle_radii, (n,)))
        if np.any(self.obstacle_radii <= 0):
            raise InputError(f"obstacle_radii must be > 0 m, got {self.obstacle_radii.tolist()}")
        vel = np.zeros((n, 2)) if self.obstacle_velocities is None else self.obstacle_velocities
        set_(self, "obstacle_velocities", _array("obstacle_velocities", vel, (n, 2)))
        if isinstance(self.time, bool) or not isinstance(self.time, (int, float)) \
                or not math.isfinite(self.time) or abs(self.time) > 1e12:
            raise InputError(f"time must be a finite number of seconds (|t| <= 1e12), got "
                             f"{self.time!r}")
        set_(self, "time", float(self.time))

    @property
    def pose(self) -> np.ndarray:
        """``[x, y, θ]``."""
        return self.state[:3]

    @property
    def velocity(self) -> np.ndarray:
        """Current ``[v, ω]``."""
        return self.state[3:]

    @property
    def n_obstacles(self) -> int:
        return int(self.obstacle_radii.size)


_CHECKED_FIELDS = ("state", "goal", "start", "obstacle_centers", "obstacle_radii",
                   "obstacle_velocities")


def observation_fault(observation) -> str:
    """Why an observation must not reach a solver, or "" when it may.

    :class:`Observation` validates at construction, but a caller can bypass that
    (``object.__setattr__``, a duck-typed object): planners call this before they search or
    solve, so that a NaN or a coordinate beyond
    :data:`~edwa_opt.validation.WORKSPACE_LIMIT` (1e155 once made Fatrop loop forever)
    becomes a braking command with a status instead of a hang or a silent ``ok``.
    """
    for name in _CHECKED_FIELDS:
        value = getattr(observation, name, None)
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return f"observation.{name} is not numeric ({type(value).__name__})"
        if arr.size and not np.all(np.abs(arr) <= WORKSPACE_LIMIT):  # False for NaN too
            bad = "non-finite" if not np.all(np.isfinite(arr)) else "out-of-workspace"
            return (f"observation.{name} has {bad} entries (allowed: finite, |value| <= "
                    f"{WORKSPACE_LIMIT:g})")
    radii = np.asarray(observation.obstacle_radii, dtype=float)
    if radii.size and not np.all(radii > 0):
        return "observation.obstacle_radii has entries <= 0"
    return ""


def safe_braking_command(observation, limits, dt: float) -> np.ndarray:
    """The hardest braking command inside V_c ∩ V_d (eq. 1-2) from the observed velocity; a
    non-finite observed velocity is read as the nearest limit (0 for NaN), so that the command
    is always finite."""
    from formulations.window import braking_command

    v, w = np.asarray(observation.state, dtype=float)[3:5]
    v = float(np.clip(np.nan_to_num(v, nan=0.0), limits.v_min, limits.v_max))
    w = float(np.clip(np.nan_to_num(w, nan=0.0), -limits.omega_max, limits.omega_max))
    return braking_command(v, w, limits, dt)


@dataclass(frozen=True, slots=True)
class PlanResult:
    """What every planner returns, with the same fields for DWA, EDWA and NMPC.

    Attributes
    ----------
    command : numpy.ndarray, shape (2,)
        ``[v, ω]`` to apply for the next control period.
    status : PlanStatus
    message : str
        Human-readable detail (solver return status, why no sample was admissible, ...).
    trajectory : numpy.ndarray, shape (T+1, 3)
        Predicted poses of the chosen plan, starting at the current pose.
    objective : float
        Objective value of the chosen plan (the planner's own, larger is better for the window
        search; for the NMPC, the negated minimised cost so that larger is better too). NaN
        when there is no plan.
    terms : Mapping[str, float]
        Objective terms of the chosen plan (raw, before any normalisation).
    n_evaluated : int
        Samples scored (window search) or solver iterations (NMPC).
    compute_time : float
        Wall-clock seconds spent in ``plan``.
    info : Mapping[str, Any]
        Planner-specific extras (all samples' scores, solver statistics, ...).
    """

    command: np.ndarray
    status: PlanStatus
    message: str = ""
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    objective: float = math.nan
    terms: Mapping[str, float] = field(default_factory=dict)
    n_evaluated: int = 0
    compute_time: float = 0.0
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        cmd = np.array(self.command, dtype=float).reshape(2)
        cmd.setflags(write=False)
        object.__setattr__(self, "command", cmd)
        object.__setattr__(self, "status", PlanStatus(self.status))
        traj = np.asarray(self.trajectory, dtype=float).reshape(-1, 3)
        object.__setattr__(self, "trajectory", traj)

    @property
    def success(self) -> bool:
        """True when the command is the planner's own optimum (status OK)."""
        return self.status is PlanStatus.OK

    def with_compute_time(self, seconds: float) -> "PlanResult":
        from dataclasses import replace

        return replace(self, compute_time=float(seconds))


@runtime_checkable
class Planner(Protocol):
    """A local planner: ``reset`` at the start of an episode, ``plan`` at every step."""

    name: str

    def reset(self, observation: Observation | None = None) -> None:
        """Forget any state kept between steps (warm starts, previous plan)."""

    def plan(self, observation: Observation) -> PlanResult:
        """Choose a command for the next control period; never raises for numerical failure."""
