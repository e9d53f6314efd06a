"""Moving obstacles: where each one is at a time, and how far points are from them then.

A moving obstacle is a shape in its own frame (a polygon, or a disc about a point) carried
along a trajectory of poses [X m, Y m, ψ rad] at times t0, t0 + dt, …, linear between
poses (ψ unwrapped). It exists only over its trajectory's times, as CommonRoad's dynamic
obstacles do: before t0 and after the last pose it occupies nothing.

The planner asks for the clearance of many footprint points, each at its own time (the
time the placed path passes it); :meth:`MovingObstacles.distance` answers all of them at
once, obstacle by obstacle, computing the exact polygon distance only for the points near
enough to matter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from mplib.planning.geometry import CircleObstacle, Obstacles, Polygon, PolygonObstacle

TIME_TOLERANCE_S = 1e-9
"""A query this close to either end of a trajectory counts as inside it [s]."""


@dataclass(frozen=True)
class MovingObstacle:
    """One obstacle on a trajectory.

    Attributes
    ----------
    vertices : ndarray (K, 2)
        A polygon in the obstacle's own frame [m]; for a disc, its centre (1, 2).
    radius : float
        The disc's radius [m]; 0 for a polygon.
    t0, dt : float
        Time of the first pose and between poses [s].
    poses : ndarray (N, 3)
        [X m, Y m, ψ rad], ψ unwrapped.
    """

    vertices: np.ndarray
    radius: float
    t0: float
    dt: float
    poses: np.ndarray

    @property
    def t_end(self) -> float:
        """Time of the last pose [s]."""
        return self.t0 + self.dt * (len(self.poses) - 1)

    @property
    def reach(self) -> float:
        """Distance from the frame's origin to the farthest point of the shape [m]."""
        return float(np.hypot(*self.vertices.T).max()) + self.radius

    def poses_at(self, times: np.ndarray) -> np.ndarray:
        """Poses (M, 3) at times (M,) inside [t0, t_end] [s] (linear between poses)."""
        if len(self.poses) == 1:
            return np.repeat(self.poses, len(times), axis=0)
        s = np.clip((np.asarray(times, float) - self.t0) / self.dt, 0.0, len(self.poses) - 1)
        i = np.minimum(s.astype(np.int64), len(self.poses) - 2)
        f = (s - i)[:, None]
        return self.poses[i] * (1.0 - f) + self.poses[i + 1] * f

    def present(self, times: np.ndarray) -> np.ndarray:
        """Whether the obstacle exists at times (M,) [s]; bool (M,)."""
        times = np.asarray(times, float)
        return ((times >= self.t0 - TIME_TOLERANCE_S)
                & (times <= self.t_end + TIME_TOLERANCE_S))

    def local(self, points: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """Points (M, 2) [m] in the obstacle's frame when it is at poses (M, 3)."""
        d = points - poses[:, :2]
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)

    def signed_distance_local(self, local: np.ndarray) -> np.ndarray:
        """Signed distance [m] of points (M, 2) in the obstacle's frame: negative inside."""
        if self.radius > 0:
            return np.hypot(*(local - self.vertices[0]).T) - self.radius
        return self._polygon.signed_distance(local)

    @cached_property
    def _polygon(self) -> Polygon:
        return Polygon(self.vertices)

    def at(self, t: float):
        """The :mod:`~mplib.planning.geometry` obstacle it is at time t [s], or None."""
        if not bool(self.present(np.array([t]))[0]):
            return None
        pose = self.poses_at(np.array([t]))[0]
        c, s = np.cos(pose[2]), np.sin(pose[2])
        world = self.vertices @ np.array([[c, s], [-s, c]]) + pose[:2]
        if self.radius > 0:
            return CircleObstacle(world[0], self.radius)
        return PolygonObstacle(world)


class MovingObstacles:
    """The moving obstacles of a scenario, queried together."""

    def __init__(self, items: Sequence[MovingObstacle] = ()) -> None:
        self.items: tuple[MovingObstacle, ...] = tuple(items)

    def __len__(self) -> int:
        return len(self.items)

    @property
    def t_end(self) -> float:
        """The last time any of them exists [s] (−∞ without obstacles)."""
        return max((o.t_end for o in self.items), default=-np.inf)

    def distance(self, points: ArrayLike, times: ArrayLike, near: float = np.inf
                 ) -> np.ndarray:
        """Signed distance [m] from points (..., 2) at times (...) [s] to the nearest moving
        obstacle present then: negative inside, ∞ where none is present.

        Exact where it is below ``near`` [m]; beyond, a lower bound that is itself at least
        ``near`` (the distance to the obstacle's enclosing circle), so a clearance test
        against any threshold ≤ ``near`` is exact and cheaper.
        """
        pts = np.asarray(points, float)
        shape = pts.shape[:-1]
        flat = pts.reshape(-1, 2)
        t = np.broadcast_to(np.asarray(times, float), shape).reshape(-1)
        out = np.full(flat.shape[0], np.inf)
        for obstacle in self.items:
            idx = np.flatnonzero(obstacle.present(t))
            if idx.size == 0:
                continue
            poses = obstacle.poses_at(t[idx])
            d = np.hypot(*(flat[idx] - poses[:, :2]).T) - obstacle.reach
            close = np.flatnonzero(d < near)
            if close.size:
                local = obstacle.local(flat[idx[close]], poses[close])
                d[close] = obstacle.signed_distance_local(local)
            out[idx] = np.minimum(out[idx], d)
        return out.reshape(shape)

    def at(self, t: float) -> Obstacles:
        """What they occupy at time t [s], as static obstacles (for pictures and summaries)."""
        return Obstacles(o for o in (item.at(t) for item in self.items) if o is not None)
