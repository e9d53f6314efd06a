"""Figures for `mplib build` (issue 11): a family from scratch, its tasks, the cache, speed-up.

Run: .venv/bin/python bench/bench_build.py [--spec SPEC] [--speedup-spec SPEC] [--out DIR]
     [--speedup-only] [--repeat N]

1. SPEC (default: the shipped configs/families/paper_car.yaml) built from scratch with 2
   workers: wall time, number of tasks, time per maneuver task (one OCP with its duration
   search: every solve it tried) and per trim set, what was left out and why.
2. The same build again, every task cached: wall time of the whole command (target ≤ 2 s).
3. Speed-up from 1 to 2 workers, measured in this one run on --speedup-spec (default: the
   μ = 0.55 member of SPEC only, to keep the bench short): each from scratch (own cache),
   both through the process pool, alternating, --repeat times each (the median is the
   figure); then where the time goes: the 1-worker run's total work and critical path (the
   ideal ratio), and how busy the 2-worker run's workers were.
Every build runs as the user runs it: `mplib build ... --json` in a subprocess.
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

import yaml

from mplib.resources import resolve

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")


def build(spec: Path, out: Path, workers: int) -> tuple[float, dict]:
    t0 = time.perf_counter()
    res = subprocess.run([MPLIB, "build", str(spec), "--out", str(out), "--workers",
                          str(workers), "--json"], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode not in (0, 1):
        sys.exit(f"mplib build failed ({res.returncode}): {res.stderr.strip()[-400:]}")
    return wall, json.loads(res.stdout)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spec", type=Path, default=ROOT / "configs/families/paper_car.yaml")
    ap.add_argument("--speedup-spec", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=None, help="keep the family here")
    ap.add_argument("--speedup-only", action="store_true", help="only step 3")
    ap.add_argument("--repeat", type=int, default=2,
                    help="builds per worker count in step 3 (the median is the figure)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if args.speedup_only:
            speedup(args, tmp)
            return
        out = args.out or tmp / "family"
        if out.exists():
            shutil.rmtree(out)
        wall, data = build(args.spec, out, 2)
        tasks = data["tasks"]
        man = [t["wall_time_s"] for t in tasks if t["kind"] == "maneuver"]
        trims = [t["wall_time_s"] for t in tasks if t["kind"] == "trims"]
        print(f"{args.spec.name} from scratch, 2 workers: {wall:.1f} s wall, {len(tasks)} tasks "
              f"({len(trims)} trim sets, {len(man)} maneuvers), {data['counts']}")
        print(f"  trim set per condition: median {statistics.median(trims):.2f} s, "
              f"max {max(trims):.2f} s")
        print(f"  maneuver task (OCP + duration search): median {statistics.median(man):.2f} s, "
              f"mean {statistics.mean(man):.2f} s, max {max(man):.2f} s, "
              f"sum {sum(man):.1f} s")
        for lib in data["libraries"]:
            durations = [m["duration"] for m in lib["maneuvers"].values()]
            print(f"  mu={lib['mu']}: {len(lib['trims'])} trims, {len(durations)} maneuvers, "
                  f"durations {min(durations):.2f}-{max(durations):.2f} s, cannot leave "
                  f"{lib['cannot_leave'] or 'none'}, cannot reach {lib['cannot_reach'] or 'none'}")
        dps = [t["wall_time_s"] for t in tasks if t["kind"] == "dp"]
        if dps:
            print(f"  DP tasks: {len(dps)}, {min(dps):.2f}-{max(dps):.2f} s, sum {sum(dps):.1f} s")
        for v in data.get("value_functions", []):
            print(f"  value function {v['scenario']} on {v['library']}: {v['status']}, "
                  f"J at the start {v['J_start']} {v['reason'][:120]}")
        for x in data["left_out"]:
            print(f"  left out (mu={x['mu']}) {x['kind']} {x['name']}: {x['reason'][:160]}")
        for t in tasks:
            if t["status"] == "failed":
                print(f"  FAILED {t['name']}: {t['message']}")
        wall_cached, again = build(args.spec, out, 2)
        print(f"cached rerun: {wall_cached:.2f} s wall (whole command), {again['counts']}")
        speedup(args, tmp)


def speedup(args, tmp: Path) -> None:
    small = args.speedup_spec
    if small is None:
        spec = yaml.safe_load(args.spec.read_text())
        spec["mu"] = [0.55]
        # the copy lives elsewhere: name its files absolutely (shipped names stay names)
        spec["vehicle"] = str(resolve(args.spec, spec["vehicle"], "vehicle"))
        spec["scenarios"] = [str(resolve(args.spec, s, "scenario"))
                             for s in spec.get("scenarios", [])
                             if "mu055" in s or "mu090" not in s]
        small = tmp / "speedup.yaml"
        small.write_text(yaml.safe_dump(spec))
    # 1 and 2 workers alternate (so a change of the machine's load hits both alike), each
    # from scratch in its own folder (own cache), both through the process pool
    walls: dict[int, list[float]] = {1: [], 2: []}
    runs: dict[int, list[dict]] = {1: [], 2: []}
    for rep in range(args.repeat):
        for workers in (1, 2):
            before = os.getloadavg()[0]
            wall, data = build(small, tmp / f"w{workers}_{rep}", workers)
            walls[workers].append(wall)
            runs[workers].append(data)
            print(f"  {workers} worker(s), run {rep + 1}: {wall:.1f} s wall, "
                  f"{sum(t['wall_time_s'] for t in data['tasks']):.1f} s of tasks, load "
                  f"{before:.2f} -> {os.getloadavg()[0]:.2f} (1-min average)", flush=True)
    w1, w2 = statistics.median(walls[1]), statistics.median(walls[2])
    print(f"speed-up on {len(runs[1][0]['tasks'])} tasks ({small.name}), median of "
          f"{args.repeat}: 1 worker {w1:.1f} s, 2 workers {w2:.1f} s: {w1 / w2:.2f}x")
    timeline(runs[1][0]["tasks"], runs[2][0]["tasks"], runs[2][0]["wall_time_s"])


def timeline(serial: list[dict], parallel: list[dict], wall: float) -> None:
    """Where the time goes: the work and critical path of the 1-worker run's tasks (so the
    ideal ratio), and how busy the 2 workers of the 2-worker run were."""
    def longest(tasks, kind, mu):
        return max((t["wall_time_s"] for t in tasks if t["kind"] == kind
                    and t["name"].endswith(f"mu={mu}")), default=0.0)

    total = sum(t["wall_time_s"] for t in serial)
    mus = {t["name"].rsplit("mu=", 1)[1] for t in serial if t["kind"] == "trims"}
    # trim set -> one maneuver -> (the library) -> one DP, per member
    path = max(sum(longest(serial, k, mu) for k in ("trims", "maneuver", "dp")) for mu in mus)
    print(f"  1-worker tasks: total work {total:.1f} s, critical path {path:.1f} s "
          f"(trims + longest maneuver + longest DP of a member): ideal ratio "
          f"{total / max(total / 2, path):.2f}x")
    busy = sum(t["finished_s"] - t["started_s"] for t in parallel)
    first = min(t["started_s"] for t in parallel)
    last_maneuver = max(t["finished_s"] for t in parallel if t["kind"] == "maneuver")
    dps = [t for t in parallel if t["kind"] == "dp"]
    print(f"  2-worker run: {wall:.1f} s in the build, workers busy {busy / (2 * wall):.0%}; "
          f"first task handed out at {first:.2f} s, last maneuver landed at "
          f"{last_maneuver:.1f} s" + (f", DPs from {min(t['started_s'] for t in dps):.1f} s "
                                      f"to {max(t['finished_s'] for t in dps):.1f} s"
                                      if dps else ""))


if __name__ == "__main__":
    main()
