"""The config file kinds and their JSON Schemas (``mplib schema KIND``, for editors).

The registry lives here, in the top layer of configs: a build spec names a vehicle, trims
and maneuvers and checks scenarios, so this is the one package that sees every kind; each
kind's class stays with its owner.
"""

from __future__ import annotations

from typing import Any

from mplib.config import json_schema
from mplib.errors import ConfigError
from mplib.families.spec import BuildSpec
from mplib.primitives.maneuvers import ManeuversConfig
from mplib.primitives.trims import TrimsConfig
from mplib.scenario.schema import Scenario
from mplib.vehicle.params import VehicleParams

CONFIG_CLASSES: dict[str, type] = {
    "vehicle": VehicleParams, "trims": TrimsConfig, "maneuvers": ManeuversConfig,
    "scenario": Scenario, "build": BuildSpec,
}
"""Config file kind -> the dataclass its loader validates it into."""

CONFIG_KINDS = tuple(CONFIG_CLASSES)
"""The config files whose JSON Schema :func:`config_schema` gives."""


def config_schema(kind: str) -> dict[str, Any]:
    """The JSON Schema of a config file kind (one of :data:`CONFIG_KINDS`), for editors.

    The maneuvers schema names the YAML keys ``from``/``to`` that the loader renames.

    Raises
    ------
    ConfigError
        ``kind`` is not one of :data:`CONFIG_KINDS`.
    """
    if kind not in CONFIG_CLASSES:
        raise ConfigError(f"schema: expected one of {', '.join(CONFIG_KINDS)}, found {kind!r}")
    schema = json_schema(CONFIG_CLASSES[kind])
    for name in ("ManeuverSpec", "Pair"):
        spec = schema.get("$defs", {}).get(name)
        if spec is not None:
            spec["properties"] = {_yaml_key(k): v for k, v in spec["properties"].items()}
            spec["required"] = [_yaml_key(k) for k in spec.get("required", [])]
    schema["title"] = f"mplib {kind} config"
    return schema


def _yaml_key(key: str) -> str:
    return key.removesuffix("_trim") if key in ("from_trim", "to_trim") else key
