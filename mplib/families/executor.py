"""Where tasks run: the local process pool (the default), behind a small interface that the
Dask adapter (:mod:`mplib.families.dask_cluster`) implements too.

An executor takes calls one at a time (``submit(fn, args)`` returns a ticket) and hands back
``(ticket, result, error)`` as they finish, in any order; ``error`` is the exception text of
a call that raised (the others still run). The build decides what runs next as results come
in (:mod:`mplib.families.family` keeps at most ``workers`` calls in flight), so a task can
start the moment what it needs has landed.
"""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing
import os
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, Protocol


class Executor(Protocol):
    """What :func:`mplib.families.family.build_family` needs of a place to run tasks."""

    workers: int

    def submit(self, fn: Callable, args: tuple) -> int:
        """Start ``fn(*args)``; returns its ticket."""

    def next_done(self) -> tuple[int, Any, str | None]:
        """Wait for one submitted call to finish: ``(ticket, result, error)``."""

    def close(self) -> None: ...


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


WORKER_ENVIRONMENT = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
"""Set for the local workers unless already set: each worker is one process for one core,
and BLAS or OpenMP threads of its own (numpy's and IPOPT's OpenBLAS start one per core)
would only compete with the other workers for the cores, and spin while they wait (as a
Dask nanny does for its workers)."""


class LocalExecutor:
    """A process pool of ``workers`` processes (started by spawning: no forked solver or
    thread state), each single-threaded (:data:`WORKER_ENVIRONMENT`).

    The workers start together as the pool is made, each running ``warm_up`` (import what
    the tasks need) while this process still prepares the first tasks, instead of one at a
    time as calls first queue up.
    """

    def __init__(self, workers: int | None, warm_up: Callable[[], object]) -> None:
        self.workers = workers or default_workers()
        self._pool = ProcessPoolExecutor(self.workers,
                                         mp_context=multiprocessing.get_context("spawn"))
        self._tickets = itertools.count()
        self._running: dict = {}
        with _environment(WORKER_ENVIRONMENT):
            # each submit finds no idle worker and spawns one now, with this environment;
            # the results are not needed
            for _ in range(self.workers):
                self._pool.submit(warm_up)

    def submit(self, fn: Callable, args: tuple) -> int:
        ticket = next(self._tickets)
        self._running[self._pool.submit(fn, *args)] = ticket
        return ticket

    def next_done(self) -> tuple[int, Any, str | None]:
        done, _ = wait(self._running, return_when=FIRST_COMPLETED)
        future = next(iter(done))
        return outcome_of(self._running.pop(future), future)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


@contextlib.contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    """``os.environ`` with ``values`` where unset, restored after."""
    added = {k: v for k, v in values.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


def outcome_of(ticket: int, future) -> tuple[int, object, str | None]:
    try:
        return ticket, future.result(), None
    except Exception as exc:  # a failed task is reported, the others still land
        return ticket, None, f"{type(exc).__name__}: {exc}"


class SerialExecutor:
    """Runs the calls one after another in this process (for debugging and tests)."""

    workers = 1

    def __init__(self) -> None:
        self._tickets = itertools.count()
        self._queue: deque = deque()

    def submit(self, fn: Callable, args: tuple) -> int:
        ticket = next(self._tickets)
        self._queue.append((ticket, fn, args))
        return ticket

    def next_done(self) -> tuple[int, Any, str | None]:
        ticket, fn, args = self._queue.popleft()
        try:
            return ticket, fn(*args), None
        except Exception as exc:
            return ticket, None, f"{type(exc).__name__}: {exc}"

    def close(self) -> None:
        pass
