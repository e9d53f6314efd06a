"""mplib and commonroad-reactive-planner side by side on a folder of CommonRoad scenarios.

Run: .venv/bin/python bench/bench_commonroad.py [FOLDER_OR_FILE ...] [--library LIB]
     [--workers N] [--time-limit S] [--out DIR] [--json OUT] [--no-mplib] [--no-peer]
     [--peer-venv DIR] [--peer-timeout S] [--peer-setting NAME ...] [--scenario STEM ...]

The dev set: ``bench/bench_commonroad.py ../shared/commonroad/dev`` (default: the five
scenarios of tests/data/commonroad).

* mplib: one command for the whole folder, ``mplib commonroad solve FILES --library COPY
  --out TMP --workers N --json`` (import, solve-dp, plan, the solution, the drivability
  checker, per planning problem), on a fresh copy of the library and an empty output folder,
  so nothing comes from an earlier run's caches. The library: by default the general family
  ``commonroad_dry`` built with ``mplib build`` into ``--out`` (cached there: a rerun builds
  nothing). Its time per scenario is the task's import + solve-dp + plan + solution writing
  (the check is left out, as it is for the peer). ``--workers 1`` (the default) runs the
  tasks one at a time, as the peer runs.
* the peer: bench/peer_reactive_planner.py in its own environment (``--peer-venv``, made on
  demand with commonroad-reactive-planner==2025.1: its commonroad pins clash with ours), as
  released with its example settings; where that does not pass, again with the documented
  setting changes of PEER_SETTINGS (``--peer-setting`` picks some), each row labelled. Each
  run has a timeout (its worker processes are killed with it). Its time is the wall time of
  the run that the table shows.

Both planners' solutions are judged by the same checker code (mplib's, `mplib commonroad
check --json` for the peer's files, inside `commonroad solve` for mplib's): collision with
every obstacle over time, the road boundary, enclosure in the lanelets, the goal, kinematic
feasibility and the checker's valid_solution where this mplib reports them. Printed: both
success rates, and per scenario both verdicts (or why not), both times and the ratio
mplib/peer.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import statistics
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
FAMILY = "commonroad_dry"
"""The shipped family spec the mplib side builds by default (mplib/data/configs/families)."""
CHECK_KEYS = ("passed", "collision_free", "first_collision_step", "boundary_free", "enclosed",
              "goal_reached", "feasible", "valid_solution", "states", "length_m", "duration_s",
              "min_clearance_m")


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
    row = {k: verdict.get(k) for k in CHECK_KEYS}
    row["success"] = verdict["passed"]
    return row


def library_copy(library: str, work: Path) -> Path:
    """A copy of --library in ``work``: a shipped name or a file, or a family's folder."""
    from mplib.library.index import is_family_index
    from mplib.library.schema import value_function_folder
    from mplib.resources import shipped

    source = shipped("library").get(library, Path(library))
    if is_family_index(source):
        folder = shutil.copytree(Path(source).parent, work / "library",
                                 ignore=shutil.ignore_patterns(".cache"))
        return folder / Path(source).name
    target = work / Path(source).name
    shutil.copy(source, target)
    if value_function_folder(source).is_dir():  # its value functions, beside it
        shutil.copytree(value_function_folder(source), value_function_folder(target))
    return target


def bench_mplib(xmls: list[Path], library: str, work: Path, workers: int,
                time_limit: float | None) -> tuple[dict[str, dict], float]:
    """mplib's row per scenario (its first planning problem's), and the command's wall
    time [s]."""
    lib = library_copy(library, work)
    extra = ["--time-limit", str(time_limit)] if time_limit else []
    code, out, err, secs = mplib("commonroad", "solve", *map(str, xmls), "--library", str(lib),
                                 "--out", str(work / "mplib"), "--workers", str(workers),
                                 "--json", *extra, cwd=work)
    if code != 0:
        sys.exit(f"mplib commonroad solve failed: {last_error(err)}")
    rows: dict[str, dict] = {}
    for r in json.loads(out)["rows"]:
        r["reason"] = r["reason"].replace(str(lib), library)
        r["time_s"] = round(sum(r.get(f"{s}_s") or 0.0 for s in MPLIB_STAGES), 2)
        rows.setdefault(r["scenario"], r)
    return rows, secs


MPLIB_STAGES = ("import", "solve_dp", "plan", "solution")
"""The stages of a ``commonroad solve`` task that make mplib's time (the check is not)."""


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


def bench_peer(python: str, xml: Path, work: Path, timeout_s: float,
               settings: list[str]) -> list[dict]:
    rows = []
    for setting in settings:
        extra = PEER_SETTINGS[setting]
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


def mplib_verdict(r: dict | None) -> str:
    if r is None:
        return "—"
    return "verified" if r["verified"] else f"no: {r['stage']}: {r['reason']}"


def peer_verdict(r: dict | None) -> str:
    if r is None:
        return "—"
    if r["success"]:
        return f"verified ({r['setting']})"
    failed = [k for k in ("collision_free", "boundary_free", "enclosed", "goal_reached",
                          "feasible", "valid_solution") if r.get(k) is False]
    why = "; ".join(filter(None, [r.get("result"), "fails: " + ", ".join(failed)
                                  if failed else ""]))
    return f"no ({r['setting']}): {why}"


def table(stems: list[str], ours: dict[str, dict], peers: dict[str, dict]) -> str:
    lines = ["| scenario | mplib | mplib time [s] | solve-dp [s] | solve-dp peak [MiB] | peer "
             "| peer time [s] | mplib/peer |", "|---|---|---|---|---|---|---|---|"]
    for stem in stems:
        m, p = ours.get(stem), peers.get(stem)
        tm, tp = (m or {}).get("time_s"), (p or {}).get("wall_s")
        ratio = f"{tm / tp:.2f}" if tm and tp else "—"
        lines.append(" | ".join([
            f"| {stem}", mplib_verdict(m).replace("|", "/"), fmt(tm),
            fmt((m or {}).get("solve_dp_s")), fmt((m or {}).get("solve_dp_peak_mib"), digits=0),
            peer_verdict(p).replace("|", "/"), fmt(tp), ratio + " |"]))
    return "\n".join(lines)


def figures(ours: dict[str, dict], peers: dict[str, dict]) -> list[str]:
    """Issue 20's figures over the rows: solve-dp's median and max [s] and its peak memory
    [MiB] where it ran, and the median ratio mplib/peer over the scenarios both verify."""
    solves = [r["solve_dp_s"] for r in ours.values()
              if r.get("value_function") == "solved" and r.get("solve_dp_s") is not None]
    peaks = [r["solve_dp_peak_mib"] for r in ours.values()
             if r.get("solve_dp_peak_mib") is not None]
    both = [ours[s]["time_s"] / peers[s]["wall_s"] for s in ours
            if ours[s]["verified"] and s in peers and peers[s]["success"] and peers[s]["wall_s"]]
    lines = []
    if solves:
        lines.append(f"solve-dp [s] over {len(solves)}: median {statistics.median(solves):.1f}, "
                     f"max {max(solves):.1f}")
    if peaks:
        lines.append(f"solve-dp peak memory [MiB] over {len(peaks)}: median "
                     f"{statistics.median(peaks):.0f}, max {max(peaks):.0f}")
    if both:
        lines.append(f"mplib/peer time over the {len(both)} both verify: median "
                     f"{statistics.median(both):.2f}, range {min(both):.2f}-{max(both):.2f}")
    return lines


def rate(rows: dict[str, dict], key: str, n: int) -> str:
    k = sum(bool(r[key]) for r in rows.values())
    return f"{k}/{n} ({100 * k / n:.0f} %)" if n else "—"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path, default=[DATA],
                        help="CommonRoad files and folders of them (default: tests/data/"
                        "commonroad; the dev set: ../shared/commonroad/dev)")
    parser.add_argument("--library", help="shipped library name, library file, or family "
                        f"index.json (default: {FAMILY}, built into --out with mplib build)")
    parser.add_argument("--workers", type=int, default=1, help="mplib's --workers")
    parser.add_argument("--time-limit", type=float, help="mplib's --time-limit [s]")
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "bench_commonroad",
                        help="where the default family is built (cached: a rerun is "
                        "seconds)")
    parser.add_argument("--json", type=Path, help="write every row to this JSON file")
    parser.add_argument("--no-mplib", action="store_true", help="run the peer only")
    parser.add_argument("--no-peer", action="store_true", help="run mplib only")
    parser.add_argument("--peer-venv", type=Path, default=ROOT / "out" / "peer-venv",
                        help="the peer's own environment (made if missing)")
    parser.add_argument("--peer-timeout", type=float, default=180.0,
                        help="[s] per peer run")
    parser.add_argument("--peer-setting", action="append", choices=list(PEER_SETTINGS),
                        help="the peer's settings to try, in order (default: all)")
    parser.add_argument("--scenario", nargs="+", help="only these scenario stems")
    args = parser.parse_args()
    xmls = []
    for p in args.paths:
        xmls += sorted(p.glob("*.xml")) if p.is_dir() else [p]
    if args.scenario:
        unknown = set(args.scenario) - {x.stem for x in xmls}
        if unknown:
            parser.error(f"no scenario {', '.join(sorted(unknown))} in {args.paths}")
        xmls = [x for x in xmls if x.stem in args.scenario]
    stems = [x.stem for x in xmls]
    ours: dict[str, dict] = {}
    peers: dict[str, dict] = {}
    peer_rows: list[dict] = []
    python = None if args.no_peer else peer_python(args.peer_venv)
    with tempfile.TemporaryDirectory() as tmp:
        if not args.no_mplib:
            library = args.library or str(build_family(FAMILY, args.out))
            ours, secs = bench_mplib(xmls, library, Path(tmp), args.workers, args.time_limit)
            print(f"mplib commonroad solve: {secs:.1f} s for {len(xmls)} files",
                  file=sys.stderr, flush=True)
        for xml in xmls if python is not None else []:
            rows = bench_peer(python, xml, Path(tmp), args.peer_timeout,
                              args.peer_setting or list(PEER_SETTINGS))
            peer_rows += rows
            peers[xml.stem] = next((r for r in rows if r["success"]), rows[0])
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    print(table(stems, ours, peers))
    print()
    if ours:
        print(f"mplib verified: {rate(ours, 'verified', len(stems))}")
    if peers:
        print(f"peer verified:  {rate(peers, 'success', len(stems))}")
    for line in figures(ours, peers):
        print(line)
    if args.json:
        args.json.write_text(json.dumps({"mplib": ours, "peer": peer_rows}, indent=1))


if __name__ == "__main__":
    main()
