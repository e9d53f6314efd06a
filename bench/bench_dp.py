"""Figures for the DP (issue 12): µs and peak bytes per state of the value-function solve.

Run: .venv/bin/python bench/bench_dp.py [--runs N] [--no-refine] [--src DIR]
Targets (issue 12), corner_drift at 1 m and 10°: ≤ 3 µs per state, ≤ 100 B per state.

Each run solves corner_drift in-process twice, interleaved: the default solve and the
reference (``method="jacobi"`` on the wide int64-index transitions, the solver before
issue 12 — it gives the same J bit for bit). A solve is the placement, check and pricing of
every transition plus value iteration (``ValueFunction.wall_time``); the scenario's fields
and actions are built once, outside the timing. Peak memory is the solve's
(``ValueFunction.memory_bytes``, :class:`mplib.memory.PeakMemory`). The ratio reference ÷
default is taken per run, so that the load of the shared machine cancels. ``--src DIR``
adds a third solve per run: the default solve of another checkout's ``mplib`` (e.g.
``git archive <commit> mplib | tar -x -C DIR``), in a new interpreter on the same problem.
Then J at the start on three grids (1 m/10°, 0.75 m/7.5°, 0.5 m/5°) shows its convergence
with refinement.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np

from mplib.library import read_library
from mplib.planning import dp
from mplib.planning.problem import value_problem
from mplib.scenario.load import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "configs" / "scenarios" / "corner_drift.yaml"
LIBRARY = ROOT / "libraries" / "paper_car_mu055.h5"


def on_grid(loaded, step_m: float, psi_step_deg: float):
    """The scenario with its grid steps replaced (same extent)."""
    s = loaded.scenario
    g = s.grid
    grid = dataclasses.replace(g, x=[*g.x[:2], step_m], y=[*g.y[:2], step_m],
                               psi_step_deg=psi_step_deg)
    return dataclasses.replace(loaded, scenario=dataclasses.replace(s, grid=grid))


def start_value(problem: dp.ValueProblem, value: dp.ValueFunction, start) -> float:
    q = problem.trims.index(start.trim)
    return float(problem.value_at(value.J.astype(float), [start.pose], [q])[0])


def other_checkout(src: str) -> tuple[float, float]:
    """Wall time [s] and peak memory [B] of the default solve of ``src``'s mplib."""
    code = ("import json\nfrom mplib.library import read_library\nfrom mplib.planning import dp\n"
            "try:\n    from mplib.planning.problem import value_problem\n"
            "    from mplib.scenario.load import load_scenario\n"
            "except ImportError:  # a checkout before issue 19's layout\n"
            "    from mplib.pipeline import value_problem\n"
            "    from mplib.planning.scenario import load_scenario\n"
            f"p = value_problem(read_library({str(LIBRARY)!r}), load_scenario({str(SCENARIO)!r}))\n"
            "v = dp.solve(p)\nprint(json.dumps([v.wall_time, v.memory_bytes]))")
    env = os.environ | {"PYTHONPATH": src}
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, text=True,
                         capture_output=True, cwd=src).stdout
    return tuple(json.loads(out.splitlines()[-1]))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--no-refine", action="store_true", help="skip the grid refinement")
    ap.add_argument("--src", help="also time the default solve of another checkout's mplib")
    args = ap.parse_args()
    loaded = load_scenario(SCENARIO)
    lib = read_library(LIBRARY)
    problem = value_problem(lib, loaded)
    states = int(np.prod(problem.shape))
    rows: dict[str, list[tuple[float, float]]] = {"default": [], "reference": []}
    if args.src:
        rows["--src"] = []
    for _ in range(args.runs):
        for name, solve in (
                ("default", lambda: dp.solve(problem)),
                ("reference", lambda: dp.solve(problem, method="jacobi", compact=False))):
            v = solve()
            rows[name].append((v.wall_time, v.memory_bytes))
        if args.src:
            rows["--src"].append(other_checkout(args.src))
    print(f"corner_drift grid {' x '.join(map(str, problem.shape))} (trims x X x Y x psi) = "
          f"{states:,} states, {v.iterations} sweeps; {args.runs} runs, median [min, max]")
    for name, r in rows.items():
        us = [1e6 * t / states for t, _ in r]
        b = [m / states for _, m in r]
        print(f"  {name:<9}: {statistics.median(us):5.2f} µs/state [{min(us):.2f}, {max(us):.2f}]"
              f"  {statistics.median(b):6.1f} B/state   (solve "
              f"{statistics.median(t for t, _ in r):.2f} s)")
    for peer in rows.keys() - {"default"}:
        ratio = [p[0] / new[0] for new, p in zip(rows["default"], rows[peer], strict=True)]
        print(f"  {peer} ÷ default, per run: median {statistics.median(ratio):.2f}x "
              f"[{min(ratio):.2f}, {max(ratio):.2f}]")
    print("  [targets: ≤ 3 µs/state, ≤ 100 B/state]")
    if args.no_refine:
        return
    print("J at the start with grid refinement (default solver):")
    start = loaded.scenario.start
    for step, psi in ((1.0, 10.0), (0.75, 7.5), (0.5, 5.0)):
        p = value_problem(lib, on_grid(loaded, step, psi))
        v = dp.solve(p)
        n = int(np.prod(p.shape))
        print(f"  {step:g} m, {psi:g}°: {n:>9,} states  J(start) {start_value(p, v, start):.4f}"
              f"  solve {v.wall_time:.2f} s ({1e6 * v.wall_time / n:.2f} µs/state, "
              f"{v.memory_bytes / n:.0f} B/state, {v.memory_bytes / 2**20:.0f} MiB), "
              f"{v.iterations} sweeps")


if __name__ == "__main__":
    main()
