"""The HDF5 run file of ``mplib simulate --out`` (format in docs/run-format.md)."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from mplib import __version__
from mplib.library import atomic_hdf5

RUN_FORMAT_VERSION = "1.0.0"

UNITS = {
    "t": "s", "state": "[X m, Y m, psi rad, vx m/s, vy m/s, yaw_rate rad/s]",
    "measured": "as state", "input": "[front_steer rad, rear_slip_ratio -]",
    "controller_input": "as input", "driver_input": "as input", "blend": "-",
    "reference": "[vx m/s, yaw_rate rad/s, vy m/s, X m, Y m, psi rad]",
    "reference_input": "as input", "segment": "index", "plan_id": "index",
    "takeover": "bool", "mode": "0 driver, 1 tracking, 2 braking",
    "mpc_success": "bool", "mpc_iterations": "-", "mpc_ms": "ms",
    "slip_angles": "[fl, fr, rl, rr] rad", "rear_slip": "-",
}


def write_run(path: str | Path, result) -> Path:
    """Write a :class:`~mplib.sim.closed_loop.SimResult` atomically."""
    path = Path(path)
    arrays = result.log.arrays()
    with atomic_hdf5(path) as f:
        f.attrs["format"] = "mplib-run"
        f.attrs["format_version"] = RUN_FORMAT_VERSION
        f.attrs["mplib_version"] = __version__
        f.attrs["created_utc"] = datetime.now(UTC).isoformat(timespec="seconds")
        f.attrs["scenario"] = result.scenario.scenario.name
        f.attrs["scenario_yaml"] = result.scenario.resolved_yaml
        f.attrs["library"] = str(result.library)
        f.attrs["summary_json"] = json.dumps(result.summary)
        f.attrs["plant_json"] = json.dumps(result.summary["plant"])
        log = f.create_group("log")
        for key, value in arrays.items():
            ds = log.create_dataset(key, data=np.asarray(value))
            ds.attrs["units"] = UNITS.get(key, "")
        plans = f.create_group("plans")
        followed = [id(p) for _, p in result.log.followed]
        for i, entry in enumerate(result.log.plans):
            g = plans.create_group(f"{i:04d}")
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
            g.attrs["segments"] = json.dumps([s.to_json() for s in plan.segments])
            ref = plan.reference(0.05)
            if ref:
                g.create_dataset("path", data=np.stack([ref["X"], ref["Y"], ref["psi"]], 1))
    return path
