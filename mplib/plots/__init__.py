"""Figures; every module here imports matplotlib lazily, inside its plotting functions.

Every picture is written by :func:`save_figure`: atomically, marked as drawn by mplib (the
PNG's ``Software`` text), and never over a file that mplib did not draw unless ``force``
(and then only over another PNG picture).
"""

from __future__ import annotations

import io
from pathlib import Path

SOFTWARE = "mplib"
"""The start of the ``Software`` text of every PNG mplib draws: how a picture it may
replace is recognised."""

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def is_mplib_picture(path: Path) -> bool:
    """Whether ``path`` is a PNG that mplib drew (its ``Software`` text chunk)."""
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        return False
    return head.startswith(_PNG_SIGNATURE) and b"tEXtSoftware\0" + SOFTWARE.encode() in head


def save_figure(fig, path: str | Path, *, force: bool = False, **savefig) -> Path:
    """Write ``fig`` as a PNG to ``path`` (atomically) and close it; returns the path.

    An existing file is replaced if mplib drew it, or if ``force`` and it is a PNG.

    Raises
    ------
    WriteRefused
        ``path`` holds a file mplib did not draw (unless ``force``), or one of another
        kind than a picture.
    """
    import matplotlib.pyplot as plt

    from mplib import __version__
    from mplib.library.writer import atomic_bytes

    check_pictures([path], force=force)
    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, format="png", metadata={"Software": f"{SOFTWARE} {__version__}"},
                    **savefig)
    finally:
        plt.close(fig)
    return atomic_bytes(path, buffer.getvalue(), **_picture_kind(force))


def check_pictures(paths, *, force: bool = False) -> None:
    """Refuse, before any drawing, the pictures :func:`save_figure` would not write."""
    from mplib.library.writer import check_file_replaceable

    for path in paths:
        check_file_replaceable(path, **_picture_kind(force))


def _picture_kind(force: bool) -> dict:
    return {"kind": "a picture mplib drew", "replaceable": is_mplib_picture,
            "overwrite": force, "own": "picture"}
