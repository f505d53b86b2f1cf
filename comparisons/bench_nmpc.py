"""Per-step solve time of the NMPC planners in closed loop, per solver, in one run.

For every solver (``fatrop``, ``ipopt``, ``sqpmethod``) the ``nmpc`` planner
(:data:`BENCH_PRESET`, ``printed-values``: N = 30, dt = 0.1 s, 10 obstacle slots after exact
culling) drives ``paper_scene_1`` and
seeded random scenes with 20 obstacles (15 static, 5 moving), and every ``plan()`` call is
timed; then the library's default preset (``robust``: per-stage slots, the grid check, the
recovery wrapper) with Fatrop on the same scenes. A row per (preset, solver, scene) gives the
wall-clock median / p95 / max of ``plan()``, the same for the process CPU time (immune to
being descheduled on a shared machine), the solver's own CPU share and the rest (Python around
the calls), the solver iterations (median / p95 / max) and the CPU time per iteration, the
steps whose plan was a converged solve's, the steps that did not converge (``fallback`` and
``solver_failure``), the outcome of the episode, and the construction and compile times.
Compiled code is on as in the planner's default (cached on disk; compiling, if the cache is
cold, happens when the planner is built and is reported as ``compile_s``, never in a step).

The issue's targets on this 2-core machine are a median of at most 2 ms and a p95 of at most
5 ms with the best solver, without giving up convergence. ``numpy_ref_us`` (one 16,000-element
numpy addition, timed in the same run) tells how loaded the machine was.

**Paired before/after** (``case = "paired"``): the NMPC variants of :data:`VARIANTS` plan
every observation of one closed loop (driven by the first, the code path before issue 13: no
compiled code and the reported terms evaluated in every step), in an order that rotates from
step to step, each with its own warm start, so that the machine's load falls on all of them
alike; ``cpu_ratio`` is the first variant's CPU median over each one's. Per variant: CPU and
wall median / p95 of ``plan()``, iterations per step, the solver's CPU time per iteration
(``solve_cpu_ms / iterations`` of each step, the call's fixed cost included), and how many
steps were converged solves, guarded real-time iterates, fallbacks to the converged solve
after the guard rejected an iterate, or no solve's plan (``solve_kind``).
**Outcomes** (``case = "outcome"``): every variant drives each of the fixtures on its own
(classic, paper_scene_1, paper_scene_2, random 1-3 with 15 static and 5 moving obstacles);
``same_as_converged`` says whether the outcome equals the converged variant's and the step
count is within 5 % of it. ``load_1min`` is the 1-minute load average when the row was
measured (the machine may be shared: compare the ratios, measured in one run, not the
absolute times across runs).

Run ``python -m comparisons.bench_nmpc [--quick] [--solvers fatrop ipopt] [--no-jit]
[--presets printed-values robust]`` or ``edwa-opt bench``.
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time
from typing import Sequence

import numpy as np

from edwa_opt import get_fixture, make_planner, random_scene, simulate

from .progress import progress_line
from .tables import format_rows

__all__ = ["SOLVERS", "PRESETS", "COLUMNS", "VARIANTS", "OUTCOME_SCENES", "closed_loop", "paired",
           "outcomes", "run", "format_table", "main"]

SOLVERS = ("fatrop", "ipopt", "sqpmethod")
BENCH_PRESET = "printed-values"
"""The preset every benchmarked planner is built with (the bare planner the timings were
measured on: the library's default, ``robust``, adds a recovery wrapper and the goal approach)."""
PRESETS = (BENCH_PRESET, "robust")
"""The presets whose per-solver rows :func:`run` measures: the bare planner, and the library's
default (per-stage slots, the grid check and the recovery wrapper: what a user gets)."""
COLUMNS = ("case", "planner", "solver", "preset", "reading", "jit", "scene", "obstacles",
           "horizon_steps", "outcome", "steps", "min_clearance", "median_ms", "p95_ms", "max_ms",
           "cpu_median_ms", "cpu_p95_ms", "solve_median_ms", "solve_cpu_median_ms",
           "python_cpu_median_ms", "iter_median", "iter_p95", "iter_max", "cpu_ms_per_iter",
           "converged_steps", "not_converged", "fallbacks", "solver_failures",
           "construction_s", "compile_s", "load_1min")


#: The NMPC variants compared step by step, as (label, make_planner options, read terms):
#: "before" is the reporting of the code before issue 13 (no compiled code, the reported terms
#: and cost parts evaluated in every step, as they then were; the solver calls themselves are
#: the buffered ones of every variant now); "lazy terms" the same solve with the terms left
#: unread; "converged" the default now (compiled code too); "rti" the guarded real-time
#: iteration.
VARIANTS: tuple[tuple[str, dict, bool], ...] = (
    ("before", {"jit": False}, True),
    ("lazy terms", {"jit": False}, False),
    ("converged", {"jit": True}, False),
    ("rti", {"jit": True, "scheme": "rti"}, False),
)
OUTCOME_SCENES = ("classic", "paper_scene_1", "paper_scene_2", "random_1", "random_2",
                  "random_3")
PAIRED_COLUMNS = ("case", "planner", "variant", "solver", "scheme", "jit", "scene", "obstacles",
                  "horizon_steps", "steps", "outcome", "min_clearance", "same_as_converged",
                  "median_ms", "p95_ms", "cpu_median_ms", "cpu_p95_ms", "cpu_ratio",
                  "iter_median", "iter_p95", "cpu_ms_per_iter", "converged",
                  "guarded_iterate", "fallback", "no_solve", "construction_s", "compile_s",
                  "load_1min")


def _load() -> float:
    try:
        return float(os.getloadavg()[0])
    except OSError:  # pragma: no cover - not every platform has it
        return float("nan")


def _touch(result) -> None:
    """Read everything reported, as the code before issue 13 computed it in every step."""
    dict(result.terms)
    parts = result.info.get("cost_parts")
    if parts is not None:
        dict(parts)


class _Stats:
    """Per-step timings of one variant."""

    def __init__(self):
        self.cpu, self.wall, self.iters, self.solve_cpu, self.kinds = [], [], [], [], []

    def record(self, planner, observation, read_terms: bool):
        c0, w0 = time.process_time(), time.perf_counter()
        result = planner.plan(observation)
        if read_terms:
            _touch(result)
        self.wall.append(time.perf_counter() - w0)
        self.cpu.append(time.process_time() - c0)
        self.iters.append(result.n_iterations)
        self.solve_cpu.append(float(result.info.get("solve_cpu_time", np.nan)))
        self.kinds.append(result.info.get("solve_kind", "none"))
        return result

    def row(self) -> dict:
        cpu, wall = np.array(self.cpu) * 1e3, np.array(self.wall) * 1e3
        iters = np.array(self.iters, dtype=float)
        per_iter = np.array(self.solve_cpu) * 1e3 / np.where(iters > 0, iters, np.nan)
        kinds = collections.Counter(self.kinds)
        return {"median_ms": float(np.median(wall)), "p95_ms": float(np.percentile(wall, 95)),
                "cpu_median_ms": float(np.median(cpu)),
                "cpu_p95_ms": float(np.percentile(cpu, 95)),
                "iter_median": float(np.median(iters)),
                "iter_p95": float(np.percentile(iters, 95)),
                "cpu_ms_per_iter": float(np.nanmedian(per_iter))
                if np.isfinite(per_iter).any() else float("nan"),
                "converged": kinds["converged"], "guarded_iterate": kinds["guarded_iterate"],
                "fallback": kinds["fallback"], "no_solve": kinds["none"]}


def _compile_time(planner) -> float:
    """Seconds the planner spent compiling (its solver's, the RTI's and the program's
    sequence costs; 0 on cache hits)."""
    rti = getattr(planner, "_rti", None)
    return float(planner.solver.compile_time) + (float(rti.compile_time) if rti else 0.0) \
        + float(planner.program.helper_compile_time)


def _build(options: dict):
    t0 = time.perf_counter()
    planner = make_planner("nmpc", preset=BENCH_PRESET, **options)
    return planner, time.perf_counter() - t0


def paired(scene: str = "paper_scene_1", variants=VARIANTS, max_steps: int | None = None,
           progress=None) -> list[dict]:
    """One closed loop driven by the first variant; every variant plans every observation
    (the order rotating from step to step), one row per variant (see the module docstring).
    ``progress(text)`` is called once per step if given."""
    built = [(label, *_build(opts), opts, read) for label, opts, read in variants]
    stats = [_Stats() for _ in built]
    count = [0]

    class Driver:
        name, robot, dt = "paired", built[0][1].robot, built[0][1].dt

        def reset(self, observation=None):
            for _, planner, *_ in built:
                planner.reset(observation)

        def plan(self, observation):
            k = count[0] = count[0] + 1
            order = [(i + k) % len(built) for i in range(len(built))]
            results = {}
            for i in order:
                _, planner, _, _, read = built[i]
                results[i] = stats[i].record(planner, observation, read)
            if progress is not None:
                progress(f"paired {scene}: step {k}")
            return results[0]

    load0 = _load()
    sc = _scene(scene)
    log = simulate(Driver(), sc, max_steps=max_steps)
    load = (load0 + _load()) / 2
    rows = []
    for (label, planner, construction, opts, _), st in zip(built, stats):
        rows.append({"case": "paired", "planner": "nmpc", "variant": label,
                     "solver": planner.config.solver.name,
                     "scheme": planner.config.solver.scheme, "jit": planner.solver.jit,
                     "scene": scene, "obstacles": len(sc.obstacles),
                     "horizon_steps": planner.config.program.horizon_steps,
                     "steps": log.n_steps, "outcome": log.outcome, **st.row(),
                     "construction_s": construction,
                     "compile_s": _compile_time(planner), "load_1min": load})
    for row in rows:
        row["cpu_ratio"] = rows[0]["cpu_median_ms"] / row["cpu_median_ms"]
    return rows


def outcomes(scenes=OUTCOME_SCENES, variants=VARIANTS, max_steps: int | None = None,
             progress=None) -> list[dict]:
    """Each variant drives each scene on its own: outcome, steps, clearance, timings."""
    rows = []
    for label, opts, read in variants:
        planner, construction = _build(opts)
        for scene in scenes:
            st = _Stats()
            steps = [0]

            class Timed:
                name, robot, dt = planner.name, planner.robot, planner.dt

                def reset(self, observation=None):
                    planner.reset(observation)

                def plan(self, observation):
                    steps[0] += 1
                    if progress is not None:
                        progress(f"outcomes {label} {scene}: step {steps[0]}")
                    return st.record(planner, observation, read)

            load0 = _load()
            sc = _scene(scene)
            log = simulate(Timed(), sc, max_steps=max_steps)
            rows.append({"case": "outcome", "planner": "nmpc", "variant": label,
                         "solver": planner.config.solver.name,
                         "scheme": planner.config.solver.scheme, "jit": planner.solver.jit,
                         "scene": scene, "obstacles": len(sc.obstacles),
                         "horizon_steps": planner.config.program.horizon_steps,
                         "steps": log.n_steps,
                         "outcome": log.outcome,
                         "min_clearance": float(np.min(log.clearance)) if log.n_steps
                         else float("nan"), **st.row(), "construction_s": construction,
                         "compile_s": _compile_time(planner),
                         "load_1min": (load0 + _load()) / 2})
    reference = {r["scene"]: r for r in rows if r["variant"] == "converged"}
    for row in rows:
        ref = reference.get(row["scene"])
        if ref is not None:
            row["same_as_converged"] = bool(
                row["outcome"] == ref["outcome"]
                and abs(row["steps"] - ref["steps"]) <= 0.05 * ref["steps"])
    return rows


def _scene(name: str):
    if name.startswith("random_"):
        return random_scene(int(name.removeprefix("random_")), n_static=15, n_moving=5)
    if name.startswith("cylinder_"):
        from edwa_opt.cylinder_fields import cylinder_field

        return cylinder_field(int(name.removeprefix("cylinder_")))
    return get_fixture(name)


def _robot(name: str):
    """The robot of a scene: the cylinder fields' own (radius, v_max, reversing), else None
    (the preset's)."""
    if name.startswith("cylinder_"):
        from .sweep import CylinderSweepConfig

        return CylinderSweepConfig().robot()
    return None


def closed_loop(solver: str, scene: str, *, planner: str = "nmpc", max_steps: int | None = None,
                preset: str = BENCH_PRESET, **options) -> dict:
    """One closed-loop episode of ``planner`` (built with ``preset``) with ``solver``, every
    step timed: wall and CPU time of ``plan()``, the solver's CPU share and the rest
    (``python_cpu_median_ms``: everything around the solver calls), iterations per step and the
    solver's CPU time per iteration (each step's solver CPU time over its iterations, the
    call's fixed cost included), and how many steps used a converged solve's plan.

    ``scene`` is a fixture name, ``random_<seed>`` (15 static and 5 moving obstacles) or
    ``cylinder_<seed>`` (a cylinder field, :func:`edwa_opt.cylinder_fields.cylinder_field`,
    with its robot; the planner on its own, no global path). ``options`` go to
    :func:`edwa_opt.make_planner`.
    """
    t0 = time.perf_counter()
    robot = _robot(scene)
    nmpc = make_planner(planner, robot=robot, preset=preset, solver=solver, **options)
    construction = time.perf_counter() - t0
    compile_time = _compile_time(nmpc)
    wall, cpu, solve, solve_cpu, iters, statuses, kinds = [], [], [], [], [], [], []
    plan = nmpc.plan

    def timed(observation):
        c0, w0 = time.process_time(), time.perf_counter()
        result = plan(observation)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
        solve.append(float(result.info.get("solve_time", np.nan)))
        solve_cpu.append(float(result.info.get("solve_cpu_time", np.nan)))
        iters.append(result.n_iterations)
        statuses.append(result.status.value)
        kinds.append(result.info.get("solve_kind", "none"))
        return result

    nmpc.plan = timed
    sc = _scene(scene)
    load0 = _load()
    log = simulate(nmpc, sc, robot, max_steps=max_steps)
    wall_ms, cpu_ms = np.array(wall) * 1e3, np.array(cpu) * 1e3
    solve_cpu_ms = np.array(solve_cpu) * 1e3
    n_iter = np.array(iters, dtype=float)
    per_iter = solve_cpu_ms / np.where(n_iter > 0, n_iter, np.nan)
    count = collections.Counter(statuses)
    return {
        "case": "closed_loop", "planner": planner, "preset": preset, "solver": solver,
        "reading": nmpc.config.objective.reading, "jit": nmpc.solver.jit, "scene": scene,
        "obstacles": len(sc.obstacles), "horizon_steps": nmpc.config.program.horizon_steps,
        "outcome": log.outcome, "steps": log.n_steps,
        "min_clearance": float(np.min(log.clearance)) if log.n_steps else float("nan"),
        "median_ms": float(np.median(wall_ms)), "p95_ms": float(np.percentile(wall_ms, 95)),
        "max_ms": float(np.max(wall_ms)), "cpu_median_ms": float(np.median(cpu_ms)),
        "cpu_p95_ms": float(np.percentile(cpu_ms, 95)),
        "solve_median_ms": float(np.nanmedian(solve) * 1e3),
        "solve_cpu_median_ms": float(np.nanmedian(solve_cpu_ms)),
        "python_cpu_median_ms": float(np.nanmedian(cpu_ms - solve_cpu_ms)),
        "iter_median": float(np.median(iters)), "iter_p95": float(np.percentile(iters, 95)),
        "iter_max": int(np.max(iters)),
        "cpu_ms_per_iter": float(np.nanmedian(per_iter)) if np.isfinite(per_iter).any()
        else float("nan"),
        "converged_steps": sum(k in ("converged", "fallback") for k in kinds),
        "not_converged": len(statuses) - count["ok"] - count["standstill"],
        "fallbacks": count["fallback"], "solver_failures": count["solver_failure"],
        "construction_s": construction, "compile_s": compile_time,
        "load_1min": (load0 + _load()) / 2,
    }


def _numpy_reference(repeats: int) -> float:
    a, b = np.random.default_rng(0).random((2, 16_000))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        np.add(a, b)
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e6)


def run(quick: bool = False, solvers: Sequence[str] = SOLVERS,
        scenes: Sequence[str] | None = None, planner: str = "nmpc",
        max_steps: int | None = None, progress: bool = True, variants=VARIANTS,
        presets: Sequence[str] = PRESETS, **options) -> list[dict]:
    """Every (preset, solver, scene) closed loop as a table row, then the paired rows
    (:func:`paired`) and the outcome rows (:func:`outcomes`) of ``variants`` (none if empty).

    The per-solver rows use the planner's defaults (compiled code on unless ``jit=False`` or
    ``$EDWA_OPT_JIT=0``; compiling happens when the planner is built, never inside a timed
    step); presets after the first are measured with their own solver only (Fatrop, when
    ``solvers`` has it).

    ``quick`` keeps ``paper_scene_1`` and one random scene, caps the episodes at 100 steps
    (their outcome then reads ``timeout``), leaves out ``sqpmethod`` (the slowest by far)
    and the outcome rows, pairs the variants on 100 steps of paper_scene_1, and runs every
    planner uncompiled (``jit=False`` unless given): on a machine whose cache is cold,
    compiling the solvers alone takes over a minute (IPOPT ~65 s, Fatrop 15-20 s), and
    ``--quick`` is a smoke test that must finish in under one.
    ``progress``: a progress line on stderr.
    """
    say = progress_line("nmpc bench", progress)
    if quick:
        options = {"jit": False, **options}
        variants = tuple((label, {**opts, "jit": False}, read) for label, opts, read in variants)
    if scenes is None:
        scenes = ("paper_scene_1", "random_1") if quick else \
            ("paper_scene_1", "random_1", "random_2", "random_3")
    if quick and max_steps is None:
        max_steps = 100
    ref = _numpy_reference(300)
    rows = []
    for k, preset in enumerate(presets):
        for solver in solvers if k == 0 else [x for x in solvers if x == "fatrop"]:
            for scene in scenes:
                if quick and solver == "sqpmethod":
                    continue   # a step takes 0.19 s median, 3.4 s p95 (60 steps, load 8-10)
                if say is not None:
                    say(f"{preset} {solver} {scene}")
                rows.append(closed_loop(solver, scene, planner=planner, max_steps=max_steps,
                                        preset=preset, **options))
    if variants:
        rows += paired("paper_scene_1", variants, max_steps=max_steps,
                       progress=say)
        if not quick:
            rows += outcomes(OUTCOME_SCENES, variants, max_steps=max_steps, progress=say)
    if say is not None:
        sys.stderr.write("\r\x1b[K")
    for row in rows:
        row["numpy_ref_us"] = ref
    return rows


def format_table(rows: Sequence[dict]) -> str:
    """A plain-text table of :func:`run`'s rows."""
    blocks = []
    solver_rows = [r for r in rows if r["case"] == "closed_loop"]
    other = [r for r in rows if r["case"] != "closed_loop"]
    if solver_rows:
        blocks.append(format_rows(solver_rows, [k for k in COLUMNS + ("numpy_ref_us",)
                                                if any(k in r for r in solver_rows)]))
    if other:
        blocks.append(format_rows(other, [k for k in PAIRED_COLUMNS
                                          if any(k in r for r in other)]))
    return "\n\n".join(blocks)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="two scenes, 100-step episodes, "
                        "no sqpmethod, uncompiled (a smoke test in under a minute)")
    parser.add_argument("--solvers", nargs="+", default=list(SOLVERS), choices=SOLVERS)
    parser.add_argument("--scenes", nargs="+", default=None,
                        help="fixture names or random_<seed>")
    parser.add_argument("--planner", default="nmpc",
                        choices=("nmpc", "nmpc-dwa", "nmpc-seeded"))
    parser.add_argument("--reading", choices=("error", "paper"), default=None)
    parser.add_argument("--max-steps", type=int, default=None)
    parser.add_argument("--no-jit", action="store_true",
                        help="no compiled NLP functions in the per-solver rows (default: the "
                             "planner's, compiled and cached on disk)")
    parser.add_argument("--presets", nargs="+", default=list(PRESETS),
                        help="presets of the per-solver rows (the later ones: Fatrop only)")
    parser.add_argument("--no-paired", action="store_true",
                        help="leave out the paired before/after and outcome rows")
    parser.add_argument("--no-progress", action="store_true", help="no progress line")
    parser.add_argument("--slot-assignment", choices=("nearest", "per_stage"), default=None,
                        help="the NMPC's obstacle slots (issue 12 item 3)")
    parser.add_argument("--max-walls", type=int, default=None,
                        help="wall slots per stage (issue 12 item 6)")
    args = parser.parse_args(argv)
    options = {"jit": False} if args.no_jit else {}
    if args.reading:
        options["reading"] = args.reading
    if args.slot_assignment:
        options["slot_assignment"] = args.slot_assignment
    if args.max_walls is not None:
        options["max_walls"] = args.max_walls
    rows = run(quick=args.quick, solvers=args.solvers, scenes=args.scenes, planner=args.planner,
               max_steps=args.max_steps, progress=not args.no_progress,
               variants=() if args.no_paired else VARIANTS, presets=args.presets, **options)
    print(format_table(rows))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
