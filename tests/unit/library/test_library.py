"""Tests of the HDF5 library file: round trip, atomicity, and refusals."""

import json
import os
import subprocess
import sys
from datetime import datetime
from functools import partial
from pathlib import Path

import h5py
import numpy as np
import pytest
from filelock import FileLock, Timeout

from mplib import __version__
from mplib.errors import LibraryError
from mplib.library import (
    SCHEMA_VERSION,
    ManeuverRecord,
    TrimRecord,
    atomic_update,
    atomic_write,
    config_hash,
    read_library,
    write_group_dict,
    write_maneuver,
    write_root,
    write_trim,
)
from tests.helpers import left_in
from tests.paths import ROOT

VEHICLE = {"mass_kg": 2.5, "n_wheels": 4, "name": "rc-car", "rwd": True, "tyre_B": [7.0, 7.5]}
CONFIGS = {"vehicle": "mass_kg: 2.5\n", "trims": "speeds: [1.0, 2.0]\n"}


def make_trim(name: str, stable: bool) -> TrimRecord:
    return TrimRecord(
        name=name,
        body_state=np.array([2.0, -0.3, 1.1]),
        input=np.array([0.2, 0.05]),
        eigenvalues=np.array([-1.0 + 2.0j, -1.0 - 2.0j, 0.5 if not stable else -3.0]),
        stable=stable,
        residual=1e-10,
        paper_id="q4" if stable else "",
        extra={"sideslip_rad": -0.15, "rear_slip_angle_rad": 0.3},
    )


def make_maneuver(name: str = "q1_to_q2", n: int = 11) -> ManeuverRecord:
    rng = np.random.default_rng(0)
    return ManeuverRecord(
        name=name,
        t=np.linspace(0.0, 1.0, n),
        state=rng.normal(size=(n, 6)),
        input=rng.normal(size=(n, 2)),
        displacement=np.array([1.5, 0.2, 0.7]),
        feedback_gain=rng.normal(size=(n, 2, 6)),
        from_trim="q1",
        to_trim="q2",
        duration=1.0,
        alpha_max=0.35,
        paper_id="m3",
        landing_error=1e-6,
        status="Solve_Succeeded",
        iterations=42,
        extra={"cost": 3.25, "slip_angles": rng.normal(size=(n, 2))},
    )


def write_library(path: Path, maneuver: bool = True) -> None:
    with atomic_write(path) as f:
        write_root(
            f,
            mu=0.8,
            vehicle_hash="ab" * 32,
            config_hash=config_hash(CONFIGS.values()),
            configs=CONFIGS,
            vehicle=VEHICLE,
        )
        write_trim(f, make_trim("q1", stable=True))
        write_trim(f, make_trim("q2", stable=False))
        if maneuver:
            write_maneuver(f, make_maneuver())


def assert_records_equal(a: object, b: object) -> None:
    for name, value in vars(a).items():
        other = getattr(b, name)
        if isinstance(value, np.ndarray):
            assert np.array_equal(value, other) and value.dtype == other.dtype, name
        elif name == "extra":
            assert value.keys() == other.keys()
            for key in value:
                assert np.array_equal(value[key], other[key]), key
        else:
            assert value == other and type(value) is type(other), name


@pytest.fixture
def lib_path(tmp_path: Path) -> Path:
    path = tmp_path / "lib.h5"
    write_library(path)
    return path


def set_attr(path: Path, obj: str, key: str, value: object) -> None:
    with h5py.File(path, "r+") as f:
        f[obj].attrs[key] = value


def test_round_trip(lib_path: Path) -> None:
    lib = read_library(lib_path)
    assert lib.path == lib_path
    assert lib.schema_version == SCHEMA_VERSION and lib.mplib_version == __version__
    assert lib.created_utc.endswith("+00:00")
    assert lib.mu == 0.8 and lib.vehicle_hash == "ab" * 32
    assert lib.config_hash == config_hash(CONFIGS.values())
    assert lib.configs == CONFIGS
    assert lib.vehicle == VEHICLE
    assert all(type(lib.vehicle[k]) is type(v) for k, v in VEHICLE.items() if k != "tyre_B")
    assert list(lib.trims) == ["q1", "q2"]
    for name, stable in (("q1", True), ("q2", False)):
        assert_records_equal(lib.trims[name], make_trim(name, stable))
    assert lib.trims["q2"].eigenvalues.dtype == np.complex128
    assert lib.trims["q2"].eigenvalues[0] == -1.0 + 2.0j
    assert lib.trims["q1"].stable is True and lib.trims["q2"].stable is False
    assert_records_equal(lib.maneuvers["q1_to_q2"], make_maneuver())
    assert lib.clothoid is None and lib.value_functions == {}
    with pytest.raises(ValueError):
        lib.trims["q1"].body_state[0] = 0.0


def clothoid_group() -> tuple[dict, dict]:
    """A complete /clothoid group (attributes, datasets) with S = 2 speeds, A = 3 accelerations."""
    attrs = {"k_lateral": 0.4, "a_min": 0.01, "a_max": 0.2, "L_min": 3.0, "L_max": 40.0,
             "bounds": [0.0, 2.0]}
    datasets = {"a_grid": np.linspace(0.01, 0.2, 4), "L_grid": np.linspace(3.0, 40.0, 5),
                "k_sample_speeds": np.array([5.0, 10.0]),
                "alpha_lateral_accels": np.array([0.0, 1.0, 2.0]),
                "alpha_front": np.arange(6.0).reshape(2, 3)}
    return attrs, datasets


def value_function_group() -> tuple[dict, dict]:
    """A complete /value_functions/<name> group: 2 trims, a 3 × 4 × 2 grid of which 10
    columns are indexed, a 5 × 6 raster."""
    attrs = {"scenario_hash": "cd" * 32, "mu": 0.8, "trims": "q1,q2", "reference_speed": 11.0,
             "footprint_radius": 1.2, "min_reachable_weight": 0.75, "coast_times": [0.5, 1.0],
             "clothoid_offsets": [3.5, -3.5], "clothoid_lengths": [10.0],
             "action_labels": json.dumps({"q1": [], "q2": []}), "weights": json.dumps({}),
             "target": json.dumps({"x": [0, 1], "y": [0, 1], "psi": None}),
             "start": json.dumps({"pose": [0, 0, 0], "trim": "q1"}), "goal": "exit",
             "format_version": 2}
    grid = np.arange(40.0).reshape(2, 10, 2)
    columns = np.r_[-1, np.arange(5), -1, np.arange(5, 10)].astype(np.int32).reshape(3, 4)
    raster = np.zeros((5, 6), np.float32)
    datasets = {"x": np.arange(3.0), "y": np.arange(4.0), "psi": np.array([0.0, np.pi]),
                "columns": columns, "J": grid, "best_action": grid.astype(np.int16),
                "footprint_offsets": np.array([-1.0, 1.0]), "fields/origin": np.zeros(2),
                "fields/step": np.array([0.2]), "names": np.array(["a", "bc"]),
                **{f"fields/{n}": raster for n in ("road_clearance", "obstacle_distance",
                                                  "lateral_offset", "ref_cos", "ref_sin")}}
    return attrs, datasets


def write_generic_groups(path: Path, clothoid=None, value_function=None) -> None:
    with atomic_update(path) as f:
        write_group_dict(f, "/clothoid", *(clothoid or clothoid_group()))
        write_group_dict(f, "/value_functions/corridor", *(value_function
                                                           or value_function_group()))


def test_generic_groups_round_trip(lib_path: Path) -> None:
    write_generic_groups(lib_path)
    lib = read_library(lib_path)
    attrs, datasets = clothoid_group()
    assert lib.clothoid["attrs"] == attrs and lib.clothoid["datasets"].keys() == datasets.keys()
    vf = lib.value_functions["corridor"]
    attrs, datasets = value_function_group()
    assert vf["attrs"] == attrs
    assert np.array_equal(vf["datasets"]["J"], datasets["J"])
    assert vf["datasets"]["best_action"].dtype == np.int16
    assert np.array_equal(vf["datasets"]["fields/origin"], [0.0, 0.0])
    assert vf["datasets"]["names"].tolist() == ["a", "bc"]


def test_value_function_of_the_box_layout_is_refused_by_the_planner(lib_path: Path) -> None:
    """A format-1 value function (J over the grid's box, no format_version) leaves the
    library readable, so that solve-dp can replace it, and the planner refuses it in one
    line."""
    from mplib.planning.planner import PlanError, Planner

    attrs, datasets = value_function_group()
    del attrs["format_version"], datasets["columns"]
    datasets["J"] = np.zeros((2, 3, 4, 2))
    datasets["best_action"] = np.zeros((2, 3, 4, 2), np.int16)
    write_generic_groups(lib_path, value_function=(attrs, datasets))
    lib = read_library(lib_path)
    assert lib.value_functions["corridor"]["datasets"] == {}
    with pytest.raises(PlanError, match=r"layout of format 1 .*: re-run mplib solve-dp$"):
        Planner(lib, "corridor")


def test_value_function_record_round_trip(lib_path: Path) -> None:
    """What ValueFunctionRecord.write stores, read() gives back: every attribute and
    dataset, plus the format version and units it owns; the group replaces an older one."""
    from mplib.library.content import primitives_hash
    from mplib.library.value_function import ATTR_UNITS, DATASET_UNITS, ValueFunctionRecord

    attrs, datasets = value_function_group()
    del attrs["format_version"]
    attrs["primitives_hash"] = primitives_hash(read_library(lib_path))
    ValueFunctionRecord("corridor", {**attrs, "mu": 0.5}, datasets).write(lib_path)
    ValueFunctionRecord("corridor", attrs, datasets).write(lib_path)
    back = ValueFunctionRecord.read(read_library(lib_path), "corridor")
    assert back.scenario == "corridor"
    assert back.attrs.pop("format_version") == 2
    assert json.loads(back.attrs.pop("units")) == ATTR_UNITS
    assert back.attrs.keys() == attrs.keys()
    for key, value in attrs.items():
        assert np.array_equal(back.attrs[key], value), key
    assert back.datasets.keys() == datasets.keys()
    for key, value in datasets.items():
        assert np.array_equal(back.datasets[key], value), key
    from mplib.library.schema import value_function_file

    with h5py.File(value_function_file(lib_path, "corridor"), "r") as f:
        group = f["value_functions/corridor"]
        assert {k: group[k].attrs["units"] for k in DATASET_UNITS if k in group} == {
            k: u for k, u in DATASET_UNITS.items() if k in datasets}


def test_read_library_reads_only_the_value_functions_asked(lib_path: Path) -> None:
    """read_library(value_functions=...) reads the named ones alone (a library that serves
    many scenarios holds one each), lists every stored name either way, and a record asked
    of a library read without it names what the file holds."""
    from mplib.library.content import primitives_hash
    from mplib.library.value_function import ValueFunctionRecord

    attrs, datasets = value_function_group()
    del attrs["format_version"]
    attrs["primitives_hash"] = primitives_hash(read_library(lib_path))
    for name in ("corridor", "bend"):
        ValueFunctionRecord(name, attrs, datasets).write(lib_path)
    every = read_library(lib_path)
    assert set(every.value_functions) == {"corridor", "bend"}
    one = read_library(lib_path, value_functions=["bend"])
    assert list(one.value_functions) == ["bend"]
    assert set(one.value_function_names) == {"corridor", "bend"}
    assert np.array_equal(ValueFunctionRecord.read(one, "bend").datasets["J"],
                          ValueFunctionRecord.read(every, "bend").datasets["J"])
    none = read_library(lib_path, value_functions=())
    assert none.value_functions == {} and none.value_function_names == every.value_function_names
    assert primitives_hash(none) == primitives_hash(every)
    with pytest.raises(LibraryError, match="the value function of 'corridor' was not read"):
        ValueFunctionRecord.read(one, "corridor")
    with pytest.raises(LibraryError, match=r"no value function for scenario 'lane' \(it has: "
                       "(corridor, bend|bend, corridor);"):
        ValueFunctionRecord.read(one, "lane")

def test_value_function_record_refusals(lib_path: Path) -> None:
    """read() refuses a missing scenario and another layout; write() refuses a record
    solved from other primitives than the library holds, leaving the file as it was."""
    from mplib.library.value_function import ValueFunctionRecord

    with pytest.raises(LibraryError, match="no value function for scenario 'corridor' "
                       r"\(it has: none; run mplib solve-dp\)"):
        ValueFunctionRecord.read(read_library(lib_path), "corridor")
    attrs, datasets = value_function_group()
    attrs["format_version"] = 1
    write_generic_groups(lib_path, value_function=(attrs, datasets))
    with pytest.raises(LibraryError, match="layout of format 1"):
        ValueFunctionRecord.read(read_library(lib_path), "corridor")
    before = lib_path.read_bytes()
    del attrs["format_version"]
    with pytest.raises(LibraryError):
        ValueFunctionRecord("corridor", {**attrs, "primitives_hash": "00" * 32},
                            datasets).write(lib_path)
    assert lib_path.read_bytes() == before


def _without(group: tuple[dict, dict], key: str) -> tuple[dict, dict]:
    attrs, datasets = group
    return ({k: v for k, v in attrs.items() if k != key},
            {k: v for k, v in datasets.items() if k != key})


def _with(group: tuple[dict, dict], key: str, value: object) -> tuple[dict, dict]:
    attrs, datasets = group
    if isinstance(value, np.ndarray):
        return attrs, {**datasets, key: value}
    return {**attrs, key: value}, datasets


GROUP_REFUSALS = [
    # (which group, change, text the message must contain)
    ("clothoid", ("drop", "k_lateral"), "missing attribute 'k_lateral' of /clothoid"),
    ("clothoid", ("drop", "alpha_front"), "missing dataset /clothoid/alpha_front"),
    ("clothoid", ("set", "k_lateral", "big"), "attribute 'k_lateral' of /clothoid must be a float"),
    ("clothoid", ("set", "alpha_front", np.zeros((3, 3))),
     "/clothoid/alpha_front has shape (3, 3), expected (S, A) with S = 2, A = 3"),
    ("clothoid", ("set", "a_grid", np.zeros((2, 2))), "/clothoid/a_grid has shape (2, 2)"),
    ("vf", ("drop", "scenario_hash"), "missing attribute 'scenario_hash' of /value_functions/c"),
    ("vf", ("drop", "coast_times"), "missing attribute 'coast_times'"),
    ("vf", ("set", "coast_times", "often"), "'coast_times' of /value_functions/corridor must be"
     " a list of numbers"),
    ("vf", ("set", "weights", "{not json"), "'weights' of /value_functions/corridor must be a "
     "JSON object"),
    ("vf", ("drop", "J"), "missing dataset /value_functions/corridor/J"),
    ("vf", ("drop", "fields/ref_sin"), "missing dataset /value_functions/corridor/fields/ref_sin"),
    ("vf", ("set", "J", np.zeros((3, 10, 2))),
     "/value_functions/corridor/J has shape (3, 10, 2), expected (n_trims, n_columns, npsi) "
     "with n_trims = 2, npsi = 2"),
    ("vf", ("set", "best_action", np.zeros((2, 10, 3), np.int16)),
     "best_action has shape (2, 10, 3)"),
    ("vf", ("set", "columns", np.zeros((3, 5), np.int32)), "columns has shape (3, 5)"),
    ("vf", ("set", "columns", np.full((3, 4), -1, np.int32)),
     "/value_functions/corridor/columns must number the 10 columns of J 0, 1, …"),
    ("vf", ("set", "columns", np.arange(12.0).reshape(3, 4)), "columns must number"),
    ("vf", ("set", "fields/lateral_offset", np.zeros((5, 5))),
     "fields/lateral_offset has shape (5, 5), expected (Nx, Ny) with Nx = 5, Ny = 6"),
    ("vf", ("set", "J", np.array(["a", "b"])), "/value_functions/corridor/J must hold numbers"),
    ("vf", ("set", "J_static", np.zeros((2, 10, 2))),
     "missing dataset /value_functions/corridor/best_action_static (stored with J_static)"),
]


@pytest.mark.parametrize(("group", "change", "expected"), GROUP_REFUSALS,
                         ids=[f"{g}-{c[0]}-{c[1]}" for g, c, _ in GROUP_REFUSALS])
def test_incomplete_generic_group_refused_at_read(lib_path: Path, group, change, expected):
    """What the planner, the simulator and `mplib inspect` read must be there, well shaped."""
    make = clothoid_group if group == "clothoid" else value_function_group
    bad = _without(make(), change[1]) if change[0] == "drop" else _with(make(), *change[1:])
    with h5py.File(lib_path, "r+") as f:  # behind the writer's back: it validates too
        for path, (attrs, datasets) in (("clothoid", clothoid_group()),
                                        ("value_functions/corridor", value_function_group())):
            attrs, datasets = bad if path.startswith(group[0]) else (attrs, datasets)
            g = f.create_group(path)
            g.attrs.update(attrs)
            for key, value in datasets.items():
                text = value.dtype.kind == "U"
                g.create_dataset(key, data=value.astype(object) if text else value,
                                 dtype=h5py.string_dtype() if text else None)
    with pytest.raises(LibraryError) as info:
        read_library(lib_path)
    message = str(info.value)
    assert message.startswith(f"{lib_path}: ") and "\n" not in message
    assert expected in message, message


def test_writer_refuses_incomplete_value_function(lib_path: Path) -> None:
    before = lib_path.read_bytes()
    with pytest.raises(LibraryError, match="missing dataset /value_functions/corridor/psi"):
        write_generic_groups(lib_path, value_function=_without(value_function_group(), "psi"))
    assert lib_path.read_bytes() == before


@pytest.mark.parametrize("where", ["/", "/trims", "/trims/q1", "/maneuvers/q1_to_q2",
                                   "/vehicle", "/clothoid", "/value_functions/corridor/fields"])
def test_soft_link_loop_refused(lib_path: Path, where: str) -> None:
    """A soft link to an ancestor once made the reader grow a file past 6 GB."""
    write_generic_groups(lib_path)
    with h5py.File(lib_path, "r+") as f:
        f[where]["loop"] = h5py.SoftLink("/")
    with pytest.raises(LibraryError) as info:
        read_library(lib_path)
    assert str(info.value) == (f"{lib_path}: {where.rstrip('/')}/loop is a soft link to '/'; "
                               "a library holds no links (rewrite it without them)")


def test_external_link_refused(lib_path: Path, tmp_path: Path) -> None:
    other = tmp_path / "other.h5"
    write_library(other)
    with h5py.File(lib_path, "r+") as f:
        f["trims"]["q9"] = h5py.ExternalLink(str(other), "/trims/q1")
    with pytest.raises(LibraryError, match=r"/trims/q9 is an external link to '.*other\.h5:"
                       r"/trims/q1'; a library holds no links"):
        read_library(lib_path)


def test_hard_link_loop_refused(lib_path: Path) -> None:
    write_generic_groups(lib_path)
    with h5py.File(lib_path, "r+") as f:
        fields = f["value_functions/corridor/fields"]
        fields["again"] = fields  # a hard link to itself: an endless tree
    with pytest.raises(LibraryError, match="fields/again/ is a group linked twice"):
        read_library(lib_path)


def test_read_library_checks_each_group_once(monkeypatch) -> None:
    """The link and group checks add no walk of the file: each group of the shipped library
    is checked once, and only groups of the file are (a count, not a time: the read's speed
    is measured by bench/bench_read_library.py)."""
    from collections import Counter

    from mplib.library import reader

    path = ROOT / "libraries" / "paper_car_mu055.h5"
    checked: Counter[str] = Counter()
    check = reader._check_links

    def counted(file, group):
        checked[group.name] += 1
        return check(file, group)

    monkeypatch.setattr(reader, "_check_links", counted)
    read_library(path)
    groups = {"/"}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: groups.add(f"/{name}")
                     if isinstance(obj, h5py.Group) else None)
    assert set(checked) <= groups and len(checked) > 10
    assert max(checked.values()) == 1, checked.most_common(3)


def test_atomic_update_adds_maneuver_and_keeps_trims(tmp_path: Path) -> None:
    path = tmp_path / "lib.h5"
    write_library(path, maneuver=False)
    before = read_library(path)
    assert before.maneuvers == {}
    replaced = make_maneuver()
    with atomic_update(path) as f:
        write_maneuver(f, make_maneuver(n=5))
        write_maneuver(f, replaced)  # same name: replaces the first one
    after = read_library(path)
    assert list(after.trims) == ["q1", "q2"]
    for name in after.trims:
        assert_records_equal(after.trims[name], before.trims[name])
    assert list(after.maneuvers) == ["q1_to_q2"]
    assert_records_equal(after.maneuvers["q1_to_q2"], replaced)
    assert after.created_utc == before.created_utc


def test_random_bytes_refused(tmp_path: Path) -> None:
    path = tmp_path / "noise.h5"
    path.write_bytes(np.random.default_rng(1).bytes(4096))
    with pytest.raises(LibraryError, match="not an HDF5 file") as info:
        read_library(path)
    assert str(path) in str(info.value)


def test_truncated_file_refused(lib_path: Path) -> None:
    data = lib_path.read_bytes()
    lib_path.write_bytes(data[: len(data) // 2])
    with pytest.raises(LibraryError, match="corrupted or truncated") as info:
        read_library(lib_path)
    message = str(info.value)
    assert message.startswith(str(lib_path)) and "\n" not in message


def test_missing_file_refused(tmp_path: Path) -> None:
    with pytest.raises(LibraryError, match="not found") as info:
        read_library(tmp_path / "absent.h5")
    assert str(tmp_path / "absent.h5") in str(info.value)


def test_future_major_version_refused(lib_path: Path) -> None:
    set_attr(lib_path, "/", "schema_version", "2.0.0")
    with pytest.raises(LibraryError) as info:
        read_library(lib_path)
    assert str(info.value) == (
        f"{lib_path}: schema_version 2.0.0 is not supported by this mplib (expects 1.x.y)"
    )


def test_newer_minor_version_accepted(lib_path: Path) -> None:
    set_attr(lib_path, "/", "schema_version", "1.7.2")
    with h5py.File(lib_path, "r+") as f:
        f.create_group("future_group")
    assert read_library(lib_path).schema_version == "1.7.2"


def test_unparseable_or_missing_version_refused(lib_path: Path) -> None:
    set_attr(lib_path, "/", "schema_version", "one")
    with pytest.raises(LibraryError, match="not a semantic version"):
        read_library(lib_path)
    with h5py.File(lib_path, "r+") as f:
        del f.attrs["schema_version"]
    with pytest.raises(LibraryError, match="missing root attribute schema_version"):
        read_library(lib_path)


@pytest.mark.parametrize(
    ("obj", "key", "expected"),
    [
        ("/", "mu", "missing attribute 'mu' of /"),
        ("/trims/q1", "stable", "missing attribute 'stable' of /trims/q1"),
        ("/maneuvers/q1_to_q2", "iterations", "missing attribute 'iterations'"),
    ],
)
def test_missing_attribute_refused(lib_path: Path, obj: str, key: str, expected: str) -> None:
    with h5py.File(lib_path, "r+") as f:
        del f[obj].attrs[key]
    with pytest.raises(LibraryError, match=expected) as info:
        read_library(lib_path)
    assert str(lib_path) in str(info.value)


def test_missing_dataset_refused(lib_path: Path) -> None:
    with h5py.File(lib_path, "r+") as f:
        del f["trims/q2/eigenvalues"]
    with pytest.raises(LibraryError, match="missing dataset /trims/q2/eigenvalues"):
        read_library(lib_path)


def test_wrong_type_refused(lib_path: Path) -> None:
    set_attr(lib_path, "/maneuvers/q1_to_q2", "iterations", "many")
    with pytest.raises(LibraryError, match="'iterations' of /maneuvers/q1_to_q2 must be an int"):
        read_library(lib_path)


@pytest.mark.parametrize(
    ("dataset", "bad_shape", "expected"),
    [
        ("trims/q1/body_state", (2,), r"/trims/q1/body_state has shape \(2,\), expected \(3,\)"),
        (
            "maneuvers/q1_to_q2/state",
            (11, 5),
            r"/maneuvers/q1_to_q2/state has shape \(11, 5\), expected \(N, 6\) with N = len\(t\)",
        ),
    ],
)
def test_wrong_shape_refused(
    lib_path: Path, dataset: str, bad_shape: tuple[int, ...], expected: str
) -> None:
    with h5py.File(lib_path, "r+") as f:
        del f[dataset]
        f[dataset] = np.zeros(bad_shape)
    with pytest.raises(LibraryError, match=expected):
        read_library(lib_path)


def test_maneuver_with_unknown_trim_refused(lib_path: Path) -> None:
    set_attr(lib_path, "/maneuvers/q1_to_q2", "to", "q9")
    with pytest.raises(LibraryError, match="names trim 'q9'"):
        read_library(lib_path)


def test_writer_refuses_wrong_shape_naming_target(lib_path: Path) -> None:
    before = lib_path.read_bytes()
    bad = make_trim("q3", stable=True)
    bad = TrimRecord(**{**vars(bad), "input": np.zeros(3)})
    with pytest.raises(LibraryError, match=r"/trims/q3/input has shape \(3,\)") as info:
        with atomic_update(lib_path) as f:
            write_trim(f, bad)
    assert str(info.value).startswith(f"{lib_path}: ")
    assert lib_path.read_bytes() == before


@pytest.mark.parametrize("context", [partial(atomic_write, overwrite=True), atomic_update])
def test_exception_mid_write_keeps_previous_file(lib_path: Path, context: object) -> None:
    before = lib_path.read_bytes()
    with pytest.raises(RuntimeError, match="boom"):
        with context(lib_path) as f:
            f.attrs["schema_version"] = "9.9.9"
            write_trim(f, make_trim("q7", stable=True))
            raise RuntimeError("boom")
    assert lib_path.read_bytes() == before
    assert left_in(lib_path.parent) == [lib_path.name]


def test_invalid_content_not_installed(lib_path: Path) -> None:
    before = lib_path.read_bytes()
    with pytest.raises(LibraryError, match=r"lib\.h5: missing root attribute schema_version"):
        with atomic_write(lib_path, overwrite=True):
            pass
    assert lib_path.read_bytes() == before
    assert left_in(lib_path.parent) == [lib_path.name]


def test_a_writer_holds_the_documented_filelock(lib_path: Path) -> None:
    lock = FileLock(lib_path.parent / f".{lib_path.name}.lock")
    with atomic_update(lib_path) as f:
        f.attrs["note"] = "written under the lock"
        with pytest.raises(Timeout):
            lock.acquire(timeout=0)
    with lock, h5py.File(lib_path, "r") as f:  # free again once the write is installed
        assert f.attrs["note"] == "written under the lock"


def test_a_lock_held_too_long_is_refused_and_loses_nothing(lib_path: Path, monkeypatch) -> None:
    monkeypatch.setattr("mplib.library.writer.LOCK_TIMEOUT_S", 0.0)
    before = lib_path.read_bytes()
    with FileLock(lib_path.parent / f".{lib_path.name}.lock"):  # another writer's
        with pytest.raises(LibraryError, match=r"lib\.h5: timed out after 0 s waiting for the "
                           r"lock \.lib\.h5\.lock of another writer; nothing was written"):
            with atomic_update(lib_path):
                pytest.fail("must not be reached")
    assert lib_path.read_bytes() == before
    assert left_in(lib_path.parent) == [lib_path.name]


def test_missing_or_non_folder_refused(tmp_path: Path) -> None:
    missing = tmp_path / "no_such_dir" / "lib.h5"
    with pytest.raises(LibraryError, match="does not exist") as info:
        with atomic_write(missing):
            pytest.fail("must not be reached")
    assert str(missing) in str(info.value)
    (tmp_path / "plain_file").write_text("x")
    with pytest.raises(LibraryError, match="is not a folder"):
        with atomic_write(tmp_path / "plain_file" / "lib.h5"):
            pytest.fail("must not be reached")


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root ignores permissions")
def test_unwritable_folder_refused(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(LibraryError, match="not writable") as info:
            with atomic_write(folder / "lib.h5"):
                pytest.fail("must not be reached")
    finally:
        folder.chmod(0o700)
    assert str(folder / "lib.h5") in str(info.value)


def test_import_is_light() -> None:
    code = (
        "import sys, mplib.library; "
        "print([m for m in ('casadi', 'scipy', 'matplotlib', 'yaml') if m in sys.modules])"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "[]"


def test_reader_and_writer_need_no_posix_only_module(tmp_path: Path) -> None:
    """With ``fcntl`` missing (as on Windows) the library still reads and writes: the lock
    is filelock's, which picks the platform's mechanism."""
    lib_path = tmp_path / "lib.h5"
    write_library(lib_path)
    (tmp_path / ".lib.h5.lock").unlink(missing_ok=True)  # flock's: the fallback waits on it
    code = (
        "import sys; sys.modules['fcntl'] = None\n"
        "from mplib.library import atomic_update, read_library\n"
        f"with atomic_update({str(lib_path)!r}) as f: f.attrs['note'] = 'no fcntl'\n"
        f"print(len(read_library({str(lib_path)!r}).trims))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    assert int(result.stdout) == len(read_library(lib_path).trims)
    with h5py.File(lib_path, "r") as f:
        assert f.attrs["note"] == "no fcntl"


def test_summary_is_json(lib_path: Path) -> None:
    with h5py.File(lib_path, "r+") as f:
        f["trims/q1"].attrs["residual"] = np.nan
    summary = read_library(lib_path).summary()
    decoded = json.loads(json.dumps(summary, allow_nan=False))
    assert decoded["trims"]["q2"]["eigenvalues"] == [[-1.0, 2.0], [-1.0, -2.0], [0.5, 0.0]]
    assert decoded["trims"]["q1"]["residual"] is None
    maneuver = decoded["maneuvers"]["q1_to_q2"]
    assert maneuver["displacement"] == [1.5, 0.2, 0.7] and maneuver["n_samples"] == 11
    assert maneuver["extra"]["slip_angles"] == {"shape": [11, 2], "dtype": "float64"}
    assert decoded["vehicle"] == VEHICLE and decoded["configs"] == CONFIGS


def test_config_hash_separates_texts() -> None:
    assert config_hash(["ab", "c"]) != config_hash(["a", "bc"])
    assert config_hash(["x"]) == config_hash(iter(["x"]))
    assert len(config_hash([])) == 64


def test_output_is_deterministic_and_keeps_creation_order(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    class FrozenClock:
        @staticmethod
        def now(tz: object) -> datetime:
            return datetime(2024, 1, 2, 3, 4, 5, tzinfo=tz)

    monkeypatch.setattr("mplib.library.writer.datetime", FrozenClock)
    write_library(tmp_path / "a.h5")
    write_library(tmp_path / "b.h5")
    assert (tmp_path / "a.h5").read_bytes() == (tmp_path / "b.h5").read_bytes()
    with atomic_update(tmp_path / "a.h5") as f:
        write_trim(f, make_trim("a_last", stable=True))
    lib = read_library(tmp_path / "a.h5")
    assert lib.created_utc == "2024-01-02T03:04:05+00:00"
    assert list(lib.trims) == ["q1", "q2", "a_last"]


def test_schema_names_the_planner_rasters() -> None:
    from mplib.library import schema
    from mplib.planning.fields import NAMES

    assert schema.VF_FIELDS == NAMES
