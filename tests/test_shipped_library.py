"""The shipped default library is what the shipped configs build (determinism, provenance)."""

import numpy as np
import pytest

from mplib.library import read_library

from .conftest import ROOT

SHIPPED = ROOT / "libraries" / "paper_car_mu055.h5"
# Stated tolerances: trims are roots polished to 1e-10 (1e-9 on values); maneuvers are IPOPT
# solutions at tol 1e-9, identical on one machine and within 1e-6 across BLAS builds.
TRIM_TOL, MANEUVER_TOL = 1e-9, 1e-6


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
    shipped, rebuilt = pair
    assert shipped.vehicle_hash == rebuilt.vehicle_hash
    assert shipped.config_hash == rebuilt.config_hash, "configs changed: run `make library`"
    assert list(shipped.trims) == list(rebuilt.trims)
    for name, t in shipped.trims.items():
        r = rebuilt.trims[name]
        np.testing.assert_allclose(t.body_state, r.body_state, atol=TRIM_TOL)
        np.testing.assert_allclose(t.input, r.input, atol=TRIM_TOL)
        assert t.stable == r.stable
    assert list(shipped.maneuvers) == list(rebuilt.maneuvers)
    for name, m in shipped.maneuvers.items():
        r = rebuilt.maneuvers[name]
        for field in ("t", "state", "input", "displacement"):
            np.testing.assert_allclose(getattr(m, field), getattr(r, field), atol=MANEUVER_TOL,
                                       err_msg=f"{name}.{field}")
        assert m.alpha_max == pytest.approx(r.alpha_max, abs=MANEUVER_TOL)
    assert shipped.clothoid["attrs"]["k_lateral"] == pytest.approx(
        rebuilt.clothoid["attrs"]["k_lateral"], abs=1e-12)
