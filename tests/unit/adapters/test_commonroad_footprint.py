"""The import's covering circles (mplib.adapters.commonroad.footprint_circles): chosen from
the road, so that they fit a narrow lane, on synthetic CommonRoad files written with
commonroad-io."""

import math

import numpy as np
import pytest

pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad] (commonroad-io)")

from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
from commonroad.common.util import Interval
from commonroad.geometry.shape import Rectangle
from commonroad.planning.goal import GoalRegion
from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
from commonroad.scenario.lanelet import Lanelet
from commonroad.scenario.scenario import Scenario, ScenarioID, Tag
from commonroad.scenario.state import CustomState, InitialState
from shapely.geometry import Point, Polygon

from mplib.adapters.commonroad import declared_car, import_scenario
from mplib.planning.geometry import Footprint
from mplib.planning.problem import RASTER_MARGIN_M

ARC_RADIUS_M = 40.0
"""Centre-line radius of the synthetic lane: a curve, so that its cross-sections are not
along a grid axis."""
ARC_ANGLE_RAD = 1.5


def _arc(radius: float) -> np.ndarray:
    a = np.linspace(0.0, ARC_ANGLE_RAD, 60)
    return np.column_stack([radius * np.sin(a), ARC_RADIUS_M - radius * np.cos(a)])


def write_single_lane(path, width: float):
    """A CommonRoad file of one curved lane ``width`` [m] wide (a left turn of radius
    40 m over 1.5 rad), no obstacles; the start on its centre line 5 m in, the goal a
    rectangle on it near its end. Returns the path and the lane's polygon."""
    scenario = Scenario(0.1, ScenarioID(country_id="ZAM", map_name="Narrow", map_id=1,
                                        configuration_id=1, obstacle_behavior="T",
                                        prediction_id=1),
                        author="mplib tests", affiliation="mplib", source="synthetic",
                        tags={Tag.SIMULATED, Tag.SINGLE_LANE})
    left, centre, right = (_arc(ARC_RADIUS_M - d) for d in (width / 2, 0.0, -width / 2))
    lane = Lanelet(left, centre, right, 1)
    scenario.add_objects([lane])
    a_start, a_goal = 5.0 / ARC_RADIUS_M, ARC_ANGLE_RAD - 8.0 / ARC_RADIUS_M
    at = lambda a: np.array([ARC_RADIUS_M * math.sin(a),  # noqa: E731
                             ARC_RADIUS_M * (1 - math.cos(a))])
    goal = CustomState(time_step=Interval(0, 100),
                       position=Rectangle(6.0, width - 0.5, at(a_goal), a_goal))
    problems = PlanningProblemSet([PlanningProblem(
        1, InitialState(time_step=0, position=at(a_start), orientation=a_start, velocity=8.0,
                        acceleration=0.0, yaw_rate=0.0, slip_angle=0.0), GoalRegion([goal]))])
    CommonRoadFileWriter(scenario, problems, author="mplib tests", affiliation="mplib",
                         source="synthetic").write_to_file(str(path),
                                                           OverwriteExistingFile.ALWAYS)
    return path, Polygon(lane.polygon.vertices)


def _worst_clearance(fp: Footprint, lane: Polygon, heading_error: float) -> float:
    """The least distance [m] from a covering circle, checked with the DP's raster margin,
    to the lane's edge, over cars on the lane's centre line turned ±``heading_error`` [rad]
    off it (negative: a circle leaves the lane); measured with shapely."""
    a = np.linspace(0.3, ARC_ANGLE_RAD - 0.3, 25)
    worst = math.inf
    for sign in (-1.0, 1.0):
        poses = np.column_stack([ARC_RADIUS_M * np.sin(a), ARC_RADIUS_M * (1 - np.cos(a)),
                                 a + sign * heading_error])
        for c in fp.circle_centres(poses).reshape(-1, 2):
            inside = lane.boundary.distance(Point(c)) if lane.contains(Point(c)) else 0.0
            worst = min(worst, inside - fp.radius - RASTER_MARGIN_M)
    return worst


def test_a_narrow_lane_gets_the_fewest_circles_that_fit_it(tmp_path):
    """A 2.5 m lane (urban maps have many): the default 3 circles of the declared
    4.508 x 1.61 m car, 2.20 m across plus the margins, leave it when the car is half a
    heading step (5°) off the lane; the import picks more, the fewest that stay inside it
    with the stated clearance (measured with shapely, not the import's own arithmetic),
    and says so in its notes."""
    path, lane = write_single_lane(tmp_path / "narrow.xml", 2.5)
    result = import_scenario(path)
    n = result.mapping["footprint"]["n"]
    length, width, _ = declared_car()
    assert n > math.ceil(length / width)
    half_step = math.radians(result.mapping["grid"]["psi_step_deg"] / 2)
    assert _worst_clearance(Footprint(length, width, n), lane, half_step) >= 0
    assert _worst_clearance(Footprint(length, width, n - 1), lane, half_step) < 0
    note = next(t for t in result.notes if "covering circles" in t)
    assert "2.50 m wide" in note and f": {n} circles" in note
    assert f"# note: {note}\n" in result.text


def test_a_wide_lane_keeps_the_default_circles_and_says_nothing(tmp_path):
    """On a 3.5 m lane the default circles fit: no ``n`` is written and no note, so the
    scenario file is what it was before the import chose circles."""
    path, lane = write_single_lane(tmp_path / "wide.xml", 3.5)
    result = import_scenario(path)
    assert "n" not in result.mapping["footprint"]
    assert not any("covering circles" in t for t in result.notes)
    length, width, _ = declared_car()
    assert _worst_clearance(Footprint(length, width), lane, math.radians(5.0)) >= 0


def test_a_lane_narrower_than_the_car_is_said_and_keeps_the_default(tmp_path):
    """A 1.8 m lane is narrower than the 1.61 m car plus the DP's margins on both sides:
    no number of circles fits, the import says so and keeps the default circles (more
    would only cost time)."""
    path, _ = write_single_lane(tmp_path / "too_narrow.xml", 1.8)
    result = import_scenario(path)
    assert "n" not in result.mapping["footprint"]
    assert any("narrower than the car plus the margins" in t for t in result.notes)


@pytest.mark.parametrize("n", [1, 3, 5, 8])
def test_lateral_reach_is_the_circles_furthest_point_sideways(n):
    """Footprint.lateral_reach against the circles themselves: the largest |y| over the
    circles of a car turned by the angle, found by sampling each circle's rim."""
    fp, angle = Footprint(4.508, 1.61, n), math.radians(5.0)
    rim = np.linspace(0, 2 * math.pi, 3601)
    centres_y = fp.offsets * math.sin(angle)
    sampled = np.max(np.abs(centres_y[:, None] + fp.radius * np.sin(rim)))
    assert fp.lateral_reach(angle) == pytest.approx(sampled, abs=1e-6)
    assert fp.lateral_reach(0.0) == pytest.approx(fp.radius)


@pytest.mark.parametrize("radius", [3.0, 30.0, 1e6])
def test_lateral_reach_on_a_curve_is_the_distance_off_the_arc(radius):
    """On a centre line of radius R, with the CoG on it and the body turned 5° outwards:
    the largest distance of a circle's rim from the arc, found from the circle centres'
    distances to the arc's centre, equals lateral_reach(5°, 1/R) (and tends to the
    straight value as R grows)."""
    fp, angle = Footprint(4.508, 1.61, 5), math.radians(5.0)
    # CoG at the origin heading along +x, the arc's centre at (0, R) (a left turn); turned
    # outwards is a turn to the right
    centres = np.column_stack([fp.offsets * math.cos(-angle), fp.offsets * math.sin(-angle)])
    off_arc = np.hypot(centres[:, 0], centres[:, 1] - radius) - radius
    assert fp.lateral_reach(angle, 1 / radius) == pytest.approx(off_arc.max() + fp.radius,
                                                                abs=1e-6)
    assert fp.lateral_reach(angle, 1 / radius) >= fp.lateral_reach(angle) - 1e-9
