"""A library family's ``index.json`` (written by ``mplib build``), read at run time.

``--library`` (and a scenario's ``library:``) may name an index: the member used is the one
with the highest μ not above the scenario's (conservative: its primitives ask less of the
road than the road gives). A μ below every member's is refused, naming both.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from mplib.errors import LibraryError
from mplib.library import schema

INDEX_SUFFIX = ".json"
"""A library argument ending in this names a family index, not a library file."""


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


def read_index(path: str | Path) -> FamilyIndex:
    """Read and check an ``index.json``.

    Raises
    ------
    LibraryError
        Missing or malformed file, unsupported schema version, or a member without its keys.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise LibraryError(f"{path}: cannot read the family index ({exc.strerror})") from None
    except ValueError as exc:
        raise LibraryError(f"{path}: not a family index (invalid JSON: {exc})") from None
    keys = {"spec_hash", "schema_version", "libraries"}
    if not isinstance(data, dict) or set(data) != keys or not isinstance(data["libraries"],
                                                                          list):
        raise LibraryError(f"{path}: not a family index (expected the keys "
                           f"{', '.join(sorted(keys))})")
    schema.check_schema_version(str(path), str(data["schema_version"]))
    members = []
    for i, m in enumerate(data["libraries"]):
        if not isinstance(m, dict) or not {"path", "mu"} <= set(m) or not isinstance(
                m["mu"], int | float):
            raise LibraryError(f"{path}: libraries[{i}]: expected a path and a mu")
        members.append(dict(m, path=(path.parent / m["path"]).resolve()))
    if not members:
        raise LibraryError(f"{path}: the family has no library")
    return FamilyIndex(path, str(data["spec_hash"]), str(data["schema_version"]), members)


def family_member(path: str | Path, mu: float) -> tuple[Path, str | None]:
    """The library file for a library argument at road friction ``mu``, and a note.

    A path that is not an index is returned as it is (note None).
    """
    if not is_family_index(path):
        return Path(path), None
    member = read_index(path).member_for(mu)
    return member["path"], (f"{path}: using the family member {member['path'].name} "
                            f"(mu = {member['mu']:g}, the highest not above the scenario's "
                            f"{mu:g})")
