"""Final heading at the goal: rotate in place once the goal position is reached.

:class:`GoalAlignment` wraps any planner. While the observation asks for no final heading
(``Observation.goal_heading is None``) or the robot is farther than ``xy_tolerance`` from the
goal, the inner planner's results pass through unchanged. Within ``xy_tolerance`` it brakes
the linear velocity to 0 and turns towards the goal heading, slowing so as not to overshoot
(ω² ≤ 2·δ_max·|error|, the angular counterpart of eq. 3's braking distance), every command
saturated to V_c ∩ V_d (eq. 1-2); turning in place sweeps no area, so it cannot collide.
The mode is kept until the robot drifts beyond twice ``xy_tolerance`` (then the inner planner
approaches again), or the planner is reset. Like Nav2's goal checker, its tolerances are the
controller's: choose ``xy_tolerance`` below the scenario's ``goal_tolerance`` so that braking's
drift stays inside it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from formulations.dynamics import rollout
from formulations.window import clip_to_window

from .errors import ConfigurationError
from .protocol import Observation, PlanResult, PlanStatus, mark_standstill
from .validation import require_number

__all__ = ["GoalAlignmentConfig", "GoalAlignment"]


@dataclass(frozen=True, slots=True)
class GoalAlignmentConfig:
    """When the wrapper takes over and how it turns.

    Parameters
    ----------
    xy_tolerance : float
        Distance to the goal within which the robot stops and turns, m, in (0, 1e3].
    heading_tolerance : float
        Heading error below which the robot stops turning, rad, in (0, π].
    rotate_speed : float
        Largest turn rate requested, rad/s (> 0; saturated to the robot's ω_max).
    """

    xy_tolerance: float = 0.08
    heading_tolerance: float = 0.02
    rotate_speed: float = 1.0

    def __post_init__(self) -> None:
        require_number("xy_tolerance", self.xy_tolerance, lo=0.0, lo_open=True, hi=1e3)
        require_number("heading_tolerance", self.heading_tolerance, lo=0.0, lo_open=True,
                       hi=math.pi)
        require_number("rotate_speed", self.rotate_speed, lo=0.0, lo_open=True, hi=1e3)


class GoalAlignment:
    """Any planner, turning in place to the goal heading once at the goal position.

    Parameters
    ----------
    inner : Planner
    config : GoalAlignmentConfig, optional
    robot : RobotLimits, optional
        The limits, when the inner planner has no ``robot`` attribute.

    Examples
    --------
    >>> from edwa_opt import make_planner
    >>> GoalAlignment(make_planner("dwa")).name
    'dwa+align'
    """

    def __init__(self, inner, config: GoalAlignmentConfig | None = None, *, robot=None):
        self.inner = inner
        self.config = GoalAlignmentConfig() if config is None else config
        if not isinstance(self.config, GoalAlignmentConfig):
            raise ConfigurationError(f"config must be a GoalAlignmentConfig, got {config!r}")
        self.robot = robot if robot is not None else getattr(inner, "robot", None)
        if self.robot is None:
            raise ConfigurationError("GoalAlignment needs robot limits: the inner planner has "
                                     "no 'robot', pass robot=RobotLimits(...)")
        self.name = f"{getattr(inner, 'name', type(inner).__name__)}+align"
        self._aligning = False

    @property
    def dt(self) -> float:
        return float(getattr(self.inner, "dt", 0.1))

    def reset(self, observation: Observation | None = None) -> None:
        self.inner.reset(observation)
        self._aligning = False

    def plan(self, observation: Observation) -> PlanResult:
        t0 = time.perf_counter()
        obs, c = observation, self.config
        if obs.goal_heading is None:
            return self.inner.plan(obs)
        d = float(np.hypot(*(obs.pose[:2] - obs.goal)))
        self._aligning = d <= (2 * c.xy_tolerance if self._aligning else c.xy_tolerance)
        if not self._aligning:
            return self.inner.plan(obs)
        err = math.remainder(obs.goal_heading - float(obs.pose[2]), 2 * math.pi)
        if abs(err) <= c.heading_tolerance:
            omega = 0.0
        else:  # as fast as allowed, but able to stop at the heading: ω² ≤ 2·δ·|error|
            speed = min(c.rotate_speed, self.robot.omega_max,
                        math.sqrt(2 * self.robot.angular_accel * abs(err)))
            omega = math.copysign(speed, err)
        cmd = clip_to_window((0.0, omega), obs.state[3], obs.state[4], self.robot, self.dt)
        traj = rollout(obs.pose, cmd[None], self.dt, 1)[0]
        result = PlanResult(command=cmd, status=PlanStatus.OK,
                            message=f"at the goal: turning to its heading ({err:+.3f} rad left)",
                            trajectory=traj, objective=math.nan,
                            info={"goal_alignment": True, "heading_error": err})
        return mark_standstill(result, obs).with_compute_time(time.perf_counter() - t0)
