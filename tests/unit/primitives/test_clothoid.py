"""Tests of the four-clothoid lane change (maneuver p10, Gray et al. ACC 2012, Sec. IV-1)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.special import fresnel

from mplib.errors import ConfigError
from mplib.primitives import clothoid as cl
from tests.paths import ROOT

ROOT = ROOT


def scipy_fresnel_cs(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """∫_0^x cos(u²)du and ∫_0^x sin(u²)du from scipy's normalised Fresnel integrals."""
    s_n, c_n = fresnel(x * math.sqrt(2.0 / math.pi))
    scale = math.sqrt(math.pi / 2.0)
    return scale * c_n, scale * s_n


def heading(a: float, L: float, s: np.ndarray) -> np.ndarray:
    """Heading ψ(s) [rad] integrated by hand from the piecewise-affine curvature."""
    s = np.asarray(s, dtype=float)
    a2 = a * a
    return np.select(
        [s <= L, s <= 2 * L, s <= 3 * L],
        [a2 * s**2, 2 * a2 * L**2 - a2 * (2 * L - s) ** 2, 2 * a2 * L**2 - a2 * (s - 2 * L) ** 2],
        a2 * (4 * L - s) ** 2,
    )


def curvature(a: float, L: float, s: float) -> float:
    """Curvature K(s) [1/m] of the lane change, written out from its definition."""
    return float(
        np.interp(s, [0, L, 2 * L, 3 * L, 4 * L], [0, 2 * a * a * L, 0, -2 * a * a * L, 0])
    )


def ode_path(a: float, L: float, s_eval: np.ndarray) -> np.ndarray:
    """Brute-force [X, Y, ψ](s) from dX/ds = cos ψ, dY/ds = sin ψ, dψ/ds = K(s)."""

    def rhs(s: float, y: np.ndarray) -> list[float]:
        return [math.cos(y[2]), math.sin(y[2]), curvature(a, L, s)]

    out = np.empty((3, s_eval.size))
    y0 = np.zeros(3)
    for j in range(4):  # restart at each join, where K has a kink
        lo, hi = j * L, (j + 1) * L
        mask = (s_eval >= lo) & (s_eval <= hi)
        sol = solve_ivp(
            rhs, (lo, hi), y0, method="DOP853", rtol=1e-10, atol=1e-12, dense_output=True
        )
        out[:, mask] = sol.sol(s_eval[mask])
        y0 = sol.y[:, -1]
    return out


def quadrature(a: float, L: float, lo: float, hi: float) -> tuple[float, float]:
    """(∫cos ψ ds, ∫sin ψ ds) over [lo, hi] by composite Gauss–Legendre, no Fresnel."""
    nodes, weights = np.polynomial.legendre.leggauss(40)
    edges = np.linspace(lo, hi, 65)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    s = (mid[:, None] + half[:, None] * nodes[None, :]).ravel()
    w = (half[:, None] * weights[None, :]).ravel()
    psi = heading(a, L, s)
    return float(w @ np.cos(psi)), float(w @ np.sin(psi))


# --- Fresnel integrals --------------------------------------------------------------------


def test_taylor_branch_matches_scipy() -> None:
    x = np.linspace(-cl.X_TAYLOR_MAX, cl.X_TAYLOR_MAX, 20001)
    c, s = cl.fresnel_cs(x)
    c_ref, s_ref = scipy_fresnel_cs(x)
    assert np.max(np.abs(c - c_ref)) < 1e-12
    assert np.max(np.abs(s - s_ref)) < 1e-12


def test_far_branch_matches_scipy() -> None:
    pos = np.concatenate(
        [np.linspace(cl.X_TAYLOR_MAX + 1e-9, 10.0, 20001), np.geomspace(10.0, 1e4, 5001)]
    )
    x = np.concatenate([pos, -pos])
    c, s = cl.fresnel_cs(x)
    c_ref, s_ref = scipy_fresnel_cs(x)
    assert np.max(np.abs(c - c_ref)) < 1e-10
    assert np.max(np.abs(s - s_ref)) < 1e-10


def test_fresnel_shapes_and_scalar() -> None:
    c, s = cl.fresnel_cs(np.full((3, 4), 5.0))
    assert c.shape == s.shape == (3, 4)
    c0, s0 = cl.fresnel_cs(0.7)
    c_ref, s_ref = scipy_fresnel_cs(np.array(0.7))
    assert abs(float(c0) - c_ref) < 1e-14 and abs(float(s0) - s_ref) < 1e-14


# --- geometry ---------------------------------------------------------------------------

CASES = [(0.01, 20.0), (0.03, 15.0), (0.05, 20.0), (0.2, 20.0)]
"""(a [1/m], L [m]): mild, the planner's range, max heading 2 rad, Fresnel argument 4."""


@pytest.mark.parametrize(("a", "L"), CASES)
def test_pieces_join_continuously(a: float, L: float) -> None:
    for j in (1, 2, 3):
        left = cl.piece_pose(a, L, j, j * L)
        right = cl.piece_pose(a, L, j + 1, j * L)
        for name, u, v in zip(("X", "Y", "psi", "kappa"), left, right, strict=True):
            assert abs(float(u) - float(v)) < 1e-12, (j, name, float(u), float(v))
    k_peak, t2 = 2 * a * a * L, (a * L) ** 2
    at = {j: cl.piece_pose(a, L, j, j * L) for j in (1, 2, 3, 4)}
    assert at[1][3] == pytest.approx(k_peak, rel=1e-14)
    assert at[1][2] == pytest.approx(t2, rel=1e-14)
    assert at[2][2] == pytest.approx(2 * t2, rel=1e-14)
    assert abs(float(at[2][3])) < 1e-15
    assert at[3][2] == pytest.approx(t2, rel=1e-14)
    assert at[3][3] == pytest.approx(-k_peak, rel=1e-14)
    assert abs(float(at[4][2])) < 1e-14 and abs(float(at[4][3])) < 1e-15


@pytest.mark.parametrize(("a", "L"), CASES)
def test_path_matches_ode(a: float, L: float) -> None:
    p = cl.lane_change_path(a, L, n=401)
    X, Y, psi = ode_path(a, L, p.s)
    assert np.max(np.abs(p.X - X)) < 1e-7
    assert np.max(np.abs(p.Y - Y)) < 1e-7
    assert np.max(np.abs(p.psi - psi)) < 1e-7
    dX, dY = cl.lane_change_displacement(a, L)
    assert abs(float(dX) - X[-1]) < 1e-7 and abs(float(dY) - Y[-1]) < 1e-7
    # symmetry about the midpoint: ΔX = 2·X(2L), ΔY = 2·Y(2L), final heading 0
    assert abs(float(dX) - 2 * X[200]) < 2e-7 and abs(float(dY) - 2 * Y[200]) < 2e-7
    assert abs(p.psi[-1]) < 1e-12 and abs(p.kappa[-1]) < 1e-15


def test_path_summary_quantities() -> None:
    a, L = 0.03, 15.0
    p = cl.lane_change_path(a, L, n=401)
    assert p.s[0] == 0.0 and p.s[-1] == pytest.approx(float(cl.total_length(L)))
    assert np.max(p.kappa) == pytest.approx(float(cl.peak_curvature(a, L)), rel=1e-14)
    assert np.min(p.kappa) == pytest.approx(-float(cl.peak_curvature(a, L)), rel=1e-14)
    assert np.max(p.psi) == pytest.approx(float(cl.max_heading(a, L)), rel=1e-14)
    assert float(cl.duration(L, 12.0)) == pytest.approx(4 * L / 12.0)


@settings(max_examples=60, deadline=None)
@given(
    t=st.floats(min_value=0.01, max_value=cl.T_MAX),
    L=st.floats(min_value=0.5, max_value=200.0),
)
def test_displacement_equals_quadrature_of_heading(t: float, L: float) -> None:
    a = t / L
    dX, dY = cl.lane_change_displacement(a, L)
    qx, qy = quadrature(a, L, 0.0, 4 * L)
    hx, hy = quadrature(a, L, 0.0, 2 * L)
    assert float(dX) == pytest.approx(qx, rel=1e-12)
    assert float(dY) == pytest.approx(qy, rel=1e-12)
    assert float(dY) == pytest.approx(2 * hy, rel=1e-12)
    assert float(dX) == pytest.approx(2 * hx, rel=1e-12)


@settings(max_examples=100, deadline=None)
@given(
    u=st.floats(min_value=1e-4, max_value=1.0),
    v=st.floats(min_value=1e-4, max_value=1.0),
    L=st.floats(min_value=0.5, max_value=200.0),
)
def test_offset_grows_with_a_in_valid_range(u: float, v: float, L: float) -> None:
    lo, hi = sorted((u, v))
    assume(hi - lo > 1e-9 * hi)
    a = np.array([lo, hi]) * cl.T_MAX / L  # max heading 2a²L² ≤ π/2
    _, dY = cl.lane_change_displacement(a, L)
    assert dY[0] < dY[1]


def test_offset_turns_down_beyond_documented_peak() -> None:
    L = 10.0
    t = np.linspace(1.05, 1.2, 50)  # max heading 2.2 to 2.9 rad
    _, dY = cl.lane_change_displacement(t / L, L)
    assert np.all(np.diff(dY) < 0)
    assert float(cl.max_lane_offset(L)) == pytest.approx(
        float(cl.lane_change_displacement(cl.T_MAX / L, L)[1]), rel=1e-14
    )


# --- feasibility (eq. 10) ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("speed", "mu", "k", "L"),
    [(12.0, 0.3, 0.46, 15.0), (25.0, 1.0, 0.46, 40.0), (5.0, 0.1, 1.0, 3.0)],
)
def test_eq10_boundary(speed: float, mu: float, k: float, L: float) -> None:
    limit = float(cl.curvature_limit(k, mu, speed))
    assert limit == pytest.approx(k * mu * 9.81 / speed**2, rel=1e-15)
    a_b = math.sqrt(limit / (2 * L))
    assert float(cl.peak_lateral_acceleration(a_b, L, speed)) == pytest.approx(
        k * mu * 9.81, rel=1e-12
    )
    a = np.array([a_b * (1 - 1e-9), a_b * (1 + 1e-9)])
    assert cl.is_feasible(a, L, k, mu, speed).tolist() == [True, False]
    cand = cl.evaluate_candidates(a, L, speed, mu, k)
    assert cand.feasible.tolist() == [True, False]
    assert np.all(np.abs(cand.peak_lateral_acceleration - k * mu * 9.81) < 1e-8)


def test_evaluate_candidates_equals_single_evaluations() -> None:
    rng = np.random.default_rng(7)
    L = rng.uniform(2.0, 60.0, 10_000)
    a = rng.uniform(0.001, 4.0, L.size) / L  # aL up to 4: both Fresnel branches
    speed, mu, k = 14.0, 0.35, 0.46
    cand = cl.evaluate_candidates(a, L, speed, mu, k)
    assert cand.dX.shape == (10_000,)
    assert 0 < cand.feasible.sum() < L.size
    fields = ("dX", "dY", "duration", "peak_curvature", "max_heading")
    single = {name: np.empty(L.size) for name in (*fields, "peak_lateral_acceleration")}
    feasible = np.empty(L.size, dtype=bool)
    for i in range(L.size):
        dX, dY = cl.lane_change_displacement(a[i], L[i])
        single["dX"][i], single["dY"][i] = dX, dY
        single["duration"][i] = cl.duration(L[i], speed)
        single["peak_curvature"][i] = cl.peak_curvature(a[i], L[i])
        single["max_heading"][i] = cl.max_heading(a[i], L[i])
        single["peak_lateral_acceleration"][i] = cl.peak_lateral_acceleration(a[i], L[i], speed)
        feasible[i] = cl.is_feasible(a[i], L[i], k, mu, speed)
    for name, values in single.items():
        # scale 4L: dX, dY of strongly curled paths (aL up to 4) cancel to far below 4L
        scale = np.abs(values) + (4 * L if name in ("dX", "dY") else 0.0)
        assert np.all(np.abs(getattr(cand, name) - values) <= 1e-13 * scale), name
    np.testing.assert_array_equal(cand.feasible, feasible)


def test_evaluate_candidates_broadcasts_a_grid() -> None:
    a = np.linspace(0.005, 0.05, 7)[:, None]
    L = np.linspace(5.0, 30.0, 5)[None, :]
    cand = cl.evaluate_candidates(a, L, 12.0, 0.3, 0.46)
    assert cand.dY.shape == cand.a.shape == cand.L.shape == (7, 5)
    assert float(cand.dY[3, 2]) == float(cl.lane_change_displacement(a[3, 0], L[0, 2])[1])


# --- inverse: offset -> a ---------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(
    L=st.floats(min_value=0.2, max_value=500.0),
    frac=st.floats(min_value=1e-6, max_value=1.0),
)
@example(L=1.9, frac=1.0)  # regression: max_lane_offset(1.9) / (4·1.9) was 1 ulp past F(T_MAX)
def test_solve_a_for_offset_round_trips(L: float, frac: float) -> None:
    dY = frac * float(cl.max_lane_offset(L))
    a = float(cl.solve_a_for_offset(L, dY))
    assert 0 < a * L <= cl.T_MAX * (1 + 1e-15)
    assert float(cl.lane_change_displacement(a, L)[1]) == pytest.approx(dY, rel=1e-12)


def test_solve_a_for_offset_vectorised_and_unreachable() -> None:
    L = np.array([1.0, 1.47, 10.0, 20.0, 50.0])
    a = cl.solve_a_for_offset(L, 3.5)
    assert np.isnan(a).tolist() == [True, False, False, False, False]  # max offset 2.38·L
    ok = ~np.isnan(a)
    np.testing.assert_allclose(cl.lane_change_displacement(a[ok], L[ok])[1], 3.5, rtol=1e-12)
    assert np.all(np.diff(a[ok]) < 0)  # longer pieces need a gentler clothoid
    edge = cl.solve_a_for_offset(4.0, cl.max_lane_offset(4.0))
    assert float(edge) * 4.0 == pytest.approx(cl.T_MAX, rel=1e-12)


# --- input checks and imports -----------------------------------------------------------


@pytest.mark.parametrize(
    "call",
    [
        lambda: cl.lane_change_displacement(0.0, 10.0),
        lambda: cl.lane_change_displacement(0.01, -1.0),
        lambda: cl.lane_change_displacement(np.nan, 10.0),
        lambda: cl.lane_change_path(0.01, 0.0),
        lambda: cl.lane_change_path(0.01, 10.0, n=1),
        lambda: cl.piece_pose(0.01, 10.0, 5, 1.0),
        lambda: cl.duration(10.0, 0.0),
        lambda: cl.curvature_limit(0.46, 0.3, -12.0),
        lambda: cl.curvature_limit(0.0, 0.3, 12.0),
        lambda: cl.is_feasible(0.01, 10.0, 0.46, 0.0, 12.0),
        lambda: cl.peak_lateral_acceleration(0.01, 10.0, 0.0),
        lambda: cl.evaluate_candidates([0.01, -0.02], 10.0, 12.0, 0.3, 0.46),
        lambda: cl.evaluate_candidates(0.01, 10.0, 12.0, 0.3, np.inf),
        lambda: cl.solve_a_for_offset(10.0, -3.5),
        lambda: cl.solve_a_for_offset(0.0, 3.5),
        lambda: cl.max_lane_offset(-2.0),
    ],
)
def test_bad_input_raises_config_error(call) -> None:
    with pytest.raises(ConfigError) as info:
        call()
    assert "\n" not in str(info.value) and str(info.value)


def test_runtime_module_imports_without_scipy_or_matplotlib() -> None:
    code = (
        "import sys, mplib.primitives.clothoid, mplib.plots.clothoid; "
        "bad = [m for m in ('scipy', 'matplotlib', 'casadi') if m in sys.modules]; "
        "sys.exit(bool(bad))"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    assert subprocess.run([sys.executable, "-c", code], env=env, check=False).returncode == 0


def test_plot_lane_changes_writes_png(tmp_path: Path) -> None:
    from mplib.plots.clothoid import plot_lane_changes

    out = plot_lane_changes(
        [(0.04, 8.0), (0.01, 20.0)], speed=12.0, mu=0.3, k=0.46, path=tmp_path / "fig4.png"
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ConfigError):
        plot_lane_changes([], speed=12.0, mu=0.3, k=0.46, path=tmp_path / "none.png")


def test_lane_change_samples_match_the_closed_form() -> None:
    """The tabulated unit path, scaled by 1/a, reproduces the closed form of each (a, L)."""
    rng = np.random.default_rng(3)
    L = rng.uniform(2.0, 60.0, 400)
    a = rng.uniform(0.01, 1.0, L.size) * cl.T_MAX / L
    X, Y, psi, kappa = cl.lane_change_samples(a, L, 25)
    assert X.shape == (25, L.size) and X.dtype == np.float32
    for i in range(L.size):
        p = cl.lane_change_path(a[i], L[i], 25)
        assert np.max(np.abs(X[:, i] - p.X)) <= 2e-6 * 4 * L[i]
        assert np.max(np.abs(Y[:, i] - p.Y)) <= 2e-6 * 4 * L[i]
        assert np.max(np.abs(psi[:, i] - p.psi)) <= 1e-6
        assert np.max(np.abs(kappa[:, i] - p.kappa)) <= 1e-6 * float(cl.peak_curvature(a[i], L[i]))


def test_lane_change_samples_refuse_curled_paths_and_bad_counts() -> None:
    with pytest.raises(ConfigError, match="aL must be"):
        cl.lane_change_samples([0.1], [10.0], 25)  # aL = 1 > sqrt(pi)/2
    with pytest.raises(ConfigError, match="integer >= 2"):
        cl.lane_change_samples([0.01], [10.0], 1)
    with pytest.raises(ConfigError, match="sharpness"):
        cl.lane_change_samples([-0.01], [10.0], 25)
