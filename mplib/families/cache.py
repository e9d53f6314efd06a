"""The on-disk cache of task results: one JSON file per task, named by the hash of its inputs.

A finished task's result is stored atomically (a temp file moved into place), so a build
killed at any moment leaves only whole entries, and a rerun skips every task whose entry
exists: an interrupted build resumes where it stopped. Failed tasks are never stored.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from mplib import __version__, interrupts
from mplib.families.tasks import TASK_VERSION
from mplib.files import write_atomically


def task_key(kind: str, args: tuple) -> str:
    """sha256 of a task's kind, its JSON-able inputs, the task version and mplib's version."""
    text = json.dumps([kind, TASK_VERSION, __version__, list(args)], sort_keys=True,
                      allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class Cache:
    """Task results in a folder (created when first written)."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def get(self, key: str) -> dict[str, Any] | None:
        """The stored result of a task, or None (missing or unreadable: solved again)."""
        try:
            with open(self.path(key), encoding="utf-8") as f:
                return json.load(f)["result"]
        except (OSError, ValueError, KeyError):
            return None

    def put(self, key: str, name: str, result: dict[str, Any]) -> None:
        """Store a finished task's result atomically."""
        self.folder.mkdir(parents=True, exist_ok=True)
        text = json.dumps({"name": name, "key": key, "result": result})
        with interrupts.deferred():  # an interrupt's line counts the entries on disk
            write_atomically(self.path(key),
                             lambda temp: temp.write_text(text, encoding="utf-8"))
            if self.folder not in interrupts.written():  # Ctrl-C says finished tasks are kept
                interrupts.record_written(self.folder)
