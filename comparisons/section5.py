"""The paper's Section 5 experiment: DWA, EDWA and NMPC following a global path along a corridor
when a ball suddenly rolls across the robot's way (Figures 9-11), on sensor readings only.

For each planner: the outcome, how far the robot backs off (loss of progress along the initial
global path, and distance driven backwards), how far it leaves the path, path smoothness (σ(ω),
mean |Δω|, dramatic changes of ω and v, total turning), the re-plans, and the ω and v traces.
One figure: the map with the global path, every trajectory and the ball's track; v and ω
against time below (Figure 11's panels).

Run it::

    python -m comparisons.section5 --out results/section5                  # the paper's setting
    python -m comparisons.section5 --reverse-speed 0.2                      # the robot may reverse
    python -m comparisons.section5 --prediction constant_velocity           # tracked ball
    python -m comparisons.section5 --reversing                              # back-off table

``--reversing`` runs the forward-only robot and a reversing one (:data:`REVERSE_SPEED`, each
planner's velocity term ``velocity_rule="forward"``) and sets each planner's back-off
(:func:`edwa_opt.metrics.back_off`) beside what the paper states (:data:`PAPER_BACK_OFF`).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from edwa_opt.metrics import back_off
from edwa_opt.navigation import NavigationResult, navigate
from edwa_opt.navigation.fixtures import get_navigation_fixture
from edwa_opt.navigation.metrics import moving_obstacle_gap, navigation_metrics, progress_loss
from edwa_opt.plotting import (draw_start_goal, fit_limits, place_legend, plot_velocities,
                               save_figure)
from edwa_opt.registry import available_planners, planner_spec

from .figures import comparable_duration
from .results import write_rows_csv

__all__ = ["map_background", "SECTION5_PLANNERS", "SECTION5_COLUMNS", "Section5Result", "run_section5",
           "section5_figure", "BACK_OFF_PLANNERS", "BACK_OFF_COLUMNS", "REVERSE_SPEED",
           "PAPER_BACK_OFF", "BackOffResult", "run_back_off", "main"]

#: The planners compared, in this order, when registered.
SECTION5_PLANNERS = ("dwa", "edwa", "nmpc")
#: The columns of the printed table and the CSV file.
SECTION5_COLUMNS = ("planner", "outcome", "sim_time", "path_length", "back_off",
                    "reverse_distance", "progress_loss", "max_deviation", "min_moving_gap",
                    "min_clearance", "omega_std", "mean_abs_domega", "omega_changes", "v_changes",
                    "heading_variation", "replans", "compute_median_ms")


@dataclass(frozen=True)
class Section5Result:
    """The runs (by planner), their metric rows, and the files written."""

    experiment: str
    runs: Mapping[str, NavigationResult]
    rows: Sequence[dict]
    files: Mapping[str, Path] = field(default_factory=dict)

    def to_text(self) -> str:
        """The metric table as aligned text."""
        def cell(v):
            return f"{v:.4g}" if isinstance(v, float) else str(v)

        table = [SECTION5_COLUMNS] + [tuple(cell(r[c]) for c in SECTION5_COLUMNS) for r in self.rows]
        widths = [max(len(row[i]) for row in table) for i in range(len(SECTION5_COLUMNS))]
        return "\n".join("  ".join(v.rjust(w) for v, w in zip(row, widths)) for row in table)


def run_section5(planners: Sequence[str] | None = None, experiment: str = "corridor_sudden_obstacle",
                 *, options: Mapping[str, Mapping] | None = None, out=None,
                 max_steps: int | None = None, prediction: str = "static",
                 reverse_speed: float = 0.0) -> Section5Result:
    """Run every planner on the experiment and measure it.

    Parameters
    ----------
    planners : sequence of str, optional
        Registered planner names; :data:`SECTION5_PLANNERS` that are registered when omitted.
    experiment : str
        A navigation fixture name.
    options : mapping planner -> options, optional
        Planner options (``make_planner`` keywords), per planner.
    out : path, optional
        Folder for ``section5.csv`` and ``section5.png``; nothing is written when omitted.
    max_steps : int, optional
        Step cap override.
    prediction : {"static", "constant_velocity"}
        ``"static"`` (the paper): planners see a snapshot of the sensor's returns.
        ``"constant_velocity"``: returns on the ball carry its velocity (an ideal tracker) and
        every planner is built with ``prediction="constant_velocity"``.
    reverse_speed : float
        Largest reversing speed of the robot, m/s (v_min = -reverse_speed); 0 as in Section 4.
    """
    names = tuple(p for p in SECTION5_PLANNERS if p in available_planners()) \
        if planners is None else tuple(planners)
    if prediction not in ("static", "constant_velocity"):
        raise ValueError(f"prediction must be 'static' or 'constant_velocity', got {prediction!r}")
    exp = get_navigation_fixture(experiment)
    if reverse_speed:
        exp = replace(exp, robot=exp.robot.replace(v_min=-float(reverse_speed)))
    extra = {}
    if prediction == "constant_velocity":
        exp = replace(exp, navigation=replace(exp.navigation, track_velocities=True))
        extra = {"prediction": prediction}
    options = options or {}
    runs = {name: navigate(name, exp, max_steps=max_steps, **{**extra, **options.get(name, {})})
            for name in names}
    rows = [navigation_metrics(r) for r in runs.values()]
    files: dict[str, Path] = {}
    if out is not None:
        out = Path(out)
        files["csv"] = write_rows_csv(out / "section5.csv", rows,
                                      list(rows[0]) if rows else SECTION5_COLUMNS)
        files["figure"] = save_figure(section5_figure(experiment, runs), out / "section5.png")
    return Section5Result(experiment, runs, rows, files)


#: The planners of the back-off table, in this order, when registered: the module's planners
#: and EDWA with eq. 10 as its text intends (the paper's EDWA statement applies to both).
BACK_OFF_PLANNERS = ("dwa", "edwa", "edwa-error", "nmpc")
#: The reversing robot's largest reversing speed, m/s (v_min = -REVERSE_SPEED). Neither the
#: paper nor DESIGN.md gives one: a third of the Section 5 robot's 0.6 m/s forward limit, the
#: value the cylinder-field sweep uses (comparisons.sweep), reachable from rest in one 0.1 s
#: step at the robot's 2 m/s².
REVERSE_SPEED = 0.2
#: What Section 5 states about each planner's back-off (no distance is printed; Figures 9-10).
PAPER_BACK_OFF = {
    "dwa": ("long", "Fig. 9 (DWA): the robot \"stops briefly and then retreats a long distance "
                    "along the oblique rear when the obstacle approaches\""),
    "edwa": ("short", "Fig. 10 (EDWA): the robot \"stops for a short period of time and then "
                      "backs up a short distance when the obstacle is approaching\""),
    "edwa-error": ("short", "Fig. 10 (EDWA, the paper's one algorithm): \"backs up a short "
                            "distance\""),
    "nmpc": ("-", "not in the paper"),
}
#: The columns of the back-off table and of ``back_off.csv``.
BACK_OFF_COLUMNS = ("robot", "planner", "outcome", "steps", "reversed", "first_reverse_time",
                    "back_off", "back_off_start", "back_off_end", "reverse_distance",
                    "progress_loss", "min_ball_gap", "paper")


@dataclass(frozen=True)
class BackOffResult:
    """The back-off experiment: the runs by robot label and planner, one row per run (keys
    :data:`BACK_OFF_COLUMNS` plus ``paper_statement``), the ball's appearance time and the files
    written."""

    experiment: str
    reverse_speed: float
    appear_time: float
    runs: Mapping[str, Mapping[str, NavigationResult]]
    rows: Sequence[dict]
    files: Mapping[str, Path] = field(default_factory=dict)

    def to_text(self) -> str:
        """The table as aligned text, then the paper's statements it is set beside."""
        def cell(v):
            if isinstance(v, bool):
                return "yes" if v else "no"
            return f"{v:.3g}" if isinstance(v, float) else str(v)

        table = [BACK_OFF_COLUMNS] + [tuple(cell(r[c]) for c in BACK_OFF_COLUMNS)
                                      for r in self.rows]
        widths = [max(len(row[i]) for row in table) for i in range(len(BACK_OFF_COLUMNS))]
        lines = ["  ".join(v.rjust(w) for v, w in zip(row, widths)) for row in table]
        lines.append(f"back_off: the largest retreat driven backwards from t = "
                     f"{self.appear_time:g} s (the ball appears), m; times in s; min_ball_gap: "
                     f"smallest robot-to-ball gap, m; progress_loss: ground lost along the "
                     f"initial global path, m.")
        statements = dict.fromkeys(r["paper_statement"] for r in self.rows)
        lines += [f"paper: {text}" for text in statements]
        return "\n".join(lines)


def _reversing_options(name: str) -> dict:
    """``velocity_rule="forward"`` for a planner that has the option (eq. 8 as max(v, 0)/v_max,
    see :func:`formulations.costs.velocity`): with the affine default a reversing robot's
    velocity term rewards standing still."""
    return {"velocity_rule": "forward"} if "velocity_rule" in planner_spec(name).option_names() \
        else {}


def run_back_off(planners: Sequence[str] | None = None,
                 experiment: str = "corridor_sudden_obstacle", *,
                 reverse_speed: float = REVERSE_SPEED, out=None, max_steps: int | None = None,
                 prediction: str = "static") -> BackOffResult:
    """Section 5 with the forward-only robot and with a reversing one: each planner's back-off.

    Every planner runs the experiment twice through :func:`run_section5`: forward-only
    (v_min = 0, as the default command) and reversing (v_min = -``reverse_speed``, with
    ``velocity_rule="forward"`` where the planner has it). Each run's back-off is
    :func:`edwa_opt.metrics.back_off` measured from the ball's appearance on.

    Parameters
    ----------
    planners : sequence of str, optional
        Registered planner names; the registered :data:`BACK_OFF_PLANNERS` when omitted.
    experiment : str
        A navigation fixture name.
    reverse_speed : float
        The reversing robot's largest reversing speed, m/s (> 0).
    out : path, optional
        Folder for ``back_off.csv`` and ``back_off.png`` (the reversing robot's runs).
    max_steps : int, optional
        Step cap override.
    prediction : {"static", "constant_velocity"}
        As in :func:`run_section5`.

    Returns
    -------
    BackOffResult
    """
    if not (isinstance(reverse_speed, (int, float)) and reverse_speed > 0):
        raise ValueError(f"reverse_speed must be > 0 m/s for the reversing robot, got "
                         f"{reverse_speed!r}")
    names = tuple(p for p in BACK_OFF_PLANNERS if p in available_planners()) \
        if planners is None else tuple(planners)
    exp = get_navigation_fixture(experiment)
    appear = min((float(getattr(o, "appear_time", 0.0)) for o in exp.scenario.obstacles),
                 default=0.0)
    robots = {"forward-only": (0.0, {}),
              f"reversing {reverse_speed:g} m/s": (float(reverse_speed),
                                                     {n: _reversing_options(n) for n in names})}
    runs, rows = {}, []
    for label, (speed, options) in robots.items():
        result = run_section5(names, experiment, options=options, max_steps=max_steps,
                              prediction=prediction, reverse_speed=speed)
        runs[label] = result.runs
        for name, res in result.runs.items():
            log = res.log
            b = back_off(log.states, log.times, since=appear)
            short, statement = PAPER_BACK_OFF.get(name, ("-", "not in the paper"))
            rows.append({
                "robot": label, "planner": name, "outcome": log.outcome, "steps": log.n_steps,
                "reversed": b.reversed, "first_reverse_time": b.first_reverse_time,
                "back_off": b.distance, "back_off_start": b.start_time,
                "back_off_end": b.end_time, "reverse_distance": b.reversed_distance,
                "progress_loss": progress_loss(log.states[:, :2], res.initial_path),
                "min_ball_gap": moving_obstacle_gap(log), "paper": short,
                "paper_statement": statement})
    files: dict[str, Path] = {}
    if out is not None:
        out = Path(out)
        files["csv"] = write_rows_csv(out / "back_off.csv", rows,
                                      [*BACK_OFF_COLUMNS, "paper_statement"])
        reversing = runs[next(reversed(robots))]
        files["figure"] = save_figure(section5_figure(experiment, reversing),
                                      out / "back_off.png")
    return BackOffResult(experiment, float(reverse_speed), appear, runs, rows, files)


def section5_figure(experiment: str, runs: Mapping[str, NavigationResult]):
    """The map, the initial global path, each planner's trajectory and re-planned paths, the
    ball's track; v and ω against time below."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    exp = get_navigation_fixture(experiment)
    fig = Figure(figsize=(11.0, 8.0), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=(1.1, 1.0))
    ax = top.subplots()
    x0, x1, y0, y1 = exp.grid.bounds
    ax.imshow(exp.grid.occupied, origin="lower", extent=(x0, x1, y0, y1), cmap="Greys",
              vmin=0, vmax=1.6, interpolation="nearest")
    first = next(iter(runs.values()), None)
    if first is not None:
        p = first.initial_path
        ax.plot(p[:, 0], p[:, 1], color="tab:blue", lw=1.0, ls="--", label="global path (A*)")
        ball = first.log.obstacle_positions[:, 0]
        ax.plot(ball[:, 0], ball[:, 1], color="tab:purple", lw=1.0, label="ball (MO)")
        ax.add_patch(Circle(ball[-1], first.log.obstacle_radii[0], color="tab:purple", alpha=0.5))
    paths = []
    for name, res in runs.items():
        xy = res.log.states[:, :2]
        paths.append(xy)
        line, = ax.plot(xy[:, 0], xy[:, 1], lw=1.6, label=f"{name} ({res.log.outcome})")
        for event in res.events[1:]:
            ax.plot(event.path[:, 0], event.path[:, 1], color=line.get_color(), lw=0.6, ls=":")
            paths.append(event.path)
    draw_start_goal(ax, exp.scenario.start, exp.scenario.goal, exp.scenario.goal_tolerance,
                    span=max(x1 - x0, y1 - y0))
    fit_limits(ax, exp.grid.bounds, np.asarray(exp.scenario.start[:2]),
               np.asarray(exp.scenario.goal), *paths)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{experiment}: trajectories (dotted: re-planned global paths)")
    place_legend(ax, "right")
    axes = bottom.subplots(2, 1, sharex=True)
    for res in runs.values():
        plot_velocities(res.log, axes)
    span = comparable_duration([res.log for res in runs.values()])
    if span is not None:
        axes[0].set_xlim(0.0, 1.05 * span)
    axes[0].set_title("v and ω against time (Figure 11)")
    return fig


def map_background(experiment: str):
    """``background(ax)`` drawing the experiment's occupancy map (for
    :func:`edwa_opt.plotting.animate_episode`)."""
    exp = get_navigation_fixture(experiment)

    def draw(ax) -> None:
        x0, x1, y0, y1 = exp.grid.bounds
        ax.imshow(exp.grid.occupied, origin="lower", extent=(x0, x1, y0, y1), cmap="Greys",
                  vmin=0, vmax=1.6, interpolation="nearest", zorder=0)
    return draw


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m comparisons.section5``: run, print the table, write CSV and figure."""
    parser = argparse.ArgumentParser(prog="python -m comparisons.section5",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--planners", default=None,
                        help="comma-separated planner names (default: dwa, edwa, nmpc if "
                             "registered)")
    parser.add_argument("--experiment", default="corridor_sudden_obstacle")
    parser.add_argument("--max-steps", type=int, default=None)
    parser.add_argument("--prediction", choices=("static", "constant_velocity"),
                        default="static", help="obstacle prediction of every planner")
    parser.add_argument("--reverse-speed", type=float, default=None,
                        help="largest reversing speed, m/s (default 0: forward only; with "
                             f"--reversing, the reversing robot's, default {REVERSE_SPEED:g})")
    parser.add_argument("--reversing", action="store_true",
                        help="run the forward-only and the reversing robot (velocity_rule="
                             "'forward'), print the back-off table beside the paper's "
                             "statements, write back_off.csv and back_off.png")
    parser.add_argument("--out", default="results/section5", help="output folder")
    args = parser.parse_args(argv)
    planners = None if args.planners is None else tuple(args.planners.split(","))
    if args.reversing:
        speed = REVERSE_SPEED if args.reverse_speed is None else args.reverse_speed
        result = run_back_off(planners, args.experiment, reverse_speed=speed, out=args.out,
                              max_steps=args.max_steps, prediction=args.prediction)
    else:
        result = run_section5(planners, args.experiment, out=args.out,
                              max_steps=args.max_steps, prediction=args.prediction,
                              reverse_speed=args.reverse_speed or 0.0)
    print(result.to_text())
    for path in result.files.values():
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
