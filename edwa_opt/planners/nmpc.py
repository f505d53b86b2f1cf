"""The NMPC planners: EDWA's objective optimised over continuous command sequences (CasADi).

``nmpc`` optimises the distance-weighted heading objective of eq. 9 (the comparison partner of
``edwa``), ``nmpc-dwa`` the plain heading of eq. 5, and ``nmpc-seeded`` starts each step from
the best sample of the EDWA grid. ``nmpc-window`` optimises EDWA's own objective (eq. 9 after
eq. 12-14, normalised by the step's window sums) and ``nmpc-smooth`` the ``nmpc`` objective
with a penalty on command changes (``objective_form``, see
:data:`formulations.nmpc_spec.OBJECTIVE_FORMS`). All take their defaults from a preset
(:mod:`edwa_opt.presets`, ``"printed-values"`` unless another is named), where every value has its
reason, including the NMPC's own measured ones (progress 1.0 averaged over the plan, Fatrop,
terminal braking, slack weight 1000, 10 obstacle slots, kink smoothing 0.05, compiled code
on by default, the converged scheme rather than the guarded real-time iteration). The shared
values (robot, dt, horizon, weights, L, margin, integrator, prediction) are the window
search's, so the two meet on equal footing by construction.

CasADi is imported when a planner is built, never when this module (or ``edwa_opt``) is
imported: the configuration dataclass is pure Python.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import abc
from dataclasses import dataclass, field
from typing import Callable, Iterator, Mapping

import numpy as np

from formulations.costs import ObjectiveWeights
from formulations.nmpc_spec import NmpcSettings, SolverSettings
from formulations.search import SearchSettings
from formulations.window import braking_sequence, clip_to_window, dynamic_window

from ..config_io import config_view
from ..errors import ConfigurationError
from ..presets import SEEDINGS, SearchGrid
from ..protocol import Observation, PlanResult, PlanStatus, mark_standstill
from ..robot import RobotLimits
from ..validation import require_bool, require_choice, require_valid_observation

__all__ = ["NmpcConfig", "NmpcPlanner", "LazyMapping"]

_RATE_TOL = 1e-6  # rad/s, m/s: what the fallback plan's first command may exceed V_d by
_SLACK_TOL = 1e-4  # m: a slack above this means the plan violates the margin
_STALL_SPEED = 1e-3  # m/s: below this the robot and a plan's first command stand still


@dataclass(frozen=True, slots=True)
class NmpcConfig:
    """Options of the NMPC planners, composed of the formulations dataclasses they feed.

    Parameters
    ----------
    objective : ObjectiveWeights
        α, β, γ, heading term (``"dh"``: EDWA's eq. 9-10; ``"heading"``: DWA's eq. 5), reading
        of eq. 10, L and the goal-progress weight: the object EDWA takes. With the ``"paper"``
        reading (Dh = Dist·heading as printed) a continuous optimiser exploits the reward for
        ending far from the goal unless the progress term outweighs it (see the preset's
        reasons).
    program : NmpcSettings
        dt, horizon_steps (N), integrator, obstacle prediction, collision_margin,
        max_obstacles, progress_mode, slack_weight, smoothness, sharpness, kink_smoothing,
        terminal braking and weight, move blocking, objective_form, change_weight
        (:class:`formulations.nmpc_spec.NmpcSettings`). With ``objective_form="window"`` each
        step runs the window search of ``objective`` on ``seed_grid`` (the preset's grid)
        and passes the sums of its admissible samples' terms to the program.
        ``max_obstacles``: obstacles that no predicted state can come within
        :attr:`~formulations.nmpc.NmpcSpec.influence_distance` of cannot change the program
        and are left out exactly; the others fill the slots nearest first, and if more matter
        than there are slots the farthest are dropped (``info["culling_exact"]`` False).
    solver : SolverSettings
        Solver name (flat option ``solver``), its options (``solver_options``), ``jit``,
        ``cache_dir`` and how each step is solved: ``scheme`` (``"converged"`` or the
        guarded real-time iteration ``"rti"``), ``rti_iterations``, ``rti_options``
        (:class:`formulations.nmpc_spec.SolverSettings`). The first step of an episode (no
        warm start) is always a converged solve, and ``nmpc-seeded`` (``seeding="grid"``)
        ignores the scheme.
    seeding : {"none", "grid"}
        ``"grid"``: the first solve of each step starts from the best sample of a window
        search over the same objective, horizon and prediction (the hybrid planner), on the
        grid ``seed_grid``.
    warm_start : bool
        Start from the previous solution shifted by one step (primal and, for IPOPT and SQP,
        dual); otherwise every step starts cold.
    retry : bool
        After a failed solve, try once more from a cold guess before falling back.
    seed_grid : SearchGrid
        The seeding search's grid (flat options ``seed_dv``, ``seed_domega``, ...); the
        preset's window-search grid.
    grid_check : bool
        After a converged warm-started solve, solve again from the best constant command
        of the small cold-start grid when that command beats the plan by the program's
        objective or when the robot stands still and the plan keeps it there, and keep the
        better plan (the receding horizon's escape from a local optimum such as waiting for
        ever squeezed between obstacles; issue 12 item 3).
    """

    objective: ObjectiveWeights
    program: NmpcSettings
    solver: SolverSettings
    seeding: str
    warm_start: bool
    retry: bool
    seed_grid: SearchGrid = field(metadata={"flat_prefix": "seed_"})
    grid_check: bool

    def __post_init__(self) -> None:
        for name, cls in (("objective", ObjectiveWeights), ("program", NmpcSettings),
                          ("solver", SolverSettings), ("seed_grid", SearchGrid)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigurationError(f"{name} must be a {cls.__name__}, got "
                                         f"{getattr(self, name)!r}")
        require_choice("seeding", self.seeding, SEEDINGS)
        object.__setattr__(self, "warm_start", require_bool("warm_start", self.warm_start))
        object.__setattr__(self, "retry", require_bool("retry", self.retry))
        object.__setattr__(self, "grid_check", require_bool("grid_check", self.grid_check))
        if self.program.objective_form == "window" and self.objective.progress > 0 \
                and self.program.progress_mode != self.seed_grid.progress_mode:
            # the window form scores progress as its window search does
            raise ConfigurationError(
                f"objective_form 'window' with progress > 0 needs progress_mode "
                f"({self.program.progress_mode!r}) equal to seed_progress_mode "
                f"({self.seed_grid.progress_mode!r})")
        try:  # validate the seeding grid with the program's timing now, by its flat names
            self.seed_search()
        except ConfigurationError as exc:
            grid = {f.name for f in dataclasses.fields(SearchGrid)}
            name = str(exc).split(" ", 1)[0]
            raise ConfigurationError(f"seed_{exc}" if name in grid else str(exc)) from None

    @classmethod
    def from_preset(cls, preset) -> "NmpcConfig":
        """The preset's NMPC objective, program, solver and strategy."""
        n = preset.nmpc
        return cls(objective=preset.nmpc_objective(), program=preset.nmpc_settings(),
                   solver=n.solver, seeding=n.seeding, warm_start=n.warm_start,
                   retry=n.retry, seed_grid=preset.search, grid_check=n.grid_check)

    @property
    def dt(self) -> float:
        return self.program.dt

    def seed_search(self) -> SearchSettings:
        """The seeding window search's settings: the program's dt, horizon, integrator,
        prediction and margin on ``seed_grid``."""
        return self.seed_grid.settings(self.program)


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
    braking if braking keeps more clearance than the plan (``infeasible``) -- unless the plan
    restores the margin (never closer than the robot is now, clear by the margin at its end),
    which is preferred to standing still next to the obstacle. A plan of the solver's own
    (``ok``) whose first command keeps the robot at rest short of the goal is reported as
    ``standstill`` (:func:`edwa_opt.protocol.is_standstill`).

    The result's ``terms`` are the shared cost terms (:data:`formulations.costs.TERM_KEYS`) of
    the returned plan, whichever it is; ``n_iterations`` counts the solver iterations of every
    attempt of the step, ``n_samples`` the grid samples scored for the guesses (the EDWA seed
    of ``nmpc-seeded``, the small grid of a cold start). ``info`` holds each datum once:
    ``commands`` (N, 2), the command sequence whose rollout is ``trajectory``; ``attempts``,
    (guess label, solver status, iterations) of each solve, the last the one used;
    ``solve_time`` and ``solve_cpu_time`` (wall-clock and CPU seconds in the solver);
    ``solve_kind``: ``"converged"``, ``"guarded_iterate"`` (the RTI's iterate passed the
    guard), ``"fallback"`` (the guard rejected it, ``info["guard"]`` says why, and the
    converged solve supplied the plan) or ``"none"`` (no solve's plan was used: the status
    says what was); the last solve's ``clearance``, ``slack``, ``max_violation``; the culling
    counts ``dropped_obstacles``, ``relevant_obstacles``, ``culling_exact``; ``cost_parts``
    (:meth:`~formulations.nmpc.NmpcProgram.cost_parts`) when the plan is the solver's, else
    ``iterate`` (the solver's last ``poses``, ``commands``, ``w``) when it was not used.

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

    def __init__(self, robot: RobotLimits, config: NmpcConfig, name: str = "nmpc",
                 preset: str | None = None):
        from formulations.nmpc import NmpcSpec

        t0 = time.perf_counter()
        self.robot, self.config, self.name, self.preset = robot, config, name, preset
        self._config_view = config_view(self)  # once per planner, shared by every result
        # The program without wall slots (every observation without walls, and the only
        # one when max_walls is 0); the one with them is built when walls are first seen.
        self._full_spec = NmpcSpec.from_parts(robot, config.objective, config.program)
        self._variants: dict[bool, tuple] = {}
        self._use_variant(False)
        self._probe_options()
        # the window search of the same objective: the seed (seeding "grid") and the step's
        # eq. 12-14 sums (objective_form "window")
        self._window = self._make_seeder() \
            if config.seeding == "grid" or config.program.objective_form == "window" else None
        self.construction_time = time.perf_counter() - t0
        self.reset()

    @property
    def dt(self) -> float:
        return self.config.program.dt

    def _use_variant(self, walled: bool) -> None:
        """Make the program with wall slots (``walled``) or without them the current one,
        building it and its solvers on first use. A wall-less observation solves exactly the
        program of ``max_walls`` = 0 (issue 12: no change to wall-less problems)."""
        if walled not in self._variants:
            spec = self._full_spec if walled else self._full_spec.replace_settings(max_walls=0)
            self._variants[walled] = (spec,) + self._build_solvers(spec)
        self.spec, self.program, self.solver, self._rti = self._variants[walled]

    def _build_solvers(self, spec):
        """The program of ``spec``, its solver and (scheme "rti") its real-time iteration."""
        from formulations.nmpc import build_program
        from formulations.nmpc_solvers import NmpcSolver

        program = build_program(spec)
        s = self.config.solver
        jit = s.use_jit
        try:
            solver = NmpcSolver(program, s.name, s.options, jit=jit, cache_dir=s.cache_dir)
        except RuntimeError as exc:  # CasADi rejects an option: a configuration error
            lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
            # CasADi ends with "Use print_options() ..."; the line naming the option is earlier
            named = [ln for ln in lines if "option" in ln.lower() and "print_options" not in ln]
            raise ConfigurationError(f"solver {s.name!r} rejected its options: "
                                     f"{(named or lines)[-1]}") from exc
        if solver.jit:
            program.compile_helpers(s.cache_dir)   # the grid's sequence costs, compiled too
        rti = None
        if s.scheme == "rti":
            rti_options = _merge_options({"max_iter": s.rti_iterations, "qpsol": "hpipm"},
                                         s.rti_options)
            if rti_options["qpsol"] == "hpipm":
                # HPIPM solves one stage at a time only when told the stage sizes
                rti_options["qpsol_options"] = _merge_options(
                    {**program.stage_structure(), "hpipm": {"mode": "speed_abs"}},
                    rti_options.get("qpsol_options", {}))
            try:
                rti = NmpcSolver(program, "sqpmethod", rti_options, jit=jit,
                                 cache_dir=s.cache_dir)
            except RuntimeError as exc:
                raise ConfigurationError(f"rti_options were rejected: "
                                         f"{str(exc).strip().splitlines()[-1]}") from exc
        return program, solver, rti

    def _probe_options(self) -> None:
        """Solve once, warm and cold, on a trivial problem (robot at rest at the origin, goal
        1 m ahead, no obstacles): CasADi hands the plugin options to Fatrop (and some to
        IPOPT) only at the first solve, so a misspelt or ill-typed ``solver_options`` entry
        is found here, at construction, instead of as a ``solver_failure`` in every step.
        Only an exception from the solver counts; a probe that merely does not converge is
        not a configuration error. Costs one or two solves (a few ms) when options are
        given; skipped for the defaults, which are known to be accepted."""
        if not self.config.solver.options:
            return
        zero = np.zeros((0, 2))
        p, _ = self.program.scene_parameters(np.zeros(5), np.array([1.0, 0.0]), np.zeros(2),
                                             zero, zero, np.zeros(0))
        w0 = self.program.guess_from_commands(np.zeros(2), p)
        for cold in (False, True):
            sol = self.solver.solve(p, w0, cold=cold)
            if sol.status == "exception" and "at the initial guess" not in sol.message:
                raise ConfigurationError(
                    f"solver {self.config.solver.name!r} rejected solver_options "
                    f"{self.config.solver.options!r} at a probe solve: {sol.message}")

    def _make_seeder(self):
        """A window search with the same limits, objective, period, horizon, integrator,
        prediction and margin (the NMPC's own sections), whose best sample seeds each step."""
        from .window_planner import WindowSearchConfig, WindowSearchPlanner

        c = self.config
        return WindowSearchPlanner(self.robot, WindowSearchConfig(c.objective, c.seed_search()),
                                   name=f"{self.name} seeder", preset=self.preset)

    def reset(self, observation: Observation | None = None) -> None:
        """Forget the warm start and the fallback plan."""
        self._warm = None        # (w, lam_x, lam_g) to shift into the next step's guess
        self._plan = None        # commands (N, 2) of the last accepted plan, from its step
        self._plan_age = 0       # steps since that plan was made

    # ---------------------------------------------------------------- one step
    def plan(self, observation: Observation) -> PlanResult:
        t0 = time.perf_counter()
        require_valid_observation(observation)  # NaN would never let the solver converge
        obs = observation
        walled = self._full_spec.max_walls > 0 and obs.n_walls > 0
        if walled != (self.spec.max_walls > 0):
            self._use_variant(walled)
            self.reset()   # another program: its warm start does not carry over
        self._n_scored = 0   # window-search samples scored (grid seeds, window sums)
        self._search = None  # this step's window search, run at most once
        normalisers, window_info = self._normalisers(obs)
        # Exact culling: an obstacle that no predicted state can come within the influence
        # distance of cannot change the program; the slots go to the others, nearest first,
        # or per stage nearest the warm-start path (slot_assignment), walls likewise.
        path_commands = None
        if self._warm is not None and self.config.warm_start \
                and (self.spec.per_stage or self.spec.max_walls):
            previous = self._warm[0][self.program.u_index]
            path_commands = np.vstack((previous[1:], previous[-1:]))
        p, culling = self.program.scene_parameters(
            obs.state, obs.goal, obs.start, obs.obstacle_centers, obs.obstacle_velocities,
            obs.obstacle_radii, obs.walls if walled else (), path_commands, normalisers)

        attempts, shifted, guard = [], None, ""
        if self._rti is not None and self._warm is not None and self.config.warm_start \
                and self.config.seeding != "grid":
            # Real-time iteration: a few SQP steps from the shifted primal and dual solution,
            # used only if the rollout of its commands passes every constraint.
            shifted = self._warm = self.program.shift(*self._warm, p)
            sol = self._rti.solve(p, *shifted)
            result, guard = self._guarded(obs, p, sol, culling, t0)
            if result is not None:
                return result
            attempts.append(("rti", sol))
        for label, make_guess in self._guesses(obs, p, shifted):
            w0, lam_x0, lam_g0 = make_guess()
            sol = self.solver.solve(p, w0, lam_x0, lam_g0, cold=label != "shifted")
            attempts.append((label, sol))
            if sol.converged:
                break
        label, sol = attempts[-1]
        if self.config.grid_check and label == "shifted" and sol.converged:
            label, sol = self._grid_check(obs, p, attempts)
        counts = {"n_samples": self._n_scored,
                  "n_iterations": sum(a.iterations for _, a in attempts)}
        info = {"solver": self.config.solver.name,
                "attempts": tuple((lab, a.status, a.iterations) for lab, a in attempts),
                "solve_time": sum(a.solve_time for _, a in attempts),
                "solve_cpu_time": sum(a.cpu_time for _, a in attempts),
                "solve_kind": "none",
                "clearance": sol.clearance, "slack": sol.slack,
                "max_violation": sol.max_violation, **culling, **window_info}
        if guard:
            info["guard"] = guard
        if sol.converged and sol.slack > _SLACK_TOL:
            # The exact penalty has local minima that cut a corner although a clear plan
            # exists: while the previous plan is still clear by the margin, keep it.
            previous = self._shifted_previous(obs, p, self.spec.collision_margin - _SLACK_TOL)
            if previous is not None:
                return self._previous_plan(
                    previous, obs, p, counts, info, t0,
                    f"the new plan violates the margin by {sol.slack:.3g} m; previous plan "
                    f"shifted by {self._plan_age + 1} step(s), still clear")
            braking = self._braking(obs)
            if not self._restores_margin(sol.poses, p) and self.program.node_clearance(
                    braking[1], p) > self.program.node_clearance(sol.poses, p):
                self._warm = (sol.w, sol.lam_x, sol.lam_g)
                self._plan = None
                return self._result(
                    braking, p, counts, t0, command=braking[0][0], status=PlanStatus.INFEASIBLE,
                    message=f"no plan keeps the margin (the best violates it by "
                            f"{sol.slack:.3g} m) and braking keeps more clearance than it",
                    info={**info, "iterate": _iterate(sol)})
        if sol.converged:
            info["solve_kind"] = "fallback" if guard else "converged"
            self._warm = (sol.w, sol.lam_x, sol.lam_g)
            self._plan, self._plan_age = sol.commands.copy(), 0
            command = clip_to_window(sol.commands[0], obs.state[3], obs.state[4], self.robot,
                                     self.dt)  # removes the solver's ~1e-8 bound relaxation
            message = sol.message if sol.slack <= _SLACK_TOL else \
                f"{sol.message}; margin violated by {sol.slack:.3g} m (slack), no clear plan"
            # The terms and cost parts are for reporting only (≈ 0.55 ms a step, 10 % of a
            # solve): evaluated when first read, from this step's w and p.
            program, w = self.program, sol.w
            terms = LazyMapping(lambda: program.terms(w, p))
            result = PlanResult(
                command=command, status=PlanStatus.OK, message=message,
                trajectory=sol.poses, objective=-sol.cost, terms=terms, **counts,
                info={**info, "commands": sol.commands,
                      "cost_parts": LazyMapping(lambda: program.cost_parts(w, p, terms))},
                config=self._config_view)
            # the optimum may keep the robot at rest short of the goal: status standstill
            return mark_standstill(result, obs).with_compute_time(time.perf_counter() - t0)
        return self._fallback(obs, p, attempts, counts, info, t0)

    def _grid_check(self, obs, p, attempts):
        """The warm-started solution against a cold solve (``grid_check``). The receding
        horizon can settle in a local optimum that it re-optimises every step: a plan that
        waits a step and then moves, re-planned from a standstill as "wait a step" again
        (seen squeezed between two cylinders at the margin). When the best constant command
        of the small cold-start grid beats the warm plan by the program's own objective, or
        when the robot stands still and the warm plan's first command keeps it there, the
        program is solved again from that grid command and the better of the two converged
        plans is used. Costs one evaluation of the grid's sequences (≈ 50) per step, and a
        solve only when a trigger fires."""
        label, sol = attempts[-1]
        w0, _, _ = self._cold_guess(p)
        stalled = abs(float(obs.state[3])) < _STALL_SPEED \
            and abs(float(sol.commands[0, 0])) < _STALL_SPEED
        if not (stalled or self.program.objective_value(w0, p) < sol.cost - 1e-6):
            return label, sol
        alt = self.solver.solve(p, w0, cold=True)
        if alt.converged and alt.cost < sol.cost:
            attempts.append(("grid_check", alt))
            return "grid_check", alt
        attempts.insert(len(attempts) - 1, ("grid_check", alt))
        return label, sol

    def _restores_margin(self, poses, p) -> bool:
        """Whether a plan that violates the margin gets out of the violation: it never comes
        closer to an obstacle than the robot is now (nor than the margin) and its last state
        is clear by the margin again. Braking keeps the current gap, so without this rule a
        robot that starts a step inside the margin brakes for ever next to the obstacle
        (issue 12's braking deadlock); such a plan is preferred to standing still."""
        gaps = self.program.stage_clearance(poses, p)
        margin = self.spec.collision_margin
        return bool(gaps[-1] >= margin - _SLACK_TOL
                    and gaps[1:].min(initial=np.inf) >= min(gaps[0], margin) - _SLACK_TOL)

    def _result(self, plan, p, counts, t0, **fields) -> PlanResult:
        """A PlanResult for a plan that is not the solver's: ``plan`` = (commands (N, 2) or
        one held command (2,), poses (N+1, 3)); its terms, and its commands in ``info``."""
        commands, poses = plan
        commands = np.broadcast_to(np.asarray(commands, dtype=float), (self.spec.n_steps, 2))
        fields["info"] = {**fields["info"], "commands": commands}
        program = self.program
        terms = LazyMapping(lambda: program.sequence_terms(poses, commands, p))
        return PlanResult(trajectory=poses, objective=math.nan, terms=terms, **counts,
                          compute_time=time.perf_counter() - t0, config=self._config_view,
                          **fields)

    def _guarded(self, obs, p, sol, culling, t0):
        """The real-time iterate ``sol`` as this step's plan if it passes the guard, else
        (None, why). The guard (:meth:`~formulations.nmpc.NmpcProgram.check_plan`) rolls the
        iterate's commands out through the plant model and checks the velocity box, the rate
        limits, the margin at every predicted state and terminal braking; the iterate must
        also have moved (an SQP that returns its guess unchanged has not looked at this
        step's data). The returned trajectory is that rollout."""
        if sol.iterations < 1:
            return None, f"the SQP returned without iterating ({sol.status})"
        if not np.all(np.isfinite(sol.w)):
            return None, "non-finite iterate"
        ok, poses, why = self.program.check_plan(sol.commands, p)
        if not ok:
            return None, why
        self._warm = (sol.w, sol.lam_x, sol.lam_g)
        self._plan, self._plan_age = sol.commands.copy(), 0
        command = clip_to_window(sol.commands[0], obs.state[3], obs.state[4], self.robot,
                                 self.dt)
        program, commands = self.program, sol.commands
        terms = LazyMapping(lambda: program.sequence_terms(poses, commands, p))
        info = {"solver": "sqpmethod", "attempts": (("rti", sol.status, sol.iterations),),
                "solve_time": sol.solve_time, "solve_cpu_time": sol.cpu_time,
                "solve_kind": "guarded_iterate",
                "clearance": sol.clearance, "slack": sol.slack,
                "max_violation": sol.max_violation, **culling, "commands": commands}
        result = PlanResult(
            command=command, status=PlanStatus.OK,
            message=f"guarded iterate ({sol.iterations} SQP iteration(s), {sol.status}); "
                    "its rollout meets every constraint",
            trajectory=poses, objective=-sol.cost, terms=terms, n_samples=0,
            n_iterations=sol.iterations, info=info, config=self._config_view)
        return mark_standstill(result, obs).with_compute_time(time.perf_counter() - t0), ""

    def _guesses(self, obs: Observation, p, shifted=None):
        """Initial guesses to try in order, as (label, () -> (w0, lam_x0, lam_g0)); each is
        computed only if the attempts before it failed. Only the shifted previous solution is
        a warm start (``shifted``, when this step has already shifted it); the others are
        solved with the solver's cold-start options. Grid samples scored for a guess are
        counted in ``self._n_scored``."""
        prog = self.program
        out = []
        if self.config.seeding == "grid":
            seed = self._window_search(obs)
            if seed is not None and seed.feasible:
                out.append(("grid", lambda: (prog.guess_from_commands(seed.command, p),
                                             None, None)))
        if self.config.warm_start and self._warm is not None:
            if shifted is None:
                shifted = prog.shift(*self._warm, p)
                self._warm = shifted  # a later failure shifts it once more
            out.append(("shifted", lambda: shifted))
        if not out or self.config.retry:
            # cold: the best constant command of a small grid, by the NMPC's own objective
            out.append(("cold", lambda: self._cold_guess(p)))
        return out[:2] if self.config.retry else out[:1]

    def _window_search(self, obs: Observation):
        """This step's window search (:class:`~formulations.search.SearchResult`), run once;
        None if it failed numerically."""
        if self._search is None:
            try:
                self._search = self._window.search(obs)
            except ArithmeticError:
                self._search = False
            else:
                self._n_scored += self._search.n_samples
        return self._search or None

    def _normalisers(self, obs: Observation):
        """The ``"window"`` form's per-step constants: the sums of eq. 12-14 over the window
        search's admissible samples (over every sample when none is admissible, so that G
        still ranks the commands; unit sums, the raw terms, if the search failed), and what
        to report of them in ``info``. Empty for the other forms."""
        if self.config.program.objective_form != "window":
            return (), {}
        from formulations.costs import NORMALISED_TERMS, window_sums

        res = self._window_search(obs)
        if res is None:
            sums = dict.fromkeys(NORMALISED_TERMS, 1.0)
            return sums, {"normalisers": sums, "window_best": math.nan}
        mask = res.admissible if res.feasible else None
        sums = window_sums(res.terms, mask)
        return sums, {"normalisers": sums, "window_best": res.objective,
                      "window_admissible": res.n_admissible}

    def _cold_guess(self, p):
        prog = self.program
        grid = prog.constant_command_grid(p)
        self._n_scored += grid.shape[0]
        return prog.guess_from_commands(prog.best_constant_command(p, grid=grid), p), None, None

    def _shifted_previous(self, obs, p, clearance: float):
        """The last accepted plan moved on by one more step (its last command repeated) and
        rolled out from the current pose, if its first command is inside V_c ∩ V_d and every
        predicted state keeps ``clearance`` from the obstacles; else None."""
        from formulations.dynamics import rollout_sequence

        if self._plan is None or self._plan_age + 1 >= self.spec.n_steps:
            return None
        age = self._plan_age + 1
        rest = self._plan[age:]
        commands = np.vstack((rest, np.repeat(rest[-1:], age, axis=0)))
        poses = rollout_sequence(obs.pose, commands, self.dt, self.spec.integrator)
        window = dynamic_window(obs.state[3], obs.state[4], self.robot, self.dt)
        in_window = (window[0] - _RATE_TOL <= commands[0, 0] <= window[1] + _RATE_TOL
                     and window[2] - _RATE_TOL <= commands[0, 1] <= window[3] + _RATE_TOL)
        if in_window and self.program.node_clearance(poses, p) > clearance:
            return commands, poses
        return None

    def _previous_plan(self, previous, obs, p, counts, info, t0, message) -> PlanResult:
        commands, _ = previous
        self._plan_age += 1
        command = clip_to_window(commands[0], obs.state[3], obs.state[4], self.robot, self.dt)
        return self._result(previous, p, counts, t0, command=command,
                            status=PlanStatus.FALLBACK, message=message, info=info)

    def _braking(self, obs):
        """Braking to rest at the limits: the commands (N, 2), the first the hardest braking
        command inside V_d (:func:`formulations.window.braking_sequence`), and their poses.
        Holding the first braking command instead predicts a robot that never stops, which
        the margin check then finds in collision more often than the plan it is compared
        with."""
        from formulations.dynamics import rollout_sequence

        commands = braking_sequence(obs.state[3], obs.state[4], self.robot, self.dt,
                                    self.spec.n_steps)
        poses = rollout_sequence(obs.pose, commands, self.dt, self.spec.integrator)
        return commands, poses

    def _fallback(self, obs, p, attempts, counts, info, t0) -> PlanResult:
        """The shifted previous plan if still collision-free (FALLBACK), else braking
        (SOLVER_FAILURE)."""
        _, sol = attempts[-1]
        why = "; ".join(f"{label}: {a.message}" for label, a in attempts)
        info = {**info, "iterate": _iterate(sol)}
        previous = self._shifted_previous(obs, p, 0.0)
        if previous is not None:
            return self._previous_plan(previous, obs, p, counts, info, t0,
                                       f"solver failed ({why}); previous plan shifted by "
                                       f"{self._plan_age + 1} step(s)")
        self._plan = None
        braking = self._braking(obs)
        return self._result(braking, p, counts, t0, command=braking[0][0],
                            status=PlanStatus.SOLVER_FAILURE,
                            message=f"solver failed ({why}); no valid previous plan, braking",
                            info=info)


class LazyMapping(abc.Mapping):
    """A read-only mapping computed by ``factory()`` when first read (then kept).

    The NMPC's ``PlanResult.terms`` and ``info["cost_parts"]`` are reporting, not control:
    evaluating them costs about a tenth of a step, so they are evaluated only if someone
    looks. It compares, iterates and pickles as the dict it stands for.
    """

    __slots__ = ("_factory", "_data")

    def __init__(self, factory: Callable[[], Mapping]):
        self._factory, self._data = factory, None

    def _get(self) -> dict:
        if self._data is None:
            self._data, self._factory = dict(self._factory()), None
        return self._data

    def __getitem__(self, key):
        return self._get()[key]

    def __iter__(self) -> Iterator:
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())

    def __repr__(self) -> str:
        return repr(self._get())

    def __reduce__(self):
        return (dict, (self._get(),))


def _iterate(sol) -> dict:
    """The solver's last iterate, when the returned plan is not it."""
    return {"poses": sol.poses, "commands": sol.commands, "w": sol.w}


def _merge_options(base: Mapping, extra: Mapping) -> dict:
    """``base`` updated by ``extra``, nested mappings merged key by key."""
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge_options(out[key], value)
        else:
            out[key] = value
    return out

