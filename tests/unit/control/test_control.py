"""The NMPC path follower: trims are fixed points, bounds hold, failures fall back."""

import json

import numpy as np
import pytest

from mplib.control.nmpc import NMPC
from mplib.control.settings import MPCSettings
from mplib.planning.motion import trim_arc


@pytest.fixture(scope="module")
def mpc_setup(model, default_trims):
    trims = {r.name: r for r in default_trims.results}
    return model, trims


def _trim_reference(trim, pose, n, dt):
    poses = trim_arc(trim.body_state, pose, dt * np.arange(1, n + 1))
    body = np.tile(trim.body_state[[0, 2, 1]], (n, 1)).T
    return np.vstack([body, poses.T]), np.tile(trim.input, (n, 1)).T


@pytest.mark.parametrize("name", ["straight", "left_turn"])
def test_trim_is_a_fixed_point(mpc_setup, name):
    """On its own trim, the MPC keeps the trim input (the reference is exactly reachable)."""
    model, trims = mpc_setup
    trim = trims[name]
    mpc = NMPC(model, MPCSettings())
    mpc.reset(trim.input)
    x = np.r_[0.0, 0.0, 0.0, trim.body_state]
    ref, uff = _trim_reference(trim, x[:3], 20, 0.05)
    step = mpc.step(x, ref, uff)
    assert step.success
    np.testing.assert_allclose(step.u, trim.input, atol=1e-4)
    data = json.loads(json.dumps(step.to_json(), allow_nan=False))
    assert data["u"] == step.u.tolist() and data["status"] == step.status
    assert np.array_equal(data["predicted"], step.predicted)


def test_corrects_a_lateral_offset_within_rate_limits(mpc_setup):
    model, trims = mpc_setup
    trim = trims["straight"]
    mpc = NMPC(model, MPCSettings())
    mpc.reset(trim.input)
    plant = model.rk4(0.05, 10)
    x = np.r_[0.0, 0.8, 0.0, trim.body_state]  # 0.8 m left of the path
    lim = model.params.limits
    u_prev = trim.input.copy()
    for k in range(60):
        ref, uff = _trim_reference(trim, np.array([11.0 * 0.05 * k, 0.0, 0.0]), 20, 0.05)
        step = mpc.step(x, ref, uff)
        assert abs(step.u[0] - u_prev[0]) <= lim.max_steer_rate_radps * 0.05 + 1e-9
        assert abs(step.u[0]) <= lim.max_steer_rad + 1e-12
        u_prev = step.u
        x = np.asarray(plant(x, step.u)).ravel()
    assert abs(x[1]) < 0.05 and abs(x[2]) < 0.01


def test_rti_agrees_with_converged_ipopt(mpc_setup):
    """From the same state and warm start the RTI's one Gauss-Newton step lands near IPOPT's
    converged optimum (a small offset: the problem is nearly quadratic)."""
    model, trims = mpc_setup
    trim = trims["straight"]
    x = np.r_[0.0, 0.3, 0.02, trim.body_state]
    ref, uff = _trim_reference(trim, np.zeros(3), 20, 0.05)
    moves = []
    for solver in ("rti", "ipopt"):
        mpc = NMPC(model, MPCSettings(solver=solver))
        mpc.reset(trim.input)
        moves.append(mpc.step(x, ref, uff).u)
    np.testing.assert_allclose(moves[0], moves[1], atol=2e-3)


def test_failure_falls_back_and_is_flagged(mpc_setup):
    model, trims = mpc_setup
    trim = trims["straight"]
    mpc = NMPC(model, MPCSettings())
    mpc.reset(trim.input)
    x = np.r_[0.0, 0.0, 0.0, trim.body_state]
    ref, uff = _trim_reference(trim, x[:3], 20, 0.05)
    mpc.step(x, ref, uff)
    bad = ref.copy()
    bad[3, 5] = np.nan  # a corrupted reference makes the QP data non-finite
    step = mpc.step(x, bad, uff)
    assert step.fallback and not step.success
    assert np.all(np.isfinite(step.u))


def _recorded_loop(mpc, trim, steps=25):
    """A short closed loop on the prediction model from a lateral offset; the inputs."""
    plant = mpc.model.rk4(0.05, 10)
    mpc.reset(trim.input)
    x = np.r_[0.0, 0.4, 0.03, trim.body_state]
    us = []
    for k in range(steps):
        ref, uff = _trim_reference(trim, np.array([trim.body_state[0] * 0.05 * k, 0.0, 0.0]),
                                   20, 0.05)
        step = mpc.step(x, ref, uff)
        assert step.success
        us.append(step.u)
        x = np.asarray(plant(x, step.u)).ravel()
    return np.array(us)


def test_stagewise_linearisation_gives_the_reference_inputs(mpc_setup):
    """Per-stage sensitivities condensed give the QP of the exact horizon Jacobian: the same
    inputs to 1e-8 along a recorded closed loop."""
    model, trims = mpc_setup
    loops = [_recorded_loop(NMPC(model, MPCSettings(linearisation=lin)), trims["left_turn"])
             for lin in ("horizon", "stages")]
    np.testing.assert_allclose(loops[1], loops[0], rtol=0, atol=1e-8)


@pytest.mark.slow
def test_generated_code_and_its_fallback_give_the_vm_inputs(mpc_setup, tmp_path, monkeypatch):
    """codegen: compiled C (cached: the second build loads it) and, with no compiler, the
    CasADi VM; both give the VM's inputs to 1e-8."""
    model, trims = mpc_setup
    monkeypatch.setenv("MPLIB_CACHE", str(tmp_path))
    vm = _recorded_loop(NMPC(model, MPCSettings()), trims["left_turn"])
    compiled = NMPC(model, MPCSettings(codegen=True))
    assert compiled.codegen_note.startswith("compiled C")
    again = NMPC(model, MPCSettings(codegen=True))
    assert again.codegen_note == compiled.codegen_note
    np.testing.assert_allclose(_recorded_loop(again, trims["left_turn"]), vm, rtol=0, atol=1e-8)
    monkeypatch.setenv("MPLIB_CACHE", str(tmp_path / "empty"))
    monkeypatch.setenv("CC", "no-such-compiler")
    monkeypatch.setenv("PATH", str(tmp_path / "no-bin"))
    fallback = NMPC(model, MPCSettings(codegen=True))
    assert fallback.codegen_note.startswith("CasADi VM")
    np.testing.assert_allclose(_recorded_loop(fallback, trims["left_turn"]), vm, rtol=0,
                               atol=1e-8)
