"""One episode as a picklable task, and the top-level function that runs it in any worker.

A task says which scene (a ready :class:`~edwa_opt.scenario.Scenario`, or a
:class:`RandomSceneSpec` rebuilt bit for bit in the worker from its seed), which planner with
which options, and which extra columns to put in front of the metrics. :func:`run_episode` is a
module-level function, so a spawned process or a Dask worker can import and call it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from edwa_opt.fixtures import random_scene
from edwa_opt.metrics import episode_metrics
from edwa_opt.presets import DEFAULT_PRESET, get_preset
from edwa_opt.registry import make_planner
from edwa_opt.scenario import Scenario
from edwa_opt.simulator import EpisodeLog, simulate
from edwa_opt.validation import require_int

__all__ = ["RandomSceneSpec", "EpisodeTask", "EpisodeResult", "run_episode", "WALL_CLOCK_COLUMNS"]

# Metric columns measured with a wall clock: the only ones that differ between two runs of the
# same sweep (they depend on the machine's load, not on the seed).
WALL_CLOCK_COLUMNS = ("compute_median_ms", "compute_p95_ms", "compute_max_ms")


@dataclass(frozen=True, slots=True)
class RandomSceneSpec:
    """Arguments of :func:`edwa_opt.fixtures.random_scene` (the rest are its defaults)."""

    seed: int
    n_static: int
    n_moving: int = 0

    def __post_init__(self) -> None:
        require_int("seed", self.seed, lo=0)
        require_int("n_static", self.n_static, lo=0)
        require_int("n_moving", self.n_moving, lo=0)

    def build(self) -> Scenario:
        return random_scene(self.seed, self.n_static, self.n_moving)


@dataclass(frozen=True, slots=True)
class EpisodeTask:
    """One (scene, planner) episode to run.

    Parameters
    ----------
    scene_id : str
        Stable identifier of the scene within the experiment (part of the result's key).
    planner : str
        Registered planner name.
    scene : Scenario or RandomSceneSpec
    options : tuple of (str, value)
        Planner options passed to :func:`edwa_opt.make_planner`.
    max_steps : int, optional
        Step cap overriding the scenario's.
    columns : tuple of (str, value)
        Extra columns written before the metrics (family, seed, ...).
    keep_log : bool
        Return the full :class:`~edwa_opt.simulator.EpisodeLog` (for figures), not only the row.
    record_predictions : bool
        Keep each step's predicted trajectory in the log (for animations).
    preset : str, optional
        Preset of the planner's defaults (:func:`edwa_opt.available_presets`); the library's
        default when None. The preset also says how the robot is simulated
        (:attr:`edwa_opt.presets.Preset.simulation`: ``"paper"`` moves it by the program's
        Euler step; ``"robust"`` ends an episode ``"stuck"`` when the robot makes no progress).
    """

    scene_id: str
    planner: str
    scene: Scenario | RandomSceneSpec
    options: tuple[tuple[str, Any], ...] = ()
    max_steps: int | None = None
    columns: tuple[tuple[str, Any], ...] = ()
    keep_log: bool = False
    record_predictions: bool = False
    preset: str | None = None

    def scenario(self) -> Scenario:
        return self.scene.build() if isinstance(self.scene, RandomSceneSpec) else self.scene


@dataclass(frozen=True, slots=True)
class EpisodeResult:
    """The row of one episode (key columns, extra columns, then every metric) and its log."""

    row: Mapping[str, Any]
    log: EpisodeLog | None = field(default=None)


def run_episode(task: EpisodeTask, *, observer=None) -> EpisodeResult:
    """Build the scene and the planner, simulate, and measure (spawn-safe, top-level).

    ``observer`` is passed to :func:`~edwa_opt.simulator.simulate` (in-process callers only,
    e.g. a progress bar that counts the steps)."""
    scenario = task.scenario()
    preset = get_preset(DEFAULT_PRESET if task.preset is None else task.preset)
    planner = make_planner(task.planner, preset=preset, **dict(task.options))
    log = simulate(planner, scenario, max_steps=task.max_steps,
                   record_predictions=task.record_predictions, observer=observer,
                   plant=preset.simulation.plant, stuck=preset.simulation.stuck)
    metrics = episode_metrics(log)
    row = {"scene_id": task.scene_id, "planner": task.planner, **dict(task.columns)}
    row.update((k, v) for k, v in metrics.items() if k != "planner")
    return EpisodeResult(row=row, log=log if task.keep_log else None)
