"""The processes of ``mplib build`` (issue 18 §4, §7): the real command, real worker
processes, real signals.

Each test synchronises on what it can observe: the line the build logs as each task lands
(stderr is no terminal here), the processes of the build's session in /proc, the address
line ``dask scheduler`` prints; a process's end is awaited through its pidfd. No test
waits for a time or asserts one (``bench/bench_interrupt.py`` measures how fast a build
ends).
"""

import os
import select
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.families.executor import SerialExecutor
from mplib.families.family import build_family
from mplib.library import read_library
from mplib.library.content import primitives_hash
from tests.unit.families.test_build import small_spec  # noqa: F401 (a fixture)

pytestmark = pytest.mark.skipif(not hasattr(os, "pidfd_open") or not Path("/proc").is_dir(),
                                reason="needs Linux (/proc and pidfds)")

MPLIB = [sys.executable, "-c", "from mplib.cli import main; main()"]
SECOND_TASK = "done (2 of "
"""The log line of the second task to land: the trim set and a first maneuver are in the
cache, and the two workers are busy with the next maneuvers."""


def start(*args: str) -> subprocess.Popen:
    """``mplib ARGS`` in a session of its own (a terminal's Ctrl-C reaches its group)."""
    return subprocess.Popen([*MPLIB, *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def start_build(spec: Path, out: Path, *extra: str) -> subprocess.Popen:
    return start("build", str(spec), "--out", str(out), "--workers", "2", *extra)


def read_until(proc: subprocess.Popen, fragment: str) -> list[str]:
    """The stderr lines of ``proc`` up to the first that holds ``fragment``."""
    lines = []
    while not lines or fragment not in lines[-1]:
        lines.append(proc.stderr.readline())
        assert lines[-1], f"ended before a line with {fragment!r}: {''.join(lines)}"
    return lines


def session(leader: int) -> list[int]:
    """The live processes of the session ``leader`` leads: the build, its workers and
    multiprocessing's resource tracker (all of them, even once reparented)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:  # ended meanwhile
                continue
            if int(fields[3]) == leader and fields[0] != "Z":
                pids.append(int(entry.name))
    return pids


def workers_of(parent: int) -> list[int]:
    """The spawned pool workers of ``parent``."""
    found = []
    for pid in session(parent):
        try:
            stat = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            command = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if int(stat[1]) == parent and b"spawn_main" in command:
            found.append(pid)
    return found


def still_running(pids: list[int], timeout_s: float = 60.0) -> list[int]:
    """Wait for each of ``pids`` to end (its pidfd turns readable as it exits, reaped or
    not); those still running after ``timeout_s`` (a guard against a hang) are killed and
    returned."""
    fds = {}
    for pid in pids:
        try:
            fds[os.pidfd_open(pid)] = pid
        except ProcessLookupError:
            continue
    try:
        while fds:
            ready, _, _ = select.select(list(fds), [], [], timeout_s)
            if not ready:
                break
            for fd in ready:
                os.close(fd)
                del fds[fd]
        left = sorted(fds.values())
        for pid in left:
            os.kill(pid, signal.SIGKILL)
        return left
    finally:
        for fd in fds:
            os.close(fd)


def cache_entries(out: Path) -> list[Path]:
    return [p for p in (out / ".cache").glob("*.json") if p.name != "members.json"]


def leftovers(folder: Path) -> list[Path]:
    """Temp files anywhere below ``folder`` (the writers' empty ``.<name>.lock`` files stay on
    purpose: see helpers.left_in)."""
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


@pytest.mark.parametrize("signum, whole_group", [(signal.SIGINT, True), (signal.SIGTERM, False)],
                         ids=["ctrl-c", "sigterm"])
def test_a_signal_mid_build_ends_it_and_its_workers_truthfully(small_spec, tmp_path,  # noqa: F811
                                                                signum, whole_group):
    """Ctrl-C (to the whole process group, as a terminal sends it) or SIGTERM (to the
    build alone) while two maneuver OCPs run: exit 130, the workers are gone, and the last
    line says what is on disk, as the cache and the rerun confirm."""
    out = tmp_path / "family"
    proc = start_build(small_spec.path, out)
    read_until(proc, SECOND_TASK)
    pids = session(proc.pid)
    assert len(pids) >= 3  # the build and its two workers
    (os.killpg if whole_group else os.kill)(proc.pid, signum)
    assert proc.wait(timeout=120) == 130
    assert still_running(pids) == []
    stderr = proc.stderr.read()
    assert "Traceback" not in stderr and "casadi" not in stderr.lower(), stderr
    cached = cache_entries(out)
    assert len(cached) >= 2
    last = stderr.splitlines()[-1]
    assert last.startswith(
        f"interrupted: no library was complete (0 of 1); {len(cached)} finished task(s) are "
        f"in the cache {out / '.cache'} ({len(cached)} solved in this run, 0 before) and a "
        "rerun resumes from them; "), last
    assert last.endswith(f"running task(s) were stopped; {out / 'index.json'} was not written")
    assert not (out / "index.json").exists() and leftovers(out) == []
    again = build_family(small_spec, out, executor=SerialExecutor())
    assert again.counts() == {"done": 5 - len(cached), "cached": len(cached), "failed": 0}


def test_ctrl_c_while_the_workers_start_is_one_line(small_spec, tmp_path):  # noqa: F811
    """Ctrl-C to the group while the workers still import: no traceback from them, one line
    from the build."""
    proc = start_build(small_spec.path, tmp_path / "family")
    # the workers exist from their spawn on and import for seconds: poll /proc for them
    while len(workers_of(proc.pid)) < 2:
        with pytest.raises(subprocess.TimeoutExpired):
            proc.wait(timeout=0.01)
    pids = session(proc.pid)
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=120) == 130
    assert still_running(pids) == []
    lines = proc.stderr.read().splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted: no library was complete"), lines


@pytest.mark.slow
def test_workers_end_when_the_build_is_killed_and_the_rerun_is_clean(small_spec,  # noqa: F811
                                                                      tmp_path):
    """kill -9 of the build: its workers notice and end; the rerun completes with no temp
    file and the primitives a clean build makes."""
    out = tmp_path / "family"
    proc = start_build(small_spec.path, out)
    read_until(proc, SECOND_TASK)
    pids = session(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait(timeout=120) == -signal.SIGKILL
    assert still_running(pids) == []
    for folder in (out, tmp_path / "clean"):
        rerun = start_build(small_spec.path, folder)
        assert rerun.wait(timeout=900) == 0, rerun.stderr.read()
        rerun.stderr.close()
    assert leftovers(out) == []
    name = "paper_car_mu055.h5"
    assert (primitives_hash(read_library(out / name))
            == primitives_hash(read_library(tmp_path / "clean" / name)))


# --------------------------------------------------------------------------- --scheduler
@pytest.fixture
def scheduler():
    """A ``dask scheduler`` on loopback with no worker, as a user starts it; its address."""
    pytest.importorskip("distributed")
    proc = subprocess.Popen([Path(sys.executable).with_name("dask"), "scheduler", "--host",
                             "127.0.0.1", "--port", "0", "--no-dashboard"],
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        line = read_until(proc, "Scheduler at:")[-1]
        yield line.split("Scheduler at:")[1].strip()
    finally:
        proc.terminate()
        proc.wait(timeout=60)
        proc.stderr.close()


def test_a_scheduler_with_no_worker_is_waited_for_up_to_the_timeout(small_spec, tmp_path,  # noqa: F811
                                                                    scheduler):
    proc = start_build(small_spec.path, tmp_path / "o", "--scheduler", scheduler,
                       "--scheduler-timeout", "1")
    assert proc.wait(timeout=120) == 2
    lines = proc.stderr.read().splitlines()
    assert lines == [
        f"note: --scheduler {scheduler}: the scheduler has 0 workers; waiting up to 1 s for one "
        f"(start one with: dask worker {scheduler})",
        f"error: --scheduler {scheduler}: no worker joined the scheduler in 1 s "
        "(--scheduler-timeout); nothing was built"]
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_a_worker_that_joins_while_the_build_waits_runs_it(small_spec, tmp_path,  # noqa: F811
                                                           scheduler):
    proc = start_build(small_spec.path, tmp_path / "o", "--scheduler", scheduler)
    read_until(proc, "the scheduler has 0 workers; waiting up to 60 s")
    worker = subprocess.Popen([Path(sys.executable).with_name("dask"), "worker", scheduler,
                               "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                              stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        assert "1 worker(s) with 1 thread(s) in all" in read_until(proc, "worker(s) with")[-1]
        assert proc.wait(timeout=900) == 0, proc.stderr.read()
    finally:
        worker.terminate()
        worker.wait(timeout=60)
        proc.stderr.close()
    assert len(read_library(tmp_path / "o" / "paper_car_mu055.h5").maneuvers) == 4


@pytest.mark.parametrize("address, fragment", [
    ("tcp://127.0.0.1", "expected tcp://HOST:PORT (the port is missing"),
    ("tls://127.0.0.1:8786", "tls:// needs a TLS configuration"),
])
def test_a_scheduler_address_without_port_or_tls_configuration_is_one_line(
        small_spec, tmp_path, address, fragment):  # noqa: F811
    pytest.importorskip("distributed")
    res = CliRunner().invoke(app, ["build", str(small_spec.path), "--out", str(tmp_path / "o"),
                                   "--scheduler", address])
    assert res.exit_code == 2
    assert res.stderr.count("\n") == 1 and fragment in res.stderr, res.stderr


def test_a_scheduler_timeout_needs_a_scheduler_and_seconds(small_spec, tmp_path):  # noqa: F811
    for extra, fragment in [(["--scheduler-timeout", "5"], "applies to --scheduler only"),
                            (["--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "0"],
                             "expected a number of seconds > 0")]:
        res = CliRunner().invoke(app, ["build", str(small_spec.path), "--out",
                                       str(tmp_path / "o"), *extra])
        assert res.exit_code == 2 and fragment in res.stderr, res.stderr
