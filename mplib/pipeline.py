"""The build pipeline as a Python API: configs in, library files out.

The CLI (:mod:`mplib.cli`) is a thin shell over these functions; each writes its
library atomically, so a failed run leaves the previous file untouched.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mplib.library import TrimRecord, atomic_write, config_hash, write_root, write_trim
from mplib.primitives.trims import (
    LoadedTrimsConfig,
    TrimResult,
    load_trims_config,
    solve_trims,
)
from mplib.vehicle.model import VehicleModel


def trim_record(result: TrimResult) -> TrimRecord:
    """The library record of a solved trim."""
    return TrimRecord(
        name=result.name,
        body_state=np.asarray(result.body_state, float),
        input=np.asarray(result.input, float),
        eigenvalues=np.asarray(result.eigenvalues, complex),
        stable=bool(result.stable),
        residual=float(result.residual),
        paper_id=result.paper_id,
        extra={
            "sideslip_rad": float(result.sideslip_rad),
            "front_slip_angle_rad": float(result.front_slip_angle_rad),
            "rear_slip_angle_rad": float(result.rear_slip_angle_rad),
            "max_utilisation": float(np.max(result.utilisation)),
        },
    )


@dataclass
class TrimsBuild:
    """What :func:`build_trims` produced."""

    loaded: LoadedTrimsConfig
    model: VehicleModel
    results: list[TrimResult]
    path: Path | None


def build_trims(config: str | Path | LoadedTrimsConfig, out: str | Path | None,
                progress: Callable[[str], None] | None = None) -> TrimsBuild:
    """Solve a trims config and (if ``out`` is given) write a new library file.

    Parameters
    ----------
    config : path or LoadedTrimsConfig
        A ``configs/trims/*.yaml`` file, or one already loaded.
    out : path or None
        Library file to write (atomically); ``None`` solves without writing.
    progress : callable, optional
        Called with each trim name once it is solved.

    Raises
    ------
    ConfigError, SolveError, LibraryError
    """
    loaded = config if isinstance(config, LoadedTrimsConfig) else load_trims_config(config)
    model = VehicleModel(loaded.vehicle.params, loaded.config.mu)
    results = solve_trims(loaded, model, progress=progress)
    path = None
    if out is not None:
        path = Path(out)
        configs = {"vehicle": loaded.vehicle.resolved_yaml, "trims": loaded.resolved_yaml}
        with atomic_write(path) as f:
            write_root(
                f, mu=loaded.config.mu, vehicle_hash=loaded.vehicle.hash,
                config_hash=config_hash([configs["vehicle"], configs["trims"]]),
                configs=configs, vehicle=loaded.vehicle.params.flat(),
            )
            for r in results:
                write_trim(f, trim_record(r))
    return TrimsBuild(loaded, model, results, path)
