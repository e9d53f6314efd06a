"""Figures for the maneuvers stage: whole default library build, per-maneuver solves.

Run: .venv/bin/python bench/bench_library.py [--runs N]
Target (issue 3): trims + p1–p9 (the whole default library) built in ≤ 60 s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    n = ap.parse_args().runs
    walls, per = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        lib = f"{tmp}/lib.h5"
        for _ in range(n):
            t0 = time.perf_counter()
            subprocess.run([MPLIB, "trims", str(ROOT / "configs/trims/default.yaml"), "--out", lib],
                           check=True, capture_output=True)
            res = subprocess.run([MPLIB, "maneuvers", str(ROOT / "configs/maneuvers/default.yaml"),
                                  "--library", lib, "--json"], check=True, capture_output=True,
                                 text=True)
            walls.append(time.perf_counter() - t0)
            for m in json.loads(res.stdout)["maneuvers"]:
                per.setdefault(m["name"], []).append((m["solve_s"], m["iterations"],
                                                      m["paper_id"]))
    print(f"default library, trims + {len(per)} maneuvers, whole process ({n} runs): "
          f"median {statistics.median(walls):.2f} s, min {min(walls):.2f} s   [target ≤ 60 s]")
    print(f"{'maneuver':<28} {'paper':>5} {'solve [s] (median)':>19} {'IPOPT iterations':>17}")
    for name, rows in per.items():
        print(f"{name:<28} {rows[0][2] or '-':>5} {statistics.median(r[0] for r in rows):>19.3f} "
              f"{rows[0][1]:>17d}")


if __name__ == "__main__":
    main()
