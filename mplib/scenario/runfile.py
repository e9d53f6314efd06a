"""The HDF5 run file of ``mplib simulate --out`` (format in docs/run-format.md)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import h5py
import numpy as np
import yaml

from mplib import __version__
from mplib.config import from_mapping
from mplib.errors import LibraryError
from mplib.library import atomic_hdf5
from mplib.scenario.schema import Scenario
from mplib.sim.summary import SimSummary

RUN_FORMAT_VERSION = "1.6.0"

UNITS = {
    "t": "s", "state": "[X m, Y m, psi rad, vx m/s, vy m/s, yaw_rate rad/s]",
    "measured": "as state", "input": "[front_steer rad, rear_slip_ratio -]",
    "controller_input": "as input", "driver_input": "as input", "blend": "-",
    "reference": "[vx m/s, yaw_rate rad/s, vy m/s, X m, Y m, psi rad]",
    "reference_input": "as input", "segment": "index", "plan_id": "index",
    "takeover": "bool", "mode": "0 driver, 1 tracking, 2 braking",
    "mpc_success": "bool", "mpc_iterations": "-", "mpc_ms": "ms",
    "slip_angles": "[fl, fr, rl, rr] rad", "front_steer": "rad", "rear_slip": "-",
}


PLAN_UNITS = json.dumps({"t": "s", "alpha_max": "rad", "path": "[X m, Y m, psi rad]"})
"""The ``units`` attribute of every ``/plans/<i>`` group (its attributes cannot carry one)."""


def write_run(path: str | Path, result, *, overwrite: bool = False, inputs=()) -> Path:
    """Write a :class:`~mplib.sim.closed_loop.SimResult` atomically.

    An existing file is replaced only if it is a run log and not one of ``inputs``, unless
    ``overwrite`` (see :func:`mplib.library.writer.atomic_hdf5`).
    """
    path = Path(path)
    arrays = result.log.arrays()
    with atomic_hdf5(path, kind="run", overwrite=overwrite, inputs=inputs) as f:
        f.attrs["format"] = "mplib-run"
        f.attrs["format_version"] = RUN_FORMAT_VERSION
        f.attrs["mplib_version"] = __version__
        f.attrs["created_utc"] = datetime.now(UTC).isoformat(timespec="seconds")
        f.attrs["scenario"] = result.scenario.scenario.name
        f.attrs["scenario_yaml"] = result.scenario.resolved_yaml
        f.attrs["library"] = str(result.library)
        summary = result.summary.to_json()
        f.attrs["summary_json"] = json.dumps(summary)
        f.attrs["plant_json"] = json.dumps(summary["plant"])
        vehicle = result.planner.lib.vehicle
        f.attrs["vehicle_length_m"] = float(vehicle["length_m"])
        f.attrs["vehicle_width_m"] = float(vehicle["width_m"])
        f.attrs["front_slip_linear_limit_rad"] = linear_slip_limit(result.planner.lib)
        f.attrs["final_state"] = np.asarray(result.log.final_state, float)
        log = f.create_group("log")
        for key, value in arrays.items():
            ds = log.create_dataset(key, data=np.asarray(value))
            ds.attrs["units"] = UNITS.get(key, "")
        plans = f.create_group("plans")
        followed = [id(p) for _, p in result.log.followed]
        for i, entry in enumerate(result.log.plans):
            g = plans.create_group(f"{i:04d}")
            g.attrs["units"] = PLAN_UNITS
            g.attrs["t"] = entry["t"]
            g.attrs["trim"] = entry["trim"]
            plan = entry["plan"]
            g.attrs["followed"] = plan is not None and id(plan) in followed
            g.attrs["plan_id"] = followed.index(id(plan)) if g.attrs["followed"] else -1
            if plan is None:
                continue
            g.attrs["feasible"] = plan.feasible
            g.attrs["alpha_max"] = plan.alpha_max
            g.attrs["reason"] = plan.reason
            g.attrs["search_json"] = json.dumps(plan.search)
            g.attrs["segments"] = json.dumps([s.to_json() for s in plan.segments])
            path_xy = _plan_path(plan)
            if path_xy is not None:
                g.create_dataset("path", data=path_xy)
    return path


@dataclass
class RunFile:
    """A run file read back (``mplib plot``): what the pictures need."""

    path: Path
    scenario: Scenario
    log: dict[str, np.ndarray]
    summary: SimSummary
    followed: list[tuple[float, np.ndarray]]
    """(t [s], planned [X, Y, ψ] path (S, 3)) of every followed plan, in order."""
    vehicle_length_m: float
    vehicle_width_m: float
    front_slip_linear_limit_rad: float
    """Where the front tyre leaves its linear region (:func:`linear_slip_limit`)."""


def read_run(path: str | Path) -> RunFile:
    """Read a run file of format 1.1 (or a later minor version).

    Raises
    ------
    LibraryError
        Not a run file, of another major format version, or without a readable summary.
    """
    path = Path(path)
    if not path.is_file():
        raise LibraryError(f"{path}: run file not found" if not path.exists()
                           else f"{path}: expected a run file, found a folder")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise LibraryError(f"{path}: not a readable HDF5 run file") from None
    with f:
        version = str(f.attrs.get("format_version", ""))
        major_minor = tuple(int(v) for v in version.split(".")[:2] if v.isdigit())
        if f.attrs.get("format") != "mplib-run" or not (1, 1) <= major_minor < (2,):
            raise LibraryError(f"{path}: expected an mplib run file of format 1.1 or a later "
                               f"1.x, found format {f.attrs.get('format')!r} {version!r}")
        data = yaml.safe_load(f.attrs["scenario_yaml"])
        scenario = from_mapping(Scenario, data, f"{path}: scenario_yaml:")
        log = {k: ds[()] for k, ds in f["log"].items()}
        followed = sorted((float(g.attrs["t"]), g["path"][()]) for g in f["plans"].values()
                          if g.attrs["followed"] and "path" in g)
        try:
            summary = SimSummary.from_json(json.loads(f.attrs["summary_json"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise LibraryError(f"{path}: summary_json: not a run summary "
                               f"({type(exc).__name__}: {exc})") from None
        return RunFile(path, scenario, log, summary, followed,
                       float(f.attrs["vehicle_length_m"]), float(f.attrs["vehicle_width_m"]),
                       float(f.attrs["front_slip_linear_limit_rad"]))


def run_view(result) -> RunFile:
    """A :class:`~mplib.sim.closed_loop.SimResult` as :func:`read_run` would return it."""
    vehicle = result.planner.lib.vehicle
    followed = [(t, _plan_path(plan)) for t, plan in result.log.followed]
    return RunFile(result.library, result.scenario.scenario, result.log.arrays(),
                   result.summary, [(t, p) for t, p in followed if p is not None],
                   float(vehicle["length_m"]), float(vehicle["width_m"]),
                   linear_slip_limit(result.planner.lib))


def _plan_path(plan) -> np.ndarray | None:
    """The plan's [X, Y, ψ] path (S, 3) every 0.05 s; None for a plan without segments."""
    ref = plan.reference(0.05)
    return np.stack([ref["X"], ref["Y"], ref["psi"]], 1) if ref else None


def linear_slip_limit(lib) -> float:
    """Slip angle [rad] where the front tire's force falls 10 % below its linear growth.

    From the library's steady-turn table at the reference speed: the lateral acceleration
    is proportional to α in the linear region; the limit is the first α where a_y/α drops
    below 90 % of its initial slope.
    """
    d = lib.clothoid["datasets"]
    alpha = np.asarray(d["alpha_front"])[len(d["k_sample_speeds"]) // 2]
    ay = np.asarray(d["alpha_lateral_accels"])
    ok = np.isfinite(alpha) & (alpha > 0)
    slope = ay[ok] / alpha[ok]
    below = np.flatnonzero(slope < 0.9 * slope[0])
    return float(alpha[ok][below[0]] if below.size else alpha[ok][-1])
