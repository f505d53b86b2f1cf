"""Contact rate on seeded moving scenes, per preset and planner (issue 12 item 5).

The scenes are the soak test's moving scenes (``tests/test_soak.py``):
``random_scene(15000 + k, 10, 5)`` for k = 0 … n − 1, ten static and five bouncing obstacles
between the paper's start and goal. Each (preset, planner, scene) episode is one
:func:`comparisons.episodes.run_episode`: the planner built by
``make_planner(planner, preset=preset)`` (under ``robust`` that includes the recovery wrapper)
and simulated with the preset's plant and stuck criterion. The paper's presets score a static
snapshot of the obstacles; ``robust``, the library's default, predicts them at constant
velocity.

Per (preset, planner) the table gives the scenes, the contact rate (outcome ``collision``),
the goal, timeout and stuck rates, and of the stuck episodes how many had a recovery
behaviour started (``recoveries`` > 0; issue 12: none may end stuck without it).

Run ``python -m comparisons.moving_contact`` (100 scenes for the window planners, 20 for the
NMPC, presets ``paper`` and ``robust``; ``--help`` for the options).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Sequence

from edwa_opt.presets import get_preset

from .episodes import EpisodeTask, RandomSceneSpec, run_episode

__all__ = ["BASE_SEED", "SPLIT", "tasks", "summarise", "format_table", "main"]

BASE_SEED = 15_000
"""Scene k is ``random_scene(BASE_SEED + k, *SPLIT)``, the soak test's moving scenes."""
SPLIT = (10, 5)
"""Static and moving obstacles per scene."""


def tasks(presets: Sequence[str], planners: Sequence[str], scenes: int,
          nmpc_scenes: int) -> list[EpisodeTask]:
    """One task per (preset, planner, scene); planners whose name starts with ``nmpc`` get
    ``nmpc_scenes`` scenes, the others ``scenes``."""
    for p in presets:
        get_preset(p)  # an unknown name fails before any episode runs
    out = []
    for preset in presets:
        for planner in planners:
            n = nmpc_scenes if planner.startswith("nmpc") else scenes
            for k in range(n):
                out.append(EpisodeTask(
                    scene_id=f"moving_{BASE_SEED + k}", planner=planner,
                    scene=RandomSceneSpec(BASE_SEED + k, *SPLIT), preset=preset,
                    columns=(("preset", preset), ("seed", BASE_SEED + k))))
    return out


def summarise(rows: Sequence[dict]) -> list[dict]:
    """Per (preset, planner): scenes and the outcome rates, stuck episodes and how many of
    them had a recovery started."""
    out = []
    for key in dict.fromkeys((r["preset"], r["planner"]) for r in rows):
        sel = [r for r in rows if (r["preset"], r["planner"]) == key]
        n = len(sel)
        stuck = [r for r in sel if r["outcome"] == "stuck"]
        count = {o: sum(r["outcome"] == o for r in sel) for o in
                 ("goal", "collision", "timeout", "stuck")}
        out.append({"preset": key[0], "planner": key[1], "scenes": n,
                    "contact_rate": count["collision"] / n, "goal_rate": count["goal"] / n,
                    "timeout_rate": count["timeout"] / n, "stuck": count["stuck"],
                    "stuck_with_recovery": sum(int(r["recoveries"]) > 0 for r in stuck),
                    "contacts": [r["seed"] for r in sel if r["outcome"] == "collision"],
                    "errors": n - sum(count.values())})
    return out


def format_table(summary: Sequence[dict]) -> str:
    """The summary as a Markdown table."""
    lines = ["| preset | planner | scenes | contact | goal | timeout | stuck (recovery tried) |",
             "|---|---|---|---|---|---|---|"]
    lines += [f"| {s['preset']} | {s['planner']} | {s['scenes']} | {s['contact_rate']:.1%} | "
              f"{s['goal_rate']:.1%} | {s['timeout_rate']:.1%} | "
              f"{s['stuck']} ({s['stuck_with_recovery']}) |" for s in summary]
    return "\n".join(lines)


def _row(task: EpisodeTask) -> dict:
    row = dict(run_episode(task).row)
    return {k: row[k] for k in ("preset", "seed", "planner", "outcome", "steps", "recoveries",
                                "min_clearance")}


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m comparisons.moving_contact",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--presets", default="paper,robust", help="comma-separated presets")
    ap.add_argument("--planners", default="dwa,edwa-error,nmpc",
                    help="comma-separated planners")
    ap.add_argument("--scenes", type=int, default=100, help="scenes per window planner")
    ap.add_argument("--nmpc-scenes", type=int, default=20, help="scenes per NMPC planner")
    ap.add_argument("--workers", type=int, default=1, help="processes (1: in this one)")
    ap.add_argument("--out", help="write the rows and the summary to this JSON file")
    args = ap.parse_args(argv)
    if args.scenes < 0 or args.nmpc_scenes < 0 or args.workers < 1:
        ap.error("--scenes and --nmpc-scenes must be >= 0 and --workers >= 1")
    todo = tasks(args.presets.split(","), args.planners.split(","), args.scenes,
                 args.nmpc_scenes)
    t0 = time.perf_counter()
    if args.workers == 1:
        rows = [_row(t) for t in todo]
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            rows = list(pool.map(_row, todo, chunksize=4))
    summary = summarise(rows)
    print(format_table(summary))
    print(f"({len(rows)} episodes in {time.perf_counter() - t0:.0f} s)")
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            json.dump({"rows": rows, "summary": summary}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
