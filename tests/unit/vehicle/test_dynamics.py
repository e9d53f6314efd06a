"""The numpy form of the four-wheel model (mplib.vehicle.dynamics): the same equations as the
CasADi functions every build uses, and runnable on what a library stores, without casadi."""

import os
import subprocess
import sys

import numpy as np
import pytest

from mplib.library import read_library
from mplib.vehicle.dynamics import NUMPY, Dynamics, library_params
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import load_vehicle, vehicle_from_yaml_text
from tests.conftest import CONFIGS
from tests.paths import ROOT
from tests.unit.vehicle.test_tire_options import EVERY_OPTION, _id

VEHICLES = sorted((CONFIGS / "vehicles").glob("*.yaml"))


def _states(n: int = 64, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Body states [ẋ, ẏ, ψ̇] from rest (the low-speed blend) to 30 m/s, sliding and turning,
    and inputs [δ_f, σ_r] braking to driving: (n, 3), (n, 2)."""
    rng = np.random.default_rng(seed)
    xb = np.c_[rng.uniform(0.0, 30.0, n), rng.uniform(-2.0, 2.0, n), rng.uniform(-1.0, 1.0, n)]
    u = np.c_[rng.uniform(-0.4, 0.4, n), rng.uniform(-0.3, 0.3, n)]
    return xb, u


def _agree(params, mu: float) -> None:
    xb, u = _states()
    symbolic = VehicleModel(params, mu)
    numeric = Dynamics(params, mu, NUMPY)
    expected = np.array([np.asarray(symbolic.f_body(a, b)).ravel() for a, b in zip(xb, u,
                                                                                    strict=True)])
    np.testing.assert_allclose(numeric.body_rate(xb.T, u.T).T, expected, rtol=1e-12, atol=1e-9)
    x = np.c_[np.zeros((len(xb), 2)), np.linspace(-3.0, 3.0, len(xb)), xb]
    full = np.array([np.asarray(symbolic.f(a, b)).ravel() for a, b in zip(x, u, strict=True)])
    np.testing.assert_allclose(numeric.rate(x.T, u.T).T, full, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("path", VEHICLES, ids=lambda p: p.stem)
def test_the_numpy_form_is_the_casadi_model_of_every_vehicle(path):
    """The blend at low speed (bmw_320i has one), resistance and load transfer included."""
    params = load_vehicle(path).params
    _agree(params, 0.9)
    _agree(params.with_switches(longitudinal=True, lateral=True, resistance=True), 0.55)


@pytest.mark.parametrize("opts", EVERY_OPTION, ids=_id)
def test_the_numpy_form_is_the_casadi_model_under_every_tire_option(paper_vehicle, opts):
    _agree(paper_vehicle.params.with_tire_options(**opts), 0.55)


def test_a_librarys_stored_parameters_give_the_same_dynamics_as_its_vehicle_file():
    """library_params reads the /vehicle attributes (numpy and h5py); the result is the one
    of the library's resolved vehicle YAML, to the bit."""
    lib = read_library(ROOT / "libraries" / "paper_car_mu090.h5")
    xb, u = _states(seed=1)
    stored = Dynamics(library_params(lib.vehicle), lib.mu).body_rate(xb.T, u.T)
    from_yaml = Dynamics(vehicle_from_yaml_text(lib.configs["vehicle"]), lib.mu)
    np.testing.assert_array_equal(stored, from_yaml.body_rate(xb.T, u.T))
    assert library_params(lib.vehicle).low_speed is None  # the paper car has no blend


def test_the_numpy_form_imports_no_casadi_and_no_yaml():
    code = ("import sys, mplib.vehicle.dynamics, mplib.planning.entry; "
            "bad = [m for m in ('casadi', 'yaml', 'pydantic', 'mplib.config') "
            "if m in sys.modules]; sys.exit(bool(bad))")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    assert subprocess.run([sys.executable, "-c", code], env=env, check=False).returncode == 0
