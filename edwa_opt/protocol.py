"""The planner protocol: what a planner is given (Observation) and returns (PlanResult)."""

from __future__ import annotations

import enum
import math
import numbers
from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol, runtime_checkable

import numpy as np

from formulations.walls import as_walls

from .errors import InputError
from .robot import RobotLimits
from .validation import require_in_workspace

__all__ = ["PlanStatus", "Observation", "PlanResult", "Planner", "safe_braking_command",
           "STANDSTILL_SPEED", "STANDSTILL_TURN_RATE", "is_standstill", "standstill_status",
           "mark_standstill"]


class PlanStatus(str, enum.Enum):
    """Why a command was chosen.

    ``OK``
        The planner's own optimum.
    ``STANDSTILL``
        The planner's own optimum, but it keeps the robot at rest away from the goal (see
        :func:`is_standstill`: the command and the measured velocity are both at rest, |v| ≤
        :data:`STANDSTILL_SPEED` and |ω| ≤ :data:`STANDSTILL_TURN_RATE`, and the goal is not
        reached). Issued instead of ``OK`` by every built-in planner, through
        :func:`mark_standstill`; :class:`~edwa_opt.recovery.RecoveryPlanner` starts a recovery
        after a standstill of ``RecoveryConfig.standstill_time``.
    ``FALLBACK``
        The optimisation did not give a usable answer; a still-valid earlier plan was reused.
    ``INFEASIBLE``
        No admissible command exists (every sample collides or cannot brake); braking command.
    ``SOLVER_FAILURE``
        A numerical solver failed and nothing earlier was reusable; braking command.
    ``RECOVERY``
        A recovery behaviour's command (rotate, back up, wait; :mod:`edwa_opt.recovery`),
        issued by a wrapper because the planner made no progress, not the planner's optimum.
    """

    OK = "ok"
    FALLBACK = "fallback"
    INFEASIBLE = "infeasible"
    SOLVER_FAILURE = "solver_failure"
    RECOVERY = "recovery"
    STANDSTILL = "standstill"


#: |v| at or below which a command or the measured velocity counts as at rest, m/s: below
#: the finest velocity grid of the presets (0.01 m/s) and the NMPC's solver tolerance, so a
#: crawl the planner chose is never a standstill; 1 mm per second is not motion.
STANDSTILL_SPEED = 1e-3
#: |ω| at or below which a command or the measured velocity counts as not turning, rad/s
#: (a turn in place, as the recovery's rotate or a goal alignment, is not a standstill).
STANDSTILL_TURN_RATE = 1e-3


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


def _seconds(value) -> float:
    """A finite time in seconds from a Python or numpy number (or a 1-element array)."""
    if isinstance(value, (bool, np.bool_)):
        raise InputError(f"time must be a finite number of seconds, got {value!r}")
    if isinstance(value, np.ndarray) and value.size == 1:
        value = value.reshape(()).item()
    if not isinstance(value, numbers.Real) or not math.isfinite(float(value)) \
            or abs(float(value)) > 1e12:
        raise InputError(f"time must be a finite number of seconds (|t| <= 1e12), got "
                         f"{value!r}")
    return float(value)


def _flat(name: str, value) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numbers, got {value!r}") from None


def _points(name: str, value, n: int | None = None) -> np.ndarray:
    """(n, 2) points from (n, 2), (2, n) or 2·n flat values."""
    if value is None:
        return np.zeros((0, 2))
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numbers, got {value!r}") from None
    arr = np.squeeze(arr) if arr.ndim > 2 else arr
    if arr.ndim == 2 and arr.shape[1] != 2 and arr.shape[0] == 2:
        arr = arr.T  # (2, n): one row of x, one of y
    if arr.size % 2:
        raise InputError(f"{name} must hold (x, y) pairs, got {arr.size} values")
    arr = arr.reshape(-1, 2)
    if n is not None and arr.shape[0] != n:
        raise InputError(f"{name} must hold {n} (x, y) pairs (one per centre), "
                         f"got {arr.shape[0]}")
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
        Simulated time, s (a Python or numpy number).
    goal_heading : float or None
        Requested final heading at the goal, rad (the scenario's ``goal_heading``), or None
        when any heading will do (:class:`edwa_opt.goal_alignment.GoalAlignment` turns to it).
    walls : array_like, shape (m, 2, 2)
        Static line-segment walls ``[[ax, ay], [bx, by]]``, m (the scenario's walls, see
        :mod:`formulations.walls`); none by default, as on the paper's map.
    goal_tolerance : float or None
        Distance from the goal within which it counts as reached, m (≥ 0; the scenario's
        ``goal_tolerance``, filled in by :func:`edwa_opt.simulator.observe`). Planners use it
        only to tell a standstill at the goal from one short of it (:func:`is_standstill`);
        None (unknown) is read as 0: any rest off the goal point is a standstill.

    Raises
    ------
    InputError
        For NaN or infinite values, magnitudes above the workspace limit
        (:data:`edwa_opt.validation.WORKSPACE_LIMIT`, 1e6), wrong shapes, non-positive
        radii or zero-length walls.
    """

    state: np.ndarray
    goal: np.ndarray
    start: np.ndarray
    obstacle_centers: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    obstacle_radii: np.ndarray = field(default_factory=lambda: np.zeros(0))
    obstacle_velocities: np.ndarray | None = None
    time: float = 0.0
    goal_heading: float | None = None
    walls: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    goal_tolerance: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.goal_tolerance is not None:
            tol = self.goal_tolerance
            ok = isinstance(tol, numbers.Real) and not isinstance(tol, (bool, np.bool_)) \
                and math.isfinite(float(tol)) and 0.0 <= float(tol) <= 1e6
            if not ok:
                raise InputError(f"goal_tolerance must be a distance in [0, 1e6] m or None, "
                                 f"got {tol!r}")
            set_(self, "goal_tolerance", float(tol))
        if self.goal_heading is not None:
            try:
                set_(self, "goal_heading", float(self.goal_heading))
            except (TypeError, ValueError):
                raise InputError(f"goal_heading must be a number (rad) or None, got "
                                 f"{self.goal_heading!r}") from None
            if not np.isfinite(self.goal_heading):
                raise InputError(f"goal_heading must be finite rad or None, got "
                                 f"{self.goal_heading!r}")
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
        set_(self, "time", _seconds(self.time))
        try:
            walls = as_walls(self.walls)
        except ValueError as exc:
            raise InputError(f"walls: {exc}") from None
        require_in_workspace("walls", walls, InputError)
        walls.setflags(write=False)
        set_(self, "walls", walls)

    @classmethod
    def from_arrays(cls, *, state, goal, start=None, centers=None, radii=None,
                    velocities=None, time=0.0, walls=None,
                    goal_tolerance=None) -> "Observation":
        """An observation from arrays of any common layout, for planners run outside
        :func:`edwa_opt.simulate` (another simulator, a robot's own loop).

        Every argument is flattened before it is checked, so column vectors (``(5, 1)``),
        row vectors, lists, tuples and numpy scalars are all accepted; obstacle arrays may be
        ``(n, 2)`` or ``(2, n)`` (transposed when only that reading fits).

        Parameters
        ----------
        state : array_like, 5 values
            ``[x, y, θ, v, ω]``; 3 values (a pose) are read as a robot at rest.
        goal : array_like, 2 values
        start : array_like, 2 or 3 values, optional
            Episode start position (a pose's heading is dropped); the current position when
            omitted (EDWA's max dist of eq. 11 is then measured from here).
        centers : array_like, 2·n values, optional
            Obstacle centres, m.
        radii : array_like or float, optional
            Obstacle radii, m; one number is used for every obstacle.
        velocities : array_like, 2·n values, optional
            Obstacle velocities, m/s (zeros when omitted).
        time : float, numpy scalar or 1-element array
            Seconds.
        walls : array_like, shape (m, 2, 2), optional
            Line-segment walls, m (none when omitted).
        goal_tolerance : float, optional
            Distance within which the goal counts as reached, m (see the class).

        Returns
        -------
        Observation

        Raises
        ------
        InputError
            When a size does not fit (the message names the argument) or a value is not finite.

        Examples
        --------
        >>> import numpy as np
        >>> obs = Observation.from_arrays(state=np.zeros((5, 1)), goal=[[8.0], [8.0]],
        ...                               centers=[[3.0, 3.0]], radii=0.5, time=np.float32(0.3))
        >>> obs.n_obstacles, round(obs.time, 6)
        (1, 0.3)
        """
        state = _flat("state", state)
        if state.size == 3:
            state = np.concatenate((state, [0.0, 0.0]))
        if state.size != 5:
            raise InputError(f"state must hold 5 values [x, y, θ, v, ω] (or a 3-value pose), "
                             f"got {state.size}")
        goal = _flat("goal", goal)
        start = state[:2] if start is None else _flat("start", start)
        if start.size == 3:
            start = start[:2]
        centers = _points("centers", centers)
        n = centers.shape[0]
        if radii is None:
            if n:
                raise InputError(f"radii are needed for the {n} obstacle centres")
            radii = np.zeros(0)
        radii = _flat("radii", radii)
        if radii.size == 1 and n != 1:
            radii = np.full(n, radii[0])
        vel = None if velocities is None else _points("velocities", velocities, n)
        return cls(state=state, goal=goal, start=start, obstacle_centers=centers,
                   obstacle_radii=radii, obstacle_velocities=vel, time=time,
                   walls=np.zeros((0, 2, 2)) if walls is None else walls,
                   goal_tolerance=goal_tolerance)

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

    @property
    def n_walls(self) -> int:
        return int(self.walls.shape[0])


def safe_braking_command(observation, limits, dt: float) -> np.ndarray:
    """The hardest braking command inside V_c ∩ V_d (eq. 1-2) from the observed velocity; a
    non-finite observed velocity is read as the nearest limit (0 for NaN), so that the command
    is always finite."""
    from formulations.window import braking_command

    v, w = np.asarray(observation.state, dtype=float)[3:5]
    v = float(np.clip(np.nan_to_num(v, nan=0.0), limits.v_min, limits.v_max))
    w = float(np.clip(np.nan_to_num(w, nan=0.0), -limits.omega_max, limits.omega_max))
    return braking_command(v, w, limits, dt)


def is_standstill(observation: Observation, command) -> bool:
    """Whether ``command`` leaves the robot of ``observation`` standing still short of the goal.

    All three must hold:

    - the command is at rest: |v| ≤ :data:`STANDSTILL_SPEED` and |ω| ≤
      :data:`STANDSTILL_TURN_RATE`;
    - the robot is at rest too (its measured v and ω, ``observation.velocity``, within the
      same bounds): a robot braking to a stop is still moving, and its stop is reported from
      the next step on;
    - the goal is not reached: the robot is farther than ``observation.goal_tolerance`` from
      ``observation.goal`` (0 when the tolerance is None). Only the position counts: a robot
      turning in place to a goal heading turns, so it is not at rest anyway.

    Parameters
    ----------
    observation : Observation
    command : array_like (2,)
        ``[v, ω]`` the planner is about to return.

    Returns
    -------
    bool
    """
    v, w = (float(c) for c in np.asarray(command, dtype=float).reshape(2))
    v0, w0 = (float(c) for c in observation.state[3:5])
    if not (abs(v) <= STANDSTILL_SPEED and abs(w) <= STANDSTILL_TURN_RATE
            and abs(v0) <= STANDSTILL_SPEED and abs(w0) <= STANDSTILL_TURN_RATE):
        return False
    tolerance = observation.goal_tolerance or 0.0
    return float(np.hypot(*(observation.state[:2] - observation.goal))) > tolerance


def standstill_status(observation: Observation, command, status) -> PlanStatus:
    """``status`` with the planner's own optimum (``OK`` or ``STANDSTILL``) re-judged by
    :func:`is_standstill`; every other status (fallback, infeasible, solver failure,
    recovery) is returned unchanged: it already says the command is not the optimum."""
    status = PlanStatus(status)
    if status not in (PlanStatus.OK, PlanStatus.STANDSTILL):
        return status
    return PlanStatus.STANDSTILL if is_standstill(observation, command) else PlanStatus.OK


def mark_standstill(result: "PlanResult", observation: Observation) -> "PlanResult":
    """``result`` with its status from :func:`standstill_status` (the one place every built-in
    planner family sets ``STANDSTILL``); the message says so when it changes to it."""
    status = standstill_status(observation, result.command, result.status)
    if status is result.status:
        return result
    from dataclasses import replace

    message = result.message
    if result.status is PlanStatus.STANDSTILL and message.startswith("standstill "):
        message = message.split(": ", 1)[1] if ": " in message else ""  # judged again: OK
    if status is PlanStatus.STANDSTILL:
        d = float(np.hypot(*(observation.state[:2] - observation.goal)))
        message = f"standstill {d:.2f} m from the goal: {message}" if message else \
            f"standstill {d:.2f} m from the goal"
    return replace(result, status=status, message=message)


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
        Objective terms of the returned plan (raw, before any normalisation), under the same
        keys for every built-in planner (:data:`formulations.costs.TERM_KEYS`: ``heading``,
        ``goal_distance_ratio``, ``weighted_heading``, ``clearance``, ``velocity``,
        ``progress``, ``aim``), so that planners can be compared term by term.
    n_samples : int
        Window-search samples scored for this step (the NMPC's: those of the grid that seeds
        it, if any; 0 otherwise).
    n_iterations : int
        Iterations of a numerical solver for this step (0 for the window search).
    compute_time : float
        Wall-clock seconds spent in ``plan``.
    info : Mapping[str, Any]
        Planner-specific extras (all samples' scores, solver statistics, ...).
    config : Mapping[str, Any]
        The planner's fully resolved configuration (:func:`edwa_opt.resolved_config`), a
        read-only mapping built once per planner and shared by its results; empty when the
        planner does not give it.
    """

    command: np.ndarray
    status: PlanStatus
    message: str = ""
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    objective: float = math.nan
    terms: Mapping[str, float] = field(default_factory=dict)
    n_samples: int = 0
    n_iterations: int = 0
    compute_time: float = 0.0
    info: Mapping[str, Any] = field(default_factory=dict)
    config: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        cmd = np.array(self.command, dtype=float).reshape(2)
        cmd.setflags(write=False)
        object.__setattr__(self, "command", cmd)
        object.__setattr__(self, "status", PlanStatus(self.status))
        traj = np.asarray(self.trajectory, dtype=float).reshape(-1, 3)
        object.__setattr__(self, "trajectory", traj)
        for name in ("n_samples", "n_iterations"):
            count = getattr(self, name)
            if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
                raise InputError(f"{name} must be an integer >= 0, got {count!r}")
            object.__setattr__(self, name, int(count))

    @property
    def success(self) -> bool:
        """True when the command is the planner's own optimum (status OK, or STANDSTILL: the
        optimum keeps the robot at rest)."""
        return self.status in (PlanStatus.OK, PlanStatus.STANDSTILL)

    def with_compute_time(self, seconds: float) -> "PlanResult":
        from dataclasses import replace

        return replace(self, compute_time=float(seconds))


@runtime_checkable
class Planner(Protocol):
    """A local planner: ``reset`` at the start of an episode, ``plan`` at every step.

    Attributes
    ----------
    name : str
        The name results and tables use.
    dt : float
        Control period, s (> 0): each command is held for ``dt``; the simulator refuses a
        scenario with another period.
    robot : RobotLimits
        The limits V_c and V_d (eq. 1-2) of every command are taken from.

    Notes
    -----
    ``plan(observation).trajectory`` holds ``T + 1`` rows ``[x, y, θ]``: row 0 is the current
    pose ``observation.pose``, row k the predicted pose after k periods, with T the planner's
    prediction steps (``horizon_steps``; the NMPC's N = T/dt), also when braking.
    :func:`edwa_opt.check_planner` checks these rules and the others of the protocol.
    """

    name: str
    dt: float
    robot: RobotLimits

    def reset(self, observation: Observation | None = None) -> None:
        """Forget any state kept between steps (warm starts, previous plan)."""

    def plan(self, observation: Observation) -> PlanResult:
        """Choose a command for the next control period; never raises for numerical failure."""
