"""Planar geometry for planning: SE(2) poses, the vehicle footprint, roads and obstacles.

numpy only: the runtime planner imports this module. Every query is vectorised over any
leading dimensions of poses ``(..., 3)`` = [X, Y, ψ] [m, m, rad] or points ``(..., 2)`` =
[X, Y] [m]; there are no Python loops over poses or points. Point–segment queries build
``points × segments`` arrays, so their memory is O(number of points · number of segments).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

# --------------------------------------------------------------------------- SE(2) poses


def wrap_angle(angle: ArrayLike) -> np.ndarray:
    """Wrap angles to (−π, π] [rad]."""
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)
    # np.mod can round up to exactly 2π for tiny negative arguments.
    low = wrapped <= -np.pi
    if wrapped.ndim == 0:
        return wrapped + 2.0 * np.pi if low else wrapped
    if low.any():
        wrapped[low] += 2.0 * np.pi
    return wrapped


def compose(pose: ArrayLike, rel: ArrayLike, *, wrap: bool = True) -> np.ndarray:
    """Apply a relative displacement expressed in the frame of ``pose`` (SE(2) group action).

    Parameters
    ----------
    pose : array_like, shape (..., 3)
        World pose(s) [X, Y, ψ] [m, m, rad].
    rel : array_like, shape (..., 3)
        Displacement(s) [ΔX, ΔY, Δψ] [m, m, rad] in the body frame of ``pose``; broadcasts
        against ``pose``.
    wrap : bool
        Wrap the resulting heading to (−π, π] (default); otherwise ψ' = ψ + Δψ unwrapped.

    Returns
    -------
    numpy.ndarray, shape (broadcast of ..., 3)
        X' = X + cos ψ·ΔX − sin ψ·ΔY, Y' = Y + sin ψ·ΔX + cos ψ·ΔY, ψ' = ψ + Δψ.

    Notes
    -----
    The paper writes the end state of a trim or maneuver as a plain sum,
    ξ_g(t⁺) = ξ_g(t₀) + Δξ_g (eq. 7a; eq. 5a without the rotation ℝ). A stored
    displacement is measured from a start at ψ = 0, so the plain sum is right only when the
    start heading is ψ = 0; in general the displacement must be rotated by ψ, as here.
    """
    pose = np.asarray(pose, dtype=float)
    rel = np.asarray(rel, dtype=float)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    psi = pose[..., 2] + rel[..., 2]
    out = np.empty((*psi.shape, 3))
    out[..., 0] = pose[..., 0] + c * rel[..., 0] - s * rel[..., 1]
    out[..., 1] = pose[..., 1] + s * rel[..., 0] + c * rel[..., 1]
    out[..., 2] = wrap_angle(psi) if wrap else psi
    return out


def relative(pose_a: ArrayLike, pose_b: ArrayLike) -> np.ndarray:
    """The displacement of ``pose_b`` in the frame of ``pose_a`` (inverse of :func:`compose`).

    ``compose(a, relative(a, b)) == b`` and ``relative(a, compose(a, d)) == d`` (headings
    wrapped to (−π, π]). Shapes ``(..., 3)`` broadcast; units [m, m, rad].
    """
    a = np.asarray(pose_a, dtype=float)
    b = np.asarray(pose_b, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    dx, dy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap_angle(b[..., 2] - a[..., 2])], -1)


def place_path(pose: ArrayLike, path: ArrayLike) -> np.ndarray:
    """Place a maneuver path, stored relative to a start at (0, 0, 0), at world pose(s).

    Parameters
    ----------
    pose : array_like, shape (..., 3)
        Start pose(s) [X, Y, ψ] [m, m, rad], e.g. ``(M, 3)`` for M start poses.
    path : array_like, shape (N, 3)
        Path samples [ΔX, ΔY, Δψ] relative to the start.

    Returns
    -------
    numpy.ndarray, shape (..., N, 3)
        The placed path. Headings are wrap(ψ) + Δψ, *not* wrapped sample by sample, so a
        continuous stored path stays continuous (no ±2π jump) and can be tracked directly;
        wrap differences with :func:`wrap_angle` before comparing headings.
    """
    start = np.asarray(pose, dtype=float).copy()
    start[..., 2] = wrap_angle(start[..., 2])
    return compose(start[..., None, :], np.asarray(path, dtype=float), wrap=False)


# --------------------------------------------------------------------------- footprint


@dataclass(frozen=True)
class Footprint:
    """The vehicle body as a length × width rectangle centred at the CoG, covered by circles.

    The rectangle is cut along its length into ``n`` equal pieces of (length/n) × width;
    circle i is the circumscribed circle of piece i, centred on the body x axis at
    x_i = −length/2 + (i + ½)·length/n with radius r = √((length/(2n))² + (width/2)²).
    Every point of the rectangle therefore lies in some circle. The default
    n = ⌈length/width⌉ makes the pieces no longer than they are wide, so r ≤ width/√2:
    the circles stick out at most (√2 − 1)·width/2 beyond the sides; a larger ``n``
    tightens this towards 0.

    Parameters
    ----------
    length : float
        Body length [m].
    width : float
        Body width [m].
    n : int, optional
        Number of covering circles (None: ⌈length/width⌉; always an int after construction).
    """

    length: float
    width: float
    n: int | None = None

    def __post_init__(self) -> None:
        if not (self.length > 0 and self.width > 0):
            raise ValueError(
                f"footprint: expected length, width > 0 m, found {self.length}, {self.width}"
            )
        n = math.ceil(self.length / self.width) if self.n is None else self.n
        object.__setattr__(self, "n", n)
        if n < 1:
            raise ValueError(f"footprint: expected n >= 1 circles, found {n}")

    @property
    def radius(self) -> float:
        """Radius of every covering circle [m]."""
        assert self.n is not None  # __post_init__ sets it
        return math.hypot(self.length / (2 * self.n), self.width / 2)

    @property
    def offsets(self) -> np.ndarray:
        """Circle centres along the body x axis, relative to the CoG [m], shape (n,)."""
        assert self.n is not None  # __post_init__ sets it
        return -self.length / 2 + (np.arange(self.n) + 0.5) * self.length / self.n

    def lateral_reach(self, heading_error: float = 0.0, curvature: float = 0.0) -> float:
        """How far [m] the circles reach sideways from a centre line of ``curvature`` κ
        [1/m] (0: straight) when the CoG is on it and the body is turned ``heading_error``
        α [rad] off its heading, towards the outside of the curve (the worse side). A
        circle centre at x_i along the body lies (√(1 + 2κ|x_i| sin|α| + κ²x_i²) − 1)/κ
        outside the line (|x_i| sin|α| where straight; on a curve the body's ends stick out
        over its outer side by about κx_i²/2 more), and its radius r beyond that; the
        largest over the circles. A lane whose half-width is at least this plus the
        margin the circles are checked with holds the car there."""
        d, k, sa = np.abs(self.offsets), abs(curvature), abs(math.sin(heading_error))
        # the same number as (√(…) − 1)/κ, and finite as κ → 0
        out = (2 * d * sa + k * d * d) / (np.sqrt(1 + 2 * k * d * sa + (k * d) ** 2) + 1)
        return float(out.max() + self.radius)

    def circle_centres(self, poses: ArrayLike) -> np.ndarray:
        """World positions of the circle centres, shape (..., n, 2) [m], for poses (..., 3)."""
        poses = np.asarray(poses, dtype=float)
        c = np.cos(poses[..., 2])[..., None]
        s = np.sin(poses[..., 2])[..., None]
        off = self.offsets
        return np.stack([poses[..., 0, None] + c * off, poses[..., 1, None] + s * off], axis=-1)


# --------------------------------------------------------------------------- segments


def _as_points(points: ArrayLike, what: str, min_count: int) -> np.ndarray:
    pts = np.array(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < min_count:
        raise ValueError(f"{what}: expected at least {min_count} [x, y] points, found {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{what}: expected finite coordinates")
    pts.flags.writeable = False
    return pts


def _flatten(points: ArrayLike) -> tuple[np.ndarray, tuple[int, ...]]:
    pts = np.asarray(points, dtype=float)
    return pts.reshape(-1, 2), pts.shape[:-1]


def _closest_on_segments(
    points: np.ndarray, a: np.ndarray, b: np.ndarray, t_lo: np.ndarray, t_hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each point (P, 2) to each segment a→b (S, 2), and the segment parameter.

    The parameter t of the closest point a + t·(b − a) is clipped to [t_lo, t_hi] per
    segment ([0, 1] for a segment; an infinite bound extends the segment to a ray).
    Returns ``(distance (P, S) [m], t (P, S) [-])``.
    """
    d = b - a
    rel = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("psk,sk->ps", rel, d) / np.einsum("sk,sk->s", d, d), t_lo, t_hi)
    diff = rel - t[..., None] * d
    return np.hypot(diff[..., 0], diff[..., 1]), t


def _segment_lengths(vertices: np.ndarray, what: str) -> np.ndarray:
    lengths = np.hypot(*np.diff(vertices, axis=0).T)
    if np.any(lengths <= 0):
        i = int(np.argmax(lengths <= 0))
        raise ValueError(f"{what}: vertices {i} and {i + 1} coincide")
    return lengths


class Projection(NamedTuple):
    """The nearest point of a :class:`Polyline` to each query point."""

    station: np.ndarray
    """Arc length along the polyline [m] (< 0 before the start, > length past the end)."""
    offset: np.ndarray
    """Signed lateral distance [m], positive to the left of the direction of travel."""
    heading: np.ndarray
    """Direction of the nearest segment [rad]."""


class Polyline:
    """An open polyline, e.g. a road centre line or a lane centre.

    Parameters
    ----------
    vertices : array_like, shape (K, 2)
        K ≥ 2 points [m]; consecutive points must differ.
    """

    def __init__(self, vertices: ArrayLike) -> None:
        self.vertices = _as_points(vertices, "polyline", 2)
        v = self.vertices
        self._lengths = _segment_lengths(v, "polyline")
        self._stations = np.concatenate([[0.0], np.cumsum(self._lengths)])
        d = np.diff(v, axis=0) / self._lengths[:, None]
        self._headings = np.arctan2(d[:, 1], d[:, 0])
        self._normals = np.stack([-d[:, 1], d[:, 0]], axis=-1)  # unit left normals
        # Interior vertices get the bisector of the adjacent normals: the side of a point
        # whose nearest polyline point is a vertex is the sign along it.
        n = self._normals
        bisector = n[:-1] + n[1:]
        norm = np.hypot(bisector[:, 0], bisector[:, 1])[:, None]
        bisector = np.where(norm > 1e-12, bisector / np.maximum(norm, 1e-12), n[1:])
        self._vertex_normals = np.concatenate([n[:1], bisector, n[-1:]])
        self._cos_turn = np.einsum("sk,sk->s", n[:-1], n[1:])

    @property
    def length(self) -> float:
        """Total arc length [m]."""
        return float(self._stations[-1])

    @property
    def stations(self) -> np.ndarray:
        """Arc length at each vertex [m], shape (K,)."""
        return self._stations

    def distance(self, points: ArrayLike) -> np.ndarray:
        """Euclidean distance [m] from points (..., 2) to the polyline (ends included)."""
        flat, shape = _flatten(points)
        a, b = self.vertices[:-1], self.vertices[1:]
        dist, _ = _closest_on_segments(flat, a, b, np.zeros(len(a)), np.ones(len(a)))
        return dist.min(axis=1).reshape(shape)

    def point_at(self, stations: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Points (n, 2) [m] and headings (n,) [rad] at arc lengths ``stations`` [m].

        Stations before the start or past the end follow the first or last segment.
        """
        st = np.atleast_1d(np.asarray(stations, float))
        cum = self.stations
        seg = np.clip(np.searchsorted(cum, st, side="right") - 1, 0, len(cum) - 2)
        a, b = self.vertices[seg], self.vertices[seg + 1]
        length = cum[seg + 1] - cum[seg]
        t = (st - cum[seg]) / length
        d = b - a
        return a + t[:, None] * d, np.arctan2(d[:, 1], d[:, 0])

    def project(self, points: ArrayLike) -> Projection:
        """Project points (..., 2) onto the polyline, its first and last segments extended.

        Extending the end segments to rays keeps the lateral offset meaningful before the
        start and past the end. The side (sign of the offset) is taken along the segment
        normal, or along the bisector of the two normals where the nearest point is a
        vertex, so it is right at both the inside and the outside of a corner.
        """
        flat, shape = _flatten(points)
        return Projection(*(q.reshape(shape) for q in self._project(flat, slice(None))))

    def _ray_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Segment parameter bounds (S,): [0, 1], the first and last segments extended."""
        n_seg = len(self._lengths)
        t_lo, t_hi = np.zeros(n_seg), np.ones(n_seg)
        t_lo[0], t_hi[-1] = -np.inf, np.inf
        return t_lo, t_hi

    def _project(self, flat: np.ndarray, segments: slice | np.ndarray) -> Projection:
        """:meth:`project` of points (P, 2) measured only against ``segments`` (a slice or
        increasing indices holding every nearest segment of every point)."""
        v = self.vertices
        index = np.arange(len(self._lengths))[segments]
        a, b = v[:-1][segments], v[1:][segments]
        t_lo, t_hi = (bound[segments] for bound in self._ray_bounds())
        dist, t = _closest_on_segments(flat, a, b, t_lo, t_hi)
        rows = np.arange(len(flat))
        k = np.argmin(dist, axis=1)
        tj, dj = t[rows, k], dist[rows, k]
        closest = a[k] + tj[:, None] * (b[k] - a[k])
        j = index[k]
        at_start = (tj <= 0.0) & (j > 0)
        at_end = (tj >= 1.0) & (j < len(self._lengths) - 1)
        normal = np.where(
            at_start[:, None],
            self._vertex_normals[j],
            np.where(at_end[:, None], self._vertex_normals[j + 1], self._normals[j]),
        )
        side = np.einsum("pk,pk->p", flat - closest, normal)
        offset = np.where(side < 0, -dj, dj)
        station = self._stations[j] + tj * self._lengths[j]
        return Projection(station, offset, self._headings[j])

    def offset(self, distance: float) -> Polyline:
        """The parallel polyline at ``distance`` [m] to the left (negative: right).

        Interior vertices use mitre joins, so each offset segment stays parallel to its
        original at exactly ``distance``; turns sharper than 150° are refused.
        """
        if distance == 0.0:
            return self
        if np.any(self._cos_turn < math.cos(math.radians(150.0))):
            raise ValueError("polyline: a turn sharper than 150° cannot be offset")
        n = self._normals
        mitre = (n[:-1] + n[1:]) / (1.0 + self._cos_turn)[:, None]
        shift = np.concatenate([n[:1], mitre, n[-1:]])
        return Polyline(self.vertices + distance * shift)


class Polygon:
    """A simple polygon (not self-intersecting), either orientation.

    Parameters
    ----------
    vertices : array_like, shape (K, 2)
        K ≥ 3 corners [m]; the closing edge is implied (a repeated first vertex is dropped).

    Attributes
    ----------
    vertices : numpy.ndarray, shape (K, 2)
        The corners [m].
    area : float
        Signed area [m²], positive for counter-clockwise corners.
    """

    def __init__(self, vertices: ArrayLike) -> None:
        v = _as_points(vertices, "polygon", 3)
        if np.array_equal(v[0], v[-1]):
            v = v[:-1]
        if len(v) < 3:
            raise ValueError("polygon: expected at least 3 distinct corners")
        self.vertices = v
        self._a = v
        self._b = np.roll(v, -1, axis=0)
        _segment_lengths(np.concatenate([v, v[:1]]), "polygon")
        x, y = v[:, 0], v[:, 1]
        self.area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        if abs(self.area) <= 1e-12:
            raise ValueError("polygon: the corners enclose no area")

    def contains(self, points: ArrayLike) -> np.ndarray:
        """Whether points (..., 2) are inside (crossing-number test; boundary undefined)."""
        flat, shape = _flatten(points)
        return (_crossings(flat, self._a, self._b) % 2 == 1).reshape(shape)

    def boundary_distance(self, points: ArrayLike) -> np.ndarray:
        """Distance [m] from points (..., 2) to the nearest edge."""
        flat, shape = _flatten(points)
        n = len(self._a)
        dist, _ = _closest_on_segments(flat, self._a, self._b, np.zeros(n), np.ones(n))
        return dist.min(axis=1).reshape(shape)

    def signed_distance(self, points: ArrayLike) -> np.ndarray:
        """Signed distance [m] to the boundary: negative inside, positive outside."""
        dist = self.boundary_distance(points)
        return np.where(self.contains(points), -dist, dist)


_BOX_PAD_M = 1e-6
"""Margin [m] of a ring's bounding box in :meth:`Region._depths`, far above the rounding of a
crossing abscissa, so no corner the crossing test counts inside is left out of the box."""


POLYGON_CELLS_PER_SIDE = 512
"""Cells per side of the longer axis of a polygon's box in :class:`PolygonCells`."""


class PolygonCells:
    """:meth:`Polygon.contains` at many points, with the same answers, most of them looked up.

    The polygon's bounding box (padded by :data:`_BOX_PAD_M`) is cut into square cells
    (:data:`POLYGON_CELLS_PER_SIDE` along its longer side). A cell that no edge comes within
    the pad of lies wholly inside or wholly outside, and the crossing test decides every
    point of it as the true point-in-polygon answer: along the point's +X ray every edge
    crossing is at least the pad away, far above the rounding of its abscissa, and which
    edges straddle the point's ordinate is an exact comparison. Such a cell's answer is
    computed once (at its centre, by the same formula) and looked up; only the points in a
    cell an edge passes near are tested edge by edge (:meth:`Polygon.contains`). A point
    outside the padded box is outside: its ray crosses no edge, or an even number (those
    straddling its ordinate, all of them right of it).

    Parameters
    ----------
    polygon : Polygon
    cells_per_side : int
    """

    def __init__(self, polygon: Polygon, cells_per_side: int = POLYGON_CELLS_PER_SIDE) -> None:
        self.polygon = polygon
        v = polygon.vertices
        self._lo = v.min(axis=0) - _BOX_PAD_M
        extent = v.max(axis=0) + _BOX_PAD_M - self._lo
        self._size = float(extent.max()) / cells_per_side
        self._n = np.maximum(np.ceil(extent / self._size).astype(int), 1)
        near = np.zeros(self._n, bool)
        for a, b in zip(polygon._a, polygon._b, strict=True):
            # the edge in pieces no longer than a cell, each marking the cells its padded
            # bounding box touches (the pad covers the rounding of the pieces' ends)
            pieces = max(1, math.ceil(math.hypot(*(b - a)) / self._size))
            ends = a + np.linspace(0.0, 1.0, pieces + 1)[:, None] * (b - a)
            lo = self._cell(np.minimum(ends[:-1], ends[1:]) - _BOX_PAD_M)
            hi = self._cell(np.maximum(ends[:-1], ends[1:]) + _BOX_PAD_M)
            for (i0, j0), (i1, j1) in zip(lo, hi, strict=True):
                near[i0:i1 + 1, j0:j1 + 1] = True
        # the other cells' answers, row by row: the crossing abscissae of a row's ordinate
        # (the formula of _crossings), counted right of each centre
        centres = [self._lo[k] + (np.arange(self._n[k]) + 0.5) * self._size for k in (0, 1)]
        inside = np.zeros(self._n, bool)
        ax, ay = polygon._a[:, 0], polygon._a[:, 1]
        bx, by = polygon._b[:, 0], polygon._b[:, 1]
        dy = np.where(by == ay, 1.0, by - ay)
        for j, py in enumerate(centres[1]):
            straddles = (ay > py) != (by > py)
            x_cross = np.sort(ax[straddles] + (py - ay[straddles]) * (bx - ax)[straddles]
                              / dy[straddles])
            right = x_cross.size - np.searchsorted(x_cross, centres[0], side="right")
            inside[:, j] = right % 2 == 1
        self._state = np.where(near, np.int8(2), inside.astype(np.int8))

    def _cell(self, points: np.ndarray) -> np.ndarray:
        """The cell (i, j) of points (P, 2), clipped onto the grid."""
        return np.clip(np.floor((points - self._lo) / self._size).astype(int), 0, self._n - 1)

    def contains(self, points: ArrayLike) -> np.ndarray:
        """Whether points (..., 2) are inside: :meth:`Polygon.contains`'s answers."""
        flat, shape = _flatten(points)
        g = (flat - self._lo) / self._size
        in_box = np.all((g >= 0) & (g < self._n), axis=1)  # false for NaN
        at = np.flatnonzero(in_box)
        cell = np.floor(g[at]).astype(int)
        state = self._state[cell[:, 0], cell[:, 1]]
        out = np.zeros(flat.shape[0], bool)
        out[at[state == 1]] = True
        exact = at[state == 2]
        out[exact] = self.polygon.contains(flat[exact])
        return out.reshape(shape)


class Region:
    """A planar region bounded by simple rings under the even-odd rule: several disjoint
    areas, each possibly with holes (e.g. the union of a lanelet network's lanelets).

    Parameters
    ----------
    rings : sequence of array_like, each shape (K, 2)
        The boundary rings [m] (outer boundaries and holes alike, either orientation); a
        point is inside if it is inside an odd number of them.

    Attributes
    ----------
    rings : tuple of Polygon
    area : float
        Enclosed area [m²] (holes subtracted; exact for rings that do not cross).
    vertices : numpy.ndarray, shape (K, 2)
        The corners of the ring of largest area (the outline a picture draws).
    """

    def __init__(self, rings: Sequence[ArrayLike]) -> None:
        if len(rings) < 1:
            raise ValueError("region: expected at least one ring")
        polygons = []
        for i, ring in enumerate(rings):
            try:
                polygons.append(Polygon(ring))
            except ValueError as exc:
                raise ValueError(f"ring {i}: {exc}") from None
        self.rings = tuple(polygons)
        self.area = float(np.sum(np.where(self._depths() % 2 == 0, 1.0, -1.0)
                                 * [abs(r.area) for r in self.rings]))
        self.vertices = max(self.rings, key=lambda r: abs(r.area)).vertices
        if not self.area > 0:
            raise ValueError("region: the rings enclose no area")

    def _depths(self) -> np.ndarray:
        """How many other rings contain each ring's first corner (even: an outer ring).

        Each ring tests only the corners inside its bounding box (a corner outside it has
        an even crossing count, so the answer is the same as testing every pair): one
        vectorised test per ring on a strip found by bisection of the corners sorted by X,
        instead of one per pair of rings (an import of thousands of lanelets).
        """
        firsts = np.array([r.vertices[0] for r in self.rings])
        order = np.argsort(firsts[:, 0], kind="stable")
        xs = firsts[order, 0]
        depths = np.zeros(len(self.rings), dtype=int)
        for i, ring in enumerate(self.rings):
            lo, hi = ring.vertices.min(axis=0) - _BOX_PAD_M, ring.vertices.max(axis=0) + _BOX_PAD_M
            strip = order[np.searchsorted(xs, lo[0], "left"):np.searchsorted(xs, hi[0], "right")]
            y = firsts[strip, 1]
            near = strip[(y >= lo[1]) & (y <= hi[1]) & (strip != i)]
            if len(near):
                depths[near] += ring.contains(firsts[near])
        return depths

    def contains(self, points: ArrayLike) -> np.ndarray:
        """Whether points (..., 2) are inside (even-odd rule; boundary undefined)."""
        inside = self.rings[0].contains(points)
        for ring in self.rings[1:]:
            inside ^= ring.contains(points)
        return inside

    def boundary_distance(self, points: ArrayLike) -> np.ndarray:
        """Distance [m] from points (..., 2) to the nearest edge of any ring."""
        return np.min([r.boundary_distance(points) for r in self.rings], axis=0)

    def signed_distance(self, points: ArrayLike) -> np.ndarray:
        """Signed distance [m] to the boundary: negative inside, positive outside."""
        dist = self.boundary_distance(points)
        return np.where(self.contains(points), -dist, dist)


RASTER_TILE = 32
"""Raster nodes per side of a tile of :func:`raster_signed_distance`."""


def raster_signed_distance(rings: Sequence[Polygon], xs: np.ndarray, ys: np.ndarray,
                           tile: int = RASTER_TILE, skip: np.ndarray | None = None
                           ) -> np.ndarray:
    """Signed distance [m] to the boundary of the even-odd region of ``rings`` at the raster
    nodes xs × ys [m] (negative inside), shape (xs.size, ys.size): bit for bit
    ``Region.signed_distance`` at those nodes, with each tile of ``tile`` × ``tile`` nodes
    checked only against the edges that can matter to it.

    Distance: an edge nearest to a node of a tile of half-diagonal r lies within d + 2r
    of the tile's centre, d the centre's distance to the boundary, so the others are left
    out. Containment: the crossing-number test counts, along +X, the edges a node's ray
    crosses; an edge left of the tile is never crossed and one right of it is crossed by
    the ray of every node whose row it straddles, so those are counted once per row; only
    the edges overlapping the tile are tested node by node, by the same formula.

    The tiles where ``skip`` (the shape of :func:`off_road_tiles`) is true are left
    unmeasured (NaN), each other tile's values are the same.
    """
    a = np.concatenate([r._a for r in rings])
    b = np.concatenate([r._b for r in rings])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    zeros, ones = np.zeros(len(a)), np.ones(len(a))
    out = np.full((xs.size, ys.size), np.nan)
    for cells, tx, ty, centre, reach in _tiles(xs, ys, tile, skip):
        left = hi[:, 0] < tx[0] - _TILE_SLACK_M
        right = lo[:, 0] > tx[-1] + _TILE_SLACK_M
        to_centre = _closest_on_segments(centre, a, b, zeros, ones)[0][0]
        near = np.flatnonzero(to_centre <= to_centre.min() + reach + _TILE_SLACK_M)
        pts = _tile_nodes(tx, ty)
        dist = _closest_on_segments(pts, a[near], b[near], zeros[near], ones[near]
                                    )[0].min(axis=1)
        # an edge whose Y span misses the tile's rows straddles none of them
        rows = (hi[:, 1] > ty[0]) & (lo[:, 1] <= ty[-1])
        local = np.flatnonzero(rows & ~left & ~right)
        crossings = _crossings(pts, a[local], b[local])
        by_row = _straddles(ty, a[rows & right], b[rows & right])
        crossings += np.tile(np.count_nonzero(by_row, axis=1), tx.size)
        out[cells] = np.where(crossings % 2 == 1, -dist, dist).reshape(tx.size, ty.size)
    return out


def raster_projection(line: Polyline, xs: np.ndarray, ys: np.ndarray,
                      tile: int = RASTER_TILE, skip: np.ndarray | None = None
                      ) -> Iterator[tuple[tuple[slice, slice], Projection]]:
    """``line.project`` at the raster nodes xs × ys [m], tile by tile: (the tile's index
    into a (xs.size, ys.size) array, its projection, each field of the tile's shape). Bit for
    bit, with each tile measured only against the segments (the end ones extended to rays)
    within d + 2r of its centre, the argument of :func:`raster_signed_distance`; one tile at
    a time, so the caller keeps only the fields it needs.

    Every segment at the least distance from a node is kept, in increasing order, so the
    nearest segment (the first of equals) and the numbers computed on it are the same.
    The tiles where ``skip`` is true are not yielded.
    """
    v = line.vertices
    t_lo, t_hi = line._ray_bounds()
    for cells, tx, ty, centre, reach in _tiles(xs, ys, tile, skip):
        to_centre = _closest_on_segments(centre, v[:-1], v[1:], t_lo, t_hi)[0][0]
        near = np.flatnonzero(to_centre <= to_centre.min() + reach + _TILE_SLACK_M)
        proj = line._project(_tile_nodes(tx, ty), near)
        yield cells, Projection(*(q.reshape(tx.size, ty.size) for q in proj))


def raster_obstacle_distance(obstacles: Obstacles, cap: float, xs: np.ndarray,
                             ys: np.ndarray, tile: int = RASTER_TILE,
                             skip: np.ndarray | None = None) -> np.ndarray:
    """min(``obstacles.distance``, ``cap``) [m] at the raster nodes xs × ys [m], every
    obstacle as if present, shape (xs.size, ys.size): bit for bit, with each tile measuring
    only the obstacles whose bounding box can hold its nearest one.

    An obstacle's boundary lies in its bounding box, so at a node its signed distance is at
    least the node's distance to the box (when outside it) and at most the distance to the
    box's farthest point, or (1-Lipschitz) its value at the tile's centre plus the tile's
    half-diagonal r. Over a tile, an obstacle whose least bound exceeds another's
    greatest (or ``cap``) is never the minimum: the minimum of those left is the same number.
    The tiles where ``skip`` is true are left unmeasured (NaN).
    """
    out = np.full((xs.size, ys.size), float(cap))
    if skip is not None:
        out[spread_tiles(skip, out.shape, tile)] = np.nan
    if not len(obstacles):
        return out
    boxes = np.array([o.bounds for o in obstacles.items])
    for cells, tx, ty, centre, reach in _tiles(xs, ys, tile, skip):
        t_lo, t_hi = np.array([tx[0], ty[0]]), np.array([tx[-1], ty[-1]])
        gap = np.maximum(np.maximum(boxes[:, 0] - t_hi, t_lo - boxes[:, 1]), 0.0)
        least = np.where(np.any(gap > 0, axis=1), np.hypot(gap[:, 0], gap[:, 1]), -np.inf)
        span = np.maximum(boxes[:, 1] - t_lo, t_hi - boxes[:, 0])
        # and, 1-Lipschitz, the obstacle whose box is nearest: at most its centre value + r
        nearest_box = obstacles.items[int(np.argmin(least))]
        bound = min(float(np.min(np.hypot(span[:, 0], span[:, 1]))),
                    float(nearest_box.signed_distance(centre)[0]) + 0.5 * reach, cap)
        kept = np.flatnonzero(least <= bound + _TILE_SLACK_M)
        if not len(kept):
            continue
        pts = _tile_nodes(tx, ty)
        nearest = np.full(len(pts), np.inf)
        for k in kept:
            nearest = np.minimum(nearest, obstacles.items[k].signed_distance(pts))
        out[cells] = np.minimum(nearest, cap).reshape(tx.size, ty.size)
    return out


_TILE_SLACK_M = 1e-6
"""Slack [m] of the tile bounds: far above the rounding of a distance or crossing abscissa,
far below a raster step, so no node's nearest edge or obstacle is left out."""


def off_road_tiles(rings: Sequence[Polygon], xs: np.ndarray, ys: np.ndarray, beyond: float,
                   tile: int = RASTER_TILE) -> np.ndarray:
    """Per tile of :func:`raster_signed_distance` (⌈xs.size/tile⌉, ⌈ys.size/tile⌉): where
    every node of the tile is more than ``beyond`` [m] off the road, a lower bound [m] on
    the nodes' distance to it; NaN for the other tiles.

    From the tile's centre alone: outside the even-odd region (the crossing-number test)
    at distance d from its boundary, every node, within the half-diagonal r/2 of the centre,
    is outside at distance ≥ d − r/2 (the distance is 1-Lipschitz); the tile is marked when
    that bound exceeds ``beyond``.
    """
    a = np.concatenate([r._a for r in rings])
    b = np.concatenate([r._b for r in rings])
    out = np.full((-(-xs.size // tile), -(-ys.size // tile)), np.nan)
    zeros, ones = np.zeros(len(a)), np.ones(len(a))
    for (ti, tj), _, _, centre, reach in _tiles(xs, ys, tile):
        if _crossings(centre, a, b)[0] % 2 == 1:
            continue  # the centre is on the road
        least = float(_closest_on_segments(centre, a, b, zeros, ones)[0].min()) - 0.5 * reach
        if least > beyond:
            out[ti.start // tile, tj.start // tile] = least
    return out


def spread_tiles(per_tile: np.ndarray, shape: tuple[int, ...], tile: int = RASTER_TILE
                 ) -> np.ndarray:
    """A per-tile array (as :func:`off_road_tiles`) spread onto the raster's nodes ``shape``."""
    return np.repeat(np.repeat(per_tile, tile, axis=0), tile, axis=1)[:shape[0], :shape[1]]


def _tiles(xs: np.ndarray, ys: np.ndarray, tile: int, skip: np.ndarray | None = None):
    """The tiles of tile × tile nodes of the raster xs × ys (those where ``skip``, one flag
    per tile, is false): (index of the tile's nodes, its xs, its ys, its centre (1, 2) [m],
    its diagonal [m])."""
    for i in range(0, xs.size, tile):
        tx = xs[i:i + tile]
        for j in range(0, ys.size, tile):
            if skip is not None and skip[i // tile, j // tile]:
                continue
            ty = ys[j:j + tile]
            centre = np.array([[0.5 * (tx[0] + tx[-1]), 0.5 * (ty[0] + ty[-1])]])
            yield ((slice(i, i + tile), slice(j, j + tile)), tx, ty, centre,
                   math.hypot(tx[-1] - tx[0], ty[-1] - ty[0]))


def _tile_nodes(tx: np.ndarray, ty: np.ndarray) -> np.ndarray:
    """The nodes tx × ty as points (tx.size · ty.size, 2), X major."""
    return np.stack(np.meshgrid(tx, ty, indexing="ij"), axis=-1).reshape(-1, 2)


def _straddles(py: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether each edge a→b (S, 2) straddles each ordinate py (P,): (P, S)."""
    return (a[:, 1] > py[:, None]) != (b[:, 1] > py[:, None])


def _crossings(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How many edges a→b (S, 2) the +X ray from each point (P, 2) crosses (P,)."""
    px, py = points[:, 0, None], points[:, 1]
    ax, ay = a[:, 0], a[:, 1]
    bx, by = b[:, 0], b[:, 1]
    dy = np.where(by == ay, 1.0, by - ay)
    x_cross = ax + (py[:, None] - ay) * (bx - ax) / dy
    return np.count_nonzero(_straddles(py, a, b) & (px < x_cross), axis=1)


@dataclass(frozen=True)
class TargetSet:
    """A target set: the positions in the box x × y [m] (and, if ``polygons`` are given,
    inside one of them) with a heading in the interval ψ [rad] modulo 2π if given
    ((ψ − lo) mod 2π ≤ hi − lo). The product of a position set and a heading interval,
    so a test of many nearby poses can test each position once (``dp.cell_target``).

    ``indexed``: the polygons are tested through a :class:`PolygonCells` each (built at the
    first test; the same answers), for a set tested at very many points, such as every
    path sample of the DP's transitions (``dp.path_meets``); otherwise edge by edge."""

    x: Sequence[float]
    y: Sequence[float]
    psi: Sequence[float] | None = None
    polygons: Sequence[ArrayLike | Polygon] | None = None
    indexed: bool = False
    _tests: list = field(init=False, repr=False, compare=False, default_factory=list)

    def _polygon_tests(self) -> list:
        """The containment test of each polygon (built once)."""
        if not self._tests and self.polygons:
            for vertices in self.polygons:
                polygon = vertices if isinstance(vertices, Polygon) else Polygon(vertices)
                self._tests.append(PolygonCells(polygon).contains if self.indexed
                                   else polygon.contains)
        return self._tests

    def position(self, points: ArrayLike) -> np.ndarray:
        """Whether points (..., 2) [m] are in the position set; the polygons are tested only
        at the points inside the box."""
        p = np.asarray(points, dtype=float)
        inside = (self.x[0] <= p[..., 0]) & (p[..., 0] <= self.x[1])
        inside &= (self.y[0] <= p[..., 1]) & (p[..., 1] <= self.y[1])
        if not self.polygons:
            return inside
        flat = inside.reshape(-1)
        candidates = np.flatnonzero(flat)
        at = p.reshape(-1, 2)[candidates]
        in_polygon = np.zeros(candidates.size, bool)
        for test in self._polygon_tests():
            in_polygon |= test(at)
        flat[candidates] = in_polygon
        return flat.reshape(inside.shape)

    def heading(self, psi: ArrayLike) -> np.ndarray:
        """Whether headings (...) [rad] are in the interval (all, without one)."""
        psi = np.asarray(psi, dtype=float)
        if self.psi is None:
            return np.ones(psi.shape, bool)
        return np.mod(psi - self.psi[0], 2 * np.pi) <= self.psi[1] - self.psi[0]

    def contains(self, poses: ArrayLike) -> np.ndarray:
        """Whether poses (..., 3) [m, m, rad] are in the set; bool (...)."""
        p = np.asarray(poses, dtype=float)
        return self.position(p[..., :2]) & self.heading(p[..., 2])


def target_set_contains(x: Sequence[float], y: Sequence[float], psi: Sequence[float] | None,
                        polygons: Sequence[ArrayLike | Polygon] | None, poses: ArrayLike, *,
                        reference: bool = False) -> np.ndarray:
    """Whether poses (..., 3) [m, m, rad] lie in the :class:`TargetSet` (x, y, psi,
    polygons: corners (K, 2) or :class:`Polygon`, built once by a caller that tests often).
    Returns a bool array (...).

    The polygons are tested only at the poses inside the box; ``reference`` tests every
    pose against every polygon (the method before issue 20, the same result).
    """
    if not reference:
        return TargetSet(x, y, psi, polygons).contains(poses)
    p = np.asarray(poses, dtype=float)
    inside = (x[0] <= p[..., 0]) & (p[..., 0] <= x[1])
    inside &= (y[0] <= p[..., 1]) & (p[..., 1] <= y[1])
    if psi is not None:
        inside &= np.mod(p[..., 2] - psi[0], 2 * np.pi) <= psi[1] - psi[0]
    if polygons:
        inside &= np.any([(v if isinstance(v, Polygon) else Polygon(v)).contains(p[..., :2])
                          for v in polygons], axis=0)
    return inside


# --------------------------------------------------------------------------- road


class Road:
    """The drivable area: a corridor about a centre line, or the area between two boundaries.

    Build it with :meth:`corridor` or :meth:`from_boundaries`. Lanes are numbered from the
    right: lane i of ``lanes`` has its centre at the lateral offset
    (i − (lanes − 1)/2)·lane_width from the centre line (positive left), as a mitre-joined
    parallel polyline (:meth:`lane_center`).

    Attributes
    ----------
    centerline : Polyline
        The given centre line, or for a boundary road the midline between the boundaries.
    width : float
        Corridor width; for a boundary road the mean width, area / centre-line length [m].
    polygon : Polygon or Region or None
        The road polygon of a boundary road, the region of an area road (None for a
        corridor).
    lanes : int
        Number of lanes.
    lane_width : float
        Lane width [m] (default width / lanes).
    """

    def __init__(
        self,
        centerline: Polyline,
        width: float,
        polygon: Polygon | Region | None,
        lanes: int,
        lane_width: float | None,
    ) -> None:
        if lanes < 1:
            raise ValueError(f"expected lanes >= 1, found {lanes}")
        lane_width = width / lanes if lane_width is None else lane_width
        if lane_width <= 0 or lanes * lane_width > width * (1 + 1e-9):
            raise ValueError(
                f"{lanes} lane(s) of {lane_width:g} m do not fit the road width {width:g} m"
            )
        self.centerline = centerline
        self.width = width
        self.polygon = polygon
        self.lanes = lanes
        self.lane_width = lane_width
        self._lane_centers = tuple(
            centerline.offset((i - (lanes - 1) / 2) * lane_width) for i in range(lanes)
        )

    @classmethod
    def corridor(
        cls,
        centerline: ArrayLike,
        width: float,
        lanes: int = 1,
        lane_width: float | None = None,
    ) -> Road:
        """A corridor: every point within width/2 [m] of the centre polyline (K, 2) [m].

        The corridor is the union of the per-segment rectangles and discs of radius width/2
        at the vertices, so a corner is rounded on its outside and the two ends are
        rounded caps.
        """
        if not width > 0:
            raise ValueError(f"expected a road width > 0 m, found {width}")
        return cls(Polyline(centerline), float(width), None, lanes, lane_width)

    @classmethod
    def from_boundaries(
        cls,
        left: ArrayLike,
        right: ArrayLike,
        lanes: int = 1,
        lane_width: float | None = None,
    ) -> Road:
        """The polygon bounded by the left and right boundary polylines (each (K, 2) [m]).

        Both run in the direction of travel; the polygon closes them with straight edges
        at the start and the end. The centre line is the midline of points at equal
        arc-length fractions of the two boundaries.
        """
        left_line, right_line = Polyline(left), Polyline(right)
        polygon = Polygon(np.concatenate([left_line.vertices, right_line.vertices[::-1]]))
        if polygon.area > 0:
            raise ValueError("the left boundary lies to the right of the right boundary")
        centerline = Polyline(_midline(left_line, right_line))
        return cls(centerline, -polygon.area / centerline.length, polygon, lanes, lane_width)

    @classmethod
    def from_area(
        cls,
        rings: Sequence[ArrayLike],
        centerline: ArrayLike,
        lanes: int = 1,
        lane_width: float | None = None,
    ) -> Road:
        """The drivable area given as a :class:`Region` (``rings`` [m]), with the centre line
        (K, 2) [m] that lanes and the reference are measured from.

        The width is the mean width area / centre-line length, but at least
        lanes × lane_width (a centre line shorter than the area is long).
        """
        region, line = Region(rings), Polyline(centerline)
        width = region.area / line.length
        if lane_width is not None:
            width = max(width, lanes * lane_width)
        return cls(line, width, region, lanes, lane_width)

    def lane_center(self, lane: int) -> Polyline:
        """The centre line of lane ``lane`` (0 = rightmost)."""
        if not 0 <= lane < self.lanes:
            raise ValueError(f"lane {lane} is not a lane of the road (0..{self.lanes - 1})")
        return self._lane_centers[lane]

    def signed_lateral_offset(self, points: ArrayLike) -> np.ndarray:
        """Lateral offset [m] of points (..., 2) from the centre line, positive to the left."""
        return self.centerline.project(points).offset

    def inside(self, points: ArrayLike, margin: float = 0.0) -> np.ndarray:
        """Whether points (..., 2) lie on the road at least ``margin`` [m] from its edge."""
        if self.polygon is None:
            return self.centerline.distance(points) <= self.width / 2 - margin
        return self.polygon.signed_distance(points) <= -margin

    def footprint_on_road(self, poses: ArrayLike, footprint: Footprint) -> np.ndarray:
        """Whether the whole footprint at poses (..., 3) is on the road: every covering
        circle's centre lies at least its radius inside. Returns a bool array (...)."""
        centres = footprint.circle_centres(poses)
        return np.all(self.inside(centres, footprint.radius), axis=-1)


def _midline(left: Polyline, right: Polyline) -> np.ndarray:
    """Midpoints of the two boundaries at the union of their vertex arc-length fractions."""
    frac_left = left.stations / left.length
    frac_right = right.stations / right.length
    frac = np.unique(np.round(np.concatenate([frac_left, frac_right]), 12))

    def at(line: Polyline, own: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(frac, own, line.vertices[:, k]) for k in (0, 1)], axis=-1)

    mid = 0.5 * (at(left, frac_left) + at(right, frac_right))
    keep = np.concatenate([[True], np.hypot(*np.diff(mid, axis=0).T) > 1e-9])
    return mid[keep]


# --------------------------------------------------------------------------- obstacles


class Obstacle(ABC):
    """An obstacle that may appear only later (paper Sec. VII-B: an upcoming obstacle).

    Parameters
    ----------
    appear_time : float, optional
        The obstacle exists from this time on [s].
    appear_distance : float, optional
        The obstacle exists once the ego reference point is within this distance of its
        boundary [m].

    With neither trigger the obstacle always exists; otherwise it exists once any of its
    triggers has fired. See :meth:`is_active` for unknown time or ego position.
    """

    def __init__(self, appear_time: float | None = None, appear_distance: float | None = None):
        for name, value in (("appear_time", appear_time), ("appear_distance", appear_distance)):
            if value is not None and not value >= 0:
                raise ValueError(f"obstacle: expected {name} >= 0, found {value}")
        self.appear_time = appear_time
        self.appear_distance = appear_distance

    bounds: np.ndarray
    """Bounding box [[X_min, Y_min], [X_max, Y_max]] [m], shape (2, 2)."""

    @abstractmethod
    def signed_distance(self, points: ArrayLike) -> np.ndarray:
        """Signed distance [m] from points (..., 2) to the boundary: negative inside."""

    def is_active(self, t: float | None = None, ego_xy: ArrayLike | None = None) -> bool:
        """Whether the obstacle exists at time ``t`` [s] with the ego at ``ego_xy`` [m].

        A trigger whose input is not given (None) counts as fired: not knowing the time or
        the ego position, assume the obstacle is there. The test is instantaneous; a
        simulator that wants a distance-triggered obstacle to stay once seen keeps the
        mask of :meth:`Obstacles.active` latched and uses :meth:`Obstacles.select`.
        """
        if self.appear_time is None and self.appear_distance is None:
            return True
        by_time = self.appear_time is not None and (t is None or t >= self.appear_time)
        by_distance = self.appear_distance is not None and (
            ego_xy is None or float(self.signed_distance(ego_xy)) <= self.appear_distance
        )
        return bool(by_time or by_distance)


class CircleObstacle(Obstacle):
    """A disc of ``radius`` [m] about ``centre`` [x, y] [m]."""

    def __init__(
        self,
        centre: ArrayLike,
        radius: float,
        appear_time: float | None = None,
        appear_distance: float | None = None,
    ) -> None:
        super().__init__(appear_time, appear_distance)
        # a list of array-likes is array-like, which numpy's ArrayLike cannot express
        self.centre = _as_points([centre], "circle obstacle centre", 1)[0]  # type: ignore[arg-type]
        if not radius > 0:
            raise ValueError(f"circle obstacle: expected radius > 0 m, found {radius}")
        self.radius = float(radius)
        self.bounds = np.array([self.centre - self.radius, self.centre + self.radius])

    def signed_distance(self, points: ArrayLike) -> np.ndarray:
        """Signed distance [m] from points (..., 2) to the circle: negative inside."""
        p = np.asarray(points, dtype=float)
        return np.hypot(p[..., 0] - self.centre[0], p[..., 1] - self.centre[1]) - self.radius


class PolygonObstacle(Obstacle):
    """A simple polygon with corners ``vertices`` (K, 2) [m], either orientation."""

    def __init__(
        self,
        vertices: ArrayLike,
        appear_time: float | None = None,
        appear_distance: float | None = None,
    ) -> None:
        super().__init__(appear_time, appear_distance)
        self.polygon = Polygon(vertices)
        self.bounds = np.array([self.polygon.vertices.min(axis=0),
                                self.polygon.vertices.max(axis=0)])

    def signed_distance(self, points: ArrayLike) -> np.ndarray:
        """Signed distance [m] from points (..., 2) to the polygon: negative inside."""
        return self.polygon.signed_distance(points)


class Obstacles:
    """A collection of obstacles queried together.

    Parameters
    ----------
    items : iterable of Obstacle
        The obstacles (may be empty).
    """

    def __init__(self, items: Iterable[Obstacle] = ()) -> None:
        self.items: tuple[Obstacle, ...] = tuple(items)

    def __len__(self) -> int:
        return len(self.items)

    def active(self, t: float | None = None, ego_xy: ArrayLike | None = None) -> np.ndarray:
        """Which obstacles exist at time ``t`` [s] with the ego at ``ego_xy`` [m]; bool (n,)."""
        return np.array([o.is_active(t, ego_xy) for o in self.items], dtype=bool)

    def select(self, mask: Sequence[bool] | np.ndarray) -> Obstacles:
        """The obstacles where ``mask`` (n,) is true."""
        return Obstacles(o for o, keep in zip(self.items, mask, strict=True) if keep)

    def distance(
        self, points: ArrayLike, t: float | None = None, ego_xy: ArrayLike | None = None
    ) -> np.ndarray:
        """Signed distance [m] from points (..., 2) to the nearest active obstacle.

        Negative inside an obstacle; ``inf`` where no obstacle is active.
        """
        flat, shape = _flatten(points)
        nearest = np.full(len(flat), np.inf)
        for obstacle, on in zip(self.items, self.active(t, ego_xy), strict=True):
            if on:
                nearest = np.minimum(nearest, obstacle.signed_distance(flat))
        return nearest.reshape(shape)

    def footprint_collides(
        self,
        poses: ArrayLike,
        footprint: Footprint,
        t: float | None = None,
        ego_xy: ArrayLike | None = None,
    ) -> np.ndarray:
        """Whether the footprint at poses (..., 3) overlaps an active obstacle: some covering
        circle's centre is closer than its radius. Returns a bool array (...)."""
        d = self.distance(footprint.circle_centres(poses), t, ego_xy)
        return np.any(d < footprint.radius, axis=-1)
