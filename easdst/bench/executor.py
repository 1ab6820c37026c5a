"""Where benchmark tasks run: in this process, or on a Dask cluster.

Both executors have the same face: :meth:`share` an object once (Dask: scatter it to the
workers, so a compiled instance is not re-sent with every run), :meth:`submit` a task and
iterate :meth:`as_completed` over the results in the order they finish.

* ``workers=1``: :class:`InProcessExecutor` runs each task when its result is asked for.
* ``scheduler=ADDRESS``: a ``distributed.Client`` connected to an existing cluster.
* otherwise: a ``distributed.LocalCluster(n_workers=N, threads_per_worker=1,
  processes=True)``, N = the number of CPU cores by default. Worker processes get
  ``NUMBA_NUM_THREADS=1`` in their environment; on an existing cluster each task sets it
  before importing a solver (numba reads it at import).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from typing import Any, Protocol


class Executor(Protocol):
    def share(self, obj: Any) -> Any: ...
    def submit(self, fn: Callable[..., Any], *args: Any) -> Any: ...
    def as_completed(self, handles: list[Any]) -> Iterator[Any]: ...
    def __enter__(self) -> Executor: ...
    def __exit__(self, *exc: object) -> None: ...


class InProcessExecutor:
    """Runs tasks one after another in this process (``--workers 1``)."""

    def __enter__(self) -> InProcessExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def share(self, obj: Any) -> Any:
        return obj

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        return (fn, args)

    def as_completed(self, handles: list[Any]) -> Iterator[Any]:
        for fn, args in handles:
            yield fn(*args)


class DaskExecutor:
    """Tasks on a Dask cluster: a new local one, or an existing one by scheduler address."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None) -> None:
        self.workers = workers or default_workers()
        self.scheduler = scheduler
        self.cluster: Any = None
        self.client: Any = None
        self.scratch: str | None = None

    def __enter__(self) -> DaskExecutor:
        import logging

        from distributed import Client, LocalCluster

        os.environ["NUMBA_NUM_THREADS"] = "1"
        if self.scheduler:
            self.client = Client(self.scheduler)
        else:
            import tempfile

            # the workers' scratch (spill files, lock files) in a folder of our own, removed on
            # exit, instead of dask-scratch-space/ left behind in the temp dir
            self.scratch = tempfile.mkdtemp(prefix="easdst-dask-")
            self.cluster = LocalCluster(
                local_directory=self.scratch,
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
                env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
            )
            self.client = Client(self.cluster)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        if self.scratch is not None:
            import shutil

            shutil.rmtree(self.scratch, ignore_errors=True)
            self.scratch = None

    def share(self, obj: Any) -> Any:
        return self.client.scatter(obj, broadcast=False, hash=False)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        return self.client.submit(fn, *args, pure=False)

    def as_completed(self, handles: list[Any]) -> Iterator[Any]:
        from distributed import as_completed

        for future in as_completed(handles):
            result = future.result()  # re-raises a task's exception (a bug) here
            future.release()
            yield result


def default_workers() -> int:
    """One worker per CPU core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def make_executor(workers: int | None = None, scheduler: str | None = None) -> Executor:
    """``--workers 1`` runs in-process; anything else uses Dask (see the module docstring)."""
    if scheduler is None and workers == 1:
        return InProcessExecutor()
    if workers is not None and workers < 1:
        from easdst.errors import EasdstError

        raise EasdstError(f"--workers must be >= 1, got {workers}", field="--workers")
    return DaskExecutor(workers=workers, scheduler=scheduler)
