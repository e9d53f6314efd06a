"""Plain JSON data from mplib's values: the one conversion behind every ``--json`` and
``to_json()``, the library summary, the export file and the build cache.

Imports numpy only, so every layer may use it.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import PurePath
from typing import Any

import numpy as np


def jsonable(value: Any, *, finite: bool = True) -> Any:
    """``value`` as data ``json.dumps`` writes: dicts (keys as strings), lists, strings,
    numbers, booleans and ``None``.

    Arrays become nested lists, numpy scalars Python numbers, a complex number the pair
    ``[re, im]`` (so a complex array of shape (n,) becomes an (n, 2) list), a dataclass
    the dict of its fields, a path its string. With ``finite`` (the default) a NaN or
    infinite float becomes ``None`` (JSON has no such numbers); ``finite=False`` keeps
    them, for a file read back by Python's ``json`` only (the build cache).
    """
    if isinstance(value, dict):
        return {str(key): jsonable(item, finite=finite) for key, item in value.items()}
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist(), finite=finite)
    if isinstance(value, list | tuple):
        return [jsonable(item, finite=finite) for item in value]
    if isinstance(value, np.generic):
        return jsonable(value.item(), finite=finite)
    if isinstance(value, complex):
        return [jsonable(value.real, finite=finite), jsonable(value.imag, finite=finite)]
    if isinstance(value, float) and finite and not math.isfinite(value):
        return None
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name), finite=finite)
                for f in dataclasses.fields(value)}
    if isinstance(value, PurePath):
        return str(value)
    return value
