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
        self.radius = float(circle_radius)

    def pose_free(self, poses: np.ndarray) -> np.ndarray:
        """Whether the footprint at poses (..., 3) is on the road and clear."""
        c = self.centres(np.asarray(poses, float))
        return np.all(self.fields.free(c, self.radius), axis=-1)

    def centres(self, poses: np.ndarray) -> np.ndarray:
        """Footprint circle centres (..., n, 2) at poses (..., 3)."""
        cos, sin = np.cos(poses[..., 2:3]), np.sin(poses[..., 2:3])
        return np.stack([poses[..., 0:1] + self.offsets * cos,
                         poses[..., 1:2] + self.offsets * sin], axis=-1)

    def evaluate(self, starts: np.ndarray, action: Action
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cost, feasibility and end pose of ``action`` from each start pose (M, 3).

        Returns
        -------
        cost : ndarray (M,)
        feasible : ndarray (M,) bool
        end : ndarray (M, 3)
            End poses (heading wrapped).
        """
        starts = np.asarray(starts, float).reshape(-1, 3)
        world = place_path(starts, action.path)  # (M, S, 3)
        return self.price(world, action.body, action.times, np.float64(action.alpha_max),
                          np.bool_(action.kind == "coast"))

    def price(self, world: np.ndarray, body: np.ndarray, times: np.ndarray,
              alpha_max: np.ndarray, coast: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Price placed paths ``world`` (..., S, 3); ``body``, ``times`` broadcast against them.

        ``alpha_max`` and ``coast`` (whether the stage is coasting) broadcast over the leading
        dimensions. Repeated trailing samples with zero time step (padding) add nothing.
        """
        # one raster lookup for the footprint circles and the CoG of every sample
        points = np.concatenate([self.centres(world), world[..., None, :2]], axis=-2)
        f = self.fields.sample(points)
        circles = f[:2][..., :-1]
        feasible = np.all((circles[0] >= self.radius) & (circles[1] >= self.radius),
                          axis=(-2, -1))
        integral = self.tracking_integral(world, body, times, f[2:, ..., -1])
        stage = self.w.K_r_m * integral + self.w.K_p_m * np.abs(alpha_max)
        if self.w.K_o > 0:
            start = world[..., 0, :]
            b0 = body[..., 0, :]
            speed_x = b0[..., 0] * np.cos(start[..., 2]) - b0[..., 1] * np.sin(start[..., 2])
            d = f[1, ..., 0, -1]
            stage = stage + self.w.K_o * np.maximum(speed_x, 0) / (np.maximum(d, 0)
                                                                   + self.w.epsilon)
        cost = np.where(coast, self.w.K_r * integral, stage)
        end = world[..., -1, :].copy()
        end[..., 2] = wrap_angle(end[..., 2])
        return cost, feasible, end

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
