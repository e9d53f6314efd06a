"""Trim equilibria: residuals, stability labels, branches, mirror symmetry, refusals."""

import math

import numpy as np
import pytest

from mplib.errors import ConfigError, SolveError
from mplib.primitives.trims import TrimSolver, TrimSpec, load_trims_config
from mplib.vehicle.model import VehicleModel
from tests.conftest import CONFIGS


def _by_name(build):
    return {r.name: r for r in build.results}


def test_every_trim_residual_below_1e_8(default_trims, model):
    for r in default_trims.results:
        assert r.residual < 1e-8, r.name
        # recompute independently from the model, not from the solver's own number
        res = np.asarray(model.f_body(r.body_state, r.input)).ravel()
        assert np.linalg.norm(res) < 1e-8, r.name


def test_fixed_quantities_are_respected(default_trims):
    t = _by_name(default_trims)
    assert t["straight"].body_state[0] == 11.0 and t["straight"].input[0] == 0.0
    assert t["drift_left"].input.tolist() == [0.0, 0.1]


def test_drift_trim_is_unstable_with_large_opposite_sideslip(default_trims):
    d = _by_name(default_trims)["drift_left"]
    assert abs(d.sideslip_rad) >= math.radians(5)
    assert d.body_state[2] * d.sideslip_rad < 0  # yaw rate and sideslip of opposite sign
    assert not d.stable and max(d.eigenvalues.real) > 0


def test_turn_trims_are_stable(default_trims):
    t = _by_name(default_trims)
    for name in ("straight", "left_turn", "right_turn", "straight_slow"):
        assert t[name].stable, name
    assert t["left_turn"].body_state[2] > 0 > t["right_turn"].body_state[2]


def test_drift_needs_forward_rear_force(default_trims, model):
    """A steady drift balances −m·ẏ·ψ̇ with a net forward rear tire force (σ_r > 0)."""
    d = _by_name(default_trims)["drift_left"]
    fx = np.asarray(model.tire_info(d.body_state, d.input)[3]).ravel()
    m = model.params.mass_kg
    vy, r = d.body_state[1], d.body_state[2]
    assert fx[2] + fx[3] == pytest.approx(-m * vy * r, rel=1e-6)
    assert fx[2] + fx[3] > 0


@pytest.mark.parametrize("left, right", [("left_turn", "right_turn"),
                                         ("drift_left", "drift_right")])
def test_left_and_right_trims_are_mirror_images(default_trims, left, right):
    t = _by_name(default_trims)
    a, b = t[left], t[right]
    np.testing.assert_allclose(b.body_state, a.body_state * [1, -1, -1], atol=1e-8)
    np.testing.assert_allclose(b.input, a.input * [-1, 1], atol=1e-10)
    np.testing.assert_allclose(np.sort(b.eigenvalues.real), np.sort(a.eigenvalues.real),
                               atol=1e-6)


def test_all_roots_are_found(model):
    """At δ_f = 0 and ẋ = 11 m/s there are three equilibria: straight and two drifts."""
    roots, _ = TrimSolver(model).all_roots(
        TrimSpec(name="s", fix={"vx": 11.0, "front_steer": 0.0}, branch="any"))
    beta = np.sort(np.degrees(np.arctan2(roots[:, 1], roots[:, 0])))
    assert len(roots) == 3
    assert beta[0] < -5 and abs(beta[1]) < 1e-6 and beta[2] > 5


def test_no_equilibrium_is_reported_with_smallest_residual(model):
    spec = TrimSpec(name="impossible", fix={"yaw_rate": 2.5, "vx": 30.0})
    with pytest.raises(SolveError, match=r"trim 'impossible'.*smallest residual reached"):
        TrimSolver(model).solve(spec)


def test_resistance_gives_small_positive_straight_slip(paper_vehicle):
    """With drag and rolling resistance the straight trim needs a small driving slip."""
    m = VehicleModel(paper_vehicle.params.with_switches(resistance=True), 0.55)
    r = TrimSolver(m).solve(TrimSpec(name="s", fix={"vx": 11.0, "front_steer": 0.0},
                                     turn="straight"))
    assert 0 < r.input[1] < 0.01 and r.residual < 1e-8


@pytest.mark.parametrize(
    "body, message",
    [
        ("fix: {vx: 11.0}", "fixes exactly 2"),
        ("fix: {vx: 11.0, vy: 0.0, front_steer: 0.0}", "fixes exactly 2"),
        ("fix: {vx: 11.0, speed: 3}", "unknown quantity 'speed'"),
        ("fix: {vx: 11.0, front_steer: 0.0}\n    branch: wild", "expected 'normal'"),
    ],
)
def test_bad_trim_spec_refused(tmp_path, body, message):
    cfg = tmp_path / "t.yaml"
    vehicle = CONFIGS / "vehicles" / "paper_car.yaml"
    cfg.write_text(f"vehicle: {vehicle}\nmu: 0.55\ntrims:\n  - name: x\n    {body}\n")
    with pytest.raises(ConfigError, match=message):
        load_trims_config(cfg)


@pytest.mark.parametrize("mu", ["0.0", "2.5", "-1"])
def test_bad_mu_refused(tmp_path, mu):
    cfg = tmp_path / "t.yaml"
    vehicle = CONFIGS / "vehicles" / "paper_car.yaml"
    cfg.write_text(f"vehicle: {vehicle}\nmu: {mu}\ntrims:\n  - name: x\n"
                   "    fix: {vx: 11.0, front_steer: 0.0}\n")
    with pytest.raises(ConfigError, match="mu"):
        load_trims_config(cfg)


def test_second_vehicle_has_trims(tmp_path):
    """The toolchain is not tied to one car: the compact car has a drift trim too."""
    cfg = tmp_path / "t.yaml"
    vehicle = CONFIGS / "vehicles" / "compact_car.yaml"
    cfg.write_text(f"vehicle: {vehicle}\nmu: 0.55\ntrims:\n"
                   "  - {name: s, fix: {vx: 11.0, front_steer: 0.0}, turn: straight}\n"
                   "  - {name: d, fix: {front_steer: 0.0, rear_slip_ratio: 0.1},"
                   " branch: drift, turn: left}\n")
    from mplib.pipeline import build_trims

    res = {r.name: r for r in build_trims(cfg, None).results}
    assert res["s"].stable and not res["d"].stable and res["d"].residual < 1e-8
