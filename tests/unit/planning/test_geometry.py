"""Planar geometry: SE(2) group laws, exact distances against brute force, roads, obstacles."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mplib.planning.geometry import (
    CircleObstacle,
    Footprint,
    Obstacles,
    Polygon,
    PolygonObstacle,
    Polyline,
    Road,
    compose,
    place_path,
    relative,
    wrap_angle,
)

coord = st.floats(-100.0, 100.0, allow_nan=False)
angle = st.floats(-20.0, 20.0, allow_nan=False)
pose = st.tuples(coord, coord, angle).map(np.array)


def _same_pose(p, q, tol=1e-9):
    """Equal positions and headings equal modulo 2π."""
    p, q = np.asarray(p), np.asarray(q)
    assert np.allclose(p[..., :2], q[..., :2], atol=tol)
    assert np.allclose(wrap_angle(p[..., 2] - q[..., 2]), 0.0, atol=tol)


# --------------------------------------------------------------------------- SE(2)


@given(st.floats(-1e3, 1e3, allow_nan=False))
def test_wrap_angle_range_and_congruence(a):
    w = float(wrap_angle(a))
    assert -math.pi < w <= math.pi
    k = (a - w) / (2 * math.pi)
    assert abs(k - round(k)) < 1e-9


def test_wrap_angle_edges():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-1e-20) <= 0.0 and wrap_angle(-1e-20) > -math.pi


@given(pose, pose, pose)
def test_compose_is_a_group_action(p, a, b):
    """(p·a)·b = p·(a·b): applying a then b equals applying the composed displacement."""
    _same_pose(compose(compose(p, a), b), compose(p, compose(np.zeros(3), compose(a, b))), 1e-7)
    _same_pose(compose(p, np.zeros(3)), p)


@given(pose, pose)
def test_relative_inverts_compose(p, d):
    _same_pose(relative(p, compose(p, d)), d, 1e-7)
    _same_pose(compose(p, relative(p, d)), d, 1e-7)


@given(coord, coord, pose)
def test_compose_at_zero_heading_is_plain_addition(x, y, d):
    """The paper's eq. 7a, ξ_g⁺ = ξ_g + Δξ_g, holds at ψ = 0 (and only there)."""
    out = compose([x, y, 0.0], d)
    assert np.allclose(out[:2], [x + d[0], y + d[1]])
    assert out[2] == pytest.approx(float(wrap_angle(d[2])))


def test_compose_rotates_by_the_start_heading():
    # p1 of Table II taken while heading north: the displacement turns with the vehicle.
    out = compose([0.0, 0.0, math.pi / 2], [16.58, 1.61, 0.28])
    assert np.allclose(out, [-1.61, 16.58, math.pi / 2 + 0.28])


def test_vectorised_compose_and_place_path_equal_a_loop():
    rng = np.random.default_rng(0)
    poses = rng.uniform(-10, 10, (7, 3))
    rels = rng.uniform(-10, 10, (7, 3))
    looped = np.array([compose(p, r) for p, r in zip(poses, rels, strict=True)])
    assert np.allclose(compose(poses, rels), looped)
    path = rng.uniform(-5, 5, (11, 3))
    placed = place_path(poses, path)
    assert placed.shape == (7, 11, 3)
    for i, p in enumerate(poses):
        for j, q in enumerate(path):
            _same_pose(placed[i, j], compose(p, q))
    assert place_path(poses[0], path).shape == (11, 3)
    rel = relative(poses[:, None, :], placed)
    assert np.allclose(rel[..., :2], np.broadcast_to(path[..., :2], rel[..., :2].shape))


def test_place_path_keeps_headings_continuous():
    path = np.stack([np.zeros(5), np.zeros(5), np.linspace(0.0, 1.0, 5)], axis=-1)
    placed = place_path([0.0, 0.0, 3.0], path)
    assert np.allclose(placed[:, 2], 3.0 + path[:, 2])  # crosses π without a jump


# --------------------------------------------------------------------------- brute force


def _segment_distance(p, a, b):
    """Scalar point–segment distance."""
    p, a, b = (np.asarray(v, float) for v in (p, a, b))
    d = b - a
    t = min(1.0, max(0.0, float(np.dot(p - a, d) / np.dot(d, d))))
    return float(np.linalg.norm(p - (a + t * d)))


def _winding_number(p, vertices):
    """Brute-force inside test by summing the angles subtended by the edges."""
    total = 0.0
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0), strict=True):
        u, v = a - p, b - p
        total += math.atan2(u[0] * v[1] - u[1] * v[0], float(np.dot(u, v)))
    return round(total / (2 * math.pi)) != 0


@st.composite
def star_polygon(draw):
    """A simple polygon: corners at increasing angles about a centre, random radii."""
    n = draw(st.integers(3, 9))
    gaps = draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n))
    angles = np.cumsum(gaps) / np.sum(gaps) * 2 * math.pi
    radii = np.array(draw(st.lists(st.floats(0.5, 10.0), min_size=n, max_size=n)))
    centre = np.array(draw(st.tuples(st.floats(-20, 20), st.floats(-20, 20))))
    vertices = centre + radii[:, None] * np.stack([np.cos(angles), np.sin(angles)], -1)
    if draw(st.booleans()):
        vertices = vertices[::-1]  # clockwise
    return vertices


points = st.lists(st.tuples(st.floats(-35, 35), st.floats(-35, 35)), min_size=1, max_size=30)


@settings(max_examples=60, deadline=None)
@given(star_polygon(), points)
def test_polygon_queries_match_brute_force(vertices, pts):
    poly = Polygon(vertices)
    pts = np.array(pts)
    dist = poly.boundary_distance(pts)
    edges = list(zip(vertices, np.roll(vertices, -1, axis=0), strict=True))
    brute = np.array([min(_segment_distance(p, a, b) for a, b in edges) for p in pts])
    assert np.allclose(dist, brute, atol=1e-9)
    inside = poly.contains(pts)
    for p, d, ins in zip(pts, dist, inside, strict=True):
        if d > 1e-6:  # on the boundary the answer is undefined
            assert ins == _winding_number(p, vertices)
    assert np.allclose(np.abs(poly.signed_distance(pts)), dist)
    assert np.all((poly.signed_distance(pts) < 0) == (inside & (dist > 0)))


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-20, 20), st.floats(-20, 20)), min_size=2, max_size=6),
    points,
)
def test_polyline_distance_matches_brute_force(vertices, pts):
    v = np.array(vertices)
    if np.any(np.hypot(*np.diff(v, axis=0).T) < 1e-3):
        return
    line = Polyline(v)
    pts = np.array(pts)
    brute = [min(_segment_distance(p, a, b) for a, b in itertools.pairwise(v)) for p in pts]
    assert np.allclose(line.distance(pts), brute, atol=1e-9)
    # Dense sampling of the polyline can only be farther than the exact distance.
    s = np.linspace(0, 1, 2001)[:, None]
    dense = np.concatenate([a + s * (b - a) for a, b in itertools.pairwise(v)])
    sampled = np.min(np.hypot(*(pts[:, None, :] - dense[None]).transpose(2, 0, 1)), axis=1)
    assert np.all(line.distance(pts) <= sampled + 1e-12)
    spacing = np.hypot(*np.diff(v, axis=0).T).max() / 2000
    assert np.allclose(line.distance(pts), sampled, atol=spacing)


def test_geometry_refuses_degenerate_input():
    with pytest.raises(ValueError, match="coincide"):
        Polyline([[0, 0], [0, 0], [1, 1]])
    with pytest.raises(ValueError, match="no area"):
        Polygon([[0, 0], [1, 1], [2, 2]])
    with pytest.raises(ValueError, match="at least 3"):
        Polygon([[0, 0], [1, 1]])


# --------------------------------------------------------------------------- road

CORNER = [(-50.0, 0.0), (30.0, 0.0), (30.0, 60.0)]  # straight east, then a left turn north


def test_corner_corridor_inside_and_outer_corner():
    road = Road.corridor(CORNER, 8.0)
    on = [(0.0, 3.9), (0.0, -3.9), (33.9, 30.0), (26.1, 30.0), (30.0, 0.0), (27.0, 3.0)]
    assert road.inside(on).all()
    # Outside the outer corner: within width/2 of both legs' lines, but 4.95 m from the vertex.
    off = [(33.5, -3.5), (0.0, 4.1), (34.1, 30.0), (30.0, 64.5)]
    assert not road.inside(off).any()
    assert not road.inside([(0.0, 3.0)], margin=1.5).any()
    assert road.inside([(0.0, 2.0)], margin=1.5).all()


def test_lateral_offset_sign_and_projection():
    line = Polyline(CORNER)
    pts = np.array(
        [
            (0.0, 1.0),
            (0.0, -2.0),
            (28.0, 20.0),
            (33.0, 20.0),
            (33.0, -4.0),
            (-60.0, 2.0),
            (30.0, 70.0),
        ]
    )
    proj = line.project(pts)
    # +left of travel: north of the eastward leg, west of the northward leg.
    assert np.allclose(proj.offset, [1.0, -2.0, 2.0, -3.0, -5.0, 2.0, 0.0])
    assert np.allclose(proj.station, [50.0, 50.0, 100.0, 100.0, 80.0, -10.0, 150.0])
    assert np.allclose(proj.heading[:4], [0.0, 0.0, math.pi / 2, math.pi / 2])
    assert np.allclose(Road.corridor(CORNER, 8.0).signed_lateral_offset(pts), proj.offset)


@pytest.mark.parametrize("d", [-2.0, 1.5])
def test_polyline_offset_is_parallel(d):
    """Each offset segment lies on the line at distance d left of its original segment."""
    v = np.array(CORNER)
    w = Polyline(v).offset(d).vertices
    for i in range(len(v) - 1):
        u = (v[i + 1] - v[i]) / np.linalg.norm(v[i + 1] - v[i])
        for k in (i, i + 1):
            rel = w[k] - v[i]
            assert u[0] * rel[1] - u[1] * rel[0] == pytest.approx(d)
    mid = 0.5 * (w[:-1] + w[1:])
    assert np.allclose(Polyline(v).project(mid).offset, d)


def test_lanes_are_numbered_from_the_right():
    road = Road.corridor(CORNER, 8.0, lanes=2)
    assert road.lane_width == 4.0
    assert np.allclose(road.lane_center(0).vertices, [(-50, -2), (32, -2), (32, 60)])
    assert np.allclose(road.lane_center(1).vertices, [(-50, 2), (28, 2), (28, 60)])
    with pytest.raises(ValueError, match="not a lane"):
        road.lane_center(2)
    with pytest.raises(ValueError, match="do not fit"):
        Road.corridor(CORNER, 8.0, lanes=3, lane_width=3.0)


def test_boundary_road_is_the_polygon_between_the_boundaries():
    left = [(-50.0, 4.0), (26.0, 4.0), (26.0, 60.0)]
    right = [(-50.0, -4.0), (34.0, -4.0), (34.0, 60.0)]
    road = Road.from_boundaries(left, right)
    # A square outer corner: (33.5, -3.5) is on this road, unlike on the corridor.
    assert road.inside([(33.5, -3.5), (0.0, 0.0), (30.0, 30.0)]).all()
    assert not road.inside([(0.0, 4.5), (25.0, 10.0), (35.0, 10.0), (-51.0, 0.0)]).any()
    assert not road.inside([(33.5, -3.5)], margin=1.0).any()
    assert road.width == pytest.approx(8.0, rel=0.01)
    assert road.signed_lateral_offset([(0.0, 1.0)]) == pytest.approx([1.0])
    with pytest.raises(ValueError, match="left boundary lies to the right"):
        Road.from_boundaries(right, left)


def test_footprint_on_road():
    road = Road.corridor(CORNER, 8.0)
    fp = Footprint(4.8, 1.9)
    # Circles of radius 1.24 m: 3.0 + 1.24 > 4; across the road 2.0 + 1.6 + 1.24 > 4.
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 2.0, math.pi / 2], [30.0, 30.0, 1.5]])
    assert road.footprint_on_road(poses, fp).tolist() == [True, False, False, True]
    assert road.footprint_on_road(poses[None].repeat(2, 0), fp).shape == (2, 4)


# --------------------------------------------------------------------------- footprint


@settings(max_examples=40, deadline=None)
@given(st.floats(2.0, 6.0), st.floats(1.0, 2.5), st.sampled_from([None, 1, 2, 5]), pose)
def test_footprint_circles_cover_the_rectangle(length, width, n, p):
    fp = Footprint(length, width, n)
    u, v = np.meshgrid(
        np.linspace(-length / 2, length / 2, 41), np.linspace(-width / 2, width / 2, 21)
    )
    body = np.stack([u.ravel(), v.ravel(), np.zeros(u.size)], axis=-1)
    world = compose(p, body)[:, :2]
    centres = fp.circle_centres(p)
    assert centres.shape == (fp.n, 2)
    gap = np.hypot(*(world[:, None, :] - centres[None]).transpose(2, 0, 1)).min(axis=1)
    assert np.all(gap <= fp.radius + 1e-9)


def test_footprint_default_count_and_shapes():
    fp = Footprint(4.8, 1.9)
    assert fp.n == 3 and fp.radius <= 1.9 / math.sqrt(2)
    assert fp.circle_centres(np.zeros((4, 5, 3))).shape == (4, 5, 3, 2)
    with pytest.raises(ValueError):
        Footprint(4.8, 0.0)


# --------------------------------------------------------------------------- obstacles


def test_obstacle_signed_distances():
    circle = CircleObstacle((10.0, 0.0), 2.0)
    assert circle.signed_distance([[10.0, 0.0], [13.0, 0.0]]) == pytest.approx([-2.0, 1.0])
    square = PolygonObstacle([(0, 0), (2, 0), (2, 2), (0, 2)])
    assert square.signed_distance([[1.0, 1.0], [3.0, 1.0], [3.0, 3.0]]) == pytest.approx(
        [-1.0, 1.0, math.sqrt(2)]
    )


def test_obstacle_appear_time_and_distance():
    late = CircleObstacle((50.0, 0.0), 1.0, appear_time=2.0)
    near = PolygonObstacle([(50, -1), (52, -1), (52, 1), (50, 1)], appear_distance=20.0)
    always = CircleObstacle((0.0, 50.0), 1.0)
    obs = Obstacles([late, near, always])
    far_ego = (0.0, 0.0)
    assert obs.active(t=1.0, ego_xy=far_ego).tolist() == [False, False, True]
    assert obs.active(t=2.0, ego_xy=far_ego).tolist() == [True, False, True]
    assert obs.active(t=0.0, ego_xy=(35.0, 0.0)).tolist() == [False, True, True]
    assert obs.active().tolist() == [True, True, True]  # unknown t, ego: assume present
    x = np.array([[50.0, 0.0]])
    only_always = math.hypot(50.0, 50.0) - 1.0
    assert obs.distance(x, t=1.0, ego_xy=far_ego) == pytest.approx([only_always])
    assert obs.distance(x, t=3.0, ego_xy=far_ego) == pytest.approx([-1.0])
    assert obs.distance(x, t=0.0, ego_xy=(35.0, 0.0)) == pytest.approx([0.0])
    assert obs.select([False, False, True]).distance(x) == pytest.approx([only_always])
    assert np.isinf(Obstacles().distance(x)).all()


def test_footprint_collides():
    fp = Footprint(4.8, 1.9)
    obs = Obstacles([CircleObstacle((20.0, 0.0), 1.0, appear_time=1.0)])
    poses = np.array([[17.0, 0.0, 0.0], [10.0, 0.0, 0.0], [20.0, 3.0, 0.0], [20.0, 2.1, 0.0]])
    assert obs.footprint_collides(poses, fp).tolist() == [True, False, False, True]
    assert not obs.footprint_collides(poses, fp, t=0.5).any()
    hits = obs.footprint_collides(poses[None].repeat(3, 0), fp)
    assert hits.shape == (3, 4)
