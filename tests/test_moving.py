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
