"""Moving obstacles: clearance of points at times, against an independent placement."""

import math

import numpy as np
import pytest

from mplib.planning.geometry import Polygon
from mplib.planning.moving import MovingObstacle, MovingObstacles

RECT = np.array([[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]])


def _car(t0=1.0, dt=0.5) -> MovingObstacle:
    # drives +X at 10 m/s while turning left at 0.2 rad/s
    times = np.arange(9) * dt
    poses = np.c_[10.0 * times, 0.5 * times, 0.2 * times]
    return MovingObstacle(RECT, 0.0, t0, dt, poses)


def _placed(obstacle: MovingObstacle, t: float) -> Polygon:
    """The rectangle at time t, placed by hand (the independent oracle)."""
    s = (t - obstacle.t0) / obstacle.dt
    i = min(int(s), len(obstacle.poses) - 2)
    pose = obstacle.poses[i] + (s - i) * (obstacle.poses[i + 1] - obstacle.poses[i])
    c, n = math.cos(pose[2]), math.sin(pose[2])
    return Polygon([[pose[0] + c * x - n * y, pose[1] + n * x + c * y] for x, y in RECT])


def test_distance_matches_the_placed_polygon_at_each_time():
    car = _car()
    rng = np.random.default_rng(3)
    times = rng.uniform(car.t0, car.t_end, 300)
    points = rng.uniform([-5, -8], [45, 10], (300, 2))
    got = MovingObstacles([car]).distance(points, times)
    want = [_placed(car, t).signed_distance(p[None])[0] for p, t in zip(points, times, strict=True)]
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert (got < 0).any() and (got > 0).any()


def test_absent_before_and_after_its_trajectory():
    car = _car()
    d = MovingObstacles([car]).distance([[0.0, 0.0]] * 3, [car.t0 - 0.1, car.t0, car.t_end + 0.1])
    assert math.isinf(d[0]) and math.isinf(d[2]) and d[1] == pytest.approx(-1.0)


def test_near_gives_exact_values_below_it_and_a_bound_above():
    car = _car()
    other = MovingObstacle(np.array([[0.5, 0.0]]), 1.5, 0.0, 1.0, np.array([[20.0, 5.0, 0.0]]))
    obstacles = MovingObstacles([car, other])
    rng = np.random.default_rng(5)
    times = rng.uniform(1.0, 5.0, (40, 5))
    points = rng.uniform([-5, -15], [50, 15], (40, 5, 2))
    exact = obstacles.distance(points, times)
    cheap = obstacles.distance(points, times, near=3.0)
    assert cheap.shape == (40, 5)
    below = exact < 3.0
    np.testing.assert_array_equal(cheap[below], exact[below])
    assert np.all(cheap[~below] >= 3.0) and np.all(cheap[~below] <= exact[~below] + 1e-12)
    # the disc (one pose: it stands still at its only time, t = 0)
    assert math.isinf(MovingObstacles([other]).distance([20.5, 5.0], 1.0))
    assert MovingObstacles([other]).distance([20.5, 5.0], 0.0) == pytest.approx(-1.5)


def test_at_gives_the_same_shape_as_the_distance():
    car = _car()
    shape = MovingObstacles([car]).at(2.2).items[0]
    p = np.array([[10.0, 1.0], [14.0, 0.0]])
    np.testing.assert_allclose(shape.signed_distance(p),
                               MovingObstacles([car]).distance(p, 2.2), atol=1e-12)
    assert len(MovingObstacles([car]).at(0.5)) == 0


def _random_obstacle(draw, st) -> MovingObstacle:
    """A polygon (star-shaped about its origin, 3–7 corners) or a disc, on a random
    trajectory of 1–12 poses, possibly starting late."""
    n_poses = draw(st.integers(1, 12))
    coords = st.floats(-30.0, 30.0)
    poses = np.array([[draw(coords), draw(coords), draw(st.floats(-4.0, 4.0))]
                      for _ in range(n_poses)])
    t0, dt = draw(st.floats(0.0, 3.0)), draw(st.floats(0.05, 1.0))
    if draw(st.booleans()):
        k = draw(st.integers(3, 7))
        angles = np.sort(np.array([draw(st.floats(0.0, 2 * np.pi)) for _ in range(k)]))
        radii = np.array([draw(st.floats(0.2, 3.0)) for _ in range(k)])
        if np.ptp(angles) < 1e-3:
            angles = angles + np.arange(k)
        vertices = np.c_[radii * np.cos(angles), radii * np.sin(angles)]
        return MovingObstacle(vertices, 0.0, t0, dt, poses)
    centre = np.array([[draw(st.floats(-1.0, 1.0)), draw(st.floats(-1.0, 1.0))]])
    return MovingObstacle(centre, draw(st.floats(0.1, 2.0)), t0, dt, poses)


def test_the_prefilter_never_rules_out_a_pair_the_exact_check_finds_near():
    """may_be_near says False only where every point of the disc, at every time of the
    interval, is ≥ clearance from the obstacle by the exact distance (the time-by-time check
    of the planner, with no prefilter)."""
    hypothesis = pytest.importorskip("hypothesis")
    st = hypothesis.strategies

    @hypothesis.settings(max_examples=300, deadline=None, derandomize=True)
    @hypothesis.given(st.data())
    def check(data):
        obstacle = _random_obstacle(data.draw, st)
        centre = np.array([data.draw(st.floats(-40.0, 40.0)), data.draw(st.floats(-40.0, 40.0))])
        radius = data.draw(st.floats(0.0, 6.0))
        t_from = data.draw(st.floats(-1.0, 12.0))
        t_to = t_from + data.draw(st.floats(0.0, 3.0))
        clearance = data.draw(st.floats(0.0, 3.0))
        near = MovingObstacles([obstacle]).may_be_near(centre, radius, [t_from], [t_to],
                                                       clearance)
        assert near.shape == (1, 1)
        rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
        # points in the disc (its rim included) at times in the interval (its ends included)
        r = radius * np.sqrt(rng.uniform(0.0, 1.0, 400))
        r[:40] = radius
        a = rng.uniform(0.0, 2 * np.pi, 400)
        points = centre + np.c_[r * np.cos(a), r * np.sin(a)]
        times = np.r_[t_from, t_to, rng.uniform(t_from, t_to, 398)]
        exact = MovingObstacles([obstacle], prefilter=False).distance(points, times)
        if not near[0, 0]:
            assert np.all(exact >= clearance)

    check()


def test_the_prefilter_rules_out_far_and_absent_obstacles_only():
    car = _car()  # X from 0 to 40 m over t ∈ [1, 5] s
    obstacles = MovingObstacles([car])
    centres = [[20.0, 0.0], [20.0, 30.0], [20.0, 0.0], [20.0, 0.0]]
    near = obstacles.may_be_near(centres, [1.0] * 4, [2.0, 2.0, 0.0, 5.5], [3.0, 3.0, 0.9, 6.0],
                                 0.5)
    # on its way; 30 m to the side; before it exists; after it is gone
    assert near[:, 0].tolist() == [True, False, False, False]
    assert MovingObstacles([car], prefilter=False).may_be_near(
        centres, [1.0] * 4, [2.0, 2.0, 0.0, 5.5], [3.0, 3.0, 0.9, 6.0], 0.5).all()


def test_only_leaves_the_other_obstacles_out():
    car = _car()
    other = MovingObstacle(np.array([[0.0, 0.0]]), 1.0, 0.0, 1.0, np.array([[20.0, 5.0, 0.0]]))
    obstacles = MovingObstacles([car, other])
    points, times = np.array([[20.0, 5.0], [20.0, 5.0]]), np.array([0.0, 0.0])
    both = obstacles.distance(points, times)
    none = obstacles.distance(points, times, only=np.zeros((2, 2), bool))
    car_only = obstacles.distance(points, times, only=[True, False])
    assert both.tolist() == [-1.0, -1.0] and np.isinf(none).all() and np.isinf(car_only).all()


def test_a_rectangle_gives_the_polygon_distance():
    """The closed form for axis-aligned rectangles (CommonRoad's cars) against the general
    polygon distance, inside, outside and at the corners' diagonals; other shapes keep the
    general one."""
    rng = np.random.default_rng(9)
    points = np.r_[rng.uniform(-6.0, 6.0, (2000, 2)), [[2.0, 1.0], [3.0, 2.0], [0.0, 0.0]]]
    shifted = np.add(RECT[::-1], [0.7, -0.3])  # clockwise, off the origin
    thin = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 0.5], [0.0, 0.5]])
    for corners in (RECT, shifted, thin):
        obstacle = MovingObstacle(corners, 0.0, 0.0, 1.0, np.zeros((1, 3)))
        assert obstacle._box is not None
        np.testing.assert_allclose(obstacle.signed_distance_local(points),
                                   Polygon(corners).signed_distance(points), atol=1e-12)
    kite = MovingObstacle(np.array([[2.0, 0.0], [0.0, 1.0], [-2.0, 0.0], [0.0, -1.0]]), 0.0,
                          0.0, 1.0, np.zeros((1, 3)))
    assert kite._box is None


def test_body_distance_is_shapelys_where_apart_and_not_positive_where_they_overlap():
    """The rectangle-to-obstacle distance the search falls back on where the covering
    circles find a car too close, against shapely on random rectangles, discs and poses."""
    shapely = pytest.importorskip("shapely")
    rng = np.random.default_rng(7)
    car, disc = _car(t0=0.0), MovingObstacle(np.array([[0.3, -0.2]]), 0.8, 0.0, 0.5,
                                             np.c_[np.arange(9.0), np.zeros(9), np.zeros(9)])
    obstacles = MovingObstacles([car, disc])
    half, centre_x = (2.25, 0.8), 0.3
    poses = np.c_[rng.uniform(-4, 44, 400), rng.uniform(-6, 8, 400), rng.uniform(-3, 3, 400)]
    times = rng.uniform(0.0, car.t_end, 400)
    got = obstacles.body_distance(poses, times, half, centre_x)
    corners = [(centre_x + a * half[0], b * half[1]) for a, b in ((1, 1), (1, -1), (-1, -1),
                                                                  (-1, 1))]
    for (x, y, psi), t, d in zip(poses, times, got, strict=True):
        body = shapely.Polygon([(x + math.cos(psi) * u - math.sin(psi) * v,
                                 y + math.sin(psi) * u + math.cos(psi) * v) for u, v in corners])
        shapes = [shapely.Polygon(o.polygon.vertices) if hasattr(o, "polygon")
                  else shapely.Point(*o.centre).buffer(o.radius, 256)
                  for o in obstacles.at(t).items]
        want = min(body.distance(s) for s in shapes)
        if want > 0:
            assert d == pytest.approx(want, abs=2e-3)  # the disc's polygon: 256 sides
        else:
            assert d <= 1e-9
    assert (got < 0).any() and (got > 1).any() and ((got > 0) & (got < 1)).any()


def test_body_distance_leaves_other_polygons_to_the_caller():
    triangle = MovingObstacle(np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]]), 0.0, 0.0, 1.0,
                              np.array([[10.0, 0.0, 0.0]]))
    d = MovingObstacles([triangle]).body_distance([[0.0, 0.0, 0.0]], [0.0], (2.0, 1.0))
    assert d[0] == -np.inf


def test_a_pad_is_taken_off_every_distance_to_its_obstacle_and_nothing_else():
    """``padded``: each obstacle's distances (points, rectangles) less its own pad; the
    prefilter stays conservative for the padded distances."""
    rng = np.random.default_rng(3)
    t = np.arange(11) * 0.5
    a = MovingObstacle(np.array([[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]), 0.0,
                       0.0, 0.5, np.c_[5.0 * t, 0 * t, 0 * t])
    b = MovingObstacle(np.array([[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]), 0.0,
                       0.0, 0.5, np.c_[30.0 - 3.0 * t, 4.0 + 0 * t, 0 * t])
    plain, pads = MovingObstacles([a, b]), np.array([0.3, 0.05])
    padded = plain.padded(pads)
    points = rng.uniform([-5.0, -3.0], [35.0, 7.0], (200, 2))
    times = rng.uniform(0.0, 5.0, 200)
    want = np.minimum(MovingObstacles([a]).distance(points, times) - pads[0],
                      MovingObstacles([b]).distance(points, times) - pads[1])
    np.testing.assert_allclose(padded.distance(points, times), want)
    np.testing.assert_allclose(padded.distance(points, times, near=1.0)[want < 1.0],
                               want[want < 1.0])
    poses = np.c_[points, rng.uniform(-0.5, 0.5, 200)]
    want = np.minimum(MovingObstacles([a]).body_distance(poses, times, (2.0, 0.8)) - pads[0],
                      MovingObstacles([b]).body_distance(poses, times, (2.0, 0.8)) - pads[1])
    np.testing.assert_allclose(padded.body_distance(poses, times, (2.0, 0.8)), want)
    near = padded.may_be_near(points, np.full(200, 0.5), times - 0.1, times + 0.1, 0.5)
    for k, obstacle in enumerate((a, b)):
        exact = MovingObstacles([obstacle], prefilter=False)
        for dt in (-0.1, 0.0, 0.1):
            close = exact.distance(points, times + dt) - pads[k] < 1.0 - 1e-9
            assert np.all(near[close, k])
    np.testing.assert_allclose(plain.speeds(), [5.0, 3.0])
