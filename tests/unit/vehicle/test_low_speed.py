"""Standstill and low speed (issue 21 §2): the kinematic blend of the one CasADi model, the
CommonRoad BMW 320i, trims at rest and the plant through standstill."""

import dataclasses
import math

import h5py
import numpy as np
import pytest

from mplib.primitives.trims import TrimSolver, TrimSpec
from mplib.sim.closed_loop import MIN_SLIP_SPEED_MPS, sideslip
from mplib.sim.plant import Plant
from mplib.sim.settings import PlantConfig
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import GRAVITY, LowSpeed, load_vehicle
from mplib.vehicle.tire import lateral_pure, longitudinal_pure
from tests.conftest import CONFIGS, ROOT

BMW = CONFIGS / "vehicles" / "bmw_320i.yaml"
PAPER = CONFIGS / "vehicles" / "paper_car.yaml"


@pytest.fixture(scope="module")
def bmw():
    return VehicleModel(load_vehicle(BMW).params, 0.9)


def test_paper_car_has_no_blend_and_resolves_as_its_shipped_libraries():
    """The blend is off for paper_car: the option is absent from its resolved text, whose
    hash is the one the shipped libraries were built with (so they stay byte-identical)."""
    paper = load_vehicle(PAPER)
    assert paper.params.low_speed is None
    assert "low_speed" not in paper.resolved_yaml
    assert "low_speed" not in paper.params.flat()
    for name in ("paper_car_mu055.h5", "paper_car_mu090.h5"):
        with h5py.File(ROOT / "libraries" / name, "r") as f:
            assert f.attrs["vehicle_hash"] == paper.hash
            assert f.attrs["vehicle_yaml"] == paper.resolved_yaml


def test_blend_leaves_the_four_wheel_model_exactly_above_its_speed():
    """Adding the blend changes nothing above ``dynamic_above_mps`` (w = 1 exactly: the
    residuals are bit-identical) and changes the model below it."""
    paper = load_vehicle(PAPER).params
    plain = VehicleModel(paper, 0.9)
    blended = VehicleModel(dataclasses.replace(
        paper, low_speed=LowSpeed(kinematic_below_mps=2.0, dynamic_above_mps=5.0)), 0.9)
    rng = np.random.default_rng(0)
    for vx in (5.0, 8.0, 14.0, 30.0):
        x = np.r_[rng.normal(size=3), vx, rng.normal(scale=0.3, size=2)]
        u = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)])
        assert np.array_equal(np.asarray(plain.f(x, u)), np.asarray(blended.f(x, u)))
        assert np.array_equal(np.asarray(plain.jac(x, u)[0]), np.asarray(blended.jac(x, u)[0]))
    x, u = np.array([0, 0, 0, 3.0, 0.1, 0.2]), np.array([0.1, 0.02])
    assert not np.allclose(np.asarray(plain.f(x, u)), np.asarray(blended.f(x, u)))


@pytest.mark.parametrize("vx", [0.0, 0.4])
def test_derivatives_are_finite_at_and_near_rest(bmw, vx):
    for x in ([0, 0, 0, vx, 0, 0], [1, 2, 0.3, vx, 0.05, -0.1]):
        for u in ([0.0, 0.0], [0.8, 0.1], [-1.0, -0.2]):
            A, B = bmw.jac(x, u)
            assert np.all(np.isfinite(np.asarray(bmw.f(x, u))))
            assert np.all(np.isfinite(np.asarray(A))) and np.all(np.isfinite(np.asarray(B)))
            spin = bmw.spin_state(np.asarray(x, float), u[1])
            assert np.all(np.isfinite(np.asarray(bmw.f_spin(spin, u))))


def test_kinematic_regime_follows_the_kinematic_single_track_model(bmw):
    """Below ``kinematic_below_mps`` a state on the kinematic single-track model's manifold
    (ẏ = ẋ·b·tan δ/L, ψ̇ = ẋ·tan δ/L) stays on it, and a car at rest with no slip stays at
    rest."""
    p = bmw.params
    L, b = p.wheelbase_m, p.cg_to_rear_m
    for vx, delta, sigma in ((1.0, 0.6, 0.05), (0.4, -0.9, -0.02), (1.9, 0.2, 0.1)):
        k = math.tan(delta) / L
        x = np.array([0, 0, 0, vx, vx * b * k, vx * k])
        xdot = np.asarray(bmw.f(x, [delta, sigma])).ravel()
        assert xdot[4] == pytest.approx(b * k * xdot[3], abs=1e-12)
        assert xdot[5] == pytest.approx(k * xdot[3], abs=1e-12)
        assert xdot[3] * sigma > 0  # driving slip accelerates, braking slip brakes
    np.testing.assert_array_equal(np.asarray(bmw.f([0, 0, 0, 0, 0, 0], [0.5, 0.0])).ravel(),
                                  np.zeros(6))


def test_blend_is_continuous_across_its_speeds(bmw):
    low = bmw.params.low_speed
    u = np.array([0.3, 0.05])
    for v in (low.kinematic_below_mps, low.dynamic_above_mps):
        below = np.asarray(bmw.f([0, 0, 0, v - 1e-7, 0.2, 0.1], u)).ravel()
        above = np.asarray(bmw.f([0, 0, 0, v + 1e-7, 0.2, 0.1], u)).ravel()
        np.testing.assert_allclose(below, above, atol=1e-4)


def test_trim_at_rest_is_solved(bmw):
    result = TrimSolver(bmw).solve(TrimSpec(name="straight_0ms",
                                            fix={"vx": 0.0, "front_steer": 0.0},
                                            turn="straight"))
    assert result.success and result.residual < 1e-10
    np.testing.assert_allclose(result.body_state, 0.0, atol=1e-12)
    np.testing.assert_allclose(result.input, 0.0, atol=1e-12)
    assert result.stable


@pytest.mark.parametrize("model", ["ideal", "high_fidelity"])
def test_plant_brakes_through_standstill_without_nan_or_jump(bmw, model):
    """From 4 m/s the plant brakes to ẋ = 0, holds there and drives off again: every state
    finite, no step changes the speed by more than the tires' friction limit allows, and the
    sideslip is masked near standstill."""
    dt = 0.05
    plant = Plant(bmw.params, 0.9, PlantConfig(model=model, noise_std=[0.0] * 6), dt, 0.001)
    x = plant.initial_state(np.array([0, 0, 0, 4.0, 0, 0]), np.array([0.05, 0.0]))
    states = [x]
    for k in range(120):
        slip = -0.05 if k < 40 else (0.05 if k >= 80 else 0.0)
        x = plant.step(x, np.array([0.05, slip]))
        states.append(x)
    states = np.array(states)
    assert np.all(np.isfinite(states))
    assert states[:, 3].min() < HOLD_TOL_MPS < states[-1, 3]  # it did stop, and drove off
    assert states[:, 3].min() >= -HOLD_TOL_MPS  # without rolling backwards
    peak = bmw.params.tire.longitudinal.b[1] / 1000  # D/Fz of the tire [-]
    max_accel = 0.9 * peak * GRAVITY
    assert np.abs(np.diff(states[:, 3])).max() <= max_accel * dt
    # the sideslip metric stays masked where the car is slower than MIN_SLIP_SPEED_MPS
    beta = sideslip(states[:, :6])
    slow = np.hypot(states[:, 3], states[:, 4]) < MIN_SLIP_SPEED_MPS
    assert slow.any() and np.all(np.isnan(beta[slow])) and np.all(np.isfinite(beta[~slow]))


HOLD_TOL_MPS = 1e-3
"""How far below 0 m/s a braked car may get [m/s]: the plant's RK4 step (1 ms) can carry the
braked wheel a step past ω = 0 before the brake holds it (measured: −0.77 mm/s, wheel at
−2.2 mrad/s, stopping from 2 m/s at σ_r = −0.1)."""


def _braked(bmw, model, start_speed, seconds, slip=-0.1):
    """The plant's states, every control period (0.05 s), with the brake command σ_r held
    from a straight run at ``start_speed`` [m/s] for ``seconds`` [s]."""
    dt = 0.05
    plant = Plant(bmw.params, 0.9, PlantConfig(model=model, noise_std=[0.0] * 6), dt, 0.001)
    x = plant.initial_state(np.array([0, 0, 0, start_speed, 0, 0]), np.array([0.0, 0.0]))
    states = [x]
    for _ in range(round(seconds / dt)):
        x = plant.step(x, np.array([0.0, slip]))
        states.append(x)
    return plant, np.array(states)


@pytest.mark.parametrize("model", ["ideal", "high_fidelity"])
@pytest.mark.parametrize("slip", [-0.1, -0.95])
def test_a_car_braked_at_rest_stays_at_rest(bmw, model, slip):
    """Regression (USA_US101-4_3's closed loop rolled back to −0.17 m/s at rest): a brake is
    friction, it holds a stopped wheel but cannot turn it backwards. Braked at rest for 5 s
    the car does not move (it reversed to −17 m/s with wheel spin, −23 m/s with ideal slip
    control), and the achieved slip is the locked wheel's, 0 at rest."""
    plant, states = _braked(bmw, model, 0.0, 5.0, slip)
    assert np.all(np.isfinite(states))
    assert np.abs(states[:, 3]).max() <= HOLD_TOL_MPS
    assert np.abs(states[:, 0]).max() <= HOLD_TOL_MPS * 5.0
    if model == "high_fidelity":
        assert states[:, 6:8].min() >= -HOLD_TOL_MPS / bmw.params.wheel_radius_m
    assert plant.rear_slip(states[-1], np.array([0.0, slip])) == pytest.approx(0.0, abs=0.01)


@pytest.mark.parametrize("model", ["ideal", "high_fidelity"])
def test_a_stop_to_rest_from_2_mps_ends_at_rest_and_holds(bmw, model):
    """Braking at σ_r = −0.1 from 2 m/s: the speed falls monotonically (to the tolerance) to
    rest within the friction-limited time and stays there for the rest of the 5 s, never
    below 0; the stopping distance is at least the friction-limited v²/(2μg·D)."""
    _, states = _braked(bmw, model, 2.0, 5.0)
    speed = states[:, 3]
    assert np.all(np.isfinite(states))
    assert speed.min() >= -HOLD_TOL_MPS
    assert np.all(np.diff(speed) <= HOLD_TOL_MPS)
    at_rest = np.flatnonzero(np.abs(speed) <= HOLD_TOL_MPS)
    assert at_rest.size and at_rest[0] * 0.05 < 3.0  # stopped …
    assert np.all(np.abs(speed[at_rest[0]:]) <= HOLD_TOL_MPS)  # … and held
    peak = bmw.params.tire.longitudinal.b[1] / 1000  # D/Fz of the tire [-]
    assert states[-1, 0] >= 2.0**2 / (2 * 0.9 * peak * GRAVITY)


@pytest.mark.parametrize("vx", [0.5, 2.0, 11.0])
def test_the_ideal_plants_brake_limit_changes_nothing_while_rolling(bmw, vx):
    """While the car rolls, a braking command is above the locked wheel's slip, so the ideal
    plant's step is bit-identical to the model's own RK4 (the controller's prediction)."""
    plant = Plant(bmw.params, 0.9, PlantConfig(model="ideal"), 0.05, 0.001)
    x, u = np.array([0, 0, 0, vx, 0.01, 0.02]), np.array([0.02, -0.1])
    raw = np.asarray(plant.model.rk4(0.05, 50)(x, u)).ravel()
    assert np.array_equal(plant.step(x, u), raw)
    assert plant.rear_slip(x, u) == -0.1


def test_bmw_is_commonroads_vehicle_2():
    vm = pytest.importorskip("vehiclemodels.parameters_vehicle2")
    cr = vm.parameters_vehicle2()
    p = load_vehicle(BMW).params
    assert (p.length_m, p.width_m) == (cr.l, cr.w) == (4.508, 1.61)
    assert (p.mass_kg, p.yaw_inertia_kgm2) == (cr.m, cr.I_z)
    assert (p.cg_to_front_m, p.cg_to_rear_m, p.wheel_radius_m) == (cr.a, cr.b, cr.R_w)
    assert p.limits.max_steer_rad == cr.steering.max
    assert p.limits.max_steer_rate_radps == cr.steering.v_max
    assert p.low_speed is not None


def test_bmw_tire_is_commonroads_pure_slip_formula():
    """Our BNP87 curves with the converted coefficients equal CommonRoad's own pure-slip
    magic formula (its shifts set to zero, which our tire does not have) to 2e-5 of Fz; the
    residue is the smooth load floor."""
    pytest.importorskip("vehiclemodels")
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
    from vehiclemodels.utils.tire_model import formula_lateral, formula_longitudinal

    tire = parameters_vehicle2().tire
    tire.p_hx1 = tire.p_vx1 = 0.0
    ours = load_vehicle(BMW).params.tire
    for fz in (1500.0, 2404.0, 2958.0, 5000.0):
        for alpha in np.linspace(-0.5, 0.5, 11):
            # CommonRoad's slip angle has the opposite sign (its p_ky1 < 0)
            theirs = -formula_lateral(alpha, 0.0, fz, tire)[0]
            assert float(lateral_pure(alpha, fz, ours.lateral)) == pytest.approx(
                theirs, abs=2e-5 * fz)
        for kappa in np.linspace(-0.8, 0.8, 9):
            theirs = formula_longitudinal(-kappa, 0.0, fz, tire)  # its slip is −κ
            assert float(longitudinal_pure(kappa, fz, ours.longitudinal)) == pytest.approx(
                theirs, abs=2e-5 * fz)
