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
