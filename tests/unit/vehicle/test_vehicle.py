"""The four-wheel model and the tire: physics properties, symmetry, regularisation."""

import itertools
import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mplib.errors import ConfigError
from mplib.vehicle.model import VehicleModel, mirror_input, mirror_state
from mplib.vehicle.params import load_vehicle
from mplib.vehicle.tire import combined_forces, lateral_pure, longitudinal_pure
from tests.conftest import CONFIGS


def _tire_fn(params, mu):
    a, k, fz = ca.SX.sym("a"), ca.SX.sym("k"), ca.SX.sym("fz")
    fx, fy = combined_forces(a, k, fz, mu, params.tire)
    return ca.Function("t", [a, k, fz], [fx, fy])


def test_forces_vanish_at_zero_slip(paper_vehicle):
    t = _tire_fn(paper_vehicle.params, 0.55)
    for fz in (2000.0, 5000.0, 8000.0):
        fx, fy = t(0.0, 0.0, fz)
        assert abs(float(fx)) < 1e-6 and abs(float(fy)) < 1e-6


@pytest.mark.parametrize("mu", [0.3, 0.55, 1.0])
def test_force_saturates_near_mu_times_peak(paper_vehicle, mu):
    """Sweeping slip, the largest force equals μ·D(Fz) (D = a1·Fz² + a2·Fz, Fz in kN)."""
    p = paper_vehicle.params
    t = _tire_fn(p, mu)
    fz = 5000.0
    D_lat = p.tire.lateral.a[0] * 5.0**2 + p.tire.lateral.a[1] * 5.0
    D_lon = p.tire.longitudinal.b[0] * 5.0**2 + p.tire.longitudinal.b[1] * 5.0
    alphas = np.radians(np.linspace(0, 40, 2001))
    fy = np.array([float(t(a, 0.0, fz)[1]) for a in alphas])
    kappas = np.linspace(0, 1.0, 2001)
    fx = np.array([float(t(0.0, k, fz)[0]) for k in kappas])
    assert fy.max() == pytest.approx(mu * D_lat, rel=1e-3)
    assert fx.max() == pytest.approx(mu * D_lon, rel=1e-3)
    assert fy[-1] < fy.max()  # past the peak the force falls


def test_similarity_scaling_keeps_cornering_stiffness(paper_vehicle):
    """F = μ·F0(slip/μ): the slope at zero slip does not depend on μ."""
    p = paper_vehicle.params
    slopes = []
    for mu in (0.3, 1.0):
        t = _tire_fn(p, mu)
        slopes.append(float(t(1e-5, 0.0, 5000.0)[1]) / 1e-5)
    assert slopes[0] == pytest.approx(slopes[1], rel=1e-6)


def test_combined_slip_reduces_lateral_force(paper_vehicle):
    """Adding driving slip at a fixed slip angle lowers Fy (shared friction)."""
    t = _tire_fn(paper_vehicle.params, 0.55)
    fy = [float(t(math.radians(8), k, 5000.0)[1]) for k in (0.0, 0.05, 0.1, 0.2)]
    assert all(a > b for a, b in itertools.pairwise(fy))


def test_pure_slip_cases_are_exact(paper_vehicle):
    """Combined formula reduces to the pure curves when the other slip is zero."""
    p = paper_vehicle.params
    t = _tire_fn(p, 1.0)
    for a in np.radians([1, 4, 10]):
        assert float(t(a, 0.0, 4000.0)[1]) == pytest.approx(
            float(lateral_pure(a, 4000.0, p.tire.lateral)), rel=1e-9)
    for k in (0.01, 0.05, 0.2):
        assert float(t(0.0, k, 4000.0)[0]) == pytest.approx(
            float(longitudinal_pure(k, 4000.0, p.tire.longitudinal)), rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    vx=st.floats(0.5, 25), vy=st.floats(-3, 3), r=st.floats(-1, 1),
    delta=st.floats(-0.4, 0.4), sigma=st.floats(-0.2, 0.2), psi=st.floats(-3, 3),
)
def test_model_is_mirror_symmetric(model, vx, vy, r, delta, sigma, psi):
    x = np.array([1.0, 2.0, psi, vx, vy, r])
    u = np.array([delta, sigma])
    d = np.asarray(model.f(x, u)).ravel()
    dm = np.asarray(model.f(mirror_state(x), mirror_input(u))).ravel()
    np.testing.assert_allclose(dm, mirror_state(d), rtol=1e-9, atol=1e-9)


def test_pose_kinematics_rotate_body_velocity(model):
    """eq. 2d–2e: Ẋ, Ẏ are the body velocity rotated by ψ, and ψ̇ is the yaw rate."""
    x = np.array([0.0, 0.0, 0.7, 10.0, 1.0, 0.3])
    d = np.asarray(model.f(x, [0.05, 0.0])).ravel()
    c, s = math.cos(0.7), math.sin(0.7)
    np.testing.assert_allclose(d[:3], [10 * c - 1 * s, 10 * s + 1 * c, 0.3], rtol=1e-12)


@pytest.mark.parametrize("vx", [1e-3, 0.0, -1e-3])
def test_derivatives_finite_at_standstill(model, vx):
    x = np.array([0, 0, 0, vx, 0.01, 0.01])
    u = np.array([0.1, 0.05])
    A, B = model.jac(x, u)
    assert np.all(np.isfinite(np.asarray(model.f(x, u))))
    assert np.all(np.isfinite(np.asarray(A))) and np.all(np.isfinite(np.asarray(B)))


def test_jacobian_matches_finite_differences(model):
    x = np.array([0.0, 0.0, 0.2, 9.0, -0.8, 0.45])
    u = np.array([0.02, 0.08])
    A = np.asarray(model.jac(x, u)[0])
    h = 1e-6
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        fd = (np.asarray(model.f(x + e, u)) - np.asarray(model.f(x - e, u))).ravel() / (2 * h)
        np.testing.assert_allclose(A[:, j], fd, rtol=1e-5, atol=1e-5)


def test_straight_coasting_without_resistance_is_equilibrium(model):
    d = np.asarray(model.f([0, 0, 0, 11, 0, 0], [0, 0])).ravel()
    np.testing.assert_allclose(d, [11, 0, 0, 0, 0, 0], atol=1e-12)


def test_resistance_decelerates(paper_vehicle):
    m = VehicleModel(paper_vehicle.params.with_switches(resistance=True), 0.55)
    d = np.asarray(m.f([0, 0, 0, 11, 0, 0], [0, 0])).ravel()
    assert d[3] < -0.1


def test_load_transfer_conserves_total_load(paper_vehicle):
    """Load transfer moves load between wheels but keeps the sum m·g."""
    p = paper_vehicle.params.with_switches(longitudinal=True, lateral=True)
    m = VehicleModel(p, 0.55)
    info = m.tire_info([10.0, 0.3, 0.4], [0.08, 0.1])
    fz = np.asarray(info[2]).ravel()
    assert fz.sum() == pytest.approx(p.mass_kg * 9.81, rel=1e-12)
    assert fz[1] > fz[0] and fz[3] > fz[2]  # left turn loads the right (outer) wheels


def test_spin_plant_tracks_slip_ratio(model):
    """The sliding-mode controller drives the rear slip ratio to the command."""
    step = model.rk4(0.001, 1, f=model.f_spin)
    x = model.spin_state(np.array([0, 0, 0, 10.0, 0, 0]), 0.0)
    for _ in range(300):
        x = np.asarray(step(x, [0.0, 0.05])).ravel()
    R, vx = model.params.wheel_radius_m, x[3]
    kappa = (x[6] * R - vx) / math.sqrt(vx**2 + model.params.speed_eps_mps**2)
    assert kappa == pytest.approx(0.05, abs=2e-3)


def test_spin_plant_agrees_with_ideal_model_once_slip_settles(model):
    x6 = np.array([0, 0, 0, 11.0, 0.0, 0.0])
    u = np.array([0.05, 0.02])
    x8 = model.spin_state(x6, 0.02)
    d8 = np.asarray(model.f_spin(x8, u)).ravel()
    d6 = np.asarray(model.f(x6, u)).ravel()
    np.testing.assert_allclose(d8[:6], d6, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize(
    "patch, message",
    [
        ("mass_kg: -5.0", "mass_kg: expected a value > 0.0"),
        ("mass_kg: heavy", "mass_kg: expected a number"),
        ("colour: red", "unknown key 'colour'"),
    ],
)
def test_bad_vehicle_config_refused(tmp_path, patch, message):
    text = (CONFIGS / "vehicles" / "paper_car.yaml").read_text()
    key = patch.split(":")[0]
    lines = [ln for ln in text.splitlines() if not ln.startswith(key + ":")]
    bad = tmp_path / "bad.yaml"
    bad.write_text("\n".join([patch, *lines]))
    with pytest.raises(ConfigError, match=message):
        load_vehicle(bad)


def test_unsourced_number_refused(tmp_path):
    text = (CONFIGS / "vehicles" / "paper_car.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace('  mass_kg: "Gray', '  unused: "Gray'))
    with pytest.raises(ConfigError, match="no source given for 'mass_kg'"):
        load_vehicle(bad)


def test_every_shipped_vehicle_loads():
    for path in sorted((CONFIGS / "vehicles").glob("*.yaml")):
        assert load_vehicle(path).params.mass_kg > 0


def test_mu_out_of_range_refused(paper_vehicle):
    with pytest.raises(ValueError, match="mu"):
        VehicleModel(paper_vehicle.params, 0.0)
