"""The paper's experiment: every planner on the paper's two scenes, Tables 1 and 2, eq. 15's ξ,
and Figures 4-7, with the paper's numbers in their own columns beside ours; then the paper's
claims tested on K seeded scenes of the program's population, for each preset.

The presets (:mod:`edwa_opt.presets`): ``paper`` is the classic DWA program the paper's
simulation is built on (its values and rules, the Euler plant); ``printed-values`` reads
Section 4's numbers as values, the sensitivity to that reading. The scenes are
``program_scene_1`` / ``program_scene_2`` (the program's population's first scenes that match
the text) and ``program_population(K)``. Our numbers are what our fixtures and planners give;
the paper's come from :mod:`comparisons.paper_values`. The paper's obstacle coordinates are not
published, so the two scenes compare directions and orders of magnitude; the population tests
each claim paired per scene (DWA vs EDWA as printed, DWA vs ``edwa-error``) over the scenes
where both reach the goal, with a Wilcoxon signed-rank test, a sign test and the rank-biserial
effect size (:mod:`comparisons.stats`). Nothing is tuned to the paper's values.

Outputs in ``out``: ``episodes.csv`` (every metric of every episode, with its ``preset`` and
``set``: ``scenes`` or ``population``), ``table1.csv``, ``xi.csv``, ``table2.csv`` (the two
scenes, every preset), ``claims.csv`` (the paired statistics on the population),
``outcomes.csv`` (success and collision rates with Wilson intervals), ``results.md`` (all
tables and the verdicts), and the figures ``figure4_program_scene_1.png``,
``figure5_program_scene_2.png``, ``figure6_stability_time.png``, ``figure7_changes.png`` (the
first preset).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from edwa_opt.errors import ConfigurationError, InputError
from edwa_opt.fixtures import PROGRAM_SEED, get_fixture, program_scene
from edwa_opt.metrics import xi as stability_improvement
from edwa_opt.presets import get_preset
from edwa_opt.registry import make_config, planner_spec
from edwa_opt.validation import require_int

from .episodes import EpisodeTask, run_episode
from .executors import Executor, SerialExecutor, run_tasks
from .paper_values import paper_value
from .results import write_config_json, write_rows_csv
from .stats import as_float, paired_sign_test, paired_wilcoxon, wilson_interval
from .tables import Column, Table, markdown_document

__all__ = ["PAPER_DEFAULT_PLANNERS", "PAPER_DEFAULT_SCENES", "PAPER_PRESETS",
           "POPULATION_PLANNERS", "DEFAULT_N_SCENES", "CLAIMS", "PaperConfig", "PaperResult",
           "paper_tasks", "run_paper", "paper_tables", "population_claims", "population_outcomes",
           "failure_explanations", "claim_lines", "paper_verdict", "FIGURE_NUMBERS"]

PAPER_DEFAULT_PLANNERS = ("dwa", "edwa", "edwa-error", "nmpc")
PAPER_DEFAULT_SCENES = ("program_scene_1", "program_scene_2")
PAPER_PRESETS = ("paper", "printed-values")
POPULATION_PLANNERS = ("dwa", "edwa", "edwa-error")
DEFAULT_N_SCENES = 30
"""K, scenes of the program's population per preset. Measured: K = 30 costs 58 s of CPU time for
the whole command (3.6 min of wall time on a loaded two-core machine), K = 10 costs 33 s but
left 4 pairs where both DWA and EDWA reached the goal (a Wilcoxon test needs 6 non-zero pairs
for p < 0.05); with K = 30 the ``paper`` preset gives 7-9 pairs."""
NMPC_PRESETS = ("paper",)
"""Presets under which the (slow) NMPC runs on the two scenes; never on the population."""
# The paper's figure of each scene (Figure 4: Scene 1, Figure 5: Scene 2).
FIGURE_NUMBERS = {"paper_scene_1": 4, "paper_scene_2": 5, "program_scene_1": 4,
                  "program_scene_2": 5}
# The paper's claims tested on the population: (metric, direction of EDWA − DWA, claim).
CLAIMS: tuple[tuple[str, str, str], ...] = (
    ("omega_std", "lower", "lower σ(ω) (Table 1)"),
    ("steps", "higher", "more steps (Table 1)"),
    ("omega_changes", "lower", "fewer ω changes, threshold"),
    ("omega_changes_eye", "lower", "fewer ω changes, eye"),
    ("v_changes", "lower", "fewer v changes, threshold"),
    ("v_changes_eye", "lower", "fewer v changes, eye"))
CHANGE_RULES_NOTE = ("Both counting rules approximate the paper's count by eye from its "
                     "figures; neither is it. threshold: reversals whose prominence reaches "
                     "0.005 rad/s (m/s); eye: turning points of the 5-sample moving average "
                     "with prominence ≥ 10 % of its range (edwa_opt.metrics.dramatic_changes).")


@dataclass(frozen=True, slots=True)
class PaperConfig:
    """What the paper experiment runs.

    Parameters
    ----------
    planners : tuple of str
        Registered planners run on ``scenes``; ξ is computed for each over ``baseline``.
    scenes : tuple of str
        Fixture names (the paper's Scenes 1 and 2 in the program's style by default).
    presets : tuple of str
        Presets, each a full run (the first draws the figures); the default is ``paper`` and
        then ``printed-values``, the sensitivity to the reading of Section 4.
    n_scenes : int
        K, scenes of the program's population (``program_scene(seed, i)``, i < K) on which
        ``population_planners`` are compared per preset (0 skips the population).
    population_planners : tuple of str
        Planners of the population (the NMPC is too slow for it).
    seed : int
        Root seed of the population.
    nmpc_presets : tuple of str, optional
        Presets under which NMPC planners among ``planners`` run (they are slow); by default
        ``paper`` when it is among ``presets``, else the first preset.
    baseline : str, optional
        The σ1 of eq. 15: ``"dwa"`` when it is among the planners, else the first planner.
    max_steps : int, optional
        Step cap overriding the fixtures' (for quick checks; the paper's runs need ~400).
    options : mapping of planner name to mapping of options
    figures : bool
        Draw Figures 4-7.
    """

    planners: tuple[str, ...] = PAPER_DEFAULT_PLANNERS
    scenes: tuple[str, ...] = PAPER_DEFAULT_SCENES
    presets: tuple[str, ...] = PAPER_PRESETS
    n_scenes: int = DEFAULT_N_SCENES
    population_planners: tuple[str, ...] = POPULATION_PLANNERS
    seed: int = PROGRAM_SEED
    nmpc_presets: tuple[str, ...] | None = None
    baseline: str | None = None
    max_steps: int | None = None
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    figures: bool = True

    def __post_init__(self) -> None:
        for name in ("planners", "scenes", "presets", "population_planners"):
            values = getattr(self, name)
            values = (values,) if isinstance(values, str) else tuple(values)
            if not values or len(set(values)) != len(values):
                raise ConfigurationError(f"{name} must be a non-empty list without repeats, "
                                         f"got {list(values)}")
            object.__setattr__(self, name, values)
        nmpc_presets = self.nmpc_presets
        if nmpc_presets is None:
            nmpc_presets = tuple(p for p in NMPC_PRESETS if p in self.presets) or self.presets[:1]
        object.__setattr__(self, "nmpc_presets", (nmpc_presets,) if isinstance(nmpc_presets, str)
                           else tuple(nmpc_presets))
        for scene in self.scenes:
            get_fixture(scene)  # unknown fixture: fail now with the valid names
        for preset in self.presets + self.nmpc_presets:
            get_preset(preset)
        require_int("n_scenes", self.n_scenes, lo=0)
        require_int("seed", self.seed, lo=0)
        opts = {str(k): dict(v) for k, v in dict(self.options).items()}
        unused = sorted(set(opts) - set(self.planners) - set(self.population_planners))
        if unused:
            raise ConfigurationError(f"options given for planner(s) {unused} not in the run "
                                     f"({', '.join(self.planners)})")
        for preset in self.presets:
            for name in dict.fromkeys(self.planners + self.population_planners):
                make_config(name, preset, **opts.get(name, {}))
        object.__setattr__(self, "options", opts)
        baseline = self.baseline
        if baseline is None:
            baseline = "dwa" if "dwa" in self.planners else self.planners[0]
        if baseline not in self.planners:
            raise ConfigurationError(f"baseline must be one of the planners {self.planners}, "
                                     f"got {baseline!r}")
        object.__setattr__(self, "baseline", baseline)
        if self.max_steps is not None:
            require_int("max_steps", self.max_steps, lo=1)


def _is_nmpc(planner: str) -> bool:
    return hasattr(make_config(planner), "program")


def paper_tasks(config: PaperConfig) -> list[EpisodeTask]:
    """Per preset: one task per (scene, planner), keeping the logs for the figures, then one
    per (population scene, population planner)."""
    tasks = []
    for preset in config.presets:
        for scene in config.scenes:
            for planner in config.planners:
                if _is_nmpc(planner) and preset not in config.nmpc_presets:
                    continue
                tasks.append(EpisodeTask(
                    scene_id=scene, planner=planner, scene=get_fixture(scene),
                    options=tuple(sorted(config.options.get(planner, {}).items())),
                    max_steps=config.max_steps, keep_log=True, preset=preset,
                    columns=(("preset", preset), ("set", "scenes"))))
        for i in range(config.n_scenes):
            scene = program_scene(config.seed, i)
            for planner in config.population_planners:
                tasks.append(EpisodeTask(
                    scene_id=scene.name, planner=planner, scene=scene,
                    options=tuple(sorted(config.options.get(planner, {}).items())),
                    max_steps=config.max_steps, preset=preset,
                    columns=(("preset", preset), ("set", "population"))))
    return tasks


def _xi(sigma_baseline, sigma) -> float:
    try:
        return stability_improvement(as_float(sigma_baseline), as_float(sigma))
    except InputError:  # a baseline that never turned (σ1 = 0) or a missing value
        return math.nan


def _ratio_increase(base, new) -> float:
    base, new = as_float(base), as_float(new)
    return (new - base) / base if base > 0 else math.nan


def _holds(value: bool | None) -> str:
    return "—" if value is None else ("holds" if value else "does not hold")


def _is_edwa(planner: str) -> bool:
    """True for the paper's EDWA: DWA's window search with the distance-weighted heading."""
    try:
        return (planner_spec(planner).config == planner_spec("dwa").config
                and make_config(planner).objective.heading_term == "dh")
    except (KeyError, ValueError):
        return False


def paper_tables(rows: Sequence[Mapping], planners: Sequence[str], scenes: Sequence[str],
                 baseline: str, preset: str | None = None) -> tuple[Table, ...]:
    """Table 1, the ξ table (eq. 15), Table 2 and the claims table, ours beside the paper's
    (titles end with ``[preset]`` when ``preset`` is given)."""
    tag = f" [{preset}]" if preset else ""
    by = {(str(r["planner"]), str(r["scene_id"])): r for r in rows}
    t1, t_xi, t2, claims = [], [], [], []
    for scene in scenes:
        base = by.get((baseline, scene), {})
        for planner in planners:
            r = by.get((planner, scene), {})
            t1.append({
                "scene": scene, "planner": planner, "outcome": r.get("outcome"),
                "omega_std": as_float(r.get("omega_std")),
                "paper_omega_std": paper_value(planner, scene, "omega_std"),
                "steps": as_float(r.get("steps")),
                "paper_running_time": paper_value(planner, scene, "running_time"),
                "sim_time": as_float(r.get("sim_time")),
                "compute_median_ms": as_float(r.get("compute_median_ms")),
                "compute_p95_ms": as_float(r.get("compute_p95_ms"))})
            t2.append({
                "scene": scene, "planner": planner, "outcome": r.get("outcome"),
                "omega_changes": as_float(r.get("omega_changes")),
                "paper_omega_changes": paper_value(planner, scene, "omega_changes"),
                "v_changes": as_float(r.get("v_changes")),
                "paper_v_changes": paper_value(planner, scene, "v_changes"),
                "omega_changes_eye": as_float(r.get("omega_changes_eye")),
                "v_changes_eye": as_float(r.get("v_changes_eye"))})
            if planner == baseline:
                continue
            t_xi.append({
                "scene": scene, "planner": planner, "baseline": baseline,
                "outcomes": f"{r.get('outcome', '—')} / {base.get('outcome', '—')}",
                "sigma_baseline": as_float(base.get("omega_std")),
                "sigma": as_float(r.get("omega_std")),
                "xi": _xi(base.get("omega_std"), r.get("omega_std")),
                "paper_xi": paper_value(planner, scene, "xi") if baseline == "dwa" else None,
                "time_increase": _ratio_increase(base.get("steps"), r.get("steps")),
                "paper_time_increase": (paper_value(planner, scene, "time_increase")
                                        if baseline == "dwa" else None)})
        for edwa in (q for q in planners if "dwa" in planners and _is_edwa(q)):
            e, d = by.get((edwa, scene), {}), by.get(("dwa", scene), {})
            both = e.get("outcome") == "goal" and d.get("outcome") == "goal"
            for claim, ours in (
                    (f"{edwa}'s σ(ω) is lower (ξ > 0, Table 1)",
                     as_float(e.get("omega_std")) < as_float(d.get("omega_std"))),
                    (f"{edwa} needs more steps to the goal (Table 1)",
                     as_float(e.get("steps")) > as_float(d.get("steps"))),
                    (f"{edwa} has fewer dramatic changes of ω (Table 2)",
                     as_float(e.get("omega_changes")) < as_float(d.get("omega_changes"))),
                    (f"{edwa} has fewer dramatic changes of v (Table 2)",
                     as_float(e.get("v_changes")) < as_float(d.get("v_changes")))):
                claims.append({"scene": scene, "claim": claim, "paper": "holds",
                               "ours": _holds(bool(ours)) if both else
                               f"— (outcomes {edwa} {e.get('outcome')}, dwa {d.get('outcome')})"})
    p = "paper"
    table1 = Table(f"Table 1: standard deviation of ω and running time{tag}", (
        Column("scene", "scene"), Column("planner", "planner"), Column("outcome", "outcome"),
        Column("omega_std", "σ(ω) rad/s", ".4f"), Column("paper_omega_std", f"σ(ω) {p}", ".4f"),
        Column("steps", "steps", ".0f"), Column("paper_running_time", f"steps {p}", ".0f"),
        Column("sim_time", "sim time s", ".1f"),
        Column("compute_median_ms", "compute median ms", ".2f"),
        Column("compute_p95_ms", "compute p95 ms", ".2f", detail=True)), tuple(t1),
        note="Running time: control steps to the goal (the paper's Table 1 prints 376-399 "
             "with unit \"s\"; read as steps, see comparisons/paper_values.py). Compute times "
             "are wall-clock per planning step.")
    table_xi = Table(f"Eq. 15: stability improvement ξ = (σ1 − σ2)/σ1 over {baseline}{tag}", (
        Column("scene", "scene"), Column("planner", "planner"), Column("baseline", "baseline"),
        Column("outcomes", "outcomes"), Column("sigma_baseline", "σ1", ".4f", detail=True),
        Column("sigma", "σ2", ".4f", detail=True), Column("xi", "ξ", ".1%"),
        Column("paper_xi", f"ξ {p}", ".1%"), Column("time_increase", "time increase", ".1%"),
        Column("paper_time_increase", f"time increase {p}", ".1%")), tuple(t_xi),
        note="Time increase: (steps − steps of the baseline) / steps of the baseline. The "
             "paper has values for EDWA over DWA only.")
    table2 = Table(f"Table 2: number of dramatic changes of ω and v, two counting rules{tag}", (
        Column("scene", "scene"), Column("planner", "planner"), Column("outcome", "outcome"),
        Column("omega_changes", "ω changes", ".0f"),
        Column("omega_changes_eye", "ω eye", ".0f"),
        Column("paper_omega_changes", f"ω changes {p}", ".0f"),
        Column("v_changes", "v changes", ".0f"),
        Column("v_changes_eye", "v eye", ".0f"),
        Column("paper_v_changes", f"v changes {p}", ".0f")), tuple(t2),
        note=CHANGE_RULES_NOTE)
    tables = [table1, table_xi, table2]
    if claims:
        tables.append(Table(f"The paper's claims on the two scenes (EDWA vs DWA){tag}", (
            Column("scene", "scene"), Column("claim", "claim"), Column("ours", "ours"),
            Column("paper", "paper")), tuple(claims),
            note="Measured on fixtures rebuilt from the paper's text; not tuned to its numbers."))
    return tuple(tables)


def _verdict(direction: str, wil: Mapping, sign: Mapping) -> str:
    """holds / does not hold / not testable, from the paired tests of EDWA − DWA."""
    if wil["n_nonzero"] < 6:
        return "not testable"
    want = -1.0 if direction == "lower" else 1.0
    p = wil["p_value"]
    side = math.copysign(1.0, sign["rank_biserial"]) if sign["rank_biserial"] else 0.0
    if p < 0.05 and side == want:
        return "holds"
    if p < 0.05:
        return "does not hold: opposite"
    return "does not hold: no difference"


def population_claims(rows: Sequence[Mapping], presets: Sequence[str],
                      planners: Sequence[str]) -> list[dict]:
    """The paper's claims (:data:`CLAIMS`) tested on the population, per preset and EDWA reading.

    Paired per scene over the scenes where both the EDWA planner and ``dwa`` reached the
    goal; differences are EDWA − DWA. Each row: preset, planner, baseline, metric, claim,
    n_pairs, median and mean difference, Wilcoxon and sign-test p, rank-biserial r, verdict.
    """
    out = []
    edwas = [q for q in planners if q != "dwa" and _is_edwa(q)]
    if "dwa" not in planners:
        return out
    for preset in presets:
        mine = [r for r in rows if r.get("preset") == preset and r.get("set") == "population"]
        ok = {(str(r["planner"]), str(r["scene_id"])): r for r in mine
              if r.get("outcome") == "goal"}
        for edwa in edwas:
            scenes = sorted({s for (q, s) in ok if q == edwa} & {s for (q, s) in ok if q == "dwa"})
            for metric, direction, claim in CLAIMS:
                a = [ok[(edwa, s)].get(metric) for s in scenes]
                b = [ok[("dwa", s)].get(metric) for s in scenes]
                wil, sign = paired_wilcoxon(a, b), paired_sign_test(a, b)
                out.append({"preset": preset, "planner": edwa, "baseline": "dwa",
                            "metric": metric, "claim": claim,
                            "direction": direction, "n_pairs": wil["n_pairs"],
                            "n_nonzero": wil["n_nonzero"], "median_diff": wil["median_diff"],
                            "mean_diff": wil["mean_diff"], "wilcoxon_p": wil["p_value"],
                            "sign_p": sign["sign_p_value"],
                            "rank_biserial": sign["rank_biserial"],
                            "verdict": _verdict(direction, wil, sign)})
    return out


def population_outcomes(rows: Sequence[Mapping], presets: Sequence[str],
                        planners: Sequence[str]) -> list[dict]:
    """Success and collision rates with 95 % Wilson intervals, per preset and planner."""
    out = []
    for preset in presets:
        for planner in planners:
            group = [r for r in rows if r.get("preset") == preset and r.get("set") == "population"
                     and r.get("planner") == planner]
            if not group:
                continue
            row = {"preset": preset, "planner": planner, "n": len(group)}
            for outcome in ("goal", "collision", "timeout"):
                w = wilson_interval(sum(r.get("outcome") == outcome for r in group), len(group))
                row.update({outcome: w["k"], f"{outcome}_rate": w["rate"],
                            f"{outcome}_ci": f"[{w['ci_low']:.2f}, {w['ci_high']:.2f}]"})
            out.append(row)
    return out


def failure_explanations(rows: Sequence[Mapping], logs: Mapping, planners=("edwa",),
                         preset: str = "paper") -> list[str]:
    """Why each of ``planners`` missed the goal on the two scenes under ``preset``, in numbers:
    the step, the distance left, the robot's speed, and for a collision the obstacle touched
    and how fast it was closing in."""
    out = []
    for r in rows:
        if (r.get("preset") != preset or r.get("set") != "scenes" or r.get("planner") not in planners
                or r.get("outcome") == "goal"):
            continue
        log = logs.get((preset, r["scene_id"], r["planner"]))
        text = (f"{r['planner']} [{preset}] on {r['scene_id']}: {r['outcome']} at step "
                f"{int(as_float(r['steps']))}, {as_float(r['final_goal_distance']):.2f} m from "
                f"the goal")
        if log is not None and log.n_steps:
            v = float(log.commands[-1, 0])
            text += f", robot at {v:.2f} m/s"
            if r.get("outcome") == "collision" and log.obstacle_positions.shape[1]:
                pos = log.obstacle_positions
                robot = log.states[-1, :2]
                gaps = np.hypot(*(pos[-1] - robot).T) - log.obstacle_radii
                j = int(np.argmin(gaps))
                u = (pos[-1, j] - pos[-2, j]) / log.dt
                away = robot - pos[-1, j]
                closing = float(u @ away / max(np.hypot(*away), 1e-12))
                text += (f"; the obstacle touched moves at {np.hypot(*u):.2f} m/s, closing in "
                         f"at {closing:.2f} m/s: the planner scores a static snapshot (the "
                         f"program's rule), so it does not see the obstacle coming")
            elif r.get("outcome") == "timeout":
                text += ("; timeout: the step cap was reached before the goal")
        out.append(text)
    return out


def paper_verdict(result: "PaperResult") -> str:
    """One line: episodes that reached the goal, and how many population claims hold."""
    rows = result.rows
    reached = sum(1 for r in rows if r.get("outcome") == "goal")
    claims = result.claims
    held = sum(1 for c in claims if c["verdict"] == "holds")
    testable = sum(1 for c in claims if c["verdict"] != "not testable")
    text = f"verdict: {reached} of {len(rows)} episodes reached the goal"
    if claims:
        text += f"; {held} of {testable} testable claims hold ({len(claims) - testable} not testable)"
    else:
        text += "; no claim tested (no EDWA-DWA pair on the population)"
    return text


def claim_lines(claims: Sequence[Mapping]) -> list[str]:
    """One line per claim: "preset: claim: verdict, n pairs, p"."""
    return [f"[{c['preset']}] {c['planner']} vs dwa, {c['claim']}: {c['verdict']}, "
            f"{c['n_pairs']} pairs, "
            f"Wilcoxon p = {c['wilcoxon_p']:.3g}, sign p = {c['sign_p']:.3g}, "
            f"median Δ = {c['median_diff']:.4g}" for c in claims]


@dataclass(frozen=True, slots=True)
class PaperResult:
    """Rows (task order), logs by (preset, scene, planner) of the two scenes, tables, the
    population's claims and outcomes, the failure explanations and the files written."""

    rows: list
    logs: dict
    tables: tuple
    files: dict
    claims: list = field(default_factory=list)
    outcomes: list = field(default_factory=list)
    explanations: list = field(default_factory=list)


def run_paper(config: PaperConfig, out, executor: Executor | None = None, *,
              progress: bool = True) -> PaperResult:
    """Run the experiment and write its tables, Markdown and figures into ``out``.

    Parameters
    ----------
    config : PaperConfig
    out : path-like
        Output directory (created).
    executor : Executor, optional
        In-process when omitted (the default keeps the compute-time columns free of the
        noise of parallel runs).
    progress : bool
        Show a progress bar (stderr).

    Returns
    -------
    PaperResult
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = paper_tasks(config)
    results: dict[int, Any] = {}
    run_tasks(executor or SerialExecutor(), run_episode, tasks,
              lambda i, res: results.__setitem__(i, res), progress=progress, desc="paper")
    rows = [dict(results[i].row) for i in range(len(tasks))]
    logs = {(t.preset, t.scene_id, t.planner): results[i].log for i, t in enumerate(tasks)
            if t.keep_log}
    tables: list[Table] = []
    for preset in config.presets:
        scene_rows = [r for r in rows if r.get("preset") == preset and r.get("set") == "scenes"]
        ran = [q for q in config.planners if any(r["planner"] == q for r in scene_rows)]
        if ran:
            baseline = config.baseline if config.baseline in ran else ran[0]
            tables.extend(paper_tables(scene_rows, ran, config.scenes, baseline, preset))
    claims = population_claims(rows, config.presets, config.population_planners)
    outcomes = population_outcomes(rows, config.presets, config.population_planners)
    explanations = failure_explanations(rows, logs)
    if outcomes:
        tables.append(Table(f"Outcomes on K = {config.n_scenes} scenes of the program's "
                            f"population (seed {config.seed})", (
            Column("preset", "preset"), Column("planner", "planner"), Column("n", "n", ".0f"),
            Column("goal_rate", "success", ".0%"), Column("goal_ci", "95% Wilson"),
            Column("collision_rate", "collision", ".0%"), Column("collision_ci", "95% Wilson"),
            Column("timeout_rate", "timeout", ".0%", detail=True)), tuple(outcomes)))
    if claims:
        tables.append(Table("The paper's claims on the program's population (EDWA − DWA, paired "
                            "over scenes where both reach the goal)", (
            Column("preset", "preset"), Column("planner", "EDWA"), Column("claim", "claim"),
            Column("n_pairs", "pairs", ".0f"), Column("wilcoxon_p", "p", ".2g"),
            Column("verdict", "verdict"), Column("median_diff", "median Δ", ".4g"),
            Column("sign_p", "sign p", ".3g", detail=True),
            Column("rank_biserial", "r", ".2f", detail=True)), tuple(claims),
            note="p: Wilcoxon signed-rank, two-sided; holds: p < 0.05 in the paper's "
                 "direction; does not hold: opposite: p < 0.05 the other way; no difference: "
                 "p ≥ 0.05; not testable: fewer "
                 "than 6 non-zero paired differences. r: matched-pairs rank-biserial "
                 "correlation (−1: EDWA lower on every pair). " + CHANGE_RULES_NOTE))
    tables = tuple(tables)
    files = {"episodes": write_rows_csv(out / "episodes.csv", rows)}
    used = {f"{t.preset}/{t.planner}": results[i].log.config for i, t in enumerate(tasks)
            if t.keep_log}
    files["config"] = write_config_json(out / "config.json", {
        "presets": list(config.presets), "planners": used})
    by_title = {"Table 1": "table1", "Eq. 15": "xi", "Table 2": "table2"}
    for stem in ("table1", "xi", "table2", "scene_claims"):
        parts = [t for t in tables if by_title.get(t.title.split(":")[0]) == stem
                 or (stem == "scene_claims" and t.title.startswith("The paper's claims on the two"))]
        if parts:
            files[stem] = write_rows_csv(out / f"{stem}.csv", [
                {"preset": t.title.rpartition("[")[2].rstrip("]"), **r} for t in parts
                for r in t.rows])
    files["claims"] = write_rows_csv(out / "claims.csv", claims)
    files["outcomes"] = write_rows_csv(out / "outcomes.csv", outcomes)
    md_path = out / "results.md"
    md_path.write_text(markdown_document(
        "The paper's experiment", tables,
        preamble=(f"Presets: {', '.join(config.presets)}. Scenes: {', '.join(config.scenes)} "
                  f"(planners {', '.join(config.planners)}; NMPC under "
                  f"{', '.join(config.nmpc_presets)}); population: K = {config.n_scenes} "
                  f"scenes of program_scene({config.seed}, i) with "
                  f"{', '.join(config.population_planners)}; step cap: "
                  f"{config.max_steps or 'the scenes’ own'}. Paper values from Tables 1-2 and "
                  "Section 4 of the EDWA paper (Industrial Robot 50/1, 2023).")
        + "\n\n## Verdicts\n\n" + "\n".join(f"- {line}" for line in claim_lines(claims))
        + ("\n\n## Why EDWA missed the goal\n\n" + "\n".join(f"- {e}" for e in explanations)
           if explanations else "") + "\n"))
    files["markdown"] = md_path
    if config.figures:
        from edwa_opt.plotting import save_figure

        from .figures import comparison_figures, episode_figure

        first = config.presets[0]
        first_rows = [r for r in rows if r.get("preset") == first and r.get("set") == "scenes"]
        ran = [q for q in config.planners if any(r["planner"] == q for r in first_rows)]
        for scene in config.scenes:
            number = FIGURE_NUMBERS.get(scene)
            name = f"figure{number}_{scene}" if number else f"figure_{scene}"
            fig = episode_figure(get_fixture(scene), [logs[(first, scene, p)] for p in ran],
                                 title=f"Figure {number or ''}: {scene} [{first}]".replace("  ", " "))
            files[name] = save_figure(fig, out / f"{name}.png")
        files.update(comparison_figures(first_rows, ran, config.scenes, out))
    return PaperResult(rows=rows, logs=logs, tables=tables, files=files, claims=claims,
                       outcomes=outcomes, explanations=explanations)
