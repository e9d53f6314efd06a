"""What an entry stage costs per start (mplib.planning.entry), beside its peer in the same run.

Run: .venv/bin/python bench/bench_entry.py [--runs N] [--speeds N] [--library LIB.h5]
         [--yaw-rate R] [--sideslip B]
For start speeds across the library's straight range (``--speeds`` of them, the range's ends
left out), the CPU time (``time.process_time``) per start of

* the entry stages from the exact initial state (``entry_actions`` with the declared
  ``--yaw-rate`` [rad/s] and ``--sideslip`` [rad], default USA_US101-10_2's -0.01 and
  -0.03): every straight speed change cut at the speed and integrated on the library's
  vehicle model (numpy) with its Gauss-Newton input correction;
* the peer: the stored cuts of the same maneuvers (``cut_at_speed``, today's stage before
  this change, straight ahead);

each over all speeds, ``--runs`` times; the medians per start and their ratio are printed,
with how many stages reached their trim (``exact_start``), their Gauss-Newton iterations and
the largest end error. The alternative design, an online OCP from the exact state
warm-started from the stored maneuver, is put beside it by the stored maneuvers' own
recorded IPOPT solve times (``solve_time_s``: offline, from a trim; an online solve starts
from a worse guess, so this is a lower bound on it, and it needs casadi at plan time).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from mplib.library import read_library
from mplib.planning.entry import cut_at_speed, entry_actions, speed_range

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--speeds", type=int, default=9)
    parser.add_argument("--library", type=Path, default=ROOT / "libraries" / "paper_car_mu090.h5")
    parser.add_argument("--yaw-rate", type=float, default=-0.01)
    parser.add_argument("--sideslip", type=float, default=-0.03)
    args = parser.parse_args()
    lib = read_library(args.library)
    names = list(lib.maneuvers)
    low, high = speed_range(lib, list(lib.trims))
    speeds = np.linspace(low, high, args.speeds + 2)[1:-1]
    turning = {"yaw_rate": args.yaw_rate, "sideslip": args.sideslip}
    stages = [a for v in speeds for a in entry_actions(lib, float(v), names, **turning)]
    used = [(float(a.params["start_speed"]), a.name) for a in stages]
    exact, peer = [], []
    for _ in range(args.runs):
        t0 = time.process_time()
        for v in speeds:
            entry_actions(lib, float(v), names, **turning)
        exact.append((time.process_time() - t0) / len(speeds))
        t0 = time.process_time()
        for v, name in used:
            cut_at_speed(lib, name, v)
        peer.append((time.process_time() - t0) / len(speeds))
    e, p = statistics.median(exact), statistics.median(peer)
    converged = [a for a in stages if a.params["exact_start"]]
    iterations = [a.params["entry_iterations"] for a in converged]
    errors = [a.params["entry_end_error"] for a in converged]
    ocp = [float(lib.maneuvers[n].extra.get("solve_time_s", float("nan")))
           for n in sorted({n for _, n in used})]
    print(f"library {args.library.name}: {len(speeds)} start speeds in {low:g}-{high:g} m/s, "
          f"yaw rate {args.yaw_rate:g} rad/s, sideslip {args.sideslip:g} rad; "
          f"{len(stages)} stages")
    print(f"from the exact state: {len(converged)}/{len(stages)} reach their trim, "
          f"Gauss-Newton iterations {min(iterations, default=0)}-{max(iterations, default=0)}, "
          f"largest end error {max(errors, default=float('nan')):.2g}")
    print(f"entry stages per start, from the exact state: median {1e3 * e:.1f} ms CPU over "
          f"{args.runs} runs")
    print(f"peer, the stored cuts of the same maneuvers: median {1e3 * p:.2f} ms CPU "
          f"(exact / peer = {e / p:.0f}x)")
    print("recorded offline OCP solve of those maneuvers (solve_time_s): "
          f"{', '.join(f'{1e3 * t:.0f} ms' for t in ocp)}")


if __name__ == "__main__":
    main()
