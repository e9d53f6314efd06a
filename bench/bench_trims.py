"""Figures for the foundation: whole-process `mplib trims`, per-trim solve, reader import.

Run: .venv/bin/python bench/bench_trims.py [--runs N]
Targets (issue 2): whole process ≤ 3 s; each trim ≤ 50 ms; `import mplib.library` ≤ 0.3 s.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def _wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7)
    n = ap.parse_args().runs
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [str(BIN / "mplib"), "trims", str(ROOT / "configs/trims/default.yaml"),
               "--out", f"{tmp}/lib.h5"]
        walls = [_wall(cmd) for _ in range(n)]
    print(f"mplib trims (whole process, {n} runs): median {statistics.median(walls):.3f} s, "
          f"min {min(walls):.3f} s, max {max(walls):.3f} s   [target ≤ 3 s]")

    imp = [_wall([sys.executable, "-c", "import mplib.library"]) for _ in range(n)]
    base = [_wall([sys.executable, "-c", "pass"]) for _ in range(n)]
    print(f"import mplib.library (whole process): median {statistics.median(imp):.3f} s "
          f"(bare interpreter {statistics.median(base):.3f} s)   [target ≤ 0.3 s]")

    from mplib.primitives.trims import TrimSolver, load_trims_config
    from mplib.vehicle.model import VehicleModel

    loaded = load_trims_config(ROOT / "configs/trims/default.yaml")
    solver = TrimSolver(VehicleModel(loaded.vehicle.params, loaded.config.mu))
    print(f"per-trim solve ({n} runs each, median):   [target ≤ 50 ms]")
    for spec in loaded.config.trims:
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            r = solver.solve(spec)
            times.append(time.perf_counter() - t0)
        print(f"  {spec.name:<14} {1e3 * statistics.median(times):6.1f} ms  "
              f"(Newton iterations {r.iterations}, roots {r.n_roots}, residual {r.residual:.1e})")


if __name__ == "__main__":
    main()
