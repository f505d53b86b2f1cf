"""The IR-SIM bridge: the world file, IR-SIM's plant, and outcomes against the built-in
simulator. Skipped without the ``irsim`` extra (except the missing-extra message)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from edwa_opt import get_fixture, make_planner, simulate
from edwa_opt.errors import ConfigurationError, OptionalDependencyError
from formulations.dynamics import unicycle_step


def test_missing_extra_names_the_install_line(monkeypatch):
    from edwa_opt.bridges import irsim as bridge

    monkeypatch.setitem(sys.modules, "irsim", None)      # import irsim raises ImportError
    with pytest.raises(OptionalDependencyError, match=r"pip install 'edwa-opt\[irsim\]'"):
        bridge.run_in_irsim(make_planner("goal-seeking"), get_fixture("classic"))


def test_world_dict_holds_the_scenario():
    from edwa_opt.bridges.irsim import POINT_ROBOT_RADIUS, world_dict

    scene = get_fixture("paper_scene_1")
    world = world_dict(scene)
    xmin, xmax, ymin, ymax = scene.bounds
    assert world["world"]["offset"] == [xmin, ymin]
    assert world["world"]["width"] == xmax - xmin and world["world"]["step_time"] == scene.dt
    (bot,) = world["robot"]
    assert bot["state"] == list(scene.start) and bot["goal"][:2] == list(scene.goal)
    assert bot["goal_threshold"] == scene.goal_tolerance
    assert bot["shape"]["radius"] == POINT_ROBOT_RADIUS          # the paper's point robot
    obstacles = world["obstacle"]
    assert len(obstacles) == len(scene.obstacles)
    assert [o["shape"]["radius"] for o in obstacles] == list(scene.obstacles.radii)
    moving = [o.get("kinematics", {}).get("name") == "omni" for o in obstacles]
    assert moving == list(scene.obstacles.moving_mask)
    assert all(o.get("static") for o, m in zip(obstacles, moving) if not m)


irsim = pytest.importorskip("irsim", reason="the irsim extra is not installed")


def test_importing_irsim_through_the_bridge_prints_nothing():
    # irsim prints every matplotlib backend it fails to load; the bridge keeps stdout clean.
    import os
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    env = {**os.environ, "PYTHONPATH": str(root), "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-c", "from edwa_opt.bridges.irsim import "
                           "import_irsim; import_irsim()"], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""


def test_world_file_loads_in_irsim(tmp_path):
    from edwa_opt.bridges.irsim import scenario_to_world

    scene = get_fixture("paper_scene_2")
    path = scenario_to_world(scene, tmp_path / "scene2.yaml")
    env = irsim.make(str(path), headless=True, log_level="WARNING")
    try:
        assert len(env.obstacle_list) == len(scene.obstacles)
        np.testing.assert_allclose(np.ravel(env.robot_list[0].state)[:3], scene.start)
        centers = np.array([np.ravel(o.state)[:2] for o in env.obstacle_list])
        np.testing.assert_allclose(centers, scene.obstacles.positions([0.0])[0])
    finally:
        env.end(ending_time=0.0)
    with pytest.raises(ConfigurationError, match=r"\.yaml"):
        scenario_to_world(scene, tmp_path / "scene2.toml")


@pytest.mark.parametrize("planner", ["dwa", "edwa-error"])
def test_same_plant_gives_the_built_in_simulators_episode(planner):
    from edwa_opt.bridges.irsim import run_in_irsim

    scene = get_fixture("paper_scene_1")
    # The plants are compared, not the observers: the bridge tells the planner an obstacle's
    # mean velocity over the step, the simulator its velocity now; at a bounce they differ, and
    # a constant-velocity prediction (the default preset's) then plans with other obstacle
    # paths (measured: a 0.08 m/s difference at step 213 flipped a near-tie of edwa-error
    # once the robust preset's slowdown changed the route). A static snapshot sees the same.
    ours = simulate(make_planner(planner, prediction="static"), scene)
    theirs = run_in_irsim(make_planner(planner, prediction="static"), scene, plant="exact")
    assert theirs.outcome == ours.outcome == "goal"                 # IR-SIM judged arrival
    assert "IR-SIM reported arrival" in theirs.message
    assert theirs.n_steps == ours.n_steps
    np.testing.assert_allclose(theirs.states, ours.states, atol=1e-9)
    np.testing.assert_allclose(theirs.obstacle_positions, ours.obstacle_positions, atol=1e-9)


def test_irsim_plant_is_the_forward_euler_step_and_obstacles_follow_the_scenario():
    from edwa_opt.bridges.irsim import run_in_irsim

    scene = get_fixture("paper_scene_1")
    log = run_in_irsim(make_planner("edwa-error"), scene, max_steps=40)
    assert log.n_steps == 40 and log.outcome == "timeout"
    euler = np.array([unicycle_step(log.states[k, :3], log.commands[k], scene.dt,
                                    integrator="euler") for k in range(log.n_steps)])
    diff = euler - log.states[1:, :3]
    diff[:, 2] = (diff[:, 2] + np.pi) % (2 * np.pi) - np.pi          # IR-SIM wraps θ
    np.testing.assert_allclose(diff, 0.0, atol=1e-9)
    np.testing.assert_allclose(log.obstacle_positions, scene.obstacles.positions(log.times),
                               atol=1e-9)


def test_irsim_judges_a_collision():
    from edwa_opt.bridges.irsim import run_in_irsim

    scene = get_fixture("paper_scene_1")
    ours = simulate(make_planner("goal-seeking"), scene)
    theirs = run_in_irsim(make_planner("goal-seeking"), scene, plant="exact")
    assert ours.outcome == theirs.outcome == "collision"
    # IR-SIM checks shapes at the sample instants, ours sweeps each step: at most a step later.
    assert ours.n_steps <= theirs.n_steps <= ours.n_steps + 1
    with pytest.raises(ConfigurationError, match="plant must be one of"):
        run_in_irsim(make_planner("goal-seeking"), scene, plant="rk4")


def test_irsim_plant_agrees_on_the_outcome_of_paper_scene_2():
    # IR-SIM's Euler step differs from the exact arc by O(v·ω·dt²) per step; on Scene 2 the
    # runs have the margin for the outcome to be the same (DWA on Scene 1 has not: it collides
    # under the Euler plant, which the bridge reports and the built-in simulator cannot).
    from edwa_opt.bridges.irsim import run_in_irsim

    scene = get_fixture("paper_scene_2")
    ours = simulate(make_planner("edwa-error"), scene)
    theirs = run_in_irsim(make_planner("edwa-error"), scene, plant="irsim")
    assert ours.outcome == theirs.outcome == "goal"
    assert abs(theirs.n_steps - ours.n_steps) <= 3
