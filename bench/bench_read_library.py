"""How long ``read_library`` takes on the shipped library, beside a bare h5py read of it.

Run: .venv/bin/python bench/bench_read_library.py [--runs N] [--library FILE]
(``--library``: another library, e.g. the general CommonRoad family's member
``out/commonroad_dry/bmw_320i_mu090.h5``, 70 trims and 138 maneuvers; its value functions
are left out of both reads, as solve-dp reads it).
Target (issue 18, was a test's budget): ≤ 0.2 s a read on a loaded 2-core machine.
The peer reads every dataset and attribute with h5py alone (no validation), in the same run,
so the ratio says what the checks cost whatever the load.
"""

from __future__ import annotations

import argparse
import statistics
import time
from functools import partial
from pathlib import Path

import h5py

from mplib.library import read_library

LIBRARY = Path(__file__).resolve().parents[1] / "libraries" / "paper_car_mu055.h5"


def bare_read(path: Path) -> int:
    """Every dataset and attribute of the file but its value functions, read with h5py and
    nothing else."""
    items = []

    def take(name, obj):
        if name.startswith("value_functions"):
            return
        items.extend(obj.attrs.values())
        if isinstance(obj, h5py.Dataset):
            items.append(obj[()])

    with h5py.File(path, "r") as f:
        items.extend(f.attrs.values())
        f.visititems(take)
    return len(items)


def timed(fn, path: Path, runs: int) -> list[float]:
    fn(path)  # warm: imports and the OS file cache
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn(path)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=21)
    ap.add_argument("--library", type=Path, default=LIBRARY)
    args = ap.parse_args()
    runs, path = args.runs, args.library
    ours = timed(partial(read_library, value_functions=()), path, runs)
    peer = timed(bare_read, path, runs)
    m_ours, m_peer = statistics.median(ours), statistics.median(peer)
    print(f"read_library({path.name}), {runs} runs: median {1e3 * m_ours:.1f} ms, "
          f"min {1e3 * min(ours):.1f} ms   [target ≤ 200 ms]")
    print(f"bare h5py read of every dataset and attribute: median {1e3 * m_peer:.1f} ms; "
          f"ratio {m_ours / m_peer:.2f}x")


if __name__ == "__main__":
    main()
