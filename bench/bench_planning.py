"""Figures for planning: solve-dp, library load, planner query, clothoid candidate scoring.

Run: .venv/bin/python bench/bench_planning.py [--runs N]
Targets (issue 4): solve-dp corner_drift ≤ 30 s; library load ≤ 50 ms; planner query
≤ 1 ms median after load; 10,000 clothoid candidates scored ≤ 10 ms.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")
SCENARIO = ROOT / "configs" / "scenarios" / "corner_drift.yaml"


def machine_check() -> float:
    """Median time [ms] of a fixed numpy workload (many small and a few large array
    operations), printed so that runs on a busy machine can be told apart: the planning
    figures scale with it (our 2-core machine: 28 ms with the corner query at 0.76 ms;
    twice both when the host is busy)."""
    small, large = np.ones(16), np.ones(1_000_000)

    def work() -> None:
        for _ in range(5_000):
            np.minimum(small * 2.0 + 1.0, 3.0)
        for _ in range(5):
            np.sqrt(large * 1.5 + 2.0)

    return 1e3 * statistics.median(timeit.repeat(work, number=1, repeat=9))


def time_scoring(planner, pose: np.ndarray, a: np.ndarray, L: np.ndarray, where: str) -> None:
    """Time ``score_clothoids`` on the candidates (a, L) from ``pose`` at 11 m/s (15 runs)."""
    from mplib.planning.planner import score_clothoids

    def score():
        return score_clothoids(planner.costs, planner.lib, pose, a, L, 11.0, 1.0)

    t = [timeit.timeit(score, number=1) for _ in range(15)]
    share = float(np.mean(score().feasible))
    print(f"{a.size:,} clothoid candidates scored (placed, footprint-checked, priced; 15 runs): "
          f"median {1e3 * statistics.median(t):.1f} ms   [target ≤ 10 ms]; {where}, "
          f"{100 * share:.0f} % feasible")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    n = ap.parse_args().runs
    print(f"machine check (fixed numpy workload): {machine_check():.1f} ms")
    with tempfile.TemporaryDirectory() as tmp:
        lib = Path(tmp) / "lib.h5"
        shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", lib)
        walls, summary = [], {}
        for _ in range(n):
            t0 = time.perf_counter()
            res = subprocess.run([MPLIB, "solve-dp", str(SCENARIO), "--library", str(lib),
                                  "--json"], check=True, capture_output=True, text=True)
            walls.append(time.perf_counter() - t0)
            summary = json.loads(res.stdout)
        print(f"solve-dp corner_drift (whole process, {n} runs): median "
              f"{statistics.median(walls):.2f} s, min {min(walls):.2f} s   [target ≤ 30 s]")
        print(f"  grid {' x '.join(map(str, summary['grid']))} (trims x X x Y x psi), "
              f"{summary['actions']} actions, {summary['iterations']} sweeps, residual "
              f"{summary['residual']:.1e}, reachable {100 * summary['reachable_fraction']:.1f} % "
              f"of free states, memory {summary['memory_mb']:.1f} MiB, in-process solve "
              f"{summary['solve_s']:.2f} s")

        from mplib.library import read_library
        from mplib.planning.planner import Planner
        from mplib.primitives import clothoid as cl
        from mplib.primitives.clothoid import T_MAX

        loads = [timeit.timeit(lambda: read_library(lib), number=1) for _ in range(15)]
        print(f"library load (read_library, 15 runs): median {1e3 * statistics.median(loads):.1f}"
              f" ms   [target ≤ 50 ms]")
        p_loads = [timeit.timeit(lambda: Planner.load(lib, "corner_drift"), number=1)
                   for _ in range(15)]
        print(f"planner load (library + value function + actions): median "
              f"{1e3 * statistics.median(p_loads):.1f} ms")
        planner = Planner.load(lib, "corner_drift")
        start = planner.start
        queries = []
        for _ in range(200):
            plan = planner.plan(start["pose"], start["trim"])
            queries.append(plan.wall_time)
        med = 1e3 * statistics.median(queries)
        print(f"planner query corner_drift (200 runs): median {med:.2f}"
              f" ms, p90 {1e3 * np.percentile(queries, 90):.2f} ms   [target ≤ 1 ms]; "
              f"{len(plan.segments)} segments, cost {plan.cost:.3f} "
              f"(DP estimate {plan.predicted_cost:.3f})")

        lc = "lane_change_140"
        subprocess.run([MPLIB, "solve-dp", str(SCENARIO.with_name(f"{lc}.yaml")), "--library",
                        str(lib)], check=True, capture_output=True)
        lane = Planner.load(lib, lc)
        lstart = lane.start
        lq = [lane.plan(lstart["pose"], lstart["trim"]).wall_time for _ in range(50)]
        lplan = lane.plan(lstart["pose"], lstart["trim"])
        n_cand = sum(c.feasible.size for c in lplan.candidates)
        print(f"planner query {lc} (50 runs, with the online clothoid search over {n_cand} "
              f"candidates): median {1e3 * statistics.median(lq):.2f} ms; "
              f"alpha_max {np.degrees(lplan.alpha_max):.2f} deg")

        rng = np.random.default_rng(0)
        L = rng.uniform(5.0, 30.0, 10_000)
        a = rng.uniform(0.005, 1.0, 10_000) * T_MAX / L  # lane changes: aL <= T_MAX
        time_scoring(planner, np.array([10.0, 0.0, 0.0]), a, L, "corner_drift from X = 10 m")
        # the worst case: every candidate feasible, so every one is priced
        L = rng.uniform(8.0, 22.0, 10_000)
        a = cl.solve_a_for_offset(L, rng.uniform(0.5, 3.5, 10_000))
        time_scoring(lane, np.array([100.0, 0.0, 0.0]), a, L, f"open road of {lc} from X = 100 m")
        print(f"machine check again: {machine_check():.1f} ms")


if __name__ == "__main__":
    main()
