"""Ctrl-C that tells the truth: an interrupt is never swallowed, and a write is all or nothing.

SIGINT (Ctrl-C) and SIGTERM (``kill``, a job scheduler's stop) end a command the same way:
as a ``KeyboardInterrupt``, exit 130 and a line saying what is on disk. Native solvers
(CasADi's IPOPT) may catch SIGINT and return a failed solve, after which a fallback would
carry on as if nothing happened. The handler installed by :func:`install` therefore also
sets a flag that :func:`check` turns back into a ``KeyboardInterrupt``; the writers call it
before installing a file and hold both signals back while they install it
(:func:`deferred`), and record each installed file (:func:`written`) so that the message
after an interrupt can say what is on disk.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from pathlib import Path

SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that interrupt a command."""

_state = {"interrupted": False}
_written: list[Path] = []


class Interrupted(KeyboardInterrupt):
    """An interrupt whose text says what is on disk (e.g. a build's finished members and
    cached tasks), for the message after it."""


def _handler(signum, frame) -> None:
    _state["interrupted"] = True
    raise KeyboardInterrupt


def install() -> None:
    """Route SIGINT and SIGTERM through the flag (the CLI calls this once at start)."""
    if threading.current_thread() is threading.main_thread():
        for signum in SIGNALS:
            signal.signal(signum, _handler)


def interrupted() -> bool:
    """Whether a SIGINT arrived since :func:`install` (even if something swallowed it)."""
    return _state["interrupted"]


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a SIGINT arrived, even one a native solver swallowed."""
    if _state["interrupted"]:
        raise KeyboardInterrupt


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back for the duration: one that arrives meanwhile is raised
    on exit.

    The Python-level handlers are swapped (a signal mask would only hold the calling
    thread, and the kernel may deliver a process's signal to any of numpy's or HDF5's
    threads).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous = {signum: signal.signal(signum, lambda signum, frame: pending.append(signum))
                for signum in SIGNALS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    if pending:
        _state["interrupted"] = True
        raise KeyboardInterrupt


def held_back() -> bool:
    """At exit: ignore SIGINT and SIGTERM from now on (so that they cannot kill the process
    while it exits) and say whether one arrived or was swallowed."""
    if threading.current_thread() is threading.main_thread():
        for signum in SIGNALS:
            if signal.getsignal(signum) is _handler:
                signal.signal(signum, signal.SIG_IGN)
    return _state["interrupted"]


def record_written(path: Path) -> None:
    """Note that ``path`` now holds a complete new file."""
    _written.append(path)


def written() -> list[Path]:
    """The files installed so far in this process, in order."""
    return list(_written)
