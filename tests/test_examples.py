"""Every example runs: the scenario files load (TOML and JSON), cover every obstacle kind and
complete an episode; the custom-loop script reaches its goal."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

import edwa_opt  # noqa: F401 - registers every built-in obstacle kind ("sudden" too)
from edwa_opt import load_scenario, make_planner, simulate
from edwa_opt.obstacles import _KINDS

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SCENARIO_FILES = sorted((EXAMPLES / "scenarios").glob("*.*"))


def test_both_formats_are_there_and_every_obstacle_kind_is_used():
    assert {p.suffix for p in SCENARIO_FILES} == {".toml", ".json"}
    used = {o.kind for p in SCENARIO_FILES for o in load_scenario(p).obstacles}
    # Every kind a scenario file can name: the registry of obstacle kinds.
    assert used == set(_KINDS) and {"static", "bouncing", "waypoints", "sudden"} <= used


@pytest.mark.parametrize("path", SCENARIO_FILES, ids=lambda p: p.name)
def test_scenario_file_round_trips_and_runs(path, tmp_path):
    from edwa_opt import save_scenario

    scene = load_scenario(path)
    again = load_scenario(save_scenario(scene, tmp_path / f"again{path.suffix}"))
    assert again.to_dict() == scene.to_dict()
    log = simulate(make_planner("dwa"), scene)
    assert log.outcome == "goal"


def test_custom_loop_script_reaches_the_goal(capsys):
    spec = importlib.util.spec_from_file_location("custom_loop", EXAMPLES / "custom_loop.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    row = module.main("dwa")
    assert row["outcome"] == "goal" and row["planner"] == "dwa"
    assert "dwa on every_obstacle_kind: goal" in capsys.readouterr().out
    # The same planner in the built-in simulator: the Euler plant of the script and the exact
    # arcs differ a little, so the step counts are close but need not be equal.
    log = simulate(make_planner("dwa"), load_scenario(EXAMPLES / "scenarios" /
                                                      "every_obstacle_kind.toml"))
    assert log.outcome == "goal" and abs(log.n_steps - row["steps"]) <= 0.1 * log.n_steps
