"""Names, shapes and version rules of the HDF5 library file (see ``docs/library-format.md``).

Everything here is a contract shared by the reader and the writer: renaming a
constant changes the file format and requires a new :data:`SCHEMA_VERSION`.
"""

import hashlib
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mplib.errors import LibraryError, short_repr

SCHEMA_VERSION = "1.1.0"
"""Semantic version of the layout described in this module (MAJOR.MINOR.PATCH).

1.1.0 stores each value function in a file of its own beside the library
(:func:`value_function_file`); 1.0.0 only held them in the library, where 1.1 still reads
them (docs/library-format.md#value-function-files-beside-the-library-schema-11)."""

# --- root attributes ---------------------------------------------------------------------------
ATTR_SCHEMA_VERSION = "schema_version"
ATTR_MPLIB_VERSION = "mplib_version"
ATTR_CREATED_UTC = "created_utc"
ATTR_MU = "mu"
ATTR_VEHICLE_HASH = "vehicle_hash"
ATTR_CONFIG_HASH = "config_hash"
YAML_SUFFIX = "_yaml"
"""A root attribute ``<kind>_yaml`` holds the resolved YAML text of config ``<kind>``."""

ROOT_ATTRS: dict[str, type] = {
    ATTR_SCHEMA_VERSION: str,
    ATTR_MPLIB_VERSION: str,
    ATTR_CREATED_UTC: str,
    ATTR_MU: float,
    ATTR_VEHICLE_HASH: str,
    ATTR_CONFIG_HASH: str,
}
"""Required root attributes and their Python type."""

# --- groups ------------------------------------------------------------------------------------
GROUP_VEHICLE = "vehicle"
GROUP_TRIMS = "trims"
GROUP_MANEUVERS = "maneuvers"
GROUP_CLOTHOID = "clothoid"
GROUP_VALUE_FUNCTIONS = "value_functions"

# --- /trims/<name> -----------------------------------------------------------------------------
TRIM_BODY_STATE = "body_state"
TRIM_INPUT = "input"
TRIM_EIGENVALUES = "eigenvalues"
TRIM_STABLE = "stable"
TRIM_RESIDUAL = "residual"
TRIM_PAPER_ID = "paper_id"
TRIM_UNITS = "units"

TRIM_DATASETS: dict[str, tuple[tuple[int, ...], type]] = {
    TRIM_BODY_STATE: ((3,), np.float64),
    TRIM_INPUT: ((2,), np.float64),
    TRIM_EIGENVALUES: ((3,), np.complex128),
}
"""Required trim datasets: name -> (shape, dtype)."""

TRIM_ATTRS: dict[str, type] = {
    TRIM_STABLE: bool,
    TRIM_RESIDUAL: float,
    TRIM_PAPER_ID: str,
    TRIM_UNITS: str,
}
"""Required trim attributes and their Python type."""

DEFAULT_TRIM_UNITS = "body_state: [m/s, m/s, rad/s]; input: [rad, -]; eigenvalues: [1/s]"

# --- /maneuvers/<name> -------------------------------------------------------------------------
MAN_T = "t"
MAN_STATE = "state"
MAN_INPUT = "input"
MAN_DISPLACEMENT = "displacement"
MAN_FEEDBACK_GAIN = "feedback_gain"
MAN_FROM = "from"
MAN_TO = "to"
MAN_DURATION = "duration"
MAN_ALPHA_MAX = "alpha_max"
MAN_PAPER_ID = "paper_id"
MAN_LANDING_ERROR = "landing_error"
MAN_STATUS = "status"
MAN_ITERATIONS = "iterations"

N = "N"
"""Symbolic first dimension of maneuver datasets: the number of time samples, ``len(t)``."""

MANEUVER_DATASETS: dict[str, tuple[tuple[int | str, ...], type]] = {
    MAN_T: ((N,), np.float64),
    MAN_STATE: ((N, 6), np.float64),
    MAN_INPUT: ((N, 2), np.float64),
    MAN_DISPLACEMENT: ((3,), np.float64),
    MAN_FEEDBACK_GAIN: ((N, 2, 6), np.float64),
}
"""Required maneuver datasets: name -> (shape with symbolic ``N``, dtype)."""

MANEUVER_ATTRS: dict[str, type] = {
    MAN_FROM: str,
    MAN_TO: str,
    MAN_DURATION: float,
    MAN_ALPHA_MAX: float,
    MAN_PAPER_ID: str,
    MAN_LANDING_ERROR: float,
    MAN_STATUS: str,
    MAN_ITERATIONS: int,
}
"""Required maneuver attributes and their Python type."""

# --- generic groups (/clothoid, /value_functions/<scenario>) -----------------------------------
KEY_ATTRS = "attrs"
KEY_DATASETS = "datasets"


@dataclass(frozen=True)
class GroupSpec:
    """What a generic group must hold for the planner, the simulator and the CLI.

    Shapes name their sizes by symbols (``"nx"``): every dataset using a symbol must agree.
    Members not listed are kept as they are.
    """

    attrs: dict[str, type]
    """Scalar attributes and their Python type."""
    list_attrs: tuple[str, ...] = ()
    """Attributes holding a (possibly empty) list of numbers."""
    json_attrs: tuple[str, ...] = ()
    """String attributes holding a JSON object."""
    datasets: dict[str, tuple[int | str, ...]] = field(default_factory=dict)
    """Numeric datasets (path in the group) and their shapes."""
    together: dict[str, tuple[int | str, ...]] = field(default_factory=dict)
    """Optional numeric datasets that are present all together or not at all."""


CLOTHOID = GroupSpec(
    attrs={"k_lateral": float, "a_min": float, "a_max": float, "L_min": float, "L_max": float},
    datasets={"a_grid": ("n_a",), "L_grid": ("n_L",), "k_sample_speeds": ("S",),
              "alpha_lateral_accels": ("A",), "alpha_front": ("S", "A")},
)
"""``/clothoid`` (see docs/library-format.md)."""

VF_TRIMS = "trims"
"""Attribute of a value function: its trims, comma-separated; ``n_trims`` counts them."""

VF_FIELDS = ("road_clearance", "obstacle_distance", "lateral_offset", "ref_cos", "ref_sin")
"""The rasters ``fields/<name>`` of a value function (``mplib.planning.fields.NAMES``)."""

VF_FORMAT = "format_version"
"""Attribute of a value function: the layout of its arrays (absent: 1)."""
VF_FORMAT_VERSION = 2
"""The value-function layout this mplib reads: J and best_action on the indexed (drivable)
columns, (n_trims, n_columns, npsi), with the (nx, ny) map ``columns``. Format 1 held them
over the whole grid box, (n_trims, nx, ny, npsi)."""

VF_FOLDER_SUFFIX = ".vf"
"""The folder beside a library ``<name>`` that holds its value-function files: ``<name>.vf``."""
VF_FILE_FORMAT = "mplib-value-function"
"""Root attribute ``format`` of a value-function file."""
ATTR_FORMAT = "format"
ATTR_LIBRARY = "library"
"""Root attribute of a value-function file: the file name of the library it belongs to."""


def value_function_folder(library: str | os.PathLike[str]) -> Path:
    """The folder of the value-function files of ``library``, ``<name>.vf`` beside it (beside
    the file a symbolic link names, where the writers write)."""
    target = Path(os.path.realpath(library))
    return target.with_name(target.name + VF_FOLDER_SUFFIX)


def value_function_file(library: str | os.PathLike[str], scenario: str) -> Path:
    """The file of the value function of ``scenario``: ``<name>.vf/<scenario>.h5``, holding
    the group ``/value_functions/<scenario>`` as a library would."""
    return value_function_folder(library) / f"{scenario}.h5"


_J = ("n_trims", "n_columns", "npsi")
VALUE_FUNCTION = GroupSpec(
    attrs={"scenario_hash": str, "mu": float, VF_TRIMS: str, "reference_speed": float,
           "footprint_radius": float, "min_reachable_weight": float, VF_FORMAT: int},
    list_attrs=("coast_times", "clothoid_offsets", "clothoid_lengths"),
    json_attrs=("action_labels", "weights", "target", "start"),
    datasets={"x": ("nx",), "y": ("ny",), "psi": ("npsi",), "columns": ("nx", "ny"),
              "J": _J, "best_action": _J,
              "footprint_offsets": ("n",), "fields/origin": (2,), "fields/step": (1,),
              **{f"fields/{name}": ("Nx", "Ny") for name in VF_FIELDS}},
    together={"J_static": _J, "best_action_static": _J,
              "fields/obstacle_distance_static": ("Nx", "Ny")},
)
"""``/value_functions/<scenario>`` (see docs/library-format.md)."""

_VERSION_RE = re.compile(r"(\d+)\.(\d+)\.(\d+)(?:[-+][0-9A-Za-z.+-]*)?")


def parse_version(text: str) -> tuple[int, int, int]:
    """Split a semantic version ``"MAJOR.MINOR.PATCH"`` (optional ``-pre``/``+build``).

    Raises
    ------
    ValueError
        If ``text`` is not a semantic version.
    """
    match = _VERSION_RE.fullmatch(text)
    if match is None:
        raise ValueError(f"not a semantic version: {text!r}")
    major, minor, patch = (int(part) for part in match.groups())
    return major, minor, patch


def check_schema_version(where: str, text: str) -> None:
    """Accept ``text`` if its MAJOR equals that of :data:`SCHEMA_VERSION`.

    Newer MINOR/PATCH versions only add optional content and are accepted.

    Raises
    ------
    LibraryError
        If ``text`` is unparseable or of another MAJOR version; the message starts with ``where``.
    """
    ours = parse_version(SCHEMA_VERSION)[0]
    try:
        major = parse_version(text)[0]
    except ValueError:
        raise LibraryError(
            f"{where}: schema_version {text!r} is not a semantic version "
            f"(expected MAJOR.MINOR.PATCH such as {SCHEMA_VERSION})"
        ) from None
    if major != ours:
        raise LibraryError(
            f"{where}: schema_version {text} is not supported by this mplib (expects {ours}.x.y)"
        )


def conform_array(
    where: str, value: object, shape: tuple[int | str, ...], dtype: type, n: int | None
) -> np.ndarray:
    """Return ``value`` as a C-contiguous array of ``dtype`` after checking its shape.

    Parameters
    ----------
    where
        Prefix of error messages naming file and dataset, e.g. ``"lib.h5: /trims/q4/input"``.
    value
        Array-like of real numbers (complex numbers too if ``dtype`` is complex).
    shape
        Expected shape; a :data:`N` entry must equal ``n``.
    dtype
        Target dtype (``np.float64`` or ``np.complex128``).
    n
        Value of :data:`N`, or ``None`` if ``shape`` has no :data:`N`.

    Raises
    ------
    LibraryError
        On a non-numeric dtype or a shape mismatch (naming expected and found shape).
    """
    array = np.asarray(value)
    allowed = "iufc" if np.dtype(dtype).kind == "c" else "iuf"
    if array.dtype.kind not in allowed:
        raise LibraryError(
            f"{where} must hold {np.dtype(dtype).name} numbers, found dtype {array.dtype}"
        )
    check_shape(where, array.shape, shape, {} if n is None else {N: n}, {N: "len(t)"})
    return np.ascontiguousarray(array, dtype=dtype)


def check_shape(where: str, found: tuple[int, ...], shape: tuple[int | str, ...],
                sizes: dict[str, int], meaning: dict[str, str] | None = None) -> None:
    """Check the shape ``found`` against ``shape``, whose str entries are symbolic sizes.

    A symbol in ``sizes`` must have that size; one not yet in it takes the size found and is
    added to ``sizes`` (so the next shape using it must agree).

    Raises
    ------
    LibraryError
        On a mismatch, naming ``where``, both shapes and the sizes of the symbols (with their
        ``meaning``, e.g. ``N = len(t) = 11``).
    """
    bound = dict(sizes)
    ok = len(found) == len(shape)
    for dim, want in zip(found, shape, strict=False):
        ok = ok and (bound.setdefault(want, dim) if isinstance(want, str) else want) == dim
    if not ok:
        meaning = meaning or {}
        known = [s for s in dict.fromkeys(shape) if isinstance(s, str) and s in sizes]
        given = ", ".join(" = ".join([s, *([meaning[s]] if s in meaning else []), str(sizes[s])])
                          for s in known)
        raise LibraryError(f"{where} has shape {tuple(found)}, expected {_shape_text(shape)}"
                           + (f" with {given}" if given else ""))
    sizes.update(bound)


def _shape_text(shape: tuple[int | str, ...]) -> str:
    """Format a shape with symbolic entries, e.g. ``(N, 6)``."""
    inner = ", ".join(str(dim) for dim in shape)
    return f"({inner},)" if len(shape) == 1 else f"({inner})"


def config_hash(texts: Iterable[str]) -> str:
    """Hex SHA-256 of config texts, each UTF-8 encoded and followed by a NUL byte.

    The NUL separator (a character YAML never contains) makes ``["ab", "c"]`` and
    ``["a", "bc"]`` hash differently. The order of ``texts`` matters.
    """
    digest = hashlib.sha256()
    for text in texts:
        digest.update(text.encode("utf-8"))
        digest.update(b"\0")
    return digest.hexdigest()


def conform_scalar(where: str, value: object, kind: type) -> object:
    """Return ``value`` as the Python type ``kind`` (str, float, int or bool) if it is one.

    Integers are accepted as floats; booleans are never accepted as numbers.

    Raises
    ------
    LibraryError
        If ``value`` is of another type; the message names ``where``, expected and found type.
    """
    is_bool = isinstance(value, bool | np.bool_)
    if kind is bool and is_bool:
        return bool(value)
    if kind is str and isinstance(value, str):
        return value
    if kind is int and isinstance(value, int | np.integer) and not is_bool:
        return int(value)
    if kind is float and isinstance(value, int | float | np.integer | np.floating) and not is_bool:
        return float(value)
    article = "an" if kind.__name__[0] in "aeiou" else "a"
    raise LibraryError(
        f"{where} must be {article} {kind.__name__}, "
        f"found {type(value).__name__} {short_repr(value)}"
    )
