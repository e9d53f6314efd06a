"""The four-wheel vehicle model (paper Sec. II, eq. 1–3), defined once in CasADi.

State ξ = [X, Y, ψ, ẋ, ẏ, ψ̇]: inertial position [m], yaw [rad], body-frame
longitudinal and lateral velocity [m/s], yaw rate [rad/s] (y points left, ψ
counter-clockwise). Input u = [δ_f, σ_r]: front steer [rad] and rear slip ratio
[-] (positive = driving).

Two dynamics derive from one symbolic core :func:`_forces`:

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

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from mplib.vehicle.params import GRAVITY, LowSpeed, VehicleParams
from mplib.vehicle.tire import combined_forces

STATE_NAMES = ("X", "Y", "psi", "vx", "vy", "yaw_rate")
STATE_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s")
INPUT_NAMES = ("front_steer", "rear_slip_ratio")
INPUT_UNITS = ("rad", "-")
WHEELS = ("fl", "fr", "rl", "rr")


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
    """Symbolic per-wheel quantities (each a 4-vector in WHEELS order)."""

    alpha: ca.SX
    kappa: ca.SX
    Fz: ca.SX | ca.DM
    """The normal loads: constant (a DM) without load transfer."""
    Fx_wheel: ca.SX
    Fy_wheel: ca.SX
    Fx_body: ca.SX
    Fy_body: ca.SX
    v_long: ca.SX


class VehicleModel:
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
    ``tire_info``, ``f_spin``) is generated from the same symbolic expressions, so
    there is no second hand-written copy of the dynamics.
    """

    def __init__(self, params: VehicleParams, mu: float) -> None:
        if not 0.0 < mu <= 2.0:
            raise ValueError(f"mu: expected 0 < μ ≤ 2, found {mu}")
        self.params = params
        self.mu = float(mu)
        self._x = ca.SX.sym("xi", 6)
        self._u = ca.SX.sym("u", 2)
        self._omega = ca.SX.sym("omega_rear", 2)

    # ------------------------------------------------------------------ core
    def _corner_velocities(self, vx, vy, r, delta):
        p = self.params
        a, b, c = p.cg_to_front_m, p.cg_to_rear_m, p.half_track_m
        vxc = ca.vertcat(vx - c * r, vx + c * r, vx - c * r, vx + c * r)
        vyc = ca.vertcat(vy + a * r, vy + a * r, vy - b * r, vy - b * r)
        steer = ca.vertcat(delta, delta, 0, 0)
        v_long = vxc * ca.cos(steer) + vyc * ca.sin(steer)
        v_lat = -vxc * ca.sin(steer) + vyc * ca.cos(steer)
        return v_long, v_lat, steer

    def _wheel_forces(self, v_long, v_lat, steer, kappa, Fz):
        eps = self.params.speed_eps_mps
        alpha = ca.atan(-v_lat / ca.sqrt(v_long**2 + eps**2))
        fx, fy = combined_forces(alpha, kappa, Fz, self.mu, self.params.tire)
        fxb = fx * ca.cos(steer) - fy * ca.sin(steer)
        fyb = fx * ca.sin(steer) + fy * ca.cos(steer)
        return alpha, fx, fy, fxb, fyb

    def _rear_kappa(self, rear_slip_ratio):
        """Both rear wheels' κ under ideal slip control at input σ_r."""
        kappa = tire_slip_ratio(rear_slip_ratio, self.params.slip_ratio_definition)
        return ca.vertcat(kappa, kappa)

    def _forces(self, xb, delta, kappa_rear) -> _Forces:
        """Tire forces at body state ``xb`` = [ẋ, ẏ, ψ̇] with rear slip ratios ``kappa_rear``."""
        p = self.params
        vx, vy, r = xb[0], xb[1], xb[2]
        v_long, v_lat, steer = self._corner_velocities(vx, vy, r, delta)
        kappa = ca.vertcat(0, 0, kappa_rear[0], kappa_rear[1])
        fz_f, fz_r = p.static_loads_N()
        Fz = ca.DM([fz_f, fz_f, fz_r, fz_r])
        alpha, fx, fy, fxb, fyb = self._wheel_forces(v_long, v_lat, steer, kappa, Fz)
        lt = p.load_transfer
        if lt.longitudinal or lt.lateral:
            # One fixed-point pass: accelerations from the static-load forces.
            m, h = p.mass_kg, lt.cg_height_m
            ax = ca.sum1(fxb) / m
            ay = ca.sum1(fyb) / m
            dz_long = m * ax * h / (2 * p.wheelbase_m) if lt.longitudinal else 0
            roll = m * ay * h / (2 * p.half_track_m) if lt.lateral else 0
            kf = lt.roll_stiffness_front
            Fz = ca.vertcat(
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
        b, wheelbase, tau = p.cg_to_rear_m, p.wheelbase_m, low.relaxation_time_s
        t = ca.fmin(ca.fmax((ca.fabs(vx) - low.kinematic_below_mps)
                            / (low.dynamic_above_mps - low.kinematic_below_mps), 0), 1)
        w = t**2 * (3 - 2 * t)
        curvature = ca.tan(delta) / wheelbase
        dvx = (F.Fx_wheel[2] + F.Fx_wheel[3] + self._resistance(vx)) / p.mass_kg
        kinematic = ca.vertcat(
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
        return -res.rolling_coefficient * p.mass_kg * GRAVITY * ca.tanh(vx / eps) - (
            0.5 * res.air_density_kgm3 * res.drag_area_m2 * vx * ca.sqrt(vx**2 + eps**2))

    def _four_wheel_accel(self, xb, F: _Forces):
        """eq. 2a–2c: [ẍ, ÿ, ψ̈] of the four-wheel model."""
        p = self.params
        m, Iz = p.mass_kg, p.yaw_inertia_kgm2
        a, b, c = p.cg_to_front_m, p.cg_to_rear_m, p.half_track_m
        vx, vy, r = xb[0], xb[1], xb[2]
        fx_res = self._resistance(vx)
        Fx, Fy = F.Fx_body, F.Fy_body
        dvx = vy * r + (ca.sum1(Fx) + fx_res) / m
        dvy = -vx * r + ca.sum1(Fy) / m
        dr = (a * (Fy[0] + Fy[1]) - b * (Fy[2] + Fy[3])
              + c * (-Fx[0] + Fx[1] - Fx[2] + Fx[3])) / Iz
        return ca.vertcat(dvx, dvy, dr)

    @staticmethod
    def _pose_rate(x):
        psi, vx, vy, r = x[2], x[3], x[4], x[5]
        return ca.vertcat(vx * ca.cos(psi) - vy * ca.sin(psi),
                          vx * ca.sin(psi) + vy * ca.cos(psi), r)  # eq. 2d–2e

    # ------------------------------------------------------- derived functions
    @cached_property
    def f(self) -> ca.Function:
        """eq. 3: ξ̇ = f(ξ, u) with ideal rear slip control (6 states, 2 inputs)."""
        x, u = self._x, self._u
        xb = x[3:6]
        F = self._forces(xb, u[0], self._rear_kappa(u[1]))
        xdot = ca.vertcat(self._pose_rate(x), self._body_accel(xb, F, u[0]))
        return ca.Function("f", [x, u], [xdot], ["xi", "u"], ["xi_dot"])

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
