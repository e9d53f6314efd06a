"""cProfile of solve-dp on one scenario, without writing (the breakdown in docs/planning.md).

Command: ``.venv/bin/python bench/profile_solve_dp.py SCENARIO.yaml [--reference] [--top N]
[--problem-only INDEX | --import-only]`` (``--reference``: the brute-force rasters and target
test, today's methods before issue 20; ``--problem-only``: only the problem and its target
cells, with the library of the family ``INDEX`` (an index.json) for the scenario's μ, as
``bench_solve_dp.py --problem-only`` times them; ``--import-only``: only solve-dp's import
stage, the scenario's, library's and vehicle's reads, as ``bench_import.py`` times it).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from mplib.library import read_library
from mplib.library.index import family_member
from mplib.pipeline import solve_dp
from mplib.planning.problem import value_problem
from mplib.scenario.load import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenario")
    parser.add_argument("--reference", action="store_true")
    parser.add_argument("--top", type=int, default=25)
    only = parser.add_mutually_exclusive_group()
    only.add_argument("--problem-only", metavar="INDEX")
    only.add_argument("--import-only", action="store_true")
    args = parser.parse_args()
    profile = cProfile.Profile()
    clock = time.perf_counter()
    if args.problem_only:
        loaded = load_scenario(args.scenario)
        lib = read_library(family_member(args.problem_only, loaded.scenario.mu)[0])
        clock = time.perf_counter()
        profile.runcall(lambda: value_problem(lib, loaded, reference=args.reference)
                        .target_cells())
        print(f"problem and target cells {time.perf_counter() - clock:.1f} s")
    elif args.import_only:
        from bench_import import _Stop, stop_at_the_problem

        stop_at_the_problem()
        try:
            profile.runcall(solve_dp, args.scenario, write=False)
        except _Stop:
            print(f"import stage {time.perf_counter() - clock:.2f} s (under the profiler)")
    else:
        build = profile.runcall(solve_dp, args.scenario, write=False, reference=args.reference)
        print(f"total {time.perf_counter() - clock:.1f} s; stages [s]: "
              + ", ".join(f"{k} {v:.2f}" for k, v in build.stage_times.items()))
    pstats.Stats(profile).sort_stats("cumulative").print_stats(args.top)


if __name__ == "__main__":
    main()
