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
  :func:`edwa_opt.metrics.episode_metrics` except the wall-clock ones), appended episode by
  episode so an interrupted sweep resumes where it stopped, then rewritten sorted;
  ``episodes.parquet`` too when pyarrow is installed. It is determined by the seed: two runs
  give byte-identical files whatever the executor or number of workers.
- ``timings.csv``: the key columns and the wall-clock columns
  (:data:`comparisons.episodes.WALL_CLOCK_COLUMNS`), kept apart because they vary between runs
  with the machine's load; ``timing_summary.csv``: their per-planner means.
- ``summary.csv`` (per-planner means and 95 % t intervals over the episodes that reached the
  goal, wall-clock metrics excepted), ``rates.csv`` (success / collision / timeout rates with Wilson intervals),
  ``paired.csv`` (Wilcoxon signed-rank tests of EDWA − DWA and NMPC − EDWA on the scenes both
  solved), each for all scenes together (group ``all``) and per family, and ``summary.md``.
- ``sweep.json``: the settings that define the episodes, with the fully resolved
  configuration of every planner (:func:`edwa_opt.resolve_config`); a rerun into the same
  directory resumes only when these match (a planner may be added), and is refused with the
  first differing keys otherwise, instead of mixing two experiments. ``config.json``: the
  resolved configuration of this run's planners and the preset's name.
"""

from __future__ import annotations

import functools
import json
from dataclasses import asdict, dataclass, field

from edwa_opt.presets import DEFAULT_PRESET, get_preset
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from edwa_opt.errors import ConfigurationError
from edwa_opt.registry import make_config, make_planner
from edwa_opt.validation import require_choice, require_int, require_number

from . import stats
from .episodes import WALL_CLOCK_COLUMNS, EpisodeTask, RandomSceneSpec, run_episode
from .executors import Executor, SerialExecutor, run_tasks
from .results import (EpisodeStore, first_differences, run_configuration, write_config_json,
                      write_parquet, write_rows_csv)
from .tables import Column, Table, markdown_document

__all__ = ["CYLINDER_MODES", "CYLINDER_COLUMNS", "CylinderSweepConfig", "cylinder_planner",
           "run_cylinder_episode",
           "summarise_cylinder_rows", "run_cylinder_sweep",
           "MOTIONS", "SweepConfig", "SweepResult", "scene_seed", "sweep_tasks", "task_order",
           "run_sweep",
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


def task_order(task: EpisodeTask) -> tuple:
    """Sort key of the order episodes are handed to the workers: the longest expected first
    (the NMPC's solver-based planners, then denser and more dynamic scenes), so no worker is
    left alone with a long episode at the end of a sweep while the others idle. Only the
    order of execution changes; the files are sorted by task afterwards."""
    from edwa_opt.registry import planner_spec

    entry = planner_spec(task.planner).entry_point
    solver = isinstance(entry, str) and entry.endswith(":NmpcPlanner")
    scene = task.scene
    n_static, n_moving = ((scene.n_static, scene.n_moving) if isinstance(scene, RandomSceneSpec)
                          else (0, 0))
    return (not solver, -(n_static + n_moving), -n_moving)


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
    means = [r for r in [*summary["summary"], *summary.get("timing_summary", ())]
             if r["group"] == group]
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
    for name in config.planners:  # options a solver rejects (e.g. Fatrop's) fail here, once
        make_planner(name, preset=config.preset or DEFAULT_PRESET,
                     **config.options.get(name, {}))
    _check_manifest(out / "sweep.json", config)
    store = EpisodeStore(out / "episodes.csv", key=("scene_id", "planner"))
    timings = EpisodeStore(out / "timings.csv", key=("scene_id", "planner"))
    for part in (store, timings):
        if part.repaired_bytes:
            log(f"cut a truncated last line ({part.repaired_bytes} bytes) from {part.path}")
    done = store.done()
    pending = [t for t in tasks if store.key_of({"scene_id": t.scene_id, "planner": t.planner})
               not in done]
    skipped = len(tasks) - len(pending)
    if skipped:
        log(f"resuming: {skipped} of {len(tasks)} episodes already in {store.path}")
    executor = executor or SerialExecutor()

    def save(i, res):
        # Wall-clock columns go to timings.csv (written first: a kill between the two appends
        # reruns the episode, and timings.csv keeps its first copy)
        timed = {k: res.row[k] for k in ("scene_id", "planner", *WALL_CLOCK_COLUMNS)
                 if k in res.row}
        timings.append(timed)
        store.append({k: v for k, v in res.row.items() if k not in WALL_CLOCK_COLUMNS})

    pending.sort(key=task_order)   # stable: within a class, the order of sweep_tasks
    run_tasks(executor, run_episode, pending, save, progress=progress, desc="sweep")

    order = {store.key_of({"scene_id": t.scene_id, "planner": t.planner}): i
             for i, t in enumerate(tasks)}
    # Rows of this sweep in task order; rows of earlier, larger sweeps stay in the file after.
    all_rows = store.finalise(lambda r: (order.get(store.key_of(r), len(order)),
                                         store.key_of(r)))
    rows = [r for r in all_rows if store.key_of(r) in order]
    timing_rows = timings.finalise(lambda r: (order.get(timings.key_of(r), len(order)),
                                              timings.key_of(r)))
    by_key = {timings.key_of(r): r for r in timing_rows}
    files = {"episodes": store.path, "timings": timings.path, "config": out / "config.json"}
    parquet = write_parquet(out / "episodes.parquet", all_rows, store.columns or [])
    if parquet is not None:
        files["parquet"] = parquet
    joined = [{**by_key.get(store.key_of(r), {}), **r} for r in rows]
    summary = summarise(joined, comparisons)
    summary["timing_summary"] = [r for r in summary["summary"]
                                 if r["metric"] in WALL_CLOCK_COLUMNS]
    summary["summary"] = [r for r in summary["summary"] if r["metric"] not in WALL_CLOCK_COLUMNS]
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


# ============================================================== the cylinder-field family
from edwa_opt.navigation import NavigationConfig as _NavigationConfig  # noqa: E402

_NAV_DEFAULTS = _NavigationConfig()
CYLINDER_MODES: tuple[str, ...] = ("bare", "global_path")
"""How a planner drives a cylinder field: on its own towards the goal, or following the
global path (:class:`edwa_opt.navigation.PathFollowingPlanner`) of the field's occupancy grid."""
CYLINDER_PRESET = DEFAULT_PRESET
"""The preset the cylinder-field family builds its planners with by default: the library's
:data:`~edwa_opt.presets.DEFAULT_PRESET`, what a user gets from ``make_planner(name)``
(constant-velocity prediction, ``velocity_rule="forward"``, goal approach, the NMPC's
per-stage slots, walls and grid check, recovery and the stuck outcome). The family wraps the
*outermost* planner (the path follower in ``global_path`` mode) in the preset's recovery,
once, so that re-planning re-plans the global path; the preset's stuck criterion ends the
episode. The first version used ``printed-values`` with recovery and stuck rules of its own."""
CYLINDER_COLUMNS: tuple[str, ...] = (
    "seed", "planner", "mode", "outcome", "success", "collision", "stuck", "steps", "time",
    "optimal_time", "score", "recoveries", "min_clearance")


@dataclass(frozen=True, slots=True)
class CylinderSweepConfig:
    """The dense-field benchmark (issue 12 item 7): seeded cylinder fields
    (:func:`edwa_opt.cylinder_fields.cylinder_field`), every planner in every mode, scored by
    the traversal score.

    Parameters
    ----------
    planners : tuple of str
        Registered planner names.
    n_fields : int
        Fields, seeds ``base_seed … base_seed + n_fields − 1`` (≥ 1).
    modes : tuple of str
        From :data:`CYLINDER_MODES`.
    base_seed : int
        ≥ 0.
    preset : str
        The preset the planners are built with (:data:`CYLINDER_PRESET`, the library's
        default); its ``simulation.stuck`` ends an episode as stuck (the default preset's for a
        preset without one, e.g. ``printed-values``) and its plant moves the robot.
    recovery : bool
        Wrap every planner (the outermost: the path follower in ``global_path`` mode) in
        :class:`edwa_opt.recovery.RecoveryPlanner` with the field's walls and the preset's
        :class:`~edwa_opt.recovery.RecoveryConfig` (or the default one, its deadline the
        stuck criterion, for a preset without recovery): its trigger is at most half the
        stuck window and it starts a recovery before the deadline, so a stuck episode has
        had its recovery tried. The planner inside is built bare (no double wrapping).
    reverse_speed : float
        The robot's |v_min|, m/s (≥ 0): 0 is forward-only; a reversing robot lets recovery back
        up.
    cylinders : CylinderFieldConfig
        How the fields are drawn (robot radius, v_max, step cap).
    options : mapping of planner name to mapping of options
        Planner options over the preset's (flat names, as :func:`edwa_opt.make_planner`);
        every planner that has the option gets ``velocity_rule="forward"`` unless set here
        (the reversing robot's velocity term, see :func:`formulations.costs.velocity`; the
        robust preset's value already).
    lookahead : float
        The path follower's carrot distance in ``global_path`` mode, m (> 0); the longest one
        with ``lookahead_time``.
    lookahead_time, min_lookahead : float or None, float
        The path follower's velocity-scaled carrot
        (:attr:`edwa_opt.navigation.NavigationConfig.lookahead_time`):
        ``clip(|v|·lookahead_time, min_lookahead, lookahead)`` ahead; None is the fixed
        ``lookahead``. Defaults 3 s and 0.75 m: 1.5 m ahead at v_max in the open, 0.75 m
        when the speed regulation near obstacles has slowed the robot in a gap, where a
        carrot 1.5 m along the path often lies behind the next sharp corner.
    extend_past_goal : bool
        The path follower's carrot continues straight past the goal
        (:attr:`edwa_opt.navigation.NavigationConfig.extend_past_goal`). Off: the carrot stops
        at the goal, so that near it the local planner is given the goal itself and its goal
        approach (``approach_radius``, on in ``robust``) brings the robot into the tolerance;
        a carrot beyond the goal leads a robot that passes the goal off-centre away from it.
    line_of_sight : bool
        The path follower's line-of-sight carrot
        (:attr:`edwa_opt.navigation.NavigationConfig.line_of_sight`) in ``global_path`` mode.
    clearance_weight, preferred_clearance : float
        The global path's cost near obstacles in ``global_path`` mode
        (:class:`edwa_opt.navigation.NavigationConfig`, whose defaults they are), with the
        field's exact gaps (:meth:`~edwa_opt.navigation.OccupancyGrid.scenario_gaps`, beyond
        the robot's radius + the passage margin); ``clearance_weight=0`` is the shortest path
        on the passage grid (the first version).
    goal_distance : {"carrot", "remaining"}
        The path follower's local goal (:attr:`edwa_opt.navigation.NavigationConfig.goal_distance`).
    """

    planners: tuple[str, ...] = ("dwa", "edwa-error", "nmpc")
    n_fields: int = 50
    modes: tuple[str, ...] = CYLINDER_MODES
    base_seed: int = 0
    preset: str = CYLINDER_PRESET
    recovery: bool = True
    reverse_speed: float = 0.2
    cylinders: Any = None
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    lookahead: float = 1.5
    lookahead_time: float | None = 3.0
    min_lookahead: float = 0.75
    extend_past_goal: bool = False
    line_of_sight: bool = False
    clearance_weight: float = _NAV_DEFAULTS.clearance_weight
    preferred_clearance: float = _NAV_DEFAULTS.preferred_clearance
    goal_distance: str = _NAV_DEFAULTS.goal_distance

    def __post_init__(self) -> None:
        from edwa_opt.cylinder_fields import CylinderFieldConfig

        object.__setattr__(self, "planners", _tuple("planners", self.planners))
        require_int("n_fields", self.n_fields, lo=1)
        modes = _tuple("modes", self.modes)
        for m in modes:
            if m not in CYLINDER_MODES:
                raise ConfigurationError(f"modes must be among {CYLINDER_MODES}, got {m!r}")
        object.__setattr__(self, "modes", modes)
        require_int("base_seed", self.base_seed, lo=0)
        require_number("reverse_speed", self.reverse_speed, lo=0.0, hi=1e3)
        require_number("lookahead", self.lookahead, lo=0.0, lo_open=True, hi=1e3)
        require_number("clearance_weight", self.clearance_weight, lo=0.0, hi=1e6)
        require_number("preferred_clearance", self.preferred_clearance, lo=0.0, lo_open=True,
                       hi=1e6)
        require_choice("goal_distance", self.goal_distance, ("carrot", "remaining"))
        self.navigation()                        # the carrot's options: fail here, by name
        get_preset(self.preset)                                 # unknown preset: fails here
        if self.cylinders is None:
            object.__setattr__(self, "cylinders", CylinderFieldConfig())
        elif not isinstance(self.cylinders, CylinderFieldConfig):
            raise ConfigurationError(f"cylinders must be a CylinderFieldConfig, got "
                                     f"{self.cylinders!r}")
        from edwa_opt.registry import planner_spec

        given = {str(k): dict(v) for k, v in dict(self.options).items()}
        unused = sorted(set(given) - set(self.planners))
        if unused:
            raise ConfigurationError(f"options given for planner(s) {unused} not in the sweep")
        opts = {}
        for name in self.planners:
            rule = {"velocity_rule": "forward"} \
                if "velocity_rule" in planner_spec(name).option_names() else {}
            opts[name] = {**rule, **given.get(name, {})}
            make_config(name, self.preset, **opts[name])   # unknown name/option: fail now
        object.__setattr__(self, "options", opts)

    def navigation(self) -> "_NavigationConfig":
        """The path follower's configuration in ``global_path`` mode, from this sweep's carrot
        and global-path fields (the rest :class:`~edwa_opt.navigation.NavigationConfig`'s
        defaults)."""
        return _NavigationConfig(
            lookahead=self.lookahead, lookahead_time=self.lookahead_time,
            min_lookahead=self.min_lookahead, extend_past_goal=self.extend_past_goal,
            line_of_sight=self.line_of_sight, clearance_weight=self.clearance_weight,
            preferred_clearance=self.preferred_clearance, goal_distance=self.goal_distance)

    def robot(self):
        """The field's robot: the preset's turn rate and accelerations, the field's radius and
        v_max, reversing at ``reverse_speed``."""
        return get_preset(self.preset).robot.replace(
            v_min=-self.reverse_speed, v_max=self.cylinders.v_max,
            radius=self.cylinders.robot_radius)

    def tasks(self) -> list[tuple]:
        """(seed, planner, mode, config) of every episode, field by field."""
        return [(self.base_seed + i, p, m, self) for i in range(self.n_fields)
                for p in self.planners for m in self.modes]


@functools.lru_cache(maxsize=4)
def _cylinder_field(seed: int, config):
    # the tasks run field by field: each process draws a field once for all its episodes
    from edwa_opt.cylinder_fields import cylinder_field, field_optimal_time, passage_grid

    scene = cylinder_field(seed, config)
    return scene, field_optimal_time(scene, config), passage_grid(scene, config)


def cylinder_planner(name: str, mode: str, config: "CylinderSweepConfig", scene, grid):
    """The planner one cylinder-field episode runs: ``name`` built bare under
    ``config.preset``, in ``global_path`` mode inside a path follower on ``grid`` (the
    field's :func:`~edwa_opt.cylinder_fields.passage_grid`), and with ``config.recovery``
    wrapped once, outermost, in the preset's recovery (the default one, its deadline the
    stuck criterion, for a preset without recovery). Returns (planner, stuck criterion)."""
    from edwa_opt.navigation import GlobalPlanner
    from edwa_opt.navigation import PathFollowingPlanner
    from edwa_opt.recovery import RecoveryConfig, RecoveryPlanner

    robot = config.robot()
    preset = get_preset(config.preset)
    # bare here: the recovery wraps the outermost planner below, once
    planner = make_planner(name, robot=robot, preset=preset, recovery=False,
                           **config.options.get(name, {}))
    if mode == "global_path":
        # the grid that accepted the field (every point of a free cell keeps the robot's
        # radius + the passage margin), so the global path keeps the planners' margin; its
        # cost near obstacles from the exact gaps beyond that margin
        nav = config.navigation()
        gaps = None
        if nav.clearance_weight > 0:
            c = config.cylinders
            gaps = grid.scenario_gaps(scene, c.robot_radius + c.passage_margin)
        gp = GlobalPlanner(grid, 0.0, margin=0.0, clearance_weight=nav.clearance_weight,
                           preferred_clearance=nav.preferred_clearance, gap_field=gaps)
        planner = PathFollowingPlanner(planner, gp, nav)
    stuck = preset.simulation.stuck or get_preset(DEFAULT_PRESET).simulation.stuck
    if config.recovery:
        planner = RecoveryPlanner(planner, preset.recovery or RecoveryConfig(deadline=stuck),
                                  walls=scene.wall_array, robot=robot)
    return planner, stuck


def run_cylinder_episode(task) -> dict:
    """One cylinder-field episode (spawn-safe, top-level): the row of
    :data:`CYLINDER_COLUMNS`."""
    from edwa_opt.cylinder_fields import traversal_score
    from edwa_opt.simulator import simulate

    seed, name, mode, c = task
    scene, ot, grid = _cylinder_field(seed, c.cylinders)
    planner, stuck = cylinder_planner(name, mode, c, scene, grid)
    log = simulate(planner, scene, c.robot(), plant=get_preset(c.preset).simulation.plant,
                   stuck=stuck)
    t = float(log.times[-1])
    return {"seed": seed, "planner": name, "mode": mode, "outcome": log.outcome,
            "success": int(log.success), "collision": int(log.outcome == "collision"),
            "stuck": int(log.outcome == "stuck"), "steps": log.n_steps, "time": t,
            "optimal_time": ot, "score": traversal_score(log.success, t, ot),
            "recoveries": len(getattr(planner, "history", ())),
            "min_clearance": float(log.clearance.min()) if log.n_steps else float("nan")}


def summarise_cylinder_rows(rows: Sequence[Mapping]) -> list[dict]:
    """Per (planner, mode): fields, success / collision / stuck rates, mean time of the
    successes, mean traversal score, and how many stuck episodes had a recovery tried."""
    out = []
    keys = sorted({(r["planner"], r["mode"]) for r in rows})
    for planner, mode in keys:
        sel = [r for r in rows if r["planner"] == planner and r["mode"] == mode]
        n = len(sel)
        ok = [float(r["time"]) for r in sel if int(r["success"])]
        stuck = [r for r in sel if int(r["stuck"])]
        out.append({"planner": planner, "mode": mode, "fields": n,
                    "success": sum(int(r["success"]) for r in sel) / n,
                    "collision": sum(int(r["collision"]) for r in sel) / n,
                    "stuck": len(stuck) / n,
                    "time_success": float(np.mean(ok)) if ok else float("nan"),
                    "score": float(np.mean([float(r["score"]) for r in sel])),
                    "stuck_with_recovery": sum(int(r["recoveries"]) > 0 for r in stuck)})
    return out


def run_cylinder_sweep(config: CylinderSweepConfig, out=None,
                       executor: Executor | None = None, *,
                       progress: bool = False) -> tuple[list[dict], list[dict]]:
    """Run the cylinder-field family; returns (rows, summary) and, with ``out``, writes
    ``cylinder_episodes.csv`` and ``cylinder_summary.md`` there.

    ``progress`` shows a progress bar with rate and ETA on stderr (only on a terminal)."""
    import csv

    executor = SerialExecutor() if executor is None else executor
    found: list[dict] = []
    run_tasks(executor, run_cylinder_episode, config.tasks(),
              lambda _, row: found.append(row), progress=progress, desc="cylinders")
    rows = sorted(found, key=lambda r: (r["seed"], r["planner"], r["mode"]))
    summary = summarise_cylinder_rows(rows)
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "cylinder_episodes.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=CYLINDER_COLUMNS)
            w.writeheader()
            w.writerows(rows)
        lines = ["| planner | mode | fields | success | collision | stuck | time (s) | score "
                 "| stuck with recovery tried |", "|---|---|---|---|---|---|---|---|---|"]
        lines += [f"| {s['planner']} | {s['mode']} | {s['fields']} | {s['success']:.0%} | "
                  f"{s['collision']:.0%} | {s['stuck']:.0%} | {s['time_success']:.1f} | "
                  f"{s['score']:.3f} | {s['stuck_with_recovery']} |" for s in summary]
        (out / "cylinder_summary.md").write_text("\n".join(lines) + "\n")
    return rows, summary
