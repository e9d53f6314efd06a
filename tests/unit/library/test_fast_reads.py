"""read_library's low-level reads (issue 20: the import stage) give h5py's own values: every
attribute and dataset of the shipped libraries and of a file of odd values, compared with
``obj.attrs[key]`` and ``dataset[()]`` in value, dtype and type; and the whole Library equal to
the one read through h5py's high-level calls alone."""

import dataclasses
from pathlib import Path

import h5py
import numpy as np
import pytest

from mplib.library import reader
from mplib.library.reader import read_library
from tests.paths import ROOT

SHIPPED = sorted((ROOT / "libraries").glob("*.h5"))
FAMILY = ROOT / "out" / "commonroad_dry" / "bmw_320i_mu090.h5"  # where it is built


def same(a: object, b: object) -> bool:
    """Equal, to the bit for arrays, and of the same types all the way down."""
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        if a.dtype != b.dtype or a.shape != b.shape:  # type: ignore[attr-defined]
            return False
        if a.dtype.kind == "O":  # references to Python objects: compare those
            return same(list(a.flat), list(b.flat))  # type: ignore[attr-defined]
        return a.tobytes() == b.tobytes()  # type: ignore[attr-defined]
    if isinstance(a, np.generic):
        return a.dtype == b.dtype and a.tobytes() == b.tobytes()  # type: ignore[attr-defined]
    if dataclasses.is_dataclass(a):
        return all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, dict):
        return list(a) == list(b) and all(same(a[k], b[k]) for k in a)  # type: ignore[index]
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(map(same, a, b))  # type: ignore[arg-type]
    if isinstance(a, float) and a != a:
        return b != b
    return a == b


@pytest.fixture
def odd_file(tmp_path: Path) -> Path:
    """Attributes and datasets of every kind h5py reads, beside a library's usual ones."""
    path = tmp_path / "odd.h5"
    with h5py.File(path, "w") as f:
        g = f.create_group("g")
        values = {
            "f8": 1.25, "f4": np.float32(0.1), "i8": 7, "u1": np.uint8(200), "bool": True,
            "c16": 1 - 2j, "str": "Solve_Succeeded", "unicode": "μ = 0.9 é", "empty_str": "",
            "fixed": np.bytes_(b"abc"), "f8_array": np.arange(5.0), "i_2d": np.ones((2, 3), int),
            "str_array": ["a", "bé"], "one": [3.5], "empty": h5py.Empty("f8"),
            "nan": float("nan"), "compound": np.array((1, 2.5), dtype=[("a", "i4"), ("b", "f8")]),
        }
        for key, value in values.items():
            g.attrs[key] = value
        g.attrs.create("array_typed", np.zeros((2,), dtype="(3,)f8"))
        g.create_dataset("state", data=np.random.default_rng(0).normal(size=(11, 6)))
        g.create_dataset("chunked", data=np.arange(1000.0).reshape(100, 10), chunks=(10, 10),
                         compression="gzip")
        g.create_dataset("ints", data=np.arange(6, dtype="i2"))
        g.create_dataset("complex", data=np.array([1 + 1j, -2j]))
        g.create_dataset("flags", data=np.array([True, False]))
        g.create_dataset("scalar", data=2.5)
        g.create_dataset("zero", data=np.zeros((0, 3)))
        g.create_dataset("strings", data=["x", "yé"])
        g.create_dataset("bytes", data=np.array([b"ab", b"c"]))
        g.create_dataset("compound_ds", data=np.array([(1, 2.5)], dtype=[("a", "i4"),
                                                                         ("b", "f8")]))
        g.create_group("sub")
    return path


def h5py_array(dataset: h5py.Dataset) -> np.ndarray:
    """``reader._read_array`` through h5py's high-level reads alone (as before them)."""
    if h5py.check_string_dtype(dataset.dtype) is not None:
        return np.asarray(dataset.asstr()[()], dtype=str)
    return np.asarray(dataset[()])


def each_object(path: Path):
    """Every group and dataset of the file, the root first."""
    with h5py.File(path, "r") as f:
        found = [f]
        f.visititems(lambda name, obj: found.append(obj))
        yield from found


@pytest.mark.parametrize("path", [*SHIPPED, "odd"], ids=lambda p: getattr(p, "name", p))
def test_every_attribute_and_dataset_reads_as_h5py_reads_it(path, odd_file):
    path = odd_file if path == "odd" else path
    attributes = datasets = fast = 0
    for obj in each_object(path):
        for key in obj.attrs:
            ours, theirs = reader._attribute(obj, key), obj.attrs[key]
            assert same(ours, theirs) or (isinstance(theirs, h5py.Empty) and ours == theirs), (
                obj.name, key, ours, theirs)
            assert same(reader._to_python(ours), reader._to_python(theirs))
            attributes += 1
        if isinstance(obj, h5py.Dataset):
            theirs = np.asarray(obj[()])
            ours = reader._read_fast(obj.id)
            if ours is not None:
                assert same(ours, theirs) and not ours.flags.writeable, obj.name
                fast += 1
            assert same(reader._read_array(obj), h5py_array(obj)), obj.name
            datasets += 1
    assert attributes > 10 and datasets > 5 and fast >= datasets // 2


def test_a_missing_attribute_is_a_key_error_and_a_group_no_dataset(odd_file):
    with h5py.File(odd_file, "r") as f:
        with pytest.raises(KeyError):
            reader._attribute(f["g"], "nope")
        assert reader._open_dataset(f["g"], "sub") is None
        assert reader._open_dataset(f["g"], "nope") is None
        assert reader._open_dataset(f["g"], "state") is not None


def high_level_only(monkeypatch) -> None:
    """read_library through h5py's high-level calls alone, as before the low-level reads."""
    monkeypatch.setattr(reader, "_attribute", lambda obj, key: obj.attrs[key])
    monkeypatch.setattr(reader, "_open_dataset", lambda group, key: None)
    monkeypatch.setattr(reader, "_read_fast", lambda dsid: None)


@pytest.mark.parametrize("path", [*SHIPPED, FAMILY], ids=lambda p: p.name)
def test_the_library_read_is_the_high_level_reads(path, monkeypatch):
    if not path.is_file():
        pytest.skip(f"{path} is not built (mplib build configs/families/commonroad_dry.yaml)")
    fast = read_library(path)
    with monkeypatch.context() as m:
        high_level_only(m)
        slow = read_library(path)
    assert len(fast.maneuvers) == len(slow.maneuvers) > 0
    assert same(fast, slow)
    arrays = [a for t in fast.trims.values() for a in (t.body_state, t.input, t.eigenvalues)]
    assert arrays and not any(a.flags.writeable for a in arrays)


@pytest.mark.parametrize("path", [*SHIPPED, FAMILY], ids=lambda p: p.name)
def test_the_library_is_read_without_h5pys_high_level_value_reads(path, monkeypatch):
    """Each attribute and dataset is read once, low-level: h5py's ``attrs[key]`` and
    ``dataset[()]`` (~50 and ~100 µs more each) are not called at all."""
    if not path.is_file():
        pytest.skip(f"{path} is not built")
    calls = []

    def counted(original):
        def call(self, *args):
            calls.append(original.__qualname__)
            return original(self, *args)
        return call

    monkeypatch.setattr(h5py.AttributeManager, "__getitem__",
                        counted(h5py.AttributeManager.__getitem__))
    monkeypatch.setattr(h5py.Dataset, "__getitem__", counted(h5py.Dataset.__getitem__))
    lib = read_library(path)
    assert lib.maneuvers and calls == []
