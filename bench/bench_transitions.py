"""The transitions stage's circle checks with and without the prefilter, in one process.

For each scenario YAML (imported, e.g. ``mplib commonroad import F.xml --library INDEX --out
F.yaml``), the problem solve-dp builds, then every planned action evaluated from every free
start outside the target (``CostModel.evaluate``, as ``dp.build_transitions`` calls it),
alternately with ``prefilter`` off (every circle centre interpolated: the reference) and on
(the stencil and the cell-least test), ``--runs`` times each. Prints the CPU time
(``time.process_time``) of each, their medians and the ratio: the same process and the same
inputs, so the ratio holds at any load. The results are checked to be equal bit for bit.

Command: ``.venv/bin/python bench/bench_transitions.py SCENARIO.yaml [...] --library INDEX
[--runs N]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from mplib.library import read_library
from mplib.library.index import family_member
from mplib.planning.dp import START_CHUNK, free_cells
from mplib.planning.problem import value_problem
from mplib.scenario.load import load_scenario


def evaluate_all(costs, starts: np.ndarray, actions: list) -> list:
    """Every action from every start, chunk by chunk as build_transitions places them."""
    return [costs.evaluate(starts[lo:lo + START_CHUNK], a)
            for a in actions for lo in range(0, starts.shape[0], START_CHUNK)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenarios", nargs="+", type=Path)
    parser.add_argument("--library", type=Path, required=True, help="a family's index.json")
    parser.add_argument("--runs", type=int, default=2)
    args = parser.parse_args()
    for path in args.scenarios:
        loaded = load_scenario(path)
        lib = read_library(family_member(args.library, loaded.scenario.mu)[0],
                           value_functions=())
        problem = value_problem(lib, loaded)
        free = free_cells(problem).ravel()
        starts = problem.cell_poses(np.flatnonzero(free & ~problem.target_cells()))
        actions = [a for q in problem.trims for a in problem.actions[q]]
        cpu: dict[bool, list[float]] = {False: [], True: []}
        results = {}
        for _ in range(args.runs):
            for prefilter in (False, True):
                problem.costs.prefilter = prefilter
                t0 = time.process_time()
                results[prefilter] = evaluate_all(problem.costs, starts, actions)
                cpu[prefilter].append(time.process_time() - t0)
        same = all(np.array_equal(a, b) for x, y in zip(results[False], results[True],
                                                        strict=True)
                   for a, b in zip(x, y, strict=True))
        off, on = (statistics.median(cpu[k]) for k in (False, True))
        print(f"{path.stem:24} {starts.shape[0]:7,} starts x {len(actions)} actions: "
              f"prefilter off {off:6.2f} s, on {on:6.2f} s CPU (runs "
              f"{', '.join(f'{a:.2f}/{b:.2f}' for a, b in zip(cpu[False], cpu[True], strict=True))}"
              f"), ratio {off / on:4.2f}x, identical {same}", flush=True)


if __name__ == "__main__":
    main()
