"""Export time of a Nav2 lattice, from scratch, as whole processes.

    .venv/bin/python bench/bench_nav2.py [--runs N] [--library L] [--headings H] [--drift]

Runs ``mplib export nav2 L --speed 11 --grid-resolution 0.05 --headings H --out TMP`` (default:
the shipped μ 0.9 library, 16 headings) ``--runs`` times (default 3) in new processes, each
solving every primitive again (the export caches nothing), alternating with the same export at
8 headings (the peer, half the start headings to solve). Prints each run with the 1-minute
load average, the medians and their ratio, and what the last file holds: primitives, OCP
solves, the largest end-pose errors off the lattice.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MPLIB = Path(sys.executable).with_name("mplib")


def export(library: Path, headings: int, drift: bool, out: Path) -> float:
    cmd = [str(MPLIB), "export", "nav2", str(library), "--speed", "11", "--grid-resolution",
           "0.05", "--headings", str(headings), "--out", str(out), "--force"]
    cmd += ["--drift"] if drift else []
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT,
                   env=dict(os.environ, PYTHONPATH=str(ROOT)))
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--library", type=Path, default=ROOT / "libraries" / "paper_car_mu090.h5")
    ap.add_argument("--headings", type=int, default=16)
    ap.add_argument("--drift", action="store_true")
    args = ap.parse_args()
    times: dict[int, list[float]] = {args.headings: [], 8: []}
    with tempfile.TemporaryDirectory() as tmp:
        for run in range(args.runs):
            for n in times:
                load = os.getloadavg()[0]
                t = export(args.library, n, args.drift, Path(tmp) / f"lattice_{n}.json")
                times[n].append(t)
                print(f"run {run + 1}: {n} headings {t:6.1f} s  (load before {load:.2f}, "
                      f"after {os.getloadavg()[0]:.2f})")
        doc = json.loads((Path(tmp) / f"lattice_{args.headings}.json").read_text())
    med = {n: statistics.median(v) for n, v in times.items()}
    meta = doc["lattice_metadata"]
    print(f"{args.library.name}, 11 m/s, 0.05 m grid{', --drift' if args.drift else ''}: "
          f"median {med[args.headings]:.1f} s at {args.headings} headings, {med[8]:.1f} s at 8 "
          f"(ratio {med[args.headings] / med[8]:.2f}) over {args.runs} runs")
    kinds = len({p["mplib"]["name"] for p in doc["primitives"]})
    print(f"{meta['number_of_trajectories']} primitives ({kinds} kinds, "
          f"{kinds * args.headings // 4 - args.headings // 4} OCP solves); largest end error "
          f"{meta['mplib']['max_end_position_error_m']:.1e} m, "
          f"{meta['mplib']['max_end_heading_error_rad']:.1e} rad")


if __name__ == "__main__":
    main()
