"""The shipped default library is what the shipped configs build (determinism, provenance)."""

import pytest

from mplib.library import read_library
from tests.conftest import ROOT
from tests.helpers import assert_libraries_match

SHIPPED = ROOT / "libraries" / "paper_car_mu055.h5"


@pytest.fixture(scope="module")
def pair(built_library):
    return read_library(SHIPPED), read_library(built_library[0])


def test_shipped_library_has_the_pipeline(pair):
    shipped, _ = pair
    assert shipped.mu == 0.55 and shipped.vehicle["name"] == "paper_car"
    assert {"vehicle", "trims", "maneuvers"} <= set(shipped.configs)
    assert {m.paper_id for m in shipped.maneuvers.values()} >= {f"p{i}" for i in range(1, 10)}
    assert shipped.clothoid is not None


def test_rebuild_equals_shipped_within_tolerance(pair):
    assert_libraries_match(*pair)
