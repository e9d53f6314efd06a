"""The DP grid on the drivable area (issue 14): states, memory and solve time.

1. CommonRoad DEU_A9-3_1_T-1 (2289 × 109 m of motorway), imported with ``mplib commonroad
   import``, solved on ``libraries/paper_car_mu090.h5`` (μ = 0.9, as imported; its straight
   trim is at 11 m/s, not the scenario's 28.3 m/s: the grid, its states and their memory do
   not depend on the speed). Its goal is a time only, so the target box is the whole road
   and every free cell is a target; the variant ``a9-far-end`` has a target box over the
   last 40 m and coasting in ``straight`` alone, so transitions exist.
2. The growth law: straight 7 m corridors of 250 … 2000 m along X, and the same corridors
   at 45° (box ≫ area), coasting in ``straight`` on ``paper_car_mu055``.

For each: the bounding-box states and their memory estimate (:func:`memory_estimate` of the
box layout, a lower bound, never allocated), the indexed states and their estimate, the
measured peak of the solve (as solve-dp measures it), the 0.2 m field rasters (their bytes
and the measured peak of building the problem: rasters, area, target check) and the solve
time; medians over ``--runs``. Command: ``.venv/bin/python bench/bench_dp_area.py [--runs N]
[--only NAME]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
import yaml

from mplib.library import read_library
from mplib.planning.dp import memory_estimate, solve
from mplib.planning.problem import value_problem
from mplib.scenario.load import load_scenario

ROOT = Path(__file__).resolve().parents[1]
A9 = ROOT / "tests" / "data" / "commonroad" / "DEU_A9-3_1_T-1.xml"
MIB = 2**20


def corridor(path: Path, length: float, angle_deg: float) -> Path:
    """A straight 7 m road of ``length`` [m] at ``angle_deg``, target over its last 20 m."""
    c, s = float(np.cos(np.radians(angle_deg))), float(np.sin(np.radians(angle_deg)))
    end = [round(length * c, 6), round(length * s, 6)]
    lo, hi = np.minimum([0, 0], end) - 6, np.maximum([0, 0], end) + 6
    goal = np.array(end) - 10 * np.array([c, s])
    scenario = {
        "name": path.stem, "vehicle": "paper_car", "mu": 0.55,
        "library": str(ROOT / "libraries" / "paper_car_mu055.h5"),
        "road": {"centerline": [[0.0, 0.0], [float(end[0]), float(end[1])]], "width": 7.0},
        "start": {"pose": [5 * c, 5 * s, float(np.radians(angle_deg))], "trim": "straight"},
        "target": {"x": [float(goal[0] - 8), float(goal[0] + 8)],
                   "y": [float(goal[1] - 8), float(goal[1] + 8)]},
        "primitives": {"allow": ["straight"]},
        "grid": {"x": [float(np.floor(lo[0])), float(np.ceil(hi[0])), 1.0],
                 "y": [float(np.floor(lo[1])), float(np.ceil(hi[1])), 1.0],
                 "psi_step_deg": 10.0, "coast_times": [0.5, 1.0]},
    }
    path.write_text(yaml.safe_dump(scenario))
    return path


def a9(folder: Path, far_end: bool) -> Path:
    raw = folder / "a9_import.yaml"
    if not raw.exists():
        subprocess.run([str(Path(sys.executable).parent / "mplib"), "commonroad", "import",
                        str(A9), "--out", str(raw)], check=True, capture_output=True)
    scenario = yaml.safe_load(raw.read_text())
    scenario["library"] = str(ROOT / "libraries" / "paper_car_mu090.h5")
    scenario["obstacles"] = []  # moving: the static DP leaves them out anyway
    name = "a9"
    if far_end:
        name = "a9_far_end"
        x_hi = scenario["grid"]["x"][1]
        scenario["target"] = {"x": [x_hi - 40.0, x_hi], "y": scenario["target"]["y"]}
        scenario["primitives"] = {"allow": ["straight"]}
        scenario["grid"]["coast_times"] = [0.5, 1.0]
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(scenario))
    return path


def measure(scenario: Path, runs: int) -> dict:
    loaded = load_scenario(scenario)
    lib = read_library(loaded.library_path)
    builds, solves = [], []
    for _ in range(runs):
        tracemalloc.start()
        t0 = time.perf_counter()
        problem = value_problem(lib, loaded)
        build_s = time.perf_counter() - t0
        build_peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        value = solve(problem)
        builds.append((build_s, build_peak))
        solves.append((value.wall_time, value.memory_bytes))
    p = problem
    nq, nx, ny, npsi = p.shape
    n_actions = sum(len(p.actions[q]) for q in p.trims)
    return {
        "name": scenario.stem, "box": f"{nx}×{ny}", "trims": nq, "actions": n_actions,
        "box_states": nq * nx * ny * npsi, "states": int(np.prod(p.state_shape)),
        "box_est_mib": memory_estimate((nq, nx * ny, npsi), n_actions,
                                       box_columns=nx * ny) / MIB,
        "est_mib": memory_estimate(p.state_shape, n_actions, box_columns=nx * ny) / MIB,
        "peak_mib": statistics.median(m for _, m in solves) / MIB,
        "solve_s": statistics.median(t for t, _ in solves),
        "raster_mib": p.costs.fields.data.nbytes / MIB,
        "raster_nodes": int(np.prod(p.costs.fields.data.shape[1:])),
        "build_peak_mib": statistics.median(m for _, m in builds) / MIB,
        "build_s": statistics.median(t for t, _ in builds),
        "reachable": value.reachable_fraction,
    }


COLUMNS = [("name", "{}"), ("box", "{}"), ("trims", "{}"), ("actions", "{}"),
           ("box_states", "{:,}"), ("states", "{:,}"), ("box_est_mib", "{:.1f}"),
           ("est_mib", "{:.1f}"), ("peak_mib", "{:.1f}"), ("solve_s", "{:.2f}"),
           ("raster_nodes", "{:,}"), ("raster_mib", "{:.1f}"), ("build_peak_mib", "{:.1f}"),
           ("build_s", "{:.2f}"), ("reachable", "{:.3f}")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--only", help="run only the cases whose name contains this")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cases = [lambda: a9(folder, False), lambda: a9(folder, True)]
        # at 45° the 0.2 m rasters over the box take ~150 B per node to build: 1000 m
        # would need ~2 GB, more than this shared machine should give a bench
        for length, angle in [(n, 0) for n in (250, 500, 1000, 2000)] + [(250, 45), (500, 45)]:
            cases.append(lambda n=length, a=angle: corridor(
                folder / f"road_{n}m_{a}deg.yaml", n, a))
        print(" | ".join(c for c, _ in COLUMNS))
        for make in cases:
            path = make()
            if args.only and args.only not in path.stem:
                continue
            row = measure(path, args.runs)
            print(" | ".join(f.format(row[c]) for c, f in COLUMNS), flush=True)


if __name__ == "__main__":
    main()
