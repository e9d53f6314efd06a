"""The runtime planner: follows a stored value function online (numpy + h5py only).

From the current pose and trim it takes, stage by stage, the action of eq. 13 that
minimises the exact stage cost plus the interpolated J at the exact successor (one-step
look-ahead), placing every candidate by the SE(2) group action and checking its whole path
with the footprint. All candidate actions of a trim are evaluated in one vectorised call.
Where the best stage is a clothoid lane change, (a, L) is then optimised online over the
library's full feasible grid (eq. 10 at the current speed; Fig. 10).
"""

from __future__ import annotations

import fnmatch
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplib.errors import LibraryError
from mplib.library import Library, read_library
from mplib.library.content import primitives_hash
from mplib.library.value_function import ValueFunctionRecord
from mplib.planning.actions import (
    CLOTHOID_NAME,
    Action,
    build_actions,
    clothoid_action,
    clothoid_alpha_max,
    coast_action,
    mirrored,
)
from mplib.planning.costs import CostModel, CostWeights, StageBatch, trapezoid_weights
from mplib.planning.dp import GridArea, ValueProblem, cell_target, solve
from mplib.planning.entry import entry_actions, start_trim
from mplib.planning.fields import Fields
from mplib.planning.geometry import Polygon, compose, place_path, target_set_contains
from mplib.planning.moving import MovingObstacles
from mplib.planning.problem import RASTER_MARGIN_M
from mplib.planning.timed import GOAL_TIME_STEP_S, state_key, timed_search, unwind
from mplib.primitives import clothoid as cl
from mplib.progress import Progress

CANDIDATE_SAMPLES = 25
"""Samples along each online clothoid candidate (at equal arc-length fractions)."""

OFFSET_TOLERANCE_M = 0.5
"""Online (a, L) candidates keep the lateral offset of the DP's lane change within this [m]."""

SCREEN_CHUNK = 2048
"""Candidates screened at a time: every temporary array (samples × chunk) then stays under
~400 kB and in cache (about 2× faster on our 2-core machine than one pass over 10,000)."""

REFINE_CHECKS = 20
"""Best online candidates re-checked at full resolution before one is accepted."""


def start_raster_tolerance(costs: CostModel) -> float:
    """How far [m] the rasters may find a declared start's body off the road or in an
    obstacle where it is not: the body cover's disc radius plus the bilinear interpolation's
    error of a distance field (1-Lipschitz: at most the weighted distance to the cell's four
    nodes, h/√2 at its centre; h the raster step, :mod:`mplib.planning.fields`). On
    US101-20_2 the import finds the true body 0.14 m inside the road, the rasters −0.07 m."""
    from mplib.planning.costs import BODY_COVER_RADIUS_M

    return BODY_COVER_RADIUS_M + costs.fields.step / math.sqrt(2.0)


class PlanError(LibraryError):
    """A value function that does not match what the planner is asked to use."""


POSE_DECIMALS = 9
"""A pose in JSON is rounded to 1 nm and 1 nrad: composing primitives leaves rounding noise
(5e-26 m) that is no position."""


def pose_json(pose: np.ndarray) -> list[float]:
    """[X, Y, ψ] for JSON, rounded to :data:`POSE_DECIMALS` (−0.0 written as 0.0)."""
    return [round(float(v), POSE_DECIMALS) + 0.0 for v in pose]


@dataclass
class Segment:
    """One stage of a plan (consecutive coasting stages in a trim are merged).

    ``kind`` is ``trim`` (coasting), ``maneuver`` or ``clothoid``; ``params`` holds ``a``,
    ``L`` [1/m, m] and ``mirror`` for clothoids.
    """

    kind: str
    name: str
    from_trim: str
    to_trim: str
    duration: float
    start_pose: np.ndarray
    end_pose: np.ndarray
    cost: float
    alpha_max: float
    action: Action = field(repr=False)
    params: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """JSON form (the ``segments`` items of ``mplib plan --json``)."""
        return {"kind": self.kind, "name": self.name, "from": self.from_trim,
                "to": self.to_trim, "duration": self.duration,
                "start_pose": pose_json(self.start_pose),
                "end_pose": pose_json(self.end_pose), "cost": self.cost,
                "alpha_max": self.alpha_max, **self.params}


@dataclass
class Plan:
    """A plan from a start state, as a list of segments.

    Attributes
    ----------
    feasible : bool
        The segments reach the target set.
    segments : list of Segment
    start_pose, final_pose : ndarray (3,)
    start_trim : str
    cost : float
        Σ of exact stage costs.
    predicted_cost : float
        Interpolated J at the start (the DP's estimate).
    alpha_max : float
        Largest front slip angle over the plan's maneuvers and clothoids [rad].
    reason : str
        Why no feasible plan exists ("" when feasible).
    candidates : list of Candidates
        Online clothoid candidates considered, one set per refined lane change.
    wall_time : float
        Query time [s].
    start_time : float
        Scenario time of the query t0 [s]; the plan's own times (:meth:`reference`) count
        from it.
    arrival_time : float or None
        Scenario time at the plan's end [s] (None without a feasible plan).
    search : dict
        ``method``, ``expansions`` (nodes expanded), ``time_s`` [s], ``weight`` (the w of the
        last completed weighted-A* pass: the bound reached; None for the look-ahead, which
        has none) and ``passes``.
    """

    feasible: bool
    segments: list[Segment]
    start_pose: np.ndarray
    start_trim: str
    final_pose: np.ndarray
    cost: float
    predicted_cost: float
    alpha_max: float
    reason: str = ""
    candidates: list = field(default_factory=list)
    wall_time: float = 0.0
    start_time: float = 0.0
    arrival_time: float | None = None
    search: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """``{"feasible", "segments", "final_pose", "cost", "alpha_max", ...}``."""
        return {"feasible": self.feasible, "segments": [s.to_json() for s in self.segments],
                "final_pose": pose_json(self.final_pose), "cost": self.cost,
                "alpha_max": self.alpha_max,
                "predicted_cost": self.predicted_cost if math.isfinite(self.predicted_cost)
                else None,
                "start_pose": pose_json(self.start_pose),
                "start_trim": self.start_trim, "reason": self.reason,
                "query_ms": 1e3 * self.wall_time, "start_time": self.start_time,
                "arrival_time": self.arrival_time, "search": self.search}

    def reference(self, dt: float) -> dict[str, np.ndarray]:
        """The time-parameterised plan the tracker follows, sampled every ``dt`` [s].

        Returns
        -------
        dict
            ``t`` [s], ``X``, ``Y`` [m], ``psi`` [rad], ``vx``, ``vy`` [m/s], ``yaw_rate``
            [rad/s], ``front_steer`` [rad], ``rear_slip_ratio`` [-] (feed-forward inputs),
            ``segment`` (index); η_plan = [ẋ, ψ̇, ẏ, Y] of eq. 18 are the columns
            vx, yaw_rate, vy, Y.
        """
        t0, ts, rows = 0.0, [], []
        for k, seg in enumerate(self.segments):
            a = seg.action
            world = place_path(seg.start_pose, a.path)
            data = np.c_[world, a.body, a.inputs, np.full(a.times.size, k)]
            ts.append(t0 + a.times)
            rows.append(data)
            t0 += a.times[-1]
        if not rows:
            return {}
        t_all = np.concatenate(ts)
        data = np.concatenate(rows)
        keep = np.r_[True, np.diff(t_all) > 1e-9]
        t_all, data = t_all[keep], data[keep]
        grid = np.arange(0.0, t_all[-1] + 1e-9, dt)
        cols = [np.interp(grid, t_all, data[:, i]) for i in range(data.shape[1])]
        cols[2] = np.interp(grid, t_all, np.unwrap(data[:, 2]))
        seg = data[np.clip(np.searchsorted(t_all, grid, side="right") - 1, 0, None), -1]
        names = ("X", "Y", "psi", "vx", "vy", "yaw_rate", "front_steer", "rear_slip_ratio")
        out = {"t": grid, **dict(zip(names, cols, strict=False))}
        out["segment"] = seg.astype(int)
        return out


class Planner:
    """Plans with the value function of one scenario stored in a library.

    Build it with :meth:`load`. ``plan(pose, trim)`` answers a query.
    """

    def __init__(self, lib: Library, scenario: str, exclude: list[str] | None = None,
                 progress: Progress | None = None) -> None:
        vf = _value_function(lib, scenario)
        a, d = vf.attrs, vf.datasets
        self.lib, self.scenario, self.attrs = lib, scenario, a
        self.trims = str(a["trims"]).split(",")
        allowed = set(str(a["allowed_maneuvers"]).split(",")) - {""}
        actions = build_actions(lib, lambda n: n in allowed, list(a["coast_times"]),
                                list(np.atleast_1d(a["clothoid_offsets"])),
                                list(np.atleast_1d(a["clothoid_lengths"])), trims=self.trims)
        labels = json.loads(a["action_labels"])
        if {q: [x.label for x in actions[q]] for q in self.trims} != labels:
            raise PlanError(f"{lib.path}: value function {scenario!r} was solved for other "
                            "maneuvers than the library now holds (re-run mplib solve-dp)")
        weights = CostWeights(**json.loads(a["weights"]))
        fields = Fields.from_datasets(d)

        def cost_model(f: Fields) -> CostModel:
            return CostModel(f, weights, float(a["reference_speed"]),
                             np.asarray(d["footprint_offsets"]), float(a["footprint_radius"]),
                             raster_margin=RASTER_MARGIN_M)

        # "all": every obstacle known; "static": before any pop-up obstacle has appeared
        self._contexts: dict[str, tuple[np.ndarray, CostModel]] = {
            "all": (np.asarray(d["J"], float), cost_model(fields))}
        if "J_static" in d:
            data = fields.data.copy()
            data[1] = np.asarray(d["fields/obstacle_distance_static"], float)
            self._contexts["static"] = (np.asarray(d["J_static"], float),
                                        cost_model(Fields(fields.origin, fields.step, data)))
        self.J, self.costs = self._contexts["all"]
        target = json.loads(a["target"])
        self.target = target
        # the pose sets of its goal states, x, y [m], ψ [rad], polygons built once: the
        # timed search tests them at every node
        self.target_sets = [(g["x"], g["y"], g.get("psi"),
                             [Polygon(v) for v in g.get("polygons") or []] or None)
                            for g in target.get("alternatives") or [target]]
        # the goal's time [s, scenario time] and speed ẋ [m/s] intervals (None: any)
        self.target_time = target.get("time")
        self.target_speed = target.get("speed")
        # the scenario times the goal is tested at inside a primitive [s] (a CommonRoad dt)
        self.goal_step_s = float(target.get("time_step") or GOAL_TIME_STEP_S)
        self.start = json.loads(a["start"])
        self.x, self.y, self.psi = (np.asarray(d[k], float) for k in ("x", "y", "psi"))
        self.area = GridArea(np.asarray(d["columns"], np.int32))
        self.excluded: list[str] = []
        self.resolve_time = 0.0
        self._expanded = 0  # actions sets priced in the current query
        # the current query's entry stages (batch, trims), if any
        self._entry: tuple[StageBatch, np.ndarray] | None = None
        self._entered_exact = False  # the query's entry stages start at the exact state
        # the least body margin [m] the current query's start stages may have (≤ 0)
        self._start_floor = 0.0
        if exclude:
            def dropped(x: Action) -> bool:  # by its name, or by a trim it starts or ends in
                return any(_matches(n, exclude) for n in (x.name, x.from_trim, x.to_trim))

            names = {n for q in self.trims for x in actions[q]
                     for n in (x.name, x.from_trim, x.to_trim)}
            unmatched = [p for p in exclude if not any(_matches(n, [p]) for n in names)]
            if unmatched:
                raise PlanError(f"exclude: {unmatched[0]!r} matches no primitive or trim of "
                                f"value function {scenario!r}")
            kept = {q: [x for x in actions[q] if not dropped(x)] for q in self.trims}
            if not any(kept.values()):
                raise PlanError(f"exclude: {', '.join(exclude)} leaves no primitive to plan "
                                "with")
            self.excluded = sorted({x.name if x.kind != "coast" else f"coast in {x.from_trim}"
                                    for q in self.trims for x in actions[q] if dropped(x)})
            actions = kept
            if self.excluded:
                self._resolve(actions, progress)
        self.actions = actions
        if any(x.kind == "clothoid" for q in self.trims for x in actions[q]):
            # what the online clothoid search looks up, built now rather than in a query
            cl.prepare_samples(CANDIDATE_SAMPLES)
            for _, model in self._contexts.values():
                model.fields.screen_rasters()
        # every trim's actions, prepared for pricing, and the trims they lead to
        self._batches = {q: (self.costs.batch(actions[q]),
                             np.array([self.trims.index(x.to_trim) for x in actions[q]]
                                      + [self.trims.index(q)]))
                         for q in self.trims if actions[q]}
        self._grid = ValueProblem(self.x, self.y, self.psi, self.trims, actions, self.costs,
                                  self.in_target, float(a["min_reachable_weight"]), self.area)

    @classmethod
    def load(cls, path: str | Path, scenario: str, *, scenario_hash: str | None = None,
             mu: float | None = None, vehicle_hash: str | None = None,
             exclude: list[str] | None = None, progress: Progress | None = None) -> Planner:
        """Load a library and the value function of ``scenario``.

        Parameters
        ----------
        path : path
            Library file.
        scenario : str
            Scenario name (the ``/value_functions`` key).
        scenario_hash, mu, vehicle_hash : optional
            What the caller expects; a mismatch is refused naming both values.
        exclude : list of str, optional
            Names or globs of primitives not to use — maneuvers, ``clothoid_lane_change``, or
            trims (which removes every action in, into or out of them); the value function
            is then re-solved for the remaining ones (numpy, seconds).

        Raises
        ------
        LibraryError
            Unreadable library, missing value function, or a mismatch.
        """
        lib = read_library(path, value_functions=[scenario])
        if vehicle_hash is not None and lib.vehicle_hash != vehicle_hash:
            # first: the value function of a scenario run with another car is not stale
            car = lib.vehicle.get("name", "?")
            raise PlanError(f"{path}: built for vehicle {car!r} (hash {lib.vehicle_hash[:12]}), "
                            f"but vehicle hash {vehicle_hash[:12]} was asked for (to plan the "
                            f"scenario on it, set its `vehicle:` to the file of {car!r})")
        attrs = _value_function(lib, scenario).attrs
        solved_from = attrs.get("primitives_hash")
        if solved_from != primitives_hash(lib):
            why = ("records no primitives hash (solved by an older mplib)" if solved_from is None
                   else "was solved from other trims or maneuvers than the library now holds")
            raise PlanError(f"{path}: value function {scenario!r} {why} (re-run mplib "
                            "solve-dp)")
        if scenario_hash is not None and attrs["scenario_hash"] != scenario_hash:
            raise PlanError(f"{path}: value function {scenario!r} was solved for scenario hash "
                            f"{attrs['scenario_hash'][:12]}, but the scenario now has hash "
                            f"{scenario_hash[:12]} (re-run mplib solve-dp)")
        if mu is not None and abs(float(attrs["mu"]) - mu) > 1e-12:
            raise PlanError(f"{path}: value function {scenario!r} was solved for mu = "
                            f"{attrs['mu']}, but mu = {mu} was asked for")
        return cls(lib, scenario, exclude, progress)

    # ------------------------------------------------------------------ internals
    def _resolve(self, actions: dict[str, list[Action]], progress: Progress | None) -> None:
        t0 = time.perf_counter()
        for name, (_, costs) in self._contexts.items():
            problem = ValueProblem(self.x, self.y, self.psi, self.trims, actions, costs,
                                   self._dp_target(), float(self.attrs["min_reachable_weight"]),
                                   self.area)
            self._contexts[name] = (solve(problem, progress=progress).J.astype(float), costs)
        self.J, self.costs = self._contexts["all"]
        self.resolve_time = time.perf_counter() - t0

    def _dp_target(self):
        """The target test the value function was solved with (``target_test``)."""
        if str(self.attrs.get("target_test", "node")) == "node":
            return self.in_target
        return cell_target(self.in_target, self.x, self.y, self.psi)

    def in_target(self, poses: np.ndarray) -> np.ndarray:
        """Whether poses (..., 3) are in the scenario's target set (in the pose set of any
        of its alternative goal states, where it has several)."""
        return np.any([target_set_contains(*g, poses) for g in self.target_sets], axis=0)

    def value(self, poses: np.ndarray, trims: np.ndarray) -> np.ndarray:
        """Interpolated J at poses (M, 3) in trims (M,) (indices); ∞ outside the grid."""
        return self._value_and_arrival(np.asarray(poses, float).reshape(-1, 3), trims)[0]

    def _value_and_arrival(self, poses: np.ndarray, trims: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray]:
        """J at poses (M, 3) in trims (M,), and whether they are in the target set."""
        arrived = self.in_target(poses)
        return np.where(arrived, 0.0, self._grid.value_at(self.J, poses, trims)), arrived

    def _refine_clothoid(self, pose: np.ndarray, action: Action, candidates: list
                         ) -> tuple[Action, float, np.ndarray] | None:
        """Online (a, L) search for the lane change of eq. 13 (Fig. 10)."""
        clothoid = self.lib.clothoid
        assert clothoid is not None  # a library without clothoid data has no clothoid action
        d = clothoid["datasets"]
        k = float(clothoid["attrs"]["k_lateral"])
        speed = float(action.body[0, 0])
        A, L = np.meshgrid(np.asarray(d["a_grid"]), np.asarray(d["L_grid"]), indexing="ij")
        A, L = A.ravel(), L.ravel()
        _, dy = cl.lane_change_displacement(A, L)
        same_lane_change = np.abs(dy - abs(action.displacement[1])) <= OFFSET_TOLERANCE_M
        ok = cl.is_feasible(A, L, k, self.lib.mu, speed) & (A * L <= cl.T_MAX) & same_lane_change
        A, L = A[ok], L[ok]
        sign = -1.0 if action.params.get("mirror") else 1.0
        scored = score_clothoids(self.costs, self.lib, pose, A, L, speed, sign)
        if scored is None:
            return None
        q = self.trims.index(action.to_trim)
        total = np.where(scored.feasible, scored.cost + self.value(scored.end,
                                                                   np.full(A.size, q)), np.inf)
        scored.total = total
        candidates.append(scored)
        # the screen used a few samples per candidate: re-check the best ones as a normal
        # action (about one sample per metre) and take the first that passes
        for i in np.argsort(total)[:REFINE_CHECKS]:
            if not math.isfinite(total[i]):
                return None
            best = clothoid_action(self.lib, action.from_trim, float(A[i]), float(L[i]))
            best = mirrored(best) if sign < 0 else best
            c, ok, e, _ = self.costs.evaluate(pose, best)
            if ok[0]:
                return best, float(c[0]), e[0]
        return None

    # ------------------------------------------------------------------ query
    def _expand(self, pose: np.ndarray, q: str, moving: MovingObstacles | None = None,
                t: float = 0.0, margin: float = 0.0, dead_ends: bool = False,
                exact_body: bool = False):
        """Every feasible action from (pose, q): actions, costs, end poses, J at the ends
        and whether the ends are in the target set; and J at (pose, q) itself (looked up
        in the same call). With ``moving`` obstacles, the actions start at scenario time
        ``t`` [s] and must clear them by the footprint radius + ``margin`` [m]. Actions
        whose end has J = ∞ (no way on to the target) are left out unless ``dead_ends``
        (the timed search goes on through them). ``exact_body``: a sample the covering
        circles find off the road or blocked is judged again with the body rectangle
        (:meth:`CostModel.price`), its margins at least the least of 0 and the node's own
        (:meth:`_floor`)."""
        if q not in self._batches:
            self._expanded += 1
            here = float(self.value(pose, np.array([self.trims.index(q)]))[0])
            return [], np.zeros(0), np.zeros((0, 3)), np.zeros(0), np.zeros(0, bool), here
        return self._priced(self._batches[q], pose, moving, t, margin, dead_ends, exact_body,
                            floor=self._floor(pose) if exact_body else 0.0)

    def _floor(self, pose: np.ndarray) -> float:
        """The least body margin [m] a stage from ``pose`` may have: 0, or the node's own
        where it is below 0. Only a query whose declared start is within the rasters' error
        of the edge or an obstacle has such nodes (every other stage keeps its margins ≥ 0),
        and along its plan the margin then never falls: a plan from a start that touches the
        road edge may keep that distance (an entry stage of 0.12 s moves the car 1 m along
        the edge) or move away from it, never closer."""
        if self._start_floor >= 0.0:
            return 0.0
        return min(0.0, *(float(m) for m in self.costs.body_margins(pose)))

    @property
    def entering(self) -> bool:
        """The current query starts with an entry stage (:mod:`mplib.planning.entry`)."""
        return self._entry is not None

    def _expand_start(self, pose: np.ndarray, q: str, moving: MovingObstacles | None = None,
                      t: float = 0.0, margin: float = 0.0, dead_ends: bool = False,
                      exact_body: bool = True):
        """:meth:`_expand` for the start node: the entry stages where the query's start
        speed is no trim's (J at ``pose`` then in ``q``, the trim nearest it)."""
        if self._entry is None and q not in self._batches:
            return self._expand(pose, q, moving, t, margin, dead_ends, exact_body=True)
        # the body rectangle, not its covering circles, where they find the start blocked
        return self._priced(self._entry or self._batches[q], pose, moving, t, margin,
                            dead_ends, exact_body=True, floor=self._start_floor)

    def _priced(self, batch_to, pose, moving, t, margin, dead_ends, exact_body=False,
                floor=0.0):
        """:meth:`_expand` of a prepared batch and the trims it leads to (then q's own)."""
        self._expanded += 1
        batch, to = batch_to  # ``to`` ends with q itself, for J at ``pose``
        cost, ok, end = self.costs.price(batch, pose, moving, t, margin, exact_body, floor)
        poses = np.empty((end.shape[0] + 1, 3))
        poses[:-1], poses[-1] = end, pose
        to_go, arrived = self._value_and_arrival(poses, to)
        here, to_go = float(to_go[-1]), to_go[:-1]
        keep = (ok if dead_ends else ok & np.isfinite(to_go)).nonzero()[0]
        return ([batch.actions[k] for k in keep], cost[keep], end[keep], to_go[keep],
                arrived[keep], here)

    def use(self, known: str) -> None:
        """Plan with every obstacle (``all``) or only those present from the start
        (``static``: before any pop-up obstacle has appeared)."""
        self.J, self.costs = self._contexts.get(known, self._contexts["all"])

    @property
    def has_popups(self) -> bool:
        """The scenario has obstacles that appear later (a second value function exists)."""
        return "static" in self._contexts

    def plan(self, pose, trim: str, *, speed: float | None = None, yaw_rate: float = 0.0,
             sideslip: float = 0.0, max_expansions: int = 400,
             refine: bool = True, known: str = "all", t0: float = 0.0,
             moving: MovingObstacles | None = None, time_limit_s: float | None = None,
             incumbent: list[Action] | None = None) -> Plan:
        """The plan from ``pose`` [X m, Y m, ψ rad] in ``trim``, following J.

        Each stage takes the action minimising exact stage cost + J at its exact successor
        (the one-step look-ahead of eq. 13). J is an interpolated estimate, so a look-ahead
        can dead-end; the planner then searches again with backtracking (best-first on cost
        so far + J, states merged at 0.05 m / 0.5° resolution), at most ``max_expansions``
        states.

        Parameters
        ----------
        pose : array (3,)
        trim : str
            The start trim; with ``speed``, the trim whose J estimates the start's.
        speed : float, optional
            The start speed ‖(ẋ, ẏ)‖ [m/s] where it is no trim's (a CommonRoad initial
            state): the first stage is then an entry stage cut from a stored straight speed
            change at that speed and integrated from the whole initial state
            (:mod:`mplib.planning.entry`), so the plan starts at the pose, heading, speed,
            ``yaw_rate`` and ``sideslip`` exactly. None, or a straight trim's speed: start
            in ``trim`` (that trim).
        yaw_rate, sideslip : float
            With ``speed``: the initial yaw rate ψ̇ [rad/s] and sideslip β = atan2(ẏ, ẋ)
            [rad] the entry stage starts at (0: straight ahead).
        max_expansions : int
            Bound on the states expanded before the query gives up.
        refine : bool
            Optimise a chosen clothoid lane change over the full (a, L) grid online.
        known : str
            ``all`` (every obstacle, the default) or ``static`` (before any pop-up obstacle
            has appeared: the value function solved without them).
        t0 : float
            Scenario time of the query [s] (the target's time interval is in scenario time).
        moving : MovingObstacles, optional
            Obstacles on their trajectories. With any, or with a target time or speed
            interval, the plan comes from the search in (X, Y, ψ, q, t) of
            :mod:`mplib.planning.timed` (no online clothoid refinement: the DP's lane
            changes are used as they are); otherwise as described above.
        time_limit_s : float, optional
            Wall-time budget of that search [s] (None: only ``max_expansions`` bounds it).
        incumbent : list of Action, optional
            For that search: actions to drive from ``pose`` (a closed loop's previous plan,
            :func:`remainder`), the first plan it holds where they are still clear and end
            in the goal; the plan's ``search["incumbent"]`` says whether it is that plan
            (:class:`~mplib.planning.timed.TimedResult`).

        Notes
        -----
        Where the entry stages from the exact initial state lead to no plan within these
        limits, the query is made once more with the stored cuts, straight ahead at
        ``speed`` (the first segment's ``exact_start`` false and ``entry_note`` say so), and
        that plan is returned if it is feasible.
        """
        query = {"speed": speed, "yaw_rate": yaw_rate, "sideslip": sideslip,
                 "max_expansions": max_expansions, "refine": refine, "known": known, "t0": t0,
                 "moving": moving, "time_limit_s": time_limit_s, "incumbent": incumbent}
        result = self._query(pose, trim, exact_entry=True, **query)
        if not result.feasible and self._entered_exact:
            retry = self._query(pose, trim, exact_entry=False, **query)
            if retry.feasible:
                return retry
        return result

    def _query(self, pose, trim: str, *, speed, yaw_rate, sideslip, max_expansions, refine,
               known, t0, moving, time_limit_s, incumbent, exact_entry: bool) -> Plan:
        """One query of :meth:`plan`, its entry stages from the exact state or not."""
        clock = time.perf_counter()
        self.use(known)
        self._expanded = 0
        if trim not in self.trims:
            raise PlanError(f"{self.lib.path}: trim {trim!r} is not planned in scenario "
                            f"{self.scenario!r} (planned trims: {', '.join(self.trims)})")
        pose = np.asarray(pose, float)
        t0 = float(t0)
        trim, no_entry = self._prepare_entry(trim, speed, yaw_rate, sideslip, exact_entry)
        if no_entry:
            search = {"method": "none", "expansions": 0, "time_s": 0.0, "weight": None,
                      "passes": 0}
            return self._assemble(pose, trim, [], False, math.inf, no_entry, [], clock, t0,
                                  search)
        if (moving is not None and len(moving)) or self.target_time is not None or (
                self.target_speed is not None) or self.target.get("alternatives"):
            return self._plan_timed(pose, trim, t0, moving, max_expansions, time_limit_s,
                                    clock, incumbent)
        reason = ""
        goal, predicted = self._greedy(pose, trim, max_expansions)
        # a first stage checked the footprint at the start (every action's first sample);
        # without one, check it here
        if not goal and not bool(self.costs.body_free(pose)):
            goal, reason = None, self._start_blocked(pose)
        elif goal is None and not math.isfinite(predicted):
            reason = self._infeasible_reason()
        elif goal is None:
            goal, reason = self._search(pose, trim, max_expansions)
        # the entry is the query's first stage only: the refinement below searches again
        # from the middle of the plan
        self._entry = None
        candidates: list = []
        stages = goal or []
        i = 0
        while refine and i < len(stages):
            action, start, end, cost = stages[i]
            if action.kind == "clothoid":
                better = self._refine_clothoid(start, action, candidates)
                q = np.array([self.trims.index(action.to_trim)])
                if better is not None and (better[1] + self.value(better[2], q)[0]
                                           <= cost + self.value(end, q)[0] + 1e-12):
                    rest, _ = self._search(better[2], action.to_trim, max_expansions)
                    if rest is not None:
                        stages = [*stages[:i], (better[0], start, better[2], better[1]), *rest]
            i += 1
        feasible = goal is not None and bool(self.in_target(stages[-1][2] if stages else pose))
        search = {"method": "look-ahead, then best-first", "expansions": self._expanded,
                  "time_s": time.perf_counter() - clock, "weight": None, "passes": 1}
        return self._assemble(pose, trim, stages, feasible, predicted, reason, candidates,
                              clock, t0, search)

    def _prepare_entry(self, trim: str, speed: float | None, yaw_rate: float = 0.0,
                       sideslip: float = 0.0, exact: bool = True) -> tuple[str, str]:
        """Set the query's entry stages for start ``speed`` [m/s], ``yaw_rate`` [rad/s] and
        ``sideslip`` [rad] (from the exact state, or with ``exact`` false the stored cuts);
        the start trim (the straight trim of that speed where there is one) and why no plan
        can start ("" if one can)."""
        self._entry, self._entered_exact = None, False
        if speed is None:
            return trim, ""
        in_trim = start_trim(self.lib, self.trims, float(speed))
        if in_trim is not None:
            return in_trim, ""
        names = sorted({x.name for q in self.trims for x in self.actions[q]
                        if x.kind == "maneuver"})
        entries = entry_actions(self.lib, float(speed), names, yaw_rate=float(yaw_rate),
                                sideslip=float(sideslip), exact=exact)
        self._entered_exact = any(a.params["exact_start"] for a in entries)
        if not entries:
            return trim, (f"the start speed {speed:.3f} m/s is no planned trim's and no "
                          "planned straight speed change passes it (no entry stage)")
        self._entry = (self.costs.batch(entries),
                       np.array([self.trims.index(x.to_trim) for x in entries]
                                + [self.trims.index(trim)]))
        return trim, ""

    def _plan_timed(self, pose: np.ndarray, trim: str, t0: float,
                    moving: MovingObstacles | None, max_expansions: int,
                    time_limit_s: float | None, clock: float,
                    incumbent: list[Action] | None = None) -> Plan:
        """The plan of the search in (X, Y, ψ, q, t) (:func:`timed_search`)."""
        predicted = float(self.value(pose, np.array([self.trims.index(trim)]))[0])
        # the rasters' own error (a declared start the true body fits was refused by it):
        # the plan's stages may be as close to the edge or an obstacle as the start, never
        # closer (:meth:`_floor`)
        self._start_floor = min(0.0, *(float(m) for m in self.costs.body_margins(pose)))
        if self._start_floor < -start_raster_tolerance(self.costs):
            found = None
            reason = self._start_blocked(pose)
            search = {"method": "anytime weighted A*", "expansions": 0, "time_s": 0.0,
                      "weight": None, "passes": 0}
        else:
            found = timed_search(self, pose, trim, t0, moving, max_expansions, time_limit_s,
                                 incumbent=incumbent)
            reason, search = found.reason, found.search()
        self._entry, self._start_floor = None, 0.0  # the query's own
        stages = found.stages if found is not None and found.stages is not None else []
        return self._assemble(pose, trim, stages, found is not None and found.stages is not None,
                              predicted, reason, [], clock, t0, search)

    def _start_blocked(self, pose: np.ndarray) -> str:
        """Why no plan leaves ``pose``: how far the body rectangle itself leaves the road or
        reaches into an obstacle (the import's note names the obstacle)."""
        road, obstacle = (float(m) for m in self.costs.body_margins(pose))
        parts = ([f"the body leaves the road by {-road:.2f} m"] if road < 0 else []) + (
            [f"the body reaches {-obstacle:.2f} m into an obstacle"] if obstacle < 0 else [])
        return f"the start pose is off the road or in collision: {'; '.join(parts)}"

    def _assemble(self, pose, trim, stages, feasible, predicted, reason, candidates, clock,
                  t0, search) -> Plan:
        """The :class:`Plan` of stages [(action, start, end, cost)]."""
        segments: list[Segment] = []
        for action, start, end, cost in stages:
            _append(segments, action, start, end, cost)
        final = segments[-1].end_pose if segments else pose
        alpha = max((s.alpha_max for s in segments), default=0.0)
        arrival = t0 + sum(s.duration for s in segments) if feasible else None
        return Plan(feasible, segments, pose, trim, final, float(sum(s.cost for s in segments)),
                    predicted, alpha, "" if feasible else reason, candidates,
                    time.perf_counter() - clock, t0, arrival, search)

    def _greedy(self, pose: np.ndarray, trim: str, max_stages: int):
        """Follow J by one-step look-ahead: the stages if they reach the target (else None),
        and J at the start (0 in the target set; where it is ∞ the DP found no plan and
        none is tried). An entry stage is taken even from a start in the target set."""
        arrived = not self.entering and bool(self.in_target(pose))
        stages: list[tuple] = []
        q, start_value = trim, 0.0
        for _ in range(max_stages):
            if arrived:
                return stages, start_value
            expand = self._expand if stages else self._expand_start
            acts, costs, ends, to_go, arrivals, here = expand(pose, q)
            if not stages:
                start_value = here
            if not acts or not math.isfinite(start_value):
                return None, start_value
            k = int(np.argmin(costs + to_go))
            stages.append((acts[k], pose, ends[k], float(costs[k])))
            pose, q, arrived = ends[k], acts[k].to_trim, bool(arrivals[k])
        return None, start_value

    def _search(self, pose: np.ndarray, trim: str, max_expansions: int):
        """Best-first search on g + J; returns ([(action, start, end, cost)], reason)."""
        import heapq

        counter = 0
        heap: list[tuple[float, float, int, np.ndarray, str, Any]] = [
            (float(self.value(pose, np.array([self.trims.index(trim)]))[0]), 0.0, counter, pose,
             trim, None)]
        closed: set = set()
        expansions = 0
        while heap and expansions < max_expansions:
            _, g, _, p, q, node = heapq.heappop(heap)
            key = state_key(p, q)
            if key in closed:
                continue
            closed.add(key)
            if (node is not None or not self.entering) and bool(self.in_target(p)):
                return unwind(node), ""
            expansions += 1
            acts, costs, ends, to_go, _, _ = (self._expand_start if node is None
                                              else self._expand)(p, q)
            for act, c, e, h in zip(acts, costs, ends, to_go, strict=True):
                if state_key(e, act.to_trim) in closed:
                    continue
                counter += 1
                child = (act, p, e, float(c), node)
                heapq.heappush(heap, (g + c + h, g + c, counter, e, act.to_trim, child))
        if expansions >= max_expansions:
            return None, f"no plan found within {max_expansions} expanded states"
        return None, self._infeasible_reason()

    def _infeasible_reason(self) -> str:
        if self.excluded or int(self.attrs.get("obstacle_blocked", 0)) == 0:
            return "every plan leaves the road"
        return "every plan leaves the road or collides with an obstacle"


def remainder(plan: Plan, elapsed: float, lib: Library) -> list[Action] | None:
    """The actions of ``plan`` still to drive ``elapsed`` [s] after its start: the rest of
    the coast in progress (eq. 5, exact arc, from wherever the car is), then the later
    segments' actions as planned; from a segment's start, that segment on. None where
    nothing is left or ``elapsed`` falls inside a maneuver, a clothoid or an entry stage (a
    primitive is not cut; the closed loop replans only while coasting)."""
    start = 0.0
    for k, seg in enumerate(plan.segments):
        later = [s.action for s in plan.segments[k + 1:]]
        if abs(elapsed - start) <= 1e-9:
            return [seg.action, *later]
        start += seg.duration
        if elapsed < start:
            if seg.kind != "trim":
                return None
            return [coast_action(lib, seg.from_trim, start - elapsed), *later]
    return None


def _value_function(lib: Library, scenario: str) -> ValueFunctionRecord:
    try:
        return ValueFunctionRecord.read(lib, scenario)
    except LibraryError as exc:
        raise PlanError(str(exc)) from None


def _matches(name: str, patterns: list[str]) -> bool:
    return any(fnmatch.fnmatchcase(name, p) for p in patterns)


def _append(segments: list[Segment], action: Action, start: np.ndarray, end: np.ndarray,
            cost: float) -> None:
    last = segments[-1] if segments else None
    if action.kind == "coast" and last is not None and last.kind == "trim" and (
            last.from_trim == action.from_trim):
        tau = last.duration + action.duration  # a coast cut at the goal is shorter than its tau
        prev = last.action
        merged = Action("coast", "coast", action.from_trim, action.to_trim, tau,
                        np.concatenate([prev.times, prev.times[-1] + action.times[1:]]),
                        np.concatenate([prev.path, compose(prev.path[-1], action.path[1:],
                                                           wrap=False)]),
                        np.concatenate([prev.body, action.body[1:]]),
                        np.concatenate([prev.inputs, action.inputs[1:]]), 0.0, {"tau": tau})
        segments[-1] = Segment("trim", action.from_trim, action.from_trim, action.to_trim, tau,
                               last.start_pose, end.copy(), last.cost + cost, 0.0, merged,
                               {"tau": tau})
        return
    kind = "trim" if action.kind == "coast" else action.kind
    name = action.from_trim if kind == "trim" else action.name
    segments.append(Segment(kind, name, action.from_trim, action.to_trim, action.duration,
                            start.copy(), end.copy(), cost, float(action.alpha_max), action,
                            dict(action.params)))


def score_clothoids(costs: CostModel, lib: Library, pose: np.ndarray, a: np.ndarray,
                    L: np.ndarray, speed: float, sign: float) -> Candidates | None:
    """Cost, feasibility, end pose and α_max of many clothoid lane changes from ``pose``.

    Each candidate (a_i, L_i), with a_i·L_i ≤ T_MAX, is sampled at
    :data:`CANDIDATE_SAMPLES` equal arc-length fractions (:func:`cl.lane_change_samples`),
    then checked and priced like a maneuver (eq. 12) at ``speed`` [m/s] by
    :meth:`CostModel.screen` (single precision, nearest raster node), :data:`SCREEN_CHUNK`
    candidates at a time. ``sign`` = −1 mirrors them (lane change to the right). ``None``
    when there are no candidates.
    """
    if a.size == 0:
        return None
    pose = np.asarray(pose, float)
    alpha = clothoid_alpha_max(lib, a, L, speed)
    duration = (4.0 * L / speed).astype(np.float32)
    cost, feasible, end = np.empty(a.size), np.empty(a.size, bool), np.empty((a.size, 3))
    unit = trapezoid_weights(np.linspace(0.0, 1.0, CANDIDATE_SAMPLES)).astype(np.float32)
    for start in range(0, a.size, SCREEN_CHUNK):
        part = slice(start, start + SCREEN_CHUNK)
        x, y, psi, kappa = cl.lane_change_samples(a[part], L[part], CANDIDATE_SAMPLES)
        if sign < 0:
            y, psi = -y, -psi
        weights = unit[:, None] * duration[part]
        body = (costs.body_integrand(speed, speed * kappa) * weights).sum(axis=0)
        cost[part], feasible[part] = costs.screen(pose, (x, y, psi), weights, body,
                                                  (speed, 0.0), alpha[part])
        end[part] = compose(pose, np.stack([x[-1], y[-1], psi[-1]], axis=-1))
    return Candidates(pose, a, L, sign, cost, feasible & np.isfinite(alpha), end, alpha)


@dataclass
class Candidates:
    """Online clothoid candidates (a, L) scored from one pose (the Fig. 10 picture).

    ``sign`` = −1 for lane changes to the right; ``cost`` is the stage cost, ``total``
    (set by the planner) adds J at the end, ∞ where infeasible.
    """

    pose: np.ndarray
    a: np.ndarray
    L: np.ndarray
    sign: float
    cost: np.ndarray
    feasible: np.ndarray
    end: np.ndarray
    alpha_max: np.ndarray
    total: np.ndarray | None = None

    def paths(self, every: int = 1) -> np.ndarray:
        """World paths (M / every, S, 3) of every ``every``-th candidate."""
        x, y, psi, _ = cl.lane_change_samples(self.a[::every], self.L[::every],
                                              CANDIDATE_SAMPLES)
        rel = np.stack([x.T, self.sign * y.T, self.sign * psi.T], axis=-1).astype(float)
        return compose(self.pose, rel, wrap=False)


__all__ = ["CLOTHOID_NAME", "Candidates", "Plan", "PlanError", "Planner", "Segment",
           "remainder", "score_clothoids"]
