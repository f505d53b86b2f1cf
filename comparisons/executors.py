"""One executor interface for running episodes: in-process, a local process pool, or Dask.

Every executor maps a top-level (picklable, spawn-safe) function over a list of picklable
items and yields ``(index, result)`` pairs as they complete, in whatever order. Callers that
need a deterministic output sort by a stable key afterwards; nothing here depends on the
order of completion, so a sweep's results are the same whatever the number of workers.

- :class:`SerialExecutor`: ``workers = 1``, runs in the calling process (easy to debug).
- :class:`ProcessPoolExecutor`: ``workers = N > 1``, :mod:`concurrent.futures` with the
  ``spawn`` start method (no state inherited by fork, the same behaviour on every OS).
- :class:`DaskExecutor`: a Dask distributed scheduler at ``ADDRESS`` (extra ``[dask]``,
  imported only when used).

:func:`run_tasks` drives any of them with a tqdm progress bar (rate and ETA).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
from typing import Any, Callable, Iterator, Protocol, Sequence

from edwa_opt.errors import ConfigurationError, OptionalDependencyError

__all__ = [
    "Executor",
    "SerialExecutor",
    "ProcessPoolExecutor",
    "DaskExecutor",
    "make_executor",
    "run_tasks",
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


class ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes (:class:`concurrent.futures.ProcessPoolExecutor`).

    ``fn`` must be a module-level function and every item picklable. On an interrupt
    (Ctrl-C) or an error the pending items are cancelled; results already yielded stay with
    the caller.
    """

    def __init__(self, workers: int):
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ConfigurationError(f"workers must be an integer >= 1, got {workers!r}")
        self.workers = workers
        self.description = f"local process pool ({workers} workers)"
        self._pool: cf.ProcessPoolExecutor | None = None

    def map_unordered(self, fn, items):
        if not items:
            return
        with _one_thread_per_worker():   # the workers are spawned by these submits
            if self._pool is None:
                self._pool = cf.ProcessPoolExecutor(
                    max_workers=min(self.workers, len(items)),
                    mp_context=multiprocessing.get_context("spawn"))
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


def make_executor(workers: int = 1, scheduler: str | None = None) -> Executor:
    """The executor for ``--workers N`` / ``--scheduler ADDRESS`` (the scheduler wins)."""
    if scheduler:
        return DaskExecutor(scheduler)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigurationError(f"workers must be an integer >= 1, got {workers!r}")
    return SerialExecutor() if workers == 1 else ProcessPoolExecutor(workers)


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
