"""Maneuvers: endpoints, displacement, α_max, closed-loop landing, mirror symmetry, refusals."""

import math
import shutil

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import CubicSpline

from mplib.errors import ConfigError, SolveError
from mplib.library import read_library
from mplib.pipeline import build_maneuvers
from mplib.primitives.maneuvers import ManeuverOptimizer, load_maneuvers_config
from mplib.vehicle.model import mirror_input, mirror_state
from tests.conftest import CONFIGS

MANEUVERS = CONFIGS / "maneuvers" / "default.yaml"


@pytest.fixture(scope="module")
def lib(built_library):
    return read_library(built_library[0])


def test_every_maneuver_of_the_config_is_stored(lib):
    names = [m.name for m in load_maneuvers_config(MANEUVERS).config.maneuvers]
    assert list(lib.maneuvers) == names
    assert {m.paper_id for m in lib.maneuvers.values()} >= {f"p{i}" for i in range(1, 10)}


def test_maneuvers_start_and_end_in_their_trims(lib):
    for m in lib.maneuvers.values():
        a, b = lib.trims[m.from_trim], lib.trims[m.to_trim]
        np.testing.assert_allclose(m.state[0], [0, 0, 0, *a.body_state], atol=1e-8)
        np.testing.assert_allclose(m.input[0], a.input, atol=1e-8)
        np.testing.assert_allclose(m.state[-1, 3:], b.body_state, atol=1e-7)
        np.testing.assert_allclose(m.input[-1], b.input, atol=1e-8)
        assert m.t[-1] == pytest.approx(m.duration)


def test_lane_changes_reach_their_offset(lib):
    cfg = {s.name: s for s in load_maneuvers_config(MANEUVERS).config.maneuvers}
    for name, spec in cfg.items():
        if spec.lateral_offset is not None:
            d = lib.maneuvers[name].displacement
            assert d[1] == pytest.approx(spec.lateral_offset, abs=1e-7)
            assert d[2] == pytest.approx(0.0, abs=1e-7)


def test_inputs_respect_bounds_and_rates(lib, model):
    lim = model.params.limits
    for m in lib.maneuvers.values():
        assert np.all(np.abs(m.input[:, 0]) <= lim.max_steer_rad + 1e-9)
        assert np.all((m.input[:, 1] >= lim.min_rear_slip - 1e-9)
                      & (m.input[:, 1] <= lim.max_rear_slip + 1e-9))
        rate = np.diff(m.input, axis=0) / np.diff(m.t)[:, None]
        assert np.all(np.abs(rate[:, 0]) <= lim.max_steer_rate_radps + 1e-7)
        assert np.all(np.abs(rate[:, 1]) <= lim.max_rear_slip_rate_ps + 1e-7)


def test_displacement_is_integral_of_rotated_body_velocity(lib):
    """ΔX, ΔY = ∫ R(ψ(t))·[ẋ, ẏ] dt and Δψ = ∫ψ̇ dt, from the stored body states alone."""
    for m in lib.maneuvers.values():
        vx, vy, r = (CubicSpline(m.t, m.state[:, i]) for i in (3, 4, 5))
        psi = r.antiderivative()

        def world_velocity(t, axis, vx=vx, vy=vy, psi=psi):
            c, s = math.cos(psi(t)), math.sin(psi(t))
            return vx(t) * c - vy(t) * s if axis == 0 else vx(t) * s + vy(t) * c

        T = m.t[-1]
        dX, dY = (quad(world_velocity, 0, T, args=(axis,), limit=200)[0] for axis in (0, 1))
        np.testing.assert_allclose(m.displacement, [dX, dY, psi(T)], atol=2e-3)
        np.testing.assert_allclose(m.displacement, m.state[-1, :3], atol=1e-12)


def test_alpha_max_is_the_largest_front_slip_angle(lib, model):
    for m in lib.maneuvers.values():
        alpha = np.array([np.asarray(model.tire_info(x[3:], u)[0]).ravel()[:2]
                          for x, u in zip(m.state, m.input, strict=True)])
        assert m.alpha_max == pytest.approx(np.abs(alpha).max(), rel=1e-9)


def test_closed_loop_replay_lands(lib, model):
    cfg = load_maneuvers_config(MANEUVERS).config
    opt = ManeuverOptimizer(model, cfg)
    for m in lib.maneuvers.values():
        h = m.t[1] - m.t[0]
        sim = opt.replay(m.state, m.input, m.feedback_gain, h, cfg.solver.replay_substeps)
        err = np.linalg.norm(sim[-1, 3:] - lib.trims[m.to_trim].body_state)
        assert err == pytest.approx(m.landing_error, rel=1e-6, abs=1e-12)
        assert err < cfg.solver.landing_tolerance


def test_feedback_holds_the_unstable_drift_trim(lib, model):
    """Continuing in the drift trim after the maneuver: feedback keeps it, open loop loses it."""
    m = lib.maneuvers["straight_to_drift_left"]
    trim = lib.trims["drift_left"]
    cfg = load_maneuvers_config(MANEUVERS).config
    opt = ManeuverOptimizer(model, cfg)
    h, n = m.t[1] - m.t[0], 80  # 4 s more in the trim
    ref = np.tile([0, 0, 0, *trim.body_state], (n, 1))  # body-state reference only
    ref[0] += [0, 0, 0, 0.05, 0.05, 0.02]  # start with a small disturbance
    inp = np.tile(trim.input, (n, 1))
    K = np.tile(m.feedback_gain[-1], (n, 1, 1))
    K[:, :, :3] = 0.0  # feed back body states only
    closed = opt.replay(ref, inp, K, h, 5)
    opened = opt.replay(ref, inp, np.zeros_like(K), h, 5)
    err = lambda sim: np.linalg.norm(sim[-1, 3:] - trim.body_state)  # noqa: E731
    assert err(closed) < 0.01 < err(opened)


@pytest.mark.parametrize("left, right", [("straight_to_left_turn", "straight_to_right_turn"),
                                         ("left_turn_to_straight", "right_turn_to_straight"),
                                         ("straight_to_drift_left", "straight_to_drift_right"),
                                         ("drift_left_to_straight", "drift_right_to_straight")])
def test_mirrored_maneuvers_are_mirror_images(lib, left, right):
    a, b = lib.maneuvers[left], lib.maneuvers[right]
    np.testing.assert_allclose(b.state, np.array([mirror_state(x) for x in a.state]), atol=1e-6)
    np.testing.assert_allclose(b.input, np.array([mirror_input(u) for u in a.input]), atol=1e-6)


def test_clothoid_coefficient_stored(lib):
    k = lib.clothoid["attrs"]["k_lateral"]
    # front axle share of the weight times the tire's peak-to-load ratio ≈ 0.507·0.9
    assert 0.40 < k < 0.50
    assert lib.clothoid["attrs"]["a_min"] < lib.clothoid["attrs"]["a_max"]


def _config(tmp_path, body):
    cfg = tmp_path / "m.yaml"
    cfg.write_text(f"vehicle: {CONFIGS / 'vehicles' / 'paper_car.yaml'}\nmu: 0.55\n{body}")
    return cfg


def test_missing_trim_is_refused_naming_it(tmp_path, built_library):
    body = "maneuvers:\n  - {name: x, from: straight, to: moonwalk, duration: 1}\n"
    cfg = _config(tmp_path, body)
    with pytest.raises(ConfigError, match="to trim 'moonwalk' is not in the library"):
        build_maneuvers(cfg, built_library[0])


def test_other_mu_is_refused_naming_both(tmp_path, built_library):
    cfg = tmp_path / "m.yaml"
    cfg.write_text(MANEUVERS.read_text().replace("mu: 0.55", "mu: 0.9").replace(
        "../vehicles/paper_car.yaml", str(CONFIGS / "vehicles" / "paper_car.yaml")))
    with pytest.raises(ConfigError, match=r"mu = 0.55.*mu = 0.9"):
        build_maneuvers(cfg, built_library[0])


def test_other_vehicle_is_refused_naming_both(tmp_path, built_library):
    cfg = _config(tmp_path, "maneuvers:\n  - {name: x, from: straight, to: straight, "
                  "duration: 1}\n").read_text().replace("paper_car.yaml", "compact_car.yaml")
    path = tmp_path / "c.yaml"
    path.write_text(cfg)
    with pytest.raises(ConfigError, match=r"'paper_car'.*'compact_car'"):
        build_maneuvers(path, built_library[0])


def test_failed_maneuver_stores_nothing_without_keep_going(tmp_path, built_library):
    target = tmp_path / "lib.h5"
    shutil.copy(built_library[0], target)
    before = target.read_bytes()
    body = ("maneuvers:\n"
            "  - {name: fine, from: straight, to: left_turn, duration: 1.5}\n"
            "  - {name: too_fast, from: straight, to: drift_left, duration: 0.1}\n")
    cfg = _config(tmp_path, body)
    with pytest.raises(SolveError, match="too_fast"):
        build_maneuvers(cfg, target)
    assert target.read_bytes() == before
    build = build_maneuvers(cfg, target, keep_going=True)
    assert [r.name for r in build.failed] == ["too_fast"]
    stored = read_library(target)
    assert list(stored.maneuvers) == ["fine"] and set(stored.trims) == set(lib_trims(before))


def lib_trims(data: bytes):
    import io

    import h5py

    with h5py.File(io.BytesIO(data), "r") as f:
        return list(f["trims"])


def test_gain_check_is_stored_and_consistent(built_library):
    """Each maneuver stores what its TVLQR gains do from the perturbed starts: they beat the
    open loop on the turn, and the tolerated ẋ perturbation agrees with the errors."""
    from mplib.library import read_library
    from mplib.primitives.maneuvers import GAIN_CHECK_PERTURBATIONS

    path, build = built_library
    lib = read_library(path)
    tolerance = build.loaded.config.solver.landing_tolerance
    speeds = np.array([abs(d) if w == "vx" else np.nan for w, _, d in GAIN_CHECK_PERTURBATIONS])
    for name, m in lib.maneuvers.items():
        errors = np.asarray(m.extra["perturbed_landing_errors"])
        tolerated = m.extra["tolerated_speed_error_mps"]
        assert errors.shape == (len(GAIN_CHECK_PERTURBATIONS),) and np.all(errors >= 0), name
        within = speeds <= tolerated + 1e-12
        assert np.all(errors[within] <= tolerance), name
        larger = speeds[speeds > tolerated + 1e-12]
        if larger.size:  # the next larger |Δẋ| of the set misses, on one side at least
            nxt = larger.min()
            assert np.any(errors[np.isclose(speeds, nxt)] > tolerance), name
    turn = lib.maneuvers["straight_to_left_turn"]
    r = {x.name: x for x in build.results}["straight_to_left_turn"]
    opt_errors = np.asarray(turn.extra["perturbed_landing_errors"])
    assert np.allclose(opt_errors, r.perturbed_landing_errors)
    # without feedback a ±0.1 m/s start error lands ≈ 0.1 off; the gains cut that ≥ 10×
    assert np.all(opt_errors[[2, 3]] < 0.01)
