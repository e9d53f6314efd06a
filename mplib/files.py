"""Files: reading a small text file a user gives, and the one atomic write.

A small text file is read from a regular file only, of bounded size.

A fifo, a device or a folder is refused without blocking on it (opened non-blocking and
checked with ``fstat`` before any read), and a file over the limit is refused from its
size before it is read. Used for config YAML (:func:`mplib.config.read_yaml`) and family
indexes (:func:`mplib.library.index.read_index`).
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Callable, Iterator
from pathlib import Path

from mplib.errors import MplibError


def read_small_file(path: Path, limit: int, *, what: str, kind: str,
                    error: type[MplibError]) -> bytes:
    """The bytes of the regular file ``path`` if it holds at most ``limit`` bytes.

    ``what`` names the file expected ("a YAML file") and ``kind`` its kind in the size
    refusal ("a config file"); ``error`` is the exception raised, its message starting with
    the path.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise error(f"{path}: file not found") from None
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror})") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise error(f"{path}: expected {what}, found a folder")
        if not stat.S_ISREG(mode):
            raise error(f"{path}: expected {what}, found a device, pipe or socket")
        if os.fstat(fd).st_size > limit:
            raise error(f"{path}: larger than {limit / 2**20:g} MiB, the limit of {kind}")
        with os.fdopen(os.dup(fd), "rb") as stream:
            raw = stream.read(limit + 1)
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror})") from None
    finally:
        os.close(fd)
    if len(raw) > limit:  # it grew while being read
        raise error(f"{path}: larger than {limit / 2**20:g} MiB, the limit of {kind}")
    return raw


def new_temp(target: Path) -> Path:
    """Create an empty file ``.<name>.<16 hex>.tmp`` next to ``target`` (mode 0o666 minus
    the umask, as a file the user makes): the temp file of every atomic write
    (:func:`write_atomically`, and the library writers of :mod:`mplib.library.writer`,
    which also remove one that a killed run left)."""
    temp = target.parent / f".{target.name}.{secrets.token_hex(8)}.tmp"
    os.close(os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    return temp


@contextlib.contextmanager
def temp_beside(target: Path) -> Iterator[Path]:
    """A :func:`new_temp` file, deleted at exit unless it was renamed meanwhile."""
    temp = new_temp(target)
    try:
        yield temp
    finally:
        with contextlib.suppress(OSError):
            temp.unlink(missing_ok=True)


def fsync(path: Path) -> None:
    """Flush the file or folder ``path`` to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_atomically(target: Path, fill: Callable[[Path], object]) -> None:
    """Make ``target`` appear whole or not at all: ``fill(temp)`` writes a
    :func:`temp_beside` file, which is flushed to disk and renamed over ``target``. On any
    exception, Ctrl-C included, the temp file is deleted and the exception propagates."""
    with temp_beside(target) as temp:
        fill(temp)
        fsync(temp)
        os.replace(temp, target)
