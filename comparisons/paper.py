"""The paper's experiment: every planner on the paper's two scenes, Tables 1 and 2, eq. 15's ξ,
and Figures 4-7, with the paper's numbers in their own columns beside ours.

Our numbers are what our fixtures and planners give; the paper's come from
:mod:`comparisons.paper_values`. The fixtures are rebuilt from the paper's text (its obstacle
coordinates are not published), so the comparison is of directions and orders of magnitude,
and the "claims" table says, scene by scene, whether each of the paper's qualitative claims
holds here. Nothing is tuned to the paper's values.

Outputs in ``out``: ``episodes.csv`` (every metric of every episode), ``table1.csv``,
``xi.csv``, ``table2.csv``, ``claims.csv``, ``results.md`` (all tables), and the figures
``figure4_paper_scene_1.png``, ``figure5_paper_scene_2.png``, ``figure6_stability_time.png``,
``figure7_changes.png``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from edwa_opt.errors import ConfigurationError, InputError
from edwa_opt.fixtures import get_fixture
from edwa_opt.metrics import xi as stability_improvement
from edwa_opt.registry import make_config, planner_spec
from edwa_opt.validation import require_int

from .episodes import EpisodeTask, run_episode
from .executors import Executor, SerialExecutor, run_tasks
from .paper_values import PAPER_SCENES, paper_value
from .results import write_config_json, write_rows_csv
from .stats import as_float
from .tables import Column, Table, markdown_document

__all__ = ["PAPER_DEFAULT_PLANNERS", "PaperConfig", "PaperResult", "paper_tasks", "run_paper",
           "paper_tables", "FIGURE_NUMBERS"]

PAPER_DEFAULT_PLANNERS = ("dwa", "edwa", "edwa-error", "nmpc")
# The paper's figure of each scene (Figure 4: Scene 1, Figure 5: Scene 2).
FIGURE_NUMBERS = {"paper_scene_1": 4, "paper_scene_2": 5}


@dataclass(frozen=True, slots=True)
class PaperConfig:
    """What the paper experiment runs.

    Parameters
    ----------
    planners : tuple of str
        Registered planners; ξ is computed for each over ``baseline``.
    scenes : tuple of str
        Fixture names.
    baseline : str, optional
        The σ1 of eq. 15: ``"dwa"`` when it is among the planners, else the first planner.
    max_steps : int, optional
        Step cap overriding the fixtures' (for quick checks; the paper's runs need ~400).
    options : mapping of planner name to mapping of options
    figures : bool
        Draw Figures 4-7.
    """

    planners: tuple[str, ...] = PAPER_DEFAULT_PLANNERS
    scenes: tuple[str, ...] = PAPER_SCENES
    baseline: str | None = None
    max_steps: int | None = None
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    figures: bool = True

    def __post_init__(self) -> None:
        for name in ("planners", "scenes"):
            values = getattr(self, name)
            values = (values,) if isinstance(values, str) else tuple(values)
            if not values or len(set(values)) != len(values):
                raise ConfigurationError(f"{name} must be a non-empty list without repeats, "
                                         f"got {list(values)}")
            object.__setattr__(self, name, values)
        for scene in self.scenes:
            get_fixture(scene)  # unknown fixture: fail now with the valid names
        opts = {str(k): dict(v) for k, v in dict(self.options).items()}
        unused = sorted(set(opts) - set(self.planners))
        if unused:
            raise ConfigurationError(f"options given for planner(s) {unused} not in the run "
                                     f"({', '.join(self.planners)})")
        for name in self.planners:
            make_config(name, **opts.get(name, {}))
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


@dataclass(frozen=True, slots=True)
class PaperResult:
    rows: list
    logs: dict
    tables: tuple
    files: dict


def paper_tasks(config: PaperConfig) -> list[EpisodeTask]:
    """One task per (scene, planner), in that order, keeping the logs for the figures."""
    return [EpisodeTask(scene_id=scene, planner=planner, scene=get_fixture(scene),
                        options=tuple(sorted(config.options.get(planner, {}).items())),
                        max_steps=config.max_steps, keep_log=True)
            for scene in config.scenes for planner in config.planners]


def _xi(sigma_baseline, sigma) -> float:
    try:
        return stability_improvement(as_float(sigma_baseline), as_float(sigma))
    except InputError:  # a baseline that never turned (σ1 = 0) or a missing value
        return math.nan


def _ratio_increase(base, new) -> float:
    base, new = as_float(base), as_float(new)
    return (new - base) / base if base > 0 else math.nan


def paper_verdict(result: "PaperResult") -> str:
    """One line: how many episodes reached the goal and how many of the paper's claims hold
    on our fixtures."""
    rows = result.rows
    reached = sum(1 for r in rows if r.get("outcome") == "goal")
    claims = [r for t in result.tables if t.title.startswith("The paper's claims")
              for r in t.rows]
    judged = [r for r in claims if r.get("ours") in ("holds", "does not hold")]
    held = sum(1 for r in judged if r["ours"] == "holds")
    text = f"verdict: {reached} of {len(rows)} episodes reached the goal"
    if claims:
        text += (f"; {held} of {len(judged)} testable paper claims hold on our fixtures"
                 + (f" ({len(claims) - len(judged)} not testable: an episode missed the goal)"
                    if len(judged) < len(claims) else ""))
    else:
        text += "; no EDWA-vs-DWA pair was run, so no paper claim was tested"
    return text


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
                 baseline: str) -> tuple[Table, ...]:
    """Table 1, the ξ table (eq. 15), Table 2 and the claims table, ours beside the paper's."""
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
                "paper_v_changes": paper_value(planner, scene, "v_changes")})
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
    table1 = Table("Table 1: standard deviation of ω and running time", (
        Column("scene", "scene"), Column("planner", "planner"), Column("outcome", "outcome"),
        Column("omega_std", "σ(ω) rad/s", ".4f"), Column("paper_omega_std", f"σ(ω) {p}", ".4f"),
        Column("steps", "steps", ".0f"), Column("paper_running_time", f"steps {p}", ".0f"),
        Column("sim_time", "sim time s", ".1f"),
        Column("compute_median_ms", "compute median ms", ".2f"),
        Column("compute_p95_ms", "compute p95 ms", ".2f", detail=True)), tuple(t1),
        note="Running time: control steps to the goal (the paper's Table 1 prints 376-399 "
             "with unit \"s\"; read as steps, see comparisons/paper_values.py). Compute times "
             "are wall-clock per planning step.")
    table_xi = Table(f"Eq. 15: stability improvement ξ = (σ1 − σ2)/σ1 over {baseline}", (
        Column("scene", "scene"), Column("planner", "planner"), Column("baseline", "baseline"),
        Column("outcomes", "outcomes"), Column("sigma_baseline", "σ1", ".4f", detail=True),
        Column("sigma", "σ2", ".4f", detail=True), Column("xi", "ξ", ".1%"),
        Column("paper_xi", f"ξ {p}", ".1%"), Column("time_increase", "time increase", ".1%"),
        Column("paper_time_increase", f"time increase {p}", ".1%")), tuple(t_xi),
        note="Time increase: (steps − steps of the baseline) / steps of the baseline. The "
             "paper has values for EDWA over DWA only.")
    table2 = Table("Table 2: number of dramatic changes of ω and v (threshold 0.005)", (
        Column("scene", "scene"), Column("planner", "planner"), Column("outcome", "outcome"),
        Column("omega_changes", "ω changes", ".0f"),
        Column("paper_omega_changes", f"ω changes {p}", ".0f"),
        Column("v_changes", "v changes", ".0f"),
        Column("paper_v_changes", f"v changes {p}", ".0f")), tuple(t2))
    tables = [table1, table_xi, table2]
    if claims:
        tables.append(Table("The paper's claims on our fixtures (EDWA vs DWA)", (
            Column("scene", "scene"), Column("claim", "claim"), Column("paper", "paper"),
            Column("ours", "ours")), tuple(claims),
            note="Measured on fixtures rebuilt from the paper's text; not tuned to its numbers."))
    return tuple(tables)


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
        The metric rows (task order), the logs by (scene, planner), the tables and the files.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = paper_tasks(config)
    results: dict[int, Any] = {}
    run_tasks(executor or SerialExecutor(), run_episode, tasks,
              lambda i, res: results.__setitem__(i, res), progress=progress, desc="paper")
    rows = [dict(results[i].row) for i in range(len(tasks))]
    logs = {(t.scene_id, t.planner): results[i].log for i, t in enumerate(tasks)}
    tables = paper_tables(rows, config.planners, config.scenes, config.baseline)
    files = {"episodes": write_rows_csv(out / "episodes.csv", rows)}
    # The configuration each planner actually ran with, as its episode logs recorded it.
    used = {t.planner: results[i].log.config for i, t in enumerate(tasks)}
    files["config"] = write_config_json(out / "config.json", {
        "preset": next(iter(used.values()), {}).get("preset", "paper"), "planners": used})
    for name, table in zip(("table1", "xi", "table2", "claims"), tables):
        files[name] = table.write_csv(out / f"{name}.csv")
    md_path = out / "results.md"
    md_path.write_text(markdown_document(
        "The paper's experiment on our fixtures", tables,
        preamble=(f"Planners: {', '.join(config.planners)}; scenes: {', '.join(config.scenes)}; "
                  f"step cap: {config.max_steps or 'the fixtures’ own'}. Paper values from "
                  "Tables 1-2 and Section 4 of the EDWA paper (Industrial Robot 50/1, 2023).")))
    files["markdown"] = md_path
    if config.figures:
        from edwa_opt.plotting import save_figure

        from .figures import comparison_figures, episode_figure

        for scene in config.scenes:
            number = FIGURE_NUMBERS.get(scene)
            name = f"figure{number}_{scene}" if number else f"figure_{scene}"
            fig = episode_figure(get_fixture(scene), [logs[(scene, p)] for p in config.planners],
                                 title=f"Figure {number or ''}: {scene}".replace("  ", " "))
            files[name] = save_figure(fig, out / f"{name}.png")
        files.update(comparison_figures(rows, config.planners, config.scenes, out))
    return PaperResult(rows=rows, logs=logs, tables=tables, files=files)
