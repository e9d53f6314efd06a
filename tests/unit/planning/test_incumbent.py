"""A replanning query seeded with the previous plan's remainder (issue 20): the search holds
it as its first plan where it is still clear from the query's state, and falls back as
before where it is not."""

import numpy as np
import pytest

from mplib.planning.moving import MovingObstacle, MovingObstacles
from mplib.planning.planner import remainder
from mplib.planning.timed import timed_search
from tests.unit.planning.test_timed import CAR, DATA, _clearance, _setup, timed_library

__all__ = ["timed_library"]  # the fixture, shared with test_timed


def _pose_at(plan, elapsed: float) -> np.ndarray:
    ref = plan.reference(0.01)
    k = round(elapsed / 0.01)
    return np.array([ref["X"][k], ref["Y"][k], ref["psi"][k]])


def _first_coast_time(plan) -> float:
    """A time [s] from the plan's start inside its first coasting segment."""
    start = 0.0
    for seg in plan.segments:
        if seg.kind == "trim" and seg.duration > 0.2:
            return start + 0.5 * seg.duration
        start += seg.duration
    raise AssertionError("the plan has no coasting segment")


def test_the_remainder_drives_the_rest_of_the_plan_from_inside_a_coast(timed_library):
    scen, planner, moving = _setup(timed_library, "follow_time")
    plan = planner.plan(scen.start.pose, "straight", moving=moving)
    assert plan.feasible
    elapsed = _first_coast_time(plan)
    rest = remainder(plan, elapsed, planner.lib)
    total = sum(s.duration for s in plan.segments)
    assert rest is not None and rest[0].kind == "coast"
    assert sum(a.duration for a in rest) == pytest.approx(total - elapsed, abs=1e-9)
    k = next(i for i, s in enumerate(plan.segments) if s.action is rest[1])
    assert [a for a in rest[1:]] == [s.action for s in plan.segments[k:]]
    # the same stages, driven from the pose the plan reaches then, end where it ends
    found = timed_search(planner, _pose_at(plan, elapsed), "straight", elapsed, moving, 0,
                         None, incumbent=rest)
    assert found.incumbent == "kept" and found.expansions == 0
    np.testing.assert_allclose(found.stages[-1][2], plan.final_pose, atol=0.05)
    assert found.arrival_time == pytest.approx(plan.arrival_time, abs=1e-9)
    # nothing to drive inside a maneuver (not cut) or past the end
    inside = [sum(s.duration for s in plan.segments[:i]) + 0.5 * s.duration
              for i, s in enumerate(plan.segments) if s.kind != "trim"]
    assert all(remainder(plan, t, planner.lib) is None for t in inside)
    assert remainder(plan, total + 0.1, planner.lib) is None


def test_a_query_stopped_at_once_keeps_the_clear_previous_plan(timed_library):
    """Stopped before its first expansion (a budget of 0 expansions), the query had no plan;
    seeded with the previous plan's remainder, it returns that plan, checked from the
    query's state, and it is clear of the car."""
    scen, planner, moving = _setup(timed_library, "follow_time")
    plan = planner.plan(scen.start.pose, "straight", moving=moving)
    elapsed = _first_coast_time(plan)
    pose, rest = _pose_at(plan, elapsed), remainder(plan, elapsed, planner.lib)

    def query(incumbent):
        return planner.plan(pose, "straight", t0=elapsed, moving=moving, max_expansions=0,
                            incumbent=incumbent)

    today = query(None)
    assert not today.feasible and today.search["hit_limit"]
    assert today.search["incumbent"] == "none"
    seeded = query(rest)
    assert seeded.feasible and seeded.search["hit_limit"]
    assert seeded.search["incumbent"] == "kept" and seeded.search["expansions"] == 0
    assert seeded.arrival_time == pytest.approx(8.0) and _clearance(scen, seeded) >= 0


def test_a_blocked_previous_plan_falls_back_as_before(timed_library):
    """A car stopped on the remainder's path: the seed is refused, and the query ends as
    the unseeded one does (no plan at the limit, the same reason)."""
    scen, planner, moving = _setup(timed_library, "follow_time")
    plan = planner.plan(scen.start.pose, "straight", moving=moving)
    elapsed = _first_coast_time(plan)
    pose, rest = _pose_at(plan, elapsed), remainder(plan, elapsed, planner.lib)
    x, y, _ = plan.final_pose
    parked = MovingObstacle(CAR, 0.0, 0.0, 0.5, np.tile([x - 5.0, y, 0.0], (21, 1)))
    blocked = MovingObstacles([*moving.items, parked])
    found = {seeded: timed_search(planner, pose, "straight", elapsed, blocked, 5, None,
                                  incumbent=rest if seeded else None)
             for seeded in (False, True)}
    assert found[True].incumbent == "blocked" and found[False].incumbent == "none"
    assert found[True].stages is None and found[False].stages is None
    assert found[True].reason == found[False].reason and found[True].hit_limit


def test_a_closed_loop_whose_queries_stop_at_once_follows_checked_plans(timed_library):
    """follow_time (a time-only goal, as on US101) with every replanning query stopped
    before its first expansion: each query the car makes while a coast of the plan is left
    returns that plan from the measured state (``incumbent`` kept: checked clear, not
    followed blind), the car is never braked and arrives at t = 8 s."""
    from mplib.config import read_yaml
    from mplib.scenario.load import scenario_from_mapping
    from mplib.sim.closed_loop import simulate

    data, _ = read_yaml(DATA / "follow_time.yaml")
    data["sim"] = {"duration": 9.0, "replan_dt": 0.5, "plant": "ideal",
                   "plan_time_limit_s": 1e-9}
    s = simulate(scenario_from_mapping(data, DATA / "follow_time.yaml"), timed_library).summary
    later = s.queries.items[1:]
    assert later and all(q.status == "kept previous plan" and q.hit_limit for q in later)
    assert all(q.incumbent == "kept" for q in later)
    assert s.queries.statuses["braking"] == 0 and not s.braked
    assert s.reached_target and s.time_to_target_s == pytest.approx(8.0, abs=0.06)
    assert not s.collision
