"""Pacejka magic-formula tire (Bakker, Nyborg & Pacejka, SAE 870421, 1987), symbolic.

All functions take and return CasADi expressions (SX or MX) so that the one model
definition in :mod:`mplib.vehicle.model` yields every numeric function, Jacobian and
integrator. Forces are in N, loads in N, angles in rad, slip ratios dimensionless.

Combined slip uses the theoretical-slip (slip-direction) method of BNP87: the force
vector points along the slip vector and its magnitude follows the pure-slip curve
evaluated at the combined slip. We take the slip vector as (κ, tan α), which has
the direction of BNP87's theoretical slip (κ/(1+κ), tan α/(1+κ)), and evaluate the
pure curves at its norm s = √(κ² + tan² α), so that each pure-slip case is exact:

    Fx = κ/s · Fx0(κ = s),    Fy = tan α / s · Fy0(α = atan s).

A longitudinal-priority friction ellipse is deliberately not used: with it a rear
slip ratio of 0.1 saturates the rear tire longitudinally and no drift trim exists.
"""

from __future__ import annotations

import math

import casadi as ca

from mplib.vehicle.params import MagicFormulaLateral, MagicFormulaLongitudinal, TireParams

SLIP_NORM_EPS = 1e-6
"""Regularisation of the slip-vector norm at zero slip [-] (keeps s > 0, smooth)."""

LOAD_FLOOR_N = 10.0
"""Smooth floor on the normal load [N]; a lifted wheel keeps a finite magic formula."""


def _magic(x, C: float, D, B, E):
    """D·sin(C·atan(B·φ)), φ = (1−E)·x + (E/B)·atan(B·x)."""
    phi = (1 - E) * x + (E / B) * ca.atan(B * x)
    return D * ca.sin(C * ca.atan(B * phi))


def _soft_load_kN(Fz):
    return 0.5 * (Fz + ca.sqrt(Fz**2 + LOAD_FLOOR_N**2)) / 1000.0


def lateral_pure(alpha, Fz, p: MagicFormulaLateral):
    """Nominal (μ = 1) pure lateral force Fy0 [N] at slip angle ``alpha`` [rad], load ``Fz`` [N]."""
    a1, a2, a3, a4, a5, a6, a7, a8 = p.a
    fz = _soft_load_kN(Fz)
    D = a1 * fz**2 + a2 * fz
    BCD = a3 * ca.sin(a4 * ca.atan(a5 * fz))
    B = BCD / (p.C * D)
    E = a6 * fz**2 + a7 * fz + a8
    return _magic(alpha * (180.0 / math.pi), p.C, D, B, E)


def longitudinal_pure(kappa, Fz, p: MagicFormulaLongitudinal):
    """Nominal (μ = 1) pure longitudinal force Fx0 [N] at slip ratio ``kappa`` [-], load [N]."""
    b1, b2, b3, b4, b5, b6, b7, b8 = p.b
    fz = _soft_load_kN(Fz)
    D = b1 * fz**2 + b2 * fz
    BCD = (b3 * fz**2 + b4 * fz) * ca.exp(-b5 * fz)
    B = BCD / (p.C * D)
    E = b6 * fz**2 + b7 * fz + b8
    return _magic(kappa * 100.0, p.C, D, B, E)


def combined_forces(alpha, kappa, Fz, mu, p: TireParams):
    """Tire forces (Fx, Fy) [N] in the wheel frame under combined slip on road friction μ.

    Parameters
    ----------
    alpha : casadi expression
        Slip angle α [rad]; positive α gives positive (leftward) Fy.
    kappa : casadi expression
        Slip ratio κ [-]; positive is driving (wheel faster than ground).
    Fz : casadi expression
        Normal load [N].
    mu : casadi expression or float
        Road friction coefficient μ [-] relative to the nominal (dry) fit.
    p : TireParams
        Magic-formula coefficients and the μ-scaling rule.

    Returns
    -------
    tuple
        ``(Fx, Fy)`` [N].
    """
    tan_a = ca.tan(alpha)
    s = ca.sqrt(kappa**2 + tan_a**2 + SLIP_NORM_EPS**2)
    s_eval = s / mu if p.mu_scaling == "similarity" else s
    fx0 = mu * longitudinal_pure(s_eval, Fz, p.longitudinal)
    fy0 = mu * lateral_pure(ca.atan(s_eval), Fz, p.lateral)
    return kappa / s * fx0, tan_a / s * fy0
