"""Ctrl-C that tells the truth: an interrupt is never swallowed, and a write is all or nothing.

Native solvers (CasADi's IPOPT) may catch SIGINT and return a failed solve, after which a
fallback would carry on as if nothing happened. The handler installed by :func:`install`
therefore also sets a flag that :func:`check` turns back into a ``KeyboardInterrupt``; the
writers call it before installing a file and hold SIGINT back while they install it
(:func:`deferred`), and record each installed file (:func:`written`) so that the message
after an interrupt can say what is on disk.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from pathlib import Path

_state = {"interrupted": False}
_written: list[Path] = []


def _handler(signum, frame) -> None:
    _state["interrupted"] = True
    raise KeyboardInterrupt


def install() -> None:
    """Route SIGINT through the flag (the CLI calls this once at start)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _handler)


def interrupted() -> bool:
    """Whether a SIGINT arrived since :func:`install` (even if something swallowed it)."""
    return _state["interrupted"]


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a SIGINT arrived, even one a native solver swallowed."""
    if _state["interrupted"]:
        raise KeyboardInterrupt


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT back for the duration: one that arrives meanwhile is raised on exit.

    The Python-level handler is swapped (a signal mask would only hold the calling thread,
    and the kernel may deliver a process's SIGINT to any of numpy's or HDF5's threads).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if pending:
        _state["interrupted"] = True
        raise KeyboardInterrupt


def held_back() -> bool:
    """At exit: ignore SIGINT from now on (so that it cannot kill the process while it
    exits) and say whether one arrived or was swallowed."""
    if (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is _handler):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return _state["interrupted"]


def record_written(path: Path) -> None:
    """Note that ``path`` now holds a complete new file."""
    _written.append(path)


def written() -> list[Path]:
    """The files installed so far in this process, in order."""
    return list(_written)
