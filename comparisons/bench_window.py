"""Per-step compute time of the window search (``dwa`` / ``edwa``), in one run.

Two measurements:

- **closed loop**: every ``plan()`` call of a paper-preset planner driving ``paper_scene_1``
  (and the other fixtures), repeated and reduced to the per-step median, then summarised by
  the median and 95th percentile over the steps;
- **scaling**: ``plan()`` on one fixed observation (robot mid-map at 0.5 m/s, obstacles drawn
  from a seeded generator), varying the number of samples (100 … 6,400), horizon steps
  (10 … 60) and obstacles (10 … 200) one at a time around the reference point of the targets
  (~800 samples × 20 obstacles × 30 steps), with the time per sample and per sample·obstacle;
- **backends**: the search alone (:func:`formulations.search.window_search`, as the planner
  calls it) with ``backend="numpy"`` and ``backend="numba"`` (:mod:`formulations.search_kernel`)
  on the same observations, calls interleaved so that both see the same load: at the reference
  point (819 samples; median / p95 over repeated calls; with the exact arcs and with the Euler
  polyline, ``dynamics="euler"``) and on the paper preset's closed loop
  of ``paper_scene_1`` (median / p95 over the steps), with ``speedup`` the ratio of the
  numpy CPU median to the compiled one. Without numba these rows are left out.

The closed-loop and scaling rows time ``plan()`` with the default backend (``backend`` column:
the compiled kernels when numba is installed). The targets of the issue are a median at most 0.5 ms at the reference point on a 2-core machine
and a cost linear in samples × obstacles (a flat ``ns_per_pair`` column). The machine may be
shared: every number is a median, the CPU (thread) time beside the wall-clock time is immune to
being descheduled, the per-sample and per-pair columns use it, and ``numpy_ref_us`` (one
16,000-element numpy addition, timed in the same run) tells how loaded the machine was.

Run ``python -m comparisons.bench_window [--quick] [--backends]`` or ``edwa-opt bench``.
"""

from __future__ import annotations

import argparse
import time
from typing import Sequence

import numpy as np

from edwa_opt import Observation, get_fixture, make_planner, simulate
from formulations import search
from formulations.search import window_search

from .tables import format_rows

__all__ = ["SAMPLES", "HORIZONS", "OBSTACLES", "REFERENCE", "closed_loop", "scaling_case",
           "compare_backends", "run", "format_table", "main"]

SAMPLES = (100, 200, 400, 800, 1600, 3200, 6400)
HORIZONS = (10, 20, 30, 40, 60)
OBSTACLES = (10, 20, 50, 100, 200)
REFERENCE = {"samples": 800, "obstacles": 20, "horizon_steps": 30}
COLUMNS = ("case", "planner", "scene", "samples", "obstacles", "horizon_steps", "steps",
           "outcome", "backend", "median_ms", "p95_ms", "cpu_median_ms", "cpu_p95_ms",
           "speedup", "us_per_sample", "ns_per_pair", "numpy_ref_us")


def _numpy_reference(repeats: int = 2000) -> float:
    """Median time of one 16,000-element float64 addition, µs (a load indicator)."""
    a = np.random.default_rng(0).random(16_000)
    times = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        a + a
        times[i] = time.perf_counter() - t0
    return float(np.median(times) * 1e6)


def _row(**fields) -> dict:
    return {key: fields.get(key) for key in COLUMNS}


class _Recorder:
    """Wraps a planner and keeps every observation it is asked to plan for."""

    def __init__(self, planner):
        self.planner, self.observations = planner, []
        self.name, self.robot, self.dt = planner.name, planner.robot, planner.dt

    def reset(self, observation=None):
        self.planner.reset(observation)

    def plan(self, observation):
        self.observations.append(observation)
        return self.planner.plan(observation)


def _time_calls(fn, repeats: int) -> tuple[float, float]:
    """Median wall-clock and median CPU (thread) time of ``fn()``, s."""
    wall, cpu = np.empty(repeats), np.empty(repeats)
    for i in range(repeats):
        t0, c0 = time.perf_counter(), time.thread_time()
        fn()
        cpu[i], wall[i] = time.thread_time() - c0, time.perf_counter() - t0
    return float(np.median(wall)), float(np.median(cpu))


def closed_loop(planner: str = "dwa", scene: str = "paper_scene_1", repeats: int = 5,
                **options) -> dict:
    """Median and p95 over the steps of one closed-loop episode of the ``plan()`` time.

    The episode is run once, recording each step's observation; every step is then planned
    again ``repeats`` times and reduced to its median (the planner is stateless between steps,
    so this is the same call), which removes most scheduling noise of a shared machine.
    ``median_ms`` / ``p95_ms`` are wall-clock, ``cpu_median_ms`` / ``cpu_p95_ms`` thread CPU.
    """
    scenario = get_fixture(scene)
    rec = _Recorder(make_planner(planner, **options))
    log = simulate(rec, scenario)
    wall, cpu = np.array([_time_calls(lambda o=o: rec.planner.plan(o), repeats)
                          for o in rec.observations]).T
    return _row(case="closed loop", planner=planner, scene=scene, samples=None,
                obstacles=len(scenario.obstacles), horizon_steps=rec.planner.config.search.horizon_steps,
                steps=log.n_steps, outcome=log.outcome,
                median_ms=float(np.median(wall) * 1e3), p95_ms=float(np.percentile(wall, 95) * 1e3),
                cpu_median_ms=float(np.median(cpu) * 1e3),
                cpu_p95_ms=float(np.percentile(cpu, 95) * 1e3))


def _counts(samples: int) -> tuple[int, int]:
    """Odd grid counts (n_v, n_ω) with n_v ≈ 2·n_ω and n_v·n_ω ≈ samples. Odd counts put the
    current command (the window's centre) and the braking command on the grid, so no value
    is added to it."""
    n_w = max(3, int(round(np.sqrt(samples / 2))) | 1)
    n_v = max(3, int(round(samples / n_w)) | 1)
    return n_v, n_w


def _observation(n_obstacles: int, seed: int = 0) -> Observation:
    rng = np.random.default_rng(seed)
    pose = np.array([5.0, 5.0, np.pi / 4])
    centers = np.empty((0, 2))
    while centers.shape[0] < n_obstacles:  # uniform on the map, clear of the robot
        c = rng.uniform(0.0, 10.0, (n_obstacles, 2))
        c = c[np.hypot(*(c - pose[:2]).T) > 1.2]
        centers = np.vstack((centers, c))[:n_obstacles]
    return Observation(state=[*pose, 0.5, 0.0], goal=[10.0, 10.0], start=[0.0, 0.0],
                       obstacle_centers=centers, obstacle_radii=np.full(n_obstacles, 0.5))


def scaling_case(samples: int, obstacles: int, horizon_steps: int, *, planner: str = "dwa",
                 repeats: int = 200, seed: int = 0) -> dict:
    """Median ``plan()`` time on one observation with about ``samples`` grid samples."""
    n_v, n_w = _counts(samples)
    p = make_planner(planner, n_v=n_v, n_omega=n_w, horizon_steps=horizon_steps)
    obs = _observation(obstacles, seed)
    for _ in range(min(20, repeats)):  # warm up caches and the allocator
        res = p.plan(obs)
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = _time_calls(lambda: p.plan(obs), 1)
        wall.append(w)
        cpu.append(c)
    med, n = float(np.median(wall)), res.n_samples
    cpu_med = float(np.median(cpu))
    return _row(case="scaling", planner=planner, scene="random", samples=n, obstacles=obstacles,
                horizon_steps=horizon_steps, median_ms=med * 1e3,
                p95_ms=float(np.percentile(wall, 95) * 1e3), cpu_median_ms=cpu_med * 1e3,
                cpu_p95_ms=float(np.percentile(cpu, 95) * 1e3), us_per_sample=cpu_med / n * 1e6,
                ns_per_pair=cpu_med / (n * max(obstacles, 1)) * 1e9)


def _default_backend() -> str:
    return "numpy" if search._kernel("auto") is None else "numba"


def _search_call(planner, observation, backend: str):
    """The planner's own search of ``observation`` (its settings and workspace) on ``backend``."""
    o = observation
    return lambda: window_search(o.pose, o.velocity, o.goal, o.start, o.obstacle_centers,
                                 o.obstacle_radii, planner.robot, planner._weights,
                                 planner._settings, velocities=o.obstacle_velocities,
                                 robot_radius=planner.robot.radius,
                                 workspace=planner._workspace, backend=backend)


def _paired(calls: dict, repeats: int) -> dict:
    """Per backend, (wall, cpu) arrays of ``repeats`` calls, the backends interleaved."""
    out = {b: ([], []) for b in calls}
    for _ in range(repeats):
        for b, fn in calls.items():
            w, c = _time_calls(fn, 1)
            out[b][0].append(w)
            out[b][1].append(c)
    return {b: (np.array(w), np.array(c)) for b, (w, c) in out.items()}


def compare_backends(quick: bool = False, planner: str = "dwa") -> list[dict]:
    """numpy vs compiled search time at the reference point and on the paper preset.

    Returns no rows when numba is not installed.
    """
    from formulations import search_kernel
    if not search_kernel.warmup():   # compiled (or loaded) here, outside the timed calls
        return []
    backends = ("numpy", "numba")
    rows = []

    def emit(case, scene, samples, obstacles, horizon, steps, outcome, wall, cpu):
        med = {b: float(np.median(cpu[b])) for b in backends}
        for b in backends:
            rows.append(_row(case=case, planner=planner, scene=scene, samples=samples,
                             obstacles=obstacles, horizon_steps=horizon, steps=steps,
                             outcome=outcome, backend=b,
                             median_ms=float(np.median(wall[b]) * 1e3),
                             p95_ms=float(np.percentile(wall[b], 95) * 1e3),
                             cpu_median_ms=med[b] * 1e3,
                             cpu_p95_ms=float(np.percentile(cpu[b], 95) * 1e3),
                             speedup=med["numpy"] / med[b],
                             us_per_sample=med[b] / samples * 1e6 if samples else None,
                             ns_per_pair=med[b] / (samples * max(obstacles, 1)) * 1e9
                             if samples else None))

    # The reference point: one observation, repeated calls; exact arcs, then the Euler
    # polyline (every obstacle on the time grid).
    n_v, n_w = _counts(REFERENCE["samples"])
    obs = _observation(REFERENCE["obstacles"])
    for integrator in ("exact", "euler"):
        p = make_planner(planner, n_v=n_v, n_omega=n_w, integrator=integrator,
                         horizon_steps=REFERENCE["horizon_steps"])
        calls = {b: _search_call(p, obs, b) for b in backends}
        for fn in calls.values():
            fn()
        timed = _paired(calls, 30 if quick else 300)
        emit(f"backends: search ({integrator})", "random", calls["numpy"]().n_samples,
             REFERENCE["obstacles"], REFERENCE["horizon_steps"], None, None,
             {b: timed[b][0] for b in backends}, {b: timed[b][1] for b in backends})

    # The paper preset: the closed loop of paper_scene_1, every step searched by both.
    scenario = get_fixture("paper_scene_1")
    rec = _Recorder(make_planner(planner))
    log = simulate(rec, scenario)
    per_step = {b: ([], []) for b in backends}
    for o in rec.observations:
        timed = _paired({b: _search_call(rec.planner, o, b) for b in backends},
                        1 if quick else 5)
        for b in backends:
            per_step[b][0].append(np.median(timed[b][0]))
            per_step[b][1].append(np.median(timed[b][1]))
    emit("backends: search (paper preset)", "paper_scene_1", None, len(scenario.obstacles),
         rec.planner.config.search.horizon_steps, log.n_steps, log.outcome,
         {b: np.array(per_step[b][0]) for b in backends},
         {b: np.array(per_step[b][1]) for b in backends})
    return rows


def run(quick: bool = False, planners: Sequence[str] = ("dwa", "edwa")) -> list[dict]:
    """Every measurement of this module as table rows (``quick``: fewer repetitions)."""
    ref = _numpy_reference(300 if quick else 2000)
    rows = []
    for planner in planners:
        rows.append(closed_loop(planner, "paper_scene_1", repeats=1 if quick else 5))
    repeats = 20 if quick else 200
    cases = {(REFERENCE["samples"], REFERENCE["obstacles"], REFERENCE["horizon_steps"])}
    cases |= {(s, REFERENCE["obstacles"], REFERENCE["horizon_steps"]) for s in SAMPLES}
    cases |= {(REFERENCE["samples"], REFERENCE["obstacles"], h) for h in HORIZONS}
    cases |= {(REFERENCE["samples"], n, REFERENCE["horizon_steps"]) for n in OBSTACLES}
    if quick:
        cases = {c for c in cases if c[0] <= 1600 and c[1] <= 50}
    for s, n, h in sorted(cases, key=lambda c: (c[2], c[1], c[0])):
        rows.append(scaling_case(s, n, h, repeats=max(5, repeats * 800 // max(s * n // 20, 1))
                                 if s * n > 16_000 else repeats))
    for row in rows:
        row["backend"] = _default_backend()
    rows += compare_backends(quick)
    for row in rows:
        row["numpy_ref_us"] = ref
    return rows


def format_table(rows: Sequence[dict]) -> str:
    """A plain-text table of :func:`run`'s rows."""
    return format_rows(rows, COLUMNS)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    parser.add_argument("--backends", action="store_true",
                        help="only the numpy-vs-compiled comparison of the search")
    args = parser.parse_args(argv)
    if args.backends:
        rows = compare_backends(args.quick)
        if not rows:
            print("numba is not installed: no compiled backend to compare")
            return 0
        ref = _numpy_reference(300 if args.quick else 2000)
        for row in rows:
            row["numpy_ref_us"] = ref
        print(format_table(rows))
        return 0
    print(format_table(run(quick=args.quick)))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
