"""DWA and EDWA: the discrete window search of :mod:`formulations.search` as a planner.

One class serves both names: ``dwa`` scores the heading of eq. 7 (eq. 5), ``edwa`` the
distance-weighted heading Dh of eq. 10 (eq. 9); the registry's spec for ``edwa`` only changes
``heading_term`` (see :mod:`edwa_opt.planners`).

The paper preset, and why each value
------------------------------------
Every field of :class:`WindowSearchConfig` defaults to the paper's simulation (Section 4).
Values the paper prints unusably are resolved as :file:`DESIGN.md` ("Paper parameters") says:

==================  ==============  ===========================================================
field               default         reason
==================  ==============  ===========================================================
robot               paper limits    ``RobotLimits.paper()``: v ∈ [0, 1] m/s, |ω| ≤ 2 rad/s
                                    (printed "m/s"), a = 3 m/s², b = 4 rad/s², point robot
                                    (the obstacles' 0.5 m "influence radius" includes it).
alpha/beta/gamma    0.4 / 0.3 / 0.4 Section 4, as printed.
dt                  0.1 s           Section 4 ("unit time").
horizon_steps       30 (3.0 s)      Not in the paper; the classic DWA sample program's
                                    prediction time, which the paper's MATLAB follows.
dv                  0.05 m/s        Printed "5 m/s", impossible for v ≤ 1 m/s: read as 5 cm/s.
domega              π/30 rad/s      Printed "6 rad/s", wider than the window: read as 6 °/s.
n_v / n_omega       None            Use the resolutions; counts may replace them.
safe_distance       1.0 m           L of eq. 6, not printed: twice the obstacle radius, where
                                    the classic program saturates its clearance.
normalisation       "sum"           Eq. 12-14.
heading_term        "heading"       DWA (eq. 5); the ``edwa`` spec sets "dh" (eq. 9).
reading             "paper"         Eq. 10 as printed, Dh = Dist·heading; "error" weights the
                                    heading error instead (see formulations.costs).
progress            0.0             Not in the paper: optional goal-progress reward, off. The
                                    NMPC needs it (progress 1.0, mode "mean"); setting the
                                    same here puts EDWA on the NMPC's footing.
progress_mode       "end"           Where the progress reward is measured: "end", 1 − Dist at
                                    the trajectory end; "mean", 1 − Dist averaged over the
                                    predicted states (costs.running_progress, the NMPC's
                                    definition and option name). Floored at 0 for eq. 12-14.
dynamics            "exact"         The arcs the simulator integrates; "euler" is the classic
                                    program's step.
prediction          "static"        The paper scores a snapshot of the obstacles;
                                    "constant_velocity" moves them at their observed velocity.
omega_rule          "printed"       Eq. 3's ω condition as printed (see
                                    formulations.window.braking_admissible); with the 3 s
                                    horizon V_m removes nothing the collision check keeps.
collision_margin    0.01 m          Not in the paper: a predicted graze closer than 1 cm counts
                                    as contact, above the simulator's conservative 1 mm check.
==================  ==============  ===========================================================
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from formulations.costs import (HEADING_TERMS, NORMALISATIONS, PROGRESS_MODES, READINGS,
                                ObjectiveWeights)
from formulations.dynamics import METHODS, rollout
from formulations.geometry import Workspace
from formulations.search import PREDICTIONS, SearchResult, SearchSettings, window_search
from formulations.window import OMEGA_RULES

from ..protocol import (Observation, PlanResult, PlanStatus, observation_fault,
                        safe_braking_command)
from ..robot import RobotLimits
from ..validation import require_choice, require_int, require_number
from .preset import PAPER_PRESET

__all__ = ["WindowSearchConfig", "WindowSearchPlanner"]


@dataclass(frozen=True, slots=True)
class WindowSearchConfig:
    """Options of the ``dwa`` and ``edwa`` planners; the defaults are the paper preset (see
    the module docstring for the reason behind each value).

    Parameters
    ----------
    alpha, beta, gamma : float
        Weights of the heading (or Dh), clearance and velocity terms, each in [0, 1].
    heading_term : {"heading", "dh"}
        DWA's heading (eq. 5) or EDWA's Dh (eq. 9).
    reading : {"paper", "error"}
        Reading of eq. 10 when ``heading_term="dh"``.
    progress : float
        Weight (≥ 0) of the optional goal-progress reward (the term the NMPC uses; 0 disables
        it). Floored at 0 (:func:`formulations.costs.floored_progress`): samples that end (or,
        with ``"mean"``, stay on average) farther from the goal than the start get none.
    progress_mode : {"end", "mean"}
        ``"end"``: 1 − Dist at the trajectory's end; ``"mean"``: 1 − Dist averaged over the
        predicted states (:func:`formulations.costs.running_progress`), as the NMPC's
        ``progress_mode``.
    safe_distance : float
        L of eq. 6, m (> 0).
    normalisation : {"sum", "none"}
        Eq. 12-14 over the admissible samples, or raw terms.
    dt : float
        Control period, s (> 0); must equal the scenario's.
    horizon_steps : int
        Prediction horizon in periods (≥ 1).
    dv, domega : float
        Grid resolutions, m/s and rad/s (> 0).
    n_v, n_omega : int or None
        Sample counts per axis (≥ 2) replacing the resolutions.
    dynamics : {"exact", "euler"}
    prediction : {"static", "constant_velocity"}
    omega_rule : {"printed", "angle", "off"}
    collision_margin : float
        m (≥ 0).

    Examples
    --------
    >>> WindowSearchConfig(dv=0.0)
    Traceback (most recent call last):
    ...
    edwa_opt.errors.ConfigurationError: dv must be in (0, inf], got 0.0
    """

    alpha: float = PAPER_PRESET.alpha
    beta: float = PAPER_PRESET.beta
    gamma: float = PAPER_PRESET.gamma
    heading_term: str = "heading"
    reading: str = "paper"
    progress: float = 0.0
    progress_mode: str = "end"
    safe_distance: float = PAPER_PRESET.safe_distance
    normalisation: str = "sum"
    dt: float = PAPER_PRESET.dt
    horizon_steps: int = PAPER_PRESET.horizon_steps
    dv: float = 0.05
    domega: float = math.pi / 30
    n_v: int | None = None
    n_omega: int | None = None
    dynamics: str = "exact"
    prediction: str = "static"
    omega_rule: str = "printed"
    collision_margin: float = PAPER_PRESET.margin

    def __post_init__(self) -> None:
        for name in ("alpha", "beta", "gamma"):
            require_number(name, getattr(self, name), lo=0.0, hi=1.0)
        require_choice("heading_term", self.heading_term, HEADING_TERMS)
        require_choice("reading", self.reading, READINGS)
        require_number("progress", self.progress, lo=0.0, hi=math.inf, hi_open=True)
        require_choice("progress_mode", self.progress_mode, PROGRESS_MODES)
        require_number("safe_distance", self.safe_distance, lo=0.0, lo_open=True, hi=math.inf,
                       hi_open=True)
        require_choice("normalisation", self.normalisation, NORMALISATIONS)
        require_number("dt", self.dt, lo=0.0, lo_open=True, hi=10.0)
        require_int("horizon_steps", self.horizon_steps, lo=1, hi=10_000)
        require_number("dv", self.dv, lo=0.0, lo_open=True)
        require_number("domega", self.domega, lo=0.0, lo_open=True)
        for name in ("n_v", "n_omega"):
            if getattr(self, name) is not None:
                require_int(name, getattr(self, name), lo=2, hi=100_000)
        require_choice("dynamics", self.dynamics, METHODS)
        require_choice("prediction", self.prediction, PREDICTIONS)
        require_choice("omega_rule", self.omega_rule, OMEGA_RULES)
        require_number("collision_margin", self.collision_margin, lo=0.0, hi=math.inf,
                       hi_open=True)

    def weights(self) -> ObjectiveWeights:
        """The objective (eq. 5 or 9) these options describe."""
        return ObjectiveWeights(alpha=float(self.alpha), beta=float(self.beta),
                                gamma=float(self.gamma), heading_term=self.heading_term,
                                reading=self.reading, safe_distance=float(self.safe_distance),
                                progress=float(self.progress))

    def settings(self) -> SearchSettings:
        """The sampling, prediction and admissibility settings these options describe."""
        return SearchSettings(dt=float(self.dt), horizon_steps=self.horizon_steps,
                              dv=float(self.dv), domega=float(self.domega), n_v=self.n_v,
                              n_omega=self.n_omega, normalisation=self.normalisation,
                              dynamics=self.dynamics, prediction=self.prediction,
                              omega_rule=self.omega_rule,
                              collision_margin=float(self.collision_margin),
                              progress_mode=self.progress_mode)


class WindowSearchPlanner:
    """DWA / EDWA: each step, the admissible maximiser of G over a grid of V_c ∩ V_d.

    Status ``ok`` when some sample is admissible; ``infeasible`` with the hardest braking
    command inside V_c ∩ V_d when none is; ``solver_failure`` with the same braking command if
    the arithmetic fails (it should not). ``n_evaluated`` is the number of samples evaluated.
    ``info`` holds ``search`` (the whole :class:`~formulations.search.SearchResult`) and, for
    every sample, ``commands``, ``scores`` (NaN when inadmissible), ``admissible``,
    ``collision`` and ``braking`` (the reasons), ``reason_codes`` (0 admissible, 1 collision,
    2 braking, 3 both), ``min_gap``, ``contact_length``; plus ``chosen_index``, ``window`` and
    ``n_admissible``.

    Examples
    --------
    >>> from edwa_opt import make_planner, simulate, get_fixture
    >>> log = simulate(make_planner("dwa"), get_fixture("paper_scene_2"))
    >>> log.outcome, log.n_steps
    ('goal', 200)
    """

    def __init__(self, robot: RobotLimits, config: WindowSearchConfig, name: str = "dwa"):
        self.robot, self.config, self.name = robot, config, name
        self._weights = config.weights()
        self._settings = config.settings()
        self._workspace = Workspace()  # scratch memory reused by every step's search

    @property
    def dt(self) -> float:
        return self.config.dt

    def reset(self, observation: Observation | None = None) -> None:
        """Stateless between steps: nothing to forget."""

    def search(self, observation: Observation) -> SearchResult:
        """The window search of this step, without the PlanResult wrapping."""
        return window_search(observation.pose, observation.velocity, observation.goal,
                             observation.start, observation.obstacle_centers,
                             observation.obstacle_radii, self.robot, self._weights,
                             self._settings, velocities=observation.obstacle_velocities,
                             robot_radius=self.robot.radius, workspace=self._workspace)

    def plan(self, observation: Observation) -> PlanResult:
        t0 = time.perf_counter()
        fault = observation_fault(observation)
        if fault:  # e.g. a NaN centre set past validation: never searched, never "ok"
            return self._brake(observation, PlanStatus.SOLVER_FAILURE,
                               f"invalid observation, not searched: {fault}; braking", t0)
        try:
            res = self.search(observation)
        except ArithmeticError as exc:  # numerical failure: brake, never raise in the loop
            return self._brake(observation, PlanStatus.SOLVER_FAILURE,
                               f"window search failed ({exc!r}): braking", t0)
        if not np.all(np.isfinite(res.command)):
            return self._brake(observation, PlanStatus.SOLVER_FAILURE,
                               "window search gave a non-finite command: braking", t0)
        n = res.n_samples
        admissible = res.admissible
        n_ok = int(np.count_nonzero(admissible))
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
        terms = {key: float(value[index]) for key, value in res.terms.items()}
        info = {
            "search": res, "commands": res.commands, "scores": res.scores,
            "admissible": admissible, "collision": res.collision, "braking": res.braking,
            "reason_codes": res.collision.astype(np.int8) + 2 * res.braking.astype(np.int8),
            "min_gap": res.min_gap, "contact_length": res.contact_length,
            "chosen_index": res.chosen, "window": res.window, "n_admissible": n_ok,
        }
        return PlanResult(command=res.command, status=status, message=message,
                          trajectory=res.trajectory, objective=res.objective, terms=terms,
                          n_evaluated=n, compute_time=time.perf_counter() - t0, info=info)

    def _brake(self, observation: Observation, status: PlanStatus, message: str,
               t0: float) -> PlanResult:
        cmd = safe_braking_command(observation, self.robot, self.config.dt)
        traj = rollout(observation.pose, cmd[None], self.config.dt, self.config.horizon_steps,
                       self.config.dynamics)[0]
        return PlanResult(command=cmd, status=status, message=message, trajectory=traj,
                          compute_time=time.perf_counter() - t0)
