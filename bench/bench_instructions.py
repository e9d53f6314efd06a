"""Instructions per planner query and per 10,000 clothoid candidates, counted by valgrind.

Wall-clock figures on a shared machine move by up to 2× with the host's load; the number
of instructions executed does not, so this is the figure to compare two versions by.
Each workload runs twice under ``valgrind --tool=callgrind``, with 0 and with N repetitions
after the same set-up, and the difference divided by N is reported.

Run: .venv/bin/python bench/bench_instructions.py [--reps N] [--src DIR]   (needs valgrind;
about 1.5 min). ``--src`` counts another checkout's ``mplib`` (e.g. a git worktree of an older
commit) with this one's set-up, for before/after comparisons.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")
WORKLOADS = {"query": "planner query corner_drift from its start",
             "screen": "10,000 clothoid candidates scored (corner_drift, from X = 10 m)"}


def workload(kind: str, library: str, reps: int, src: str) -> None:
    """Set up, then run ``kind`` once plus ``reps`` times (the part that is counted)."""
    sys.path.insert(0, src)
    import numpy as np

    from mplib.planning.planner import Planner, score_clothoids
    from mplib.primitives.clothoid import T_MAX

    planner = Planner.load(library, "corner_drift")
    start = planner.start
    rng = np.random.default_rng(0)
    L = rng.uniform(5.0, 30.0, 10_000)
    a = rng.uniform(0.005, 1.0, 10_000) * T_MAX / L
    pose = np.array([10.0, 0.0, 0.0])

    def run() -> None:
        if kind == "query":
            planner.plan(start["pose"], start["trim"])
        else:
            score_clothoids(planner.costs, planner.lib, pose, a, L, 11.0, 1.0)

    for _ in range(1 + reps):
        run()


def count(kind: str, library: str, reps: int, src: str) -> int:
    """Instructions of the whole process running ``kind`` with ``reps`` repetitions."""
    res = subprocess.run(
        ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", sys.executable,
         __file__, "--run", kind, "--library", library, "--reps", str(reps), "--src", src],
        capture_output=True, text=True, check=True)
    match = re.search(r"Collected\s*:\s*([\d,]+)", res.stderr)
    if match is None:
        raise SystemExit(f"no instruction count in valgrind's output:\n{res.stderr[-2000:]}")
    return int(match.group(1).replace(",", ""))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--run", choices=sorted(WORKLOADS))
    ap.add_argument("--library")
    ap.add_argument("--src", default=str(ROOT), help="checkout whose mplib is counted")
    args = ap.parse_args()
    if args.run:
        workload(args.run, args.library, args.reps, args.src)
        return
    if shutil.which("valgrind") is None:
        raise SystemExit("valgrind is not installed; this benchmark counts instructions with it")
    with tempfile.TemporaryDirectory() as tmp:
        lib = str(Path(tmp) / "lib.h5")
        shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", lib)
        subprocess.run([MPLIB, "solve-dp", str(ROOT / "configs" / "scenarios" /
                                               "corner_drift.yaml"), "--library", lib],
                       check=True, capture_output=True)
        for kind, label in WORKLOADS.items():
            reps = args.reps if kind == "query" else max(1, args.reps // 4)
            per = (count(kind, lib, reps, args.src) - count(kind, lib, 0, args.src)) / reps
            print(f"{label}: {per / 1e6:.2f} M instructions ({reps} repetitions)")


if __name__ == "__main__":
    main()
