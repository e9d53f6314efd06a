"""The exit codes of a scenario's outcome: solve-dp 3 for an unreachable start, simulate 4
for a missed ``expect:``."""

import json
import shutil

import h5py
import pytest
import yaml
from typer.testing import CliRunner

from mplib.cli import app
from mplib.library.schema import value_function_file
from tests.conftest import CONFIGS, ROOT


@pytest.fixture
def scenario(tmp_path):
    """lane_change_160 on a copy of the ice library, with a smaller grid (quick to solve)."""
    data = yaml.safe_load((CONFIGS / "scenarios" / "lane_change_160.yaml").read_text())
    data["vehicle"] = "paper_car"
    data["grid"]["x"] = [150.0, 250.0, 1.0]
    data["target"]["x"] = [215.0, 245.0]
    lib = tmp_path / "lib.h5"
    shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", lib)

    def write(**changes):
        path = tmp_path / "scenario.yaml"
        path.write_text(yaml.safe_dump({**data, **changes}))
        return path, lib

    return write


def test_unreachable_start_is_exit_3_with_the_reason(scenario):
    """The value function is stored all the same, every dataset with its units."""
    # 7 m before the stopped car at 11 m/s: no lane change is short enough
    path, lib = scenario(start={"pose": [190.0, 0.0, 0.0], "trim": "straight"})
    res = CliRunner().invoke(app, ["solve-dp", str(path), "--library", str(lib), "--json"])
    assert res.exit_code == 3, res.output
    assert "is unreachable" in res.stderr
    start = json.loads(res.stdout)["start"]
    assert start["J"] is None and "is unreachable" in start["unreachable_reason"]
    with h5py.File(value_function_file(lib, "lane_change_160")) as f:
        g = f["value_functions/lane_change_160"]
        assert json.loads(g.attrs["units"])["reference_speed"] == "m/s"
        assert (g["x"].attrs["units"], g["psi"].attrs["units"]) == ("m", "rad")
        assert all("units" in g[k].attrs for k in g if isinstance(g[k], h5py.Dataset))
        assert all("units" in ds.attrs for ds in g["fields"].values())


def test_start_off_the_grid_is_bad_input(scenario):
    path, lib = scenario(start={"pose": [140.0, 0.0, 0.0], "trim": "straight"})
    res = CliRunner().invoke(app, ["solve-dp", str(path), "--library", str(lib)])
    assert res.exit_code == 2 and "expected a start on the DP grid" in res.stderr


def test_missed_expect_is_exit_4_and_listed(scenario):
    path, lib = scenario(expect={"reached_target": True, "braked": True})
    runner = CliRunner()
    assert runner.invoke(app, ["solve-dp", str(path), "--library", str(lib)]).exit_code == 0
    res = runner.invoke(app, ["simulate", str(path), "--library", str(lib), "--json"])
    assert res.exit_code == 4, res.output
    s = json.loads(res.stdout)
    assert s["reached_target"] and not s["expect_met"]
    assert s["expect_misses"] == [{"key": "braked", "expected": True, "got": False}]
    assert "expect missed: braked" in res.stderr


def test_a_run_cut_off_by_the_time_limit_says_so_and_when_the_plan_would_arrive(scenario):
    """Issue 18 §12: 2 s of a lane change that needs about 5 s. The summary, the events, the
    table and the trajectory picture's title say that sim.duration ended the run, and when
    the plan followed would have arrived."""
    from mplib.plots.sim import _outcome
    from mplib.sim.summary import SimSummary

    data = yaml.safe_load((CONFIGS / "scenarios" / "lane_change_160.yaml").read_text())
    path, lib = scenario(sim={**data["sim"], "duration": 2.0})
    runner = CliRunner()
    assert runner.invoke(app, ["solve-dp", str(path), "--library", str(lib)]).exit_code == 0
    res = runner.invoke(app, ["simulate", str(path), "--library", str(lib), "--json"])
    s = json.loads(res.stdout)
    assert not s["reached_target"] and s["time_limit_reached"]
    arrival = s["plan_arrival_time_s"]
    assert arrival > 2.0
    when, text = s["events"][-1]
    assert when == pytest.approx(2.0)
    assert text == ("the time limit sim.duration = 2 s ended the run; the plan followed "
                    f"would have arrived at {arrival:.2f} s")
    assert text in _outcome(SimSummary.from_json(s), 2.0)
    table = runner.invoke(app, ["simulate", str(path), "--library", str(lib)])
    assert table.exit_code == 4 and "ended the run" in " ".join(table.stdout.split())
