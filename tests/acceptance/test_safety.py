"""No command damages or loses a file (issue 9, section 2).

Shipped files are inputs only; nothing silently replaces a fuller file, a file of another
kind or an input; only regular files are replaced, through symbolic links; concurrent
writers of one library never lose an update; value functions know the primitives they
were solved from; and an interrupt says truthfully what is on disk.
"""

import hashlib
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import pytest
from typer.testing import CliRunner

from mplib import interrupts
from mplib.cli import app
from mplib.errors import LibraryError, WriteRefused
from mplib.library import atomic_update, read_library
from mplib.library.content import primitives_hash
from mplib.library.schema import value_function_file, value_function_folder
from mplib.library.writer import _locked, atomic_value_function, check_replaceable, file_kind
from mplib.pipeline import build_trims, solve_dp
from mplib.planning.planner import PlanError, Planner
from mplib.resources import data_root, is_shipped, shipped
from tests.conftest import CONFIGS, ROOT
from tests.helpers import copy_library, left_in, write_family

runner = CliRunner()
SHIPPED = shipped("library")["paper_car_mu055"]
PYTHON = sys.executable


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def shipped_digests() -> dict[str, str]:
    return {p.name: digest(p) for p in sorted(data_root().rglob("*")) if p.is_file()
            and "__pycache__" not in p.parts}


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> Path:
    """A library (copy of the shipped one) with the corner_drift value function."""
    path = tmp_path_factory.mktemp("solved") / "lib.h5"
    shutil.copy(SHIPPED, path)
    solve_dp(CONFIGS / "scenarios" / "corner_drift.yaml", path)
    return path


@pytest.fixture()
def lib(tmp_path, solved) -> Path:
    return copy_library(solved, tmp_path / "lib.h5")


def vf_file(lib: Path, scenario: str = "corner_drift") -> Path:
    return value_function_file(lib, scenario)


def digests(lib: Path) -> dict[str, str]:
    """The digests of a library and of its value-function files."""
    return {p.name: digest(p) for p in [lib, *sorted(value_function_folder(lib).glob("*"))]}


def refused(args: list[str], path: Path, code: int = 2) -> str:
    """Run the CLI, assert it exits ``code`` with one error line and leaves ``path`` as is."""
    before = digest(path) if path.is_file() else None
    res = runner.invoke(app, args)
    assert res.exit_code == code, res.output
    assert "Traceback" not in res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln.startswith("error:")]
    assert len(lines) == 1, res.output
    if before is not None:
        assert digest(path) == before
    return lines[0]


# ---------------------------------------------------------------- shipped files are inputs only
def test_package_data_is_recognised():
    assert is_shipped(SHIPPED) and is_shipped(ROOT / "libraries" / "paper_car_mu055.h5")
    assert not is_shipped(ROOT / "README.md")
    assert set(shipped("scenario")) >= {"corner_drift", "lane_change_140", "dry_road"}


def test_no_command_writes_a_shipped_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = shipped_digests()
    # a command that fails before it writes leaves no working copy behind
    res = runner.invoke(app, ["solve-dp", "corner_drift", "--max-memory-mb", "1"])
    assert res.exit_code == 2 and not (tmp_path / SHIPPED.name).exists()
    line = refused(["trims", "--out", str(SHIPPED), "--force"], SHIPPED)
    assert "shipped with mplib" in line
    with pytest.raises(WriteRefused, match="shipped"):
        build_trims(CONFIGS / "trims" / "default.yaml", SHIPPED, overwrite=True)
    # without --library a scenario's shipped library is worked on as a copy in the cwd
    res = runner.invoke(app, ["solve-dp", "corner_drift"])
    assert res.exit_code == 0, res.output
    assert "works on a copy" in res.output
    copy = tmp_path / SHIPPED.name
    assert "corner_drift" in read_library(copy).value_functions
    res = runner.invoke(app, ["plan", "corner_drift", "--json"])
    assert res.exit_code == 0 and "using the working copy" in res.output
    res = runner.invoke(app, ["maneuvers", "--keep-going"])
    assert "using the working copy" in res.output
    assert shipped_digests() == before


# ---------------------------------------------------------------- no silent replacement
def test_trims_refuses_a_fuller_library_unless_forced(lib):
    line = refused(["trims", "--out", str(lib)], lib)
    assert "/maneuvers" in line and "/value_functions" in line and "--force" in line
    with pytest.raises(WriteRefused):
        build_trims(CONFIGS / "trims" / "default.yaml", lib)
    res = runner.invoke(app, ["trims", "--out", str(lib), "--force"])
    assert res.exit_code == 0, res.output
    assert not read_library(lib).maneuvers
    assert not vf_file(lib).exists()  # solved from the old primitives: gone with them
    # a library of trims only is what trims writes: replaced without --force
    res = runner.invoke(app, ["trims", "--out", str(lib)])
    assert res.exit_code == 0, res.output


def test_simulate_refuses_to_write_its_run_over_an_input_or_a_library(lib, tmp_path):
    line = refused(["simulate", "corner_drift", "--library", str(lib), "--out", str(lib)], lib)
    assert "input of this command" in line
    other = tmp_path / "other.h5"
    shutil.copy(lib, other)
    line = refused(["simulate", "corner_drift", "--library", str(lib), "--out", str(other)],
                   other)
    assert "is an mplib library, not an mplib run log" in line
    scenario = tmp_path / "s.yaml"
    shutil.copy(CONFIGS / "scenarios" / "corner_drift.yaml", scenario)
    line = refused(["simulate", str(scenario), "--library", str(lib), "--out", str(scenario)],
                   scenario)
    assert "input of this command" in line


def test_a_library_never_replaces_a_run_log_or_another_file(tmp_path):
    run = tmp_path / "run.h5"
    with h5py.File(run, "w") as f:
        f.attrs["format"] = "mplib-run"
    assert file_kind(run) == "run"
    assert "run log" in refused(["trims", "--out", str(run)], run)
    text = tmp_path / "notes.h5"
    text.write_text("my notes")
    assert "not an HDF5 file" in refused(["trims", "--out", str(text)], text)
    config = tmp_path / "trims.yaml"
    config.write_text((CONFIGS / "trims" / "default.yaml").read_text().replace(
        "../vehicles/paper_car.yaml", "paper_car"))
    assert "input of this command" in refused(
        ["trims", str(config), "--out", str(config)], config)


def test_only_regular_files_are_replaced(tmp_path):
    fifo = tmp_path / "pipe.h5"
    os.mkfifo(fifo)
    assert "not a regular file" in refused(["trims", "--out", str(fifo), "--force"], fifo)
    assert fifo.is_fifo()
    if Path("/dev/null").exists():
        with pytest.raises(WriteRefused, match="not a regular file"):
            check_replaceable(Path("/dev/null"), kind="library", overwrite=True)


def test_a_symlinked_library_is_updated_through_the_link(lib, tmp_path):
    link = tmp_path / "link.h5"
    link.symlink_to(lib)
    res = runner.invoke(app, ["solve-dp", "lane_change_140", "--library", str(link)])
    assert res.exit_code == 0, res.output
    assert link.is_symlink() and os.readlink(link) == str(lib)
    assert {"corner_drift", "lane_change_140"} <= set(read_library(lib).value_functions)


# ---------------------------------------------------------------- no lost updates
def test_a_writer_waits_for_the_lock_of_another(lib):
    code = textwrap.dedent(f"""
        from mplib.pipeline import solve_dp
        solve_dp({str(CONFIGS / "scenarios" / "lane_change_140.yaml")!r}, {str(lib)!r})
    """)
    with _locked(lib):
        proc = subprocess.Popen([PYTHON, "-c", code], stderr=subprocess.PIPE, text=True)
        # the child says so once it has solved and found our lock (logging's last-resort
        # handler): wait for that line, not for a time
        lines = []
        while not lines or "is writing it; waiting" not in lines[-1]:
            lines.append(proc.stderr.readline())
            assert lines[-1], f"the child ended without waiting for the lock: {lines}"
        assert proc.poll() is None
        # meanwhile the library changes (same primitives): the waiting writer finds it
        # another file than it read, checks its primitives again and stores beside it
        with h5py.File(lib, "r+") as f:
            f.attrs["marker"] = "kept"
    assert proc.wait(timeout=120) == 0
    with h5py.File(lib, "r") as f:
        assert f.attrs["marker"] == "kept"
    assert {"corner_drift", "lane_change_140"} <= set(read_library(lib).value_functions)
    assert left_in(lib.parent) == [lib.name, f"{lib.name}.vf"]


@pytest.mark.slow
def test_two_solve_dp_runs_on_one_library_keep_both(lib):
    mplib = Path(PYTHON).with_name("mplib")
    lib_before = read_library(lib)
    for _ in range(2):
        procs = [subprocess.Popen([mplib, "solve-dp", s, "--library", str(lib)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                 for s in ("lane_change_120", "lane_change_160")]
        assert [p.wait(timeout=300) for p in procs] == [0, 0]
        assert {"corner_drift", "lane_change_120", "lane_change_160"} <= set(
            read_library(lib).value_functions)
    assert primitives_hash(read_library(lib)) == primitives_hash(lib_before)


def test_value_function_refused_when_the_primitives_changed(lib):
    Planner.load(lib, "corner_drift")  # fine as solved
    with atomic_update(lib) as f:  # a maneuver rewritten under the same name
        f["maneuvers/straight_to_drift_left/state"][0, 3] += 0.1
    with pytest.raises(PlanError, match="other trims or maneuvers"):
        Planner.load(lib, "corner_drift")
    with h5py.File(vf_file(lib), "r+") as f:
        del f["value_functions/corner_drift"].attrs["primitives_hash"]
    with pytest.raises(PlanError, match="records no primitives hash"):
        Planner.load(lib, "corner_drift")


def test_update_refused_if_primitives_changed_meanwhile(lib):
    before = digests(lib)
    with pytest.raises(LibraryError, match="changed while this command ran"):
        with atomic_update(lib, expect_primitives="0" * 64) as f:
            f.attrs["marker"] = 1.0
    with pytest.raises(LibraryError, match="changed while this command ran"):
        with atomic_value_function(lib, "corner_drift", expect_primitives="0" * 64) as f:
            f.attrs["marker"] = 1.0
    assert digests(lib) == before


def test_stale_temp_file_is_removed_by_the_next_write(lib, caplog):
    stale = lib.parent / f".{lib.name}.0123456789abcdef.tmp"
    stale.write_bytes(b"half a library")
    with atomic_update(lib) as f:
        f.attrs["touched"] = 1
    assert not stale.exists()
    assert "stale temp file" in caplog.text


# ---------------------------------------------------------------- interrupts tell the truth
def _cli_with_sigint(tmp_path: Path, where: str, args: list[str]) -> subprocess.CompletedProcess:
    """Run the CLI in a subprocess that sends itself SIGINT at a chosen point."""
    hooks = {
        # during the DP solve: nothing may be written
        "solve": "import mplib.planning.dp as m; o = m._solve\n"
                 "def hook(*a, **k):\n    os.kill(os.getpid(), signal.SIGINT); return o(*a, **k)\n"
                 "m._solve = hook",
        # right after the new library is installed: it is complete, and the message says so
        # (only the library's own install: other code may call os.replace too)
        "installed": "import mplib.library.writer as m; o = m.os.replace\n"
                     "def hook(a, b):\n    o(a, b)\n"
                     "    if 'lib.h5' in str(b): os.kill(os.getpid(), signal.SIGINT)\n"
                     "m.os.replace = hook",
        # a native solver that swallows the KeyboardInterrupt (as IPOPT may)
        "swallowed": "import mplib.planning.dp as m; o = m._solve\n"
                     "def hook(*a, **k):\n    try:\n        os.kill(os.getpid(), signal.SIGINT)\n"
                     "    except KeyboardInterrupt:\n        pass\n    return o(*a, **k)\n"
                     "m._solve = hook",
    }
    code = (f"import os, signal, sys\n{hooks[where]}\nfrom mplib.cli import main\n"
            f"sys.argv = ['mplib', *{args!r}]\nmain()\n")
    return subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                          timeout=300)


@pytest.mark.parametrize("where", ["solve", "swallowed"])
def test_interrupt_before_the_write_leaves_the_library_untouched(lib, tmp_path, where):
    before = digests(lib)
    res = _cli_with_sigint(tmp_path, where, ["solve-dp", "lane_change_140", "--library",
                                             str(lib)])
    assert res.returncode == 130, res.stderr
    assert res.stderr.strip().splitlines()[-1] == "interrupted: nothing was written"
    assert "Traceback" not in res.stderr
    assert digests(lib) == before
    assert left_in(lib.parent) == [lib.name, f"{lib.name}.vf"]
    assert left_in(value_function_folder(lib)) == ["corner_drift.h5"]


def test_interrupt_after_the_write_says_the_file_is_complete(lib, tmp_path):
    res = _cli_with_sigint(tmp_path, "installed", ["solve-dp", "lane_change_140", "--library",
                                                   str(lib)])
    assert res.returncode == 130, res.stderr
    assert "had been written completely" in res.stderr.strip().splitlines()[-1]
    assert "lane_change_140" in read_library(lib).value_functions


def test_interrupt_inside_a_write_removes_the_temp_file(lib):
    before = digests(lib)
    with pytest.raises(KeyboardInterrupt):
        with atomic_update(lib) as f:
            f.attrs["x"] = 1
            raise KeyboardInterrupt
    primitives = primitives_hash(read_library(lib))
    with pytest.raises(KeyboardInterrupt):
        with atomic_value_function(lib, "corner_drift", expect_primitives=primitives) as f:
            f.attrs["x"] = 1
            raise KeyboardInterrupt
    assert digests(lib) == before
    assert left_in(lib.parent) == [lib.name, f"{lib.name}.vf"]
    assert left_in(value_function_folder(lib)) == ["corner_drift.h5"]
    assert lib not in interrupts.written() and vf_file(lib) not in interrupts.written()


def test_full_disk_is_one_line_and_loses_nothing(lib, tmp_path):
    disk = tmp_path / "tiny"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=700k", "tmpfs", str(disk)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here")
    try:
        small = disk / "lib.h5"
        shutil.copy(SHIPPED, small)
        line = refused(["solve-dp", "corner_drift", "--library", str(small)], small)
        assert "No space left on device" in line and "nothing was written" in line
        assert left_in(disk) == ["lib.h5"]
    finally:
        subprocess.run(["umount", str(disk)], check=False)


@pytest.mark.slow
def test_ctrl_c_inside_ipopt_stops_maneuvers_without_a_rewrite(tmp_path):
    """IPOPT may catch SIGINT and return a failed solve; the homotopy fallback must not run
    on and rewrite the library with exit 0 (as it did)."""
    lib = tmp_path / "lib.h5"
    build_trims(CONFIGS / "trims" / "default.yaml", lib)
    before = digest(lib)
    code = (
        "import os, signal, sys, threading\n"
        "import mplib.primitives.maneuvers as m\n"
        "solve = m.ManeuverOptimizer.solve\n"
        "def first(self, *a, **k):\n"  # SIGINT 0.3 s into the first maneuver's solve
        "    threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT)).start()\n"
        "    m.ManeuverOptimizer.solve = solve\n"
        "    return solve(self, *a, **k)\n"
        "m.ManeuverOptimizer.solve = first\n"
        "from mplib.cli import main\n"
        f"sys.argv = ['mplib', 'maneuvers', '--library', {str(lib)!r}]\n"
        "main()\n")
    res = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 130, res.stderr[-1500:]
    assert res.stderr.strip().splitlines()[-1] == "interrupted: nothing was written"
    assert digest(lib) == before


# ---------------------------------------------------------------- issue 18: nothing lost
def _maneuvers_config(tmp_path: Path, name: str, first_duration: float) -> Path:
    """The shipped maneuvers config cut to its first two maneuvers (cheap to solve)."""
    import yaml

    data = yaml.safe_load((CONFIGS / "maneuvers" / "default.yaml").read_text())
    data.update(vehicle="paper_car", maneuvers=data["maneuvers"][:2])
    data["maneuvers"][0]["duration"] = first_duration
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_maneuvers_keeps_value_functions_of_unchanged_primitives_and_refuses_to_drop(
        tmp_path):
    lib = tmp_path / "lib.h5"
    same = _maneuvers_config(tmp_path, "same.yaml", 1.5)
    for args in (["trims", "--out", str(lib)], ["maneuvers", str(same), "--library", str(lib)]):
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["solve-dp", "lane_change_140", "--library", str(lib)])
    assert res.exit_code in (0, 3), res.output
    assert list(read_library(lib).value_functions) == ["lane_change_140"]
    # the same maneuvers again: the primitives are unchanged, the value function stays
    res = runner.invoke(app, ["maneuvers", str(same), "--library", str(lib)])
    assert res.exit_code == 0, res.output
    assert read_library(lib).value_function_files == {
        "lane_change_140": vf_file(lib, "lane_change_140")}
    # other maneuvers: refused, naming the value function, and the library is untouched
    other = _maneuvers_config(tmp_path, "other.yaml", 1.6)
    line = refused(["maneuvers", str(other), "--library", str(lib)], lib)
    assert "lane_change_140" in line and "--force" in line
    res = runner.invoke(app, ["maneuvers", str(other), "--library", str(lib), "--force"])
    assert res.exit_code == 0, res.output
    assert "dropped the value functions lane_change_140" in res.output
    assert not read_library(lib).value_functions
    assert read_library(lib).maneuvers["straight_to_left_turn"].duration == 1.6


def test_force_replaces_only_a_file_of_the_same_kind_and_never_an_input(lib, tmp_path):
    # the hint of an input refusal is another output, never --force: --force changes nothing
    for force in ([], ["--force"]):
        line = refused(["simulate", "corner_drift", "--library", str(lib), "--out", str(lib),
                        *force], lib)
        assert "input of this command" in line and "choose another output file" in line
        assert "use --force" not in line
    assert read_library(lib).value_functions  # still the library, not a run log
    other = tmp_path / "other.h5"
    shutil.copy(lib, other)
    line = refused(["simulate", "corner_drift", "--library", str(lib), "--out", str(other),
                    "--force"], other)
    assert "an mplib library, not an mplib run log" in line and "use --force" not in line
    run = tmp_path / "run.h5"
    with h5py.File(run, "w") as f:
        f.attrs["format"] = "mplib-run"
    assert "an mplib run log, not an mplib library" in refused(
        ["trims", "--out", str(run), "--force"], run)
    notes = tmp_path / "notes.h5"
    notes.write_text("my notes")
    assert "not an HDF5 file" in refused(["trims", "--out", str(notes), "--force"], notes)
    config = tmp_path / "trims.yaml"
    config.write_text((CONFIGS / "trims" / "default.yaml").read_text().replace(
        "../vehicles/paper_car.yaml", "paper_car"))
    assert "input of this command" in refused(
        ["trims", str(config), "--out", str(config), "--force"], config)
    # a text writer's --force never replaces a file of one of mplib's kinds either
    index = write_family(tmp_path / "fam", {"car.h5": 0.55})
    line = refused(["export", "json", "paper_car_mu055", "--out", str(index), "--force"], index)
    assert "a family index, not an mplib library JSON export" in line


def _short_corner(tmp_path: Path, lib: Path) -> Path:
    """corner_drift on ``lib``, simulated for 1 s only (its pictures are what is tested)."""
    import yaml

    data = yaml.safe_load((CONFIGS / "scenarios" / "corner_drift.yaml").read_text())
    data.update(library=str(lib))
    data["sim"] = dict(data.get("sim", {}), duration=1.0)
    data.pop("expect", None)
    path = tmp_path / "corner_drift.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_pictures_replace_only_what_mplib_drew_unless_forced(lib, tmp_path):
    from mplib.plots import is_mplib_picture

    scenario, pictures = _short_corner(tmp_path, lib), tmp_path / "png"
    pictures.mkdir()
    mine = pictures / "corner_drift_trajectory.png"
    mine.write_text("my notes, not a picture")
    run = tmp_path / "run.h5"
    simulate = ["simulate", str(scenario), "--out", str(run), "--png", str(pictures)]
    # refused before the run (no run log written), --force or not: not a picture at all
    for force in ([], ["--force"]):
        assert "corner_drift_trajectory.png" in refused([*simulate, *force], mine)
        assert not run.exists()
    foreign = b"\x89PNG\r\n\x1a\n" + b"a picture of my own"
    mine.write_bytes(foreign)
    line = refused(simulate, mine)
    assert "not a picture mplib drew" in line and "--force" in line
    res = runner.invoke(app, [*simulate, "--force"])
    assert res.exit_code == 0, res.output
    assert all(is_mplib_picture(p) for p in pictures.glob("*.png"))
    assert len(list(pictures.glob("*.png"))) == 4
    # plot replaces the pictures mplib drew; a foreign one is refused before any is drawn
    res = runner.invoke(app, ["plot", str(run), "--png", str(pictures)])
    assert res.exit_code == 0, res.output
    slip = pictures / "corner_drift_slip.png"
    slip.write_bytes(foreign)
    before = {p.name: digest(p) for p in pictures.glob("*.png")}
    assert "corner_drift_slip.png" in refused(["plot", str(run), "--png", str(pictures)], slip)
    assert {p.name: digest(p) for p in pictures.glob("*.png")} == before
    res = runner.invoke(app, ["plot", str(run), "--png", str(pictures), "--force"])
    assert res.exit_code == 0, res.output
    assert is_mplib_picture(slip)


SMALL_SPEC = ("vehicle: paper_car\nmu: [0.55]\nspeeds: [11.0]\n"
              "turns: {lateral_acceleration: [0.5]}\n")


def test_build_never_replaces_an_index_json_it_did_not_write(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(SMALL_SPEC)
    out = tmp_path / "fam"
    out.mkdir()
    mine = out / "index.json"
    mine.write_text('{"my": "own index"}')
    line = refused(["build", str(spec), "--out", str(out)], mine)
    assert "index.json" in line and "not a family index written by mplib build" in line
    assert not list(out.glob("*.h5"))  # refused before any work


def test_a_build_refused_by_another_build_into_the_folder_says_so(tmp_path):
    from mplib.families.executor import SerialExecutor
    from mplib.families.family import build_family
    from mplib.families.spec import load_spec

    spec = tmp_path / "spec.yaml"
    spec.write_text(SMALL_SPEC)
    out = tmp_path / "fam"
    member = out / "paper_car_mu055.h5"

    def other_build_lands(step):  # another build writes the member meanwhile
        outcome = step.item
        if outcome is not None and outcome.kind == "trims" and not member.exists():
            shutil.copy(SHIPPED, member)

    with pytest.raises(WriteRefused, match="written by another process while this build ran"):
        build_family(load_spec(spec), out, executor=SerialExecutor(),
                     progress=other_build_lands)
    assert digest(member) == digest(SHIPPED)  # the other build's library is kept


def test_a_shipped_library_name_resolves_the_same_for_a_yaml_scenario(tmp_path, monkeypatch):
    """``--library paper_car_mu055`` works with a YAML scenario as with a CommonRoad file."""
    monkeypatch.chdir(tmp_path)
    scenario = tmp_path / "corner.yaml"  # a copy naming no library of its own
    scenario.write_text((CONFIGS / "scenarios" / "corner_drift.yaml").read_text().replace(
        "library: paper_car_mu055", "library: missing.h5"))
    res = runner.invoke(app, ["solve-dp", str(scenario), "--library", "paper_car_mu055"])
    assert res.exit_code == 0, res.output
    assert "works on a copy" in res.output
    res = runner.invoke(app, ["plan", str(scenario), "--library", "paper_car_mu055", "--json"])
    assert res.exit_code == 0, res.output
    assert "using the working copy" in res.output
    res = runner.invoke(app, ["clothoid", "--a", "0.05", "--L", "12", "--speed", "11",
                              "--library", "paper_car_mu055", "--json"])
    assert res.exit_code == 0, res.output
    from mplib.pipeline import solve_dp

    build = solve_dp(scenario, "paper_car_mu055", write=False)
    assert build.path is None and build.problem.trims


def test_a_solution_over_another_file_is_refused_before_the_work_without_a_force_hint(
        tmp_path):
    """plan and simulate have no --force for --solution: the refusal never suggests it,
    and comes before the plan or the run."""
    pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad]")
    scenario = tmp_path / "tutorial.yaml"
    xml = ROOT / "tests" / "data" / "commonroad" / "ZAM_Tutorial-1_2_T-1.xml"
    res = runner.invoke(app, ["commonroad", "import", str(xml), "--out", str(scenario)])
    assert res.exit_code == 0, res.output
    mine = tmp_path / "mine.xml"
    mine.write_text("<my-notes/>")
    for command in ("plan", "simulate"):
        line = refused([command, str(scenario), "--library", "paper_car_mu090", "--solution",
                        str(mine)], mine)
        assert "not a CommonRoad solution" in line and "choose another output file" in line
        assert "--force" not in line
