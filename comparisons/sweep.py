"""The Monte Carlo comparison: K seeded random scenes per family, every planner on every scene.

A *family* is an obstacle density (number of obstacles on the paper's 10 m × 10 m map) with
either static obstacles only or a fraction of them moving (bouncing at 0.05-0.2 m/s). Scene k
of a family has the seed

    SeedSequence(base_seed, spawn_key=(n_obstacles, motion, k)).generate_state(1)[0]

(``motion`` 0 for static, 1 for moving), so a scene's seed depends on the base seed and on
which scene it is, never on the order in which scenes run, on how many run, or on which other
families are in the sweep.

Outputs in ``out``:

- ``episodes.csv``: one row per episode (key columns, family columns, every metric of
  :func:`edwa_opt.metrics.episode_metrics`), appended episode by episode so an interrupted
  sweep resumes where it stopped, then rewritten sorted; ``episodes.parquet`` too when pyarrow
  is installed.
- ``summary.csv`` (per-planner means and 95 % t intervals over the episodes that reached the
  goal), ``rates.csv`` (success / collision / timeout rates with Wilson intervals),
  ``paired.csv`` (Wilcoxon signed-rank tests of EDWA − DWA and NMPC − EDWA on the scenes both
  solved), each for all scenes together (group ``all``) and per family, and ``summary.md``.
- ``sweep.json``: the settings that define the episodes, with the fully resolved
  configuration of every planner (:func:`edwa_opt.resolve_config`); a rerun into the same
  directory resumes only when these match (a planner may be added), and is refused with the
  first differing keys otherwise, instead of mixing two experiments. ``config.json``: the
  resolved configuration of this run's planners and the preset's name.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field

from edwa_opt.presets import DEFAULT_PRESET, get_preset
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from edwa_opt.errors import ConfigurationError
from edwa_opt.registry import make_config
from edwa_opt.validation import require_int, require_number

from . import stats
from .episodes import EpisodeTask, RandomSceneSpec, run_episode
from .executors import Executor, SerialExecutor, run_tasks
from .results import (EpisodeStore, first_differences, run_configuration, write_config_json,
                      write_parquet, write_rows_csv)
from .tables import Column, Table, markdown_document

__all__ = ["MOTIONS", "SweepConfig", "SweepResult", "scene_seed", "sweep_tasks", "run_sweep",
           "summarise", "summary_tables"]

MOTIONS = ("static", "moving")


def scene_seed(base_seed: int, n_obstacles: int, motion: str, index: int) -> int:
    """The seed of scene ``index`` of a family, from numpy's SeedSequence (see module doc)."""
    seq = np.random.SeedSequence(base_seed, spawn_key=(n_obstacles, MOTIONS.index(motion), index))
    return int(seq.generate_state(1, dtype=np.uint32)[0])


def _tuple(name: str, values, kind=str) -> tuple:
    if isinstance(values, (str, int)):
        values = (values,)
    values = tuple(values)
    if not values:
        raise ConfigurationError(f"{name} must not be empty")
    if len(set(values)) != len(values):
        raise ConfigurationError(f"{name} must not repeat an entry, got {list(values)}")
    return values


@dataclass(frozen=True, slots=True)
class SweepConfig:
    """What a sweep runs.

    Parameters
    ----------
    planners : tuple of str
        Registered planner names.
    n_scenes : int
        K, scenes per family (≥ 1).
    densities : tuple of int
        Obstacles per scene on the 10 m × 10 m map (≥ 1 each).
    motions : tuple of str
        ``"static"`` (every obstacle fixed) and/or ``"moving"``.
    moving_fraction : float
        Share of a moving family's obstacles that move, in (0, 1]; at least one moves.
    base_seed : int
        Root of every scene's seed (≥ 0).
    max_steps : int, optional
        Step cap per episode (≥ 1); the scenes' own cap (1500 steps) when None.
    options : mapping of planner name to mapping of options
        Planner options (validated against the planners' configurations).
    preset : str, optional
        Preset of every planner's defaults and of the plant (the library default when None).
    """

    planners: tuple[str, ...] = ("dwa", "edwa", "edwa-error", "nmpc")
    n_scenes: int = 10
    densities: tuple[int, ...] = (10, 20)
    motions: tuple[str, ...] = MOTIONS
    moving_fraction: float = 0.25
    base_seed: int = 0
    max_steps: int | None = None
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    preset: str | None = None

    def __post_init__(self) -> None:
        if self.preset is not None:
            get_preset(self.preset)   # unknown preset: fail now with the valid names
        planners = _tuple("planners", self.planners)
        object.__setattr__(self, "planners", planners)
        require_int("n_scenes", self.n_scenes, lo=1)
        densities = _tuple("densities", self.densities)
        for d in densities:
            require_int("densities", d, lo=1)
        object.__setattr__(self, "densities", densities)
        motions = _tuple("motions", self.motions)
        for m in motions:
            if m not in MOTIONS:
                raise ConfigurationError(f"motions must be among {MOTIONS}, got {m!r}")
        object.__setattr__(self, "motions", motions)
        require_number("moving_fraction", self.moving_fraction, lo=0.0, hi=1.0, lo_open=True)
        require_int("base_seed", self.base_seed, lo=0)
        if self.max_steps is not None:
            require_int("max_steps", self.max_steps, lo=1)
        opts = {str(k): dict(v) for k, v in dict(self.options).items()}
        unused = sorted(set(opts) - set(planners))
        if unused:
            raise ConfigurationError(f"options given for planner(s) {unused} not in the sweep "
                                     f"({', '.join(planners)})")
        for name in planners:  # unknown planner or option: fail now, not in a worker
            make_config(name, self.preset or DEFAULT_PRESET, **opts.get(name, {}))
        object.__setattr__(self, "options", opts)

    def families(self) -> list[tuple[int, str, int, int]]:
        """(density, motion, n_static, n_moving) of every family, in sweep order."""
        out = []
        for d in self.densities:
            for m in self.motions:
                n_moving = 0 if m == "static" else max(1, round(self.moving_fraction * d))
                out.append((d, m, d - n_moving, n_moving))
        return out

    def defining(self) -> dict:
        """The settings that decide what an episode of a given key is (see ``sweep.json``):
        the scenes' settings and every planner's fully resolved configuration."""
        return {"base_seed": self.base_seed, "max_steps": self.max_steps,
                "moving_fraction": self.moving_fraction,
                "planners": self.configuration()["planners"]}

    def configuration(self) -> dict:
        """The resolved configuration of every planner (``config.json``)."""
        return run_configuration(self.planners, self.options, self.preset)


@dataclass(frozen=True, slots=True)
class SweepResult:
    """Rows (as CSV text) of the sweep's episodes in sorted order, and the files written."""

    rows: list
    files: dict
    ran: int
    skipped: int
    tables: tuple


def sweep_tasks(config: SweepConfig) -> list[EpisodeTask]:
    """Every episode of the sweep, in a fixed order: family, scene index, planner.

    Raises
    ------
    ConfigurationError
        When a density cannot be placed on the map (the scene generator gives up).
    """
    tasks = []
    for density, motion, n_static, n_moving in config.families():
        family = f"n{density:02d}-{motion}"
        for k in range(config.n_scenes):
            seed = scene_seed(config.base_seed, density, motion, k)
            spec = RandomSceneSpec(seed, n_static, n_moving)
            try:
                spec.build()  # cheap; a too-dense family fails here, not in a worker
            except ValueError as exc:
                raise ConfigurationError(f"density {density}: {exc}") from None
            columns = (("family", family), ("density", density), ("motion", motion),
                       ("scene_index", k), ("seed", seed))
            for planner in config.planners:
                tasks.append(EpisodeTask(
                    scene_id=f"{family}-k{k:04d}", planner=planner, scene=spec,
                    options=tuple(sorted(config.options.get(planner, {}).items())),
                    max_steps=config.max_steps, columns=columns, preset=config.preset))
    return tasks


def _check_manifest(path: Path, config: SweepConfig) -> None:
    """Refuse to resume a directory whose episodes were made with other settings; record ours.

    The scene settings must be equal, and every planner that both runs have must have the same
    resolved configuration (a planner may be added to a sweep directory)."""
    defining = config.defining()
    if path.exists():
        try:
            previous = json.loads(path.read_text()).get("defining")
        except (OSError, ValueError, AttributeError):
            raise ConfigurationError(f"{path}: unreadable sweep settings; remove it or use "
                                     "another --out") from None
        previous = previous if isinstance(previous, dict) else {}
        old_planners = previous.get("planners") if isinstance(previous.get("planners"),
                                                               dict) else {}
        scenes = {k: v for k, v in defining.items() if k != "planners"}
        diff = sorted(k for k in scenes if previous.get(k, object()) != scenes[k])
        if diff:
            raise ConfigurationError(
                f"{path.parent} holds a sweep with other settings ({', '.join(diff)}); "
                "use another --out directory")
        if "planners" not in previous:
            raise ConfigurationError(
                f"{path.parent} holds a sweep without recorded planner configurations (made "
                "before they were recorded); use another --out directory")
        for name, resolved in defining["planners"].items():
            if name in old_planners and old_planners[name] != resolved:
                keys = first_differences(old_planners[name], resolved)
                raise ConfigurationError(
                    f"{path.parent} holds a sweep whose planner {name!r} had another "
                    f"configuration (first differing keys: {', '.join(keys)}); use another "
                    "--out directory")
        defining = {**defining, "planners": {**old_planners, **defining["planners"]}}
    record = {"defining": defining, "last_run": {
        k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(config).items()}}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=2, default=str) + "\n")
    write_config_json(path.parent / "config.json", config.configuration())


def summarise(rows: Sequence[Mapping], comparisons=stats.DEFAULT_COMPARISONS,
              confidence: float = 0.95) -> dict[str, list[dict]]:
    """Summary, rates and paired tests for all rows (group ``all``) and for each family."""
    groups: list[tuple[str, list]] = [("all", list(rows))]
    families = sorted({str(r["family"]) for r in rows if "family" in r})
    if len(families) > 1:
        groups += [(f, [r for r in rows if r.get("family") == f]) for f in families]
    out = {"summary": [], "rates": [], "paired": []}
    for name, group in groups:
        out["summary"] += [{"group": name, **r}
                           for r in stats.summarise_planners(group, confidence=confidence)]
        out["rates"] += [{"group": name, **r} for r in stats.outcome_rates(group, confidence)]
        out["paired"] += [{"group": name, **r}
                          for r in stats.paired_comparisons(group, comparisons)]
    return out


def summary_tables(summary: Mapping[str, list[dict]], group: str = "all") -> tuple[Table, ...]:
    """Printable tables of one group of :func:`summarise`'s output."""
    rates = [r for r in summary["rates"] if r["group"] == group]
    rate_rows: dict[str, dict] = {}
    for r in rates:
        entry = rate_rows.setdefault(r["planner"], {"planner": r["planner"], "n": r["n"]})
        entry[r["outcome"]] = r["rate"]
        entry[f"{r['outcome']}_ci"] = _interval(r["ci_low"], r["ci_high"], ".2f")
    rate_cols = [Column("planner", "planner"), Column("n", "episodes", "d")]
    for o in ("success", "collision", "timeout"):
        rate_cols += [Column(o, o, ".2f"), Column(f"{o}_ci", "95% Wilson", detail=True)]
    means = [r for r in summary["summary"] if r["group"] == group]
    by_metric: dict[str, dict] = {}
    planners = sorted({r["planner"] for r in means})
    for r in means:
        entry = by_metric.setdefault(r["metric"], {"metric": r["metric"]})
        entry[r["planner"]] = r["mean"]
        entry[f"{r['planner']}_ci"] = _interval(r["ci_low"], r["ci_high"], ".4g")
        entry[f"{r['planner']}_n"] = r["n"]
    mean_cols = [Column("metric", "metric (goal reached)")]
    for p in planners:
        mean_cols += [Column(p, f"{p} mean", ".4g"),
                      Column(f"{p}_ci", "95% t interval", detail=True),
                      Column(f"{p}_n", "n", "d", detail=True)]
    paired = [r for r in summary["paired"] if r["group"] == group]
    paired_cols = (Column("planner", "planner"), Column("baseline", "baseline"),
                   Column("metric", "metric"), Column("n_pairs", "pairs", "d"),
                   Column("median_diff", "median diff", ".4g"),
                   Column("mean_diff", "mean diff", ".4g", detail=True),
                   Column("statistic", "W", ".1f", detail=True),
                   Column("p_value", "p", ".3g"), Column("note", "note"))
    label = "all scenes" if group == "all" else f"family {group}"
    return (
        Table(f"Outcomes ({label})", tuple(rate_cols), tuple(rate_rows.values())),
        Table(f"Per-planner means over episodes that reached the goal ({label})",
              tuple(mean_cols), tuple(by_metric.values())),
        Table(f"Paired Wilcoxon signed-rank tests, planner − baseline ({label})", paired_cols,
              tuple(paired),
              note="Pairs: scenes where both planners reached the goal. Negative differences: "
                   "the planner's value is lower."),
    )


def _interval(lo, hi, fmt: str) -> str:
    lo, hi = stats.as_float(lo), stats.as_float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return "—"
    return f"[{lo:{fmt}}, {hi:{fmt}}]"


def run_sweep(config: SweepConfig, out, executor: Executor | None = None, *,
              progress: bool = True, log=print,
              comparisons: Sequence[tuple[str, str]] = stats.DEFAULT_COMPARISONS
              ) -> SweepResult:
    """Run (or resume) a sweep into directory ``out`` and write its summary.

    Parameters
    ----------
    config : SweepConfig
    out : path-like
        Output directory; an existing ``episodes.csv`` there is resumed.
    executor : Executor, optional
        In-process when omitted.
    progress : bool
        Show a progress bar (stderr).
    log : callable
        Where one-line status messages go.
    comparisons : sequence of (planner, baseline)
        Pairs tested with the Wilcoxon signed-rank test (pairs not in the sweep are skipped).

    Returns
    -------
    SweepResult
    """
    out = Path(out)
    tasks = sweep_tasks(config)
    _check_manifest(out / "sweep.json", config)
    store = EpisodeStore(out / "episodes.csv", key=("scene_id", "planner"))
    if store.repaired_bytes:
        log(f"cut a truncated last line ({store.repaired_bytes} bytes) from {store.path}")
    done = store.done()
    pending = [t for t in tasks if store.key_of({"scene_id": t.scene_id, "planner": t.planner})
               not in done]
    skipped = len(tasks) - len(pending)
    if skipped:
        log(f"resuming: {skipped} of {len(tasks)} episodes already in {store.path}")
    executor = executor or SerialExecutor()
    run_tasks(executor, run_episode, pending, lambda i, res: store.append(res.row),
              progress=progress, desc="sweep")

    order = {store.key_of({"scene_id": t.scene_id, "planner": t.planner}): i
             for i, t in enumerate(tasks)}
    # Rows of this sweep in task order; rows of earlier, larger sweeps stay in the file after.
    all_rows = store.finalise(lambda r: (order.get(store.key_of(r), len(order)),
                                         store.key_of(r)))
    rows = [r for r in all_rows if store.key_of(r) in order]
    files = {"episodes": store.path, "config": out / "config.json"}
    parquet = write_parquet(out / "episodes.parquet", all_rows, store.columns or [])
    if parquet is not None:
        files["parquet"] = parquet
    summary = summarise(rows, comparisons)
    for name, table_rows in summary.items():
        files[name] = write_rows_csv(out / f"{name}.csv", table_rows)
    groups = ["all"] + sorted({r["group"] for r in summary["rates"]} - {"all"})
    tables = tuple(t for g in groups for t in summary_tables(summary, g))
    md = markdown_document(
        "Monte Carlo sweep", tables,
        preamble=(f"{config.n_scenes} scenes per family × {len(config.families())} families × "
                  f"{len(config.planners)} planners ({', '.join(config.planners)}); base seed "
                  f"{config.base_seed}; step cap "
                  f"{config.max_steps or 'the scenes’ own'}. Compute times are wall-clock and "
                  "vary between runs; every other column is determined by the seed."))
    files["markdown"] = out / "summary.md"
    files["markdown"].write_text(md)
    return SweepResult(rows=rows, files=files, ran=len(pending), skipped=skipped,
                       tables=tables)
