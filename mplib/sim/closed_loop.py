"""The closed loop of paper Fig. 1: plan with primitives, track with NMPC, on a simulated car.

Each control period (20 Hz by default) the controller sees the (noisy) plant state, the
planner's reference over the MPC horizon, and returns an input; the plant integrates the
four-wheel model at a fine step. Every ``replan_dt`` the planner is queried again from the
measured pose while the plan is coasting in a trim (a maneuver or lane change in progress
is not cut), and at once when a pop-up obstacle appears (from the straight trim nearest the
measured speed); the value function that knows the pop-up obstacles is used from then on.
Each query gives the planner the current time and the moving obstacles (on their known
trajectories), and the summary measures the footprint against each moving obstacle where it
is at the same time.

Modes (``sim.driver``):

* ``autonomous`` — the controller drives from the start;
* ``attentive`` — the lane-keeping driver drives; the controller takes over only once a
  threat exists and the planned path's α_max exceeds ``takeover_alpha_max_deg``;
* ``distracted`` — the controller takes over as soon as the planner detects a threat (an
  obstacle is present), so it follows a gentler path.

Each replanning query is anytime with a hard limit, ``sim.plan_time_limit_s`` (default
:attr:`~mplib.sim.settings.SimConfig.query_time_limit_s`: the replanning period minus
the MPC's share): it returns the best plan found by then. The first query, at t = 0 before
the car moves, is the offline plan and has no time limit (only the expansion budget). Each
later query is seeded with the plan being followed, its remainder from the measured pose
and time (:func:`~mplib.planning.planner.remainder`): where that is still clear and ends in
the goal, the search holds it from the start and returns it unless it finds a cheaper plan
(then status ``kept previous plan``, ``incumbent`` ``kept``: the controller follows that
plan on, its reference as it was). When a query hits its limit
without a plan (the remainder blocked from where the car is), the controller keeps
following the previous plan while it has stages left, and brakes only once it has none.
Each query's status, time, expansions, passes, whether it hit the limit and the verdict on
the seed are in the summary's ``queries``.

Braking recovery: when the planner finds no feasible plan, the controller brakes along the
lane the car is in towards the ``brake_to_trim`` speed (and on to a stop if there is still
no plan there), replanning every ``replan_dt`` from the straight trim nearest the measured speed —
eq. 10's curvature limit grows as 1/ẋ² — until a plan appears.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mplib.control.nmpc import NMPC
from mplib.errors import ConfigError
from mplib.planning.actions import is_straight
from mplib.planning.costs import body_rectangle, footprint_moving_distance
from mplib.planning.geometry import Footprint
from mplib.planning.motion import trim_arc
from mplib.planning.moving import MovingObstacles
from mplib.planning.planner import Plan, Planner, remainder
from mplib.primitives import DRIFT_SIDESLIP_RAD
from mplib.progress import Progress, Step
from mplib.sim.drivers import LaneKeeper
from mplib.sim.expect import check_expect
from mplib.sim.plant import Plant
from mplib.sim.summary import (
    QUERY_STATUSES,
    MovingObstaclesSummary,
    ObstacleAt,
    QueryRecord,
    QueryStatistics,
    SimSummary,
)
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import load_vehicle, vehicle_from_yaml_text

if TYPE_CHECKING:
    from mplib.scenario.load import LoadedScenario

MODES = {"driver": 0, "tracking": 1, "braking": 2}
MIN_SLIP_SPEED_MPS = 1.0
"""Below this speed ‖(ẋ, ẏ)‖ [m/s] the sideslip β and the tyre slip angles are undefined
(atan2 of two near-zero velocities swings to ±180°): logged summaries and plots mask them."""


@dataclass
class RunLog:
    """Per-control-step log of a closed-loop run (all arrays have N rows).

    ``state`` is the plant's true ξ, ``measured`` what the controller saw; ``reference``
    the plan at the same time (rows ``REF_NAMES`` of the NMPC, NaN while no plan is
    tracked); ``mode`` indexes :data:`MODES`.
    """

    t: list = field(default_factory=list)
    state: list = field(default_factory=list)
    measured: list = field(default_factory=list)
    input: list = field(default_factory=list)
    controller_input: list = field(default_factory=list)
    driver_input: list = field(default_factory=list)
    blend: list = field(default_factory=list)
    reference: list = field(default_factory=list)
    reference_input: list = field(default_factory=list)
    segment: list = field(default_factory=list)
    plan_id: list = field(default_factory=list)
    takeover: list = field(default_factory=list)
    mode: list = field(default_factory=list)
    mpc_success: list = field(default_factory=list)
    mpc_iterations: list = field(default_factory=list)
    mpc_ms: list = field(default_factory=list)
    slip_angles: list = field(default_factory=list)
    front_steer: list = field(default_factory=list)
    rear_slip: list = field(default_factory=list)
    plans: list = field(default_factory=list)
    followed: list = field(default_factory=list)
    queries: list[QueryRecord] = field(default_factory=list)
    """One record per planner query, in order."""
    events: list = field(default_factory=list)
    final_state: np.ndarray | None = None
    """The plant's true ξ (6,) after the last step, at t = N·control_dt (not a logged row:
    no input is applied from it)."""

    def arrays(self) -> dict[str, np.ndarray]:
        """The per-step lists as numpy arrays."""
        skip = {"plans", "followed", "queries", "events", "final_state"}
        return {k: np.asarray(v) for k, v in self.__dict__.items() if k not in skip}


@dataclass
class SimResult:
    """A finished run: its log, its summary, and what it ran on."""

    log: RunLog
    summary: SimSummary
    scenario: LoadedScenario
    library: Path
    planner: Planner

    def to_json(self) -> dict[str, Any]:
        """What ``mplib simulate --json`` prints: the summary (docs/run-format.md#summary)."""
        return self.summary.to_json()

    def sampled(self, dt: float) -> dict[str, np.ndarray]:
        """The executed trajectory (the plant's true states) every ``dt`` [s] from t = 0.

        Returns ``t`` [s], ``X``, ``Y`` [m], ``psi`` [rad], ``vx``, ``vy`` [m/s],
        ``yaw_rate`` [rad/s] and ``front_steer`` [rad] (the steer acting at the wheels) at the
        logged control steps that fall on multiples of ``dt``, and at the state after the
        last step if it does too (the state in which a run reaching the target ends; its
        steer is the last step's).

        Raises
        ------
        ValueError
            ``dt`` is not a whole multiple of the control period.
        """
        every = steps_per(dt, self.scenario.scenario.sim.control_dt)
        a = self.log.arrays()
        rows = slice(0, None, every)
        t, state, steer = a["t"][rows], a["state"][rows], a["front_steer"][rows]
        n = len(a["t"])
        if self.log.final_state is not None and n % every == 0:
            t = np.r_[t, n * self.scenario.scenario.sim.control_dt]
            state = np.vstack([state, self.log.final_state])
            steer = np.r_[steer, a["front_steer"][-1]]
        return {"t": t, "X": state[:, 0], "Y": state[:, 1], "psi": state[:, 2],
                "vx": state[:, 3], "vy": state[:, 4], "yaw_rate": state[:, 5],
                "front_steer": steer}


def steps_per(dt: float, control_dt: float) -> int:
    """How many control periods make ``dt`` [s]; ValueError unless a whole number ≥ 1."""
    n = round(dt / control_dt)
    if n < 1 or abs(n * control_dt - dt) > 1e-9 * max(1.0, dt):
        raise ValueError(f"a time step of {dt:g} s is not a whole multiple of the control "
                         f"period sim.control_dt = {control_dt:g} s")
    return n


class _Reference:
    """A plan's reference, sampled at the control period and extended past its end."""

    def __init__(self, plan: Plan, t0: float, dt: float, final_body: np.ndarray,
                 final_input: np.ndarray) -> None:
        ref = plan.reference(dt)
        self.t0, self.dt = t0, dt
        self.rows = np.stack([ref[k] for k in ("vx", "yaw_rate", "vy", "X", "Y", "psi")])
        self.inputs = np.stack([ref["front_steer"], ref["rear_slip_ratio"]])
        self.segment = ref["segment"]
        self.final_body = np.asarray(final_body, float)
        self.final_input = np.asarray(final_input, float)
        self.plan = plan

    def segment_at(self, t: float) -> int:
        """Index of the plan segment at time t (len(segments) past the plan's end)."""
        k0 = round((t - self.t0) / self.dt)
        m = self.rows.shape[1]
        return int(self.segment[min(k0, m - 1)]) if k0 < m else len(self.plan.segments)

    def window(self, t: float, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Rows at t + dt·(0..n) (6, n + 1) and inputs at t + dt·(0..n−1) (2, n)."""
        k0 = round((t - self.t0) / self.dt)
        idx = k0 + np.arange(0, n + 1)
        m = self.rows.shape[1]
        rows = np.empty((6, n + 1))
        inside = idx < m
        rows[:, inside] = self.rows[:, idx[inside]]
        if not np.all(inside):
            extra = (idx[~inside] - (m - 1)) * self.dt
            end = self.rows[3:6, -1]
            poses = trim_arc(self.final_body, end, extra)
            rows[:3, ~inside] = self.final_body[[0, 2, 1], None]
            rows[3:, ~inside] = poses.T
        inputs = np.where(idx < m, self.inputs[:, np.minimum(idx, m - 1)],
                          self.final_input[:, None])
        return rows, inputs[:, :n]

    def coasting(self, seg: int) -> str | None:
        """The trim being coasted in at segment ``seg`` (None inside a maneuver)."""
        if seg >= len(self.plan.segments):
            return self.plan.segments[-1].to_trim if self.plan.segments else None
        s = self.plan.segments[seg]
        return s.from_trim if s.kind == "trim" else None


def simulate(loaded: LoadedScenario, library: str | Path, *, progress: Progress | None = None,
             planner_sees_moving: bool = True) -> SimResult:
    """Run a scenario's closed loop.

    Parameters
    ----------
    loaded : LoadedScenario
    library : path
        Library with the scenario's value function (``mplib solve-dp``).
    progress : Progress, optional
        Told each ``"steps"`` :class:`~mplib.progress.Step`: control steps done of
        ``sim.duration / sim.control_dt``.
    planner_sees_moving : bool
        Give the planner the moving obstacles (default). False is the ablation of a planner
        blind to them: they still move, and the summary still measures the clearance to them.

    Raises
    ------
    LibraryError
        The value function is missing or does not match the scenario.
    """
    scen, sim = loaded.scenario, loaded.scenario.sim
    vehicle = load_vehicle(loaded.vehicle_path)
    planner = Planner.load(library, scen.name, scenario_hash=loaded.planning_hash, mu=scen.mu,
                           vehicle_hash=vehicle.hash)
    lib = planner.lib
    if sim.brake_to_trim not in lib.trims:
        raise ConfigError(f"{loaded.path}: sim.brake_to_trim: trim {sim.brake_to_trim!r} is not "
                          f"in {library} (it has: {', '.join(lib.trims)})")
    lib_params = vehicle_from_yaml_text(lib.configs["vehicle"], str(library))
    mpc = NMPC(VehicleModel(lib_params, lib.mu), sim.mpc)
    plant_mu = scen.mu if sim.plant.mu is None else sim.plant.mu
    plant = Plant(vehicle.params, plant_mu, sim.plant, sim.control_dt, sim.plant_dt)
    road, obstacles, moving = scen.world.road, scen.world.obstacles, scen.world.moving
    planned_moving = moving if len(moving) and planner_sees_moving else None
    fp = scen.build_footprint(vehicle.params.length_m, vehicle.params.width_m)
    start_trim = lib.trims[scen.start.trim]
    lane = scen.world.reference_path or road.centerline
    driver = LaneKeeper(lane, float(start_trim.body_state[0]), start_trim.input,
                        sim.driver_model)
    straight = sorted((t for t in planner.trims if is_straight(lib.trims[t].body_state)),
                      key=lambda t: lib.trims[t].body_state[0])

    dt, Hp = sim.control_dt, sim.mpc.horizon
    n_steps = round(sim.duration / dt)
    replan_every = max(1, round(sim.replan_dt / dt))
    # the plant starts at the true initial state: the declared speed, sideslip and yaw rate
    # where they are given (with the start trim's input), else the trim's
    x = plant.initial_state(np.r_[scen.start.pose, scen.start.body_state(start_trim.body_state)],
                            start_trim.input)
    u = start_trim.input.copy()
    mpc.reset(u)
    log = RunLog()
    autonomous = sim.driver == "autonomous"
    takeover_t: float | None = 0.0 if autonomous else None
    seen = np.zeros(len(obstacles), bool)
    popup = np.array([o.appear_time is not None or o.appear_distance is not None
                      for o in obstacles.items], bool)
    ref: _Reference | None = None
    braking = False
    plan_id = -1
    wall0 = time.perf_counter()
    reached = None
    started_in = _arrived(scen, x[:6], 0.0)
    # a CommonRoad scenario's run ends on one of its time steps: the goal is tested there
    try:
        ends_every = 1 if scen.source is None else steps_per(scen.source.time_step, dt)
    except ValueError:  # simulate --solution refuses such a time step before the run
        ends_every = 1
    for k in range(n_steps):
        t = k * dt
        xi = plant.measure(x)
        appeared = False
        if len(obstacles):
            now = seen | obstacles.active(t, xi[:2])
            appeared = bool(np.any(now & ~seen & popup))
            seen = now
        popup_seen = bool(np.any(seen & popup))
        threat = bool(seen.any()) or autonomous or len(moving.at(t)) > 0
        seg = ref.segment_at(t) if ref is not None else -1
        coasting = ref.coasting(seg) if ref is not None else None
        if appeared:
            log.events.append((t, "an obstacle appeared: replanning"))
        if appeared or (k % replan_every == 0 and (ref is None or braking
                                                    or coasting is not None)):
            trim = coasting if (coasting is not None and not braking) else _nearest(
                straight, lib, xi[3])
            known = "all" if popup_seen or not planner.has_popups else "static"
            # the plan followed, from where the car is now: the search's first incumbent
            previous = (remainder(ref.plan, t - ref.t0, lib)
                        if ref is not None and not braking and not appeared else None)
            plan = (planner.plan(xi[:3], trim, speed=scen.start.speed if k == 0 else None,
                                 yaw_rate=scen.start.yaw_rate or 0.0,
                                 sideslip=scen.start.sideslip or 0.0, known=known, t0=t,
                                 moving=planned_moving,
                                 time_limit_s=None if not log.queries
                                 else sim.query_time_limit_s, incumbent=previous)
                    if threat else None)
            log.plans.append({"t": t, "trim": trim, "plan": plan})
            status = "not followed"
            if plan is not None:
                decided = _decide(sim, plan, takeover_t is not None)
                if decided == "takeover":
                    takeover_t = t
                    log.events.append((t, f"takeover (α_max {math.degrees(plan.alpha_max):.2f}°)"))
                if takeover_t is not None:
                    if plan.feasible and plan.search.get("incumbent") == "kept":
                        # the plan followed, still clear from where the car is: followed on
                        status = "kept previous plan"
                    elif plan.feasible:
                        if braking:
                            log.events.append((t, "feasible plan found: braking released"))
                        braking = False
                        plan_id += 1
                        log.followed.append((t, plan))
                        last = plan.segments[-1].to_trim if plan.segments else trim
                        ref = _Reference(plan, t, dt, lib.trims[last].body_state,
                                         lib.trims[last].input)
                        status = "planned"
                    elif plan.search.get("hit_limit") and not braking and ref is not None and (
                            seg < len(ref.plan.segments)):
                        status = "kept previous plan"
                    elif sim.braking_recovery:
                        status = "braking"
                        if not braking:
                            braking = True
                            log.events.append((t, f"no feasible plan ({plan.reason}): "
                                                  "braking"))
                            ref = None
                log.queries.append(_query_record(t, status, plan))
        # the controller's reference
        if braking or ref is None:
            slow = float(lib.trims[sim.brake_to_trim].body_state[0])
            # brake to the slow trim; if there is still no plan there, on to a stop
            target_speed = (slow if xi[3] > slow + 0.5 else 0.0) if braking else driver.speed
            lane_now = _nearest_lane(road, xi) if braking else driver.lane
            rows = _braking_reference(lane_now, xi, Hp, dt, target_speed,
                                      sim.brake_deceleration)
            uff = np.tile([0.0, 0.0 if braking else start_trim.input[1]], (Hp, 1)).T
            now = np.full(6, np.nan)
        else:
            rows, uff = ref.window(t, Hp)
            rows, now = rows[:, 1:], rows[:, 0]
        step = mpc.step(xi, rows, uff)
        u_driver = driver.input(xi)
        blend = 1.0 if takeover_t is not None else 0.0
        if takeover_t is not None and not autonomous and sim.driver_model.blend_time > 0:
            blend = min(1.0, (t - takeover_t) / sim.driver_model.blend_time)
        u = (1 - blend) * u_driver + blend * step.u
        mpc.u_prev = u.copy()  # rate limits act on what was applied
        log.t.append(t)
        log.state.append(x[:6].copy())
        log.measured.append(xi)
        log.input.append(u.copy())
        log.controller_input.append(step.u)
        log.driver_input.append(u_driver)
        log.blend.append(blend)
        tracking = takeover_t is not None and not braking and ref is not None
        log.reference.append(now if tracking else np.full(6, np.nan))
        log.reference_input.append(uff[:, 0])
        log.segment.append(seg if tracking else -1)
        log.plan_id.append(plan_id if tracking else -1)
        log.takeover.append(takeover_t is not None)
        log.mode.append(MODES["braking"] if braking else MODES["tracking"] if tracking
                        else MODES["driver"])
        log.mpc_success.append(step.success)
        log.mpc_iterations.append(step.iterations)
        log.mpc_ms.append(1e3 * step.wall_time)
        acting = plant.applied(x, u)
        log.slip_angles.append(np.asarray(plant.model.tire_info(x[3:6], acting)[0]).ravel())
        log.front_steer.append(acting[0])
        log.rear_slip.append(acting[1])
        x = plant.step(x, u)
        if progress is not None:
            progress(Step("steps", k + 1, n_steps))
        # a run that starts in the goal (a time-only CommonRoad goal over the whole road)
        # ends only at the end of the plan it follows (a plan has at least one stage; each
        # replan moves that end, so the run drives on until no plan is left in the window)
        if reached is None and _arrived(scen, x[:6], t + dt) and not (
                started_in and ref is not None and ref.segment_at(t + dt) < len(
                    ref.plan.segments)):
            reached = t + dt
            log.events.append((reached, "target set reached"))
        if reached is not None and (k + 1) % ends_every == 0:
            break
    wall = time.perf_counter() - wall0
    log.final_state = x[:6].copy()
    if reached is None:
        log.events.append((n_steps * dt, time_limit_text(sim.duration, _plan_arrival(log))))
    summary = summarise(log, road, obstacles, fp, scen, reached, wall, lib, plant.describe(),
                        moving)
    return SimResult(log, summary, loaded, Path(library), planner)


def _plan_arrival(log: RunLog) -> float | None:
    """Scenario time [s] at the end of the plan followed last (None if none was)."""
    return log.followed[-1][1].arrival_time if log.followed else None


def time_limit_text(duration: float, arrival: float | None) -> str:
    """What ended a run that did not reach the target: ``sim.duration``, and when the plan
    it followed would have arrived."""
    text = f"the time limit sim.duration = {duration:g} s ended the run"
    if arrival is None:
        return f"{text} (no plan was followed)"
    if arrival > duration:
        return f"{text}; the plan followed would have arrived at {arrival:.2f} s"
    return f"{text}; the plan followed arrived at {arrival:.2f} s, the car did not"


def _query_record(t: float, status: str, plan: Plan) -> QueryRecord:
    """The summary's record of one planner query (``queries.items``)."""
    search = plan.search
    return QueryRecord(t, status, float(search["time_s"]), int(search["expansions"]),
                       int(search["passes"]), bool(search.get("hit_limit", False)),
                       str(search.get("incumbent", "none")))


def query_statistics(queries: list[QueryRecord], time_limit_s: float) -> QueryStatistics:
    """The summary's ``queries``: the limit [s], every query's record, and the median, 95th
    percentile and maximum of their times [ms] (of the replanning queries: those after the
    first, which has no time limit), with the counts of each status."""
    times = np.array([1e3 * q.time_s for q in queries[1:]])

    def replan_ms(f) -> float | None:
        return float(f(times)) if times.size else None

    return QueryStatistics(
        time_limit_s=time_limit_s, count=len(queries),
        hit_limit=sum(q.hit_limit for q in queries),
        replan_ms_median=replan_ms(np.median),
        replan_ms_p95=replan_ms(lambda v: np.percentile(v, 95)),
        replan_ms_max=replan_ms(np.max),
        first_ms=1e3 * queries[0].time_s if queries else None,
        statuses={s: sum(q.status == s for q in queries) for s in QUERY_STATUSES},
        items=tuple(queries))


def _arrived(scen, state: np.ndarray, t: float) -> bool:
    """The state ξ (6,) at time t [s] meets a goal state of the target: the pose in it, and
    t and the speed ‖(ẋ, ẏ)‖ [m/s] in its time and speed intervals where it has them (a
    CommonRoad goal's time and velocity)."""
    speed = math.hypot(state[3], state[4])
    return any(g.meets(t, speed) and bool(g.contains(state[:3])) for g in scen.target.states)


def _nearest(straight: list[str], lib, speed: float) -> str:
    return min(straight, key=lambda q: abs(lib.trims[q].body_state[0] - speed))


def _decide(sim, plan: Plan, taken_over: bool) -> str | None:
    """Whether this plan triggers the takeover (semi-autonomous modes)."""
    if taken_over:
        return None
    if sim.driver == "distracted":
        return "takeover"
    threshold = math.radians(sim.takeover_alpha_max_deg)
    if not plan.feasible or plan.alpha_max > threshold:
        return "takeover"
    return None


def _nearest_lane(road, xi):
    """The centre line of the lane the vehicle is in."""
    offsets = [float(road.lane_center(i).project(xi[:2]).offset) for i in range(road.lanes)]
    return road.lane_center(int(np.argmin(np.abs(offsets))))


def _braking_reference(lane, xi, n: int, dt: float, target_speed: float,
                       deceleration: float) -> np.ndarray:
    """Along ``lane``, the speed falling at ``deceleration`` to ``target_speed`` (6, n)."""
    speed = np.maximum(target_speed, xi[3] - deceleration * dt * np.arange(1, n + 1))
    if xi[3] < target_speed:
        speed = np.full(n, target_speed)
    stations = lane.project(xi[:2]).station + np.cumsum(speed * dt)
    pts, headings = lane.point_at(stations)
    return np.stack([speed, np.zeros(n), np.zeros(n), pts[:, 0], pts[:, 1], headings])


def _too_slow(state: np.ndarray) -> np.ndarray:
    """Rows of states (N, 6) whose speed ‖(ẋ, ẏ)‖ is below :data:`MIN_SLIP_SPEED_MPS`."""
    state = np.asarray(state, float)
    return np.hypot(state[:, 3], state[:, 4]) < MIN_SLIP_SPEED_MPS


def sideslip(state: np.ndarray) -> np.ndarray:
    """β = atan2(ẏ, ẋ) [rad] of states (N, 6); NaN below :data:`MIN_SLIP_SPEED_MPS`."""
    state = np.asarray(state, float)
    return np.where(_too_slow(state), np.nan, np.arctan2(state[:, 4], state[:, 3]))


def masked_slip_angles(state: np.ndarray, slip_angles: np.ndarray) -> np.ndarray:
    """Tyre slip angles (N, 4) [rad] with NaN where the speed is below MIN_SLIP_SPEED_MPS."""
    return np.where(_too_slow(state)[:, None], np.nan, slip_angles)


def _max_abs_deg(values: np.ndarray) -> float | None:
    finite = np.abs(values[np.isfinite(values)])
    return float(np.degrees(finite.max())) if finite.size else None


def moving_clearances(poses: np.ndarray, times: np.ndarray, moving: MovingObstacles,
                      fp: Footprint) -> np.ndarray:
    """Clearance [m] of the body at poses (N, 3) at times (N,) [s] to each moving obstacle
    where it is then (N, M), as the planner judges it
    (:func:`~mplib.planning.costs.footprint_moving_distance`): the body rectangle's exact
    distance to a rectangle or a disc, the covering circles' to any other polygon; negative
    (≤ 0) when they overlap, ∞ while the obstacle does not exist."""
    rectangle = body_rectangle(fp.offsets, fp.radius)
    columns = [footprint_moving_distance(MovingObstacles([o]), poses, times, fp.offsets,
                                         fp.radius, rectangle) for o in moving.items]
    return np.stack(columns, axis=1) if columns else np.empty((len(poses), 0))


def _moving_summary(clear: np.ndarray, times: np.ndarray,
                    indices: list[int]) -> MovingObstaclesSummary | None:
    """The summary's ``moving_obstacles``: nearest approach and first collision, naming the
    obstacle by its index in the scenario's ``obstacles``."""
    if clear.shape[1] == 0:
        return None
    min_clearance, nearest, first = None, None, None
    if np.isfinite(clear).any():
        k, j = np.unravel_index(int(np.argmin(clear)), clear.shape)
        min_clearance = float(clear[k, j])
        nearest = ObstacleAt(indices[j], float(times[k]))
    hits = np.argwhere(clear < 0)
    if hits.size:
        k, j = hits[0]
        first = ObstacleAt(indices[j], float(times[k]))
    return MovingObstaclesSummary(clear.shape[1], min_clearance, nearest,
                                  bool(np.any(clear < 0)), first)


def summarise(log: RunLog, road, obstacles, fp: Footprint, scen, reached, wall: float,
              lib, plant: dict, moving: MovingObstacles) -> SimSummary:
    """The run's figures (``mplib simulate --json``; keys in docs/run-format.md#summary)."""
    a = log.arrays()
    poses = a["state"][:, :3]
    on_road = road.footprint_on_road(poses, fp)
    clearance = math.inf
    if len(obstacles):
        centres = fp.circle_centres(poses)
        d = obstacles.distance(centres) - fp.radius
        clearance = float(np.min(d))
    clear = moving_clearances(poses, a["t"], moving, fp)
    moving_summary = _moving_summary(
        clear, a["t"], [i for i, o in enumerate(scen.obstacles) if o.moving])
    if clear.size:
        clearance = min(clearance, float(clear.min()))
    tracked = a["mode"] == MODES["tracking"]
    ref = a["reference"]
    err = np.hypot(poses[:, 0] - ref[:, 3], poses[:, 1] - ref[:, 4])[tracked]
    beta = sideslip(a["state"])
    dt = scen.sim.control_dt
    autonomous = scen.sim.driver == "autonomous"
    takeover = np.flatnonzero(a["takeover"])
    first = log.followed[0][1] if log.followed else None
    summary = SimSummary(
        scenario=scen.name, driver=scen.sim.driver,
        reached_target=reached is not None, time_to_target_s=reached,
        time_limit_reached=reached is None,
        plan_arrival_time_s=_plan_arrival(log),
        left_road=bool(not np.all(on_road)),
        collision=bool(clearance < 0),
        min_clearance_m=None if math.isinf(clearance) else clearance,
        moving_obstacles=moving_summary,
        max_tracking_error_m=float(err.max()) if err.size else None,
        rms_tracking_error_m=float(np.sqrt(np.mean(err**2))) if err.size else None,
        max_front_slip_deg=_max_abs_deg(masked_slip_angles(a["state"],
                                                           a["slip_angles"])[:, :2]),
        max_sideslip_deg=_max_abs_deg(beta),
        drift_time_s=float(dt * np.sum(np.abs(np.nan_to_num(beta)) >= DRIFT_SIDESLIP_RAD)),
        takeover=bool(takeover.size) and not autonomous,
        takeover_time_s=(float(a["t"][takeover[0]]) if takeover.size and not autonomous
                         else None),
        plan_alpha_max_deg=None if first is None else math.degrees(first.alpha_max),
        braked=bool(np.any(a["mode"] == MODES["braking"])),
        mpc_ms_median=float(np.median(a["mpc_ms"])),
        mpc_ms_p99=float(np.percentile(a["mpc_ms"], 99)),
        mpc_ms_max=float(np.max(a["mpc_ms"])),
        mpc_failures=int(np.sum(~a["mpc_success"])),
        realtime_factor=float(a["t"][-1] + dt) / wall if wall > 0 else None,
        steps=int(a["t"].size), wall_time_s=wall,
        queries=query_statistics(log.queries, scen.sim.query_time_limit_s),
        events=tuple((float(t), text) for t, text in log.events),
        library_mu=lib.mu, plant=plant,
        expect_met=True, expect_misses=())  # held to ``expect:`` next: the figures above
    misses = check_expect(scen.expect, summary)
    return replace(summary, expect_met=not misses, expect_misses=tuple(misses))
