"""The dynamic program of eq. 13 over an (X, Y, ψ, q) grid, solved offline (numpy only).

Stages and grid
    From a grid cell (X, Y, ψ) in trim q the actions are: coast in q for a time τ from the
    coasting-time grid (eq. 5), or start a maneuver p (eq. 7) or a clothoid lane change
    (eq. 8–10) out of q. A pair (τ_q, p) of eq. 13 is the sequence "coast τ, then p", so
    the minimum over pairs is the same while each stage is priced once; the obstacle term
    of eq. 11, evaluated at the end of coasting, is charged when the maneuver starts. Every
    action is placed by the SE(2) group action, checked with the vehicle's footprint along
    its whole path, and priced along it (:class:`~mplib.planning.costs.CostModel`).

Interpolation
    A successor pose (X', Y', ψ') falls between nodes; J there is the trilinear
    interpolation of the 8 surrounding nodes (ψ periodic), renormalised over the corners
    where J is finite (a successor next to an unreachable cell keeps the value of its
    reachable neighbours; the successor pose itself has been checked free). The error is
    O(h²·|∇²J|) for grid steps h where J is smooth; near the edge of the reachable set the
    renormalisation makes it first order. The runtime planner follows J with exact
    placements, so grid error changes which plan is chosen, never whether a chosen plan is
    feasible; ``bench/bench_planning.py`` reports the gap between J at the start and the
    cost of the plan actually found.

Solution
    Value iteration (Bellman–Ford on the transition list): J = 0 on the target set, ∞
    elsewhere, then J ← min over transitions of cost + J(successor), all cells at once with
    numpy, until no value changes by more than ``tol`` and no cell becomes reachable.
    Costs are positive, so it converges in at most as many sweeps as the longest optimal
    plan has stages. A sweep re-interpolates only the transitions that read a state whose
    value changed in the previous one, found through a reverse index built once
    (:class:`SweepIndex`: state → the transitions with a corner of nonzero weight there),
    and takes the minimum again only at those transitions' sources (the other totals and
    minima would repeat their numbers), so it is Jacobi exactly at a fraction of the work;
    ``method="jacobi"`` re-evaluates everything. A state's actions are placed only once one
    of its successors may read a state that has just become finite (:class:`LazyStarts`,
    ``method="lazy"``, the default): the same sweeps, and a state no reachable state leads
    to is never placed.

Drivable area
    Only the (X, Y) columns where the footprint is free at some heading are indexed
    (:class:`GridArea`): J and every per-state array have the shape
    (n_trims, n_columns, npsi), so cost and memory grow with the road's area, not its
    bounding box. Columns are found from the road-clearance raster first (a conservative
    bound, :func:`drivable_area`), then the footprint is checked on those alone. A corner
    off the indexed area is exactly what it was in the box layout, an unreachable corner
    (J = ∞ on a cell that is not free), so J and the best actions are those of the box
    grid bit for bit (``GridArea.box`` indexes every column: the reference).

Memory
    The transitions are stored once, grouped by (trim, action) so that the minimum over a
    state's actions needs no sort, with int32 corner indices and the successor's position in
    its cell (3 numbers, not 8 weights); starts
    are placed and cells checked in chunks, so no temporary is grid-sized. The sweep index
    adds 36 B per transition (8 int32 reader entries and the by-source order) and its
    build's sorting temporaries, one corner slot at a time (:data:`TRANSITION_BYTES`).
"""

from __future__ import annotations

import functools
import itertools
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from mplib.errors import MemoryBudgetError
from mplib.memory import PeakMemory
from mplib.planning.actions import Action
from mplib.planning.costs import CostModel
from mplib.planning.geometry import TargetSet, compose, place_path, wrap_angle
from mplib.progress import Progress, Step

_CORNERS = tuple(np.array(c, bool) for c in zip(*[(a, b, c) for a in (0, 1)
                                                    for b in (0, 1) for c in (0, 1)],
                                                  strict=True))
"""Whether each of the 8 corners of a grid cell is at i + 1, j + 1, k + 1."""

@dataclass(frozen=True)
class GridArea:
    """The (X, Y) columns of a grid that the DP indexes.

    Attributes
    ----------
    columns : ndarray (nx, ny) int32
        Compact index of each column, −1 off the indexed area; the indexed columns are
        numbered 0, 1, … in (X, Y) row-major order.
    """

    columns: np.ndarray

    @classmethod
    def from_mask(cls, keep: np.ndarray) -> GridArea:
        """The area of the columns where ``keep`` (nx, ny) is true."""
        columns = np.full(keep.shape, -1, np.int32)
        columns[keep] = np.arange(int(np.count_nonzero(keep)), dtype=np.int32)
        return cls(columns)

    @classmethod
    def box(cls, nx: int, ny: int) -> GridArea:
        """Every column of an (nx, ny) grid: the bounding-box layout (the reference)."""
        return cls.from_mask(np.ones((nx, ny), bool))

    @functools.cached_property
    def n_columns(self) -> int:
        return int(np.count_nonzero(self.columns >= 0))

    @functools.cached_property
    def ij(self) -> tuple[np.ndarray, np.ndarray]:
        """Grid indices (i, j) of the indexed columns, each (n_columns,), in index order."""
        i, j = np.nonzero(self.columns >= 0)
        return i, j

    def to_box(self, values: np.ndarray, fill) -> np.ndarray:
        """Per-column ``values`` (n_columns, ...) spread on the grid (nx, ny, ...), ``fill``
        off the area."""
        out = np.full((*self.columns.shape, *values.shape[1:]), fill, values.dtype)
        out[self.ij] = values
        return out


@dataclass
class ValueProblem:
    """Everything eq. 13 needs on a grid.

    Attributes
    ----------
    x, y, psi : ndarray
        Grid nodes [m, m, rad]; ψ periodic on (−π, π] with uniform step.
    trims : list of str
    actions : dict[str, list[Action]]
        Per trim (in ``trims`` order).
    costs : CostModel
    target : callable
        ``target(poses)``: whether poses (M, 3) [m, m, rad] are in the target set (M,).
    min_reachable_weight : float
        Share of a successor's interpolation weight that must lie on reachable corners for
        it to count as reachable. All 8 corners (1.0) shrinks the reachable set by a cell
        at every stage, which erases the thin reachable sets of multi-stage plans such as
        the drifting corner; any finite corner (→ 0) leaks values a cell past the edge of
        the reachable set (on corner_drift J at the start then underestimates the cost by
        85 % and the planner's look-ahead walks into dead ends). The default 0.75 keeps J
        within 2 % of the plan's cost there; the planner's exact checks and backtracking
        absorb the rest.
    path_targets : sequence of TargetSet
        The goal states whose pose sets a transition also reaches by passing through them
        (tested exactly at every sample of its placed path, about 1 m apart), as the
        planner meets a goal inside a primitive: such a transition's successor counts as a
        target state (J = 0), at the whole action's cost. Without them (default) only a
        successor in the target cells reaches the target, and a narrow goal that is crossed
        at an angle (a 2 × 2.5 m region ±5° met mid-turn) is met by next to no primitive end.
    area : GridArea, optional
        The indexed columns; default :func:`drivable_area` (computed at construction).
    max_memory_bytes : float, optional
        Refuse (:class:`~mplib.errors.MemoryBudgetError`) a grid whose indexed states
        surely need more, before the footprint is checked on its columns.
    """

    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    trims: list[str]
    actions: dict[str, list[Action]]
    costs: CostModel
    target: Callable[[np.ndarray], np.ndarray]
    min_reachable_weight: float = 0.75
    area: GridArea | None = None
    max_memory_bytes: float | None = None
    path_targets: Sequence[TargetSet] = ()

    def __post_init__(self) -> None:
        if self.area is None:
            self.area = drivable_area(self)

    @property
    def indexed_area(self) -> GridArea:
        """:attr:`area`, which construction always sets."""
        assert self.area is not None  # __post_init__ sets it
        return self.area

    def actions_names(self) -> list[str]:
        """Names of the maneuvers (and the clothoid) the actions use, each once."""
        return list(dict.fromkeys(a.name for q in self.trims for a in self.actions[q]
                                  if a.kind != "coast"))

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(n_trims, nx, ny, npsi): the bounding box."""
        return (len(self.trims), self.x.size, self.y.size, self.psi.size)

    @property
    def state_shape(self) -> tuple[int, int, int]:
        """(n_trims, n_columns, npsi): the indexed states, the shape of J."""
        return (len(self.trims), self.indexed_area.n_columns, self.psi.size)

    @property
    def n_cells(self) -> int:
        """Indexed (X, Y, ψ) cells."""
        return self.indexed_area.n_columns * self.psi.size

    def cell_poses(self, cells: np.ndarray) -> np.ndarray:
        """Poses (M, 3) [m, m, rad] of flat (column, ψ) cell indices (M,)."""
        return column_poses(self.x, self.y, self.psi, self.indexed_area, cells)

    def target_cells(self, chunk: int = 16384) -> np.ndarray:
        """Whether each indexed cell's pose is in the target set (n_cells,), ``chunk``
        cells at a time."""
        out = np.empty(self.n_cells, bool)
        for lo in range(0, self.n_cells, chunk):
            cells = np.arange(lo, min(lo + chunk, self.n_cells))
            out[cells] = self.target(self.cell_poses(cells))
        return out

    def value_at(self, J: np.ndarray, poses: np.ndarray, trims: np.ndarray) -> np.ndarray:
        """Interpolated J (n_trims, n_columns, npsi) at poses (M, 3) in trims (M,) (indices);
        ∞ outside the grid or where the successor counts as unreachable."""
        poses = np.asarray(poses, float).reshape(-1, 3)
        idx, w, inside = self.interpolation(poses)
        vals = interpolate(J.ravel(), offset_corners(idx, np.asarray(trims)[:, None]
                                                     * self.n_cells), w,
                           self.min_reachable_weight)
        return np.where(inside, vals, np.inf)

    def interpolation(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Corner cell indices (M, 8) (−1 off the area), weights (M, 8) and an in-domain
        mask for poses (M, 3)."""
        idx, frac, inside = self.corners_and_fractions(poses)
        return idx, corner_weights(frac), inside

    def corners_and_fractions(self, poses: np.ndarray
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Corner cell indices (M, 8) into the indexed cells (−1 for a corner off the area),
        the position in the cell (M, 3) (X, Y, ψ, each in [0, 1] inside the grid) and an
        in-domain mask for poses (M, 3)."""
        origin, inv_step, last_cell, column_offsets = self._grid_constants
        npsi = self.psi.size
        g = np.subtract(poses.T, origin, order="C")  # grid coordinates (3, M)
        g *= inv_step
        g[2] %= npsi
        cell = np.minimum(np.maximum(np.floor(g), 0), last_cell)  # ψ: np.mod may round up
        frac = g - cell
        inside = (np.abs(frac[:2] - 0.5) <= 0.5).all(axis=0)  # in [0, 1] on the grid
        i, j, k = cell.astype(np.int64)
        column = self.indexed_area.columns.ravel().take((i * self.y.size + j)[:, None]
                                                        + column_offsets)
        idx = column * npsi + (k[:, None] + _CORNERS[2]) % npsi
        return np.where(column >= 0, idx, -1), frac.T, inside

    @functools.cached_property
    def _grid_constants(self) -> tuple[np.ndarray, ...]:
        """Grid origin and inverse steps (3, 1), the last cell (3, 1), and the flat offsets
        of a cell's 8 corner columns in the (nx, ny) column map."""
        x, y, psi = self.x, self.y, self.psi
        origin = np.array([[x[0]], [y[0]], [psi[0]]])
        inv_step = np.array([[1 / (x[1] - x[0])], [1 / (y[1] - y[0])], [psi.size / (2 * np.pi)]])
        last_cell = np.array([[x.size - 2], [y.size - 2], [psi.size - 1]])
        di, dj, _ = _CORNERS
        return origin, inv_step, last_cell, di * y.size + dj


def column_poses(x: np.ndarray, y: np.ndarray, psi: np.ndarray, area: GridArea,
                 cells: np.ndarray) -> np.ndarray:
    """Poses (M, 3) [m, m, rad] of flat (column, ψ) indices (M,) of ``area``'s cells."""
    column, k = np.divmod(cells, psi.size)
    i, j = area.ij
    return np.stack([x[i[column]], y[j[column]], psi[k]], axis=1)


def offset_corners(corners: np.ndarray, offset: np.ndarray | int) -> np.ndarray:
    """Corner indices moved by ``offset`` (a trim's first state), −1 kept."""
    return np.where(corners >= 0, corners + offset, -1)


def drivable_area(problem: ValueProblem, chunk: int = 16384) -> GridArea:
    """The columns with at least one cell whose footprint is on the road (obstacles aside,
    so that one area serves the value functions with and without pop-up obstacles).

    A column is a candidate if the road clearance at its node is at least
    ρ − √2·min|o| (ρ the footprint radius, o the circle offsets along the body axis): the
    bilinear raster of a 1-Lipschitz distance has slope ≤ 1 along each axis, so ≤ √2, and
    a footprint on the road has a circle at |o| from the node with clearance ≥ ρ. The
    footprint is then checked only on the candidates' cells, ``chunk`` at a time. Before
    that, the columns with clearance ≥ ρ + √2·max|o| (on the road at every heading, so
    surely kept) give a lower bound that :attr:`ValueProblem.max_memory_bytes` is checked
    against (:class:`~mplib.errors.MemoryBudgetError`).
    """
    c, x, y = problem.costs, problem.x, problem.y
    clearance = np.empty((x.size, y.size))
    rows = max(1, chunk // y.size)
    for i in range(0, x.size, rows):
        X, Y = np.meshgrid(x[i:i + rows], y, indexing="ij")
        clearance[i:i + rows] = c.fields.sample_coords(np.stack([X, Y]), slice(0, 1))[0]
    offsets = np.abs(c.offsets)
    sure = int(np.count_nonzero(clearance >= c.radius + np.sqrt(2) * float(offsets.max())))
    check_memory((len(problem.trims), sure, problem.psi.size),
                 sum(len(problem.actions[q]) for q in problem.trims),
                 problem.max_memory_bytes, box_columns=x.size * y.size)
    candidates = GridArea.from_mask(clearance >= c.radius - np.sqrt(2) * float(offsets.min()))
    on_road = cells_where(problem, candidates, c.pose_on_road, chunk)
    return GridArea.from_mask(candidates.to_box(np.any(on_road, axis=1), False))


CELL_TARGET_POINTS = 3
"""Points per axis at which :func:`cell_target` tests a cell (node − ½ step, node, + ½ step)."""


def cell_target(contains: Callable[[np.ndarray], np.ndarray], x: np.ndarray, y: np.ndarray,
                psi: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """The DP's target test ``cell`` on the grid nodes x, y, psi: a node is a target state
    when any of the 3 × 3 × 3 points of its cell (the node ± half a step in X, Y and ψ) is
    in the target set ``contains`` tests.

    For a target set only a few grid steps wide (a CommonRoad goal polygon of 2 × 2.5 m with a
    ±5° heading interval holds 4 nodes of a 1 m / 10° grid) the node test leaves too few
    target nodes for any interpolated successor to count as reaching them; the cell test
    makes J a slight underestimate next to the target instead. The planner still tests
    arrival exactly.
    """
    u = np.linspace(-0.5, 0.5, CELL_TARGET_POINTS)
    offsets = np.stack(np.meshgrid(u, u, u, indexing="ij"), axis=-1).reshape(-1, 3)
    offsets = offsets * np.array([x[1] - x[0], y[1] - y[0], psi[1] - psi[0]])

    def test(poses: np.ndarray) -> np.ndarray:
        poses = np.asarray(poses, float)
        return np.any(contains(poses[..., None, :] + offsets), axis=-1)

    return test


def product_cell_target(target: TargetSet, x: np.ndarray, y: np.ndarray, psi: np.ndarray
                        ) -> Callable[[np.ndarray], np.ndarray]:
    """:func:`cell_target` of a :class:`~mplib.planning.geometry.TargetSet`, the same test
    with each distinct position of the poses asked for once.

    The set is a product of positions and headings, and so are the 3 × 3 × 3 points of a
    cell, so one of them is in the set iff one of its 3 × 3 positions is in the position
    set and one of its 3 headings in the interval. Positions repeat at every heading of a
    column (36 times on a 10° grid), and the position test (a polygon) is the dear one.
    """
    u = np.linspace(-0.5, 0.5, CELL_TARGET_POINTS)
    offsets = np.stack(np.meshgrid(u, u, u, indexing="ij"), axis=-1).reshape(-1, 3)
    offsets = offsets * np.array([x[1] - x[0], y[1] - y[0], psi[1] - psi[0]])
    xy_offsets = offsets[::CELL_TARGET_POINTS, :2]  # the same numbers as in the 27
    psi_offsets = offsets[:CELL_TARGET_POINTS, 2]

    def test(poses: np.ndarray) -> np.ndarray:
        poses = np.asarray(poses, float)
        flat = poses.reshape(-1, 3)
        xy = np.ascontiguousarray(flat[:, :2])
        _, first, back = np.unique(xy.view(np.complex128).ravel(), return_index=True,
                                   return_inverse=True)
        at_position = np.any(target.position(xy[first][:, None, :] + xy_offsets), axis=1)
        at_heading = target.heading(flat[:, 2, None] + psi_offsets).any(axis=1)
        return (at_position[back.ravel()] & at_heading).reshape(poses.shape[:-1])

    return test


def corner_weights(frac: np.ndarray) -> np.ndarray:
    """Trilinear weights (M, 8) of the 8 corners from positions in the cell (M, 3)."""
    # (1 − f, f) on each axis, multiplied out in the order of _CORNERS (X outermost): the
    # products (w_X·w_Y)·w_ψ of the 8 corners with a third of the elementwise work
    u = np.stack([1 - frac, frac], axis=-1)  # (M, 3, 2)
    xy = u[:, 0, :, None] * u[:, 1, None, :]
    return (xy[:, :, :, None] * u[:, 2, None, None, :]).reshape(-1, 8)


@dataclass
class Transitions:
    """All feasible (cell, action) pairs, in groups of one trim and action each.

    Within a group every source appears once, so a group's minimum needs no sort.
    A successor is stored as its 8 corner indices (int32 in the ``compact`` layout, int64
    in the wide one) and its position in the cell (3 float64 rather than 8 weights: the
    weights are recomputed bit for bit, and rounded weights would move successors across the
    ``min_reachable_weight`` threshold, which grid-aligned successors sit on exactly).
    """

    src: np.ndarray        # flat index into (n_trims, n_columns, npsi)
    action: np.ndarray     # index into the source trim's action list
    cost: np.ndarray
    corners: np.ndarray    # flat indices into J (destination trim included; −1 off the
    #                        area), (T, 8)
    fractions: np.ndarray  # position of the successor in its cell, (T, 3)
    groups: np.ndarray     # offsets of the (trim, action) groups, (n_groups + 1,)
    road_blocked: int      # placements dropped because they leave the road
    obstacle_blocked: int  # ... because they first hit an obstacle (while on the road)

    @property
    def nbytes(self) -> int:
        """Memory held [bytes]."""
        return sum(a.nbytes for a in (self.src, self.action, self.cost, self.corners,
                                      self.fractions))

    @property
    def weights(self) -> np.ndarray:
        """Interpolation weights of the corners (T, 8)."""
        return corner_weights(self.fractions)

    def group_slices(self) -> list[slice]:
        """One slice per non-empty (trim, action) group."""
        return [slice(int(a), int(b)) for a, b in zip(self.groups[:-1], self.groups[1:],
                                                       strict=True) if b > a]


@dataclass
class ValueFunction:
    """The solved DP.

    Attributes
    ----------
    J : ndarray (n_trims, n_columns, npsi) float32
        Cost to go on the indexed states (:class:`GridArea`); ∞ where the target cannot be
        reached.
    best_action : ndarray (n_trims, n_columns, npsi) int16
        Index into the trim's action list of the minimiser; −1 where none (and in the
        target set, where the plan ends).
    iterations : int
        Value-iteration sweeps done.
    residual : float
        Largest change of a finite value in the last sweep.
    converged : bool
        The last sweep changed no finite value by more than ``tol`` and made no state
        newly reachable; False: the sweeps stopped at ``max_iterations``.
    status : str
        ``"converged"`` or ``"max_iterations"``.
    message : str
        The status in words, with the residual and the tolerance.
    reachable_fraction : float
        Share of the free (footprint on the road and clear) grid states with finite J.
    free_fraction : float
        Share of all grid states (of the bounding box) that are free.
    memory_bytes : int
        Peak memory the solve took, measured (:class:`~mplib.memory.PeakMemory`: the rise
        of resident memory) [bytes].
    wall_time : float
        [s].
    road_blocked, obstacle_blocked : int
        Placements dropped for leaving the road / for a collision (of those made).
    states_placed, states_placeable : int
        The (trim, cell) states whose actions were placed, of those that have actions (free,
        outside the target); fewer with lazy placement (``method="lazy"``).
    stage_times : dict
        ``{"transitions": s, "sweeps": s}``: placing, checking and pricing the actions, and
        value iteration [s].
    """

    J: np.ndarray
    best_action: np.ndarray
    iterations: int
    residual: float
    converged: bool
    status: str
    message: str
    reachable_fraction: float
    free_fraction: float
    memory_bytes: int
    wall_time: float
    road_blocked: int
    obstacle_blocked: int
    stage_times: dict[str, float] = field(default_factory=dict)
    states_placed: int = 0
    states_placeable: int = 0


TRANSITION_BYTES = 4 + 2 + 8 + 8 * 4 + 3 * 8 + 8 + 4 + 8 * 4 + 4 + 5 * 8
"""Peak bytes per stored transition, while the sweep index is built: source (int32), action,
cost, 8 corners (int32) and the position in the cell (3 float64); its total and its source's
position (int32); its 8 entries in the readers and 1 in the by-source order of the
:class:`SweepIndex` (int32); the index's sorting temporaries (5 int64 per corner slot)."""
CELL_BYTES = 1 + 1
"""Bytes per indexed (X, Y, ψ) cell before any transition: its free and target masks."""
STATE_BYTES = 3 * 8 + 4 + 2 + 2 + 8 + 1 + 3 * 8
"""Bytes per (trim, cell) state: J, its update, the group minima, the float32 copy, the best
action and the changed / target masks; J with ∞ as 0 and its finite mask (what a sweep
gathers); the sweep index's start of each state's readers and its two counters while it is
built (int64)."""
COLUMN_BYTES = 4
"""Bytes per (X, Y) column of the bounding box: its entry in the column map (int32)."""


def memory_estimate(shape: tuple[int, int, int], n_actions: int, n_starts: int = 0,
                    box_columns: int = 0) -> int:
    """Bytes a solve on (n_trims, n_columns, npsi) indexed states needs at its peak [bytes].

    ``box_columns`` (nx·ny) adds the column map. With ``n_starts = 0`` only the cells and
    states: a lower bound, known before anything is placed. With the number of free,
    non-target cells it adds every one of the ``n_actions`` actions (summed over trims)
    from each: an upper bound. The bounding-box layout is ``shape = (n_trims, nx·ny, npsi)``.
    """
    nq, ncol, npsi = shape
    ncell = ncol * npsi
    return (box_columns * COLUMN_BYTES + ncell * CELL_BYTES + nq * ncell * STATE_BYTES
            + n_starts * n_actions * TRANSITION_BYTES)


def check_memory(shape: tuple[int, int, int], n_actions: int, max_bytes: float | None,
                 n_starts: int = 0, box_columns: int = 0) -> None:
    """Refuse indexed states whose :func:`memory_estimate` exceeds ``max_bytes`` (None: no
    limit).

    Raises
    ------
    MemoryBudgetError
    """
    if max_bytes is None:
        return
    need = memory_estimate(shape, n_actions, n_starts, box_columns)
    if need > max_bytes:
        states = int(np.prod(shape, dtype=float))
        what = (f"at least {need / 2**20:,.0f} MiB for its {states:,.0f} states" if not n_starts
                else f"up to {need / 2**20:,.0f} MiB ({states:,.0f} states, {n_actions} actions "
                f"from {n_starts:,} free cells)")
        raise MemoryBudgetError(
            f"the DP grid needs {what}, more than the budget of {max_bytes / 2**20:,.0f} MiB: "
            "coarsen the grid or raise the budget (--max-memory-mb)")


def check_problem_memory(problem: ValueProblem, max_bytes: float | None, n_starts: int = 0) -> None:
    """:func:`check_memory` for a problem's indexed states."""
    check_memory(problem.state_shape, sum(len(problem.actions[q]) for q in problem.trims),
                 max_bytes, n_starts, problem.x.size * problem.y.size)


START_CHUNK = 4096
"""Start poses placed at once by :func:`build_transitions`."""


def free_cells(problem: ValueProblem, chunk: int = 16384) -> np.ndarray:
    """Whether the footprint at each indexed cell's pose is on the road and clear
    (n_columns, npsi), checked ``chunk`` cells at a time (the footprint samples of all cells
    at once would be the solve's largest array)."""
    return cells_where(problem, problem.indexed_area, problem.costs.pose_free, chunk)


def cells_where(problem: ValueProblem, area: GridArea, test, chunk: int) -> np.ndarray:
    """``test(poses)`` at the cells of ``area`` (n_columns, npsi), ``chunk`` at a time."""
    npsi = problem.psi.size
    ncell = area.n_columns * npsi
    out = np.empty(ncell, bool)
    for lo in range(0, ncell, chunk):
        cells = np.arange(lo, min(lo + chunk, ncell))
        out[cells] = test(column_poses(problem.x, problem.y, problem.psi, area, cells))
    return out.reshape(area.n_columns, npsi)


def path_meets(targets: Sequence[TargetSet], starts: np.ndarray, action: Action) -> np.ndarray:
    """Whether ``action`` placed at each start pose (M, 3) passes through one of the
    ``targets`` at a sample of its path (M,); only the starts within the path's reach of a
    target's box are placed."""
    path = action.path
    reach = float(np.hypot(path[:, 0], path[:, 1]).max())
    hit = np.zeros(starts.shape[0], bool)
    for target in targets:
        near = ((starts[:, 0] >= target.x[0] - reach) & (starts[:, 0] <= target.x[1] + reach)
                & (starts[:, 1] >= target.y[0] - reach) & (starts[:, 1] <= target.y[1] + reach))
        k = np.flatnonzero(near & ~hit)
        if k.size:
            placed = compose(starts[k, None, :], path[None, :, :])
            hit[k] = target.contains(placed).any(axis=1)
    return hit


def build_transitions(problem: ValueProblem, progress: Progress | None = None,
                      max_bytes: float | None = None,
                      compact: bool = True) -> tuple[Transitions, np.ndarray]:
    """Place, check and price every action from every free, non-target indexed state.

    Returns the transitions (grouped by trim and action, see :class:`Transitions`; int32
    indices unless ``compact`` is False) and the free mask (n_columns, npsi).

    Raises
    ------
    MemoryBudgetError
        If :func:`memory_estimate` exceeds ``max_bytes`` (checked before allocating, and
        again once the free cells are known).
    """
    starts = Starts.of(problem, max_bytes, compact)
    everything = np.flatnonzero(starts.placeable)
    return starts.place(everything, progress), starts.free.reshape(
        problem.indexed_area.n_columns, problem.psi.size)


@dataclass
class Starts:
    """The states actions are placed from, and how: every free cell outside the target, in
    every trim (a target state has J = 0 and no transitions).

    Attributes
    ----------
    problem : ValueProblem
    free : ndarray (n_cells,) bool
        The cells whose footprint is on the road and clear.
    in_target : ndarray (n_cells,) bool
        The cells in the target set (:meth:`ValueProblem.target_cells`).
    placeable : ndarray (n_trims · n_cells,) bool
        The states with transitions: free and outside the target.
    sink : int or None
        A free target cell that a path through a goal state (``path_targets``) leads to.
    index_dtype : numpy dtype
        Of the transitions' source and corner indices.
    """

    problem: ValueProblem
    free: np.ndarray
    in_target: np.ndarray
    placeable: np.ndarray
    sink: int | None
    index_dtype: type

    @classmethod
    def of(cls, problem: ValueProblem, max_bytes: float | None = None,
           compact: bool = True) -> Starts:
        """The starts of ``problem``; refused (:class:`~mplib.errors.MemoryBudgetError`)
        where placing every action from all of them could exceed ``max_bytes``."""
        p = problem
        check_problem_memory(p, max_bytes)
        index_dtype = np.int32 if compact else np.int64
        if compact and len(p.trims) * p.n_cells >= 2**31:
            index_dtype = np.int64
        free = free_cells(p).ravel()
        in_target = p.target_cells()
        startable = free & ~in_target
        # a free target cell: J = 0 there in every trim, so a successor whose 8 corners all
        # read it is a target state (a path through a goal state, see ``path_targets``)
        sinks = np.flatnonzero(free & in_target)
        sink = int(sinks[0]) if sinks.size and p.path_targets else None
        check_problem_memory(p, max_bytes, int(np.count_nonzero(startable)))
        return cls(p, free, in_target, np.tile(startable, len(p.trims)), sink, index_dtype)

    def place(self, states: np.ndarray, progress: Progress | None = None) -> Transitions:
        """Place, check and price every action of each state's trim from ``states``
        (sorted flat indices into (n_trims, n_cells), all placeable); the groups are those
        of every (trim, action), each in the order of ``states`` (the same layout for any
        subset of the states)."""
        p = self.problem
        ncell = p.n_cells
        trim_of, cells = np.divmod(states, ncell)
        parts: dict[str, list[np.ndarray]] = {k: [] for k in ("src", "act", "cost", "idx", "w")}
        road_blocked = obstacle_blocked = 0
        placed, n_actions = 0, sum(len(p.actions[q]) for q in p.trims)
        if progress is not None:
            progress(Step("transitions", 0, n_actions))
        for qi, q in enumerate(p.trims):
            start_cells = cells[trim_of == qi]
            starts = p.cell_poses(start_cells)
            for ai, action in enumerate(p.actions[q]):
                to = p.trims.index(action.to_trim)
                # the starts in chunks: evaluate's footprint samples of all starts at once
                # would be the solve's largest arrays
                # (an empty first chunk: there may be nothing to place from this trim)
                chunks = [(np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 8), np.int64),
                           np.zeros((0, 3)))]
                for lo in range(0, starts.shape[0], START_CHUNK):
                    cost, ok, end, hit = p.costs.evaluate(starts[lo:lo + START_CHUNK], action)
                    obstacle_blocked += int(np.sum(hit))
                    road_blocked += int(np.sum(~ok & ~hit))
                    keep = np.flatnonzero(ok)
                    idx, w, inside = p.corners_and_fractions(end[keep])
                    if self.sink is not None:
                        through = path_meets(p.path_targets, starts[lo:lo + START_CHUNK][keep],
                                             action)
                        idx[through], inside = self.sink, inside | through
                    chunks.append((keep[inside] + lo, cost[keep[inside]], idx[inside],
                                   w[inside]))
                keep, cost, idx, w = (np.concatenate(c) for c in zip(*chunks, strict=True))
                parts["src"].append((qi * ncell + start_cells[keep]).astype(self.index_dtype))
                parts["act"].append(np.full(keep.size, ai, np.int16))
                parts["cost"].append(cost)
                parts["idx"].append(offset_corners(idx, to * ncell).astype(self.index_dtype))
                parts["w"].append(w)
                placed += 1
                if progress is not None:
                    progress(Step("transitions", placed, n_actions))
        groups = np.r_[0, np.cumsum([a.size for a in parts["src"]])]
        # one field at a time, each group's pieces freed once joined: no second full copy
        joined = {k: np.concatenate(parts.pop(k)) for k in list(parts)}
        return Transitions(
            src=joined["src"], action=joined["act"], cost=joined["cost"], corners=joined["idx"],
            fractions=joined["w"], groups=groups, road_blocked=road_blocked,
            obstacle_blocked=obstacle_blocked,
        )


LAZY_SHARE = 0.5
"""Share of the placeable states beyond which :class:`LazyStarts` places all the rest at
once: past it, placing lazily saves at most as much again, and each placement round costs a
call per action."""
PREDECESSOR_SLACK_CELLS = 1e-6
"""Slack η [grid cells] of :class:`Predecessors`' position offsets: far above the rounding
of a successor's grid coordinate (~10⁻¹¹ cells), far below a cell."""
PREDECESSOR_CHUNK = 16384
"""States whose possible readers :meth:`Predecessors.readers` expands at once."""


@dataclass(frozen=True)
class Predecessors:
    """Which states may read a state (a superset): the grid is regular, so from a node
    (i, j, k) in trim q an action's successor lies at a fixed offset, and its corners at
    (i + Δi, j + Δj, k′), with k′ exact (the successor's heading does not depend on the
    node) and Δi, Δj each one of two (three where the offset is within
    :data:`PREDECESSOR_SLACK_CELLS` of a whole cell, which covers the rounding).

    Attributes
    ----------
    start : ndarray (n_trims · npsi + 1,)
        CSR over the keys q′ · npsi + k′ of a corner's trim and heading: the entries of key
        c are ``start[c]:start[c + 1]``.
    trim, heading, di, dj : ndarray
        Per entry: the source's trim and heading, and the corner's offset from the source's
        node.
    """

    start: np.ndarray
    trim: np.ndarray
    heading: np.ndarray
    di: np.ndarray
    dj: np.ndarray

    @classmethod
    def of(cls, problem: ValueProblem) -> Predecessors:
        """The table of ``problem``'s actions (feasibility aside)."""
        p = problem
        npsi = p.psi.size
        origin, inv_step, last_cell, _ = p._grid_constants
        nodes = np.c_[np.full(npsi, p.x[0]), np.full(npsi, p.y[0]), p.psi]
        heads = np.arange(npsi)
        keys, trims, headings, dis, djs = [], [], [], [], []
        for qi, q in enumerate(p.trims):
            for action in p.actions[q]:
                to = p.trims.index(action.to_trim)
                end = place_path(nodes, action.path[-1:])[:, 0]
                end[:, 2] = wrap_angle(end[:, 2])  # as CostModel.evaluate returns it
                g = np.subtract(end.T, origin, order="C")  # as corners_and_fractions
                g *= inv_step
                g[2] %= npsi
                k0 = np.minimum(np.maximum(np.floor(g[2]), 0), last_cell[2]).astype(np.int64)
                # per heading, the offsets lo … hi + 1 on each axis (2 or 3 of them)
                lo = np.floor(g[:2] - PREDECESSOR_SLACK_CELLS).astype(np.int64)
                hi = np.floor(g[:2] + PREDECESSOR_SLACK_CELLS).astype(np.int64)
                step = np.arange(3)
                di = lo[0][:, None, None, None] + step[None, :, None, None]
                dj = lo[1][:, None, None, None] + step[None, None, :, None]
                dk = np.arange(2)[None, None, None, :]
                shape = (npsi, 3, 3, 2)
                valid = np.broadcast_to((di <= hi[0][:, None, None, None] + 1)
                                        & (dj <= hi[1][:, None, None, None] + 1), shape)
                keys.append(np.broadcast_to(to * npsi + (k0[:, None, None, None] + dk) % npsi,
                                            shape)[valid])
                trims.append(np.full(int(np.count_nonzero(valid)), qi))
                headings.append(np.broadcast_to(heads[:, None, None, None], shape)[valid])
                dis.append(np.broadcast_to(di, shape)[valid])
                djs.append(np.broadcast_to(dj, shape)[valid])
        if not keys:
            empty = np.zeros(0, np.int64)
            return cls(np.zeros(len(p.trims) * npsi + 1, np.int64), empty, empty, empty, empty)
        key = np.concatenate(keys)
        order = np.argsort(key, kind="stable")
        start = np.r_[0, np.cumsum(np.bincount(key, minlength=len(p.trims) * npsi))]
        return cls(start, *(np.concatenate(a)[order] for a in (trims, headings, dis, djs)))

    def readers(self, problem: ValueProblem, states: np.ndarray) -> Iterator[np.ndarray]:
        """The states (flat, repeats possible) from which an action may have a successor
        with a corner at one of ``states`` (flat indices into (n_trims, n_cells)), for
        :data:`PREDECESSOR_CHUNK` of them at a time."""
        p = problem
        npsi, ncell = p.psi.size, p.n_cells
        columns = p.indexed_area.columns
        ci, cj = p.indexed_area.ij
        for lo in range(0, states.size, PREDECESSOR_CHUNK):
            q, cell = np.divmod(states[lo:lo + PREDECESSOR_CHUNK], ncell)
            column, k = np.divmod(cell, npsi)
            first = self.start[q * npsi + k]
            counts = self.start[q * npsi + k + 1] - first
            entry = _ranges(first, counts)
            member = np.repeat(np.arange(q.size), counts)
            i = ci[column[member]] - self.di[entry]
            j = cj[column[member]] - self.dj[entry]
            on = (i >= 0) & (i < columns.shape[0]) & (j >= 0) & (j < columns.shape[1])
            entry, column = entry[on], columns[i[on], j[on]].astype(np.int64)
            indexed = column >= 0
            entry, column = entry[indexed], column[indexed]
            yield self.trim[entry] * ncell + column * npsi + self.heading[entry]


class LazyStarts:
    """Places a state's actions only once a successor of it may read a state that has just
    become reachable (``method="lazy"`` of :func:`solve`).

    Value iteration from J = ∞ makes a state finite only through a transition with a
    corner that became finite the sweep before (a total stays ∞ while all its corners are),
    so a state's transitions, placed at the first sweep after one of its corners became
    finite, give the totals and minima that placing them all before the first sweep gives:
    the same sweeps, J and best actions bit for bit, and a state no reachable state leads
    to is never placed (J = ∞ there either way). The first round places the readers of the
    target states and, with ``path_targets``, the states from which a path may pass through
    a goal state (:meth:`_through_goals`). Everything is placed at once where the targets
    outnumber the placeable states or the paths through a goal would be more than all of
    them, and the rest once the states placed and to place exceed :data:`LAZY_SHARE` of all.
    """

    def __init__(self, problem: ValueProblem, starts: Starts,
                 progress: Progress | None = None) -> None:
        self.problem, self.starts, self.progress = problem, starts, progress
        self.predecessors = Predecessors.of(problem)
        self.placed = np.zeros(starts.placeable.size, bool)
        self._wanted = np.zeros(starts.placeable.size, bool)  # a round's, cleared after it
        self.n_placeable = int(np.count_nonzero(starts.placeable))
        self.n_placed = 0
        self.seconds = 0.0

    def first(self, targets: np.ndarray) -> Transitions | None:
        """The transitions of the readers of the states ``targets`` (J = 0), and of the
        states a path from which may pass through a goal state."""
        if targets.size > self.n_placeable:  # expanding their readers would cost more
            return self._place([np.flatnonzero(self.starts.placeable)])
        wanted = self.predecessors.readers(self.problem, targets)
        if self.starts.sink is not None:
            through = self._through_goals()
            if through is None:  # about everything: place it all
                return self._place([np.flatnonzero(self.starts.placeable)])
            wanted = itertools.chain(wanted, [through])
        return self._place(wanted)

    def _through_goals(self) -> np.ndarray | None:
        """The states (flat, repeats possible) from which an action's path may pass
        through a goal state (a superset of :func:`path_meets`): a sample of it, placed at
        the state's node, in the goal's box (within :data:`PREDECESSOR_SLACK_CELLS` of a
        cell) with its heading (exact: a sample's heading does not depend on the node) in
        the goal's interval; None where they would be more than all the placeable states."""
        p = self.problem
        npsi, ncell = p.psi.size, p.n_cells
        columns = p.indexed_area.columns
        steps = (p.x[1] - p.x[0], p.y[1] - p.y[0])
        nodes = np.c_[np.zeros((npsi, 2)), p.psi]
        eta = PREDECESSOR_SLACK_CELLS
        out, count = [np.zeros(0, np.int64)], 0
        for qi, q in enumerate(p.trims):
            for action in p.actions[q]:
                rel = compose(nodes[:, None, :], action.path[None, :, :])  # (npsi, S, 3)
                for goal in p.path_targets:
                    k, sample = np.nonzero(goal.heading(rel[..., 2]))
                    ranges = []
                    for axis, (grid, box) in enumerate(((p.x, goal.x), (p.y, goal.y))):
                        shift = grid[0] + rel[k, sample, axis]
                        lo = np.ceil((box[0] - shift) / steps[axis] - eta).astype(np.int64)
                        hi = np.floor((box[1] - shift) / steps[axis] + eta).astype(np.int64)
                        lo, hi = np.maximum(lo, 0), np.minimum(hi, grid.size - 1)
                        ranges.append((lo, np.maximum(hi - lo + 1, 0)))
                    (i0, ni), (j0, nj) = ranges
                    count += int(np.sum(ni * nj))
                    if count > self.n_placeable:
                        return None
                    # every node of each rectangle: its i, then its j
                    i = _ranges(i0, ni)
                    rect = np.repeat(np.arange(k.size), ni)
                    j = _ranges(j0[rect], nj[rect])
                    rect, i = np.repeat(rect, nj[rect]), np.repeat(i, nj[rect])
                    column = columns[i, j].astype(np.int64)
                    on = column >= 0
                    out.append(qi * ncell + column[on] * npsi + k[rect[on]])
        return np.concatenate(out)

    def after(self, reached: np.ndarray) -> Transitions | None:
        """The transitions of the states not placed yet that may read one of the states
        ``reached`` (those that became finite in the last sweep); None if there are none."""
        if self.n_placed == self.n_placeable or reached.size == 0:
            return None
        return self._place(self.predecessors.readers(self.problem, reached))

    def finish(self) -> None:
        """Tell the progress that the stage is done: every placeable state is placed or
        known not to be needed (no reachable state leads to it)."""
        if self.progress is not None:
            self.progress(Step("transitions", self.n_placeable, self.n_placeable,
                               note=f"states: {self.n_placed:,} placed, the others "
                               "cannot reach the target"))

    def _place(self, wanted: Iterable[np.ndarray]) -> Transitions | None:
        """Place the placeable states not placed yet among ``wanted`` (chunks of flat
        state indices, repeats possible), or all the rest once they pass
        :data:`LAZY_SHARE` of all."""
        clock = time.perf_counter()
        placeable, placed, mask = self.starts.placeable, self.placed, self._wanted
        limit = LAZY_SHARE * self.n_placeable - self.n_placed
        count = 0
        for chunk in wanted:
            chunk = np.unique(chunk[placeable[chunk] & ~placed[chunk] & ~mask[chunk]])
            mask[chunk] = True
            count += chunk.size
            if count > limit:
                mask[:] = placeable & ~placed
                break
        states = np.flatnonzero(mask)
        mask[states] = False
        tr = None
        if states.size:
            placed[states] = True
            self.n_placed += states.size
            tr = self.starts.place(states)
            if self.progress is not None:
                self.progress(Step("transitions", self.n_placed, self.n_placeable,
                                   note="states placed (only those a reachable state may "
                                   "need)"))
        self.seconds += time.perf_counter() - clock
        return tr


def interpolate(J_flat: np.ndarray, corners: np.ndarray, weights: np.ndarray,
                min_weight: float) -> np.ndarray:
    """Trilinear J at successors, renormalised over the finite corners; ∞ unless at least
    ``min_weight`` of the interpolation weight is on finite corners (see
    :attr:`ValueProblem.min_reachable_weight`). A corner −1 (off the indexed area) counts
    as ∞, as its cell is not free."""
    Jc = J_flat.take(corners)
    finite = np.isfinite(Jc) & (corners >= 0)
    return _weighted(np.where(finite, Jc, 0.0), finite, weights, min_weight)


def _weighted(values: np.ndarray, finite: np.ndarray, weights: np.ndarray, min_weight: float
              ) -> np.ndarray:
    """:func:`interpolate` from the corners' values (0 where not ``finite``) and finiteness
    (M, 8) once gathered."""
    # array methods rather than np.sum & co.: no dispatch overhead on the planner's few poses
    wsum = (weights * finite).sum(axis=1)
    val = (weights * values).sum(axis=1)
    return np.where(wsum >= min_weight, val / np.maximum(wsum, min_weight), np.inf)


METHODS = ("lazy", "changed", "jacobi")
"""Value-iteration variants of :func:`solve`."""


def solve(problem: ValueProblem, *, tol: float = 1e-6, max_iterations: int = 1000,
          progress: Progress | None = None, transitions: Transitions | None = None,
          max_memory_bytes: float | None = None, method: str = "lazy",
          compact: bool = True) -> ValueFunction:
    r"""Value iteration for eq. 13.

    Parameters
    ----------
    problem : ValueProblem
    tol : float
        Convergence threshold on the largest change of a finite value.
    max_iterations : int
    progress : Progress, optional
        Told the :class:`~mplib.progress.Step`\ s ``"transitions"`` (``lazy``: the states
        placed of those with actions, all of them once the solve ends; otherwise the
        trim-actions placed, checked and priced of all) and ``"sweeps"`` (value-iteration
        sweeps done; no total).
    transitions : Transitions, optional
        Reuse a transition list (e.g. to re-solve with fewer actions).
    max_memory_bytes : float, optional
        Refuse (:class:`~mplib.errors.MemoryBudgetError`, before allocating) a grid whose
        :func:`memory_estimate` of the indexed states exceeds this.
    method : {"lazy", "changed", "jacobi"}
        ``jacobi`` re-evaluates every transition in every sweep (the reference).
        ``changed`` gives the same sweeps but re-evaluates only the transitions that read a
        state whose value changed in the previous sweep, and the minimum only at their
        sources (:class:`SweepIndex`): the others would give the same numbers again.
        ``lazy`` sweeps as ``changed`` does and, unless ``transitions`` are given, places a
        state's actions only once one of them may read a state that has just become
        reachable (:class:`LazyStarts`): the same sweeps, J and best actions, without
        placing the actions of states that can never reach the target.
    compact : bool
        Build the transitions with int32 indices (see :class:`Transitions`); False: int64,
        the reference layout.

    Raises
    ------
    ValueError
        Unknown ``method``.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, not {method!r}")
    with PeakMemory() as peak:
        value = _solve(problem, tol, max_iterations, progress, transitions, max_memory_bytes,
                       method, compact)
    value.memory_bytes = peak.bytes
    return value


def _group_minimum(tr: Transitions, total: np.ndarray, src: np.ndarray, size: int
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The smallest total per source (``src`` indexes the ``size`` sources) and the action
    that gives it, the first in list order on a tie (∞ and −1 where no total is finite)."""
    best = np.full(size, np.inf)
    action = np.full(size, -1, np.int16)
    for part in tr.group_slices():
        s, t = src[part], total[part]
        better = t < best[s]
        s = s[better]
        best[s] = t[better]
        action[s] = tr.action[part][better]
    return best, action


CHUNK = 16384
"""Transitions interpolated at once: bounds the (chunk, 8) temporaries."""


def _update_totals(total: np.ndarray, tr: Transitions, values: np.ndarray, finite: np.ndarray,
                   which: np.ndarray, min_weight: float) -> None:
    """total[which] = cost + J at the successor (:func:`interpolate`), chunk by chunk, from
    J per state as ``values`` (0 where J = ∞) and ``finite``, each with a spare last entry
    (0, False) that the corners −1 (off the area) read."""
    for lo in range(0, which.size, CHUNK):
        t = which[lo:lo + CHUNK]
        corners = tr.corners[t]
        total[t] = tr.cost[t] + _weighted(values.take(corners), finite.take(corners),
                                          corner_weights(tr.fractions[t]), min_weight)


def _ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The indices starts[i], …, starts[i] + counts[i] − 1 of every i, one after another."""
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, np.int64)
    ends = np.cumsum(counts)
    return np.arange(total) + np.repeat(starts - (ends - counts), counts)


READERS_AFTER_SWEEPS = 10
"""Sweeps that find the transitions to re-evaluate by scanning every transition's corners
before :class:`SweepIndex` builds its reverse index: the build costs about as much as ten
scans (8 sorts of the transitions), so a solve of a few sweeps never pays for it."""


@dataclass(frozen=True)
class SweepIndex:
    """What a sweep of :func:`solve` (``method="changed"``) looks up instead of scanning
    every transition: which transitions a source has, and (once built) which transitions
    read a state.

    Attributes
    ----------
    by_source, source_start : ndarray
        CSR over the sources (``sources`` of :func:`solve`, in order): the transitions from
        source i are ``by_source[source_start[i]:source_start[i + 1]]``.
    readers, reader_start : ndarray or None
        CSR over the states (:meth:`with_readers`): the transitions whose interpolation
        reads state s (a corner there of nonzero weight) are
        ``readers[reader_start[s]:reader_start[s + 1]]`` (the corners −1, off the area, and
        of weight 0 under a spare last state that is never asked for).
    """

    by_source: np.ndarray
    source_start: np.ndarray
    readers: np.ndarray | None = None
    reader_start: np.ndarray | None = None

    @classmethod
    def build(cls, src: np.ndarray, n_sources: int) -> SweepIndex:
        """The source order of the transitions, from each one's source position ``src``
        (T,) among ``n_sources``."""
        dtype = np.int32 if src.size < 2**31 else np.int64
        return cls(np.argsort(src).astype(dtype),
                   np.r_[0, np.cumsum(np.bincount(src, minlength=n_sources))].astype(np.int64))

    def with_readers(self, tr: Transitions, n_states: int) -> SweepIndex:
        """This index with the reverse one over ``n_states`` states.

        A counting sort, one corner slot at a time (no (T, 8) temporaries): the readers of
        a state in any order (a sweep marks them in a mask). A corner of weight exactly 0
        (a successor on a cell face, e.g. with no heading change) does not read its state:
        it adds 0 to both sums of :func:`interpolate` whatever the value there."""
        n = tr.src.size
        dtype = np.int32 if 8 * n < 2**31 else np.int64

        def slot(c: int) -> np.ndarray:  # the corners of slot c read, the others the spare
            key = tr.corners[:, c]
            read = key >= 0
            for axis, upper in enumerate(_CORNERS):
                # the weight's factor on this axis, f or 1 − f, is 0
                read &= tr.fractions[:, axis] != (0.0 if upper[c] else 1.0)
            return np.where(read, key, n_states)

        total = np.zeros(n_states + 1, np.int64)
        for c in range(8):
            total += np.bincount(slot(c), minlength=n_states + 1)
        reader_start = np.r_[0, np.cumsum(total)].astype(dtype)
        readers = np.empty(int(reader_start[-1]), dtype)
        filled = reader_start[:-1].astype(np.int64)
        del total
        rank = np.arange(n)
        for c in range(8):
            key = slot(c)
            counts = np.bincount(key, minlength=n_states + 1)
            order = np.argsort(key)
            key = key[order]
            # position in its state's run: the state's next free place + rank in the slot
            readers[filled[key] + rank - (np.cumsum(counts) - counts)[key]] = order
            filled += counts
        return replace(self, readers=readers, reader_start=reader_start)

    def reading(self, tr: Transitions, states: np.ndarray, n_states: int) -> np.ndarray:
        """The transitions (sorted, each once) that read one of ``states`` (of
        ``n_states``): from the reverse index once built, else by scanning every
        transition's corners (a superset: with its corners of weight 0 too, which
        re-evaluate to the same numbers)."""
        if self.readers is None:
            changed = np.zeros(n_states + 1, bool)  # the spare last: the corners −1
            changed[states] = True
            return np.flatnonzero(changed.take(tr.corners).any(axis=1))
        assert self.reader_start is not None  # built with readers (with_readers)
        lo = self.reader_start[states].astype(np.int64)
        hit = np.zeros(tr.src.size, bool)
        hit[self.readers[_ranges(lo, self.reader_start[states + 1] - lo)]] = True
        return np.flatnonzero(hit)

    def minimum(self, total: np.ndarray, which: np.ndarray) -> np.ndarray:
        """The smallest total over every transition of each source ``which`` (positions
        among the sources; every source has one)."""
        lo = self.source_start[which]
        counts = self.source_start[which + 1] - lo
        return np.minimum.reduceat(total[self.by_source[_ranges(lo, counts)]],
                                   np.cumsum(counts) - counts)


@dataclass
class _Batch:
    """Transitions swept together: a source's transitions are all in one batch, so its
    minimum is its batch's (``method="lazy"`` adds a batch per placement round)."""

    tr: Transitions
    sources: np.ndarray     # the states its transitions start from, sorted
    src: np.ndarray         # each transition's position in ``sources`` (int32)
    index: SweepIndex | None
    total: np.ndarray       # each transition's cost + J at its successor
    sweeps: int = 0         # sweeps done with it

    @classmethod
    def of(cls, tr: Transitions, method: str) -> _Batch:
        sources, src = np.unique(tr.src, return_inverse=True)
        src = src.astype(np.int32)
        index = None if method == "jacobi" else SweepIndex.build(src, sources.size)
        return cls(tr, sources, src, index, np.full(tr.src.size, np.inf))

    def sweep(self, values: np.ndarray, finite: np.ndarray, moved: np.ndarray, n_states: int,
              min_weight: float) -> tuple[np.ndarray, np.ndarray]:
        """One sweep from J as ``values`` and ``finite`` (see :func:`_update_totals`), the
        states ``moved`` having changed in the last one: the sources swept and their new
        values."""
        tr, index = self.tr, self.index
        if index is None:  # jacobi: every transition, every source
            _update_totals(self.total, tr, values, finite, np.arange(tr.src.size), min_weight)
            at = np.arange(self.sources.size)
            new = _group_minimum(tr, self.total, self.src, self.sources.size)[0]
        elif self.sweeps == 0:
            _update_totals(self.total, tr, values, finite, np.arange(tr.src.size), min_weight)
            at = np.arange(self.sources.size)
            new = index.minimum(self.total, at)
        else:
            # the transitions with a changed corner, and the minimum only where they start:
            # the other totals and minima would repeat their numbers (same sweeps as jacobi)
            if index.readers is None and self.sweeps >= READERS_AFTER_SWEEPS:
                index = self.index = index.with_readers(tr, n_states)
            which = index.reading(tr, moved, n_states)
            _update_totals(self.total, tr, values, finite, which, min_weight)
            hit = np.zeros(self.sources.size, bool)
            hit[self.src[which]] = True
            at = np.flatnonzero(hit)
            new = index.minimum(self.total, at)
        self.sweeps += 1
        return self.sources[at], new

    def best_actions(self, values: np.ndarray, finite: np.ndarray, moved: np.ndarray,
                     n_states: int, min_weight: float) -> np.ndarray:
        """The best action of each source at the final J, the first in list order on a
        tie: only the totals reading the last changes are stale."""
        tr = self.tr
        _update_totals(self.total, tr, values, finite, np.arange(tr.src.size)
                       if self.index is None else self.index.reading(tr, moved, n_states),
                       min_weight)
        return _group_minimum(tr, self.total, self.src, self.sources.size)[1]


def _solve(problem: ValueProblem, tol: float, max_iterations: int, progress: Progress | None,
           transitions: Transitions | None, max_memory_bytes: float | None,
           method: str, compact: bool) -> ValueFunction:
    t0 = time.perf_counter()
    nq, _, npsi = problem.state_shape
    lazy = None
    if transitions is not None:
        free, in_target = free_cells(problem).ravel(), problem.target_cells()
    else:  # the free and target cells found once, for the placement and the sweeps
        starts = Starts.of(problem, max_memory_bytes, compact)
        free, in_target = starts.free, starts.in_target
        if method == "lazy":
            lazy = LazyStarts(problem, starts, progress)
        else:
            transitions = starts.place(np.flatnonzero(starts.placeable), progress)
    placing = time.perf_counter() - t0
    mw = problem.min_reachable_weight
    J = np.full(nq * problem.n_cells, np.inf)
    target = np.tile(in_target & free, nq)
    J[target] = 0.0
    values, finite = np.r_[np.where(np.isfinite(J), J, 0.0), 0.0], np.r_[np.isfinite(J), False]
    first = transitions if lazy is None else lazy.first(np.flatnonzero(target))
    batches = [] if first is None else [_Batch.of(first, method)]
    residual, iterations, grew, converged = np.inf, 0, 0, False
    # the states whose value changed in the last sweep, and those of them that became finite
    moved = reached = np.zeros(0, np.int64)
    while iterations < max_iterations:
        if lazy is not None and iterations > 0:
            more = lazy.after(reached)
            if more is not None:
                batches.append(_Batch.of(more, method))
        swept = [b.sweep(values, finite, moved, J.size, mw) for b in batches]
        states = np.concatenate([np.zeros(0, np.int64), *(s for s, _ in swept)])
        new = np.concatenate([np.zeros(0), *(v for _, v in swept)])
        iterations += 1
        old = J[states]
        new_finite, old_finite = np.isfinite(new), np.isfinite(old)
        both = new_finite & old_finite
        residual = float(np.max(np.abs(new[both] - old[both]), initial=0.0))
        grew = int(np.count_nonzero(new_finite & ~old_finite))
        moved, reached = states[new != old], states[new_finite & ~old_finite]
        J[states] = new
        finite[states] = new_finite
        values[states] = np.where(new_finite, new, 0.0)
        if progress is not None:
            progress(Step("sweeps", iterations))
        if residual <= tol and grew == 0:
            converged = True
            break
    if converged:
        status, message = "converged", (f"converged in {iterations} sweeps (largest change "
                                        f"{residual:.3g} ≤ tol {tol:g})")
    else:
        status, message = "max_iterations", (
            f"stopped at max_iterations = {max_iterations} without converging (largest "
            f"change {residual:.3g}, tol {tol:g}; {grew} states newly reachable in the last "
            "sweep)")
    placeable = nq * int(np.count_nonzero(free)) - int(np.count_nonzero(target))
    if lazy is not None:
        placing += lazy.seconds
        lazy.finish()
    best_action = np.full(J.size, -1, np.int16)
    for b in batches:
        best_action[b.sources] = b.best_actions(values, finite, moved, J.size, mw)
    n_free = int(np.count_nonzero(free))
    reachable = float(np.sum(np.isfinite(J).reshape(nq, -1) & free.ravel()) / max(1, nq * n_free))
    box_cells = problem.x.size * problem.y.size * npsi
    shape = problem.state_shape
    t_end = time.perf_counter()
    return ValueFunction(
        J=J.astype(np.float32).reshape(shape), best_action=best_action.reshape(shape),
        iterations=iterations, residual=residual, converged=converged, status=status,
        message=message, reachable_fraction=reachable,
        free_fraction=n_free / box_cells, memory_bytes=0,
        wall_time=t_end - t0, road_blocked=sum(b.tr.road_blocked for b in batches),
        obstacle_blocked=sum(b.tr.obstacle_blocked for b in batches),
        stage_times={"transitions": placing, "sweeps": t_end - t0 - placing},
        states_placed=placeable if lazy is None else lazy.n_placed,
        states_placeable=placeable,
    )
