"""Figures for the search in (X, Y, ψ, q, t): expansions, time and the bound reached.

Run: .venv/bin/python bench/bench_timed.py [--runs N] [--us101] [--closed-loop]
On the synthetic overtaking scenarios of tests/data/timed (a car ahead at 5 m/s; without and
with the goal time window [9, 12] s) and, with ``--us101``, on the CommonRoad scenario
USA_US101-3_3_T-1 (12 moving cars; imported with paper_car_mu090, solve-dp about 100 s). The
value functions are solved once into a temporary copy of the shipped library; each query is
then run ``--runs`` times and the median printed, with the successors cached within the query
(today's search) and priced afresh at every expansion (``reuse=False``, the peer in the same
run), and whether both gave the same stages; and with the moving-obstacle check's prefilter
(today's) against the exact check of every checked time against every obstacle
(``MovingObstacles(prefilter=False)``, the peer in the same run): query time, time per priced
node, same stages. ``--closed-loop`` also runs each scenario's closed loop (``simulate``)
``--loop-runs`` times with the prefilter and as often without (alternating), and prints the
medians over the runs of its replanning queries' median, p95 and max [ms] against their
limit, and how many hit it.
"""

from __future__ import annotations

import argparse
import functools
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from unittest import mock

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")


def _solve(scenario: Path, library: Path) -> None:
    subprocess.run([MPLIB, "solve-dp", str(scenario), "--library", str(library)], check=True,
                   capture_output=True)


def _measure(scenario: Path, library: Path, runs: int) -> dict:
    import numpy as np

    from mplib.planning.moving import MovingObstacles
    from mplib.planning.planner import Planner
    from mplib.planning.timed import timed_search
    from mplib.scenario.load import load_scenario

    loaded = load_scenario(scenario)
    scen = loaded.scenario
    planner = Planner.load(library, scen.name, scenario_hash=loaded.planning_hash)
    moving = scen.world.moving
    plans = [planner.plan(scen.start.pose, scen.start.trim, moving=moving)
             for _ in range(runs)]
    last = plans[-1]
    pose = np.asarray(scen.start.pose, float)
    found = {reuse: [timed_search(planner, pose, scen.start.trim, 0.0, moving, 400, None,
                                  reuse=reuse) for _ in range(runs)] for reuse in (True, False)}
    exact = MovingObstacles(moving.items, prefilter=False)
    checks = {name: [timed_search(planner, pose, scen.start.trim, 0.0, m, 400, None)
                     for _ in range(runs)] for name, m in (("exact", exact), ("fast", moving))}

    def stages(r):
        return None if r.stages is None else [(a.label, e.tobytes()) for a, _, e, _ in r.stages]

    return {"feasible": last.feasible, "arrival_s": last.arrival_time,
            "expansions": statistics.median(p.search["expansions"] for p in plans),
            "time_ms": 1e3 * statistics.median(p.search["time_s"] for p in plans),
            "uncached_ms": 1e3 * statistics.median(r.time_s for r in found[False]),
            "same": stages(found[True][-1]) == stages(found[False][-1]),
            "exact_ms": 1e3 * statistics.median(r.time_s for r in checks["exact"]),
            "fast_ms": 1e3 * statistics.median(r.time_s for r in checks["fast"]),
            "priced": checks["fast"][-1].priced,
            "same_exact": stages(checks["fast"][-1]) == stages(checks["exact"][-1]),
            "weight": last.search["weight"], "passes": last.search["passes"],
            "moving": len(moving), "reason": last.reason}


def _closed_loop(scenario: Path, library: Path, prefilter: bool) -> dict:
    from mplib.planning.moving import MovingObstacles
    from mplib.scenario import world
    from mplib.scenario.load import load_scenario
    from mplib.sim.closed_loop import simulate

    # the scenario's moving obstacles, built with or without the prefilter
    with mock.patch.object(world, "MovingObstacles",
                           functools.partial(MovingObstacles, prefilter=prefilter)):
        return simulate(load_scenario(scenario), library).to_json()["queries"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--us101", action="store_true", help="also USA_US101-3_3_T-1")
    parser.add_argument("--closed-loop", action="store_true",
                        help="also each scenario's closed loop: its replanning queries")
    parser.add_argument("--loop-runs", type=int, default=3,
                        help="closed loops per scenario and check (with --closed-loop)")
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
              f"{'expansions':>10} {'time [ms]':>9} {'uncached':>9} {'ratio':>6} {'same':>5} "
              f"{'bound w':>7} {'passes':>6}")
        results = {}
        for name, scenario, library in cases:
            r = results[name] = _measure(scenario, library, args.runs)
            arrival = "-" if r["arrival_s"] is None else f"{r['arrival_s']:.2f}"
            print(f"{name:<20} {r['moving']:>6} {r['feasible']!s:>8} {arrival:>11} "
                  f"{r['expansions']:>10g} {r['time_ms']:>9.1f} {r['uncached_ms']:>9.1f} "
                  f"{r['uncached_ms'] / r['time_ms']:>6.2f} {r['same']!s:>5} "
                  f"{r['weight']!s:>7} {r['passes']:>6}"
                  + (f"  ({r['reason']})" if r["reason"] else ""))
        print(f"\n{'moving check':<20} {'exact [ms]':>10} {'prefilter':>9} {'ratio':>6} "
              f"{'priced':>6} {'exact/node':>10} {'pref/node':>9} {'same':>5}")
        for name, r in results.items():
            print(f"{name:<20} {r['exact_ms']:>10.1f} {r['fast_ms']:>9.1f} "
                  f"{r['exact_ms'] / r['fast_ms']:>6.2f} {r['priced']:>6} "
                  f"{r['exact_ms'] / r['priced']:>10.1f} {r['fast_ms'] / r['priced']:>9.1f} "
                  f"{r['same_exact']!s:>5}")
        if args.closed_loop:
            print(f"\n{'closed loop':<20} {'check':<9} {'limit [ms]':>10} {'queries':>7} "
                  f"{'median':>7} {'p95':>7} {'max':>7} {'hit':>4}  (medians of "
                  f"{args.loop_runs} runs; statuses of the last)")
            for name, scenario, library in cases:
                loops = {True: [], False: []}
                for _ in range(args.loop_runs):
                    for prefilter in (False, True):
                        loops[prefilter].append(_closed_loop(scenario, library, prefilter))
                for prefilter, runs in loops.items():
                    q = runs[-1]
                    ms = [_median([r[f"replan_ms_{k}"] for r in runs])
                          for k in ("median", "p95", "max")]
                    cells = " ".join("      -" if v is None else f"{v:>7.1f}" for v in ms)
                    print(f"{name:<20} {'prefilter' if prefilter else 'exact':<9} "
                          f"{1e3 * q['time_limit_s']:>10.1f} {q['count']:>7} {cells} "
                          f"{_median([r['hit_limit'] for r in runs]):>4g}  "
                          + ", ".join(f"{k} {v}" for k, v in q["statuses"].items() if v))


def _median(values: list) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


if __name__ == "__main__":
    main()
