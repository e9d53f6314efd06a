"""Where tasks run: the local process pool (the default), behind a small interface that the
Dask adapter (:mod:`mplib.families.dask_cluster`) implements too.

An executor takes calls one at a time (``submit(fn, args)`` returns a ticket) and hands back
``(ticket, result, error)`` as they finish, in any order; ``error`` is the exception text of
a call that raised (the others still run). The build decides what runs next as results come
in (:mod:`mplib.families.family` keeps at most ``workers`` calls in flight), so a task can
start the moment what it needs has landed.

``close(cancel=True)`` ends the calls in flight instead of waiting for them (after an
interrupt): the local workers are stopped at once, whatever native solver they are in.
"""

from __future__ import annotations

import contextlib
import ctypes
import itertools
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from multiprocessing import resource_tracker
from typing import Any, Protocol

from mplib import interrupts


class Executor(Protocol):
    """What :func:`mplib.families.family.build_family` needs of a place to run tasks."""

    workers: int

    def submit(self, fn: Callable, args: tuple) -> int:
        """Start ``fn(*args)``; returns its ticket."""

    def next_done(self) -> tuple[int, Any, str | None]:
        """Wait for one submitted call to finish: ``(ticket, result, error)``."""

    def close(self, cancel: bool = False) -> None:
        """Release the workers; ``cancel``: end the calls in flight now, not waiting."""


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


PARENT_POLL_S = 1.0
"""How often a local worker's watchdog checks that the build still runs [s] (the fallback
where the kernel cannot signal a worker whose parent died)."""

STOP_GRACE_S = 0.5
"""How long a stopped worker gets to exit after SIGTERM before SIGKILL [s]."""

_PR_SET_PDEATHSIG = 1
"""prctl(2) option: the signal this process gets when its parent dies (<linux/prctl.h>)."""


class LocalExecutor:
    """A process pool of ``workers`` processes (started by spawning: no forked solver or
    thread state), each single-threaded (:data:`WORKER_ENVIRONMENT`).

    The workers start together as the pool is made, each running ``warm_up`` (import what
    the tasks need) while this process still prepares the first tasks, instead of one at a
    time as calls first queue up. They ignore Ctrl-C (a terminal sends it to the whole
    process group: this process decides, and stops them) and they end when this process is
    gone, also after a SIGKILL (:func:`_worker_start`).
    """

    def __init__(self, workers: int | None, warm_up: Callable[[], object]) -> None:
        self.workers = workers or default_workers()
        self._tickets = itertools.count()
        self._running: dict = {}
        self._pool = None
        try:
            # a worker starts with SIGINT blocked (inherited through the spawn) until its
            # initializer ignores it: a Ctrl-C while it imports is no traceback; one that
            # reaches this process meanwhile is raised once the pool is made. The resource
            # tracker is started first: starting it unblocks SIGINT in this thread.
            resource_tracker.ensure_running()
            with interrupts.deferred(), _blocked(signal.SIGINT), _environment(
                    WORKER_ENVIRONMENT):
                self._pool = ProcessPoolExecutor(
                    self.workers, mp_context=multiprocessing.get_context("spawn"),
                    initializer=_worker_start, initargs=(os.getpid(),))
                # each submit finds no idle worker and spawns one now, with this
                # environment; the results are not needed
                for _ in range(self.workers):
                    self._pool.submit(warm_up)
        except BaseException:
            self.close(cancel=True)
            raise

    def submit(self, fn: Callable, args: tuple) -> int:
        if self._pool is None:
            raise RuntimeError("submit on a closed executor")
        ticket = next(self._tickets)
        self._running[self._pool.submit(fn, *args)] = ticket
        return ticket

    def next_done(self) -> tuple[int, Any, str | None]:
        done, _ = wait(self._running, return_when=FIRST_COMPLETED)
        future = next(iter(done))
        return outcome_of(self._running.pop(future), future)

    def close(self, cancel: bool = False) -> None:
        if self._pool is None:
            return
        if cancel:
            self._stop_workers()
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None

    def _stop_workers(self) -> None:
        """SIGTERM to every worker (a Python worker dies at once, also inside IPOPT), SIGKILL
        to one still there after :data:`STOP_GRACE_S`; each is reaped."""
        # the pool's own process table: ProcessPoolExecutor has no public way to end
        # running calls
        processes = list(getattr(self._pool, "_processes", {}).values())
        for p in processes:
            with contextlib.suppress(OSError, ValueError):
                p.terminate()
        deadline = time.monotonic() + STOP_GRACE_S
        for p in processes:
            with contextlib.suppress(OSError, ValueError, AssertionError):
                p.join(max(0.0, deadline - time.monotonic()))
                if p.is_alive():
                    p.kill()
                    p.join()


def _worker_start(parent: int) -> None:
    """A local worker's first act: ignore Ctrl-C (its parent stops it), and end when the
    parent is gone: on Linux the kernel sends SIGKILL as the parent dies
    (``PR_SET_PDEATHSIG``); everywhere a watchdog thread checks the parent's pid."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # a pending one is dropped
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != parent:  # it died before the line above
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="mplib-parent-watchdog").start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


@contextlib.contextmanager
def _blocked(signum: int) -> Iterator[None]:
    """``signum`` blocked in this thread (and so in the processes it spawns) meanwhile."""
    signal.pthread_sigmask(signal.SIG_BLOCK, {signum})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signum})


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

    def close(self, cancel: bool = False) -> None:
        pass
