"""Planning in (X, Y, ψ, q, t): moving obstacles and time goals, checked against the exact
obstacle polygons at a fine time step (not the clearance the search used)."""

import shutil

import numpy as np
import pytest

from mplib.library import read_library
from mplib.planning.actions import maneuver_action
from mplib.planning.costs import CostModel
from mplib.planning.moving import MovingObstacle, MovingObstacles
from mplib.planning.planner import Planner
from mplib.planning.timed import (
    GOAL_TIME_STEP_S,
    goal_states,
    moving_margin,
    padded_for_checks,
    timed_search,
    truncated,
)
from mplib.scenario.load import load_scenario
from tests import paths
from tests.conftest import ROOT

DATA = paths.DATA / "timed"
NAMES = ("overtake", "overtake_window", "overtake_too_soon", "overtake_slow", "follow_time")


@pytest.fixture(scope="module")
def timed_library(tmp_path_factory):
    """A copy of the shipped library with the value functions of the synthetic scenarios."""
    from mplib.pipeline import solve_dp

    path = tmp_path_factory.mktemp("timed") / "lib.h5"
    shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", path)
    for name in NAMES:
        solve_dp(DATA / f"{name}.yaml", path)
    return path


def _setup(timed_library, name):
    loaded = load_scenario(DATA / f"{name}.yaml")
    planner = Planner.load(timed_library, name, scenario_hash=loaded.planning_hash)
    return loaded.scenario, planner, loaded.scenario.world.moving


def _clearance(scen, plan, dt=0.02):
    """The least signed distance [m] from the covering circles of the vehicle's footprint
    to the moving obstacles' exact polygons, over the plan's reference every dt [s], minus
    the circles' radius (negative: they overlap)."""
    lib = read_library(ROOT / "libraries" / "paper_car_mu055.h5")
    fp = scen.build_footprint(float(lib.vehicle["length_m"]), float(lib.vehicle["width_m"]))
    ref = plan.reference(dt)
    worst = np.inf
    for t, x, y, psi in zip(ref["t"], ref["X"], ref["Y"], ref["psi"], strict=True):
        centres = np.array([[x + o * np.cos(psi), y + o * np.sin(psi)] for o in fp.offsets])
        for obstacle in scen.obstacles:
            shape = obstacle.occupancy(plan.start_time + t)
            if shape is not None and obstacle.moving:
                worst = min(worst, float(shape.signed_distance(centres).min()) - fp.radius)
    return worst


def _in_target(scen, plan):
    ref = plan.reference(0.02)
    return bool(scen.world.target_contains([ref["X"][-1], ref["Y"][-1], ref["psi"][-1]]))


def test_timed_plan_clears_the_car_the_static_plan_hits(timed_library):
    scen, planner, moving = _setup(timed_library, "overtake")
    static = planner.plan(scen.start.pose, "straight")
    assert static.feasible and _clearance(scen, static) < 0  # it drives into the car
    plan = planner.plan(scen.start.pose, "straight", moving=moving)
    assert plan.feasible and _in_target(scen, plan)
    assert _clearance(scen, plan) >= 0
    assert any(s.kind == "clothoid" for s in plan.segments)
    s = plan.search
    assert s["expansions"] > 0 and s["passes"] >= 1 and s["weight"] in (3.0, 2.0, 1.5, 1.0)
    assert plan.arrival_time == pytest.approx(plan.reference(0.02)["t"][-1], abs=0.02)
    assert set(plan.to_json()) >= {"start_time", "arrival_time", "search"}


def test_replan_later_counts_time_from_t0(timed_library):
    scen, planner, moving = _setup(timed_library, "overtake")
    # where the ego is at t = 3 s if it drives on: the car is then 26 m ahead, not 38 m
    plan = planner.plan([153.0, 0.0, 0.0], "straight", t0=3.0, moving=moving)
    assert plan.feasible and plan.start_time == 3.0
    assert _clearance(scen, plan) >= 0
    assert plan.reference(0.1)["t"][0] == 0.0
    assert plan.arrival_time == pytest.approx(3.0 + sum(s.duration for s in plan.segments))


def test_time_window_is_met(timed_library):
    scen, planner, moving = _setup(timed_library, "overtake_window")
    assert planner.target_time == [9.0, 12.0]
    plan = planner.plan(scen.start.pose, "straight", moving=moving)
    assert plan.feasible and _in_target(scen, plan) and _clearance(scen, plan) >= 0
    assert 9.0 <= plan.arrival_time <= 12.0
    # without the car the first arrival in the target (X = 215 m) is at 95 / 11 = 8.6 s:
    # the plan coasts on in the target set until the window opens
    alone = planner.plan(scen.start.pose, "straight")
    assert alone.feasible and 9.0 <= alone.arrival_time <= 12.0


def test_impossible_time_window_and_speed_are_refused_with_the_reason(timed_library):
    scen, planner, moving = _setup(timed_library, "overtake_too_soon")
    plan = planner.plan(scen.start.pose, "straight", moving=moving)
    assert not plan.feasible and plan.arrival_time is None
    assert "time window [0, 5] s cannot be met (earliest arrival 8.64 s)" in plan.reason
    scen, planner, moving = _setup(timed_library, "overtake_slow")
    plan = planner.plan(scen.start.pose, "straight", moving=moving)
    assert not plan.feasible and "speed interval [0, 5] m/s" in plan.reason


def test_small_budget_is_an_honest_refusal(timed_library):
    scen, planner, moving = _setup(timed_library, "overtake")
    plan = planner.plan(scen.start.pose, "straight", moving=moving, max_expansions=1)
    assert not plan.feasible
    assert plan.reason == "no plan clear of the moving obstacles within 1 expansions"


def test_moving_check_of_a_batch_matches_a_sample_by_sample_loop(timed_library):
    _, planner, moving = _setup(timed_library, "overtake")
    costs: CostModel = planner.costs
    batch, _ = planner._batches["straight"]
    margin = moving_margin([batch])
    assert 0.0 < margin < 0.2  # half of the 0.22 m a body corner moves per 0.02 s
    # from a pose behind the car, at a time when some actions reach it and some do not
    pose, t = np.array([148.0, 0.3, 0.05]), 1.0
    _, static_ok, _ = costs.price(batch, pose)
    _, ok, _ = costs.price(batch, pose, moving, t, margin)
    want = []
    rot = np.array([[np.cos(pose[2]), -np.sin(pose[2])], [np.sin(pose[2]), np.cos(pose[2])]])
    for a, free in zip(batch.actions, static_ok, strict=True):
        ts = np.r_[np.arange(0.0, a.duration, 0.02), a.duration]  # the checked times
        rel = np.stack([np.interp(ts, a.times, a.path[:, i]) for i in range(3)], axis=1)
        world = pose[:2] + rel[:, :2] @ rot.T
        psi = pose[2] + rel[:, 2]
        clear = all(
            float(moving.at(t + tk).items[0].signed_distance(
                np.c_[x + costs.offsets * np.cos(h), y + costs.offsets * np.sin(h)]).min())
            >= costs.radius + margin or _rectangle_clearance(costs, moving, t + tk, x, y, h)
            >= margin
            for tk, (x, y), h in zip(ts, world, psi, strict=True))
        want.append(bool(free) and clear)
    assert ok.tolist() == want and any(want) and not all(want)


def _rectangle_clearance(costs, moving, t, x, y, psi) -> float:
    """Shapely's distance from the body rectangle (the covering circles' Footprint) at
    (x, y, ψ) to the moving obstacles at time t; 0 where they touch (the independent
    oracle of the rectangle test the circles fall back on)."""
    shapely = pytest.importorskip("shapely")
    offsets = np.sort(costs.offsets)
    spacing = offsets[1] - offsets[0]
    half_l = 0.5 * spacing * offsets.size
    half_w = np.sqrt(costs.radius ** 2 - (spacing / 2) ** 2)
    cx = 0.5 * (offsets[0] + offsets[-1])
    corners = [(cx + a * half_l, b * half_w) for a, b in ((1, 1), (1, -1), (-1, -1), (-1, 1))]
    body = shapely.Polygon([(x + np.cos(psi) * u - np.sin(psi) * v,
                             y + np.sin(psi) * u + np.cos(psi) * v) for u, v in corners])
    return min((body.distance(shapely.Polygon(o.polygon.vertices)) for o in
                moving.at(t).items), default=np.inf)


def test_without_moving_obstacles_or_time_goal_the_plan_is_todays(planning_library):
    for name, pose in (("lane_change_140", [140.0, 0.0, 0.0]),
                       ("corner_drift", [10.0, 0.0, 0.0])):
        planner = Planner.load(planning_library[0], name)
        assert planner.target_time is None and planner.target_speed is None
        today = planner.plan(pose, "straight")
        later = planner.plan(pose, "straight", t0=4.0, moving=MovingObstacles())
        assert [s.to_json() for s in later.segments] == [s.to_json() for s in today.segments]
        assert later.search["method"] == today.search["method"] == "look-ahead, then best-first"
        assert later.arrival_time == pytest.approx(
            4.0 + sum(s.duration for s in today.segments))



def test_anytime_passes_keep_the_best_plan_and_report_their_bound(timed_library):
    scen, planner, moving = _setup(timed_library, "overtake")
    full = planner.plan(scen.start.pose, "straight", moving=moving, max_expansions=2000)
    assert full.feasible and full.search["weight"] == 1.0 and full.search["passes"] == 4
    # the smallest budget with a plan: the first pass (w = 3) has just finished
    lo, hi = 0, full.search["expansions"]  # infeasible with lo, feasible with hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        feasible = planner.plan(scen.start.pose, "straight", moving=moving,
                                max_expansions=mid).feasible
        lo, hi = (lo, mid) if feasible else (mid, hi)
    budget = hi
    first = planner.plan(scen.start.pose, "straight", moving=moving, max_expansions=budget)
    assert first.search["weight"] == 3.0 and first.search["expansions"] == budget
    assert full.cost <= first.cost + 1e-9
    assert _clearance(scen, first) >= 0


def test_a_start_already_in_the_goal_still_gets_a_stage(timed_library):
    """A time-only CommonRoad goal can hold the initial state (DEU_A9: [0, 6] s over the
    whole road): the plan is still a trajectory, clear of the car, and ends in the goal."""
    scen, planner, moving = _setup(timed_library, "overtake_window")
    pose = [225.0, 0.0, 0.0]  # in the target box; the car is at X = 207.5 m at t = 9.5 s
    assert planner.in_target(np.array(pose))
    plan = planner.plan(pose, "straight", t0=9.5, moving=moving)
    assert plan.feasible and len(plan.segments) >= 1
    assert 9.5 < plan.arrival_time <= 12.0 and _in_target(scen, plan)
    assert _clearance(scen, plan) >= 0


def test_a_window_narrower_than_the_primitives_is_met_by_a_final_coast(timed_library):
    """A 0.04 s window (CommonRoad goals are often one or two time steps): no sum of the
    lattice's durations lands in it; the plan's last stage does, either a final coast of the
    shortest length into it, or a primitive cut at the goal's time step inside it (here the
    search finds the cut lane change the cheaper)."""
    scen, planner, moving = _setup(timed_library, "overtake_window")
    planner.target_time = (10.03, 10.07)
    plan = planner.plan(scen.start.pose, "straight", moving=moving)
    assert plan.feasible, plan.reason
    assert 10.03 - 1e-9 <= plan.arrival_time <= 10.07 + 1e-9 and _in_target(scen, plan)
    last = plan.segments[-1]
    assert last.kind == "trim" or "truncated_s" in last.params
    assert _clearance(scen, plan) >= 0


def test_a_scenario_with_a_time_step_reaches_its_goal_at_a_time_step(timed_library):
    """A CommonRoad solution holds the states at multiples of the scenario's dt only, so a
    plan that met the goal between two of them would be written past its end pose (USA_US101-
    23_1: in the 2.1 m goal box at 13.74 s, 0.04 m short of it at 13.7 s and 0.57 m past it at
    13.8 s). With a ``step``, a goal is met only at its multiples, and the final coast into
    the window ends at one, also from a node whose own time is off the steps."""
    from mplib.planning.timed import Goal, _coast_into_goal

    _, planner, _ = _setup(timed_library, "overtake_window")
    goals = goal_states(planner)
    window = (10.0, 10.3)
    stepped = Goal(goals[0].x, goals[0].y, goals[0].psi, goals[0].polygons, window, None, 0.1)
    assert stepped.at(10.1) and stepped.at(10.0 + 3 * 0.1) and not stepped.at(10.13)
    assert not stepped.at(10.4) and Goal((0, 1), (0, 1), time=window).at(10.13)
    speed = float(planner.lib.trims["straight"].body_state[0])
    middle = np.array([0.5 * (stepped.x[0] + stepped.x[1]), 0.5 * (stepped.y[0] + stepped.y[1])])
    for t in (9.0, 9.03, 9.071):  # at the box's middle at 10.15 s, coasting straight ahead
        p = np.array([middle[0] - speed * (10.15 - t), middle[1], 0.0])
        coast = _coast_into_goal(planner, p, "straight", t, stepped, None, 0.0)
        assert coast is not None
        end = t + coast[0].duration
        assert window[0] - 1e-9 <= end <= window[1] + 1e-9
        assert end / 0.1 == pytest.approx(round(end / 0.1), abs=1e-6)


def _stages(result):
    return [(a.label, start.tolist(), end.tolist(), c) for a, start, end, c in result.stages]


@pytest.mark.parametrize("name", ["overtake", "overtake_window"])
def test_cached_successors_give_the_uncached_plan(timed_library, name):
    """The later passes look up what the first priced: same stages to the bit, fewer
    nodes priced than expanded."""
    scen, planner, moving = _setup(timed_library, name)
    args = (planner, np.asarray(scen.start.pose, float), "straight", 0.0, moving, 2000, None)
    cached, fresh = timed_search(*args), timed_search(*args, reuse=False)
    assert cached.stages is not None and _stages(cached) == _stages(fresh)
    assert (cached.expansions, cached.passes, cached.weight) == (
        fresh.expansions, fresh.passes, fresh.weight)
    assert fresh.priced == fresh.expansions > cached.priced > 0


def test_the_time_limit_stops_the_search_within_one_expansion(timed_library):
    """A clock that advances 1 s at every reading: a limit of L s allows at most L
    expansions (the clock is read before each), and the result says the limit stopped it."""
    scen, planner, moving = _setup(timed_library, "overtake")
    ticks = iter(range(10**6))
    for limit in (3, 7):
        found = timed_search(planner, np.asarray(scen.start.pose, float), "straight", 0.0,
                             moving, 2000, float(limit), clock=lambda: float(next(ticks)))
        assert found.hit_limit and found.stages is None
        assert limit - 1 <= found.expansions <= limit
    free = timed_search(planner, np.asarray(scen.start.pose, float), "straight", 0.0, moving,
                        2000, None)
    assert not free.hit_limit and free.expansions > 7


GOALS = {  # name: target; the ego drives at 11 m/s from X = 120 m (tests/data/goals)
    "goal_mid_brake": {"x": [150.0, 153.0], "y": [-1.0, 1.0], "speed": [8.5, 9.5]},
    "goal_exact_step": {"x": [140.0, 200.0], "y": [-1.0, 1.0], "time": [2.6, 2.6]},
    "goal_heading": {"x": [140.0, 200.0], "y": [2.5, 4.5], "psi": [-0.02, 0.02],
                     "time": [0.0, 20.0]},
    "goal_position_time": {"x": [160.0, 165.0], "y": [-1.0, 1.0], "time": [4.0, 4.5]},
    "goal_time_only": {"x": [100.0, 240.0], "y": [-3.0, 7.0], "time": [3.0, 3.3]},
    # the first alternative cannot be met (220 m at 1 s), the second can
    "goal_alternatives": {"x": [155.0, 235.0], "y": [-1.0, 1.0], "alternatives": [
        {"x": [220.0, 230.0], "y": [-1.0, 1.0], "time": [1.0, 1.0]},
        {"x": [160.0, 165.0], "y": [-1.0, 1.0], "time": [4.0, 4.5]}]},
}
REFUSED = {  # goals no plan meets, for the reasons
    # the left lane's near edge (Y 1-2 m) is crossed only mid-lane-change, never straight
    "goal_heading_window": {"x": [125.0, 200.0], "y": [1.0, 2.0], "psi": [-0.02, 0.02],
                            "time": [0.0, 4.0]},
}


@pytest.fixture(scope="module")
def goal_library(tmp_path_factory):
    """The value functions of the goal kinds' scenarios, each the template with its target."""
    import json

    from mplib.pipeline import solve_dp

    tmp = tmp_path_factory.mktemp("goals")
    path = tmp / "lib.h5"
    shutil.copy(ROOT / "libraries" / "paper_car_mu055.h5", path)
    template = (DATA.parent / "goals" / "template.yaml").read_text()
    files = {}
    for name, target in {**GOALS, **REFUSED}.items():
        files[name] = tmp / f"{name}.yaml"
        files[name].write_text(template.replace("NAME", name).replace(
            "TARGET", json.dumps(target)))
        solve_dp(files[name], path)
    return path, files


def _goal_plan(goal_library, name):
    path, files = goal_library
    loaded = load_scenario(files[name])
    planner = Planner.load(path, name, scenario_hash=loaded.planning_hash)
    return loaded.scenario, planner.plan(loaded.scenario.start.pose, "straight")


def _end(plan):
    ref = plan.reference(0.01)
    return np.array([ref["X"][-1], ref["Y"][-1], ref["psi"][-1]]), float(ref["vx"][-1])


@pytest.mark.parametrize("name", list(GOALS))
def test_every_goal_kind_is_met(goal_library, name):
    scen, plan = _goal_plan(goal_library, name)
    assert plan.feasible, plan.reason
    pose, vx = _end(plan)
    met = [bool(g.contains(pose)) and g.meets(plan.arrival_time, vx) for g in scen.target.states]
    assert any(met)
    if name == "goal_alternatives":
        assert met == [False, True]


def test_a_window_refusal_names_the_goal_part_the_stages_never_meet_inside_it(goal_library):
    """Regression (USA_US101-1_1_S-1: "the goal's time window [0.9, 1] s cannot be met
    (earliest arrival 1.41 s)", a bound from the goal's box, which holds the start): the
    refusal now says which part of the goal the stages inside the window never meet."""
    _, plan = _goal_plan(goal_library, "goal_heading_window")
    assert not plan.feasible
    assert "the goal's time window [0, 4] s cannot be met" in plan.reason
    assert plan.reason.endswith("reach the goal's position, never with its heading in "
                                "[-1.1, 1.1] deg")


def test_goal_parts_met_is_the_first_part_no_state_meets():
    from mplib.planning.timed import Goal

    goal = Goal(x=(0.0, 10.0), y=(-1.0, 1.0), psi=(-0.1, 0.1), time=(1.0, 2.0),
                speed=(5.0, 6.0))
    off, at, turned = [20.0, 0.0, 0.0], [5.0, 0.0, 0.0], [5.0, 0.0, 0.5]
    assert goal.parts_met(np.zeros((0, 3)), np.zeros(0)) == -1
    assert goal.parts_met(np.array([off]), np.array([5.5])) == 0
    assert goal.parts_met(np.array([off, turned]), np.array([5.5, 5.5])) == 1
    assert goal.parts_met(np.array([turned, at]), np.array([5.5, 9.0])) == 2
    assert goal.parts_met(np.array([at]), np.array([5.5])) == 3
    # each state meets the parts itself: position here, heading and speed elsewhere
    assert goal.parts_met(np.array([turned, off]), np.array([9.0, 5.5])) == 1


def test_a_coast_cut_at_the_goal_merges_with_the_coast_before_it_at_its_cut_length():
    """USA_US101-3_4 (goal at t = 8 s): the search's plan ends in a 1 s coast cut at 0.5 s,
    after coasts in the same trim; the plan's merged trim segment must last the sum of the
    durations driven (5.5 s), not of the coasts' uncut lengths (6.0 s: arrival 8.5 s)."""
    from mplib.planning.actions import coast_action
    from mplib.planning.planner import _append

    lib = read_library(ROOT / "libraries" / "paper_car_mu055.h5")
    whole = coast_action(lib, "straight", 1.0)
    cut = truncated(coast_action(lib, "straight", 1.0), 0.5)
    assert cut.duration == 0.5 and cut.params["tau"] == 0.5
    segments: list = []
    start = np.zeros(3)
    for act in (whole, cut):
        end = start + np.array([act.path[-1, 0], act.path[-1, 1], 0.0])
        _append(segments, act, start, end, 1.0)
        start = end
    (merged,) = segments
    assert merged.duration == pytest.approx(1.5) and merged.params["tau"] == pytest.approx(1.5)
    assert merged.action.times[-1] == pytest.approx(1.5)


def test_a_goal_met_mid_maneuver_is_found_and_ends_the_plan_there(goal_library):
    """No trim drives at 8.5–9.5 m/s: only the brake from 11 to 7 m/s passes the goal's
    speeds, inside the 3 m box; the plan ends there, the maneuver cut at a time step."""
    _, plan = _goal_plan(goal_library, "goal_mid_brake")
    last = plan.segments[-1]
    assert plan.feasible and last.name == "brake_to_straight_slow"
    cut = last.params["truncated_s"]
    assert 0 < cut < read_library(ROOT / "libraries" / "paper_car_mu055.h5").maneuvers[
        "brake_to_straight_slow"].duration
    assert last.duration == cut
    assert plan.arrival_time / GOAL_TIME_STEP_S == pytest.approx(
        round(plan.arrival_time / GOAL_TIME_STEP_S), abs=1e-6)


def test_truncated_action_keeps_the_path_up_to_the_cut(goal_library):
    lib = read_library(ROOT / "libraries" / "paper_car_mu055.h5")
    act = maneuver_action(lib, "brake_to_straight_slow")
    cut = truncated(act, 0.5 * act.duration)
    assert cut.duration == cut.times[-1] == 0.5 * act.duration
    assert np.all(np.diff(cut.times) > 0)
    np.testing.assert_allclose(cut.path[:-1], act.path[act.times < cut.duration])
    np.testing.assert_allclose(cut.path[-1], [np.interp(cut.duration, act.times, act.path[:, i])
                                              for i in range(3)])


def test_closed_loop_queries_over_their_limit_keep_the_previous_plan(goal_library):
    """Every replanning query is stopped at once (a limit of 1 ns ends it before its first
    expansion): the first query, at the start, has no limit and plans; the later ones hit
    the limit with no plan, so the car follows the first plan on into the goal, no braking;
    the summary records every query."""
    from mplib.config import read_yaml
    from mplib.scenario.load import scenario_from_mapping
    from mplib.sim.closed_loop import simulate
    from mplib.sim.summary import QUERY_STATUSES

    path, files = goal_library
    data, _ = read_yaml(files["goal_time_only"])
    data["sim"] = {"duration": 5.0, "replan_dt": 0.5, "plant": "ideal",
                   "plan_time_limit_s": 1e-9}
    loaded = scenario_from_mapping(data, files["goal_time_only"])
    s = simulate(loaded, path).summary
    q = s.queries
    first, later = q.items[0], q.items[1:]
    assert first.status == "planned" and not first.hit_limit and first.expansions > 0
    assert later and all(i.hit_limit and i.expansions == 0 for i in later)
    assert all(i.status == "kept previous plan" for i in later)
    assert q.count == len(q.items) == sum(q.statuses.values())
    assert set(q.statuses) == set(QUERY_STATUSES) and q.hit_limit == len(later)
    assert q.replan_ms_median <= q.replan_ms_p95 <= q.replan_ms_max
    assert q.time_limit_s == 1e-9
    assert s.reached_target and not s.braked


CAR = np.array([[-2.25, -0.9], [2.25, -0.9], [2.25, 0.9], [-2.25, 0.9]])


def _crowd(moving: MovingObstacles, prefilter: bool) -> MovingObstacles:
    """The overtake scenario's car and 11 more, as on US101 (12 moving obstacles): both
    lanes, both directions, beside the road, one turning, some appearing late or leaving
    early, one disc; with or without the prefilter."""
    dt, n = 0.5, 41
    t = np.arange(n) * dt

    def car(x0, y, v, t0=0.0, steps=n, yaw_rate=0.0):
        heading = 0.0 if v >= 0 else np.pi
        return MovingObstacle(CAR, 0.0, t0, dt, np.c_[x0 + v * t[:steps], np.full(steps, y),
                                                     heading + yaw_rate * t[:steps]])

    disc = MovingObstacle(np.array([[0.0, 0.0]]), 1.0, 4.0, 1.0,
                          np.array([[230.0, 8.0, 0.0], [229.0, 6.5, 0.0], [228.0, 5.5, 0.0]]))
    return MovingObstacles([
        *moving.items, car(60.0, 3.5, 16.0), car(20.0, 3.5, 17.0), car(285.0, 0.0, 5.0),
        car(330.0, 3.5, -10.0, t0=2.0, steps=30), car(400.0, 3.5, -12.0),
        car(250.0, 0.0, 0.0, t0=15.0, steps=5), car(100.0, 0.0, 8.0, steps=10),
        car(150.0, 9.0, 3.0, yaw_rate=0.05), car(300.0, -6.0, -4.0),
        car(140.0, 3.5, 20.0, t0=9.0, steps=8), disc], prefilter=prefilter)


def test_prefilter_gives_the_feasibility_of_the_exact_check_on_a_crowded_road(timed_library):
    """Every action from many poses and times: the same feasible set with and without the
    prefilter, the set mixed (some blocked by the cars, some clear)."""
    _, planner, moving = _setup(timed_library, "overtake")
    fast, exact = _crowd(moving, True), _crowd(moving, False)
    batch, _ = planner._batches["straight"]
    margin = moving_margin([batch])
    rng = np.random.default_rng(11)
    blocked = clear = 0
    for x, y, psi, t in rng.uniform([110.0, -1.0, -0.1, 0.0], [260.0, 4.5, 0.1, 12.0], (60, 4)):
        pose = np.array([x, y, psi])
        _, ok_fast, _ = planner.costs.price(batch, pose, fast, t, margin)
        _, ok_exact, _ = planner.costs.price(batch, pose, exact, t, margin)
        _, ok_static, _ = planner.costs.price(batch, pose)
        assert ok_fast.tolist() == ok_exact.tolist()
        blocked += int((ok_static & ~ok_exact).sum())
        clear += int(ok_exact.sum())
    assert blocked > 0 and clear > 0


@pytest.mark.parametrize("name", ["overtake", "overtake_window"])
def test_prefilter_gives_the_plan_of_the_exact_check_on_a_crowded_road(timed_library, name):
    """The whole search, with the prefilter and without: the same stages to the bit, and
    the same expansions, passes and bound."""
    scen, planner, moving = _setup(timed_library, name)
    runs = [timed_search(planner, np.asarray(scen.start.pose, float), "straight", 0.0,
                         _crowd(moving, prefilter), 2000, None) for prefilter in (True, False)]
    fast, exact = runs
    assert exact.stages is not None and _stages(fast) == _stages(exact)
    assert (fast.expansions, fast.passes, fast.weight, fast.priced) == (
        exact.expansions, exact.passes, exact.weight, exact.priced)


def _follower(planner, gap: float, speed: float) -> MovingObstacles:
    """A 4.5 × 1.8 m car driving +X at ``speed`` [m/s] along Y = 0 with its rear ``gap`` [m]
    ahead of the front of the planned body at (150, 0, 0)."""
    from mplib.planning.costs import body_rectangle

    (half_l, _), centre_x = body_rectangle(planner.costs.offsets, planner.costs.radius)
    rear = 150.0 + centre_x + half_l + gap
    t = np.arange(21) * 0.5
    return MovingObstacles([MovingObstacle(CAR, 0.0, 0.0, 0.5,
                                           np.c_[rear + 2.25 + speed * t, 0 * t, 0 * t])])


def _coasting_at_150(timed_library):
    """The overtake planner, its straight trim's batch, the batch's coasts and their speed
    [m/s], the pose (150, 0, 0) and the planned car's margin between checks [m]."""
    _, planner, _ = _setup(timed_library, "overtake")
    batch, _ = planner._batches["straight"]
    coasts = [k for k, a in enumerate(batch.actions) if a.kind == "coast"]
    return (planner, batch, coasts, float(batch.actions[coasts[0]].body[0, 0]),
            np.array([150.0, 0.0, 0.0]), moving_margin([batch]))


def test_a_car_close_ahead_is_judged_with_the_body_not_its_covering_circles(timed_library):
    """The three covering circles reach ~0.44 m ahead of the paper car's body: a car driving
    away just ahead, clear of the body by more than the margin, blocked every action."""
    planner, batch, coasts, speed, pose, margin = _coasting_at_150(timed_library)
    clear = _follower(planner, margin + 0.1, speed)
    _, ok, _ = planner.costs.price(batch, pose, clear, 0.0, margin)
    assert ok[coasts].all()
    # the circles alone find it too close: their front reaches past the body by more
    circles = clear.distance(planner.costs.centres(pose), 0.0).min() - planner.costs.radius
    assert circles < margin
    touching = _follower(planner, 0.5 * margin, speed)
    _, ok, _ = planner.costs.price(batch, pose, touching, 0.0, margin)
    assert not ok[coasts].any()


def test_a_start_the_value_function_finds_unreachable_is_still_searched(timed_library):
    """J = ∞ at the start (the DP's own margins) no longer ends the search at t = 0: it goes
    on with the admissible cost-rate bound, and a refusal says J was ∞ there."""
    scen, planner, moving = _setup(timed_library, "overtake")
    J, costs = planner._contexts["all"]
    planner._contexts["all"] = (np.full_like(J, np.inf), costs)  # what plan() uses
    plan = planner.plan(scen.start.pose, "straight", moving=moving, max_expansions=3000)
    assert plan.predicted_cost == np.inf
    assert plan.feasible and _in_target(scen, plan) and _clearance(scen, plan) >= 0
    plan = planner.plan(scen.start.pose, "straight", moving=moving, max_expansions=1)
    assert not plan.feasible
    assert plan.reason.startswith("the value function finds the start unreachable (J = ∞")
    assert plan.reason.endswith("no plan clear of the moving obstacles within 1 expansions")


def test_a_time_only_goal_is_met_by_a_dive_to_its_time(timed_library):
    """Anywhere on the road at t = 8 s: J = 0 everywhere, so a search on g alone widens over
    every cheap early node (48 expansions here); the dive to the goal's time needs 26."""
    scen, planner, moving = _setup(timed_library, "follow_time")
    result = timed_search(planner, np.array(scen.start.pose), "straight", 0.0, moving, 30, None)
    assert result.stages is not None and result.arrival_time == pytest.approx(8.0)
    plan = planner.plan(scen.start.pose, "straight", moving=moving, max_expansions=30)
    assert plan.feasible and _clearance(scen, plan) >= 0
    assert plan.arrival_time == pytest.approx(8.0)


def test_a_start_the_rasters_find_just_off_the_road_is_searched_within_their_error(
        timed_library):
    """The rasters find a declared start's body up to their own error (the cover's disc
    radius + h/√2) off the road where it is not (US101-20_2: −0.07 m on the rasters, +0.14 m
    in truth): such a start is searched, its stages allowed as close as the start itself
    (the later stages are not); farther off it is refused as before."""
    from mplib.planning.planner import start_raster_tolerance

    scen, planner, moving = _setup(timed_library, "overtake")
    edge = planner.costs.body_margins(np.array(scen.start.pose))[0]

    def start(off):  # the body `off` [m] past the right road edge (Y = -2)
        return np.array([120.0, scen.start.pose[1] - edge - off, 0.0])

    tolerance = start_raster_tolerance(planner.costs)
    assert 0.2 < tolerance < 0.3  # 0.1 m discs + 0.2 m raster / √2
    pose = start(0.05)
    assert float(planner.costs.body_margins(pose)[0]) == pytest.approx(-0.05, abs=1e-3)
    batch, _ = planner._batches["straight"]
    coasts = [k for k, a in enumerate(batch.actions) if a.kind == "coast"]
    _, ok, _ = planner.costs.price(batch, pose, exact_body=True)
    assert not ok[coasts].any()
    _, ok, _ = planner.costs.price(batch, pose, exact_body=True, floor=-0.05 - 1e-6)
    assert ok[coasts].all()
    near = planner.plan(pose, "straight", moving=moving)
    assert near.search["expansions"] > 0 and "start pose is off the road" not in near.reason
    far = planner.plan(start(tolerance + 0.05), "straight", moving=moving)
    assert not far.feasible and far.search["expansions"] == 0
    assert "the body leaves the road by" in far.reason


@pytest.mark.parametrize("off", [0.0, 0.05, 0.15])
def test_a_plan_from_a_start_at_the_edge_keeps_its_distance_and_never_gets_closer(
        timed_library, off):
    """Regression (USA_US101-5_2: the body 0.00 m from the edge in truth, −0.03 m on the
    rasters): only the start's own stages were allowed as close to the edge as the start,
    so from the end of its first stage, still at the edge, every stage was refused (the
    longest clear plan reached t = 2 s here). A stage from a node within the rasters' error
    of the edge may now be as close as that node, never closer: the plan keeps or gains
    distance, and meets the goal."""
    scen, planner, moving = _setup(timed_library, "follow_time")
    edge = planner.costs.body_margins(np.array(scen.start.pose))[0]
    pose = np.array([120.0, scen.start.pose[1] - edge - off, 0.0])  # `off` past the edge
    plan = planner.plan(pose, "straight", moving=moving)
    assert plan.feasible and plan.arrival_time == pytest.approx(8.0)
    ref = plan.reference(0.1)
    assert min(_rectangle_clearance(planner.costs, moving, t, x, y, psi) for t, x, y, psi
               in zip(ref["t"], ref["X"], ref["Y"], ref["psi"], strict=True)) > 0
    road = planner.costs.body_margins(np.column_stack([ref["X"], ref["Y"], ref["psi"]]))[0]
    assert road.min() >= -off - 1e-6
    assert np.all(np.diff(np.minimum(road, 0.0)) >= -1e-6)  # never closer while below 0
    assert planner._start_floor == 0.0  # the next query's own


def test_each_moving_obstacle_is_checked_with_its_own_speeds_margin(timed_library):
    """Regression (USA_US101-5_2): the margin that covers the time between checks took the
    scenario's fastest obstacle (18.3 m/s there) for every obstacle, so a car passing beside
    the plan at about 12 m/s blocked it. A car ahead at the plan's speed, clear of the body
    by its own margin and 0.02 m, with a fast car far away: the coasts are feasible, and
    with the fast car's margin for both they are not."""
    from mplib.planning.costs import MOVING_CHECK_DT_S

    planner, batch, coasts, speed, pose, margin = _coasting_at_150(timed_library)
    ahead = _follower(planner, margin + 0.5 * speed * MOVING_CHECK_DT_S + 0.02, speed)
    t = np.arange(21) * 0.5
    fast = MovingObstacle(CAR, 0.0, 0.0, 0.5, np.c_[400.0 - 40.0 * t, 6.0 + 0 * t, 0 * t])
    both = MovingObstacles([*ahead.items, fast])
    padded = padded_for_checks(both)
    np.testing.assert_allclose(both.speeds(), [speed, 40.0])
    np.testing.assert_allclose(padded.pad, 0.5 * MOVING_CHECK_DT_S * np.array([speed, 40.0]))
    _, ok, _ = planner.costs.price(batch, pose, padded, 0.0, margin)
    assert ok[coasts].all()
    fastest = both.padded(np.full(2, 0.5 * 40.0 * MOVING_CHECK_DT_S))
    _, ok, _ = planner.costs.price(batch, pose, fastest, 0.0, margin)
    assert not ok[coasts].any()
