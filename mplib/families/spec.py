"""The build spec of ``mplib build``: the physics of a library family, nothing hand-tuned.

A spec names the vehicle, the road frictions (one library per μ), the straight speeds, the
steady turns as fractions of μ·g, the drift and the slow trim; the trims and every maneuver
duration are then chosen by the tool (:mod:`mplib.families.tasks`). See docs/build.md.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from mplib.config import (
    DUMP_STYLE,
    NAME_PATTERN,
    bounded,
    from_mapping,
    read_yaml,
    text_hash,
    to_mapping,
    yaml_text,
)
from mplib.errors import ConfigError
from mplib.library.index import spec_hash
from mplib.primitives.maneuvers import ClothoidBounds, Feedback, Objective, SolverOptions
from mplib.primitives.trims import TrimSpec
from mplib.resources import is_shipped, resolve
from mplib.vehicle.params import GRAVITY, LoadedVehicle, load_vehicle

_SIDES: tuple[tuple[Literal["left", "right"], float], ...] = (("left", 1.0), ("right", -1.0))
"""Each side of a turn and the sign of its yaw rate."""


@dataclass(frozen=True)
class Turns:
    """Steady turns, left and right, at every straight speed."""

    lateral_acceleration: list[float] = bounded(
        [0.3, 0.6], doc="lateral acceleration a_y of each turn as a fraction of μ·g [-]",
        gt=0.0, lt=1.0)


@dataclass(frozen=True)
class Drift:
    """Drift trims left and right: δ_f and σ_r fixed, the speed solved for."""

    rear_slip_ratio: float = bounded(0.1, doc="rear slip ratio σ_r of the drift [-]",
                                     gt=0.0, le=0.3)
    front_steer: float = bounded(0.0, doc="front steer δ_f of the drift [rad]", ge=-0.5,
                                 le=0.5)


@dataclass(frozen=True)
class Slow:
    """A slow straight trim (the braking recovery's target)."""

    speed: float = bounded(doc="speed ẋ of the slow straight trim [m/s]", gt=0.5, le=60.0)


@dataclass(frozen=True)
class SpeedRange:
    """``speeds: {from:, to:, step:}``: the speeds from, from + step, … up to and with to."""

    from_speed: float = bounded(doc="lowest speed [m/s]", ge=0.0, le=60.0)
    to_speed: float = bounded(doc="highest speed [m/s]", ge=0.0, le=60.0)
    step: float = bounded(doc="spacing [m/s]", ge=0.1, le=60.0)

    def __post_init__(self) -> None:
        if self.to_speed <= self.from_speed:
            raise ValueError(f"'to' ({self.to_speed:g}) must exceed 'from' "
                             f"({self.from_speed:g})")
        steps = (self.to_speed - self.from_speed) / self.step
        if abs(steps - round(steps)) > 1e-6:
            raise ValueError(f"'to' - 'from' ({self.to_speed - self.from_speed:g} "
                             f"m/s) must be a whole number of steps of {self.step:g} m/s")

    def values(self) -> list[float]:
        """The speeds of the range [m/s], rounded to 1e-9 (so 0.1 steps stay exact)."""
        n = round((self.to_speed - self.from_speed) / self.step)
        return [round(self.from_speed + i * self.step, 9) for i in range(n + 1)]


REST_SPEED_MPS = 0.5
"""Straight trims at or below this speed need a vehicle with ``low_speed``: the four-wheel
model's slip angles are singular at rest."""


@dataclass(frozen=True)
class Pair:
    """A maneuver the spec asks for by its end trims (YAML keys ``from``/``to``)."""

    from_trim: str = bounded(doc="trim the maneuver starts in", pattern=NAME_PATTERN)
    to_trim: str = bounded(doc="trim the maneuver ends in", pattern=NAME_PATTERN)


@dataclass(frozen=True)
class Search:
    """How a maneuver's duration is chosen: the shortest converging one, bracketed."""

    margin: float = bounded(
        0.95, doc="largest front-tire utilisation ‖F‖/(μ·D) along a maneuver [-] (raised "
        "to an end trim's own, if higher)", gt=0.0, le=1.5)
    min_duration: float = bounded(0.5, doc="shortest duration tried [s]", gt=0.0, le=60.0)
    max_duration: float = bounded(6.0, doc="longest duration tried [s]; a pair with no "
                                  "feasible maneuver up to it is left out", gt=0.0, le=60.0)
    resolution: float = bounded(0.25, doc="the duration is found to this step [s]", gt=0.0,
                                le=10.0)

    def __post_init__(self) -> None:
        if self.max_duration < self.min_duration:
            raise ValueError("search: max_duration must be at least min_duration")


@dataclass(frozen=True)
class BuildSpec:
    """A ``configs/families/*.yaml`` file (see docs/build.md)."""

    vehicle: str
    mu: list[float] = bounded(doc="road friction μ of each library [-]", gt=0.0, le=2.0)
    speeds: list[float] = bounded(
        doc="speeds of the straight trims [m/s] (0 is the trim at rest), or a range "
        "{from:, to:, step:}", ge=0.0, le=60.0)
    turns: Turns | None = None
    drift: Drift | None = None
    slow: Slow | None = None
    maneuvers: Literal["auto"] | list[Pair] = "auto"
    search: Search = field(default_factory=Search)
    objective: Objective = field(default_factory=Objective)
    feedback: Feedback = field(default_factory=Feedback)
    solver: SolverOptions = field(default_factory=lambda: SolverOptions(time_limit=15.0))
    clothoid: ClothoidBounds = field(default_factory=ClothoidBounds)
    scenarios: list[str] = bounded(
        [], doc="scenarios whose DP is solved on the family's members (names of shipped "
        "scenarios, or paths relative to the spec): each on the member with the highest μ "
        "not above the scenario's, its value function stored in that member")
    scenarios_vehicle: Literal["scenario", "family"] = bounded(
        "scenario", doc="the vehicle the scenarios' DP runs with: each scenario's own "
        "(which must be the spec's), or the family's in place of the scenario's `vehicle:`")

    def __post_init__(self) -> None:
        if len(set(self.scenarios)) != len(self.scenarios):
            raise ValueError("scenarios: values repeat")
        for key in ("mu", "speeds"):
            values = getattr(self, key)
            if not values:
                raise ValueError(f"{key}: expected at least one value")
            if len(set(values)) != len(values):
                raise ValueError(f"{key}: values repeat")
        if len({speed_tag(v) for v in self.speeds}) != len(self.speeds):
            raise ValueError("speeds: two speeds round to the same name (0.1 m/s apart)")
        if len({mu_tag(v) for v in self.mu}) != len(self.mu):
            raise ValueError("mu: two values round to the same library name (0.01 apart)")
        if self.turns is not None:
            fractions = self.turns.lateral_acceleration
            if len({turn_tag(c) for c in fractions}) != len(fractions):
                raise ValueError("turns: lateral_acceleration: two values give the same trim "
                                 "name (they must be at least 0.01 apart)")
        if self.maneuvers != "auto":
            names = [maneuver_name(p.from_trim, p.to_trim) for p in self.maneuvers]
            repeated = next((n for i, n in enumerate(names) if n in names[:i]), None)
            if repeated is not None:
                raise ValueError(f"maneuvers: two pairs give the maneuver {repeated!r}")


@dataclass(frozen=True)
class LoadedSpec:
    """A validated build spec with its vehicle, resolved YAML and hash."""

    spec: BuildSpec
    vehicle: LoadedVehicle
    path: Path
    resolved_yaml: str
    hash: str
    """sha256 of the resolved spec and the resolved vehicle: what the build depends on."""
    scenarios: list[Path] = field(default_factory=list)
    """The files of ``spec.scenarios``, absolute."""
    scenario_vehicle: Path | None = None
    """The vehicle file the scenarios' DP runs with in place of their own (``scenarios_vehicle:
    family``), else None."""
    library_yaml: str = ""
    """The resolved spec without ``scenarios``: what each library is made of (stored in its
    configs as ``build``)."""
    library_hash: str = ""
    """sha256 of :attr:`library_yaml` and the resolved vehicle (listing another scenario
    does not make the libraries stale)."""


def load_spec(path: str | Path) -> LoadedSpec:
    """Load a build spec and its vehicle (a path relative to the spec, or a shipped name).

    Raises
    ------
    ConfigError
    """
    path = Path(path)
    data, _ = read_yaml(path)
    if isinstance(data, dict) and isinstance(data.get("maneuvers"), list):
        data = dict(data, maneuvers=[_rename_pair(m) for m in data["maneuvers"]])
    if isinstance(data, dict) and isinstance(data.get("speeds"), dict):
        # A range is expanded before validation: its spec resolves (and hashes) as the list.
        try:
            speeds = from_mapping(SpeedRange, {f"{k}_speed" if k in ("from", "to") else k: v
                                               for k, v in data["speeds"].items()},
                                  f"{path}: speeds:")
        except ConfigError as exc:  # name the keys as the file spells them
            raise ConfigError(str(exc).replace("from_speed", "from")
                              .replace("to_speed", "to")) from None
        data = dict(data, speeds=speeds.values())
    spec = from_mapping(BuildSpec, data, f"{path}:")
    vehicle_path = resolve(path, spec.vehicle, "vehicle")
    if not vehicle_path.is_file():
        raise ConfigError(f"{path}: vehicle: file not found: {vehicle_path}")
    vehicle = load_vehicle(vehicle_path)
    slowest = min(spec.speeds)
    if slowest <= REST_SPEED_MPS and vehicle.params.low_speed is None:
        raise ConfigError(
            f"{path}: speeds: {slowest:g} m/s needs a vehicle with 'low_speed' (the kinematic "
            f"blend at low speed); {vehicle.params.name} has none, and its four-wheel model "
            f"is singular at rest")
    scenarios = []
    for i, name in enumerate(spec.scenarios):
        found = resolve(path, name, "scenario")
        if not found.is_file():
            raise ConfigError(f"{path}: scenarios[{i}]: file not found: {found}")
        scenarios.append(found)
    family_vehicle = spec.scenarios_vehicle == "family"
    if not family_vehicle:
        _check_scenario_vehicles(path, spec, vehicle, scenarios)
    mapping = to_mapping(spec)
    if not family_vehicle:  # the default resolves as before the key existed
        del mapping["scenarios_vehicle"]
    text = _dump(mapping)
    library_text = _dump({k: v for k, v in mapping.items()
                          if k not in ("scenarios", "scenarios_vehicle")})
    if not spec.scenarios:
        text = library_text
    return LoadedSpec(spec, vehicle, path, text, spec_hash(text, vehicle.resolved_yaml),
                      scenarios, vehicle.path if family_vehicle else None, library_text,
                      text_hash(library_text + vehicle.resolved_yaml))


def _dump(mapping: dict) -> str:
    return yaml_text(mapping, **DUMP_STYLE)


def _check_scenario_vehicles(path: Path, spec: BuildSpec, vehicle: LoadedVehicle,
                             scenarios: list[Path]) -> None:
    """Refuse, in one line, a spec whose scenarios are of another vehicle (a copied spec with
    a changed ``vehicle:``): known now, not after the members are built. A scenario that does
    not load is left to the build, which reports it as a failed DP task."""
    from mplib.scenario.load import load_scenario

    others: dict[str, list[str]] = {}
    for found in scenarios:
        try:
            scenario_vehicle = load_vehicle(load_scenario(found).vehicle_path)
        except ConfigError:
            continue
        if scenario_vehicle.hash != vehicle.hash:
            name = scenario_vehicle.params.name
            if name == vehicle.params.name:
                name = f"{name} of {scenario_vehicle.path}"
            others.setdefault(name, []).append(found.stem)
    if others:
        named = spec.vehicle if is_shipped(vehicle.path) else vehicle.path
        (name, stems), *rest = others.items()
        more = f" (and {sum(len(s) for _, s in rest)} of other vehicles)" if rest else ""
        raise ConfigError(
            f"{path}: scenarios: {', '.join(stems)} are for vehicle {name!r}{more}, not the "
            f"spec's {vehicle.params.name!r}: set `scenarios_vehicle: family` to solve them "
            f"with {vehicle.params.name!r}, or `vehicle: {named}` in copies of them, or "
            "remove them from `scenarios:`")


def _rename_pair(m: object) -> object:
    if not isinstance(m, dict):
        return m
    return {f"{k}_trim" if k in ("from", "to") else k: v for k, v in m.items()}


def speed_tag(speed: float) -> str:
    """``8`` -> ``8ms``, ``8.5`` -> ``8p5ms``: a speed in a trim name (0.1 m/s steps)."""
    text = f"{round(speed, 1):g}".replace(".", "p")
    return f"{text}ms"


def mu_tag(mu: float) -> str:
    """``0.55`` -> ``mu055``: μ in a library file name (as the shipped libraries)."""
    return f"mu{round(mu * 100):03d}"


def turn_tag(fraction: float) -> str:
    """``0.3`` -> ``a30``: a turn's lateral acceleration (fraction of μ·g) in a trim name."""
    return f"a{round(fraction * 100):02d}"


def trim_specs(spec: BuildSpec, mu: float) -> list[TrimSpec]:
    """The trims a spec asks for at road friction ``mu``, in library order.

    Straight at each speed; for each speed and turn fraction c a left and a right turn with
    ψ̇ = ±c·μ·g/ẋ at ẋ (δ_f, σ_r and ẏ solved for); drifts left and right with the drift's
    δ_f and σ_r (ẋ, ẏ, ψ̇ solved for); the slow straight trim.
    """
    out = []
    for v in spec.speeds:
        tag = speed_tag(v)
        out.append(TrimSpec(name=f"straight_{tag}", fix={"vx": v, "front_steer": 0.0},
                            branch="normal", turn="straight"))
        for c in (spec.turns.lateral_acceleration if spec.turns and v > 0 else []):
            yaw_rate = c * mu * GRAVITY / v
            pct = turn_tag(c)
            for side, sign in _SIDES:
                out.append(TrimSpec(name=f"{side}_turn_{tag}_{pct}",
                                    fix={"vx": v, "yaw_rate": sign * yaw_rate},
                                    branch="normal", turn=side))
    if spec.drift is not None:
        for side, _ in _SIDES:
            out.append(TrimSpec(name=f"drift_{side}",
                                fix={"front_steer": spec.drift.front_steer,
                                     "rear_slip_ratio": spec.drift.rear_slip_ratio},
                                branch="drift", turn=side))
    if spec.slow is not None:
        out.append(TrimSpec(name="straight_slow", fix={"vx": spec.slow.speed,
                                                       "front_steer": 0.0},
                            branch="normal", turn="straight"))
    return out


def auto_pairs(spec: BuildSpec, speeds_of: dict[str, float]) -> list[tuple[str, str]]:
    """The maneuvers ``maneuvers: auto`` asks for, among the trims that exist.

    ``speeds_of`` maps each solved trim to its ẋ [m/s]. At each speed: straight ↔ every
    turn. Straight at the speed nearest each drift's ↔ that drift. Straight ↔ straight at
    the neighbouring speeds (accelerate, brake). Straight at the lowest speed ↔ slow.
    """
    pairs: list[tuple[str, str]] = []

    def both(a: str, b: str) -> None:
        if a in speeds_of and b in speeds_of:
            pairs.extend([(a, b), (b, a)])

    straights = [f"straight_{speed_tag(v)}" for v in sorted(spec.speeds)]
    for v in spec.speeds:
        tag = speed_tag(v)
        for name in speeds_of:
            if name.startswith(("left_turn_", "right_turn_")) and f"_{tag}_" in name:
                both(f"straight_{tag}", name)
    present = [s for s in straights if s in speeds_of]
    for side in ("left", "right"):
        drift = f"drift_{side}"
        if drift in speeds_of and present:
            nearest = min(present, key=lambda s: abs(speeds_of[s] - speeds_of[drift]))
            both(nearest, drift)
    for a, b in itertools.pairwise(present):
        both(a, b)
    if present:
        both(present[0], "straight_slow")
    return pairs


def maneuver_name(a: str, b: str) -> str:
    """The name of the maneuver from trim ``a`` to trim ``b``."""
    return f"{a}_to_{b}"

