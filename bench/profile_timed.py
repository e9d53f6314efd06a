"""Where a closed loop's timed queries spend their time (cProfile), function by function.

Run: .venv/bin/python bench/profile_timed.py SCENARIO LIBRARY [--runs N]
(the scenario's value function solved into LIBRARY first, ``mplib solve-dp``). Runs the
closed loop (``simulate``) N times with every ``timed_search`` call profiled (the first query
and the replanning ones) and prints, for the functions of the search's pricing path, their
cumulative time summed over the runs [ms] and as a share of the searches' time. It imports
only what main had before the prefilter, so ``PYTHONPATH=<another tree>`` profiles that
tree's code the same way (the before and after of docs/planning.md).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

FUNCTIONS = [  # (file suffix, function): the pricing path of one expansion
    ("planning/timed.py", "timed_search"), ("planning/timed.py", "_price_node"),
    ("planning/timed.py", "_seed"), ("planning/timed.py", "_coast_into_goal"),
    ("planning/timed.py", "_goals_inside"),
    ("planning/costs.py", "price"), ("planning/fields.py", "sample_coords"),
    ("planning/costs.py", "_clear_of"), ("planning/moving.py", "may_be_near"),
    ("planning/moving.py", "distance"), ("planning/moving.py", "poses_at"),
    ("planning/moving.py", "signed_distance_local"), ("planning/planner.py", "in_target"),
    ("planning/geometry.py", "__init__"), ("planning/planner.py", "_value_and_arrival"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("library")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()

    from mplib.planning import planner as planners
    from mplib.scenario.load import load_scenario
    from mplib.sim.closed_loop import simulate

    profile = cProfile.Profile()
    search = planners.timed_search

    def profiled(*a, **k):
        profile.enable()
        try:
            return search(*a, **k)
        finally:
            profile.disable()

    planners.timed_search = profiled
    queries = []
    for _ in range(args.runs):
        queries.append(simulate(load_scenario(args.scenario), args.library).to_json()["queries"])
    stats = pstats.Stats(profile).stats
    total = sum(v[3] for (f, _, n), v in stats.items()
                if f.endswith("planning/timed.py") and n == "timed_search")
    print(f"{'function':<40} {'calls':>6} {'cum [ms]':>9} {'share':>6}")
    for suffix, name in FUNCTIONS:
        rows = [v for (f, _, n), v in stats.items() if f.endswith(suffix) and n == name]
        if rows:
            calls, cum = sum(v[1] for v in rows), sum(v[3] for v in rows)
            print(f"{suffix.split('/')[-1] + ':' + name:<40} {calls:>6} {1e3 * cum:>9.1f} "
                  f"{cum / total:>6.1%}")
    for q in queries:
        print(f"replanning queries: {q['count']}, median {q['replan_ms_median']:.1f} ms, "
              f"p95 {q['replan_ms_p95']:.1f} ms, max {q['replan_ms_max']:.1f} ms, hit the "
              f"limit {q['hit_limit']} (limit {1e3 * q['time_limit_s']:.0f} ms; profiled)")


if __name__ == "__main__":
    main()
