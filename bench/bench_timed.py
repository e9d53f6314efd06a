"""Figures for the search in (X, Y, ψ, q, t): expansions, time and the bound reached.

Run: .venv/bin/python bench/bench_timed.py [--runs N] [--us101] [--closed-loop]
     [--loop-runs N] [--shipped] [--dev NAME,... --family INDEX]
On the synthetic overtaking scenarios of tests/data/timed (a car ahead at 5 m/s; without and
with the goal time window [9, 12] s) and, with ``--us101``, on the CommonRoad scenario
USA_US101-3_3_T-1 (12 moving cars; imported with paper_car_mu090, solve-dp about 100 s). The
value functions are solved once into a temporary copy of the shipped library; each query is
then run ``--runs`` times and the median printed, with the successors cached within the query
(today's search) and priced afresh at every expansion (``reuse=False``, the peer in the same
run), and whether both gave the same stages; and with the moving-obstacle check's prefilter
(today's) against the exact check of every checked time against every obstacle
(``MovingObstacles(prefilter=False)``, the peer in the same run): query time, time per priced
node, same stages. ``--closed-loop`` also runs each scenario's closed loop (``simulate``)
``--loop-runs`` times with the prefilter and as often without (alternating), and prints the
medians over the runs of its replanning queries' median, p95 and max [ms] against their
limit, and how many hit it.

Issue 20's figures (a replanning query's median ≤ 50 ms, its p95 ≤ the replanning period, no
query over its limit by more than one expansion's time) are printed for the closed loops of
``--shipped`` (every shipped scenario, each on a copy of its library) and ``--dev`` (dev-set
CommonRoad files of ../shared/commonroad/dev, imported against the family ``--family``, whose
copy in a temporary folder the value functions go into), ``--loop-runs`` runs each: medians
over the runs of the replanning queries' median, p95 and max wall time [ms] and of their CPU
time (``time.process_time`` around each ``Planner.plan`` of the loop: at a load above the
cores the wall time of a time-limited query is about the limit, its CPU time the share of
a core it got meanwhile), and the largest overrun beyond the limit over all runs, in
expansions (a search's time over its limit divided by the time of the expansion in progress
when the limit passed, from the search's own clock readings).
"""

from __future__ import annotations

import argparse
import functools
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from unittest import mock

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")
# the dev set beside the project (../shared), or beside its worktrees' folder
DEV = next((d for d in (ROOT.parent / "shared" / "commonroad" / "dev",
                        ROOT.parent.parent / "shared" / "commonroad" / "dev") if d.is_dir()),
           ROOT.parent / "shared" / "commonroad" / "dev")


def _solve(scenario: Path, library: Path) -> None:
    subprocess.run([MPLIB, "solve-dp", str(scenario), "--library", str(library)], check=True,
                   capture_output=True)


def _measure(scenario: Path, library: Path, runs: int) -> dict:
    import numpy as np

    from mplib.planning.moving import MovingObstacles
    from mplib.planning.planner import Planner
    from mplib.planning.timed import timed_search
    from mplib.scenario.load import load_scenario

    loaded = load_scenario(scenario)
    scen = loaded.scenario
    planner = Planner.load(library, scen.name, scenario_hash=loaded.planning_hash)
    moving = scen.world.moving
    plans = [planner.plan(scen.start.pose, scen.start.trim, moving=moving)
             for _ in range(runs)]
    last = plans[-1]
    pose = np.asarray(scen.start.pose, float)
    found = {reuse: [timed_search(planner, pose, scen.start.trim, 0.0, moving, 400, None,
                                  reuse=reuse) for _ in range(runs)] for reuse in (True, False)}
    exact = MovingObstacles(moving.items, prefilter=False)
    checks = {name: [timed_search(planner, pose, scen.start.trim, 0.0, m, 400, None)
                     for _ in range(runs)] for name, m in (("exact", exact), ("fast", moving))}

    def stages(r):
        return None if r.stages is None else [(a.label, e.tobytes()) for a, _, e, _ in r.stages]

    return {"feasible": last.feasible, "arrival_s": last.arrival_time,
            "expansions": statistics.median(p.search["expansions"] for p in plans),
            "time_ms": 1e3 * statistics.median(p.search["time_s"] for p in plans),
            "uncached_ms": 1e3 * statistics.median(r.time_s for r in found[False]),
            "same": stages(found[True][-1]) == stages(found[False][-1]),
            "exact_ms": 1e3 * statistics.median(r.time_s for r in checks["exact"]),
            "fast_ms": 1e3 * statistics.median(r.time_s for r in checks["fast"]),
            "priced": checks["fast"][-1].priced,
            "same_exact": stages(checks["fast"][-1]) == stages(checks["exact"][-1]),
            "weight": last.search["weight"], "passes": last.search["passes"],
            "moving": len(moving), "reason": last.reason}


def _closed_loop(scenario: Path, library: Path, prefilter: bool) -> dict:
    from mplib.planning.moving import MovingObstacles
    from mplib.scenario import world
    from mplib.scenario.load import load_scenario
    from mplib.sim.closed_loop import simulate

    # the scenario's moving obstacles, built with or without the prefilter
    with mock.patch.object(world, "MovingObstacles",
                           functools.partial(MovingObstacles, prefilter=prefilter)):
        return simulate(load_scenario(scenario), library).to_json()["queries"]


def _loop_figures(scenario: Path, library: Path) -> dict:
    """One closed loop's replanning-query figures: its summary's ``queries`` (wall time),
    with each query's CPU time [s] (``cpu_s``, in query order), the overrun of each timed
    search beyond its limit (``overruns``, :func:`_overrun`) and the replanning period."""
    import time

    from mplib.planning import planner as planners
    from mplib.planning.planner import Planner
    from mplib.scenario.load import load_scenario
    from mplib.sim.closed_loop import simulate

    plan, search, cpu, overruns = Planner.plan, planners.timed_search, [], []

    def timed(self, *a, **k):
        start = time.process_time()
        try:
            return plan(self, *a, **k)
        finally:
            cpu.append(time.process_time() - start)

    def clocked(*a, **k):  # the search's clock, read before every expansion, recorded
        stamps: list[float] = []

        def clock() -> float:
            stamps.append(time.perf_counter())
            return stamps[-1]

        found = search(*a, clock=clock, **k)
        limit = a[6] if len(a) > 6 else k.get("time_limit_s")
        if limit is not None:
            overruns.append(_overrun(stamps, limit))
        return found

    loaded = load_scenario(scenario)
    with mock.patch.object(Planner, "plan", timed), \
            mock.patch.object(planners, "timed_search", clocked):
        queries = simulate(loaded, library).to_json()["queries"]
    return {**queries, "cpu_s": cpu, "overruns": overruns,
            "replan_dt": loaded.scenario.sim.replan_dt}


def _overrun(stamps: list[float], limit: float) -> float:
    """How far [expansions] a search ran beyond ``limit`` [s]: its time over the limit
    divided by the time of the expansion in progress when the limit passed (between the two
    clock readings about it; the set-up before the first, or the end after the last,
    count as one). 0 within the limit. ``stamps``: its clock readings, the first at its
    start, the last at its end [s]."""
    over = stamps[-1] - stamps[0] - limit
    if over <= 0:
        return 0.0
    k = next(i for i, t in enumerate(stamps) if t - stamps[0] > limit)
    return over / (stamps[k] - stamps[k - 1])


def _loop_in(tree: Path, scenario: Path, library: Path) -> dict:
    """:func:`_loop_figures` run by the code of ``tree`` (first on the path), in a process of
    its own."""
    import json
    import os

    out = subprocess.run([sys.executable, __file__, "--one-loop", str(scenario), str(library)],
                         check=True, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(tree)}, cwd=tree)
    return json.loads(out.stdout.splitlines()[-1])


def _counts(loop: dict) -> str:
    """A run's replanning queries: planned / kept (of which the previous plan re-checked
    from the car's state, ``incumbent`` kept) / braking."""
    later = loop["items"][1:]
    n = {s: sum(q["status"] == s for q in later) for s in ("planned", "kept previous plan",
                                                            "braking")}
    checked = sum(q.get("incumbent") == "kept" for q in later)
    return f"{n['planned']}/{n['kept previous plan']}({checked})/{n['braking']}"


def _issue20_table(cases: list, runs: int, before: Path | None = None) -> None:
    """Issue 20's figures per closed loop; with ``before`` (a tree), each run of it and of
    this tree alternate, each loop in its own process, one row each."""
    print(f"\n{'replanning queries':<28} {'limit':>6} {'period':>6} {'n':>4} {'median':>7} "
          f"{'p95':>7} {'max':>7} {'cpu med':>7} {'cpu p95':>7} {'hit':>4} {'over [exp]':>10} "
          f" figures: median <= 50 ms, p95 <= period, overrun <= 1 expansion "
          f"[ms; medians of {runs} runs]; then per run planned/kept(re-checked)/braking "
          f"replanning queries")
    for name, scenario, library in cases:
        if before is None:
            trees = {name: [_loop_figures(scenario, library) for _ in range(runs)]}
        else:
            trees = {f"{name} before": [], f"{name} after": []}
            for _ in range(runs):
                for label, tree in zip(trees, (before, ROOT), strict=True):
                    trees[label].append(_loop_in(tree, scenario, library))
        for label, loops in trees.items():
            _issue20_row(label, loops)


def _issue20_row(name: str, loops: list) -> None:
    """One row of :func:`_issue20_table` from its closed loops' figures."""
    limit, period = loops[0]["time_limit_s"], loops[0]["replan_dt"]
    wall = [_median([r[f"replan_ms_{k}"] for r in loops]) for k in ("median", "p95", "max")]
    cpu = [_median([1e3 * float(f(r["cpu_s"][1:])) if len(r["cpu_s"]) > 1 else None
                    for r in loops]) for f in (statistics.median, _p95)]
    over = max((o for r in loops for o in r["overruns"]), default=0.0)
    cells = " ".join("      -" if v is None else f"{v:>7.1f}" for v in (*wall, *cpu))
    verdict = ("-" if wall[0] is None else
               ", ".join(f"{k} {'met' if ok else 'MISSED'}" for k, ok in (
                   ("median", wall[0] <= 50.0), ("p95", wall[1] <= 1e3 * period),
                   ("overrun", over <= 1.0))))
    print(f"{name:<28} {1e3 * limit:>6.0f} {1e3 * period:>6.0f} "
          f"{_median([r['count'] for r in loops]):>4g} {cells} "
          f"{_median([r['hit_limit'] for r in loops]):>4g} {over:>10.2f}  {verdict}  "
          + " ".join(_counts(r) for r in loops), flush=True)


def _p95(values: list) -> float:
    import numpy as np

    return float(np.percentile(values, 95))


def _loop_cases(args, tmp: Path) -> list:
    """The closed loops of ``--shipped`` and ``--dev``, each scenario's value function solved
    into a copy of its library (of the family, for the dev files)."""
    from mplib.library.index import family_member
    from mplib.scenario.load import load_scenario

    cases = []
    if args.shipped:
        for scenario in sorted((ROOT / "mplib" / "data" / "configs" / "scenarios").glob("*.yaml")):
            source = load_scenario(scenario).library_path
            lib = tmp / "shipped" / source.name
            if not lib.exists():
                lib.parent.mkdir(exist_ok=True)
                shutil.copy(source, lib)
            _solve(scenario, lib)
            cases.append((scenario.stem, scenario, lib))
    if args.dev:
        family = tmp / "family"
        shutil.copytree(Path(args.family).parent, family,
                        ignore=shutil.ignore_patterns(".cache", ".*.lock"))
        index = family / Path(args.family).name
        for name in args.dev.split(","):
            scenario = tmp / f"{name}.yaml"
            subprocess.run([MPLIB, "commonroad", "import", str(Path(args.dev_dir) /
                                                              f"{name}.xml"),
                            "--out", str(scenario), "--library", str(index)], check=True,
                           capture_output=True)
            loaded = load_scenario(scenario)
            member = family_member(loaded.library_path, loaded.scenario.mu)[0]
            _solve(scenario, member)
            cases.append((name, scenario, member))
    return cases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--us101", action="store_true", help="also USA_US101-3_3_T-1")
    parser.add_argument("--closed-loop", action="store_true",
                        help="also each scenario's closed loop: its replanning queries")
    parser.add_argument("--loop-runs", type=int, default=3,
                        help="closed loops per scenario and check (with --closed-loop, "
                             "--shipped, --dev)")
    parser.add_argument("--shipped", action="store_true",
                        help="issue 20's figures on every shipped scenario's closed loop")
    parser.add_argument("--dev", default="",
                        help="issue 20's figures on these dev-set files (names, commas)")
    parser.add_argument("--family", default=str(ROOT / "out" / "commonroad_dry" / "index.json"),
                        help="the family index the --dev files are imported against")
    parser.add_argument("--dev-dir", default=str(DEV), help="where the --dev files are")
    parser.add_argument("--figures-only", action="store_true",
                        help="only issue 20's figures (--shipped, --dev)")
    parser.add_argument("--before", type=Path, default=None,
                        help="a tree (e.g. a git archive of main) whose closed loops alternate "
                             "with this tree's in issue 20's figures, each in its own process")
    parser.add_argument("--one-loop", nargs=2, metavar=("SCENARIO", "LIBRARY"),
                        help=argparse.SUPPRESS)  # one loop's figures as JSON (--before)
    args = parser.parse_args()
    if args.one_loop:
        import json

        print(json.dumps(_loop_figures(*(Path(a) for a in args.one_loop))))
        return
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if args.figures_only:
            _issue20_table(_loop_cases(args, tmp), args.loop_runs, args.before)
            return
        cases = []
        lib = tmp / "mu055.h5"
        shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", lib)
        for name in ("overtake", "overtake_window"):
            scenario = ROOT / "tests" / "data" / "timed" / f"{name}.yaml"
            _solve(scenario, lib)
            cases.append((name, scenario, lib))
        if args.us101:
            scenario, lib90 = tmp / "us101.yaml", tmp / "mu090.h5"
            subprocess.run([MPLIB, "commonroad", "import", str(ROOT / "tests" / "data" /
                                                                "commonroad" /
                                                                "USA_US101-3_3_T-1.xml"),
                            "--out", str(scenario), "--library", "paper_car_mu090"],
                           check=True, capture_output=True)
            shutil.copy(ROOT / "libraries" / "paper_car_mu090.h5", lib90)
            _solve(scenario, lib90)
            cases.append(("USA_US101-3_3_T-1", scenario, lib90))
        print(f"{'scenario':<20} {'moving':>6} {'feasible':>8} {'arrival [s]':>11} "
              f"{'expansions':>10} {'time [ms]':>9} {'uncached':>9} {'ratio':>6} {'same':>5} "
              f"{'bound w':>7} {'passes':>6}")
        results = {}
        for name, scenario, library in cases:
            r = results[name] = _measure(scenario, library, args.runs)
            arrival = "-" if r["arrival_s"] is None else f"{r['arrival_s']:.2f}"
            print(f"{name:<20} {r['moving']:>6} {r['feasible']!s:>8} {arrival:>11} "
                  f"{r['expansions']:>10g} {r['time_ms']:>9.1f} {r['uncached_ms']:>9.1f} "
                  f"{r['uncached_ms'] / r['time_ms']:>6.2f} {r['same']!s:>5} "
                  f"{r['weight']!s:>7} {r['passes']:>6}"
                  + (f"  ({r['reason']})" if r["reason"] else ""))
        print(f"\n{'moving check':<20} {'exact [ms]':>10} {'prefilter':>9} {'ratio':>6} "
              f"{'priced':>6} {'exact/node':>10} {'pref/node':>9} {'same':>5}")
        for name, r in results.items():
            print(f"{name:<20} {r['exact_ms']:>10.1f} {r['fast_ms']:>9.1f} "
                  f"{r['exact_ms'] / r['fast_ms']:>6.2f} {r['priced']:>6} "
                  f"{r['exact_ms'] / r['priced']:>10.1f} {r['fast_ms'] / r['priced']:>9.1f} "
                  f"{r['same_exact']!s:>5}")
        if args.closed_loop:
            print(f"\n{'closed loop':<20} {'check':<9} {'limit [ms]':>10} {'queries':>7} "
                  f"{'median':>7} {'p95':>7} {'max':>7} {'hit':>4}  (medians of "
                  f"{args.loop_runs} runs; statuses of the last)")
            for name, scenario, library in cases:
                loops = {True: [], False: []}
                for _ in range(args.loop_runs):
                    for prefilter in (False, True):
                        loops[prefilter].append(_closed_loop(scenario, library, prefilter))
                for prefilter, runs in loops.items():
                    q = runs[-1]
                    ms = [_median([r[f"replan_ms_{k}"] for r in runs])
                          for k in ("median", "p95", "max")]
                    cells = " ".join("      -" if v is None else f"{v:>7.1f}" for v in ms)
                    print(f"{name:<20} {'prefilter' if prefilter else 'exact':<9} "
                          f"{1e3 * q['time_limit_s']:>10.1f} {q['count']:>7} {cells} "
                          f"{_median([r['hit_limit'] for r in runs]):>4g}  "
                          + ", ".join(f"{k} {v}" for k, v in q["statuses"].items() if v))
        if args.shipped or args.dev:
            _issue20_table(_loop_cases(args, tmp), args.loop_runs, args.before)


def _median(values: list) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


if __name__ == "__main__":
    main()
