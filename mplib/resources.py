"""The example configs and libraries shipped inside the package, read through importlib.resources.

A config may name a shipped vehicle or library by its bare name (``vehicle: paper_car``,
``library: paper_car_mu055``) instead of a path, so a file copied alone into any folder still
runs. Shipped files are inputs only: :func:`is_shipped` tells the writers to refuse them.
"""

from __future__ import annotations

import re
import shutil
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from mplib.files import write_atomically

NAME = re.compile(r"[A-Za-z0-9_-]+")
"""A shipped resource name, and every name mplib accepts (trims, maneuvers, scenarios)."""

KINDS = {"vehicle": ("configs/vehicles", ".yaml"), "library": ("libraries", ".h5"),
         "scenario": ("configs/scenarios", ".yaml")}


def data_root() -> Path:
    """The folder of the package data (``configs/`` and ``libraries/``)."""
    return Path(str(files("mplib.data"))).resolve()


def shipped(kind: str) -> dict[str, Path]:
    """The shipped resources of a kind ('vehicle', 'library', 'scenario'): name -> file."""
    folder, suffix = KINDS[kind]
    return {p.stem: p for p in sorted((data_root() / folder).glob(f"*{suffix}"))}


def resolve(base: Path, value: str, kind: str) -> Path:
    """The file a config key names: a shipped resource by bare name, else a path.

    A relative path is taken relative to the folder of ``base`` (the config file). A bare
    name (no folder, no suffix) that is not shipped is also taken as a path, so the error
    names the file that was looked for.
    """
    if NAME.fullmatch(value):
        found = shipped(kind).get(value)
        if found is not None:
            return found
    p = Path(value).expanduser()
    return (p if p.is_absolute() else base.parent / p).resolve()


def is_shipped(path: str | Path) -> bool:
    """Whether ``path`` (after following links) lies inside the package's own data."""
    try:
        return Path(path).resolve().is_relative_to(data_root())
    except OSError:
        return False


@dataclass(frozen=True)
class WorkingLibrary:
    """The files a command uses for a library it was given (see :func:`working_library`)."""

    read: Path
    """The file to read: the library itself, or the working copy of a shipped one."""
    write: Path
    """The file to write: the library itself, or the working copy of a shipped one."""
    note: str | None
    """Why these are not the file that was named (None if they are)."""

    def for_writing(self) -> Path:
        """:attr:`write`, made now as a copy of :attr:`read` if it does not exist yet (so a
        command that fails before writing leaves no copy behind)."""
        if not self.write.exists():
            write_atomically(self.write, lambda temp: shutil.copyfile(self.read, temp))
        return self.write


def working_library(path: str | Path) -> WorkingLibrary:
    """The library files a command should use for ``path``.

    A shipped library is never written: a command that writes works on the copy of the
    same name in the current folder (made when it first writes), and a command that reads
    gets that copy if it exists (it holds what earlier commands wrote), else the shipped
    file.
    """
    path = Path(path)
    if not is_shipped(path):
        return WorkingLibrary(path, path, None)
    local = Path.cwd() / path.name
    if local.exists():
        return WorkingLibrary(local, local, f"{path.name} is shipped with mplib and never "
                              f"written; using the working copy {local}")
    return WorkingLibrary(path, local, f"{path.name} is shipped with mplib and never written; "
                          f"a command that adds to it works on a copy, {local}")


def library_file(value: str | Path) -> Path:
    """A library argument (``--library``, a library given to the Python API): an existing
    path as it is, else the name of a shipped library (``paper_car_mu055``), else the path
    as given (so that the error names it). The same for every command and scenario kind."""
    path = Path(value)
    if path.exists() or not NAME.fullmatch(str(value)):
        return path
    return shipped("library").get(str(value), path)



def existing_library_file(value: str | Path, option: str = "--library") -> Path:
    """:func:`library_file` of ``value``, absolute; refused (naming ``option`` and the
    shipped libraries) if there is no such file."""
    from mplib.errors import MplibError

    found = library_file(value)
    if not found.is_file():
        raise MplibError(f"{option} {value}: no such file, nor a shipped library "
                         f"({', '.join(shipped('library'))})")
    return found.resolve()

def scenario_file(value: str | Path) -> Path:
    """A scenario argument: an existing path, else the name of a shipped scenario, else the
    path as given (so that the error names it)."""
    path = Path(value)
    if path.exists() or not NAME.fullmatch(str(value)):
        return path
    return shipped("scenario").get(str(value), path)
