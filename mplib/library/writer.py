"""Write library files atomically: a temp file in the target's folder replaces the target.

A library on disk is therefore always either the previous complete file or the new one,
and the new one is only installed if :func:`~mplib.library.reader.read_library` accepts it.
Writers of one file take turns through an advisory lock next to it, never replace a file
that holds more than they write unless told to (``overwrite``), and follow symbolic links
to the file they name.
"""

import contextlib
import glob
import json
import logging
import os
import re
import shutil
import stat
from collections.abc import Callable, Iterable, Iterator, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import h5py
import numpy as np
from filelock import FileLock, Timeout

from mplib import __version__, interrupts
from mplib.errors import LibraryError, WriteRefused
from mplib.files import fsync, new_temp
from mplib.library import schema
from mplib.library.content import primitives_hash
from mplib.library.index import INDEX_FORMAT, MAX_INDEX_BYTES
from mplib.library.reader import (
    ManeuverRecord,
    TrimRecord,
    file_identity,
    maneuver_attrs,
    read_library,
    read_value_function_file,
    stale_value_function_files,
    value_function_files,
)
from mplib.resources import is_shipped

_TEMP_NAME = re.compile(r"\.(?P<name>.+)\.[0-9a-f]{16}\.tmp")
_NAME = re.compile(r"[A-Za-z0-9_-]+")
_CONFIG_KIND = re.compile(r"[a-z][a-z0-9_]*")


_PRIMITIVES_CHANGED = ("its trims or maneuvers changed while this command ran (another "
                       "process rewrote them); nothing was written, run it again")

LOCK_TIMEOUT_S = float(os.environ.get("MPLIB_LOCK_TIMEOUT_S", "600"))
"""How long a writer waits for another writer's lock on the same library [s]."""

log = logging.getLogger("mplib")

_GROUPS_BEYOND_TRIMS = (schema.GROUP_MANEUVERS, schema.GROUP_CLOTHOID,
                        schema.GROUP_VALUE_FUNCTIONS)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], *, overwrite: bool = False,
                 inputs: Iterable[str | os.PathLike[str]] = ()) -> Iterator[h5py.File]:
    """Yield a new, empty writable HDF5 file that replaces ``path`` on normal exit.

    The file is a temp file ``.<name>.<random>.tmp`` in the folder of ``path`` (of its
    target, if ``path`` is a symbolic link). On normal exit it is closed, validated with
    ``read_library``, fsync'ed and moved over the target with ``os.replace``, under an
    advisory lock ``.<name>.lock``. On any exception, Ctrl-C included, the temp file is
    deleted and the exception propagates, leaving a previous file untouched.

    Unless ``overwrite`` is true, an existing file is only replaced if it is a library that
    holds nothing but trims (which is what a new library holds); a library with maneuvers,
    clothoid data or value functions (inside or beside it), a run log, any other file, and
    any of ``inputs`` are refused. Anything that is not a regular file is always refused.
    Once a library is replaced, the value-function files beside it solved from other
    primitives than the new library's are deleted; the others stay valid and are kept.

    Raises
    ------
    WriteRefused
        If the existing file may not be replaced (see above).
    LibraryError
        If the folder does not exist or is not writable, or if the written content is not
        a valid library.
    """
    with _replacing(Path(path), source=None, kind="library", overwrite=overwrite,
                    inputs=inputs) as h5:
        yield h5


@contextlib.contextmanager
def atomic_hdf5(path: str | os.PathLike[str], *, kind: str = "run", overwrite: bool = False,
                inputs: Iterable[str | os.PathLike[str]] = ()) -> Iterator[h5py.File]:
    """Like :func:`atomic_write` for another HDF5 file kind (``"run"``: a simulation run log).

    An existing file is replaced only if it is of the same ``kind`` (or empty) and not one
    of ``inputs``, unless ``overwrite`` is true; no library check is made.
    """
    with _replacing(Path(path), source=None, kind=kind, overwrite=overwrite,
                    inputs=inputs) as h5:
        yield h5


@contextlib.contextmanager
def atomic_update(path: str | os.PathLike[str], *,
                  expect_primitives: str | None = None) -> Iterator[h5py.File]:
    """Like :func:`atomic_write`, but the yielded file starts as a copy of the library at ``path``.

    The copy is taken under the library's lock, so two updates of one library (two
    ``solve-dp`` runs, say) never lose each other's writes. ``expect_primitives`` is the
    :func:`~mplib.library.content.primitives_hash` the new content was computed from: if
    the library's primitives changed in the meantime, nothing is written.

    Raises
    ------
    LibraryError
        If the existing library is refused by ``read_library``, has changed primitives, or
        as :func:`atomic_write`.
    """
    with _replacing(Path(path), source=Path(path), kind="library", overwrite=True,
                    expect_primitives=expect_primitives) as h5:
        yield h5


@contextlib.contextmanager
def atomic_value_function(library: str | os.PathLike[str], scenario: str, *,
                          expect_primitives: str,
                          identity: tuple[int, ...] | None = None) -> Iterator[h5py.File]:
    """Yield a new HDF5 file that becomes the value-function file of ``scenario`` beside
    ``library`` (:func:`~mplib.library.schema.value_function_file`) on normal exit; the
    library itself is neither copied nor changed.

    The file is a temp file in the folder ``<name>.vf`` (made if missing), with its root
    attributes written; the caller writes ``/value_functions/<scenario>`` into it. At exit
    it is closed, read back and checked, fsync'ed and renamed over the scenario's previous
    file, all under the library's lock ``.<name>.lock`` (the one every writer of the
    library takes). On any exception, Ctrl-C included, the temp file is deleted and the
    previous file is left as it was.

    ``expect_primitives`` is the :func:`~mplib.library.content.primitives_hash` the value
    function was solved from: if the library's primitives changed meanwhile, nothing is
    written. ``identity`` (:attr:`~mplib.library.reader.Library.identity` of the library
    read to solve it) spares reading the library again when the file is still that one.

    Raises
    ------
    LibraryError
        The library is missing, not a library, shipped, has changed primitives, or the
        folder cannot be written.
    """
    target = Path(os.path.realpath(library))
    if is_shipped(target):
        raise WriteRefused(f"{library}: is shipped with mplib and never written; write to a "
                           "file of your own (mplib init DIR makes editable copies)")
    if not _NAME.fullmatch(scenario):
        raise LibraryError(f"{library}: scenario name {scenario!r} cannot name a value-function "
                           "file (letters, digits, '_' and '-' only)")
    folder = schema.value_function_folder(target)
    final = schema.value_function_file(target, scenario)
    with _locked(target):
        if identity is None or not target.is_file() or file_identity(target) != identity:
            if primitives_hash(read_library(target, value_functions=())) != expect_primitives:
                raise LibraryError(f"{target}: {_PRIMITIVES_CHANGED}")
        made = not folder.exists()
        try:
            folder.mkdir(exist_ok=True)
        except FileExistsError:
            raise LibraryError(f"{folder}: expected the folder of the value functions of "
                               f"{target.name}, found a file (move it away); nothing was "
                               "written") from None
        except OSError as exc:
            raise _folder_error(folder, exc) from None
        _remove_stale_temps(final)
        temp = _create_temp(final)
        h5 = None
        try:
            try:
                h5 = h5py.File(temp, "w", track_order=True)
                h5.attrs[schema.ATTR_FORMAT] = schema.VF_FILE_FORMAT
                h5.attrs[schema.ATTR_SCHEMA_VERSION] = schema.SCHEMA_VERSION
                h5.attrs[schema.ATTR_MPLIB_VERSION] = __version__
                h5.attrs[schema.ATTR_CREATED_UTC] = datetime.now(UTC).isoformat(
                    timespec="seconds")
                h5.attrs[schema.ATTR_LIBRARY] = target.name
                yield h5
                h5.close()
            except OSError as exc:  # e.g. the disk is full
                raise LibraryError(f"{final}: cannot write ({_one_line(exc)}); nothing was "
                                   "written") from None
            try:
                read_value_function_file(temp, scenario)
            except LibraryError as exc:
                raise LibraryError(f"{str(exc).replace(str(temp), str(final))} (not "
                                   "installed)") from None
            interrupts.check()
            fsync(temp)
            with interrupts.deferred():
                os.replace(temp, final)
                interrupts.record_written(final)
        except OSError as exc:
            raise LibraryError(f"{final}: cannot install the new file ({_one_line(exc)}); "
                               "nothing was written") from None
        finally:
            _discard(h5, temp)
            if made and not final.exists():  # a failed first write leaves no empty folder
                with contextlib.suppress(OSError):
                    folder.rmdir()
    with contextlib.suppress(OSError):
        fsync(folder)


def drop_value_function_files(library: str | os.PathLike[str], scenarios: Iterable[str]
                              ) -> list[str]:
    """Delete the value-function files of ``scenarios`` beside ``library`` (under its lock);
    returns the scenarios whose file was deleted."""
    target = Path(os.path.realpath(library))
    with _locked(target):
        return _drop_files(target, scenarios)


def _drop_files(target: Path, scenarios: Iterable[str]) -> list[str]:
    """:func:`drop_value_function_files` for a caller that holds the lock."""
    held = value_function_files(target)
    dropped = []
    for name in scenarios:
        if name in held:
            try:
                held[name].unlink()
            except OSError as exc:
                raise LibraryError(f"{held[name]}: cannot delete it ({_one_line(exc)})") from None
            dropped.append(name)
    return dropped


def atomic_text(path: str | os.PathLike[str], text: str, *, kind: str,
                replaceable: Callable[[Path], bool], overwrite: bool = False,
                inputs: Iterable[str | os.PathLike[str]] = (), own: str | None = None,
                forceable: bool = True) -> Path:
    """Write the UTF-8 ``text`` to ``path`` atomically (temp file, fsync, ``os.replace``)
    under the advisory lock ``.<name>.lock``; returns the file written.

    An existing file is replaced only if ``replaceable(path)`` says it is a file of this
    ``kind`` (e.g. an earlier output of the same command). ``overwrite`` (``--force``) also
    replaces another file of ``own``, the :func:`file_kind` written (``"picture"``, say);
    with ``own`` None (a plain text), any file that is not of one of mplib's kinds (a
    library, a run log, a family index, a picture). An input of the command, a shipped file
    and what is not a regular file are always refused. ``forceable`` false: the command has
    no ``--force`` for this file, so no refusal suggests it.

    Raises
    ------
    WriteRefused, LibraryError
    """
    return atomic_bytes(path, text.encode("utf-8"), kind=kind, replaceable=replaceable,
                        overwrite=overwrite, inputs=inputs, own=own, forceable=forceable)


def atomic_bytes(path: str | os.PathLike[str], data: bytes, *, kind: str,
                 replaceable: Callable[[Path], bool], overwrite: bool = False,
                 inputs: Iterable[str | os.PathLike[str]] = (), own: str | None = None,
                 forceable: bool = True) -> Path:
    """:func:`atomic_text` for any content (a picture, say)."""
    path = Path(path)
    target = Path(os.path.realpath(path)) if path.is_symlink() else path

    def check(force: bool) -> None:
        check_file_replaceable(path, kind=kind, replaceable=replaceable, overwrite=force,
                               inputs=inputs, own=own, forceable=forceable)

    check(overwrite)
    with _locked(target):
        _remove_stale_temps(target)
        temp = _create_temp(target)
        try:
            try:
                temp.write_bytes(data)
                fsync(temp)
            except OSError as exc:
                raise LibraryError(f"{target}: cannot write ({_one_line(exc)}); nothing was "
                                   "written") from None
            interrupts.check()
            with interrupts.deferred():
                check(overwrite)
                os.replace(temp, target)
                interrupts.record_written(target)
        finally:
            with contextlib.suppress(OSError):
                temp.unlink(missing_ok=True)
    with contextlib.suppress(OSError):
        fsync(target.parent)
    return target


def check_file_replaceable(path: str | os.PathLike[str], *, kind: str,
                           replaceable: Callable[[Path], bool], overwrite: bool = False,
                           inputs: Iterable[str | os.PathLike[str]] = (),
                           own: str | None = None, forceable: bool = True) -> None:
    """Refuse to replace ``path`` where :func:`atomic_text` would (a missing file is fine).

    Raises
    ------
    WriteRefused
    """
    path = Path(path)
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    if is_shipped(target):
        raise WriteRefused(f"{path}: is shipped with mplib and never written; write to a "
                           "file of your own")
    if not target.exists():
        return
    if not stat.S_ISREG(target.stat().st_mode):
        raise WriteRefused(f"{path}: not a regular file; refusing to replace it")
    _refuse_an_input(path, inputs)
    if not target.stat().st_size or replaceable(target):
        return
    found = file_kind(target)
    if found != own and (own is not None or found in _MPLIB_KINDS):
        what = _KIND_TEXT[found] if found in _MPLIB_KINDS else "a file of another kind"
        raise WriteRefused(f"{path}: exists and is {what}, not {kind}; refusing to replace "
                           f"it (--force replaces only a file of the same kind; "
                           f"{ANOTHER_OUT})")
    if not overwrite:
        hint = "use --force to replace it" if forceable else ANOTHER_OUT
        raise WriteRefused(f"{path}: exists and is not {kind}; refusing to replace it "
                           f"({hint})")


def file_kind(path: Path) -> str:
    """What an existing file holds: ``library``, ``run``, ``hdf5`` (another HDF5 file),
    ``index`` (a family's index.json), ``picture`` (a PNG), ``empty`` or ``other``."""
    if path.stat().st_size == 0:
        return "empty"
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
        if head.startswith(_PNG_SIGNATURE):
            return "picture"
        if head.lstrip().startswith(b"{") and is_index_file(path):
            return "index"
        if not h5py.is_hdf5(path):
            return "other"
        with h5py.File(path, "r") as h5:
            if h5.attrs.get("format") == "mplib-run":
                return "run"
            if h5.attrs.get(schema.ATTR_FORMAT) == schema.VF_FILE_FORMAT:
                return "value_function"
            return "library" if schema.ATTR_SCHEMA_VERSION in h5.attrs else "hdf5"
    except OSError:
        return "other"


def is_index_file(path: Path) -> bool:
    """Whether ``path`` is a family index written by ``mplib build`` (its ``format`` key)."""
    try:
        if path.stat().st_size > MAX_INDEX_BYTES:
            return False
        data = json.loads(path.read_bytes())
    except (OSError, ValueError, RecursionError):
        return False
    return isinstance(data, dict) and data.get("format") == INDEX_FORMAT


def _library_groups(path: Path) -> list[str]:
    """The non-empty groups beyond /trims of the library at ``path`` (``/value_functions``
    also for value-function files beside it)."""
    try:
        with h5py.File(path, "r") as h5:
            groups = [g for g in _GROUPS_BEYOND_TRIMS
                      if g in h5 and (not isinstance(h5[g], h5py.Group) or len(h5[g]))]
    except OSError:
        return []
    with contextlib.suppress(LibraryError):
        if value_function_files(path) and schema.GROUP_VALUE_FUNCTIONS not in groups:
            groups.append(schema.GROUP_VALUE_FUNCTIONS)
    return groups


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

_KIND_TEXT = {"library": "an mplib library", "run": "an mplib run log", "empty": "empty",
              "hdf5": "an HDF5 file that is not an mplib library", "other": "not an HDF5 file",
              "index": "a family index", "picture": "a PNG picture",
              "value_function": "an mplib value-function file"}

_MPLIB_KINDS = ("library", "run", "hdf5", "index", "picture", "value_function")
"""Kinds that ``--force`` never replaces with a file of another kind (a text writer's
``--force`` replaces other text files)."""

ANOTHER_OUT = "choose another output file"
"""The hint of a refusal that ``--force`` would not lift."""


def check_replaceable(path: Path, *, kind: str, overwrite: bool = False,
                      inputs: Iterable[str | os.PathLike[str]] = ()) -> None:
    """Refuse to replace ``path`` with a new file of ``kind`` where that could lose data.

    See :func:`atomic_write` for the rules; a missing file is always fine.

    Raises
    ------
    WriteRefused
    """
    if is_shipped(path):
        raise WriteRefused(f"{path}: is shipped with mplib and never written; write to a "
                           "file of your own (mplib init DIR makes editable copies)")
    if not path.exists():
        if not path.parent.is_dir():   # refused before the work, not after it
            gone = path.parent.exists()
            raise _folder_error(path, NotADirectoryError() if gone else FileNotFoundError())
        return
    st = path.stat()
    if stat.S_ISDIR(st.st_mode):
        raise WriteRefused(f"{path}: expected a file path, found a folder")
    if not stat.S_ISREG(st.st_mode):
        raise WriteRefused(f"{path}: not a regular file (a device, pipe or socket); "
                           "refusing to replace it")
    _refuse_an_input(path, inputs)
    found = file_kind(path)
    if found not in ("empty", kind):
        raise WriteRefused(f"{path}: exists and is {_KIND_TEXT[found]}, not "
                           f"{_KIND_TEXT[kind]}; refusing to replace it (--force replaces only "
                           f"a file of the same kind; {ANOTHER_OUT})")
    if overwrite:
        return
    force = " (use --force to replace it)"
    if found == "library":
        more = _library_groups(path)
        if more:
            raise WriteRefused(f"{path}: the library holds {', '.join('/' + g for g in more)}, "
                               f"which a new library would not keep; refusing to replace "
                               f"it{force}")


def _refuse_an_input(path: Path, inputs: Iterable[str | os.PathLike[str]]) -> None:
    """An input of the command is never its output, ``--force`` or not."""
    for item in inputs:
        same = False
        with contextlib.suppress(OSError):
            same = os.path.samefile(path, item)
        if same:
            raise WriteRefused(f"{path}: is an input of this command; refusing to write over "
                               f"it ({ANOTHER_OUT})")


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


def write_library(
    path: str | os.PathLike[str],
    *,
    mu: float,
    vehicle_hash: str,
    configs: Mapping[str, str],
    vehicle: Mapping[str, Any],
    trims: Iterable[TrimRecord],
    maneuvers: Iterable[ManeuverRecord] = (),
    clothoid: Mapping[str, Mapping[str, Any]] | None = None,
    overwrite: bool = False,
    inputs: Iterable[str | os.PathLike[str]] = (),
) -> None:
    """Write a new library file (atomically, see :func:`atomic_write`): the root (its
    ``config_hash`` taken over ``configs`` in the order of their kinds), the trims, the
    maneuvers and ``/clothoid`` (``{"attrs", "datasets"}``, if given).

    ``mplib trims`` writes a library of trims only; ``mplib build`` a family's member with
    all of it. ``overwrite`` and ``inputs`` are :func:`atomic_write`'s.

    Raises
    ------
    LibraryError, WriteRefused
        As :func:`atomic_write` and the ``write_*`` functions.
    """
    with atomic_write(path, overwrite=overwrite, inputs=inputs) as f:
        write_root(f, mu=mu, vehicle_hash=vehicle_hash,
                   config_hash=schema.config_hash([configs[k] for k in sorted(configs)]),
                   configs=configs, vehicle=vehicle)
        for trim in trims:
            write_trim(f, trim)
        for maneuver in maneuvers:
            write_maneuver(f, maneuver)
        if clothoid is not None:
            write_group_dict(f, "/clothoid", **clothoid)


def _write_record(
    f: h5py.File,
    parent_key: str,
    name: str,
    *,
    datasets: dict[str, Any],
    dataset_specs: Mapping[str, tuple[tuple[int | str, ...], type]],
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
def _replacing(path: Path, source: Path | None, kind: str, overwrite: bool,
               inputs: Iterable[str | os.PathLike[str]] = (),
               expect_primitives: str | None = None) -> Iterator[h5py.File]:
    """Yield a temp HDF5 file (a copy of ``source`` if given) that replaces ``path`` at exit."""
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    check_replaceable(target, kind=kind, overwrite=overwrite, inputs=inputs)
    with _locked(target):
        _remove_stale_temps(target)
        if source is not None:  # its value functions: those inside by _validate below
            read_library(target, value_functions=())
        temp = _create_temp(target)
        h5 = None
        try:
            try:
                if source is None:
                    h5 = h5py.File(temp, "w", track_order=True)
                else:
                    shutil.copyfile(target, temp)
                    shutil.copymode(target, temp)
                    h5 = h5py.File(temp, "r+")
            except OSError as exc:
                raise LibraryError(
                    f"{target}: cannot prepare temp file {temp.name} ({_one_line(exc)}); "
                    "nothing was written") from None
            try:
                yield h5
                h5.close()
            except OSError as exc:  # e.g. the disk is full
                raise LibraryError(f"{target}: cannot write ({_one_line(exc)}); nothing was "
                                   "written") from None
            primitives = _validate(temp, target, expect_primitives) if kind == "library" else ""
            interrupts.check()
            fsync(temp)
            with interrupts.deferred():
                # re-checked under the lock: a file created meanwhile is not replaced blindly
                check_replaceable(target, kind=kind, overwrite=overwrite or source is not None)
                os.replace(temp, target)
                interrupts.record_written(target)
                if kind == "library" and source is None:
                    # a new library (check_replaceable let it replace one that had value
                    # functions beside it only if told to): those of other primitives go
                    _drop_files(target, stale_value_function_files(target, primitives))
        except OSError as exc:
            raise LibraryError(f"{target}: cannot install the new file ({_one_line(exc)}); "
                               "nothing was written") from None
        finally:
            _discard(h5, temp)
    with contextlib.suppress(OSError):
        fsync(target.parent)


@contextlib.contextmanager
def _locked(target: Path) -> Iterator[None]:
    """Hold the advisory lock ``.<name>.lock`` next to ``target``, waiting for other writers.

    A :class:`filelock.FileLock` (``flock`` on POSIX, ``msvcrt`` on Windows). The lock file
    stays after the lock is released: deleting it would let a waiter that still holds it
    open and a newcomer that creates a new one both believe they hold the lock.
    """
    folder = target.parent
    if not folder.is_dir():  # checked here: some filelock versions create missing folders
        missing = FileNotFoundError() if not folder.exists() else NotADirectoryError()
        raise _folder_error(target, missing)
    lock = FileLock(folder / f".{target.name}.lock")
    try:
        try:
            lock.acquire(timeout=0)
        except Timeout:
            log.warning("%s: another mplib process is writing it; waiting up to %.0f s for "
                        "its lock", target, LOCK_TIMEOUT_S)
            lock.acquire(timeout=LOCK_TIMEOUT_S)
    except Timeout:
        raise LibraryError(f"{target}: timed out after {LOCK_TIMEOUT_S:.0f} s waiting for the "
                           f"lock .{target.name}.lock of another writer; nothing was "
                           "written") from None
    except OSError as exc:
        raise _folder_error(target, exc) from None
    try:
        yield
    finally:
        lock.release()


def _remove_stale_temps(target: Path) -> None:
    """Delete temp files of ``target`` left by a killed writer (we hold the lock, so no live
    writer owns one)."""
    for temp in target.parent.glob(f".{glob.escape(target.name)}.*.tmp"):
        match = _TEMP_NAME.fullmatch(temp.name)
        if match is None or match["name"] != target.name:
            continue
        with contextlib.suppress(OSError):
            temp.unlink()
            log.warning("%s: removed the stale temp file %s left by an interrupted run",
                        target, temp.name)


def _discard(h5: h5py.File | None, temp: Path) -> None:
    """Close ``h5`` whatever its state and delete its temp file (if it is still there)."""
    if h5 is not None:
        with contextlib.suppress(Exception):
            h5.close()
    with contextlib.suppress(OSError):
        temp.unlink(missing_ok=True)


def _folder_error(target: Path, exc: OSError) -> LibraryError:
    folder = target.parent
    if isinstance(exc, FileNotFoundError):
        return LibraryError(f"{target}: cannot write, folder {folder} does not exist")
    if isinstance(exc, NotADirectoryError):
        return LibraryError(f"{target}: cannot write, {folder} is not a folder")
    if isinstance(exc, PermissionError):
        return LibraryError(f"{target}: cannot write, folder {folder} is not writable")
    return LibraryError(f"{target}: cannot write in {folder} ({_one_line(exc)})")


def _create_temp(target: Path) -> Path:
    """:func:`mplib.files.new_temp`, a folder that refuses it said in one line."""
    try:
        return new_temp(target)
    except OSError as exc:
        raise _folder_error(target, exc) from None


def _validate(temp: Path, target: Path, expect_primitives: str | None) -> str:
    """Refuse to install ``temp`` unless ``read_library`` accepts it (and, if given, its
    primitives are still those the new content was computed from); returns its
    :func:`~mplib.library.content.primitives_hash`."""
    try:
        lib = read_library(temp)
    except LibraryError as exc:
        message = str(exc).replace(str(temp), str(target))
        raise LibraryError(f"{message} (not installed)") from None
    primitives = primitives_hash(lib)
    if expect_primitives is not None and primitives != expect_primitives:
        raise LibraryError(f"{target}: {_PRIMITIVES_CHANGED}")
    return primitives


def _one_line(exc: BaseException) -> str:
    """The system's words for an OSError's errno (HDF5 buries it in a long message), else
    ``str(exc)`` with all whitespace runs collapsed to single spaces."""
    code = getattr(exc, "errno", None)
    if code is None:
        found = re.search(r"errno = (\d+)", str(exc))
        code = int(found[1]) if found else None
    if code:
        return f"[Errno {code}] {os.strerror(code)}"
    return " ".join(str(exc).split())
