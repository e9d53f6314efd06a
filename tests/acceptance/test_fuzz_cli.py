"""Fuzzed command lines, scenarios and library files through the CLI (issue 9, section 3).

Whatever the input, a command ends with an exit status in {0, 1, 2, 3, 4}, prints no
traceback, and says what went wrong in at most one line (progress lines and notes aside).
The command line is run in-process through :func:`mplib.cli.run`, the same function the
console script calls, so usage errors are covered too.
"""

import os
import re
import shutil

import h5py
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mplib.cli import run
from mplib.pipeline import solve_dp
from tests.conftest import CONFIGS

SHIPPED = CONFIGS.parent / "libraries" / "paper_car_mu055.h5"
PROGRESS = re.compile(r"^(note: .*|.*\(\d+ s\)( done)?)$")
# CI runs a fixed sample; MPLIB_FUZZ_EXAMPLES=2000 MPLIB_FUZZ_RANDOM=1 searches further
FUZZ = settings(max_examples=int(os.environ.get("MPLIB_FUZZ_EXAMPLES", "60")), deadline=None,
                derandomize=not os.environ.get("MPLIB_FUZZ_RANDOM"),
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


@pytest.fixture(scope="module")
def place(tmp_path_factory):
    """A folder with a solved library, a run-log stand-in, a fifo, a folder and a text file."""
    root = tmp_path_factory.mktemp("fuzz")
    lib = root / "lib.h5"
    shutil.copy(SHIPPED, lib)
    solve_dp(CONFIGS / "scenarios" / "corner_drift.yaml", lib)
    with h5py.File(root / "run.h5", "w") as f:
        f.attrs["format"] = "mplib-run"
    (root / "folder").mkdir()
    (root / "notes.txt").write_text("[/x] [bold]not markup[/bold]")
    os.mkfifo(root / "pipe.h5")
    return root


def check(capsys, args: list[str]) -> int:
    code = run(args)
    captured = capsys.readouterr()
    text = captured.out + captured.err
    assert code in (0, 1, 2, 3, 4), (args, code, captured.err)
    assert "Traceback" not in text, (args, text)
    said = [ln for ln in captured.err.splitlines() if ln.strip() and not PROGRESS.match(ln)]
    assert len(said) <= 1, (args, captured.err)
    if code != 0:
        assert len(said) == 1, (args, captured.err)
    return code


values = st.one_of(
    st.text(max_size=30),
    st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e309", "1e-320", "10,0,0,straight",
                     "nan,0,0,straight", "10,0,0", "*", "drift*,[", "[/x]", "a/b", ".", "",
                     "x.png", "x.h5", "folder", "folder/x.png", "missing/x.png", "lib.h5",
                     "run.h5", "pipe.h5", "notes.txt", "/dev/null", "corner_drift",
                     "paper_car_mu055"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)
options = st.sampled_from(["--library", "--from", "--exclude", "--png", "--out", "--json",
                           "--force", "--a", "--L", "--speed", "--mu", "--k",
                           "--max-memory-mb", "--keep-going", "--help", "--version"])


@FUZZ
@given(command=st.sampled_from(["plan", "solve-dp", "clothoid", "inspect", "trims", "schema",
                                "init", "scenarios", "plot", "build", "export json",
                                "export nav2", "commonroad import", "commonroad check",
                                "nosuch", ""]),
       words=st.lists(st.one_of(options, values), max_size=6))
def test_fuzzed_command_lines(capsys, place, monkeypatch, command, words):
    monkeypatch.chdir(place)
    args = [*command.split(), *words]
    if command in ("solve-dp", "trims") and "--help" not in args:
        # a valid call would solve for seconds: the fuzz is for the refusals
        args += ["--max-memory-mb", "0.001"] if command == "solve-dp" else ["--out", "run.h5"]
    if command == "init":
        args = ["init", "folder/ws"] + [w for w in words if w.startswith("--")]
    check(capsys, args)


def _mutate(data, path, value):
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


SCENARIO = yaml.safe_load((CONFIGS / "scenarios" / "corner_drift.yaml").read_text())
PATHS = [("mu",), ("name",), ("start", "pose"), ("start", "trim"), ("grid", "x"),
         ("grid", "psi_step_deg"), ("grid", "coast_times"), ("costs", "tracking_weights"),
         ("costs", "K_r"), ("target", "x"), ("road", "left"), ("primitives", "allow"),
         ("vehicle",), ("library",), ("sim", "duration"), ("reference", "kind")]
yaml_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
              st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12)),
    lambda inner: st.lists(inner, max_size=4), max_leaves=8)


@FUZZ
@given(path=st.sampled_from(PATHS), value=yaml_values)
def test_fuzzed_scenarios_through_solve_dp_and_plan(capsys, place, tmp_path, path, value):
    data = yaml.safe_load(yaml.safe_dump(SCENARIO))
    _mutate(data, path, value)
    data["vehicle"] = str(CONFIGS / "vehicles" / "paper_car.yaml") if path != ("vehicle",) \
        else data["vehicle"]
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(data))
    lib = str(place / "lib.h5")
    check(capsys, ["solve-dp", str(scenario), "--library", lib, "--max-memory-mb", "0.001"])
    check(capsys, ["plan", str(scenario), "--library", lib, "--json"])


@FUZZ
@given(cut=st.integers(0, SHIPPED.stat().st_size), flips=st.lists(
    st.tuples(st.integers(0, SHIPPED.stat().st_size - 1), st.integers(1, 255)), max_size=4))
def test_fuzzed_library_files_through_inspect_and_plan(capsys, place, tmp_path, cut, flips):
    data = bytearray(SHIPPED.read_bytes()[:cut])
    for at, bits in flips:
        if at < len(data):
            data[at] ^= bits
    broken = tmp_path / "broken.h5"
    broken.write_bytes(bytes(data))
    check(capsys, ["inspect", str(broken)])
    check(capsys, ["inspect", str(broken), "--json"])
    check(capsys, ["plan", "corner_drift", "--library", str(broken)])
