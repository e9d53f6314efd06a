"""Value functions in files of their own beside the library (schema 1.1, issue 20): the
library is never copied nor changed by storing one, a failed write leaves the previous file,
and the reading rules for libraries that hold value functions themselves (schema 1.0)."""

import hashlib
from pathlib import Path

import h5py
import numpy as np
import pytest

from mplib.errors import LibraryError
from mplib.library import atomic_update, read_library, write_group_dict
from mplib.library import writer as writer_module
from mplib.library.content import primitives_hash
from mplib.library.schema import value_function_file, value_function_folder
from mplib.library.value_function import ValueFunctionRecord
from mplib.library.writer import atomic_value_function, file_kind
from tests.helpers import left_in
from tests.unit.library.test_library import value_function_group, write_library


@pytest.fixture()
def lib_path(tmp_path: Path) -> Path:
    path = tmp_path / "lib.h5"
    write_library(path)
    return path


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def record(lib: Path, scenario: str = "corridor", shift: float = 0.0) -> ValueFunctionRecord:
    """A complete record solved from ``lib``'s primitives, its J shifted by ``shift``."""
    attrs, datasets = value_function_group()
    del attrs["format_version"]
    attrs["primitives_hash"] = primitives_hash(read_library(lib, value_functions=()))
    return ValueFunctionRecord(scenario, attrs, {**datasets, "J": datasets["J"] + shift})


def embed(lib: Path, scenario: str, shift: float) -> None:
    """Store a value function in the library itself, as mplib before schema 1.1 did."""
    rec = record(lib, scenario, shift)
    with atomic_update(lib) as f:
        write_group_dict(f, rec.group, {**rec.attrs, "format_version": 2}, rec.datasets)


def test_a_record_is_stored_beside_the_library_which_stays_byte_identical(lib_path):
    before = digest(lib_path)
    written = record(lib_path).write(lib_path)
    assert written == lib_path.parent / "lib.h5.vf" / "corridor.h5"
    assert written == value_function_file(lib_path, "corridor")
    assert digest(lib_path) == before
    assert file_kind(written) == "value_function"
    assert left_in(lib_path.parent) == ["lib.h5", "lib.h5.vf"]
    assert left_in(written.parent) == ["corridor.h5"]
    lib = read_library(lib_path)
    assert lib.value_function_names == ("corridor",)
    assert lib.value_function_files == {"corridor": written}
    np.testing.assert_array_equal(ValueFunctionRecord.read(lib, "corridor").datasets["J"],
                                  value_function_group()[1]["J"])


def test_its_own_file_supersedes_the_value_function_in_the_library(lib_path):
    """A schema-1.0 library keeps working: what it holds is read, until a new solve of the
    same scenario writes its own file, which is then the one read (the library unchanged)."""
    embed(lib_path, "corridor", shift=0.0)
    embed(lib_path, "bend", shift=5.0)
    old = read_library(lib_path)
    assert old.value_function_files == {"corridor": lib_path, "bend": lib_path}
    before = digest(lib_path)
    record(lib_path, "corridor", shift=1.0).write(lib_path)
    assert digest(lib_path) == before
    lib = read_library(lib_path)
    assert lib.value_function_names == ("corridor", "bend")
    assert lib.value_function_files["corridor"] == value_function_file(lib_path, "corridor")
    assert lib.value_function_files["bend"] == lib_path
    expected = value_function_group()[1]["J"]
    np.testing.assert_array_equal(lib.value_functions["corridor"]["datasets"]["J"],
                                  expected + 1.0)
    np.testing.assert_array_equal(lib.value_functions["bend"]["datasets"]["J"], expected + 5.0)
    only = read_library(lib_path, value_functions=["corridor"])
    assert list(only.value_functions) == ["corridor"]
    np.testing.assert_array_equal(only.value_functions["corridor"]["datasets"]["J"],
                                  expected + 1.0)


def test_a_failure_inside_the_fill_leaves_the_previous_file_and_no_temp(lib_path):
    record(lib_path).write(lib_path)
    file = value_function_file(lib_path, "corridor")
    before = digest(file), digest(lib_path)
    rec = record(lib_path, shift=1.0)
    with pytest.raises(RuntimeError, match="mid-write"):
        with atomic_value_function(lib_path, "corridor",
                                   expect_primitives=rec.attrs["primitives_hash"]) as f:
            write_group_dict(f, rec.group, rec.attrs, {"J": rec.datasets["J"]})
            raise RuntimeError("mid-write")
    assert (digest(file), digest(lib_path)) == before
    assert left_in(file.parent) == ["corridor.h5"]
    np.testing.assert_array_equal(read_library(lib_path).value_functions["corridor"][
        "datasets"]["J"], value_function_group()[1]["J"])


def test_an_incomplete_record_is_not_installed(lib_path):
    rec = record(lib_path)
    with pytest.raises(LibraryError, match=r"missing dataset .*/psi.*\(not installed\)"):
        with atomic_value_function(lib_path, "corridor",
                                   expect_primitives=rec.attrs["primitives_hash"]) as f:
            write_group_dict(f, rec.group, {**rec.attrs, "format_version": 2},
                             {k: v for k, v in rec.datasets.items() if k != "psi"})
    assert left_in(lib_path.parent) == ["lib.h5"]  # not even an empty folder


def test_changed_primitives_are_refused_and_an_unchanged_library_is_not_read_again(
        lib_path, monkeypatch):
    rec = record(lib_path)
    identity = read_library(lib_path, value_functions=()).identity
    with atomic_update(lib_path) as f:  # a maneuver rewritten under the same name
        f["maneuvers/q1_to_q2/state"][0, 3] += 0.1
    with pytest.raises(LibraryError, match="changed while this command ran"):
        rec.write(lib_path, identity=identity)
    assert not value_function_folder(lib_path).exists()
    # the library as read (same inode, size, mtime): its primitives are those solved from
    rec = record(lib_path)
    identity = read_library(lib_path, value_functions=()).identity

    def no_read(*args, **kwargs):
        raise AssertionError("the library was read again")

    monkeypatch.setattr(writer_module, "read_library", no_read)
    rec.write(lib_path, identity=identity)
    assert value_function_file(lib_path, "corridor").is_file()


def test_bad_names_and_foreign_files_are_one_line_refusals(lib_path, tmp_path):
    with pytest.raises(LibraryError, match="cannot name a value-function file"):
        record(lib_path, "../up").write(lib_path)
    folder = value_function_folder(lib_path)
    folder.write_text("not a folder")
    with pytest.raises(LibraryError, match="found a file"):
        record(lib_path).write(lib_path)
    with pytest.raises(LibraryError, match="found a file"):
        read_library(lib_path)
    folder.unlink()
    folder.mkdir()
    with h5py.File(folder / "notes.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(LibraryError, match=r"notes\.h5: not an mplib value-function file"):
        read_library(lib_path)
    assert read_library(lib_path, value_functions=()).value_function_names == ("notes",)


def test_a_symlinked_library_has_its_value_functions_beside_its_target(lib_path, tmp_path):
    link = tmp_path / "elsewhere" / "link.h5"
    link.parent.mkdir()
    link.symlink_to(lib_path)
    written = record(lib_path).write(link)
    assert written == value_function_file(lib_path, "corridor")
    assert "corridor" in read_library(link).value_functions
