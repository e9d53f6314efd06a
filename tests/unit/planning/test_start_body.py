"""A declared start is judged with the body rectangle, not its covering circles (issue 21 §3:
no start refused for mplib's own margins)."""

import numpy as np
import pytest

from mplib.planning.actions import Action
from mplib.planning.costs import BODY_COVER_RADIUS_M, CostModel, CostWeights, body_cover
from mplib.planning.fields import NO_OBSTACLE_M, Fields
from mplib.planning.geometry import Footprint

CAR = Footprint(4.508, 1.61)  # the declared BMW 320i; 3 circles of radius 1.10 m
HALF_ROAD_M = 2.0  # a straight road |Y| ≤ 2 m, X in [-50, 50] m


def _model() -> CostModel:
    step = 0.1
    xs, ys = np.arange(-50.0, 50.0 + 1e-9, step), np.arange(-3.0, 3.0 + 1e-9, step)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    data = np.zeros((5, xs.size, ys.size))
    data[0] = np.minimum(HALF_ROAD_M - np.abs(gy), 50.0 - np.abs(gx))  # exact for the strip
    data[1] = NO_OBSTACLE_M
    data[3] = 1.0  # the reference heads along +X
    weights = CostWeights(1.0, 0.0, 1.0, 0.0, 0.1, (1.0, 1.0, 1.0, 1.0))
    return CostModel(Fields(np.array([xs[0], ys[0]]), step, data), weights, 10.0, CAR.offsets,
                     CAR.radius)


def _coast() -> Action:
    t = np.linspace(0.0, 1.0, 11)
    path = np.column_stack([10.0 * t, 0 * t, 0 * t])
    body = np.column_stack([np.full(t.size, 10.0), 0 * t, 0 * t])
    return Action("coast", "coast", "straight", "straight", 1.0, t, path, body,
                  np.zeros((t.size, 2)), 0.0)


def test_the_cover_covers_the_rectangle_and_no_more():
    centres = body_cover(CAR.offsets, CAR.radius, BODY_COVER_RADIUS_M)
    rng = np.random.default_rng(0)
    points = (rng.random((2000, 2)) - 0.5) * [CAR.length, CAR.width]
    nearest = np.hypot(*(points[:, None] - centres[None]).transpose(2, 0, 1)).min(axis=1)
    assert nearest.max() <= BODY_COVER_RADIUS_M + 1e-12  # every point is in a disc
    assert np.all(np.abs(centres) <= [CAR.length / 2, CAR.width / 2])  # centres inside
    assert body_cover(np.array([0.0]), 1.0, 0.1) is None  # one circle: size unknown


@pytest.mark.parametrize("gap_m", [0.05, 0.2, -0.3])
def test_start_margin_is_the_body_rectangles(gap_m):
    """A body ``gap_m`` inside the road edge (negative: beyond it): the margin is the true
    gap to within the disc radius, whatever the circles say."""
    model = _model()
    pose = np.array([0.0, HALF_ROAD_M - CAR.width / 2 - gap_m, 0.0])
    road, obstacle = model.body_margins(pose)
    assert gap_m - BODY_COVER_RADIUS_M - 1e-9 <= float(road) <= gap_m + 1e-9
    assert float(obstacle) > 100.0
    assert bool(model.body_free(pose)) == (gap_m > 0)
    assert not bool(model.pose_free(pose))  # the circles stick out 0.3 m: refused


def test_first_stage_from_a_start_near_the_edge():
    """Regression: the stages from a start 0.05 m inside the road edge were all refused,
    their circles being off the road; judged with the body, the coast along the edge is
    feasible, and from a start beyond the edge still refused."""
    model = _model()
    batch = model.batch([_coast()])
    near = np.array([-10.0, HALF_ROAD_M - CAR.width / 2 - 0.05, 0.0])
    assert not model.price(batch, near)[1][0]
    assert model.price(batch, near, exact_body=True)[1][0]
    beyond = near + np.array([0.0, 0.3, 0.0])
    assert not model.price(batch, beyond, exact_body=True)[1][0]


@pytest.mark.parametrize("gap_m", [0.1, -0.05])
def test_the_body_is_the_declared_cars_with_the_raster_margin_in_the_radius(gap_m):
    """Regression (USA_Peach-1_1): the DP and the planner check the circles with the raster's
    error bound added to their radius (problem.RASTER_MARGIN_M), and the body rectangle was
    rebuilt from that radius: 1.98 m wide instead of 1.61, so a start 0.10 m inside the road
    edge was refused as leaving it by 0.11 m. The rectangle is the declared car's."""
    from mplib.planning.problem import RASTER_MARGIN_M

    plain = _model()
    model = CostModel(plain.fields, plain.w, plain.v_ref, CAR.offsets,
                      CAR.radius + RASTER_MARGIN_M, raster_margin=RASTER_MARGIN_M)
    pose = np.array([0.0, HALF_ROAD_M - CAR.width / 2 - gap_m, 0.0])
    road, _ = model.body_margins(pose)
    assert gap_m - BODY_COVER_RADIUS_M - 1e-9 <= float(road) <= gap_m + 1e-9
    assert bool(model.body_free(pose)) == (gap_m > 0)
