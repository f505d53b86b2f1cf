"""The NMPC planners: EDWA's objective optimised over continuous command sequences (CasADi).

``nmpc`` optimises the distance-weighted heading objective of eq. 9 (the comparison partner of
``edwa``), ``nmpc-dwa`` the plain heading of eq. 5, and ``nmpc-seeded`` starts each step from
the best sample of the EDWA grid. All share the window search's ``paper`` preset: the robot's
limits, dt = 0.1 s, a 3.0 s horizon (N = 30), α = 0.4, β = 0.3, γ = 0.4, L = 1.0 m.

CasADi is imported when a planner is built, never when this module (or ``edwa_opt``) is
imported: the configuration dataclass is pure Python.

Defaults that are not the window search's, and why (measured in closed loop with Fatrop on
``classic``, ``paper_scene_1``, ``paper_scene_2`` and ``random_scene(seed, 15, 5)`` for seeds
1-8; ``python -m comparisons.bench_nmpc`` reproduces the timing part):

``progress = 1.0``, ``progress_mode = "mean"``
    The paper's terms were designed for one constant arc. Over N free commands, "heading at the
    end" is met by any plan that turns towards the goal in its last steps, wherever it ends,
    and the velocity reward does not care about direction: with no progress term the robot
    drove away from the goal at full speed (paper_scene_1: 14 m from it after 600 steps).
    With the shared progress reward 1 − Dist measured at the plan's end only
    (``progress_mode="end"``, what the window search offers) the plan keeps postponing the
    approach and the robot orbits about 1.9 m from the goal (timeouts on all five scenes
    tried, both readings). Averaging Dist over the predicted states
    (:func:`formulations.costs.running_progress`) fixes it: with weight 1 every scene was
    reached. The window search can take the same term for equal footing.
``reading = "paper"``
    Dh = Dist·heading as printed, the reading the ``edwa`` planner uses by default. As a
    reward that grows with the end's distance from the goal, a continuous optimiser does
    exploit it: with progress 0.5 the robot never reached the goal (0 of 5 scenes, timeouts)
    where the ``error`` reading reached 4 of 5. With progress 1 the exploitation is outweighed:
    11 of 11 scenes reached in 163-241 steps, every step converged, clearance ≥ 0.93 m; the
    ``error`` reading also reached 11 of 11 but fell into limit cycles around obstacle pockets
    on three random seeds (660, 1168 and 1273 steps, the others 162-262). With progress 2 both
    readings reach every scene, passing closer to obstacles (down to 0.08 m).
``solver = "fatrop"``
    Converged as reliably as IPOPT on the same scenes, 3-5 times faster per step here.
``terminal_braking = True``
    The NMPC's counterpart of V_m (eq. 3): without it a plan may end at full speed next to an
    obstacle, and the next step has no clear continuation.
``slack_weight = 1000``, ``margin = 0.01`` m
    The margin is the window search's ``collision_margin``. An L1 penalty is exact only above
    the constraint's multiplier: with weight 10 a plan cut 0.3 m into an obstacle.
``max_obstacles = 10``
    Exact culling (see ``max_obstacles`` in :class:`NmpcConfig`) leaves 7-10 obstacles that
    matter on the benchmark scenes (median; at most 17); every solver row is per slot and
    stage, so 10 slots instead of 20 cut Fatrop's time per step by about a third, with the
    same closed-loop outcomes on classic, paper_scene_1/2 and random seeds 1-3.
``kink_smoothing = 0.05``
    |θ| and the distance to the goal have kinks where optima sit; with 0.01 the p95 of the
    iterations per step on paper_scene_1 was 60, with 0.05 it was 35, and 0.05 rad moves
    the heading term by at most 0.016.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from formulations.costs import HEADING_TERMS, READINGS, ObjectiveWeights
from formulations.window import braking_command, clip_to_window, dynamic_window

from ..errors import ConfigurationError
from ..protocol import (Observation, PlanResult, PlanStatus, observation_fault,
                        safe_braking_command)
from ..robot import RobotLimits
from ..validation import require_choice, require_int, require_number
from .preset import PAPER_PRESET

__all__ = ["NmpcConfig", "NmpcPlanner", "SOLVER_NAMES", "SEEDINGS", "PREDICTION_NAMES"]

SOLVER_NAMES = ("ipopt", "fatrop", "sqpmethod")
SEEDINGS = ("none", "grid")
PREDICTION_NAMES = ("static", "constant_velocity")
_RATE_TOL = 1e-6  # rad/s, m/s: what the fallback plan's first command may exceed V_d by
_SLACK_TOL = 1e-4  # m: a slack above this means the plan violates the margin


@dataclass(frozen=True, slots=True)
class NmpcConfig:
    """Options of the NMPC planners; the defaults are the ``paper`` preset.

    Parameters
    ----------
    dt : float
        Control period, s (> 0); the window search's 0.1 s.
    horizon : float
        Prediction horizon T, s; N = T/dt must be an integer (3.0 s → N = 30).
    alpha, beta, gamma : float
        Weights of the aim (heading or Dh), clearance and velocity terms (eq. 5/9), in [0, 1].
    heading_term : {"dh", "heading"}
        ``"dh"``: EDWA's distance-weighted heading (eq. 9-10); ``"heading"``: DWA's (eq. 5).
    reading : {"paper", "error"}
        Reading of eq. 10: ``"paper"`` (the default, as ``edwa``) is Dh = Dist·heading as
        printed, a reward that grows with the end's distance from the goal, which a
        continuous optimiser exploits unless the progress term outweighs it (see the module
        docstring); ``"error"`` is Dh = 1 − Dist·(1 − heading).
    safe_distance : float
        L of eq. 6, m (> 0).
    progress : float
        Weight of the goal-progress reward (≥ 0; 0 disables it), the same
        ``ObjectiveWeights.progress`` EDWA takes.
    progress_mode : {"mean", "end"}
        ``"mean"``: 1 − Dist averaged over the predicted states
        (:func:`formulations.costs.running_progress`); ``"end"``: 1 − Dist at the plan's end,
        as the window search scores it.
    solver : {"ipopt", "fatrop", "sqpmethod"}
    solver_options : Mapping
        Merged into the solver plugin's options (see :mod:`formulations.nmpc_solvers`).
    blocks : int or None
        Move blocking: K blocks of constant command (1 ≤ K ≤ N); None = N (no blocking).
        K = 1 searches the same space as the window search.
    slack_weight : float
        Weight of the exact L1 penalty on obstacle-constraint violation (≥ 0; 0 = hard
        constraints).
    margin : float
        Surface distance required at every predicted state, m (≥ 0).
    prediction : {"static", "constant_velocity"}
        Obstacle prediction over the horizon, as in the window search.
    smoothness : float
        Weight of the mean squared normalised command rate (≥ 0); small, a regulariser.
    sharpness : float
        Sharpness of the smooth clearance that tends to eq. 6 (> 0).
    kink_smoothing : float
        ε of the heading-error and goal-distance kinks (≥ 0), see
        :class:`formulations.nmpc.NmpcSpec`.
    terminal_braking : bool
        The last predicted state keeps ``margin + v²/(2a)`` from every obstacle, so that the
        robot can still stop (the NMPC's V_m, eq. 3); see :class:`formulations.nmpc.NmpcSpec`.
    terminal_weight : float
        Weight of the LQR terminal cost on the tracking error (≥ 0; 0 disables it).
    seeding : {"none", "grid"}
        ``"grid"``: the first solve of each step starts from the best sample of an EDWA
        window search with the same objective weights (the hybrid planner).
    warm_start : bool
        Start from the previous solution shifted by one step (primal and, for IPOPT and SQP,
        dual); otherwise every step starts cold.
    retry : bool
        After a failed solve, try once more from a cold guess before falling back.
    max_obstacles : int
        Obstacle slots in the program (≥ 0). Obstacles that no predicted state can come
        within :attr:`~formulations.nmpc.NmpcSpec.influence_distance` of (2·L here, beyond
        the horizon's reach v_max·T plus the obstacle's predicted motion) cannot change the
        program and are left out exactly; the others fill the slots by that worst-case gap,
        nearest first. If more obstacles matter than there are slots, the farthest are
        dropped (``info["culling_exact"]`` False, ``info["dropped_obstacles"]`` how many;
        ``info["relevant_obstacles"]`` counts those that matter). Default 10: on
        paper_scene_1 and random 15+5 scenes a median of 7-10 obstacles mattered, and 10
        slots instead of 20 cut the solve time by about a third.
    method : {"exact", "euler"}
        Discretisation of the shared unicycle step.
    jit : bool
        Compile the NLP's functions to C, cached on disk (``cache_dir``).
    cache_dir : str or None
        Compiled-code cache directory (``$EDWA_OPT_CACHE`` or ``~/.cache/edwa-opt`` if None).
    """

    dt: float = PAPER_PRESET.dt
    horizon: float = PAPER_PRESET.horizon
    alpha: float = PAPER_PRESET.alpha
    beta: float = PAPER_PRESET.beta
    gamma: float = PAPER_PRESET.gamma
    heading_term: str = "dh"
    reading: str = "paper"
    safe_distance: float = PAPER_PRESET.safe_distance
    progress: float = 1.0
    solver: str = "fatrop"
    solver_options: Mapping[str, Any] = field(default_factory=dict)
    blocks: int | None = None
    slack_weight: float = 1000.0
    margin: float = PAPER_PRESET.margin
    prediction: str = "static"
    smoothness: float = 1e-3
    sharpness: float = 20.0
    kink_smoothing: float = 0.05
    progress_mode: str = "mean"
    terminal_braking: bool = True
    terminal_weight: float = 0.0
    seeding: str = "none"
    warm_start: bool = True
    retry: bool = True
    max_obstacles: int = 10
    method: str = "exact"
    jit: bool = False
    cache_dir: str | None = None

    def __post_init__(self) -> None:
        require_number("dt", self.dt, lo=0.0, lo_open=True)
        require_number("horizon", self.horizon, lo=self.dt)
        n = self.horizon / self.dt
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            raise ConfigurationError(
                f"horizon must be an integer multiple of dt = {self.dt} s, got {self.horizon!r}")
        for name in ("alpha", "beta", "gamma"):
            require_number(name, getattr(self, name), lo=0.0, hi=1.0)
        require_choice("heading_term", self.heading_term, HEADING_TERMS)
        require_choice("reading", self.reading, READINGS)
        require_number("safe_distance", self.safe_distance, lo=0.0, lo_open=True)
        require_number("progress", self.progress, lo=0.0)
        require_choice("solver", self.solver, SOLVER_NAMES)
        if not isinstance(self.solver_options, Mapping):
            raise ConfigurationError(
                f"solver_options must be a mapping, got {type(self.solver_options).__name__}")
        object.__setattr__(self, "solver_options", dict(self.solver_options))
        if self.blocks is not None:
            require_int("blocks", self.blocks, lo=1, hi=self.n_steps)
        for name in ("slack_weight", "margin", "smoothness", "kink_smoothing", "terminal_weight"):
            require_number(name, getattr(self, name), lo=0.0)
        require_number("sharpness", self.sharpness, lo=0.0, lo_open=True)
        require_choice("prediction", self.prediction, PREDICTION_NAMES)
        require_choice("progress_mode", self.progress_mode, ("end", "mean"))
        require_choice("seeding", self.seeding, SEEDINGS)
        require_choice("method", self.method, ("exact", "euler"))
        require_int("max_obstacles", self.max_obstacles, lo=0)
        for name in ("warm_start", "retry", "jit", "terminal_braking"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigurationError(f"{name} must be True or False, got "
                                         f"{getattr(self, name)!r}")
        if self.cache_dir is not None and not isinstance(self.cache_dir, str):
            raise ConfigurationError(f"cache_dir must be a path string or None, got "
                                     f"{self.cache_dir!r}")

    @property
    def n_steps(self) -> int:
        """N = T/dt."""
        return int(round(self.horizon / self.dt))

    def objective_weights(self) -> ObjectiveWeights:
        """The objective as the shared :class:`ObjectiveWeights` (what EDWA takes too)."""
        return ObjectiveWeights(alpha=self.alpha, beta=self.beta, gamma=self.gamma,
                                heading_term=self.heading_term, reading=self.reading,
                                safe_distance=self.safe_distance, progress=self.progress)


class NmpcPlanner:
    """Multiple-shooting NMPC over the shared dynamics, limits, obstacles and cost terms.

    The NLP (:mod:`formulations.nmpc`) and its solver are built once here; every ``plan``
    sets the parameters (state, goal, start, obstacles), warm starts from the previous
    solution shifted by one step, solves, and returns u_0. A failed solve never raises: the
    previous plan, shifted, is reused while it stays collision-free (status ``fallback``),
    else the hardest braking command inside V_d is returned (status ``solver_failure``); the
    solver's status and message, and the non-converged iterate, are in the result. A converged
    plan whose slack is active (it keeps less than the margin) is used only when nothing
    better is known: the previous plan if it is still clear by the margin (``fallback``), or
    braking if braking keeps more clearance than the plan (``infeasible``).

    Attributes
    ----------
    program : formulations.nmpc.NmpcProgram
    solver : formulations.nmpc_solvers.NmpcSolver
    construction_time : float
        Seconds to build the program and the solver (compile time included, if any).

    Examples
    --------
    >>> from edwa_opt import get_fixture, make_planner, simulate
    >>> log = simulate(make_planner("nmpc"), get_fixture("classic"))
    >>> log.outcome, bool(log.clearance.min() > 0)
    ('goal', True)
    """

    def __init__(self, robot: RobotLimits, config: NmpcConfig, name: str = "nmpc"):
        from formulations.nmpc import NmpcSpec, build_program
        from formulations.nmpc_solvers import NmpcSolver

        t0 = time.perf_counter()
        self.robot, self.config, self.name = robot, config, name
        self.spec = NmpcSpec.from_limits(
            robot, n_steps=config.n_steps, dt=config.dt, weights=config.objective_weights(),
            n_obstacles=config.max_obstacles, prediction=config.prediction,
            margin=config.margin, blocks=config.blocks, slack_weight=config.slack_weight,
            smoothness=config.smoothness, sharpness=config.sharpness,
            kink_smoothing=config.kink_smoothing, progress_mode=config.progress_mode,
            terminal_braking=config.terminal_braking, terminal_weight=config.terminal_weight,
            method=config.method)
        self.program = build_program(self.spec)
        try:
            self.solver = NmpcSolver(self.program, config.solver, config.solver_options,
                                     jit=config.jit, cache_dir=config.cache_dir)
        except RuntimeError as exc:  # CasADi rejects an option: a configuration error
            lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
            # CasADi ends with "Use print_options() ..."; the line naming the option is earlier
            named = [ln for ln in lines if "option" in ln.lower() and "print_options" not in ln]
            raise ConfigurationError(f"solver {config.solver!r} rejected its options: "
                                     f"{(named or lines)[-1]}") from exc
        self._probe_options()
        self._seeder = self._make_seeder() if config.seeding == "grid" else None
        self.construction_time = time.perf_counter() - t0
        self.reset()

    @property
    def dt(self) -> float:
        return self.config.dt

    def _probe_options(self) -> None:
        """Solve once, warm and cold, on a trivial problem (robot at rest at the origin, goal
        1 m ahead, no obstacles): CasADi hands the plugin options to Fatrop (and some to
        IPOPT) only at the first solve, so a misspelt or ill-typed ``solver_options`` entry
        is found here, at construction, instead of as a ``solver_failure`` in every step.
        Only an exception from the solver counts; a probe that merely does not converge is
        not a configuration error. Costs one or two solves (a few ms) when options are
        given; skipped for the defaults, which are known to be accepted."""
        if not self.config.solver_options:
            return
        from formulations.nmpc import obstacle_slots

        zero = np.zeros((0, 2))
        centers, velocities, radii, _ = obstacle_slots(
            np.zeros(3), zero, zero, np.zeros(0), self.spec.n_obstacles,
            self.spec.robot_radius)
        p = self.program.parameters(np.zeros(5), np.array([1.0, 0.0]), np.zeros(2), centers,
                                    velocities, radii)
        w0 = self.program.guess_from_commands(np.zeros(2), p)
        for cold in (False, True):
            sol = self.solver.solve(p, w0, cold=cold)
            if sol.status == "exception" and "at the initial guess" not in sol.message:
                raise ConfigurationError(
                    f"solver {self.config.solver!r} rejected solver_options "
                    f"{self.config.solver_options!r} at a probe solve: {sol.message}")

    def _make_seeder(self):
        """An EDWA window search with the same limits, period, horizon, weights and
        prediction, whose best sample seeds each step."""
        from ..registry import make_planner

        c = self.config
        return make_planner("edwa", robot=self.robot, **_seeder_options(c))

    def reset(self, observation: Observation | None = None) -> None:
        """Forget the warm start and the fallback plan."""
        self._warm = None        # (w, lam_x, lam_g) to shift into the next step's guess
        self._plan = None        # commands (N, 2) of the last accepted plan, from its step
        self._plan_age = 0       # steps since that plan was made

    # ---------------------------------------------------------------- one step
    def plan(self, observation: Observation) -> PlanResult:
        t0 = time.perf_counter()
        from formulations.nmpc import obstacle_reach_gaps, obstacle_slots

        obs = observation
        fault = observation_fault(obs)
        if fault:  # never hand a NaN or a 1e155 to a solver (Fatrop never returned on them)
            self.reset()
            command = safe_braking_command(obs, self.robot, self.dt)
            return PlanResult(command=command, status=PlanStatus.SOLVER_FAILURE,
                              message=f"invalid observation, not solved: {fault}; braking",
                              compute_time=time.perf_counter() - t0,
                              info={"solver": self.config.solver, "invalid_input": fault})
        # Exact culling: an obstacle that no predicted state can come within the influence
        # distance of cannot change the program; the slots go to the others, nearest first.
        reach = obstacle_reach_gaps(obs.pose, obs.obstacle_centers, obs.obstacle_velocities,
                                    obs.obstacle_radii, self.spec)
        cutoff = self.spec.influence_distance
        centers, velocities, radii, dropped = obstacle_slots(
            obs.pose, obs.obstacle_centers, obs.obstacle_velocities, obs.obstacle_radii,
            self.spec.n_obstacles, self.spec.robot_radius, key=reach, cutoff=cutoff)
        relevant = int(np.count_nonzero(reach < cutoff))
        p = self.program.parameters(obs.state, obs.goal, obs.start, centers, velocities, radii)

        attempts = []
        for label, make_guess in self._guesses(obs, p):
            w0, lam_x0, lam_g0 = make_guess()
            sol = self.solver.solve(p, w0, lam_x0, lam_g0, cold=label != "shifted")
            attempts.append((label, sol))
            if sol.converged:
                break
        label, sol = attempts[-1]
        iterations = sum(a.iterations for _, a in attempts)
        info = {"solver": self.config.solver, "guess": label, "return_status": sol.status,
                "iterations": sol.iterations, "attempts": [(lab, a.status, a.iterations)
                                                           for lab, a in attempts],
                "solve_time": sum(a.solve_time for _, a in attempts),
                "clearance": sol.clearance, "slack": sol.slack,
                "max_violation": sol.max_violation, "dropped_obstacles": dropped,
                "relevant_obstacles": relevant, "culling_exact": dropped == 0}
        if sol.converged and sol.slack > _SLACK_TOL:
            # The exact penalty has local minima that cut a corner although a clear plan
            # exists: while the previous plan is still clear by the margin, keep it.
            previous = self._shifted_previous(obs, p, self.spec.margin - _SLACK_TOL)
            if previous is not None:
                return self._previous_plan(
                    previous, obs, iterations, info, t0,
                    f"the new plan violates the margin by {sol.slack:.3g} m; previous plan "
                    f"shifted by {self._plan_age + 1} step(s), still clear")
            braking = self._braking(obs)
            if self.program.node_clearance(braking[1], p) > self.program.node_clearance(
                    sol.poses, p):
                self._warm = (sol.w, sol.lam_x, sol.lam_g)
                self._plan = None
                return PlanResult(
                    command=braking[0], status=PlanStatus.INFEASIBLE,
                    message=f"no plan keeps the margin (the best violates it by "
                            f"{sol.slack:.3g} m) and braking keeps more clearance than it",
                    trajectory=braking[1], objective=math.nan, n_evaluated=iterations,
                    compute_time=time.perf_counter() - t0,
                    info={**info, "commands": sol.commands, "iterate": {
                        "poses": sol.poses, "commands": sol.commands, "w": sol.w}})
        if sol.converged:
            self._warm = (sol.w, sol.lam_x, sol.lam_g)
            self._plan, self._plan_age = sol.commands.copy(), 0
            command = clip_to_window(sol.commands[0], obs.state[3], obs.state[4], self.robot,
                                     self.dt)  # removes the solver's ~1e-8 bound relaxation
            message = sol.message if sol.slack <= _SLACK_TOL else \
                f"{sol.message}; margin violated by {sol.slack:.3g} m (slack), no clear plan"
            return PlanResult(
                command=command, status=PlanStatus.OK, message=message,
                trajectory=sol.poses, objective=-sol.cost, terms=self.program.terms(sol.w, p),
                n_evaluated=iterations, compute_time=time.perf_counter() - t0,
                info={**info, "commands": sol.commands})
        return self._fallback(obs, p, attempts, iterations, info, t0)

    def _guesses(self, obs: Observation, p):
        """Initial guesses to try in order, as (label, () -> (w0, lam_x0, lam_g0)); each is
        computed only if the attempts before it failed. Only the shifted previous solution is
        a warm start; the others are solved with the solver's cold-start options."""
        prog = self.program
        out = []
        if self._seeder is not None:
            seed = self._seeder.plan(obs)
            if seed.status is PlanStatus.OK:
                out.append(("grid", lambda: (prog.guess_from_commands(seed.command, p),
                                             None, None)))
        if self.config.warm_start and self._warm is not None:
            shifted = prog.shift(*self._warm, p)
            self._warm = shifted  # a later failure shifts it once more
            out.append(("shifted", lambda: shifted))
        if not out or self.config.retry:
            # cold: the best constant command of a small grid, by the NMPC's own objective
            out.append(("cold", lambda: (prog.guess_from_commands(prog.best_constant_command(p),
                                                                  p), None, None)))
        return out[:2] if self.config.retry else out[:1]

    def _shifted_previous(self, obs, p, clearance: float):
        """The last accepted plan moved on by one more step (its last command repeated) and
        rolled out from the current pose, if its first command is inside V_c ∩ V_d and every
        predicted state keeps ``clearance`` from the obstacles; else None."""
        from formulations.nmpc import rollout_sequence

        if self._plan is None or self._plan_age + 1 >= self.spec.n_steps:
            return None
        age = self._plan_age + 1
        rest = self._plan[age:]
        commands = np.vstack((rest, np.repeat(rest[-1:], age, axis=0)))
        poses = rollout_sequence(obs.pose, commands, self.dt, self.spec.method)
        window = dynamic_window(obs.state[3], obs.state[4], self.robot, self.dt)
        in_window = (window[0] - _RATE_TOL <= commands[0, 0] <= window[1] + _RATE_TOL
                     and window[2] - _RATE_TOL <= commands[0, 1] <= window[3] + _RATE_TOL)
        if in_window and self.program.node_clearance(poses, p) > clearance:
            return commands, poses
        return None

    def _previous_plan(self, previous, obs, iterations, info, t0, message) -> PlanResult:
        commands, poses = previous
        self._plan_age += 1
        command = clip_to_window(commands[0], obs.state[3], obs.state[4], self.robot, self.dt)
        return PlanResult(command=command, status=PlanStatus.FALLBACK, message=message,
                          trajectory=poses, objective=math.nan, n_evaluated=iterations,
                          compute_time=time.perf_counter() - t0,
                          info={**info, "commands": commands})

    def _braking(self, obs):
        """The hardest braking command inside V_d, and the poses of holding it."""
        from formulations.nmpc import rollout_sequence

        command = braking_command(obs.state[3], obs.state[4], self.robot, self.dt)
        poses = rollout_sequence(obs.pose, np.tile(command, (self.spec.n_steps, 1)), self.dt,
                                 self.spec.method)
        return command, poses

    def _fallback(self, obs, p, attempts, iterations, info, t0) -> PlanResult:
        """The shifted previous plan if still collision-free (FALLBACK), else braking
        (SOLVER_FAILURE)."""
        _, sol = attempts[-1]
        why = "; ".join(f"{label}: {a.message}" for label, a in attempts)
        info = {**info, "iterate": {"poses": sol.poses, "commands": sol.commands,
                                    "w": sol.w}}
        previous = self._shifted_previous(obs, p, 0.0)
        if previous is not None:
            return self._previous_plan(previous, obs, iterations, info, t0,
                                       f"solver failed ({why}); previous plan shifted by "
                                       f"{self._plan_age + 1} step(s)")
        self._plan = None
        command, poses = self._braking(obs)
        return PlanResult(
            command=command, status=PlanStatus.SOLVER_FAILURE,
            message=f"solver failed ({why}); no valid previous plan, braking",
            trajectory=poses, objective=math.nan, n_evaluated=iterations,
            compute_time=time.perf_counter() - t0, info=info)


def _seeder_options(config: NmpcConfig) -> dict:
    """Options of the EDWA search that seeds ``nmpc-seeded`` (same footing as the NMPC)."""
    return {"dt": config.dt, "horizon_steps": config.n_steps, "alpha": config.alpha,
            "beta": config.beta, "gamma": config.gamma, "reading": config.reading,
            "safe_distance": config.safe_distance, "progress": config.progress,
            "prediction": config.prediction, "dynamics": config.method,
            "collision_margin": config.margin}
