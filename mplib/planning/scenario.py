"""Scenario files: one format for the DP solver, the runtime planner and the simulator.

A scenario (``docs/scenarios.md``) names the vehicle, the road friction μ, the road, the
start pose and trim, the reference η_ref, the obstacles, the target set, the primitives
allowed, the cost weights of eq. 11–12, the DP grid of eq. 13 and the closed-loop
settings. :func:`load_scenario` validates it; the ``build_*`` helpers turn it into the
:mod:`mplib.planning.geometry` objects the planners query.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from mplib.config import (
    NAME_PATTERN,
    bounded,
    dump_yaml,
    from_mapping,
    read_yaml,
    text_hash,
    to_mapping,
)
from mplib.errors import ConfigError, short_repr
from mplib.planning.geometry import (
    CircleObstacle,
    Footprint,
    Obstacle,
    Obstacles,
    Polygon,
    PolygonObstacle,
    Polyline,
    Region,
    Road,
    target_set_contains,
)
from mplib.planning.moving import MovingObstacle, MovingObstacles
from mplib.resources import resolve
from mplib.vehicle.params import load_vehicle


def _check_length(values: list[Any], n: int, key: str, what: str) -> None:
    if len(values) != n:
        raise ValueError(f"{key}: expected {what}, found {values!r}")


def _check_points(points: list[list[float]], key: str, min_count: int) -> None:
    for i, point in enumerate(points):
        _check_length(point, 2, f"{key}[{i}]", "an [x, y] pair")
    if len(points) < min_count:
        raise ValueError(f"{key}: expected at least {min_count} [x, y] points, found {len(points)}")


def _check_geometry(key: str, build: Callable[..., object], *args: Any) -> None:
    """Run a geometry constructor, naming ``key`` in its error."""
    try:
        build(*args)
    except ValueError as exc:
        raise ValueError(f"{key}: {exc}") from None


def _check_interval(values: list[float], key: str) -> None:
    _check_length(values, 2, key, "an interval [lo, hi]")
    if not values[0] < values[1]:
        raise ValueError(f"{key}: expected lo < hi, found {values!r}")


@dataclass(frozen=True)
class RoadConfig:
    """The road: ``centerline`` + ``width`` (a corridor), ``left`` + ``right`` boundaries, or
    ``area`` rings (a region, even-odd rule) + the ``centerline`` lanes are measured from."""

    centerline: list[list[float]] | None = None
    width: float | None = bounded(None, doc="corridor width [m]", gt=0.0)
    left: list[list[float]] | None = None
    right: list[list[float]] | None = None
    area: list[list[list[float]]] | None = None
    """Rings [m] bounding the drivable area (even-odd rule: outer boundaries and holes)."""
    lanes: int = bounded(1, doc="number of lanes", ge=1)
    lane_width: float | None = bounded(None, doc="lane width [m]", gt=0.0)

    def __post_init__(self) -> None:
        if self.area is not None:
            if self.width is not None or self.left is not None or self.right is not None:
                raise ValueError("expected exactly one road form: {centerline, width}, "
                                 "{left, right} or {area, centerline}, found more than one")
            required = ("centerline",)
            for i, ring in enumerate(self.area):
                _check_points(ring, f"area[{i}]", 3)
        else:
            corridor = self.centerline is not None or self.width is not None
            bounded_road = self.left is not None or self.right is not None
            if corridor == bounded_road:
                raise ValueError(
                    "expected exactly one road form: {centerline, width}, {left, right} or "
                    "{area, centerline}, found " + ("more than one" if corridor else "none")
                )
            required = ("centerline", "width") if corridor else ("left", "right")
        for key in required:
            if getattr(self, key) is None:
                raise ValueError(f"{key}: missing required key")
        for key in ("centerline", "left", "right"):
            if getattr(self, key) is not None:
                _check_points(getattr(self, key), key, 2)
                _check_geometry(key, Polyline, getattr(self, key))
        if self.area is not None:
            _check_geometry("area", Region, self.area)
        self.build()  # swapped boundaries, lanes that do not fit

    def build(self) -> Road:
        """The :class:`~mplib.planning.geometry.Road`."""
        if self.area is not None:
            return Road.from_area(self.area, self.centerline, self.lanes, self.lane_width)
        if self.centerline is not None:
            return Road.corridor(self.centerline, self.width, self.lanes, self.lane_width)
        return Road.from_boundaries(self.left, self.right, self.lanes, self.lane_width)


@dataclass(frozen=True)
class StartConfig:
    """The initial state: a world pose and the trim the vehicle is in, or a speed between
    trims (the plan then enters ``trim``'s neighbours by an entry stage, planning.md)."""

    pose: list[float]
    trim: str = bounded(doc="the start trim's name", pattern=NAME_PATTERN)
    speed: float | None = bounded(None, doc="initial speed ‖(ẋ, ẏ)‖ [m/s] where it is no "
                                  "trim's (a CommonRoad start); None: the trim's", ge=0.0)

    def __post_init__(self) -> None:
        _check_length(self.pose, 3, "pose", "[X, Y, psi] (m, m, rad)")
        if not self.trim:
            raise ValueError("trim: expected a trim name, found ''")


@dataclass(frozen=True)
class ReferenceConfig:
    """The reference η_ref of eq. 11–12: a path to follow at a speed."""

    kind: Literal["lane_center", "polyline", "none"] = "lane_center"
    lane: int = bounded(0, doc="lane to follow, 0 = rightmost", ge=0)
    speed: float | None = bounded(None, doc="reference speed ẋ_ref [m/s]", gt=0.0)
    path: list[list[float]] | None = None

    def __post_init__(self) -> None:
        if self.kind == "polyline":
            if self.path is None:
                raise ValueError("path: missing required key (kind 'polyline' needs a path)")
            _check_points(self.path, "path", 2)
            _check_geometry("path", Polyline, self.path)
        elif self.path is not None:
            raise ValueError(f"path: only kind 'polyline' takes a path, found kind {self.kind!r}")


@dataclass(frozen=True)
class TrajectoryConfig:
    """Where a moving obstacle is: poses [X, Y, ψ] (m, m, rad) at times t0, t0 + dt, …"""

    t0: float = bounded(doc="time of the first pose [s]", ge=0.0)
    dt: float = bounded(doc="time between poses [s]", gt=0.0)
    poses: list[list[float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.poses:
            raise ValueError("poses: expected at least one [X, Y, psi] pose")
        for i, pose in enumerate(self.poses):
            _check_length(pose, 3, f"poses[{i}]", "[X, Y, psi] (m, m, rad)")

    @property
    def t_end(self) -> float:
        """Time of the last pose [s]."""
        return self.t0 + self.dt * (len(self.poses) - 1)


@dataclass(frozen=True)
class ObstacleConfig:
    """One obstacle: ``kind: circle`` with ``center`` and ``radius``, or ``kind: polygon``
    with ``vertices``; optionally appearing late, or moving along a ``trajectory`` (then the
    shape is given in the obstacle's own frame, its pose being [0, 0, 0])."""

    kind: Literal["circle", "polygon"]
    center: list[float] | None = None
    radius: float | None = bounded(None, doc="circle radius [m]", gt=0.0)
    vertices: list[list[float]] | None = None
    appear_time: float | None = bounded(None, doc="appears at this time [s]", ge=0.0)
    appear_distance: float | None = bounded(
        None, doc="appears when the ego is this close [m]", ge=0.0
    )
    trajectory: TrajectoryConfig | None = None
    """Poses over time of a moving obstacle; it exists only from t0 to t_end."""

    def __post_init__(self) -> None:
        needed, refused = {
            "circle": (("center", "radius"), ("vertices",)),
            "polygon": (("vertices",), ("center", "radius")),
        }[self.kind]
        for key in needed:
            if getattr(self, key) is None:
                raise ValueError(f"{key}: missing required key (for kind {self.kind!r})")
        for key in refused:
            if getattr(self, key) is not None:
                raise ValueError(f"{key}: not a key of a {self.kind} obstacle")
        if self.trajectory is not None and (
                self.appear_time is not None or self.appear_distance is not None):
            raise ValueError("trajectory: a moving obstacle takes no appear_time or "
                             "appear_distance (it exists from trajectory.t0 on)")
        if self.center is not None:
            _check_length(self.center, 2, "center", "an [x, y] pair")
        if self.vertices is not None:
            _check_points(self.vertices, "vertices", 3)
            _check_geometry("vertices", PolygonObstacle, self.vertices)

    @property
    def moving(self) -> bool:
        """Whether the obstacle moves (has a trajectory)."""
        return self.trajectory is not None

    def build(self) -> Obstacle:
        """The :mod:`~mplib.planning.geometry` obstacle (of a moving one: its shape at the
        pose [0, 0, 0])."""
        if self.kind == "circle":
            return CircleObstacle(self.center, self.radius, self.appear_time, self.appear_distance)
        return PolygonObstacle(self.vertices, self.appear_time, self.appear_distance)

    def build_moving(self) -> MovingObstacle:
        """A moving obstacle on its trajectory (ψ unwrapped between poses)."""
        tr = self.trajectory
        poses = np.asarray(tr.poses, dtype=float)
        poses[:, 2] = np.unwrap(poses[:, 2])
        if self.kind == "circle":
            return MovingObstacle(np.array([self.center], float), float(self.radius), tr.t0,
                                  tr.dt, poses)
        return MovingObstacle(np.asarray(self.vertices, float), 0.0, tr.t0, tr.dt, poses)

    def occupancy(self, t: float) -> Obstacle | None:
        """What the obstacle occupies at time t [s]: a static one itself, a moving one its
        shape placed at its pose then (None outside its trajectory's times)."""
        if self.trajectory is None:
            return self.build()
        return self.build_moving().at(t)


@dataclass(frozen=True)
class GoalStateConfig:
    """One goal state: a box in X [m] × Y [m], optionally an interval of ψ [rad] and polygons
    the position must lie in; optionally a time and a speed interval to arrive in (the
    planner's search in (X, Y, ψ, q, t) honours them, :mod:`mplib.planning.timed`)."""

    x: list[float]
    y: list[float]
    psi: list[float] | None = None
    polygons: list[list[list[float]]] | None = None
    """Polygons [m]: the position must also lie in one of them."""
    time: list[float] | None = None
    """Time interval [s, scenario time] to arrive in."""
    speed: list[float] | None = None
    """Interval [m/s] of the arrival trim's speed ẋ."""

    def __post_init__(self) -> None:
        _check_interval(self.x, "x")
        _check_interval(self.y, "y")
        if self.psi is not None:
            _check_interval(self.psi, "psi")
        for key in ("time", "speed"):
            values = getattr(self, key)
            if values is not None:
                _check_length(values, 2, key, "an interval [lo, hi]")
                if not 0 <= values[0] <= values[1]:
                    raise ValueError(f"{key}: expected 0 <= lo <= hi, found {values!r}")
        for i, vertices in enumerate(self.polygons or ()):
            _check_points(vertices, f"polygons[{i}]", 3)
            _check_geometry(f"polygons[{i}]", Polygon, vertices)

    def contains(self, poses: ArrayLike, reference: bool = False) -> np.ndarray:
        """Whether poses (..., 3) [m, m, rad] meet the pose part (box, ψ, polygons);
        ``reference``: see :func:`~mplib.planning.geometry.target_set_contains`."""
        return target_set_contains(self.x, self.y, self.psi, self.polygons, poses,
                                   reference=reference)

    def meets(self, t: float, speed: float) -> bool:
        """Whether time t [s] and speed [m/s] lie in the time and speed intervals (±1e-9)."""
        in_time = self.time is None or self.time[0] - 1e-9 <= t <= self.time[1] + 1e-9
        return in_time and (self.speed is None
                            or self.speed[0] - 1e-9 <= speed <= self.speed[1] + 1e-9)


@dataclass(frozen=True)
class TargetConfig(GoalStateConfig):
    """The target set: one goal state (the keys of :class:`GoalStateConfig`), or several
    alternative ones (``alternatives``: reached when any one is, as a CommonRoad goal of
    several states), with x and y then the box that holds them all (the DP's grid check)."""

    alternatives: list[GoalStateConfig] | None = None
    """Alternative goal states; with them x and y only bound them, and psi, polygons, time
    and speed stay unset."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.alternatives is None:
            return
        if not self.alternatives:
            raise ValueError("alternatives: expected at least one goal state")
        for key in ("psi", "polygons", "time", "speed"):
            if getattr(self, key) is not None:
                raise ValueError(f"{key}: expected it inside each of the alternatives, not "
                                 "beside them")
        for i, a in enumerate(self.alternatives):
            if not (self.x[0] <= a.x[0] and a.x[1] <= self.x[1] and self.y[0] <= a.y[0]
                    and a.y[1] <= self.y[1]):
                raise ValueError(f"alternatives[{i}]: expected a box inside x {self.x!r}, "
                                 f"y {self.y!r}, found x {a.x!r}, y {a.y!r}")

    @property
    def states(self) -> list[GoalStateConfig]:
        """The goal states: the alternatives, else the target itself."""
        return list(self.alternatives) if self.alternatives else [self]


@dataclass(frozen=True)
class PrimitivesConfig:
    """Which library maneuvers and trims the planner may use (``fnmatch`` globs)."""

    allow: list[str] = field(default_factory=lambda: ["*"])
    exclude: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.allow:
            raise ValueError("allow: expected at least one name or glob")

    def allowed(self, name: str) -> bool:
        """Whether ``name`` matches an ``allow`` pattern and no ``exclude`` pattern."""
        return any(fnmatchcase(name, p) for p in self.allow) and not any(
            fnmatchcase(name, p) for p in self.exclude
        )


@dataclass(frozen=True)
class CostsConfig:
    """Weights of the trim cost C_q (eq. 11) and the maneuver cost C_p (eq. 12).

    The tracking integrand is Σ_i w_i·(η_i − η_ref,i)² with η = [ẋ, ψ, ψ̇, Y]. The default
    weights make an error of 1 m/s, ≈ 0.32 rad (18°), 1 rad/s or 1 m cost the same; the
    defaults of K_o, K_p_m put an obstacle 5 m ahead at 11 m/s (K_o·Ẋ/(d + ε) ≈ 22) and a
    maneuver at the paper's α_max = 3.7° (K_p_m·α_max ≈ 6.5) on the scale of a few seconds
    of a 1–2 m tracking error.
    """

    K_r: float = bounded(1.0, doc="trim tracking weight K_r [-]", ge=0.0)
    K_o: float = bounded(10.0, doc="obstacle weight K_o [s]", ge=0.0)
    K_r_m: float = bounded(1.0, doc="maneuver tracking weight K_r^m [-]", ge=0.0)
    K_p_m: float = bounded(100.0, doc="aggressiveness weight K_p^m on α_max [1/rad]", ge=0.0)
    epsilon: float = bounded(0.1, doc="obstacle-distance regulariser ε [m]", gt=0.0)
    tracking_weights: list[float] = field(default_factory=lambda: [1.0, 10.0, 1.0, 1.0])

    def __post_init__(self) -> None:
        _check_length(
            self.tracking_weights, 4, "tracking_weights", "[w_vx, w_psi, w_yaw_rate, w_Y]"
        )
        if any(w < 0 for w in self.tracking_weights):
            raise ValueError(
                f"tracking_weights: expected weights >= 0, found {self.tracking_weights!r}"
            )


@dataclass(frozen=True)
class GridConfig:
    """The DP grid of eq. 13 over (X, Y, ψ) and the coasting times τ_q tried in a trim."""

    x: list[float]
    y: list[float]
    psi_step_deg: float = bounded(10.0, doc="heading step [deg]", gt=0.0, le=360.0)
    psi_offset_deg: float = bounded(
        0.0, doc="heading of one grid node [deg]: the nodes are psi_offset_deg + k * "
        "psi_step_deg (align them with a road that is not along a multiple of the step)",
        ge=-180.0, le=180.0)
    coast_times: list[float] = field(default_factory=lambda: [0.0, 0.5, 1.0, 2.0])
    min_reachable_weight: float = bounded(
        0.75, doc="share of a successor's interpolation weight on reachable grid corners "
        "for it to count as reachable (see mplib.planning.dp.ValueProblem)", gt=0.0, le=1.0)
    target: Literal["node", "cell"] = "node"
    """Which grid states the DP starts from (J = 0): ``node``, those whose pose is in the
    target set; ``cell``, those with any point of their cell (± half a step) in it, for a
    target only a few grid steps wide (mplib.planning.dp.cell_target). Arrival is always
    tested exactly."""

    def __post_init__(self) -> None:
        for key in ("x", "y"):
            values = getattr(self, key)
            _check_length(values, 3, key, "[lo, hi, step] (m)")
            _check_interval(values[:2], key)
            if not values[2] > 0:
                raise ValueError(f"{key}: expected step > 0, found {values[2]!r}")
            if values[2] > values[1] - values[0]:
                raise ValueError(f"{key}: expected a step of at most the range hi - lo = "
                                 f"{values[1] - values[0]!r} m, found {values[2]!r}")
        cells = 360.0 / self.psi_step_deg
        if abs(cells - round(cells)) > 1e-9 * cells:
            raise ValueError(
                f"psi_step_deg: expected a divisor of 360 (a periodic heading grid), "
                f"found {self.psi_step_deg!r}"
            )
        if not self.coast_times or any(t < 0 for t in self.coast_times):
            raise ValueError(f"coast_times: expected times >= 0 s, found {self.coast_times!r}")
        if any(b <= a for a, b in zip(self.coast_times, self.coast_times[1:], strict=False)):
            raise ValueError(
                f"coast_times: expected strictly increasing times, found {self.coast_times!r}"
            )

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Grid nodes: X [m] and Y [m] from lo by step up to hi, ψ [rad] on (−π, π] shifted
        by ``psi_offset_deg`` (modulo the step)."""

        def nodes(lo: float, hi: float, step: float) -> np.ndarray:
            return lo + step * np.arange(math.floor((hi - lo) / step + 1e-9) + 1)

        n_psi = round(360.0 / self.psi_step_deg)
        shift = self.psi_offset_deg % self.psi_step_deg  # [deg]; a whole step is none
        shift = 0.0 if self.psi_step_deg - shift < 1e-9 else math.radians(shift)
        psi = -np.pi + shift + 2.0 * np.pi * np.arange(1, n_psi + 1) / n_psi
        return nodes(*self.x), nodes(*self.y), psi


@dataclass(frozen=True)
class ClothoidConfig:
    """The parameterised lane change p10 in this scenario.

    The DP (offline) offers the clothoids that shift the car by each of ``offsets`` with
    each piece length of ``lengths`` (a solved for the offset; dropped if eq. 10 fails at
    the trim's speed). The runtime planner (online) searches the library's full (a, L) grid
    for the best lane change of eq. 13 (Fig. 10).
    """

    offsets: list[float] | None = None
    """Lateral offsets ΔY [m]; default ±lane_width on a road of 2 or more lanes, else none."""
    lengths: list[float] = field(default_factory=lambda: [10.0, 15.0, 20.0, 25.0, 30.0])
    """Piece lengths L [m] offered to the DP."""

    def __post_init__(self) -> None:
        if any(v <= 0 for v in self.lengths):
            raise ValueError(f"lengths: expected lengths > 0 m, found {short_repr(self.lengths)}")
        if self.offsets is not None and 0.0 in self.offsets:
            raise ValueError(f"offsets: expected non-zero lateral offsets (a lane change moves "
                             f"the car), found {short_repr(self.offsets)}")

    def resolved_offsets(self, road: Road) -> list[float]:
        """The DP's lateral offsets [m] on ``road``."""
        if self.offsets is not None:
            return list(self.offsets)
        return [road.lane_width, -road.lane_width] if road.lanes >= 2 else []


@dataclass(frozen=True)
class FootprintConfig:
    """Covering circles of the body rectangle (size from the vehicle's length_m, width_m,
    or the body given here: a CommonRoad import plans the declared car's)."""

    kind: Literal["circles"] = "circles"
    n: int | None = bounded(None, doc="number of circles", ge=1)
    length_m: float | None = bounded(None, doc="body length planned with [m] (None: the "
                                     "vehicle's)", gt=0.0)
    width_m: float | None = bounded(None, doc="body width planned with [m] (None: the "
                                    "vehicle's)", gt=0.0)


PLANT_MODELS = {
    # model: (wheel_spin, load_transfer, actuator_lag_s [steer s, slip s], noise_std)
    "high_fidelity": (True, True, [0.05, 0.05], [0.01, 0.01, 0.002, 0.02, 0.02, 0.005]),
    "ideal": (False, False, [0.0, 0.0], None),
}
"""Defaults of each plant model; a key set in ``sim.plant`` overrides its model's default."""


@dataclass(frozen=True)
class PlantConfig:
    """The simulated car (docs/simulation.md#the-plant).

    ``model: high_fidelity`` (default): rear wheel-spin dynamics with the sliding-mode slip
    controller acting through the wheel torque, longitudinal and lateral load transfer,
    first-order lags on the steer and slip actuators, seeded sensor noise. ``model: ideal``:
    the controller's own model, eq. 3 with ideal slip control, measured exactly (the paper's
    nominal setting). ``wheel_spin``, ``load_transfer``, ``actuator_lag_s`` and ``noise_std``
    left null take the model's default (:data:`PLANT_MODELS`).
    """

    model: Literal["high_fidelity", "ideal"] = "high_fidelity"
    mu: float | None = bounded(None, doc="plant road friction μ [-]", gt=0.0, le=2.0)
    mass_scale: float = bounded(1.0, doc="plant mass / nominal mass [-]", gt=0.0)
    wheel_spin: bool | None = None
    load_transfer: bool | None = None
    actuator_lag_s: list[float] | None = None
    """First-order time constants of the steer and slip actuators [s, s]; 0 = no lag."""
    noise_std: list[float] | None = None
    """Standard deviations of the measurement noise on [X m, Y m, ψ rad, ẋ m/s, ẏ m/s,
    ψ̇ rad/s]."""
    seed: int = bounded(0, doc="random seed", ge=0)

    def __post_init__(self) -> None:
        if self.noise_std is not None:
            _check_length(
                self.noise_std, 6, "noise_std", "6 values for [X, Y, psi, vx, vy, yaw_rate]"
            )
            if any(s < 0 for s in self.noise_std):
                raise ValueError(f"noise_std: expected values >= 0, found {self.noise_std!r}")
        if self.actuator_lag_s is not None:
            _check_length(self.actuator_lag_s, 2, "actuator_lag_s", "[steer s, slip s]")
            if any(s < 0 for s in self.actuator_lag_s):
                raise ValueError(
                    f"actuator_lag_s: expected values >= 0, found {self.actuator_lag_s!r}")

    def resolved(self) -> dict[str, Any]:
        """``wheel_spin``, ``load_transfer``, ``actuator_lag_s``, ``noise_std`` with the
        model's defaults filled in."""
        defaults = dict(zip(("wheel_spin", "load_transfer", "actuator_lag_s", "noise_std"),
                            PLANT_MODELS[self.model], strict=True))
        return {k: v if getattr(self, k) is None else getattr(self, k)
                for k, v in defaults.items()}


@dataclass(frozen=True)
class MPCSettings:
    """The NMPC path follower (paper eq. 15–18); see :mod:`mplib.control.nmpc`.

    Weights are per horizon step: ``Q`` on η = [ẋ, ψ̇, ẏ, e_lat, e_ψ], ``R`` on the deviation
    of [δ_f, σ_r] from the plan's feed-forward, ``S`` on the increments Δu.
    """

    horizon: int = bounded(20, doc="prediction horizon H_p [steps]", ge=1)
    control_horizon: int = bounded(10, doc="control horizon H_u [steps]", ge=1)
    dt: float = bounded(0.05, doc="control period [s]", gt=0.0)
    substeps: int = bounded(1, doc="RK4 steps per control period in the prediction", ge=1)
    Q: list[float] = field(default_factory=lambda: [1.0, 5.0, 1.0, 4.0, 20.0])
    R: list[float] = field(default_factory=lambda: [1.0, 10.0])
    S: list[float] = field(default_factory=lambda: [50.0, 200.0])
    solver: Literal["rti", "ipopt"] = "rti"
    iterations: int = bounded(1, doc="Gauss-Newton SQP iterations per step (rti)", ge=1)
    extra_iteration_above: float = bounded(
        1e9, doc="one more Gauss-Newton iteration when an increment of the last step "
        "exceeds this share of its rate bound (rti; default: never)", gt=0.0)
    qp_solver: Literal["daqp", "qpoases", "qrqp", "osqp"] = "daqp"
    linearisation: Literal["stages", "horizon"] = "stages"
    """How ``rti`` builds its Gauss–Newton QP: ``stages`` (per-stage RK4 sensitivities,
    condensed) or ``horizon`` (the exact Jacobian through the horizon, the reference); see
    :func:`mplib.control.nmpc._linearisations`."""
    codegen: bool = False
    """Generate C for the step's functions, compiled once into a cache folder keyed by their
    hash (``MPLIB_CACHE`` or ``~/.cache/mplib``); the CasADi VM when no compiler works."""

    def __post_init__(self) -> None:
        if self.control_horizon > self.horizon:
            raise ValueError("control_horizon: expected at most the horizon")
        _check_length(self.Q, 5, "Q", "[vx, yaw_rate, vy, e_lat, e_psi]")
        _check_length(self.R, 2, "R", "[front_steer, rear_slip_ratio]")
        _check_length(self.S, 2, "S", "[front_steer, rear_slip_ratio]")
        if min(self.Q + self.R + self.S) < 0:
            raise ValueError("Q, R, S: expected weights >= 0")


@dataclass(frozen=True)
class DriverSettings:
    """The human driver model of the semi-autonomous runs: a lane keeper.

    δ_f = −k_lat·e_lat − k_psi·e_ψ (path-aligned errors to the reference lane), and
    σ_r = σ_trim + k_speed·(ẋ_ref − ẋ). After a takeover the input blends from the driver's
    to the controller's over ``blend_time``.
    """

    k_lat: float = bounded(0.05, doc="steer per lateral error [rad/m]", ge=0.0)
    k_psi: float = bounded(0.8, doc="steer per heading error [rad/rad]", ge=0.0)
    k_speed: float = bounded(0.02, doc="slip per speed error [1/(m/s)]", ge=0.0)
    blend_time: float = bounded(0.2, doc="driver → controller blend [s]", ge=0.0)


MPC_STEP_BUDGET_S = 0.01
"""The MPC's share of each control period [s] that a replanning query leaves it (our
estimate: the rti step's median is a few ms, summary ``mpc_ms_median``)."""


@dataclass(frozen=True)
class SimConfig:
    """Closed-loop simulation settings (planner + MPC + plant)."""

    duration: float = bounded(10.0, doc="simulated time [s]", gt=0.0)
    control_dt: float = bounded(0.05, doc="MPC sample time [s]", gt=0.0)
    plant_dt: float = bounded(0.001, doc="plant integration step [s]", gt=0.0)
    replan_dt: float = bounded(0.5, doc="planner period [s]", gt=0.0)
    plan_time_limit_s: float | None = bounded(
        None, doc="wall-time limit of a replanning query [s]; default: replan_dt minus the "
        "MPC's share (MPC_STEP_BUDGET_S per control period)", gt=0.0)
    driver: Literal["autonomous", "attentive", "distracted"] = "autonomous"
    takeover_alpha_max_deg: float = bounded(3.7, doc="takeover threshold on α_max [deg]", gt=0.0)
    plant: PlantConfig = field(default_factory=PlantConfig)
    braking_recovery: bool = True
    brake_to_trim: str = bounded("straight_slow", doc="trim of the braking recovery",
                                 pattern=NAME_PATTERN)
    brake_deceleration: float = bounded(2.0, doc="braking recovery deceleration [m/s²]", gt=0.0)
    mpc: MPCSettings = field(default_factory=MPCSettings)
    driver_model: DriverSettings = field(default_factory=DriverSettings)

    def __post_init__(self) -> None:
        for fine, coarse in (("plant_dt", "control_dt"), ("control_dt", "replan_dt")):
            ratio = getattr(self, coarse) / getattr(self, fine)
            if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
                raise ValueError(
                    f"{coarse}: expected a whole multiple of {fine} ({getattr(self, fine)!r} s), "
                    f"found {getattr(self, coarse)!r} s"
                )
        if self.plan_time_limit_s is None and self.control_dt <= MPC_STEP_BUDGET_S:
            raise ValueError(f"plan_time_limit_s: expected a value: the default, replan_dt "
                             f"minus {MPC_STEP_BUDGET_S:g} s per control period for the MPC, "
                             f"leaves no time at control_dt = {self.control_dt!r} s")
        if abs(self.mpc.dt - self.control_dt) > 1e-12:
            raise ValueError(f"mpc.dt: expected the control period control_dt = "
                             f"{self.control_dt!r} s, found {self.mpc.dt!r} s")

    @property
    def query_time_limit_s(self) -> float:
        """The wall-time limit of a replanning query [s]: ``plan_time_limit_s``, else
        ``replan_dt`` minus :data:`MPC_STEP_BUDGET_S` for each control period in it."""
        if self.plan_time_limit_s is not None:
            return self.plan_time_limit_s
        steps = round(self.replan_dt / self.control_dt)
        return steps * (self.control_dt - MPC_STEP_BUDGET_S)


@dataclass(frozen=True)
class ExpectConfig:
    """The outcome a scenario's closed loop must have (``mplib simulate`` exits 4 otherwise).

    Every key is optional; an absent (null) key is not checked. The booleans compare with the
    run summary's key of the same name; ``*_min`` and ``*_max`` bound a summary figure;
    ``plan_alpha_max_deg`` is an interval [lo, hi] for the α_max of the first followed plan.
    """

    reached_target: bool | None = None
    collision: bool | None = None
    left_road: bool | None = None
    takeover: bool | None = None
    braked: bool | None = None
    drift_time_s_min: float | None = bounded(
        None, doc="least time with |β| ≥ 5° (summary drift_time_s) [s]", ge=0.0)
    plan_alpha_max_deg: list[float] | None = None
    max_tracking_error_m_max: float | None = bounded(
        None, doc="largest allowed summary max_tracking_error_m [m]", gt=0.0)
    mpc_failures_max: int | None = bounded(
        None, doc="largest allowed number of failed MPC steps", ge=0)
    min_clearance_m_min: float | None = bounded(
        None, doc="least allowed summary min_clearance_m (every obstacle, moving ones where "
        "they are at the same time) [m]")

    def __post_init__(self) -> None:
        if self.plan_alpha_max_deg is not None:
            _check_interval(self.plan_alpha_max_deg, "plan_alpha_max_deg")


@dataclass(frozen=True)
class SourceConfig:
    """Where an imported scenario came from (``mplib commonroad import`` writes it): what a
    CommonRoad solution file must name."""

    format: Literal["commonroad"]
    benchmark_id: str = bounded(doc="the CommonRoad benchmark (scenario) id")
    planning_problem: int = bounded(doc="the planning-problem id", ge=0)
    time_step: float = bounded(doc="the scenario's time step dt [s]", gt=0.0)


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A planning and simulation scenario (``docs/scenarios.md``)."""

    name: str = bounded(doc="scenario name: the group /value_functions/<name>",
                        pattern=NAME_PATTERN)
    description: str = ""
    vehicle: str
    mu: float = bounded(doc="road friction coefficient μ [-]", gt=0.0, le=2.0)
    library: str | None = None
    road: RoadConfig
    start: StartConfig
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    obstacles: list[ObstacleConfig] = field(default_factory=list)
    target: TargetConfig
    primitives: PrimitivesConfig = field(default_factory=PrimitivesConfig)
    costs: CostsConfig = field(default_factory=CostsConfig)
    grid: GridConfig
    clothoid: ClothoidConfig = field(default_factory=ClothoidConfig)
    footprint: FootprintConfig = field(default_factory=FootprintConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    expect: ExpectConfig = field(default_factory=ExpectConfig)
    source: SourceConfig | None = None

    def build_road(self) -> Road:
        """The road geometry."""
        return self.road.build()

    def build_obstacles(self) -> Obstacles:
        """The obstacles that do not move, with their appearance triggers (what the DP
        solves for; the moving ones are :meth:`build_moving`)."""
        return Obstacles(o.build() for o in self.obstacles if not o.moving)

    def build_moving(self) -> MovingObstacles:
        """The obstacles that move, on their trajectories."""
        return MovingObstacles(o.build_moving() for o in self.obstacles if o.moving)

    def build_footprint(self, length_m: float, width_m: float) -> Footprint:
        """The covering-circle footprint of the body ``footprint`` gives, else of the
        vehicle's length_m × width_m [m]."""
        f = self.footprint
        return Footprint(length_m if f.length_m is None else f.length_m,
                         width_m if f.width_m is None else f.width_m, f.n)

    def reference_path(self) -> Polyline | None:
        """The path of η_ref: the lane centre, the given polyline, or None (kind ``none``)."""
        if self.reference.kind == "lane_center":
            return self.build_road().lane_center(self.reference.lane)
        if self.reference.kind == "polyline":
            return Polyline(self.reference.path)
        return None

    def reference_speed(self, start_trim_speed: float) -> float:
        """ẋ_ref [m/s]: ``reference.speed``, or else the start trim's speed ẋ [m/s]."""
        return start_trim_speed if self.reference.speed is None else self.reference.speed

    def target_contains(self, poses: ArrayLike, reference: bool = False) -> np.ndarray:
        """Whether poses (..., 3) [m, m, rad] lie in the target set; bool (...).

        The ψ interval is taken modulo 2π: ψ is in [lo, hi] if (ψ − lo) mod 2π ≤ hi − lo;
        with ``polygons`` the position must lie in one of them too; with ``alternatives``,
        in the pose set of any one of them. ``time`` and ``speed`` are not tested.
        ``reference``: see :func:`~mplib.planning.geometry.target_set_contains`.
        """
        return np.any([g.contains(poses, reference) for g in self.target.states], axis=0)

    def __post_init__(self) -> None:
        g, (x, y, _) = self.grid, self.start.pose
        if not (g.x[0] <= x <= g.x[1] and g.y[0] <= y <= g.y[1]):
            raise ValueError(f"start.pose: expected a start on the DP grid (x {g.x[:2]!r}, "
                             f"y {g.y[:2]!r}), found X = {x!r}, Y = {y!r}")
        t = self.target
        if t.x[1] < g.x[0] or t.x[0] > g.x[1] or t.y[1] < g.y[0] or t.y[0] > g.y[1]:
            raise ValueError(f"target: expected a box overlapping the DP grid (x {g.x[:2]!r}, "
                             f"y {g.y[:2]!r}), found x {t.x!r}, y {t.y!r}")
        for i, obstacle in enumerate(self.obstacles):
            present = obstacle.appear_time is None and obstacle.appear_distance is None
            there = obstacle.occupancy(0.0)
            if present and there is not None and there.signed_distance([x, y]) < 0:
                raise ValueError(f"obstacles[{i}]: the start position lies inside this obstacle")


@dataclass(frozen=True)
class LoadedScenario:
    """A validated scenario with its resolved YAML text, hash and resolved file paths."""

    scenario: Scenario
    path: Path
    resolved_yaml: str
    hash: str
    """sha256 of the resolved YAML."""
    planning_hash: str
    """sha256 of what the DP's value function depends on: the resolved scenario without
    ``description``, ``start``, ``sim``, ``expect`` and ``library``, with the vehicle's own
    hash in place of its path (changing the start, the MPC, the plant or the expected outcome,
    or moving a file, does not invalidate it)."""
    vehicle_path: Path
    """The vehicle YAML, absolute."""
    library_path: Path | None
    """The default library, absolute (None if the scenario names none; may not exist yet)."""


def _plant_shorthand(data: Any) -> Any:
    """``sim: {plant: ideal}`` is short for ``sim: {plant: {model: ideal}}``."""
    sim = data.get("sim") if isinstance(data, dict) else None
    if isinstance(sim, dict) and isinstance(sim.get("plant"), str):
        data = {**data, "sim": {**sim, "plant": {"model": sim["plant"]}}}
    return data


def load_scenario(path: str | Path) -> LoadedScenario:
    """Load and validate a scenario file.

    ``vehicle`` and ``library`` are paths relative to the scenario file, or the names of a
    shipped vehicle or library (:mod:`mplib.resources`); the resolved YAML
    (all defaults filled in) keeps them as written, the returned object holds them absolute.

    Raises
    ------
    ConfigError
        On a missing or malformed file, an unknown or missing key, a wrong type or an
        out-of-range value, naming the file and the key; also if the vehicle file does not
        exist, the reference lane is not a lane of the road, or the start is off the road.
    """
    path = Path(path)
    data, _ = read_yaml(path)
    return scenario_from_mapping(data, path)


def scenario_from_mapping(data: Any, path: str | Path) -> LoadedScenario:
    """Validate the mapping of a scenario file as :func:`load_scenario` does; ``path`` is
    the file it came from (errors name it; ``vehicle`` and ``library`` paths are relative
    to its folder). A scenario made in memory (a CommonRoad import) gets the same hashes
    as the file that holds the same mapping.

    Raises
    ------
    ConfigError
    """
    path = Path(path)
    scenario = from_mapping(Scenario, _plant_shorthand(data), f"{path}:")
    vehicle_path = resolve(path, scenario.vehicle, "vehicle")
    if not vehicle_path.is_file():
        raise ConfigError(f"{path}: vehicle: file not found: {vehicle_path}")
    road = scenario.build_road()
    if scenario.reference.kind == "lane_center" and scenario.reference.lane >= road.lanes:
        raise ConfigError(
            f"{path}: reference.lane: expected a lane of the road (0..{road.lanes - 1}), "
            f"found {scenario.reference.lane}"
        )
    if not road.inside(scenario.start.pose[:2]):
        raise ConfigError(f"{path}: start.pose: the start position is off the road")
    library_path = None if scenario.library is None else resolve(path, scenario.library, "library")
    text = dump_yaml(scenario)
    planning = {k: v for k, v in to_mapping(scenario).items()
                if k not in ("description", "sim", "library", "start", "expect", "source")}
    planning["vehicle"] = load_vehicle(vehicle_path).hash  # the car, wherever its file is
    if scenario.target.alternatives is None:  # a target of one state hashes as before
        del planning["target"]["alternatives"]
    return LoadedScenario(scenario, path, text, text_hash(text),
                          text_hash(dump_yaml(planning)), vehicle_path, library_path)
