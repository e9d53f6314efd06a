"""What the command line needs beyond typer: one-line errors, progress that also logs,
a stdout that holds JSON only, and checks of output paths before any work is done.

Kept apart from :mod:`mplib.cli` (the commands) so that the commands read as calls to the
Python API, and so that these rules are the same for every command.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import sys
import time
import traceback
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape

from mplib import interrupts
from mplib.errors import ExitStatus, MplibError
from mplib.progress import Step

# Piped output gets a wide page instead of rich's 80-column default, so tables stay whole.
out = Console(width=None if sys.stdout.isatty() else 160, highlight=False)
err = Console(stderr=True, highlight=False)

_json_stdout: list[int] = []


def say(text: str, style: str = "") -> None:
    """One line of user text on stderr, never parsed as markup."""
    err.print(f"[{style}]{escape(text)}[/]" if style else escape(text), soft_wrap=True)


def fail(text: str, code: int) -> typer.Exit:
    """Print ``error: text`` (one line) and return the Exit to raise."""
    err.print(f"[bold red]error:[/] {escape(' '.join(str(text).split()))}", soft_wrap=True)
    return typer.Exit(code)


def interrupt_message(exc: BaseException | None = None) -> str:
    """What an interrupt left on disk, in words (said by ``exc`` if it is an
    :class:`~mplib.interrupts.Interrupted` that knows)."""
    if isinstance(exc, interrupts.Interrupted) and exc.args:
        return f"interrupted: {exc.args[0]}"
    written = interrupts.written()
    if not written:
        return "interrupted: nothing was written"
    files = ", ".join(str(p) for p in written)
    return f"interrupted: {files} had been written completely before the interrupt"


def guard(fn: Callable) -> Callable:
    """Every way a command can end, as an exit status and at most one line on stderr.

    MplibError -> its exit code; Ctrl-C -> 130 with what is on disk (also when a native
    solver swallowed it, or a library turned it into another exception); OSError -> 2;
    anything else is a bug -> 70 (set MPLIB_DEBUG=1 for the traceback).
    """

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            result = fn(*args, **kwargs)
            interrupts.check()
            return result
        except typer.Exit:
            if interrupts.interrupted():
                raise fail(interrupt_message(), ExitStatus.INTERRUPTED) from None
            raise
        except BaseException as exc:
            raise _exit_for(exc) from None

    return wrapper


def _exit_for(exc: BaseException) -> typer.Exit:
    """The exit (message printed) that the exception ``exc`` of a command stands for."""
    if interrupts.interrupted() or isinstance(exc, KeyboardInterrupt):
        err.print(f"[bold red]{escape(interrupt_message(exc))}[/]", soft_wrap=True)
        return typer.Exit(ExitStatus.INTERRUPTED)
    if isinstance(exc, MplibError):
        return fail(str(exc), exc.exit_code)
    if isinstance(exc, OSError):
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return fail(f"{where}{exc.strerror or exc}", ExitStatus.BAD_INPUT)
    if isinstance(exc, MemoryError):
        return fail("out of memory (a smaller grid or fewer primitives may help)",
                    ExitStatus.BAD_INPUT)
    if not isinstance(exc, Exception):  # SystemExit and the like pass through
        raise exc
    if os.environ.get("MPLIB_DEBUG"):
        traceback.print_exception(exc)
    return fail(f"internal error {type(exc).__name__}: {exc} (please report it; MPLIB_DEBUG=1 "
                "shows the traceback)", ExitStatus.INTERNAL_ERROR)


class _LogHandler(logging.Handler):
    def emit(self, record: logging.LogRecord) -> None:
        say(f"note: {record.getMessage()}", "yellow")


def setup() -> None:
    """Once per process: SIGINT and SIGTERM through :mod:`mplib.interrupts`, mplib's log on
    stderr, and (with ``--json``) native solvers' prints moved off stdout."""
    interrupts.install()
    logger = logging.getLogger("mplib")
    if not logger.handlers:
        logger.addHandler(_LogHandler())
        logger.setLevel(logging.INFO)
        logger.propagate = False
    if "--json" in sys.argv[1:] and not _json_stdout:
        sys.stdout.flush()
        _json_stdout.append(os.dup(1))
        os.dup2(2, 1)  # anything printed by C code (solver banners) goes to stderr


def print_json(text: str) -> None:
    """Write the JSON document to the real stdout (the only thing ever written there)."""
    if _json_stdout:
        with os.fdopen(os.dup(_json_stdout[0]), "w") as real:
            real.write(text + "\n")
    else:
        print(text)


def note(text: str | None) -> None:
    """A note for the user (e.g. which library file is used), on stderr."""
    if text:
        say(f"note: {text}", "yellow")


class _LogProgress:
    """The subset of rich.progress.Progress that mplib uses, as a log line every few s."""

    def __init__(self, interval_s: float = 5.0):
        self.interval, self.t0 = interval_s, time.monotonic()
        self.tasks: dict[int, dict[str, Any]] = {}
        self.last = self.t0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if exc[0] is None:
            for task in self.tasks.values():
                self._line(task, "done")
        return False

    def add_task(self, description: str, total: float | None = None) -> int:
        self.tasks[len(self.tasks)] = {"description": description, "total": total,
                                       "completed": 0}
        return len(self.tasks) - 1

    def advance(self, task: int, amount: float = 1) -> None:
        self.update(task, completed=self.tasks[task]["completed"] + amount)

    def update(self, task: int, **fields) -> None:
        """Set ``completed``, ``total`` or ``description`` (as rich's Progress.update)."""
        self.tasks[task].update(fields)
        now = time.monotonic()
        if now - self.last >= self.interval:
            self.last = now
            self._line(self.tasks[task], "")

    def _line(self, task: dict, suffix: str) -> None:
        total = f"/{task['total']:g}" if task["total"] else ""
        say(f"{task['description']}: {task['completed']:g}{total} "
            f"({time.monotonic() - self.t0:.0f} s){' ' + suffix if suffix else ''}")


class Bars:
    """A :class:`~mplib.progress.Progress` that draws each stage as a bar of ``bar`` (from
    :func:`progress`), labelled ``labels[stage]`` (default: the stage's name) and the step's
    note; ``on_item`` is also called with each step that carries a finished item."""

    def __init__(self, bar, labels: Mapping[str, str] | None = None,
                 on_item: Callable[[Step], None] | None = None) -> None:
        self.bar, self.labels, self.on_item = bar, dict(labels or {}), on_item
        self.tasks: dict[str, Any] = {}

    def __call__(self, step: Step, /) -> None:
        label = self.labels.get(step.stage, step.stage)
        label = f"{label}: {step.note}" if step.note else label
        if step.stage not in self.tasks:
            self.tasks[step.stage] = self.bar.add_task(label, total=step.total)
        self.bar.update(self.tasks[step.stage], completed=step.done, total=step.total,
                        description=label)
        if step.item is not None and self.on_item is not None:
            self.on_item(step)


def progress(counted: bool = True, eta: bool = False):
    """A rich progress bar on a terminal (with the estimated time left if ``eta``), log
    lines every 5 s otherwise."""
    if not err.is_terminal:
        return _LogProgress()
    from rich.progress import (
        BarColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    count = "{task.completed}/{task.total}" if counted else "{task.completed}"
    columns = [TextColumn("{task.description}"), BarColumn(), TextColumn(count),
               TimeElapsedColumn()]
    if eta:
        columns.append(TimeRemainingColumn())
    return Progress(*columns, console=err, transient=True)


def picture_file(path: Path | None) -> Path | None:
    """Check a ``--png FILE`` before any work: a .png name in an existing folder, replacing
    at most an earlier picture."""
    if path is None:
        return None
    if path.suffix.lower() != ".png":
        raise MplibError(f"--png {path}: expected a file name ending in .png")
    _check_folder(path.parent, path)
    if path.exists() and (not path.is_file() or not _is_png(path)):
        raise MplibError(f"--png {path}: exists and is not a PNG picture; refusing to "
                         "replace it")
    return path


def picture_folder(path: Path | None) -> Path | None:
    """Check a ``--png DIR`` before any work: an existing folder, or a new one in an
    existing folder (created now)."""
    if path is None:
        return None
    if path.suffix.lower() in (".png", ".h5", ".yaml", ".yml", ".json"):
        raise MplibError(f"--png {path}: expected a folder for the pictures, found a file name")
    if path.exists():
        if not path.is_dir():
            raise MplibError(f"--png {path}: exists and is not a folder")
        return path
    _check_folder(path.parent, path)
    path.mkdir()
    return path


def _check_folder(folder: Path, path: Path) -> None:
    folder = folder if str(folder) else Path(".")
    if not folder.is_dir():
        raise MplibError(f"--png {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise MplibError(f"--png {path}: folder {folder} is not writable")


def _is_png(path: Path) -> bool:
    with contextlib.suppress(OSError), open(path, "rb") as f:
        return f.read(8) == b"\x89PNG\r\n\x1a\n"
    return False
