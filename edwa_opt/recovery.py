"""Recovery behaviours around any planner, in the manner of Nav2's recovery servers.

:class:`RecoveryPlanner` wraps a planner. While the inner planner makes progress its results
are passed through unchanged. When it does not -- the robot has not moved by the trigger's
:class:`~edwa_opt.stuck.StuckCriterion` (a short window, well below the simulator's own stuck
window), or the inner planner has reported no admissible command (``infeasible`` /
``solver_failure``) for several steps in a row -- the wrapper runs the next recovery behaviour
of its list, then hands control back:

``rotate``
    Turn in place by ``rotate_angle`` towards the goal's side (new sensor views, and a new
    heading from which the inner planner's arcs may be clear).
``back_up``
    Drive straight backwards by ``backup_distance`` at ``backup_speed``; only for a robot that
    can reverse (v_min < 0), and only while the straight backwards path is clear of the
    observed obstacles (and of the wrapper's walls) by ``backup_margin`` -- checked in closed
    form before every step (:func:`formulations.geometry.arc_clearance`,
    :func:`formulations.walls.arc_segment_clearance`); otherwise it is skipped or cut short.
``wait``
    Brake and stand for ``wait_time`` (moving obstacles may clear the way).
``replan``
    Reset the inner planner (warm starts, previous plans, global paths) and plan afresh.

Every command the wrapper issues itself is saturated to V_c ∩ V_d (eq. 1-2) from the current
velocity and reported with status ``recovery``; ``info["recovery"]`` names the behaviour. The
list is tried in order, and again, up to ``max_cycles`` times; after that the inner planner's
results are passed through (an episode that stays stuck then ends ``stuck`` in the simulator).
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np

from formulations.backend import wrap_angle
from formulations.dynamics import rollout
from formulations.geometry import arc_clearance
from formulations.walls import arc_segment_clearance, as_walls
from formulations.window import clip_to_window

from .errors import ConfigurationError
from .protocol import Observation, PlanResult, PlanStatus
from .stuck import StuckCriterion, is_stuck, window_steps
from .validation import require_int, require_number

__all__ = ["BEHAVIOURS", "RecoveryConfig", "RecoveryPlanner"]

BEHAVIOURS = ("rotate", "back_up", "wait", "replan")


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
    infeasible_steps : int
        Consecutive ``infeasible`` / ``solver_failure`` results of the inner planner that start
        a recovery too (≥ 1).
    rotate_angle : float
        Angle turned by ``rotate``, rad, in (0, 2π].
    rotate_speed : float
        Angular speed requested by ``rotate``, rad/s (> 0; saturated to the robot's limits).
    backup_distance, backup_speed : float
        Distance, m (> 0), and speed, m/s (> 0; saturated to |v_min|), of ``back_up``.
    backup_margin : float
        Clearance the backwards path must keep from obstacles and walls, m (≥ 0).
    wait_time : float
        Duration of ``wait``, s (> 0).
    max_cycles : int
        Times the whole list is tried (≥ 1).
    """

    behaviours: tuple = BEHAVIOURS
    trigger: StuckCriterion = field(
        default_factory=lambda: StuckCriterion(window=3.0, displacement=0.05, progress=0.05))
    infeasible_steps: int = 10
    rotate_angle: float = math.pi / 2
    rotate_speed: float = 1.0
    backup_distance: float = 0.3
    backup_speed: float = 0.1
    backup_margin: float = 0.05
    wait_time: float = 2.0
    max_cycles: int = 3

    def __post_init__(self) -> None:
        names = tuple(self.behaviours) if not isinstance(self.behaviours, str) else None
        if not names or any(b not in BEHAVIOURS for b in names) or len(set(names)) != len(names):
            raise ConfigurationError(
                f"behaviours must be a non-empty tuple of distinct names from {BEHAVIOURS}, "
                f"got {self.behaviours!r}")
        object.__setattr__(self, "behaviours", names)
        if not isinstance(self.trigger, StuckCriterion):
            raise ConfigurationError(f"trigger must be a StuckCriterion, got {self.trigger!r}")
        require_int("infeasible_steps", self.infeasible_steps, lo=1)
        require_number("rotate_angle", self.rotate_angle, lo=0.0, lo_open=True, hi=2 * math.pi)
        require_number("rotate_speed", self.rotate_speed, lo=0.0, lo_open=True, hi=1e3)
        require_number("backup_distance", self.backup_distance, lo=0.0, lo_open=True, hi=1e3)
        require_number("backup_speed", self.backup_speed, lo=0.0, lo_open=True, hi=1e3)
        require_number("backup_margin", self.backup_margin, lo=0.0, hi=1e3)
        require_number("wait_time", self.wait_time, lo=0.0, lo_open=True, hi=1e4)
        require_int("max_cycles", self.max_cycles, lo=1)


class RecoveryPlanner:
    """Any planner, with recovery behaviours when it stops making progress.

    Parameters
    ----------
    inner : Planner
        The wrapped planner; its ``robot`` (limits) and ``dt`` are used by the behaviours.
    config : RecoveryConfig, optional
    walls : array_like (N, 2, 2), optional
        Walls the backwards path must also keep clear of (observations hold no walls).
    robot : RobotLimits, optional
        The limits, when the inner planner has no ``robot`` attribute.

    Examples
    --------
    >>> from edwa_opt import make_planner
    >>> p = RecoveryPlanner(make_planner("dwa"))
    >>> p.name, p.config.behaviours
    ('dwa+recovery', ('rotate', 'back_up', 'wait', 'replan'))
    """

    def __init__(self, inner, config: RecoveryConfig | None = None, *, walls=None, robot=None):
        self.inner = inner
        self.config = RecoveryConfig() if config is None else config
        if not isinstance(self.config, RecoveryConfig):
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

    @property
    def dt(self) -> float:
        return float(getattr(self.inner, "dt", 0.1))

    def reset(self, observation: Observation | None = None) -> None:
        """Reset the inner planner and forget the progress history and the behaviours tried."""
        self.inner.reset(observation)
        self._clear()

    def _clear(self) -> None:
        self._positions = deque(maxlen=window_steps(self.config.trigger, self.dt) + 1)
        self._bad = 0            # consecutive infeasible / solver-failure results
        self._tried = 0          # behaviours started (over all cycles)
        self._active = None      # name of the running behaviour
        self._memo = {}          # its progress (angle turned, start position, steps)
        self.history = []        # (time, behaviour) of every behaviour started

    # ------------------------------------------------------------------------ one step
    def plan(self, observation: Observation) -> PlanResult:
        t0 = time.perf_counter()
        obs = observation
        self._positions.append(np.array(obs.pose[:2]))
        if self._active is None:
            result = self.inner.plan(obs)
            bad = result.status in (PlanStatus.INFEASIBLE, PlanStatus.SOLVER_FAILURE)
            self._bad = self._bad + 1 if bad else 0
            stuck = is_stuck(np.array(self._positions), obs.goal, self.dt, self.config.trigger)
            exhausted = self._tried >= self.config.max_cycles * len(self.config.behaviours)
            if exhausted or not (stuck or self._bad >= self.config.infeasible_steps):
                return result
            self._start_next(obs)
        while self._active is not None:
            out = self._step(obs, t0)
            if out is not None:
                return out
            self._finish()
            if self._tried < self.config.max_cycles * len(self.config.behaviours) \
                    and self._memo.get("skipped"):
                self._start_next(obs)      # a skipped behaviour gives way to the next at once
        return self.inner.plan(obs)

    def _start_next(self, obs: Observation) -> None:
        names = self.config.behaviours
        self._active = names[self._tried % len(names)]
        self._tried += 1
        self._memo = {"steps": 0, "start": np.array(obs.pose[:2]), "theta": float(obs.pose[2]),
                      "turned": 0.0}
        self.history.append((obs.time, self._active))

    def _finish(self) -> None:
        # the inner planner gets a fresh window to show progress before the next behaviour
        self._active = None
        self._positions.clear()
        self._bad = 0

    def _result(self, obs: Observation, command, t0: float, detail: str) -> PlanResult:
        cmd = clip_to_window(command, obs.state[3], obs.state[4], self.robot, self.dt)
        traj = rollout(obs.pose, cmd[None], self.dt, 1)[0]
        return PlanResult(command=cmd, status=PlanStatus.RECOVERY,
                          message=f"recovery: {self._active} ({detail})", trajectory=traj,
                          objective=math.nan, compute_time=time.perf_counter() - t0,
                          info={"recovery": self._active, "recovery_step": self._memo["steps"],
                                "recoveries": self._tried})

    def _backwards_clear(self, obs: Observation, speed: float, distance: float) -> bool:
        if distance <= 0:
            return True
        cmd = [[-speed, 0.0]]
        gap = math.inf
        if obs.n_obstacles:
            gap = float(arc_clearance(obs.pose, cmd, distance / speed, obs.obstacle_centers,
                                      obs.obstacle_radii, self.robot.radius)[0].min())
        if len(self.walls):
            gap = min(gap, float(arc_segment_clearance(obs.pose, cmd, distance / speed,
                                                       self.walls, self.robot.radius)[0].min()))
        return gap >= self.config.backup_margin

    def _step(self, obs: Observation, t0: float) -> PlanResult | None:
        """One step of the active behaviour, or None when it has finished (or is skipped)."""
        c, m = self.config, self._memo
        dt = self.dt
        m["steps"] += 1
        if self._active == "rotate":
            th = float(obs.pose[2])
            m["turned"] += abs(float(wrap_angle(th - m["theta"])))
            m["theta"] = th
            if "direction" not in m:
                to_goal = obs.goal - obs.pose[:2]
                err = float(wrap_angle(math.atan2(to_goal[1], to_goal[0]) - th))
                m["direction"] = 1.0 if err >= 0 else -1.0
            speed = min(c.rotate_speed, self.robot.omega_max)
            # the remaining angle at the speed, plus the time to speed up and down, twice over
            cap = 2 * (c.rotate_angle / speed + 2 * speed / self.robot.angular_accel) / dt + 10
            if m["turned"] >= c.rotate_angle or m["steps"] > cap:
                return None
            remaining = c.rotate_angle - m["turned"]
            # slow down so as not to overshoot: ω² ≤ 2·δ·(remaining angle)
            omega = min(speed, math.sqrt(2 * self.robot.angular_accel * remaining))
            return self._result(obs, (0.0, m["direction"] * omega), t0,
                                f"{m['turned']:.2f} of {c.rotate_angle:.2f} rad")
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
