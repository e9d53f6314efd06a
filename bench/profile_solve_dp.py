"""cProfile of solve-dp on one scenario, without writing (the breakdown in docs/planning.md).

Command: ``.venv/bin/python bench/profile_solve_dp.py SCENARIO.yaml [--reference] [--top N]``
(``--reference``: the brute-force rasters and target test, today's methods before issue 20).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from mplib.pipeline import solve_dp


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenario")
    parser.add_argument("--reference", action="store_true")
    parser.add_argument("--top", type=int, default=25)
    args = parser.parse_args()
    profile = cProfile.Profile()
    clock = time.perf_counter()
    build = profile.runcall(solve_dp, args.scenario, write=False, reference=args.reference)
    print(f"total {time.perf_counter() - clock:.1f} s; stages [s]: "
          + ", ".join(f"{k} {v:.2f}" for k, v in build.stage_times.items()))
    pstats.Stats(profile).sort_stats("cumulative").print_stats(args.top)


if __name__ == "__main__":
    main()
