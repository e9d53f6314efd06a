"""The geometry of a scenario, built once: road, obstacles, reference path, target set."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from mplib.planning.geometry import Obstacles, Polyline, Road
from mplib.planning.moving import MovingObstacles

if TYPE_CHECKING:
    from mplib.scenario.schema import ReferenceConfig, Scenario, TargetConfig


@dataclass(frozen=True)
class World:
    """What the DP, the runtime planner, the simulator and the pictures query of a scenario
    (``Scenario.world`` builds it once)."""

    road: Road
    obstacles: Obstacles
    """The obstacles that do not move, with their appearance triggers (what the DP solves
    for; the moving ones are :attr:`moving`)."""
    moving: MovingObstacles
    """The obstacles that move, on their trajectories."""
    reference: ReferenceConfig
    target: TargetConfig

    @classmethod
    def build(cls, scenario: Scenario) -> World:
        """The world of a validated scenario."""
        return cls(scenario.road.geometry,
                   Obstacles(o.build() for o in scenario.obstacles if not o.moving),
                   MovingObstacles([o.build_moving() for o in scenario.obstacles if o.moving]),
                   scenario.reference, scenario.target)

    @functools.cached_property
    def reference_path(self) -> Polyline | None:
        """The path of η_ref: the lane centre, the given polyline, or None (kind ``none``)."""
        if self.reference.kind == "lane_center":
            return self.road.lane_center(self.reference.lane)
        if self.reference.kind == "polyline" and self.reference.path is not None:
            return Polyline(self.reference.path)  # (a polyline reference has one: validated)
        return None

    def target_contains(self, poses: ArrayLike, reference: bool = False) -> np.ndarray:
        """Whether poses (..., 3) [m, m, rad] lie in the target set; bool (...).

        The ψ interval is taken modulo 2π: ψ is in [lo, hi] if (ψ − lo) mod 2π ≤ hi − lo;
        with ``polygons`` the position must lie in one of them too; with ``alternatives``,
        in the pose set of any one of them. ``time`` and ``speed`` are not tested.
        ``reference``: see :func:`~mplib.planning.geometry.target_set_contains`.
        """
        return np.any([g.contains(poses, reference) for g in self.target.states], axis=0)
