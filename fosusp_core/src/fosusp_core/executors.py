"""Executors: where the tasks of a parameter study run.

Three backends behind one :class:`Executor` protocol, interchangeable without a change to the
study: :class:`InProcessExecutor` (sequential, in this process), :class:`ProcessPool` (a local
process pool over all cores, the default) and :class:`DaskExecutor` (Dask distributed: an
existing scheduler at ``tcp://host:port`` or a ``LocalCluster`` it starts). They all run the
same module-level function on the same plain data, so they give identical results; only speed
and fault tolerance differ. ``distributed`` is imported only when a Dask executor is made.

Examples
--------
>>> ex = InProcessExecutor()
>>> sorted(ex.map_unordered(abs, [-1, -2]))
[(0, 1), (1, 2)]
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import importlib
import multiprocessing as mp
import os
import signal
import threading
import uuid
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol, TypeVar

from fosusp_core.errors import ParameterError

__all__ = ["Executor", "InProcessExecutor", "ProcessPool", "DaskExecutor", "EXECUTORS", "make_executor", "cpu_count"]

T = TypeVar("T")
R = TypeVar("R")

EXECUTORS = ("inprocess", "process", "dask")
"""Names accepted by :func:`make_executor`."""


class Executor(Protocol):
    """Runs independent tasks and reports each result as it finishes."""

    @property
    def name(self) -> str:
        """Short label for reports, e.g. ``"process pool (2 workers)"``."""
        ...

    @property
    def workers(self) -> int:
        """Number of tasks that can run at once."""
        ...

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        """Yield ``(i, fn(items[i]))`` for every item, in completion order.

        A task that raises makes the iteration raise; closing the iterator early (or an
        exception in the consumer) cancels the tasks not yet started.
        """
        ...

    def close(self) -> None:
        """Release workers (idempotent)."""
        ...


def cpu_count() -> int:
    """Cores this process may use (CPU affinity, not the machine's total)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _positive_workers(name: str, n: int | None) -> int | None:
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise ParameterError(name, n, "an integer >= 1")
    return n


class InProcessExecutor:
    """Runs tasks one after the other in this process (debugging, tiny studies, profiling)."""

    @property
    def name(self) -> str:
        return "in-process"

    @property
    def workers(self) -> int:
        return 1

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        for i, item in enumerate(items):
            # One core means one BLAS thread too: OpenBLAS's threads (one per core by default)
            # on the small products of a point only wait for each other, and 2-4x slower when
            # other processes load the cores.
            with _blas_threads_limited():
                out = fn(item)
            yield i, out

    def close(self) -> None:
        return None

    def __enter__(self) -> InProcessExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


_BLAS_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
_OPENBLAS_SETTERS = (
    "openblas_set_num_threads",
    "openblas_set_num_threads64_",
    "scipy_openblas_set_num_threads",
    "scipy_openblas_set_num_threads64_",
)


_OPENBLAS_GETTERS = tuple(name.replace("_set_", "_get_") for name in _OPENBLAS_SETTERS)


def _openblas_libs() -> list[Any]:
    """The OpenBLAS libraries loaded in this process (numpy's, scipy's), as ctypes handles."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as f:
            paths = {ln.split()[-1] for ln in f if "openblas" in ln.rsplit("/", 1)[-1].lower() and ".so" in ln}
    except OSError:  # no procfs (not Linux): nothing loaded we can find
        return []
    libs = []
    for path in sorted(paths):
        try:
            libs.append(ctypes.CDLL(path))
        except OSError:
            continue
    return libs


def _call_first(lib: Any, names: Sequence[str], *args: int) -> int | None:
    for name in names:
        fn = getattr(lib, name, None)
        if fn is not None:
            return int(fn(*args))
    return None


def _single_threaded_blas() -> None:
    """Limit BLAS to one thread in this (worker) process.

    One BLAS thread per core is already what a pool of one process per core provides; with
    OpenBLAS's own threads on top, the threads of all workers busy-wait against each other
    (measured: a 2-worker pool 20x slower than one process). The environment variables cover a
    BLAS loaded after this point (spawn); for one already loaded (fork) its setter is called
    directly, as threadpoolctl does.
    """
    for var in _BLAS_ENV:
        os.environ[var] = "1"
    for lib in _openblas_libs():
        _call_first(lib, _OPENBLAS_SETTERS, 1)


@contextlib.contextmanager
def _blas_threads_limited() -> Iterator[None]:
    """One BLAS thread inside the block, the previous count restored after it."""
    saved = [(lib, _call_first(lib, _OPENBLAS_GETTERS)) for lib in _openblas_libs()]
    for lib, _ in saved:
        _call_first(lib, _OPENBLAS_SETTERS, 1)
    try:
        yield
    finally:
        for lib, n in saved:
            if n is not None:
                _call_first(lib, _OPENBLAS_SETTERS, n)


def _worker_init() -> None:
    # Ctrl-C reaches the whole process group; the parent alone decides (saves, cancels), and
    # workers that died of KeyboardInterrupt mid-task would only add tracebacks.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _single_threaded_blas()


class ProcessPool:
    """A local process pool (``concurrent.futures``), started when the executor is made.

    Parameters
    ----------
    workers : int or None
        Worker processes, >= 1 (default: every core this process may use).
    start_method : {"fork", "spawn", "forkserver"} or None
        Default ``fork`` when this process has a single thread (about 100x faster to start
        than ``spawn``, which must import numpy and scipy again in every worker), else
        ``spawn``: forking a process with threads can copy a lock another thread held.

    Raises
    ------
    ParameterError
        For ``workers`` < 1 or an unknown start method.
    """

    def __init__(self, workers: int | None = None, *, start_method: str | None = None) -> None:
        self._workers = _positive_workers("workers", workers) or cpu_count()
        methods = mp.get_all_start_methods()
        if start_method is None:
            start_method = "fork" if "fork" in methods and threading.active_count() == 1 else "spawn"
        if start_method not in methods:
            raise ParameterError("start_method", start_method, "one of " + ", ".join(methods))
        self._method = start_method
        ctx = mp.get_context(start_method)
        self._pool: cf.ProcessPoolExecutor | None = cf.ProcessPoolExecutor(
            self._workers, mp_context=ctx, initializer=_worker_init
        )

    @property
    def name(self) -> str:
        return f"process pool ({self._workers} worker{'s' if self._workers != 1 else ''}, {self._method})"

    @property
    def workers(self) -> int:
        return self._workers

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        if self._pool is None:
            raise ParameterError("executor", "closed", "an open process pool (it was closed)")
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

    def __enter__(self) -> ProcessPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _distributed() -> Any:
    # Imported here, not at module level: the core stays numpy/scipy at import time.
    return importlib.import_module("distributed")


class DaskExecutor:
    """Dask distributed: an existing cluster, or a ``LocalCluster`` started for the run.

    Lost tasks (a worker that dies) are resubmitted by the scheduler to other workers; every
    task still reports exactly one result.

    Parameters
    ----------
    scheduler : str or None
        Address of a running scheduler, e.g. ``"tcp://10.0.0.5:8786"``. Its workers need
        fosusp_core importable.
    local_workers : int or None
        Without ``scheduler``: start a ``LocalCluster`` of this many single-threaded worker
        processes on loopback (127.0.0.1, no dashboard); default every core.
    client : distributed.Client or None
        Use this client (left open by :meth:`close`).
    timeout : float
        Seconds to wait for the scheduler and the local workers.

    Raises
    ------
    ParameterError
        For ``local_workers`` < 1 or a scheduler that cannot be reached in time.
    """

    def __init__(
        self,
        scheduler: str | None = None,
        *,
        local_workers: int | None = None,
        client: Any = None,
        timeout: float = 30.0,
    ) -> None:
        distributed = _distributed()
        _positive_workers("local_workers", local_workers)
        self._cluster: Any = None
        self._closed = False
        self._own_client = client is None
        if client is not None:
            self._client = client
            self._where = f"client {client.scheduler.address}"
        elif scheduler is not None:
            try:
                self._client = distributed.Client(scheduler, timeout=timeout)
            except (OSError, TimeoutError, ValueError) as err:  # ValueError: not an address at all
                msg = f"a reachable Dask scheduler address such as tcp://HOST:PORT ({' '.join(str(err).split())})"
                raise ParameterError("scheduler", scheduler, msg) from err
            self._where = scheduler
        else:
            n = local_workers or cpu_count()
            dask: Any = importlib.import_module("dask")
            # The workers' statistical profiler samples every thread's stack every 10 ms: 20 %
            # of a worker's time on these short numpy calls. The nanny hands this config to the
            # workers it starts, so only the cluster made here is affected.
            with dask.config.set({"distributed.worker.profile.enabled": False}):
                self._cluster = distributed.LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                )
            self._client = distributed.Client(self._cluster)
            self._client.wait_for_workers(n, timeout=timeout)
            self._where = f"LocalCluster {self._cluster.scheduler_address}"

    @property
    def client(self) -> Any:
        """The ``distributed.Client``."""
        return self._client

    @property
    def name(self) -> str:
        if self._closed:
            return f"dask (closed, {self._where})"
        return f"dask ({self.workers} worker{'s' if self.workers != 1 else ''}, {self._where})"

    @property
    def workers(self) -> int:
        if self._closed:
            return 1
        return max(1, int(sum(self._client.nthreads().values())))

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        distributed = _distributed()
        prefix = f"fosusp-{uuid.uuid4().hex[:12]}"
        keys = [f"{prefix}-{i}" for i in range(len(items))]
        futures = self._client.map(fn, list(items), key=keys)
        index = {k: i for i, k in enumerate(keys)}
        try:
            for fut in distributed.as_completed(futures):
                yield index[fut.key], fut.result()
        finally:
            self._client.cancel(futures)

    def close(self) -> None:
        self._closed = True
        if self._own_client and self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def make_executor(
    kind: str = "process",
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    dask_local: int | None = None,
) -> InProcessExecutor | ProcessPool | DaskExecutor:
    """Build an executor by name (:data:`EXECUTORS`).

    Parameters
    ----------
    kind : {"inprocess", "process", "dask"}
        Backend.
    workers : int or None
        Process pool size (``process``).
    scheduler : str or None
        Dask scheduler address (``dask``).
    dask_local : int or None
        Workers of a Dask LocalCluster to start (``dask`` without ``scheduler``).

    Raises
    ------
    ParameterError
        For an unknown kind or inconsistent options.

    Examples
    --------
    >>> with make_executor("process", workers=2) as ex:
    ...     ex.workers
    2
    """
    if kind == "inprocess":
        return InProcessExecutor()
    if kind == "process":
        return ProcessPool(workers)
    if kind == "dask":
        if scheduler is not None and dask_local is not None:
            raise ParameterError("dask_local", dask_local, "not given together with a scheduler address")
        return DaskExecutor(scheduler, local_workers=dask_local)
    raise ParameterError("executor", kind, "one of " + ", ".join(EXECUTORS))
