"""How fast ``mplib build`` ends after Ctrl-C or SIGTERM while its workers solve OCPs.

Run: .venv/bin/python bench/bench_interrupt.py [--runs N]
Target (issue 18 §4): the build exits (status 130) within 2 s of the signal, workers gone.

Each run builds a tiny spec (one μ, one speed, one turn: a trim set and four maneuvers)
with 2 workers into a temp folder and sends the signal once the second task has landed
(its log line), so that both workers are inside IPOPT; the time runs from the signal to
the end of the last process of the build's session (the build, its workers and the
resource tracker), awaited through pidfds. The peer, in the same run, is a bare interpreter
that has imported what the build imports (``mplib.pipeline``) and ends on the same signal:
what any Python process of that size needs to exit.
"""

from __future__ import annotations

import argparse
import os
import select
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = f"""vehicle: {ROOT / "configs" / "vehicles" / "paper_car.yaml"}
mu: [0.55]
speeds: [11.0]
turns: {{lateral_acceleration: [0.5]}}
"""
PEER = ("import signal, sys, mplib.pipeline; signal.signal(signal.SIGTERM, "
        "signal.default_int_handler); print('ready', flush=True); sys.stdin.read()")


def session(leader: int) -> list[int]:
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[3]) == leader and fields[0] != "Z":
                pids.append(int(entry.name))
    return pids


def time_to_end(proc: subprocess.Popen, signum: int, group: bool) -> float:
    """Seconds from ``signum`` to the end of every process of ``proc``'s session."""
    fds = [os.pidfd_open(pid) for pid in session(proc.pid)]
    t0 = time.perf_counter()
    (os.killpg if group else os.kill)(proc.pid, signum)
    while fds:
        ready, _, _ = select.select(fds, [], [], 60.0)
        if not ready:
            raise SystemExit("a process of the session did not end within 60 s")
        for fd in ready:
            os.close(fd)
            fds.remove(fd)
    elapsed = time.perf_counter() - t0
    proc.wait()
    return elapsed


def build_run(folder: Path, signum: int, group: bool) -> float:
    spec = folder / "tiny.yaml"
    spec.write_text(SPEC)
    proc = subprocess.Popen([sys.executable, "-c", "from mplib.cli import main; main()",
                             "build", str(spec), "--out", str(folder / "family"),
                             "--workers", "2"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    while "done (2 done" not in (line := proc.stderr.readline()):
        if not line:
            raise SystemExit("the build ended before its second task landed")
    elapsed = time_to_end(proc, signum, group)
    if proc.returncode != 130:
        raise SystemExit(f"exit status {proc.returncode}, expected 130")
    return elapsed


def peer_run(signum: int, group: bool) -> float:
    proc = subprocess.Popen([sys.executable, "-c", PEER], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            start_new_session=True)
    proc.stdout.readline()
    return time_to_end(proc, signum, group)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    runs = ap.parse_args().runs
    for name, signum, group in (("Ctrl-C (SIGINT to the group)", signal.SIGINT, True),
                                ("SIGTERM to the build", signal.SIGTERM, False)):
        ours, peer = [], []
        for _ in range(runs):
            with tempfile.TemporaryDirectory() as tmp:
                ours.append(build_run(Path(tmp), signum, group))
            peer.append(peer_run(signum, group))
        load = os.getloadavg()[0]
        print(f"{name}: build ends in median {statistics.median(ours):.2f} s (max "
              f"{max(ours):.2f} s, {runs} runs)   [target ≤ 2 s]; bare interpreter with the "
              f"same imports: {statistics.median(peer):.2f} s; ratio "
              f"{statistics.median(ours) / statistics.median(peer):.2f}x; load {load:.1f}")


if __name__ == "__main__":
    main()
