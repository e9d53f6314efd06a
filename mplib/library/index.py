"""A library family's ``index.json`` (written by ``mplib build``), read at run time.

``--library`` (and a scenario's ``library:``) may name an index: the member used is the one
with the highest μ not above the scenario's (conservative: its primitives ask less of the
road than the road gives). A μ below every member's is refused, naming both.

An index is a file a user receives and edits, so it is untrusted input: :func:`read_index`
validates it fully against a schema (:class:`_IndexModel`) and against its members before
any of them is used, and refuses, in one line, an index that is not a small regular file, a
member path that leads outside the index's folder (``..``, absolute, through a symbolic
link), a member that is missing or not an mplib library or whose μ or vehicle differ from
its entry, two members of one μ or one file, and a ``spec_hash`` that is not the hash of the
index's ``spec`` and the members' vehicle.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py

from mplib.errors import LibraryError, clip
from mplib.files import read_small_file
from mplib.library import schema
from mplib.resources import library_file

INDEX_SUFFIX = ".json"
"""A library argument ending in this names a family index, not a library file."""

INDEX_FORMAT = "mplib-family-index"
"""The ``format`` of an index: what marks it as written by ``mplib build``."""

MAX_INDEX_BYTES = 1 << 20
"""Largest index read [bytes] (1 MiB, the limit of a config file; an index of 10 members
with 100 maneuvers each is about 200 KiB)."""


@dataclass(frozen=True)
class FamilyIndex:
    """The content of an ``index.json``, member paths resolved against its folder."""

    path: Path
    spec_hash: str
    schema_version: str
    libraries: list[dict]

    def member_for(self, mu: float) -> dict:
        """The member with the highest μ not above ``mu``.

        Raises
        ------
        LibraryError
            ``mu`` is below every member's μ.
        """
        below = [m for m in self.libraries if m["mu"] <= mu + 1e-12]
        if not below:
            lowest = min(m["mu"] for m in self.libraries)
            raise LibraryError(f"{self.path}: the scenario's mu = {mu:g} is below every member "
                               f"of the family (lowest mu = {lowest:g}); build a member for it")
        return max(below, key=lambda m: m["mu"])


def is_family_index(path: str | Path) -> bool:
    return Path(path).suffix.lower() == INDEX_SUFFIX


def spec_hash(spec_yaml: str, vehicle_yaml: str) -> str:
    """The ``spec_hash`` of a family: hex sha256 of the resolved build spec and the resolved
    vehicle YAML (what the build depends on)."""
    return hashlib.sha256((spec_yaml + vehicle_yaml).encode("utf-8")).hexdigest()


def _models() -> Any:
    """The pydantic models of an index (pydantic is imported on the first read only)."""
    from typing import Annotated, Literal

    from pydantic import BaseModel, ConfigDict, Field, StrictFloat, StrictInt, StrictStr

    strict = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)
    Number = StrictFloat | StrictInt
    Name = Annotated[StrictStr, Field(min_length=1, max_length=256)]

    class _ManeuverModel(BaseModel):
        model_config = strict
        from_: Name = Field(alias="from")
        to: Name
        duration: Annotated[Number, Field(gt=0)]
        margin: Number | None = None
        utilisation_reached: Number | None = None
        search_time_s: Number | None = None

    class _MemberModel(BaseModel):
        model_config = strict
        path: Annotated[StrictStr, Field(min_length=1, max_length=4096)]
        mu: Annotated[Number, Field(gt=0, le=2)]
        vehicle: Name
        vehicle_hash: Annotated[StrictStr, Field(pattern=r"^[0-9a-f]{64}$")]
        speeds: list[Annotated[Number, Field(ge=0)]] = []  # 0: the trim at rest
        trims: list[Name] = []
        maneuvers: dict[Name, _ManeuverModel] = {}

    class _IndexModel(BaseModel):
        model_config = strict
        format: Literal[INDEX_FORMAT]  # type: ignore[valid-type]  # a constant mypy cannot see
        spec_hash: Annotated[StrictStr, Field(pattern=r"^[0-9a-f]{64}$")]
        schema_version: StrictStr
        spec: StrictStr
        libraries: Annotated[list[_MemberModel], Field(min_length=1)]

    return _IndexModel


def read_index(path: str | Path) -> FamilyIndex:
    """Read and check an ``index.json`` and its members (see the module docstring).

    Raises
    ------
    LibraryError
        Anything the module docstring lists, an unsupported schema version, or a file that
        is not an index at all (exit 2).
    """
    from pydantic import ValidationError

    path = Path(path)
    raw = read_small_file(path, MAX_INDEX_BYTES, what="a family index.json",
                          kind="a family index", error=LibraryError)
    try:
        data = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise LibraryError(f"{path}: not a family index (not UTF-8 text: byte "
                           f"0x{raw[exc.start]:02x} at offset {exc.start})") from None
    except (ValueError, RecursionError) as exc:
        raise LibraryError(f"{path}: not a family index (invalid JSON: "
                           f"{clip(str(exc), 120)})") from None
    if isinstance(data, dict) and "libraries" in data and "format" not in data:
        raise LibraryError(f"{path}: a family index without its format key (written by hand "
                           "or by an earlier mplib); rebuild it with mplib build SPEC --out "
                           "DIR (finished tasks are cached)")
    try:
        model = _models().model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(k) for k in first["loc"]) or "the document"
        more = f" (and {exc.error_count() - 1} more)" if exc.error_count() > 1 else ""
        raise LibraryError(f"{path}: not a valid family index: {where}: "
                           f"{clip(first['msg'], 120)}{more}") from None
    schema.check_schema_version(str(path), model.schema_version)
    folder = path.parent.resolve()
    members: list[dict[str, Any]] = []
    seen_mu: dict[int, float] = {}
    seen_file: dict[Path, int] = {}
    vehicle_yaml: str | None = None
    for i, m in enumerate(model.libraries):
        where = f"{path}: libraries[{i}]"
        file = _member_file(where, folder, m.path)
        if file in seen_file:
            raise LibraryError(f"{where}: {clip(repr(m.path), 80)} is also "
                               f"libraries[{seen_file[file]}]")
        duplicate = [j for j, mu in seen_mu.items() if math.isclose(mu, m.mu, abs_tol=1e-12)]
        if duplicate:
            raise LibraryError(f"{where}: mu = {m.mu:g} is also the mu of "
                               f"libraries[{duplicate[0]}]; a family has one member per mu")
        seen_file[file], seen_mu[i] = i, float(m.mu)
        yaml_text = _check_member(where, file, m)
        if vehicle_yaml is not None and yaml_text != vehicle_yaml:
            raise LibraryError(f"{where}: {clip(m.path, 80)} is built for another vehicle "
                               "than libraries[0]")
        vehicle_yaml = yaml_text
        entry = m.model_dump(by_alias=True)
        entry.update(path=file, mu=float(m.mu))
        members.append(entry)
    assert vehicle_yaml is not None  # the model has at least one member
    if spec_hash(model.spec, vehicle_yaml) != model.spec_hash:
        raise LibraryError(f"{path}: spec_hash does not match the index's spec and its "
                           "members' vehicle (the index was edited); rebuild it with mplib "
                           "build SPEC --out DIR (finished tasks are cached)")
    return FamilyIndex(path, model.spec_hash, model.schema_version, members)


def _member_file(where: str, folder: Path, text: str) -> Path:
    """The file of a member path: relative, and inside ``folder`` once every ``..`` and
    symbolic link is resolved."""
    given = Path(text)
    if given.is_absolute() or "\0" in text:
        raise LibraryError(f"{where}: path {clip(repr(text), 80)} must be relative to the "
                           "index's folder")
    try:
        file = (folder / given).resolve()
    except (OSError, RuntimeError) as exc:  # a symbolic-link loop, a name too long
        raise LibraryError(f"{where}: path {clip(repr(text), 80)} cannot be resolved "
                           f"({clip(str(exc), 80)})") from None
    if not file.is_relative_to(folder):
        raise LibraryError(f"{where}: path {clip(repr(text), 80)} leads outside the index's "
                           f"folder {folder}; refused")
    return file


def _check_member(where: str, file: Path, m) -> str:
    """Refuse a member that is not an mplib library of its entry's μ and vehicle; returns
    its vehicle YAML."""
    name = clip(m.path, 80)
    if not file.is_file():
        raise LibraryError(f"{where}: {name}: " + (
            "library file not found" if not file.exists() else "not a regular file"))
    try:
        if not h5py.is_hdf5(file):
            raise LibraryError(f"{where}: {name}: not an HDF5 file (not an mplib library)")
        with h5py.File(file, "r") as h5:
            attrs = dict(h5.attrs)
    except OSError as exc:
        raise LibraryError(f"{where}: {name}: cannot read ({clip(str(exc), 120)})") from None
    text = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in attrs.items()}
    yaml_key = "vehicle" + schema.YAML_SUFFIX
    if schema.ATTR_SCHEMA_VERSION not in text or not isinstance(text.get(yaml_key), str):
        raise LibraryError(f"{where}: {name}: an HDF5 file that is not an mplib library")
    lib_mu = text.get(schema.ATTR_MU)
    if not isinstance(lib_mu, float | int) or not math.isclose(float(lib_mu), m.mu,
                                                               abs_tol=1e-12):
        raise LibraryError(f"{where}: mu = {m.mu:g}, but {name} is built for mu = {lib_mu}")
    if text.get(schema.ATTR_VEHICLE_HASH) != m.vehicle_hash:
        raise LibraryError(f"{where}: vehicle_hash does not match that of {name}")
    return text[yaml_key]


def family_member(path: str | Path, mu: float) -> tuple[Path, str | None]:
    """The library file for a library argument at road friction ``mu``, and a note.

    A shipped library's name gives its file (:func:`mplib.resources.library_file`); a path
    that is not an index is returned as it is (note None).
    """
    path = library_file(path)
    if not is_family_index(path):
        return path, None
    member = read_index(path).member_for(mu)
    return member["path"], (f"{path}: using the family member {member['path'].name} "
                            f"(mu = {member['mu']:g}, the highest not above the scenario's "
                            f"{mu:g})")
