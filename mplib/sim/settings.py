"""Settings of the closed loop: the plant, the driver, the simulation (a scenario's ``sim``
section) and the outcome it must have (its ``expect`` section)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from mplib.config import NAME_PATTERN, bounded, check_interval, check_length
from mplib.control.settings import MPCSettings

PLANT_MODELS = {
    # model: (wheel_spin, load_transfer, actuator_lag_s [steer s, slip s], noise_std)
    "high_fidelity": (True, True, [0.05, 0.05], [0.01, 0.01, 0.002, 0.02, 0.02, 0.005]),
    "ideal": (False, False, [0.0, 0.0], None),
}
"""Defaults of each plant model; a key set in ``sim.plant`` overrides its model's default."""


@dataclass(frozen=True)
class PlantConfig:
    """The simulated car (docs/simulation.md#the-plant).

    ``model: high_fidelity`` (default): rear wheel-spin dynamics with the sliding-mode slip
    controller acting through the wheel torque, longitudinal and lateral load transfer,
    first-order lags on the steer and slip actuators, seeded sensor noise. ``model: ideal``:
    the controller's own model, eq. 3 with ideal slip control, measured exactly (the paper's
    nominal setting). ``wheel_spin``, ``load_transfer``, ``actuator_lag_s`` and ``noise_std``
    left null take the model's default (:data:`PLANT_MODELS`).
    """

    model: Literal["high_fidelity", "ideal"] = "high_fidelity"
    mu: float | None = bounded(None, doc="plant road friction μ [-]", gt=0.0, le=2.0)
    mass_scale: float = bounded(1.0, doc="plant mass / nominal mass [-]", gt=0.0)
    wheel_spin: bool | None = None
    load_transfer: bool | None = None
    actuator_lag_s: list[float] | None = None
    """First-order time constants of the steer and slip actuators [s, s]; 0 = no lag."""
    noise_std: list[float] | None = None
    """Standard deviations of the measurement noise on [X m, Y m, ψ rad, ẋ m/s, ẏ m/s,
    ψ̇ rad/s]."""
    seed: int = bounded(0, doc="random seed", ge=0)

    def __post_init__(self) -> None:
        if self.noise_std is not None:
            check_length(
                self.noise_std, 6, "noise_std", "6 values for [X, Y, psi, vx, vy, yaw_rate]"
            )
            if any(s < 0 for s in self.noise_std):
                raise ValueError(f"noise_std: expected values >= 0, found {self.noise_std!r}")
        if self.actuator_lag_s is not None:
            check_length(self.actuator_lag_s, 2, "actuator_lag_s", "[steer s, slip s]")
            if any(s < 0 for s in self.actuator_lag_s):
                raise ValueError(
                    f"actuator_lag_s: expected values >= 0, found {self.actuator_lag_s!r}")

    def resolved(self) -> dict[str, Any]:
        """``wheel_spin``, ``load_transfer``, ``actuator_lag_s``, ``noise_std`` with the
        model's defaults filled in."""
        defaults = dict(zip(("wheel_spin", "load_transfer", "actuator_lag_s", "noise_std"),
                            PLANT_MODELS[self.model], strict=True))
        return {k: v if getattr(self, k) is None else getattr(self, k)
                for k, v in defaults.items()}


@dataclass(frozen=True)
class DriverSettings:
    """The human driver model of the semi-autonomous runs: a lane keeper.

    δ_f = −k_lat·e_lat − k_psi·e_ψ (path-aligned errors to the reference lane), and
    σ_r = σ_trim + k_speed·(ẋ_ref − ẋ). After a takeover the input blends from the driver's
    to the controller's over ``blend_time``.
    """

    k_lat: float = bounded(0.05, doc="steer per lateral error [rad/m]", ge=0.0)
    k_psi: float = bounded(0.8, doc="steer per heading error [rad/rad]", ge=0.0)
    k_speed: float = bounded(0.02, doc="slip per speed error [1/(m/s)]", ge=0.0)
    blend_time: float = bounded(0.2, doc="driver → controller blend [s]", ge=0.0)


MPC_STEP_BUDGET_S = 0.01
"""The MPC's share of each control period [s] that a replanning query leaves it (our
estimate: the rti step's median is a few ms, summary ``mpc_ms_median``)."""


@dataclass(frozen=True)
class SimConfig:
    """Closed-loop simulation settings (planner + MPC + plant)."""

    duration: float = bounded(10.0, doc="simulated time [s]", gt=0.0)
    control_dt: float = bounded(0.05, doc="MPC sample time [s]", gt=0.0)
    plant_dt: float = bounded(0.001, doc="plant integration step [s]", gt=0.0)
    replan_dt: float = bounded(0.5, doc="planner period [s]", gt=0.0)
    plan_time_limit_s: float | None = bounded(
        None, doc="wall-time limit of a replanning query [s]; default: replan_dt minus the "
        "MPC's share (MPC_STEP_BUDGET_S per control period)", gt=0.0)
    driver: Literal["autonomous", "attentive", "distracted"] = "autonomous"
    takeover_alpha_max_deg: float = bounded(3.7, doc="takeover threshold on α_max [deg]", gt=0.0)
    plant: PlantConfig = field(default_factory=PlantConfig)
    braking_recovery: bool = True
    brake_to_trim: str = bounded("straight_slow", doc="trim of the braking recovery",
                                 pattern=NAME_PATTERN)
    brake_deceleration: float = bounded(2.0, doc="braking recovery deceleration [m/s²]", gt=0.0)
    mpc: MPCSettings = field(default_factory=MPCSettings)
    driver_model: DriverSettings = field(default_factory=DriverSettings)

    def __post_init__(self) -> None:
        for fine, coarse in (("plant_dt", "control_dt"), ("control_dt", "replan_dt")):
            ratio = getattr(self, coarse) / getattr(self, fine)
            if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
                raise ValueError(
                    f"{coarse}: expected a whole multiple of {fine} ({getattr(self, fine)!r} s), "
                    f"found {getattr(self, coarse)!r} s"
                )
        if self.plan_time_limit_s is None and self.control_dt <= MPC_STEP_BUDGET_S:
            raise ValueError(f"plan_time_limit_s: expected a value: the default, replan_dt "
                             f"minus {MPC_STEP_BUDGET_S:g} s per control period for the MPC, "
                             f"leaves no time at control_dt = {self.control_dt!r} s")
        if abs(self.mpc.dt - self.control_dt) > 1e-12:
            raise ValueError(f"mpc.dt: expected the control period control_dt = "
                             f"{self.control_dt!r} s, found {self.mpc.dt!r} s")

    @property
    def query_time_limit_s(self) -> float:
        """The wall-time limit of a replanning query [s]: ``plan_time_limit_s``, else
        ``replan_dt`` minus :data:`MPC_STEP_BUDGET_S` for each control period in it."""
        if self.plan_time_limit_s is not None:
            return self.plan_time_limit_s
        steps = round(self.replan_dt / self.control_dt)
        return steps * (self.control_dt - MPC_STEP_BUDGET_S)


@dataclass(frozen=True)
class ExpectConfig:
    """The outcome a scenario's closed loop must have (``mplib simulate`` exits 4 otherwise).

    Every key is optional; an absent (null) key is not checked. The booleans compare with the
    run summary's key of the same name; ``*_min`` and ``*_max`` bound a summary figure;
    ``plan_alpha_max_deg`` is an interval [lo, hi] for the α_max of the first followed plan.
    """

    reached_target: bool | None = None
    collision: bool | None = None
    left_road: bool | None = None
    takeover: bool | None = None
    braked: bool | None = None
    drift_time_s_min: float | None = bounded(
        None, doc="least time with |β| ≥ 5° (summary drift_time_s) [s]", ge=0.0)
    plan_alpha_max_deg: list[float] | None = None
    max_tracking_error_m_max: float | None = bounded(
        None, doc="largest allowed summary max_tracking_error_m [m]", gt=0.0)
    mpc_failures_max: int | None = bounded(
        None, doc="largest allowed number of failed MPC steps", ge=0)
    min_clearance_m_min: float | None = bounded(
        None, doc="least allowed summary min_clearance_m (every obstacle, moving ones where "
        "they are at the same time) [m]")

    def __post_init__(self) -> None:
        if self.plan_alpha_max_deg is not None:
            check_interval(self.plan_alpha_max_deg, "plan_alpha_max_deg")
