"""The peak memory a block of work takes, measured without slowing it down (standard library
only).

:class:`PeakMemory` samples the process's resident memory (``/proc/self/statm``, Linux) from
a background thread and reports the largest rise over the value at the start, after handing
the C heap's free pages back to the system (glibc's ``malloc_trim``), so that memory an
earlier solve freed and this one reuses is counted. Where that file does not exist it falls
back to :mod:`tracemalloc`, which counts every allocation exactly but costs the work itself:
the DP's solve ran 1.5–3× slower under it (issue 20), most where it does many small numpy
steps.
"""

from __future__ import annotations

import os
import threading
import tracemalloc
from pathlib import Path
from types import TracebackType

STATM = Path("/proc/self/statm")
SAMPLE_INTERVAL_S = 0.005
"""How often [s] the resident memory is sampled: the large arrays of a solve live for tens
of milliseconds at least, so a peak is missed by at most what is allocated and freed within
one interval."""


def _release_free_heap() -> None:
    """Return the C heap's free memory to the system (glibc's ``malloc_trim``; nothing
    elsewhere), so that memory an earlier block freed and this one reuses counts as a rise:
    after a large solve the heap keeps its freed pages, and the next solve in the same
    process (a folder of scenarios) measured a rise of 0."""
    try:
        import ctypes

        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError, TypeError):  # no C library by that name or call
        pass


def resident_bytes() -> int | None:
    """The process's resident memory [bytes] now, or None where ``/proc`` has no statm."""
    try:
        pages = int(STATM.read_text().split()[1])
    except (OSError, IndexError, ValueError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE")


class PeakMemory:
    """``with PeakMemory() as peak: ...`` then ``peak.bytes``: the largest rise [bytes] of
    resident memory over its value at the start, sampled every
    :data:`SAMPLE_INTERVAL_S` and once more at the end (0 if it only fell); with
    :mod:`tracemalloc` where resident memory cannot be read (the peak of traced
    allocations above the start)."""

    def __init__(self) -> None:
        self.bytes = 0
        self._base: int | None = None
        self._peak = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._traced = False

    def __enter__(self) -> PeakMemory:
        _release_free_heap()
        self._base = resident_bytes()
        if self._base is None:
            self._traced = not tracemalloc.is_tracing()
            if self._traced:
                tracemalloc.start()
            tracemalloc.reset_peak()
            self._base = tracemalloc.get_traced_memory()[0]
            return self
        self._peak = self._base
        self._thread = threading.Thread(target=self._sample, name="mplib-peak-memory",
                                        daemon=True)
        self._thread.start()
        return self

    def _sample(self) -> None:
        while not self._stop.wait(SAMPLE_INTERVAL_S):
            now = resident_bytes()
            if now is not None and now > self._peak:
                self._peak = now

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        assert self._base is not None  # set by __enter__
        if self._thread is None:
            self.bytes = max(0, tracemalloc.get_traced_memory()[1] - self._base)
            if self._traced:
                tracemalloc.stop()
            return
        self._stop.set()
        self._thread.join()
        now = resident_bytes()
        self.bytes = max(0, max(self._peak, now or 0) - self._base)
