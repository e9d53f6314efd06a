"""The DP problem of a scenario on a library: grid, actions, fields, costs and target
(eq. 13), assembled and checked before anything is solved."""

from __future__ import annotations

import functools
from collections.abc import Callable
from fnmatch import fnmatchcase
from typing import TYPE_CHECKING

import numpy as np

from mplib.errors import ConfigError
from mplib.library import Library
from mplib.planning.actions import build_actions
from mplib.planning.costs import CostModel, CostWeights
from mplib.planning.dp import (
    GridArea,
    ValueProblem,
    cell_target,
    check_problem_memory,
    product_cell_target,
)
from mplib.planning.fields import measured_reach, rasterise
from mplib.planning.geometry import TargetSet

if TYPE_CHECKING:
    from mplib.scenario.load import LoadedScenario
    from mplib.scenario.schema import Scenario

RASTER_STEP_M = 0.2
"""Step of the rasterised road/obstacle/reference fields [m]."""
RASTER_MARGIN_M = RASTER_STEP_M * 2**0.5 / 2
"""Added to the footprint radius in every check: bounds the error of bilinearly interpolated
distance fields (1-Lipschitz functions sampled at step h err by at most h·√2/2), so a
placement the raster calls free is free in the exact geometry [m]."""
RASTER_PAD_M = 10.0
"""Margin of the raster around the DP grid [m] (paths may leave the grid and come back)."""


def value_problem(lib: Library, loaded: LoadedScenario, static_only: bool = False,
                  max_memory_bytes: float | None = None, area: GridArea | None = None,
                  reference: bool = False) -> ValueProblem:
    """The grid, actions, fields and costs of eq. 13 for a scenario on a library.

    ``static_only`` leaves out the obstacles that appear later (pop-up obstacles): the
    planner uses that value function until one of them has appeared. The DP indexes the
    drivable area (:func:`mplib.planning.dp.drivable_area`); a grid whose DP needs more than
    ``max_memory_bytes`` on it is refused before any per-state array is allocated.
    ``area`` reuses the columns of another problem on the same road. ``reference`` builds
    the target test and the rasters by today's brute-force methods (the same values, see
    :func:`~mplib.planning.geometry.target_set_contains` and
    :func:`~mplib.planning.fields.rasterise`).
    """
    scen = loaded.scenario
    if scen.start.trim not in lib.trims:
        raise ConfigError(f"{loaded.path}: start.trim: trim {scen.start.trim!r} is not in "
                          f"{lib.path} (it has: {', '.join(lib.trims)})")
    road = scen.world.road
    x, y, psi = scen.grid.axes()
    _check_allowed(loaded, lib)
    actions = build_actions(lib, scen.primitives.allowed, scen.grid.coast_times,
                            scen.clothoid.resolved_offsets(road), scen.clothoid.lengths)
    if scen.start.trim not in actions:
        actions = {scen.start.trim: [], **actions}
        actions = build_actions(lib, scen.primitives.allowed, scen.grid.coast_times,
                                scen.clothoid.resolved_offsets(road), scen.clothoid.lengths,
                                trims=list(actions))
    pad = RASTER_PAD_M
    obstacles = scen.world.obstacles
    if static_only:
        obstacles = obstacles.select([is_static(o) for o in obstacles.items])
    fp = scen.build_footprint(float(lib.vehicle["length_m"]), float(lib.vehicle["width_m"]))
    fields = rasterise(road, obstacles, scen.world.reference_path,
                       np.array([x[0] - pad, y[0] - pad]), np.array([x[-1] + pad, y[-1] + pad]),
                       RASTER_STEP_M, brute_force=reference,
                       measured_within=measured_reach(fp.offsets, RASTER_STEP_M))
    v_ref = scen.reference_speed(float(lib.trims[scen.start.trim].body_state[0]))
    costs = CostModel(fields, CostWeights.from_config(scen.costs), v_ref, fp.offsets,
                      fp.radius + RASTER_MARGIN_M, raster_margin=RASTER_MARGIN_M,
                      prefilter=not reference)
    target = dp_target(scen, x, y, psi, reference)
    problem = ValueProblem(x, y, psi, list(actions), actions, costs, target,
                           scen.grid.min_reachable_weight, area, max_memory_bytes,
                           path_targets=[TargetSet(g.x, g.y, g.psi, g.polygons,
                                                   indexed=not reference)
                                         for g in scen.target.states]
                           if scen.target.along_paths else ())
    check_problem_memory(problem, max_memory_bytes)
    _check_target(loaded, road, x, y, psi, target)
    return problem


def _check_allowed(loaded: LoadedScenario, lib: Library) -> None:
    """Refuse an ``allow`` pattern that matches nothing (its value function would be useless)."""
    names = [*lib.maneuvers, *lib.trims, "clothoid_lane_change"]
    for pattern in loaded.scenario.primitives.allow:
        if not any(fnmatchcase(n, pattern) for n in names):
            raise ConfigError(f"{loaded.path}: primitives.allow: {pattern!r} matches no "
                              f"maneuver or trim of {lib.path}")


def _check_target(loaded: LoadedScenario, road, x: np.ndarray, y: np.ndarray,
                  psi: np.ndarray, target: Callable[[np.ndarray], np.ndarray]) -> None:
    """Refuse a target set with no grid node on the road (nothing could ever reach it).

    Only the nodes within a grid step of the target box are tested (the cell test looks
    half a step around a node), a few X columns at a time, and the road once per (X, Y)
    column."""
    box = loaded.scenario.target
    x, y = (a[(a >= lo - (a[1] - a[0])) & (a <= hi + (a[1] - a[0]))]
            for a, (lo, hi) in ((x, box.x), (y, box.y)))
    in_target = on_road = False
    step = max(1, 4096 // (y.size * psi.size))
    for lo in range(0, x.size, step):
        X, Y, PSI = np.meshgrid(x[lo:lo + step], y, psi, indexing="ij")
        nodes = np.stack([X, Y, PSI], axis=-1)
        hit = target(nodes).any(axis=2)
        in_target |= bool(hit.any())
        on_road = on_road or bool(hit.any() and road.inside(nodes[hit][:, 0, :2]).any())
    if not in_target:  # the box overlaps the grid (checked at load) but holds no node
        raise ConfigError(f"{loaded.path}: target: no node of the DP grid lies in the target "
                          "set (it is narrower than a grid step)")
    if not on_road:
        raise ConfigError(f"{loaded.path}: target: the target set lies off the road")


def dp_target(scen: Scenario, x: np.ndarray, y: np.ndarray, psi: np.ndarray,
              reference: bool = False) -> Callable[[np.ndarray], np.ndarray]:
    """The DP's target test on the grid x, y, psi (``grid.target``: node or cell);
    ``reference``: see :meth:`~mplib.scenario.world.World.target_contains`."""
    contains = functools.partial(scen.world.target_contains, reference=reference)
    if scen.grid.target == "node":
        return contains
    if reference:
        return cell_target(contains, x, y, psi)
    # a cell meets a union of goal states iff it meets one of them
    tests = [product_cell_target(TargetSet(g.x, g.y, g.psi, g.polygons), x, y, psi)
             for g in scen.target.states]
    return lambda poses: np.any([test(poses) for test in tests], axis=0)


def is_static(obstacle) -> bool:
    """Whether an obstacle is there from the start (it has no appearance trigger)."""
    return obstacle.appear_time is None and obstacle.appear_distance is None
