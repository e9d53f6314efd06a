"""What an entry stage costs (mplib.planning.entry), beside its peer in the same run.

Run: .venv/bin/python bench/bench_entry.py [--runs N]
For start speeds across the shipped dry library's straight range (7-11 m/s, 41 speeds), the
time to cut every entry stage from the stored straight speed changes (numpy), beside the time
to prepare the same stored maneuvers as planner actions (maneuver_action, which every
Planner already does for every maneuver). Each is timed over all speeds, ``--runs`` times;
the medians and their ratio are printed. The alternative design, an online OCP from the
exact state warm-started from the stored maneuver, is put beside it by the stored
maneuvers' own recorded IPOPT solve times (``solve_time_s``: offline, from a trim; an
online solve starts from a worse guess, so this is a lower bound on it).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from mplib.library import read_library
from mplib.planning.actions import maneuver_action
from mplib.planning.entry import entry_actions

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    lib = read_library(ROOT / "libraries" / "paper_car_mu090.h5")
    names = list(lib.maneuvers)
    speeds = np.linspace(7.0, 11.0, 43)[1:-1]
    used = sorted({a.name for v in speeds for a in entry_actions(lib, float(v), names)})
    cut, peer = [], []
    for _ in range(args.runs):
        t0 = time.perf_counter()
        for v in speeds:
            entry_actions(lib, float(v), names)
        cut.append((time.perf_counter() - t0) / len(speeds))
        t0 = time.perf_counter()
        for _v in speeds:
            for name in used:
                maneuver_action(lib, name)
        peer.append((time.perf_counter() - t0) / len(speeds))
    c, p = statistics.median(cut), statistics.median(peer)
    ocp = [float(lib.maneuvers[n].extra.get("solve_time_s", float("nan"))) for n in used]
    print(f"start speeds: {len(speeds)} in 7-11 m/s; maneuvers cut: {', '.join(used)}")
    print(f"entry stages per start (all cuts): median {1e3 * c:.3f} ms over {args.runs} runs")
    print(f"peer, maneuver_action of the same maneuvers: median {1e3 * p:.3f} ms "
          f"(entry / peer = {c / p:.2f})")
    print(f"recorded offline OCP solve of those maneuvers (solve_time_s): "
          f"{', '.join(f'{1e3 * t:.0f} ms' for t in ocp)}")


if __name__ == "__main__":
    main()
