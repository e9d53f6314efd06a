"""``mplib init DIR``: an editable copy of the shipped example configs and libraries.

The copy has the layout of the package data (``configs/{vehicles,trims,maneuvers,scenarios}``
and ``libraries/``), so every example command in the docs runs in it unchanged. Scenarios
ship naming their vehicle and library by name (which always means the shipped file); in
the copy those keys are rewritten to the copied files, so editing the copy takes effect.
"""

from __future__ import annotations

import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

from mplib.errors import WriteRefused
from mplib.resources import data_root, shipped

_NAMED = re.compile(r"^(?P<key>vehicle|library):(?P<space>\s*)(?P<name>[A-Za-z0-9_-]+)\s*$",
                    re.MULTILINE)
_FOLDER = {"vehicle": "configs/vehicles/{}.yaml", "library": "libraries/{}.h5"}


@dataclass(frozen=True)
class Workspace:
    """What :func:`init_workspace` wrote."""

    folder: Path
    files: list[Path]
    next_steps: list[str]


def _rewrite_names(text: str, folder: Path, root: Path) -> str:
    """``vehicle:``/``library:`` names of shipped files as paths to their copies under
    ``root``, relative to ``folder`` (the copied file's own folder)."""
    known = {"vehicle": shipped("vehicle"), "library": shipped("library")}

    def local(m: re.Match) -> str:
        if m["name"] not in known[m["key"]]:
            return m[0]
        copy = root / _FOLDER[m["key"]].format(m["name"])
        return f"{m['key']}:{m['space']}{Path(os.path.relpath(copy, folder)).as_posix()}"

    return _NAMED.sub(local, text)


def init_workspace(folder: str | Path | None = None) -> Workspace:
    """Copy the example configs and libraries into ``folder`` (created if missing; default
    the current folder, which must then be empty, as ``git init`` takes it).

    Raises
    ------
    WriteRefused
        If any of the files exists already, or ``folder`` is a file, or no folder is given
        and the current one is not empty; nothing is written.
    """
    if folder is None:
        folder = Path(".")
        if any(folder.iterdir()):
            raise WriteRefused(f"{Path.cwd()}: the current folder is not empty; give a folder "
                               "for the copy (mplib init DIR)")
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise WriteRefused(f"{folder}: exists and is not a folder")
    root = data_root()
    sources = sorted(p for pattern in ("configs/**/*.yaml", "libraries/*.h5")
                     for p in root.glob(pattern))
    targets = [folder / p.relative_to(root) for p in sources]
    existing = [t for t in targets if t.exists() or t.is_symlink()]
    if existing:
        more = f" and {len(existing) - 1} more" if len(existing) > 1 else ""
        raise WriteRefused(f"{existing[0]}: exists{more}; mplib init never overwrites, so "
                           "nothing was written (choose an empty folder)")
    for source, target in zip(sources, targets, strict=True):
        target.parent.mkdir(parents=True, exist_ok=True)
        if source.parent.name == "scenarios":
            text = _rewrite_names(source.read_text(encoding="utf-8"), target.parent, folder)
            target.write_text(text, encoding="utf-8")
        else:
            shutil.copyfile(source, target)
    scenario = "configs/scenarios/corner_drift.yaml"
    steps = [*([f"cd {folder}"] if folder.resolve() != Path.cwd() else []),
             f"mplib solve-dp {scenario}",
             f"mplib plan {scenario} --png corner_drift_plan.png",
             f"mplib simulate {scenario} --out corner_drift_run.h5 --png corner_drift"]
    return Workspace(folder, targets, steps)
