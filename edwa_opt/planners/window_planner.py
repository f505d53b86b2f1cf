"""DWA and EDWA: the discrete window search of :mod:`formulations.search` as a planner.

One class serves both names: ``dwa`` scores the heading of eq. 7 (eq. 5), ``edwa`` the
distance-weighted heading Dh of eq. 10 (eq. 9); the registry's spec for ``edwa`` only changes
``heading_term`` (see :mod:`edwa_opt.planners`).

Defaults
--------
Every value comes from a preset (:mod:`edwa_opt.presets`, ``"printed-values"`` unless another is
named), where each has its reason; :class:`WindowSearchConfig` is composed of the two
formulations dataclasses the search takes, :class:`~formulations.costs.ObjectiveWeights` and
:class:`~formulations.search.SearchSettings`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from formulations.costs import TERM_KEYS, ObjectiveWeights, floored_progress, trajectory_terms
from formulations.dynamics import rollout
from formulations.geometry import Workspace
from formulations.search import (SearchResult, SearchSettings, check_rules, current_gap,
                                  window_search)

from ..config_io import config_view
from ..errors import ConfigurationError
from ..protocol import (Observation, PlanResult, PlanStatus, mark_standstill,
                        safe_braking_command)
from ..robot import RobotLimits
from ..validation import require_valid_observation

__all__ = ["WindowSearchConfig", "WindowSearchPlanner"]


@dataclass(frozen=True, slots=True)
class WindowSearchConfig:
    """Options of the ``dwa`` and ``edwa`` planners: the objective and the search settings.

    Parameters
    ----------
    objective : ObjectiveWeights
        α, β, γ, heading term (DWA's eq. 5 or EDWA's eq. 9), reading of eq. 10, L, progress.
    search : SearchSettings
        dt (must equal the scenario's), horizon_steps, grid, integrator, obstacle prediction,
        eq. 3's ω rule, collision margin, progress mode.

    Flat options (``make_planner("dwa", horizon_steps=20)``) are the fields of both sections.

    Examples
    --------
    >>> from edwa_opt import make_config
    >>> make_config("dwa", dv=0.0)
    Traceback (most recent call last):
    ...
    formulations.checks.ConfigurationError: dv must be in (0, inf), got 0.0
    """

    objective: ObjectiveWeights
    search: SearchSettings

    def __post_init__(self) -> None:
        for name, cls in (("objective", ObjectiveWeights), ("search", SearchSettings)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigurationError(f"{name} must be a {cls.__name__}, got "
                                         f"{getattr(self, name)!r}")
        check_rules(self.objective, self.search)

    @classmethod
    def from_preset(cls, preset) -> "WindowSearchConfig":
        """The preset's objective and search settings."""
        return cls(objective=preset.objective, search=preset.search_settings())

    @property
    def dt(self) -> float:
        return self.search.dt


def _warm_compiled_search() -> None:
    """Compile or load the numba kernels the default ``backend="auto"`` search uses (once)."""
    from formulations import search_kernel  # imports numba: only when a planner is built
    search_kernel.warmup()


class WindowSearchPlanner:
    """DWA / EDWA: each step, the admissible maximiser of G over a grid of V_c ∩ V_d.

    Status ``ok`` when some sample is admissible (``standstill`` when that sample keeps the
    robot at rest short of the goal, :func:`edwa_opt.protocol.is_standstill`); ``infeasible`` with the hardest braking
    command inside V_c ∩ V_d when none is; ``solver_failure`` with the same braking command if
    the arithmetic fails (it should not). ``n_samples`` is the number of samples scored
    (``n_iterations`` is 0: there is no iterative solver). ``terms`` are the raw terms
    (:data:`formulations.costs.TERM_KEYS`) of the chosen sample, or of the braking grid point
    when none is admissible (of the braking trajectory, checked at its states, on a solver
    failure). ``info["search"]`` is the whole
    :class:`~formulations.search.SearchResult`, which holds every sample's ``commands``,
    ``scores`` (NaN when inadmissible), ``admissible``, ``collision``, ``braking``,
    ``reason_codes`` (0 admissible, 1 collision, 2 braking, 3 both), ``min_gap``,
    ``contact_length``, and ``chosen``, ``window``, ``n_admissible``; nothing is copied beside it.

    The observation's walls (``observation.walls``) count like obstacles in every sample's
    clearance and contact (:mod:`formulations.search`); a scene without walls costs nothing
    extra.

    Examples
    --------
    >>> from edwa_opt import make_planner, simulate, get_fixture
    >>> log = simulate(make_planner("dwa"), get_fixture("paper_scene_2"))
    >>> log.outcome, log.n_steps
    ('goal', 200)
    """

    def __init__(self, robot: RobotLimits, config: WindowSearchConfig, name: str = "dwa",
                 preset: str | None = None):
        self.robot, self.config, self.name, self.preset = robot, config, name, preset
        self._weights = config.objective
        self._settings = config.search
        self._config_view = config_view(self)  # once per planner, shared by every result
        self._workspace = Workspace()  # scratch memory reused by every step's search
        _warm_compiled_search()        # the compiled backend's load is paid here, not in a step

    @property
    def dt(self) -> float:
        return self.config.search.dt

    def reset(self, observation: Observation | None = None) -> None:
        """Stateless between steps: nothing to forget."""

    def search(self, observation: Observation) -> SearchResult:
        """The window search of this step, without the PlanResult wrapping."""
        return window_search(observation.pose, observation.velocity, observation.goal,
                             observation.start, observation.obstacle_centers,
                             observation.obstacle_radii, self.robot, self._weights,
                             self._settings, velocities=observation.obstacle_velocities,
                             robot_radius=self.robot.radius, workspace=self._workspace,
                             walls=observation.walls)

    def plan(self, observation: Observation) -> PlanResult:
        t0 = time.perf_counter()
        require_valid_observation(observation)
        try:
            res = self.search(observation)
        except ArithmeticError as exc:  # numerical failure: brake, never raise in the loop
            return self._brake(observation, PlanStatus.SOLVER_FAILURE,
                               f"window search failed ({exc!r}): braking", t0)
        if not (math.isfinite(res.command[0]) and math.isfinite(res.command[1])):
            return self._brake(observation, PlanStatus.SOLVER_FAILURE,
                               "window search gave a non-finite command: braking", t0)
        n = res.n_samples
        n_ok = res.n_admissible
        if res.feasible:
            status, index = PlanStatus.OK, res.chosen
            message = f"best of {n_ok} admissible samples out of {n}"
        else:
            status = PlanStatus.INFEASIBLE
            # The braking command is a grid point: report its terms.
            index = int(np.argmin(np.abs(res.commands - res.command).sum(axis=1)))
            n_col = int(np.count_nonzero(res.collision))
            n_brk = int(np.count_nonzero(res.braking))
            n_nan = int(np.count_nonzero(~np.isfinite(res.scores) & ~res.collision
                                         & ~res.braking))
            why = f"{n_col} collide, {n_brk} cannot brake"
            if n_nan:  # otherwise "(0 collide, 0 cannot brake)" would explain nothing
                why += f", {n_nan} have a non-finite score"
            message = f"no admissible sample out of {n} ({why}): braking"
        terms = {key: float(res.terms[key][index]) for key in TERM_KEYS}
        result = PlanResult(command=res.command, status=status, message=message,
                            trajectory=res.trajectory, objective=res.objective, terms=terms,
                            n_samples=n, n_iterations=0, info={"search": res},
                            config=self._config_view)
        # the best sample may keep the robot at rest short of the goal: status standstill
        return mark_standstill(result, observation).with_compute_time(time.perf_counter() - t0)

    def _brake(self, observation: Observation, status: PlanStatus, message: str,
               t0: float) -> PlanResult:
        s = self._settings
        cmd = safe_braking_command(observation, self.robot, s.dt)
        traj = rollout(observation.pose, cmd[None], s.dt, s.horizon_steps, s.integrator)[0]
        try:  # the braking plan's terms, as the search would score them (progress floored)
            gap = current_gap(traj[1:], observation.obstacle_centers,
                              observation.obstacle_radii, self.robot.radius, observation.walls)
            terms = trajectory_terms(traj, cmd, gap,
                                     observation.goal, observation.start, self.robot.v_max,
                                     self._weights, v_min=self.robot.v_min,
                                     progress_mode=s.progress_mode)
            terms["progress"] = float(floored_progress(terms["progress"]))
        except ArithmeticError:
            terms = {}
        return PlanResult(command=cmd, status=status, message=message, trajectory=traj,
                          terms=terms, compute_time=time.perf_counter() - t0,
                          config=self._config_view)
