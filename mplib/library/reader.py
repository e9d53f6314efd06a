"""Load and validate a library file (numpy and h5py only: this is the light runtime's loader)."""

import json
import os
import re
from collections.abc import Collection
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, overload

import h5py
import numpy as np

from mplib.errors import LibraryError
from mplib.jsonable import jsonable
from mplib.library import schema


@dataclass(frozen=True, eq=False)
class TrimRecord:
    """A trim: a steady-state operating point of the body dynamics, stored in ``/trims/<name>``.

    Attributes
    ----------
    name : str
        Trim name (the HDF5 group name), e.g. ``"q4"``.
    body_state : numpy.ndarray, shape (3,), float64
        ``[ẋ, ẏ, ψ̇]``: body-frame longitudinal and lateral velocity [m/s, m/s], yaw rate [rad/s].
    input : numpy.ndarray, shape (2,), float64
        ``[δ_f, σ_r]``: front steering angle [rad], rear longitudinal slip ratio [-].
    eigenvalues : numpy.ndarray, shape (3,), complex128
        Eigenvalues of the body-dynamics Jacobian at the trim [1/s].
    stable : bool
        Whether the trim is asymptotically stable (decided by the trim stage).
    residual : float
        Euclidean norm of the body-dynamics right-hand side at the trim [mixed: m/s², rad/s²].
    paper_id : str
        Identifier of the matching trim in the reference paper (e.g. ``"q4"``), ``""`` if none.
    units : str
        Human-readable units of the datasets.
    extra : dict
        Optional further content: numpy arrays are datasets, other values attributes
        (e.g. ``sideslip_rad``, ``front_slip_angle_rad``, ``rear_slip_angle_rad`` [rad]).

    Records are compared field by field (``==`` is identity); arrays read from a file are
    read-only.
    """

    name: str
    body_state: np.ndarray
    input: np.ndarray
    eigenvalues: np.ndarray
    stable: bool
    residual: float
    paper_id: str = ""
    units: str = schema.DEFAULT_TRIM_UNITS
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class ManeuverRecord:
    """A maneuver: a finite-time transition between two trims, stored in ``/maneuvers/<name>``.

    Attributes
    ----------
    name : str
        Maneuver name (the HDF5 group name).
    t : numpy.ndarray, shape (N,), float64
        Sample times from the start of the maneuver [s].
    state : numpy.ndarray, shape (N, 6), float64
        ``[X, Y, ψ, ẋ, ẏ, ψ̇]`` per sample: world position [m, m], heading [rad],
        body-frame velocities [m/s, m/s], yaw rate [rad/s].
    input : numpy.ndarray, shape (N, 2), float64
        ``[δ_f, σ_r]`` per sample: front steering angle [rad], rear slip ratio [-].
    displacement : numpy.ndarray, shape (3,), float64
        ``[ΔX, ΔY, Δψ]``: pose change from the first to the last sample [m, m, rad].
    feedback_gain : numpy.ndarray, shape (N, 2, 6), float64
        Time-varying gain ``K(t)`` mapping the full-state error to an input correction.
    from_trim, to_trim : str
        Names of the start and end trims (keys of :attr:`Library.trims`).
    duration : float
        Maneuver duration [s].
    alpha_max : float
        Tyre slip-angle bound the maneuver was solved with [rad].
    paper_id : str
        Identifier of the matching maneuver in the reference paper, ``""`` if none.
    landing_error : float
        Distance of the final body state from the target trim (solver-defined norm).
    status : str
        Solver status text, e.g. ``"Solve_Succeeded"``.
    iterations : int
        Number of solver iterations.
    extra : dict
        Optional further content: numpy arrays are datasets, other values attributes.
    """

    name: str
    t: np.ndarray
    state: np.ndarray
    input: np.ndarray
    displacement: np.ndarray
    feedback_gain: np.ndarray
    from_trim: str
    to_trim: str
    duration: float
    alpha_max: float
    paper_id: str
    landing_error: float
    status: str
    iterations: int
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Library:
    """The content of a library file, as returned by :func:`read_library`.

    Attributes
    ----------
    path : pathlib.Path
        File the library was read from.
    schema_version, mplib_version : str
        Semantic versions of the file layout and of the mplib that wrote it.
    created_utc : str
        ISO-8601 creation time in UTC.
    mu : float
        Road friction coefficient the library was built for [-].
    vehicle_hash, config_hash : str
        Hex SHA-256 identifying the vehicle parameters and all resolved config texts.
    configs : dict[str, str]
        Config kind (e.g. ``"vehicle"``, ``"trims"``) -> resolved YAML text.
    vehicle : dict
        Vehicle parameters: str, int, float, bool or list of float.
    trims : dict[str, TrimRecord]
    maneuvers : dict[str, ManeuverRecord]
    clothoid : dict or None
        ``{"attrs": {...}, "datasets": {...}}`` of ``/clothoid``, ``None`` if absent.
    value_functions : dict[str, dict]
        Scenario -> ``{"attrs": {...}, "datasets": {...}}`` of ``/value_functions/<scenario>``:
        every one the library has, or those asked of :func:`read_library`.
    value_function_names : tuple of str
        Every scenario the library has a value function for, read or not: those in the file,
        then those in files of their own beside it
        (:func:`~mplib.library.schema.value_function_file`).
    value_function_files : dict[str, pathlib.Path]
        Scenario -> the file its value function is read from: its own file beside the
        library if there is one (it supersedes one in the library), else the library.
    identity : tuple of int, optional
        The library file's (device, inode, size, mtime in ns) when it was read: a writer
        that finds it unchanged knows the file holds what was read.
    """

    path: Path
    schema_version: str
    mplib_version: str
    created_utc: str
    mu: float
    vehicle_hash: str
    config_hash: str
    configs: dict[str, str]
    vehicle: dict[str, Any]
    trims: dict[str, TrimRecord]
    maneuvers: dict[str, ManeuverRecord]
    clothoid: dict[str, dict[str, Any]] | None
    value_functions: dict[str, dict[str, dict[str, Any]]]
    value_function_names: tuple[str, ...] = ()
    value_function_files: dict[str, Path] = field(default_factory=dict)
    identity: tuple[int, ...] | None = None

    def summary(self) -> dict[str, Any]:
        """Everything but the large arrays, as a ``json.dumps``-able dict.

        Arrays of trims become lists of floats, complex eigenvalues ``[re, im]`` pairs,
        non-finite floats ``None``; maneuver time series and generic datasets are
        described by ``{"shape": [...], "dtype": "..."}``.
        """
        return jsonable(
            {
                "path": str(self.path),
                schema.ATTR_SCHEMA_VERSION: self.schema_version,
                schema.ATTR_MPLIB_VERSION: self.mplib_version,
                schema.ATTR_CREATED_UTC: self.created_utc,
                schema.ATTR_MU: self.mu,
                schema.ATTR_VEHICLE_HASH: self.vehicle_hash,
                schema.ATTR_CONFIG_HASH: self.config_hash,
                "configs": self.configs,
                schema.GROUP_VEHICLE: self.vehicle,
                schema.GROUP_TRIMS: {name: _trim_summary(r) for name, r in self.trims.items()},
                schema.GROUP_MANEUVERS: {
                    name: _maneuver_summary(r) for name, r in self.maneuvers.items()
                },
                schema.GROUP_CLOTHOID: None if self.clothoid is None else _described(self.clothoid),
                schema.GROUP_VALUE_FUNCTIONS: {
                    name: _described(group) for name, group in self.value_functions.items()
                },
                "value_function_files": {name: str(path) for name, path
                                         in self.value_function_files.items()},
            }
        )


def read_library(path: str | os.PathLike[str], *,
                 value_functions: Collection[str] | None = None) -> Library:
    """Read and validate the library file at ``path``.

    ``value_functions``: the scenarios whose value functions to read (None: all). A
    library that serves many scenarios has one value function each; the planner and
    solve-dp need one or none, and reading the others costs time with every one stored.
    The names of all are in :attr:`Library.value_function_names` either way.

    A value function is read from its own file beside the library
    (:func:`~mplib.library.schema.value_function_file`, written by ``solve-dp`` since
    schema 1.1) if there is one, else from the library's ``/value_functions`` (1.0).

    Raises
    ------
    LibraryError
        If the file is missing, unreadable, not HDF5, corrupted, of an unsupported schema
        MAJOR version, or lacks a required attribute/dataset (or has one of the wrong shape);
        the same for a value-function file that is read.
    """
    file = Path(path)
    if not file.is_file():
        raise LibraryError(
            f"{file}: expected a library file, found a folder"
            if file.is_dir()
            else f"{file}: library file not found"
        )
    identity = file_identity(file)
    try:
        if not h5py.is_hdf5(file):
            raise LibraryError(f"{file}: not an HDF5 file (expected an mplib library)")
        with h5py.File(file, "r") as h5:
            lib = _read(file, h5, value_functions)
    except PermissionError:
        raise LibraryError(f"{file}: cannot read the library file (permission denied)") from None
    except (OSError, RuntimeError, KeyError) as exc:
        message = " ".join(str(exc).split())
        raise LibraryError(f"{file}: corrupted or truncated HDF5 file ({message})") from exc
    own = value_function_files(file)
    read = {name: read_value_function_file(own[name], name)
            for name in own if value_functions is None or name in value_functions}
    names = lib.value_function_names + tuple(n for n in own if n not in lib.value_functions
                                             and n not in lib.value_function_names)
    return replace(lib, value_functions={**lib.value_functions, **read},
                   value_function_names=names, identity=identity,
                   value_function_files={**dict.fromkeys(lib.value_function_names, file), **own})


def file_identity(path: Path) -> tuple[int, ...]:
    """(device, inode, size, mtime in ns) of the file ``path``: every mplib writer replaces a
    library by renaming a new file over it, which gives it a new inode."""
    st = path.stat()
    return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns


def value_function_files(library: Path) -> dict[str, Path]:
    """Scenario -> file of the value-function files beside ``library``, in name order.

    Raises
    ------
    LibraryError
        The folder's name is taken by something that is not a folder, or cannot be listed.
    """
    folder = schema.value_function_folder(library)
    if not folder.exists():
        return {}
    if not folder.is_dir():
        raise LibraryError(f"{folder}: expected the folder of the value functions of "
                           f"{library.name}, found a file (move it away)")
    try:
        found = sorted(folder.glob("*.h5"))
    except OSError as exc:
        raise LibraryError(f"{folder}: cannot list the value functions ({exc.strerror})") from None
    return {p.stem: p for p in found if _NAME.fullmatch(p.stem) and p.is_file()}


_NAME = re.compile(r"[A-Za-z0-9_-]+")
"""A scenario name (:data:`mplib.resources.NAME`)."""


def read_value_function_file(path: Path, scenario: str) -> dict[str, dict[str, Any]]:
    """The checked ``/value_functions/<scenario>`` of the value-function file ``path``.

    Raises
    ------
    LibraryError
        The file is not a value-function file of ``scenario``, or its group is malformed.
    """
    try:
        with h5py.File(path, "r") as h5:
            return _read_value_function(path, _value_function_group(path, h5, scenario))
    except PermissionError:
        raise LibraryError(f"{path}: cannot read the value function (permission denied)") from None
    except (OSError, RuntimeError, KeyError) as exc:
        message = " ".join(str(exc).split())
        raise LibraryError(f"{path}: corrupted or truncated HDF5 file ({message})") from exc


def value_function_attrs(library: Path, scenario: str) -> dict[str, Any] | None:
    """The attributes of the value function of ``scenario`` that :func:`read_library` would
    read (its own file first, then the library's group), without its arrays; None if the
    library has none. An unreadable file counts as none."""
    for path in (schema.value_function_file(library, scenario), library):
        try:
            with h5py.File(path, "r") as h5:
                if path == library:
                    group = h5.get(f"{schema.GROUP_VALUE_FUNCTIONS}/{scenario}")
                    if not isinstance(group, h5py.Group):
                        return None
                else:
                    group = _value_function_group(path, h5, scenario)
                return _attributes(group)
        except (OSError, LibraryError):
            continue
    return None


def stale_value_function_files(library: Path, primitives: str) -> list[str]:
    """The scenarios whose value-function files beside ``library`` were solved from other
    primitives than ``primitives`` (a :func:`~mplib.library.content.primitives_hash`)."""
    return [name for name in value_function_files(library)
            if (value_function_attrs(library, name) or {}).get("primitives_hash") != primitives]


def _value_function_group(path: Path, h5: h5py.File, scenario: str) -> h5py.Group:
    """The group ``/value_functions/<scenario>`` of an open value-function file, checked to
    be one (root ``format``, a supported ``schema_version``, no links)."""
    if _to_python(h5.attrs.get(schema.ATTR_FORMAT)) != schema.VF_FILE_FORMAT:
        raise LibraryError(f"{path}: not an mplib value-function file (root attribute "
                           f"format is not {schema.VF_FILE_FORMAT!r}); move it out of "
                           f"{path.parent.name}")
    schema.check_schema_version(str(path), _attr(path, h5, schema.ATTR_SCHEMA_VERSION, str))
    _check_links(path, h5)
    parent = _group(path, h5, schema.GROUP_VALUE_FUNCTIONS, required=True)
    _check_links(path, parent)
    group = _group(path, parent, scenario)
    if group is None or set(parent) != {scenario}:
        raise LibraryError(f"{path}: expected the one group /{schema.GROUP_VALUE_FUNCTIONS}/"
                           f"{scenario}, found {sorted(parent)}")
    return group


def library_of(h5: h5py.File) -> Library:
    """The :class:`Library` of an open file (one being written, say), validated as
    :func:`read_library` validates a file."""
    return _read(Path(h5.filename), h5, None)


def _read(file: Path, h5: h5py.File, wanted: Collection[str] | None) -> Library:
    """Validate the open file ``h5`` and build the :class:`Library`."""
    if schema.ATTR_SCHEMA_VERSION not in h5.attrs:
        raise LibraryError(f"{file}: missing root attribute schema_version (not an mplib library?)")
    version = _attr(file, h5, schema.ATTR_SCHEMA_VERSION, str)
    schema.check_schema_version(str(file), version)
    _check_links(file, h5)
    root = {key: _attr(file, h5, key, kind) for key, kind in schema.ROOT_ATTRS.items()}
    configs = {
        key.removesuffix(schema.YAML_SUFFIX): _attr(file, h5, key, str)
        for key in h5.attrs
        if key.endswith(schema.YAML_SUFFIX) and key != schema.YAML_SUFFIX
    }
    vehicle = _group(file, h5, schema.GROUP_VEHICLE, required=True)
    _check_links(file, vehicle)
    trims = {
        name: _read_trim(file, group)
        for name, group in _subgroups(file, _group(file, h5, schema.GROUP_TRIMS, required=True))
    }
    maneuvers = {
        name: _read_maneuver(file, group, trims)
        for name, group in _subgroups(file, _group(file, h5, schema.GROUP_MANEUVERS))
    }
    clothoid = _group(file, h5, schema.GROUP_CLOTHOID)
    if clothoid is not None:
        clothoid = _read_checked(file, clothoid, schema.CLOTHOID)
    stored = _subgroups(file, _group(file, h5, schema.GROUP_VALUE_FUNCTIONS))
    value_functions = {
        name: _read_value_function(file, group)
        for name, group in stored if wanted is None or name in wanted
    }
    return Library(
        path=file,
        schema_version=root[schema.ATTR_SCHEMA_VERSION],
        mplib_version=root[schema.ATTR_MPLIB_VERSION],
        created_utc=root[schema.ATTR_CREATED_UTC],
        mu=root[schema.ATTR_MU],
        vehicle_hash=root[schema.ATTR_VEHICLE_HASH],
        config_hash=root[schema.ATTR_CONFIG_HASH],
        configs=configs,
        vehicle=_attributes(vehicle),
        trims=trims,
        maneuvers=maneuvers,
        clothoid=clothoid,
        value_functions=value_functions,
        value_function_names=tuple(name for name, _ in stored),
    )


def _read_trim(file: Path, group: h5py.Group) -> TrimRecord:
    """Build a :class:`TrimRecord` from ``/trims/<name>``."""
    _check_links(file, group)
    arrays = {
        key: _dataset(file, group, key, shape, dtype, None)
        for key, (shape, dtype) in schema.TRIM_DATASETS.items()
    }
    attrs = {key: _attr(file, group, key, kind) for key, kind in schema.TRIM_ATTRS.items()}
    return TrimRecord(
        name=_basename(group),
        body_state=arrays[schema.TRIM_BODY_STATE],
        input=arrays[schema.TRIM_INPUT],
        eigenvalues=arrays[schema.TRIM_EIGENVALUES],
        stable=attrs[schema.TRIM_STABLE],
        residual=attrs[schema.TRIM_RESIDUAL],
        paper_id=attrs[schema.TRIM_PAPER_ID],
        units=attrs[schema.TRIM_UNITS],
        extra=_extra(file, group, schema.TRIM_DATASETS.keys() | schema.TRIM_ATTRS.keys()),
    )


def _read_maneuver(file: Path, group: h5py.Group, trims: dict[str, TrimRecord]) -> ManeuverRecord:
    """Build a :class:`ManeuverRecord` from ``/maneuvers/<name>``; its trims must exist."""
    _check_links(file, group)
    t = group.get(schema.MAN_T)
    n = t.shape[0] if isinstance(t, h5py.Dataset) and t.ndim == 1 else None
    arrays = {
        key: _dataset(file, group, key, shape, dtype, n)
        for key, (shape, dtype) in schema.MANEUVER_DATASETS.items()
    }
    attrs = {key: _attr(file, group, key, kind) for key, kind in schema.MANEUVER_ATTRS.items()}
    for key in (schema.MAN_FROM, schema.MAN_TO):
        if attrs[key] not in trims:
            raise LibraryError(
                f"{file}: attribute {key!r} of {group.name} names trim {attrs[key]!r}, "
                f"expected one of /{schema.GROUP_TRIMS}: {sorted(trims)}"
            )
    return ManeuverRecord(
        name=_basename(group),
        t=arrays[schema.MAN_T],
        state=arrays[schema.MAN_STATE],
        input=arrays[schema.MAN_INPUT],
        displacement=arrays[schema.MAN_DISPLACEMENT],
        feedback_gain=arrays[schema.MAN_FEEDBACK_GAIN],
        from_trim=attrs[schema.MAN_FROM],
        to_trim=attrs[schema.MAN_TO],
        duration=attrs[schema.MAN_DURATION],
        alpha_max=attrs[schema.MAN_ALPHA_MAX],
        paper_id=attrs[schema.MAN_PAPER_ID],
        landing_error=attrs[schema.MAN_LANDING_ERROR],
        status=attrs[schema.MAN_STATUS],
        iterations=attrs[schema.MAN_ITERATIONS],
        extra=_extra(file, group, schema.MANEUVER_DATASETS.keys() | schema.MANEUVER_ATTRS.keys()),
    )


@overload
def _group(file: Path, parent: h5py.Group, key: str, required: Literal[True]) -> h5py.Group: ...
@overload
def _group(file: Path, parent: h5py.Group, key: str, required: bool = False
           ) -> h5py.Group | None: ...
def _group(file: Path, parent: h5py.Group, key: str, required: bool = False) -> h5py.Group | None:
    """Return ``parent[key]`` if it is a group, ``None`` if absent and optional."""
    if key not in parent:
        if required:
            raise LibraryError(f"{file}: missing group /{key}")
        return None
    group = parent[key]
    if not isinstance(group, h5py.Group):
        raise LibraryError(f"{file}: {group.name} must be a group, found a dataset")
    return group


def _subgroups(file: Path, parent: h5py.Group | None) -> list[tuple[str, h5py.Group]]:
    """The ``(name, group)`` children of ``parent`` (all must be groups), in stored order."""
    if parent is None:
        return []
    _check_links(file, parent)
    children = list(parent.items())
    for _, child in children:
        if not isinstance(child, h5py.Group):
            raise LibraryError(f"{file}: {child.name} must be a group, found a dataset")
    return children


def _dataset(
    file: Path,
    group: h5py.Group,
    key: str,
    shape: tuple[int | str, ...],
    dtype: type,
    n: int | None,
) -> np.ndarray:
    """Read the required dataset ``group[key]`` as a read-only array of checked shape."""
    dsid = _open_dataset(group, key)
    array = None if dsid is None else _read_fast(dsid)
    if array is None:  # not a dataset, or not a plain array: h5py's own read says which
        obj = group.get(key)
        if not isinstance(obj, h5py.Dataset):
            what = "missing" if obj is None else "expected a dataset, found a group:"
            raise LibraryError(f"{file}: {what} dataset {group.name}/{key}")
        array, dsid = obj[()], obj.id
    name = h5py.h5i.get_name(dsid).decode("utf-8", errors="surrogateescape")
    array = schema.conform_array(f"{file}: {name}", array, shape, dtype, n)
    array.flags.writeable = False
    return array


def _attr(file: Path, obj: h5py.HLObject, key: str, kind: type) -> Any:
    """Read the required attribute ``key`` of ``obj`` as the Python type ``kind``."""
    try:
        value = _attribute(obj, key)
    except KeyError:
        raise LibraryError(f"{file}: missing attribute {key!r} of {obj.name}") from None
    return schema.conform_scalar(f"{file}: attribute {key!r} of {obj.name}",
                                 _to_python(value), kind)


def _extra(file: Path, group: h5py.Group, known: set[str]) -> dict[str, Any]:
    """Attributes (as Python values) and datasets (as arrays) of ``group`` not in ``known``."""
    # names first, values of the unknown ones only: every h5py access costs ~30 µs
    extra = {key: _to_python(_attribute(group, key)) for key in group.attrs if key not in known}
    for key in group:
        if key in known:
            continue
        dsid = _open_dataset(group, key)
        if dsid is None and not isinstance(group[key], h5py.Dataset):
            continue
        if key in extra:
            raise LibraryError(
                f"{file}: {group.name} has both an attribute and a dataset named {key!r}"
            )
        array = None if dsid is None else _read_fast(dsid)
        extra[key] = _read_array(group[key]) if array is None else array
    return extra


_MAX_NESTING = 16  # subgroups below /clothoid or a value function (which use 1)


def _check_links(file: Path, group: h5py.Group) -> None:
    """Refuse a soft or external link among the members of ``group``.

    A library holds hard links only: a soft link can loop (a reader following it never
    ends) and an external one reads another file. One low-level pass (~10 µs a group).
    """
    found: list[bytes] = []

    def visit(name: bytes, info: Any) -> bool | None:
        if info.type != h5py.h5l.TYPE_HARD:
            found.append(name)
            return True  # stops the iteration
        return None

    group.id.links.iterate(visit, info=True)
    if found:
        name = found[0].decode("utf-8", errors="replace")
        link = group.get(name, getlink=True)
        if isinstance(link, h5py.ExternalLink):
            what = f"an external link to {schema.short_repr(f'{link.filename}:{link.path}')}"
        elif isinstance(link, h5py.SoftLink):
            what = f"a soft link to {schema.short_repr(link.path)}"
        else:
            what = "a user-defined link"
        raise LibraryError(f"{file}: {group.name.rstrip('/')}/{name} is {what}; a library "
                           "holds no links (rewrite it without them)")


def _read_checked(file: Path, group: h5py.Group, spec: schema.GroupSpec
                  ) -> dict[str, dict[str, Any]]:
    """Read a generic group and check that it holds what ``spec`` requires."""
    content = _read_group_dict(file, group)
    attrs, datasets = content[schema.KEY_ATTRS], content[schema.KEY_DATASETS]

    def attr(key: str) -> Any:
        if key not in attrs:
            raise LibraryError(f"{file}: missing attribute {key!r} of {group.name}")
        return attrs[key]

    for key, kind in spec.attrs.items():
        schema.conform_scalar(f"{file}: attribute {key!r} of {group.name}", attr(key), kind)
    for key in spec.list_attrs:
        value = attr(key)
        if not isinstance(value, list) or any(
                isinstance(v, bool) or not isinstance(v, int | float) for v in value):
            raise LibraryError(f"{file}: attribute {key!r} of {group.name} must be a list of "
                               f"numbers, found {schema.short_repr(value)}")
    for key in spec.json_attrs:
        try:
            ok = isinstance(json.loads(attr(key)), dict)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise LibraryError(f"{file}: attribute {key!r} of {group.name} must be a JSON "
                               f"object, found {schema.short_repr(attrs[key])}")
    sizes = {}
    if schema.VF_TRIMS in spec.attrs:
        sizes["n_trims"] = len(str(attrs[schema.VF_TRIMS]).split(","))
    together = [key for key in spec.together if key in datasets]
    required = {**spec.datasets, **(spec.together if together else {})}
    for key, shape in required.items():
        if key not in datasets:
            extra = f" (stored with {together[0]})" if key in spec.together else ""
            raise LibraryError(f"{file}: missing dataset {group.name}/{key}{extra}")
        array = datasets[key]
        if array.dtype.kind not in "iuf":
            raise LibraryError(f"{file}: {group.name}/{key} must hold numbers, found dtype "
                               f"{array.dtype}")
        schema.check_shape(f"{file}: {group.name}/{key}", array.shape, shape, sizes)
    return content


def _read_value_function(file: Path, group: h5py.Group) -> dict[str, dict[str, Any]]:
    """``/value_functions/<scenario>``, checked. One in another layout than
    :data:`~mplib.library.schema.VF_FORMAT_VERSION` (format 1, over the grid's box, has no
    ``format_version``) comes back with its attributes only: the planner refuses it with
    "re-run mplib solve-dp", which replaces it."""
    try:
        version = _to_python(_attribute(group, schema.VF_FORMAT))
    except KeyError:
        version = 1
    if version != schema.VF_FORMAT_VERSION:
        return {schema.KEY_ATTRS: _attributes(group), schema.KEY_DATASETS: {}}
    content = _read_checked(file, group, schema.VALUE_FUNCTION)
    datasets = content[schema.KEY_DATASETS]
    columns, n = datasets["columns"], datasets["J"].shape[1]
    if (columns.dtype.kind not in "iu" or np.any(columns < -1)
            or not np.array_equal(columns[columns >= 0], np.arange(n))):
        raise LibraryError(f"{file}: {group.name}/columns must number the {n} columns of J "
                           "0, 1, … in row-major order and hold −1 elsewhere")
    return content


def _read_group_dict(file: Path, group: h5py.Group) -> dict[str, dict[str, Any]]:
    """``{"attrs": ..., "datasets": ...}`` of ``group``; nested datasets keyed ``"sub/name"``."""
    datasets: dict[str, np.ndarray] = {}
    seen: set[Any] = set()

    def collect(node: h5py.Group, prefix: str) -> None:
        if node.id in seen:  # a hard link back up the tree would never end
            raise LibraryError(f"{file}: {group.name}/{prefix} is a group linked twice "
                               "(a hard-link loop?); a library holds each group once")
        seen.add(node.id)
        if prefix.count("/") >= _MAX_NESTING:
            raise LibraryError(f"{file}: {group.name}/{prefix} is nested deeper than "
                               f"{_MAX_NESTING} groups")
        _check_links(file, node)
        for key, obj in node.items():
            if isinstance(obj, h5py.Dataset):
                datasets[prefix + key] = _read_array(obj)
            else:
                collect(obj, f"{prefix}{key}/")

    collect(group, "")
    return {
        schema.KEY_ATTRS: _attributes(group),
        schema.KEY_DATASETS: datasets,
    }


def _read_array(dataset: h5py.Dataset) -> np.ndarray:
    """A dataset as a read-only numpy array; strings become a ``str`` (``<U``) array."""
    array = _read_fast(dataset.id)
    if array is not None:
        return array
    if h5py.check_string_dtype(dataset.dtype) is not None:
        array = np.asarray(dataset.asstr()[()], dtype=str)
    else:
        array = np.asarray(dataset[()])
    array.flags.writeable = False
    return array


# --- the same reads with fewer h5py calls ---------------------------------------------------------
# h5py's high-level reads work out a value's numpy dtype and memory type from its HDF5 type on
# every call: about half of the ~80 µs an attribute and ~100 of the ~160 µs a dataset take, and
# a library of 138 maneuvers makes ~3000 attribute and ~1200 dataset reads. These read through
# h5py's low-level API with one dtype per distinct HDF5 type; what they do not cover (an empty
# or scalar dataset, strings in a dataset, array-typed elements) or fail on is read by h5py's
# own call, which also raises its errors. tests/unit/library/test_fast_reads.py holds them to
# h5py's values, dtypes and types on every attribute and dataset of the libraries.

_TYPES: list[tuple[Any, np.dtype, Any, Any]] = []
"""(HDF5 type, numpy dtype, memory type, ``h5py.check_string_dtype``) of each type read so far."""

_MAX_TYPES = 32  # a library has about 6 (f8, i8, bool, complex, str); a stranger file, more


def _type(tid: Any) -> tuple[np.dtype, Any, Any]:
    """The numpy dtype and memory type h5py reads ``tid`` with, and its string info (None if
    not a string); a type equal to one seen before (H5Tequal, ~1 µs) reuses its entry."""
    for known, dtype, mtype, string in _TYPES:
        if tid == known:
            return dtype, mtype, string
    dtype = tid.dtype
    entry = (dtype, h5py.h5t.py_create(dtype), h5py.check_string_dtype(dtype))
    if len(_TYPES) < _MAX_TYPES and not tid.committed():  # a committed type lives in its file
        _TYPES.append((tid, *entry))
    return entry


def _attribute(obj: h5py.HLObject, key: str) -> Any:
    """``obj.attrs[key]``, the value h5py gives (a numpy scalar, an array, a str for a
    variable-length string; KeyError if there is none)."""
    try:
        attr = h5py.h5a.open(obj.id, key.encode("utf-8"))  # KeyError if there is none
        shape = attr.shape
        dtype, mtype, string = _type(attr.get_type())
        if shape is None or dtype.subdtype is not None:  # h5py.Empty; array-typed elements
            return obj.attrs[key]
        array = np.zeros(shape, dtype=dtype)
        attr.read(array, mtype=mtype)
    except (OSError, RuntimeError, TypeError, ValueError):
        return obj.attrs[key]
    if string is not None and string.length is None:  # h5py decodes variable-length strings
        array = np.array([b.decode("utf-8", "surrogateescape") for b in array.flat],
                         dtype=dtype).reshape(array.shape)
    return array[()] if array.ndim == 0 else array


def _attributes(obj: h5py.HLObject) -> dict[str, Any]:
    """Every attribute of ``obj`` as a Python value (:func:`_to_python`), in stored order."""
    return {key: _to_python(_attribute(obj, key)) for key in obj.attrs}


def _open_dataset(group: h5py.Group, key: str) -> Any:
    """The low-level id of the dataset ``group[key]``, None if there is none or it is not a
    dataset."""
    try:
        return h5py.h5d.open(group.id, key.encode("utf-8"))
    except (KeyError, OSError, RuntimeError, TypeError, ValueError):
        return None


def _read_fast(dsid: Any) -> np.ndarray | None:
    """The dataset ``dsid`` as the read-only array ``dataset[()]`` gives, None where that is
    not a plain array of numbers (h5py's own read does the others)."""
    shape = dsid.shape
    dtype, mtype, string = _type(dsid.get_type())
    if not shape or 0 in shape or string is not None or dtype.subdtype is not None or (
            dtype.kind == "O"):
        return None
    array = np.empty(shape, dtype=dtype)
    dsid.read(h5py.h5s.ALL, h5py.h5s.ALL, array, mtype=mtype)
    array.flags.writeable = False
    return array


def _to_python(value: Any) -> Any:
    """An attribute value as a Python value: numpy scalars unwrapped, arrays as (nested) lists."""
    if isinstance(value, h5py.Empty):
        return None
    if isinstance(value, bytes | np.bytes_):
        return bytes(value).decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray):
        return _to_python(value[()]) if value.ndim == 0 else [_to_python(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _basename(group: h5py.Group) -> str:
    """Last component of a group's path."""
    return group.name.rsplit("/", 1)[-1]


def _trim_summary(record: TrimRecord) -> dict[str, Any]:
    """A trim's fields for :meth:`Library.summary`."""
    return {
        schema.TRIM_BODY_STATE: record.body_state,
        schema.TRIM_INPUT: record.input,
        schema.TRIM_EIGENVALUES: record.eigenvalues,
        schema.TRIM_STABLE: record.stable,
        schema.TRIM_RESIDUAL: record.residual,
        schema.TRIM_PAPER_ID: record.paper_id,
        schema.TRIM_UNITS: record.units,
        "extra": _described_values(record.extra),
    }


def maneuver_attrs(record: ManeuverRecord) -> dict[str, Any]:
    """The HDF5 attributes of ``/maneuvers/<name>`` for a record (schema key -> value)."""
    return {
        schema.MAN_FROM: record.from_trim,
        schema.MAN_TO: record.to_trim,
        schema.MAN_DURATION: record.duration,
        schema.MAN_ALPHA_MAX: record.alpha_max,
        schema.MAN_PAPER_ID: record.paper_id,
        schema.MAN_LANDING_ERROR: record.landing_error,
        schema.MAN_STATUS: record.status,
        schema.MAN_ITERATIONS: record.iterations,
    }


def _maneuver_summary(record: ManeuverRecord) -> dict[str, Any]:
    """A maneuver's scalars and displacement for :meth:`Library.summary`."""
    return {
        **maneuver_attrs(record),
        schema.MAN_DISPLACEMENT: record.displacement,
        "n_samples": len(record.t),
        "extra": _described_values(record.extra),
    }


def _described(group: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """A generic group dict with its datasets replaced by shape/dtype descriptions."""
    return {
        schema.KEY_ATTRS: group[schema.KEY_ATTRS],
        schema.KEY_DATASETS: _described_values(group[schema.KEY_DATASETS]),
    }


def _described_values(values: dict[str, Any]) -> dict[str, Any]:
    """``values`` with every numpy array replaced by ``{"shape": [...], "dtype": "..."}``."""
    return {
        key: {"shape": list(value.shape), "dtype": str(value.dtype)}
        if isinstance(value, np.ndarray)
        else value
        for key, value in values.items()
    }
