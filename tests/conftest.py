"""Shared, session-cached fixtures (models and solved trims are built once)."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


@pytest.fixture(scope="session")
def paper_vehicle():
    from mplib.vehicle.params import load_vehicle

    return load_vehicle(CONFIGS / "vehicles" / "paper_car.yaml")


@pytest.fixture(scope="session")
def model(paper_vehicle):
    from mplib.vehicle.model import VehicleModel

    return VehicleModel(paper_vehicle.params, 0.55)


@pytest.fixture(scope="session")
def default_trims():
    from mplib.pipeline import build_trims

    return build_trims(CONFIGS / "trims" / "default.yaml", None)


@pytest.fixture(scope="session")
def built_library(tmp_path_factory):
    """A library with trims and the default maneuvers, built once per session."""
    from mplib.pipeline import build_maneuvers, build_trims

    path = tmp_path_factory.mktemp("library") / "lib.h5"
    build_trims(CONFIGS / "trims" / "default.yaml", path)
    build = build_maneuvers(CONFIGS / "maneuvers" / "default.yaml", path)
    return path, build


@pytest.fixture(scope="session")
def planning_library(tmp_path_factory):
    """A copy of the shipped library with the value functions of the planning scenarios."""
    import shutil

    from mplib.pipeline import solve_dp

    path = tmp_path_factory.mktemp("planning") / "lib.h5"
    shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", path)
    builds = {}
    for name in ("corner_drift", "lane_change_120", "lane_change_140", "lane_change_160"):
        builds[name] = solve_dp(CONFIGS / "scenarios" / f"{name}.yaml", path)
    return path, builds


def _package_data_digests() -> dict[str, str]:
    import hashlib

    data = ROOT / "mplib" / "data"
    return {str(p.relative_to(data)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(data.rglob("*")) if p.is_file() and p.suffix != ".pyc"}


@pytest.fixture(scope="session", autouse=True)
def shipped_files_stay_inputs():
    """Across the whole suite: no test (and no command it runs) changes the package data or
    leaves a library in the checkout."""
    before = _package_data_digests()
    stray = set(ROOT.glob("*.h5"))
    yield
    assert _package_data_digests() == before, "the package data changed during the tests"
    assert set(ROOT.glob("*.h5")) == stray, "a test left a library in the checkout"
