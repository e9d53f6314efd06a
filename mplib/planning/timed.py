"""Planning in (X, Y, ψ, q, t): moving obstacles and the goal's time and speed (numpy only).

An anytime weighted A* over the planner's actions. A node is a pose, a trim and the scenario
time t [s]; an action from it is feasible when its placed path is on the road and clear of
the static obstacles (the value function's rasters) and every footprint circle centre of
every sample, at the time t + the sample's time the path passes it, is at least the
footprint radius + :func:`moving_margin` from every moving obstacle, checked every
:data:`~mplib.planning.costs.MOVING_CHECK_DT_S`
(:meth:`~mplib.planning.costs.CostModel.price`, all the actions of a trim at once).

Passes are run with f = g + w·h for w in :data:`WEIGHTS`, h the static value function J
(solved without the moving obstacles; 0 in the target set); each pass prunes the nodes
whose g + h cannot beat the best plan so far, while the expansion and time budget lasts.
The ``weight`` reported is the w of the last pass that ran to its end: with an admissible h
its plan costs at most w times the optimum (J is an interpolated estimate, so the bound is
the search's, not a guarantee).

A node is a goal when its pose is in the target set, t is inside the target's time
interval and the trim's speed ẋ inside its speed interval (where the target has them).
The start is not a goal, even where it meets the goal already (a time-only CommonRoad goal
whose interval holds the initial time): a plan has at least one stage, so a solution is a
trajectory.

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
from dataclasses import dataclass

import numpy as np

from mplib.planning.actions import coast_action
from mplib.planning.costs import MOVING_CHECK_DT_S
from mplib.planning.motion import trim_arc
from mplib.planning.moving import MovingObstacles

WEIGHTS = (3.0, 2.0, 1.5, 1.0)
"""The weights w of the successive passes."""

TIME_KEY_S = 0.1
"""Nodes are merged on their pose (0.05 m / 0.5°), trim and t rounded to this [s]."""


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

    def search(self) -> dict:
        """The ``search`` item of :meth:`Plan.to_json`."""
        return {"method": "anytime weighted A*", "expansions": self.expansions,
                "time_s": self.time_s, "weight": self.weight, "passes": self.passes}


def moving_margin(batches, moving: MovingObstacles) -> float:
    """Extra clearance [m] from the moving obstacles that covers the time between checks.

    The clearance is checked every :data:`~mplib.planning.costs.MOVING_CHECK_DT_S` = δ.
    Between two checks a footprint centre moves at most s (the batches' ``timed.step``) and
    a point of an obstacle at most v·δ (v: its largest translational speed plus
    |ψ̇|·reach). Distance is 1-Lipschitz in the relative position, so half of s + v·δ
    bounds what a check at the nearer checked time misses.
    """
    step = max((b.timed.step for b in batches), default=0.0)
    speed = 0.0
    for o in moving.items:
        if len(o.poses) > 1:
            d = np.diff(o.poses, axis=0)
            speed = max(speed, float((np.hypot(d[:, 0], d[:, 1])
                                      + np.abs(d[:, 2]) * o.reach).max()) / o.dt)
    return 0.5 * (step + speed * MOVING_CHECK_DT_S)


def timed_search(planner, pose: np.ndarray, trim: str, t0: float,
                 moving: MovingObstacles | None, max_expansions: int,
                 time_limit_s: float | None) -> TimedResult:
    """Plan from ``pose`` in ``trim`` at scenario time ``t0`` [s] (see the module notes).

    ``planner`` is the :class:`~mplib.planning.planner.Planner` (its actions, value
    function, target and cost model). The budget is ``max_expansions`` expanded nodes over
    all the passes and ``time_limit_s`` [s] (None: no limit).
    """
    clock = time.perf_counter()
    moving = moving if moving is not None and len(moving) else None
    window, speeds = planner.target_time, planner.target_speed
    margin = (moving_margin([b for b, _ in planner._batches.values()], moving)
              if moving is not None else 0.0)
    box = np.array([planner.target["x"], planner.target["y"]], float)
    fastest = max(math.hypot(*planner.lib.trims[q].body_state[:2]) for q in planner.trims)
    speed_ok = {q: speeds is None or speeds[0] <= planner.lib.trims[q].body_state[0]
                <= speeds[1] for q in planner.trims}

    def earliest(p: np.ndarray, t: float) -> float:
        """A lower bound on the arrival time in the target box [s]."""
        gap = np.maximum(np.maximum(box[:, 0] - p[:2], p[:2] - box[:, 1]), 0.0)
        return t + float(np.hypot(*gap)) / fastest

    def result(stages, arrival, reason, weight, passes):
        return TimedResult(stages, arrival, reason, expansions,
                           time.perf_counter() - clock, weight, passes)

    expansions = 0
    if not any(speed_ok.values()):
        found = ", ".join(f"{q} {planner.lib.trims[q].body_state[0]:.2f}" for q in planner.trims)
        return result(None, None, f"the goal's speed interval [{speeds[0]:g}, {speeds[1]:g}] "
                      f"m/s holds the speed of no planned trim ({found} m/s)", None, 0)
    if moving is not None and np.min(moving.distance(planner.costs.centres(pose), t0)) < (
            planner.costs.radius):
        return result(None, None, f"the start pose collides with a moving obstacle at "
                      f"t0 = {t0:g} s", None, 0)
    if window is not None and earliest(pose, t0) > window[1]:
        return result(None, None, _window_text(window, earliest(pose, t0)), None, 0)
    best: tuple[float, list, float] | None = None  # cost, stages, arrival time
    weight, passes, exhausted = None, 0, False
    # for the reasons: earliest time in the target, earliest (bound on a) late arrival,
    # latest time any expanded node reached
    seen = {"in_target": math.inf, "late": math.inf, "latest": t0}
    qi = {q: i for i, q in enumerate(planner.trims)}
    h0 = float(planner.value(pose, np.array([qi[trim]]))[0])
    for w in WEIGHTS:
        if not math.isfinite(h0):
            break
        passes += 1
        counter = 0
        heap = [(w * h0, 0.0, counter, pose, trim, t0, None)]
        closed: set = set()
        complete = True
        while heap:
            if expansions >= max_expansions or (
                    time_limit_s is not None and time.perf_counter() - clock > time_limit_s):
                complete, exhausted = False, True
                break
            _, g, _, p, q, t, node = heapq.heappop(heap)
            key = state_key(p, q, t)
            if key in closed:
                continue
            closed.add(key)
            if node is not None and bool(planner.in_target(p)):  # a plan has a stage
                seen["in_target"] = min(seen["in_target"], t)
                if (window is None or window[0] <= t <= window[1]) and speed_ok[q]:
                    if best is None or g < best[0]:
                        best = (g, node, t)
                    break
            expansions += 1
            seen["latest"] = max(seen["latest"], t)
            # start hook (mplib.planning.entry): at a speed that is no trim's, the start's
            # stages are its entry stages, and it does not coast in q
            entering = node is None and planner.entering
            acts, costs, ends, to_go, _, _ = (planner._expand_start if node is None else
                                              planner._expand)(p, q, moving, t, margin)
            # (not from a start already in the target: its shortest coast into the window
            # would be a trajectory of a few milliseconds)
            if window is not None and speed_ok[q] and not entering and not (
                    node is None and bool(planner.in_target(p))):
                final = _coast_into_goal(planner, p, q, t, window, moving, margin)
                if final is not None and (best is None or g + final[2] < best[0]):
                    act, e, c = final
                    counter += 1  # h = 0: it ends in the goal
                    heapq.heappush(heap, (g + c, g + c, counter, e, q, t + act.duration,
                                          (act, p, e, c, node)))
            for act, c, e, h in zip(acts, costs, ends, to_go, strict=True):
                g2, t2 = g + float(c), t + act.duration
                if best is not None and g2 + h >= best[0]:
                    continue
                if window is not None and earliest(e, t2) > window[1] + 1e-9:
                    seen["late"] = min(seen["late"], earliest(e, t2))
                    continue
                if state_key(e, act.to_trim, t2) in closed:
                    continue
                counter += 1
                heapq.heappush(heap, (g2 + w * h, g2, counter, e, act.to_trim, t2,
                                      (act, p, e, float(c), node)))
        if complete:
            weight = w
        if exhausted:
            break
    if best is not None:
        return result(unwind(best[1]), best[2], "", weight, passes)
    return result(None, None, _reason(planner, window, speeds, moving, seen, exhausted,
                                      max_expansions, time_limit_s, expansions, h0), weight,
                  passes)


GOAL_TIME_STEP_S = 0.02
"""The final coast into the goal's time window is tried at these steps [s]."""
MAX_FINAL_COAST_S = 10.0
"""The longest final coast into the goal's time window tried [s]."""


def _coast_into_goal(planner, p: np.ndarray, q: str, t: float, window, moving, margin: float):
    """The shortest coast in ``q`` from (p, t) that ends in the target set inside the goal's
    time window, clear of the road edge and of the obstacles (static and moving): the last
    stage of a plan whose primitives' fixed durations would step over a narrow window (a
    CommonRoad goal's is often 0.1 s). Returns (action, end pose, cost), or None."""
    lo, hi = max(window[0] - t, GOAL_TIME_STEP_S), min(window[1] - t, MAX_FINAL_COAST_S)
    if hi < lo:
        return None
    taus = lo + GOAL_TIME_STEP_S * np.arange(int((hi - lo) / GOAL_TIME_STEP_S + 1e-9) + 1)
    inside = np.flatnonzero(planner.in_target(trim_arc(planner.lib.trims[q].body_state, p,
                                                       taus)))
    if inside.size == 0:
        return None
    act = coast_action(planner.lib, q, float(taus[inside[0]]))
    cost, ok, end = planner.costs.price(planner.costs.batch([act]), p, moving, t, margin)
    if not (ok[0] and planner.in_target(end[0])):
        return None
    return act, end[0], float(cost[0])


def _reason(planner, window, speeds, moving, seen, exhausted, max_expansions,
            time_limit_s, expansions, h0) -> str:
    if not math.isfinite(h0):
        return planner._infeasible_reason()
    if window is not None and not exhausted and math.isfinite(seen["late"]) and (
            not math.isfinite(seen["in_target"])):
        return _window_text(window, seen["late"])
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


def _window_text(window, arrival: float) -> str:
    return (f"the goal's time window [{window[0]:g}, {window[1]:g}] s cannot be met "
            f"(earliest arrival {arrival:.2f} s)")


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


__all__ = ["TIME_KEY_S", "WEIGHTS", "TimedResult", "moving_margin", "state_key", "timed_search",
           "unwind"]
