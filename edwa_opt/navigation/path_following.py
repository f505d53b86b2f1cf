"""Path following: a wrapper that steers any local planner along the global path through a
moving sub-goal, and plans the path again when the robot is blocked or off it."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from formulations.grid_paths import (cumulative_length, point_at_length, project_onto_polyline,
                                     segments_free)

from ..errors import ConfigurationError, PathPlanningError
from ..protocol import Observation, PlanResult, PlanStatus, mark_standstill
from ..robot import RobotLimits
from ..validation import require_choice, require_int, require_number
from .global_path import CLEARANCE_WEIGHT, PREFERRED_CLEARANCE, GlobalPlanner

__all__ = ["NavigationConfig", "ReplanEvent", "PathFollowingPlanner"]


@dataclass(frozen=True, slots=True)
class NavigationConfig:
    """How the local planner follows the global path and when the path is planned again.

    Parameters
    ----------
    lookahead : float
        Distance along the path, ahead of the robot's projection on it, of the point the robot
        steers for (the "carrot"), m (> 0); longer than the window planners' predicted arcs
        (v_max·T). With ``lookahead_time`` set, the longest carrot distance.
    lookahead_time, min_lookahead : float or None, float
        Velocity-scaled carrot (as Nav2's Regulated Pure Pursuit, ``lookahead_time``): the
        carrot distance is ``clip(|v|·lookahead_time, min_lookahead, lookahead)``, with v the
        robot's measured speed, so that a robot slowed down in a tight passage steers for a
        point just ahead instead of one beyond the next corner, and a fast robot in the open
        looks far ahead. ``lookahead_time`` in s (> 0), or None: the fixed ``lookahead``
        (``min_lookahead`` unused); ``min_lookahead`` in m, in (0, ``lookahead``].
    extend_past_goal : bool
        Continue the path straight beyond the goal, so that the carrot stays ``lookahead``
        ahead to the end and the robot drives through the goal tolerance. Without it the
        carrot stops at the goal, and EDWA with eq. 10 as printed (Dh = Dist·heading rewards
        trajectory ends far from the goal) can park short of a goal it approaches slowly.
    goal_distance : {"carrot", "remaining"}
        The local planner's goal and start. ``"carrot"``: the goal is the carrot and the start
        the path point ``lookahead`` behind it, so max dist of eq. 11 is the lookahead.
        ``"remaining"``: the goal is on the ray from the robot through the carrot, at the
        distance still to go along the path (the carrot once that is shorter), and the start
        is the whole trip behind it, so that Dist (eq. 11) is the paper's ratio of distance to
        go over trip length while heading (eq. 7) aims at the carrot. With "carrot", EDWA's Dh
        (eq. 10 as printed) keeps rewarding shorter arcs, since the goal is always near.
    inflation_margin : float
        Extra inflation beyond the robot's radius for the global path, m (≥ 0).
    smooth : bool
        Shortcut the grid path by line of sight on the inflated grid (keeping its clearance
        when ``clearance_weight`` > 0).
    clearance_weight, preferred_clearance : float
        The global path's cost near obstacles (see
        :class:`~edwa_opt.navigation.global_path.GlobalPlanner`): a step costs
        ``length · (1 + clearance_weight · penalty)``, the penalty 1 at the inflation radius and
        0 from ``preferred_clearance`` m beyond it, so the path runs through the middle of
        gaps instead of grazing their sides. ``clearance_weight=0`` (≥ 0) is the shortest
        path, as before; ``preferred_clearance`` > 0.
    max_deviation : float
        Re-plan when the robot is farther than this from the path (an avoidance manoeuvre has
        taken it off the path), m (> 0).
    stall_time, min_progress : float
        Re-plan when the robot advanced less than ``min_progress`` m along the path in the last
        ``stall_time`` s (it is blocked).
    infeasible_steps : int
        Re-plan after this many consecutive steps without an admissible command (≥ 1).
    min_replan_interval : float
        Shortest time between two re-plans, s (≥ 0).
    replan_with_sensor : bool
        Mark the current sensor returns as occupied when re-planning (falls back to the static
        map when that leaves no path).
    max_obstacles : int or None
        Sensor returns passed to the local planner: the nearest of each of this many angular
        sectors (see :class:`~edwa_opt.navigation.sensor.SensorObserver`), all returns when None. The same
        for every planner, so that they compare on equal footing.
    track_velocities : bool
        Sensor returns on a moving obstacle carry its velocity (an ideal tracker), for local
        planners with constant-velocity prediction; zeros (one scan's information) otherwise.
    map_obstacles : bool
        Also give the local planner the map's occupied cells within ``map_range`` (as circles
        circumscribing the cells). Always on without a sensor.
    map_range : float
        Radius of the map obstacles given to the local planner, m (> 0).
    line_of_sight : bool
        Keep the carrot in line of sight: it is the farthest of the path points up to
        ``lookahead`` ahead whose straight segment from the robot, like every nearer one's,
        crosses free cells of the global planner's grid only (the ``lookahead`` carrot when
        the robot's own cell is occupied, so that none is visible). Where the path turns a
        sharp corner the carrot waits at the corner instead of lying behind it, so the local
        planner does not cut the corner into the next gap or pocket, and a planner with a goal
        approach (``approach_radius``) slows down there as it does near a goal. Off by default
        (the carrot at ``lookahead``, as before). Issue 12 item 7; measured on 20 cylinder
        fields under the ``robust`` preset it does not help yet: dwa and edwa-error stop
        next to a carrot 0.3 m ahead that stays put while the robot, off the path in a
        gap, sees no farther (the goal approach then treats the carrot as the goal), so
        every episode ended stuck (README, "Dense cylinder fields").
    """

    lookahead: float = 3.0
    lookahead_time: float | None = None
    min_lookahead: float = 0.5
    extend_past_goal: bool = True
    goal_distance: str = "carrot"
    inflation_margin: float = 0.05
    smooth: bool = True
    clearance_weight: float = CLEARANCE_WEIGHT
    preferred_clearance: float = PREFERRED_CLEARANCE
    max_deviation: float = 0.5
    stall_time: float = 3.0
    min_progress: float = 0.1
    infeasible_steps: int = 5
    min_replan_interval: float = 1.0
    replan_with_sensor: bool = True
    max_obstacles: int | None = None
    track_velocities: bool = False
    map_obstacles: bool = False
    map_range: float = 3.0
    line_of_sight: bool = False

    def __post_init__(self) -> None:
        require_number("lookahead", self.lookahead, lo=0.0, lo_open=True)
        if self.lookahead_time is not None:
            require_number("lookahead_time", self.lookahead_time, lo=0.0, lo_open=True, hi=1e4)
        require_number("min_lookahead", self.min_lookahead, lo=0.0, lo_open=True)
        if self.lookahead_time is not None and self.min_lookahead > self.lookahead:
            raise ConfigurationError(
                f"min_lookahead must be in (0, lookahead = {self.lookahead:g}] m, got "
                f"{self.min_lookahead:g}")
        require_choice("goal_distance", self.goal_distance, ("carrot", "remaining"))
        require_number("inflation_margin", self.inflation_margin, lo=0.0)
        require_number("clearance_weight", self.clearance_weight, lo=0.0, hi=1e6)
        require_number("preferred_clearance", self.preferred_clearance, lo=0.0, lo_open=True,
                       hi=1e6)
        require_number("max_deviation", self.max_deviation, lo=0.0, lo_open=True)
        require_number("stall_time", self.stall_time, lo=0.0, lo_open=True)
        require_number("min_progress", self.min_progress, lo=0.0)
        require_int("infeasible_steps", self.infeasible_steps, lo=1)
        require_number("min_replan_interval", self.min_replan_interval, lo=0.0)
        if self.max_obstacles is not None:
            require_int("max_obstacles", self.max_obstacles, lo=1)
        require_number("map_range", self.map_range, lo=0.0, lo_open=True)


@dataclass(frozen=True, slots=True, eq=False)
class ReplanEvent:
    """One global (re-)plan: when, from where, why, and the path it produced (the old path
    is kept when planning failed)."""

    time: float
    position: np.ndarray
    reason: str
    path: np.ndarray
    succeeded: bool = True


_NO_COMMAND = (PlanStatus.INFEASIBLE, PlanStatus.SOLVER_FAILURE)


class PathFollowingPlanner:
    """A planner that wraps a local planner: it tracks the global path and feeds the local
    planner an observation whose goal is the moving sub-goal.

    Parameters
    ----------
    local : Planner
        Any registered planner (or object with ``reset``/``plan``).
    global_planner : GlobalPlanner
    config : NavigationConfig
    path : ndarray (k, 2), optional
        The initial global path; planned at :meth:`reset` when omitted.
    """

    def __init__(self, local, global_planner: GlobalPlanner, config: NavigationConfig,
                 path=None):
        self.local, self.global_planner, self.config = local, global_planner, config
        self.name = getattr(local, "name", type(local).__name__)
        if hasattr(local, "dt"):  # the simulator checks it against the scenario's
            self.dt = local.dt
        self._initial_path = None if path is None else np.asarray(path, dtype=float)
        self.events: list[ReplanEvent] = []
        self.subgoals: list[np.ndarray] = []

    @property
    def robot(self) -> RobotLimits | None:
        return getattr(self.local, "robot", None)

    @property
    def path(self) -> np.ndarray:
        return self.events[-1].path

    # -- bookkeeping -------------------------------------------------------------------------
    def _set_path(self, t: float, position, reason: str, path, ok: bool = True) -> None:
        self.events.append(ReplanEvent(t, np.array(position, dtype=float), reason,
                                       np.array(path, dtype=float), ok))
        self._cum = cumulative_length(self.path)
        if reason == "initial":
            self._trip = float(self._cum[-1])   # EDWA's max dist (eq. 11): the whole trip
        self._progress: deque = deque()
        self._last_replan = t

    def _replan(self, obs: Observation, reason: str) -> None:
        pos, goal = obs.state[:2], obs.goal
        sensed = obs.obstacle_centers if self.config.replan_with_sensor else None
        for blocked in ((sensed, None) if sensed is not None and len(sensed) else (None,)):
            try:
                path = self.global_planner.plan(pos, goal, blocked_points=blocked)
            except PathPlanningError:
                continue
            self._set_path(obs.time, pos, reason, path)
            return
        # No path from here: keep following the old one and try again after the interval.
        self._set_path(obs.time, pos, f"{reason} (failed)", self.path, ok=False)

    def _trigger(self, obs: Observation, s: float, deviation: float) -> str | None:
        cfg, t = self.config, obs.time
        self._progress.append((t, s))
        while t - self._progress[0][0] > cfg.stall_time + 1e-9:
            self._progress.popleft()
        span = t - self._progress[0][0]
        if t - self._last_replan < cfg.min_replan_interval:
            return None
        if deviation > cfg.max_deviation:
            return "deviation"
        if self._infeasible >= cfg.infeasible_steps:
            return "infeasible"
        if span >= cfg.stall_time - 1e-9 and s - self._progress[0][1] < cfg.min_progress:
            return "blocked"
        return None

    def _point_at(self, s: float) -> np.ndarray:
        """The point at arc length ``s`` of the path, continued straight beyond both ends
        (along the first and last segments) for s < 0 and s > length."""
        path, total = self.path, float(self._cum[-1])
        if 0.0 <= s <= total or len(path) < 2:
            return point_at_length(path, s)
        a, b = (path[0], path[1]) if s < 0 else (path[-2], path[-1])
        end = path[0] if s < 0 else path[-1]
        u = (b - a) / max(float(np.hypot(*(b - a))), 1e-12)
        return end + (s if s < 0 else s - total) * u

    def _visible_arc_length(self, pos: np.ndarray, s: float, s_far: float) -> float:
        """Arc length of the line-of-sight carrot (``NavigationConfig.line_of_sight``): the
        farthest of the samples between ``s`` and ``s_far`` (one per grid cell) that is, with
        every nearer sample, visible from ``pos`` on the global planner's grid; ``s_far``
        when not even the nearest is (the robot's cell occupied) or there is no grid."""
        grid = getattr(self.global_planner, "grid", None)
        if grid is None or s_far <= s:
            return s_far
        n = max(2, int(math.ceil((s_far - s) / grid.resolution)))
        ss = np.linspace(s, s_far, n + 1)[1:]
        path, total = self.path, float(self._cum[-1])
        pts = point_at_length(path, np.minimum(ss, total))
        if len(path) >= 2 and ss[-1] > total:       # continued straight past the goal
            u = path[-1] - path[-2]
            u = u / max(float(np.hypot(*u)), 1e-12)
            pts = pts + np.maximum(ss - total, 0.0)[:, None] * u
        a = np.broadcast_to(grid.to_grid(pos), pts.shape)
        seen = segments_free(grid.free, a, grid.to_grid(pts))
        if not seen[0]:          # the robot's cell occupied (inside the inflation): no sight
            return s_far
        blocked = np.flatnonzero(~seen)
        return float(ss[-1] if len(blocked) == 0 else ss[blocked[0] - 1])

    def carrot_distance(self, obs: Observation) -> float:
        """The carrot's distance along the path ahead of the robot's projection, m:
        ``lookahead``, or with ``lookahead_time`` the velocity-scaled
        ``clip(|v|·lookahead_time, min_lookahead, lookahead)`` (see :class:`NavigationConfig`)."""
        cfg = self.config
        if cfg.lookahead_time is None:
            return cfg.lookahead
        return min(max(abs(float(obs.state[3])) * cfg.lookahead_time, cfg.min_lookahead),
                   cfg.lookahead)

    def local_observation(self, obs: Observation, s: float | None = None) -> Observation:
        """The observation the local planner is given: the local goal and start (see
        :class:`NavigationConfig`), the same obstacles (plus the map's, if configured).
        ``s`` is the robot's arc length along the current path when already known."""
        cfg = self.config
        pos = obs.state[:2]
        if s is None:
            s, _ = project_onto_polyline(self.path, pos)
        total = float(self._cum[-1])
        lookahead = self.carrot_distance(obs)
        s_sub = s + lookahead if cfg.extend_past_goal else min(s + lookahead, total)
        if cfg.line_of_sight:
            s_sub = self._visible_arc_length(pos, s, s_sub)
        goal = self._point_at(s_sub)                        # the carrot
        start = self._point_at(s_sub - lookahead)
        if cfg.goal_distance == "remaining":
            reach = float(np.hypot(*(goal - pos)))
            th = obs.state[2]
            u = (goal - pos) / reach if reach > 1e-9 else np.array([math.cos(th), math.sin(th)])
            goal = pos + u * max(reach, total - s)
            start = goal - u * max(self._trip, float(np.hypot(*(goal - pos))))
        centers, radii = obs.obstacle_centers, obs.obstacle_radii
        velocities = obs.obstacle_velocities
        if cfg.map_obstacles:
            mc, mr = self.global_planner.grid.obstacles_near(obs.state[:2], cfg.map_range)
            centers, radii = np.vstack((centers, mc)), np.concatenate((radii, mr))
            velocities = np.vstack((velocities, np.zeros_like(mc)))
        return Observation(state=obs.state, goal=goal, start=start, obstacle_centers=centers,
                           obstacle_radii=radii, obstacle_velocities=velocities, time=obs.time,
                           walls=obs.walls)

    # -- planner protocol --------------------------------------------------------------------
    def reset(self, observation: Observation | None = None) -> None:
        previous_events = self.events
        self.events, self.subgoals, self._infeasible = [], [], 0
        if observation is None:
            if self._initial_path is None:
                raise ConfigurationError("reset needs an observation when no path was given")
            self._set_path(0.0, self._initial_path[0], "initial", self._initial_path)
            self.local.reset(None)
            return
        previous = previous_events[-1].path if previous_events else None
        try:
            path = self._initial_path if self._initial_path is not None else \
                self.global_planner.plan(observation.state[:2], observation.goal)
        except PathPlanningError:
            # A reset in the middle of an episode (a recovery behaviour's) with the robot
            # inside the planning grid's inflation: keep the path followed so far instead of
            # ending the episode; the next re-plan tries again. At the start there is none.
            if previous is None or not np.allclose(previous[-1], observation.goal):
                raise
            path = previous
        self._set_path(observation.time, observation.state[:2], "initial", path)
        self.local.reset(self.local_observation(observation))

    def plan(self, observation: Observation) -> PlanResult:
        s, deviation = project_onto_polyline(self.path, observation.state[:2])
        reason = self._trigger(observation, s, deviation)
        if reason is not None:
            self._replan(observation, reason)
            self._infeasible = 0
        local_obs = self.local_observation(observation, None if reason else s)
        self.subgoals.append(np.array(local_obs.goal))
        result = self.local.plan(local_obs)
        self._infeasible = self._infeasible + 1 if result.status in _NO_COMMAND else 0
        info = {**result.info, "subgoal": local_obs.goal.tolist(), "replanned": reason or ""}
        # the local planner judged a standstill against the carrot; the follower's is the
        # episode's goal (with its tolerance): passed on, judged again
        return mark_standstill(replace(result, info=info), observation)
