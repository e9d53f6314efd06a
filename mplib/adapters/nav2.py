"""Library exports: Nav2's state-lattice primitive file, and every trim and maneuver as JSON.

**Nav2.** The Smac State Lattice planner (``nav2_smac_planner``) reads the JSON file its
generator writes (format: ``lattice_primitives/README.md``; loader: ``utils.hpp``
``fromJsonToMetaData`` / ``fromJsonToMotionPrimitive``; use: ``node_lattice.cpp``). A Nav2
node is only (x, y, heading bin), so Nav2 may follow any primitive by any primitive that
starts in the bin it ends in. The lattice written here is therefore built around *one*
trim, the straight trim of the chosen speed: every primitive starts and ends in it, so
every chaining Nav2 makes is a sequence of feasible maneuvers.

* **straight**: coasting in the straight trim to a lattice point on the start heading;
* **turns** (and with ``drift``, **drifts**): the library's entry maneuver into a turning
  trim T, T held, and T's exit maneuver back to the straight trim;
* **lane changes**: the library's straight-to-straight maneuvers with a lateral offset.

Each one ends exactly on Nav2's lattice: the heading set is the generator's (angles of the
integer offsets on the border of a square, N a multiple of 8), the hold time puts the
nominal end heading on the first bin the maneuver can reach, and the last maneuver of the
chain is solved again with the maneuver OCP (:meth:`ManeuverOptimizer.solve`) with its
end pose fixed on the nearest grid cell and that bin. Poses are resampled about one cell
apart from the optimal trajectory, yaw being the body heading ψ.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from mplib import __version__
from mplib.errors import ConfigError, SolveError
from mplib.jsonable import jsonable
from mplib.planning.geometry import compose, relative
from mplib.planning.motion import trim_arc
from mplib.progress import Progress, Step

NAV2_FORMAT_VERSION = 1.0
"""``version`` of the Nav2 lattice file written."""

SPEED_TOLERANCE = 0.01
"""Relative speed difference [-] within which a trim counts as one of the lattice's speed."""

STRAIGHT_CURVATURE = 1e-4
"""Path curvature [1/m] below which a piece of a primitive counts as straight."""

END_TOLERANCE = 1e-6
"""Largest accepted end-pose error off the cell [m] and off the bin [rad]."""

TWO_PI = 2.0 * math.pi


def heading_offsets(num_of_headings: int) -> list[tuple[int, int]]:
    """The lattice headings as integer grid offsets (dx, dy), by angle in [0, 2π).

    As Nav2's generator (``_get_heading_discretization``): the integer points on the border
    of the square of half side N/8, so that a straight line at every heading passes through
    grid points. N must be a positive multiple of 8 (and so even, as Nav2's reverse-bin
    arithmetic ``theta - N/2`` needs).
    """
    if num_of_headings < 8 or num_of_headings % 8:
        raise ConfigError(f"--headings: expected a multiple of 8 (Nav2's heading set; odd "
                          f"numbers break its reverse bins), found {num_of_headings}")
    h = num_of_headings // 8
    border = {(i, j) for i in range(-h, h + 1) for j in range(-h, h + 1)
              if max(abs(i), abs(j)) == h}
    return sorted(border, key=lambda p: math.atan2(p[1], p[0]) % TWO_PI)


def heading_angles(num_of_headings: int) -> list[float]:
    """The lattice headings [rad] in [0, 2π) (Nav2's ``heading_angles``)."""
    return [math.atan2(j, i) % TWO_PI for i, j in heading_offsets(num_of_headings)]


@dataclass(frozen=True)
class PrimitiveKind:
    """One primitive of the lattice, as a chain of the library's trims and maneuvers.

    ``entry`` (straight → ``hold``) and ``last`` (``hold`` → straight, or a lane change
    straight → straight) name library maneuvers; the straight coast has neither.
    """

    name: str
    kind: str  # "straight" | "turn" | "drift" | "lane_change"
    base: str
    hold: str | None = None
    entry: str | None = None
    last: str | None = None


def _speed(trim) -> float:
    return float(math.hypot(*trim.body_state[:2]))


def lattice_kinds(lib, speed: float, drift: bool = False) -> list[PrimitiveKind]:
    """The primitives of the lattice at ``speed`` [m/s] (see the module doc).

    Raises
    ------
    ConfigError
        The library has no straight trim at that speed.
    """
    def at_speed(t) -> bool:
        return abs(_speed(t) - speed) <= SPEED_TOLERANCE * speed

    straights = [n for n, t in lib.trims.items() if abs(t.body_state[2]) < 1e-9]
    base = [n for n in straights if at_speed(lib.trims[n])]
    if not base:
        found = ", ".join(f"{n} {_speed(lib.trims[n]):g} m/s" for n in straights) or "none"
        raise ConfigError(f"--speed {speed:g}: the library has no straight trim at that "
                          f"speed (straight trims: {found})")
    s = base[0]
    kinds = [PrimitiveKind(f"coast_{s}", "straight", s)]
    by_ends = {(m.from_trim, m.to_trim): n for n, m in lib.maneuvers.items()}
    for name, t in lib.trims.items():
        if abs(t.body_state[2]) < 1e-9 or (s, name) not in by_ends or (name, s) not in by_ends:
            continue
        kind = "turn" if at_speed(t) else "drift"
        if kind == "drift" and not drift:
            continue
        kinds.append(PrimitiveKind(f"through_{name}", kind, s, name, by_ends[(s, name)],
                                   by_ends[(name, s)]))
    for name, m in lib.maneuvers.items():
        if m.from_trim == s and m.to_trim == s and abs(m.displacement[1]) > 1e-6:
            kinds.append(PrimitiveKind(name, "lane_change", s, last=name))
    return kinds


@dataclass
class _Solved:
    """A primitive from start heading bin k: its trajectory in the world frame from (0, 0)."""

    kind: PrimitiveKind
    start_index: int
    end_index: int
    cell: tuple[int, int]
    t: np.ndarray  # (N,) [s]
    state: np.ndarray  # (N, 6) [X, Y, ψ (unwrapped), ẋ, ẏ, ψ̇]
    position_error: float
    heading_error: float
    iterations: int


class _LatticeSolver:
    """Solves the primitives of one lattice (library, speed, grid, headings)."""

    def __init__(self, lib, resolution: float, num_of_headings: int, coast_time: float):
        from mplib.primitives.maneuvers import (
            ManeuverOptimizer,
            Trim,
            maneuvers_config_from_yaml_text,
        )
        from mplib.vehicle.model import VehicleModel
        from mplib.vehicle.params import vehicle_from_yaml_text

        self.lib, self.resolution, self.coast_time = lib, resolution, coast_time
        self.offsets = heading_offsets(num_of_headings)
        self.angles = heading_angles(num_of_headings)
        config = maneuvers_config_from_yaml_text(lib.configs["maneuvers"], "library maneuvers")
        model = VehicleModel(vehicle_from_yaml_text(lib.configs["vehicle"]), lib.mu)
        self.optimizer = ManeuverOptimizer(model, config)
        self.trims = {n: Trim(n, t.body_state, t.input) for n, t in lib.trims.items()}

    def solve(self, kind: PrimitiveKind, k: int) -> _Solved:
        """The primitive from heading bin ``k``, ending exactly on a cell and a bin.

        Raises
        ------
        SolveError
            The OCP failed, or its end is off the lattice by more than END_TOLERANCE.
        """
        from mplib.primitives.maneuvers import ManeuverSpec

        if kind.kind == "straight":
            return self._straight(kind, k)
        lib, start = self.lib, np.array([0.0, 0.0, self.angles[k]])
        last = lib.maneuvers[kind.last]
        if kind.entry is None:
            t0, state0, offset = np.zeros(0), np.zeros((0, 6)), 0.0
            seg_start, hold_time, target_index, change = start, 0.0, k, 0.0
        else:
            entry = lib.maneuvers[kind.entry]
            t0, state0, offset = entry.t[:-1], _placed(start, entry.state)[:-1], entry.t[-1]
            seg_start = compose(start, entry.displacement, wrap=False)
            rate = float(lib.trims[kind.hold].body_state[2])
            turn0 = float(entry.displacement[2] + last.displacement[2])
            target_index, change = self._first_bin(k, turn0, rate)
            hold_time = (change - turn0) / rate
        target_heading = self.angles[k] + change
        held = trim_arc(lib.trims[last.from_trim].body_state, seg_start, [hold_time])[-1]
        nominal = compose(held, last.displacement, wrap=False)
        cell = tuple(int(c) for c in np.round(nominal[:2] / self.resolution))
        target = np.r_[np.array(cell) * self.resolution, target_heading]
        end_pose = relative(seg_start, target)
        end_pose[2] = target_heading - seg_start[2]
        spec = ManeuverSpec(name=kind.name, from_trim=last.from_trim, to_trim=last.to_trim,
                            duration=float(last.duration) + hold_time)
        # a maneuver mplib build solved under a bound on the front tires' utilisation keeps it
        margin = last.extra.get("utilisation_margin")
        bound = None if margin is None else [float(margin)] * 2 + [math.inf] * 2
        r = self.optimizer.solve(spec, self.trims[last.from_trim], self.trims[last.to_trim],
                                 max_utilisation=bound, end_pose=end_pose)
        if not r.success:
            raise SolveError(f"{kind.name} from heading {k} ({self.angles[k]:.4f} rad) onto "
                             f"cell {cell}: {r.status}: {r.message}; nothing was written")
        t = np.r_[t0, offset + r.t]
        state = np.r_[state0, _placed(seg_start, r.state)]
        return self._finish(kind, k, target_index, cell, t, state, target_heading,
                            r.iterations)

    def _change(self, k: int, j: int, rate: float) -> float:
        """Heading change [rad] from bin k to bin j turning the way of ``rate`` (left for
        ``rate`` > 0), of magnitude in (0, 2π]."""
        sign = 1.0 if rate > 0 else -1.0
        d = (sign * (self.angles[j] - self.angles[k])) % TWO_PI
        return sign * (d if d > 0 else TWO_PI)

    def _first_bin(self, k: int, turn0: float, rate: float) -> tuple[int, float]:
        """The first bin the turn reaches holding the trim for a time ≥ 0, and the change."""
        changes = [(abs(self._change(k, j, rate)), j) for j in range(len(self.angles))]
        change, j = min(c for c in changes if c[0] >= abs(turn0) - 1e-12)
        return j, math.copysign(change, rate)

    def _straight(self, kind: PrimitiveKind, k: int) -> _Solved:
        trim = self.lib.trims[kind.base]
        dx, dy = self.offsets[k]
        step = math.hypot(dx, dy) * self.resolution
        count = max(1, round(_speed(trim) * self.coast_time / step))
        duration = count * step / _speed(trim)
        t = np.linspace(0.0, duration, 3)
        poses = trim_arc(trim.body_state, [0.0, 0.0, self.angles[k]], t)
        state = np.c_[poses, np.tile(trim.body_state, (t.size, 1))]
        return self._finish(kind, k, k, (count * dx, count * dy), t, state, self.angles[k], 0)

    def _finish(self, kind, k, j, cell, t, state, heading, iterations) -> _Solved:
        end = state[-1]
        position_error = float(np.hypot(*(end[:2] - np.array(cell) * self.resolution)))
        heading_error = abs(math.remainder(end[2] - heading, TWO_PI))
        if position_error > END_TOLERANCE or heading_error > END_TOLERANCE:
            raise SolveError(f"{kind.name} from heading {k}: ends {position_error:.2g} m off "
                             f"its cell and {heading_error:.2g} rad off its bin (tolerance "
                             f"{END_TOLERANCE:g}); nothing was written")
        return _Solved(kind, k, j, cell, t, state, position_error, heading_error, iterations)


def _placed(start: np.ndarray, state: np.ndarray) -> np.ndarray:
    """A maneuver's states (N, 6) from a start pose at the origin placed at ``start``."""
    return np.c_[compose(start, state[:, :3], wrap=False), state[:, 3:6]]


def resample(t: np.ndarray, state: np.ndarray, step: float) -> dict[str, Any]:
    """Poses about ``step`` [m] apart along a trajectory, and its Nav2 lengths.

    ``state`` (N, 6) is [X m, Y m, ψ rad, ẋ m/s, ẏ m/s, ψ̇ rad/s] at the times ``t`` [s].
    X, Y, ψ are interpolated by cubic Hermite splines on their exact rates (the body velocity
    turned by ψ); the path is cut into ceil(length / step) pieces of equal arc length and a
    pose written at the end of each, so the first pose is one step out and the last is the
    end (Nav2's generator writes them so). yaw is the body heading ψ, not the course.

    Returns ``{"poses": (n, 3), "trajectory_length", "arc_length", "straight_length",
    "trajectory_radius", "turn"}`` [m, rad]; ``arc_length`` is the length where the path's
    curvature is at least :data:`STRAIGHT_CURVATURE`, ``trajectory_radius`` that length over
    the course change along it, ``turn`` the net course change.
    """
    from scipy.interpolate import CubicHermiteSpline

    psi, vx, vy = state[:, 2], state[:, 3], state[:, 4]
    rates = np.c_[vx * np.cos(psi) - vy * np.sin(psi), vx * np.sin(psi) + vy * np.cos(psi),
                  state[:, 5]]
    spline = CubicHermiteSpline(t, state[:, :3], rates)
    chord = float(np.sum(np.hypot(*np.diff(state[:, :2], axis=0).T)))
    dense = np.linspace(t[0], t[-1], max(200, math.ceil(20 * chord / step)) + 1)
    xy = spline(dense)[:, :2]
    ds = np.hypot(*np.diff(xy, axis=0).T)
    s = np.r_[0.0, np.cumsum(ds)]
    length = float(s[-1])
    velocity = spline(dense, 1)[:, :2]
    course = np.unwrap(np.arctan2(velocity[:, 1], velocity[:, 0]))
    dchi = np.abs(np.diff(course))
    curved = dchi >= STRAIGHT_CURVATURE * ds
    arc = float(np.sum(ds[curved]))
    turning = float(np.sum(dchi[curved]))
    count = max(1, math.ceil(length / step - 1e-9))
    at = np.interp(np.linspace(0.0, length, count + 1)[1:], s, dense)
    at[-1] = t[-1]
    return {"poses": spline(at), "trajectory_length": length, "arc_length": arc,
            "straight_length": length - arc,
            "trajectory_radius": arc / turning if turning > 0 else 0.0,
            "turn": float(course[-1] - course[0])}


def _quarter_turn(xy: np.ndarray, quarters: int) -> np.ndarray:
    """Points (..., 2) turned by quarters·90° about the origin, exactly (no rounding)."""
    x, y = xy[..., 0], xy[..., 1]
    return [np.stack([x, y], -1), np.stack([-y, x], -1), np.stack([-x, -y], -1),
            np.stack([y, -x], -1)][quarters % 4]


def _yaw(angle: np.ndarray) -> np.ndarray:
    """Angles [rad] in [0, 2π) (np.mod alone gives 2π for a tiny negative angle)."""
    out = np.mod(angle, TWO_PI)
    return np.where(out >= TWO_PI, 0.0, out)


def _primitive(solved: _Solved, quarters: int, record: dict,
               lattice: _LatticeSolver) -> dict[str, Any]:
    """The Nav2 primitive of a solved primitive turned by quarters·90°."""
    n = len(lattice.angles)
    k = (solved.start_index + quarters * n // 4) % n
    j = (solved.end_index + quarters * n // 4) % n
    poses = record["poses"]
    xy = _quarter_turn(poses[:, :2], quarters)
    yaw = _yaw(poses[:, 2] + quarters * math.pi / 2)
    # the end on its cell and bin exactly (the solve's errors are reported, < END_TOLERANCE)
    xy[-1] = _quarter_turn(np.array(solved.cell, float), quarters) * lattice.resolution
    yaw[-1] = lattice.angles[j]
    end_local = relative(solved.state[0, :3], solved.state[-1, :3])
    kind = solved.kind
    left = record["turn"] > 1e-9 or (abs(record["turn"]) <= 1e-9 and end_local[1] >= -1e-9)
    trims = [kind.base] + ([kind.hold] if kind.hold else []) + [kind.base]
    return {
        "trajectory_id": 0, "start_angle_index": k, "end_angle_index": j,
        "left_turn": bool(left), "trajectory_radius": record["trajectory_radius"],
        "trajectory_length": record["trajectory_length"],
        "arc_length": record["arc_length"], "straight_length": record["straight_length"],
        "poses": [[float(a), float(b), float(c)] for (a, b), c in zip(xy, yaw, strict=True)],
        "mplib": {"name": kind.name, "kind": kind.kind, "trims": trims,
                  "start_trim": kind.base, "end_trim": kind.base,
                  "maneuvers": [m for m in (kind.entry, kind.last) if m],
                  "duration_s": float(solved.t[-1]),
                  "end_cell": [int(c) for c in _quarter_turn(np.array(solved.cell), quarters)],
                  "end_position_error_m": solved.position_error,
                  "end_heading_error_rad": solved.heading_error,
                  "ocp_iterations": solved.iterations},
    }


def nav2_lattice(lib, *, speed: float, grid_resolution: float, num_of_headings: int,
                 drift: bool = False, coast_time: float = 1.0, source: str = "",
                 progress: Progress | None = None) -> dict[str, Any]:
    """The Nav2 lattice-primitive document of a library at one trim speed (module doc).

    Parameters
    ----------
    lib : Library
    speed : float
        Trim speed of the lattice [m/s]: its straight trim, and the turning trims of that
        speed (with ``drift`` also the other turning trims entered from and left to it).
    grid_resolution : float
        Nav2's costmap resolution [m]; every primitive ends on a cell of it.
    num_of_headings : int
        A multiple of 8 (:func:`heading_offsets`).
    coast_time : float
        About how long the straight primitive coasts [s] (a whole number of lattice steps).
    source : str
        The library's name for the file's provenance (a file name, never a local path).
    progress : Progress, optional
        Told each ``"primitives"`` :class:`~mplib.progress.Step`: primitives solved (at a
        start heading) of all.

    Raises
    ------
    ConfigError, SolveError
    """
    if not (grid_resolution > 0 and math.isfinite(grid_resolution)):
        raise ConfigError(f"--grid-resolution: expected a length > 0 [m], found "
                          f"{grid_resolution}")
    angles = heading_angles(num_of_headings)
    kinds = lattice_kinds(lib, speed, drift)
    lattice = _LatticeSolver(lib, grid_resolution, num_of_headings, coast_time)
    quarter = num_of_headings // 4
    primitives: list[dict] = []
    jobs = [(kind, k) for kind in kinds for k in range(quarter)]
    if progress is not None:
        progress(Step("primitives", 0, len(jobs)))
    for done, (kind, k) in enumerate(jobs, 1):
        solved = lattice.solve(kind, k)
        record = resample(solved.t, solved.state, grid_resolution)
        primitives += [_primitive(solved, q, record, lattice) for q in range(4)]
        if progress is not None:
            progress(Step("primitives", done, len(jobs)))
    primitives.sort(key=lambda p: p["start_angle_index"])  # stable: kinds stay in order
    for i, p in enumerate(primitives):
        p["trajectory_id"] = i
    held = [lib.trims[k.hold] for k in kinds if k.hold]
    used = sorted({k.base for k in kinds} | {k.hold for k in kinds if k.hold})
    return {
        "version": NAV2_FORMAT_VERSION,
        "date_generated": datetime.now(UTC).strftime("%Y-%m-%d"),
        "lattice_metadata": {
            "motion_model": "ackermann",
            "turning_radius": min((_speed(t) / abs(float(t.body_state[2])) for t in held),
                                  default=0.0),
            "grid_resolution": grid_resolution,
            "num_of_headings": num_of_headings,
            "heading_angles": angles,
            "number_of_trajectories": len(primitives),
            "mplib": {
                "version": __version__, "library": Path(source).name if source else "",
                "mu": lib.mu, "speed_mps": speed, "base_trim": kinds[0].base,
                "drift": drift, "coast_time_s": coast_time,
                "trims": {n: {"body_state": [float(v) for v in lib.trims[n].body_state]}
                          for n in used},
                "max_end_position_error_m": max(p["mplib"]["end_position_error_m"]
                                                for p in primitives),
                "max_end_heading_error_rad": max(p["mplib"]["end_heading_error_rad"]
                                                 for p in primitives),
                "allow_reverse_expansion": False,
                "note": ("dynamically feasible primitives of mplib (Gray et al. 2012), each "
                         "starting and ending in the straight trim base_trim, so any chaining "
                         "is feasible; none may be replayed backwards: keep Nav2's "
                         "allow_reverse_expansion false"),
            },
        },
        "primitives": primitives,
    }


def _pick(doc: dict[str, Any], name: str, start_bin: int) -> dict[str, Any]:
    for p in doc["primitives"]:
        if p["mplib"]["name"] == name and p["start_angle_index"] == start_bin:
            return p
    raise ConfigError(f"the lattice has no primitive {name!r} from heading bin {start_bin}")


def chain_nav2(doc: dict[str, Any], names: list[str], start_bin: int = 0) -> list[np.ndarray]:
    """The world paths (n+1, 3) [m, m, rad] of primitives chained as Nav2 chains them, from
    (0, 0) at ``heading_angles[start_bin]``: the next node is the node plus the last pose,
    in the bin ``end_angle_index`` (node_lattice.cpp, getNeighbors lines 413-416; the path
    as addNodeToPath lines 497-513 writes it)."""
    angles = doc["lattice_metadata"]["heading_angles"]
    node, b, paths = np.zeros(2), start_bin, []
    for name in names:
        p = _pick(doc, name, b)
        poses = np.array(p["poses"])
        paths.append(np.r_[[[*node, angles[b]]], np.c_[node + poses[:, :2], poses[:, 2]]])
        node, b = node + poses[-1, :2], p["end_angle_index"]
    return paths


def chain_mplib(doc: dict[str, Any], names: list[str], start_bin: int = 0) -> list[np.ndarray]:
    """The same primitives chained as mplib chains a plan: each path, taken relative to its
    start, placed at the previous path's end pose (SE(2) composition, no snapping); the
    primitive used is the one from the bin nearest the heading reached (Nav2's
    getClosestAngularBin, node_lattice.cpp lines 164-177)."""
    angles = np.array(doc["lattice_metadata"]["heading_angles"])
    pose, paths = np.array([0.0, 0.0, angles[start_bin]]), []
    for name in names:
        b = int(np.argmin(np.abs(np.remainder(angles - pose[2] + math.pi, TWO_PI) - math.pi)))
        poses = np.array(_pick(doc, name, b)["poses"])
        rel = relative(np.array([0.0, 0.0, angles[b]]), np.r_[[[0.0, 0.0, angles[b]]], poses])
        path = compose(pose, rel, wrap=False)
        paths.append(path)
        pose = path[-1]
    return paths


def default_chain(doc: dict[str, Any]) -> list[str]:
    """A sequence of the lattice's primitives for the picture: two left turns, the
    straight, a left lane change, a right turn, the straight and a left drift (those the
    file has)."""
    first: dict[str, list[str]] = {}
    for p in doc["primitives"]:
        if p["start_angle_index"] == 0:
            m = p["mplib"]
            first.setdefault(f"{m['kind']}_{'left' if p['left_turn'] else 'right'}", []).append(
                m["name"])
    order = ["turn_left", "turn_left", "straight_left", "lane_change_left", "turn_right",
             "straight_left", "drift_left"]
    return [first[key][0] for key in order if key in first]


def library_json(lib) -> dict[str, Any]:
    """Every trim and maneuver of a library with all its arrays (complex eigenvalues as
    [re, im] pairs), plus the provenance (the library by its file name; docs/export.md)."""
    from dataclasses import fields

    def record(r) -> dict:
        return {f.name: jsonable(getattr(r, f.name)) for f in fields(r)}

    return {
        "format": "mplib-library-json", "version": 1, "mplib_version": __version__,
        "library": lib.path.name, "schema_version": lib.schema_version, "mu": lib.mu,
        "vehicle_hash": lib.vehicle_hash, "config_hash": lib.config_hash,
        "vehicle": jsonable(lib.vehicle),
        "trims": {name: record(t) for name, t in lib.trims.items()},
        "maneuvers": {name: record(m) for name, m in lib.maneuvers.items()},
    }


EXPORT_KINDS = {
    "nav2": ('"lattice_metadata"', "a Nav2 lattice file"),
    "json": ('"mplib-library-json"', "an mplib library JSON export"),
}
"""Each export's marker (text in the first 4 KiB of a file it wrote, so that an earlier
export of the same kind may be replaced) and what a refusal calls it."""


def export_text(payload: dict[str, Any]) -> str:
    """The JSON text of an export (:func:`nav2_lattice`, :func:`library_json`)."""
    return json.dumps(payload, indent=1, allow_nan=False)


def write_export(path: Path, payload: dict[str, Any], kind: str, *, overwrite: bool = False,
                 inputs: list[Path] | None = None) -> None:
    """Write an export of ``kind`` (a key of :data:`EXPORT_KINDS`) to the ``.json`` file
    ``path``, atomically; an existing file is replaced only if it is an earlier export of
    the same kind, or with ``overwrite`` a text file of the user's (never an input)."""
    from mplib.library.writer import atomic_text

    marker, what = EXPORT_KINDS[kind]

    def replaceable(existing: Path) -> bool:
        with open(existing, "rb") as f:
            return marker.encode() in f.read(4096)

    if path.suffix.lower() != ".json":
        raise ConfigError(f"--out {path}: expected a file name ending in .json")
    atomic_text(path, export_text(payload) + "\n", kind=what, replaceable=replaceable,
                overwrite=overwrite, inputs=inputs or [])


def nav2_targets(library: str, out: Path, *, mu: float | None = None,
                 picture: bool = False) -> list[tuple[Path, Path]]:
    """The (library file, lattice file) pairs ``mplib export nav2`` writes.

    A library (file or shipped name) gives itself and ``out``, a ``.json`` name. A family's
    ``index.json`` gives each member (only those of road friction ``mu`` [-] if given) and
    ``out/<member>.json``; ``out`` is then a folder (created) and no ``picture`` may be
    asked for (it draws one lattice).

    Raises
    ------
    ConfigError
        ``out`` of the wrong kind, no member of ``mu``, or a picture of an index.
    """
    from mplib.library.index import is_family_index, read_index
    from mplib.resources import library_file

    if not is_family_index(library):
        if out.suffix.lower() != ".json":
            raise ConfigError(f"--out {out}: expected a file name ending in .json")
        return [(library_file(library), out)]
    members = read_index(library).libraries
    if mu is not None:
        members = [m for m in members if abs(m["mu"] - mu) <= 1e-9]
        if not members:
            raise ConfigError(f"--mu {mu:g}: no member of {library} has that mu")
    if out.suffix:
        raise ConfigError(f"--out {out}: an index exports one file per member; expected a "
                          "folder")
    if picture:
        raise ConfigError("--png draws one lattice: give one library, not an index")
    out.mkdir(parents=True, exist_ok=True)
    return [(Path(m["path"]), out / f"{Path(m['path']).stem}.json") for m in members]
