"""Planning in (X, Y, ψ, q, t): moving obstacles and the goal's time and speed (numpy only).

An anytime weighted A* over the planner's actions. A node is a pose, a trim and the scenario
time t [s]; an action from it is feasible when its placed path is on the road and clear of
the static obstacles (the value function's rasters; a sample the covering circles find
blocked judged again with the body's fine disc cover) and, at the time t + the sample's time
the path passes it, every footprint circle centre is at least the footprint radius +
:func:`moving_margin` + the obstacle's own margin (:func:`padded_for_checks`) from every moving
obstacle, or else the body rectangle itself at least those margins, checked every
:data:`~mplib.planning.costs.MOVING_CHECK_DT_S`
(:meth:`~mplib.planning.costs.CostModel.price`, all the actions of a trim at once).

Where J is ∞ (the DP, with its own margins, finds no way on) a successor is kept in a second
tier, expanded after every node of finite J, with the admissible h = the least cost rate of
any action × the time the plan must still last (:meth:`Goal.time_to_go`). Either h is
raised to the least cost of the speed error over that time (:class:`SpeedCostBound`): where
J gives none (0 everywhere for a time-only goal, CommonRoad's "anywhere on the road at step
k"), that is the only estimate of the cost to go. Where J gives no direction at the start
(0 or ∞) and no seed is given, a first pass dives: nodes ordered by that time still to go,
least first, so the goal's time is reached before the search widens.

Passes are run with f = g + w·h for w in :data:`WEIGHTS`, h the static value function J
(solved without the moving obstacles; 0 in the target set); a pass with weight w prunes the
nodes whose g + w·h cannot beat the best plan so far (the standard end of an anytime
weighted A*: the best plan is then within w of the optimum, as if it were open itself),
while the expansion and time budget lasts. The ``weight`` reported is the w of the last
pass that ran to its end: with an admissible h its plan costs at most w times the optimum
(J is an interpolated estimate, so the bound is the search's, not a guarantee).

A node is a goal when its pose is in the target set, t is inside the target's time
interval and the trim's speed ẋ inside its speed interval (where the target has them).
The start is not a goal, even where it meets the goal already (a time-only CommonRoad goal
whose interval holds the initial time): a plan has at least one stage, so a solution is a
trajectory.

The goal is also tested inside every priced action, at every scenario time step (the
planner's ``goal_step_s``: the CommonRoad scenario's dt, else :data:`GOAL_TIME_STEP_S`) that
falls strictly between the action's start and end: the pose, the time and the speed ẋ there.
A goal reached mid-maneuver ends the plan there, with that primitive cut at the step
(:func:`truncated`, its ``params["truncated_s"]``), priced again over the part driven.

Work is reused within a query: the successors of a node, its final coast and its goals
inside its actions are priced once per exact node (pose, trim, t), then looked up by the
later passes, which re-expand the same nodes; the plans are those of pricing every time.

The limit is hard: the clock is read before every expansion, so a query overruns its
``time_limit_s`` by at most one expansion's time, and stops at ``max_expansions``
expansions; it returns the best plan found so far (``hit_limit`` says a limit stopped it).

Every expanded node in a trim whose speed meets the goal's also tries one final coast into
the target set inside the time window (the shortest, on a 0.02 s grid), so a window narrower
than the primitives' durations can be met. A node in the target before the interval opens is
expanded like any other (it coasts on); one that can no longer arrive before the interval
closes — t plus the distance to the target box over the fastest trim's speed — is dropped.
"""

from __future__ import annotations

import heapq
import math
import time
import weakref
from dataclasses import dataclass

import numpy as np

from mplib.planning.actions import Action, coast_action
from mplib.planning.costs import MOVING_CHECK_DT_S
from mplib.planning.geometry import TargetSet, target_set_contains
from mplib.planning.motion import trim_arc
from mplib.planning.moving import MovingObstacles

WEIGHTS = (3.0, 2.0, 1.5, 1.0)
"""The weights w of the successive passes."""

TIME_KEY_S = 0.1
"""Nodes are merged on their pose (0.05 m / 0.5°), trim and t rounded to this [s]."""


@dataclass(frozen=True)
class Goal:
    """One goal state: the pose in the box x × y [m] (and ψ [rad], polygons where given), the
    time [s, scenario time] and the speed ẋ [m/s] in their intervals where given. A target of
    several alternative goal states is reached when any one is (:func:`goal_states`)."""

    x: tuple
    y: tuple
    psi: tuple | None = None
    polygons: list | None = None
    time: tuple | None = None
    speed: tuple | None = None
    step: float | None = None
    """The scenario's time step [s] (a CommonRoad scenario's dt), where it has one: its
    solution holds the states at its multiples only, so the goal is met only there."""

    def contains(self, poses: np.ndarray) -> np.ndarray:
        """Whether poses (..., 3) meet the goal's pose part."""
        return target_set_contains(self.x, self.y, self.psi, self.polygons, poses)

    def at(self, t: float) -> bool:
        """Whether a plan ending at scenario time ``t`` [s] meets the goal's time: ``t`` in
        the window, and a multiple of :attr:`step` where there is one (a plan that ends
        between two time steps is written on to the next, past its end pose)."""
        if self.step is not None and abs(t / self.step - round(t / self.step)) > 1e-6:
            return False
        return self.time is None or self.time[0] - 1e-9 <= t <= self.time[1] + 1e-9

    def speed_ok(self, vx):
        """Whether speeds ẋ [m/s] are in the speed interval (bool or bool array)."""
        if self.speed is None:
            return np.ones_like(vx, bool) if np.ndim(vx) else True
        return (self.speed[0] - 1e-9 <= vx) & (vx <= self.speed[1] + 1e-9)

    def earliest(self, p: np.ndarray, t: float, fastest: float) -> float:
        """A lower bound on the arrival time in the goal's box [s] at speeds ≤ fastest [m/s]."""
        gap = np.maximum(np.maximum(self.x[0] - p[0], p[0] - self.x[1]), 0.0), np.maximum(
            np.maximum(self.y[0] - p[1], p[1] - self.y[1]), 0.0)
        return t + float(np.hypot(*gap)) / fastest

    def time_to_go(self, p: np.ndarray, t: float, fastest: float) -> float:
        """A lower bound on the time [s] a plan from (p, t) still lasts to meet the goal: to
        reach its pose set (the box, and the nearest of its polygons where it has them) at
        speeds ≤ fastest [m/s], and to wait for its time window to open."""
        reach = self.earliest(p, t, fastest) - t
        if self.polygons:
            gap = min(float(poly.signed_distance(p[None, :2])[0]) for poly in self.polygons)
            reach = max(reach, gap / fastest)
        wait = self.time[0] - t if self.time is not None else 0.0
        return max(reach, wait, 0.0)

    def too_late(self, p: np.ndarray, t: float, fastest: float) -> bool:
        return self.time is not None and self.earliest(p, t, fastest) > self.time[1] + 1e-9

    def parts_met(self, poses: np.ndarray, vx: np.ndarray) -> int:
        """How far states (poses (M, 3), speeds ẋ (M,) [m/s]) get through the goal's parts,
        for a refusal's reason: 0 none at its position, 1 at its position, 2 there with its
        heading, 3 with its speed as well (−1 for no state)."""
        if len(poses) == 0:
            return -1
        target = TargetSet(self.x, self.y, self.psi, self.polygons)
        at = target.position(poses[:, :2])
        if not at.any():
            return 0
        at &= target.heading(poses[:, 2])
        if not at.any():
            return 1
        return 3 if np.any(at & self.speed_ok(vx)) else 2


def goal_states(planner) -> list[Goal]:
    """The planner's goal states: the target's ``alternatives``, else the target itself with
    the planner's ``target_time`` and ``target_speed``."""
    alternatives = planner.target.get("alternatives")
    step = planner.target.get("time_step")
    step = float(step) if step else None
    if alternatives:
        return [Goal(x, y, psi, polygons, a.get("time"), a.get("speed"), step)
                for (x, y, psi, polygons), a in zip(planner.target_sets, alternatives,
                                                    strict=True)]
    x, y, psi, polygons = planner.target_sets[0]
    return [Goal(x, y, psi, polygons, planner.target_time, planner.target_speed, step)]


@dataclass
class TimedResult:
    """What :func:`timed_search` found.

    ``stages`` are (action, start pose, end pose, cost) tuples (None without a plan);
    ``arrival_time`` is the scenario time at the end of the plan [s].
    """

    stages: list | None
    arrival_time: float | None
    reason: str
    expansions: int
    time_s: float
    weight: float | None
    passes: int
    hit_limit: bool = False
    """The expansion or time limit stopped the search (the plan, if any, is the best so far)."""
    priced: int = 0
    """Nodes whose successors were priced (the others of ``expansions`` came from the cache)."""
    incumbent: str = "none"
    """The seeded plan (``incumbent`` of :func:`timed_search`): ``none`` (no seed given),
    ``blocked`` (it no longer clears the road, the obstacles or the goal from this state),
    ``improved`` (the search found a cheaper plan) or ``kept`` (the plan is the seed)."""

    def search(self) -> dict:
        """The ``search`` item of :meth:`Plan.to_json`."""
        return {"method": "anytime weighted A*", "expansions": self.expansions,
                "time_s": self.time_s, "weight": self.weight, "passes": self.passes,
                "hit_limit": self.hit_limit, "priced": self.priced,
                "incumbent": self.incumbent}


def moving_margin(batches) -> float:
    """The planned car's part [m] of the extra clearance from the moving obstacles that
    covers the time between checks (each obstacle's own part: :func:`padded_for_checks`).

    The clearance is checked every :data:`~mplib.planning.costs.MOVING_CHECK_DT_S` = δ.
    Between two checks a footprint centre or a corner of the body rectangle moves at most s
    (the batches' ``timed.step``) and a point of obstacle o at most v_o·δ (v_o: its largest
    translational speed plus |ψ̇|·reach). Distance is 1-Lipschitz in the relative position,
    so half of s + v_o·δ bounds what a check at the nearer checked time misses against o:
    this is ½·s.
    """
    return 0.5 * max((b.timed.step for b in batches), default=0.0)


def padded_for_checks(moving: MovingObstacles) -> MovingObstacles:
    """The obstacles, each padded with its own part ½·v_o·δ of the clearance that covers
    the time between checks (:func:`moving_margin`). Each its own, not the scenario's
    fastest obstacle's for all: on USA_US101-5_2 one car at 18.3 m/s set 0.18 m for every
    car, where the car passing beside the start, at about 12 m/s, needs 0.12 m."""
    return moving.padded(0.5 * moving.speeds() * MOVING_CHECK_DT_S)


def timed_search(planner, pose: np.ndarray, trim: str, t0: float,
                 moving: MovingObstacles | None, max_expansions: int,
                 time_limit_s: float | None, *, reuse: bool = True,
                 incumbent: list[Action] | None = None,
                 clock=time.perf_counter) -> TimedResult:
    """Plan from ``pose`` in ``trim`` at scenario time ``t0`` [s] (see the module notes).

    ``planner`` is the :class:`~mplib.planning.planner.Planner` (its actions, value
    function, target and cost model). The budget is ``max_expansions`` expanded nodes over
    all the passes and ``time_limit_s`` [s] (None: no limit), read from ``clock`` (seconds)
    before every expansion. ``reuse=False`` prices every expansion afresh (the reference the
    cache is tested against). ``incumbent``: actions to drive one after the other from the
    start (a closed loop's previous plan, its remainder from this state:
    :func:`~mplib.planning.planner.remainder`), checked and priced as the search's own stages
    before the first expansion (:func:`_seed`); where they are clear and end in a goal
    state, they are the best plan so far, which the passes prune against and return unless
    they find a cheaper one.
    """
    started = clock()
    moving = moving if moving is not None and len(moving) else None
    goals = goal_states(planner)
    speeds = goals[0].speed if len(goals) == 1 else None  # the refusal names one goal's
    margin = (moving_margin([b for b, _ in planner._batches.values()])
              if moving is not None else 0.0)
    start_moving = moving
    moving = padded_for_checks(moving) if moving is not None else None
    fastest = max(math.hypot(*planner.lib.trims[q].body_state[:2]) for q in planner.trims)
    # per goal state, the trims whose speed meets it
    speed_ok = [{q: bool(g.speed_ok(planner.lib.trims[q].body_state[0])) for q in planner.trims}
                for g in goals]
    rate = min((planner.costs.least_cost_rate(b) for b, _ in planner._batches.values()),
               default=0.0)
    speed_cost = SpeedCostBound.of(planner)

    def too_late(p: np.ndarray, t: float) -> bool:
        return all(g.too_late(p, t, fastest) for g in goals)

    def earliest(p: np.ndarray, t: float) -> float:
        return min(g.earliest(p, t, fastest) for g in goals)

    def time_to_go(p: np.ndarray, t: float) -> float:
        return min(g.time_to_go(p, t, fastest) for g in goals)

    def heuristic(p: np.ndarray, q: str | None, t: float, j: float) -> tuple[float, int]:
        """h and its tier: J where finite (tier 0), else the least cost rate × the time
        still to go (tier 1: after every node J finds a way on); either raised to the
        speed error's least cost over that time (:class:`SpeedCostBound`, in trim ``q``;
        None: the start of an entry stage, whose speed is no trim's)."""
        to_go = time_to_go(p, t)
        floor = 0.0 if q is None else speed_cost(q, to_go)
        return (max(j, floor), 0) if math.isfinite(j) else (max(rate * to_go, floor), 1)

    def passable(g: Goal, ok: dict) -> bool:  # a trim or a maneuver meets its speed
        return g.speed is None or any(ok.values()) or any(
            g.speed[0] <= act.body[:, 0].max() and act.body[:, 0].min() <= g.speed[1]
            for q in planner.trims for act in planner.actions[q])

    def result(stages, arrival, reason, weight, passes):
        kept = "none" if incumbent is None else "blocked" if seed is None else (
            "kept" if best is not None and best[1] is seed[1] else "improved")
        return TimedResult(stages, arrival, reason, expansions, clock() - started, weight,
                           passes, exhausted, len(cache) if reuse else expansions, kept)

    expansions, exhausted = 0, False
    seed: tuple[float, tuple, float] | None = None  # cost, last node, arrival time
    best: tuple[float, tuple, float] | None = None
    cache: dict = {}  # exact node (pose bytes, trim, t) -> what expanding it priced
    if not any(passable(g, ok) for g, ok in zip(goals, speed_ok, strict=True)):
        found = ", ".join(f"{q} {planner.lib.trims[q].body_state[0]:.2f}" for q in planner.trims)
        what = (f"the goal's speed interval [{speeds[0]:g}, {speeds[1]:g}] m/s holds"
                if speeds is not None else "no goal state's speed interval holds")
        return result(None, None, f"{what} the speed of no planned trim ({found} m/s) and is "
                      "passed by no maneuver", None, 0)
    if moving is not None and planner.costs.moving_distance(pose, start_moving, t0,
                                                            within=0.0)[0] < 0:
        return result(None, None, f"the start pose collides with a moving obstacle at "
                      f"t0 = {t0:g} s", None, 0)
    if too_late(pose, t0):
        return result(None, None, _window_text(goals, earliest(pose, t0)), None, 0)
    if incumbent:
        seed = _seed(planner, pose, t0, incumbent, moving, margin, goals)
    best = seed  # cost, last node (stages: :func:`unwind`), arrival time
    weight, passes = None, 0
    # for the reasons: earliest time in the target, earliest (bound on a) late arrival,
    # latest time any expanded node reached
    seen = {"in_target": math.inf, "late": math.inf, "latest": t0, "parts": -1}
    qi = {q: i for i, q in enumerate(planner.trims)}
    j0 = float(planner.value(pose, np.array([qi[trim]]))[0])
    h0, tier0 = heuristic(pose, None if planner.entering else trim, t0, j0)
    # J gives no direction where it is 0 or ∞ at the start (a time-only goal, or a start
    # the DP finds unreachable): a first pass goes deepest in the time still to go, to find
    # a first plan; not where the seed is one (the weighted passes prune at g + w·h ≥ its
    # cost, the dive only at g + h)
    runs: list[float | None] = ([None] if (j0 == 0 or tier0) and best is None else []) + list(
        WEIGHTS)
    for w in runs:
        passes += 1
        counter = 0
        informed = False  # some node's h > 0: a larger w orders the nodes otherwise
        heap: list[tuple] = [(_priority(w, tier0, 0.0, h0, time_to_go(pose, t0)), 0.0, counter,
                              pose, trim, t0, None)]
        closed: set = set()
        complete = True
        while heap:
            if expansions >= max_expansions or (
                    time_limit_s is not None and clock() - started > time_limit_s):
                complete, exhausted = False, True
                break
            _, g, _, p, q, t, node = heapq.heappop(heap)
            if q is None:  # a stage into the goal, checked when it was priced
                if best is None or g < best[0]:
                    best = (g, node, t)
                break
            key = state_key(p, q, t)
            if key in closed:
                continue
            closed.add(key)
            if node is not None and bool(planner.in_target(p)):  # a plan has a stage
                seen["in_target"] = min(seen["in_target"], t)
                if any(gs.at(t) and ok[q] and bool(gs.contains(p))
                       for gs, ok in zip(goals, speed_ok, strict=True)):
                    if best is None or g < best[0]:
                        best = (g, node, t)
                    break
            expansions += 1
            seen["latest"] = max(seen["latest"], t)
            node_key = (p.tobytes(), q, t)
            priced = cache.get(node_key) if reuse else None
            if priced is None:
                priced = (_price_start(planner, p, q, t, moving, margin, goals, speed_ok)
                          if node is None else
                          _price_node(planner, p, q, t, moving, margin, goals, speed_ok, False))
                if reuse:
                    cache[node_key] = priced
            (acts, costs, ends, to_go), into, parts = priced
            seen["parts"] = max(seen["parts"], parts)
            for act, e, c in into:  # h = 0: they end in the goal
                if best is None or g + c < best[0]:
                    counter += 1
                    heapq.heappush(heap, (_priority(w, 0, g + c, 0.0, 0.0), g + c, counter, e,
                                          None, t + act.duration, (act, p, e, c, node)))
            for act, c, e, j in zip(acts, costs, ends, to_go, strict=True):
                g2, t2 = g + float(c), t + act.duration
                h, tier = heuristic(e, act.to_trim, t2, float(j))
                # a weighted pass ends once no open node's f beats the best plan: that plan
                # is then within w of the optimum (J admissible), as if it were open itself
                if best is not None and g2 + (1.0 if w is None else w) * h >= best[0]:
                    continue
                if too_late(e, t2):
                    seen["late"] = min(seen["late"], earliest(e, t2))
                    continue
                if state_key(e, act.to_trim, t2) in closed:
                    continue
                informed |= h > 0
                counter += 1
                dive = time_to_go(e, t2) if w is None else 0.0  # only the dive orders by it
                heapq.heappush(heap, (_priority(w, tier, g2, h, dive), g2,
                                      counter, e, act.to_trim, t2, (act, p, e, float(c), node)))
        if exhausted:
            break
        if complete and w is not None:
            weight = w
            if not informed:  # h = 0 throughout: every weight orders the nodes alike
                weight = 1.0
                break
    if best is not None:
        return result(unwind(best[1]), best[2], "", weight, passes)
    return result(None, None, _reason(planner, goals, moving, seen, exhausted,
                                      max_expansions, time_limit_s, expansions, j0), weight,
                  passes)


@dataclass(frozen=True)
class SpeedCostBound:
    """A lower bound on the cost of a plan's speed error from a node in a trim that must
    still last T [s] (its goal's time window opens T later, or its box is T away at the
    fastest trim's speed: :meth:`Goal.time_to_go`).

    Every stage's cost is at least K·w_ẋ·∫(ẋ − ẋ_ref)² dt, K = min(K_r, K_r^m): the other
    parts of the tracking integrand, the α_max term and the obstacle term are ≥ 0
    (:meth:`~mplib.planning.costs.CostModel.least_cost_rate`). Between two samples of any
    action ẋ changes by at most ``slope`` [m/s²] times their time apart, so from the
    node's trim speed ẋ_q the error is at least e(τ) = max(|ẋ_q − ẋ_ref| − slope·τ, 0) at
    each sample τ after it; the trapezoid rule the stages are priced with overestimates the
    integral of the convex e², so the plan costs at least
    K·w_ẋ·∫₀ᵀ e² dτ = K·w_ẋ·(e₀³ − max(e₀ − slope·T, 0)³) / (3·slope).

    Where the goal is time only (CommonRoad's "anywhere on the road at step k"), J is 0
    and this is the only direction the search has: a car slowed behind traffic, at 12 m/s
    with ẋ_ref 18 m/s, slope 4 m/s² and 8 s to go, costs at least 6³/12 = 18 whichever way
    it goes on.
    """

    speeds: dict
    """Each trim's speed ẋ [m/s]."""
    reference_speed: float
    """ẋ_ref [m/s]."""
    weight: float
    """K·w_ẋ [1/(m²/s)]: the least weight of the speed error in any stage's cost."""
    slope: float
    """The largest |Δẋ/Δt| between two samples of any planned action [m/s²]."""

    @classmethod
    def of(cls, planner) -> SpeedCostBound:
        """The planner's bound, made once per planner (its actions and weights are fixed):
        each replanning query of a closed loop asks again."""
        made = _SPEED_COST_BOUNDS.get(planner)
        if made is None:
            made = _SPEED_COST_BOUNDS[planner] = cls._made(planner)
        return made

    @classmethod
    def _made(cls, planner) -> SpeedCostBound:
        w = planner.costs.w
        slope = max((float(np.max(np.abs(np.diff(a.body[:, 0])) / np.maximum(
            np.diff(a.times), 1e-9), initial=0.0))
            for acts in planner.actions.values() for a in acts), default=0.0)
        return cls({q: float(planner.lib.trims[q].body_state[0]) for q in planner.trims},
                   float(planner.costs.v_ref), min(w.K_r, w.K_r_m) * float(w.tracking[0]),
                   max(slope, 1e-9))

    def __call__(self, trim: str, to_go: float) -> float:
        """The bound from a node in ``trim`` whose plan lasts at least ``to_go`` [s]."""
        error = abs(self.speeds[trim] - self.reference_speed)
        left = max(error - self.slope * max(to_go, 0.0), 0.0)
        return self.weight * (error**3 - left**3) / (3.0 * self.slope)


_SPEED_COST_BOUNDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _seed(planner, pose: np.ndarray, t0: float, actions: list[Action], moving, margin: float,
          goals: list[Goal]) -> tuple[float, tuple, float] | None:
    """The plan of driving ``actions`` one after the other from (pose, t0): (cost, its last
    search node, arrival time) where every stage passes the search's own check (the road,
    the static obstacles with the body where the circles refuse a sample, the moving
    obstacles at the times it passes them) and the last ends in a goal state (its pose,
    the time window and the speed ẋ at its end); None otherwise."""
    p, t, cost = np.asarray(pose, float), float(t0), 0.0
    node: tuple | None = None
    for act in actions:
        c, ok, end = planner.costs.price(planner.costs.batch([act]), p, moving, t, margin,
                                         True, planner._floor(p))
        if not ok[0]:
            return None
        node = (act, p, end[0], float(c[0]), node)
        p, t, cost = end[0], t + act.duration, cost + float(c[0])
    vx = float(actions[-1].body[-1, 0])
    if node is None or not any(g.at(t) and bool(g.speed_ok(vx)) and bool(g.contains(p))
                               for g in goals):
        return None
    return cost, node, t


def _priority(w: float | None, tier: int, g: float, h: float, to_go: float) -> tuple:
    """A node's place in the heap: its tier (0: J knows a way on from it; 1: J is ∞ there),
    then f = g + w·h; in the first pass (``w`` None, where J gives no direction at the
    start) the time still to go [s] instead, least first, then g + h (a depth-first dive
    that reaches the goal's time, or its box, before it widens)."""
    return (tier, g + w * h) if w is not None else (tier, to_go, g + h)


GOAL_TIME_STEP_S = 0.02
"""Where the scenario has no time step of its own (a CommonRoad scenario's dt, the target's
``time_step``): the final coast into the goal's time window is tried at these steps [s], and
the goal is tested inside the actions on this grid of scenario times."""
MAX_FINAL_COAST_S = 10.0
"""The longest final coast into the goal's time window tried [s]."""


def _price_start(planner, pose: np.ndarray, trim: str, t0: float, moving, margin: float,
                 goals: list[Goal], speed_ok: list[dict]):
    """The expansion of the start node (the query's pose, trim and time): as any node's
    (:func:`_price_node`), with no stage into a goal it already meets. The one place the
    start is expanded. Entry hook (:mod:`mplib.planning.entry`): at a start speed that is
    no trim's, the stages are the entry stages (goals met inside them tested; no coast in
    ``trim``, whose speed is not the start's)."""
    if planner.entering:
        speed_ok = [dict.fromkeys(ok, False) for ok in speed_ok]
    return _price_node(planner, pose, trim, t0, moving, margin, goals, speed_ok,
                       from_start_in_goal=bool(planner.in_target(pose)),
                       expand=planner._expand_start)


def _price_node(planner, p: np.ndarray, q: str, t: float, moving, margin: float,
                goals: list[Goal], speed_ok: list[dict], from_start_in_goal: bool,
                expand=None):
    """What expanding the node (p, q, t) prices: its feasible successors (actions, costs,
    end poses, J at the ends) and its stages into the goal [(action, end pose, cost)]: the
    final coast into the time window and the actions cut where they meet the goal. (Not
    from a start already in the goal: a stage of a few milliseconds into it is no
    trajectory.)"""
    acts, costs, ends, to_go, _, _ = (expand or planner._expand)(p, q, moving, t, margin,
                                                                 dead_ends=True,
                                                                 exact_body=True)
    into, parts = [], -1
    if not from_start_in_goal:
        for goal, ok in zip(goals, speed_ok, strict=True):
            if goal.time is not None and ok[q]:
                final = _coast_into_goal(planner, p, q, t, goal, moving, margin)
                if final is not None:
                    into.append(final)
        inside, parts = _goals_inside(planner, p, t, acts, moving, margin, goals)
        into += inside
    # every feasible successor, J = ∞ at its end included (the search's tier 1)
    return (acts, costs, ends, to_go), into, parts


def _goals_inside(planner, p: np.ndarray, t: float, acts: list, moving, margin: float,
                  goals: list[Goal]) -> tuple[list, int]:
    """The actions from (p, t) that meet a goal state at a scenario time step strictly
    inside them, each cut at the first such step and priced over the part driven:
    [(truncated action, end pose, cost)]; and how far the states of the actions at the
    time steps inside a goal's time window, their ends included, get through its parts
    (:meth:`Goal.parts_met`, the best over the goals; for the refusal's reason)."""
    step = planner.goal_step_s
    c, s = math.cos(p[2]), math.sin(p[2])
    out, parts = [], -1
    for act in acts:
        k = np.arange(math.ceil((t - 1e-9) / step), math.floor((t + act.duration) / step) + 1)
        taus = k * step - t
        taus = taus[(taus > 1e-9) & (taus < act.duration + 1e-9)]
        if taus.size == 0:
            continue
        rel = np.stack([np.interp(taus, act.times, act.path[:, i]) for i in range(3)], -1)
        poses = np.stack([p[0] + c * rel[:, 0] - s * rel[:, 1],
                          p[1] + s * rel[:, 0] + c * rel[:, 1], p[2] + rel[:, 2]], -1)
        vx = np.interp(taus, act.times, act.body[:, 0])
        for goal in goals:
            if goal.time is not None:
                window = (t + taus >= goal.time[0] - 1e-9) & (t + taus <= goal.time[1] + 1e-9)
                parts = max(parts, goal.parts_met(poses[window], vx[window]))
        inner = taus < act.duration - 1e-9  # a goal met at the end is the end node's
        taus, poses, vx = taus[inner], poses[inner], vx[inner]
        if taus.size == 0:
            continue
        hit = np.zeros(taus.size, bool)
        for goal in goals:
            meets = goal.speed_ok(vx) & (poses[:, 0] >= goal.x[0]) & (
                poses[:, 0] <= goal.x[1]) & (poses[:, 1] >= goal.y[0]) & (poses[:, 1] <= goal.y[1])
            if goal.time is not None:
                meets &= (t + taus >= goal.time[0] - 1e-9) & (t + taus <= goal.time[1] + 1e-9)
            if meets.any():  # the box first: the polygons only where it holds
                meets[meets] = goal.contains(poses[meets])
            hit |= meets
        if not hit.any():
            continue
        cut = truncated(act, float(taus[np.argmax(hit)]))
        cost, ok, end = planner.costs.price(planner.costs.batch([cut]), p, moving, t, margin)
        if ok[0] and any(bool(g.contains(end[0])) for g in goals):
            out.append((cut, end[0], float(cost[0])))
    return out, parts


def truncated(action: Action, tau: float) -> Action:
    """``action`` cut at time ``tau`` [s] (0 < tau < its duration): its samples before tau
    and one at tau, interpolated; ``params["truncated_s"]`` = tau. The plan ends there (the
    goal is met mid-primitive), so ``to_trim`` stays the one the whole action leads to."""
    keep = action.times < tau
    times = np.r_[action.times[keep], tau]

    def cut(values: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(times, action.times, values[:, i])
                                for i in range(values.shape[1])])

    params = {**action.params, "truncated_s": float(tau)}
    if "tau" in params:  # a coast: its length is now tau
        params["tau"] = float(tau)
    return Action(action.kind, action.name, action.from_trim, action.to_trim, float(tau),
                  times, cut(action.path), cut(action.body), cut(action.inputs),
                  action.alpha_max, params)


def _coast_into_goal(planner, p: np.ndarray, q: str, t: float, goal: Goal, moving,
                     margin: float):
    """The shortest coast in ``q`` from (p, t) that ends in the goal state's pose set inside
    its time window, clear of the road edge and of the obstacles (static and moving): the last
    stage of a plan whose primitives' fixed durations would step over a narrow window (a
    CommonRoad goal's is often 0.1 s). Returns (action, end pose, cost), or None."""
    window = goal.time
    assert window is not None  # the caller passes goals with a time window only
    lo, hi = max(window[0] - t, GOAL_TIME_STEP_S), min(window[1] - t, MAX_FINAL_COAST_S)
    if hi < lo:
        return None
    if goal.step is not None:  # the coast ends at a scenario time step
        k = np.arange(math.ceil((t + lo) / goal.step - 1e-6),
                      math.floor((t + hi) / goal.step + 1e-6) + 1)
        taus = k * goal.step - t
        if taus.size == 0:
            return None
    else:
        taus = lo + GOAL_TIME_STEP_S * np.arange(int((hi - lo) / GOAL_TIME_STEP_S + 1e-9) + 1)
    inside = np.flatnonzero(goal.contains(trim_arc(planner.lib.trims[q].body_state, p, taus)))
    if inside.size == 0:
        return None
    act = coast_action(planner.lib, q, float(taus[inside[0]]))
    cost, ok, end = planner.costs.price(planner.costs.batch([act]), p, moving, t, margin)
    if not (ok[0] and goal.contains(end[0])):
        return None
    return act, end[0], float(cost[0])


def _reason(planner, goals, moving, seen, exhausted, max_expansions,
            time_limit_s, expansions, j0) -> str:
    """Why the search found no plan; where J is ∞ at the start, that first (the search
    went on through the states the DP finds unreachable, with the fallback bound)."""
    why = _search_reason(planner, goals, moving, seen, exhausted, max_expansions,
                         time_limit_s, expansions)
    if math.isfinite(j0):
        return why
    reach = float(planner.attrs.get("reachable_fraction", math.nan))
    return (f"the value function finds the start unreachable (J = ∞ there; it reaches the "
            f"target from {100 * reach:.1f} % of the free grid states), and the search "
            f"through the states it finds unreachable found none either: {why}")


def _search_reason(planner, goals, moving, seen, exhausted, max_expansions,
                   time_limit_s, expansions) -> str:
    window, speeds = (goals[0].time, goals[0].speed) if len(goals) == 1 else (None, None)
    if all(g.time is not None for g in goals) and not exhausted and math.isfinite(
            seen["late"]) and (
            not math.isfinite(seen["in_target"])):
        return _window_text(goals, seen["late"], seen["parts"])
    if speeds is not None and math.isfinite(seen["in_target"]) and not exhausted:
        return (f"the goal's speed interval [{speeds[0]:g}, {speeds[1]:g}] m/s cannot be met "
                "in the target set")
    if moving is not None and not exhausted:
        until = (f"until the goal's time window [{window[0]:g}, {window[1]:g}] s"
                 if window is not None else "to the target set")
        return (f"no plan stays on the road and clear of the moving obstacles {until} (the "
                f"longest clear plan reaches t = {seen['latest']:.2f} s)")
    if window is not None and math.isfinite(seen["in_target"]) and not exhausted:
        return (f"the goal's time window [{window[0]:g}, {window[1]:g}] s cannot be met "
                f"(in the target at {seen['in_target']:.2f} s at the earliest)")
    what = "clear of the moving obstacles" if moving is not None else (
        "meeting the goal's time and speed")
    if exhausted:
        limit = f"{max_expansions} expansions" if expansions >= max_expansions else (
            f"{time_limit_s:g} s")
        return f"no plan {what} within {limit}"
    return planner._infeasible_reason()


def _window_text(goals: list[Goal], arrival: float, parts: int = -1) -> str:
    """The refusal of a goal's time window: the earliest arrival of the plans that were
    dropped as too late (a bound from the goal's box), and, where the searched stages
    were inside the window, the first part of the goal they never met there
    (:meth:`Goal.parts_met`)."""
    if len(goals) > 1:
        return (f"the time windows of the goal's {len(goals)} alternative states cannot be "
                f"met (earliest arrival {arrival:.2f} s)")
    goal = goals[0]
    window = goal.time
    assert window is not None  # one goal state too late for: it has a time window
    text = (f"the goal's time window [{window[0]:g}, {window[1]:g}] s cannot be met "
            f"(earliest arrival {arrival:.2f} s)")
    if parts == 0:
        return (f"{text}; inside it no stage clear of the road edge and the obstacles "
                "reaches the goal's position")
    if parts == 1 and goal.psi is not None:
        lo, hi = (math.degrees(v) for v in goal.psi)
        return (f"{text}; inside it the stages clear of the road edge and the obstacles "
                f"reach the goal's position, never with its heading in [{lo:.1f}, {hi:.1f}] "
                "deg")
    if parts == 2 and goal.speed is not None:
        return (f"{text}; inside it the stages clear of the road edge and the obstacles "
                f"reach the goal's position and heading, never with its speed in "
                f"[{goal.speed[0]:g}, {goal.speed[1]:g}] m/s")
    if parts == 3:
        return (f"{text}; inside it the stages that meet the goal leave the road or touch "
                "an obstacle before they meet it")
    return text


def state_key(pose: np.ndarray, trim: str, t: float | None = None) -> tuple:
    """The key nodes are merged on: pose at 0.05 m / 0.5°, the trim, and (where given) the
    time t [s] at :data:`TIME_KEY_S`."""
    key = (round(pose[0] / 0.05), round(pose[1] / 0.05),
           round(math.degrees(math.remainder(pose[2], 2 * math.pi)) / 0.5), trim)
    return key if t is None else (*key, round(t / TIME_KEY_S))


def unwind(node) -> list:
    """The stages [(action, start, end, cost)] of a search node, first to last."""
    out = []
    while node is not None:
        act, start, end, cost, node = node
        out.append((act, start, end, cost))
    return out[::-1]


__all__ = ["GOAL_TIME_STEP_S", "TIME_KEY_S", "WEIGHTS", "Goal", "SpeedCostBound", "TimedResult",
           "goal_states", "moving_margin", "padded_for_checks", "state_key", "timed_search",
           "truncated", "unwind"]
