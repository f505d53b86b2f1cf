"""The executors: workers start single-threaded (BLAS / OpenMP) without touching the caller."""

from __future__ import annotations

import os

import pytest

from comparisons.executors import WORKER_THREAD_ENV, ProcessPoolExecutor, SerialExecutor


def _thread_env(_):
    return {k: os.environ.get(k) for k in WORKER_THREAD_ENV}


def test_spawned_workers_get_one_thread_each_and_the_caller_keeps_its_environment(monkeypatch):
    for key in WORKER_THREAD_ENV:
        monkeypatch.delenv(key, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")   # a user's own setting is kept
    with ProcessPoolExecutor(2) as pool:
        seen = [env for _, env in pool.map_unordered(_thread_env, [0, 1, 2])]
    assert len(seen) == 3
    for env in seen:
        assert env["OMP_NUM_THREADS"] == "3"
        assert all(env[k] == "1" for k in WORKER_THREAD_ENV if k != "OMP_NUM_THREADS")
    assert all(os.environ.get(k) is None for k in WORKER_THREAD_ENV if k != "OMP_NUM_THREADS")
    # in-process execution changes nothing
    assert [env for _, env in SerialExecutor().map_unordered(_thread_env, [0])][0][
        "OPENBLAS_NUM_THREADS"] is None


def test_each_worker_runs_the_initialiser_once_single_threaded_with_the_kernel_loaded():
    from comparisons.executors import worker_info
    from formulations import search_kernel

    with ProcessPoolExecutor(2) as pool:
        infos = [info for _, info in pool.map_unordered(worker_info, range(6))]
        again = [info for _, info in pool.map_unordered(worker_info, range(2))]
    pids = {info["pid"] for info in infos + again}
    assert 1 <= len(pids) <= 2 and os.getpid() not in pids      # the pool is reused
    for info in infos + again:
        assert info["calls"] == 1                                # once per process
        assert info["cpu_ready"] >= info["cpu_start"] >= 0
        assert info["kernel"] is search_kernel.available()
        assert set(info["import_cpu"]) >= {"numpy", "casadi", "kernel warm-up"}
    # the caller itself never ran the initialiser
    assert worker_info()["pid"] == os.getpid() and "calls" not in worker_info()


def test_no_initialiser_and_bad_start_method():
    from comparisons.executors import make_executor, worker_info
    from edwa_opt.errors import ConfigurationError

    with ProcessPoolExecutor(1, initializer=None) as pool:
        (_, info), = pool.map_unordered(worker_info, [0])
    assert "calls" not in info
    with pytest.raises(ConfigurationError, match="start_method"):
        ProcessPoolExecutor(2, start_method="fork")
    assert make_executor(2, start_method="forkserver").start_method == "forkserver"


_FORKSERVER_SCRIPT = """
import json, os
from comparisons.executors import ProcessPoolExecutor, worker_info
out = []
for marker in (None, "1", None):
    if marker is None:
        os.environ.pop("EDWA_TEST_MARKER", None)
    else:
        os.environ["EDWA_TEST_MARKER"] = marker
    with ProcessPoolExecutor(2, start_method="forkserver") as pool:
        infos = [i for _, i in pool.map_unordered(worker_info, range(3))]
        seen = [v for _, v in pool.map_unordered(os.getenv, ["EDWA_TEST_MARKER"] * 2)]
        out.append({"used": pool.used_start_method, "infos": infos, "seen": seen})
print(json.dumps(out))
"""


@pytest.mark.skipif("forkserver" not in __import__("multiprocessing").get_all_start_methods(),
                    reason="no fork server on this platform")
def test_forkserver_workers_are_warm_forks_and_a_changed_environment_falls_back_to_spawn():
    import json
    import subprocess
    import sys

    from formulations import search_kernel

    done = subprocess.run([sys.executable, "-c", _FORKSERVER_SCRIPT], capture_output=True,
                          text=True, check=True, env=dict(os.environ))
    first, changed, again = json.loads(done.stdout.strip().splitlines()[-1])
    assert [first["used"], changed["used"], again["used"]] == ["forkserver", "spawn",
                                                               "forkserver"]
    for run in (first, again):
        for info in run["infos"]:
            assert info["calls"] == 1 and info["kernel"] is search_kernel.available()
            assert set(info["threads"].values()) == {"1"}
            # the numerical stack came from the server: imported before the initialiser ran
            assert {"numpy", "scipy.stats", "casadi", "comparisons.episodes"} <= set(
                info["preloaded"])
        assert run["seen"] == [None, None]
    assert changed["seen"] == ["1", "1"]      # the spawned pool sees the caller's environment
