"""Pacejka magic-formula tire (Bakker, Nyborg & Pacejka, SAE 870421, 1987), symbolic.

All functions take and return CasADi expressions (SX or MX) so that the one model
definition in :mod:`mplib.vehicle.model` yields every numeric function, Jacobian and
integrator; with ``xp`` = :data:`mplib.vehicle.dynamics.NUMPY` the same functions take and
return numpy arrays (the planning runtime's form, without casadi). Forces are in N, loads
in N, angles in rad, slip ratios dimensionless.

Combined slip: the force vector points along the slip vector (κ, tan α) — which is
also the direction of BNP87's theoretical slip (κ, tan α)/(1+κ) — and its magnitude
follows the pure-slip curves read at one combined-slip magnitude x
(``TireParams.combined_slip``):

* ``norm`` (default): x = s = √(κ² + tan² α), read as κ on Fx0 and as tan α on Fy0,
  Fx = κ/s · Fx0(κ = x),  Fy = tan α / s · Fy0(α = atan x).
  A variant of BNP87's method: exact in pure slip, not BNP87's σ under combined slip.
* ``bnp87``: x = σ = s/(1+κ), BNP87's theoretical slip. The pure curves are BNP87's
  curves *of σ*: Fy0 at α = atan σ (σ_y = tan α when κ = 0) and Fx0 at the slip ratio
  whose theoretical slip is σ, κ = σ/(1 − σ) driving or σ/(1 + σ) braking (the branch
  follows sign κ). Both pure-slip cases are exact too.

On a road of friction μ (``mu_scaling: similarity``, F = μ·F0(slip/μ)) the division by μ
happens at one of three places (``similarity_form``):

* ``magnitude`` (default): on the combined magnitude, Fy0 at atan(x/μ), Fx0 at κ(x/μ);
* ``slip_vector``: on the slips κ/μ, tan α/μ before BNP87's σ is formed (same as
  ``magnitude`` under ``norm``);
* ``curve``: on each curve's own argument after the magnitude, Fy0 at atan(x)/μ [rad],
  Fx0 at κ(x)/μ — the textbook F = μ·F0(α/μ).

``stiffness_mu_exponent`` e replaces that 1/μ by 1/μ^(1−e): both stiffnesses scale by μ^e.

A longitudinal-priority friction ellipse is deliberately not used: with it a rear
slip ratio of 0.1 saturates the rear tire longitudinally and no drift trim exists.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the planning runtime imports this module: no mplib.config (yaml) here
    from mplib.vehicle.params import MagicFormulaLateral, MagicFormulaLongitudinal, TireParams

SLIP_NORM_EPS = 1e-6
"""Regularisation of the slip-vector norm at zero slip [-] (keeps s > 0, smooth)."""

LOAD_FLOOR_N = 10.0
"""Smooth floor on the normal load [N]; a lifted wheel keeps a finite magic formula."""

SLIP_SIGN_EPS = 1e-3
"""Width of the smooth sign of κ that picks BNP87's driving or braking branch [-]
(tanh(κ/ε) is 1 to double precision for |κ| ≥ 0.02)."""

THEORETICAL_SLIP_FLOOR = 0.2
"""Below this, the denominators 1 + κ of BNP87's σ and 1 − σ of its inverse κ = σ/(1 − σ)
follow a C¹ exponential floor that stays > 0, so a locked wheel (κ → −1) or σ ≥ 1 (slip
angles near 90°) stays finite. Exact for κ ≥ −0.8 and σ ≤ 0.8 [-]."""


def _casadi(xp: Any) -> Any:
    """``xp``, or the casadi module where it is None (imported only then)."""
    if xp is not None:
        return xp
    import casadi

    return casadi


def _magic(x, C: float, D, B, E, xp):
    """D·sin(C·atan(B·φ)), φ = (1−E)·x + (E/B)·atan(B·x)."""
    phi = (1 - E) * x + (E / B) * xp.atan(B * x)
    return D * xp.sin(C * xp.atan(B * phi))


def _soft_load_kN(Fz, xp):
    return 0.5 * (Fz + xp.sqrt(Fz**2 + LOAD_FLOOR_N**2)) / 1000.0


def lateral_pure(alpha, Fz, p: MagicFormulaLateral, xp: Any = None):
    """Nominal (μ = 1) pure lateral force Fy0 [N] at slip angle ``alpha`` [rad], load ``Fz`` [N]."""
    xp = _casadi(xp)
    a1, a2, a3, a4, a5, a6, a7, a8 = p.a
    fz = _soft_load_kN(Fz, xp)
    D = a1 * fz**2 + a2 * fz
    BCD = a3 * xp.sin(a4 * xp.atan(a5 * fz))
    B = BCD / (p.C * D)
    E = a6 * fz**2 + a7 * fz + a8
    return _magic(alpha * (180.0 / math.pi), p.C, D, B, E, xp)


def longitudinal_pure(kappa, Fz, p: MagicFormulaLongitudinal, xp: Any = None):
    """Nominal (μ = 1) pure longitudinal force Fx0 [N] at slip ratio ``kappa`` [-], load [N]."""
    xp = _casadi(xp)
    b1, b2, b3, b4, b5, b6, b7, b8 = p.b
    fz = _soft_load_kN(Fz, xp)
    D = b1 * fz**2 + b2 * fz
    BCD = (b3 * fz**2 + b4 * fz) * xp.exp(-b5 * fz)
    B = BCD / (p.C * D)
    E = b6 * fz**2 + b7 * fz + b8
    return _magic(kappa * 100.0, p.C, D, B, E, xp)


def _positive(d, xp):
    """d itself above THEORETICAL_SLIP_FLOOR d0, below it d0·exp(d/d0 − 1) (C¹, always > 0)."""
    d0 = THEORETICAL_SLIP_FLOOR
    return xp.if_else(d > d0, d, d0 * xp.exp(xp.fmin(d / d0 - 1, 0)))


def _kappa_of_theoretical_slip(sigma, kappa, xp):
    """BNP87: the slip ratio magnitude whose theoretical slip is ``sigma``, on sign κ's branch."""
    return sigma / _positive(1 - xp.tanh(kappa / SLIP_SIGN_EPS) * sigma, xp)


def combined_forces(alpha, kappa, Fz, mu, p: TireParams, xp: Any = None):
    """Tire forces (Fx, Fy) [N] in the wheel frame under combined slip on road friction μ.

    Parameters
    ----------
    alpha : casadi expression
        Slip angle α [rad]; positive α gives positive (leftward) Fy.
    kappa : casadi expression
        Slip ratio κ = (ωR − v)/v [-]; positive is driving (wheel faster than ground).
    Fz : casadi expression
        Normal load [N].
    mu : casadi expression or float
        Road friction coefficient μ [-] relative to the nominal (dry) fit.
    p : TireParams
        Magic-formula coefficients, the combined-slip magnitude and the μ-scaling rule.
    xp : namespace, optional
        The array namespace (:mod:`mplib.vehicle.dynamics`); None: casadi.

    Returns
    -------
    tuple
        ``(Fx, Fy)`` [N].
    """
    xp = _casadi(xp)
    tan_a = xp.tan(alpha)
    s = xp.sqrt(kappa**2 + tan_a**2 + SLIP_NORM_EPS**2)
    e = p.stiffness_mu_exponent
    # The slip read on the curve is the slip over mu_div (μ^(1−e) similarity, μ^−e vertical).
    mu_div = mu ** (1 - e) if p.mu_scaling == "similarity" else mu ** (-e)
    on_curve = p.similarity_form == "curve"
    x_div = 1.0 if on_curve else mu_div
    if p.combined_slip == "norm":
        x = s / x_div
        kappa_eval = x
    else:
        # slip_vector: the scaling acts on κ before the (1+κ) of the theoretical slip.
        k_eff = kappa / mu_div if p.similarity_form == "slip_vector" else kappa
        x = s / x_div / _positive(1 + k_eff, xp)
        kappa_eval = _kappa_of_theoretical_slip(x, kappa, xp)
    alpha_eval = xp.atan(x)
    if on_curve:  # F = μ·F0(slip/μ) in each curve's own variable, κ and α [rad]
        kappa_eval, alpha_eval = kappa_eval / mu_div, alpha_eval / mu_div
    fx0 = mu * longitudinal_pure(kappa_eval, Fz, p.longitudinal, xp)
    fy0 = mu * lateral_pure(alpha_eval, Fz, p.lateral, xp)
    return kappa / s * fx0, tan_a / s * fy0
