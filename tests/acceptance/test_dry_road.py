"""The dry-road (μ = 0.9) library: reproducible from its configs, physically sensible, usable."""

import shutil

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from mplib.cli import app
from mplib.library import read_library
from mplib.pipeline import build_maneuvers, build_trims, solve_dp
from mplib.vehicle.params import GRAVITY
from tests.conftest import CONFIGS, ROOT
from tests.helpers import assert_libraries_match

SHIPPED_DRY = ROOT / "libraries" / "paper_car_mu090.h5"
SHIPPED_ICE = ROOT / "libraries" / "paper_car_mu055.h5"
SCENARIO = CONFIGS / "scenarios" / "dry_road.yaml"


@pytest.fixture(scope="module")
def rebuilt(tmp_path_factory):
    """The dry library rebuilt from configs/{trims,maneuvers}/dry.yaml, once per module."""
    path = tmp_path_factory.mktemp("dry") / "dry.h5"
    build_trims(CONFIGS / "trims" / "dry.yaml", path)
    build = build_maneuvers(CONFIGS / "maneuvers" / "dry.yaml", path)
    assert not build.failed
    return read_library(path)


@pytest.fixture(scope="module")
def dry():
    return read_library(SHIPPED_DRY)


@pytest.fixture(scope="module")
def ice():
    return read_library(SHIPPED_ICE)


def test_shipped_dry_library_has_the_pipeline(dry):
    assert dry.mu == 0.9 and dry.vehicle["name"] == "paper_car"
    assert {"vehicle", "trims", "maneuvers"} <= set(dry.configs)
    assert list(dry.trims) == ["straight", "left_turn", "right_turn", "drift_left",
                               "drift_right", "straight_slow"]
    assert {t.paper_id for t in dry.trims.values()} == {"q1", "q2", "q3", "q4", ""}
    assert {m.paper_id for m in dry.maneuvers.values()} >= {f"p{i}" for i in range(1, 10)}
    assert dry.clothoid is not None
    assert dry.value_functions == {}, "the shipped library carries no value functions"


def test_rebuild_equals_shipped_dry_library(dry, rebuilt):
    assert_libraries_match(dry, rebuilt)


def test_dry_straight_trims_have_the_ice_speeds(dry, ice):
    for name in ("straight", "straight_slow"):
        assert dry.trims[name].body_state[0] == pytest.approx(ice.trims[name].body_state[0],
                                                              abs=1e-12)
        np.testing.assert_allclose(dry.trims[name].body_state[1:], 0.0, atol=1e-9)


def test_dry_drift_is_an_unstable_mirror_pair(dry):
    left, right = dry.trims["drift_left"], dry.trims["drift_right"]
    vx, vy, r = left.body_state
    assert r > 0 and vy < 0 and abs(np.arctan2(vy, vx)) >= np.radians(5.0)
    np.testing.assert_allclose(right.body_state, [vx, -vy, -r], atol=1e-9)
    assert not left.stable and not right.stable


def test_dry_road_allows_more_lateral_acceleration(dry, ice):
    """Eq. 10's k·μ·g (the steady lateral acceleration the front axle can give) grows with μ,
    and every trim respects its road's friction bound |ẋ·ψ̇| ≤ μ·g (at a trim ÿ = 0, so ẋ·ψ̇
    is the lateral force over the mass) — the dry drift goes beyond what ice could give."""
    def limit(lib):
        return lib.clothoid["attrs"]["k_lateral"] * lib.mu * GRAVITY

    assert limit(dry) > 1.5 * limit(ice)
    for lib in (dry, ice):
        for name, t in lib.trims.items():
            assert abs(t.body_state[0] * t.body_state[2]) <= lib.mu * GRAVITY, name
    drift = dry.trims["drift_left"].body_state
    assert drift[0] * drift[2] > ice.mu * GRAVITY


def test_plan_on_dry_road_is_feasible(tmp_path):
    lib = tmp_path / "dry.h5"
    shutil.copy(SHIPPED_DRY, lib)
    solve_dp(SCENARIO, lib)
    res = CliRunner().invoke(app, ["plan", str(SCENARIO), "--library", str(lib)])
    assert res.exit_code == 0, res.output
    assert "clothoid_lane_change" in res.output


def test_same_obstacle_is_too_close_on_ice(tmp_path):
    """dry_road.yaml's stopped car 20 m ahead cannot be avoided with the ice library (its
    lane changes need ≥ 23 m): the dry scenario shows what the higher μ buys."""
    scen = yaml.safe_load(SCENARIO.read_text())
    scen.update(mu=0.55, vehicle=str(CONFIGS / "vehicles" / "paper_car.yaml"), library=None)
    ice_scenario = tmp_path / "dry_road_on_ice.yaml"
    ice_scenario.write_text(yaml.safe_dump(scen))
    lib = tmp_path / "ice.h5"
    shutil.copy(SHIPPED_ICE, lib)
    solve_dp(ice_scenario, lib)
    res = CliRunner().invoke(app, ["plan", str(ice_scenario), "--library", str(lib)])
    assert res.exit_code == 3, res.output
