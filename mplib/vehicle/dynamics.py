"""The four-wheel model's equations (paper Sec. II, eq. 1–3), written once for any array
namespace: CasADi's symbols (:class:`mplib.vehicle.model.VehicleModel` builds every CasADi
function from them) or numpy arrays (:data:`NUMPY`, the planning runtime's form, which
needs no casadi).

State ξ = [X, Y, ψ, ẋ, ẏ, ψ̇] and input u = [δ_f, σ_r] as in :mod:`mplib.vehicle.model`.
The namespace ``xp`` provides what the equations call, under CasADi's names: ``atan``,
``sin``, ``cos``, ``tan``, ``tanh``, ``exp``, ``sqrt``, ``fmin``, ``fmax``, ``fabs``,
``if_else``, ``vertcat``, ``sum1`` and ``DM``. The casadi module is one; :data:`NUMPY` is
the other, on arrays whose last axis runs over n states at once (``vertcat`` stacks rows,
``DM`` makes a column).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

import numpy as np

from mplib.vehicle.tire import combined_forces

if TYPE_CHECKING:  # the planning runtime imports this module: no mplib.config (yaml) here
    from mplib.vehicle.params import LowSpeed, VehicleParams

GRAVITY = 9.81
"""Gravitational acceleration g [m/s²]."""

def _vertcat(*parts):
    """CasADi's vertcat on numpy: a 2-D part is a block of rows, anything else one row (its
    n states, or a scalar for all of them)."""
    rows = [row for p in parts for row in (p if np.ndim(p) == 2 else (p,))]
    out = np.empty((len(rows), *next((np.shape(r) for r in rows if np.ndim(r)), ())))
    for i, row in enumerate(rows):
        out[i] = row
    return out


NUMPY = SimpleNamespace(
    atan=np.arctan, sin=np.sin, cos=np.cos, tan=np.tan, tanh=np.tanh, exp=np.exp,
    sqrt=np.sqrt, fmin=np.minimum, fmax=np.maximum, fabs=np.abs, if_else=np.where,
    vertcat=_vertcat, sum1=lambda x: np.sum(x, axis=0),
    DM=lambda v: np.asarray(v, float).reshape(-1, 1))
"""numpy under CasADi's names: the equations evaluated on arrays (last axis: n states)."""


def tire_slip_ratio(rear_slip_ratio, definition: str):
    """The tire's κ = (ωR − v)/v from an input σ_r in ``definition`` (``drive`` or ``falcone``).

    Falcone's σ = (ωR − v)/max(ωR, v) is 1 − v/(ωR) when driving and κ itself when
    braking, so κ = σ/(1 − max(σ, 0)) (C¹ at σ = 0). Works on floats, arrays and CasADi.
    """
    if definition == "drive":
        return rear_slip_ratio
    return rear_slip_ratio / (1 - (rear_slip_ratio + abs(rear_slip_ratio)) / 2)


def input_slip_ratio(kappa, definition: str):
    """Inverse of :func:`tire_slip_ratio`: σ_r in ``definition`` from the tire's κ."""
    if definition == "drive":
        return kappa
    return kappa / (1 + (kappa + abs(kappa)) / 2)


@dataclass(frozen=True)
class _Forces:
    """Per-wheel quantities (each a 4-vector in WHEELS order: CasADi expressions, or numpy
    arrays of shape (4, n) for n states at once)."""

    alpha: Any
    kappa: Any
    Fz: Any
    """The normal loads: constant without load transfer."""
    Fx_wheel: Any
    Fy_wheel: Any
    Fx_body: Any
    Fy_body: Any
    v_long: Any


def wheelbase_m(p) -> float:
    """a + b [m] of parameters ``p``."""
    return p.cg_to_front_m + p.cg_to_rear_m


def static_loads_N(p) -> tuple[float, float]:
    """Static normal load per front and per rear wheel [N] of parameters ``p``."""
    w = p.mass_kg * GRAVITY
    return (w * p.cg_to_rear_m / (2 * wheelbase_m(p)),
            w * p.cg_to_front_m / (2 * wheelbase_m(p)))


def library_params(flat: Mapping[str, Any]) -> SimpleNamespace:
    """The vehicle parameters a library stores (its ``/vehicle`` attributes, keys such as
    ``tire.lateral.C``: ``VehicleParams.flat()``), nested again as namespaces with the
    attributes :class:`Dynamics` reads (``low_speed`` None where the library has none).
    Needs neither the vehicle's YAML nor its validation: the planning runtime's path."""
    root = SimpleNamespace(low_speed=None)
    for key, value in flat.items():
        node = root
        *parents, name = key.split(".")
        for part in parents:
            if not isinstance(getattr(node, part, None), SimpleNamespace):
                setattr(node, part, SimpleNamespace())
            node = getattr(node, part)
        setattr(node, name, value.item() if isinstance(value, np.generic) else value)
    return root


class Dynamics:
    """The four-wheel model's equations for one vehicle on one road, in the array namespace
    ``xp`` (see the module's docstring).

    Parameters
    ----------
    params : VehicleParams or namespace
        Vehicle and tire parameters (a library's: :func:`library_params`).
    mu : float
        Road friction coefficient μ [-].
    xp : namespace
        ``casadi`` or :data:`NUMPY`.
    """

    def __init__(self, params: VehicleParams | Any, mu: float, xp: Any = NUMPY) -> None:
        if not 0.0 < mu <= 2.0:
            raise ValueError(f"mu: expected 0 < μ ≤ 2, found {mu}")
        self.params = params
        self.mu = float(mu)
        self.xp = xp

    def body_rate(self, xb, u):
        """[ẍ, ÿ, ψ̈] = f_b(ξ_b, u) at body states ``xb`` = [ẋ, ẏ, ψ̇] [m/s, m/s, rad/s] and
        inputs ``u`` = [δ_f rad, σ_r] under ideal slip control (eq. 2a–2c; with :data:`NUMPY`,
        arrays of shape (3, n) and (2, n) give (3, n)). CasADi's ``f_body`` is this."""
        F = self._forces(xb, u[0], self._rear_kappa(u[1]))
        return self._body_accel(xb, F, u[0])

    def rate(self, x, u):
        """eq. 3: ξ̇ = f(ξ, u) with ideal rear slip control, ``x`` = ξ (6 rows) [SI]. CasADi's
        ``f`` is this."""
        return self.xp.vertcat(self._pose_rate(x), self.body_rate(x[3:6], u))

    def front_slip_angles(self, xb, u):
        """The front wheels' slip angles α_fl, α_fr [rad] at body states ``xb`` and inputs
        ``u`` (CasADi's ``tire_info`` has them with the other wheels')."""
        return self._forces(xb, u[0], self._rear_kappa(u[1])).alpha[0:2]

    def _corner_velocities(self, vx, vy, r, delta):
        p = self.params
        a, b, c = p.cg_to_front_m, p.cg_to_rear_m, p.half_track_m
        vxc = self.xp.vertcat(vx - c * r, vx + c * r, vx - c * r, vx + c * r)
        vyc = self.xp.vertcat(vy + a * r, vy + a * r, vy - b * r, vy - b * r)
        steer = self.xp.vertcat(delta, delta, 0, 0)
        v_long = vxc * self.xp.cos(steer) + vyc * self.xp.sin(steer)
        v_lat = -vxc * self.xp.sin(steer) + vyc * self.xp.cos(steer)
        return v_long, v_lat, steer

    def _wheel_forces(self, v_long, v_lat, steer, kappa, Fz):
        eps = self.params.speed_eps_mps
        alpha = self.xp.atan(-v_lat / self.xp.sqrt(v_long**2 + eps**2))
        fx, fy = combined_forces(alpha, kappa, Fz, self.mu, self.params.tire, xp=self.xp)
        fxb = fx * self.xp.cos(steer) - fy * self.xp.sin(steer)
        fyb = fx * self.xp.sin(steer) + fy * self.xp.cos(steer)
        return alpha, fx, fy, fxb, fyb

    def _rear_kappa(self, rear_slip_ratio):
        """Both rear wheels' κ under ideal slip control at input σ_r."""
        kappa = tire_slip_ratio(rear_slip_ratio, self.params.slip_ratio_definition)
        return self.xp.vertcat(kappa, kappa)

    def _forces(self, xb, delta, kappa_rear) -> _Forces:
        """Tire forces at body state ``xb`` = [ẋ, ẏ, ψ̇] with rear slip ratios ``kappa_rear``."""
        p = self.params
        vx, vy, r = xb[0], xb[1], xb[2]
        v_long, v_lat, steer = self._corner_velocities(vx, vy, r, delta)
        kappa = self.xp.vertcat(0, 0, kappa_rear[0], kappa_rear[1])
        fz_f, fz_r = static_loads_N(p)
        Fz = self.xp.DM([fz_f, fz_f, fz_r, fz_r])
        alpha, fx, fy, fxb, fyb = self._wheel_forces(v_long, v_lat, steer, kappa, Fz)
        lt = p.load_transfer
        if lt.longitudinal or lt.lateral:
            # One fixed-point pass: accelerations from the static-load forces.
            m, h = p.mass_kg, lt.cg_height_m
            ax = self.xp.sum1(fxb) / m
            ay = self.xp.sum1(fyb) / m
            dz_long = m * ax * h / (2 * wheelbase_m(p)) if lt.longitudinal else 0
            roll = m * ay * h / (2 * p.half_track_m) if lt.lateral else 0
            kf = lt.roll_stiffness_front
            Fz = self.xp.vertcat(
                fz_f - dz_long - kf * roll,
                fz_f - dz_long + kf * roll,
                fz_r + dz_long - (1 - kf) * roll,
                fz_r + dz_long + (1 - kf) * roll,
            )
            alpha, fx, fy, fxb, fyb = self._wheel_forces(v_long, v_lat, steer, kappa, Fz)
        return _Forces(alpha, kappa, Fz, fx, fy, fxb, fyb, v_long)

    def _body_accel(self, xb, F: _Forces, delta):
        """[ẍ, ÿ, ψ̈] from the body state, the tire forces and the front steer δ_f: eq. 2a–2c,
        blended into the kinematic single-track model at low speed if the vehicle has
        ``low_speed`` (:meth:`_low_speed_blend`)."""
        dynamic = self._four_wheel_accel(xb, F)
        if self.params.low_speed is None:
            return dynamic
        return self._low_speed_blend(xb, F, delta, dynamic, self.params.low_speed)

    def _low_speed_blend(self, xb, F: _Forces, delta, dynamic, low: LowSpeed):
        """w·(four-wheel) + (1 − w)·(kinematic single-track), w a C¹ smoothstep of |ẋ|.

        The kinematic part (reference point at the CoG, as CommonRoad's KS model for its
        ST model's low speed) holds ẏ = ẋ·b·tan δ_f/(a+b) and ψ̇ = ẋ·tan δ_f/(a+b): their
        rates follow ẍ and relax onto them with the time constant τ. ẍ is the rear tires'
        longitudinal force (and the resistance) over m, which needs no slip angle.
        """
        p = self.params
        vx, vy, r = xb[0], xb[1], xb[2]
        b, wheelbase, tau = p.cg_to_rear_m, wheelbase_m(p), low.relaxation_time_s
        t = self.xp.fmin(self.xp.fmax((self.xp.fabs(vx) - low.kinematic_below_mps)
                            / (low.dynamic_above_mps - low.kinematic_below_mps), 0), 1)
        w = t**2 * (3 - 2 * t)
        curvature = self.xp.tan(delta) / wheelbase
        dvx = (F.Fx_wheel[2] + F.Fx_wheel[3] + self._resistance(vx)) / p.mass_kg
        kinematic = self.xp.vertcat(
            dvx,
            b * curvature * dvx + (vx * b * curvature - vy) / tau,
            curvature * dvx + (vx * curvature - r) / tau,
        )
        return w * dynamic + (1 - w) * kinematic

    def _resistance(self, vx):
        """Rolling resistance and drag along ẋ [N] (0 when ``resistance`` is off)."""
        p = self.params
        if not p.resistance.enabled:
            return 0
        res, eps = p.resistance, p.speed_eps_mps
        # Smooth sign(ẋ) and |ẋ|ẋ keep the resistance differentiable at ẋ = 0.
        return -res.rolling_coefficient * p.mass_kg * GRAVITY * self.xp.tanh(vx / eps) - (
            0.5 * res.air_density_kgm3 * res.drag_area_m2 * vx * self.xp.sqrt(vx**2 + eps**2))

    def _four_wheel_accel(self, xb, F: _Forces):
        """eq. 2a–2c: [ẍ, ÿ, ψ̈] of the four-wheel model."""
        p = self.params
        m, Iz = p.mass_kg, p.yaw_inertia_kgm2
        a, b, c = p.cg_to_front_m, p.cg_to_rear_m, p.half_track_m
        vx, vy, r = xb[0], xb[1], xb[2]
        fx_res = self._resistance(vx)
        Fx, Fy = F.Fx_body, F.Fy_body
        dvx = vy * r + (self.xp.sum1(Fx) + fx_res) / m
        dvy = -vx * r + self.xp.sum1(Fy) / m
        dr = (a * (Fy[0] + Fy[1]) - b * (Fy[2] + Fy[3])
              + c * (-Fx[0] + Fx[1] - Fx[2] + Fx[3])) / Iz
        return self.xp.vertcat(dvx, dvy, dr)

    def _pose_rate(self, x):
        psi, vx, vy, r = x[2], x[3], x[4], x[5]
        return self.xp.vertcat(vx * self.xp.cos(psi) - vy * self.xp.sin(psi),
                               vx * self.xp.sin(psi) + vy * self.xp.cos(psi), r)  # eq. 2d–2e


__all__ = ["GRAVITY", "NUMPY", "Dynamics", "input_slip_ratio", "library_params",
           "static_loads_N", "tire_slip_ratio", "wheelbase_m"]
