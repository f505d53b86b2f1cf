"""Sweeps: seeds, determinism whatever the executor, resuming after an interrupt or a kill."""

from __future__ import annotations

import csv
import io
import os
import signal
import subprocess
import sys
import time

import pytest

from comparisons import sweep as sweep_module
from comparisons.episodes import WALL_CLOCK_COLUMNS
from comparisons.executors import ProcessPoolExecutor, SerialExecutor
from comparisons.stats import paired_wilcoxon
from comparisons.sweep import SweepConfig, run_sweep, scene_seed, sweep_tasks
from edwa_opt.errors import ConfigurationError, UnknownNameError

PLANNERS = ("dwa", "edwa")
# Small scenes and a short cap keep every episode to about a tenth of a second.
SMALL = dict(planners=PLANNERS, n_scenes=2, densities=(4, 8), max_steps=60)


def deterministic(path):
    """The CSV's rows without the wall-clock columns (the only ones that vary between runs)."""
    rows = list(csv.reader(io.StringIO(path.read_text())))
    keep = [i for i, name in enumerate(rows[0]) if name not in WALL_CLOCK_COLUMNS]
    return [[r[i] for i in keep] for r in rows]


def test_scene_seeds_depend_only_on_base_seed_and_scene():
    a = sweep_tasks(SweepConfig(**SMALL))
    b = sweep_tasks(SweepConfig(**{**SMALL, "n_scenes": 3, "densities": (8, 4)}))
    seeds_a = {t.scene_id: t.scene.seed for t in a}
    seeds_b = {t.scene_id: t.scene.seed for t in b}
    assert all(seeds_b[k] == v for k, v in seeds_a.items())
    assert len(set(seeds_b.values())) == len(seeds_b)            # every scene its own seed
    assert scene_seed(1, 4, "static", 0) != scene_seed(0, 4, "static", 0)
    assert [(t.scene_id, t.planner) for t in a[:3]] == [
        ("n04-static-k0000", "dwa"), ("n04-static-k0000", "edwa"), ("n04-static-k0001", "dwa")]
    moving = [t for t in a if t.scene_id.startswith("n08-moving")][0]
    assert (moving.scene.n_static, moving.scene.n_moving) == (6, 2)


def test_identical_results_with_one_and_two_workers_and_dask(tmp_path):
    config = SweepConfig(**SMALL)
    serial = run_sweep(config, tmp_path / "serial", SerialExecutor(), progress=False)
    with ProcessPoolExecutor(2) as pool:
        run_sweep(config, tmp_path / "pool", pool, progress=False)
    assert serial.ran == len(sweep_tasks(config)) == 16
    # byte-identical: the wall-clock columns live in timings.csv, not in these files
    for name in ("episodes.csv", "summary.csv", "rates.csv", "paired.csv"):
        assert (tmp_path / "serial" / name).read_bytes() == (tmp_path / "pool" / name).read_bytes()
    header = (tmp_path / "serial/episodes.csv").read_text().splitlines()[0].split(",")
    assert not set(WALL_CLOCK_COLUMNS) & set(header)
    timing = list(csv.DictReader(io.StringIO((tmp_path / "pool/timings.csv").read_text())))
    assert len(timing) == 16 and all(float(r["compute_max_ms"]) > 0 for r in timing)

    distributed = pytest.importorskip(
        "distributed", reason="dask[distributed] is not installed (pip install 'edwa-opt[dask]')")
    from comparisons.executors import DaskExecutor

    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None, host="127.0.0.1",
                                  protocol="tcp") as cluster:
        with DaskExecutor(cluster.scheduler_address) as dask:
            run_sweep(config, tmp_path / "dask", dask, progress=False)
    assert (tmp_path / "serial/episodes.csv").read_bytes() == \
        (tmp_path / "dask/episodes.csv").read_bytes()


class _InterruptAfter:
    """An executor that raises KeyboardInterrupt after ``n`` results (Ctrl-C mid-sweep)."""

    description = "interrupting"

    def __init__(self, n):
        self.n = n

    def map_unordered(self, fn, items):
        for i, item in enumerate(items):
            if i == self.n:
                raise KeyboardInterrupt
            yield i, fn(item)

    def close(self):
        pass


def test_interrupted_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    config = SweepConfig(**SMALL)
    run_sweep(config, tmp_path / "whole", progress=False)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(config, tmp_path / "cut", _InterruptAfter(3), progress=False)
    assert len((tmp_path / "cut/episodes.csv").read_text().splitlines()) == 1 + 3
    messages = []
    resumed = run_sweep(config, tmp_path / "cut", progress=False, log=messages.append)
    assert (resumed.ran, resumed.skipped) == (13, 3)
    assert any("resuming: 3 of 16" in m for m in messages)
    assert (tmp_path / "cut/episodes.csv").read_bytes() == \
        (tmp_path / "whole/episodes.csv").read_bytes()
    again = run_sweep(config, tmp_path / "cut", progress=False)   # nothing left to do
    assert (again.ran, again.skipped) == (0, 16)


def test_sweep_killed_with_sigkill_resumes_without_loss_or_duplicates(tmp_path):
    # 100 DWA steps take ~0.15 s: the process can be killed while episodes remain.
    args = ["sweep", "--planners", "dwa", "-K", "3", "--densities", "4", "--max-steps", "100",
            "--no-progress"]
    killed, whole = tmp_path / "killed", tmp_path / "whole"
    proc = subprocess.Popen([sys.executable, "-m", "comparisons.cli", *args, "--out", str(killed)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    episodes = killed / "episodes.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if episodes.exists() and episodes.read_text().count("\n") >= 1 + 2:
            break
        time.sleep(0.005)
    assert proc.poll() is None, f"the sweep ended before it could be killed: {proc.stderr.read()}"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    n_before = episodes.read_text().count("\n") - 1
    assert 2 <= n_before < 6, proc.stderr.read()
    with open(episodes, "a") as fh:       # as if the kill had come in the middle of a write
        fh.write("n04-moving-k0002,dw")

    from comparisons.cli import main

    assert main([*args, "--out", str(killed)]) == 0
    assert main([*args, "--out", str(whole)]) == 0
    assert episodes.read_bytes() == (whole / "episodes.csv").read_bytes()
    keys = [tuple(r[:2]) for r in deterministic(episodes)[1:]]
    assert len(keys) == len(set(keys)) == 6


def test_a_different_base_seed_in_the_same_directory_is_refused(tmp_path):
    run_sweep(SweepConfig(**{**SMALL, "n_scenes": 1}), tmp_path, progress=False)
    with pytest.raises(ConfigurationError, match="other settings.*base_seed"):
        run_sweep(SweepConfig(**{**SMALL, "n_scenes": 1, "base_seed": 5}), tmp_path,
                  progress=False)


def test_summary_files_are_written(tmp_path):
    result = run_sweep(SweepConfig(**{**SMALL, "n_scenes": 1}), tmp_path, progress=False)
    for name in ("episodes", "summary", "rates", "paired", "markdown"):
        assert result.files[name].exists()
    text = (tmp_path / "summary.md").read_text()
    assert "Outcomes (all scenes)" in text and "95% Wilson" in text
    groups = {r["group"] for r in csv.DictReader(open(tmp_path / "rates.csv"))}
    assert groups == {"all", "n04-static", "n04-moving", "n08-static", "n08-moving"}


@pytest.mark.parametrize("changes, error, match", [
    (dict(n_scenes=-1), ConfigurationError, "n_scenes must be an integer >= 1"),
    (dict(densities=()), ConfigurationError, "densities must not be empty"),
    (dict(motions=("flying",)), ConfigurationError, "motions must be among"),
    (dict(moving_fraction=0.0), ConfigurationError, "moving_fraction"),
    (dict(planners=("dwaa",)), UnknownNameError, "unknown planner 'dwaa'"),
    (dict(options={"dwa": {"dvv": 1}}), ConfigurationError, "unknown option"),
    (dict(options={"other": {}}), ConfigurationError, "not in the sweep"),
])
def test_invalid_sweep_configuration(changes, error, match):
    with pytest.raises(error, match=match):
        SweepConfig(**{**SMALL, **changes})


def test_too_dense_a_family_is_a_configuration_error():
    with pytest.raises(ConfigurationError, match="density 400"):
        sweep_tasks(SweepConfig(**{**SMALL, "densities": (400,)}))


def test_paired_summary_agrees_with_the_episode_rows(tmp_path):
    # goal-seeking and dwa both reach the goal on sparse scenes: real pairs to test.
    config = SweepConfig(planners=("goal-seeking", "dwa"), n_scenes=4, densities=(2,),
                         motions=("static",), max_steps=400)
    result = run_sweep(config, tmp_path, progress=False, comparisons=(("dwa", "goal-seeking"),))
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    solved = {}
    for r in rows:
        if r["success"] == "True":
            solved.setdefault(r["scene_id"], {})[r["planner"]] = float(r["omega_std"])
    both = sorted(s for s, v in solved.items() if len(v) == 2)
    assert both, "no scene solved by both planners"
    expected = paired_wilcoxon([solved[s]["dwa"] for s in both],
                               [solved[s]["goal-seeking"] for s in both])
    paired = [r for r in csv.DictReader(open(tmp_path / "paired.csv"))
              if r["group"] == "all" and r["metric"] == "omega_std"]
    assert len(paired) == 1
    assert int(paired[0]["n_pairs"]) == expected["n_pairs"] == len(both)
    assert float(paired[0]["median_diff"]) == pytest.approx(expected["median_diff"])
    assert float(paired[0]["p_value"]) == pytest.approx(expected["p_value"])
    assert any("Paired Wilcoxon" in t.title and t.rows for t in result.tables)


def test_resume_needs_the_resolved_configuration_not_the_same_overrides(tmp_path):
    """Options that spell out the preset's own value give the same resolved configuration:
    the sweep resumes. Another value is refused, naming the first differing key."""
    config = {**SMALL, "n_scenes": 1, "densities": (4,), "motions": ("static",)}
    first = run_sweep(SweepConfig(**config), tmp_path, progress=False)
    assert first.ran == 2
    same = SweepConfig(**config, options={"dwa": {"horizon_steps": 30, "alpha": 0.4}})
    again = run_sweep(same, tmp_path, progress=False, log=lambda *_: None)
    assert (again.ran, again.skipped) == (0, 2)
    with pytest.raises(ConfigurationError, match=r"planner 'dwa' had another configuration "
                                                 r"\(first differing keys: "
                                                 r"config\.objective\.alpha\)"):
        run_sweep(SweepConfig(**config, options={"dwa": {"alpha": 0.5}}), tmp_path,
                  progress=False)


def test_resume_is_refused_when_the_preset_changed_under_the_same_overrides(tmp_path,
                                                                           monkeypatch):
    import dataclasses

    from edwa_opt import presets

    config = SweepConfig(**{**SMALL, "n_scenes": 1, "densities": (4,), "motions": ("static",)})
    run_sweep(config, tmp_path, progress=False)
    default = presets.get_preset(presets.DEFAULT_PRESET)
    changed = dataclasses.replace(default, timing=dataclasses.replace(default.timing,
                                                                      horizon_steps=20))
    monkeypatch.setitem(presets._PRESETS, presets.DEFAULT_PRESET, changed)
    with pytest.raises(ConfigurationError, match=r"first differing keys: "
                                                 r"config\.search\.horizon_steps"):
        run_sweep(config, tmp_path, progress=False)


def test_a_planner_may_be_added_to_a_sweep_directory_and_config_json_lists_the_run(tmp_path):
    import json

    from edwa_opt import resolve_config

    config = {**SMALL, "n_scenes": 1, "densities": (4,), "motions": ("static",)}
    run_sweep(SweepConfig(**{**config, "planners": ("dwa",)}), tmp_path, progress=False)
    both = run_sweep(SweepConfig(**config), tmp_path, progress=False, log=lambda *_: None)
    assert (both.ran, both.skipped) == (1, 1)
    recorded = json.loads((tmp_path / "config.json").read_text())
    assert recorded == {"preset": "robust",               # the library default
                        "planners": {p: resolve_config(p) for p in PLANNERS}}
    manifest = json.loads((tmp_path / "sweep.json").read_text())["defining"]["planners"]
    assert set(manifest) == set(PLANNERS)


def test_a_sweep_under_a_named_preset_runs_every_task_under_it():
    from comparisons.sweep import SweepConfig, sweep_tasks
    from edwa_opt import resolve_config
    from edwa_opt.errors import UnknownNameError

    config = SweepConfig(planners=("dwa",), n_scenes=1, densities=(3,), preset="paper")
    assert {t.preset for t in sweep_tasks(config)} == {"paper"}
    assert config.configuration() == {"preset": "paper",
                                      "planners": {"dwa": resolve_config("dwa", preset="paper")}}
    assert {t.preset for t in sweep_tasks(SweepConfig(planners=("dwa",), n_scenes=1,
                                                      densities=(3,)))} == {None}
    with pytest.raises(UnknownNameError, match="preset"):
        SweepConfig(planners=("dwa",), preset="nope")


def test_task_order_puts_solver_planners_and_dense_scenes_first_and_keeps_the_rest():
    from comparisons.sweep import task_order

    config = SweepConfig(planners=("dwa", "nmpc", "edwa"), n_scenes=2, densities=(4, 8))
    tasks = sweep_tasks(config)
    ordered = sorted(tasks, key=task_order)
    assert sorted(map(id, ordered)) == sorted(map(id, tasks))          # a permutation
    n_nmpc = sum(t.planner == "nmpc" for t in tasks)
    assert {t.planner for t in ordered[:n_nmpc]} == {"nmpc"}
    sizes = [t.scene.n_static + t.scene.n_moving for t in ordered[n_nmpc:]]
    assert sizes == sorted(sizes, reverse=True)
    # within one class the order of sweep_tasks is kept (stable sort)
    same = [t for t in ordered if t.planner != "nmpc" and t.scene.n_moving == 2]
    assert same == [t for t in tasks if t.planner != "nmpc" and t.scene.n_moving == 2]
