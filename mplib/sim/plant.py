"""The simulated car: the four-wheel model integrated finely between control instants."""

from __future__ import annotations

import dataclasses

import numpy as np

from mplib.planning.scenario import PlantConfig
from mplib.vehicle.model import VehicleModel, input_slip_ratio
from mplib.vehicle.params import VehicleParams


class Plant:
    """The four-wheel model (optionally with rear wheel-spin and sliding-mode slip control).

    Parameters
    ----------
    params : VehicleParams
        The planner's vehicle; ``config.mass_scale`` scales its mass and yaw inertia
        (model mismatch).
    mu : float
        The road's friction (may differ from the library's: model mismatch) [-].
    config : PlantConfig
    control_dt, plant_dt : float
        Control period and integration step [s]; RK4 with control_dt/plant_dt steps per
        control period, fused into one CasADi call.
    """

    def __init__(self, params: VehicleParams, mu: float, config: PlantConfig,
                 control_dt: float, plant_dt: float) -> None:
        if config.mass_scale != 1.0:
            params = dataclasses.replace(params, mass_kg=params.mass_kg * config.mass_scale,
                                         yaw_inertia_kgm2=params.yaw_inertia_kgm2
                                         * config.mass_scale)
        self.model = VehicleModel(params, mu)
        self.config = config
        steps = round(control_dt / plant_dt)
        self.wheel_spin = config.wheel_spin
        f = self.model.f_spin if config.wheel_spin else self.model.f
        self._step = self.model.rk4(control_dt, steps, f=f)
        self._rng = np.random.default_rng(config.seed)
        self._noise = None if config.noise_std is None else np.asarray(config.noise_std, float)

    def initial_state(self, xi: np.ndarray, rear_slip_ratio: float) -> np.ndarray:
        """The plant state for body/pose state ξ (wheel speeds realising the slip if spinning)."""
        xi = np.asarray(xi, float)
        return self.model.spin_state(xi, rear_slip_ratio) if self.wheel_spin else xi.copy()

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Advance one control period with the input held."""
        return np.asarray(self._step(x, u)).ravel()

    def measure(self, x: np.ndarray) -> np.ndarray:
        """The 6-state ξ the controller sees (with the configured sensor noise)."""
        xi = np.asarray(x[:6], float).copy()
        if self._noise is not None:
            xi += self._rng.normal(0.0, self._noise)
        return xi

    def rear_slip(self, x: np.ndarray, u: np.ndarray) -> float:
        """Achieved rear slip ratio, in the vehicle's ``slip_ratio_definition`` (the command
        itself under ideal slip control)."""
        if not self.wheel_spin:
            return float(u[1])
        p = self.model.params
        v = x[3] - p.half_track_m * x[5]
        kappa = (x[6] * p.wheel_radius_m - v) / np.hypot(v, p.speed_eps_mps)
        return float(input_slip_ratio(kappa, p.slip_ratio_definition))
