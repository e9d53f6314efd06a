"""solve-dp's import stage (issue 20): CPU per scenario, this tree against another, same run.

The import stage is what ``mplib.pipeline.solve_dp`` does before it builds the problem:
``load_scenario`` of the scenario YAML (parse, validate, the resolved text and the hashes),
the library's read (``read_library``) and the vehicle's. Each run is a process of its own
(``--worker``) that calls ``solve_dp(..., write=False)`` with the problem's construction
replaced by a stop, and reports the CPU time (``time.process_time``, user + system: on a
shared machine it moves far less with the load than the wall time) from the call to the
stop, and of ``load_scenario`` and ``read_library`` within it. ``--before TREE`` (e.g. a
``git archive`` of main) runs the same worker with that tree's mplib, alternating with ours
``--runs`` times (default 5); the medians and their ratio are printed.

Each run also reports what it read: the scenario's hash and planning hash (sha256 over the
resolved YAML of all its values) and a sha256 over every value of the Library (arrays to
the byte, with dtype and shape; scalars with their type), so "same" below says the two
trees read identical values.

Scenarios: YAML files, or CommonRoad XML files imported first with this tree (``mplib
commonroad import FILE --library INDEX``).
Command: ``.venv/bin/python bench/bench_import.py FILE... --library INDEX [--before TREE]
[--runs N]``, e.g. ``--library out/commonroad_dry/index.json`` on
``/work/shared/commonroad/dev/{CHN_Sha-15_3_T-1,CHN_Sha-6_5_T-1,USA_US101-6_2_T-1}.xml``.
No target of its own: the stage is part of solve-dp's median ≤ 5 s (bench_solve_dp.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")


class _Stop(Exception):
    """Raised in place of the problem's construction: the import stage is over."""


def digest(value, sha=None) -> str:
    """sha256 over every value of ``value`` (a Library), to the byte and with its type."""
    import numpy as np

    top = sha is None
    sha = sha or hashlib.sha256()
    if isinstance(value, np.ndarray):
        sha.update(f"{value.dtype.str}{value.shape}".encode())
        sha.update(repr(value.tolist()).encode() if value.dtype.kind == "O" else value.tobytes())
    elif dataclasses.is_dataclass(value):
        for field in dataclasses.fields(value):
            sha.update(field.name.encode())
            digest(getattr(value, field.name), sha)
    elif isinstance(value, dict):
        for key, item in value.items():
            sha.update(repr(key).encode())
            digest(item, sha)
    elif isinstance(value, list | tuple):
        sha.update(f"{type(value).__name__}{len(value)}".encode())
        for item in value:
            digest(item, sha)
    else:
        sha.update(f"{type(value).__name__}:{value!r}".encode())
    return sha.hexdigest() if top else ""


def stop_at_the_problem() -> None:
    """Make ``solve_dp`` raise :class:`_Stop` where its import stage ends (where it would
    build the problem)."""
    import mplib.pipeline as pipeline

    def stop(*args, **kwargs):
        raise _Stop

    pipeline.value_problem = stop


def worker(scenario: str, index: str) -> None:
    """The import stage of solve-dp on ``scenario``, as JSON: CPU [s] of the stage and of
    its two reads, wall [s], and the hashes of what was read."""
    import mplib.pipeline as pipeline

    spent = {"load_scenario": 0.0, "read_library": 0.0}
    read = {}

    def timed(name, fn):
        def call(*args, **kwargs):
            t0 = time.process_time()
            try:
                result = fn(*args, **kwargs)
            finally:
                spent[name] += time.process_time() - t0
            read[name] = result
            return result
        return call

    pipeline.load_scenario = timed("load_scenario", pipeline.load_scenario)
    pipeline.read_library = timed("read_library", pipeline.read_library)
    stop_at_the_problem()
    t0, wall0 = time.process_time(), time.perf_counter()
    try:
        pipeline.solve_dp(scenario, index, write=False)
    except _Stop:
        pass
    cpu, wall = time.process_time() - t0, time.perf_counter() - wall0
    loaded = read["load_scenario"]
    print(json.dumps({"cpu_s": cpu, "wall_s": wall, **{f"{k}_cpu_s": v for k, v in spent.items()},
                      "hash": loaded.hash, "planning_hash": loaded.planning_hash,
                      "library": digest(read["read_library"])}))


def run(scenario: Path, index: Path, tree: Path) -> dict:
    done = subprocess.run([sys.executable, __file__, "--worker", str(scenario), str(index)],
                          env=dict(os.environ, PYTHONPATH=str(tree)), capture_output=True,
                          text=True)
    if done.returncode != 0:
        return {"error": (done.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def imported(files: list[Path], index: Path, folder: Path) -> list[Path]:
    """The scenario YAML of each file (a CommonRoad XML is imported into ``folder``)."""
    out = []
    for file in files:
        if file.suffix != ".xml":
            out.append(file)
            continue
        target = folder / f"{file.stem}.yaml"
        done = subprocess.run([MPLIB, "commonroad", "import", str(file), "--library", str(index),
                               "--out", str(target)], capture_output=True, text=True,
                              env=dict(os.environ, PYTHONPATH=str(ROOT)))
        if done.returncode != 0:
            print(f"{file.stem}: not imported: {(done.stderr.strip().splitlines() or ['?'])[-1]}")
            continue
        out.append(target)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="*", type=Path)
    parser.add_argument("--library", type=Path, help="the family index.json (or library)")
    parser.add_argument("--before", type=Path, help="source tree of the mplib to compare with")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--json", type=Path, help="write every run here")
    parser.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(*args.worker)
        return
    if not args.files or args.library is None:
        parser.error("give scenario files and --library")
    trees = {"ours": ROOT, **({"before": args.before.resolve()} if args.before else {})}
    folder = Path(tempfile.mkdtemp(prefix="bench_import_"))
    records = []
    print(f"{'scenario':24} " + " ".join(
        f"{label + ' cpu s':>13} {'scen.':>6} {'library':>7}" for label in trees)
          + ("  ratio  same" if args.before else ""))
    for scenario in imported(args.files, args.library, folder):
        runs: dict[str, list[dict]] = {label: [] for label in trees}
        for _ in range(args.runs):  # alternating: both trees see the same load
            for label, tree in trees.items():
                runs[label].append(run(scenario, args.library, tree))
        records.append({"scenario": scenario.stem, **runs})
        failed = [r["error"] for rs in runs.values() for r in rs if "error" in r]
        if failed:
            print(f"{scenario.stem:24} failed: {failed[0][:100]}", flush=True)
            continue
        med = {label: {key: statistics.median(r[key] for r in rs)
                       for key in ("cpu_s", "load_scenario_cpu_s", "read_library_cpu_s")}
               for label, rs in runs.items()}
        line = f"{scenario.stem:24} " + " ".join(
            f"{m['cpu_s']:13.3f} {m['load_scenario_cpu_s']:6.3f} {m['read_library_cpu_s']:7.3f}"
            for m in med.values())
        if args.before:
            seen = {(r["hash"], r["planning_hash"], r["library"]) for rs in runs.values()
                    for r in rs}
            line += (f"  {med['ours']['cpu_s'] / med['before']['cpu_s']:5.2f}"
                     f"  {'yes' if len(seen) == 1 else 'NO'}")
        print(line, flush=True)
    if args.json:
        args.json.write_text(json.dumps(records, indent=2))


if __name__ == "__main__":
    main()
