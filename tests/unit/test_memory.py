"""The peak-memory meter of the DP's solve (issue 20, session 6: tracemalloc slowed it)."""

from __future__ import annotations

import numpy as np
import pytest

from mplib import memory

MIB = 2**20


@pytest.mark.parametrize("resident", [True, False], ids=["resident", "tracemalloc"])
def test_the_peak_counts_what_the_block_holds(resident, monkeypatch, tmp_path):
    """40 MiB held at the end of the block are counted (the last sample is taken at its
    end, so the figure does not depend on the sampling's timing); with no
    /proc/self/statm the meter falls back to tracemalloc."""
    if not resident:
        monkeypatch.setattr(memory, "STATM", tmp_path / "no-statm")
    elif memory.resident_bytes() is None:
        pytest.skip("no /proc/self/statm here")
    with memory.PeakMemory() as peak:
        held = np.ones(40 * MIB // 8)
    assert held.sum() == 40 * MIB // 8
    assert 38 * MIB <= peak.bytes <= 80 * MIB
    with memory.PeakMemory() as idle:
        pass
    assert 0 <= idle.bytes < 8 * MIB


def test_the_sampling_thread_ends_with_the_block():
    """No sampler is left running after the block (nor after an exception in it)."""
    import threading

    with pytest.raises(ValueError), memory.PeakMemory():
        raise ValueError("inside")
    assert not any(t.name == "mplib-peak-memory" for t in threading.enumerate())


def test_memory_an_earlier_block_freed_counts_when_reused():
    """A folder of scenarios solves in one process: after a large solve the C heap kept its
    freed pages, the next solve reused them, and its peak read 0 MiB. The meter returns the
    heap's free memory first (glibc's malloc_trim), so 40 MiB of 1 MiB arrays count, after
    60 MiB of them were freed."""
    import ctypes

    if memory.resident_bytes() is None or not hasattr(ctypes.CDLL(None), "malloc_trim"):
        pytest.skip("needs /proc/self/statm and glibc")
    big = np.ones(20 * MIB // 8)  # raises glibc's mmap threshold: 1 MiB arrays on the heap
    del big
    freed = [np.ones(MIB // 8) for _ in range(60)]
    del freed
    with memory.PeakMemory() as peak:
        held = [np.ones(MIB // 8) for _ in range(40)]
    assert len(held) == 40 and 38 * MIB <= peak.bytes <= 80 * MIB
