"""What Nav2's Smac State Lattice planner assumes of a lattice file, checked in Python.

Each check names the lines of Nav2's source it comes from (ros-navigation/navigation2 at
a3a97043ee93d92fe8d70ec56d183933169beb1c, nav2_smac_planner; copies in ../shared/nav2/):
``utils.hpp`` (the JSON loader) and ``node_lattice.cpp`` (the planner's use of it).
:func:`loader_problems` returns every problem found, as one line each ([] = accepted).
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi
ON_LATTICE = 1e-6
"""End-pose tolerance [m, rad]: Nav2 keeps the continuous end (getNeighbors, lines 447-451)."""


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _metadata_problems(meta) -> list[str]:
    # utils.hpp 117-125 fromJsonToMetaData: json.at(key).get_to(...) throws on a missing key
    # or a value of another JSON type (float/float/unsigned int/vector<float>/unsigned
    # int/string).
    problems = []
    types = {"turning_radius": _is_number, "grid_resolution": _is_number,
             "num_of_headings": _is_int, "number_of_trajectories": _is_int,
             "motion_model": lambda v: isinstance(v, str),
             "heading_angles": lambda v: isinstance(v, list) and all(map(_is_number, v))}
    for key, ok in types.items():
        if key not in meta or not ok(meta[key]):
            problems.append(f"lattice_metadata.{key}: missing or of the wrong type "
                            "(utils.hpp 119-124)")
    if problems:
        return problems
    n, angles = meta["num_of_headings"], meta["heading_angles"]
    # node_lattice.cpp 74, 110-115, 164-182: bins index heading_angles, N of them
    if n < 1 or len(angles) != n:
        problems.append(f"num_of_headings {n} != {len(angles)} heading_angles "
                        "(node_lattice.cpp 74, 110-115)")
    # node_lattice.cpp 235-238: fmod(angle, 2π) / bin_size is the collision checker's bin
    if not all(0.0 <= a < TWO_PI for a in angles) or angles != sorted(angles):
        problems.append("heading_angles: expected increasing angles in [0, 2π) "
                        "(node_lattice.cpp 235-238)")
    # node_lattice.cpp 131-145, 423-434: reverse bins are theta - N/2 (integer): N even
    if n % 2:
        problems.append(f"num_of_headings {n} is odd: the reverse bin theta - N/2 "
                        "(node_lattice.cpp 133, 426) is not the opposite heading")
    if meta["grid_resolution"] <= 0 or meta["turning_radius"] < 0:
        problems.append("grid_resolution must be > 0 and turning_radius >= 0 "
                        "(node_lattice.cpp 82-87, 259)")
    # node_lattice.cpp 77-89: omni, or Dubins / Reeds-Shepp for the others
    if meta["motion_model"] not in ("ackermann", "diff", "omni"):
        problems.append(f"motion_model {meta['motion_model']!r}: expected ackermann, diff "
                        "or omni (node_lattice.cpp 77-89)")
    return problems


def _primitive_problems(p, i, n, res, angles) -> list[str]:
    where = f"primitives[{i}]"
    # utils.hpp 144-161 fromJsonToMotionPrimitive; 132-137 fromJsonToPose
    types = {"trajectory_id": _is_int, "start_angle_index": _is_int,
             "end_angle_index": _is_int, "trajectory_radius": _is_number,
             "trajectory_length": _is_number, "arc_length": _is_number,
             "straight_length": _is_number, "left_turn": lambda v: isinstance(v, bool),
             "poses": lambda v: isinstance(v, list) and len(v) > 0 and all(
                 isinstance(q, list) and len(q) == 3 and all(map(_is_number, q)) for q in v)}
    bad = [k for k, ok in types.items() if k not in p or not ok(p[k])]
    if bad:
        return [f"{where}: {', '.join(bad)} missing or of the wrong type (utils.hpp 132-160)"]
    problems = []
    start, end = p["start_angle_index"], p["end_angle_index"]
    # node_lattice.cpp 122, 179-182, 416: indices into the bins and heading_angles
    if not (0 <= start < n and 0 <= end < n) or p["trajectory_id"] < 0:
        return [f"{where}: angle indices {start}, {end} outside 0..{n - 1} "
                "(node_lattice.cpp 122, 179-182)"]
    poses = np.array(p["poses"], float)
    # node_lattice.cpp 236-238, 275-277: yaw is taken modulo 2π as a bin fraction
    if not np.all((poses[:, 2] >= 0.0) & (poses[:, 2] < TWO_PI)):
        problems.append(f"{where}: yaw outside [0, 2π)")
    # node_lattice.cpp 413-416, 436-451: the next node is the node + end / resolution in
    # bin end_angle_index; an end off its cell or bin is snapped in the index but kept in
    # the pose, so every successor is shifted
    cell = poses[-1, :2] / res
    if np.max(np.abs(cell - np.round(cell))) * res > ON_LATTICE:
        problems.append(f"{where}: ends at {poses[-1, :2].tolist()} m, off the grid of "
                        f"{res:g} m (node_lattice.cpp 413-416)")
    if abs(math.remainder(poses[-1, 2] - angles[end], TWO_PI)) > ON_LATTICE:
        problems.append(f"{where}: end yaw {poses[-1, 2]:.6f} is not bin {end} "
                        f"({angles[end]:.6f}) (node_lattice.cpp 416)")
    # node_lattice.cpp 259-262, 498-500: poses are relative to the node at (0, 0), which
    # heads at heading_angles[start_angle_index]; the first pose is one step out
    steps = np.hypot(*np.diff(np.r_[[[0.0, 0.0]], poses[:, :2]], axis=0).T)
    diagonal = math.sqrt(2.0) * res
    # node_lattice.cpp 250-291: only poses more than a cell diagonal from the last checked
    # one are collision-checked, so the poses must be at most a diagonal apart to leave no
    # unchecked gap longer than two cells
    if steps.max() > diagonal * (1 + 1e-9):
        problems.append(f"{where}: poses up to {steps.max():.4g} m apart, more than a cell "
                        f"diagonal {diagonal:.4g} m (node_lattice.cpp 250-291)")
    # node_lattice.cpp 311-314: the cost is trajectory_length / resolution
    polyline = float(steps.sum())
    if abs(p["trajectory_length"] - polyline) > 0.01 * polyline + 1e-6:
        problems.append(f"{where}: trajectory_length {p['trajectory_length']:.6g} m, the "
                        f"poses {polyline:.6g} m (node_lattice.cpp 311-312)")
    if abs(p["arc_length"] + p["straight_length"] - p["trajectory_length"]) > 1e-3 or min(
            p["arc_length"], p["straight_length"]) < 0:
        problems.append(f"{where}: arc_length + straight_length != trajectory_length "
                        "(lattice_primitives README)")
    # node_lattice.cpp 335-347: arc_length < 0.001 is costed as straight; a primitive that
    # turns or moves sideways must not be
    chord = poses[-1, :2] / max(np.hypot(*poses[-1, :2]), 1e-12)
    lateral = np.abs(poses[:, 0] * chord[1] - poses[:, 1] * chord[0])
    straight = start == end and lateral.max() <= res / 2
    if p["arc_length"] < 0.001 and not straight:
        problems.append(f"{where}: arc_length {p['arc_length']:g} costs a turning primitive "
                        "as straight (node_lattice.cpp 335-337)")
    if p["arc_length"] < 0.001 and p["trajectory_radius"] != 0.0:
        problems.append(f"{where}: a straight primitive with trajectory_radius != 0 "
                        "(lattice_primitives README)")
    return problems


def loader_problems(doc) -> list[str]:
    """Every assumption of Nav2's loader and planner that the document breaks (module doc)."""
    if not isinstance(doc, dict) or not isinstance(doc.get("lattice_metadata"), dict) or (
            not isinstance(doc.get("primitives"), list)):
        # node_lattice.cpp 95, 160: json["primitives"], j["lattice_metadata"]
        return ["expected lattice_metadata and primitives (node_lattice.cpp 95, 160)"]
    meta, prims = doc["lattice_metadata"], doc["primitives"]
    problems = _metadata_problems(meta)
    if problems:
        return problems
    n, res, angles = meta["num_of_headings"], meta["grid_resolution"], meta["heading_angles"]
    if meta["number_of_trajectories"] != len(prims):
        problems.append(f"number_of_trajectories {meta['number_of_trajectories']} != "
                        f"{len(prims)} primitives (utils.hpp 123)")
    for i, p in enumerate(prims):
        problems += _primitive_problems(p, i, n, res, angles)
    if problems:
        return problems
    # node_lattice.cpp 93-107, 122: consecutive runs of one start_angle become group 0, 1,
    # ...; a node in bin b expands group b, so the runs must be 0, 1, ..., N-1 in order,
    # none missing (a primitive for every start heading)
    starts = [p["start_angle_index"] for p in prims]
    runs = [s for i, s in enumerate(starts) if i == 0 or s != starts[i - 1]]
    if runs != list(range(n)):
        problems.append(f"start_angle_index runs {runs[:8]}...: expected 0, 1, ..., {n - 1} "
                        "each once, in order (node_lattice.cpp 93-107, 122)")
    # node_lattice.cpp 122-125, 407-416: every primitive of bin b may follow any primitive
    # ending in b; with mplib's trims recorded, each such successor must start in the trim
    # its predecessor ends in
    if all("mplib" in p for p in prims):
        starts_in = {}
        for p in prims:
            starts_in.setdefault(p["start_angle_index"], set()).add(p["mplib"]["start_trim"])
        for i, p in enumerate(prims):
            other = starts_in.get(p["end_angle_index"], set()) - {p["mplib"]["end_trim"]}
            if other:
                problems.append(f"primitives[{i}] ends in trim {p['mplib']['end_trim']!r}; "
                                f"Nav2 may follow it by primitives starting in "
                                f"{sorted(other)} (node_lattice.cpp 122, 407-416)")
    return problems
