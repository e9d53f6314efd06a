"""The ring depths of a Region (issue 18 §9): the bounding-box prefilter against all pairs.

A random-lanelet CommonRoad file gives the drivable area as the union's rings; a region of
N random quadrilaterals (lanelet-sized, 3.5 m × 10-40 m, scattered over a square whose side
grows with √N, so the density stays that of a road network) stands in for it. For each N it
prints the median over ``--runs`` of ``Region._depths`` and of the all-pairs count it
replaced (run in the same process on the same rings, checked equal), and their ratio. The
all-pairs count is skipped above ``--pairs-max`` rings (1,476 rings took it minutes).

    .venv/bin/python bench/bench_region.py [--runs 5] [--sizes 100 200 400 1476 5000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from mplib.planning.geometry import Region


def lanelets(n: int, seed: int = 18) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    side = 60.0 * np.sqrt(n)
    rings = []
    for x, y, heading, length in rng.uniform([0, 0, -np.pi, 10], [side, side, np.pi, 40],
                                             (n, 4)):
        c, s = np.cos(heading), np.sin(heading)
        box = np.array([[0, -1.75], [length, -1.75], [length, 1.75], [0, 1.75]])
        rings.append(np.array([x, y]) + box @ np.array([[c, s], [-s, c]]))
    return rings


def all_pairs(region: Region) -> np.ndarray:
    return np.array([sum(bool(o.contains(r.vertices[0])) for o in region.rings if o is not r)
                     for r in region.rings])


def median_time(fn, runs: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 200, 400, 1476, 5000])
    ap.add_argument("--pairs-max", type=int, default=400)
    args = ap.parse_args()
    print("| rings | prefilter median [s] | all pairs median [s] | ratio |")
    print("|---:|---:|---:|---:|")
    for n in args.sizes:
        region = Region(lanelets(n))
        fast, depths = median_time(region._depths, args.runs)
        if n <= args.pairs_max:
            slow, expected = median_time(lambda r=region: all_pairs(r), args.runs)
            assert np.array_equal(depths, expected), "the prefilter changed a depth"
            print(f"| {n} | {fast:.4f} | {slow:.3f} | {slow / fast:.0f}x |")
        else:
            print(f"| {n} | {fast:.4f} | (skipped) | |")


if __name__ == "__main__":
    main()
