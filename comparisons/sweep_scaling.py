"""Do sweep workers scale? The load-independent overheads of a process-pool sweep, measured.

Wall-clock episodes per second show the scaling only on idle cores. What does not depend on
the machine's load is CPU time and counts, so this measures, for each number of workers, on
the same episodes (:func:`comparisons.sweep.sweep_tasks`, in the order
:func:`comparisons.sweep.run_sweep` submits them):

- wall time and episodes per second (load-dependent: say so when quoting it);
- the workers' total CPU time (``resource.getrusage(RUSAGE_CHILDREN)`` once the pool has
  been shut down and its processes reaped) and, inside each worker, the CPU seconds of each
  episode (:func:`time.process_time`);
- each worker's start-up: CPU seconds until :func:`comparisons.executors.warm_worker` finished
  (interpreter, spawn bootstrap, imports, the compiled kernel's cache load), split by import,
  and its wall seconds from the first submit to ready;
- the bytes and CPU time of pickling each task (in the caller) and each returned row (in the
  worker), and the messages per task (concurrent.futures sends one task per message);
- planner construction per episode (CPU seconds in ``make_planner``), the NMPC program
  cache's hits and misses per worker (:data:`formulations.nmpc._cached_program`), and the
  numba kernels' on-disk cache hits and misses per worker (``cache=True`` must hit: a miss
  is a compile in that worker).

The ratio CPU-per-episode(N workers) / CPU-per-episode(1 worker) close to 1, with a start-up
that is small against the sweep, is the evidence that N workers give N× the episodes per
second on N idle cores. Run::

    python -m comparisons.sweep_scaling                  # dwa + edwa-error + a few NMPC
    python -m comparisons.sweep_scaling --workers 1,2 -K 6 --nmpc-scenes 1 --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import resource
import sys
import time
from dataclasses import replace
from typing import Any, Sequence

from .episodes import run_episode
from .executors import DEFAULT_START_METHOD, START_METHODS, ProcessPoolExecutor, warm_worker
from .sweep import SweepConfig, sweep_tasks, task_order

__all__ = ["profiling_worker_init", "profiled_episode", "profile_workers", "scaling_table",
           "main"]

_PLANNER_CPU: list[float] = []


def profiling_worker_init() -> None:
    """The sweep's :func:`~comparisons.executors.warm_worker`, then a timer around
    ``make_planner`` as :func:`comparisons.episodes.run_episode` calls it (this process only)."""
    warm_worker()
    from . import episodes

    build = episodes.make_planner

    def timed_make_planner(*args, **kwargs):
        t = time.process_time()
        try:
            return build(*args, **kwargs)
        finally:
            _PLANNER_CPU.append(time.process_time() - t)

    episodes.make_planner = timed_make_planner


def _numba_cache() -> dict[str, int]:
    """On-disk cache hits and misses (compiles) of the window-search kernels in this process."""
    from formulations import search_kernel

    hits = misses = 0
    for name in ("static_kernel", "sampled_kernel", "score_kernel"):
        stats = getattr(getattr(search_kernel, name), "stats", None)
        if stats is not None:
            hits += sum(stats.cache_hits.values())
            misses += sum(stats.cache_misses.values())
    return {"hits": hits, "misses": misses}


def profiled_episode(task) -> dict[str, Any]:
    """:func:`~comparisons.episodes.run_episode` with its CPU time, its planner construction's,
    the pickled size of its result, and the worker's cache counters (spawn-safe, top-level)."""
    from formulations.nmpc import _cached_program

    from .executors import worker_info

    _PLANNER_CPU.clear()
    t = time.process_time()
    result = run_episode(task)
    cpu = time.process_time() - t
    t = time.process_time()
    blob = pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL)
    info = worker_info()
    program = _cached_program.cache_info()
    return {"pid": os.getpid(), "planner": task.planner, "cpu": cpu,
            "planner_cpu": sum(_PLANNER_CPU), "result_bytes": len(blob),
            "result_pickle_cpu": time.process_time() - t, "numba": _numba_cache(),
            "process_cpu": time.process_time(),
            "nmpc_program": {"hits": program.hits, "misses": program.misses},
            "startup": {k: info.get(k) for k in ("cpu_start", "cpu_ready", "wall_ready",
                                                 "import_cpu", "calls", "threads")}}


_IMPORT_PROBE = """
import json, sys, time
parts = {}
for name in sys.argv[1:]:
    t = time.process_time()
    if name == "kernel warm-up":
        from formulations import search_kernel
        search_kernel.warmup()
    else:
        __import__(name)
    parts["kernel warm-up" if name.endswith("_warm_kernel") else name] = \
        time.process_time() - t
parts["total before exit"] = time.process_time()
print(json.dumps(parts))
"""


def import_costs() -> dict[str, float]:
    """CPU seconds a fresh interpreter (what a spawned worker is) spends on each import of
    :data:`~comparisons.executors.FORKSERVER_PRELOAD`, on the kernel's cache load, in all
    (``total before exit``), and at exit (the child's CPU from ``getrusage`` minus that)."""
    import subprocess

    from .executors import FORKSERVER_PRELOAD, _one_thread_per_worker

    with _one_thread_per_worker():
        cpu0 = _children_cpu()
        out = subprocess.run([sys.executable, "-c", _IMPORT_PROBE, *FORKSERVER_PRELOAD],
                             capture_output=True, text=True, check=True, env=dict(os.environ))
        total = _children_cpu() - cpu0
    parts = json.loads(out.stdout)
    parts["exit"] = total - parts["total before exit"]
    return parts


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def profile_workers(config: SweepConfig, workers: Sequence[int] = (1, 2),
                    start_method: str | None = None) -> list[dict]:
    """Run the sweep's episodes on a process pool of each size in ``workers`` and measure.

    One worker is a pool too (not the in-process executor), so every size pays the same
    start-up and messages. Returns one record per size (see :func:`scaling_table`)."""
    start_method = start_method or DEFAULT_START_METHOD
    tasks = sorted(sweep_tasks(config), key=task_order)
    t = time.process_time()
    task_bytes = [len(pickle.dumps(task, protocol=pickle.HIGHEST_PROTOCOL)) for task in tasks]
    task_pickle_cpu = (time.process_time() - t) / len(tasks)
    out = []
    for n in workers:
        records = []
        cpu0, t0 = _children_cpu(), time.time()
        with ProcessPoolExecutor(n, initializer=profiling_worker_init,
                                 start_method=start_method) as pool:
            for _, rec in pool.map_unordered(profiled_episode, tasks):
                records.append(rec)
            pool_method = pool.used_start_method
        wall = time.time() - t0
        worker_cpu = _children_cpu() - cpu0   # the pool is shut down: its workers are reaped
        if pool_method == "forkserver":
            # the workers are the fork server's children, not ours: their own count (without
            # their exit; the server's imports are paid once, outside the workers)
            worker_cpu = sum(r["process_cpu"] for r in {r["pid"]: r for r in records}.values())
        by_pid: dict[int, dict] = {}
        for rec in records:
            w = by_pid.setdefault(rec["pid"], {"episodes": 0, "cpu": 0.0,
                                               "startup": rec["startup"]})
            w["episodes"] += 1
            w["cpu"] += rec["cpu"]
            # cumulative counters: the worker's last record holds its totals
            w["numba"], w["nmpc_program"] = rec["numba"], rec["nmpc_program"]
            w["process_cpu"] = max(w.get("process_cpu", 0.0), rec["process_cpu"])
        episodes_cpu = sum(r["cpu"] for r in records)
        startup_cpu = [w["startup"]["cpu_ready"] for w in by_pid.values()]
        per_planner: dict[str, list] = {}
        for rec in records:
            per_planner.setdefault(rec["planner"], []).append(rec)
        out.append({
            "workers": n, "start_method": pool_method, "episodes": len(records), "wall_s": wall,
            "episodes_per_s": len(records) / wall, "worker_cpu_s": worker_cpu,
            "cpu_per_episode_s": worker_cpu / len(records),
            "episode_cpu_s": episodes_cpu,
            "startup_cpu_s_per_worker": sum(startup_cpu) / len(startup_cpu),
            "bootstrap_cpu_s": sum(w["startup"]["cpu_start"] for w in by_pid.values())
            / len(by_pid),
            "startup_wall_s_per_worker": sum(w["startup"]["wall_ready"] - t0
                                             for w in by_pid.values()) / len(by_pid),
            "import_cpu_s": {k: sum(w["startup"]["import_cpu"][k] for w in by_pid.values())
                             / len(by_pid)
                             for k in next(iter(by_pid.values()))["startup"]["import_cpu"]},
            "episode_cpu_per_episode_s": episodes_cpu / len(records),
            "between_tasks_cpu_s": sum(w["process_cpu"] - w["cpu"] - w["startup"]["cpu_ready"]
                                       for w in by_pid.values()),
            "other_cpu_s": worker_cpu - sum(w["process_cpu"] for w in by_pid.values()),
            "task_bytes_mean": sum(task_bytes) / len(task_bytes),
            "task_pickle_cpu_s": task_pickle_cpu,
            "result_bytes_mean": sum(r["result_bytes"] for r in records) / len(records),
            "result_pickle_cpu_s": sum(r["result_pickle_cpu"] for r in records) / len(records),
            "messages_per_task": 1,
            "planner_cpu_s": {p: sum(r["planner_cpu"] for r in rs) / len(rs)
                              for p, rs in per_planner.items()},
            "episode_cpu_s_by_planner": {p: sum(r["cpu"] for r in rs) / len(rs)
                                         for p, rs in per_planner.items()},
            "per_worker": [{"pid": pid, "episodes": w["episodes"], "episode_cpu_s": w["cpu"],
                            "startup_cpu_s": w["startup"]["cpu_ready"],
                            "init_calls": w["startup"]["calls"],
                            "threads": w["startup"]["threads"], "numba_cache": w["numba"],
                            "nmpc_program_cache": w["nmpc_program"]}
                           for pid, w in sorted(by_pid.items())]})
    return out


def scaling_table(records: Sequence[dict]) -> str:
    """The measurements as text, with the ratios against the first size."""
    base = records[0]
    lines = [f"start method: {base['start_method']}",
             "workers  episodes  wall s  ep/s  worker CPU s  CPU/ep s  ratio  episode CPU/ep s"
             "  ratio  start-up CPU s  start-up wall s  between tasks CPU s  exit CPU s"]
    for r in records:
        lines.append(
            f"{r['workers']:>7}  {r['episodes']:>8}  {r['wall_s']:6.1f}  {r['episodes_per_s']:4.2f}"
            f"  {r['worker_cpu_s']:12.1f}  {r['cpu_per_episode_s']:8.3f}"
            f"  {r['cpu_per_episode_s'] / base['cpu_per_episode_s']:5.2f}"
            f"  {r['episode_cpu_per_episode_s']:16.3f}"
            f"  {r['episode_cpu_per_episode_s'] / base['episode_cpu_per_episode_s']:5.2f}"
            f"  {r['startup_cpu_s_per_worker']:14.2f}  {r['startup_wall_s_per_worker']:15.2f}"
            f"  {r['between_tasks_cpu_s']:19.2f}  {r['other_cpu_s']:10.2f}")
    last = records[-1]
    lines += [
        "",
        f"wall-clock speed-up {last['workers']} vs {base['workers']} workers: "
        f"{last['episodes_per_s'] / base['episodes_per_s']:.2f}x (depends on the machine's "
        "load; the CPU/ep ratio does not)",
        f"start-up CPU s per worker: {last['startup_cpu_s_per_worker']:.2f}, of which "
        f"{last['bootstrap_cpu_s']:.2f} before the initialiser (interpreter, spawn bootstrap, "
        "the main module's imports), then: " + ", ".join(
            f"{k} {v:.2f}" for k, v in last["import_cpu_s"].items()),
        f"pickled per episode: task {last['task_bytes_mean']:.0f} B "
        f"({last['task_pickle_cpu_s'] * 1e3:.2f} ms), result {last['result_bytes_mean']:.0f} B "
        f"({last['result_pickle_cpu_s'] * 1e3:.2f} ms); {last['messages_per_task']} message "
        "per task",
        "episode CPU s by planner: " + ", ".join(
            f"{p} {v:.3f}" for p, v in last["episode_cpu_s_by_planner"].items()),
        "planner construction CPU s per episode: " + ", ".join(
            f"{p} {v:.4f}" for p, v in last["planner_cpu_s"].items())]
    for r in records:
        for w in r["per_worker"]:
            lines.append(f"  {r['workers']} workers, pid {w['pid']}: {w['episodes']} episodes, "
                         f"{w['episode_cpu_s']:.1f} CPU s, initialiser ran {w['init_calls']}x, "
                         f"numba cache {w['numba_cache']}, NMPC program cache "
                         f"{w['nmpc_program_cache']}, threads "
                         f"{sorted(set(w['threads'].values()), key=str)}")
    return "\n".join(lines)


def _ints(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected integers separated by commas, got "
                                         f"{text!r}") from None
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"every entry must be >= 1, got {text!r}")
    return values


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m comparisons.sweep_scaling",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--workers", type=_ints, default=(1, 2), help="pool sizes (default 1,2)")
    p.add_argument("-K", "--n-scenes", type=int, default=8,
                   help="scenes of the window planners (dwa, edwa-error)")
    p.add_argument("--nmpc-scenes", type=int, default=1, help="scenes of the NMPC (0: none)")
    p.add_argument("--density", type=int, default=10, help="obstacles per scene")
    p.add_argument("--max-steps", type=int, default=300, help="step cap per episode")
    p.add_argument("--start-method", choices=START_METHODS, default=DEFAULT_START_METHOD,
                   help=f"how workers start (default {DEFAULT_START_METHOD}, as the sweep's)")
    p.add_argument("--json", help="also write the records to this file")
    args = p.parse_args(argv)
    imports = import_costs()
    print("a fresh interpreter's CPU s (a spawned worker's start-up): " + ", ".join(
        f"{k} {v:.2f}" for k, v in imports.items()), flush=True)
    window = SweepConfig(planners=("dwa", "edwa-error"), n_scenes=args.n_scenes,
                         densities=(args.density,), motions=("static",),
                         max_steps=args.max_steps)
    configs = [window]
    if args.nmpc_scenes:
        configs.append(replace(window, planners=("nmpc",), n_scenes=args.nmpc_scenes))
    merged: list[dict] = []
    for config in configs:
        records = profile_workers(config, args.workers, args.start_method)
        merged.append({"planners": list(config.planners), "n_scenes": config.n_scenes,
                       "records": records})
        print(f"== {', '.join(config.planners)}: {config.n_scenes} scenes × "
              f"{len(config.planners)} planners, {args.density} obstacles, "
              f"≤ {args.max_steps} steps", flush=True)
        print(scaling_table(records), flush=True)
        print(flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"imports": imports, "runs": merged}, fh, indent=2, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
