"""Per-step solve time of the NMPC planners in closed loop, per solver, in one run.

For every solver (``fatrop``, ``ipopt``, ``sqpmethod``) the ``nmpc`` planner (paper preset:
N = 30, dt = 0.1 s, 10 obstacle slots after exact culling) drives ``paper_scene_1`` and
seeded random scenes with 20 obstacles (15 static, 5 moving), and every ``plan()`` call is timed. A row per (solver,
scene) gives the wall-clock median / p95 / max of ``plan()``, the same for the process CPU
time (immune to being descheduled on a shared machine), the solver's own share, the solver
iterations (median / p95 / max), the steps that did not converge (``fallback`` and
``solver_failure``), the outcome of the episode, and the construction and compile times.

The issue's targets on this 2-core machine are a median of at most 2 ms and a p95 of at most
5 ms with the best solver, without giving up convergence. ``numpy_ref_us`` (one 16,000-element
numpy addition, timed in the same run) tells how loaded the machine was.

Run ``python -m comparisons.bench_nmpc [--quick] [--solvers fatrop ipopt] [--jit]`` or
``edwa-opt bench``.
"""

from __future__ import annotations

import argparse
import collections
import time
from typing import Sequence

import numpy as np

from edwa_opt import get_fixture, make_planner, random_scene, simulate

from .tables import format_rows

__all__ = ["SOLVERS", "COLUMNS", "closed_loop", "run", "format_table", "main"]

SOLVERS = ("fatrop", "ipopt", "sqpmethod")
COLUMNS = ("case", "planner", "solver", "reading", "scene", "obstacles", "horizon_steps",
           "outcome", "steps", "min_clearance", "median_ms", "p95_ms", "max_ms",
           "cpu_median_ms", "cpu_p95_ms", "solve_median_ms", "iter_median", "iter_p95",
           "iter_max", "not_converged", "fallbacks", "solver_failures", "construction_s",
           "compile_s")


def _scene(name: str):
    if name.startswith("random_"):
        return random_scene(int(name.removeprefix("random_")), n_static=15, n_moving=5)
    return get_fixture(name)


def closed_loop(solver: str, scene: str, *, planner: str = "nmpc", max_steps: int | None = None,
                **options) -> dict:
    """One closed-loop episode of ``planner`` with ``solver``, every step timed.

    ``scene`` is a fixture name or ``random_<seed>`` (15 static and 5 moving obstacles).
    ``options`` go to :func:`edwa_opt.make_planner`.
    """
    t0 = time.perf_counter()
    nmpc = make_planner(planner, solver=solver, **options)
    construction = time.perf_counter() - t0
    compile_time = float(getattr(nmpc.solver, "compile_time", 0.0))
    wall, cpu, solve, iters, statuses = [], [], [], [], []
    plan = nmpc.plan

    def timed(observation):
        c0, w0 = time.process_time(), time.perf_counter()
        result = plan(observation)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
        solve.append(float(result.info.get("solve_time", np.nan)))
        iters.append(result.n_iterations)
        statuses.append(result.status.value)
        return result

    nmpc.plan = timed
    sc = _scene(scene)
    log = simulate(nmpc, sc, max_steps=max_steps)
    wall_ms, cpu_ms = np.array(wall) * 1e3, np.array(cpu) * 1e3
    count = collections.Counter(statuses)
    return {
        "case": "closed_loop", "planner": planner, "solver": solver,
        "reading": nmpc.config.objective.reading, "scene": scene, "obstacles": len(sc.obstacles),
        "horizon_steps": nmpc.config.program.horizon_steps, "outcome": log.outcome,
        "steps": log.n_steps,
        "min_clearance": float(np.min(log.clearance)) if log.n_steps else float("nan"),
        "median_ms": float(np.median(wall_ms)), "p95_ms": float(np.percentile(wall_ms, 95)),
        "max_ms": float(np.max(wall_ms)), "cpu_median_ms": float(np.median(cpu_ms)),
        "cpu_p95_ms": float(np.percentile(cpu_ms, 95)),
        "solve_median_ms": float(np.nanmedian(solve) * 1e3),
        "iter_median": float(np.median(iters)), "iter_p95": float(np.percentile(iters, 95)),
        "iter_max": int(np.max(iters)), "not_converged": len(statuses) - count["ok"],
        "fallbacks": count["fallback"], "solver_failures": count["solver_failure"],
        "construction_s": construction, "compile_s": compile_time,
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
        max_steps: int | None = None, **options) -> list[dict]:
    """Every (solver, scene) closed loop as a table row.

    ``quick`` keeps ``paper_scene_1`` and one random scene, caps the episodes at 150 steps
    (their outcome then reads ``timeout``) and runs ``sqpmethod``, the slowest by far, for
    60 steps of ``paper_scene_1`` only.
    """
    if scenes is None:
        scenes = ("paper_scene_1", "random_1") if quick else \
            ("paper_scene_1", "random_1", "random_2", "random_3")
    if quick and max_steps is None:
        max_steps = 150
    ref = _numpy_reference(300)
    rows = []
    for solver in solvers:
        for scene in scenes:
            steps = max_steps
            if quick and solver == "sqpmethod":
                if scene != scenes[0]:
                    continue
                steps = min(max_steps, 60)
            rows.append(closed_loop(solver, scene, planner=planner, max_steps=steps, **options))
    for row in rows:
        row["numpy_ref_us"] = ref
    return rows


def format_table(rows: Sequence[dict]) -> str:
    """A plain-text table of :func:`run`'s rows."""
    return format_rows(rows, [k for k in COLUMNS + ("numpy_ref_us",) if any(k in r for r in rows)])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="two scenes, 150-step episodes")
    parser.add_argument("--solvers", nargs="+", default=list(SOLVERS), choices=SOLVERS)
    parser.add_argument("--scenes", nargs="+", default=None,
                        help="fixture names or random_<seed>")
    parser.add_argument("--planner", default="nmpc",
                        choices=("nmpc", "nmpc-dwa", "nmpc-seeded"))
    parser.add_argument("--reading", choices=("error", "paper"), default=None)
    parser.add_argument("--max-steps", type=int, default=None)
    parser.add_argument("--jit", action="store_true", help="compiled NLP functions (cached)")
    args = parser.parse_args(argv)
    options = {"jit": True} if args.jit else {}
    if args.reading:
        options["reading"] = args.reading
    rows = run(quick=args.quick, solvers=args.solvers, scenes=args.scenes, planner=args.planner,
               max_steps=args.max_steps, **options)
    print(format_table(rows))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
