"""Recovery behaviours around any planner, in the manner of Nav2's recovery servers.

:class:`RecoveryPlanner` wraps a planner. While the inner planner makes progress its results
are passed through unchanged. When it does not -- the inner planner has reported
``standstill`` (its optimum keeps the robot at rest short of the goal,
:func:`edwa_opt.protocol.is_standstill`) at every step for ``standstill_time`` seconds, or the
robot has not moved by the trigger's :class:`~edwa_opt.stuck.StuckCriterion` (a short window,
well below the simulator's own stuck window; it also catches turning or dithering in place),
or the inner planner has reported no admissible command (``infeasible`` / ``solver_failure``)
for several steps in a row -- the wrapper runs the next recovery behaviour of its list, then
hands control back:

``rotate``
    Turn in place by ``rotate_angle`` (new sensor views, and a new heading from which the
    inner planner's arcs may be clear): towards the side whose end heading faces a straight
    path of ``rotate_clearance`` clear of the observed obstacles (the goal's side when both
    or neither do), and on, up to a full turn, while the heading reached still faces an
    obstacle that close. A robot nosed into a dead end that faces the goal (the ``classic``
    fixture's pocket between the discs at (7, 9), (8, 9), (8, 8)) turns until it faces the way
    out instead of into the pocket's wall. A robot *wedged* (closer than ``backup_margin`` to
    an obstacle or wall when the turn ends) then drives on, straight along the clear heading,
    by ``drive_on_heading`` at ``backup_speed`` (Nav2's DriveOnHeading), checked like
    ``back_up`` before every step: left there, a window planner whose speed is capped near
    obstacles turns back in place into the dead end (measured on ``classic`` under
    ``robust``).
``back_up``
    Drive straight backwards by ``backup_distance`` at ``backup_speed``; only for a robot that
    can reverse (v_min < 0), and only while the straight backwards path is clear of the
    observed obstacles and walls (and of the wrapper's own walls) by ``backup_margin`` --
    checked in closed form before every step (:func:`formulations.geometry.arc_clearance`,
    :func:`formulations.walls.arc_segment_clearance`); otherwise it is skipped or cut short.
``wait``
    Brake and stand for ``wait_time`` (moving obstacles may clear the way).
``replan``
    Reset the inner planner (warm starts, previous plans, global paths) and plan afresh.

**Clearance of a recovery path.** Every straight path a behaviour judges (the rotate's
headings, its drive, the backwards path) must keep a gap of min(``backup_margin``, d₀) along
its whole length, d₀ the robot's gap now (:func:`formulations.search.current_gap`): a robot
already closer than the margin -- wedged in a cusp between touching discs -- may leave by any
path that brings it no closer to anything than it is (the minimum gap of a straight path from
its start is at most d₀, so with the margin alone nothing would be clear and the robot could
only turn on the spot).

Every command the wrapper issues itself is saturated to V_c ∩ V_d (eq. 1-2) from the current
velocity and reported with status ``recovery``; ``info["recovery"]`` names the behaviour, and
the step that starts a behaviour carries ``info["recovery_started"]`` (the simulator collects
those in :attr:`edwa_opt.simulator.EpisodeLog.recoveries`). The list is tried in order, and
again, up to ``max_cycles`` times; after that the inner planner's results are passed through
(an episode that stays stuck then ends ``stuck`` in the simulator).

**Trigger and deadline.** The simulator's stuck outcome (:func:`edwa_opt.simulate` with
``stuck=``) is the wrapper's *deadline* (:attr:`RecoveryConfig.deadline`): the trigger's window
must be at most half of it, so that a recovery started by the trigger has the other half to
move the robot. The trigger sees a standstill; a robot that keeps moving without progress
(orbiting, drifting about a point) is caught by the deadline's own criterion at half its
window (the same displacement, the same rate of approach: half its progress), measured since
the last behaviour ended. As a last resort the wrapper starts a recovery at the step after
which the deadline's criterion could hold (:func:`edwa_opt.stuck.may_be_stuck_next`, with the
distance of the command about to be sent as the bound). So with ground-truth observations of
the episode's own goal no episode ends ``stuck`` before a recovery behaviour has been started
(unless the ``max_cycles`` are used up, i.e. every behaviour was tried). Inside a path
follower, whose observations hold a waypoint as the goal, the progress is measured towards the
waypoint: wrap the follower instead (as the cylinder-field sweep does) to keep the guarantee.

The wrapper is transparent: ``config`` is the inner planner's configuration (the wrapper's own
is :attr:`RecoveryPlanner.recovery`), other attributes are the inner planner's, and
:meth:`RecoveryPlanner.resolved_config` is the inner planner's resolved configuration with a
``"recovery"`` entry (:func:`edwa_opt.make_planner_from_config` rebuilds the wrapper from it).
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np

from formulations.backend import wrap_angle
from formulations.dynamics import rollout
from formulations.geometry import arc_clearance
from formulations.search import current_gap
from formulations.walls import arc_segment_clearance, as_walls
from formulations.window import clip_to_window

from .errors import ConfigurationError
from .protocol import Observation, PlanResult, PlanStatus
from .stuck import StuckCriterion, is_stuck, may_be_stuck_next, window_steps
from .validation import require_int, require_number

__all__ = ["BEHAVIOURS", "RecoveryConfig", "RecoveryPlanner"]

BEHAVIOURS = ("rotate", "back_up", "wait", "replan")
# rounding allowance when a path's closed-form minimum gap is compared with the gap now, m
_GAP_TOLERANCE = 1e-9


@dataclass(frozen=True, slots=True)
class RecoveryConfig:
    """When recovery starts and what each behaviour does (see the module docstring).

    Parameters
    ----------
    behaviours : tuple of str
        Behaviours to try, in order, from ``"rotate"``, ``"back_up"``, ``"wait"``,
        ``"replan"`` (each at most once per cycle).
    trigger : StuckCriterion
        No progress by this criterion starts a recovery (default: less than 0.05 m moved and
        less than 0.05 m gained towards the goal in 3 s).
    standstill_time : float or None
        A standstill of the inner planner (status ``standstill`` at every step, see
        :func:`edwa_opt.protocol.is_standstill`) lasting this long starts a recovery, s, in
        (0, ``trigger.window``]: the planner says it will not move, so there is no need to wait
        for the progress window. None: only the progress trigger.
    infeasible_steps : int
        Consecutive ``infeasible`` / ``solver_failure`` results of the inner planner that start
        a recovery too (≥ 1).
    rotate_angle : float
        Angle turned by ``rotate``, rad, in (0, 2π].
    rotate_speed : float
        Angular speed requested by ``rotate``, rad/s (> 0; saturated to the robot's limits).
    rotate_clearance : float
        ``rotate`` turns towards the side whose heading after ``rotate_angle`` faces a straight
        path of this length clear of the observed obstacles and walls by ``backup_margin``
        (the goal's side when both or neither do), and, if the heading it reaches still faces
        an obstacle closer than that, turns on until it does not (at most a full turn), m
        (≥ 0). 0: a plain ``rotate_angle`` towards the goal's side.
    backup_distance, backup_speed : float
        Distance, m (> 0), and speed, m/s (> 0; saturated to |v_min|), of ``back_up``; the
        speed is also that of the rotate's drive (saturated to v_max).
    backup_margin : float
        Clearance the backwards path (and the rotate's straight paths) must keep from
        obstacles and walls, m (≥ 0); a robot already closer than this may take a path that
        brings it no closer (see the module docstring).
    drive_on_heading : float
        When ``rotate`` ends with the robot wedged (closer than ``backup_margin`` to an
        obstacle or wall) and facing a clear straight path of ``rotate_clearance``, it drives
        on straight ahead by this distance at ``backup_speed`` (Nav2's DriveOnHeading), cut
        short where the path ahead stops being clear, m (≥ 0). 0: turn only.
    wait_time : float
        Duration of ``wait``, s (> 0).
    max_cycles : int
        Times the whole list is tried (≥ 1).
    deadline : StuckCriterion, optional
        The simulator's stuck criterion the recovery must act before (see the module
        docstring): ``trigger.window`` must be at most half of ``deadline.window``, and a
        recovery is started at the latest one step before ``deadline`` could end the episode.
        None: no deadline (only the trigger).
    """

    behaviours: tuple = BEHAVIOURS
    trigger: StuckCriterion = field(
        default_factory=lambda: StuckCriterion(window=3.0, displacement=0.05, progress=0.05))
    standstill_time: float | None = 1.0
    infeasible_steps: int = 10
    rotate_angle: float = math.pi / 2
    rotate_speed: float = 1.0
    backup_distance: float = 0.3
    backup_speed: float = 0.1
    backup_margin: float = 0.05
    rotate_clearance: float = 1.0
    drive_on_heading: float = 0.3
    wait_time: float = 2.0
    max_cycles: int = 3
    deadline: StuckCriterion | None = None

    def __post_init__(self) -> None:
        names = tuple(self.behaviours) if not isinstance(self.behaviours, str) else None
        if not names or any(b not in BEHAVIOURS for b in names) or len(set(names)) != len(names):
            raise ConfigurationError(
                f"behaviours must be a non-empty tuple of distinct names from {BEHAVIOURS}, "
                f"got {self.behaviours!r}")
        object.__setattr__(self, "behaviours", names)
        if not isinstance(self.trigger, StuckCriterion):
            raise ConfigurationError(f"trigger must be a StuckCriterion, got {self.trigger!r}")
        if self.standstill_time is not None:
            require_number("standstill_time", self.standstill_time, lo=0.0, lo_open=True,
                           hi=1e4)
            if self.standstill_time > self.trigger.window:
                raise ConfigurationError(
                    f"standstill_time must be at most trigger.window ({self.trigger.window:g} "
                    f"s): a standstill is a lack of progress the trigger would see anyway, so "
                    f"its recovery comes sooner; got {self.standstill_time:g} s")
        require_int("infeasible_steps", self.infeasible_steps, lo=1)
        require_number("rotate_angle", self.rotate_angle, lo=0.0, lo_open=True, hi=2 * math.pi)
        require_number("rotate_speed", self.rotate_speed, lo=0.0, lo_open=True, hi=1e3)
        require_number("backup_distance", self.backup_distance, lo=0.0, lo_open=True, hi=1e3)
        require_number("backup_speed", self.backup_speed, lo=0.0, lo_open=True, hi=1e3)
        require_number("backup_margin", self.backup_margin, lo=0.0, hi=1e3)
        require_number("rotate_clearance", self.rotate_clearance, lo=0.0, hi=1e3)
        require_number("drive_on_heading", self.drive_on_heading, lo=0.0, hi=1e3)
        require_number("wait_time", self.wait_time, lo=0.0, lo_open=True, hi=1e4)
        require_int("max_cycles", self.max_cycles, lo=1)
        if isinstance(self.deadline, Mapping):  # from plain data (config.json)
            object.__setattr__(self, "deadline", StuckCriterion(**self.deadline))
        if self.deadline is not None:
            if not isinstance(self.deadline, StuckCriterion):
                raise ConfigurationError(
                    f"deadline must be a StuckCriterion or None, got {self.deadline!r}")
            if self.trigger.window > self.deadline.window / 2:
                raise ConfigurationError(
                    f"trigger.window must be at most half of deadline.window (the simulator's "
                    f"stuck window, {self.deadline.window:g} s) so that a recovery has time to "
                    f"act before the episode ends stuck, got {self.trigger.window:g} s")


class RecoveryPlanner:
    """Any planner, with recovery behaviours when it stops making progress.

    Parameters
    ----------
    inner : Planner
        The wrapped planner; its ``robot`` (limits) and ``dt`` are used by the behaviours.
    config : RecoveryConfig, optional
        The behaviours, the trigger and the deadline (kept as :attr:`recovery`).
    walls : array_like (N, 2, 2), optional
        Walls the backwards path must keep clear of, besides the observation's own
        (:attr:`edwa_opt.protocol.Observation.walls`).
    robot : RobotLimits, optional
        The limits, when the inner planner has no ``robot`` attribute.

    Attributes
    ----------
    recovery : RecoveryConfig
    history : list of (float, str)
        (time, behaviour) of every behaviour started since the last reset.

    Examples
    --------
    >>> from edwa_opt import make_planner
    >>> p = RecoveryPlanner(make_planner("dwa", recovery=False))
    >>> p.name, p.recovery.behaviours
    ('dwa+recovery', ('rotate', 'back_up', 'wait', 'replan'))
    >>> p.config is p.inner.config     # the inner planner's configuration
    True
    """

    def __init__(self, inner, config: RecoveryConfig | None = None, *, walls=None, robot=None):
        self.inner = inner
        self.recovery = RecoveryConfig() if config is None else config
        if not isinstance(self.recovery, RecoveryConfig):
            raise ConfigurationError(f"config must be a RecoveryConfig, got {config!r}")
        self.robot = robot if robot is not None else getattr(inner, "robot", None)
        if self.robot is None:
            raise ConfigurationError("RecoveryPlanner needs robot limits: the inner planner has "
                                     "no 'robot', pass robot=RobotLimits(...)")
        try:
            self.walls = as_walls(() if walls is None else walls)
        except ValueError as exc:
            raise ConfigurationError(f"walls: {exc}") from None
        self.name = f"{getattr(inner, 'name', type(inner).__name__)}+recovery"
        self._clear()
        from .config_io import config_view

        self._view = config_view(self)   # every result carries the wrapper's configuration

    def __getattr__(self, name):
        # only called for attributes the wrapper lacks: they are the inner planner's
        if name == "inner" or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.inner, name)

    @property
    def config(self):
        """The inner planner's configuration (the wrapper's own is :attr:`recovery`)."""
        return self.inner.config

    @property
    def dt(self) -> float:
        return float(getattr(self.inner, "dt", 0.1))

    def resolved_config(self) -> dict:
        """The inner planner's :func:`~edwa_opt.resolved_config` with ``"recovery"``, this
        wrapper's :class:`RecoveryConfig` as plain data."""
        from .config_io import resolved_config, to_plain

        return {**resolved_config(self.inner), "recovery": to_plain(self.recovery)}

    def reset(self, observation: Observation | None = None) -> None:
        """Reset the inner planner and forget the progress history and the behaviours tried."""
        self.inner.reset(observation)
        self._clear()

    def _clear(self) -> None:
        c = self.recovery
        self._positions = deque(maxlen=window_steps(c.trigger, self.dt) + 1)
        # the deadline at half its window, since the last behaviour (orbits, drift)
        self._early = None if c.deadline is None else StuckCriterion(
            window=c.deadline.window / 2, displacement=c.deadline.displacement,
            progress=c.deadline.progress / 2)
        self._since = deque(maxlen=window_steps(self._early, self.dt) + 1
                            if self._early is not None else 1)
        # the deadline's history is the simulator's: never cleared within an episode
        self._recent = deque(maxlen=window_steps(c.deadline, self.dt) + 1
                             if c.deadline is not None else 1)
        self._bad = 0            # consecutive infeasible / solver-failure results
        self._still = 0          # consecutive standstill results
        self._tried = 0          # behaviours started (over all cycles)
        self._active = None      # name of the running behaviour
        self._memo = {}          # its progress (angle turned, start position, steps)
        self._started = []       # behaviours started at this step (reported in info)
        self.history = []        # (time, behaviour) of every behaviour started

    # ------------------------------------------------------------------------ one step
    def plan(self, observation: Observation) -> PlanResult:
        result = self._decide(observation)
        return replace(result, config=self._view)

    def _decide(self, observation: Observation) -> PlanResult:
        t0 = time.perf_counter()
        obs = observation
        c = self.recovery
        self._started = []
        self._positions.append(np.array(obs.pose[:2]))
        self._recent.append(np.array(obs.pose[:2]))
        self._since.append(np.array(obs.pose[:2]))
        exhausted = self._tried >= c.max_cycles * len(c.behaviours)
        if self._active is None:
            result = self.inner.plan(obs)
            bad = result.status in (PlanStatus.INFEASIBLE, PlanStatus.SOLVER_FAILURE)
            self._bad = self._bad + 1 if bad else 0
            self._still = self._still + 1 if result.status is PlanStatus.STANDSTILL else 0
            if exhausted:
                return result
            stuck = is_stuck(np.array(self._positions), obs.goal, self.dt, c.trigger) or (
                self._early is not None
                and is_stuck(np.array(self._since), obs.goal, self.dt, self._early))
            still = c.standstill_time is not None \
                and self._still * self.dt >= c.standstill_time - 1e-9
            if not (stuck or still or self._bad >= c.infeasible_steps
                    or self._deadline_near(obs, result)):
                return result
            self._start_next(obs)
        while self._active is not None:
            out = self._step(obs, t0)
            if out is not None:
                return self._report(out)
            self._finish()
            if self._tried < c.max_cycles * len(c.behaviours) and self._memo.get("skipped"):
                self._start_next(obs)      # a skipped behaviour gives way to the next at once
        return self._report(self.inner.plan(obs))

    def _deadline_near(self, obs: Observation, result: PlanResult) -> bool:
        """Whether the deadline's stuck criterion could hold after ``result``'s command."""
        if self.recovery.deadline is None:
            return False
        cmd = clip_to_window(result.command, obs.state[3], obs.state[4], self.robot, self.dt)
        step = abs(float(cmd[0])) * self.dt + 1e-9   # the farthest the robot can get
        return may_be_stuck_next(np.array(self._recent), obs.goal, self.dt,
                                 self.recovery.deadline, step)

    def _report(self, result: PlanResult) -> PlanResult:
        """``result`` with the behaviour started at this step, if any, in its info."""
        if not self._started:
            return result
        return replace(result, info={**result.info, "recovery_started": tuple(self._started),
                                     "recoveries": self._tried})

    def _start_next(self, obs: Observation) -> None:
        names = self.recovery.behaviours
        self._active = names[self._tried % len(names)]
        self._tried += 1
        self._memo = {"steps": 0, "start": np.array(obs.pose[:2]), "theta": float(obs.pose[2]),
                      "turned": 0.0}
        self.history.append((obs.time, self._active))
        self._started.append(self._active)

    def _finish(self) -> None:
        # the inner planner gets a fresh window to show progress before the next behaviour
        self._active = None
        self._positions.clear()
        self._since.clear()
        self._bad = 0
        self._still = 0

    def _result(self, obs: Observation, command, t0: float, detail: str) -> PlanResult:
        cmd = clip_to_window(command, obs.state[3], obs.state[4], self.robot, self.dt)
        traj = rollout(obs.pose, cmd[None], self.dt, 1)[0]
        return PlanResult(command=cmd, status=PlanStatus.RECOVERY,
                          message=f"recovery: {self._active} ({detail})", trajectory=traj,
                          objective=math.nan, compute_time=time.perf_counter() - t0,
                          info={"recovery": self._active, "recovery_step": self._memo["steps"],
                                "recoveries": self._tried})

    def _walls(self, obs: Observation) -> np.ndarray:
        return self.walls if not obs.n_walls else np.concatenate((self.walls, obs.walls))

    def _required_gap(self, obs: Observation) -> float:
        """The clearance a recovery path must keep: ``backup_margin``, or the robot's gap now
        when it is already closer than that (a wedged robot may leave by any path that brings
        it no closer to anything than it is)."""
        return min(self.recovery.backup_margin, self._gap_now(obs) - _GAP_TOLERANCE)

    def _gap_now(self, obs: Observation) -> float:
        """The robot's smallest gap to the observed obstacles and the walls now, m."""
        return current_gap(obs.pose, obs.obstacle_centers, obs.obstacle_radii,
                           self.robot.radius, self._walls(obs))

    def _straight_clear(self, obs: Observation, heading: float, distance: float,
                        forward: bool = True) -> bool:
        """Whether driving straight from the current position along ``heading`` (forwards,
        or backwards) for ``distance`` metres keeps :meth:`_required_gap` from the observed
        obstacles and walls (and the wrapper's own), in closed form."""
        if distance <= 0:
            return True
        pose = np.array([obs.pose[0], obs.pose[1], heading])
        cmd = [[1.0 if forward else -1.0, 0.0]]
        gap = math.inf
        if obs.n_obstacles:
            gap = float(arc_clearance(pose, cmd, distance, obs.obstacle_centers,
                                      obs.obstacle_radii, self.robot.radius)[0].min())
        walls = self._walls(obs)
        if len(walls):
            gap = min(gap, float(arc_segment_clearance(pose, cmd, distance, walls,
                                                       self.robot.radius)[0].min()))
        return gap >= self._required_gap(obs)

    def _backwards_clear(self, obs: Observation, speed: float, distance: float) -> bool:
        return self._straight_clear(obs, float(obs.pose[2]), distance, forward=False)

    def _rotate_direction(self, obs: Observation) -> float:
        """+1 (counter-clockwise) or -1: towards the side whose heading after ``rotate_angle``
        faces a clear straight path of ``rotate_clearance``; the goal's side when both or
        neither do."""
        c, th = self.recovery, float(obs.pose[2])
        to_goal = obs.goal - obs.pose[:2]
        err = float(wrap_angle(math.atan2(to_goal[1], to_goal[0]) - th))
        goal_side = 1.0 if err >= 0 else -1.0
        if c.rotate_clearance <= 0:
            return goal_side
        clear = [self._straight_clear(obs, th + s * c.rotate_angle, c.rotate_clearance)
                 for s in (goal_side, -goal_side)]
        return -goal_side if clear[1] and not clear[0] else goal_side

    def _drive_on(self, obs: Observation, t0: float) -> PlanResult | None:
        """One step of rotate's drive forwards along the heading it reached, or None when it
        has gone ``drive_on_heading`` metres or the straight path left is no longer clear."""
        c, m = self.recovery, self._memo
        m["drive_steps"] += 1
        speed = min(c.backup_speed, self.robot.v_max)
        travelled = float(np.hypot(*(obs.pose[:2] - m["drive_from"])))
        remaining = c.drive_on_heading - travelled
        # time to cover the distance at the speed, plus speeding up and braking, twice over
        cap = 2 * (c.drive_on_heading / speed + 2 * speed / self.robot.linear_accel) / self.dt
        if (remaining <= 0 or m["drive_steps"] > cap + 10
                or not self._straight_clear(obs, float(obs.pose[2]), remaining)):
            return None
        return self._result(obs, (speed, 0.0), t0,
                            f"driving on, {travelled:.2f} of {c.drive_on_heading:.2f} m")

    def _step(self, obs: Observation, t0: float) -> PlanResult | None:
        """One step of the active behaviour, or None when it has finished (or is skipped)."""
        c, m = self.recovery, self._memo
        dt = self.dt
        m["steps"] += 1
        if self._active == "rotate":
            th = float(obs.pose[2])
            if "drive_from" in m:       # the turn is done: driving on along its heading
                return self._drive_on(obs, t0)
            m["turned"] += abs(float(wrap_angle(th - m["theta"])))
            m["theta"] = th
            if "direction" not in m:
                m["direction"] = self._rotate_direction(obs)
                m["angle"] = c.rotate_angle
            speed = min(c.rotate_speed, self.robot.omega_max)
            if (m["turned"] >= m["angle"] and m["angle"] < 2 * math.pi
                    and not self._straight_clear(obs, th, c.rotate_clearance)):
                # still facing an obstacle: turn on (by the braking angle's worth), up to a
                # full turn, until the straight path ahead is clear
                m["angle"] = min(2 * math.pi, m["turned"] + speed**2 / self.robot.angular_accel
                                 + speed * dt)
            # the remaining angle at the speed, plus the time to speed up and down, twice over
            cap = 2 * (2 * math.pi / speed + 2 * speed / self.robot.angular_accel) / dt + 10
            if m["turned"] >= m["angle"] or m["steps"] > cap:
                if (c.drive_on_heading > 0 and self._gap_now(obs) < c.backup_margin
                        and self._straight_clear(obs, th, c.rotate_clearance)):
                    m["drive_from"] = np.array(obs.pose[:2])   # then leave along it
                    m["drive_steps"] = 0
                    return self._drive_on(obs, t0)
                return None
            remaining = m["angle"] - m["turned"]
            # slow down so as not to overshoot: ω² ≤ 2·δ·(remaining angle)
            omega = min(speed, math.sqrt(2 * self.robot.angular_accel * remaining))
            return self._result(obs, (0.0, m["direction"] * omega), t0,
                                f"{m['turned']:.2f} of {m['angle']:.2f} rad")
        if self._active == "back_up":
            speed = min(c.backup_speed, -self.robot.v_min)
            travelled = float(np.hypot(*(obs.pose[:2] - m["start"])))
            remaining = c.backup_distance - travelled
            if speed <= 0 or remaining <= 0 or not self._backwards_clear(obs, speed, remaining):
                m["skipped"] = m["steps"] == 1
                return None
            return self._result(obs, (-speed, 0.0), t0,
                                f"{travelled:.2f} of {c.backup_distance:.2f} m")
        if self._active == "wait":
            if m["steps"] > max(1, math.ceil(c.wait_time / dt - 1e-9)):
                return None
            return self._result(obs, (0.0, 0.0), t0, f"step {m['steps']}")
        # replan: reset the inner planner and let it plan this very step
        self.inner.reset(obs)
        self._finish()
        result = self.inner.plan(obs)
        return replace(result, info={**result.info, "recovery": "replan",
                                     "recoveries": self._tried})
