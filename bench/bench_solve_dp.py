"""solve-dp on CommonRoad scenarios (issue 20): seconds per stage, peak memory, before / after.

The scenarios: the five of ``/work/shared/commonroad/`` (or ``--shared``) and those of its
``dev/`` folder that the shipped CommonRoad families accept (``mplib commonroad import FILE
--library out/.../index.json``, the first family that takes it). The families are built
once with ``mplib build`` into ``--out`` and reused (bench/bench_commonroad.py's cache).

Each solve runs in its own process (``--worker``), which reports the stage times solve-dp
records (import, rasters, transitions, sweeps, write), its peak resident memory
(``resource.getrusage(RUSAGE_SELF).ru_maxrss``) and its CPU time (user + system: on a
machine shared with other jobs it moves far less with the load than the wall time, so the
CPU ratio is printed too). ``--runs`` solves per scenario (median
printed). ``--before TREE`` also solves with the mplib of another source tree (e.g. a
worktree at the commit before this work) in the same run, alternating with ours, and prints
the ratio of the medians; ``--reference`` solves with ``solve_dp(reference=True)`` (today's
brute-force rasters and target test) as the peer instead. ``--problem-only`` times only the
problem and its target cells (the stages the target test and the raster change).

``--library INDEX`` solves every scenario on that family (e.g. the general CommonRoad
family ``out/commonroad_dry/index.json``) instead of building the shipped ones.

Command: ``.venv/bin/python bench/bench_solve_dp.py [--runs N] [--only STEM ...]
[--before TREE | --reference] [--problem-only] [--library INDEX] [--identical] [--sequence]``.
``--sequence`` solves the scenarios one after the other into one copy of the family (as a
whole-folder run does) and prints each solve's write stage, wall and CPU, and the member's
size (with ``--before``, for both trees, each in its own process).
``--identical`` solves each DP twice, with the rasters measured only near the road (as
solve-dp does, ``mplib.planning.fields.measured_reach``) and on the whole bounding box, and
prints whether J and the best actions are equal to the bit.
Targets: median ≤ 5 s, max ≤ 30 s, ≤ 1 GiB per scenario.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_commonroad import build_family  # the same cached family build

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")
FAMILIES = ("commonroad_highway", "commonroad_urban")
STAGES = ("import", "rasters", "transitions", "sweeps", "write")
TARGET_MEDIAN_S, TARGET_MAX_S, TARGET_PEAK_MIB = 5.0, 30.0, 1024.0


def write_cpu_meter() -> list[float]:
    """Count the CPU time (user + system of this process, ``time.process_time``) of every
    ``ValueFunctionRecord.write`` from now on, in the list returned: the write stage's CPU,
    for this tree and a ``--before`` tree alike (both store through that method)."""
    from mplib.library.value_function import ValueFunctionRecord

    spent: list[float] = []
    write = ValueFunctionRecord.write

    def metered(self, *args, **kwargs):
        t0 = time.process_time()
        try:
            return write(self, *args, **kwargs)
        finally:
            spent.append(time.process_time() - t0)

    ValueFunctionRecord.write = metered  # type: ignore[method-assign]
    return spent


def worker(scenario: str, index: str, reference: bool, problem_only: bool) -> None:
    """Solve one scenario on a copy of its family and print the figures as JSON."""
    import resource

    t0 = time.perf_counter()
    if problem_only:
        problem_worker(scenario, index, reference)
        return
    from mplib.pipeline import solve_dp

    write_cpu = write_cpu_meter()
    with tempfile.TemporaryDirectory() as tmp:
        family = Path(tmp) / "family"
        shutil.copytree(Path(index).parent, family, ignore=shutil.ignore_patterns(".cache"))
        kwargs = {"reference": True} if reference else {}
        build = solve_dp(scenario, family / "index.json", **kwargs)
    stages = getattr(build, "stage_times", None) or {}
    usage = resource.getrusage(resource.RUSAGE_SELF)
    x, y = build.problem.x, build.problem.y
    print(json.dumps({"wall_s": time.perf_counter() - t0, "stages": stages,
                      "solve_s": build.value.wall_time, "cpu_s": usage.ru_utime + usage.ru_stime,
                      "write_cpu_s": sum(write_cpu),
                      "peak_mib": usage.ru_maxrss / 1024, "states": int(build.value.J.size),
                      "grid": [float(x[1] - x[0]) if x.size > 1 else 0.0, x.size, y.size],
                      "iterations": build.value.iterations}))


def sequence_worker(index: str, scenarios: list[str]) -> None:
    """Solve ``scenarios`` one after the other into ONE copy of the family (as a whole-folder
    run does) and print, per solve, the write stage's wall time (solve-dp's own
    ``stage_times["write"]``) and CPU time, and the member's size after it, as JSON."""
    from mplib.library.index import family_member
    from mplib.pipeline import solve_dp
    from mplib.scenario.load import load_scenario

    write_cpu = write_cpu_meter()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        family = Path(tmp) / "family"
        shutil.copytree(Path(index).parent, family, ignore=shutil.ignore_patterns(".cache"))
        for scenario in scenarios:
            build = solve_dp(scenario, family / "index.json")
            member, _ = family_member(family / "index.json", load_scenario(scenario).scenario.mu)
            rows.append({"scenario": Path(scenario).stem,
                         "write_s": build.stage_times["write"], "write_cpu_s": write_cpu[-1],
                         "member_mib": member.stat().st_size / 2**20})
    print(json.dumps({"solves": rows}))


def sequence(scenarios: list[tuple[str, Path, Path]], before: Path | None) -> list[dict]:
    """``--sequence``: the solves of ``scenarios`` in turn into one library, with this tree
    and (if given) the ``--before`` tree, each in its own process; prints the write stage of
    each solve and the last's against the first's."""
    index = scenarios[0][2]
    paths = [str(p) for _, p, i in scenarios if i == index]
    runs = {}
    for label, tree in [("ours", None), *([("before", before)] if before else [])]:
        done = subprocess.run([sys.executable, __file__, "--sequence-worker", str(index),
                               *paths], env=dict(os.environ, PYTHONPATH=str(tree or ROOT)),
                              capture_output=True, text=True)
        if done.returncode != 0:
            print(f"{label}: failed: {(done.stderr.strip().splitlines() or ['?'])[-1]}")
            continue
        runs[label] = json.loads(done.stdout.strip().splitlines()[-1])["solves"]
    print(f"{'solve':>5} {'scenario':24} " + " ".join(
        f"{label + ' write s':>14} {'cpu s':>6} {'member MiB':>10}" for label in runs))
    for i in range(len(paths)):
        cells = [f"{r[i]['write_s']:14.3f} {r[i]['write_cpu_s']:6.3f} {r[i]['member_mib']:10.0f}"
                 for r in runs.values()]
        print(f"{i + 1:5} {next(iter(runs.values()))[i]['scenario']:24} " + " ".join(cells))
    for label, r in runs.items():
        print(f"{label}: write of solve {len(r)} / solve 1: wall {r[-1]['write_s']:.3f} / "
              f"{r[0]['write_s']:.3f} s, CPU {r[-1]['write_cpu_s']:.3f} / "
              f"{r[0]['write_cpu_s']:.3f} s")
    return [{"sequence": runs}]


def problem_worker(scenario: str, index: str, reference: bool) -> None:
    """Build the problem (rasters, drivable area, target check) and its target cells: the
    stages the fast target test and the tiled raster change."""
    import resource

    from mplib.library import read_library
    from mplib.library.index import family_member
    try:
        from mplib.planning.problem import value_problem
        from mplib.scenario.load import load_scenario
    except ImportError:  # a --before tree older than issue 19's layout
        from mplib.planning.scenario import load_scenario

        from mplib.pipeline import value_problem

    loaded = load_scenario(scenario)
    lib = read_library(family_member(index, loaded.scenario.mu)[0])
    t0, cpu0 = time.perf_counter(), time.process_time()
    value_problem(lib, loaded, reference=reference).target_cells()
    wall = time.perf_counter() - t0
    print(json.dumps({"wall_s": wall, "stages": {"rasters": wall}, "solve_s": 0.0,
                      "cpu_s": time.process_time() - cpu0,
                      "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))


def identical_worker(scenario: str, index: str) -> None:
    """Solve one scenario's DP with the rasters measured only near the road (solve-dp's) and
    on the whole bounding box, and print whether J and the best actions are equal to the
    bit (np.array_equal), with each raster's CPU time, as JSON."""
    from mplib.library import read_library
    from mplib.library.index import family_member
    from mplib.planning import problem as problem_module
    from mplib.planning.dp import solve as dp_solve
    from mplib.scenario.load import load_scenario

    loaded = load_scenario(scenario)
    lib = read_library(family_member(index, loaded.scenario.mu)[0], value_functions=())
    rasterise, solved, cpu = problem_module.rasterise, [], []

    def timed(*args, **kwargs):
        t0 = time.process_time()
        fields = rasterise(*args, **kwargs)
        cpu.append(time.process_time() - t0)
        return fields

    problem_module.rasterise = timed
    road_only = problem_module.value_problem(lib, loaded)
    # the whole box: no tile is farther off the road than infinity
    problem_module.measured_reach = lambda offsets, step: float("inf")
    whole = problem_module.value_problem(lib, loaded)
    for problem in (road_only, whole):
        solved.append(dp_solve(problem))
    (a, b), data = solved, road_only.costs.fields.data
    print(json.dumps({
        "J": bool(np.array_equal(a.J, b.J)),
        "best_action": bool(np.array_equal(a.best_action, b.best_action)),
        "finite_states": int(np.isfinite(a.J).sum()), "states": int(a.J.size),
        "unmeasured_share": float(np.isnan(data[1]).mean()),
        "rasters_cpu_s": cpu}))


def run_worker(flag: str, *args) -> dict | str:
    """Run this script with a worker ``flag`` and ``args`` in its own process, with this
    tree's mplib: its JSON line, or the last line of its error."""
    done = subprocess.run([sys.executable, __file__, flag, *map(str, args)],
                          capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))
    if done.returncode != 0:
        return (done.stderr.strip().splitlines() or ["?"])[-1]
    return json.loads(done.stdout.strip().splitlines()[-1])


def identical(scenarios: list[tuple[str, Path, Path]]) -> None:
    """Print, per scenario, whether the DP on rasters measured near the road equals the
    DP on the whole box (``--identical``)."""
    print(f"{'scenario':24} {'J equal':>8} {'best equal':>10} {'finite/states':>22} "
          f"{'unmeasured':>10} {'raster cpu s road/box':>22}")
    for stem, scenario, index in scenarios:
        r = run_worker("--identical-worker", scenario, index)
        if isinstance(r, str):
            print(f"{stem:24} failed: {r[:90]}", flush=True)
            continue
        road, box = r["rasters_cpu_s"]
        print(f"{stem:24} {r['J']!s:>8} {r['best_action']!s:>10} "
              f"{r['finite_states']:>10,}/{r['states']:<11,} {r['unmeasured_share']:10.0%} "
              f"{road:10.2f}/{box:<11.2f}", flush=True)


def estimate_worker(xml: str, index: str, budget: float) -> None:
    """The import's work estimate beside the real counts of the problem solve-dp builds
    (free cells, free non-target cells × the actions summed over the trims: the placements
    the transitions stage makes), as JSON; no transitions are placed."""
    import resource

    from mplib.adapters.commonroad import load_commonroad
    from mplib.library import read_library
    from mplib.library.index import family_member
    from mplib.planning.dp import free_cells
    from mplib.planning.problem import is_static, value_problem

    t0 = time.process_time()
    loaded, result = load_commonroad(xml, library_path=Path(index), dp_budget_s=budget)
    import_cpu = time.process_time() - t0
    lib = read_library(family_member(index, loaded.scenario.mu)[0], value_functions=())
    problem = value_problem(lib, loaded)
    free = free_cells(problem).ravel()
    starts = int((free & ~problem.target_cells()).sum())
    n_actions = sum(len(problem.actions[q]) for q in problem.trims)
    solves = 1 if all(is_static(o) for o in loaded.scenario.world.obstacles.items) else 2
    work = result.work
    print(json.dumps({
        "step_m": work.step_m, "import_cpu_s": import_cpu,
        "columns": [work.columns, problem.indexed_area.n_columns],
        "free_cells": [work.free_cells, int(free.sum())],
        "placements": [work.placements, solves * starts * n_actions],
        "estimate_s": work.seconds, "estimate_mib": work.memory_bytes / 2**20,
        "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))


def estimates(files: list[Path], index: Path, budget: float) -> None:
    """Print the import's estimate against the real counts per scenario (``--estimate``)."""
    print(f"{'scenario':24} {'step':>5} {'columns est/real':>17} {'free est/real':>17} "
          f"{'placements est/real':>23} {'ratio':>6} {'est s':>6} {'est MiB':>8}")
    for xml in files:
        r = run_worker("--estimate-worker", xml, index, budget)
        if isinstance(r, str):
            print(f"{xml.stem:24} failed: {r[:90]}", flush=True)
            continue
        (ce, cr), (fe, fr), (pe, pr) = r["columns"], r["free_cells"], r["placements"]
        print(f"{xml.stem:24} {r['step_m']:5g} {ce:8,} {cr:8,} {fe:8,} {fr:8,} {pe:11,} "
              f"{pr:11,} {pe / max(pr, 1):6.2f} {r['estimate_s']:6.1f} {r['estimate_mib']:8.0f}",
              flush=True)


def import_all(files: list[Path], indexes: list[Path], folder: Path, budget: float | None = None
               ) -> list[tuple[str, Path, Path]]:
    """(stem, scenario YAML, family index) of each file a family accepts (imported with
    ``--dp-budget-s budget`` if given); the others are printed with the reason, and the
    grid step of each that the import coarsened."""
    out = []
    for xml in files:
        yaml_path = folder / f"{xml.stem}.yaml"
        reason = "?"
        for index in indexes:
            done = subprocess.run([MPLIB, "commonroad", "import", str(xml), "--out",
                                   str(yaml_path), "--library", str(index), "--force",
                                   *([] if budget is None else ["--dp-budget-s", str(budget)])],
                                  capture_output=True, text=True)
            if done.returncode == 0:
                out.append((xml.stem, yaml_path, index))
                coarse = [n for n in (done.stdout + done.stderr).splitlines()
                          if "position step" in n]
                if coarse:
                    print(f"  {xml.stem}: {coarse[0].removeprefix('note: ')}", flush=True)
                break
            reason = (done.stderr.strip().splitlines() or ["?"])[-1]
        else:
            print(f"  {xml.stem}: not accepted ({reason[:110]})", flush=True)
    return out


def solve(scenario: Path, index: Path, tree: Path | None, reference: bool,
          problem_only: bool) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree or ROOT))
    cmd = [sys.executable, __file__, "--worker", str(scenario), str(index)]
    cmd += ["--reference"] if reference else []
    cmd += ["--problem-only"] if problem_only else []
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        return {"error": (done.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--shared", type=Path, default=Path("/work/shared/commonroad"))
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "bench_commonroad")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--only", nargs="*", help="scenario stems to run")
    peer = parser.add_mutually_exclusive_group()
    peer.add_argument("--before", type=Path, help="source tree of the mplib to compare with")
    peer.add_argument("--reference", action="store_true",
                      help="compare with solve_dp(reference=True)")
    parser.add_argument("--problem-only", action="store_true",
                        help="time only the problem and its target cells (with --reference: "
                        "the stages the fast target test and the tiled raster change)")
    parser.add_argument("--library", type=Path,
                        help="family index.json to solve on (default: build the shipped ones)")
    parser.add_argument("--json", type=Path, help="write every run here")
    parser.add_argument("--estimate", action="store_true",
                        help="print the import's work estimate against the real counts of "
                        "free cells and placements (needs --library; solves nothing)")
    parser.add_argument("--dp-budget-s", type=float,
                        help="the import's --dp-budget-s (default: the import's; with "
                        "--estimate: inf, the full grid)")
    parser.add_argument("--identical", action="store_true",
                        help="solve each DP with the rasters measured near the road and on "
                        "the whole box, and print whether J and the best actions are equal "
                        "(np.array_equal); times nothing else")
    parser.add_argument("--sequence", action="store_true",
                        help="solve the scenarios in turn into one copy of the family and "
                        "print each solve's write stage (with --before: both trees)")
    parser.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--sequence-worker", nargs="+", help=argparse.SUPPRESS)
    parser.add_argument("--identical-worker", nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--estimate-worker", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(*args.worker, args.reference, args.problem_only)
        return
    if args.identical_worker:
        identical_worker(*args.identical_worker)
        return
    if args.sequence_worker:
        sequence_worker(args.sequence_worker[0], args.sequence_worker[1:])
        return
    if args.estimate_worker:
        estimate_worker(args.estimate_worker[0], args.estimate_worker[1],
                        float(args.estimate_worker[2]))
        return
    indexes = ([args.library] if args.library
               else [build_family(spec, args.out) for spec in FAMILIES])
    files = sorted(args.shared.glob("*.xml")) + sorted((args.shared / "dev").glob("*.xml"))
    if args.only:
        files = [f for f in files if f.stem in args.only]
    if args.estimate:
        if not args.library:
            parser.error("--estimate needs --library")
        estimates(files, args.library,
                  float("inf") if args.dp_budget_s is None else args.dp_budget_s)
        return
    folder = Path(tempfile.mkdtemp(prefix="bench_solve_dp_"))
    scenarios = import_all(files, indexes, folder, args.dp_budget_s)
    if args.identical:
        identical(scenarios)
        return
    if args.sequence:
        records = sequence(scenarios, args.before)
        if args.json:
            args.json.write_text(json.dumps(records, indent=2))
        return
    peer_label = ("before" if args.before else "reference") if (
        args.before or args.reference) else None
    rows, records = [], []
    header = f"{'scenario':24} {'median s':>9} {'max s':>7} {'peak MiB':>9}  " + " ".join(
        f"{s:>11}" for s in STAGES) + f" {'cpu s':>7} {'write cpu':>9}"
    print(header + (f"  {peer_label + ' s':>10} {'ratio':>6} {'cpu ratio':>9}" if peer_label
                    else ""))
    for stem, scenario, index in scenarios:
        ours, theirs = [], []
        for _ in range(args.runs):
            ours.append(solve(scenario, index, None, False, args.problem_only))
            if peer_label:
                theirs.append(solve(scenario, index, args.before, args.reference,
                                    args.problem_only))
        records.append({"scenario": stem, "library": str(index), "runs": ours,
                        peer_label or "peer": theirs})
        good = [r for r in ours if "error" not in r]
        if not good:
            print(f"{stem:24} failed: {ours[0]['error'][:100]}", flush=True)
            continue
        wall = [r["wall_s"] for r in good]
        med = statistics.median(wall)
        stages = {s: statistics.median(r["stages"].get(s, 0.0) for r in good) for s in STAGES}
        peak = max(r["peak_mib"] for r in good)
        rows.append((med, max(wall), peak))
        cpu = statistics.median(r["cpu_s"] for r in good)
        line = (f"{stem:24} {med:9.2f} {max(wall):7.2f} {peak:9.0f}  "
                + " ".join(f"{stages[s]:11.2f}" for s in STAGES) + f" {cpu:7.2f}"
                + f" {_write_cpu(good):9.3f}")
        if "states" in good[0]:  # the grid solved: step [m], nx × ny, states, sweeps
            step, nx, ny = good[0]["grid"]
            line += (f"  {step:g} m {nx}x{ny}, {good[0]['states']:,} states, "
                     f"{good[0]['iterations']} sweeps")
        peer = [r for r in theirs if "error" not in r]
        if peer:
            done = statistics.median(r["wall_s"] for r in peer)
            peer_cpu = statistics.median(r["cpu_s"] for r in peer)
            line += f"  {done:10.2f} {done / med:6.1f}x {peer_cpu / cpu:8.1f}x"
            # the peer's stages under ours, to see which stage moved
            line += f"\n{'  ' + peer_label:24} {done:9.2f} {max(r['wall_s'] for r in peer):7.2f} "
            line += f"{max(r['peak_mib'] for r in peer):9.0f}  " + " ".join(
                f"{statistics.median(r['stages'].get(s, 0.0) for r in peer):11.2f}"
                for s in STAGES) + f" {peer_cpu:7.2f} {_write_cpu(peer):9.3f}"
        print(line, flush=True)
    if rows:
        medians = [r[0] for r in rows]
        print(f"\n{len(rows)} scenarios: median of medians {statistics.median(medians):.2f} s "
              f"(target ≤ {TARGET_MEDIAN_S} s), max {max(r[1] for r in rows):.2f} s (target ≤ "
              f"{TARGET_MAX_S} s), peak {max(r[2] for r in rows):.0f} MiB (target ≤ "
              f"{TARGET_PEAK_MIB:.0f} MiB); {os.cpu_count()} cores, load "
              f"{os.getloadavg()[0]:.1f}")
    if args.json:
        args.json.write_text(json.dumps(records, indent=2))


def _write_cpu(runs: list[dict]) -> float:
    """The median CPU time of the write stage over ``runs`` [s] (NaN if none records it)."""
    spent = [r["write_cpu_s"] for r in runs if "write_cpu_s" in r]
    return statistics.median(spent) if spent else float("nan")


if __name__ == "__main__":
    main()
