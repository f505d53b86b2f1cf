"""The closed loop: observe, plan, saturate, integrate, move obstacles, check collision.

An episode always ends: the goal is reached (:meth:`Scenario.at_goal`: within the tolerance,
and at the goal heading when the scenario asks for one) or a collision happens
(``terminated``), or the step cap is hit (``truncated``); with a
:class:`~edwa_opt.stuck.StuckCriterion` it also ends when the robot makes no progress (outcome
``"stuck"``, terminated). Nothing raised inside the loop escapes it: a planner, observer or
clearance check that raises ends its episode with outcome ``"planner_error"``,
``"observer_error"`` or ``"metric_error"`` (the traceback is the message) instead of crashing
a sweep, and after a planner or observer error the robot brakes for one recorded step (the
hardest braking command inside V_c ∩ V_d, status ``solver_failure``). Loops count integer
steps.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass, field

import numpy as np

from formulations.dynamics import arc_pose, rollout, unicycle_step
from formulations.geometry import surface_distance
from formulations.geometry import minimum_on_brackets
from formulations.walls import arc_segment_clearance
from formulations.window import braking_command, clip_to_window

from .config_io import resolved_config
from .errors import ConfigurationError
from .protocol import Observation, PlanResult, PlanStatus
from .robot import PAPER_ROBOT, RobotLimits
from .scenario import Scenario
from .stuck import StuckCriterion, is_stuck, window_steps
from .validation import require_choice, require_int, require_number

__all__ = ["OUTCOMES", "ERROR_OUTCOMES", "PLANTS", "EpisodeLog", "simulate", "swept_clearance",
           "wall_clearance", "observe"]

OUTCOMES = ("goal", "collision", "timeout", "planner_error", "observer_error", "metric_error",
            "stuck")
#: Outcomes of an episode ended by a failure of the code rather than the robot's motion.
ERROR_OUTCOMES = ("planner_error", "observer_error", "metric_error")
PLANTS = ("exact", "euler")
"""How the simulator moves the robot over a step (:mod:`formulations.dynamics`): the exact arc
of the held command, or the classic DWA program's Euler step (the position moves along the
current heading, then the heading turns)."""
_TOL = 1e-9  # numerical slack when counting limit violations


@dataclass(frozen=True, slots=True)
class EpisodeLog:
    """Everything recorded about one closed-loop episode.

    With n control steps taken:

    Attributes
    ----------
    scenario, planner : str
        Names.
    times : ndarray (n + 1,)
        t_k = k·dt, s.
    states : ndarray (n + 1, 5)
        ``[x, y, θ, v, ω]`` at t_k; v and ω are the velocities applied during the step that ended
        at t_k (the start velocities at k = 0).
    commands : ndarray (n, 2)
        Commands applied over [t_k, t_{k+1}] (after saturation).
    requested : ndarray (n, 2)
        Commands the planner asked for.
    violations : ndarray (n,) of bool
        True where the request left V_c ∩ V_d and was saturated.
    statuses : tuple of str (n,)
        Planner status per step.
    compute_times : ndarray (n,)
        Wall-clock seconds of each ``plan`` call.
    objectives : ndarray (n,)
        Objective of the chosen plan per step.
    clearance : ndarray (n,)
        Smallest robot-to-obstacle gap over each step, checked continuously, m (inf without
        obstacles); the scenario's walls count as obstacles.
    obstacle_positions : ndarray (n + 1, m, 2)
        Obstacle centres at t_k.
    obstacle_radii : ndarray (m,)
    predictions : tuple of ndarray
        The predicted trajectory of each step (kept when ``record_predictions``).
    outcome : str
        One of :data:`OUTCOMES`: ``"goal"``, ``"collision"``, ``"timeout"``,
        ``"planner_error"``, ``"observer_error"``, ``"metric_error"``, ``"stuck"``.
    terminated, truncated : bool
        Terminated by goal, collision, an error or stuck / truncated by the step cap.
    message : str
        Why the episode ended (the traceback for the ``*_error`` outcomes).
    dt, goal_tolerance, goal, start : as in the scenario.
    plant : str
        How the robot was moved, one of :data:`PLANTS` (the ``plant`` argument of
        :func:`simulate`).
    config : dict
        The planner's resolved configuration (:func:`edwa_opt.resolved_config`: planner, preset,
        robot, config), a plain dict that round-trips through JSON.
    recoveries : tuple of (float, str)
        (t_k, behaviour) of every recovery behaviour a wrapper started
        (``PlanResult.info["recovery_started"]``, :mod:`edwa_opt.recovery`), in order.
    """

    scenario: str
    planner: str
    times: np.ndarray
    states: np.ndarray
    commands: np.ndarray
    requested: np.ndarray
    violations: np.ndarray
    statuses: tuple
    compute_times: np.ndarray
    objectives: np.ndarray
    clearance: np.ndarray
    obstacle_positions: np.ndarray
    obstacle_radii: np.ndarray
    outcome: str
    terminated: bool
    truncated: bool
    message: str
    dt: float
    goal: np.ndarray
    start: np.ndarray
    goal_tolerance: float
    robot_radius: float
    predictions: tuple = field(default=())
    plant: str = "exact"
    config: dict = field(default_factory=dict)
    recoveries: tuple = field(default=())

    @property
    def n_steps(self) -> int:
        return int(self.commands.shape[0])

    @property
    def success(self) -> bool:
        return self.outcome == "goal"

    @property
    def n_violations(self) -> int:
        return int(np.count_nonzero(self.violations))


def observe(scenario: Scenario, state: np.ndarray, t: float) -> Observation:
    """The observation of ``scenario`` at time ``t`` with the robot in ``state``."""
    centers, velocities = scenario.obstacles.state([t])
    return Observation(state=state, goal=scenario.goal, start=scenario.start[:2],
                       obstacle_centers=centers[0], obstacle_radii=scenario.obstacles.radii,
                       obstacle_velocities=velocities[0], time=t,
                       goal_heading=scenario.goal_heading, walls=scenario.wall_array,
                       goal_tolerance=scenario.goal_tolerance)


def swept_clearance(pose, command, t0: float, dt: float, scenario: Scenario,
                    robot_radius: float, resolution: float = 1e-3) -> float:
    """Smallest gap between the robot and any obstacle while ``command`` is held over
    [t0, t0 + dt], checked continuously; exact wherever contact is possible.

    The gap is sampled at M + 1 instants with M chosen from the largest possible relative
    speed (robot speed + obstacle speed, a Lipschitz bound on the gap), so that the true
    minimum lies at most ``resolution`` below the smallest sampled gap. When that lower bound
    is positive there is no contact and the bound is returned (within ``resolution`` of the
    truth, never above it). Otherwise the bound only says *where* contact is possible: on every
    sample interval whose bound falls below the smallest sample, the gap to each obstacle is
    minimised exactly (golden section, :func:`formulations.geometry.minimum_on_brackets`,
    to 1e-12 s) and the true minimum is returned, so a positive gap (a near miss of 0.1 mm)
    is never counted as contact.
    """
    n = len(scenario.obstacles)
    if n == 0:
        return math.inf
    command = np.asarray(command, dtype=float)
    obstacle_speed = np.abs(scenario.obstacles.velocities([t0])[0]).sum(axis=1).max()
    lipschitz = abs(float(command[0])) + float(obstacle_speed) + 1e-12
    m = max(8, int(math.ceil(lipschitz * dt / (2 * resolution))))
    h = dt / m
    poses = rollout(pose, command[None], h, m)[0]                                # (m+1, 3)
    centers = scenario.obstacles.positions(t0 + h * np.arange(m + 1))            # (m+1, n, 2)
    gaps = surface_distance(poses[:, :2], centers, scenario.obstacles.radii, robot_radius)
    sampled = float(gaps.min())
    bound = lipschitz * h / 2
    if sampled - bound > 0:
        return sampled - bound
    # Intervals (i, j) of obstacle j that may hold a gap below the smallest sample.
    lower = np.minimum(gaps[:-1], gaps[1:]) - bound                              # (m, n)
    rows, cols = np.nonzero(lower < sampled)
    if rows.size == 0:
        return sampled
    radii = scenario.obstacles.radii
    x, y, theta = (float(c) for c in pose[:3])

    def gap_at(s):  # s: offsets in [0, dt] from t0, one per candidate (row, col)
        px, py, _ = arc_pose(x, y, theta, command[0], command[1], s)
        c = scenario.obstacles.positions(t0 + s)[np.arange(s.size), cols]         # (k, 2)
        return np.hypot(px - c[:, 0], py - c[:, 1]) - radii[cols] - robot_radius

    exact, _ = minimum_on_brackets(gap_at, h * rows, h * (rows + 1), tol=1e-12)
    return float(min(sampled, exact.min()))


def _check_start_velocity(scenario: Scenario, robot: RobotLimits) -> None:
    """The scenario's start velocity must lie in the robot's V_c (eq. 1): a faster start
    would be cut to the limit in one step, far beyond the acceleration bound."""
    v, w = scenario.start_velocity
    if not (robot.v_min - _TOL <= v <= robot.v_max + _TOL
            and abs(w) <= robot.omega_max + _TOL):
        raise ConfigurationError(
            f"start_velocity {scenario.start_velocity} of scenario {scenario.name!r} is "
            f"outside the robot's limits: v must be in [{robot.v_min:g}, {robot.v_max:g}] "
            f"m/s and omega in [{-robot.omega_max:g}, {robot.omega_max:g}] rad/s")


def wall_clearance(pose, command, dt: float, scenario: Scenario, robot_radius: float) -> float:
    """Smallest gap between the robot's disc and the scenario's walls while ``command`` is held
    for ``dt`` seconds: exact, the closed-form arc-to-segment distance of
    :func:`formulations.walls.arc_segment_clearance` (the plant moves on that arc). A robot whose
    path crosses a wall gets ``-robot_radius`` (distance 0), and a point robot crossing one
    ``-0.0``: :func:`simulate` counts a gap ≤ 0 to a wall as contact (walls have no thickness).
    ``inf`` without walls (the map's edges count with ``scenario.bounds_as_walls``)."""
    if not scenario.has_walls:
        return math.inf
    gap, _ = arc_segment_clearance(pose, np.asarray(command, dtype=float)[None], dt,
                                   scenario.wall_array, robot_radius)
    return float(gap.min())


def simulate(planner, scenario: Scenario, robot: RobotLimits | None = None, *,
             max_steps: int | None = None, record_predictions: bool = False,
             collision_resolution: float = 1e-3, observer=None,
             extra_clearance=None, plant: str = "exact",
             stuck: StuckCriterion | None = None) -> EpisodeLog:
    """Run ``planner`` on ``scenario`` in closed loop until goal, collision or the step cap.

    Parameters
    ----------
    planner : Planner
        Any object with ``reset`` and ``plan``. If it has a ``dt`` it must equal the scenario's.
    scenario : Scenario
    robot : RobotLimits, optional
        Limits enforced on every command; the planner's own (``planner.robot``) or the paper's
        when omitted.
    max_steps : int, optional
        Overrides ``scenario.max_steps``.
    record_predictions : bool
        Keep each step's predicted trajectory in the log (for animations).
    collision_resolution : float
        Distance resolution of the continuous collision check, m.
    observer : callable, optional
        ``observer(scenario, state, t) -> Observation``: what the planner is given (e.g. a range
        sensor's readings only); the ground truth :func:`observe` when omitted.
    extra_clearance : callable, optional
        ``extra_clearance(pose, command, t0, dt, robot_radius, resolution) -> float``: the gap
        to ground-truth obstacles the scenario does not hold (e.g. an occupancy grid's walls),
        checked continuously like :func:`swept_clearance`; a step's clearance is the smaller.
    plant : {"exact", "euler"}
        How the robot moves over a step (:data:`PLANTS`): ``"exact"`` (the default) integrates
        the held command's arc exactly; ``"euler"`` is the classic DWA program's step,
        :func:`formulations.dynamics.unicycle_step` with ``integrator="euler"``: the robot drives
        straight along its current heading for dt, then its heading turns by ω·dt, and the
        collision check sweeps that straight segment.
    stuck : StuckCriterion, optional
        When given, the episode ends with outcome ``"stuck"`` as soon as the robot makes no
        progress by that criterion (:mod:`edwa_opt.stuck`); without it (the default) a robot
        that stands still runs into the step cap (``"timeout"``).

    Returns
    -------
    EpisodeLog

    Raises
    ------
    ConfigurationError
        Before the first step: a planner dt unequal to the scenario's, a bad ``max_steps`` or
        ``collision_resolution``, or a start velocity outside the robot's limits. Nothing is
        raised once the loop runs (see the module docstring).
    """
    robot = robot or getattr(planner, "robot", None) or PAPER_ROBOT
    dt = scenario.dt
    planner_dt = getattr(planner, "dt", dt)
    if not math.isclose(planner_dt, dt, rel_tol=1e-12, abs_tol=1e-15):
        raise ConfigurationError(
            f"planner {getattr(planner, 'name', planner)!r} has dt={planner_dt} but scenario "
            f"{scenario.name!r} has dt={dt}; they must match (equal footing)")
    cap = scenario.max_steps if max_steps is None else max_steps
    cap = require_int("max_steps", cap, lo=1)  # 2.5 steps is an error, not 2
    limit = cap
    require_number("collision_resolution", collision_resolution, lo=0.0, lo_open=True)
    require_choice("plant", plant, PLANTS)
    if stuck is not None and not isinstance(stuck, StuckCriterion):
        raise ConfigurationError(f"stuck must be a StuckCriterion or None, got {stuck!r}")
    look_back = window_steps(stuck, dt) + 1 if stuck is not None else 0

    state = scenario.start_state.astype(float)
    _check_start_velocity(scenario, robot)
    states, commands, requested, violations = [state.copy()], [], [], []
    statuses, compute, objectives, clearance, predictions = [], [], [], [], []
    recoveries = []
    outcome, message = "timeout", f"step cap of {cap} steps reached"
    name = getattr(planner, "name", type(planner).__name__)
    observer = observe if observer is None else observer

    def step_clearance(pose, cmd, t):
        """(gap to the discs and extra obstacles, gap to the walls) over the step, m."""
        # The Euler plant drives a straight segment (the heading turns only at the step's end).
        swept = cmd if plant == "exact" else np.array([cmd[0], 0.0])
        gaps = [swept_clearance(pose, swept, t, dt, scenario, robot.radius,
                                collision_resolution)]
        if extra_clearance is not None:
            gaps.append(float(extra_clearance(pose, swept, t, dt, robot.radius,
                                              collision_resolution)))
        wall = wall_clearance(pose, swept, dt, scenario, robot.radius)
        if any(math.isnan(g) for g in (*gaps, wall)):  # min() would drop a NaN silently
            raise ArithmeticError(f"the clearance of the step at t = {t:.2f} s is NaN")
        return min(gaps), wall

    first = None
    try:
        first = observer(scenario, state, 0.0)
    except Exception:  # a sensor model's failure ends the episode, not the sweep
        outcome, message, cap = "observer_error", traceback.format_exc(limit=8), 0
    if first is not None:
        try:
            planner.reset(first)
        except Exception:  # a failing reset is the planner's failure too, not the sweep's
            outcome, message, cap = "planner_error", traceback.format_exc(limit=8), 0
    if cap and scenario.at_goal(state[:3]):
        outcome, message, cap = "goal", "started within the goal tolerance", 0
    for k in range(cap):
        t = k * dt
        t_start = time.perf_counter()
        try:
            # Step 0 is observed once: the observation given to reset is also the first plan's.
            obs = first if k == 0 else observer(scenario, state, t)
        except Exception:
            outcome, message = "observer_error", traceback.format_exc(limit=8)
            break
        try:
            result = planner.plan(obs)
            if not isinstance(result, PlanResult):
                raise TypeError(f"plan() returned {type(result).__name__}, not PlanResult")
            req = np.asarray(result.command, dtype=float)
            if not np.all(np.isfinite(req)):
                raise ArithmeticError(f"planner returned a non-finite command {req}")
        except Exception:  # a planner bug ends this episode, not the sweep
            outcome, message = "planner_error", traceback.format_exc(limit=8)
            break
        elapsed = time.perf_counter() - t_start
        cmd = clip_to_window(req, state[3], state[4], robot, dt)
        try:
            gap, wall_gap = step_clearance(state[:3], cmd, t)
        except Exception:
            outcome, message = "metric_error", traceback.format_exc(limit=8)
            break
        requested.append(req)
        commands.append(cmd)
        violations.append(bool(np.any(np.abs(cmd - req) > _TOL)))
        statuses.append(result.status.value)
        recoveries.extend((t, str(b)) for b in result.info.get("recovery_started", ()))
        compute.append(result.compute_time if result.compute_time > 0 else elapsed)
        objectives.append(result.objective)
        if record_predictions:
            predictions.append(np.array(result.trajectory))
        clearance.append(min(gap, wall_gap))
        pose = unicycle_step(state[:3], cmd, dt, integrator=plant)
        state = np.concatenate((pose, cmd))
        states.append(state.copy())
        if gap < 0 or wall_gap <= 0:
            what = "contact" if gap < 0 else "contact with a wall"
            outcome, message = "collision", f"{what} during step {k} (t = {t:.2f} s)"
            break
        if scenario.at_goal(state[:3]):
            outcome, message = "goal", f"goal reached after {k + 1} steps"
            break
        if stuck is not None and is_stuck(np.array(states[-look_back:])[:, :2], scenario.goal,
                                              dt, stuck):
            outcome, message = "stuck", (
                f"no progress after {k + 1} steps: moved less than {stuck.displacement:g} m "
                f"and approached the goal by less than {stuck.progress:g} m in the last "
                f"{stuck.window:g} s")
            break
    if outcome in ("planner_error", "observer_error") and len(commands) < limit:
        # The robot does not coast on after the planner (or what it sees) fails: the hardest
        # braking inside V_c ∩ V_d is applied for one step and recorded.
        t = len(commands) * dt
        cmd = braking_command(state[3], state[4], robot, dt)
        requested.append(cmd)
        commands.append(cmd)
        violations.append(False)
        statuses.append(PlanStatus.SOLVER_FAILURE.value)
        compute.append(0.0)
        objectives.append(math.nan)
        if record_predictions:
            predictions.append(state[None, :3].copy())
        try:
            gap = min(step_clearance(state[:3], cmd, t))
        except Exception:
            gap = math.nan
        clearance.append(gap)
        state = np.concatenate((unicycle_step(state[:3], cmd, dt, integrator=plant), cmd))
        states.append(state.copy())
        message = f"{message.rstrip()}\nbraking step recorded: command {cmd.tolist()}"

    n = len(commands)
    times = dt * np.arange(n + 1)
    obstacle_positions = scenario.obstacles.positions(times) if len(scenario.obstacles) \
        else np.zeros((n + 1, 0, 2))
    return EpisodeLog(
        scenario=scenario.name, planner=name, times=times, states=np.array(states),
        commands=np.array(commands).reshape(n, 2), requested=np.array(requested).reshape(n, 2),
        violations=np.array(violations, dtype=bool), statuses=tuple(statuses),
        compute_times=np.array(compute), objectives=np.array(objectives, dtype=float),
        clearance=np.array(clearance, dtype=float), obstacle_positions=obstacle_positions,
        obstacle_radii=np.array(scenario.obstacles.radii), outcome=outcome,
        terminated=outcome != "timeout", truncated=outcome == "timeout", message=message,
        dt=dt, goal=np.array(scenario.goal), start=np.array(scenario.start[:2]),
        goal_tolerance=scenario.goal_tolerance, robot_radius=robot.radius,
        predictions=tuple(predictions), plant=plant,
        config=_episode_config(planner, name), recoveries=tuple(recoveries))


def _episode_config(planner, name: str) -> dict:
    """The planner's resolved configuration (what a third-party planner can say about itself,
    at least its name); never raises, so a strange planner cannot end the episode's log."""
    try:
        return resolved_config(planner)
    except Exception:  # noqa: BLE001 - a log must be returned whatever the planner holds
        return {"planner": name}
