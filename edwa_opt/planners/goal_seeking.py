"""A proportional goal-seeking controller with no obstacle avoidance (a baseline, and the
simplest planner that exercises the simulator)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from formulations.backend import wrap_angle
from formulations.dynamics import rollout
from formulations.window import clip_to_window

from ..protocol import (Observation, PlanResult, PlanStatus, observation_fault,
                        safe_braking_command)
from ..robot import RobotLimits
from ..validation import require_int, require_number

__all__ = ["GoalSeekingConfig", "GoalSeekingPlanner"]


@dataclass(frozen=True, slots=True)
class GoalSeekingConfig:
    """Options of the goal-seeking planner.

    Parameters
    ----------
    k_v : float
        Gain from distance to the goal to linear velocity, 1/s (> 0).
    k_omega : float
        Gain from heading error to angular velocity, 1/s (> 0).
    dt : float
        Control period, s (> 0).
    horizon_steps : int
        Steps of the predicted trajectory reported in the result (≥ 1).
    """

    k_v: float = 1.0
    k_omega: float = 2.0
    dt: float = 0.1
    horizon_steps: int = 30

    def __post_init__(self) -> None:
        require_number("k_v", self.k_v, lo=0.0, lo_open=True)
        require_number("k_omega", self.k_omega, lo=0.0, lo_open=True)
        require_number("dt", self.dt, lo=0.0, lo_open=True)
        require_int("horizon_steps", self.horizon_steps, lo=1)


class GoalSeekingPlanner:
    """Turn towards the goal and drive at a speed proportional to the distance, slowing down
    while the heading error is large; the command is saturated to V_c ∩ V_d."""

    def __init__(self, robot: RobotLimits, config: GoalSeekingConfig, name: str = "goal-seeking"):
        self.robot, self.config, self.name = robot, config, name

    @property
    def dt(self) -> float:
        return self.config.dt

    def reset(self, observation: Observation | None = None) -> None:
        """Stateless: nothing to forget."""

    def plan(self, observation: Observation) -> PlanResult:
        t0 = time.perf_counter()
        fault = observation_fault(observation)
        if fault:  # a NaN would otherwise flow into the command
            cmd = safe_braking_command(observation, self.robot, self.config.dt)
            return PlanResult(command=cmd, status=PlanStatus.SOLVER_FAILURE,
                              message=f"invalid observation: {fault}; braking",
                              compute_time=time.perf_counter() - t0)
        x, y, th, v, w = observation.state
        to_goal = observation.goal - observation.state[:2]
        err = float(wrap_angle(np.arctan2(to_goal[1], to_goal[0]) - th))
        v_des = self.config.k_v * float(np.hypot(*to_goal)) * max(np.cos(err), 0.0)
        cmd = clip_to_window((v_des, self.config.k_omega * err), v, w, self.robot, self.config.dt)
        traj = rollout(observation.pose, cmd[None], self.config.dt, self.config.horizon_steps)[0]
        return PlanResult(command=cmd, status=PlanStatus.OK, message="proportional control",
                          trajectory=traj, objective=-abs(err), terms={"heading_error": abs(err)},
                          n_evaluated=1, compute_time=time.perf_counter() - t0)
