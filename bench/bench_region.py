"""The ring depths of a Region (issue 18 §9): the bounding-box prefilter against all pairs.

A random-lanelet CommonRoad file gives the drivable area as the union's rings; a region of
N random quadrilaterals (lanelet-sized, 3.5 m × 10-40 m, scattered over a square whose side
grows with √N, so the density stays that of a road network) stands in for it. For each N it
prints the median over ``--runs`` of ``Region._depths`` and of the all-pairs count it
replaced (run in the same process on the same rings, checked equal), and their ratio. The
all-pairs count is skipped above ``--pairs-max`` rings (1,476 rings took it minutes).

With ``--import N`` (needs mplib-agile[commonroad]) it also writes a CommonRoad file: the
tutorial ZAM_Tutorial-1_2_T-1 with N such lanelets added (the issue's fuzz case), and times
``mplib commonroad import`` of it as a whole process, ``--runs`` times (median, and the
peak memory of the last run from ``/usr/bin/time`` where it exists).

    .venv/bin/python bench/bench_region.py [--runs 5] [--sizes 100 200 400 1476 5000]
                                           [--import 1476]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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


ROOT = Path(__file__).resolve().parents[1]


def random_lanelet_file(n: int, path: Path, seed: int = 18) -> None:
    """The tutorial with ``n`` random lanelets (3.5 m wide, 10-40 m long) added beside it."""
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    from commonroad.scenario.lanelet import Lanelet

    tutorial = ROOT / "tests" / "data" / "commonroad" / "ZAM_Tutorial-1_2_T-1.xml"
    scen, problems = CommonRoadFileReader(str(tutorial)).open()
    rng = np.random.default_rng(seed)
    side = 60.0 * np.sqrt(n)
    for i in range(n):
        x, y, h, length = rng.uniform([200, 200, -np.pi, 10], [200 + side, 200 + side, np.pi, 40])
        d = np.array([np.cos(h), np.sin(h)])
        normal = np.array([-d[1], d[0]])
        c = np.array([x, y]) + np.outer(np.linspace(0, length, 5), d)
        scen.lanelet_network.add_lanelet(Lanelet(c + 1.75 * normal, c, c - 1.75 * normal,
                                                 100000 + i))
    CommonRoadFileWriter(scen, problems, author="bench", affiliation="mplib", source="bench",
                         tags=set()).write_to_file(str(path), OverwriteExistingFile.ALWAYS)


def time_import(n: int, runs: int) -> None:
    import warnings

    mplib = str(Path(sys.executable).with_name("mplib"))
    gnu_time = shutil.which("time")  # GNU time, for the peak memory
    with tempfile.TemporaryDirectory() as tmp:
        xml = Path(tmp) / f"random_{n}.xml"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no lanelet type": the default one is meant
            random_lanelet_file(n, xml)
        times, peak = [], None
        for _ in range(runs):
            command = [mplib, "commonroad", "import", str(xml), "--out",
                       str(Path(tmp) / "out.yaml"), "--force"]
            if gnu_time:
                command = [gnu_time, "-v", *command]
            t0 = time.perf_counter()
            res = subprocess.run(command, capture_output=True, text=True, check=False)
            times.append(time.perf_counter() - t0)
            assert res.returncode == 0, res.stderr[-500:]
            for line in res.stderr.splitlines():
                if "Maximum resident set size" in line:
                    peak = int(line.split(":")[1]) / 1024
        print(f"\nmplib commonroad import of the tutorial + {n} random lanelets "
              f"({xml.stat().st_size / 2**20:.1f} MiB): median {statistics.median(times):.1f} s "
              f"over {runs} runs" + (f", peak memory {peak:.0f} MiB" if peak else ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 200, 400, 1476, 5000])
    ap.add_argument("--pairs-max", type=int, default=400)
    ap.add_argument("--import", dest="lanelets", type=int, default=None)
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
    if args.lanelets:
        time_import(args.lanelets, args.runs)


if __name__ == "__main__":
    main()
