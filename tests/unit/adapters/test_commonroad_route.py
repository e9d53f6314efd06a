"""The import's DP road and grid (mplib.adapters.commonroad): the lanelets on a way from the
start to the goal and those beside them, not the whole map; and a grid no larger than what
the car can drive before a timed goal's window closes."""

import math

import numpy as np
import pytest

pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad] (commonroad-io)")
pytest.importorskip("shapely", reason="needs the extra mplib-agile[commonroad] (shapely)")

from commonroad.scenario.lanelet import Lanelet, LaneletNetwork

from mplib.adapters.commonroad import (
    _grid,
    _reach,
    body_polygon,
    import_scenario,
    route_lanelets,
)
from tests.paths import DATA as TEST_DATA
from tests.paths import ROOT

DATA = TEST_DATA / "commonroad"
LIBRARY = ROOT / "libraries" / "paper_car_mu090.h5"
WIDTH = 3.5


def _lanelet(lid, y, x0=0.0, x1=50.0, *, reverse=False, **links):
    """A straight lanelet of WIDTH from x0 to x1 at centre y (driven towards −x if reverse)."""
    xs = np.linspace(x0, x1, 6)[::-1 if reverse else 1]
    side = -1.0 if reverse else 1.0
    centre = np.c_[xs, np.full(xs.size, y)]
    left = np.array([0.0, side * WIDTH / 2])
    return Lanelet(centre + left, centre, centre - left, lid, **links)


def _network():
    """1 → 2 the way to the goal (on 2); 3 beside 1 the same way; 4 beside 3, driven the
    other way; 5 also follows 1 but leads elsewhere; 6 lies apart."""
    lanelets = [
        _lanelet(1, 0.0, successor=[2, 5], adjacent_left=3, adjacent_left_same_direction=True),
        _lanelet(2, 0.0, 50.0, 100.0, predecessor=[1]),
        _lanelet(3, WIDTH, adjacent_right=1, adjacent_right_same_direction=True,
                 adjacent_left=4, adjacent_left_same_direction=False),
        _lanelet(4, 2 * WIDTH, reverse=True, adjacent_left=3, adjacent_left_same_direction=False),
        _lanelet(5, -30.0, 50.0, 100.0, predecessor=[1]),
        _lanelet(6, 100.0),
    ]
    return LaneletNetwork.create_from_lanelet_list(lanelets)


GOAL_ON_2 = [np.array([[80.0, -1.0], [90.0, -1.0], [90.0, 1.0], [80.0, 1.0]])]


def test_the_route_holds_the_way_to_the_goal_and_the_lanes_beside_it():
    """Regression: the DP's road was the union of every lanelet, so a big map's far branches
    cost DP time (USA_Lanker-2_12: 112 lanelets for a goal 40 m on). Lanelet 5 follows the
    start's but leads away from the goal, 6 is elsewhere: neither is planned on; the
    lanelets beside the way are, either direction (room to overtake)."""
    notes = []
    start = body_polygon([10.0, 0.0, 0.0], (4.508, 1.61))
    route = route_lanelets(_network(), start, GOAL_ON_2, None, notes)
    assert route == {1, 2, 3, 4}
    assert "4 of the 6 lanelets" in notes[0]


def test_a_start_body_over_two_lanelets_keeps_both():
    """The start's body on the line between lanelets 3 and 4 (4 driven the other way): both
    are on the road the DP plans on, so a declared start is never off it."""
    start = body_polygon([10.0, 1.5 * WIDTH, 0.0], (4.508, 1.61))
    route = route_lanelets(_network(), start, GOAL_ON_2, None, [])
    assert {3, 4} <= route and not route & {5, 6}


def test_no_goal_position_keeps_where_the_start_leads():
    """A goal of time only: every lanelet the start leads to (5 too), not the one apart."""
    start = body_polygon([10.0, 0.0, 0.0], (4.508, 1.61))
    assert route_lanelets(_network(), start, [], None, []) == {1, 2, 3, 4, 5}


def test_a_goal_no_way_leads_to_keeps_every_lanelet():
    """The goal on lanelet 6, which no successor reaches: the whole network, with a note."""
    notes = []
    start = body_polygon([10.0, 0.0, 0.0], (4.508, 1.61))
    goal = [np.array([[10.0, 99.0], [20.0, 99.0], [20.0, 101.0], [10.0, 101.0]])]
    assert route_lanelets(_network(), start, goal, None, notes) is None
    assert "every lanelet" in notes[0]


def test_the_grid_ends_where_no_plan_arrives_in_time():
    """A goal that closes at 3 s, at most 10 m/s: no plan gets further than 30 m (plus half the
    car and the margin) from the start, so the grid stops there; the target box still lies
    on it. Without a time, or without the speeds (no library), the box is as before."""
    start, bounds = [0.0, 0.0, 0.0], (-500.0, -500.0, 500.0, 500.0)
    target = {"x": [20.0, 400.0], "y": [-2.0, 2.0], "time": [1.0, 3.0]}
    reach = _reach(target, 10.0, 4.0)
    assert reach == pytest.approx(30.0 + 2.0 + 10.0)
    notes = []
    grid = _grid(start, target, bounds, reach, notes)
    assert grid["x"][:2] == [-20, 42] and grid["y"][:2] == [-22, 22]
    assert "42 m" in notes[0]
    wide = _grid(start, target, bounds, None, [])
    assert wide["x"][:2] == [-20, 420]
    assert _reach({k: v for k, v in target.items() if k != "time"}, 10.0, 4.0) is None
    assert _reach(target, None, 4.0) is None
    # alternatives: the latest window counts; one without a time lifts the bound
    alt = {"x": [0, 1], "y": [0, 1], "alternatives": [{"time": [0, 2]}, {"time": [0, 5]}]}
    assert _reach(alt, 10.0, 4.0) == pytest.approx(50.0 + 12.0)
    assert _reach({**alt, "alternatives": [{"time": [0, 2]}, {}]}, 10.0, 4.0) is None


def test_a_target_out_of_reach_keeps_the_box():
    """Where even the reach box misses the target box, the grid stays the old box (the
    planner then says the window cannot be met, rather than the load refusing a target
    off the grid)."""
    start, bounds = [0.0, 0.0, 0.0], (-500.0, -500.0, 500.0, 500.0)
    target = {"x": [300.0, 310.0], "y": [-2.0, 2.0], "time": [1.0, 3.0]}
    grid = _grid(start, target, bounds, _reach(target, 10.0, 4.0), [])
    assert grid["x"][1] >= 310


def test_lanker_plans_on_the_lanelets_that_lead_to_its_goal():
    """USA_Lanker-1_1 (the full 112-lanelet map of Lanker): the DP's road holds the start's
    body and the goal, and far fewer lanelets than the map; the area is smaller than the
    whole network's."""
    from shapely.geometry import Polygon

    from mplib.adapters.commonroad import declared_car, drivable_area, read_commonroad

    result = import_scenario(DATA / "USA_Lanker-1_1_T-1.xml", library_path=LIBRARY)
    rings = [Polygon(r) for r in result.mapping["road"]["area"]]
    area = max(rings, key=lambda p: p.area)
    net = read_commonroad(DATA / "USA_Lanker-1_1_T-1.xml").scenario.lanelet_network
    whole = drivable_area(net)[1]
    assert area.area < 0.5 * whole.area
    start = result.mapping["start"]["pose"]
    assert area.buffer(1e-6).contains(body_polygon(start, declared_car()[:2]))
    goal = Polygon(result.mapping["target"]["polygons"][0])
    assert area.buffer(1e-6).contains(goal.intersection(whole))
    assert any("lanelets (those on a way" in n for n in result.notes)
    assert math.isfinite(area.area)


def test_the_dps_road_is_the_network_near_the_route():
    """The road the DP plans on is the network within ROUTE_MARGIN_M of the route's lanelets:
    a lane beside the route, even one not declared adjacent, keeps its part near the route
    (the DP's corridor is as wide as on the whole network there); far lanelets are gone."""
    from shapely.geometry import Point

    from mplib.adapters.commonroad import ROUTE_MARGIN_M, drivable_area

    _, area = drivable_area(_network(), {1, 2})
    edge = WIDTH / 2  # lanelet 1's left edge; lanelet 3 lies beyond it
    assert area.contains(Point(25.0, edge + ROUTE_MARGIN_M - 0.1))
    assert not area.contains(Point(25.0, edge + ROUTE_MARGIN_M + 0.1))
    assert not area.contains(Point(25.0, 100.0)) and not area.contains(Point(75.0, -30.0))
    _, whole = drivable_area(_network())
    assert whole.contains(Point(25.0, 100.0))
