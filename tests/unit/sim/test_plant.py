"""The simulated car (mplib.sim.plant): the sliding-mode slip loop, lags, settings, limits."""

import math
from dataclasses import replace

import numpy as np
import pytest

from mplib.errors import ConfigError
from mplib.sim.expect import check_expect
from mplib.sim.plant import Plant
from mplib.sim.settings import PLANT_MODELS, ExpectConfig, PlantConfig
from mplib.sim.summary import ExpectMiss
from tests.conftest import ROOT
from tests.helpers import sample_summary

STRAIGHT = np.array([11.0, 0.0, 0.0])  # ẋ, ẏ, ψ̇ [m/s, m/s, rad/s]
PLANT_DT = 0.001  # the default sim.plant_dt [s]


@pytest.fixture(scope="module")
def straight_trim():
    from mplib.library import read_library

    return read_library(ROOT / "libraries" / "paper_car_mu055.h5").trims["straight"]


def _plant(paper_vehicle, control_dt=0.05, **config):
    return Plant(paper_vehicle.params, 0.55, PlantConfig(**config), control_dt, PLANT_DT)


def _slip_history(plant, x, command, steps):
    out = []
    for _ in range(steps):
        x = plant.step(x, command)
        out.append(plant.applied(x, command)[1])
    return np.array(out)


@pytest.mark.parametrize("lag", [[0.0, 0.0], [0.05, 0.05]])
def test_slip_settles_to_the_command_at_the_default_step(paper_vehicle, straight_trim, lag):
    """A 0 → 0.1 slip step at 11 m/s: within 0.002 of the command after 0.35 s and then
    steady (no limit cycle: it swung between 0.0955 and 0.1044 with the 0.25 ms layer)."""
    plant = _plant(paper_vehicle, actuator_lag_s=lag, noise_std=[0.0] * 6)
    u0 = np.array([0.0, straight_trim.input[1]])
    x = plant.initial_state(np.r_[0.0, 0.0, 0.0, straight_trim.body_state], u0)
    slip = _slip_history(plant, x, np.array([0.0, 0.1]), 40)  # 2 s at 20 Hz
    t = 0.05 * np.arange(1, 41)
    assert np.all(np.abs(slip[t >= 0.35] - 0.1) <= 2e-3)
    assert np.ptp(slip[t >= 1.0]) < 1e-6


def test_boundary_layer_time_constant_is_the_documented_one(paper_vehicle):
    """Inside the layer |s| ≤ φ the slip error decays as exp(−k·t): 1/k = 25 ms for the
    paper car (configs/vehicles/paper_car.yaml, slip_controller.gain_ps)."""
    sc = paper_vehicle.params.slip_controller
    tau = 1.0 / sc.gain_ps
    assert tau == pytest.approx(0.025)
    plant = _plant(paper_vehicle, control_dt=0.025, actuator_lag_s=[0.0, 0.0])
    e0 = 0.5 * sc.boundary_layer
    x = plant.initial_state(np.r_[0.0, 0.0, 0.0, STRAIGHT], np.array([0.0, 0.1 + e0]))
    slip = _slip_history(plant, x, np.array([0.0, 0.1]), 2)
    assert slip - 0.1 == pytest.approx(e0 * np.exp(-np.array([1.0, 2.0])), rel=0.05)


def test_actuator_lag_is_first_order(paper_vehicle):
    plant = _plant(paper_vehicle, wheel_spin=False, actuator_lag_s=[0.05, 0.0])
    x = plant.initial_state(np.r_[0.0, 0.0, 0.0, STRAIGHT], np.zeros(2))
    x = plant.step(x, np.array([0.01, 0.0]))
    assert plant.applied(x, np.array([0.01, 0.0]))[0] == pytest.approx(
        0.01 * (1 - math.exp(-1.0)), rel=1e-6)  # one time constant later


def test_step_limit_is_checked(paper_vehicle):
    with pytest.raises(ConfigError, match=r"sim\.plant_dt: expected at most 0\.025 s"):
        Plant(paper_vehicle.params, 0.55, PlantConfig(), 0.05, 0.05)


def test_models_and_their_settings(paper_vehicle):
    ideal = _plant(paper_vehicle, model="ideal").describe()
    assert ideal["model"] == "ideal" and ideal["noise"] is None
    assert not ideal["wheel_spin"] and not ideal["load_transfer"]
    assert ideal["actuator_lag_s"] == {"front_steer": 0.0, "rear_slip_ratio": 0.0}
    hf = _plant(paper_vehicle, seed=7).describe()
    spin, transfer, lag, noise = PLANT_MODELS["high_fidelity"]
    assert hf["wheel_spin"] is spin and hf["load_transfer"] is transfer
    assert list(hf["actuator_lag_s"].values()) == lag
    assert list(hf["noise"]["std"].values()) == noise and hf["noise"]["seed"] == 7
    assert hf["mu"] == 0.55
    override = _plant(paper_vehicle, model="ideal", wheel_spin=True).describe()
    assert override["wheel_spin"] and override["noise"] is None


def test_noise_is_seeded(paper_vehicle):
    x = np.r_[0.0, 0.0, 0.0, STRAIGHT]
    a, b = (_plant(paper_vehicle, seed=3).measure(x) for _ in range(2))
    assert np.array_equal(a, b) and not np.array_equal(a, x)


def test_expect_reports_each_miss():
    summary = replace(sample_summary(), reached_target=True, collision=True, drift_time_s=0.5,
                      plan_alpha_max_deg=None, max_tracking_error_m=0.1)
    expect = ExpectConfig(reached_target=True, collision=False, drift_time_s_min=1.0,
                          plan_alpha_max_deg=[0.1, 0.3], max_tracking_error_m_max=0.2)
    assert check_expect(expect, summary) == [
        ExpectMiss("collision", False, True),
        ExpectMiss("drift_time_s_min", "≥ 1.0", 0.5),
        ExpectMiss("plan_alpha_max_deg", [0.1, 0.3], None),
    ]
    assert check_expect(ExpectConfig(), summary) == []
