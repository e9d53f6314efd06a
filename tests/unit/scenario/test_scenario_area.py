"""The scenario-format additions for imported scenarios: an area road (rings, even-odd rule),
target polygons and recorded time/speed intervals, moving obstacles with trajectories."""

import numpy as np
import pytest

from mplib.config import from_mapping
from mplib.errors import ConfigError
from mplib.planning.geometry import Region, Road, target_set_contains
from mplib.scenario.schema import ObstacleConfig, RoadConfig, Scenario, TargetConfig

SQUARE = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
HOLE = [[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]]


def test_region_is_the_even_odd_union_of_its_rings():
    region = Region([SQUARE, HOLE])
    assert region.area == pytest.approx(96.0)
    assert region.contains([[1.0, 1.0], [5.0, 5.0], [11.0, 1.0]]).tolist() == [True, False,
                                                                               False]
    # signed distance: to the nearest edge of any ring, negative inside
    assert region.signed_distance([[3.0, 5.0]]) == pytest.approx([-1.0])
    assert region.signed_distance([[5.0, 5.0]]) == pytest.approx([1.0])


def _square(x, y, side):
    return [[x, y], [x + side, y], [x + side, y + side], [x, y + side]]


def test_region_depths_equal_the_all_pairs_count_with_one_test_per_ring(monkeypatch):
    """Issue 18 §9: the ring depths were an all-pairs test (1,476 lanelets took 310 s). The
    bounding-box prefilter gives the all-pairs answer with one vectorised test per ring: on
    islands in holes in squares, random squares across them, and corners on other rings'
    edges and boxes."""
    from mplib.planning import geometry

    rng = np.random.default_rng(18)
    rings = []
    for i in range(6):
        for j in range(6):
            x, y = 5.0 * i, 5.0 * j
            rings += [_square(x, y, 4.0), _square(x + 1, y + 1, 2.0), _square(x + 1.5, y + 1.5,
                                                                              1.0)]
            rings.append(_square(x + 4.0, y + 1.0, 0.5))  # first corner on the right edge
    for x, y, side in rng.uniform([0, 0, 0.3], [30, 30, 3.0], (60, 3)):
        rings.append(_square(x, y, side))
    region = Region(rings)
    all_pairs = [sum(bool(o.contains(r.vertices[0])) for o in region.rings if o is not r)
                 for r in region.rings]
    calls = []
    contains = geometry.Polygon.contains
    monkeypatch.setattr(geometry.Polygon, "contains",
                        lambda self, points: calls.append(len(points)) or contains(self, points))
    depths = region._depths()
    assert depths.tolist() == all_pairs
    assert max(all_pairs) >= 3  # the test has depth to get right
    assert len(calls) <= len(rings)  # all pairs: len(rings) * (len(rings) - 1)
    assert sum(calls) < 10 * len(rings)  # corners tested: those in a box, not all


def test_an_area_road_measures_the_margin_to_holes_and_outer_edges():
    road = Road.from_area([SQUARE, HOLE], [[0.0, 1.0], [10.0, 1.0]], lane_width=2.0)
    assert road.inside([[1.0, 1.0]], margin=0.5).tolist() == [True]
    assert road.inside([[1.0, 1.0]], margin=1.5).tolist() == [False]
    assert road.inside([[3.5, 5.0]], margin=1.0).tolist() == [False]  # 0.5 m from the hole
    assert road.width == pytest.approx(9.6)  # area 96 m² / centre line 10 m


@pytest.mark.parametrize(("road", "words"), [
    ({"area": [SQUARE]}, "centerline: missing required key"),
    ({"area": [SQUARE], "centerline": [[0, 1], [9, 1]], "width": 3.0}, "more than one"),
    ({"area": [[[0, 0], [1, 0]]], "centerline": [[0, 1], [9, 1]]}, "area[0]"),
    ({"area": [SQUARE, SQUARE], "centerline": [[0, 1], [9, 1]]}, "no area"),
])
def test_bad_area_roads_are_refused_naming_the_key(road, words):
    with pytest.raises(ConfigError, match=None) as info:
        from_mapping(RoadConfig, road, "s.yaml: road:")
    assert words in str(info.value)


def test_target_polygons_refine_the_box_and_time_speed_are_only_recorded():
    target = TargetConfig(x=[0.0, 10.0], y=[0.0, 10.0], polygons=[HOLE], time=[1.0, 2.0],
                          speed=[0.0, 5.0])
    poses = np.array([[5.0, 5.0, 0.0], [1.0, 1.0, 0.0]])
    inside = target_set_contains(target.x, target.y, None, target.polygons, poses)
    assert inside.tolist() == [True, False]
    with pytest.raises(ValueError, match="time"):
        TargetConfig(x=[0.0, 1.0], y=[0.0, 1.0], time=[2.0, 1.0])


def test_a_moving_obstacle_is_its_shape_at_the_interpolated_pose_and_absent_outside():
    cfg = from_mapping(ObstacleConfig, {
        "kind": "polygon", "vertices": [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]],
        "trajectory": {"t0": 1.0, "dt": 0.5, "poses": [[0.0, 0.0, 0.0], [5.0, 0.0, np.pi / 2]]},
    }, "s.yaml: obstacles[0]:")
    assert cfg.moving
    assert cfg.occupancy(0.9) is None and cfg.occupancy(1.6) is None
    end = cfg.occupancy(1.5).polygon.vertices
    assert end.mean(axis=0) == pytest.approx([5.0, 0.0])
    assert np.ptp(end[:, 1]) == pytest.approx(4.0)  # turned by 90°: the length along Y
    mid = cfg.occupancy(1.25).polygon.vertices.mean(axis=0)
    assert mid == pytest.approx([2.5, 0.0])


def test_a_moving_obstacle_takes_no_appearance_trigger():
    with pytest.raises(ConfigError, match="trajectory"):
        from_mapping(ObstacleConfig, {"kind": "circle", "center": [0.0, 0.0], "radius": 1.0,
                                      "appear_time": 1.0,
                                      "trajectory": {"t0": 0.0, "dt": 0.1,
                                                     "poses": [[0.0, 0.0, 0.0]]}}, "o:")


def test_a_scenario_with_an_area_road_and_moving_obstacles_validates():
    scen = from_mapping(Scenario, {
        "name": "area", "vehicle": "paper_car", "mu": 0.9,
        "road": {"area": [SQUARE, HOLE], "centerline": [[0.0, 1.0], [10.0, 1.0]]},
        "start": {"pose": [1.0, 1.0, 0.0], "trim": "straight"},
        "obstacles": [{"kind": "circle", "center": [0.0, 0.0], "radius": 0.5,
                       "trajectory": {"t0": 0.0, "dt": 0.1, "poses": [[8.0, 8.0, 0.0]]}}],
        "target": {"x": [7.0, 9.0], "y": [7.0, 9.0]},
        "grid": {"x": [0.0, 10.0, 1.0], "y": [0.0, 10.0, 1.0]},
    }, "s.yaml:")
    assert len(scen.world.obstacles) == 0  # the planner takes no moving obstacle today
    assert scen.obstacles[0].occupancy(0.0).signed_distance([8.0, 8.0]) < 0
