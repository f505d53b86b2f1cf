"""An artificial potential field planner (Khatib, 1986) packaged as an edwa-opt plugin.

The robot turns towards the sum of an attraction to the goal and a repulsion from every
obstacle closer than ``influence``, and drives at a speed that falls with the heading error;
the command is saturated to the dynamic window V_c ∩ V_d (eq. 1-2 of the paper) by the
library's own :func:`formulations.window.clip_to_window`. It has no look-ahead, so unlike DWA
it can collide or stall in a local minimum: a baseline, and an example of the plugin
interface, not a recommendation.

The package declares, in its ``pyproject.toml``::

    [project.entry-points."edwa_opt.planners"]
    potential-field = "edwa_potential_field:SPEC"
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from edwa_opt import ConfigurationError, PlannerSpec, PlanResult, PlanStatus, RobotLimits
from edwa_opt.config_io import config_view
from edwa_opt.validation import require_valid_observation, require_int, require_number
from formulations.backend import wrap_angle
from formulations.costs import ObjectiveWeights, trajectory_terms
from formulations.dynamics import rollout
from formulations.geometry import surface_distance
from formulations.window import clip_to_window

__all__ = ["PotentialFieldConfig", "PotentialFieldPlanner", "SPEC"]


@dataclass(frozen=True, slots=True)
class PotentialFieldConfig:
    """Options of the ``potential-field`` planner.

    Parameters
    ----------
    repulsion : float
        Weight of the obstacles' push relative to the goal's unit pull (≥ 0; 0 ignores them).
    influence : float
        Obstacles whose surface is farther than this do not push, m (> 0).
    swirl : float
        Weight of the push's tangential part, relative to its radial part (≥ 0): a vortex
        field that leads the robot around an obstacle, on the goal's side, instead of into the
        local minimum in front of it.
    k_omega : float
        Gain from heading error to turn rate, 1/s (> 0).
    slow_radius : float
        Within this distance of the goal the speed falls linearly to 0, m (> 0).
    dt : float
        Control period, s (> 0): the preset's.
    horizon_steps : int
        Steps of the constant-command trajectory reported in each result (≥ 1): the preset's.
    objective : ObjectiveWeights
        Only used to report the shared cost terms of that trajectory (the preset's).
    """

    repulsion: float
    influence: float
    swirl: float
    k_omega: float
    slow_radius: float
    dt: float
    horizon_steps: int
    objective: ObjectiveWeights

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("repulsion", require_number("repulsion", self.repulsion, 0.0))
        put("influence", require_number("influence", self.influence, 0.0, lo_open=True))
        put("swirl", require_number("swirl", self.swirl, 0.0))
        put("k_omega", require_number("k_omega", self.k_omega, 0.0, lo_open=True))
        put("slow_radius", require_number("slow_radius", self.slow_radius, 0.0, lo_open=True))
        put("dt", require_number("dt", self.dt, 0.0, 10.0, lo_open=True))
        put("horizon_steps", require_int("horizon_steps", self.horizon_steps, 1, 10_000))
        if not isinstance(self.objective, ObjectiveWeights):
            raise ConfigurationError(f"objective must be an ObjectiveWeights, got "
                                     f"{self.objective!r}")

    @classmethod
    def from_preset(cls, preset) -> "PotentialFieldConfig":
        """The preset's timing and objective; the field's own gains."""
        return cls(repulsion=0.5, influence=1.0, swirl=1.0, k_omega=2.0, slow_radius=1.0,
                   dt=preset.timing.dt, horizon_steps=preset.timing.horizon_steps,
                   objective=preset.objective)


class PotentialFieldPlanner:
    """Follow the negative gradient of an attractive plus repulsive potential.

    The push of an obstacle at surface distance d < ``influence`` has the magnitude
    ``repulsion · (1/d − 1/influence) / d²``, along the direction away from its centre plus
    ``swirl`` times the tangent on the goal's side (summed over obstacles with numpy, no loop).
    """

    def __init__(self, robot: RobotLimits, config: PotentialFieldConfig,
                 name: str = "potential-field", preset: str | None = None):
        self.robot, self.config, self.name, self.preset = robot, config, name, preset
        self._config_view = config_view(self)

    @property
    def dt(self) -> float:
        return self.config.dt

    def reset(self, observation=None) -> None:
        """Stateless: nothing to forget."""

    def plan(self, observation) -> PlanResult:
        t0 = time.perf_counter()
        require_valid_observation(observation)
        c = self.config
        x, y, th, v, w = observation.state
        p = observation.state[:2]
        to_goal = observation.goal - p
        dist_goal = float(np.hypot(*to_goal))
        force = to_goal / max(dist_goal, 1e-9)
        centers, radii = observation.obstacle_centers, observation.obstacle_radii
        if len(radii):
            away = p - centers
            norm = np.maximum(np.hypot(away[:, 0], away[:, 1]), 1e-9)
            d = np.maximum(surface_distance(p, centers, radii, self.robot.radius), 1e-3)
            push = np.where(d < c.influence, c.repulsion * (1 / d - 1 / c.influence) / d**2, 0.0)
            radial = away / norm[:, None]
            tangent = radial @ np.array([[0.0, 1.0], [-1.0, 0.0]])  # radial turned by +90°
            tangent *= np.where(tangent @ to_goal < 0.0, -1.0, 1.0)[:, None]
            force = force + push @ (radial + c.swirl * tangent)
        err = float(wrap_angle(np.arctan2(force[1], force[0]) - th))
        v_des = self.robot.v_max * max(np.cos(err), 0.0) * min(1.0, dist_goal / c.slow_radius)
        cmd = clip_to_window((v_des, c.k_omega * err), v, w, self.robot, c.dt)
        traj = rollout(observation.pose, cmd[None], c.dt, c.horizon_steps)[0]
        gaps = surface_distance(traj[1:, :2], centers, radii, self.robot.radius)
        terms = trajectory_terms(traj, cmd, float(gaps.min(initial=np.inf)), observation.goal,
                                 observation.start, self.robot.v_max, c.objective,
                                 v_min=self.robot.v_min)
        return PlanResult(command=cmd, status=PlanStatus.OK, message="potential field",
                          trajectory=traj, objective=-abs(err), terms=terms,
                          compute_time=time.perf_counter() - t0, config=self._config_view)


SPEC = PlannerSpec(
    name="potential-field",
    entry_point=PotentialFieldPlanner,
    config=PotentialFieldConfig,
    description="artificial potential field (plugin example: examples/plugin_planner)",
)
"""The entry point's object: how edwa-opt builds the planner."""
