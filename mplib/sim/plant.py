"""The simulated car: the four-wheel model integrated finely between control instants."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from mplib.errors import ConfigError
from mplib.sim.settings import PlantConfig
from mplib.vehicle.model import VehicleModel, input_slip_ratio
from mplib.vehicle.params import VehicleParams

MAX_STEP_RATE = 1.0
"""Largest h·|λ| allowed for the plant's fastest designed mode (the sliding-mode layer,
λ = −k, and the actuator lags, λ = −1/τ): RK4 is stable for h·λ ≥ −2.79 on the real axis
and accurate to ≈ 1e-3 per step at h·λ = −1."""


class Plant:
    """The simulated car of ``sim.plant`` (see :class:`PlantConfig`).

    State: ξ (6), then the rear wheel speeds [ω_rl, ω_rr] [rad/s] with ``wheel_spin``,
    then the actuators' outputs [δ_f rad, σ_r -] with an actuator lag. Every dynamics is
    :class:`~mplib.vehicle.model.VehicleModel`'s ``f`` (its slip no lower than a locked
    wheel's, :meth:`_braking_limited`) or ``f_spin``; the lags are τ·u̇ = u_cmd − u on top.

    Parameters
    ----------
    params : VehicleParams
        The planner's vehicle; ``config.mass_scale`` scales its mass and yaw inertia
        (model mismatch), ``load_transfer`` switches on both load transfers.
    mu : float
        The road's friction (may differ from the library's: model mismatch) [-].
    config : PlantConfig
    control_dt, plant_dt : float
        Control period and integration step [s]; RK4 with control_dt/plant_dt steps per
        control period, fused into one CasADi call.

    Raises
    ------
    ConfigError
        ``plant_dt`` too long for the fastest mode (:data:`MAX_STEP_RATE`).
    """

    def __init__(self, params: VehicleParams, mu: float, config: PlantConfig,
                 control_dt: float, plant_dt: float) -> None:
        settings = config.resolved()
        if config.mass_scale != 1.0:
            params = dataclasses.replace(params, mass_kg=params.mass_kg * config.mass_scale,
                                         yaw_inertia_kgm2=params.yaw_inertia_kgm2
                                         * config.mass_scale)
        if settings["load_transfer"]:
            params = params.with_switches(longitudinal=True, lateral=True)
        self.model = VehicleModel(params, mu)
        self.config = config
        self.wheel_spin = bool(settings["wheel_spin"])
        self.lag_s = np.asarray(settings["actuator_lag_s"], float)
        self.load_transfer = bool(settings["load_transfer"])
        rates = [params.slip_controller.gain_ps] if self.wheel_spin else []
        rates += [1.0 / tau for tau in self.lag_s if tau > 0]
        if rates and plant_dt * max(rates) > MAX_STEP_RATE:
            raise ConfigError(
                f"sim.plant_dt: expected at most {MAX_STEP_RATE / max(rates):.3g} s (h·|λ| ≤ "
                f"{MAX_STEP_RATE} for the plant's fastest mode, |λ| = {max(rates):.3g} 1/s), "
                f"found {plant_dt!r} s")
        self.plant_dt = plant_dt
        f = self.model.f_spin if self.wheel_spin else self._braking_limited(self.model.f)
        self._n_core = f.size1_in(0)
        if np.any(self.lag_s > 0):
            f = self._lagged(f)
        self._step = self.model.rk4(control_dt, round(control_dt / plant_dt), f=f)
        self._rng = np.random.default_rng(config.seed)
        noise = settings["noise_std"]
        self._noise = None if noise is None else np.asarray(noise, float)

    def _braking_limited(self, f: ca.Function) -> ca.Function:
        """``f`` (ideal slip control) with the achieved σ_r no lower than a locked rear wheel's.

        A brake is friction: it can stop a wheel (ω = 0, κ = −v/√(v² + ε²) at the rear
        wheel's ground speed v) and hold it, but not turn it backwards, and the car has no
        reverse. Below that slip the command would drive the car backwards from rest, so the
        plant applies the larger of the command and the slip of the locked wheel that reverses
        first (the one of the two rear wheels with the lower speed; the model's σ_r acts on
        both). Above the locked slip, which is −1 + O(ε²/v²) when rolling, nothing changes.
        """
        x, u = ca.SX.sym("x", f.size1_in(0)), ca.SX.sym("u", 2)
        return ca.Function("f_braking_limited", [x, u],
                           [f(x, ca.vertcat(u[0], ca.fmax(u[1], self._locked_slip(x))))],
                           ["x", "u"], ["x_dot"])

    def _locked_slip(self, x):
        """σ_r of the locked rear wheel that would reverse first, at state ``x`` (CasADi or
        numpy), in the vehicle's ``slip_ratio_definition``."""
        p = self.model.params
        v = x[3] - p.half_track_m * abs(x[5])  # the slower rear wheel's ground speed
        kappa = -v / (v**2 + p.speed_eps_mps**2) ** 0.5
        return input_slip_ratio(kappa, p.slip_ratio_definition)

    def _lagged(self, f: ca.Function) -> ca.Function:
        """``f`` driven through first-order actuators (a zero time constant passes through)."""
        n = self._n_core
        z, u_cmd = ca.SX.sym("z", n + 2), ca.SX.sym("u", 2)
        u_act = z[n:]
        lagged = self.lag_s > 0
        u_in = ca.vertcat(*[u_act[i] if lagged[i] else u_cmd[i] for i in range(2)])
        rate = ca.vertcat(*[(u_cmd[i] - u_act[i]) / self.lag_s[i] if lagged[i] else 0
                            for i in range(2)])
        return ca.Function("f_lagged", [z, u_cmd], [ca.vertcat(f(z[:n], u_in), rate)],
                           ["x", "u"], ["x_dot"])

    def describe(self) -> dict:
        """The plant's settings (summary and run file key ``plant``)."""
        return {
            "model": self.config.model, "wheel_spin": self.wheel_spin,
            "load_transfer": self.load_transfer,
            "actuator_lag_s": {"front_steer": float(self.lag_s[0]),
                               "rear_slip_ratio": float(self.lag_s[1])},
            "noise": None if self._noise is None else {
                "std": dict(zip(("X_m", "Y_m", "psi_rad", "vx_mps", "vy_mps",
                                 "yaw_rate_radps"), self._noise.tolist(), strict=True)),
                "seed": self.config.seed},
            "mu": self.model.mu, "mass_scale": self.config.mass_scale,
            "step_s": self.plant_dt,
        }

    def initial_state(self, xi: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The plant state for ξ in steady state under input u = [δ_f, σ_r] (wheel speeds
        realising σ_r, actuators at u)."""
        xi = np.asarray(xi, float)
        x = self.model.spin_state(xi, float(u[1])) if self.wheel_spin else xi.copy()
        return np.r_[x, u] if np.any(self.lag_s > 0) else x

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Advance one control period with the command u held."""
        return np.asarray(self._step(x, u)).ravel()

    def measure(self, x: np.ndarray) -> np.ndarray:
        """The 6-state ξ the controller sees (with the configured sensor noise)."""
        xi = np.asarray(x[:6], float).copy()
        if self._noise is not None:
            xi += self._rng.normal(0.0, self._noise)
        return xi

    def applied(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """What acts on the tyres under command u: [δ_f rad, σ_r -] (the actuators' outputs,
        σ_r as the rear wheel speed realises it with wheel spin)."""
        lagged = self.lag_s > 0
        a = np.where(lagged, x[self._n_core:self._n_core + 2] if lagged.any() else 0.0, u)
        a[1] = self.rear_slip(x, a)
        return a

    def rear_slip(self, x: np.ndarray, u: np.ndarray) -> float:
        """Achieved rear slip ratio, in the vehicle's ``slip_ratio_definition`` (under ideal
        slip control the command, no lower than a locked rear wheel's)."""
        if not self.wheel_spin:
            return float(max(u[1], self._locked_slip(x)))
        p = self.model.params
        v = x[3] - p.half_track_m * x[5]
        kappa = (x[6] * p.wheel_radius_m - v) / np.hypot(v, p.speed_eps_mps)
        return float(input_slip_ratio(kappa, p.slip_ratio_definition))
