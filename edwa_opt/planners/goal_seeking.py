"""A proportional goal-seeking controller with no obstacle avoidance (a baseline, and the
simplest planner that exercises the simulator)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from formulations.backend import wrap_angle
from formulations.costs import ObjectiveWeights, trajectory_terms
from formulations.dynamics import rollout
from formulations.geometry import surface_distance
from formulations.window import clip_to_window

from ..config_io import config_view
from ..errors import ConfigurationError
from ..protocol import Observation, PlanResult, PlanStatus, mark_standstill
from ..robot import RobotLimits
from ..validation import require_valid_observation, require_int, require_number

__all__ = ["GoalSeekingConfig", "GoalSeekingPlanner"]


@dataclass(frozen=True, slots=True)
class GoalSeekingConfig:
    """Options of the goal-seeking planner (from a preset: its gains and the shared dt and
    horizon).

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
    objective : ObjectiveWeights
        The controller optimises no objective; its plan's terms are reported with this one
        (the preset's, so that they compare with the other planners' terms by name).
    """

    k_v: float
    k_omega: float
    dt: float
    horizon_steps: int
    objective: ObjectiveWeights

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("k_v", require_number("k_v", self.k_v, 0.0, lo_open=True))
        put("k_omega", require_number("k_omega", self.k_omega, 0.0, lo_open=True))
        put("dt", require_number("dt", self.dt, 0.0, 10.0, lo_open=True))
        put("horizon_steps", require_int("horizon_steps", self.horizon_steps, 1, 10_000))
        if not isinstance(self.objective, ObjectiveWeights):
            raise ConfigurationError(f"objective must be an ObjectiveWeights, got "
                                     f"{self.objective!r}")

    @classmethod
    def from_preset(cls, preset) -> "GoalSeekingConfig":
        """The preset's gains, control period, horizon and (for reporting) objective."""
        return cls(k_v=preset.goal_seeking.k_v, k_omega=preset.goal_seeking.k_omega,
                   dt=preset.timing.dt, horizon_steps=preset.timing.horizon_steps,
                   objective=preset.objective)


class GoalSeekingPlanner:
    """Turn towards the goal and drive at a speed proportional to the distance, slowing down
    while the heading error is large; the command is saturated to V_c ∩ V_d.

    ``objective`` is −|heading error|; ``terms`` are the shared cost terms
    (:func:`formulations.costs.trajectory_terms`) of the predicted trajectory, with l of eq. 6
    the smallest gap of its states to the obstacles as observed; ``n_samples`` and
    ``n_iterations`` are 0 (nothing is searched or iterated)."""

    #: No obstacle avoidance: check_planner skips its boxed-in rule.
    avoids_obstacles = False

    def __init__(self, robot: RobotLimits, config: GoalSeekingConfig, name: str = "goal-seeking",
                 preset: str | None = None):
        self.robot, self.config, self.name, self.preset = robot, config, name, preset
        self._config_view = config_view(self)  # once per planner, shared by every result

    @property
    def dt(self) -> float:
        return self.config.dt

    def reset(self, observation: Observation | None = None) -> None:
        """Stateless: nothing to forget."""

    def plan(self, observation: Observation) -> PlanResult:
        t0 = time.perf_counter()
        require_valid_observation(observation)
        x, y, th, v, w = observation.state
        to_goal = observation.goal - observation.state[:2]
        err = float(wrap_angle(np.arctan2(to_goal[1], to_goal[0]) - th))
        v_des = self.config.k_v * float(np.hypot(*to_goal)) * max(np.cos(err), 0.0)
        cmd = clip_to_window((v_des, self.config.k_omega * err), v, w, self.robot, self.config.dt)
        traj = rollout(observation.pose, cmd[None], self.config.dt, self.config.horizon_steps)[0]
        gaps = surface_distance(traj[1:, :2], observation.obstacle_centers,
                                observation.obstacle_radii, self.robot.radius)
        terms = trajectory_terms(traj, cmd, float(gaps.min(initial=np.inf)), observation.goal,
                                 observation.start, self.robot.v_max, self.config.objective,
                                 v_min=self.robot.v_min)
        result = PlanResult(command=cmd, status=PlanStatus.OK, message="proportional control",
                            trajectory=traj, objective=-abs(err), terms=terms,
                            config=self._config_view)
        return mark_standstill(result, observation).with_compute_time(time.perf_counter() - t0)
