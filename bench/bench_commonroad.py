"""mplib on the CommonRoad scenarios of tests/data/commonroad, and the peer planner beside it.

Run: .venv/bin/python bench/bench_commonroad.py [--library paper_car_mu090] [--no-plan]

For each scenario: `mplib commonroad import` (with the library's speed check); where it
imports with the library, `mplib solve-dp`, `mplib plan --solution` and `mplib commonroad
check`, printing success (collision, road and goal checks passed), planning time, trajectory
length and duration, and the smallest clearance. Where a step cannot run, the line says why.

A skeleton (issue 14, part 4): what cannot run yet is
* scenarios whose speeds the shipped libraries do not cover (the tutorials at 22 m/s, the A9
  at 28 m/s) until `mplib build` makes libraries over many speeds;
* the time-aware planning with moving obstacles (the planner ignores them today, so a
  solution may collide with a moving car, and the checker says so);
* the peer, commonroad-reactive-planner, runs through bench/peer_reactive_planner.py in an
  environment of its own (``--peer-python``); its solutions are not yet put through
  `mplib commonroad check`, and its result is what its own loop reports (goal reached, no
  trajectory, a crash with where it happened, or a timeout).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "commonroad"
MPLIB = str(Path(sys.executable).parent / "mplib")


def run(*args: str, cwd: Path) -> tuple[int, str, str, float]:
    t0 = time.perf_counter()
    proc = subprocess.run([MPLIB, *args], cwd=cwd, capture_output=True, text=True, check=False)
    return proc.returncode, proc.stdout, proc.stderr, time.perf_counter() - t0


def last_error(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.startswith(("error:", "no feasible"))]
    return lines[-1] if lines else stderr.strip().splitlines()[-1] if stderr.strip() else "?"


def bench_mplib(xml: Path, library: str, plan: bool, work: Path) -> dict:
    row: dict = {"scenario": xml.stem}
    scenario = work / f"{xml.stem}.yaml"
    code, out, err, secs = run("commonroad", "import", str(xml), "--out", str(scenario),
                               "--library", library, "--json", "--force", cwd=work)
    row["import_s"] = round(secs, 2)
    if code != 0:
        row["result"] = f"import refused: {last_error(err)}"
        code, out, err, _ = run("commonroad", "import", str(xml), "--out", str(scenario),
                                "--json", "--force", cwd=work)
        row["without_library"] = "imports" if code == 0 else last_error(err)
        return row
    row["speeds_needed"] = json.loads(out)["speeds_needed"]
    if not plan:
        row["result"] = "imported (planning skipped: --no-plan)"
        return row
    lib = work / f"{xml.stem}.h5"
    from mplib.resources import shipped

    shutil.copy(shipped("library").get(library, Path(library)), lib)
    code, out, err, secs = run("solve-dp", str(scenario), "--library", str(lib), "--json",
                               cwd=work)
    row["solve_dp_s"] = round(secs, 1)
    if code not in (0, 3):
        row["result"] = f"solve-dp failed: {last_error(err)}"
        return row
    solution = work / f"{xml.stem}_solution.xml"
    code, out, err, secs = run("plan", str(scenario), "--library", str(lib), "--json",
                               "--solution", str(solution), cwd=work)
    if code != 0:
        row["result"] = f"no plan: {last_error(err)}"
        return row
    row["plan_ms"] = round(json.loads(out)["query_ms"], 2)
    code, out, err, _ = run("commonroad", "check", str(xml), str(solution), "--json", cwd=work)
    if code not in (0, 3):
        row["result"] = f"check failed to run: {last_error(err)}"
        return row
    (check,) = json.loads(out)
    row.update({k: check[k] for k in ("passed", "collision_free", "boundary_free", "enclosed",
                                      "goal_reached", "feasible", "length_m", "duration_s",
                                      "min_clearance_m")})
    row["result"] = "passed" if check["passed"] else "checked: failed"
    return row


def run_peer(python: str | None, xml: Path, timeout_s: float) -> dict:
    """The peer on one scenario, through bench/peer_reactive_planner.py in its own Python."""
    if python is None:
        if importlib.util.find_spec("commonroad_rp") is None:
            return {"result": "commonroad-reactive-planner not installed here; give the Python "
                              "of an environment that has it with --peer-python"}
        python = sys.executable
    script = Path(__file__).with_name("peer_reactive_planner.py")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([python, str(script), str(xml)], capture_output=True, text=True,
                              timeout=timeout_s, check=False)
    except subprocess.TimeoutExpired:
        return {"result": f"no result within {timeout_s:.0f} s (killed)"}
    lines = proc.stdout.strip().splitlines()
    row = json.loads(lines[-1]) if lines else {"result": f"exit {proc.returncode}, no output"}
    row["wall_s"] = round(time.perf_counter() - t0, 1)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", default="paper_car_mu090")
    parser.add_argument("--no-plan", action="store_true", help="import only")
    parser.add_argument("--peer-python", help="Python of an environment with "
                        "commonroad-reactive-planner (it pins its own commonroad packages)")
    parser.add_argument("--peer-timeout", type=float, default=300.0, help="[s] per scenario")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for xml in sorted(DATA.glob("*.xml")):
            row = bench_mplib(xml, args.library, not args.no_plan, Path(tmp))
            print(json.dumps({"planner": "mplib", **row}))
            peer = run_peer(args.peer_python, xml, args.peer_timeout)
            print(json.dumps({"planner": "commonroad-reactive-planner", "scenario": xml.stem,
                              **peer}))


if __name__ == "__main__":
    main()
