"""Reading a small text file a user gives: a regular file only, of bounded size.

A fifo, a device or a folder is refused without blocking on it (opened non-blocking and
checked with ``fstat`` before any read), and a file over the limit is refused from its
size before it is read. Used for config YAML (:func:`mplib.config.read_yaml`) and family
indexes (:func:`mplib.library.index.read_index`).
"""

from __future__ import annotations

import os
import stat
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
