"""Scenario files: one format for the DP solver, the runtime planner and the simulator.

A scenario (``docs/scenarios.md``) names the vehicle, the road friction μ, the road, the
start pose and trim, the reference η_ref, the obstacles, the target set, the primitives
allowed, the cost weights of eq. 11–12, the DP grid of eq. 13 and the closed-loop
settings. :func:`mplib.scenario.load.load_scenario` validates it; its
:class:`~mplib.scenario.world.World` holds the :mod:`mplib.planning.geometry` objects the
planners query. The closed-loop settings live with their owners (:mod:`mplib.sim.settings`,
:mod:`mplib.control.settings`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fnmatch import fnmatchcase
from typing import Any, Literal, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from mplib.config import NAME_PATTERN, bounded, check_interval, check_length
from mplib.errors import short_repr
from mplib.planning.geometry import (
    CircleObstacle,
    Footprint,
    Obstacle,
    Polygon,
    PolygonObstacle,
    Polyline,
    Region,
    Road,
    target_set_contains,
)
from mplib.planning.moving import MovingObstacle
from mplib.scenario.world import World
from mplib.sim.settings import ExpectConfig, SimConfig

T = TypeVar("T")


def _check_points(points: list[list[float]], key: str, min_count: int) -> None:
    for i, point in enumerate(points):
        check_length(point, 2, f"{key}[{i}]", "an [x, y] pair")
    if len(points) < min_count:
        raise ValueError(f"{key}: expected at least {min_count} [x, y] points, found {len(points)}")


def _given(value: T | None, key: str) -> T:
    """The value of a key that validation requires here (ValueError when it is absent)."""
    if value is None:
        raise ValueError(f"{key}: missing required key")
    return value


def _check_geometry(key: str, build: Callable[..., object], *args: Any) -> None:
    """Run a geometry constructor, naming ``key`` in its error."""
    try:
        build(*args)
    except ValueError as exc:
        raise ValueError(f"{key}: {exc}") from None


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
            required: tuple[str, ...] = ("centerline",)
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
            _given(getattr(self, key), key)
        for key in ("centerline", "left", "right"):
            if getattr(self, key) is not None:
                _check_points(getattr(self, key), key, 2)
                _check_geometry(key, Polyline, getattr(self, key))
        if self.area is not None:
            _check_geometry("area", Region, self.area)
        _ = self.geometry  # built here, once: swapped boundaries, lanes that do not fit

    @functools.cached_property
    def geometry(self) -> Road:
        """The :class:`~mplib.planning.geometry.Road`, built once (at validation)."""
        if self.area is not None:
            return Road.from_area(self.area, _given(self.centerline, "centerline"), self.lanes,
                                  self.lane_width)
        if self.centerline is not None:
            return Road.corridor(self.centerline, _given(self.width, "width"), self.lanes,
                                 self.lane_width)
        return Road.from_boundaries(_given(self.left, "left"), _given(self.right, "right"),
                                    self.lanes, self.lane_width)


@dataclass(frozen=True)
class StartConfig:
    """The initial state: a world pose and the trim the vehicle is in, or a speed between
    trims (the plan then enters ``trim``'s neighbours by an entry stage, planning.md)."""

    pose: list[float]
    trim: str = bounded(doc="the start trim's name", pattern=NAME_PATTERN)
    speed: float | None = bounded(None, doc="initial speed ‖(ẋ, ẏ)‖ [m/s] where it is no "
                                  "trim's (a CommonRoad start); None: the trim's", ge=0.0)
    yaw_rate: float | None = bounded(None, doc="initial yaw rate ψ̇ [rad/s] of the closed "
                                     "loop's plant; None: the trim's (0 with ``speed``)")
    sideslip: float | None = bounded(None, doc="initial sideslip β = atan2(ẏ, ẋ) [rad] of "
                                     "the closed loop's plant; None: the trim's (0 with "
                                     "``speed``)", ge=-math.pi / 2, le=math.pi / 2)

    def __post_init__(self) -> None:
        check_length(self.pose, 3, "pose", "[X, Y, psi] (m, m, rad)")
        if not self.trim:
            raise ValueError("trim: expected a trim name, found ''")

    def body_state(self, trim_body_state: ArrayLike) -> np.ndarray:
        """The initial body velocities [ẋ m/s, ẏ m/s, ψ̇ rad/s]: the start trim's
        ``trim_body_state``, with the declared ``speed`` (straight ahead unless a
        ``sideslip`` is declared), ``sideslip`` and ``yaw_rate`` in place of the trim's."""
        vx, vy, yaw_rate = np.asarray(trim_body_state, float)
        declared = self.speed is not None  # a start between trims: not turning unless declared
        if declared or self.sideslip is not None:
            speed = self.speed if self.speed is not None else math.hypot(vx, vy)
            beta = (self.sideslip if self.sideslip is not None
                    else 0.0 if declared else math.atan2(vy, vx))
            vx, vy = speed * math.cos(beta), speed * math.sin(beta)
        if self.yaw_rate is not None or declared:
            yaw_rate = self.yaw_rate if self.yaw_rate is not None else 0.0
        return np.array([vx, vy, yaw_rate])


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
            check_length(pose, 3, f"poses[{i}]", "[X, Y, psi] (m, m, rad)")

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
            check_length(self.center, 2, "center", "an [x, y] pair")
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
            return CircleObstacle(_given(self.center, "center"), _given(self.radius, "radius"),
                                  self.appear_time, self.appear_distance)
        return PolygonObstacle(_given(self.vertices, "vertices"), self.appear_time,
                               self.appear_distance)

    def build_moving(self) -> MovingObstacle:
        """A moving obstacle on its trajectory (ψ unwrapped between poses)."""
        tr = _given(self.trajectory, "trajectory")
        poses = np.asarray(tr.poses, dtype=float)
        poses[:, 2] = np.unwrap(poses[:, 2])
        if self.kind == "circle":
            return MovingObstacle(np.array([self.center], float),
                                  float(_given(self.radius, "radius")), tr.t0, tr.dt, poses)
        return MovingObstacle(np.asarray(_given(self.vertices, "vertices"), float), 0.0, tr.t0,
                              tr.dt, poses)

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
        check_interval(self.x, "x")
        check_interval(self.y, "y")
        if self.psi is not None:
            check_interval(self.psi, "psi")
        for key in ("time", "speed"):
            values = getattr(self, key)
            if values is not None:
                check_length(values, 2, key, "an interval [lo, hi]")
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
    along_paths: bool = False
    """Whether the DP counts an action whose path passes through a goal state as reaching it
    (J = 0 there, at the whole action's cost), not only one that ends in it: a CommonRoad
    goal is met by any state of the trajectory, and the CommonRoad import sets it. False:
    the paper's terminal target set, met where a stage ends."""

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
        check_length(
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
            check_length(values, 3, key, "[lo, hi, step] (m)")
            check_interval(values[:2], key)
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

    @functools.cached_property
    def world(self) -> World:
        """The road, obstacles, reference path and target set, built on first use."""
        return World.build(self)

    def build_footprint(self, length_m: float, width_m: float) -> Footprint:
        """The covering-circle footprint of the body ``footprint`` gives, else of the
        vehicle's length_m × width_m [m]."""
        f = self.footprint
        return Footprint(length_m if f.length_m is None else f.length_m,
                         width_m if f.width_m is None else f.width_m, f.n)

    def reference_speed(self, start_trim_speed: float) -> float:
        """ẋ_ref [m/s]: ``reference.speed``, or else the start trim's speed ẋ [m/s]."""
        return start_trim_speed if self.reference.speed is None else self.reference.speed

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
