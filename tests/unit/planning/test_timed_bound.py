"""The timed search's lower bound on the speed error's cost (issue 20): where J gives no
direction (a time-only goal, J = 0), h is the least cost of the speed error over the time
still to go (:class:`~mplib.planning.timed.SpeedCostBound`). It must stay below every
stage's and every plan's cost (admissible), and it lets a seeded query end once no open
node can beat the seed, before its limit."""

from unittest import mock

import numpy as np
import pytest
from scipy.integrate import quad

from mplib.planning.timed import SpeedCostBound, timed_search
from tests.unit.planning.test_timed import _setup, timed_library

__all__ = ["timed_library"]  # the fixture, shared with test_timed


def test_the_closed_form_is_the_integral_of_the_fastest_ramp():
    """K·w_ẋ·∫₀ᵀ max(e₀ − slope·τ, 0)² dτ, for T before and after the error reaches 0."""
    bound = SpeedCostBound({"slow": 12.0, "ref": 18.0, "fast": 21.0}, 18.0, 2.0, 4.0)
    for trim, error in (("slow", 6.0), ("fast", 3.0)):
        for to_go in (0.0, 0.3, 1.0, 1.5, 8.0):
            numeric = quad(lambda tau, e=error: max(e - 4.0 * tau, 0.0) ** 2, 0.0, to_go,
                           points=[error / 4.0] if error / 4.0 < to_go else None)[0]
            assert bound(trim, to_go) == pytest.approx(2.0 * numeric, rel=1e-9, abs=1e-12)
    assert bound("ref", 8.0) == 0.0
    assert bound("slow", -1.0) == 0.0  # no time to go, no cost


@pytest.mark.parametrize("name", ["follow_time", "overtake_window"])
def test_the_bound_is_below_every_stage_and_every_plan_rest(timed_library, name):
    """Admissible: every action of the planner, priced from the start pose, costs at least
    the bound from its trim over its own duration; and from every node of the plan found,
    the rest of the plan costs at least the bound over the rest's duration."""
    scen, planner, moving = _setup(timed_library, name)
    bound = SpeedCostBound.of(planner)
    pose = np.asarray(scen.start.pose, float)
    checked = positive = 0
    for trim, actions in planner.actions.items():
        cost, ok, _ = planner.costs.price(planner.costs.batch(actions), pose)
        for act, c, good in zip(actions, cost, ok, strict=True):
            if good:
                assert c >= bound(trim, act.duration) - 1e-9, act.label
                checked += 1
                positive += bound(trim, act.duration) > 0
    assert checked > 20 and positive > 10  # the trims away from ẋ_ref: not a trivial bound
    plan = planner.plan(scen.start.pose, scen.start.trim, moving=moving)
    assert plan.feasible
    costs = [s.cost for s in plan.segments]
    durations = [s.duration for s in plan.segments]
    for k, seg in enumerate(plan.segments):
        assert sum(costs[k:]) >= bound(seg.from_trim, sum(durations[k:])) - 1e-9


def test_a_query_seeded_with_its_own_plan_ends_before_its_limit(timed_library):
    """follow_time (time-only goal, J = 0) from the slow trim (7 m/s, ẋ_ref 11 m/s): seeded
    with the plan it finds itself, a query with an ample budget ends with that plan
    (``kept``, weight 1, not at the limit), pricing fewer nodes than unseeded; and fewer
    than half of what it prices with the bound's speed part taken out (h = J = 0): the
    bound is what prunes the nodes that cannot beat the seed."""
    scen, planner, moving = _setup(timed_library, "follow_time")
    pose = np.asarray(scen.start.pose, float)
    free = timed_search(planner, pose, "straight_slow", 0.0, moving, 4000, None)
    assert free.stages is not None and not free.hit_limit
    seed = [stage[0] for stage in free.stages]
    found = timed_search(planner, pose, "straight_slow", 0.0, moving, 4000, None,
                         incumbent=seed)
    assert found.incumbent == "kept" and not found.hit_limit and found.weight == 1.0
    assert found.priced <= free.priced
    with mock.patch.object(SpeedCostBound, "__call__", lambda self, trim, to_go: 0.0):
        blind = timed_search(planner, pose, "straight_slow", 0.0, moving, 4000, None,
                             incumbent=seed)
    assert blind.incumbent == "kept" and not blind.hit_limit
    assert 2 * found.priced < blind.priced
