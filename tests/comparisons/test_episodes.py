"""An episode task's preset decides the planner's defaults and the simulated plant."""

from __future__ import annotations

import numpy as np

from comparisons.episodes import EpisodeTask, run_episode
from edwa_opt import get_fixture
from formulations.dynamics import unicycle_step


def _task(preset):
    return EpisodeTask(scene_id="s", planner="dwa", scene=get_fixture("program_scene_2"),
                       max_steps=8, keep_log=True, preset=preset)


def test_the_paper_preset_runs_the_programs_planner_on_the_euler_plant():
    log = run_episode(_task("paper")).log
    assert log.plant == "euler" and log.config["preset"] == "paper"
    assert log.config["config"]["search"]["clearance_rule"] == "end"
    # Each applied command moved the robot by the Euler step (position along the old heading).
    for k in range(log.n_steps):
        step = unicycle_step(log.states[k, :3], log.commands[k], log.dt, integrator="euler")
        assert np.allclose(step, log.states[k + 1, :3])


def test_without_a_preset_the_library_default_and_the_exact_plant():
    log = run_episode(_task(None)).log
    assert log.plant == "exact" and log.config["preset"] == "robust"
    assert log.planner == "dwa+recovery" and "recovery" in log.config


def test_the_robust_preset_ends_a_standstill_as_stuck_after_its_recovery():
    """Under the library default an episode that makes no progress ends "stuck" (not a
    timeout), and only after its recovery was tried (the preset's deadline)."""
    from edwa_opt import RobotLimits, Scenario, StaticObstacle

    wall = [StaticObstacle((1.2, y), 0.25) for y in np.arange(-3.0, 3.01, 0.4)]
    closed = Scenario("closed", (-2, 4, -4, 4), (0.0, 0.0, 0.0), (3.0, 0.0), obstacles=wall,
                      max_steps=1500)
    row = run_episode(EpisodeTask(scene_id="c", planner="dwa", scene=closed)).row
    assert row["outcome"] == "stuck" and row["recoveries"] >= 1
    bare = run_episode(EpisodeTask(scene_id="c", planner="dwa", scene=closed,
                                   preset="printed-values", max_steps=400)).row
    assert bare["outcome"] == "timeout" and bare["recoveries"] == 0
