"""Per-step compute time of the window search (``dwa`` / ``edwa``), in one run.

Two measurements:

- **closed loop**: every ``plan()`` call of a planner of :data:`BENCH_PRESET` (the bare
  window search of ``printed-values``; ``preset=`` chooses another) driving ``paper_scene_1``
  (and the other fixtures), repeated and reduced to the per-step median, then summarised by
  the median and 95th percentile over the steps;
- **scaling**: ``plan()`` on one fixed observation (robot mid-map at 0.5 m/s, obstacles drawn
  from a seeded generator), varying the number of samples (100 … 6,400), horizon steps
  (10 … 60) and obstacles (10 … 200) one at a time around the reference point of the targets
  (~800 samples × 20 obstacles × 30 steps), with the time per sample and per sample·obstacle;
- **backends**: the search alone (:func:`formulations.search.window_search`, as the planner
  calls it) with ``backend="numpy"`` and ``backend="numba"`` (:mod:`formulations.search_kernel`)
  on the same observations, calls interleaved so that both see the same load, for four
  configurations: the reference point (819 samples × 20 obstacles × 30 steps, one
  observation, median / p95 over repeated calls) with the exact arcs and with the Euler
  polyline (``integrator="euler"``), and the closed loops of ``paper_scene_1`` under the
  ``paper`` and ``printed-values`` presets (median / p95 over the steps), with ``speedup``
  the numpy CPU median over this backend's, and ``target_ms`` / ``target`` (met / not met)
  for issue 13's targets of the compiled search (:data:`TARGETS_MS`: ≤ 0.2 ms at the
  reference point with the exact arcs, ≤ 0.05 ms per step of the paper preset), also
  printed as one line each under the table. Without numba these rows are left out.

The closed-loop and scaling rows time ``plan()`` with the default backend (``backend``
column: the compiled kernels when numba is installed); a flat ``ns_per_pair`` column means a
cost linear in samples × obstacles. The machine may be shared: every number is a median, the
CPU (thread) time beside the wall-clock time is immune to being descheduled (not to sharing
the cores' caches), the per-sample and per-pair columns and the targets use it, and
``numpy_ref_us`` (one 16,000-element numpy addition, timed in the same run; about 3 µs on an
idle core of the development machine) tells how loaded the machine was. The kernels are
compiled (or loaded from their cache) before any timing. A progress line goes to stderr when
it is a terminal (``--no-progress`` hides it); ``--quick`` takes well under a minute.

Run ``python -m comparisons.bench_window [--quick] [--backends]`` or ``edwa-opt bench``.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Sequence

import numpy as np

from edwa_opt import Observation, get_fixture, make_planner, simulate
from formulations import search
from formulations.search import window_search

from .progress import progress_line
from .tables import format_rows

#: The preset the closed-loop and scaling rows time: the bare window search (the library's
#: default, ``robust``, wraps it in recovery and predicts obstacle motion, which is not what
#: these rows measure).
BENCH_PRESET = "printed-values"

__all__ = ["BENCH_PRESET", "SAMPLES", "HORIZONS", "OBSTACLES", "REFERENCE", "closed_loop",
           "scaling_case", "compare_backends", "run", "format_table", "main"]

SAMPLES = (100, 200, 400, 800, 1600, 3200, 6400)
HORIZONS = (10, 20, 30, 40, 60)
OBSTACLES = (10, 20, 50, 100, 200)
REFERENCE = {"samples": 800, "obstacles": 20, "horizon_steps": 30}
COLUMNS = ("case", "planner", "scene", "samples", "obstacles", "horizon_steps", "steps",
           "outcome", "backend", "median_ms", "p95_ms", "cpu_median_ms", "cpu_p95_ms",
           "speedup", "us_per_sample", "ns_per_pair", "target_ms", "target", "numpy_ref_us")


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
    options.setdefault("preset", BENCH_PRESET)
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
    p = make_planner(planner, preset=BENCH_PRESET, n_v=n_v, n_omega=n_w,
                     horizon_steps=horizon_steps)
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


TARGETS_MS = {"reference (exact)": 0.2, "paper preset": 0.05}
"""Issue 13's targets for the compiled search, median CPU ms per step (``target`` column)."""


def _backend_configs(planner: str):
    """(label, make_planner options, scene or None for the reference observation)."""
    n_v, n_w = _counts(REFERENCE["samples"])
    ref = dict(n_v=n_v, n_omega=n_w, horizon_steps=REFERENCE["horizon_steps"],
               preset="printed-values")
    return (("reference (exact)", dict(ref, integrator="exact"), None),
            ("reference (euler)", dict(ref, integrator="euler"), None),
            ("paper preset", dict(preset="paper"), "paper_scene_1"),
            ("printed-values preset", dict(preset="printed-values"), "paper_scene_1"))


def compare_backends(quick: bool = False, planner: str = "dwa",
                     progress: bool = False) -> list[dict]:
    """numpy vs compiled search time per configuration, the two interleaved call by call.

    Configurations (:func:`_backend_configs`): the reference point (819 samples × 20
    obstacles × 30 steps, one observation, repeated calls) with the exact arcs and with the
    Euler polyline, and the closed loops of ``paper_scene_1`` under the ``paper`` and the
    ``printed-values`` presets (each step searched by both backends; per-step medians over the
    repeats, then median / p95 over the steps). ``speedup`` is the numpy CPU median over this
    backend's; ``target_ms`` and ``target`` (met / not met) judge the compiled CPU median
    against :data:`TARGETS_MS`. The kernels are compiled (or loaded) and every configuration
    called once before any timing. Returns no rows when numba is not installed.
    """
    from formulations import search_kernel
    if not search_kernel.warmup():   # compiled (or loaded) here, outside the timed calls
        return []
    say = progress_line("window bench", progress) or (lambda text: None)
    backends = ("numpy", "numba")
    rows = []
    for label, options, scene in _backend_configs(planner):
        say(f"{label}: episode")
        if scene is None:
            p = make_planner(planner, **options)
            observations, steps, outcome, scene_name = [_observation(REFERENCE["obstacles"])], \
                None, None, "random"
            repeats = (30 if quick else 300) if options.get("integrator") != "euler" else \
                (10 if quick else 60)
        else:
            rec = _Recorder(make_planner(planner, **options))
            log = simulate(rec, get_fixture(scene))
            p, observations, steps, outcome, scene_name = rec.planner, rec.observations, \
                log.n_steps, log.outcome, scene
            repeats = 1 if quick else 5
        samples = np.array([_search_call(p, o, "numpy")().n_samples for o in observations])
        n_obstacles = int(np.median([o.obstacle_centers.shape[0] for o in observations]))
        wall = {b: np.empty(len(observations)) for b in backends}
        cpu = {b: np.empty(len(observations)) for b in backends}
        for k, o in enumerate(observations):
            if k % 20 == 0:
                say(f"{label}: step {k}/{len(observations)}")
            calls = {b: _search_call(p, o, b) for b in backends}
            for fn in calls.values():      # warm: caches, the configuration's constants
                fn()
            timed = _paired(calls, repeats)
            for b in backends:
                if scene is None:      # one observation: the statistics are over the calls
                    wall[b], cpu[b] = timed[b]
                else:
                    wall[b][k], cpu[b][k] = np.median(timed[b][0]), np.median(timed[b][1])
        med = {b: float(np.median(cpu[b])) for b in backends}
        n = float(np.median(samples))
        for b in backends:
            target = TARGETS_MS.get(label) if b == "numba" else None
            rows.append(_row(case=f"backends: {label}", planner=planner, scene=scene_name,
                             samples=int(n), obstacles=n_obstacles,
                             horizon_steps=p.config.search.horizon_steps, steps=steps,
                             outcome=outcome, backend=b,
                             median_ms=float(np.median(wall[b]) * 1e3),
                             p95_ms=float(np.percentile(wall[b], 95) * 1e3),
                             cpu_median_ms=med[b] * 1e3,
                             cpu_p95_ms=float(np.percentile(cpu[b], 95) * 1e3),
                             speedup=med["numpy"] / med[b], us_per_sample=med[b] / n * 1e6,
                             ns_per_pair=med[b] / (n * max(n_obstacles, 1)) * 1e9,
                             target_ms=target,
                             target=None if target is None else
                             ("met" if med[b] * 1e3 <= target else "not met")))
    say("done\n")
    return rows


def run(quick: bool = False, planners: Sequence[str] = ("dwa", "edwa"),
        progress: bool = False) -> list[dict]:
    """Every measurement of this module as table rows (``quick``: fewer repetitions, under a
    minute); ``progress``: a progress line on stderr."""
    say = progress_line("window bench", progress) or (lambda text: None)
    ref = _numpy_reference(300 if quick else 2000)
    rows = []
    for planner in planners:
        say(f"closed loop {planner}")
        rows.append(closed_loop(planner, "paper_scene_1", repeats=1 if quick else 5))
    repeats = 20 if quick else 200
    cases = {(REFERENCE["samples"], REFERENCE["obstacles"], REFERENCE["horizon_steps"])}
    cases |= {(s, REFERENCE["obstacles"], REFERENCE["horizon_steps"]) for s in SAMPLES}
    cases |= {(REFERENCE["samples"], REFERENCE["obstacles"], h) for h in HORIZONS}
    cases |= {(REFERENCE["samples"], n, REFERENCE["horizon_steps"]) for n in OBSTACLES}
    if quick:
        cases = {c for c in cases if c[0] <= 1600 and c[1] <= 50}
    for k, (s, n, h) in enumerate(sorted(cases, key=lambda c: (c[2], c[1], c[0]))):
        say(f"scaling {k + 1}/{len(cases)}: {s} samples x {n} obstacles x {h} steps")
        rows.append(scaling_case(s, n, h, repeats=max(5, repeats * 800 // max(s * n // 20, 1))
                                 if s * n > 16_000 else repeats))
    for row in rows:
        row["backend"] = _default_backend()
    rows += compare_backends(quick, progress=progress)
    say("done\n")
    for row in rows:
        row["numpy_ref_us"] = ref
    return rows


def format_table(rows: Sequence[dict]) -> str:
    """A plain-text table of :func:`run`'s rows, then one line per target (met / not met)."""
    lines = [format_rows(rows, COLUMNS)]
    for row in rows:
        if row.get("target") is not None:
            lines.append(f"target {row['case'].removeprefix('backends: ')}: compiled search "
                         f"{row['cpu_median_ms']:.4g} ms median CPU per step (p95 "
                         f"{row['cpu_p95_ms']:.4g}), target <= {row['target_ms']:g} ms: "
                         f"{row['target']}; {row['speedup']:.3g}x the numpy path")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (under a "
                        "minute)")
    parser.add_argument("--backends", action="store_true",
                        help="only the numpy-vs-compiled comparison of the search")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress line (it is shown on stderr when that is a terminal)")
    args = parser.parse_args(argv)
    progress = not args.no_progress and sys.stderr.isatty()
    if args.backends:
        rows = compare_backends(args.quick, progress=progress)
        if not rows:
            print("numba is not installed: no compiled backend to compare")
            return 0
        ref = _numpy_reference(300 if args.quick else 2000)
        for row in rows:
            row["numpy_ref_us"] = ref
        print(format_table(rows))
        return 0
    print(format_table(run(quick=args.quick, progress=progress)))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
