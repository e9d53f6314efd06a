"""How long ``read_library`` takes on the shipped library, beside a bare h5py read of it.

Run: .venv/bin/python bench/bench_read_library.py [--runs N]
Target (issue 18, was a test's budget): ≤ 0.2 s a read on a loaded 2-core machine.
The peer reads every dataset and attribute with h5py alone (no validation), in the same run,
so the ratio says what the checks cost whatever the load.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import h5py

from mplib.library import read_library

LIBRARY = Path(__file__).resolve().parents[1] / "libraries" / "paper_car_mu055.h5"


def bare_read(path: Path) -> int:
    """Every dataset and attribute of the file, read with h5py and nothing else."""
    items = []

    def take(name, obj):
        items.extend(obj.attrs.values())
        if isinstance(obj, h5py.Dataset):
            items.append(obj[()])

    with h5py.File(path, "r") as f:
        items.extend(f.attrs.values())
        f.visititems(take)
    return len(items)


def timed(fn, runs: int) -> list[float]:
    fn(LIBRARY)  # warm: imports and the OS file cache
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn(LIBRARY)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=21)
    runs = ap.parse_args().runs
    ours, peer = timed(read_library, runs), timed(bare_read, runs)
    m_ours, m_peer = statistics.median(ours), statistics.median(peer)
    print(f"read_library({LIBRARY.name}), {runs} runs: median {1e3 * m_ours:.1f} ms, "
          f"min {1e3 * min(ours):.1f} ms   [target ≤ 200 ms]")
    print(f"bare h5py read of every dataset and attribute: median {1e3 * m_peer:.1f} ms; "
          f"ratio {m_ours / m_peer:.2f}x")


if __name__ == "__main__":
    main()
