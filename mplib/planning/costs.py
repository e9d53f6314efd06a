"""The costs of eq. 11–12 along placed actions, and their feasibility (numpy only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mplib.planning.actions import Action
from mplib.planning.fields import Fields
from mplib.planning.geometry import place_path, wrap_angle


@dataclass(frozen=True)
class CostWeights:
    """K_r, K_o, K_r^m, K_p^m, ε and the tracking weights on η = [ẋ, ψ, ψ̇, Y]."""

    K_r: float
    K_o: float
    K_r_m: float
    K_p_m: float
    epsilon: float
    tracking: tuple[float, float, float, float]

    @classmethod
    def from_config(cls, c) -> CostWeights:
        """From a scenario's ``costs`` section."""
        return cls(c.K_r, c.K_o, c.K_r_m, c.K_p_m, c.epsilon, tuple(c.tracking_weights))


class CostModel:
    """Places actions at start poses, checks them and prices them.

    Parameters
    ----------
    fields : Fields
        Rasterised road, obstacles and reference.
    weights : CostWeights
    reference_speed : float
        ẋ_ref [m/s].
    circle_offsets : array (n,)
        Footprint circle centres along the body x axis [m].
    circle_radius : float
        [m].

    Notes
    -----
    Tracking integrand (η − η_ref)ᵀW(η − η_ref) with η = [ẋ, ψ, ψ̇, Y]: speed error to
    ẋ_ref, heading error to the reference path's heading, yaw rate (reference 0), lateral
    offset from the reference path; integrated by the trapezoid rule over the action's
    samples. Coasting costs C_q = K_r·∫; a maneuver or clothoid costs
    C_p = K_r^m·∫ + K_p^m·α_max + K_o·max(Ẋ, 0)/(d + ε), the obstacle term of eq. 11 taken at
    the end of the coasting that precedes it, i.e. at the action's start (Ẋ the inertial X
    speed there, d ≥ 0 the CoG's distance to the nearest obstacle). A placed action is
    feasible iff every footprint circle at every sample is on the road and clear of every
    obstacle.
    """

    def __init__(self, fields: Fields, weights: CostWeights, reference_speed: float,
                 circle_offsets: np.ndarray, circle_radius: float) -> None:
        self.fields = fields
        self.w = weights
        self.v_ref = float(reference_speed)
        self.offsets = np.asarray(circle_offsets, float)
        self._offsets_and_cog = np.r_[self.offsets, 0.0]
        self.radius = float(circle_radius)

    def pose_free(self, poses: np.ndarray) -> np.ndarray:
        """Whether the footprint at poses (..., 3) is on the road and clear."""
        c = self.centres(np.asarray(poses, float))
        return np.all(self.fields.free(c, self.radius), axis=-1)

    def centres(self, poses: np.ndarray, offsets: np.ndarray | None = None) -> np.ndarray:
        """Footprint circle centres (..., n, 2) at poses (..., 3) (or points at ``offsets``
        [m] along the body x axis)."""
        offsets = self.offsets if offsets is None else offsets
        cos, sin = np.cos(poses[..., 2:3]), np.sin(poses[..., 2:3])
        out = np.empty((*poses.shape[:-1], offsets.size, 2))
        out[..., 0] = poses[..., 0:1] + offsets * cos
        out[..., 1] = poses[..., 1:2] + offsets * sin
        return out

    def evaluate(self, starts: np.ndarray, action: Action, chunk: int = 8
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Cost, feasibility and end pose of ``action`` from each start pose (M, 3).

        For many starts (the DP): the footprint is checked sample chunk by sample chunk,
        the end pose first, and placements drop out at their first collision, so only the
        feasible ones are checked to the end and priced.

        Returns
        -------
        cost : ndarray (M,)
            ∞ where infeasible.
        feasible : ndarray (M,) bool
        end : ndarray (M, 3)
            End poses (heading wrapped).
        hit_obstacle : ndarray (M,) bool
            Placements whose first blocked chunk touches an obstacle while on the road.
        """
        starts = np.asarray(starts, float).reshape(-1, 3)
        world = place_path(starts, action.path)  # (M, S, 3)
        n = world.shape[1]
        alive = np.arange(starts.shape[0])
        hit = np.zeros(starts.shape[0], bool)
        for part in [np.array([n - 1]), *np.array_split(np.arange(n - 1), max(1, n // chunk))]:
            if alive.size == 0 or part.size == 0:
                continue
            f = self.fields.sample(self.centres(world[alive][:, part]), slice(0, 2))
            road_ok = np.all(f[0] >= self.radius, axis=(1, 2))
            clear = np.all(f[1] >= self.radius, axis=(1, 2))
            hit[alive[road_ok & ~clear]] = True
            alive = alive[road_ok & clear]
        feasible = np.zeros(starts.shape[0], bool)
        feasible[alive] = True
        cost = np.full(starts.shape[0], np.inf)
        if alive.size:
            w = world[alive]
            ref = self.fields.sample(w[..., :2], slice(1, 5))
            cost[alive] = self._stage_cost(w, action.body, action.times, ref,
                                           np.float64(action.alpha_max),
                                           np.bool_(action.kind == "coast"))
        end = world[:, -1].copy()
        end[:, 2] = wrap_angle(end[:, 2])
        return cost, feasible, end, hit

    def price(self, world: np.ndarray, body: np.ndarray, times: np.ndarray,
              alpha_max: np.ndarray, coast: np.ndarray, nearest: bool = False
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Price placed paths ``world`` (..., S, 3); ``body``, ``times`` broadcast against them.

        ``alpha_max`` and ``coast`` (whether the stage is coasting) broadcast over the leading
        dimensions. Repeated trailing samples with zero time step (padding) add nothing.
        ``nearest`` looks the raster up at its nearest node (see :meth:`Fields.sample`).
        """
        # one raster lookup for the footprint circles and the CoG (offset 0) of every sample
        points = self.centres(world, self._offsets_and_cog)
        f = self.fields.sample(points, nearest=nearest)
        circles = f[:2][..., :-1]
        feasible = np.all((circles[0] >= self.radius) & (circles[1] >= self.radius),
                          axis=(-2, -1))
        cost = self._stage_cost(world, body, times, f[1:, ..., -1], alpha_max, coast)
        end = world[..., -1, :].copy()
        end[..., 2] = wrap_angle(end[..., 2])
        return cost, feasible, end

    def _stage_cost(self, world, body, times, ref, alpha_max, coast) -> np.ndarray:
        """C_q or C_p of placed paths; ``ref`` = (obstacle distance, lateral offset, cos, sin)
        at the CoG samples, shape (4, ..., S)."""
        integral = self.tracking_integral(world, body, times, ref[1:])
        stage = self.w.K_r_m * integral + self.w.K_p_m * np.abs(alpha_max)
        if self.w.K_o > 0:
            start = world[..., 0, :]
            b0 = body[..., 0, :]
            speed_x = b0[..., 0] * np.cos(start[..., 2]) - b0[..., 1] * np.sin(start[..., 2])
            d = ref[0, ..., 0]
            stage = stage + self.w.K_o * np.maximum(speed_x, 0) / (np.maximum(d, 0)
                                                                   + self.w.epsilon)
        return np.where(coast, self.w.K_r * integral, stage)

    def tracking_integral(self, world: np.ndarray, body: np.ndarray, times: np.ndarray,
                          ref: np.ndarray) -> np.ndarray:
        """∫(η − η_ref)ᵀW(η − η_ref) dt along placed paths (..., S, 3) → (...).

        ``ref`` holds the reference fields (lateral offset, cos, sin of the heading) at the
        samples, shape (3, ..., S).
        """
        w = self.w.tracking
        lat, c, s = ref
        heading_err = wrap_angle(world[..., 2] - np.arctan2(s, c))
        integrand = (w[0] * (body[..., 0] - self.v_ref) ** 2 + w[2] * body[..., 2] ** 2
                     + w[1] * heading_err**2 + w[3] * lat**2)
        dt = np.diff(times, axis=-1)
        return np.sum(0.5 * (integrand[..., 1:] + integrand[..., :-1]) * dt, axis=-1)
