"""Figures for the search in (X, Y, ψ, q, t): expansions, time and the bound reached.

Run: .venv/bin/python bench/bench_timed.py [--runs N] [--us101]
On the synthetic overtaking scenarios of tests/data/timed (a car ahead at 5 m/s; without and
with the goal time window [9, 12] s) and, with ``--us101``, on the CommonRoad scenario
USA_US101-3_3_T-1 (12 moving cars; imported with paper_car_mu090, solve-dp about 100 s). The
value functions are solved once into a temporary copy of the shipped library; each query is
then run ``--runs`` times and the median printed.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")


def _solve(scenario: Path, library: Path) -> None:
    subprocess.run([MPLIB, "solve-dp", str(scenario), "--library", str(library)], check=True,
                   capture_output=True)


def _measure(scenario: Path, library: Path, runs: int) -> dict:
    from mplib.planning.planner import Planner
    from mplib.scenario.load import load_scenario

    loaded = load_scenario(scenario)
    scen = loaded.scenario
    planner = Planner.load(library, scen.name, scenario_hash=loaded.planning_hash)
    moving = scen.world.moving
    plans = [planner.plan(scen.start.pose, scen.start.trim, moving=moving)
             for _ in range(runs)]
    last = plans[-1]
    return {"feasible": last.feasible, "arrival_s": last.arrival_time,
            "expansions": statistics.median(p.search["expansions"] for p in plans),
            "time_ms": 1e3 * statistics.median(p.search["time_s"] for p in plans),
            "weight": last.search["weight"], "passes": last.search["passes"],
            "moving": len(moving), "reason": last.reason}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--us101", action="store_true", help="also USA_US101-3_3_T-1")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cases = []
        lib = tmp / "mu055.h5"
        shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", lib)
        for name in ("overtake", "overtake_window"):
            scenario = ROOT / "tests" / "data" / "timed" / f"{name}.yaml"
            _solve(scenario, lib)
            cases.append((name, scenario, lib))
        if args.us101:
            scenario, lib90 = tmp / "us101.yaml", tmp / "mu090.h5"
            subprocess.run([MPLIB, "commonroad", "import", str(ROOT / "tests" / "data" /
                                                                "commonroad" /
                                                                "USA_US101-3_3_T-1.xml"),
                            "--out", str(scenario), "--library", "paper_car_mu090"],
                           check=True, capture_output=True)
            shutil.copy(ROOT / "libraries" / "paper_car_mu090.h5", lib90)
            _solve(scenario, lib90)
            cases.append(("USA_US101-3_3_T-1", scenario, lib90))
        print(f"{'scenario':<20} {'moving':>6} {'feasible':>8} {'arrival [s]':>11} "
              f"{'expansions':>10} {'time [ms]':>9} {'bound w':>7} {'passes':>6}")
        for name, scenario, library in cases:
            r = _measure(scenario, library, args.runs)
            arrival = "-" if r["arrival_s"] is None else f"{r['arrival_s']:.2f}"
            print(f"{name:<20} {r['moving']:>6} {r['feasible']!s:>8} {arrival:>11} "
                  f"{r['expansions']:>10g} {r['time_ms']:>9.1f} {r['weight']!s:>7} "
                  f"{r['passes']:>6}" + (f"  ({r['reason']})" if r["reason"] else ""))


if __name__ == "__main__":
    main()
