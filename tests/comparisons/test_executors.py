"""The executors: workers start single-threaded (BLAS / OpenMP) without touching the caller."""

from __future__ import annotations

import os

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
