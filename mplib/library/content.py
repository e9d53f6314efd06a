"""What a library's planning data depend on, as a content hash (numpy + h5py only).

A value function is solved from a library's trims, maneuvers and clothoid bounds. Their
names alone do not identify them (``mplib maneuvers`` may rewrite a maneuver under the same
name), so the value function records :func:`primitives_hash` of the library it was solved
from, and the planner refuses it when the library's primitives have changed since.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

from mplib.library.reader import Library


def _feed(h: Any, *parts: Any) -> None:
    for part in parts:
        if isinstance(part, np.ndarray):
            array = np.ascontiguousarray(part)
            h.update(f"{array.dtype.str}{array.shape}".encode())
            h.update(array.tobytes())
        else:
            h.update(repr(part).encode())
        h.update(b"\0")


def primitives_hash(lib: Library) -> str:
    """Hex sha256 of the trims, maneuvers and clothoid data of ``lib`` (names and values)."""
    h = hashlib.sha256()
    _feed(h, lib.vehicle_hash, float(lib.mu))
    for name, t in lib.trims.items():
        _feed(h, "trim", name, t.body_state, t.input)
    for name, m in lib.maneuvers.items():
        _feed(h, "maneuver", name, m.from_trim, m.to_trim, m.t, m.state, m.input,
              m.displacement)
    if lib.clothoid is not None:
        attrs, datasets = lib.clothoid["attrs"], lib.clothoid["datasets"]
        for key in sorted(attrs):
            _feed(h, key, attrs[key])
        for key in sorted(datasets):
            _feed(h, key, np.asarray(datasets[key]))
    return h.hexdigest()
