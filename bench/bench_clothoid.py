"""Benchmark: ``evaluate_candidates`` on 10,000 (a, L) lane-change candidates (target ≤ 5 ms).

Run as ``.venv/bin/python bench/bench_clothoid.py``.
"""

from __future__ import annotations

import statistics
import timeit

import numpy as np

from mplib.primitives.clothoid import T_MAX, evaluate_candidates

N_SIDE = 100
"""Grid points per axis; N_SIDE² = 10,000 candidates."""

REPEATS = 15
"""timeit repeats; median and minimum over these are reported."""

SPEED, MU, K = 12.0, 0.3, 0.46
"""Speed [m/s], friction coefficient [-] and lateral-force coefficient [-] (the paper's k)."""


def _grids() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Candidate sets: (a [1/m], L [m]) as flat arrays of N_SIDE² pairs each."""
    L = np.linspace(5.0, 60.0, N_SIDE)
    wide_a, wide_L = np.meshgrid(np.linspace(0.002, 0.1, N_SIDE), L)
    frac, planner_L = np.meshgrid(np.linspace(0.01, 1.0, N_SIDE), L)
    return {
        "wide grid, a in [0.002, 0.1] 1/m (both Fresnel branches)": (
            wide_a.ravel(),
            wide_L.ravel(),
        ),
        "planner range, aL <= sqrt(pi)/2 (Taylor only)": (
            (frac * T_MAX / planner_L).ravel(),
            planner_L.ravel(),
        ),
    }


def main() -> None:
    """Time each candidate set and print median and minimum per call in ms."""
    for name, (a, L) in _grids().items():
        timer = timeit.Timer(lambda a=a, L=L: evaluate_candidates(a, L, SPEED, MU, K))
        number, _ = timer.autorange()
        per_call_ms = [1e3 * t / number for t in timer.repeat(repeat=REPEATS, number=number)]
        print(
            f"evaluate_candidates, {a.size} candidates, {name}: "
            f"median {statistics.median(per_call_ms):.3f} ms, min {min(per_call_ms):.3f} ms "
            f"({REPEATS} repeats x {number} calls)"
        )


if __name__ == "__main__":
    main()
