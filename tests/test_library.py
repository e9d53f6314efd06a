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


def test_generic_groups_round_trip(lib_path: Path) -> None:
    grid = np.arange(12.0).reshape(3, 4)
    with atomic_update(lib_path) as f:
        write_group_dict(f, "/clothoid", {"k_lateral": 0.4, "bounds": [0.0, 2.0]}, {})
        write_group_dict(
            f,
            "/value_functions/corridor",
            {"goal": "exit", "n_iter": 7},
            {"V": grid, "axes/x": np.array([0.0, 1.0, 2.0]), "names": np.array(["a", "bc"])},
        )
    lib = read_library(lib_path)
    assert lib.clothoid == {"attrs": {"k_lateral": 0.4, "bounds": [0.0, 2.0]}, "datasets": {}}
    vf = lib.value_functions["corridor"]
    assert vf["attrs"] == {"goal": "exit", "n_iter": 7}
    assert np.array_equal(vf["datasets"]["V"], grid)
    assert np.array_equal(vf["datasets"]["axes/x"], [0.0, 1.0, 2.0])
    assert vf["datasets"]["names"].tolist() == ["a", "bc"]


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
    assert os.listdir(lib_path.parent) == [lib_path.name]


def test_invalid_content_not_installed(lib_path: Path) -> None:
    before = lib_path.read_bytes()
    with pytest.raises(LibraryError, match=r"lib\.h5: missing root attribute schema_version"):
        with atomic_write(lib_path, overwrite=True):
            pass
    assert lib_path.read_bytes() == before
    assert os.listdir(lib_path.parent) == [lib_path.name]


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
