"""The example configs and libraries shipped inside the package, read through importlib.resources.

A config may name a shipped vehicle or library by its bare name (``vehicle: paper_car``,
``library: paper_car_mu055``) instead of a path, so a file copied alone into any folder still
runs. Shipped files are inputs only: :func:`is_shipped` tells the writers to refuse them.
"""

from __future__ import annotations

import os
import re
import shutil
from importlib.resources import files
from pathlib import Path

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


def working_library(path: str | Path, *, write: bool) -> tuple[Path, str | None]:
    """The library file a command should use for ``path``, and a note saying why if not it.

    A shipped library is never written: a command that writes gets the copy of the same
    name in the current folder (made now if missing), and a command that only reads gets
    that copy if it exists (it holds what earlier commands wrote), else the shipped file.
    """
    path = Path(path)
    if not is_shipped(path):
        return path, None
    local = Path.cwd() / path.name
    if local.exists():
        return local, (f"{path.name} is shipped with mplib and never written; using the "
                       f"working copy {local}")
    if not write:
        return path, None
    temp = local.with_name(f".{local.name}.copying")
    shutil.copyfile(path, temp)
    os.replace(temp, local)
    return local, (f"{path.name} is shipped with mplib and never written; working on a new "
                   f"copy, {local}")


def scenario_file(value: str | Path) -> Path:
    """A scenario argument: an existing path, else the name of a shipped scenario, else the
    path as given (so that the error names it)."""
    path = Path(value)
    if path.exists() or not NAME.fullmatch(str(value)):
        return path
    return shipped("scenario").get(str(value), path)
