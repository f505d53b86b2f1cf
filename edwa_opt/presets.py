"""Presets: every default value of every built-in planner, written once, each with its reason.

A :class:`Preset` is a frozen tree of sections. The planners' configurations are built from it
(:func:`edwa_opt.make_config`), so a value shared by several planners (dt, the horizon, the
weights, L, the collision margin, the integrator, the obstacle prediction) is stated once and
reaches every planner: the window search (``dwa``, ``edwa``, ``edwa-error``), the NMPC
(``nmpc``, ``nmpc-dwa``, ``nmpc-seeded`` and its seeding search) and ``goal-seeking``.

Presets are named entries of a registry (:func:`register_preset`, :func:`get_preset`,
:func:`available_presets`): a second setting of the experiments is one new entry, usually
``dataclasses.replace`` of the ``paper`` preset. Three are built in: ``paper``, the classic DWA
program the paper's simulation is built on (Section 4's "1.0, 2.0, 3.0, 4.0, 5, 6" are that
program's parameter indices, DESIGN.md "Paper parameters"); ``printed-values``, those numbers
read as values (the project's first reading), for the sensitivity to the reading; and
``robust``, the library's default (:data:`DEFAULT_PRESET`) for users: ``printed-values`` with
the behaviours of issue 12 on (constant-velocity prediction, the forward velocity rule, the
goal approach, recovery behaviours and a stuck outcome), each an option the two paper presets
turn off. :attr:`Preset.reasons` maps each field's path (``"search.dv"``) to why it has its
value; :meth:`Preset.describe` prints the table.

The NMPC's reasons were measured in closed loop with Fatrop on ``classic``, ``paper_scene_1``,
``paper_scene_2`` and ``random_scene(seed, 15, 5)`` for seeds 1-8
(``python -m comparisons.bench_nmpc`` reproduces the timing part).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

from formulations.costs import READINGS, ObjectiveWeights
from formulations.nmpc_spec import NmpcSettings, SolverSettings
from formulations.search import SearchSettings

from .config_io import to_plain
from .errors import ConfigurationError
from .recovery import RecoveryConfig
from .robot import RobotLimits
from .stuck import StuckCriterion
from .validation import (require_bool, require_choice, require_number, require_optional_int,
                         unknown_name)

__all__ = ["Timing", "SearchGrid", "NmpcPreset", "GoalSeekingGains", "Simulation", "Preset",
           "SEEDINGS", "PLANTS", "PAPER", "PRINTED_VALUES", "ROBUST", "DEFAULT_PRESET", "register_preset",
           "get_preset", "available_presets", "unregister_preset"]

SEEDINGS: tuple[str, ...] = ("none", "grid")
"""How the NMPC's first solve of a step is started: ``"grid"`` from the best EDWA sample."""


@dataclass(frozen=True, slots=True)
class Timing:
    """What every planner shares: the control period and the prediction.

    Parameters
    ----------
    dt : float
        Control period, s.
    horizon_steps : int
        Prediction horizon in control periods (T = horizon_steps · dt).
    integrator : {"exact", "euler"}
        Discretisation of the unicycle over the horizon.
    prediction : {"static", "constant_velocity"}
        Obstacle motion over the horizon.
    collision_margin : float
        A predicted gap below this counts as contact, m.
    """

    dt: float
    horizon_steps: int
    integrator: str
    prediction: str
    collision_margin: float


@dataclass(frozen=True, slots=True)
class SearchGrid:
    """The window search's own settings (grid, normalisation, eq. 3's ω rule, progress, and
    which of the program's rules replace the project's: see
    :class:`formulations.search.SearchSettings`)."""

    dv: float
    domega: float
    normalisation: str
    omega_rule: str
    progress_mode: str
    clearance_rule: str
    clearance_cap: float
    admissibility: str
    grid_rule: str
    heading_rule: str
    n_v: int | None = None
    n_omega: int | None = None
    approach_radius: float | None = None
    slowdown_distance: float | None = None
    slowdown_speed: float | None = None

    def settings(self, timing: "Timing") -> SearchSettings:
        """The :class:`~formulations.search.SearchSettings` of this grid with ``timing``'s dt,
        horizon, integrator, prediction and margin (any object with those attributes)."""
        return SearchSettings(
            dt=timing.dt, horizon_steps=timing.horizon_steps, dv=self.dv, domega=self.domega,
            normalisation=self.normalisation, integrator=timing.integrator,
            prediction=timing.prediction, omega_rule=self.omega_rule,
            collision_margin=timing.collision_margin, progress_mode=self.progress_mode,
            n_v=self.n_v, n_omega=self.n_omega, clearance_rule=self.clearance_rule,
            clearance_cap=self.clearance_cap, admissibility=self.admissibility,
            grid_rule=self.grid_rule, heading_rule=self.heading_rule,
            approach_radius=self.approach_radius, slowdown_distance=self.slowdown_distance,
            slowdown_speed=self.slowdown_speed)


PLANTS: tuple[str, ...] = ("exact", "euler")
"""How the simulator moves the robot (:data:`edwa_opt.simulator.PLANTS`)."""


@dataclass(frozen=True, slots=True)
class Simulation:
    """How an experiment simulates the robot under this preset (not a planner setting).

    Parameters
    ----------
    plant : {"exact", "euler"}
        ``simulate(plant=...)``: the exact arc of each held command, or the program's Euler
        step (position along the current heading, then the heading turns). The experiments
        (:mod:`comparisons`) pass it; :func:`edwa_opt.simulate` itself defaults to "exact".
    stuck : StuckCriterion, optional
        ``simulate(stuck=...)``: the episode ends ``"stuck"`` when the robot makes no progress
        by this criterion (:mod:`edwa_opt.stuck`); None: never (it runs into the step cap).
        The experiments pass it; it is also the deadline of the preset's recovery.
    """

    plant: str = "exact"
    stuck: StuckCriterion | None = None

    def __post_init__(self) -> None:
        require_choice("plant", self.plant, PLANTS)
        if self.stuck is not None and not isinstance(self.stuck, StuckCriterion):
            raise ConfigurationError(f"simulation.stuck must be a StuckCriterion or None, got "
                                     f"{self.stuck!r}")


@dataclass(frozen=True, slots=True)
class NmpcPreset:
    """The NMPC's own settings: its objective's progress term, the program, the solver and the
    per-step strategy (see :class:`formulations.nmpc_spec.NmpcSettings`)."""

    progress: float
    progress_mode: str
    max_obstacles: int
    slack_weight: float
    smoothness: float
    sharpness: float
    kink_smoothing: float
    terminal_braking: bool
    terminal_weight: float
    solver: SolverSettings
    seeding: str
    warm_start: bool
    retry: bool
    objective_form: str
    change_weight: float
    blocks: int | None = None
    terminal_speed: float | None = None
    approach_radius: float | None = None
    slot_assignment: str = "nearest"
    max_walls: int = 0
    grid_check: bool = False
    reading: str | None = None

    def __post_init__(self) -> None:
        require_number("progress", self.progress, 0.0)
        require_bool("grid_check", self.grid_check)
        if self.reading is not None:
            require_choice("nmpc.reading", self.reading, READINGS)
        require_choice("seeding", self.seeding, SEEDINGS)
        require_bool("warm_start", self.warm_start)
        require_bool("retry", self.retry)
        require_optional_int("blocks", self.blocks, 1)
        if not isinstance(self.solver, SolverSettings):
            raise ConfigurationError(f"nmpc.solver must be a SolverSettings, got {self.solver!r}")


@dataclass(frozen=True, slots=True)
class GoalSeekingGains:
    """Gains of the proportional goal-seeking baseline, 1/s."""

    k_v: float
    k_omega: float

    def __post_init__(self) -> None:
        require_number("k_v", self.k_v, 0.0, lo_open=True)
        require_number("k_omega", self.k_omega, 0.0, lo_open=True)


@dataclass(frozen=True, slots=True)
class Preset:
    """One named setting of every planner's defaults.

    Parameters
    ----------
    name : str
        Registry name (``make_planner(..., preset=name)``).
    robot : RobotLimits
        The robot planners are built for when none is given.
    timing : Timing
        dt, horizon, integrator, obstacle prediction, collision margin: shared by all planners.
    objective : ObjectiveWeights
        α, β, γ, heading term, reading of eq. 10, L, progress weight (the window search's; the
        NMPC replaces the progress weight by ``nmpc.progress``; planner specs such as
        ``edwa`` set the heading term).
    search : SearchGrid
        The window search's grid and options.
    nmpc : NmpcPreset
        The NMPC's program, solver and strategy.
    goal_seeking : GoalSeekingGains
    simulation : Simulation
        The plant and the stuck criterion the experiments simulate under this preset.
    recovery : RecoveryConfig, optional
        Recovery behaviours (:class:`edwa_opt.recovery.RecoveryPlanner`) that
        :func:`edwa_opt.make_planner` wraps every planner in unless told otherwise; None: bare
        planners. Its ``deadline`` is ``simulation.stuck`` (filled in when left None; a
        different one raises).
    reasons : Mapping[str, str]
        Why each value: field path (``"timing.dt"``) → reason.
    description : str
        One line for listings.
    """

    name: str
    robot: RobotLimits
    timing: Timing
    objective: ObjectiveWeights
    search: SearchGrid
    nmpc: NmpcPreset
    goal_seeking: GoalSeekingGains
    simulation: Simulation = Simulation()
    recovery: RecoveryConfig | None = None
    reasons: Mapping[str, str] = field(default_factory=dict)
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigurationError(f"preset name must be a non-empty string, got {self.name!r}")
        if self.recovery is not None:
            if not isinstance(self.recovery, RecoveryConfig):
                raise ConfigurationError(f"preset {self.name!r}: recovery must be a "
                                         f"RecoveryConfig or None, got {self.recovery!r}")
            stuck = self.simulation.stuck
            if self.recovery.deadline is None and stuck is not None:
                # the recovery acts before the episode's own stuck outcome (RecoveryConfig)
                object.__setattr__(self, "recovery",
                                   dataclasses.replace(self.recovery, deadline=stuck))
            elif self.recovery.deadline != stuck:
                raise ConfigurationError(
                    f"preset {self.name!r}: recovery.deadline ({self.recovery.deadline}) must "
                    f"be simulation.stuck ({stuck}), the criterion the recovery acts before")
        object.__setattr__(self, "reasons", MappingProxyType(dict(self.reasons)))
        unknown = sorted(set(self.reasons) - set(self.paths()))
        if unknown:
            raise ConfigurationError(f"preset {self.name!r}: reasons for unknown fields {unknown}")
        # Validate every derived configuration now, not when a planner is first built.
        self.search_settings()
        self.nmpc_settings()

    # ------------------------------------------------------------ derived configurations
    def search_settings(self) -> SearchSettings:
        """The window search's :class:`~formulations.search.SearchSettings`."""
        return self.search.settings(self.timing)

    def nmpc_objective(self) -> ObjectiveWeights:
        """The NMPC's objective: the shared one with the NMPC's progress weight (and the
        NMPC's own reading of eq. 10 when ``nmpc.reading`` is set)."""
        reading = self.objective.reading if self.nmpc.reading is None else self.nmpc.reading
        return dataclasses.replace(self.objective, progress=self.nmpc.progress, reading=reading)

    def nmpc_settings(self) -> NmpcSettings:
        """The NMPC program's :class:`~formulations.nmpc_spec.NmpcSettings`."""
        t, n = self.timing, self.nmpc
        return NmpcSettings(
            dt=t.dt, horizon_steps=t.horizon_steps, integrator=t.integrator,
            prediction=t.prediction, collision_margin=t.collision_margin,
            max_obstacles=n.max_obstacles, progress_mode=n.progress_mode,
            slack_weight=n.slack_weight, smoothness=n.smoothness, sharpness=n.sharpness,
            kink_smoothing=n.kink_smoothing, terminal_braking=n.terminal_braking,
            terminal_weight=n.terminal_weight, blocks=n.blocks, terminal_speed=n.terminal_speed,
            approach_radius=n.approach_radius, objective_form=n.objective_form,
            change_weight=n.change_weight, slot_assignment=n.slot_assignment,
            max_walls=n.max_walls)

    # ------------------------------------------------------------ reporting
    def to_dict(self) -> dict:
        """The preset as plain nested dicts (reasons and description left out)."""
        return {f.name: to_plain(getattr(self, f.name)) for f in dataclasses.fields(self)
                if f.name not in ("reasons", "description")}

    def paths(self) -> tuple[str, ...]:
        """Every value's path, ``"section.field"`` (``"robot.v_max"``, ``"nmpc.solver.name"``)."""
        out = []

        def walk(prefix, obj):
            for f in dataclasses.fields(obj):
                value = getattr(obj, f.name)
                if dataclasses.is_dataclass(value):
                    walk(f"{prefix}{f.name}.", value)
                else:
                    out.append(prefix + f.name)

        for f in dataclasses.fields(self):
            if f.name not in ("name", "reasons", "description"):
                value = getattr(self, f.name)
                if dataclasses.is_dataclass(value):
                    walk(f"{f.name}.", value)
                else:  # an optional section that is off (recovery None)
                    out.append(f.name)
        return tuple(out)

    def value(self, path: str) -> Any:
        """The value at ``path`` (``"timing.dt"``)."""
        obj = self
        for part in path.split("."):
            obj = getattr(obj, part)
        return obj

    def describe(self) -> str:
        """A plain-text table: path, value, reason."""
        rows = [(p, repr(self.value(p)), self.reasons.get(p, "")) for p in self.paths()]
        width = max(len(p) for p, _, _ in rows)
        vwidth = max(len(v) for _, v, _ in rows)
        head = f"preset {self.name!r}" + (f": {self.description}" if self.description else "")
        return "\n".join([head] + [f"  {p:<{width}}  {v:<{vwidth}}  {r}".rstrip()
                                   for p, v, r in rows])


_PRINTED_REASONS = {
    "robot.v_min": "The paper samples v ∈ [0, ...] and never drives backwards in simulation.",
    "robot.v_max": "Section 4: v ≤ 1.0 m/s.",
    "robot.omega_max": "Section 4: |ω| ≤ 2.0 rad/s (printed \"m/s\").",
    "robot.linear_accel": "Section 4: a = 3.0 m/s².",
    "robot.angular_accel": "Section 4: b = 4.0 rad/s².",
    "robot.radius": "A point robot: the obstacles' 0.5 m \"influence radius\" is read as already "
                    "including the robot, as in the classic DWA program.",
    "timing.dt": "Section 4 (\"unit time\").",
    "timing.horizon_steps": "30 periods = 3.0 s. Not in the paper; the classic DWA sample "
                            "program's prediction time, which the paper's MATLAB follows.",
    "timing.integrator": "The arcs the simulator integrates; \"euler\" is the classic program's "
                         "step.",
    "timing.prediction": "The paper scores a snapshot of the obstacles; \"constant_velocity\" "
                         "moves them at their observed velocity.",
    "timing.collision_margin": "Not in the paper: a predicted graze closer than 1 cm counts as "
                               "contact, above the simulator's conservative 1 mm check.",
    "objective.alpha": "Section 4, as printed.",
    "objective.beta": "Section 4, as printed.",
    "objective.gamma": "Section 4, as printed.",
    "objective.heading_term": "DWA (eq. 5); the edwa, edwa-error and nmpc specs set \"dh\" "
                              "(eq. 9).",
    "objective.reading": "Eq. 10 as printed, Dh = Dist·heading; \"error\" weights the heading "
                         "error instead (see formulations.costs). For the NMPC, a reward that "
                         "grows with the end's distance from the goal is exploited by a "
                         "continuous optimiser: with progress 0.5 the robot never reached the "
                         "goal (0 of 5 scenes) where \"error\" reached 4 of 5; with progress 1 "
                         "the exploitation is outweighed: 11 of 11 scenes reached in 163-241 "
                         "steps, clearance ≥ 0.93 m (\"error\" also 11 of 11, but with limit "
                         "cycles around obstacle pockets on three random seeds).",
    "objective.safe_distance": "L of eq. 6, not printed: twice the obstacle radius, where the "
                               "classic program saturates its clearance.",
    "objective.progress": "Not in the paper: optional goal-progress reward, off for the window "
                          "search. Setting the NMPC's value here puts EDWA on its footing.",
    "objective.velocity_rule": "\"affine\", the behaviour before the option: identical to "
                               "eq. 8 for the paper's forward-only robot (v_min = 0). For a "
                               "robot that reverses, \"forward\" (max(v, 0)/v_max) keeps "
                               "forward progress preferred under eq. 12's sum normalisation; "
                               "with \"affine\" it stands still (issue 12).",
    "search.dv": "Printed \"5 m/s\", impossible for v ≤ 1 m/s: read as 5 cm/s.",
    "search.domega": "Printed \"6 rad/s\", wider than the window: read as 6 °/s = π/30 rad/s.",
    "search.normalisation": "Eq. 12-14.",
    "search.omega_rule": "Eq. 3's ω condition as printed (formulations.window."
                         "braking_admissible); with the 3 s horizon V_m removes nothing the "
                         "collision check keeps.",
    "search.progress_mode": "Where the progress reward is measured: \"end\", 1 − Dist at the "
                            "trajectory end; \"mean\", averaged over the predicted states "
                            "(costs.running_progress, the NMPC's). Floored at 0 for eq. 12-14.",
    "search.n_v": "None: the resolution dv decides the count.",
    "search.n_omega": "None: the resolution domega decides the count.",
    "search.approach_radius": "None: off, the paper's search. Near the goal the heading at a "
                              "3 s arc's end stalls DWA about 0.2 m short of a 0.1 m "
                              "tolerance; 1.0 m (speed scaled by d/R, goal-closeness critic "
                              "instead of the heading) reaches it (issue 12).",
    "search.slowdown_distance": "None: off, the paper's search. The window's upper speed capped "
                                "at v_max·d₀/D within D of an obstacle (d₀ the robot's gap now), "
                                "as Nav2's Regulated Pure Pursuit slows near obstacles (issue 12).",
    "search.slowdown_speed": "Unused while search.slowdown_distance is off: the cap's floor.",
    "nmpc.progress": "The paper's terms were designed for one constant arc. Over N free "
                     "commands \"heading at the end\" is met by any plan that turns towards "
                     "the goal in its last steps, and vel does not care about direction: "
                     "with no progress term the robot drove away from the goal at full speed "
                     "(paper_scene_1: 14 m from it after 600 steps). With progress 2 both "
                     "readings reach every scene, passing closer to obstacles (0.08 m).",
    "nmpc.progress_mode": "Measured at the plan's end only (\"end\") the plan keeps postponing "
                          "the approach and the robot orbits about 1.9 m from the goal "
                          "(timeouts on all five scenes tried); averaging Dist over the "
                          "predicted states (\"mean\") reached every scene.",
    "nmpc.max_obstacles": "Exact culling leaves 7-10 obstacles that matter on the benchmark "
                          "scenes (median; at most 17); every solver row is per slot and "
                          "stage, so 10 slots instead of 20 cut Fatrop's time per step by "
                          "about a third, with the same closed-loop outcomes.",
    "nmpc.slack_weight": "An L1 penalty is exact only above the constraint's multiplier: with "
                         "weight 10 a plan cut 0.3 m into an obstacle.",
    "nmpc.smoothness": "A regulariser of the Hessian that breaks ties between equally good "
                       "plans without moving the optimum noticeably.",
    "nmpc.sharpness": "s of the smooth clearance: within e^-20 of eq. 6 at 2·L.",
    "nmpc.kink_smoothing": "|θ| and the distance to the goal have kinks where optima sit; with "
                           "0.01 the p95 of the iterations per step on paper_scene_1 was 60, "
                           "with 0.05 it was 35; 0.05 rad moves the heading term by ≤ 0.016.",
    "nmpc.terminal_braking": "The NMPC's counterpart of V_m (eq. 3): without it a plan may end "
                             "at full speed next to an obstacle, and the next step has no "
                             "clear continuation.",
    "nmpc.terminal_weight": "Off: the terminal braking row already keeps the receding horizon "
                            "safe.",
    "nmpc.solver.name": "Fatrop converged as reliably as IPOPT on the same scenes, 3-5 times "
                        "faster per step here.",
    "nmpc.solver.options": "The plugins' measured options (formulations.nmpc_solvers).",
    "nmpc.solver.jit": "None: on unless $EDWA_OPT_JIT=0 (the test suite sets it). Issue 13, "
                       "paired on paper_scene_1 (python -m comparisons.bench_nmpc): CPU "
                       "median per step 7.84 ms without compiled code, 7.03 ms with it "
                       "(gcc -O1, compiled once per program in 16-18 s and cached on disk; "
                       "-O2 gained 3 % more for twice the compile time). Re-measured paired "
                       "with the buffered solver calls: 5.68 ms against 4.87 (load 8.8); the "
                       "grid's sequence costs are compiled too (0.96 -> 0.34 ms a step).",
    "nmpc.solver.scheme": "\"converged\": the guarded real-time iteration (\"rti\") took 4.0 ms "
                          "a step against 8.76 on the same states, but in its own closed loop "
                          "one SQP iteration a step settled on slow plans that pass the guard "
                          "(541-1500 steps where the converged solve takes 163-216; a timeout "
                          "on random seed 3).",
    "nmpc.solver.rti_iterations": "1: the classic real-time iteration (one SQP step per "
                                  "control period).",
    "nmpc.solver.rti_options": "None beyond the scheme's own: sqpmethod, HPIPM on the stage "
                               "structure in mode speed_abs (0.86 ms a QP against 1.44 with "
                               "speed).",
    "nmpc.solver.cache_dir": "None: $EDWA_OPT_CACHE or ~/.cache/edwa-opt.",
    "nmpc.seeding": "\"none\"; the nmpc-seeded spec sets \"grid\" (the hybrid planner).",
    "nmpc.warm_start": "The previous solution shifted by one step is a good guess.",
    "nmpc.retry": "After a failed solve, one cold retry before falling back.",
    "nmpc.blocks": "None: no move blocking (K = N).",
    "nmpc.terminal_speed": "None: v_max/2.",
    "nmpc.approach_radius": "None: off. The NMPC's goal approach (speed cap v_max·d/R, "
                            "clearance and progress only near the goal); without it the "
                            "NMPC circles 0.13-0.6 m from a 0.1 m goal on classic and "
                            "paper_scene_2 (issue 12).",
    "nmpc.objective_form": "\"progress\": the objective the NMPC was tuned with (raw terms, "
                           "smooth clearance, the progress reward; it reaches every scene). "
                           "\"window\" (nmpc-window) is EDWA's G with the step's window sums "
                           "as constants, the same objective as edwa; \"smooth\" "
                           "(nmpc-smooth) adds change_weight's penalty on command changes.",
    "nmpc.slot_assignment": "\"nearest\": one set of slots for the horizon, nearest first, as "
                            "the NMPC was measured (with 10 slots every relevant obstacle of the "
                            "fixtures fits, so \"per_stage\" solves the same program there). "
                            "\"per_stage\" (issue 12 item 3) fills each stage's slots nearest "
                            "the warm-start path's pose at that stage, for dense fields where "
                            "40-80 obstacles are relevant.",
    "nmpc.max_walls": "0: the paper's map has no walls. With walls (cylinder fields, map "
                      "bounds) 4 half-plane rows per stage cover a corridor's two sides and a "
                      "corner; a planner solves the wall-less program whenever an "
                      "observation has no walls.",
    "nmpc.reading": "None: the shared objective.reading, so that the NMPC optimises the same "
                    "eq. 10 as edwa (equal footing).",
    "nmpc.grid_check": "Off: the NMPC as measured. On, a converged warm-started plan is "
                       "compared with the best constant command of the cold-start grid by "
                       "the program's objective and re-solved from it when the grid wins "
                       "(an escape from local optima of the receding horizon).",
    "nmpc.change_weight": "w_Δ of the \"smooth\" form (unused by the others) on the mean "
                          "squared normalised command change. Measured on paper_scene_1/2 and "
                          "classic: 0.01 and 0.03 reach all three (0.03: σ(ω) 0.67/0.37/0.54 "
                          "against nmpc's 0.73/0.48/0.65), 0.1, 0.3 and 1 time out on "
                          "paper_scene_1 (1500 steps, σ(ω) 0.02-0.06): 0.03 is the largest "
                          "weight tried that still reaches every scene.",
    "goal_seeking.k_v": "A baseline without obstacle avoidance: 1/s from distance to speed.",
    "goal_seeking.k_omega": "2/s from heading error to turn rate.",
    "search.clearance_rule": "The project's reading: eq. 6's l is the minimum gap along the "
                             "swept arc.",
    "search.clearance_cap": "Unused with the swept clearance (L saturates it).",
    "search.admissibility": "Eq. 3's V_m and the horizon collision check.",
    "search.grid_rule": "Both window edges, the current and the braking command, spacing at "
                        "most dv (dω).",
    "search.heading_rule": "Eq. 7's 1 − θ/π.",
    "simulation.plant": "The exact arc of each held command.",
    "simulation.stuck": "None: the paper's episodes end at the goal, in a collision or at the "
                        "step cap; no stuck outcome.",
    "recovery": "None: bare planners. The paper has no recovery behaviours (they are an option "
                "this preset turns off, so its results are unchanged).",
}

PRINTED_VALUES = Preset(
    name="printed-values",
    description="Section 4's numbers read as values (the project's first reading)",
    robot=RobotLimits(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0,
                      angular_accel=4.0, radius=0.0),
    timing=Timing(dt=0.1, horizon_steps=30, integrator="exact", prediction="static",
                  collision_margin=0.01),
    objective=ObjectiveWeights(alpha=0.4, beta=0.3, gamma=0.4, heading_term="heading",
                               reading="paper", safe_distance=1.0, progress=0.0,
                               velocity_rule="affine"),
    search=SearchGrid(dv=0.05, domega=math.pi / 30, normalisation="sum", omega_rule="printed",
                      progress_mode="end", clearance_rule="swept", clearance_cap=1.0,
                      admissibility="window", grid_rule="window", heading_rule="eq7"),
    nmpc=NmpcPreset(progress=1.0, progress_mode="mean", max_obstacles=10, slack_weight=1000.0,
                    smoothness=1e-3, sharpness=20.0, kink_smoothing=0.05,
                    terminal_braking=True, terminal_weight=0.0,
                    solver=SolverSettings(name="fatrop", options={}, jit=None,
                                          scheme="converged", rti_iterations=1,
                                          rti_options={}),
                    seeding="none", warm_start=True, retry=True, objective_form="progress",
                    change_weight=0.03),
    goal_seeking=GoalSeekingGains(k_v=1.0, k_omega=2.0),
    reasons=_PRINTED_REASONS,
)
"""The ``printed-values`` preset: Section 4's "1.0, 2.0, 3.0, 4.0, 5, 6" read as values (with
DESIGN.md's readings of the units), the values every planner had before the ``paper`` preset
became the program; kept to show how much the results depend on that reading."""

_DEG = math.pi / 180.0
_PROGRAM = ("The classic DWA sample program with moving obstacles that the paper's simulation "
            "is built on (DESIGN.md, 'Paper parameters'): ")
_PAPER_REASONS = {
    **_PRINTED_REASONS,
    "robot.v_min": _PROGRAM + "v ∈ [0, v_max]; the program never reverses.",
    "robot.v_max": _PROGRAM + "1.0 m/s (Section 4's '1.0' is also MD_MAX_V's index 1).",
    "robot.omega_max": _PROGRAM + "20 °/s; Section 4's '2.0' is the index of MD_MAX_W.",
    "robot.linear_accel": _PROGRAM + "0.2 m/s², the same for speeding up and braking; "
                          "Section 4's '3.0' is the index of MD_ACC.",
    "robot.angular_accel": _PROGRAM + "50 °/s²; Section 4's '4.0' is the index of MD_VW.",
    "robot.radius": _PROGRAM + "a point robot.",
    "timing.dt": "Section 4 and the program: 0.1 s.",
    "timing.horizon_steps": _PROGRAM + "3.0 s of prediction = 30 periods.",
    "timing.integrator": _PROGRAM + "Euler steps (position along the current heading, then "
                         "the heading turns).",
    "timing.prediction": _PROGRAM + "the planner scores a static snapshot of the obstacles.",
    "timing.collision_margin": "Not the program's: its admissibility (end clearance > braking "
                               "distance) has no margin and ignores this value. Kept at 1 cm "
                               "for the NMPC's constraint and for searches with the swept "
                               "rules.",
    "objective.safe_distance": "L of eq. 6 = the program's clearance cap 2R = 1.0 m: with "
                               "l ≤ 1.0 m the term is the capped end clearance itself.",
    "search.dv": _PROGRAM + "0.01 m/s; Section 4's '5' is the index of MD_V_RESOLUTION.",
    "search.domega": _PROGRAM + "1 °/s; Section 4's '6' is the index of MD_W_RESOLUTION.",
    "search.omega_rule": "Unused: the program's admissibility replaces eq. 3.",
    "search.clearance_rule": _PROGRAM + "the distance from the trajectory's END pose to the "
                             "nearest obstacle surface, not the minimum along it.",
    "search.clearance_cap": _PROGRAM + "capped at 2R = 1.0 m (R = 0.5 m the obstacles' radius).",
    "search.admissibility": _PROGRAM + "a sample is kept when its end clearance exceeds its "
                            "braking distance (Σ v·dt while v drops by a·dt).",
    "search.grid_rule": _PROGRAM + "from the window's lower edge in whole steps of dv (dω).",
    "search.heading_rule": _PROGRAM + "180° − the angle to the goal at the end pose, in "
                           "degrees (proportional to eq. 7: the same ranking after eq. 12).",
    "nmpc.progress": _PRINTED_REASONS["nmpc.progress"] + " (Measured under printed-values; "
                     "kept for the program's robot.)",
    "simulation.plant": _PROGRAM + "the robot moves by the same Euler step it predicts with.",
}

PAPER = Preset(
    name="paper",
    description="the paper's simulation: the classic DWA program's values and rules "
                "(Section 4's 1-6 are its parameter indices)",
    robot=RobotLimits(v_min=0.0, v_max=1.0, omega_max=20 * _DEG, linear_accel=0.2,
                      angular_accel=50 * _DEG, radius=0.0),
    timing=Timing(dt=0.1, horizon_steps=30, integrator="euler", prediction="static",
                  collision_margin=0.01),
    objective=ObjectiveWeights(alpha=0.4, beta=0.3, gamma=0.4, heading_term="heading",
                               reading="paper", safe_distance=1.0, progress=0.0,
                               velocity_rule="affine"),
    search=SearchGrid(dv=0.01, domega=_DEG, normalisation="sum", omega_rule="printed",
                      progress_mode="end", clearance_rule="end", clearance_cap=1.0,
                      admissibility="end_braking", grid_rule="program", heading_rule="program"),
    nmpc=PRINTED_VALUES.nmpc,
    goal_seeking=PRINTED_VALUES.goal_seeking,
    simulation=Simulation(plant="euler"),
    reasons=_PAPER_REASONS,
)
"""The ``paper`` preset: the program the paper's simulation is built on, its values and its
rules (DESIGN.md's table), each value with its source in :attr:`Preset.reasons`."""

_ISSUE = "Issue 12 (robust navigation off the happy path): "
_STUCK = StuckCriterion(window=20.0, displacement=0.25, progress=0.1)
_ROBUST_REASONS = {
    **_PRINTED_REASONS,
    "timing.prediction": _ISSUE + "with the paper's static snapshot 8.5 % (dwa) and 3 % "
                         "(edwa-error) of seeded moving scenes ended in contact, with "
                         "constant-velocity prediction none did; README 'Robustness' has this "
                         "preset's measurement and its command.",
    "objective.velocity_rule": _ISSUE + "\"forward\" (max(v, 0)/v_max) is identical to eq. 8 "
                               "for a forward-only robot (tests/formulations/"
                               "test_velocity_rule.py proves it), and a robot that reverses "
                               "no longer stands still under eq. 12's sum normalisation, as it "
                               "does with \"affine\".",
    "search.approach_radius": _ISSUE + "with a 0.1 m goal tolerance dwa stalls about 0.2 m "
                              "short (the heading at a 3 s arc's end); within 1.0 m of the "
                              "goal the speed is scaled by d/R and a goal-closeness critic "
                              "replaces the heading: every fixture's goal reached at 0.1 m.",
    "search.slowdown_distance": _ISSUE + "in cylinder fields with the global path the window "
                                "planners took the fastest admissible arc however far it turned "
                                "from the carrot (eq. 12's sum normalisation amplifies v/v̄ when "
                                "only slow arcs are admissible) and overshot corners into "
                                "pockets. Within 0.3 m of a static obstacle the window's upper speed "
                                "is capped at v_max·d₀/0.3 (Nav2 Regulated Pure Pursuit's "
                                "proximity scaling): 20 fields, dwa 25 % -> 65 %, edwa-error "
                                "20 % -> 55 %; 50 fields 66 % and 56 % (README, 'Dense "
                                "cylinder fields'). Moving scenes: 0 % contact.",
    "search.slowdown_speed": _ISSUE + "0.1 m/s, the cap's floor: the robot keeps creeping "
                             "through a gap at its margin instead of stopping in it.",
    "nmpc.approach_radius": _ISSUE + "without it the NMPC circles 0.13-0.6 m from a 0.1 m goal "
                            "on classic and paper_scene_2; 1.0 m (speed cap v_max·d/R, "
                            "clearance and progress only near the goal) reaches it.",
    "nmpc.slot_assignment": _ISSUE + "\"per_stage\": in cylinder fields 40-80 obstacles are "
                            "relevant and one nearest-first set of 10 slots misses those the "
                            "plan reaches later; each stage's slots follow the warm-start path "
                            "(the same program wherever every relevant obstacle fits).",
    "nmpc.max_walls": _ISSUE + "4 half-plane rows per stage (a corridor's two sides and a "
                      "corner) so that the NMPC sees walls; none are built for an observation "
                      "without walls.",
    "nmpc.reading": _ISSUE + "\"error\" for the NMPC only (edwa keeps eq. 10 as printed): with "
                    "the printed reading the continuous optimiser parks where its plan ends "
                    "far from the sub-goal; measured on cylinder fields with the global path "
                    "(README, 'Dense cylinder fields'): 60 % of 20 fields with the printed "
                    "reading, 98 % of 50 with \"error\". So under this preset every NMPC "
                    "variant scores eq. 10 as edwa-error does (nmpc-window's equal footing "
                    "is with edwa-error here, with edwa under the paper presets).",
    "nmpc.grid_check": _ISSUE + "on: the warm-started plan is compared with the best constant "
                       "command of the cold-start grid and re-solved from it when that wins. "
                       "Measured: with the goal approach's (inactive) speed-cap rows the "
                       "warm-started NMPC parked 1 m before a disc in a walled corridor (test "
                       "in tests/edwa_opt/planners/test_nmpc_walls.py); with the check it "
                       "passes. With the three NMPC options on, 90 % of 50 cylinder fields "
                       "were traversed with the global path, 0 collisions.",
    "simulation.stuck.window": _ISSUE + "a standstill is reported as \"stuck\" instead of running "
                        "1,500 steps into a timeout. 20 s holds the recovery's 3 s trigger "
                        "and a whole cycle of its four behaviours (about 19 s for a "
                        "reversing robot), so an episode ends stuck only after its recovery "
                        "was tried; 0.25 m and 0.1 m: less net motion and less approach than "
                        "a slow detour or a creep towards the goal gives in 20 s.",
    "simulation.stuck.displacement": "See simulation.stuck.window.",
    "simulation.stuck.progress": "See simulation.stuck.window.",
    "recovery.behaviours": _ISSUE + "Nav2's recovery behaviours, on for users: rotate in "
                           "place, back up (reversing robots only, on a clear path), wait "
                           "(moving obstacles may clear the way), re-plan.",
    "recovery.trigger.window": "3 s of no progress starts a recovery, at most half the "
                               "simulation's stuck window (RecoveryConfig checks it).",
    "recovery.trigger.displacement": "Less than 0.05 m of net motion in 3 s: standing, turning "
                                     "in place or dithering.",
    "recovery.trigger.progress": "Less than 0.05 m towards the goal in 3 s (a creep at "
                                 "1.7 cm/s or more is left alone).",
    "recovery.standstill_time": _ISSUE + "\"a planner status for standstill\": 1 s (10 "
                                "steps) of status standstill (the planner's optimum keeps the "
                                "robot at rest short of the goal) starts a recovery, 3x sooner "
                                "than the 3 s progress trigger; the planner has said it will "
                                "not move, so there is nothing to wait for.",
    "recovery.infeasible_steps": "10 steps (1 s) without an admissible command also start a "
                                 "recovery.",
    "recovery.rotate_angle": "At least a quarter turn: new arcs for the window search (see "
                             "recovery.rotate_clearance for the side and for turning on).",
    "recovery.rotate_clearance": _ISSUE + "1 m: the quarter turn goes to the side whose end "
                                 "heading faces 1 m of clear straight path (the goal's side "
                                 "when both or neither do) and turns on until the robot faces "
                                 "one. Measured: dwa with a reversing robot nosed into the "
                                 "classic fixture's pocket between the discs at (7, 9), "
                                 "(8, 9), (8, 8), facing the goal; a quarter turn towards the "
                                 "goal left it facing the pocket's wall, it circled there and "
                                 "the episode ended stuck (v_min -0.5 and -0.2); with the "
                                 "clearance it turns until it faces the way out (see "
                                 "recovery.drive_on_heading for a robot wedged in it).",
    "recovery.drive_on_heading": _ISSUE + "0.3 m (Nav2's DriveOnHeading, = backup_distance): "
                                 "a robot wedged closer than backup_margin to an obstacle is "
                                 "driven on along the clear heading the rotate reached, at "
                                 "backup_speed. Measured: with robust's speed regulation dwa "
                                 "crept into the classic fixture's pocket until 0.018-0.039 m "
                                 "from the discs; turned to face the way out it turned back in "
                                 "place (at the capped speed the heading term dominates) and "
                                 "the episode ended stuck; put 0.2 m or more out along that "
                                 "heading, bare dwa reached the goal (0.1 m: stuck again). With "
                                 "the drive both robots reach it (tests/edwa_opt/planners/"
                                 "test_reversing.py). Only when wedged: driving on after every "
                                 "rotate cost dwa one of 10 cylinder fields (seed 5).",
    "recovery.rotate_speed": "1 rad/s, saturated to the robot's ω limit.",
    "recovery.backup_distance": "0.3 m: about a robot diameter out of a cup.",
    "recovery.backup_speed": "0.1 m/s: slow, because the robot cannot see behind it better "
                             "than the observed obstacles tell.",
    "recovery.backup_margin": "5 cm clearance along the straight backwards path (and the "
                              "rotate's and its drive's straight paths); a robot already "
                              "closer than that may take a path that gets no closer.",
    "recovery.wait_time": "2 s: a moving obstacle at 0.5 m/s moves 1 m.",
    "recovery.max_cycles": "Three tries of the whole list, then the planner is left alone (the "
                           "episode may end stuck).",
    "recovery.deadline.window": "The simulation's stuck criterion (filled in from "
                                "simulation.stuck): = simulation.stuck.window.",
    "recovery.deadline.displacement": "= simulation.stuck.displacement.",
    "recovery.deadline.progress": "= simulation.stuck.progress.",
}
for _path in ("simulation.stuck", "recovery"):  # sections here, not single values
    del _ROBUST_REASONS[_path]

ROBUST = Preset(
    name="robust",
    description="for users (the library's default): printed-values with constant-velocity "
                "prediction, reversing-safe velocity term, goal approach, recovery and a stuck "
                "outcome (issue 12)",
    robot=PRINTED_VALUES.robot,
    timing=dataclasses.replace(PRINTED_VALUES.timing, prediction="constant_velocity"),
    objective=dataclasses.replace(PRINTED_VALUES.objective, velocity_rule="forward"),
    search=dataclasses.replace(PRINTED_VALUES.search, approach_radius=1.0,
                               slowdown_distance=0.3, slowdown_speed=0.1),
    nmpc=dataclasses.replace(PRINTED_VALUES.nmpc, approach_radius=1.0, slot_assignment="per_stage",
                             max_walls=4, grid_check=True, reading="error"),
    goal_seeking=PRINTED_VALUES.goal_seeking,
    simulation=Simulation(plant="exact", stuck=_STUCK),
    recovery=RecoveryConfig(),
    reasons=_ROBUST_REASONS,
)
"""The ``robust`` preset, :data:`DEFAULT_PRESET`: ``printed-values`` with every behaviour of
issue 12 that the paper's presets turn off switched on (each field that differs has its
reason, citing the issue's measurement)."""

_PRESETS: dict[str, Preset] = {}


def register_preset(preset: Preset) -> Preset:
    """Add a preset to the registry; registering a name twice raises."""
    if not isinstance(preset, Preset):
        raise TypeError(f"register_preset expects a Preset, got {type(preset).__name__}")
    if preset.name in _PRESETS:
        raise ConfigurationError(f"a preset named {preset.name!r} is already registered")
    _PRESETS[preset.name] = preset
    return preset


def unregister_preset(name: str) -> None:
    """Remove a preset (mainly for tests that register temporary ones)."""
    if name not in _PRESETS:
        raise unknown_name("preset", name, _PRESETS)
    del _PRESETS[name]


def get_preset(name: str | Preset) -> Preset:
    """The preset registered under ``name`` (a Preset is returned as is)."""
    if isinstance(name, Preset):
        return name
    try:
        return _PRESETS[name]
    except (KeyError, TypeError):
        raise unknown_name("preset", name, _PRESETS) from None


def available_presets() -> tuple[str, ...]:
    """Names of every registered preset, sorted."""
    return tuple(sorted(_PRESETS))


register_preset(PAPER)
register_preset(PRINTED_VALUES)
register_preset(ROBUST)

DEFAULT_PRESET = "robust"
"""The preset :func:`edwa_opt.make_planner` uses when none is named: :data:`ROBUST`.

Not ``paper``: the program's rules are the paper's simulation, not a good local planner for a
library user (its admissibility keeps trajectories that pass through an obstacle as long as
they end clear of it, and its robot turns at 20 °/s with 0.2 m/s²). Not ``printed-values``
either: it keeps the paper's static snapshot of moving obstacles and has no recovery (issue
12). The paper's experiment (``edwa-opt paper``) names its presets explicitly, and every test
that pins the paper's or the program's behaviour names its preset."""
