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
    assert log.plant == "exact" and log.config["preset"] == "printed-values"
