"""Library exports: Nav2's state-lattice primitive file, and every trim and maneuver as JSON.

**Nav2.** ``nav2_smac_planner``'s lattice planner reads motion primitives from the JSON file
its generator (``nav2_smac_planner/lattice_primitives/generate_motion_primitives.py``)
writes. The layout below is that file's as we recall it from the generator's source and
its sample output (written from memory, not checked against a copy here; see
docs/export.md)::

    {"version": 1.0, "date_generated": "YYYY-MM-DD",
     "lattice_metadata": {"motion_model", "turning_radius", "grid_resolution",
                          "stopping_threshold", "num_of_headings", "heading_angles",
                          "number_of_trajectories"},
     "primitives": [{"trajectory_id", "start_angle_index", "end_angle_index",
                     "left_turn", "trajectory_radius", "trajectory_length",
                     "arc_length", "straight_length", "poses": [[x, y, yaw], ...]}]}

Poses are [m, m, rad] relative to the primitive's start at the origin, yaw in [0, 2π).
mplib's primitives are dynamically feasible paths (maneuvers and trim coasting), not
grid-snapped arcs: their end poses are exported as they are, the end heading index is the
nearest lattice heading, and each primitive carries ``mplib`` extras (name, kind, end
heading error) that Nav2's reader ignores.
"""

from __future__ import annotations

import math
from datetime import UTC, datetime
from typing import Any

import numpy as np

from mplib import __version__

NAV2_FORMAT_VERSION = 1.0
"""``version`` of the Nav2 lattice file written."""


def _coast_path(body_state: np.ndarray, duration: float, samples: int) -> np.ndarray:
    """[X, Y, ψ] (samples, 3) of coasting in a trim from the origin, exactly integrated."""
    vx, vy, r = (float(v) for v in body_state)
    t = np.linspace(0.0, duration, samples)
    v = complex(vx, vy)
    z = v * t if abs(r) < 1e-9 else v * (np.exp(1j * r * t) - 1.0) / (1j * r)
    return np.c_[z.real, z.imag, r * t]


def _relative(path: np.ndarray) -> np.ndarray:
    """The path (N, 3) moved and turned so that it starts at (0, 0, 0)."""
    x0, y0, psi0 = path[0]
    c, s = math.cos(psi0), math.sin(psi0)
    dx, dy = path[:, 0] - x0, path[:, 1] - y0
    return np.c_[c * dx + s * dy, -s * dx + c * dy, path[:, 2] - psi0]


def primitive_paths(lib, coast_time: float = 1.0, samples: int = 21) -> list[dict]:
    """Every maneuver, and ``coast_time`` [s] of coasting in every trim, as paths from the
    origin: ``{"name", "kind", "from", "to", "path": (N, 3) [m, m, rad]}``."""
    items = []
    for name, trim in lib.trims.items():
        items.append({"name": f"coast_{name}", "kind": "trim", "from": name, "to": name,
                      "path": _coast_path(trim.body_state, coast_time, samples)})
    for name, m in lib.maneuvers.items():
        items.append({"name": name, "kind": "maneuver", "from": m.from_trim, "to": m.to_trim,
                      "path": _relative(np.asarray(m.state[:, :3], dtype=float))})
    return items


def nav2_lattice(lib, *, num_of_headings: int = 16, grid_resolution: float = 0.05,
                 coast_time: float = 1.0, source: str = "") -> dict[str, Any]:
    """The Nav2 lattice-primitive document of a library (see the module doc).

    Each primitive is rotated to each of ``num_of_headings`` evenly spaced start headings.
    ``turning_radius`` [m] is the smallest v/|ψ̇| over the library's turning trims.
    """
    if num_of_headings < 1:
        raise ValueError(f"num_of_headings: expected >= 1, found {num_of_headings}")
    headings = 2 * np.pi * np.arange(num_of_headings) / num_of_headings
    paths = primitive_paths(lib, coast_time)
    radii = [float(np.hypot(*t.body_state[:2]) / abs(t.body_state[2]))
             for t in lib.trims.values() if abs(t.body_state[2]) > 1e-9]
    primitives = []
    for k, heading in enumerate(headings):
        c, s = math.cos(heading), math.sin(heading)
        for item in paths:
            p = item["path"]
            x, y = c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]
            yaw = np.mod(heading + p[:, 2], 2 * np.pi)
            end_index = int(np.round(np.mod(heading + p[-1, 2], 2 * np.pi)
                                     / (2 * np.pi / num_of_headings))) % num_of_headings
            error = math.remainder(heading + p[-1, 2] - headings[end_index], 2 * np.pi)
            length = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
            turn = float(p[-1, 2])
            primitives.append({
                "trajectory_id": len(primitives), "start_angle_index": k,
                "end_angle_index": end_index, "left_turn": bool(turn > 1e-9),
                "trajectory_radius": float(length / abs(turn)) if abs(turn) > 1e-9 else 0.0,
                "trajectory_length": length,
                "arc_length": length if abs(turn) > 1e-9 else 0.0,
                "straight_length": 0.0 if abs(turn) > 1e-9 else length,
                "poses": [[float(a), float(b), float(g)] for a, b, g in zip(x, y, yaw,
                                                                             strict=True)],
                "mplib": {"name": item["name"], "kind": item["kind"], "from": item["from"],
                          "to": item["to"], "end_heading_error_rad": error},
            })
    return {
        "version": NAV2_FORMAT_VERSION,
        "date_generated": datetime.now(UTC).strftime("%Y-%m-%d"),
        "lattice_metadata": {
            "motion_model": "ackermann",
            "turning_radius": min(radii) if radii else 0.0,
            "grid_resolution": grid_resolution,
            "stopping_threshold": 5,
            "num_of_headings": num_of_headings,
            "heading_angles": [float(h) for h in headings],
            "number_of_trajectories": len(primitives),
            "mplib": {"version": __version__, "library": source, "mu": lib.mu,
                      "coast_time_s": coast_time,
                      "note": "dynamically feasible primitives of mplib (trims and maneuvers, "
                              "Gray et al. 2012); end poses are not snapped to the grid"},
        },
        "primitives": primitives,
    }


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        if np.iscomplexobj(value):
            return np.stack([value.real, value.imag], axis=-1).tolist()
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def library_json(lib) -> dict[str, Any]:
    """Every trim and maneuver of a library with all its arrays (complex eigenvalues as
    [re, im] pairs), plus the provenance."""
    from dataclasses import fields

    def record(r) -> dict:
        return {f.name: _jsonable(getattr(r, f.name)) for f in fields(r)}

    return {
        "format": "mplib-library-json", "version": 1, "mplib_version": __version__,
        "library": str(lib.path), "schema_version": lib.schema_version, "mu": lib.mu,
        "vehicle_hash": lib.vehicle_hash, "config_hash": lib.config_hash,
        "vehicle": _jsonable(lib.vehicle),
        "trims": {name: record(t) for name, t in lib.trims.items()},
        "maneuvers": {name: record(m) for name, m in lib.maneuvers.items()},
    }
