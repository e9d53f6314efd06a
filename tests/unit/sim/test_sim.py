"""End-to-end closed loops (paper Sec. VII acceptance): slow, still run in CI."""

import json
import shutil

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.pipeline import solve_dp
from mplib.scenario.load import load_scenario
from mplib.sim.closed_loop import simulate
from mplib.sim.settings import ExpectConfig
from tests.conftest import CONFIGS

pytestmark = pytest.mark.slow
SCEN = CONFIGS / "scenarios"
SHIPPED = sorted(p.stem for p in SCEN.glob("*.yaml"))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every shipped scenario: solve-dp and simulate (default plant) on copies of the shipped
    libraries; returns the ice library's copy and the results by name."""
    folder = tmp_path_factory.mktemp("sim")
    libs, out = {}, {}
    for name in SHIPPED:
        loaded = load_scenario(SCEN / f"{name}.yaml")
        lib = libs.get(loaded.library_path)
        if lib is None:
            lib = libs[loaded.library_path] = folder / loaded.library_path.name
            shutil.copy(loaded.library_path, lib)
        solve_dp(SCEN / f"{name}.yaml", lib)
        out[name] = simulate(loaded, lib)
    return folder / "paper_car_mu055.h5", out


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_scenario_meets_its_expect(runs, name):
    s = runs[1][name].summary
    assert load_scenario(SCEN / f"{name}.yaml").scenario.expect != ExpectConfig()
    assert s.plant["model"] == "high_fidelity" and s.plant["wheel_spin"]
    assert s.expect_met, s.expect_misses


def test_double_lane_change_passes_both_cars_with_two_lane_changes(runs):
    """Regression: on a 1 m Y grid from −3 m the left-lane centre (3.5 m) fell between
    nodes and J at the start was ∞ (see the scenario's grid comment)."""
    r = runs[1]["double_lane_change"]
    plan = r.log.followed[0][1]
    assert [seg.kind for seg in plan.segments].count("clothoid") == 2
    Y = r.log.arrays()["state"][:, 1]
    assert Y.max() > 2.5 and abs(Y[-1]) < 1.0  # out into the left lane and back


def test_corner_drift_reaches_the_target_drifting(runs):
    s = runs[1]["corner_drift"].summary
    assert s.reached_target and not s.left_road and not s.collision
    assert s.drift_time_s >= 1.0  # |β| ≥ 5° for at least 1 s
    assert s.max_tracking_error_m <= 0.5
    assert s.mpc_failures == 0


@pytest.mark.parametrize("name", [n for n in SHIPPED if n != "corner_drift"])
def test_obstacle_is_avoided(runs, name):
    s = runs[1][name].summary
    assert s.reached_target and not s.collision and not s.left_road
    assert s.min_clearance_m > 0


def test_distracted_driver_takeover_is_earlier_and_gentler(runs):
    att, dis = (runs[1][f"semi_{d}"].summary for d in ("attentive", "distracted"))
    assert dis.takeover_time_s < att.takeover_time_s
    assert dis.plan_alpha_max_deg < att.plan_alpha_max_deg
    assert att.plan_alpha_max_deg > 0.3  # the attentive takeover waited for the threshold


def test_braking_recovers_a_feasible_plan(runs):
    r = runs[1]["ice_mismatch_braking"]
    s = r.summary
    assert s.braked and s.reached_target and not s.collision
    texts = [t for _, t in s.events]
    assert any("braking" in t and "no feasible plan" in t for t in texts)
    assert any("braking released" in t for t in texts)
    speed = r.log.arrays()["state"][:, 3]
    assert speed.min() < 10.0  # it really slowed down


def test_simulate_cli_writes_run_file_and_pictures(runs, tmp_path):
    lib = runs[0]
    out = tmp_path / "run.h5"
    res = CliRunner().invoke(app, ["simulate", str(SCEN / "corner_drift.yaml"), "--library",
                                   str(lib), "--out", str(out), "--png", str(tmp_path / "png"),
                                   "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    for key in ("reached_target", "left_road", "collision", "min_clearance_m",
                "max_tracking_error_m", "rms_tracking_error_m", "mpc_ms_median", "mpc_ms_p99",
                "mpc_failures", "realtime_factor", "expect_met", "expect_misses"):
        assert key in summary
    assert summary["takeover_time_s"] is None and summary["takeover"] is False  # autonomous
    assert set(summary["plant"]) >= {"model", "wheel_spin", "load_transfer", "actuator_lag_s",
                                      "noise", "mu"}
    with h5py.File(out) as f:
        assert f.attrs["format"] == "mplib-run"
        n = f["log/t"].shape[0]
        assert f["log/state"].shape == (n, 6) and f["log/mpc_ms"].shape == (n,)
        assert np.all(np.diff(f["log/t"][()]) > 0)
    assert len(list((tmp_path / "png").glob("*.png"))) == 4


def test_ideal_plant_is_the_controllers_model(runs):
    """``plant: {model: ideal}``: eq. 3 with ideal slip, exact measurement (the paper's
    nominal setting); the drift is tracked more closely than on the default plant."""
    import dataclasses

    loaded = load_scenario(SCEN / "corner_drift.yaml")
    sim = loaded.scenario.sim
    plant = dataclasses.replace(sim.plant, model="ideal")
    scenario = dataclasses.replace(loaded.scenario, sim=dataclasses.replace(sim, plant=plant))
    r = simulate(dataclasses.replace(loaded, scenario=scenario), runs[0])
    a = r.log.arrays()
    assert np.array_equal(a["state"], a["measured"])
    assert np.array_equal(a["rear_slip"], a["input"][:, 1])
    s = r.summary
    assert s.plant["model"] == "ideal" and not s.plant["wheel_spin"]
    assert s.plant["noise"] is None and not s.plant["load_transfer"]
    assert s.expect_met
    assert s.rms_tracking_error_m < runs[1]["corner_drift"].summary.rms_tracking_error_m


def test_plot_redraws_saved_runs_and_overlays_them(runs, tmp_path):
    """mplib plot: a run file read back holds what was simulated; one run gives its four
    pictures, two runs one overlay."""
    from mplib.scenario.runfile import read_run, write_run

    files = []
    for name in ("semi_attentive", "semi_distracted"):
        files.append(write_run(tmp_path / f"{name}.h5", runs[1][name]))
    back = read_run(files[0])
    sim = runs[1]["semi_attentive"]
    assert np.array_equal(back.log["state"], sim.log.arrays()["state"])
    assert back.summary == sim.summary  # the typed summary read back from its JSON
    assert back.scenario == sim.scenario.scenario
    assert len(back.followed) == len(sim.log.followed)
    runner = CliRunner()
    res = runner.invoke(app, ["plot", str(files[0]), "--png", str(tmp_path / "one")])
    assert res.exit_code == 0, res.output
    assert len(list((tmp_path / "one").glob("*.png"))) == 4
    res = runner.invoke(app, ["plot", *map(str, files), "--png", str(tmp_path / "two")])
    assert res.exit_code == 0, res.output
    assert [p.name for p in (tmp_path / "two").glob("*.png")] == [
        "overlay_semi_attentive_semi_distracted.png"]
