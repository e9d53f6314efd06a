"""What more covering circles cost the DP (issue 21, narrow lanes).

A CommonRoad scenario imported in memory against the general family (the import chooses
its circles from the road, see ``footprint_circles`` in ``mplib/adapters/commonroad.py``),
then its DP's transitions stage (every action placed, checked and priced from every free
state: the stage the circles are checked in) built with the footprint's ``n`` set to each
of ``--circles`` in turn, the runs interleaved so that load drifts hit every ``n`` alike.
Printed per ``n``: the free states, the transitions kept, the median CPU time of the stage
(``time.process_time``: the machine is shared, wall time is not comparable) and its ratio to
the first ``n`` of the list in the same run, and the CPU time per placement (start ×
action), which isolates the cost of a circle from the number of free states.

Command: ``.venv/bin/python bench/bench_circles.py [FILE.xml] [--circles 3 5 7] [--runs 3]``
(default file: ``../shared/commonroad/dev/CHN_Sha-15_4_T-1.xml``, library
``out/commonroad_dry/index.json``).
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time
from pathlib import Path

import numpy as np

from mplib.adapters.commonroad import import_scenario
from mplib.library import read_library
from mplib.library.index import family_member
from mplib.planning.dp import build_transitions
from mplib.planning.problem import value_problem
from mplib.scenario.load import scenario_from_mapping

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FILE = ROOT.parent.parent / "shared" / "commonroad" / "dev" / "CHN_Sha-15_4_T-1.xml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", nargs="?", type=Path, default=DEFAULT_FILE)
    ap.add_argument("--library", type=Path, default=ROOT / "out" / "commonroad_dry" / "index.json")
    ap.add_argument("--circles", type=int, nargs="+", default=[3, 5, 7])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    result = import_scenario(args.file, library_path=args.library)
    member, _ = family_member(args.library, result.mapping["mu"])
    lib = read_library(member, value_functions=())
    chosen = result.mapping["footprint"].get("n", "default")
    print(f"{args.file.name}: the import chose n = {chosen}")
    problems = {}
    for n in args.circles:
        mapping = copy.deepcopy(result.mapping)
        mapping["footprint"]["n"] = n
        problems[n] = value_problem(lib, scenario_from_mapping(mapping, args.file))
    cpu: dict[int, list[float]] = {n: [] for n in args.circles}
    counts: dict[int, tuple[int, int, int]] = {}
    for _ in range(args.runs):
        for n, problem in problems.items():
            t0 = time.process_time()
            transitions, free_mask = build_transitions(problem)
            cpu[n].append(time.process_time() - t0)
            free = int(np.sum(free_mask.ravel() & ~problem.target_cells()))
            placements = free * sum(len(problem.actions[q]) for q in problem.trims)
            counts[n] = (free, transitions.src.size, placements)
    base = statistics.median(cpu[args.circles[0]])
    print(f"{'n':>3} {'free states':>12} {'transitions':>12} {'CPU s (median)':>15} "
          f"{'ratio':>6} {'CPU us / placement':>19}   runs={args.runs}")
    for n in args.circles:
        med = statistics.median(cpu[n])
        free, kept, placements = counts[n]
        print(f"{n:>3} {free:>12} {kept:>12} {med:>15.2f} {med / base:>6.2f} "
              f"{1e6 * med / max(placements, 1):>19.2f}")


if __name__ == "__main__":
    main()
