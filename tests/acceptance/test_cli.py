"""The command line: output contracts, and bad input -> one line, non-zero exit, nothing lost."""

import json
import subprocess
import sys

import h5py
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.library import SCHEMA_VERSION
from tests.conftest import CONFIGS, ROOT
from tests.helpers import one_line_error

runner = CliRunner()
VEHICLE = CONFIGS / "vehicles" / "paper_car.yaml"


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    path = tmp_path_factory.mktemp("lib") / "lib.h5"
    res = runner.invoke(app, ["trims", "--out", str(path)])
    assert res.exit_code == 0, res.output
    return path



def test_trims_json_contract(library, default_trims):
    res = runner.invoke(app, ["trims", "--json"])
    assert res.exit_code == 0
    payload = json.loads(res.stdout)
    names = [t["name"] for t in payload["trims"]]
    assert names == ["straight", "left_turn", "right_turn", "drift_left", "drift_right",
                     "straight_slow"]
    drift = payload["trims"][3]
    assert drift["paper"]["body_state"] == [8.0, -1.09, 0.5] and drift["stable"] is False
    # a Python user gets what --json prints (but the solve time)
    timeless = [{k: v for k, v in t.items() if k != "solve_ms"} for t in payload["trims"]]
    assert timeless == [{k: v for k, v in r.to_json().items() if k != "solve_ms"}
                        for r in default_trims.results]


def test_inspect_shows_provenance_and_trims(library):
    res = runner.invoke(app, ["inspect", str(library), "--json"])
    assert res.exit_code == 0
    summary = json.loads(res.stdout)
    assert summary["schema_version"] == SCHEMA_VERSION and summary["mu"] == 0.55
    assert set(summary["trims"]) >= {"straight", "drift_left"}
    table = runner.invoke(app, ["inspect", str(library)])
    assert "vehicle_hash" in table.stdout and "drift_left" in table.stdout


def test_trims_png(tmp_path):
    png = tmp_path / "b.png"
    res = runner.invoke(app, ["trims", "--png", str(png)])
    assert res.exit_code == 0 and png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("vehicle: VEH\nmu: 0.55\ntrims: [{name: a, fix: {vx: 11}}]", "fixes exactly 2"),
        ("vehicle: VEH\nmu: 0.0\ntrims: [{name: a, fix: {vx: 11, front_steer: 0}}]", "mu"),
        ("vehicle: VEH\nmu: 0.5\ncolour: 1\ntrims: []", "unknown key 'colour'"),
        ("vehicle: VEH\nmu: [0.5\n", "malformed YAML"),
        ("vehicle: nowhere.yaml\nmu: 0.5\ntrims: [{name: a, fix: {vx: 1, vy: 0}}]",
         "file not found"),
    ],
)
def test_bad_config_is_one_line_exit_2(tmp_path, text, fragment):
    cfg = tmp_path / "t.yaml"
    cfg.write_text(text.replace("VEH", str(VEHICLE)))
    line = one_line_error(runner.invoke(app, ["trims", str(cfg)]), 2)
    assert fragment in line and (str(cfg) in line or "nowhere.yaml" in line)


def test_missing_config_file(tmp_path):
    one_line_error(runner.invoke(app, ["trims", str(tmp_path / "none.yaml")]), 2)


def test_unsolvable_trim_names_it_and_keeps_old_library(tmp_path, library):
    target = tmp_path / "lib.h5"
    target.write_bytes(library.read_bytes())
    before = target.read_bytes()
    cfg = tmp_path / "t.yaml"
    cfg.write_text(f"vehicle: {VEHICLE}\nmu: 0.55\ntrims:\n"
                   "  - {name: ok, fix: {vx: 11, front_steer: 0}}\n"
                   "  - {name: impossible, fix: {vx: 30, yaw_rate: 2.5}}\n")
    line = one_line_error(runner.invoke(app, ["trims", str(cfg), "--out", str(target)]), 1)
    assert "impossible" in line and "smallest residual" in line
    assert target.read_bytes() == before


def test_unwritable_output(tmp_path):
    line = one_line_error(runner.invoke(app, ["trims", "--out",
                                               str(tmp_path / "no" / "dir" / "x.h5")]), 2)
    assert "x.h5" in line and "does not exist" in line   # refused before the solve


def test_future_schema_refused(tmp_path, library):
    path = tmp_path / "future.h5"
    path.write_bytes(library.read_bytes())
    with h5py.File(path, "r+") as f:
        f.attrs["schema_version"] = "2.0.0"
    line = one_line_error(runner.invoke(app, ["inspect", str(path)]), 2)
    assert "2.0.0" in line


def test_console_script_has_no_traceback(tmp_path):
    """The installed entry point, as a user runs it."""
    exe = [sys.executable, "-c", "from mplib.cli import main; main()"]
    proc = subprocess.run([*exe, "inspect", str(tmp_path / "missing.h5")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().startswith("error:")


def test_clothoid_command_reports_eq10(tmp_path):
    res = runner.invoke(app, ["clothoid", "--a", "0.03", "--L", "12", "--speed", "11",
                              "--json", "--png", str(tmp_path / "fig4.png")])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["peak_curvature"] == pytest.approx(2 * 0.03**2 * 12)
    assert d["curvature_limit"] == pytest.approx(0.46 * 0.55 * 9.81 / 11**2)
    assert d["feasible"] is (d["peak_curvature"] <= d["curvature_limit"])
    assert (tmp_path / "fig4.png").read_bytes()[:4] == b"\x89PNG"
    one_line_error(runner.invoke(app, ["clothoid", "--a", "-1", "--L", "12", "--speed", "11"]),
                    2)


def test_maneuvers_command_json_and_refusal(tmp_path, library):
    target = tmp_path / "lib.h5"
    target.write_bytes(library.read_bytes())
    cfg = tmp_path / "m.yaml"
    cfg.write_text(f"vehicle: {VEHICLE}\nmu: 0.55\nmaneuvers:\n"
                   "  - {name: p1, paper_id: p1, from: straight, to: left_turn, duration: 1.5}\n")
    res = runner.invoke(app, ["maneuvers", str(cfg), "--library", str(target), "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout[res.stdout.index("{"):])
    assert d["maneuvers"][0]["success"] and d["maneuvers"][0]["paper"]["duration"] == 1.5
    wrong = tmp_path / "w.yaml"
    wrong.write_text(cfg.read_text().replace("mu: 0.55", "mu: 0.7"))
    line = one_line_error(runner.invoke(app, ["maneuvers", str(wrong), "--library",
                                               str(target)]), 2)
    assert "mu = 0.55" in line and "mu = 0.7" in line


@pytest.mark.parametrize("command", ["solve-dp", "plan", "simulate"])
def test_scenario_commands_refuse_bad_input(tmp_path, library, command):
    bad = tmp_path / "s.yaml"
    bad.write_text("name: x\n")
    line = one_line_error(runner.invoke(app, [command, str(bad), "--library", str(library)]),
                           2)
    assert str(bad) in line
    scenario = CONFIGS / "scenarios" / "corner_drift.yaml"
    if command != "solve-dp":  # no value function in a trims-only library
        line = one_line_error(runner.invoke(app, [command, str(scenario), "--library",
                                                   str(library)]), 2)
        assert "no value function" in line or "maneuver" in line


def _scenario_copy(tmp_path, **changes):
    import yaml

    data = yaml.safe_load((CONFIGS / "scenarios" / "corner_drift.yaml").read_text())
    for key, value in changes.items():
        section, _, field = key.partition("__")
        if field:
            data.setdefault(section, {})[field] = value
        else:
            data[section] = value
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_json_stdout_holds_only_json_even_with_a_chatty_qp_solver(tmp_path):
    """osqp and qpOASES print banners from C; with --json they must not reach stdout."""
    import shutil

    lib = tmp_path / "lib.h5"
    shutil.copy(CONFIGS.parent / "libraries" / "paper_car_mu055.h5", lib)
    scenario = _scenario_copy(tmp_path, sim={"duration": 0.5, "mpc": {"qp_solver": "osqp"}},
                              expect={})  # half a second: the corner is not turned
    mplib = [sys.executable, "-c", "from mplib.cli import main; main()"]
    subprocess.run([*mplib, "solve-dp", str(scenario), "--library", str(lib)], check=True,
                   capture_output=True)
    res = subprocess.run([*mplib, "simulate", str(scenario), "--library", str(lib), "--json"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["scenario"] == "corner_drift"
    # progress without a terminal: log lines, not a silent wait
    assert "simulating corner_drift:" in res.stderr


def test_grid_beyond_the_memory_budget_is_refused_before_allocating(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scenario = _scenario_copy(tmp_path, grid={"x": [-5.0, 45.0, 0.01], "y": [-6.0, 50.0, 0.01],
                                              "psi_step_deg": 1.0})
    lib = CONFIGS.parent / "libraries" / "paper_car_mu055.h5"
    res = runner.invoke(app, ["solve-dp", str(scenario), "--library", str(lib)])
    line = one_line_error(res, 2)
    assert "needs at least" in line and "budget of 4,096 MiB" in line
    res = runner.invoke(app, ["solve-dp", "corner_drift", "--library", str(lib),
                              "--max-memory-mb", "50"])
    line = one_line_error(res, 2)
    assert "up to" in line and "free cells" in line


def test_help_keeps_units_in_brackets():
    res = runner.invoke(app, ["clothoid", "--help"])
    assert "[1/m]" in res.stdout and "pieces [m]" in res.stdout


def test_solve_dp_progress_counts_agree_with_its_table(tmp_path):
    """Issue 18 §15: with pop-up obstacles the DP is solved twice (with and without them);
    the progress counted both solves while the table showed one. Now the progress says so
    and the table shows both: the totals agree."""
    import re
    import shutil

    import yaml

    data = yaml.safe_load((CONFIGS / "scenarios" / "semi_attentive.yaml").read_text())
    data.update(vehicle="paper_car", grid={**data["grid"], "x": [150.0, 250.0, 1.0]},
                start={"pose": [160.0, 0.0, 0.0], "trim": "straight"})
    path = tmp_path / "popup.yaml"
    path.write_text(yaml.safe_dump(data))
    lib = tmp_path / "lib.h5"
    shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", lib)
    res = runner.invoke(app, ["solve-dp", str(path), "--library", str(lib)])
    assert res.exit_code == 0, res.output
    placed = re.search(r"placing and checking actions \(2 solves.*?\): .*?(\d+)/(\d+) \(.*\) "
                       r"done", res.stderr)
    sweeps = re.search(r"value iteration sweeps \(2 solves.*?\): (\d+) \(.*\) done", res.stderr)
    text = " ".join(res.stdout.split())
    placeable = int(re.search(r"states placed \(.*?\) │ [\d,]+ of ([\d,]+)", text)[1]
                    .replace(",", ""))
    first = int(re.search(r"sweeps / residual │ (\d+) /", text)[1])
    static = re.search(r"without the pop-up obstacles │ \d+ actions, [\d,]+ of ([\d,]+) states "
                       r"placed, (\d+) sweeps", text)
    second = int(static[2])
    assert int(placed[1]) == int(placed[2]) == placeable + int(static[1].replace(",", ""))
    assert int(sweeps[1]) == first + second


def test_init_without_a_folder_fills_an_empty_current_folder_only(tmp_path, monkeypatch):
    """Issue 18 §15: `mplib init` alone was a usage error; now it takes the current folder
    if that is empty (as git init does), and refuses one that is not."""
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    res = runner.invoke(app, ["init"])
    assert res.exit_code == 0, res.output
    assert (here / "configs" / "scenarios" / "corner_drift.yaml").is_file()
    assert "cd " not in res.stdout and "mplib solve-dp" in res.stdout
    res = runner.invoke(app, ["init"])
    assert "not empty" in one_line_error(res)


def test_trims_without_out_says_nothing_was_written_and_names_are_not_cut(tmp_path,
                                                                        monkeypatch):
    """Issue 18 §15: every trim name whole in the tables ("straight_s…" was cut at the 160
    columns of a pipe)."""
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["trims"])
    assert res.exit_code == 0, res.output
    assert "no --out: the trims were solved and no library was written" in res.stderr
    assert "…" not in res.stdout
    for name in ("straight_slow", "drift_right", "left_turn"):
        assert f"│ {name} " in res.stdout
    assert list(tmp_path.iterdir()) == []


def _command_paths(group, prefix=()):
    for name, command in group.commands.items():
        yield (*prefix, name)
        if hasattr(command, "commands"):
            yield from _command_paths(command, (*prefix, name))


def test_help_reads_as_plain_text():
    """Issue 18 §15: the solve-dp summary was cut at "eq.", RST ``backticks`` leaked into
    simulate --help, and plot's argument read ``runs... <list[Path]>``."""
    import typer

    top = " ".join(runner.invoke(app, ["--help"]).stdout.split())
    assert "solve-dp Solve the dynamic program (eq. 13) of a scenario into its library." in top
    for path in _command_paths(typer.main.get_command(app)):
        res = runner.invoke(app, [*path, "--help"])
        assert res.exit_code == 0 and "``" not in res.stdout, path
    plot = runner.invoke(app, ["plot", "--help"]).stdout
    assert "{RUN_FILE}..." in plot and "RUN_FILE <path>..." in plot
    assert "runs..." not in plot and "list[" not in plot


def test_the_readme_clothoid_example_is_feasible_and_every_row_has_its_unit():
    """Issue 18 §15: the README's example was infeasible (ΔY 16.3 m), and rich took "[m]",
    "[s]", "[deg]" and "[m/s²]" for styles and dropped them."""
    import shlex

    readme = (ROOT / "README.md").read_text()
    (line,) = [ln for ln in readme.splitlines() if ln.startswith("mplib clothoid ")]
    args = shlex.split(line.split("#")[0])[1:]
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0 and json.loads(res.stdout)["feasible"], res.output
    assert 3.0 < json.loads(res.stdout)["displacement"][1] < 4.0  # one lane
    table = runner.invoke(app, args).stdout
    for row in ("ΔX, ΔY [m]", "length 4L [m] / duration [s]", "max heading 2a²L² [deg]",
                "peak lateral acceleration [m/s²]"):
        assert row in table


def test_a_scenario_of_another_vehicle_than_the_library_says_how_to_run_it(tmp_path):
    """Issue 18 §11: a shipped scenario refused by a library (or a family's member) of
    another vehicle says which key to change."""
    other = tmp_path / "other_car.yaml"
    other.write_text((CONFIGS / "vehicles" / "paper_car.yaml").read_text().replace(
        "name: paper_car", "name: other_car"))
    trims = tmp_path / "trims.yaml"
    trims.write_text((CONFIGS / "trims" / "default.yaml").read_text().replace(
        "../vehicles/paper_car.yaml", str(other)))
    lib = tmp_path / "other.h5"
    assert runner.invoke(app, ["trims", str(trims), "--out", str(lib)]).exit_code == 0
    res = runner.invoke(app, ["solve-dp", "corner_drift", "--library", str(lib)])
    line = one_line_error(res)
    assert "built for vehicle 'other_car'" in line and "set its `vehicle:`" in line
