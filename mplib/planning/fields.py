"""Rasterised scenario fields: road clearance, obstacle distance and the reference (numpy).

The DP and the runtime planner check and cost thousands of placed paths per query, so the
scenario geometry is sampled once on a fine grid and looked up by bilinear interpolation:

* ``road_clearance`` [m] — distance to the road edge, positive on the road;
* ``obstacle_distance`` [m] — signed distance to the nearest obstacle (a large value if none);
* ``lateral_offset`` [m], ``ref_cos``, ``ref_sin`` — offset from the reference path and the
  unit vector of its heading at the projection (η_ref of eq. 11–12; a unit vector rather
  than an angle, so interpolation never averages across the ±π cut or a corner).

A footprint circle of radius ρ at p is free iff both distance fields at p are ≥ ρ. The
interpolation error of a distance field is at most ≈ h/2 near a corner of the geometry and
O(h²·κ) elsewhere (h the raster step; 0.2 m by default); outside the raster everything is
off the road. On an area road, tiles wholly far off the road are not measured
(:func:`rasterise`'s ``measured_within``: a bound on the clearance, NaN in the other fields),
which no check or cost can tell apart. The runtime planner loads these arrays from the
library: it never needs the geometry code or the YAML. For screening thousands of online
candidates it also derives float32 rasters looked up at the nearest node
(:meth:`Fields.screen_rasters`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from mplib.planning.geometry import (
    off_road_tiles,
    raster_obstacle_distance,
    raster_projection,
    raster_signed_distance,
    spread_tiles,
)

NO_OBSTACLE_M = 1e3
"""Obstacle distance stored where there is no obstacle [m]."""


class ScreenRasters(NamedTuple):
    """Flat float32 rasters for nearest-node screening (index with :meth:`Fields.nearest_node`).

    ``free`` [m] is min(road clearance, obstacle distance), −∞ on the raster's border nodes
    (so that points off the raster, clipped onto the border, are off the road);
    ``lateral_offset`` [m] and ``ref_heading`` [rad] describe the reference path.
    """

    free: np.ndarray
    lateral_offset: np.ndarray
    ref_heading: np.ndarray


FREE_SLACK_M = 1e-9
"""Margin [m] of :meth:`Fields.surely_free` above a circle's radius: far above the rounding of
a bilinear value (a few units in the last place of node values ≤ 10³ m, ~10⁻¹³ m)."""

NAMES = ("road_clearance", "obstacle_distance", "lateral_offset", "ref_cos", "ref_sin")


@dataclass(frozen=True)
class Fields:
    """Scalar fields on a regular raster with origin ``origin`` [m] and step ``step`` [m].

    ``data`` has shape (5, nx, ny) in the order of :data:`NAMES`.
    """

    origin: np.ndarray
    step: float
    data: np.ndarray
    # derived in __post_init__ (a frozen dataclass: set with object.__setattr__)
    _origin_column: np.ndarray = field(init=False, repr=False, compare=False)
    _last_cell: np.ndarray = field(init=False, repr=False, compare=False)
    _node_offsets: np.ndarray = field(init=False, repr=False, compare=False)
    _cache: dict[str, Any] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        nx, ny = self.data.shape[1:]
        constants = {
            "_origin_column": np.asarray(self.origin, float).reshape(2, 1),
            "_last_cell": np.array([[nx - 2], [ny - 2]]),
            # flat offsets of a cell's nodes (i, j), (i, j + 1), (i + 1, j), (i + 1, j + 1)
            "_node_offsets": np.array([[0], [1], [ny], [ny + 1]]),
            "_cache": {},
        }
        for name, value in constants.items():
            object.__setattr__(self, name, value)

    def sample(self, points: np.ndarray, fields: slice = slice(None)) -> np.ndarray:
        """Fields (default all) at points (..., 2) → (k, ...), by bilinear interpolation.

        Points outside the raster get road clearance −∞ (off the road).
        """
        return self.sample_coords(np.moveaxis(np.asarray(points, float), -1, 0), fields)

    def sample_coords(self, xy: np.ndarray, fields: slice = slice(None)) -> np.ndarray:
        """:meth:`sample` at points given coordinates first: ``xy`` (2, ...) = X, Y [m]
        → (k, ...)."""
        ny = self.data.shape[2]
        shape = xy.shape[1:]
        g = np.subtract(xy.reshape(2, -1), self._origin_column)
        g *= 1.0 / self.step  # raster coordinates
        cell = np.floor(g)
        np.maximum(cell, 0, out=cell)
        np.minimum(cell, self._last_cell, out=cell)
        frac = np.subtract(g, cell, out=g)  # in [0, 1] on the raster
        # the 4 nodes of each cell (4, points): points innermost, so that numpy's inner
        # loops run over the long axis
        corners = (cell[0] * ny + cell[1]).astype(np.int64) + self._node_offsets
        fu, fv = frac
        which = range(len(NAMES))[fields]
        out = np.empty((len(which), fu.size))
        for row, f in zip(out, which, strict=True):
            # a 1-D take per field: several times faster than along an axis of (5, nx·ny)
            nodes = self.data[f].reshape(-1).take(corners)
            lo = nodes[::2]  # (i, j), (i + 1, j)
            along_v = lo + fv * (nodes[1::2] - lo)  # at v, on the lines i and i + 1
            np.subtract(along_v[1], along_v[0], out=row)
            row *= fu
            row += along_v[0]
        if fields.start in (None, 0):
            off_raster = np.abs(frac - 0.5) > 0.5
            if off_raster.any():
                out[0, off_raster.any(axis=0)] = -np.inf
        return out.reshape(len(which), *shape)

    def surely_free(self, xy: np.ndarray, radius: float) -> np.ndarray:
        """Whether a circle of ``radius`` [m] at points ``xy`` (2, ...) [m] is certainly on
        the road and clear, without interpolating: True only where :meth:`sample_coords`'s
        road clearance and obstacle distance are both ≥ ``radius``; False is no verdict.

        A bilinear value lies between its cell's least and greatest node values, and so does
        :meth:`sample_coords`'s rounded one: each of its two steps ``lo + f·(hi − lo)``,
        f ∈ [0, 1], rounds monotonically, so it ends at most a few units in the last place
        of the node values below the least (far below :data:`FREE_SLACK_M`). So where the
        least of the 4 nodes of the point's cell over both fields (:meth:`cell_least_free`)
        is ≥ ``radius`` + :data:`FREE_SLACK_M`, both interpolated fields are ≥ ``radius``.
        Off the raster, on its last row or column, or on an unmeasured node (NaN), there is
        no verdict."""
        least = self.cell_least_free()
        nx, ny = self.data.shape[1:]
        g = np.subtract(xy.reshape(2, -1), self._origin_column)
        g *= 1.0 / self.step  # raster coordinates, as sample_coords computes them
        cell = np.floor(g)
        # cells off the raster read least's border of −∞: at −1 and at the last node
        np.clip(cell[0], -1, nx - 1, out=cell[0])
        np.clip(cell[1], -1, ny - 1, out=cell[1])
        cell += 1.0
        flat = (cell[0] * (ny + 1) + cell[1]).astype(np.int64)
        return (least.take(flat, mode="clip") >= radius + FREE_SLACK_M).reshape(xy.shape[1:])

    def cell_least_free(self) -> np.ndarray:
        """The least over both distance fields and the 4 nodes of each raster cell, flat,
        cell (i, j) at (i + 1)·(ny + 1) + j + 1, with a border of −∞ around the cells
        (:meth:`surely_free`; NaN where a node is unmeasured). Cached."""
        cache = self._cache
        if "least" not in cache:
            nx, ny = self.data.shape[1:]
            nodes = np.minimum(self.data[0], self.data[1])
            cells = np.minimum(np.minimum(nodes[:-1, :-1], nodes[1:, :-1]),
                               np.minimum(nodes[:-1, 1:], nodes[1:, 1:]))
            least = np.full((nx + 1, ny + 1), -np.inf)
            least[1:nx, 1:ny] = cells
            cache["least"] = least.ravel()
        return cache["least"]

    def window_least(self) -> np.ndarray:
        """The least over both distance fields and the 4 × 4 nodes of each 3 × 3 block of
        raster cells (i..i + 2, j..j + 2), flat, at i·(ny − 1) + j (−∞ where the block
        leaves the raster, NaN where a node is unmeasured), for
        :meth:`mplib.planning.costs.CostModel._stencil`. Cached."""
        cache = self._cache
        if "window" not in cache:
            nx, ny = self.data.shape[1:]
            nodes = np.minimum(self.data[0], self.data[1])
            padded = np.full((nx + 1, ny + 1), -np.inf)  # the cells, 2 more of −∞ per axis
            padded[:nx - 1, :ny - 1] = np.minimum(
                np.minimum(nodes[:-1, :-1], nodes[1:, :-1]),
                np.minimum(nodes[:-1, 1:], nodes[1:, 1:]))
            window = padded[:nx - 1, :ny - 1].copy()
            for di in range(3):
                for dj in range(3):
                    np.minimum(window, padded[di:di + nx - 1, dj:dj + ny - 1], out=window)
            cache["window"] = window.ravel()
        return cache["window"]

    def screen_rasters(self) -> ScreenRasters:
        """The rasters :meth:`mplib.planning.costs.CostModel.screen` looks up (cached)."""
        cache = self._cache
        if "screen" not in cache:
            free = np.minimum(self.data[0], self.data[1])
            free[[0, -1], :] = -np.inf
            free[:, [0, -1]] = -np.inf
            cache["screen"] = ScreenRasters(
                free.astype(np.float32).ravel(), self.data[2].astype(np.float32).ravel(),
                np.arctan2(self.data[4], self.data[3]).astype(np.float32).ravel())
        return cache["screen"]

    def nearest_node(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Flat index into :meth:`screen_rasters` of the node nearest to raster coordinates
        u = (X − X₀)/h, v = (Y − Y₀)/h; points off the raster get a border node."""
        nx, ny = self.data.shape[1:]
        # flat index computed in floating point (exact: nx·ny < 2²⁴), one integer conversion
        flat = np.clip(u, 0, nx - 1)
        np.rint(flat, out=flat)
        flat *= ny
        j = np.clip(v, 0, ny - 1)
        flat += np.rint(j, out=j)
        # through int32: numpy converts float32 -> int32 -> int64 faster than directly
        return flat.astype(np.int32).astype(np.int64)

    def on_road(self, centres: np.ndarray, radius: float) -> np.ndarray:
        """Whether footprint circles at ``centres`` (..., 2) are on the road."""
        return self.sample(centres, slice(0, 1))[0] >= radius

    def free(self, centres: np.ndarray, radius: float) -> np.ndarray:
        """Whether footprint circles at ``centres`` (..., 2) are on the road and clear."""
        f = self.sample(centres, slice(0, 2))
        return (f[0] >= radius) & (f[1] >= radius)

    def to_datasets(self) -> dict[str, np.ndarray]:
        """Datasets for the library (``fields/...``)."""
        out = {f"fields/{n}": self.data[k].astype(np.float32) for k, n in enumerate(NAMES)}
        out["fields/origin"] = self.origin.astype(float)
        out["fields/step"] = np.array([self.step])
        return out

    @classmethod
    def from_datasets(cls, datasets: dict[str, np.ndarray]) -> Fields:
        """Inverse of :meth:`to_datasets`."""
        data = np.stack([np.asarray(datasets[f"fields/{n}"], float) for n in NAMES])
        return cls(np.asarray(datasets["fields/origin"], float),
                   float(np.asarray(datasets["fields/step"]).ravel()[0]), data)


def rasterise(road, obstacles, reference, lo: np.ndarray, hi: np.ndarray, step: float, *,
              brute_force: bool = False, measured_within: float | None = None) -> Fields:
    """Sample the scenario geometry on the raster covering [lo, hi] (2,) [m].

    Tile by tile, each tile measured only against the geometry that can be nearest to it:
    the road clearance of a polygon or area road
    (:func:`~mplib.planning.geometry.raster_signed_distance`), the obstacle distance
    (:func:`~mplib.planning.geometry.raster_obstacle_distance`) and the projection onto the
    reference (:func:`~mplib.planning.geometry.raster_projection`). ``brute_force`` measures
    every node against all the geometry instead (the reference method, the same values).

    ``measured_within`` [m] measures only the tiles of a polygon or area road that hold a
    node within that distance off the road (:func:`~mplib.planning.geometry.off_road_tiles`),
    so the work scales with the road's area, not its bounding box's. On the other tiles
    the road clearance is an upper bound, −(the tile's least distance off the road), below
    −``measured_within``, and the obstacle distance and the reference fields are NaN (not
    measured). Every other node has the values of the whole raster. A check "clearance ≥ t"
    with t > −``measured_within`` + h·√2 then decides every point as on the whole raster:
    a point whose cell has a node on such a tile is, with every node of its cell, off the
    road by more than ``measured_within`` − h·√2 (the nodes are within h·√2 of each other),
    so its interpolated clearance is below t on both rasters. The other fields are read
    only at points such a check has passed (see :func:`measured_reach`).

    Parameters
    ----------
    road : mplib.planning.geometry.Road
    obstacles : mplib.planning.geometry.Obstacles
        All obstacles, as if present (a pop-up obstacle is planned around once it exists).
    reference : mplib.planning.geometry.Polyline or None
        The reference path; ``None`` gives zero offset and heading fields.
    lo, hi : array (2,)
        Corners of the raster [m].
    step : float
        Raster step h [m].
    """
    xs = np.arange(lo[0], hi[0] + 0.5 * step, step)
    ys = np.arange(lo[1], hi[1] + 0.5 * step, step)
    data = np.empty((len(NAMES), xs.size, ys.size))
    # a few rows of nodes at a time: the distances to a polygon's or polyline's segments
    # are (points × segments) temporaries, gigabytes for a lanelet network's whole box
    rows = max(1, RASTER_CHUNK // ys.size)
    if brute_force:
        for i in range(0, xs.size, rows):
            data[:, i:i + rows] = _sample_geometry(road, obstacles, reference, xs[i:i + rows], ys)
        return Fields(np.array([xs[0], ys[0]]), float(step), data)
    skip = None
    if road.polygon is None:  # a corridor: the few segments of its centre line, row by row
        for i in range(0, xs.size, rows):
            data[0, i:i + rows] = road.width / 2 - road.centerline.distance(
                _nodes(xs[i:i + rows], ys))
    else:
        rings = getattr(road.polygon, "rings", [road.polygon])
        if measured_within is not None:
            off_road = off_road_tiles(rings, xs, ys, measured_within)
            skip = ~np.isnan(off_road)
        data[0] = -raster_signed_distance(rings, xs, ys, skip=skip)
        if skip is not None:  # the tiles left out: the bound
            unmeasured = spread_tiles(skip, data.shape[1:])
            data[0][unmeasured] = -spread_tiles(off_road, data.shape[1:])[unmeasured]
    data[1] = raster_obstacle_distance(obstacles, NO_OBSTACLE_M, xs, ys, skip=skip)
    if reference is None:
        data[2:] = _no_reference(data.shape[1:])
    else:
        data[2:] = np.nan  # every tile not skipped is measured below
        for (tile_x, tile_y), proj in raster_projection(reference, xs, ys, skip=skip):
            data[2:, tile_x, tile_y] = proj.offset, np.cos(proj.heading), np.sin(proj.heading)
    return Fields(np.array([xs[0], ys[0]]), float(step), data)


def measured_reach(offsets: np.ndarray, step: float) -> float:
    """How far off the road [m] :func:`rasterise` must measure (``measured_within``) for
    the checks and costs of the DP and the planner to be those of the whole raster, with a
    footprint of circles at ``offsets`` [m] along the body axis and raster step h [m]:
    √2·(max|o| + 2h).

    The thresholds the road clearance is checked against are the footprint radius ρ > 0,
    :func:`~mplib.planning.dp.drivable_area`'s ρ − √2·min|o| and the body cover's
    ≥ −h/√2 (:func:`~mplib.planning.planner.start_raster_tolerance`), all above
    −√2·(max|o| + 2h) + h·√2, as :func:`rasterise` asks. The other fields are read at the
    CoG of a placement whose circles all passed (the costs), whose cell's nodes are within
    min|o| + 2h·√2 of a point on the road (a circle centre, h·√2 from its own cell's node
    on the road): measured.
    """
    return float(np.sqrt(2.0) * (np.abs(offsets).max() + 2.0 * step))


RASTER_CHUNK = 8192
"""Raster nodes :func:`rasterise` samples at once by brute force."""


def _nodes(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """The raster nodes xs × ys as points (xs.size, ys.size, 2)."""
    return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)


def _no_reference(shape: tuple[int, ...]) -> np.ndarray:
    """The offset, cos and sin fields (3, ...) without a reference path: zero heading."""
    return np.stack([np.zeros(shape), np.ones(shape), np.zeros(shape)])


def _sample_geometry(road, obstacles, reference, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """The fields (5, xs.size, ys.size) at the nodes xs × ys, every node against all the
    geometry (the brute-force method of :func:`rasterise`)."""
    pts = _nodes(xs, ys)
    if road.polygon is None:
        clearance = road.width / 2 - road.centerline.distance(pts)
    else:
        clearance = -road.polygon.signed_distance(pts)
    obstacle = np.minimum(obstacles.distance(pts), NO_OBSTACLE_M) if len(obstacles) else (
        np.full(pts.shape[:2], NO_OBSTACLE_M))
    if reference is None:
        return np.concatenate([[clearance, obstacle], _no_reference(pts.shape[:2])])
    proj = reference.project(pts)
    return np.stack([clearance, obstacle, proj.offset, np.cos(proj.heading),
                     np.sin(proj.heading)])
