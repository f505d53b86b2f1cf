"""One executor interface for running episodes: in-process, a local process pool, or Dask.

Every executor maps a top-level (picklable, spawn-safe) function over a list of picklable
items and yields ``(index, result)`` pairs as they complete, in whatever order. Callers that
need a deterministic output sort by a stable key afterwards; nothing here depends on the
order of completion, so a sweep's results are the same whatever the number of workers.

- :class:`SerialExecutor`: ``workers = 1``, runs in the calling process (easy to debug).
- :class:`ProcessPoolExecutor`: ``workers = N > 1``, :mod:`concurrent.futures` with the
  ``forkserver`` start method on Linux (workers forked from a clean server process that
  imported the numerical stack once: no state inherited from the caller) and ``spawn``
  elsewhere. The pool
  is created once per executor and reused by every ``map_unordered`` call; each worker runs
  :func:`warm_worker` once when it starts (imports, the compiled window-search kernel loaded
  from numba's on-disk cache), so no episode pays the start-up.
- :class:`DaskExecutor`: a Dask distributed scheduler at ``ADDRESS`` (extra ``[dask]``,
  imported only when used).

:func:`run_tasks` drives any of them with a tqdm progress bar (rate and ETA).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import sys
from typing import Any, Callable, Iterator, Protocol, Sequence

from edwa_opt.errors import ConfigurationError, OptionalDependencyError

__all__ = [
    "Executor",
    "SerialExecutor",
    "ProcessPoolExecutor",
    "DaskExecutor",
    "make_executor",
    "run_tasks",
    "warm_worker",
    "worker_info",
    "DEFAULT_START_METHOD",
    "START_METHODS",
]


class Executor(Protocol):
    """Runs ``fn`` on every item and yields ``(index, result)`` as results arrive."""

    description: str

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]
                      ) -> Iterator[tuple[int, Any]]:
        ...

    def close(self) -> None:
        ...


class SerialExecutor:
    """Run every item in the calling process, in order."""

    description = "in-process (1 worker)"

    def map_unordered(self, fn, items):
        for i, item in enumerate(items):
            yield i, fn(item)

    def close(self) -> None:
        """Nothing to release."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


#: Start methods of :class:`ProcessPoolExecutor`.
START_METHODS = ("spawn", "forkserver")
#: Modules the fork server imports once before forking workers (``start_method="forkserver"``).
FORKSERVER_PRELOAD = ("numpy", "scipy.stats", "casadi", "edwa_opt", "edwa_opt.planners",
                      "comparisons.episodes", "comparisons._warm_kernel")
#: The start method of a local pool: ``"forkserver"`` on Linux (measured with
#: ``python -m comparisons.sweep_scaling``: a worker starts in ~0.03 CPU s instead of ~1.7 and
#: exits without the interpreter's ~0.5 s teardown), ``"spawn"`` elsewhere.
DEFAULT_START_METHOD = "forkserver" if sys.platform.startswith("linux") else "spawn"
#: The environment the fork server was started with (None until it is).
_SERVER_ENV: dict[str, str] | None = None
_DEFAULT = object()   # ProcessPoolExecutor's initializer: warm_worker unless given


class ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes (:class:`concurrent.futures.ProcessPoolExecutor`).

    ``fn`` must be a module-level function and every item picklable. On an interrupt
    (Ctrl-C) or an error the pending items are cancelled; results already yielded stay with
    the caller. Items are sent one per message, in the order given (episodes take 0.1-10 s,
    so a message's ~1 ms costs nothing, and one item at a time balances the load: give the
    longest first).

    Parameters
    ----------
    workers : int
        Worker processes (≥ 1; one is a pool too, e.g. to measure the start-up).
    initializer : callable, optional
        Module-level function each worker runs once when it starts (:func:`warm_worker` by
        default; None runs nothing).
    start_method : {"spawn", "forkserver"}, optional
        :data:`DEFAULT_START_METHOD` when None. ``"spawn"``: every worker is a fresh interpreter that imports everything
        itself. ``"forkserver"`` (POSIX only): one server process imports
        :data:`FORKSERVER_PRELOAD` once and every worker is forked from it, so a worker's
        start-up is a fork, not a second import of the numerical stack, and a worker exits
        without the interpreter's teardown. The server is started once per calling process
        and keeps the environment it started with; a pool created when the caller's
        environment differs from that one is spawned instead (``used_start_method`` says
        which was used), so a worker always sees the caller's environment.
    """

    def __init__(self, workers: int, initializer: Callable[[], Any] | None = _DEFAULT,
                 start_method: str | None = None):
        start_method = DEFAULT_START_METHOD if start_method is None else start_method
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ConfigurationError(f"workers must be an integer >= 1, got {workers!r}")
        if start_method not in START_METHODS:
            raise ConfigurationError(f"start_method must be one of {START_METHODS}, got "
                                     f"{start_method!r}")
        self.start_method = start_method
        self.used_start_method: str | None = None   # set when the pool is created
        self.workers = workers
        self.initializer = warm_worker if initializer is _DEFAULT else initializer
        self.description = f"local process pool ({workers} workers)"
        self._pool: cf.ProcessPoolExecutor | None = None

    def map_unordered(self, fn, items):
        if not items:
            return
        if self._pool is None and self.initializer is not None:
            # compile the kernel here, once, if numba's on-disk cache is cold (else every
            # worker would compile it at the same time); outside the one-thread environment,
            # which is the workers' and not the caller's
            from formulations import search_kernel

            search_kernel.warmup()
        with _one_thread_per_worker():   # the workers are started by these submits
            if self._pool is None:
                context = multiprocessing.get_context(_start_method(self.start_method))
                self.used_start_method = context.get_start_method()
                self._pool = cf.ProcessPoolExecutor(
                    max_workers=self.workers, mp_context=context,
                    initializer=self.initializer)
            futures = {self._pool.submit(fn, item): i for i, item in enumerate(items)}
        try:
            for fut in cf.as_completed(futures):
                yield futures[fut], fut.result()
        finally:
            for fut in futures:
                fut.cancel()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _start_method(wanted: str) -> str:
    """``wanted``, or ``"spawn"`` when the fork server already runs with another environment
    than the caller's now (its workers would inherit the old one)."""
    global _SERVER_ENV
    if wanted != "forkserver":
        return wanted
    if _SERVER_ENV is None:
        multiprocessing.get_context("forkserver").set_forkserver_preload(list(FORKSERVER_PRELOAD))
        _SERVER_ENV = dict(os.environ)   # the server starts with the pool's first worker
        return wanted
    return wanted if _SERVER_ENV == dict(os.environ) else "spawn"


#: Thread-pool sizes a spawned worker starts with, unless the user set them: the workers
#: are the parallelism, and a BLAS or OpenMP pool per worker would oversubscribe the cores
#: (OpenBLAS spins its threads while waiting).
WORKER_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                     "NUMBA_NUM_THREADS")


@contextlib.contextmanager
def _one_thread_per_worker():
    """Set :data:`WORKER_THREAD_ENV` to 1 (where unset) while workers are spawned (they
    inherit the environment and read it when numpy loads), then restore it."""
    added = [k for k in WORKER_THREAD_ENV if k not in os.environ]
    os.environ.update({k: "1" for k in added})
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


#: What :func:`warm_worker` did in this process (empty until it runs): ``calls`` (how many
#: times it ran), ``pid``, ``cpu_start`` (CPU seconds of the process when it began: the
#: interpreter and the spawn bootstrap), ``cpu_ready`` (CPU seconds when it ended),
#: ``wall_ready`` (:func:`time.time` then), ``preloaded`` (the modules already imported when it
#: began: by the spawn bootstrap or the fork server), ``import_cpu`` (CPU seconds of each import and of
#: the kernel warm-up), ``threads`` (the thread variables seen) and ``kernel`` (whether the
#: compiled kernel is available).
_WORKER_INFO: dict[str, Any] = {}


def warm_worker() -> None:
    """Prepare a worker once, when it starts: import the numerical stack and the planners, and
    load the compiled window-search kernel (numba's ``cache=True`` on-disk cache; compiled
    once per machine, never per episode), timing each part in CPU seconds
    (:func:`worker_info`). Runs again only in a new process."""
    import importlib
    import time

    info = _WORKER_INFO
    info["calls"] = info.get("calls", 0) + 1
    if info["calls"] > 1:
        return
    info["pid"] = os.getpid()
    info["cpu_start"] = time.process_time()
    info["threads"] = {k: os.environ.get(k) for k in WORKER_THREAD_ENV}
    names = ("numpy", "scipy.stats", "casadi", "numba", "edwa_opt", "edwa_opt.planners",
             "comparisons.episodes")
    info["preloaded"] = [name for name in names if name in sys.modules]
    parts = {}
    for name in names:
        t = time.process_time()
        try:
            importlib.import_module(name)
        except ImportError:   # numba is optional; anything else fails in the episode
            pass
        parts[name] = time.process_time() - t
    t = time.process_time()
    from formulations import search_kernel

    info["kernel"] = search_kernel.warmup()
    parts["kernel warm-up"] = time.process_time() - t
    info["import_cpu"] = parts
    info["cpu_ready"] = time.process_time()
    info["wall_ready"] = time.time()


def worker_info(_=None) -> dict[str, Any]:
    """A copy of what :func:`warm_worker` recorded in this process (module-level, so it can be
    mapped over a pool to ask each worker)."""
    return dict(_WORKER_INFO, pid=os.getpid())


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise OptionalDependencyError(
            "a Dask scheduler needs dask.distributed: pip install 'edwa-opt[dask]' "
            "(or pip install 'dask[distributed]')") from None
    return distributed


class DaskExecutor:
    """Submit every item to a Dask distributed scheduler.

    Parameters
    ----------
    address : str
        Scheduler address, e.g. ``tcp://10.0.0.5:8786`` (``dask scheduler`` prints it).
    timeout : float
        Seconds to wait for the connection.

    Raises
    ------
    OptionalDependencyError
        When ``dask[distributed]`` is not installed (the message says how to install it).
    ConfigurationError
        When no scheduler answers at ``address``.
    """

    def __init__(self, address: str, timeout: float = 10.0):
        distributed = _import_distributed()
        if not isinstance(address, str) or not address:
            raise ConfigurationError(f"scheduler address must be a non-empty string, got {address!r}")
        try:
            self._client = distributed.Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigurationError(f"cannot connect to the Dask scheduler at {address!r}: "
                                     f"{exc}") from None
        self._as_completed = distributed.as_completed
        self.address = address
        self.description = f"Dask scheduler at {address}"

    def map_unordered(self, fn, items):
        if not items:
            return
        # pure=False: identical items (a rerun) are distinct tasks, never deduplicated by key.
        futures = [self._client.submit(fn, item, pure=False) for item in items]
        index = {fut.key: i for i, fut in enumerate(futures)}
        try:
            for fut in self._as_completed(futures, loop=self._client.loop):
                yield index[fut.key], fut.result()
        finally:
            self._client.cancel(futures)

    def close(self) -> None:
        self._client.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def make_executor(workers: int = 1, scheduler: str | None = None,
                  start_method: str | None = None) -> Executor:
    """The executor for ``--workers N`` / ``--scheduler ADDRESS`` (the scheduler wins) /
    ``--start-method`` (of a local pool, see :class:`ProcessPoolExecutor`)."""
    if scheduler:
        return DaskExecutor(scheduler)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigurationError(f"workers must be an integer >= 1, got {workers!r}")
    return SerialExecutor() if workers == 1 else ProcessPoolExecutor(
        workers, start_method=start_method)


def run_tasks(executor: Executor, fn: Callable[[Any], Any], items: Sequence[Any],
              on_result: Callable[[int, Any], None], *, progress: bool = True,
              desc: str = "episodes") -> int:
    """Run ``fn`` over ``items`` with ``executor``, calling ``on_result(index, result)`` in the
    calling process as each finishes, under a progress bar with rate and ETA on stderr (only
    when stderr is a terminal and ``progress``).

    Returns
    -------
    int
        The number of results handled (all of them unless an exception escapes).
    """
    from tqdm.auto import tqdm

    done = 0
    # disable=None: tqdm hides the bar when stderr is not a terminal (a pipe, a CI log).
    with tqdm(total=len(items), desc=desc, unit="ep", disable=None if progress else True,
              dynamic_ncols=True, smoothing=0.1) as bar:
        for i, result in executor.map_unordered(fn, items):
            on_result(i, result)
            done += 1
            bar.update(1)
    return done
