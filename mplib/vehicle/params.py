"""Vehicle and tire parameters, loaded and validated from ``configs/vehicles/*.yaml``.

Every numeric parameter of a vehicle file must be listed in its ``sources`` mapping
(``key: "where the number comes from"``, or ``"estimate: why"`` for our own
estimates); :func:`load_vehicle` refuses a file with an unsourced number.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Generic, Literal, Protocol, TypeVar

from mplib.config import (
    NAME_PATTERN,
    bounded,
    dump_yaml,
    from_mapping,
    parse_yaml,
    read_yaml,
    text_hash,
)
from mplib.errors import ConfigError
from mplib.resources import resolve
from mplib.vehicle.dynamics import GRAVITY as GRAVITY  # g [m/s²], defined with the equations
from mplib.vehicle.dynamics import static_loads_N, wheelbase_m


class _NamesVehicle(Protocol):
    """A config with a ``vehicle`` key: the vehicle file, relative to the config's."""

    @property
    def vehicle(self) -> str: ...


C = TypeVar("C", bound=_NamesVehicle)


@dataclass(frozen=True)
class MagicFormulaLateral:
    """Pure lateral-slip magic formula of Bakker, Nyborg & Pacejka (SAE 870421, 1987).

    Units of the original fit: load Fz in kN, slip angle α in degrees, force in N.
    D = a1·Fz² + a2·Fz, BCD = a3·sin(a4·atan(a5·Fz)), B = BCD/(C·D),
    E = a6·Fz² + a7·Fz + a8; F = D·sin(C·atan(B·φ)), φ = (1−E)·α + (E/B)·atan(B·α).
    """

    C: float = bounded(doc="shape factor C [-]", gt=0.0)
    a: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        if len(self.a) != 8:
            raise ValueError(f"lateral.a: expected 8 coefficients a1..a8, found {len(self.a)}")


@dataclass(frozen=True)
class MagicFormulaLongitudinal:
    """Pure longitudinal-slip magic formula (BNP87); slip ratio κ in percent.

    D = b1·Fz² + b2·Fz, BCD = (b3·Fz² + b4·Fz)·exp(−b5·Fz), B = BCD/(C·D),
    E = b6·Fz² + b7·Fz + b8.
    """

    C: float = bounded(doc="shape factor C [-]", gt=0.0)
    b: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        if len(self.b) != 8:
            raise ValueError(
                f"longitudinal.b: expected 8 coefficients b1..b8, found {len(self.b)}"
            )


@dataclass(frozen=True)
class TireParams:
    """Tire model: BNP87 pure-slip curves, the force along the slip direction.

    ``mu_scaling`` chooses how the road friction μ scales the nominal (dry, μ = 1)
    curve F0: ``similarity`` gives F = μ·F0(slip/μ) (peak scales with μ, cornering
    stiffness unchanged, the peak moves to a smaller slip); ``vertical`` gives
    F = μ·F0(slip) (stiffness scales with μ too). ``stiffness_mu_exponent`` e further
    multiplies the slip read on the curve by μ^e, so both stiffnesses scale by μ^e.
    """

    lateral: MagicFormulaLateral
    longitudinal: MagicFormulaLongitudinal
    mu_scaling: Literal["similarity", "vertical"] = "similarity"
    combined_slip: Literal["norm", "bnp87"] = "norm"
    """Magnitude at which the pure curves are read under combined slip (docs/model.md):
    ``norm`` s = ‖(κ, tan α)‖; ``bnp87`` BNP87's theoretical slip σ = ‖(κ, tan α)‖/(1+κ)."""
    similarity_form: Literal["magnitude", "slip_vector", "curve"] = "magnitude"
    """Where ``similarity`` divides by μ: ``magnitude`` the combined-slip magnitude,
    Fy0(atan(σ/μ)); ``slip_vector`` the slips (κ/μ, tan α/μ) before σ is formed (same as
    ``magnitude`` under ``norm``); ``curve`` each curve's own argument, Fy0(atan(σ)/μ)."""
    stiffness_mu_exponent: float = bounded(
        0.0, doc="e: cornering and slip stiffness scaled by μ^e [-]", ge=0.0, le=1.0)


@dataclass(frozen=True)
class Resistance:
    """Rolling resistance and aerodynamic drag (off by default)."""

    enabled: bool = False
    rolling_coefficient: float = bounded(0.0, doc="rolling resistance coefficient f_r [-]", ge=0.0)
    drag_area_m2: float = bounded(0.0, doc="drag coefficient times frontal area C_d·A [m²]", ge=0.0)
    air_density_kgm3: float = bounded(1.2, doc="air density ρ [kg/m³]", gt=0.0)


@dataclass(frozen=True)
class LoadTransfer:
    """Quasi-static load transfer from the CoG height (off by default).

    ``longitudinal`` moves ΔFz = m·a_x·h/(a+b) from the front to the rear axle;
    ``lateral`` moves m·a_y·h/(2c) between left and right, split between axles by
    ``roll_stiffness_front`` (the front share). The accelerations come from one
    fixed-point pass on the tire forces at static load (no algebraic loop).
    """

    longitudinal: bool = False
    lateral: bool = False
    cg_height_m: float = bounded(0.55, doc="CoG height h [m]", gt=0.0)
    roll_stiffness_front: float = bounded(
        0.5, doc="front share of the roll stiffness [-]", ge=0.0, le=1.0
    )


@dataclass(frozen=True)
class Limits:
    """Actuator limits used by maneuver optimization and MPC (eq. 15d–e)."""

    max_steer_rad: float = bounded(0.5, doc="|δ_f| bound [rad]", gt=0.0)
    max_steer_rate_radps: float = bounded(0.6, doc="|dδ_f/dt| bound [rad/s]", gt=0.0)
    min_rear_slip: float = bounded(-0.3, doc="σ_r lower bound (braking) [-]", gt=-1.0, le=0.0)
    max_rear_slip: float = bounded(0.3, doc="σ_r upper bound (driving) [-]", ge=0.0)
    max_rear_slip_rate_ps: float = bounded(1.0, doc="|dσ_r/dt| bound [1/s]", gt=0.0)
    max_wheel_torque_Nm: float = bounded(3000.0, doc="|T| per rear wheel [N·m]", gt=0.0)


@dataclass(frozen=True)
class SlipController:
    """Sliding-mode rear slip-ratio controller (paper Sec. II) for the wheel-spin plant."""

    gain_ps: float = bounded(
        40.0, doc="sliding gain k in ds/dt = -k·φ·sat(s/φ); 1/k is the time constant in the "
        "boundary layer [1/s]", gt=0.0)
    boundary_layer: float = bounded(0.01, doc="boundary-layer width φ [-]", gt=0.0)


@dataclass(frozen=True)
class LowSpeed:
    """Blend into a kinematic single-track model at low speed (docs/model.md).

    The slip angles of the four-wheel model are singular as ẋ → 0: its lateral and yaw
    modes have |λ| ≈ ΣC_α/(m·ẋ), too fast for a fixed-step integrator near standstill.
    With weight w(ẋ) — 0 below ``kinematic_below_mps``, 1 above ``dynamic_above_mps``, a C¹
    smoothstep between — the body dynamics are w·(four-wheel) + (1 − w)·(kinematic), where
    the kinematic part holds ẏ and ψ̇ on the kinematic single-track values
    ẏ = ẋ·b·tan δ_f/(a+b), ψ̇ = ẋ·tan δ_f/(a+b) (relaxing to them with
    ``relaxation_time_s``) and accelerates ẋ by the rear tires' force. CommonRoad's own
    ST and MB models switch to the kinematic model below |v| = 0.1 m/s (Althoff &
    Würsching, CommonRoad: Vehicle Models, 2020; commonroad-vehicle-models 3.0.2,
    vehicle_dynamics_st.py and vehicle_dynamics_mb.py).
    """

    kinematic_below_mps: float = bounded(
        doc="below this |ẋ| the body dynamics are the kinematic model's [m/s]", ge=0.0)
    dynamic_above_mps: float = bounded(
        doc="above this |ẋ| they are the four-wheel model's [m/s]", gt=0.0)
    relaxation_time_s: float = bounded(
        0.1, doc="time constant with which ẏ and ψ̇ follow the kinematic values [s]", gt=0.0)

    def __post_init__(self) -> None:
        if self.dynamic_above_mps <= self.kinematic_below_mps:
            raise ValueError("low_speed: dynamic_above_mps must exceed kinematic_below_mps")


@dataclass(frozen=True)
class VehicleParams:
    """Four-wheel vehicle (paper Sec. II, Fig. 2). SI units throughout."""

    name: str = bounded(doc="vehicle name", pattern=NAME_PATTERN)
    mass_kg: float = bounded(doc="vehicle mass m [kg]", gt=0.0)
    yaw_inertia_kgm2: float = bounded(doc="yaw moment of inertia I_z [kg·m²]", gt=0.0)
    cg_to_front_m: float = bounded(doc="CoG to front axle a [m]", gt=0.0)
    cg_to_rear_m: float = bounded(doc="CoG to rear axle b [m]", gt=0.0)
    half_track_m: float = bounded(doc="CoG to wheel centre, lateral, c [m]", gt=0.0)
    wheel_radius_m: float = bounded(doc="effective rolling radius R_w [m]", gt=0.0)
    wheel_inertia_kgm2: float = bounded(doc="wheel spin inertia I_w [kg·m²]", gt=0.0)
    length_m: float = bounded(doc="body length, for the footprint [m]", gt=0.0)
    width_m: float = bounded(doc="body width, for the footprint [m]", gt=0.0)
    tire: TireParams  # type: ignore[misc]  # required: mypy takes bounded() for a default
    resistance: Resistance = field(default_factory=Resistance)
    load_transfer: LoadTransfer = field(default_factory=LoadTransfer)
    limits: Limits = field(default_factory=Limits)
    slip_controller: SlipController = field(default_factory=SlipController)
    speed_eps_mps: float = bounded(
        0.1, doc="regularisation ε of slip definitions at low speed [m/s]", gt=0.0
    )
    slip_ratio_definition: Literal["drive", "falcone"] = "drive"
    """Meaning of the input σ_r: ``drive`` σ_r = κ = (ωR − v)/v, the tire curves' own slip;
    ``falcone`` σ_r = (ωR − v)/max(ωR, v), i.e. 1 − v/(ωR) when driving (docs/model.md)."""
    low_speed: LowSpeed | None = field(default=None, metadata={"omit_if_none": True})
    """The kinematic blend at low speed; None (the default, absent from the file): the
    four-wheel model at every speed."""
    sources: dict[str, str] = field(default_factory=dict)

    @property
    def wheelbase_m(self) -> float:
        """a + b [m]."""
        return wheelbase_m(self)

    def static_loads_N(self) -> tuple[float, float]:
        """Static normal load per front and per rear wheel [N]."""
        return static_loads_N(self)

    def with_switches(self, **switches: bool) -> VehicleParams:
        """A copy with optional effects toggled: ``resistance``, ``longitudinal``, ``lateral``."""
        res = dataclasses.replace(self.resistance, enabled=switches.get(
            "resistance", self.resistance.enabled))
        lt = dataclasses.replace(
            self.load_transfer,
            longitudinal=switches.get("longitudinal", self.load_transfer.longitudinal),
            lateral=switches.get("lateral", self.load_transfer.lateral),
        )
        return dataclasses.replace(self, resistance=res, load_transfer=lt)

    def with_tire_options(self, **options: str | float) -> VehicleParams:
        """A copy with the model options changed: ``combined_slip``, ``similarity_form``,
        ``stiffness_mu_exponent`` (of ``tire``) and ``slip_ratio_definition``.

        Raises
        ------
        ValueError
            On an unknown option name.
        """
        tire_keys = {"combined_slip", "similarity_form", "stiffness_mu_exponent"}
        unknown = set(options) - tire_keys - {"slip_ratio_definition"}
        if unknown:
            raise ValueError(f"unknown model option {sorted(unknown)[0]!r}")
        tire_options: dict[str, Any] = {k: v for k, v in options.items() if k in tire_keys}
        tire = dataclasses.replace(self.tire, **tire_options)
        top: dict[str, Any] = {k: v for k, v in options.items() if k not in tire_keys}
        return dataclasses.replace(self, tire=tire, **top)

    def flat(self) -> dict[str, float | str | bool | list[float]]:
        """Parameters as a flat dict (``tire.lateral.C`` style keys) for HDF5 attributes."""
        out: dict[str, float | str | bool | list[float]] = {}

        def walk(prefix: str, obj: object) -> None:
            for f in dataclasses.fields(obj):  # type: ignore[arg-type]
                value = getattr(obj, f.name)
                key = f"{prefix}{f.name}"
                if dataclasses.is_dataclass(value):
                    walk(key + ".", value)
                elif f.name != "sources" and not (f.metadata.get("omit_if_none")
                                                  and value is None):
                    out[key] = value

        walk("", self)
        return out


def _numeric_keys(data: object, prefix: str = "") -> list[str]:
    """Dotted keys of every number (or list of numbers) in a parsed YAML mapping."""
    keys: list[str] = []
    if isinstance(data, dict):
        for k, v in data.items():
            if k == "sources":
                continue
            key = f"{prefix}{k}"
            if isinstance(v, dict):
                keys += _numeric_keys(v, key + ".")
            elif isinstance(v, int | float | list) and not isinstance(v, bool):
                keys.append(key)
    return keys


def _is_sourced(key: str, sources: dict[str, str]) -> bool:
    parts = key.split(".")
    return any(".".join(parts[:i]) in sources for i in range(len(parts), 0, -1))


@dataclass(frozen=True)
class LoadedVehicle:
    """A validated vehicle with its resolved YAML text and hash."""

    params: VehicleParams
    path: Path
    resolved_yaml: str
    hash: str


def load_vehicle(path: str | Path) -> LoadedVehicle:
    """Load and validate a vehicle config.

    Parameters
    ----------
    path : str or Path
        A ``configs/vehicles/*.yaml`` file.

    Raises
    ------
    ConfigError
        On a missing file, malformed YAML, an unknown key, a wrong type, an out-of-range
        value (e.g. a negative mass) or a number without an entry in ``sources``.
    """
    path = Path(path)
    data, _ = read_yaml(path)
    sources = data.get("sources") if isinstance(data, dict) else None
    sources = sources if isinstance(sources, dict) else {}
    unsourced = [k for k in _numeric_keys(data) if not _is_sourced(k, sources)]
    also = [f"sources: no source given for {unsourced[0]!r} (add it to 'sources', or mark "
            "it 'estimate: <why>')"] if unsourced else []
    params = from_mapping(VehicleParams, data, f"{path}:", also=also)
    text = dump_yaml(params)
    return LoadedVehicle(params=params, path=path, resolved_yaml=text, hash=text_hash(text))


@dataclass(frozen=True)
class LoadedConfig(Generic[C]):
    """A validated config that names a vehicle (a trims or maneuvers config), with that
    vehicle, the config's resolved YAML text and its hash."""

    config: C
    vehicle: LoadedVehicle
    path: Path
    resolved_yaml: str
    hash: str


def load_with_vehicle(path: str | Path, cls: type[C],
                      prepare: Callable[[object], object] | None = None) -> LoadedConfig[C]:
    """Load a config of dataclass ``cls`` whose ``vehicle`` key names a vehicle file.

    Parameters
    ----------
    path : path
        The YAML file.
    cls : type
        The config dataclass; it has a ``vehicle: str`` field, a path relative to the file.
    prepare : callable, optional
        Applied to the parsed YAML before validation (e.g. to rename keys).

    Raises
    ------
    ConfigError
        On any invalid file, key or value, in the config or in its vehicle.
    """
    path = Path(path)
    data, _ = read_yaml(path)
    config = from_mapping(cls, data if prepare is None else prepare(data), f"{path}:")
    vehicle_path = resolve(path, config.vehicle, "vehicle")
    if not vehicle_path.is_file():
        raise ConfigError(f"{path}: vehicle: file not found: {vehicle_path}")
    vehicle = load_vehicle(vehicle_path)
    text = dump_yaml(config)
    return LoadedConfig(config, vehicle, path, text, text_hash(text))


def vehicle_from_yaml_text(text: str, where: str = "<library>") -> VehicleParams:
    """Rebuild parameters from a resolved YAML text stored in a library."""
    return from_mapping(VehicleParams, parse_yaml(text, f"{where}:"), f"{where}:")
