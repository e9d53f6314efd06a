"""mplib and commonroad-reactive-planner side by side on the CommonRoad scenarios of tests/data.

Run: .venv/bin/python bench/bench_commonroad.py [--library LIB ...] [--out DIR] [--json OUT]
     [--no-mplib] [--no-peer] [--peer-venv DIR] [--peer-timeout S] [--scenario STEM ...]

Both planners' solution files are judged by the same checker, `mplib commonroad check
SCENARIO.xml SOLUTION.xml --json` (commonroad-drivability-checker: collision with every
obstacle over time, the road boundary, enclosure in the lanelets, goal reached). Success is
its verdict (``passed``). For each run: planning time, trajectory length [m] and duration
[s], the smallest clearance to obstacles [m], or why it could not run.

* mplib: a clean function of the CLI: `commonroad import --library`, `solve-dp`, `plan
  --solution` and `simulate --solution` (the closed loop), each solution checked. The
  libraries: by default the shipped CommonRoad family specs built with `mplib build` (in
  ``--out``, cached) and then the shipped `paper_car_mu090`; each scenario takes the first
  whose trims its import accepts. ``--library`` (repeatable) is a shipped library's name, a
  library file or a family's ``index.json``; a copy is used (solve-dp stores its value
  function in the library).
* the peer: bench/peer_reactive_planner.py in its own environment (``--peer-venv``, made on
  demand with commonroad-reactive-planner==2025.1: its commonroad pins clash with ours), as
  released with its example settings; where that does not pass, again with the documented
  setting changes of PEER_SETTINGS, each row labelled. Each run has a timeout (its worker
  processes are killed with it).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "commonroad"
MPLIB = str(Path(sys.executable).parent / "mplib")
PEER_PACKAGE = "commonroad-reactive-planner==2025.1"
PEER_SCRIPT = Path(__file__).with_name("peer_reactive_planner.py")
PEER_SETTINGS = {
    "as released": [],
    "multiproc off": ["--no-multiproc"],
    "multiproc off, horizon 1 s": ["--no-multiproc", "--horizon-s", "1.0"],
}
"""The peer's runs: its example settings, then (only where those do not pass) the
kinematics check in the main process, so that a worker's exception surfaces instead of the
hang, and a horizon half the example's."""
FAMILIES = ("commonroad_highway", "commonroad_urban")
"""The shipped family specs the mplib side builds by default (mplib/data/configs/families)."""
CHECK_KEYS = ("passed", "collision_free", "first_collision_step", "boundary_free", "enclosed",
              "goal_reached", "feasible", "states", "length_m", "duration_s", "min_clearance_m")


def run(cmd: list[str], cwd: Path, timeout_s: float | None = None
        ) -> tuple[int | None, str, str, float]:
    """Run a command in its own process group; on timeout kill the group (exit None)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        return None, out, err, time.perf_counter() - t0
    return proc.returncode, out, err, time.perf_counter() - t0


def mplib(*args: str, cwd: Path) -> tuple[int | None, str, str, float]:
    return run([MPLIB, *args], cwd)


def last_error(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.startswith(("error:", "no feasible"))]
    return lines[-1] if lines else stderr.strip().splitlines()[-1] if stderr.strip() else "?"


def check(xml: Path, solution: Path, work: Path) -> dict:
    """The verdict of `mplib commonroad check` on a solution file."""
    code, out, err, _ = mplib("commonroad", "check", str(xml), str(solution), "--json",
                              cwd=work)
    if code not in (0, 3):
        return {"success": False, "result": f"check failed to run: {last_error(err)}"}
    (verdict,) = json.loads(out)
    row = {k: verdict[k] for k in CHECK_KEYS}
    row["success"] = verdict["passed"]
    return row


def library_copy(library: str, work: Path, stem: str) -> Path:
    """A copy of --library in ``work``: a shipped name or a file, or a family's folder."""
    from mplib.library.index import is_family_index
    from mplib.resources import shipped

    source = shipped("library").get(library, Path(library))
    if is_family_index(source):
        folder = shutil.copytree(Path(source).parent, work / f"{stem}-family")
        return folder / Path(source).name
    target = work / f"{stem}.h5"
    shutil.copy(source, target)
    return target


def bench_mplib(xml: Path, libraries: list[str], work: Path) -> list[dict]:
    """mplib's rows for one scenario, on the first of ``libraries`` the import accepts (its
    speed check); messages name the library as given, not its copy."""
    refusals = []
    for k, library in enumerate(libraries):
        lib = library_copy(library, work, f"{xml.stem}-{k}")
        rows = mplib_rows(xml, lib, library, work)
        for row in rows:
            if "result" in row:
                row["result"] = row["result"].replace(str(lib), library)
        if not rows[0].get("result", "").startswith("import refused"):
            return rows
        refusals.append(rows[0]["result"])
    return [{"planner": "mplib", "setting": "--library " + " | ".join(libraries),
             "scenario": xml.stem, "success": False, "result": "; ".join(refusals)}]


def mplib_rows(xml: Path, lib: Path, library: str, work: Path) -> list[dict]:
    row: dict = {"planner": "mplib", "setting": f"--library {library}", "scenario": xml.stem}
    scenario = work / f"{xml.stem}.yaml"
    code, out, err, _ = mplib("commonroad", "import", str(xml), "--out", str(scenario),
                              "--library", str(lib), "--json", "--force", cwd=work)
    if code != 0:
        return [{**row, "success": False, "result": f"import refused: {last_error(err)}"}]
    code, out, err, secs = mplib("solve-dp", str(scenario), "--library", str(lib), "--json",
                                 cwd=work)
    row["solve_dp_s"] = round(secs, 1)
    if code not in (0, 3):
        return [{**row, "success": False, "result": f"solve-dp failed: {last_error(err)}"}]
    solution = work / f"{xml.stem}_plan.xml"
    code, out, err, _ = mplib("plan", str(scenario), "--library", str(lib), "--json",
                              "--solution", str(solution), cwd=work)
    if code != 0:
        return [{**row, "success": False, "result": f"no plan: {last_error(err)}"}]
    row["query_ms"] = round(json.loads(out)["query_ms"], 2)
    row["planning"] = f"solve-dp {row['solve_dp_s']} s + query {row['query_ms']} ms"
    row.update(check(xml, solution, work))
    closed = {**row, "setting": f"{row['setting']}, simulate (closed loop)"}
    sim = work / f"{xml.stem}_sim.xml"
    code, out, err, secs = mplib("simulate", str(scenario), "--library", str(lib),
                                 "--json", "--solution", str(sim), cwd=work)
    closed["simulate_s"] = round(secs, 1)
    if code not in (0, 4) or not sim.is_file():
        return [row, {**closed, "success": False,
                      "result": f"simulate failed: {last_error(err)}"}]
    return [row, {**closed, **check(xml, sim, work)}]


def build_family(spec: str, out: Path) -> Path:
    """Build a shipped family spec with ``mplib build`` (cached in ``out``); its index."""
    folder = out / spec
    path = ROOT / "mplib" / "data" / "configs" / "families" / f"{spec}.yaml"
    code, _, err, secs = mplib("build", str(path), "--out", str(folder), "--json", cwd=ROOT)
    if code != 0:
        sys.exit(f"mplib build {spec} failed: {last_error(err)}")
    print(f"built {spec} in {secs:.1f} s -> {folder}", file=sys.stderr, flush=True)
    return folder / "index.json"


def peer_python(venv: Path) -> str:
    """The peer environment's Python, made with the peer's package if it is missing."""
    python = venv / "bin" / "python"
    if not python.is_file():
        print(f"making {venv} with {PEER_PACKAGE} (about 2 min)", file=sys.stderr)
        for cmd in ([sys.executable, "-m", "venv", str(venv)],
                    [str(venv / "bin" / "pip"), "install", "--quiet", PEER_PACKAGE]):
            if subprocess.run(cmd, check=False).returncode != 0:
                raise SystemExit(f"error: could not make the peer's environment: "
                                 f"{' '.join(cmd)} failed")
    return str(python)


def bench_peer(python: str, xml: Path, work: Path, timeout_s: float) -> list[dict]:
    rows = []
    for setting, extra in PEER_SETTINGS.items():
        row: dict = {"planner": "commonroad-reactive-planner 2025.1", "setting": setting,
                     "scenario": xml.stem}
        solution = work / f"{xml.stem}_peer_{len(rows)}.xml"
        code, out, err, secs = run([python, str(PEER_SCRIPT), str(xml), "--solution",
                                    str(solution), *extra], work, timeout_s)
        row["wall_s"] = round(secs, 1)
        lines = out.strip().splitlines()
        if code is None:
            worker = [ln for ln in err.splitlines() if "Error" in ln and ":" in ln]
            row.update(success=False, result=f"timeout: no result within {timeout_s:.0f} s "
                       "(killed)" + (f"; a worker raised {worker[-1].strip()}" if worker else ""))
        elif not lines:
            row.update(success=False, result=f"exit {code}, no output: {last_error(err)}")
        else:
            row.update(json.loads(lines[-1]))
            row["planning"] = f"{row.get('planning_s', '?')} s ({row.get('cycles', '?')} cycles)"
            row["result"] = peer_result(row)
            if solution.is_file():
                row.update(check(xml, solution, work))
            else:
                row["success"] = False
        rows.append(row)
        if row["success"]:
            break
    return rows


def peer_result(row: dict) -> str:
    """The peer's own outcome, where it crashed, and the reference-path geometry behind it."""
    text = f"{row['result']} after {row['steps']} steps" if "steps" in row else row["result"]
    if row.get("steps") == 0 and row["result"] == "goal reached":
        text += " (the initial state already meets the goal: a one-state solution)"
    if "where" in row:
        text += f" at {row['where']}"
    g = row.get("diagnosis")
    if g and "crashed" in row["result"]:
        text += (f" (smoothed reference path {g['smoothed_path_m']} m; start s: centre "
                 f"{g['start_centre_s_m']} m, rear axle {g['start_rear_axle_s_m']} m; last "
                 f"rear-axle s {g['last_rear_axle_s_m']} m + horizon reach "
                 f"{g['last_horizon_reach_m']} m)")
    return text


def fmt(value, unit: str = "", digits: int = 2) -> str:
    if value is None:
        return "—"
    return f"{value:.{digits}f}{unit}" if isinstance(value, float) else f"{value}{unit}"


def table(rows: list[dict]) -> str:
    lines = ["| scenario | planner | setting | success | planning time | length | duration "
             "| min clearance | result / why |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        why = r.get("result") or ""
        if "passed" in r and not r["passed"]:
            failed = [k for k in ("collision_free", "boundary_free", "enclosed", "goal_reached")
                      if not r[k]]
            why = "; ".join(filter(None, [why, "fails: " + ", ".join(failed)]))
        lines.append(" | ".join([
            f"| {r['scenario']}", r["planner"], r["setting"], "yes" if r["success"] else "no",
            r.get("planning", "—"), fmt(r.get("length_m"), " m", 1),
            fmt(r.get("duration_s"), " s", 1), fmt(r.get("min_clearance_m"), " m"),
            why.replace("|", "/") + " |"]))
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", action="append",
                        help="shipped library name, library file, or family index.json; "
                        "repeated: each scenario uses the first its import accepts (default: "
                        "the shipped CommonRoad families, built into --out with mplib build, "
                        "then paper_car_mu090)")
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "bench_commonroad",
                        help="where the default families are built (cached: a rerun is "
                        "seconds)")
    parser.add_argument("--json", type=Path, help="write every row to this JSON file")
    parser.add_argument("--no-mplib", action="store_true", help="run the peer only")
    parser.add_argument("--no-peer", action="store_true", help="run mplib only")
    parser.add_argument("--peer-venv", type=Path, default=ROOT / "out" / "peer-venv",
                        help="the peer's own environment (made if missing)")
    parser.add_argument("--peer-timeout", type=float, default=180.0,
                        help="[s] per peer run")
    parser.add_argument("--scenario", nargs="+", help="only these scenario stems")
    args = parser.parse_args()
    xmls = sorted(DATA.glob("*.xml"))
    if args.scenario:
        unknown = set(args.scenario) - {x.stem for x in xmls}
        if unknown:
            parser.error(f"no scenario {', '.join(sorted(unknown))} in {DATA}")
        xmls = [x for x in xmls if x.stem in args.scenario]
    libraries = args.library
    if libraries is None and not args.no_mplib:
        libraries = [str(build_family(spec, args.out)) for spec in FAMILIES] + [
            "paper_car_mu090"]
    python = None if args.no_peer else peer_python(args.peer_venv)
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        for xml in xmls:
            if not args.no_mplib:
                rows += bench_mplib(xml, libraries, Path(tmp))
            if python is not None:
                rows += bench_peer(python, xml, Path(tmp), args.peer_timeout)
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    print(table(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
