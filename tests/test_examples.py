"""Every example runs: the scenario files load (TOML and JSON), cover every obstacle kind and
complete an episode; the custom-loop script reaches its goal."""

from __future__ import annotations

import importlib
import importlib.util
import re
import sys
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
    assert any(load_scenario(p).walls for p in SCENARIO_FILES)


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


# -- the planner plugin example (examples/plugin_planner) --------------------------------------
PLUGIN = EXAMPLES / "plugin_planner"


def _declared_entry_points() -> dict[str, str]:
    import tomllib

    project = tomllib.loads((PLUGIN / "pyproject.toml").read_text())["project"]
    return dict(project["entry-points"]["edwa_opt.planners"])


@pytest.fixture
def plugin_on_path(tmp_path, monkeypatch):
    """The example's source on sys.path with the metadata pip would write for it (its own
    pyproject's entry points), and the registry's discovery state reset around the test."""
    from edwa_opt import registry

    info = tmp_path / "meta" / "edwa_potential_field-0.1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: edwa-potential-field\n"
                                   "Version: 0.1.0\n")
    lines = "".join(f"{k} = {v}\n" for k, v in _declared_entry_points().items())
    (info / "entry_points.txt").write_text(f"[{registry.PLUGIN_GROUP}]\n{lines}")
    monkeypatch.syspath_prepend(str(PLUGIN / "src"))
    monkeypatch.syspath_prepend(str(tmp_path / "meta"))
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(registry, "_PENDING", None)
    importlib.invalidate_caches()
    yield
    sys.modules.pop("edwa_potential_field", None)


def test_plugin_example_lists_documents_runs_and_conforms_in_part(plugin_on_path, capsys,
                                                                  tmp_path):
    from comparisons.cli import main

    assert _declared_entry_points() == {"potential-field": "edwa_potential_field:SPEC"}
    assert main(["list"]) == 0
    assert "potential-field" in capsys.readouterr().out
    assert main(["list", "--options", "potential-field"]) == 0
    text = capsys.readouterr().out
    for option in ("repulsion", "influence", "swirl", "k_omega", "slow_radius", "dt", "alpha"):
        assert f"  {option} " in text
    assert "number in (0, inf)" in text and "vortex field" in text
    # A fresh process discovers the plugin from the metadata on its path alone.
    import os
    import subprocess

    root = Path(__file__).resolve().parent.parent
    path = os.pathsep.join(p for p in sys.path if p in (str(tmp_path / "meta"),
                                                         str(PLUGIN / "src")))
    done = subprocess.run(
        [sys.executable, "-m", "comparisons.cli", "run", "--planner", "potential-field",
         "--scenario", "paper_scene_2", "--set", "swirl=1.0", "--no-plots"],
        env={**os.environ, "PYTHONPATH": os.pathsep.join([path, str(root)])},
        cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert re.search(r"outcome +goal", done.stdout)
    # The protocol's rules up to the one it is honest about lacking: no look-ahead, so a
    # boxed-in robot is not reported infeasible.
    from edwa_opt import make_planner
    from edwa_opt.conformance import PlannerConformanceError, check_planner

    with pytest.raises(PlannerConformanceError) as info:
        check_planner(make_planner("potential-field"))
    assert info.value.rule == "boxed_in"


@pytest.mark.slow
def test_plugin_example_pip_installed_appears_in_the_cli_and_runs(tmp_path):
    """The real thing: pip installs the example (into a target directory, not into the shared
    environment) and the ``edwa-opt`` command line, in a fresh process, lists, runs and sweeps
    its planner."""
    import os
    import shutil
    import subprocess

    source = shutil.copytree(PLUGIN, tmp_path / "src_copy")  # the build writes beside it
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                    "--no-index", "--quiet", "--target", str(target), str(source)],
                   check=True, capture_output=True, text=True)
    root = Path(__file__).resolve().parent.parent
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(target), str(root)]),
           "MPLBACKEND": "Agg"}

    def cli(*args: str) -> str:
        done = subprocess.run([sys.executable, "-m", "comparisons.cli", *args], env=env,
                              cwd=tmp_path, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr
        return done.stdout

    assert "potential-field" in cli("list")
    assert "outcome" in cli("run", "--planner", "potential-field", "--scenario",
                            "paper_scene_2", "--no-gif", "--out", str(tmp_path / "run"))
    assert (tmp_path / "run" / "paper_scene_2_potential-field_steps.csv").is_file()
    cli("sweep", "--planners", "potential-field,goal-seeking", "-K", "1", "--densities", "5",
        "--motions", "static", "--compare", "potential-field:goal-seeking", "--no-progress",
        "--out", str(tmp_path / "sweep"))
    episodes = (tmp_path / "sweep" / "episodes.csv").read_text()
    assert "potential-field" in episodes
