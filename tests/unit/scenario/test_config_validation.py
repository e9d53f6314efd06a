"""Config validation (issue 9, section 3): every bad input is refused in one line naming the
file and each key, all errors of a file together; YAML beyond its limits is refused fast."""

import copy
import json
import math
import re
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mplib import config
from mplib.config import MAX_BYTES, MAX_DEPTH, MAX_NODES, from_mapping, json_schema
from mplib.errors import ConfigError
from mplib.primitives.maneuvers import ManeuversConfig, load_maneuvers_config
from mplib.primitives.trims import TrimsConfig, load_trims_config
from mplib.scenario.load import load_scenario
from mplib.scenario.schema import Scenario
from mplib.vehicle.params import VehicleParams, load_vehicle
from tests.conftest import CONFIGS
from tests.paths import ROOT

VEHICLE = CONFIGS / "vehicles" / "paper_car.yaml"
LIBRARY = ROOT / "libraries" / "paper_car_mu055.h5"
KINDS = {"vehicles": load_vehicle, "trims": load_trims_config,
         "maneuvers": load_maneuvers_config, "scenarios": load_scenario}


DEFAULT_NAMES = {"vehicles": "paper_car", "scenarios": "corner_drift"}


def shipped(kind: str, name: str = "") -> dict:
    """A shipped config as data, its vehicle (if any) named by absolute path."""
    path = CONFIGS / kind / f"{name or DEFAULT_NAMES.get(kind, 'default')}.yaml"
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    if "vehicle" in data:
        data["vehicle"] = str(VEHICLE)
    return data


def write(folder: Path, data: object, name: str = "config.yaml") -> Path:
    path = folder / name
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False),
                        encoding="utf-8")
    return path


def refusal(load, path: Path) -> str:
    """The one-line message of the ConfigError that ``load(path)`` raises."""
    with pytest.raises(ConfigError) as info:
        load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    assert "\n" not in message and "Traceback" not in message, message
    return message


def put(data: dict, dotted: str, value: object) -> dict:
    """``data`` with the value at ``dotted`` (``obstacles.0.vertices.1``) set (missing
    mappings on the way are added)."""
    data = copy.deepcopy(data)
    *parents, last = dotted.split(".")
    node = data
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node.setdefault(key, {})
    node[int(last) if isinstance(node, list) else last] = value
    return data


# --- every float finite -------------------------------------------------------------------------

NON_FINITE = [
    # (config kind, dotted key, value, text the message must contain)
    ("vehicles", "mass_kg", math.inf, "mass_kg: expected a finite number (vehicle mass m [kg]), "
     "found inf"),
    ("vehicles", "yaw_inertia_kgm2", math.inf, "yaw_inertia_kgm2: expected a finite number"),
    ("vehicles", "tire.lateral.C", math.nan, "tire.lateral.C: expected a finite number"),
    ("vehicles", "tire.lateral.a.2", math.nan, "tire.lateral.a[2]: expected a finite number, "
     "found nan"),
    ("trims", "trims.0.fix.vx", math.nan, "trims[0].fix.vx: expected a finite number"),
    ("maneuvers", "maneuvers.0.duration", math.inf, "maneuvers[0].duration: expected a finite"),
    ("scenarios", "costs.tracking_weights", [1.0, math.nan, 1.0, 1.0],
     "costs.tracking_weights[1]: expected a finite number"),
    ("scenarios", "sim.mpc.Q", [1.0, 5.0, math.nan, 4.0, 20.0],
     "sim.mpc.Q[2]: expected a finite number"),
    ("scenarios", "grid.coast_times", [math.inf], "grid.coast_times[0]: expected a finite number"),
    ("scenarios", "road.left.1", [math.nan, 6.0], "road.left[1][0]: expected a finite number"),
]


@pytest.mark.parametrize(("kind", "key", "value", "message"), NON_FINITE,
                         ids=[f"{k}-{key}" for k, key, _, _ in NON_FINITE])
def test_non_finite_number_refused(tmp_path, kind, key, value, message):
    path = write(tmp_path, put(shipped(kind), key, value))
    assert message in refusal(KINDS[kind], path)


def test_nan_obstacle_vertex_refused(tmp_path):
    data = shipped("scenarios", "ice_mismatch_braking")
    data["obstacles"] = [{"kind": "polygon", "vertices": [[80, -1], [82, -1], [81, float("nan")]]}]
    message = refusal(load_scenario, write(tmp_path, data))
    assert "obstacles[0].vertices[2][1]: expected a finite number, found nan" in message


# --- names --------------------------------------------------------------------------------------

NAMES = [("vehicles", "name"), ("trims", "trims.0.name"), ("maneuvers", "maneuvers.0.name"),
         ("maneuvers", "maneuvers.0.from"), ("scenarios", "name"), ("scenarios", "start.trim"),
         ("scenarios", "sim.brake_to_trim")]


@pytest.mark.parametrize("bad", [".", "a/b", "", "two words", "é"])
@pytest.mark.parametrize(("kind", "key"), NAMES, ids=[f"{k}-{key}" for k, key in NAMES])
def test_names_are_letters_digits_underscore_dash(tmp_path, kind, key, bad):
    """A name becomes an HDF5 group (a/b nests one) or a file name."""
    message = refusal(KINDS[kind], write(tmp_path, put(shipped(kind), key, bad)))
    shown = key.replace(".0.", "[0].").replace("from", "from_trim")
    assert f"{shown}: expected a name of letters, digits, '_' and '-'" in message, message


def test_every_shipped_name_is_valid():
    for kind, load in KINDS.items():
        for path in sorted((CONFIGS / kind).glob("*.yaml")):
            load(path)


# --- all errors at once, with their paths -------------------------------------------------------

def test_all_errors_of_a_file_in_one_line(tmp_path):
    data = shipped("vehicles")
    data["mass_kg"] = math.inf
    data["tire"]["lateral"]["C"] = math.nan
    data["limits"]["max_steer_rad"] = "wide"
    data["colour"] = "red"
    data["load_transfer"]["roll_stiffness_front"] = 1.5
    del data["width_m"]
    path = write(tmp_path, data)
    message = refusal(load_vehicle, path)
    assert message.startswith(f"{path}: 6 errors: "), message
    for part in ("mass_kg: expected a finite number", "tire.lateral.C: expected a finite number",
                 "limits.max_steer_rad: expected a number, found 'wide'",
                 "unknown key 'colour' (expected one of: name, mass_kg,",
                 "load_transfer.roll_stiffness_front: expected a value <= 1.0",
                 "width_m: missing required key"):
        assert part in message, part


def test_post_init_errors_reported_with_their_path_and_the_others(tmp_path):
    """A cross-field check (__post_init__) of one section and field errors elsewhere come
    together; each names its section."""
    data = shipped("scenarios")
    data["road"]["width"] = 8.0  # and left, right: two road forms
    data["grid"]["x"] = [-5.0, 45.0, 80.0]  # a step beyond the range
    data["mu"] = "icy"
    message = refusal(load_scenario, write(tmp_path, data))
    assert ": 3 errors: " in message
    assert "road: expected exactly one road form" in message
    assert "grid: x: expected a step of at most the range hi - lo = 50.0 m, found 80.0" in message
    assert "mu: expected a number, found 'icy'" in message


def test_many_errors_are_counted_and_the_message_stays_short(tmp_path):
    data = shipped("scenarios")
    data["costs"]["tracking_weights"] = ["x" * 500] * 40
    message = refusal(load_scenario, write(tmp_path, data))
    assert ": 40 errors: " in message and message.endswith("; and 30 more")
    assert len(message) < 1600 + len(str(tmp_path))


@pytest.mark.parametrize(("key", "value", "message"), [
    ("mass_kg", "1500", "mass_kg: expected a number, found '1500'"),
    ("mass_kg", True, "mass_kg: expected a number, found True"),
    ("resistance.enabled", "yes", "resistance.enabled: expected true or false, found 'yes'"),
    ("resistance.enabled", 1, "resistance.enabled: expected true or false, found 1"),
    ("name", 7, "name: expected a string, found 7"),
    ("tire.lateral.a", {"a1": 1}, "tire.lateral.a: expected a list of numbers"),
    ("tire", [1, 2], "tire: expected a mapping, found [1, 2]"),
    ("tire.mu_scaling", "linear", "tire.mu_scaling: expected 'similarity' or 'vertical'"),
])
def test_no_coercion(tmp_path, key, value, message):
    """Strict types: no "1" -> 1, no bool as a number, no number as a bool."""
    assert message in refusal(load_vehicle, write(tmp_path, put(shipped("vehicles"), key, value)))


def test_integer_field_refuses_a_fraction(tmp_path):
    path = write(tmp_path, put(shipped("scenarios"), "sim.mpc.horizon", 2.5))
    assert "sim.mpc.horizon: expected an integer, found 2.5" in refusal(load_scenario, path)


def test_echoed_values_are_truncated(tmp_path):
    path = write(tmp_path, put(shipped("vehicles"), "mass_kg", "heavy " * 1000))
    message = refusal(load_vehicle, path)
    found = message.split("found ", 1)[1]
    assert len(found) <= 80 and found.endswith("...")


def test_not_a_mapping(tmp_path):
    message = refusal(load_vehicle, write(tmp_path, "- 1\n- 2\n"))
    assert message.endswith(": expected a mapping, found [1, 2]")


def test_direct_construction_still_works():
    """Config classes stay plain dataclasses (code builds them without pydantic)."""
    with pytest.raises(ValueError, match="trims: expected at least one trim"):
        TrimsConfig(vehicle="v.yaml", mu=0.5, trims=[])
    data = shipped("vehicles")
    params = from_mapping(VehicleParams, data, "x:")
    assert type(params) is VehicleParams and params.mass_kg == float(data["mass_kg"])
    assert isinstance(params.mass_kg, float)


# --- YAML hardening -----------------------------------------------------------------------------

def test_non_utf8_file_refused(tmp_path):
    path = write(tmp_path, "name: caf\xe9\n".encode("latin-1"))
    assert refusal(load_vehicle, path) == f"{path}: not UTF-8 text: byte 0xe9 at offset 9"


def test_library_passed_as_a_scenario_refused(tmp_path):
    path = write(tmp_path, LIBRARY.read_bytes(), "lib.h5")
    assert refusal(load_scenario, path) == (
        f"{path}: not a YAML text file: binary content (an HDF5 file: a library?)")


def test_oversized_file_refused_without_reading_it_all(tmp_path):
    path = write(tmp_path, "# padding\n" * (MAX_BYTES // 10 + 1))
    assert refusal(load_scenario, path) == (
        f"{path}: larger than {MAX_BYTES / 2**20:g} MiB, the limit of a config file")


def test_folder_refused(tmp_path):
    assert refusal(load_scenario, tmp_path) == f"{tmp_path}: expected a YAML file, found a folder"


def test_duplicate_key_refused(tmp_path):
    text = (CONFIGS / "vehicles" / "paper_car.yaml").read_text(encoding="utf-8")
    path = write(tmp_path, text + "mass_kg: 1.0\n")
    message = refusal(load_vehicle, path)
    assert re.search(r"refused YAML: duplicate key 'mass_kg' at line \d+$", message), message


def test_merge_keys_may_override(tmp_path):
    """``<<: *anchor`` then a key of the anchor is an override, not a duplicate."""
    path = write(tmp_path, "base: &b {x: 1, y: 2}\nother:\n  <<: *b\n  x: 3\n")
    from mplib.config import read_yaml

    assert read_yaml(path)[0]["other"] == {"x": 3, "y": 2}


def test_alias_bomb_refused_without_expanding_it(tmp_path, monkeypatch):
    """A 1.2 KB billion-laughs file ran 78 s and reached 3.2 GB before the limit."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    path = write(tmp_path, "\n".join(lines) + "\n")
    assert path.stat().st_size < 1300
    calls = []
    measure = config._expanded_size

    def counted(node, memo, open_):
        calls.append(node)
        return measure(node, memo, open_)

    monkeypatch.setattr(config, "_expanded_size", counted)
    message = refusal(load_scenario, path)
    # measured without expanding: one visit per node and alias of the file (about 120), not
    # one per expanded node (the limit is reached after MAX_NODES of those)
    assert len(calls) < 1000
    assert message == (f"{path}: refused YAML: expands to more than {MAX_NODES} nodes "
                       "(through aliases)")


def test_deep_nesting_refused(tmp_path):
    path = write(tmp_path, "[" * 20_000)
    assert refusal(load_scenario, path) == (
        f"{path}: refused YAML: nested deeper than {MAX_DEPTH} levels at line 1")


def test_deep_nesting_through_aliases_refused(tmp_path):
    lines = ["a0: &a0 [1]"] + [f"a{i}: &a{i} [[[[*a{i - 1}]]]]" for i in range(1, 20)]
    path = write(tmp_path, "\n".join(lines) + "\n")
    assert refusal(load_scenario, path) == (
        f"{path}: refused YAML: nested deeper than {MAX_DEPTH} levels (through aliases)")


def test_recursive_alias_refused(tmp_path):
    path = write(tmp_path, "a: &a [1, *a]\n")
    assert "refused YAML: an alias refers to a node that contains it" in refusal(
        load_scenario, path)


@pytest.mark.parametrize("text", ["a: 2001-13-45\n", "a: !!float x\n", "a: !!int 0x\n",
                                  f"a: {'9' * 5000}\n"])
def test_unbuildable_scalar_refused(tmp_path, text):
    assert "malformed YAML: a value cannot be read" in refusal(load_scenario, write(tmp_path, text))


def test_shipped_configs_within_the_limits():
    """The limits leave room: the largest shipped config is far below each."""
    from mplib.config import _expanded_size, _Loader

    for path in sorted(CONFIGS.glob("*/*.yaml")):
        assert path.stat().st_size < MAX_BYTES / 50
        loader = _Loader(path.read_text(encoding="utf-8"))
        try:
            nodes, depth = _expanded_size(loader.get_single_node(), {}, set())
        finally:
            loader.dispose()
        assert nodes < MAX_NODES / 50 and depth < MAX_DEPTH / 4


# --- scenario cross-field sanity ----------------------------------------------------------------

SCENARIO_NONSENSE = [
    ("grid.y", [-6.0, 50.0, 60.0], "grid: y: expected a step of at most the range hi - lo = "
     "56.0 m, found 60.0"),
    ("start.pose", [-20.0, 0.0, 0.0], "start.pose: expected a start on the DP grid (x [-5.0, "
     "45.0], y [-6.0, 50.0]), found X = -20.0, Y = 0.0"),
    ("target", {"x": [60.0, 70.0], "y": [0.0, 1.0]}, "target: expected a box overlapping the "
     "DP grid"),
    ("obstacles", [{"kind": "circle", "center": [10.0, 0.0], "radius": 2.0}],
     "obstacles[0]: the start position lies inside this obstacle"),
    ("clothoid", {"offsets": [3.5, 0.0]}, "clothoid: offsets: expected non-zero lateral offsets"),
]


@pytest.mark.parametrize(("key", "value", "message"), SCENARIO_NONSENSE,
                         ids=[k for k, _, _ in SCENARIO_NONSENSE])
def test_scenario_nonsense_refused(tmp_path, key, value, message):
    assert message in refusal(load_scenario, write(tmp_path, put(shipped("scenarios"), key, value)))


def test_popup_obstacle_may_cover_the_start(tmp_path):
    """An obstacle that appears later does not block the start."""
    data = put(shipped("scenarios"), "obstacles",
               [{"kind": "circle", "center": [10.0, 0.0], "radius": 2.0, "appear_time": 3.0}])
    assert load_scenario(write(tmp_path, data)).scenario.obstacles[0].appear_time == 3.0


# --- JSON Schema --------------------------------------------------------------------------------

def _schema_properties(schema: dict, node: dict) -> dict:
    if "$ref" in node:
        node = schema["$defs"][node["$ref"].rsplit("/", 1)[1]]
    return node


def _check_schema_covers(schema: dict, node: dict, data: object, where: str) -> None:
    """Every key of ``data`` is a property of the schema ``node`` (recursively)."""
    node = _schema_properties(schema, node)
    for option in node.get("anyOf", []):
        if option.get("type") != "null" and data is not None:
            node = _schema_properties(schema, option)
    if isinstance(data, dict) and "properties" in node:
        assert node["additionalProperties"] is False, where
        for key, value in data.items():
            assert key in node["properties"], f"{where}.{key}"
            _check_schema_covers(schema, node["properties"][key], value, f"{where}.{key}")
    elif isinstance(data, list) and "items" in node:
        for i, item in enumerate(data):
            _check_schema_covers(schema, node["items"], item, f"{where}[{i}]")


@pytest.mark.parametrize("cls", [Scenario, VehicleParams, TrimsConfig, ManeuversConfig])
def test_json_schema_names_every_field(cls):
    import dataclasses

    schema = json.loads(json.dumps(json_schema(cls)))  # JSON all the way down
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert schema["type"] == "object" and schema["additionalProperties"] is False
    defs = schema.get("$defs", {})

    def walk(tp: type, node: dict) -> None:
        node = _schema_properties(schema, node)
        names = [f.name for f in dataclasses.fields(tp)]
        assert list(node["properties"]) == names, tp
        required = [f.name for f in dataclasses.fields(tp)
                    if f.default is dataclasses.MISSING
                    and f.default_factory is dataclasses.MISSING]
        assert sorted(node.get("required", [])) == sorted(required), tp
        for f in dataclasses.fields(tp):
            sub = getattr(f.type, "__name__", str(f.type))
            for name in defs:
                if re.search(rf"\b{name}\b", sub) and name != tp.__name__:
                    walk(sys.modules[tp.__module__].__dict__[name], {"$ref": f"#/$defs/{name}"})

    walk(cls, schema)


def test_json_schema_carries_bounds_docs_and_defaults():
    schema = json_schema(VehicleParams)
    mass = schema["properties"]["mass_kg"]
    assert mass["exclusiveMinimum"] == 0.0 and mass["description"] == "vehicle mass m [kg]"
    assert schema["properties"]["name"]["pattern"] == "^[A-Za-z0-9_-]+$"
    limits = schema["$defs"]["Limits"]["properties"]
    assert limits["max_steer_rad"]["default"] == 0.5
    assert schema["properties"]["limits"]["default"]["max_steer_rad"] == 0.5


@pytest.mark.parametrize("kind", list(KINDS))
def test_json_schema_covers_the_shipped_configs(kind):
    cls = {"vehicles": VehicleParams, "trims": TrimsConfig, "maneuvers": ManeuversConfig,
           "scenarios": Scenario}[kind]
    schema = json_schema(cls)
    for path in sorted((CONFIGS / kind).glob("*.yaml")):
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if kind == "maneuvers":
            for m in data["maneuvers"]:
                m["from_trim"], m["to_trim"] = m.pop("from"), m.pop("to")
        _check_schema_covers(schema, schema, data, path.name)


# --- fuzz: mutated shipped configs load or give a ConfigError -----------------------------------

def _paths(node: object, prefix: tuple = ()) -> list[tuple]:
    """Every path into a parsed YAML tree (dict keys and list indices)."""
    out = [prefix]
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _paths(value, (*prefix, i))
    return out


VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([".", "a/b", "", "x" * 300]),
    st.text(max_size=20), st.lists(st.floats(-1e3, 1e3), max_size=8),
    st.lists(st.lists(st.floats(-100, 100), min_size=2, max_size=3), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=3),
)

CONFIG_FILES = [(kind, p.stem) for kind in KINDS for p in sorted((CONFIGS / kind).glob("*.yaml"))]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(config=st.sampled_from(CONFIG_FILES), data=st.data())
def test_mutated_shipped_configs_load_or_raise_config_error(config, data):
    kind, name = config
    tree = shipped(kind, name)
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        path = data.draw(st.sampled_from(_paths(tree)), label="path")
        action = data.draw(st.sampled_from(["set", "delete", "add"]), label="action")
        if not path:
            tree = data.draw(VALUES, label="root") if action == "set" else tree
            continue
        *parents, last = path
        node = tree
        for key in parents:
            node = node[key]
        if action == "set":
            node[last] = data.draw(VALUES, label="value")
        elif action == "delete":
            del node[last]
        elif isinstance(node, dict):
            node[data.draw(st.text(min_size=1, max_size=8), label="key")] = 1
    with tempfile.TemporaryDirectory() as folder:
        file = write(Path(folder), yaml.safe_dump(tree, sort_keys=False))
        try:
            KINDS[kind](file)
        except ConfigError as exc:
            assert "\n" not in str(exc) and str(exc).startswith(f"{file}: ")


@settings(max_examples=100, deadline=None)
@given(config=st.sampled_from(CONFIG_FILES), data=st.data())
def test_corrupted_yaml_text_loads_or_raises_config_error(config, data):
    """Byte-level damage: the YAML reader itself never lets another exception through."""
    kind, name = config
    text = yaml.safe_dump(shipped(kind, name), sort_keys=False).encode()
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        i = data.draw(st.integers(0, len(text) - 1), label="at")
        text = text[:i] + data.draw(st.binary(min_size=0, max_size=3), label="bytes") + text[i + 1:]
    with tempfile.TemporaryDirectory() as folder:
        file = write(Path(folder), text)
        try:
            KINDS[kind](file)
        except ConfigError as exc:
            assert "\n" not in str(exc) and str(exc).startswith(f"{file}: ")


def test_a_vehicle_name_too_long_for_the_file_system_is_one_line(tmp_path):
    """Found by the fuzz above: a 300-character vehicle name made ``is_file`` raise
    ENAMETOOLONG, a traceback."""
    path = write(tmp_path, put(shipped("scenarios"), "vehicle", "x" * 300))
    assert refusal(load_scenario, path).startswith(
        f"{path}: vehicle: cannot look for the file ")


def test_pydantic_stays_off_the_import_and_runtime_paths():
    """Importing the config modules is cheap (pydantic loads at the first validation), and the
    runtime planner needs numpy and h5py only."""
    import os
    import subprocess

    code = (
        "import sys, mplib.config, mplib.scenario.load; "
        "assert 'pydantic' not in sys.modules; "
        "import mplib.planning.planner, mplib.library; "
        "bad = [m for m in ('pydantic', 'casadi') if m in sys.modules]; sys.exit(bool(bad))"
    )
    planner = (
        "import sys, mplib.planning.planner, mplib.library; "
        "bad = [m for m in ('yaml', 'pydantic', 'casadi', 'mplib.config') if m in sys.modules]; "
        "sys.exit(bool(bad))"
    )
    root = str(ROOT)
    env = {**os.environ, "PYTHONPATH": root}
    for source in (code, planner):
        assert subprocess.run([sys.executable, "-c", source], env=env, check=False).returncode == 0


def test_unsourced_number_reported_with_the_other_errors(tmp_path):
    data = shipped("vehicles")
    data["mass_kg"] = math.inf
    del data["sources"]["width_m"]
    message = refusal(load_vehicle, write(tmp_path, data))
    assert ": 2 errors: mass_kg: expected a finite number" in message
    assert "sources: no source given for 'width_m'" in message


def test_a_new_config_class_in_the_plain_dataclass_style():
    """What other modules write: frozen dataclasses, bounded() fields, __post_init__ checks."""
    from dataclasses import dataclass, field
    from typing import Literal

    from mplib.config import NAME_PATTERN, bounded

    @dataclass(frozen=True)
    class Part:
        name: str = bounded(doc="part name", pattern=NAME_PATTERN)
        size_m: float | None = bounded(None, doc="size [m]", gt=0.0)
        horizon_s: float = bounded(1.0, doc="look-ahead, .inf: unlimited [s]", gt=0.0,
                                   allow_inf_nan=True)
        gains: list[float] = bounded([1.0], doc="gains [-]", ge=0.0)

    @dataclass(frozen=True)
    class Assembly:
        mode: Literal["fast", "slow"] = "fast"
        parts: list[Part] = field(default_factory=list)
        spare: Part | None = None

        def __post_init__(self) -> None:
            if self.mode == "slow" and not self.parts:
                raise ValueError("parts: a slow assembly needs parts")

    ok = from_mapping(Assembly, {"parts": [{"name": "a", "horizon_s": math.inf}],
                                 "spare": {"name": "b", "size_m": 2}}, "f.yaml:")
    assert ok.parts[0] == Part(name="a", horizon_s=math.inf) and ok.spare.size_m == 2.0
    assert Assembly() == from_mapping(Assembly, None, "f.yaml:")  # defaults as the dataclass's
    with pytest.raises(ConfigError) as info:
        from_mapping(Assembly, {"mode": "slow", "spare": {"name": "b/c", "gains": [-1.0]}},
                     "f.yaml:")
    assert str(info.value) == (
        "f.yaml: 2 errors: spare.name: expected a name of letters, digits, '_' and '-' (part "
        "name), found 'b/c'; spare.gains[0]: expected a value >= 0.0 (gains [-]), found -1.0")
    with pytest.raises(ConfigError) as info:
        from_mapping(Assembly, {"mode": "slow", "parts": [], "spare": {"name": "b"}}, "f.yaml:")
    assert str(info.value) == "f.yaml: parts: a slow assembly needs parts"
    with pytest.raises(ConfigError) as info:
        from_mapping(Assembly, {"parts": [{"name": "p", "size_m": math.nan, "wheels": 3}]}, "f:")
    assert str(info.value) == (
        "f: 2 errors: parts[0].size_m: expected a finite number (size [m]), found nan; "
        "parts[0]: unknown key 'wheels' (expected one of: name, size_m, horizon_s, gains)")


def test_a_start_declares_its_yaw_rate_and_sideslip(tmp_path):
    """``start.yaw_rate`` [rad/s] and ``start.sideslip`` [rad] replace the trim's (with a
    declared ``speed``, a start between trims, they default to 0: straight ahead); a sideslip
    beyond ±π/2 (rolling backwards) is refused in one line naming the key."""
    from mplib.scenario.schema import StartConfig

    trim = np.array([10.0, -0.5, 0.2])  # a turning trim: ẋ, ẏ [m/s], ψ̇ [rad/s]
    np.testing.assert_array_equal(StartConfig([0, 0, 0], "t").body_state(trim), trim)
    np.testing.assert_array_equal(StartConfig([0, 0, 0], "t", speed=9.65).body_state(trim),
                                  [9.65, 0.0, 0.0])
    v, beta, r = 9.65, 0.03, -0.12
    got = StartConfig([0, 0, 0], "t", speed=v, yaw_rate=r, sideslip=beta).body_state(trim)
    assert math.hypot(got[0], got[1]) == pytest.approx(v, abs=1e-12)
    assert math.atan2(got[1], got[0]) == pytest.approx(beta, abs=1e-12) and got[2] == r
    got = StartConfig([0, 0, 0], "t", sideslip=0.1).body_state(trim)  # the trim's speed
    assert math.hypot(*got[:2]) == pytest.approx(math.hypot(*trim[:2]), abs=1e-12)
    assert math.atan2(got[1], got[0]) == pytest.approx(0.1) and got[2] == trim[2]
    data = shipped("scenarios")
    data["start"]["sideslip"] = 2.0
    message = refusal(load_scenario, write(tmp_path, data))
    assert "start.sideslip" in message and "\n" not in message
