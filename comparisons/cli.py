"""The ``edwa-opt`` command line: ``paper``, ``run``, ``sweep``, ``cylinders``, ``bench`` and
``list``.

Every subcommand has ``--help`` and defaults that work with no arguments. Invalid input (an
unknown planner or fixture, a malformed scenario file, a negative count, an option outside its
range) ends the command with exit status 2 and a one-line message on stderr, never a
traceback; an interrupt (Ctrl-C) ends it with status 130 after the finished episodes are saved.

Examples
--------
::

    edwa-opt paper                                   # Tables 1-2, eq. 15, Figures 4-7, claims
    edwa-opt paper -K 50                             # the claims on 50 scenes per preset
    edwa-opt run --preset paper --planner edwa --scenario program_scene_1
    edwa-opt run --planner edwa --scenario paper_scene_2   # the library default: robust
    edwa-opt run --preset printed-values --planner edwa --scenario paper_scene_2
    edwa-opt run --planner dwa --scenario my_scene.toml --set dv=0.02
    edwa-opt sweep -K 30 --densities 10,20,30 --workers 2
    edwa-opt sweep --scheduler tcp://10.0.0.5:8786   # on a Dask cluster
    edwa-opt cylinders -K 20 --modes global_path --workers 2
    edwa-opt bench --quick
"""

from __future__ import annotations

import argparse
import ast
import importlib
import inspect
import os
import sys
import time
from pathlib import Path
from typing import Sequence

from .tables import TEXT_WIDTH
from edwa_opt.errors import (ConfigurationError, InputError, OptionalDependencyError,
                             PathPlanningError, ScenarioFileError, UnknownNameError)

__all__ = ["main", "build_parser", "parse_options", "load_scene"]

USER_ERRORS = (ConfigurationError, UnknownNameError, ScenarioFileError, InputError,
               OptionalDependencyError, PathPlanningError)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block) and exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


class _TopParser(_Parser):
    """The top-level parser: an unknown option such as ``--bogus`` or a missing COMMAND comes
    with the usage line (argparse's own form); an invalid COMMAND keeps the one-line error,
    which lists the valid ones already."""

    def error(self, message: str):  # noqa: D401 - argparse API
        if "invalid choice" not in message:
            self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")

    def parse_known_args(self, args=None, namespace=None):
        # argparse reports a missing subcommand before unknown options, so `edwa-opt --bogus`
        # said only "COMMAND required"; name the unrecognised option first.
        argv = list(sys.argv[1:] if args is None else args)
        commands = self._subparsers._group_actions[0].choices if self._subparsers else {}
        head = []
        for item in argv:
            if item in commands:
                break
            head.append(item)
        unknown = [a for a in head if a.startswith("-") and a not in ("-h", "--help")]
        if unknown:
            self.error(f"unrecognized arguments: {' '.join(unknown)}")
        return super().parse_known_args(args, namespace)


def _out_dir(text: str) -> str:
    """An output directory that exists or can be created: not below a regular file, and its
    nearest existing ancestor writable (argparse then gives a one-line error, exit 2)."""
    path = Path(text)
    for parent in (path, *path.parents):
        if parent.exists():
            if not parent.is_dir():
                raise argparse.ArgumentTypeError(
                    f"{text!r}: {parent} is a regular file, not a directory")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise argparse.ArgumentTypeError(f"{text!r}: {parent} is not writable")
            break
    return text


class _Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows a default only when it says something (not None, False, [] or already told)."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        if d is None or d is False or d == [] or d is argparse.SUPPRESS or "default" in text:
            return text
        return super()._get_help_string(action)


def _int_at_least(lo: int):
    """An argparse type: an integer ≥ ``lo``, with a one-line message otherwise."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {text!r}") from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {value}")
        return value
    return parse


_positive_int = _int_at_least(1)
_nonnegative_int = _int_at_least(0)


def _names(text: str) -> tuple[str, ...]:
    names = tuple(s.strip() for s in text.split(",") if s.strip())
    if not names:
        raise argparse.ArgumentTypeError("expected a comma-separated list of names")
    return names


def _ints(text: str) -> tuple[int, ...]:
    return tuple(_positive_int(s) for s in _names(text))


def _optional_float(text: str) -> float | None:
    if text.strip().lower() == "none":
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or 'none', got {text!r}") from None


def _value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text  # a bare word such as a reading name ("paper", "error")


def parse_options(items: Sequence[str], planners: Sequence[str], *,
                  allow_bare: bool = False) -> dict[str, dict]:
    """Parse ``--set`` items ``PLANNER.OPTION=VALUE`` (or ``OPTION=VALUE`` when ``allow_bare``
    and there is one planner) into ``{planner: {option: value}}``; values are Python literals
    or bare words.

    Raises
    ------
    ConfigurationError
        For an item without ``=`` or naming a planner that is not being run.
    """
    out: dict[str, dict] = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ConfigurationError(f"--set expects PLANNER.OPTION=VALUE, got {item!r}")
        planner, dot, option = key.rpartition(".")
        if not dot:
            if not (allow_bare and len(planners) == 1):
                raise ConfigurationError(f"--set {item!r}: name the planner, as in "
                                         f"{planners[0]}.{key}={text}")
            planner = planners[0]
        if planner not in planners:
            raise ConfigurationError(f"--set {item!r}: planner {planner!r} is not being run "
                                     f"({', '.join(planners)})")
        out.setdefault(planner, {})[option] = _value(text)
    return out


def load_scene(text: str):
    """A fixture name, or the path of a scenario file (``.toml`` or ``.json``)."""
    from edwa_opt.fixtures import FIXTURES, get_fixture
    from edwa_opt.scenario import load_scenario

    if text in FIXTURES or not Path(text).suffix:
        return get_fixture(text)
    return load_scenario(text)


def _executor(args):
    from .executors import make_executor

    return make_executor(args.workers, args.scheduler, args.start_method)


def _add_execution(p: argparse.ArgumentParser, default_workers: int = 1) -> None:
    g = p.add_argument_group("execution")
    g.add_argument("--workers", type=_positive_int, default=default_workers, metavar="N",
                   help="local worker processes (1 runs in-process)")
    g.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on the Dask distributed scheduler at ADDRESS, e.g. "
                        "tcp://host:8786 (needs the [dask] extra); overrides --workers")
    g.add_argument("--start-method", choices=("spawn", "forkserver"), default=None,
                   help="how local workers start: forkserver (default on Linux: the numerical "
                        "stack imported once, workers forked) or spawn (each worker imports it, "
                        "~1.7 CPU s; the default elsewhere)")
    g.add_argument("--no-progress", action="store_true", help="hide the progress bar (it is "
                   "shown on stderr only when stderr is a terminal)")


def _add_wide(p: argparse.ArgumentParser) -> None:
    p.add_argument("--wide", action="store_true", help=f"print every table column (tables "
                   f"fit {TEXT_WIDTH} characters by default; the files hold every column)")


def _add_planners(p: argparse.ArgumentParser, default: Sequence[str]) -> None:
    p.add_argument("--planners", type=_names, default=",".join(default),
                   help="comma-separated planner names")


def _add_set(p: argparse.ArgumentParser, metavar: str = "PLANNER.OPTION=VALUE") -> None:
    p.add_argument("--set", action="append", default=[], metavar=metavar,
                   help="planner option (repeatable)")


def _width(args) -> int | None:
    return None if getattr(args, "wide", False) else TEXT_WIDTH


def _say(*parts) -> None:
    print(*parts, flush=True)


def _say_wrapped(text: str, args) -> None:
    """A long message wrapped to the table width (unless --wide)."""
    import textwrap

    width = _width(args)
    _say(text if width is None else textwrap.fill(text, width, subsequent_indent="  ",
                                                  break_on_hyphens=False))


# -- paper ----------------------------------------------------------------------------------
def _cmd_paper(args) -> int:
    from .paper import PaperConfig, paper_verdict, run_paper

    options = parse_options(args.set, tuple(dict.fromkeys(args.planners
                                                          + args.population_planners)))
    config = PaperConfig(planners=args.planners, scenes=args.scenes, max_steps=args.max_steps,
                         options=options, figures=not args.no_figures, baseline=args.baseline,
                         presets=args.preset, n_scenes=args.n_scenes,
                         population_planners=args.population_planners, seed=args.seed)
    t0 = time.perf_counter()
    with _executor(args) as ex:
        result = run_paper(config, args.out, ex, progress=not args.no_progress)
    for table in result.tables:
        _say(table.to_text(_width(args)))
        _say()
    for line in result.explanations:
        _say_wrapped(line, args)
    if result.explanations:
        _say()
    from .paper import claim_lines

    for line in claim_lines(result.claims):
        _say_wrapped(line, args)
    _say_wrapped(f"wrote {len(result.files)} files to {Path(args.out)}/ "
                 f"({', '.join(sorted(p.name for p in result.files.values()))}) "
                 f"in {time.perf_counter() - t0:.1f} s", args)
    _say_wrapped(paper_verdict(result), args)
    return 0


# -- run ------------------------------------------------------------------------------------
def _cmd_run(args) -> int:
    from edwa_opt.metrics import METRICS
    from edwa_opt.navigation.fixtures import NAVIGATION_FIXTURES

    from .episodes import EpisodeTask, run_episode

    if args.scenario in NAVIGATION_FIXTURES:
        return _cmd_run_navigation(args)

    scenario = load_scene(args.scenario)
    options = parse_options(args.set, (args.planner,), allow_bare=True).get(args.planner, {})
    from edwa_opt.registry import make_config

    make_config(args.planner, args.preset, **options)   # bad preset or option: fail now
    task = EpisodeTask(scene_id=scenario.name, planner=args.planner, scene=scenario,
                       options=tuple(sorted(options.items())), max_steps=args.max_steps,
                       keep_log=True, record_predictions=not args.no_gif, preset=args.preset)
    with _step_bar(args, args.max_steps or scenario.max_steps) as observer:
        result = run_episode(task, observer=observer)
    row = {k: v for k, v in result.row.items() if k != "scene_id"}  # scene_id == scenario
    width = max(len(k) for k in row)
    for key, value in row.items():
        unit = METRICS.get(key, "")
        text = f"{value:.6g}" if isinstance(value, float) else str(value)
        _say(f"{key:<{width}}  {text:<14}  {unit}".rstrip())
    if args.no_plots:
        return 0
    from edwa_opt.export import export_episode
    from edwa_opt.plotting import animate_episode, save_figure

    from .figures import run_figure

    from .results import write_config_json

    # Every file of the run goes into `out` under one stem (the resolved configuration too).
    out = Path(args.out)
    stem = f"{scenario.name}_{args.planner}"
    for path in export_episode(result.log, out, stem=stem, metrics=row).values():
        _say(f"wrote {path}")
    png = save_figure(run_figure(scenario, result.log), out / f"{stem}.png")
    _say(f"wrote {png}")
    config = write_config_json(out / "config.json", {
        "preset": result.log.config.get("preset", args.preset),
        "planners": {args.planner: result.log.config}})
    _say(f"wrote {config}")
    if not args.no_gif:
        gif = out / f"{stem}.gif"
        animate_episode(result.log, scenario, gif, max_frames=args.frames)
        _say(f"wrote {gif}")
    return 0


class _step_bar:
    """A progress bar over the control steps of one episode (on stderr, only on a terminal):
    a context manager giving the simulator's observer, which counts the steps."""

    def __init__(self, args, total: int):
        from tqdm.auto import tqdm

        self.bar = tqdm(total=total, desc="run", unit="step", leave=False,
                        disable=True if args.no_progress else None)

    def __enter__(self):
        from edwa_opt.simulator import observe

        def observer(scenario, state, t):
            self.bar.update(1)
            return observe(scenario, state, t)
        return observer

    def __exit__(self, *exc):
        self.bar.close()


# -- run: navigation experiments (global path + local planner, the paper's Section 5) --------
def _cmd_run_navigation(args) -> int:
    from edwa_opt.metrics import METRICS
    from edwa_opt.navigation import navigate
    from edwa_opt.navigation.metrics import NAVIGATION_METRICS, navigation_metrics

    options = parse_options(args.set, (args.planner,), allow_bare=True).get(args.planner, {})
    result = navigate(args.planner, args.scenario, max_steps=args.max_steps,
                      record_predictions=not args.no_gif, **options)
    row = navigation_metrics(result)
    units = {**METRICS, **NAVIGATION_METRICS}
    width = max(len(k) for k in row)
    for key, value in row.items():
        text = f"{value:.6g}" if isinstance(value, float) else str(value)
        _say(f"{key:<{width}}  {text:<14}  {units.get(key, '')}".rstrip())
    if args.no_plots:
        return 0
    from edwa_opt.export import export_episode
    from edwa_opt.navigation.fixtures import get_navigation_fixture
    from edwa_opt.plotting import animate_episode, save_figure

    from .section5 import map_background, section5_figure

    out, stem = Path(args.out), f"{args.scenario}_{args.planner}"
    for path in export_episode(result.log, out, stem=stem, metrics=row, units=units).values():
        _say(f"wrote {path}")
    png = save_figure(section5_figure(args.scenario, {args.planner: result}), out / f"{stem}.png")
    _say(f"wrote {png}")
    if not args.no_gif:
        exp = get_navigation_fixture(args.scenario)
        gif = out / f"{stem}.gif"
        animate_episode(result.log, exp.scenario, gif, max_frames=args.frames,
                        background=map_background(args.scenario), bounds=exp.grid.bounds)
        _say(f"wrote {gif}")
    return 0


# -- sweep ----------------------------------------------------------------------------------
def _cmd_sweep(args) -> int:
    from .sweep import SweepConfig, run_sweep

    config = SweepConfig(planners=args.planners, n_scenes=args.n_scenes,
                         densities=args.densities, motions=args.motions,
                         moving_fraction=args.moving_fraction, base_seed=args.seed,
                         max_steps=args.max_steps, options=parse_options(args.set, args.planners),
                         preset=args.preset)
    t0 = time.perf_counter()
    with _executor(args) as ex:
        _say(f"sweep: {config.n_scenes} scenes × {len(config.families())} families × "
             f"{len(config.planners)} planners on {ex.description}")
        result = run_sweep(config, args.out, ex, progress=not args.no_progress, log=_say,
                           comparisons=_comparisons(args.compare, config.planners))
    for table in result.tables[:3]:  # all scenes; the per-family tables are in summary.md
        _say(table.to_text(_width(args)))
        _say()
    _say_wrapped(f"ran {result.ran} episodes, skipped {result.skipped} already done, in "
                 f"{time.perf_counter() - t0:.1f} s; results in {Path(args.out)}/ "
                 f"({', '.join(sorted(p.name for p in result.files.values()))})", args)
    return 0


def _comparisons(items, planners) -> tuple[tuple[str, str], ...]:
    from .stats import DEFAULT_COMPARISONS

    if not items:
        return DEFAULT_COMPARISONS
    pairs = []
    for item in items:
        planner, sep, baseline = item.partition(":")
        if not sep or not planner or not baseline:
            raise ConfigurationError(f"--compare expects PLANNER:BASELINE, got {item!r}")
        for name in (planner, baseline):
            if name not in planners:
                raise ConfigurationError(f"--compare {item!r}: planner {name!r} is not in the "
                                         f"sweep ({', '.join(planners)})")
        pairs.append((planner, baseline))
    return tuple(pairs)


# -- cylinders ------------------------------------------------------------------------------
def _cmd_cylinders(args) -> int:
    from .sweep import CylinderSweepConfig, run_cylinder_sweep
    from .tables import Column, Table

    config = CylinderSweepConfig(planners=args.planners, n_fields=args.n_fields,
                                 modes=args.modes, base_seed=args.seed, preset=args.preset,
                                 recovery=not args.no_recovery,
                                 reverse_speed=args.reverse_speed,
                                 options=parse_options(args.set, args.planners),
                                 lookahead=args.lookahead, lookahead_time=args.lookahead_time,
                                 min_lookahead=args.min_lookahead,
                                 extend_past_goal=args.extend_past_goal)
    t0 = time.perf_counter()
    with _executor(args) as ex:
        _say(f"cylinders: {config.n_fields} fields × {len(config.planners)} planners × "
             f"{len(config.modes)} modes under {config.preset} on {ex.description}")
        _, summary = run_cylinder_sweep(config, args.out, ex, progress=not args.no_progress)
    table = Table(
        f"Cylinder fields, seeds {config.base_seed}-{config.base_seed + config.n_fields - 1} "
        f"({config.preset})",
        (Column("planner", "planner"), Column("mode", "mode"), Column("fields", "fields", "d"),
         Column("success", "success", ".0%"), Column("collision", "collision", ".0%"),
         Column("stuck", "stuck", ".0%"), Column("time_success", "time (s)", ".1f"),
         Column("score", "score", ".3f"),
         Column("stuck_with_recovery", "stuck, recovery tried", "d", detail=True)),
        tuple(summary), note="time: mean over the successes; score: success · OT / "
        "clip(T, 2·OT, 8·OT), OT the shortest path's length over v_max")
    _say(table.to_text(_width(args)))
    _say_wrapped(f"ran {len(config.tasks())} episodes in {time.perf_counter() - t0:.1f} s; "
                 f"results in {Path(args.out)}/ (cylinder_episodes.csv, cylinder_summary.md)",
                 args)
    return 0


# -- bench ----------------------------------------------------------------------------------
BENCH_MODULES = ("comparisons.bench_window", "comparisons.bench_nmpc")
BENCH_LEADING_COLUMNS = ("benchmark", "case", "planner", "solver", "scene", "obstacles",
                         "samples", "horizon_steps", "steps", "outcome", "median_ms", "p95_ms",
                         "max_ms", "cpu_median_ms", "cpu_p95_ms")


def _call_run(module, quick: bool, progress: bool = True):
    run = module.run
    params = inspect.signature(run).parameters
    kwargs = {"quick": quick} if "quick" in params else {}
    if "progress" in params:   # a benchmark's own progress line (bench_nmpc's steps)
        kwargs["progress"] = progress
    return run(**kwargs)


def _cmd_bench(args) -> int:
    from .tables import Column, Table

    from tqdm.auto import tqdm

    rows, missing = [], []
    bar = tqdm(BENCH_MODULES, desc="bench", unit="benchmark",
               disable=True if args.no_progress else None)
    for name in bar:
        bar.set_postfix_str(name.rpartition(".")[2])
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            missing.append(name)
            continue
        result = _call_run(module, args.quick, not args.no_progress)
        for row in (result if isinstance(result, list) else list(result)):
            rows.append({"benchmark": name.rpartition(".")[2].removeprefix("bench_"),
                         **dict(row)})
    if not rows:
        raise ConfigurationError(f"no benchmark module is installed ({', '.join(missing)})")
    # The columns the benchmarks share first, then each one's own.
    found = list(dict.fromkeys(k for r in rows for k in r))
    keys = [k for k in BENCH_LEADING_COLUMNS if k in found]
    keys += [k for k in found if k not in keys]
    numeric = {k for k in keys if all(isinstance(r.get(k), (int, float)) or r.get(k) is None
                                      for r in rows) and k != "benchmark"}
    table = Table("Per-step compute time benchmarks" + (" (quick)" if args.quick else ""),
                  tuple(Column(k, k, ".4g" if k in numeric else "") for k in keys), tuple(rows),
                  note=("not installed: " + ", ".join(missing)) if missing else "")
    _say(table.to_text(_width(args)))
    out = Path(args.out)
    path = table.write_csv(out / "bench.csv")
    (out / "bench.md").write_text(table.to_markdown() + "\n")
    _say(f"wrote {path} and {out / 'bench.md'}")
    return 0


# -- list -----------------------------------------------------------------------------------
def _cmd_list(args) -> int:
    from edwa_opt.fixtures import FIXTURES
    from edwa_opt.presets import available_presets, get_preset
    from edwa_opt.registry import available_planners, planner_spec

    if args.options:
        from edwa_opt.option_docs import format_options

        _say(format_options(args.options, args.preset, width=TEXT_WIDTH))
        return 0
    _say("planners (options of one: edwa-opt list --options PLANNER):")
    for name in available_planners():
        _say(f"  {name:<14} {planner_spec(name).description}")
    _say("presets (every default, with its reason: edwa_opt.get_preset(name).describe()):")
    for name in available_presets():
        _say(f"  {name:<14} {get_preset(name).description}")
    _say("fixtures:")
    for name, factory in FIXTURES.items():
        doc = (factory.__doc__ or "").strip().splitlines()[0]
        _say(f"  {name:<14} {doc}")
    from edwa_opt.navigation.fixtures import NAVIGATION_FIXTURES

    _say("navigation fixtures (global path + local planner, for run --scenario):")
    for name, factory in NAVIGATION_FIXTURES.items():
        _say(f"  {name}: {(factory.__doc__ or '').strip().splitlines()[0]}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``edwa-opt`` (exposed for documentation and tests)."""
    from edwa_opt.fixtures import PROGRAM_SEED
    from edwa_opt.presets import DEFAULT_PRESET

    from .paper import (DEFAULT_N_SCENES, PAPER_DEFAULT_PLANNERS, PAPER_DEFAULT_SCENES,
                        PAPER_PRESETS, POPULATION_PLANNERS)
    from .sweep import MOTIONS, SweepConfig

    parser = _TopParser(prog="edwa-opt", description="DWA, EDWA and NMPC local planners compared "
                     "on equal footing: the paper's experiment, single runs, Monte Carlo sweeps "
                     "and timing benchmarks.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    fmt = _Formatter

    p = sub.add_parser("paper", formatter_class=fmt, help="the paper's Tables 1-2, eq. 15 and "
                       "Figures 4-7 on its two scenes, and its claims tested on K scenes",
                       description="Under each preset (the paper's program, then Section 4's "
                       "numbers read as values): every planner on the paper's two scenes, "
                       "Table 1 (σ(ω), running time), eq. 15's ξ over DWA and Table 2 (dramatic "
                       "changes, two counting rules) beside the paper's values; then DWA, EDWA "
                       "and edwa-error on K seeded scenes of the program's population, with the "
                       "paper's claims tested paired per scene. Writes CSV, Markdown and "
                       "Figures 4-7.")
    _add_planners(p, PAPER_DEFAULT_PLANNERS)
    p.add_argument("--scenes", type=_names, default=",".join(PAPER_DEFAULT_SCENES),
                   help="comma-separated fixture names")
    p.add_argument("--preset", type=_names, default=",".join(PAPER_PRESETS),
                   help="comma-separated presets, each a full run (edwa-opt list)")
    p.add_argument("-K", "--n-scenes", type=_nonnegative_int, default=DEFAULT_N_SCENES,
                   help="scenes of the program's population per preset (0 skips them)")
    p.add_argument("--population-planners", type=_names, default=",".join(POPULATION_PLANNERS),
                   help="planners compared on the population")
    p.add_argument("--seed", type=_nonnegative_int, default=PROGRAM_SEED,
                   help="root seed of the population")
    p.add_argument("--baseline", default=None,
                   help="σ1 of eq. 15 (default dwa if run, else the first planner)")
    p.add_argument("--max-steps", type=_positive_int, default=None,
                   help="step cap per episode (default: the fixtures' own, 1500)")
    _add_set(p)
    p.add_argument("--no-figures", action="store_true", help="skip Figures 4-7")
    p.add_argument("--out", type=_out_dir, default="results/paper", help="output directory")
    _add_wide(p)
    _add_execution(p)
    p.set_defaults(func=_cmd_paper)

    p = sub.add_parser("run", formatter_class=fmt, help="one planner on one scenario",
                       description="Run one planner on a fixture or a scenario file, print "
                       "every metric, and write the trajectory plot and an animated GIF.")
    p.add_argument("--planner", default="edwa", help="planner name (edwa-opt list)")
    p.add_argument("--preset", default=DEFAULT_PRESET, help="preset of the planner's defaults, "
                   "its recovery, the plant and the stuck criterion (default: the library's, "
                   "robust; paper: the program's, with its Euler plant, no recovery)")
    p.add_argument("--scenario", default="paper_scene_1",
                   help="fixture name, navigation fixture name (edwa-opt list) or "
                        "scenario file (.toml or .json)")
    p.add_argument("--max-steps", type=_positive_int, default=None,
                   help="step cap (default: the scenario's own)")
    _add_set(p, "OPTION=VALUE")
    p.add_argument("--frames", type=_positive_int, default=60, help="frames of the GIF")
    p.add_argument("--no-gif", action="store_true", help="skip the animated GIF")
    p.add_argument("--no-plots", action="store_true", help="write no file at all")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar (it is "
                   "shown on stderr only when stderr is a terminal)")
    p.add_argument("--out", type=_out_dir, default="results/run", help="output directory")
    p.set_defaults(func=_cmd_run)

    d = SweepConfig.__dataclass_fields__
    p = sub.add_parser("sweep", formatter_class=fmt, help="Monte Carlo comparison on seeded "
                       "random scenes, with statistics",
                       description="K seeded random scenes per (density, motion) family, every "
                       "planner on every scene; one CSV row per episode, per-planner means with "
                       "95% t intervals, Wilson intervals for outcome rates, paired Wilcoxon "
                       "tests. Resumable: rerun the same command after an interrupt.")
    _add_planners(p, d["planners"].default)
    p.add_argument("-K", "--n-scenes", type=_positive_int, default=d["n_scenes"].default,
                   help="scenes per family")
    p.add_argument("--densities", type=_ints, default=",".join(map(str, d["densities"].default)),
                   help="comma-separated numbers of obstacles per scene")
    p.add_argument("--motions", type=_names, default=",".join(d["motions"].default),
                   help=f"comma-separated families among {', '.join(MOTIONS)}")
    p.add_argument("--moving-fraction", type=float, default=d["moving_fraction"].default,
                   help="share of a moving family's obstacles that move")
    p.add_argument("--seed", type=_nonnegative_int, default=d["base_seed"].default,
                   help="base seed of every scene")
    p.add_argument("--max-steps", type=_positive_int, default=None,
                   help="step cap per episode (default: the scenes' own, 1500)")
    _add_set(p)
    p.add_argument("--preset", default=DEFAULT_PRESET, help="preset of every planner's "
                   "defaults, their recovery, the plant and the stuck criterion (default: the "
                   "library's, robust)")
    p.add_argument("--compare", action="append", default=[], metavar="PLANNER:BASELINE",
                   help="paired Wilcoxon test of PLANNER − BASELINE (repeatable; default "
                        "edwa:dwa and nmpc:edwa)")
    p.add_argument("--out", type=_out_dir, default="results/sweep",
                   help="output directory (resumed if it "
                   "holds a sweep with the same settings)")
    _add_wide(p)
    _add_execution(p, default_workers=1)
    p.set_defaults(func=_cmd_sweep)

    from .sweep import CYLINDER_MODES, CylinderSweepConfig

    d = CylinderSweepConfig.__dataclass_fields__
    p = sub.add_parser("cylinders", formatter_class=fmt, help="the dense cylinder-field "
                       "benchmark: success, collision, stuck, time and traversal score",
                       description="Seeded cylinder fields (edwa_opt.cylinder_fields: small "
                       "cylinders on a jittered lattice, walled on three sides, start and goal "
                       "about 10 m apart), every planner bare and following the global path, "
                       "under a preset with its recovery and stuck criterion. Writes "
                       "cylinder_episodes.csv and cylinder_summary.md.")
    _add_planners(p, d["planners"].default)
    p.add_argument("-K", "--n-fields", type=_positive_int, default=d["n_fields"].default,
                   help="fields (seeds SEED … SEED + K − 1)")
    p.add_argument("--modes", type=_names, default=",".join(CYLINDER_MODES),
                   help=f"comma-separated modes among {', '.join(CYLINDER_MODES)}")
    p.add_argument("--seed", type=_nonnegative_int, default=d["base_seed"].default,
                   help="first field's seed")
    p.add_argument("--preset", default=d["preset"].default, help="preset of the planners, "
                   "their recovery, the plant and the stuck criterion (default: the library's, "
                   "robust)")
    p.add_argument("--reverse-speed", type=float, default=d["reverse_speed"].default,
                   help="the robot's |v_min|, m/s (0: forward-only)")
    p.add_argument("--lookahead", type=float, default=d["lookahead"].default,
                   help="the path follower's carrot distance in global_path mode, m (the "
                   "longest, with --lookahead-time)")
    p.add_argument("--lookahead-time", type=_optional_float,
                   default=d["lookahead_time"].default, metavar="T",
                   help="velocity-scaled carrot: clip(|v|·T, --min-lookahead, --lookahead) "
                   "ahead; 'none': the fixed --lookahead")
    p.add_argument("--min-lookahead", type=float, default=d["min_lookahead"].default,
                   help="the shortest velocity-scaled carrot distance, m")
    p.add_argument("--extend-past-goal", action=argparse.BooleanOptionalAction,
                   default=d["extend_past_goal"].default,
                   help="the carrot continues straight past the goal (else it stops there and "
                   "the planner's goal approach takes over)")
    p.add_argument("--no-recovery", action="store_true",
                   help="no recovery wrapper (the stuck criterion still ends episodes)")
    _add_set(p)
    p.add_argument("--out", type=_out_dir, default="results/cylinders",
                   help="output directory")
    _add_wide(p)
    _add_execution(p, default_workers=1)
    p.set_defaults(func=_cmd_cylinders)

    p = sub.add_parser("bench", formatter_class=fmt, help="per-step compute time of the window "
                       "search and the NMPC, in one table",
                       description="Run the window-search and NMPC timing benchmarks "
                       "(comparisons.bench_window, comparisons.bench_nmpc) and print one table.")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke test)")
    p.add_argument("--out", type=_out_dir, default="results/bench", help="output directory")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar (it is "
                   "shown on stderr only when stderr is a terminal)")
    _add_wide(p)
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("list", formatter_class=fmt, help="registered planners (plugins "
                       "included), presets and fixtures; or one planner's options",
                       description="List the registered planners (built-in and installed "
                       "plugins of the entry-point group edwa_opt.planners), presets and "
                       "fixtures; with --options PLANNER, every option of that planner with its "
                       "type, default, allowed values and meaning.")
    p.add_argument("--options", metavar="PLANNER", default=None,
                   help="print every option of PLANNER instead")
    p.add_argument("--preset", default=DEFAULT_PRESET,
                   help="preset the --options defaults come from")
    p.set_defaults(func=_cmd_list)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``edwa-opt`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except USER_ERRORS as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        print(f"edwa-opt {args.command}: error: {message}", file=sys.stderr)
        return 2
    except (PermissionError, NotADirectoryError, IsADirectoryError, FileExistsError) as exc:
        # an output path that went bad after parsing (or a read-only file inside --out)
        print(f"edwa-opt {args.command}: error: cannot write {exc.filename}: {exc.strerror}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"edwa-opt {args.command}: interrupted; finished episodes are saved, rerun the "
              "same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
