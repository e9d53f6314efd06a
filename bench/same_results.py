"""What a refactor must not change: every shipped scenario's results, and the rebuilt libraries.

Run: .venv/bin/python bench/same_results.py TREE OUT [--libraries] [NAME ...]

For each shipped scenario (or each NAME) with TREE's mplib: ``mplib solve-dp`` on a copy of
its library, then ``mplib simulate --json``; OUT/<name>.json holds the exit statuses and the
summary, OUT/<name>.vf every attribute of the library file after the solve and the sha256 of
every dataset. ``--libraries`` also rebuilds both shipped libraries as ``make library`` does
(OUT/<library>.lib). Timings and measured memory are left out (``solve_time_s``,
``stage_times_s``, ``memory_bytes``, ``created_utc``; the summary's ``*_ms*``, ``time_s``,
``wall_time_s`` and ``realtime_factor``; progress lines): they differ from run to run.
Compare two trees with ``diff -r OUT_BEFORE OUT_AFTER`` (e.g. TREE from ``git archive
<commit> | tar -x -C DIR``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np
import yaml

MEASURED = {"solve_time_s", "stage_times_s", "memory_bytes", "created_utc", "search_time_s"}
"""Attributes that are measurements of the run, not results."""
LIBRARIES = {"paper_car_mu055": "default", "paper_car_mu090": "dry"}
"""Shipped library -> the trims and maneuvers config of ``make library``."""


def dump(group: h5py.Group, prefix: str = "") -> list[str]:
    """Every attribute (but :data:`MEASURED`) and every dataset's dtype, shape and sha256."""
    lines = [f"{prefix}@{k}={group.attrs[k]!r}" for k in sorted(group.attrs) if k not in MEASURED]
    for key in sorted(group):
        item = group[key]
        if isinstance(item, h5py.Group):
            lines += dump(item, f"{prefix}{key}/")
        else:
            digest = hashlib.sha256(np.ascontiguousarray(item[()]).tobytes()).hexdigest()
            lines.append(f"{prefix}{key}: {item.dtype} {item.shape} {digest}")
    return lines


def wall_times_left_out(value):
    """``value`` without the keys that hold wall times (``*_ms*``, ``time_s``,
    ``wall_time_s``, ``realtime_factor``), at any depth (the replanning queries' figures)."""
    if isinstance(value, dict):
        return {k: wall_times_left_out(v) for k, v in value.items()
                if "_ms" not in k and k not in ("time_s", "wall_time_s", "realtime_factor")}
    if isinstance(value, list):
        return [wall_times_left_out(v) for v in value]
    return value


def summary(text: str) -> dict:
    """The ``simulate --json`` summary without its wall-time figures."""
    try:
        return wall_times_left_out(json.loads(text))
    except json.JSONDecodeError:
        return {"stdout": text}


def mplib(tree: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(tree))
    command = Path(sys.executable).parent / "mplib"  # the venv's entry point
    return subprocess.run([str(command), *args], cwd=cwd, env=env, capture_output=True,
                          text=True)


def scenario_results(tree: Path, out: Path, name: str) -> None:
    data = tree / "mplib" / "data"
    library = yaml.safe_load((data / "configs" / "scenarios" / f"{name}.yaml").read_text())[
        "library"]
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / f"{library}.h5"
        shutil.copy(data / "libraries" / f"{library}.h5", copy)
        solved = mplib(tree, Path(tmp), "solve-dp", name, "--library", str(copy))
        run = mplib(tree, Path(tmp), "simulate", name, "--library", str(copy), "--json")
        with h5py.File(copy, "r") as f:
            (out / f"{name}.vf").write_text("\n".join(dump(f)) + "\n")
    (out / f"{name}.json").write_text(json.dumps(
        {"solve_dp_exit": solved.returncode, "simulate_exit": run.returncode,
         "summary": summary(run.stdout)}, indent=1, sort_keys=True) + "\n")
    print(name, solved.returncode, run.returncode, flush=True)


def library_results(tree: Path, out: Path) -> None:
    for name, config in LIBRARIES.items():
        with tempfile.TemporaryDirectory() as tmp:
            lib = Path(tmp) / f"{name}.h5"
            for args in (("trims", f"configs/trims/{config}.yaml", "--out", str(lib), "--force"),
                         ("maneuvers", f"configs/maneuvers/{config}.yaml", "--library", str(lib))):
                done = mplib(tree, tree, *args)
                if done.returncode:
                    raise SystemExit(f"{name}: mplib {args[0]} failed: {done.stderr[-500:]}")
            with h5py.File(lib, "r") as f:
                (out / f"{name}.lib").write_text("\n".join(dump(f)) + "\n")
        print(name, "rebuilt", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("tree", type=Path, help="source tree whose mplib runs")
    ap.add_argument("out", type=Path, help="folder for the results")
    ap.add_argument("--libraries", action="store_true", help="also rebuild the libraries")
    ap.add_argument("names", nargs="*", help="scenarios (default: every shipped one)")
    args = ap.parse_args()
    tree, out = args.tree.resolve(), args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    names = args.names or sorted(
        p.stem for p in (tree / "mplib" / "data" / "configs" / "scenarios").glob("*.yaml"))
    for name in names:
        scenario_results(tree, out, name)
    if args.libraries:
        library_results(tree, out)


if __name__ == "__main__":
    main()
