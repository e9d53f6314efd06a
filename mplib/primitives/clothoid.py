"""Parameterized four-clothoid lane change: maneuver p10 of Gray et al. (ACC 2012), Sec. IV-1.

numpy only (no scipy): the runtime planner imports this module.

Geometry
--------
Four clothoid pieces of arc length ``L`` [m] each, with sharpness ``a`` [1/m]. Curvature
is piecewise affine in arc length ``s`` [m]::

    K(s) = 2a²s         on [0, L]     rises to the peak 2a²L
    K(s) = 2a²(2L − s)  on [L, 2L]    back to 0
    K(s) = −2a²(s − 2L) on [2L, 3L]   down to −2a²L
    K(s) = −2a²(4L − s) on [3L, 4L]   back to 0

Heading ψ = ∫K: with T = aL (dimensionless) and θ = T² [rad], ψ(L) = θ, ψ(2L) = 2θ (the
maximum), ψ(3L) = θ, ψ(4L) = 0. With the Fresnel integrals C(x) = ∫_0^x cos(u²)du and
S(x) = ∫_0^x sin(u²)du (:func:`fresnel_cs`) the pieces in closed form are

1. eq. 8: X = C(as)/a, Y = S(as)/a, ψ = a²s².
2. piece 1 traversed backwards from the peak-curvature end, rotated by 2θ and moved to end
   at the midpoint M: with r = 2L − s, ψ = 2θ − a²r² and
   X = M_x − (cos 2θ·C(ar) + sin 2θ·S(ar))/a, Y = M_y − (sin 2θ·C(ar) − cos 2θ·S(ar))/a.
   Continuity with piece 1 at s = L (r = L) fixes M = (2/a)·D·(cos θ, sin θ) with
   D = C(T)·cos θ + S(T)·sin θ.
3. and 4. the point reflection P(s) = 2M − P(4L − s) of pieces 2 and 1 about M, so that
   ψ(s) = ψ(4L − s) and K(s) = −K(4L − s).

Hence the displacement of the maneuver is [ΔX, ΔY, Δψ] = [2M_x, 2M_y, 0], i.e.
ΔX = (4/a)·D·cos θ and ΔY = (4/a)·D·sin θ.

Monotonicity of ΔY in a
-----------------------
At fixed L the heading profile scales as ψ(s; a) = a²·φ(s), so
∂ΔY/∂a = ∫_0^{4L} cos ψ · 2ψ/a ds > 0 whenever ψ ≤ π/2 along the whole path, i.e. whenever
the maximum heading 2a²L² ≤ π/2 (aL ≤ √π/2 ≈ 0.886). In that range ΔY rises from 0 to
ΔY_max ≈ 2.381·L (:func:`max_lane_offset`); :func:`solve_a_for_offset` inverts ΔY(a) there.
(ΔY keeps growing up to 2a²L² ≈ 2.02 rad, but past π/2 the vehicle turns back against
its direction of travel, which is not a lane change.)

Feasibility (eq. 10)
--------------------
Following a path of curvature κ at speed ẋ needs lateral acceleration ẋ²κ; with the
available lateral force k·μ·m·g (the paper takes k = 0.46 from its four-wheel model) the
maneuver is feasible iff 2a²L ≤ k·μ·g/ẋ².
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mplib.errors import ConfigError, SolveError

STANDARD_GRAVITY = 9.81
"""Gravitational acceleration g used by eq. 10 unless given [m/s²]."""

X_TAYLOR_MAX = 3.0
"""Largest |x| [-] at which :func:`fresnel_cs` uses the Taylor series (eq. 9)."""

N_TAYLOR_TERMS = 22
"""Terms of each Taylor series (eq. 9); truncation error < 1e-13 at |x| = X_TAYLOR_MAX."""

N_CONTINUED_FRACTION = 30
"""Depth of the continued fraction for |x| > X_TAYLOR_MAX; error < 1e-14 at |x| = 3."""

T_MAX = math.sqrt(math.pi) / 2.0
"""Largest aL [-] of the monotone range: maximum heading 2a²L² = π/2."""

_K = np.arange(N_TAYLOR_TERMS)
_SIGN = (-1.0) ** _K
_FACT_EVEN = np.array([math.factorial(2 * k) for k in _K], dtype=float)
_FACT_ODD = np.array([math.factorial(2 * k + 1) for k in _K], dtype=float)
_COEF_C = _SIGN / ((4 * _K + 1) * _FACT_EVEN)
"""C(x) = x·Σ_k _COEF_C[k]·(x⁴)^k, coefficients (−1)^k / ((4k+1)(2k)!)."""
_COEF_S = _SIGN / ((4 * _K + 3) * _FACT_ODD)
"""S(x) = x³·Σ_k _COEF_S[k]·(x⁴)^k, coefficients (−1)^k / ((4k+3)(2k+1)!)."""

_SQRT_PI_8 = math.sqrt(math.pi / 8.0)
_ROT_M45 = np.exp(-0.25j * math.pi)
_ROT_P45 = np.exp(0.25j * math.pi)

SHAPE_TABLE_SIZE = 1025
"""Values of T = aL on [0, T_MAX] tabulated by :func:`lane_change_samples`; interpolating
linearly between them errs by < 1e-6·4L in position."""

_NEWTON_MAX_ITER = 60
_NEWTON_RTOL = 1e-14


def _positive(name: str, value: ArrayLike, unit: str) -> np.ndarray:
    """Return ``value`` as a float array; raise ConfigError unless all entries are finite > 0.

    Parameters
    ----------
    name : str
        Quantity named in the error message.
    value : array_like
        Values to check [unit].
    unit : str
        Unit named in the error message.
    """
    arr = np.asarray(value, dtype=float)
    bad = ~(np.isfinite(arr) & (arr > 0.0))
    if bad.any():
        raise ConfigError(f"{name} must be finite and > 0 {unit}, got {arr[bad].ravel()[0]!r}")
    return arr


def _fresnel_taylor(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Taylor series of eq. 9 in Horner form in x⁴.

    Parameters
    ----------
    x : ndarray
        Arguments with |x| ≤ X_TAYLOR_MAX [-].
    """
    x4 = x**4
    poly_c = np.full_like(x, _COEF_C[-1])
    poly_s = np.full_like(x, _COEF_S[-1])
    for k in range(N_TAYLOR_TERMS - 2, -1, -1):
        poly_c = poly_c * x4 + _COEF_C[k]
        poly_s = poly_s * x4 + _COEF_S[k]
    return x * poly_c, x**3 * poly_s


def _fresnel_auxiliary(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Auxiliary functions f, g with ∫_x^∞ exp(iu²)du = exp(ix²)·(g + i·f), for x > 0.

    Asymptotically f ~ 1/(2x) − 3/(8x⁵) + ..., g ~ 1/(4x³) − 15/(32x⁷) + ...; that series
    diverges (its best truncation error is about exp(−x²), 1e-4 at x = 3), so f and g are
    evaluated from its convergent form, Laplace's continued fraction for erfc:
    g + i·f = ½·e^{iπ/4}·K(z), z = x·e^{−iπ/4}, K(z) = 1/(z + ½/(z + 1/(z + (3/2)/(z + ...)))).
    It is evaluated bottom-up at fixed depth N_CONTINUED_FRACTION.

    Parameters
    ----------
    x : ndarray
        Arguments, x > X_TAYLOR_MAX [-].
    """
    z = x * _ROT_M45
    tail = z.copy()
    for j in range(N_CONTINUED_FRACTION, 0, -1):
        tail = z + (0.5 * j) / tail
    aux = (0.5 * _ROT_P45) / tail
    return aux.imag, aux.real


def fresnel_cs(x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Fresnel integrals C(x) = ∫_0^x cos(u²)du and S(x) = ∫_0^x sin(u²)du, vectorised.

    This is the unnormalised convention of eq. 8, not scipy's ∫cos(πt²/2)dt:
    C(x) = √(π/2)·C_scipy(x·√(2/π)). Both are odd in x and tend to ±√(π/8).

    For |x| ≤ X_TAYLOR_MAX = 3 the Taylor series of eq. 9 with N_TAYLOR_TERMS = 22 terms
    is used (absolute error < 1e-13). Beyond, C = √(π/8) + f·sin x² − g·cos x² and
    S = √(π/8) − f·cos x² − g·sin x² with the auxiliary functions f, g of the asymptotic
    expansion, summed by their continued fraction (absolute error < 1e-13 for
    3 < |x| ≤ 50). For larger |x| the error grows as ≈ |x|·2e-16 (< 1e-12 up to |x| = 1e3,
    < 1e-10 up to 4e5) because the phase x² of a double-precision x is that uncertain.

    Parameters
    ----------
    x : array_like
        Finite arguments (a·s, dimensionless) [-].

    Returns
    -------
    C, S : ndarray
        The two integrals, shaped like ``x`` [-].
    """
    x = np.asarray(x, dtype=float)
    ax = np.abs(x)
    near = ax <= X_TAYLOR_MAX
    if near.all():
        c, s = _fresnel_taylor(ax)
    else:
        c = np.empty_like(ax)
        s = np.empty_like(ax)
        c[near], s[near] = _fresnel_taylor(ax[near])
        far = ~near
        x_far = ax[far]
        f, g = _fresnel_auxiliary(x_far)
        phase = x_far * x_far
        sin_p, cos_p = np.sin(phase), np.cos(phase)
        c[far] = _SQRT_PI_8 + f * sin_p - g * cos_p
        s[far] = _SQRT_PI_8 - f * cos_p - g * sin_p
    sign = np.sign(x)
    return sign * c, sign * s


def _midpoint(a: np.ndarray, L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint M = P(2L) of the path (end of piece 2), unvalidated.

    Parameters
    ----------
    a : ndarray
        Clothoid sharpness, > 0 [1/m].
    L : ndarray
        Arc length of each piece, > 0 [m].
    """
    t = a * L
    theta = t * t
    c, s = fresnel_cs(t)
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    d = c * cos_t + s * sin_t
    return (2.0 / a) * d * cos_t, (2.0 / a) * d * sin_t


def lane_change_displacement(a: ArrayLike, L: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Displacement [ΔX, ΔY] of the four-clothoid lane change (Δψ = 0), vectorised.

    ΔX = (4/a)·D·cos θ, ΔY = (4/a)·D·sin θ, θ = a²L², D = C(aL)·cos θ + S(aL)·sin θ.

    Parameters
    ----------
    a : array_like
        Clothoid sharpness, > 0 [1/m].
    L : array_like
        Arc length of each of the four pieces, > 0 [m]; broadcast against ``a``.

    Returns
    -------
    dX, dY : ndarray
        Longitudinal and lateral displacement in the start frame [m].
    """
    a = _positive("clothoid sharpness a", a, "1/m")
    L = _positive("clothoid piece length L", L, "m")
    mx, my = _midpoint(a, L)
    return 2.0 * mx, 2.0 * my


def peak_curvature(a: ArrayLike, L: ArrayLike) -> np.ndarray:
    """Peak |curvature| 2a²L, reached at s = L and s = 3L.

    Parameters
    ----------
    a : array_like
        Clothoid sharpness, > 0 [1/m].
    L : array_like
        Arc length of each piece, > 0 [m].

    Returns
    -------
    ndarray
        Peak curvature [1/m].
    """
    a = _positive("clothoid sharpness a", a, "1/m")
    L = _positive("clothoid piece length L", L, "m")
    return 2.0 * a * a * L


def max_heading(a: ArrayLike, L: ArrayLike) -> np.ndarray:
    """Maximum heading 2a²L², reached at the midpoint s = 2L.

    Parameters
    ----------
    a : array_like
        Clothoid sharpness, > 0 [1/m].
    L : array_like
        Arc length of each piece, > 0 [m].

    Returns
    -------
    ndarray
        Maximum heading relative to the start heading [rad].
    """
    a = _positive("clothoid sharpness a", a, "1/m")
    L = _positive("clothoid piece length L", L, "m")
    return 2.0 * (a * L) ** 2


def total_length(L: ArrayLike) -> np.ndarray:
    """Total arc length 4L of the lane change.

    Parameters
    ----------
    L : array_like
        Arc length of each piece, > 0 [m].

    Returns
    -------
    ndarray
        Path length [m].
    """
    return 4.0 * _positive("clothoid piece length L", L, "m")


def piece_pose(
    a: ArrayLike, L: ArrayLike, piece: int, s: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form pose and curvature of one of the four pieces at arc length ``s``.

    Each piece's formula is analytic, so it may be evaluated slightly outside its own
    interval [(piece − 1)·L, piece·L], e.g. to compare adjacent pieces at a join.

    Parameters
    ----------
    a : array_like
        Clothoid sharpness, > 0 [1/m].
    L : array_like
        Arc length of each piece, > 0 [m].
    piece : int
        Piece number, 1 to 4.
    s : array_like
        Arc length from the start of the lane change [m]; broadcast with ``a``, ``L``.

    Returns
    -------
    X, Y : ndarray
        Position in the start frame [m].
    psi : ndarray
        Heading relative to the start heading [rad].
    kappa : ndarray
        Curvature [1/m].
    """
    if piece not in (1, 2, 3, 4):
        raise ConfigError(f"clothoid piece must be 1, 2, 3 or 4, got {piece!r}")
    a = _positive("clothoid sharpness a", a, "1/m")
    L = _positive("clothoid piece length L", L, "m")
    return _piece_pose(a, L, piece, np.asarray(s, dtype=float))


def _piece_pose(
    a: np.ndarray, L: np.ndarray, piece: int, s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Unvalidated :func:`piece_pose`.

    Parameters
    ----------
    a : ndarray
        Clothoid sharpness, > 0 [1/m].
    L : ndarray
        Arc length of each piece, > 0 [m].
    piece : int
        Piece number, 1 to 4.
    s : ndarray
        Arc length from the start [m].
    """
    if piece == 1:
        c, sn = fresnel_cs(a * s)
        return c / a, sn / a, (a * s) ** 2, 2.0 * a * a * s
    if piece == 2:
        two_theta = 2.0 * (a * L) ** 2
        r = 2.0 * L - s
        c, sn = fresnel_cs(a * r)
        cos_2t, sin_2t = np.cos(two_theta), np.sin(two_theta)
        mx, my = _midpoint(a, L)
        x = mx - (cos_2t * c + sin_2t * sn) / a
        y = my - (sin_2t * c - cos_2t * sn) / a
        return x, y, two_theta - (a * r) ** 2, 2.0 * a * a * r
    # Pieces 3 and 4: point reflection of pieces 2 and 1 about the midpoint M.
    mx, my = _midpoint(a, L)
    x, y, psi, kappa = _piece_pose(a, L, 5 - piece, 4.0 * L - s)
    return 2.0 * mx - x, 2.0 * my - y, psi, -kappa


@dataclass(frozen=True)
class ClothoidPath:
    """Sampled four-clothoid lane change.

    Attributes
    ----------
    a : float
        Clothoid sharpness [1/m].
    L : float
        Arc length of each piece [m].
    s : ndarray
        Arc length, evenly spaced on [0, 4L] [m].
    X, Y : ndarray
        Position in the start frame [m].
    psi : ndarray
        Heading relative to the start heading [rad].
    kappa : ndarray
        Curvature [1/m].
    """

    a: float
    L: float
    s: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    psi: np.ndarray
    kappa: np.ndarray


def lane_change_path(a: float, L: float, n: int = 401) -> ClothoidPath:
    """Sample the lane change in closed form (Fresnel integrals per piece, no ODE).

    Parameters
    ----------
    a : float
        Clothoid sharpness, > 0 [1/m].
    L : float
        Arc length of each piece, > 0 [m].
    n : int
        Number of samples, ≥ 2 [-]; with n = 4m + 1 the joins are samples.

    Returns
    -------
    ClothoidPath
        Samples at n evenly spaced arc lengths on [0, 4L].
    """
    a_ = float(_positive("clothoid sharpness a", a, "1/m"))
    L_ = float(_positive("clothoid piece length L", L, "m"))
    if int(n) != n or n < 2:
        raise ConfigError(f"number of path samples n must be an integer >= 2, got {n!r}")
    s = np.linspace(0.0, 4.0 * L_, int(n))
    out = np.empty((4, s.size))
    index = np.minimum((s / L_).astype(int), 3)
    for piece in (1, 2, 3, 4):
        mask = index == piece - 1
        out[:, mask] = _piece_pose(np.asarray(a_), np.asarray(L_), piece, s[mask])
    return ClothoidPath(a=a_, L=L_, s=s, X=out[0], Y=out[1], psi=out[2], kappa=out[3])


@functools.lru_cache(maxsize=4)
def _shape_table(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position of the unit-sharpness lane change, tabulated in T, at n equal fractions.

    Returns the table (2, n, SHAPE_TABLE_SIZE) of a·[X, Y] (float32) on the T axis
    linspace(0, T_MAX, SHAPE_TABLE_SIZE), and the heading ψ/T² and curvature κ/(aT) at the
    n fractions (they do not depend on T).
    """
    frac = np.linspace(0.0, 1.0, n)
    piece = np.minimum(np.floor(4.0 * frac + 1e-9).astype(int), 3) + 1
    t = np.linspace(0.0, T_MAX, SHAPE_TABLE_SIZE)
    table = np.empty((2, n, t.size))
    one = np.ones(1)
    psi, kappa = np.empty(n), np.empty(n)
    for p in (1, 2, 3, 4):
        cols = piece == p
        x, y, _, _ = _piece_pose(np.ones_like(t), t, p, 4.0 * frac[cols, None] * t)
        table[0, cols], table[1, cols] = x, y
        _, _, psi[cols], kappa[cols] = _piece_pose(one, one, p, 4.0 * frac[cols])
    return table.astype(np.float32), psi, kappa


def prepare_samples(n: int) -> None:
    """Build the table :func:`lane_change_samples` uses for n samples (≈ 5 ms; otherwise
    built on first use)."""
    _shape_table(int(n))


def lane_change_samples(
    a: ArrayLike, L: ArrayLike, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Many lane changes at n equal arc-length fractions of each, in single precision.

    For scoring thousands of candidates: the path of (a, L) is that of unit sharpness and
    piece length T = aL scaled by 1/a, so positions are interpolated linearly in T from a
    table of the unit path (built once per n; error < 1e-6·4L), while heading
    ψ = T²·ψ₁(s/L) and curvature κ = aT·κ₁(s/L) are exact.

    Parameters
    ----------
    a : array_like, shape (M,)
        Clothoid sharpness, > 0 [1/m].
    L : array_like, shape (M,)
        Arc length of each piece, > 0 [m], with aL ≤ T_MAX (maximum heading ≤ π/2).
    n : int
        Samples per path, ≥ 2, at s = 4L·j/(n − 1).

    Returns
    -------
    X, Y, psi, kappa : ndarray, shape (n, M), float32
        Position [m], heading [rad] in the start frame and curvature [1/m]: sample j of
        candidate i at [j, i] (candidates last, so per-candidate factors broadcast fast).
    """
    a = np.atleast_1d(_positive("clothoid sharpness a", a, "1/m"))
    L = np.atleast_1d(_positive("clothoid piece length L", L, "m"))
    if int(n) != n or n < 2:
        raise ConfigError(f"number of path samples n must be an integer >= 2, got {n!r}")
    t = a * L
    if np.any(t > T_MAX * (1 + 1e-12)):
        raise ConfigError(f"clothoid aL must be <= {T_MAX:.4f} (maximum heading pi/2), "
                          f"got {t.max():.4f}")
    table, psi1, kappa1 = _shape_table(int(n))
    u = t * ((SHAPE_TABLE_SIZE - 1) / T_MAX)
    i = np.minimum(u.astype(np.int64), SHAPE_TABLE_SIZE - 2)
    w = (u - i).astype(np.float32)
    lo = np.take(table, i, axis=2)
    xy = np.take(table, i + 1, axis=2)
    xy -= lo
    xy *= w
    xy += lo
    xy *= (1.0 / a).astype(np.float32)
    t32 = t.astype(np.float32)
    psi = psi1.astype(np.float32)[:, None] * (t32 * t32)
    kappa = kappa1.astype(np.float32)[:, None] * (a.astype(np.float32) * t32)
    return xy[0], xy[1], psi, kappa


def duration(L: ArrayLike, speed: ArrayLike) -> np.ndarray:
    """Time 4L/speed to travel the lane change at constant speed.

    Parameters
    ----------
    L : array_like
        Arc length of each piece, > 0 [m].
    speed : array_like
        Constant travel speed, > 0 [m/s].

    Returns
    -------
    ndarray
        Duration of the maneuver [s].
    """
    L = _positive("clothoid piece length L", L, "m")
    speed = _positive("speed", speed, "m/s")
    return 4.0 * L / speed


def curvature_limit(
    k: ArrayLike, mu: ArrayLike, speed: ArrayLike, g: float = STANDARD_GRAVITY
) -> np.ndarray:
    """Largest curvature k·μ·g/ẋ² whose lateral acceleration the tires can supply (eq. 10).

    Parameters
    ----------
    k : array_like
        Available fraction of μ·m·g as lateral force, > 0 [-] (the paper: 0.46).
    mu : array_like
        Road friction coefficient, > 0 [-].
    speed : array_like
        Longitudinal speed ẋ, > 0 [m/s].
    g : float
        Gravitational acceleration, > 0 [m/s²].

    Returns
    -------
    ndarray
        Curvature limit [1/m].
    """
    k = _positive("lateral-force coefficient k", k, "(dimensionless)")
    mu = _positive("friction coefficient mu", mu, "(dimensionless)")
    speed = _positive("speed", speed, "m/s")
    gravity = _positive("gravity g", g, "m/s^2")
    return k * mu * gravity / (speed * speed)


def is_feasible(
    a: ArrayLike,
    L: ArrayLike,
    k: ArrayLike,
    mu: ArrayLike,
    speed: ArrayLike,
    g: float = STANDARD_GRAVITY,
) -> np.ndarray:
    """Eq. 10: whether the peak curvature 2a²L is within k·μ·g/ẋ².

    Parameters
    ----------
    a : array_like
        Clothoid sharpness, > 0 [1/m].
    L : array_like
        Arc length of each piece, > 0 [m].
    k : array_like
        Available fraction of μ·m·g as lateral force, > 0 [-].
    mu : array_like
        Road friction coefficient, > 0 [-].
    speed : array_like
        Longitudinal speed ẋ, > 0 [m/s].
    g : float
        Gravitational acceleration, > 0 [m/s²].

    Returns
    -------
    ndarray of bool
        True where the lane change is feasible.
    """
    return peak_curvature(a, L) <= curvature_limit(k, mu, speed, g)


def peak_lateral_acceleration(a: ArrayLike, L: ArrayLike, speed: ArrayLike) -> np.ndarray:
    """Peak lateral acceleration speed²·2a²L needed to follow the path.

    Parameters
    ----------
    a : array_like
        Clothoid sharpness, > 0 [1/m].
    L : array_like
        Arc length of each piece, > 0 [m].
    speed : array_like
        Constant travel speed, > 0 [m/s].

    Returns
    -------
    ndarray
        Peak lateral acceleration [m/s²].
    """
    speed = _positive("speed", speed, "m/s")
    return speed * speed * peak_curvature(a, L)


PAPER_K_LATERAL = 0.46
"""The paper's eq. 10 coefficient k [-], from its four-wheel model (Sec. IV-1)."""


def lane_change_report(a: float, L: float, speed: float, mu: float,
                       k: float = PAPER_K_LATERAL) -> dict:
    """Everything ``mplib clothoid`` reports of one lane change p10, as a JSON-ready dict.

    Parameters
    ----------
    a : float
        Clothoid sharpness, > 0 [1/m].
    L : float
        Arc length of each of the four pieces, > 0 [m].
    speed : float
        Longitudinal speed ẋ, > 0 [m/s].
    mu : float
        Road friction coefficient, > 0 [-].
    k : float
        Eq. 10 coefficient, > 0 [-].

    Returns
    -------
    dict
        The inputs and ``displacement`` [ΔX m, ΔY m, Δψ rad], ``peak_curvature`` [1/m],
        ``max_heading`` [rad], ``length`` [m], ``duration`` [s],
        ``peak_lateral_acceleration`` [m/s²], ``curvature_limit`` [1/m] and ``feasible``
        (eq. 10).

    Raises
    ------
    ConfigError
        An input that is not a finite number > 0.
    """
    dX, dY = lane_change_displacement(a, L)
    kappa = float(peak_curvature(a, L))
    limit = float(curvature_limit(k, mu, speed))
    return {
        "a": a, "L": L, "speed": speed, "mu": mu, "k": k,
        "displacement": [float(dX), float(dY), 0.0], "peak_curvature": kappa,
        "max_heading": float(max_heading(a, L)), "length": float(total_length(L)),
        "duration": float(duration(L, speed)),
        "peak_lateral_acceleration": float(peak_lateral_acceleration(a, L, speed)),
        "curvature_limit": limit, "feasible": bool(kappa <= limit),
    }


@dataclass(frozen=True)
class ClothoidCandidates:
    """Lane-change candidates evaluated at once; all arrays share the broadcast shape.

    Attributes
    ----------
    a : ndarray
        Clothoid sharpness [1/m].
    L : ndarray
        Arc length of each piece [m].
    dX, dY : ndarray
        Displacement in the start frame [m].
    duration : ndarray
        Time to travel the path at the given speed [s].
    peak_curvature : ndarray
        Peak |curvature| 2a²L [1/m].
    max_heading : ndarray
        Maximum heading 2a²L² [rad].
    peak_lateral_acceleration : ndarray
        speed²·2a²L [m/s²].
    feasible : ndarray of bool
        Eq. 10 holds: peak_curvature ≤ curvature_limit.
    curvature_limit : float
        k·μ·g/speed² [1/m].
    """

    a: np.ndarray
    L: np.ndarray
    dX: np.ndarray
    dY: np.ndarray
    duration: np.ndarray
    peak_curvature: np.ndarray
    max_heading: np.ndarray
    peak_lateral_acceleration: np.ndarray
    feasible: np.ndarray
    curvature_limit: float


def evaluate_candidates(
    a_grid: ArrayLike,
    L_grid: ArrayLike,
    speed: float,
    mu: float,
    k: float,
    g: float = STANDARD_GRAVITY,
) -> ClothoidCandidates:
    """Displacement, duration and eq. 10 feasibility of many (a, L) candidates at once.

    Parameters
    ----------
    a_grid : array_like
        Clothoid sharpness of each candidate, > 0 [1/m].
    L_grid : array_like
        Piece arc length of each candidate, > 0 [m]; broadcast against ``a_grid``.
    speed : float
        Constant travel speed ẋ, > 0 [m/s].
    mu : float
        Road friction coefficient, > 0 [-].
    k : float
        Available fraction of μ·m·g as lateral force, > 0 [-] (the paper: 0.46).
    g : float
        Gravitational acceleration, > 0 [m/s²].

    Returns
    -------
    ClothoidCandidates
        One entry per broadcast (a, L) pair.
    """
    a, L = np.broadcast_arrays(
        _positive("clothoid sharpness a", a_grid, "1/m"),
        _positive("clothoid piece length L", L_grid, "m"),
    )
    limit = float(curvature_limit(k, mu, speed, g))
    speed = float(speed)
    mx, my = _midpoint(a, L)
    kappa = 2.0 * a * a * L
    return ClothoidCandidates(
        a=a,
        L=L,
        dX=2.0 * mx,
        dY=2.0 * my,
        duration=4.0 * L / speed,
        peak_curvature=kappa,
        max_heading=kappa * L,
        peak_lateral_acceleration=speed * speed * kappa,
        feasible=kappa <= limit,
        curvature_limit=limit,
    )


def _lateral_shape(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """F(T) = ΔY/(4L) as a function of T = aL only, and its derivative dF/dT.

    F = sin θ·D/T with θ = T², D = C(T)·cos θ + S(T)·sin θ, and, since C'(T) = cos θ and
    S'(T) = sin θ, D' = 1 + 2T·(S·cos θ − C·sin θ).

    Parameters
    ----------
    t : ndarray
        T = aL, > 0 [-].
    """
    theta = t * t
    c, s = fresnel_cs(t)
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    d = c * cos_t + s * sin_t
    d_prime = 1.0 + 2.0 * t * (s * cos_t - c * sin_t)
    f = sin_t * d / t
    f_prime = (2.0 * t * cos_t * d + sin_t * d_prime) / t - f / t
    return f, f_prime


_F_AT_T_MAX = float(_lateral_shape(np.asarray(T_MAX))[0])
"""ΔY/(4L) at maximum heading π/2 (≈ 0.5953) [-]."""


def max_lane_offset(L: ArrayLike) -> np.ndarray:
    """Largest ΔY in the monotone range (maximum heading 2a²L² ≤ π/2), ≈ 2.381·L.

    Parameters
    ----------
    L : array_like
        Arc length of each piece, > 0 [m].

    Returns
    -------
    ndarray
        Largest lane offset reachable by :func:`solve_a_for_offset` [m].
    """
    return 4.0 * _F_AT_T_MAX * _positive("clothoid piece length L", L, "m")


def solve_a_for_offset(L: ArrayLike, dY: ArrayLike) -> np.ndarray:
    """Sharpness a with ΔY(a, L) = dY, vectorised; NaN where dY > :func:`max_lane_offset`.

    Solved within the monotone range 0 < aL ≤ √π/2 (maximum heading ≤ π/2), where the
    solution is unique, by Newton's method on ΔY/(4L) = F(aL) safeguarded by bisection.

    Parameters
    ----------
    L : array_like
        Arc length of each piece, > 0 [m].
    dY : array_like
        Wanted lateral offset, > 0 [m]; broadcast against ``L``.

    Returns
    -------
    ndarray
        Clothoid sharpness a [1/m], NaN where the offset is unreachable.
    """
    L = _positive("clothoid piece length L", L, "m")
    dY = _positive("lane offset dY", dY, "m")
    L, target = np.broadcast_arrays(L, dY / (4.0 * L))
    # dY = max_lane_offset(L) divided back by 4L may exceed F(T_MAX) by round-off
    reachable = target <= _F_AT_T_MAX * (1 + 4 * np.finfo(float).eps)
    target = np.minimum(target, _F_AT_T_MAX)
    lo = np.zeros_like(target)
    hi = np.full_like(target, T_MAX)
    t = np.minimum(np.sqrt(target), T_MAX)  # F(T) ≈ T² for small T
    for _ in range(_NEWTON_MAX_ITER):
        f, f_prime = _lateral_shape(t)
        resid = f - target
        lo = np.where(resid < 0.0, t, lo)
        hi = np.where(resid > 0.0, t, hi)
        t_new = t - resid / f_prime
        inside = (t_new >= lo) & (t_new <= hi)
        t_new = np.where(inside, t_new, 0.5 * (lo + hi))
        done = np.abs(t_new - t) <= _NEWTON_RTOL * t
        t = t_new
        if done.all():
            return np.where(reachable, t / L, np.nan)
    raise SolveError(f"clothoid offset solve did not converge in {_NEWTON_MAX_ITER} iterations")
