"""Where tasks run: the local process pool (the default), behind a small interface that the
Dask adapter (:mod:`mplib.build.dask_cluster`) implements too.

An executor submits ``fn(*args)`` and yields ``(index, result, error)`` as calls finish, in
any order; ``error`` is the exception text of a call that raised (the others still run).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Protocol


class Executor(Protocol):
    """What :func:`mplib.build.family.build_family` needs of a place to run tasks."""

    workers: int

    def run(self, calls: list[tuple[Callable, tuple]]
            ) -> Iterator[tuple[int, object, str | None]]: ...

    def close(self) -> None: ...


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class LocalExecutor:
    """A process pool of ``workers`` processes (started by spawning: no forked solver or
    thread state)."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or default_workers()
        self._pool = ProcessPoolExecutor(self.workers,
                                         mp_context=multiprocessing.get_context("spawn"))

    def run(self, calls):
        futures = {self._pool.submit(fn, *args): i for i, (fn, args) in enumerate(calls)}
        try:
            for future in as_completed(futures):
                yield outcome_of(futures[future], future)
        except BaseException:
            for future in futures:
                future.cancel()
            raise

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


def outcome_of(index: int, future) -> tuple[int, object, str | None]:
    try:
        return index, future.result(), None
    except Exception as exc:  # a failed task is reported, the others still land
        return index, None, f"{type(exc).__name__}: {exc}"


class SerialExecutor:
    """Runs the calls one after another in this process (for debugging and tests)."""

    workers = 1

    def run(self, calls):
        for i, (fn, args) in enumerate(calls):
            try:
                yield i, fn(*args), None
            except Exception as exc:
                yield i, None, f"{type(exc).__name__}: {exc}"

    def close(self) -> None:
        pass
