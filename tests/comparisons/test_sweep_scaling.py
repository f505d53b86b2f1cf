"""The worker-scaling profile: what it counts, on a tiny sweep (no timing assertions)."""

from __future__ import annotations

from comparisons.sweep import SweepConfig, sweep_tasks
from comparisons.sweep_scaling import import_costs, main, profile_workers, scaling_table
from formulations import search_kernel


def test_profile_counts_every_episode_once_per_pool_size_and_each_worker_warms_once():
    config = SweepConfig(planners=("dwa",), n_scenes=3, densities=(3,), motions=("static",),
                         max_steps=8)
    records = profile_workers(config, (1, 2))
    n = len(sweep_tasks(config))
    assert [r["workers"] for r in records] == [1, 2]
    for r in records:
        assert r["episodes"] == n
        assert sum(w["episodes"] for w in r["per_worker"]) == n
        assert 1 <= len(r["per_worker"]) <= r["workers"]
        assert r["worker_cpu_s"] > r["episode_cpu_s"] > 0     # start-up counted on top
        assert r["task_bytes_mean"] > 0 and r["result_bytes_mean"] > 0
        for w in r["per_worker"]:
            assert w["init_calls"] == 1
            assert set(w["threads"].values()) == {"1"}
            if search_kernel.available():    # cache=True: loaded, never compiled in a worker
                assert w["numba_cache"]["misses"] == 0 and w["numba_cache"]["hits"] > 0
    text = scaling_table(records)
    assert "wall-clock speed-up 2 vs 1 workers" in text and "initialiser ran 1x" in text


def test_import_costs_name_every_part_and_the_exit():
    parts = import_costs()
    assert {"numpy", "casadi", "kernel warm-up", "total before exit", "exit"} <= set(parts)
    assert parts["total before exit"] >= parts["numpy"] >= 0


def test_command_line_writes_json(tmp_path, capsys):
    import json

    out = tmp_path / "scaling.json"
    assert main(["--workers", "1", "-K", "1", "--nmpc-scenes", "0", "--density", "3",
                 "--max-steps", "5", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["runs"][0]["planners"] == ["dwa", "edwa-error"]
    assert data["runs"][0]["records"][0]["episodes"] == 2
    assert "start method: spawn" in capsys.readouterr().out
