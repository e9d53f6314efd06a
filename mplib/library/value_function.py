"""``/value_functions/<scenario>``: the record of one scenario's DP solution, which owns its
layout in the file (docs/library-format.md#value-functions).

The pipeline writes it (``mplib solve-dp``), the runtime planner reads it back; both go
through :class:`ValueFunctionRecord`, so the group's path, its format version and the
``units`` of its attributes and datasets are written down once.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplib.errors import LibraryError
from mplib.library.reader import Library
from mplib.library.schema import (
    GROUP_VALUE_FUNCTIONS,
    VF_FORMAT,
    VF_FORMAT_VERSION,
    value_function_file,
)
from mplib.library.writer import atomic_value_function, write_group_dict

ATTR_UNITS = {
    "mu": "-", "reference_speed": "m/s", "footprint_radius": "m", "coast_times": "s",
    "clothoid_offsets": "m", "clothoid_lengths": "m", "solve_time_s": "s", "stage_times_s": "s",
    "memory_bytes": "bytes", "residual": "cost", "min_reachable_weight": "-",
}
"""The ``units`` attribute (JSON) of a ``/value_functions/<scenario>`` group: its
attributes' units."""
DATASET_UNITS = {
    "x": "m", "y": "m", "psi": "rad", "columns": "index",
    "J": "cost (eq. 11-12, dimensionless)",
    "J_static": "cost (eq. 11-12, dimensionless)", "best_action": "index",
    "best_action_static": "index", "footprint_offsets": "m",
    "fields/road_clearance": "m", "fields/obstacle_distance": "m",
    "fields/obstacle_distance_static": "m", "fields/lateral_offset": "m",
    "fields/ref_cos": "-", "fields/ref_sin": "-", "fields/origin": "m", "fields/step": "m",
}
"""The ``units`` attribute of the value function's datasets."""


@dataclass(frozen=True)
class ValueFunctionRecord:
    """One scenario's value function as stored: attributes (what it was solved from and
    for) and datasets (the grid, J, the best actions, the rasterised fields).

    ``attrs`` holds everything but ``format_version`` and ``units``, which :meth:`write`
    adds; ``attrs["primitives_hash"]`` is the
    :func:`~mplib.library.content.primitives_hash` of the library it was solved from.
    """

    scenario: str
    attrs: dict[str, Any]
    datasets: dict[str, np.ndarray]

    @property
    def group(self) -> str:
        """The group's path in its value-function file (and in a library of schema 1.0)."""
        return f"/{GROUP_VALUE_FUNCTIONS}/{self.scenario}"

    def write(self, path: str | os.PathLike[str], *,
              stage_times: dict[str, float] | None = None,
              identity: tuple[int, ...] | None = None) -> Path:
        """Store the record in its own file beside the library at ``path``
        (:func:`~mplib.library.schema.value_function_file`; atomically, under the library's
        lock), replacing the scenario's previous one, which it also supersedes in the library
        itself; the library is not changed. Nothing is written if the library's primitives
        are no longer those it was solved from. Returns the file written.

        ``stage_times`` (seconds per stage of the solve, :data:`mplib.pipeline.STAGES`) is
        stored as ``stage_times_s``, its ``write`` increased by the time until the group is
        written (the file's closing and renaming come after). ``identity`` is
        :attr:`~mplib.library.reader.Library.identity` of the library as solved from.

        Raises
        ------
        LibraryError
            As :func:`~mplib.library.writer.atomic_value_function`.
        """
        clock = time.perf_counter()
        solved_from = self.attrs["primitives_hash"]
        attrs = {**self.attrs, VF_FORMAT: VF_FORMAT_VERSION, "units": json.dumps(ATTR_UNITS)}
        with atomic_value_function(path, self.scenario, expect_primitives=solved_from,
                                   identity=identity) as f:
            write_group_dict(f, self.group, attrs, self.datasets)
            for name, units in DATASET_UNITS.items():
                if name in f[self.group]:
                    f[self.group][name].attrs["units"] = units
            if stage_times is not None:
                stages = dict(stage_times)
                stages["write"] = stages.get("write", 0.0) + time.perf_counter() - clock
                f[self.group].attrs["stage_times_s"] = json.dumps(
                    {k: round(v, 3) for k, v in stages.items()})
        return value_function_file(path, self.scenario)

    @classmethod
    def read(cls, lib: Library, scenario: str) -> ValueFunctionRecord:
        """The value function of ``scenario`` in a library read by
        :func:`~mplib.library.reader.read_library`.

        Raises
        ------
        LibraryError
            The library holds none for ``scenario``, or one in another layout than this
            mplib's (``format_version``).
        """
        if scenario in lib.value_function_names and scenario not in lib.value_functions:
            raise LibraryError(f"{lib.path}: the value function of {scenario!r} was not read "
                               "(read_library(..., value_functions=[...]) leaves it out)")
        if scenario not in lib.value_functions:
            raise LibraryError(
                f"{lib.path}: no value function for scenario {scenario!r} (it has: "
                f"{', '.join(lib.value_function_names) or 'none'}; run mplib solve-dp)")
        vf = lib.value_functions[scenario]
        version = vf["attrs"].get(VF_FORMAT, 1)
        if version != VF_FORMAT_VERSION:
            raise LibraryError(
                f"{lib.path}: value function {scenario!r} has the layout of format "
                f"{version} (this mplib reads format {VF_FORMAT_VERSION}, on the drivable "
                "area): re-run mplib solve-dp")
        return cls(scenario, dict(vf["attrs"]), dict(vf["datasets"]))
