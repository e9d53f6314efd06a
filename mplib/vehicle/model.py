"""The four-wheel vehicle model (paper Sec. II, eq. 1–3), defined once in CasADi.

State ξ = [X, Y, ψ, ẋ, ẏ, ψ̇]: inertial position [m], yaw [rad], body-frame
longitudinal and lateral velocity [m/s], yaw rate [rad/s] (y points left, ψ
counter-clockwise). Input u = [δ_f, σ_r]: front steer [rad] and rear slip ratio
[-] (positive = driving).

Two dynamics derive from one core, the equations of :mod:`mplib.vehicle.dynamics`
(written once for CasADi symbols and numpy arrays alike):

* ``f`` — eq. 3, the closed loop with *ideal* slip control (σ_r achieved).
* ``f_spin`` — the higher-fidelity plant: 8 states (ξ plus rear wheel speeds
  ω_rl, ω_rr [rad/s]) whose rear wheel torques come from a sliding-mode controller
  that tracks σ_r (paper Sec. II), saturated at the torque limit.

Front wheels roll freely (κ = 0). Slip angles and slip ratios are regularised at
low speed by ``speed_eps_mps`` (ε): α = atan(−v_c / √(v_l² + ε²)) and
κ = (ωR − v_l) / √(v_l² + ε²), so the model and its derivatives are finite at ẋ → 0.
The input σ_r is read in the vehicle's ``slip_ratio_definition`` and converted to the
tire's κ by :func:`tire_slip_ratio` in every dynamics (see docs/model.md).
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from mplib.vehicle.dynamics import Dynamics, input_slip_ratio, tire_slip_ratio
from mplib.vehicle.params import VehicleParams

STATE_NAMES = ("X", "Y", "psi", "vx", "vy", "yaw_rate")
STATE_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s")
INPUT_NAMES = ("front_steer", "rear_slip_ratio")
INPUT_UNITS = ("rad", "-")
WHEELS = ("fl", "fr", "rl", "rr")

__all__ = ["INPUT_NAMES", "INPUT_UNITS", "STATE_NAMES", "STATE_UNITS", "WHEELS",
           "VehicleModel", "input_slip_ratio", "mirror_input", "mirror_state",
           "tire_slip_ratio"]


class VehicleModel(Dynamics):
    """CasADi functions of the four-wheel model for one vehicle on one road.

    Parameters
    ----------
    params : VehicleParams
        Vehicle and tire parameters.
    mu : float
        Road friction coefficient μ [-].

    Notes
    -----
    Every numeric function here (``f``, ``f_body``, ``jac_body``, ``step``,
    ``tire_info``, ``f_spin``) is generated from the same symbolic expressions, the
    equations of :class:`mplib.vehicle.dynamics.Dynamics` on CasADi symbols; their numpy
    form (the planning runtime's) is the same class on numpy arrays, so there is no second
    hand-written copy of the dynamics.
    """

    def __init__(self, params: VehicleParams, mu: float) -> None:
        super().__init__(params, mu, ca)
        self._x = ca.SX.sym("xi", 6)
        self._u = ca.SX.sym("u", 2)
        self._omega = ca.SX.sym("omega_rear", 2)

    # ------------------------------------------------------- derived functions
    @cached_property
    def f(self) -> ca.Function:
        """eq. 3: ξ̇ = f(ξ, u) with ideal rear slip control (6 states, 2 inputs)."""
        x, u = self._x, self._u
        return ca.Function("f", [x, u], [self.rate(x, u)], ["xi", "u"], ["xi_dot"])

    @cached_property
    def f_body(self) -> ca.Function:
        """Body dynamics only: [ẍ, ÿ, ψ̈] = f_b(ξ_b, u) (pose-independent, eq. 2a–2c)."""
        xb = ca.SX.sym("xi_b", 3)
        u = self._u
        out = self.f(ca.vertcat(0, 0, 0, xb), u)[3:6]
        return ca.Function("f_body", [xb, u], [out], ["xi_b", "u"], ["xi_b_dot"])

    @cached_property
    def jac_body(self) -> ca.Function:
        """Exact Jacobians (∂f_b/∂ξ_b (3×3), ∂f_b/∂u (3×2)) of the body dynamics."""
        xb = ca.SX.sym("xi_b", 3)
        u = self._u
        fb = self.f_body(xb, u)
        return ca.Function("jac_body", [xb, u], [ca.jacobian(fb, xb), ca.jacobian(fb, u)],
                           ["xi_b", "u"], ["A", "B"])

    @cached_property
    def jac(self) -> ca.Function:
        """Exact Jacobians (∂f/∂ξ (6×6), ∂f/∂u (6×2)) of the full model."""
        x, u = self._x, self._u
        fx = self.f(x, u)
        return ca.Function("jac_full", [x, u], [ca.jacobian(fx, x), ca.jacobian(fx, u)],
                           ["xi", "u"], ["A", "B"])

    @cached_property
    def tire_info(self) -> ca.Function:
        """Per-wheel diagnostics at (ξ_b, u), each a 4-vector in (fl, fr, rl, rr) order.

        Outputs: ``alpha`` slip angle [rad], ``kappa`` slip ratio [-], ``Fz`` load [N],
        ``Fx``, ``Fy`` wheel-frame forces [N], ``utilisation`` ‖F‖/(μ·D(Fz)) [-]
        (the force as a fraction of the friction-limited peak).
        """
        xb = ca.SX.sym("xi_b", 3)
        u = self._u
        F, peak = self._forces_and_peak(xb, u)
        util = ca.sqrt(F.Fx_wheel**2 + F.Fy_wheel**2) / peak
        return ca.Function(
            "tire_info", [xb, u], [F.alpha, F.kappa, F.Fz, F.Fx_wheel, F.Fy_wheel, util],
            ["xi_b", "u"], ["alpha", "kappa", "Fz", "Fx", "Fy", "utilisation"],
        )

    @cached_property
    def utilisation_squared(self) -> ca.Function:
        """(‖F‖/(μ·D(Fz)))² per wheel at (ξ_b, u): the square of ``tire_info``'s utilisation,
        smooth where a tire makes no force (the norm's derivative is singular there), for
        constraints in an NLP."""
        xb = ca.SX.sym("xi_b", 3)
        u = self._u
        F, peak = self._forces_and_peak(xb, u)
        return ca.Function("utilisation_squared", [xb, u],
                           [(F.Fx_wheel**2 + F.Fy_wheel**2) / peak**2], ["xi_b", "u"],
                           ["utilisation_squared"])

    def _forces_and_peak(self, xb, u):
        """Wheel forces and the friction-limited lateral peak μ·D(Fz) [N] of each wheel."""
        F = self._forces(xb, u[0], self._rear_kappa(u[1]))
        lat = self.params.tire.lateral
        fz = F.Fz / 1000.0
        return F, self.mu * (lat.a[0] * fz**2 + lat.a[1] * fz)

    def rk4(self, dt: float, substeps: int = 1, f: ca.Function | None = None) -> ca.Function:
        """Fixed-step RK4 map x⁺ = Φ(x, u) over ``dt`` [s] with ``substeps`` inner steps.

        Parameters
        ----------
        dt : float
            Step length [s].
        substeps : int
            Number of RK4 steps inside ``dt``.
        f : casadi.Function, optional
            Dynamics to integrate (default ``self.f``; pass ``self.f_spin`` for the
            wheel-spin plant).
        """
        f = self.f if f is None else f
        x = ca.SX.sym("x", f.size1_in(0))
        u = ca.SX.sym("u", f.size1_in(1))
        h = dt / substeps
        xk = x
        for _ in range(substeps):
            k1 = f(xk, u)
            k2 = f(xk + h / 2 * k1, u)
            k3 = f(xk + h / 2 * k2, u)
            k4 = f(xk + h * k3, u)
            xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return ca.Function("rk4", [x, u], [xk], ["x", "u"], ["x_next"])

    # ------------------------------------------------------- wheel-spin plant
    @cached_property
    def f_spin(self) -> ca.Function:
        """Plant with rear wheel-spin dynamics and the sliding-mode slip controller.

        State (8): ξ followed by the rear wheel speeds [ω_rl, ω_rr] [rad/s]. Input:
        u = [δ_f, σ_r,des]. Each rear wheel obeys I_w·ω̇ = T − R_w·F_x; the torque T
        makes the sliding variable s = κ − κ(σ_r,des) obey ṡ = −k·φ·sat(s/φ) (equivalent
        control from the model's own acceleration), clipped to ±T_max: inside the boundary
        layer |s| ≤ φ the slip error decays with the time constant 1/k, outside it at the
        rate k·φ. A stopped wheel (ω ≤ 0) gets at least the torque that holds it: a brake
        cannot turn a wheel backwards (docs/simulation.md, standstill).
        """
        p = self.params
        x8 = ca.SX.sym("x_spin", 8)
        u = self._u
        x, omega = x8[0:6], x8[6:8]
        xb = x[3:6]
        eps, R, Iw = p.speed_eps_mps, p.wheel_radius_m, p.wheel_inertia_kgm2
        v_long, _, _ = self._corner_velocities(xb[0], xb[1], xb[2], u[0])
        v_rear = v_long[2:4]
        v_norm = ca.sqrt(v_rear**2 + eps**2)
        kappa = (omega * R - v_rear) / v_norm
        F = self._forces(xb, u[0], kappa)
        acc = self._body_accel(xb, F, u[0])
        c = p.half_track_m
        dv_rear = ca.vertcat(acc[0] - c * acc[2], acc[0] + c * acc[2])
        sc = p.slip_controller
        s = kappa - tire_slip_ratio(u[1], p.slip_ratio_definition)
        sat = ca.fmin(ca.fmax(s / sc.boundary_layer, -1), 1)
        reach = sc.gain_ps * sc.boundary_layer  # ṡ = −k·s inside the layer, −k·φ outside
        omega_dot_des = (dv_rear * (1 + kappa) - v_norm * reach * sat) / R
        Fx_rear = F.Fx_wheel[2:4]
        t_max = p.limits.max_wheel_torque_Nm
        torque = ca.fmin(ca.fmax(Iw * omega_dot_des + R * Fx_rear, -t_max), t_max)
        # A brake is friction: it holds a stopped wheel up to its torque limit but cannot
        # turn it backwards (the car has no reverse), so at ω ≤ 0 the torque is at least
        # the one that holds the wheel, R·F_x within ±T_max.
        hold = ca.fmin(ca.fmax(R * Fx_rear, -t_max), t_max)
        torque = ca.if_else(omega <= 0, ca.fmax(torque, hold), torque)
        omega_dot = (torque - R * Fx_rear) / Iw
        xdot = ca.vertcat(self._pose_rate(x), acc, omega_dot)
        return ca.Function("f_spin", [x8, u], [xdot], ["x", "u"], ["x_dot"])

    def spin_state(self, xi: np.ndarray, rear_slip_ratio: float) -> np.ndarray:
        """Extend a 6-state ξ with rear wheel speeds that realise ``rear_slip_ratio`` [-]."""
        p = self.params
        vx, _vy, r = xi[3], xi[4], xi[5]
        c, eps = p.half_track_m, p.speed_eps_mps
        v_rear = np.array([vx - c * r, vx + c * r])
        kappa = tire_slip_ratio(rear_slip_ratio, p.slip_ratio_definition)
        omega = (v_rear + kappa * np.sqrt(v_rear**2 + eps**2)) / p.wheel_radius_m
        return np.concatenate([np.asarray(xi, float), omega])


def mirror_state(x: np.ndarray) -> np.ndarray:
    """Mirror a state about the X axis: (X, Y, ψ, ẋ, ẏ, ψ̇) → (X, −Y, −ψ, ẋ, −ẏ, −ψ̇)."""
    return np.asarray(x, float) * np.array([1, -1, -1, 1, -1, -1], float)[: len(x)]


def mirror_input(u: np.ndarray) -> np.ndarray:
    """Mirror an input: (δ_f, σ_r) → (−δ_f, σ_r)."""
    return np.asarray(u, float) * np.array([-1.0, 1.0])
