"""Write library files atomically: a temp file in the target's folder replaces the target.

A library on disk is therefore always either the previous complete file or the new one,
and the new one is only installed if :func:`~mplib.library.reader.read_library` accepts it.
"""

import contextlib
import os
import re
import secrets
import shutil
from collections.abc import Iterator, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from mplib import __version__
from mplib.errors import LibraryError
from mplib.library import schema
from mplib.library.reader import ManeuverRecord, TrimRecord, maneuver_attrs, read_library

_TEMP_NAME = re.compile(r"\.(?P<name>.+)\.[0-9a-f]{16}\.tmp")
_CONFIG_KIND = re.compile(r"[a-z][a-z0-9_]*")


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str]) -> Iterator[h5py.File]:
    """Yield a new, empty writable HDF5 file that replaces ``path`` on normal exit.

    The file is a temp file ``.<name>.<random>.tmp`` in the folder of ``path``. On normal
    exit it is closed, validated with ``read_library``, fsync'ed and moved over ``path``
    with ``os.replace``. On any exception it is closed and deleted and the exception
    propagates, leaving a previous file at ``path`` untouched.

    Raises
    ------
    LibraryError
        If the folder of ``path`` does not exist or is not writable, or if the written
        content is not a valid library.
    """
    with _replacing(Path(path), source=None) as h5:
        yield h5


@contextlib.contextmanager
def atomic_hdf5(path: str | os.PathLike[str]) -> Iterator[h5py.File]:
    """Like :func:`atomic_write` for any HDF5 file (e.g. a simulation run): no library check."""
    with _replacing(Path(path), source=None, validate=False) as h5:
        yield h5


@contextlib.contextmanager
def atomic_update(path: str | os.PathLike[str]) -> Iterator[h5py.File]:
    """Like :func:`atomic_write`, but the yielded file starts as a copy of the library at ``path``.

    Raises
    ------
    LibraryError
        If the existing library is refused by ``read_library``, or as :func:`atomic_write`.
    """
    target = Path(path)
    read_library(target)
    with _replacing(target, source=target) as h5:
        yield h5


def write_root(
    f: h5py.File,
    *,
    mu: float,
    vehicle_hash: str,
    config_hash: str,
    configs: Mapping[str, str],
    vehicle: Mapping[str, Any],
) -> None:
    """Write the root attributes, the ``<kind>_yaml`` config texts and ``/vehicle``.

    Also sets ``schema_version``, ``mplib_version`` and ``created_utc`` (now, UTC) and creates
    an empty ``/trims`` group if there is none. ``<kind>_yaml`` attributes of kinds absent from
    ``configs`` are removed.

    Parameters
    ----------
    f
        File opened by :func:`atomic_write` or :func:`atomic_update`.
    mu
        Road friction coefficient the library is built for [-].
    vehicle_hash, config_hash
        Hex SHA-256 strings (see :func:`~mplib.library.schema.config_hash`).
    configs
        Config kind (lower-case identifier, e.g. ``"vehicle"``) -> resolved YAML text.
    vehicle
        Flat vehicle parameters: str, bool, int, float or 1-D sequence of floats.
    """
    where = _display(f)
    values = {
        schema.ATTR_SCHEMA_VERSION: schema.SCHEMA_VERSION,
        schema.ATTR_MPLIB_VERSION: __version__,
        schema.ATTR_CREATED_UTC: datetime.now(UTC).isoformat(timespec="seconds"),
        schema.ATTR_MU: mu,
        schema.ATTR_VEHICLE_HASH: vehicle_hash,
        schema.ATTR_CONFIG_HASH: config_hash,
    }
    root = {
        key: schema.conform_scalar(f"{where}: root attribute {key!r}", values[key], kind)
        for key, kind in schema.ROOT_ATTRS.items()
    }
    for kind, text in configs.items():
        if not isinstance(kind, str) or _CONFIG_KIND.fullmatch(kind) is None:
            raise LibraryError(
                f"{where}: config kind must be a lower-case identifier such as 'vehicle', "
                f"found {kind!r}"
            )
        key = kind + schema.YAML_SUFFIX
        root[key] = schema.conform_scalar(f"{where}: root attribute {key!r}", text, str)
    vehicle_attrs = {key: _attr_value(f"{where}: /vehicle", key, v) for key, v in vehicle.items()}

    for key in list(f.attrs):
        if key.endswith(schema.YAML_SUFFIX) and key not in root:
            del f.attrs[key]
    for key, value in root.items():
        f.attrs[key] = _attr_value(where, key, value)
    group = _replace_group(f, schema.GROUP_VEHICLE)
    for key, value in vehicle_attrs.items():
        group.attrs[key] = value
    _require_group(where, f, schema.GROUP_TRIMS)


def write_trim(f: h5py.File, record: TrimRecord) -> None:
    """Write ``record`` to ``/trims/<record.name>``, replacing a trim of the same name.

    Raises
    ------
    LibraryError
        On a wrong shape or type of a field, or an ``extra`` key clashing with a standard one.
    """
    datasets = {
        schema.TRIM_BODY_STATE: record.body_state,
        schema.TRIM_INPUT: record.input,
        schema.TRIM_EIGENVALUES: record.eigenvalues,
    }
    attrs = {
        schema.TRIM_STABLE: record.stable,
        schema.TRIM_RESIDUAL: record.residual,
        schema.TRIM_PAPER_ID: record.paper_id,
        schema.TRIM_UNITS: record.units,
    }
    _write_record(
        f,
        schema.GROUP_TRIMS,
        record.name,
        datasets=datasets,
        dataset_specs=schema.TRIM_DATASETS,
        attrs=attrs,
        attr_specs=schema.TRIM_ATTRS,
        extra=record.extra,
    )


def write_maneuver(f: h5py.File, record: ManeuverRecord) -> None:
    """Write ``record`` to ``/maneuvers/<record.name>``, replacing a maneuver of the same name.

    Its ``from_trim`` and ``to_trim`` must name trims of the file when the file is committed.

    Raises
    ------
    LibraryError
        On a wrong shape or type of a field, or an ``extra`` key clashing with a standard one.
    """
    datasets = {
        schema.MAN_T: record.t,
        schema.MAN_STATE: record.state,
        schema.MAN_INPUT: record.input,
        schema.MAN_DISPLACEMENT: record.displacement,
        schema.MAN_FEEDBACK_GAIN: record.feedback_gain,
    }
    attrs = maneuver_attrs(record)
    t = np.asarray(record.t)
    _write_record(
        f,
        schema.GROUP_MANEUVERS,
        record.name,
        datasets=datasets,
        dataset_specs=schema.MANEUVER_DATASETS,
        attrs=attrs,
        attr_specs=schema.MANEUVER_ATTRS,
        extra=record.extra,
        n=t.shape[0] if t.ndim == 1 else None,
    )


def write_group_dict(
    f: h5py.File, group_path: str, attrs: Mapping[str, Any], datasets: Mapping[str, Any]
) -> None:
    """Write a generic group (e.g. ``/clothoid``, ``/value_functions/<scenario>``), replacing it.

    Parameters
    ----------
    f
        File opened by :func:`atomic_write` or :func:`atomic_update`.
    group_path
        Absolute group path; missing parent groups are created.
    attrs
        Attribute name -> str, bool, int, float or 1-D sequence of floats.
    datasets
        Dataset name (``"sub/name"`` creates a subgroup) -> array of numbers, bools or strings.
    """
    where = f"{_display(f)}: {group_path}"
    parts = [part for part in group_path.split("/") if part]
    if not group_path.startswith("/") or not parts:
        raise LibraryError(
            f"{where}: expected an absolute group path such as /clothoid, found {group_path!r}"
        )
    attr_values = {key: _attr_value(where, key, value) for key, value in attrs.items()}
    arrays = {key: _dataset_value(f"{where}/{key}", value) for key, value in datasets.items()}
    parent = f
    for part in parts[:-1]:
        parent = _require_group(where, parent, part)
    group = _replace_group(parent, parts[-1])
    for key, value in attr_values.items():
        group.attrs[key] = value
    for key, array in arrays.items():
        group.create_dataset(key, data=array)


def _write_record(
    f: h5py.File,
    parent_key: str,
    name: str,
    *,
    datasets: dict[str, Any],
    dataset_specs: dict[str, tuple[tuple[int | str, ...], type]],
    attrs: dict[str, Any],
    attr_specs: dict[str, type],
    extra: Mapping[str, Any],
    n: int | None = None,
) -> None:
    """Validate everything first, then replace ``/<parent_key>/<name>`` with the record.

    ``n`` is the value of the symbolic dimension ``N`` in ``dataset_specs``.
    """
    where = f"{_display(f)}: /{parent_key}/{name}"
    if not isinstance(name, str) or not name or "/" in name or name == ".":
        raise LibraryError(f"{where}: expected a non-empty name without '/', found {name!r}")
    arrays = {
        key: schema.conform_array(f"{where}/{key}", datasets[key], shape, dtype, n)
        for key, (shape, dtype) in dataset_specs.items()
    }
    attr_values = {
        key: _attr_value(
            where, key, schema.conform_scalar(f"{where}: attribute {key!r}", attrs[key], kind)
        )
        for key, kind in attr_specs.items()
    }
    clashes = sorted(extra.keys() & (arrays.keys() | attr_values.keys()))
    if clashes:
        raise LibraryError(f"{where}: extra keys {clashes} clash with standard keys")
    for key, value in extra.items():
        if isinstance(value, np.ndarray):
            arrays[key] = _dataset_value(f"{where}/{key}", value)
        else:
            attr_values[key] = _attr_value(where, key, value)

    group = _replace_group(_require_group(where, f, parent_key), name)
    for key, array in arrays.items():
        group.create_dataset(key, data=array)
    for key, value in attr_values.items():
        group.attrs[key] = value


def _attr_value(where: str, key: str, value: Any) -> Any:
    """``value`` as an HDF5 attribute value: str, numpy bool/int64/float64, or 1-D float64."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool | np.bool_):
        return np.bool_(value)
    try:
        if isinstance(value, int | np.integer):
            return np.int64(value)
        if isinstance(value, float | np.floating):
            return np.float64(value)
        if isinstance(value, list | tuple | np.ndarray):
            array = np.asarray(value, dtype=np.float64)
            if array.ndim == 1:
                return array
    except (TypeError, ValueError, OverflowError):
        pass
    raise LibraryError(
        f"{where}: attribute {key!r} must be a str, bool, int, float or 1-D list of floats, "
        f"found {type(value).__name__} {schema.short_repr(value)}"
    )


def _dataset_value(where: str, value: Any) -> np.ndarray:
    """``value`` as an array h5py can store: numbers and bools as is, strings as UTF-8."""
    array = np.asarray(value)
    if array.dtype.kind == "U":
        return array.astype(h5py.string_dtype())
    if array.dtype.kind not in "biufc":
        raise LibraryError(
            f"{where} must be an array of numbers, bools or strings, found dtype {array.dtype}"
        )
    return array


def _require_group(where: str, parent: h5py.Group, key: str) -> h5py.Group:
    """``parent[key]``, created (tracking creation order) if absent; it must be a group."""
    if key not in parent:
        return parent.create_group(key, track_order=True)
    group = parent[key]
    if not isinstance(group, h5py.Group):
        raise LibraryError(f"{where}: {group.name} must be a group, found a dataset")
    return group


def _replace_group(parent: h5py.Group, key: str) -> h5py.Group:
    """A new empty group ``parent[key]`` (tracking creation order), deleting any old one."""
    if key in parent:
        del parent[key]
    return parent.create_group(key, track_order=True)


def _display(f: h5py.File) -> str:
    """The path ``f`` will be installed at (its temp-file name decoded), for error messages."""
    temp = Path(f.filename)
    match = _TEMP_NAME.fullmatch(temp.name)
    return str(temp if match is None else temp.with_name(match["name"]))


@contextlib.contextmanager
def _replacing(target: Path, source: Path | None, validate: bool = True
               ) -> Iterator[h5py.File]:
    """Yield a temp HDF5 file (a copy of ``source`` if given) that replaces ``target`` at exit."""
    if target.is_dir():
        raise LibraryError(f"{target}: expected a library file path, found a folder")
    temp = _create_temp(target)
    try:
        if source is None:
            h5 = h5py.File(temp, "w", track_order=True)
        else:
            shutil.copyfile(source, temp)
            shutil.copymode(source, temp)
            h5 = h5py.File(temp, "r+")
    except OSError as exc:
        temp.unlink(missing_ok=True)
        raise LibraryError(
            f"{target}: cannot prepare temp file {temp.name} ({_one_line(exc)})"
        ) from exc
    try:
        yield h5
    except BaseException:
        _discard(h5, temp)
        raise
    try:
        h5.close()
        if validate:
            _validate(temp, target)
        _fsync(temp)
        os.replace(temp, target)
    except OSError as exc:
        _discard(h5, temp)
        raise LibraryError(f"{target}: cannot install the library ({_one_line(exc)})") from exc
    except LibraryError:
        _discard(h5, temp)
        raise
    with contextlib.suppress(OSError):
        _fsync(target.parent)


def _discard(h5: h5py.File, temp: Path) -> None:
    """Close ``h5`` whatever its state and delete its temp file."""
    with contextlib.suppress(Exception):
        h5.close()
    temp.unlink(missing_ok=True)


def _create_temp(target: Path) -> Path:
    """Create an empty ``.<name>.<random>.tmp`` next to ``target`` (mode 0o666 minus umask)."""
    folder = target.parent
    temp = folder / f".{target.name}.{secrets.token_hex(8)}.tmp"
    try:
        os.close(os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except FileNotFoundError:
        raise LibraryError(f"{target}: cannot write, folder {folder} does not exist") from None
    except NotADirectoryError:
        raise LibraryError(f"{target}: cannot write, {folder} is not a folder") from None
    except PermissionError:
        raise LibraryError(f"{target}: cannot write, folder {folder} is not writable") from None
    except OSError as exc:
        raise LibraryError(f"{target}: cannot write in {folder} ({_one_line(exc)})") from None
    return temp


def _validate(temp: Path, target: Path) -> None:
    """Refuse to install ``temp`` unless ``read_library`` accepts it."""
    try:
        read_library(temp)
    except LibraryError as exc:
        message = str(exc).replace(str(temp), str(target))
        raise LibraryError(f"{message} (not installed)") from None


def _fsync(path: Path) -> None:
    """Flush the file or folder ``path`` to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _one_line(exc: BaseException) -> str:
    """``str(exc)`` with all whitespace runs collapsed to single spaces."""
    return " ".join(str(exc).split())
