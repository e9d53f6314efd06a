"""The model options of issue 13: combined-slip magnitude, similarity form, μ-dependent
stiffness and the slip-ratio definition. Pure-slip limits, mirror symmetry, stiffness
slopes, conversions and refusals, under every option."""

import itertools
import math

import casadi as ca
import numpy as np
import pytest

from mplib.errors import ConfigError
from mplib.primitives.trims import TrimSolver, load_trims_config
from mplib.vehicle.model import (
    VehicleModel,
    input_slip_ratio,
    mirror_input,
    mirror_state,
    tire_slip_ratio,
)
from mplib.vehicle.params import load_vehicle
from mplib.vehicle.tire import combined_forces, lateral_pure, longitudinal_pure
from tests.conftest import CONFIGS

FZ = 4500.0
TIRE_OPTIONS = [
    {"combined_slip": c, "similarity_form": f}
    for c, f in itertools.product(("norm", "bnp87"), ("magnitude", "slip_vector", "curve"))
]
EVERY_OPTION = [
    {**t, "stiffness_mu_exponent": e, "slip_ratio_definition": d}
    for t, e, d in itertools.product(TIRE_OPTIONS, (0.0, 0.25), ("drive", "falcone"))
]


def _id(opts):
    return ",".join(str(v) for v in opts.values())


def _tire(params, mu, **opts):
    a, k = ca.SX.sym("a"), ca.SX.sym("k")
    fx, fy = combined_forces(a, k, FZ, mu, params.with_tire_options(**opts).tire)
    f = ca.Function("t", [a, k], [fx, fy])
    return lambda alpha, kappa: tuple(float(v) for v in f(alpha, kappa))


def _fy0(alpha, p):
    return float(lateral_pure(alpha, FZ, p.tire.lateral))


def _fx0(kappa, p):
    return float(longitudinal_pure(kappa, FZ, p.tire.longitudinal))


ALPHAS = np.radians([0.5, 2.0, 6.0, 15.0, -4.0])
KAPPAS = [0.02, 0.1, 0.25, -0.05, -0.2]
EXACT = 1e-8
"""'Exact' up to the slip-norm regularisation: s = √(κ² + tan²α + ε²), ε = 1e-6, is off by
ε²/(2s²) ≤ 1.3e-9 relative at the smallest slip above (κ = 0.02)."""


@pytest.mark.parametrize("opts", TIRE_OPTIONS, ids=_id)
def test_pure_slip_is_the_pure_curve_on_the_dry_road(paper_vehicle, opts):
    """μ = 1: every option reads the pure curves exactly when the other slip is zero."""
    p = paper_vehicle.params
    t = _tire(p, 1.0, **opts)
    for a in ALPHAS:
        assert t(a, 0.0) == pytest.approx((0.0, _fy0(a, p)), rel=EXACT, abs=1e-9)
    for k in KAPPAS:
        assert t(0.0, k) == pytest.approx((_fx0(k, p), 0.0), rel=EXACT, abs=1e-9)


def _bnp87_magnitude_pure_kappa(k, mu):
    """Similarity in theoretical slip: σ = κ/(1+κ), σ/μ, back to κ on sign κ's branch."""
    s = abs(k) / (1 + k) / mu
    return s / (1 - s) if k > 0 else s / (1 + s)


@pytest.mark.parametrize("opts", TIRE_OPTIONS, ids=_id)
@pytest.mark.parametrize("mu", [0.3, 0.55])
def test_pure_slip_on_low_friction_follows_the_similarity_form(paper_vehicle, opts, mu):
    """κ = 0: bnp87 equals norm (σ = tan α), per form. α = 0: bnp87 equals norm's
    μ·Fx0(κ/μ) unless the form scales the theoretical slip itself (``magnitude``)."""
    p = paper_vehicle.params
    t = _tire(p, mu, **opts)
    curve = opts["similarity_form"] == "curve"
    for a in ALPHAS:
        a_eval = a / mu if curve else math.atan(math.tan(a) / mu)
        assert t(a, 0.0)[1] == pytest.approx(mu * _fy0(a_eval, p), rel=EXACT)
    for k in KAPPAS:
        if opts["combined_slip"] == "bnp87" and opts["similarity_form"] == "magnitude":
            k_eval = math.copysign(_bnp87_magnitude_pure_kappa(k, mu), k)
        else:
            k_eval = k / mu
        assert t(0.0, k)[0] == pytest.approx(mu * _fx0(k_eval, p), rel=EXACT)


def test_bnp87_reads_the_curves_at_the_theoretical_slip(paper_vehicle):
    """Combined slip, μ = 1: bnp87 reads Fy0 at atan(s/(1+κ)), norm at atan(s)."""
    p = paper_vehicle.params
    a, k = math.radians(8.0), 0.1
    s = math.hypot(k, math.tan(a))
    fy_norm = _tire(p, 1.0)(a, k)[1]
    fy_bnp = _tire(p, 1.0, combined_slip="bnp87")(a, k)[1]
    assert fy_norm == pytest.approx(math.tan(a) / s * _fy0(math.atan(s), p), rel=1e-9)
    assert fy_bnp == pytest.approx(math.tan(a) / s * _fy0(math.atan(s / (1 + k)), p), rel=1e-9)
    sigma = s / (1 + k)
    assert _tire(p, 1.0, combined_slip="bnp87")(a, k)[0] == pytest.approx(
        k / s * _fx0(sigma / (1 - sigma), p), rel=1e-9)


@pytest.mark.parametrize("combined_slip", ["norm", "bnp87"])
@pytest.mark.parametrize("mu_scaling, extra", [("similarity", 0.0), ("vertical", 1.0)])
@pytest.mark.parametrize("e", [0.0, 0.25, 1.0])
def test_stiffness_scales_by_mu_to_the_e(paper_vehicle, combined_slip, mu_scaling, extra, e):
    """Slope of Fy(α) and Fx(κ) at zero slip, against the dry slope: μ^e under similarity
    (μ^(1+e) under vertical scaling, whose own stiffness already scales by μ)."""
    import dataclasses

    p = paper_vehicle.params
    p = dataclasses.replace(p, tire=dataclasses.replace(p.tire, mu_scaling=mu_scaling))
    h = 1e-7
    dry = _tire(p, 1.0, combined_slip=combined_slip, stiffness_mu_exponent=e)
    for mu in (0.3, 0.55):
        wet = _tire(p, mu, combined_slip=combined_slip, stiffness_mu_exponent=e)
        for side in (1, 0):  # 1: cornering stiffness ∂Fy/∂α, 0: slip stiffness ∂Fx/∂κ
            arg = (h, 0.0) if side else (0.0, h)
            ratio = wet(*arg)[side] / dry(*arg)[side]
            assert ratio == pytest.approx(mu ** (e + extra), rel=1e-5)


def test_stiffness_exponent_of_the_group_parameter_file():
    """e = ln 0.84 / ln 0.5 ≈ 0.25 is the 0.84× dry stiffness at μ = 0.5 of issue 13."""
    assert 0.5 ** (math.log(0.84) / math.log(0.5)) == pytest.approx(0.84, rel=1e-12)


# ----------------------------------------------------------- slip-ratio definition
def test_falcone_slip_ratio_converts_to_the_tire_kappa():
    """σ = 1 − v/(ωR) = 0.1 is ωR = v/0.9, κ = ωR/v − 1 = 1/9; braking σ = κ."""
    assert tire_slip_ratio(0.1, "falcone") == pytest.approx(1 / 9, rel=1e-15)
    assert tire_slip_ratio(-0.2, "falcone") == -0.2
    assert tire_slip_ratio(0.1, "drive") == 0.1
    sig = np.linspace(-0.9, 0.9, 37)
    for d in ("drive", "falcone"):
        np.testing.assert_allclose(input_slip_ratio(tire_slip_ratio(sig, d), d), sig,
                                   rtol=0, atol=1e-15)
    v, sigma = 8.0, 0.1
    omega_r = v * (1 + tire_slip_ratio(sigma, "falcone"))
    assert 1 - v / omega_r == pytest.approx(sigma, rel=1e-14)


def test_falcone_model_at_sigma_is_the_drive_model_at_kappa(paper_vehicle):
    p = paper_vehicle.params
    drive = VehicleModel(p, 0.55)
    falcone = VehicleModel(p.with_tire_options(slip_ratio_definition="falcone"), 0.55)
    x = np.array([0, 0, 0.3, 7.5, -1.2, 0.58])
    for sigma in (0.1, 0.0, -0.15):
        kappa = tire_slip_ratio(sigma, "falcone")
        np.testing.assert_allclose(np.asarray(falcone.f(x, [0.02, sigma])),
                                   np.asarray(drive.f(x, [0.02, kappa])), rtol=1e-13)


def test_spin_plant_tracks_the_falcone_slip(paper_vehicle):
    """Wheel-spin plant under falcone: starts on, and settles at, 1 − v/(ωR) = σ_r."""
    from mplib.sim.plant import Plant
    from mplib.sim.settings import PlantConfig

    p = paper_vehicle.params.with_tire_options(slip_ratio_definition="falcone")
    plant = Plant(p, 0.55, PlantConfig(wheel_spin=True), control_dt=0.01, plant_dt=0.001)
    x = plant.initial_state(np.array([0, 0, 0, 10.0, 0, 0]), np.array([0.0, 0.1]))
    # κ = (ωR − v)/√(v² + ε²) = 1/9 exactly; 1 − v/(ωR) = 0.1 up to the ε regularisation.
    assert x[6] * p.wheel_radius_m == pytest.approx(10.0 + math.hypot(10.0, 0.1) / 9, rel=1e-14)
    assert 1 - 10.0 / (x[6] * p.wheel_radius_m) == pytest.approx(0.1, abs=1e-5)
    for _ in range(40):
        x = plant.step(x, np.array([0.0, 0.05]))
    assert plant.rear_slip(x, [0.0, 0.05]) == pytest.approx(0.05, abs=2e-3)
    v = x[3] - p.half_track_m * x[5]
    assert 1 - v / (x[6] * p.wheel_radius_m) == pytest.approx(0.05, abs=2e-3)


# ------------------------------------------------------------------- symmetry
RNG_POINTS = np.random.default_rng(13).uniform(
    [-3, 0.5, -3, -1, -0.4, -0.2], [3, 25, 3, 1, 0.4, 0.25], size=(25, 6))


@pytest.mark.parametrize("opts", EVERY_OPTION, ids=_id)
def test_model_is_mirror_symmetric_under_every_option(paper_vehicle, opts):
    model = VehicleModel(paper_vehicle.params.with_tire_options(**opts), 0.55)
    for psi, vx, vy, r, delta, sigma in RNG_POINTS:
        x = np.array([1.0, 2.0, psi, vx, vy, r])
        u = np.array([delta, sigma])
        d = np.asarray(model.f(x, u)).ravel()
        dm = np.asarray(model.f(mirror_state(x), mirror_input(u))).ravel()
        np.testing.assert_allclose(dm, mirror_state(d), rtol=1e-9, atol=1e-9)


@pytest.fixture(scope="module")
def trim_specs():
    loaded = load_trims_config(CONFIGS / "trims" / "default.yaml")
    return {s.name: s for s in loaded.config.trims}, loaded.config.mu


@pytest.mark.parametrize("opts", [{}, {"combined_slip": "bnp87"},
                                  {"combined_slip": "bnp87", "similarity_form": "curve"},
                                  {"combined_slip": "bnp87", "similarity_form": "slip_vector"},
                                  {"stiffness_mu_exponent": 0.25},
                                  {"slip_ratio_definition": "falcone"}], ids=_id)
def test_left_and_right_trims_mirror_under_every_option(paper_vehicle, trim_specs, opts):
    specs, mu = trim_specs
    model = VehicleModel(paper_vehicle.params.with_tire_options(**opts), mu)
    solver = TrimSolver(model)
    for left, right in (("left_turn", "right_turn"), ("drift_left", "drift_right")):
        a, b = solver.solve(specs[left]), solver.solve(specs[right])
        assert a.residual < 1e-9 and b.residual < 1e-9
        np.testing.assert_allclose(b.body_state, mirror_state(a.body_state), atol=1e-8)
        np.testing.assert_allclose(b.input, mirror_input(a.input), atol=1e-8)
        assert a.stable == b.stable


# ------------------------------------------------------- smoothness, refusals
@pytest.mark.parametrize("opts", TIRE_OPTIONS, ids=_id)
def test_jacobian_finite_and_exact_at_singular_spots(paper_vehicle, opts):
    """κ = 0 with α ≠ 0 (BNP87's branch switch), a near-locked wheel and standstill."""
    model = VehicleModel(paper_vehicle.params.with_tire_options(**opts), 0.55)
    for x, u in (([0, 0, 0.2, 9.0, -0.8, 0.45], [0.02, 0.0]),
                 ([0, 0, 0.2, 9.0, -0.8, 0.45], [0.02, 0.08]),
                 ([0, 0, 0, 8.0, 0.5, 0.1], [0.05, -0.95]),
                 ([0, 0, 0, 0.0, 0.01, 0.01], [0.1, 0.05])):
        x, u = np.array(x, float), np.array(u, float)
        A, B = (np.asarray(m) for m in model.jac(x, u))
        assert np.all(np.isfinite(A)) and np.all(np.isfinite(B))
    x, u = np.array([0, 0, 0.2, 9.0, -0.8, 0.45]), np.array([0.02, 0.08])
    A = np.asarray(model.jac(x, u)[0])
    for j in range(3, 6):
        e = np.zeros(6)
        e[j] = 1e-6
        fd = (np.asarray(model.f(x + e, u)) - np.asarray(model.f(x - e, u))).ravel() / 2e-6
        np.testing.assert_allclose(A[:, j], fd, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("patch, message", [
    ("  combined_slip: norm", "expected 'norm' or 'bnp87'"),
    ("  similarity_form: magnitude", "expected 'magnitude' or 'slip_vector' or 'curve'"),
    ("  stiffness_mu_exponent: 0.0", "expected a value >= 0.0"),
    ("slip_ratio_definition: drive", "expected 'drive' or 'falcone'"),
])
def test_bad_option_refused(tmp_path, patch, message):
    text = (CONFIGS / "vehicles" / "paper_car.yaml").read_text()
    assert patch in text
    key, _ = patch.split(":")
    bad_value = "-0.5" if "exponent" in key else "other"
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(patch, f"{key}: {bad_value}"))
    with pytest.raises(ConfigError, match=message):
        load_vehicle(bad)


def test_unknown_option_name_refused(paper_vehicle):
    with pytest.raises(ValueError, match="unknown model option 'combined'"):
        paper_vehicle.params.with_tire_options(combined="bnp87")


def test_shipped_library_records_the_options():
    from mplib.library import read_library

    lib = read_library(CONFIGS.parent / "libraries" / "paper_car_mu055.h5")
    assert lib.vehicle["tire.combined_slip"] == "norm"
    assert lib.vehicle["tire.similarity_form"] == "magnitude"
    assert lib.vehicle["tire.stiffness_mu_exponent"] == 0.0
    assert lib.vehicle["slip_ratio_definition"] == "drive"


@pytest.mark.slow
def test_library_builds_under_non_default_options(tmp_path):
    """trims → maneuvers with bnp87, the μ^0.25 stiffness and Falcone's σ_r: every maneuver
    converges and lands, and the library's /vehicle records the options."""
    from mplib.library import read_library
    from mplib.pipeline import build_maneuvers, build_trims

    (tmp_path / "vehicles").mkdir()
    (tmp_path / "trims").mkdir()
    (tmp_path / "maneuvers").mkdir()
    car = (CONFIGS / "vehicles" / "paper_car.yaml").read_text()
    for a, b in (("combined_slip: norm", "combined_slip: bnp87"),
                 ("stiffness_mu_exponent: 0.0", "stiffness_mu_exponent: 0.25"),
                 ("slip_ratio_definition: drive", "slip_ratio_definition: falcone")):
        assert a in car
        car = car.replace(a, b)
    (tmp_path / "vehicles" / "paper_car.yaml").write_text(car)
    for kind in ("trims", "maneuvers"):
        text = (CONFIGS / kind / "default.yaml").read_text()
        (tmp_path / kind / "default.yaml").write_text(text)
    lib_path = tmp_path / "lib.h5"
    trims = build_trims(tmp_path / "trims" / "default.yaml", lib_path)
    assert all(r.residual < 1e-9 for r in trims.results)
    build = build_maneuvers(tmp_path / "maneuvers" / "default.yaml", lib_path)
    assert not build.failed
    lib = read_library(lib_path)
    assert lib.vehicle["tire.combined_slip"] == "bnp87"
    assert lib.vehicle["tire.stiffness_mu_exponent"] == 0.25
    assert lib.vehicle["slip_ratio_definition"] == "falcone"
    assert lib.trims["drift_left"].input[1] == 0.1  # σ_r in Falcone's definition
