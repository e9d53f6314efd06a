"""Loading a scenario file: validation, resolved paths and the hashes a value function is
checked against."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mplib.config import entry_texts, from_mapping, read_yaml, text_hash, to_mapping
from mplib.errors import ConfigError, clip
from mplib.resources import resolve
from mplib.scenario.schema import Scenario
from mplib.vehicle.params import load_vehicle


@dataclass(frozen=True)
class LoadedScenario:
    """A validated scenario with its resolved YAML text, hash and resolved file paths."""

    scenario: Scenario
    path: Path
    resolved_yaml: str
    hash: str
    """sha256 of the resolved YAML."""
    planning_hash: str
    """sha256 of what the DP's value function depends on: the resolved scenario without
    ``description``, ``start``, ``sim``, ``expect`` and ``library``, with the vehicle's own
    hash in place of its path (changing the start, the MPC, the plant or the expected outcome,
    or moving a file, does not invalidate it)."""
    vehicle_path: Path
    """The vehicle YAML, absolute."""
    library_path: Path | None
    """The default library, absolute (None if the scenario names none; may not exist yet)."""


def _plant_shorthand(data: Any) -> Any:
    """``sim: {plant: ideal}`` is short for ``sim: {plant: {model: ideal}}``."""
    sim = data.get("sim") if isinstance(data, dict) else None
    if isinstance(sim, dict) and isinstance(sim.get("plant"), str):
        data = {**data, "sim": {**sim, "plant": {"model": sim["plant"]}}}
    return data


def load_scenario(path: str | Path, vehicle: Path | None = None) -> LoadedScenario:
    """Load and validate a scenario file.

    ``vehicle`` and ``library`` are paths relative to the scenario file, or the names of a
    shipped vehicle or library (:mod:`mplib.resources`); the resolved YAML
    (all defaults filled in) keeps them as written, the returned object holds them absolute.
    A ``vehicle`` argument (a vehicle file) takes the place of the file's own ``vehicle:``,
    as in a copy of the file that names it (a family built with ``scenarios_vehicle:
    family``); the planning hash is that copy's.

    Raises
    ------
    ConfigError
        On a missing or malformed file, an unknown or missing key, a wrong type or an
        out-of-range value, naming the file and the key; also if the vehicle file does not
        exist, the reference lane is not a lane of the road, or the start is off the road.
    """
    path = Path(path)
    data, _ = read_yaml(path)
    if vehicle is not None and isinstance(data, dict):
        data = {**data, "vehicle": str(Path(vehicle).resolve())}
    return scenario_from_mapping(data, path)


def scenario_from_mapping(data: Any, path: str | Path) -> LoadedScenario:
    """Validate the mapping of a scenario file as :func:`load_scenario` does; ``path`` is
    the file it came from (errors name it; ``vehicle`` and ``library`` paths are relative
    to its folder). A scenario made in memory (a CommonRoad import) gets the same hashes
    as the file that holds the same mapping.

    Raises
    ------
    ConfigError
    """
    path = Path(path)
    scenario = from_mapping(Scenario, _plant_shorthand(data), f"{path}:")
    vehicle_path = resolve(path, scenario.vehicle, "vehicle")
    try:
        found = vehicle_path.is_file()
    except OSError as exc:  # a name the file system refuses (longer than 255 bytes, say)
        raise ConfigError(f"{path}: vehicle: cannot look for the file "
                          f"{clip(str(vehicle_path), 120)}: {exc.strerror}") from None
    if not found:
        raise ConfigError(f"{path}: vehicle: file not found: {vehicle_path}")
    road = scenario.world.road
    if scenario.reference.kind == "lane_center" and scenario.reference.lane >= road.lanes:
        raise ConfigError(
            f"{path}: reference.lane: expected a lane of the road (0..{road.lanes - 1}), "
            f"found {scenario.reference.lane}"
        )
    if not road.inside(scenario.start.pose[:2]):
        raise ConfigError(f"{path}: start.pose: the start position is off the road")
    library_path = None if scenario.library is None else resolve(path, scenario.library, "library")
    mapping = to_mapping(scenario)
    entries = entry_texts(mapping)  # the obstacles' entry, the bulk of an import, once
    text = "".join(entries.values())
    planning = {k: v for k, v in mapping.items()
                if k not in ("description", "sim", "library", "start", "expect", "source")}
    planning["vehicle"] = load_vehicle(vehicle_path).hash  # the car, wherever its file is
    target = planning["target"] = dict(planning["target"])
    if scenario.target.alternatives is None:  # a target of one state hashes as before
        del target["alternatives"]
    if not scenario.target.along_paths:  # the terminal target set hashes as before
        del target["along_paths"]
    entries.update(entry_texts({"vehicle": planning["vehicle"], "target": target}))
    planning_text = "".join(entries[k] for k in planning)
    return LoadedScenario(scenario, path, text, text_hash(text), text_hash(planning_text),
                          vehicle_path, library_path)
