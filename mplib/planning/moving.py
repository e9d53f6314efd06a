"""Moving obstacles: where each one is at a time, and how far points are from them then.

A moving obstacle is a shape in its own frame (a polygon, or a disc about a point) carried
along a trajectory of poses [X m, Y m, ψ rad] at times t0, t0 + dt, …, linear between
poses (ψ unwrapped). It exists only over its trajectory's times, as CommonRoad's dynamic
obstacles do: before t0 and after the last pose it occupies nothing.

The planner asks for the clearance of many footprint points, each at its own time (the
time the placed path passes it); :meth:`MovingObstacles.distance` answers all of them at
once, obstacle by obstacle, computing the exact polygon distance only for the points near
enough to matter. :meth:`MovingObstacles.may_be_near` first rules out, for whole spans of
points (discs over time intervals), the obstacles they provably stay clear of: the exact
check then looks only at the (span, obstacle) pairs that may touch.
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
_PREFILTER_SLACK_M = 1e-6
"""What :meth:`MovingObstacles.may_be_near` adds to the clearance against rounding [m]."""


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

    def signed_distance_local(self, local: np.ndarray) -> np.ndarray:
        """Signed distance [m] of points (M, 2) in the obstacle's frame: negative inside."""
        if self.radius > 0:
            return np.hypot(*(local - self.vertices[0]).T) - self.radius
        if self._box is not None:  # a CommonRoad car: the rectangle's closed form
            centre, half = self._box
            q = np.abs(local - centre) - half
            return np.hypot(*np.maximum(q, 0.0).T) + np.minimum(q.max(axis=1), 0.0)
        return self._polygon.signed_distance(local)

    @cached_property
    def _polygon(self) -> Polygon:
        return Polygon(self.vertices)

    @cached_property
    def _box(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Centre and half sides [m] if the polygon is a rectangle with sides along the
        frame's axes (its corners take two X and two Y values, each corner one pair), else
        None."""
        v = self.vertices
        xs, ys = np.unique(v[:, 0]), np.unique(v[:, 1])
        corners = {(float(x), float(y)) for x, y in v}
        if len(v) != 4 or xs.size != 2 or ys.size != 2 or len(corners) != 4:
            return None
        return np.array([xs.mean(), ys.mean()]), 0.5 * np.array([np.ptp(xs), np.ptp(ys)])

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
    """The moving obstacles of a scenario, queried together.

    ``prefilter=False`` makes :meth:`may_be_near` rule nothing out: every point is checked
    against every obstacle (the reference the prefilter is tested and measured against).
    ``pad`` (O,) [m]: a clearance of each obstacle's own, taken off every distance to it
    (:meth:`padded`; default 0).
    """

    def __init__(self, items: Sequence[MovingObstacle] = (), prefilter: bool = True,
                 pad: ArrayLike | None = None) -> None:
        self.items: tuple[MovingObstacle, ...] = tuple(items)
        self.prefilter = prefilter
        self.pad = (np.zeros(len(self.items)) if pad is None
                    else np.broadcast_to(np.asarray(pad, float), (len(self.items),)).copy())

    def padded(self, pad: ArrayLike) -> MovingObstacles:
        """The same obstacles with each one's distances less ``pad`` (O,) [m] (added to
        what they have): as if each were that much larger."""
        return MovingObstacles(self.items, self.prefilter, self.pad + np.asarray(pad, float))

    def speeds(self) -> np.ndarray:
        """Each obstacle's largest speed of a point of its shape [m/s] (O,): its reference
        point's translational speed plus |ψ̇|·reach, over its trajectory's steps (0 for a
        single pose)."""
        out = np.zeros(len(self.items))
        for k, o in enumerate(self.items):
            if len(o.poses) > 1:
                d = np.diff(o.poses, axis=0)
                out[k] = float((np.hypot(d[:, 0], d[:, 1]) + np.abs(d[:, 2]) * o.reach).max()
                               ) / o.dt
        return out

    def __len__(self) -> int:
        return len(self.items)

    @property
    def t_end(self) -> float:
        """The last time any of them exists [s] (−∞ without obstacles)."""
        return max((o.t_end for o in self.items), default=-np.inf)

    def may_be_near(self, centres: ArrayLike, radii: ArrayLike, t_from: ArrayLike,
                    t_to: ArrayLike, clearance: float) -> np.ndarray:
        """Which obstacles each span of points may come within ``clearance`` [m] of.

        Span a is any set of points inside the disc ``centres[a]`` (A, 2), ``radii[a]`` (A,)
        [m] at times inside [``t_from[a]``, ``t_to[a]``] (A,) [s]. Returns bool (A, O),
        False only where, at every such time the obstacle is present, its shape is at least
        ``clearance`` from the whole disc (its reference point lies in the bounding box of
        the poses it moves between then, and its shape within ``reach`` of that point), or
        where it is never present then.
        Conservative: a pair it rules out has every distance ≥ ``clearance`` (plus 1 µm
        against rounding).
        """
        c = np.asarray(centres, float).reshape(-1, 2)[:, None]  # (A, 1, 2)
        r = np.asarray(radii, float).reshape(-1, 1)
        t_from = np.asarray(t_from, float).reshape(-1, 1)
        t_to = np.asarray(t_to, float).reshape(-1, 1)
        if not self.prefilter or not self.items:
            return np.ones((c.shape[0], len(self.items)), bool)
        t0, dt, t_end, last, reach, lo, hi = self._sweep
        present = (t_to >= t0 - TIME_TOLERANCE_S) & (t_from <= t_end + TIME_TOLERANCE_S)
        # the poses poses_at interpolates between at the interval's times: from the one at
        # or before its start to the one after its end
        first = np.clip(np.floor((t_from - t0) / dt), 0, last).astype(np.int64)  # (A, O)
        end = np.maximum(np.clip(np.floor((t_to - t0) / dt) + 1, 0, last).astype(np.int64),
                         first)
        level = np.floor(np.log2(end - first + 1)).astype(np.int64)
        other = end - (1 << level) + 1
        k = np.arange(len(self.items))
        box_lo = np.minimum(lo[level, k, first], lo[level, k, other])  # (A, O, 2)
        box_hi = np.maximum(hi[level, k, first], hi[level, k, other])
        gap = np.hypot(*np.maximum(np.maximum(box_lo - c, c - box_hi), 0.0).transpose(2, 0, 1))
        return present & (gap - r - reach - self.pad < clearance + _PREFILTER_SLACK_M)

    @cached_property
    def _sweep(self) -> tuple:
        """The obstacles side by side for :meth:`may_be_near`: t0, dt, t_end [s], index of
        the last pose, reach [m] (O,) each, and the sparse tables of their positions'
        bounding boxes (L, O, N, 2): level j, row i holds the least (greatest) X, Y [m] of
        poses i … i + 2^j − 1, each obstacle's rows and levels padded by repeating its
        last (never read: the rows read stay within its poses)."""
        levels = max(int(np.log2(len(o.poses))) + 1 for o in self.items)
        rows = max(len(o.poses) for o in self.items)

        def table(reduce):
            out = np.empty((levels, len(self.items), rows, 2))
            for k, o in enumerate(self.items):
                level = o.poses[:, :2]
                width = 1
                for j in range(levels):
                    out[j, k, :len(level)], out[j, k, len(level):] = level, level[-1]
                    if 2 * width <= len(level):
                        level = np.r_[reduce(level[:-width], level[width:]), level[-width:]]
                        width *= 2
            return out

        return (np.array([o.t0 for o in self.items]), np.array([o.dt for o in self.items]),
                np.array([o.t_end for o in self.items]),
                np.array([len(o.poses) - 1 for o in self.items]),
                np.array([o.reach for o in self.items]), table(np.minimum), table(np.maximum))

    def distance(self, points: ArrayLike, times: ArrayLike, near: float = np.inf,
                 only: ArrayLike | None = None) -> np.ndarray:
        """Signed distance [m] from points (..., 2) at times (...) [s] to the nearest moving
        obstacle present then: negative inside, ∞ where none is present.

        Exact where it is below ``near`` [m]; beyond, a lower bound that is itself at least
        ``near`` (the distance to the obstacle's enclosing circle), so a clearance test
        against any threshold ≤ ``near`` is exact and cheaper. ``only`` (..., O) bool: the
        obstacles to look at for each point (e.g. :meth:`may_be_near`'s); the others are
        left out of its minimum.
        """
        pts = np.asarray(points, float)
        shape = pts.shape[:-1]
        flat = pts.reshape(-1, 2)
        t = np.broadcast_to(np.asarray(times, float), shape).reshape(-1)
        out = np.full(flat.shape[0], np.inf)
        if not self.items:
            return out.reshape(shape)
        reach = self._sweep[4]
        point, k, poses = self._pairs(t, shape, only)
        if point.size == 0:
            return out.reshape(shape)
        rel = flat[point] - poses[:, :2]
        pad = self.pad[k]
        d = np.hypot(*rel.T) - reach[k]
        close = np.flatnonzero(d - pad < near)
        if close.size:
            c, n = np.cos(poses[close, 2]), np.sin(poses[close, 2])
            local = np.stack([c * rel[close, 0] + n * rel[close, 1],
                              -n * rel[close, 0] + c * rel[close, 1]], axis=1)
            for j in np.unique(k[close]):
                mine = k[close] == j
                d[close[mine]] = self.items[j].signed_distance_local(local[mine])
        np.minimum.at(out, point, d - pad)
        return out.reshape(shape)

    def _pairs(self, t: np.ndarray, shape: tuple, only: ArrayLike | None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every (query, obstacle) pair asked for (``only``) whose obstacle is present at the
        query's time t (M,) [s]: the query and obstacle indices, and the obstacle's pose
        then (as :meth:`MovingObstacle.poses_at` interpolates it; a single pose: f = 0)."""
        t0, dt, t_end, last = self._sweep[:4]
        pair = ((t[:, None] >= t0 - TIME_TOLERANCE_S) & (t[:, None] <= t_end + TIME_TOLERANCE_S))
        if only is not None:
            pair &= np.broadcast_to(only, (*shape, len(self.items))).reshape(pair.shape)
        point, k = np.nonzero(pair)
        s = np.clip((t[point] - t0[k]) / dt[k], 0.0, last[k])
        i = np.maximum(np.minimum(s.astype(np.int64), last[k] - 1), 0)
        f = (s - i)[:, None]
        return point, k, self._poses[k, i] * (1.0 - f) + self._poses[k, i + 1] * f

    def body_distance(self, poses: ArrayLike, times: ArrayLike, half: tuple[float, float],
                      centre_x: float = 0.0, only: ArrayLike | None = None) -> np.ndarray:
        """Distance [m] from a rectangle at each pose (M, 3) [X m, Y m, ψ rad] and time (M,)
        [s] to the nearest moving obstacle present then (∞ where none is): exact where they
        are apart, ≤ 0 where they overlap.

        The rectangle has half sides ``half`` = (along, across) [m] and its centre
        ``centre_x`` [m] ahead of the pose along its x axis (a car's body about its CoG).
        Against a rectangle (a CommonRoad car) the two are apart iff one of the four side
        directions separates their projections, and then their distance is the least
        distance of a corner of either to the other (convex shapes); against a disc, the
        distance from its centre to the rectangle minus its radius. Against any other
        polygon it returns −∞ (this test does not judge it: a caller keeps its own verdict).
        ``only`` (M, O) bool: the obstacles to look at for each pose."""
        poses = np.asarray(poses, float).reshape(-1, 3)
        t = np.broadcast_to(np.asarray(times, float), poses.shape[:1])
        out = np.full(poses.shape[0], np.inf)
        if not self.items or poses.shape[0] == 0:
            return out
        point, k, other = self._pairs(t, poses.shape[:1], only)
        if point.size == 0:
            return out
        mine = poses[point]
        cos, sin = np.cos(mine[:, 2]), np.sin(mine[:, 2])
        centre = mine[:, :2] + centre_x * np.c_[cos, sin]
        axes = np.stack([np.c_[cos, sin], np.c_[-sin, cos]], axis=1)  # (P, 2, 2): rows u, v
        half_a = np.asarray(half, float)
        d = np.full(point.size, -np.inf)
        shapes = self._shapes
        for j in np.unique(k):
            sel = np.flatnonzero(k == j)
            kind, shape_centre, shape_half = shapes[j]
            if kind == "polygon":
                continue
            oc, on = np.cos(other[sel, 2]), np.sin(other[sel, 2])
            o_axes = np.stack([np.c_[oc, on], np.c_[-on, oc]], axis=1)
            o_centre = other[sel, :2] + np.einsum("pij,i->pj", o_axes, shape_centre)
            rel = o_centre - centre[sel]
            if kind == "disc":  # the disc's centre in the rectangle's frame
                local = np.einsum("pij,pj->pi", axes[sel], rel)
                d[sel] = _box_distance(local, half_a) - shape_half[0]
                continue
            d[sel] = _boxes_distance(rel, axes[sel], half_a, o_axes, shape_half)
        np.minimum.at(out, point, d - self.pad[k])
        return out

    @cached_property
    def _shapes(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Each obstacle's shape for :meth:`body_distance`: ("box", centre, half sides),
        ("disc", centre, (radius,)) or ("polygon", ...) in its own frame [m]."""
        out = []
        for o in self.items:
            if o.radius > 0:
                out.append(("disc", o.vertices[0], np.array([o.radius])))
            elif o._box is not None:
                out.append(("box", *o._box))
            else:
                out.append(("polygon", np.zeros(2), np.zeros(2)))
        return out

    @cached_property
    def _poses(self) -> np.ndarray:
        """Every obstacle's poses side by side (O, N + 1, 3), padded by repeating its last
        (read only with weight 0)."""
        rows = max(len(o.poses) for o in self.items) + 1
        return np.stack([np.r_[o.poses, np.repeat(o.poses[-1:], rows - len(o.poses), axis=0)]
                         for o in self.items])

    def at(self, t: float) -> Obstacles:
        """What they occupy at time t [s], as static obstacles (for pictures and summaries)."""
        return Obstacles(o for o in (item.at(t) for item in self.items) if o is not None)


def _box_distance(local: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance [m] of points (P, 2) in a box's frame to the box of half sides
    ``half`` (2,) or (P, 2) about the origin: negative inside."""
    q = np.abs(local) - half
    return np.hypot(*np.maximum(q, 0.0).T) + np.minimum(q.max(axis=1), 0.0)


_CORNERS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])


def _boxes_distance(rel: np.ndarray, axes_a: np.ndarray, half_a: np.ndarray,
                    axes_b: np.ndarray, half_b: np.ndarray) -> np.ndarray:
    """Distance [m] between box A (half sides ``half_a``, axes ``axes_a`` (P, 2, 2), rows its
    x and y directions) and box B (``half_b``, ``axes_b``, centre ``rel`` (P, 2) from A's):
    exact where apart, the largest separating gap (≤ 0) where they overlap."""
    normals = np.concatenate([axes_a, axes_b], axis=1)  # (P, 4, 2)
    radius = (np.abs(np.einsum("pnj,pij->pni", normals, axes_a)) @ half_a
              + np.abs(np.einsum("pnj,pij->pni", normals, axes_b)) @ half_b)
    gap = (np.abs(np.einsum("pnj,pj->pn", normals, rel)) - radius).max(axis=1)
    apart = gap > 0
    # corners of B in A's frame, of A in B's frame
    b_corners = rel[:, None] + np.einsum("ci,pij->pcj", _CORNERS * half_b, axes_b)
    in_a = np.einsum("pcj,pij->pci", b_corners, axes_a)
    a_corners = -rel[:, None] + np.einsum("ci,pij->pcj", _CORNERS * half_a, axes_a)
    in_b = np.einsum("pcj,pij->pci", a_corners, axes_b)
    corner = np.minimum(_box_distance(in_a.reshape(-1, 2), half_a).reshape(-1, 4).min(axis=1),
                        _box_distance(in_b.reshape(-1, 2), half_b).reshape(-1, 4).min(axis=1))
    return np.where(apart, corner, gap)
