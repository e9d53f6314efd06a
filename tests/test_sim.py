"""End-to-end closed loops (paper Sec. VII acceptance): slow, still run in CI."""

import shutil

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.pipeline import solve_dp
from mplib.planning.scenario import load_scenario
from mplib.sim.closed_loop import simulate

from .conftest import CONFIGS, ROOT

pytestmark = pytest.mark.slow
SCEN = CONFIGS / "scenarios"
RUNS = ("corner_drift", "lane_change_120", "lane_change_140", "lane_change_160",
        "semi_attentive", "semi_distracted", "ice_mismatch_braking")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    lib = tmp_path_factory.mktemp("sim") / "lib.h5"
    shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", lib)
    out = {}
    for name in RUNS:
        solve_dp(SCEN / f"{name}.yaml", lib)
        out[name] = simulate(load_scenario(SCEN / f"{name}.yaml"), lib)
    return lib, out


def test_corner_drift_reaches_the_target_drifting(runs):
    s = runs[1]["corner_drift"].summary
    assert s["reached_target"] and not s["left_road"] and not s["collision"]
    assert s["drift_time_s"] >= 1.0  # |β| ≥ 5° for at least 1 s
    assert s["max_tracking_error"] <= 0.5
    assert s["mpc_failures"] == 0


@pytest.mark.parametrize("name", [n for n in RUNS if n != "corner_drift"])
def test_obstacle_is_avoided(runs, name):
    s = runs[1][name].summary
    assert s["reached_target"] and not s["collision"] and not s["left_road"]
    assert s["min_clearance"] > 0


def test_distracted_driver_takeover_is_earlier_and_gentler(runs):
    att, dis = (runs[1][f"semi_{d}"].summary for d in ("attentive", "distracted"))
    assert dis["takeover_time"] < att["takeover_time"]
    assert dis["plan_alpha_max_deg"] < att["plan_alpha_max_deg"]
    assert att["plan_alpha_max_deg"] > 0.3  # the attentive takeover waited for the threshold


def test_braking_recovers_a_feasible_plan(runs):
    r = runs[1]["ice_mismatch_braking"]
    s = r.summary
    assert s["braked"] and s["reached_target"] and not s["collision"]
    texts = [t for _, t in s["events"]]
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
    import json

    summary = json.loads(res.stdout)
    for key in ("reached_target", "left_road", "collision", "min_clearance",
                "max_tracking_error", "rms_tracking_error", "mpc_ms_median", "mpc_ms_p99",
                "mpc_failures", "realtime_factor"):
        assert key in summary
    with h5py.File(out) as f:
        assert f.attrs["format"] == "mplib-run"
        n = f["log/t"].shape[0]
        assert f["log/state"].shape == (n, 6) and f["log/mpc_ms"].shape == (n,)
        assert np.all(np.diff(f["log/t"][()]) > 0)
    assert len(list((tmp_path / "png").glob("*.png"))) == 4


def test_corner_on_the_wheel_spin_plant_with_noise(runs):
    """The higher-fidelity plant (rear wheel spin + sliding-mode slip control) and sensor
    noise: the same plan is still tracked through the drift into the target set."""
    import dataclasses

    loaded = load_scenario(SCEN / "corner_drift.yaml")
    sim = loaded.scenario.sim
    plant = dataclasses.replace(sim.plant, wheel_spin=True, seed=3,
                                noise_std=[0.01, 0.01, 0.002, 0.02, 0.02, 0.005])
    scenario = dataclasses.replace(loaded.scenario, sim=dataclasses.replace(sim, plant=plant))
    s = simulate(dataclasses.replace(loaded, scenario=scenario), runs[0]).summary
    assert s["reached_target"] and not s["left_road"]
    assert s["drift_time_s"] >= 1.0 and s["max_tracking_error"] <= 0.5
