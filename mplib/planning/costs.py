"""The costs of eq. 11–12 along placed actions, and their feasibility (numpy only)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mplib.planning.actions import Action
from mplib.planning.fields import FREE_SLACK_M, Fields
from mplib.planning.geometry import place_path, wrap_angle
from mplib.planning.moving import MovingObstacles

BODY_COVER_RADIUS_M = 0.1
"""Radius ρ [m] of the small discs that cover the body rectangle where the start is judged
(:meth:`CostModel.body_margins`): the rectangle's margins are exact up to ρ and the raster's
interpolation error (about h/2 at a corner of the geometry), where the three covering
circles of a 4.5 × 1.6 m car stick out ~0.3 m beside it."""

STENCIL_SLACK_CELLS = 1e-6
"""Slack η [raster cells] of :meth:`CostModel._stencil`'s cell offsets: far above the rounding
of a circle centre's raster coordinate (~10⁻¹¹ cells), far below a cell."""

FEW_STARTS = 256
"""Below this many starts :meth:`CostModel.evaluate` checks the path after its end pose in
one part rather than chunk by chunk: the placements of lazy placement's small rounds
(:class:`mplib.planning.dp.LazyStarts`) pay a part's dozen numpy calls more than the samples
its early exit saves."""

MOVING_CHECK_DT_S = 0.02
"""Time step of the clearance check against moving obstacles [s] (the path samples, about
1 m apart, are ~0.1 s apart at 11 m/s: too coarse against oncoming traffic)."""
MOVING_SPAN_SAMPLES = 10
"""Checked times per span of the prefilter against moving obstacles (0.2 s at
:data:`MOVING_CHECK_DT_S`): each span's bounding disc is tested against each obstacle's swept
box first, and only the pairs that may touch are checked time by time."""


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
        The radius every footprint circle is checked with [m]: the covering circles' own
        radius plus ``raster_margin``.
    raster_margin : float
        The part of ``circle_radius`` that bounds the raster's interpolation error rather
        than the body [m]: the body rectangle a declared start is judged with
        (:meth:`body_margins`) is the covering circles' without it.
    prefilter : bool
        :meth:`evaluate` takes the verdict of :meth:`Fields.surely_free` on the circle
        centres it vouches for instead of interpolating them (the same verdicts); False
        interpolates every centre (the method before issue 20's second pass, the reference).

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
                 circle_offsets: np.ndarray, circle_radius: float,
                 raster_margin: float = 0.0, prefilter: bool = True) -> None:
        self.fields = fields
        self.prefilter = prefilter
        self.w = weights
        self.v_ref = float(reference_speed)
        self.offsets = np.asarray(circle_offsets, float)
        # the points looked up along a path: the circle centres, then the CoG unless the
        # centre of a circle is at the CoG
        has_cog = bool(np.any(self.offsets == 0))
        self._points = self.offsets if has_cog else np.r_[self.offsets, 0.0]
        self._cog = int(np.flatnonzero(self._points == 0)[0])
        self.radius = float(circle_radius)
        self._body = body_cover(self.offsets, self.radius - raster_margin, BODY_COVER_RADIUS_M)
        self._rectangle = body_rectangle(self.offsets, self.radius - raster_margin)

    def body_margins(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """How far [m] the body rectangle itself (not its covering circles) at poses (..., 3)
        is inside the road and from the nearest obstacle: lower bounds, negative where it
        leaves the road (by about that much) or touches an obstacle. From the fine disc cover
        of :func:`body_cover`; with one covering circle (the rectangle's size then unknown),
        the circle's margins."""
        poses = np.asarray(poses, float)
        if self._body is None:
            f = self.fields.sample(self.centres(poses), slice(0, 2))
            return f[0].min(axis=-1) - self.radius, f[1].min(axis=-1) - self.radius
        c, s = np.cos(poses[..., 2:3]), np.sin(poses[..., 2:3])
        bx, by = self._body.T
        points = np.stack([poses[..., 0:1] + c * bx - s * by,
                           poses[..., 1:2] + s * bx + c * by], axis=-1)
        f = self.fields.sample(points, slice(0, 2))
        return f[0].min(axis=-1) - BODY_COVER_RADIUS_M, f[1].min(axis=-1) - BODY_COVER_RADIUS_M

    def body_free(self, poses: np.ndarray, floor: float = 0.0) -> np.ndarray:
        """Whether the body rectangle at poses (..., 3) is on the road and clear
        (:meth:`body_margins` ≥ ``floor`` [m], ≤ 0); the test of a declared start, which the
        covering circles would refuse where they stick out over the road edge or a car close
        by."""
        road, obstacle = self.body_margins(poses)
        return (road >= floor) & (obstacle >= floor)

    def moving_distance(self, poses: np.ndarray, moving: MovingObstacles, t: float,
                        within: float = math.inf) -> np.ndarray:
        """A lower bound [m] on the distance from the body at poses (M, 3) to the moving
        obstacles at time t [s], negative where they overlap: the body rectangle's exact
        distance (:meth:`MovingObstacles.body_distance`), or the covering circles' where it
        does not judge (one circle, a polygon obstacle); so where it is below ``within``
        [m], beyond it some value ≥ ``within`` (:func:`footprint_moving_distance`)."""
        return footprint_moving_distance(moving, poses, t, self.offsets, self.radius,
                                         self._rectangle, within)

    def pose_free(self, poses: np.ndarray) -> np.ndarray:
        """Whether the footprint at poses (..., 3) is on the road and clear."""
        c = self.centres(np.asarray(poses, float))
        return np.all(self.fields.free(c, self.radius), axis=-1)

    def pose_on_road(self, poses: np.ndarray) -> np.ndarray:
        """Whether the footprint at poses (..., 3) is on the road (obstacles aside)."""
        c = self.centres(np.asarray(poses, float))
        return np.all(self.fields.on_road(c, self.radius), axis=-1)

    def centres(self, poses: np.ndarray, offsets: np.ndarray | None = None) -> np.ndarray:
        """Footprint circle centres (..., n, 2) at poses (..., 3) (or points at ``offsets``
        [m] along the body x axis)."""
        offsets = self.offsets if offsets is None else offsets
        cos, sin = np.cos(poses[..., 2:3]), np.sin(poses[..., 2:3])
        out = np.empty((*poses.shape[:-1], offsets.size, 2))
        out[..., 0] = poses[..., 0:1] + offsets * cos
        out[..., 1] = poses[..., 1:2] + offsets * sin
        return out

    @staticmethod
    def corners(poses: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Body-frame points (K, 2) [m] placed at poses (..., 3): (..., K, 2)."""
        c, s = np.cos(poses[..., 2:3]), np.sin(poses[..., 2:3])
        return np.stack([poses[..., 0:1] + c * points[:, 0] - s * points[:, 1],
                         poses[..., 1:2] + s * points[:, 0] + c * points[:, 1]], axis=-1)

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
        path = action.path
        n = path.shape[0]
        # each chunk of samples is placed for the placements still alive only (the samples
        # are placed one by one, so a part placed alone has the numbers of the whole)
        end = place_path(starts, path[-1:])[:, 0]
        alive = np.arange(starts.shape[0])
        hit = np.zeros(starts.shape[0], bool)
        vouch = self._stencil(starts, path) if self.prefilter else None
        # few starts: the rest of the path in one part (a part's calls cost more than the
        # samples its early exit saves)
        parts = 1 if starts.shape[0] < FEW_STARTS else max(1, n // chunk)
        for part in [np.array([n - 1]), *np.array_split(np.arange(n - 1), parts)]:
            if alive.size == 0 or part.size == 0:
                continue
            # the placements the stencil vouches for are free on this part; the others are
            # placed and checked centre by centre (the end pose, one sample that rejects
            # most placements, is checked so at once)
            keep = (np.zeros(alive.size, bool) if vouch is None or part[0] == n - 1
                    else vouch(alive, part))
            ask = np.flatnonzero(~keep)
            if ask.size:
                placed = (end[alive[ask]][:, None] if part[0] == n - 1
                          else place_path(starts[alive[ask]], path[part]))
                road_ok, clear = self._circles_free(np.moveaxis(self.centres(placed), -1, 0))
                hit[alive[ask[road_ok & ~clear]]] = True
                keep[ask] = road_ok & clear
            alive = alive[keep]
        feasible = np.zeros(starts.shape[0], bool)
        feasible[alive] = True
        cost = np.full(starts.shape[0], np.inf)
        if alive.size:
            w = place_path(starts[alive], path)
            # the obstacle distance only at the start, where the cost reads it
            ref = self.fields.sample(w[..., :2], slice(2, 5))
            distance = self.fields.sample(w[:, 0, :2], slice(1, 2))[0]
            cost[alive] = self._stage_cost(w, action.body, action.times, ref, distance,
                                           np.float64(action.alpha_max),
                                           np.bool_(action.kind == "coast"))
        end[:, 2] = wrap_angle(end[:, 2])
        return cost, feasible, end, hit

    def _stencil(self, starts: np.ndarray, path: np.ndarray
                 ) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """A test of whether the footprint circles of the samples ``part`` of ``path``
        placed at the starts ``alive`` (indices into ``starts`` (M, 3)) are all certainly
        free, without placing them: (alive.size,) bool, False being no verdict.

        At a start of heading ψ a circle centre is the start plus d(ψ, sample, circle), so
        in raster coordinates g = (X − X₀)/h it lies at g_s + d/h up to rounding (far below
        :data:`STENCIL_SLACK_CELLS`), and its cell, the one :meth:`Fields.sample_coords`
        interpolates in, is floor(g_s) + floor(d/h − η) + 0, 1 or 2 on each axis
        (floor(a + b) ≤ floor(a) + floor(b) + 1, and η covers the rounding). The least of
        3 × 3 cells (:meth:`Fields.window_least`) from there bounds both fields' values
        from below there as :meth:`Fields.surely_free` does in one cell: one look-up per
        circle centre, its offset computed once per heading of the starts. A placement
        whose blocks are not all on the raster's cells gets no verdict."""
        f = self.fields
        headings, which = np.unique(wrap_angle(starts[:, 2]), return_inverse=True)
        rel = self.centres(place_path(np.c_[np.zeros((headings.size, 2)), headings], path))
        lo = np.floor(rel * (1.0 / f.step) - STENCIL_SLACK_CELLS).astype(np.int64)
        least = f.window_least()
        width = f.data.shape[2] - 1  # cells per row
        last = np.array(f.data.shape[1:]) - 2  # the last cell on each axis
        offsets = lo[..., 0] * width + lo[..., 1]  # (H, S, n): flat offsets
        cell = np.floor((starts[:, :2] - f.origin) * (1.0 / f.step)).astype(np.int64)
        base = cell[:, 0] * width + cell[:, 1]
        threshold = self.radius + FREE_SLACK_M

        def vouch(alive: np.ndarray, part: np.ndarray) -> np.ndarray:
            # only where every block lies on the raster's cells (the others: no verdict)
            span = lo[:, part].reshape(headings.size, -1, 2)
            k, at = which[alive], cell[alive]
            on = np.all((at + span.min(axis=1)[k] >= 0)
                        & (at + span.max(axis=1)[k] <= last), axis=1)
            ok = np.flatnonzero(on)
            index = base[alive[ok], None] + offsets[:, part].reshape(headings.size, -1)[k[ok]]
            on[ok] = least.take(index).min(axis=1) >= threshold
            return on

        return vouch

    def _circles_free(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Whether every circle centre ``xy`` (2, M, S, n) [m] of each placement is on the
        road, and whether every one is clear of the obstacles, by the footprint radius:
        (M,) each. The centres :meth:`Fields.surely_free` vouches for are not interpolated
        (unless ``prefilter`` is off): the same verdicts."""
        road = np.ones(xy.shape[1:], bool)
        clear = np.ones(xy.shape[1:], bool)
        ask = ~self.fields.surely_free(xy, self.radius) if self.prefilter else road.copy()
        if ask.any():
            f = self.fields.sample_coords(xy[:, ask], slice(0, 2))
            road[ask] = f[0] >= self.radius
            clear[ask] = f[1] >= self.radius
        return np.all(road, axis=(1, 2)), np.all(clear, axis=(1, 2))

    def batch(self, actions: list[Action]) -> StageBatch:
        """Prepare ``actions`` for :meth:`price` (valid for any cost model with the same
        weights and footprint, e.g. with and without pop-up obstacles)."""
        path = np.concatenate([a.path for a in actions])  # every action's samples in a row
        points = self.centres(path, self._points)  # (N, P, 2)
        weights = np.concatenate([trapezoid_weights(a.times, axis=0) for a in actions])
        starts = np.cumsum([0] + [a.times.size for a in actions[:-1]])
        body_integrand = np.concatenate([self.body_integrand(a.body[:, 0], a.body[:, 2])
                                         for a in actions])
        return StageBatch(
            actions=list(actions), starts=starts, last=np.r_[starts[1:], path.shape[0]] - 1,
            points=np.ascontiguousarray(np.transpose(points, (2, 1, 0))),
            heading=path[:, 2], weights=weights,
            timed=self._timed_points(actions),
            body_integral=np.add.reduceat(body_integrand * weights, starts),
            start_velocity=np.array([a.body[0, :2] for a in actions]),
            end_heading=np.array([a.path[-1, 2] for a in actions]),
            alpha_max=np.array([a.alpha_max for a in actions], float),
            coast=np.array([a.kind == "coast" for a in actions]))

    def price(self, batch: StageBatch, pose: np.ndarray, moving: MovingObstacles | None = None,
              t_start: float = 0.0, margin: float = 0.0, exact_body: bool = False,
              floor: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cost, feasibility and end pose of every action of ``batch`` from one start pose.

        The exact check and price of eq. 11–12 (bilinear lookups, float64), for the runtime
        planner's look-ahead: one call places all the actions by the SE(2) group action
        and looks the raster up once for every footprint circle and the CoG of every sample.
        With ``moving`` obstacles, an action is feasible only if moreover every footprint
        circle centre of every sample, at its own time ``t_start`` + the sample's time [s],
        is at least the footprint radius + ``margin`` [m] from every moving obstacle present
        then, or else the body rectangle itself at least ``margin``
        (:meth:`MovingObstacles.body_distance`; checked only for the actions that pass the
        static check). With ``exact_body``
        (the stages from a declared start, which the circles may refuse for their own
        margins), a sample the circles find blocked is judged again with the body rectangle
        (:meth:`body_free`, its margins ≥ ``floor`` [m], ≤ 0: a declared start's stages may
        be as close as the start itself, :meth:`Planner.plan`).

        Returns
        -------
        cost : ndarray (A,)
            Meaningful only where feasible (NaN where a sample of an infeasible action
            lies on a raster tile far off the road, not measured).
        feasible : ndarray (A,) bool
        end : ndarray (A, 3)
            End poses (heading wrapped).
        """
        pose = np.asarray(pose, float)
        p0 = float(pose[2])
        c, s = math.cos(p0), math.sin(p0)
        xy = np.array([[c, -s], [s, c]]) @ batch.points.reshape(2, -1)
        xy += pose[:2, None]
        f = self.fields.sample_coords(xy.reshape(batch.points.shape))  # (5, P, N)
        n = self.offsets.size
        free = np.minimum(f[0, :n], f[1, :n]).min(axis=0)
        if exact_body:
            # a circle centre is a point of the body: where one is off the road or in an
            # obstacle the action is out, and only the other actions' samples are judged again
            out = np.maximum.reduceat(free < floor, batch.starts)
            sample_out = np.repeat(out, np.diff(np.r_[batch.starts, free.size]))
            blocked = np.flatnonzero((free < self.radius) & ~sample_out)
            if blocked.size:
                cog = xy.reshape(batch.points.shape)[:, self._cog, blocked].T
                poses = np.column_stack([cog, p0 + batch.heading[blocked]])
                free[blocked[self.body_free(poses, floor)]] = self.radius
        feasible = np.minimum.reduceat(free, batch.starts) >= self.radius
        if moving is not None and len(moving) and feasible.any():
            feasible &= self._clear_of(moving, batch.timed, pose, feasible, t_start,
                                       self.radius + margin)
        lat, cos_ref, sin_ref = f[2:, self._cog]
        heading_diff = batch.heading + (p0 - np.arctan2(sin_ref, cos_ref))
        integral = batch.body_integral + np.add.reduceat(
            self._pose_integrand(heading_diff, lat) * batch.weights, batch.starts)
        speed_x = batch.start_velocity @ np.array([c, -s])
        stage = self._maneuver_cost(integral, batch.alpha_max, speed_x,
                                    f[1, self._cog, batch.starts])
        cost = np.where(batch.coast, self.w.K_r * integral, stage)
        end = np.empty((batch.starts.size, 3))
        end[:, :2] = xy.reshape(batch.points.shape)[:, self._cog, batch.last].T  # the CoG
        end[:, 2] = wrap_angle(p0 + batch.end_heading)
        return cost, feasible, end

    def _timed_points(self, actions: list[Action]) -> TimedPoints:
        """The footprint circle centres of ``actions`` every :data:`MOVING_CHECK_DT_S`
        (and at each end), poses linear in time between the path samples, and the bounding
        disc of each span of :data:`MOVING_SPAN_SAMPLES` of them."""
        points, times, counts, placed = [], [], [], []
        for a in actions:
            keep = np.r_[True, np.diff(a.times) > 1e-9]
            t, path = a.times[keep], a.path[keep]
            grid = np.r_[np.arange(0.0, t[-1], MOVING_CHECK_DT_S), t[-1]]
            poses = np.stack([np.interp(grid, t, path[:, 0]), np.interp(grid, t, path[:, 1]),
                              np.interp(grid, t, np.unwrap(path[:, 2]))], axis=-1)
            points.append(self.centres(poses))
            times.append(grid)
            counts.append(grid.size)
            placed.append(poses)
        xy = np.concatenate(points)  # (N, n, 2)
        # how far a circle centre, or a corner of the body, moves between two checked times
        within = [np.hypot(*np.diff(p, axis=0).T).max() for p in points if len(p) > 1]
        if self._rectangle is not None:
            half, centre_x = self._rectangle
            corners = centre_x * np.array([1.0, 0.0]) + np.array(
                [[1, 1], [1, -1], [-1, 1], [-1, -1]]) * half
            within += [np.hypot(*np.diff(self.corners(p, corners), axis=0).T).max()
                       for p in placed if len(p) > 1]
        step = float(max(within, default=0.0))
        # spans never cross an action: each action's samples cut every MOVING_SPAN_SAMPLES
        first = np.cumsum([0, *counts[:-1]])
        span_starts = np.concatenate([f + np.arange(0, n, MOVING_SPAN_SAMPLES)
                                      for f, n in zip(first, counts, strict=True)])
        span_action = np.repeat(np.arange(len(actions)),
                                [-(-n // MOVING_SPAN_SAMPLES) for n in counts])
        span_ends = np.r_[span_starts[1:], xy.shape[0]]
        lo = np.minimum.reduceat(xy.min(axis=1), span_starts)
        hi = np.maximum.reduceat(xy.max(axis=1), span_starts)
        centre = 0.5 * (lo + hi)
        owner = np.repeat(np.arange(span_starts.size), span_ends - span_starts)
        radius = np.maximum.reduceat(
            np.hypot(*(xy - centre[owner, None]).transpose(2, 0, 1)).max(axis=1), span_starts)
        all_times = np.concatenate(times)
        return TimedPoints(np.ascontiguousarray(np.transpose(xy, (2, 1, 0))), all_times,
                           np.array(counts), step, span_starts, span_action, centre,
                           radius, all_times[span_starts], all_times[span_ends - 1],
                           np.concatenate(placed))

    def _clear_of(self, moving: MovingObstacles, timed: TimedPoints, pose: np.ndarray,
                  candidates: np.ndarray, t_start: float, clearance: float) -> np.ndarray:
        """Of the actions ``candidates`` (A,) bool placed at ``pose``, those whose circle
        centres are ≥ ``clearance`` [m] from the moving obstacles at every checked time
        (``t_start`` + the time from the action's start [s]).

        First each span's bounding disc over its time interval against each obstacle's swept
        box (:meth:`~mplib.planning.moving.MovingObstacles.may_be_near`): the pairs it rules
        out are clear at every checked time, so the times below look only at the others.
        Then the middle of the centres (all within ``spread`` of it) at each time: where it
        is ≥ clearance + spread away, every centre is clear (distance is 1-Lipschitz); the
        centres themselves are looked up only at the other times."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        in_span = np.diff(np.r_[timed.span_starts, timed.times.size])
        spans = np.flatnonzero(candidates[timed.span_action])
        centre = timed.span_centre[spans]
        near = moving.may_be_near(
            np.c_[pose[0] + c * centre[:, 0] - s * centre[:, 1],
                  pose[1] + s * centre[:, 0] + c * centre[:, 1]],
            timed.span_radius[spans], t_start + timed.span_from[spans],
            t_start + timed.span_to[spans], clearance)
        out = np.zeros(candidates.size, bool)
        out[candidates] = True
        if not near.any():
            return out
        # only the samples of the spans near an obstacle, with the obstacles they are near
        keep = near.any(axis=1)
        spans, near = spans[keep], near[keep]
        samples = np.concatenate([np.arange(a, a + n) for a, n in
                                  zip(timed.span_starts[spans], in_span[spans], strict=True)])
        only = np.repeat(near, in_span[spans], axis=0)
        local = timed.points[:, :, samples]  # (2, n, M)
        pts = np.stack([pose[0] + c * local[0] - s * local[1],
                        pose[1] + s * local[0] + c * local[1]], axis=-1)  # (n, M, 2)
        times = t_start + timed.times[samples]
        ends = np.argmin(self.offsets), np.argmax(self.offsets)  # every centre between
        spread = 0.5 * float(self.offsets[ends[1]] - self.offsets[ends[0]])
        middle = 0.5 * (pts[ends[0]] + pts[ends[1]])
        d = moving.distance(middle, times, near=clearance + spread, only=only) - spread
        close = np.flatnonzero(d < clearance)
        if close.size:
            d[close] = moving.distance(pts[:, close], times[close], near=clearance,
                                       only=only[close]).min(axis=0)
        blocked = np.flatnonzero(d < clearance)
        if blocked.size and self._rectangle is not None:
            # the circles stick out of the body (0.4 m beside a 4.5 × 1.6 m car): judge the
            # rectangle itself, with the margin for the time between checks
            rel = timed.poses[samples[blocked]]
            poses = np.column_stack([pose[0] + c * rel[:, 0] - s * rel[:, 1],
                                     pose[1] + s * rel[:, 0] + c * rel[:, 1], pose[2] + rel[:, 2]])
            body = moving.body_distance(poses, times[blocked], tuple(self._rectangle[0]),
                                        self._rectangle[1], only=only[blocked])
            blocked = blocked[body < clearance - self.radius]
        out[np.repeat(timed.span_action[spans], in_span[spans])[blocked]] = False
        return out

    def screen(self, pose: np.ndarray, rel: tuple, weights: np.ndarray,
               body_integral: np.ndarray, start_velocity: tuple, alpha_max: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """Check and price many maneuver paths from one start pose, fast.

        For scoring thousands of online candidates (the clothoid lane change): single
        precision and nearest-node lookups (:meth:`Fields.screen_rasters`), which err by up
        to h·√2/2 in a distance (h the raster step) and round the reference fields to the
        nearest node. The planner re-checks a candidate with :meth:`evaluate` before it
        accepts it. Priced as a maneuver (C_p).

        Parameters
        ----------
        pose : array (3,)
            Start pose [X m, Y m, ψ rad].
        rel : tuple of 3 arrays (S, M)
            Paths X, Y [m], ψ [rad] in the frame of ``pose``; sample j of path i at [j, i].
        weights : array
            Trapezoid weights of the samples [s] (:func:`trapezoid_weights`), broadcasting
            against (S, M).
        body_integral : array (M,)
            The body-velocity part of each path's tracking integral
            (∫ :meth:`body_integrand` dt).
        start_velocity : tuple
            ẋ, ẏ [m/s] at the first sample, scalars or (M,).
        alpha_max : array (M,)
            [rad].

        Returns
        -------
        cost : ndarray (M,)
            C_p; ∞ where infeasible.
        feasible : ndarray (M,) bool
        """
        f = self.fields
        rasters = f.screen_rasters()
        x0, y0, p0 = (float(v) for v in pose)
        c, s, inv_h = math.cos(p0), math.sin(p0), 1.0 / f.step
        x, y, psi = rel
        # the CoG in raster coordinates (X − X₀)/h, (Y − Y₀)/h
        u = x * np.float32(c * inv_h)
        u -= y * np.float32(s * inv_h)
        u += np.float32((x0 - f.origin[0]) * inv_h)
        v = x * np.float32(s * inv_h)
        v += y * np.float32(c * inv_h)
        v += np.float32((y0 - f.origin[1]) * inv_h)
        heading = psi + np.float32(p0)
        cos_h, sin_h = np.cos(heading), np.sin(heading)
        cog = f.nearest_node(u, v)
        clearance = rasters.free.take(cog) if 0.0 in self.offsets else None
        for o in self.offsets[self.offsets != 0]:
            k = f.nearest_node(u + np.float32(o * inv_h) * cos_h,
                               v + np.float32(o * inv_h) * sin_h)
            free = rasters.free.take(k)
            clearance = free if clearance is None else np.minimum(clearance, free,
                                                                   out=clearance)
        assert clearance is not None  # the footprint has at least one circle
        feasible = clearance.min(axis=0) >= self.radius
        # price the feasible paths only (as evaluate does)
        ok = feasible.nonzero()[0]
        cog = cog[:, ok]
        integrand = self._pose_integrand(heading[:, ok] - rasters.ref_heading.take(cog),
                                         rasters.lateral_offset.take(cog))
        weights = np.broadcast_to(weights, heading.shape)[:, ok]
        integral = np.asarray(body_integral)[ok] + (integrand * weights).sum(axis=0)
        vx0, vy0 = (np.broadcast_to(v, feasible.shape)[ok] for v in start_velocity)
        d = f.sample(np.asarray(pose[:2], float), slice(1, 2))[0]
        cost = np.full(feasible.shape, np.inf)
        cost[ok] = self._maneuver_cost(integral, np.asarray(alpha_max)[ok],
                                       vx0 * c - vy0 * s, d)
        return cost, feasible

    def _stage_cost(self, world, body, times, ref, distance, alpha_max, coast) -> np.ndarray:
        """C_q or C_p of placed paths; ``ref`` = (lateral offset, cos, sin) at the CoG
        samples, shape (3, ..., S), ``distance`` the obstacle distance at the start (...)."""
        integral = self.tracking_integral(world, body, times, ref)
        start, b0 = world[..., 0, :], body[..., 0, :]
        speed_x = b0[..., 0] * np.cos(start[..., 2]) - b0[..., 1] * np.sin(start[..., 2])
        stage = self._maneuver_cost(integral, alpha_max, speed_x, distance)
        return np.where(coast, self.w.K_r * integral, stage)

    def _maneuver_cost(self, integral, alpha_max, speed_x, distance):
        """C_p = K_r^m·∫ + K_p^m·|α_max| + K_o·max(Ẋ, 0)/(max(d, 0) + ε) (eq. 11–12), with the
        inertial X speed Ẋ [m/s] and the obstacle distance d [m] at the start."""
        stage = self.w.K_r_m * integral + self.w.K_p_m * np.abs(alpha_max)
        if self.w.K_o > 0:
            stage = stage + self.w.K_o * np.maximum(speed_x, 0) / (np.maximum(distance, 0)
                                                                   + self.w.epsilon)
        return stage

    def least_cost_rate(self, batch: StageBatch) -> float:
        """A lower bound on the cost per second [1/s] of every action of ``batch`` from any
        pose: the pose part of the tracking integrand, the obstacle term and the entry's
        start are ≥ 0, so a stage costs at least K·∫(body part) (+ K_p^m·|α_max| for a
        maneuver), whose least ratio to the duration bounds any plan's cost by its
        duration (the timed search's heuristic where J is ∞)."""
        durations = np.array([a.duration for a in batch.actions], float)
        bound = np.where(batch.coast, self.w.K_r * batch.body_integral,
                         self.w.K_r_m * batch.body_integral
                         + self.w.K_p_m * np.abs(batch.alpha_max))
        return float(np.min(bound / np.maximum(durations, 1e-9), initial=np.inf))

    def body_integrand(self, vx, yaw_rate):
        """The part of (η − η_ref)ᵀW(η − η_ref) in the body velocities: speed error to
        ẋ_ref and yaw rate (reference 0)."""
        w = self.w.tracking
        return w[0] * (vx - self.v_ref) ** 2 + w[2] * yaw_rate**2

    def _pose_integrand(self, heading_diff, lateral):
        """The part in the pose: heading error to ψ_ref and lateral offset (reference 0).

        ``heading_diff`` = ψ − ψ_ref [rad], any multiple of 2π off (reduced here to
        [−π, π]; the dtype of the arguments is kept)."""
        w = self.w.tracking
        err = heading_diff - (2 * np.pi) * np.rint(heading_diff * (0.5 / np.pi))
        return w[1] * err**2 + w[3] * lateral**2

    def tracking_integral(self, world: np.ndarray, body: np.ndarray, times: np.ndarray,
                          ref: np.ndarray) -> np.ndarray:
        """∫(η − η_ref)ᵀW(η − η_ref) dt along placed paths (..., S, 3) → (...).

        ``ref`` holds the reference fields (lateral offset, cos, sin of the heading) at the
        samples, shape (3, ..., S).
        """
        lat, c, s = ref
        integrand = (self.body_integrand(body[..., 0], body[..., 2])
                     + self._pose_integrand(world[..., 2] - np.arctan2(s, c), lat))
        return _trapezoid(integrand, times, axis=-1)


def footprint_moving_distance(moving: MovingObstacles, poses: np.ndarray, times: ArrayLike,
                              offsets: np.ndarray, radius: float,
                              rectangle: tuple[np.ndarray, float] | None,
                              within: float = math.inf) -> np.ndarray:
    """The one measure of a footprint's clearance to moving obstacles, for the planner
    (:meth:`CostModel.moving_distance`) and the closed loop's summary alike: the distance
    [m] from the body at poses (M, 3) [X m, Y m, ψ rad] at times (M,) or one time [s] to the
    nearest moving obstacle present then (∞ where none is), ≤ 0 where they overlap.

    Against a rectangle or a disc (every CommonRoad obstacle) it is the exact distance of the
    body rectangle ``rectangle`` (:func:`body_rectangle`: half sides, centre offset [m]);
    against any other polygon, or without a rectangle (one circle), the distance of the
    covering circles at ``offsets`` [m] of radius ``radius`` [m], which hold the body: a
    lower bound of it. The least over the obstacles.

    It is so where it is below ``within`` [m]; beyond, it is some value ≥ ``within``: the
    obstacles :meth:`~mplib.planning.moving.MovingObstacles.may_be_near` rules out of the
    disc about the circles are not measured (a test of collision, ``within`` = 0, looks at
    the few near the body, not at every car of the scene)."""
    poses = np.asarray(poses, float).reshape(-1, 3)
    times = np.broadcast_to(np.asarray(times, float), poses.shape[:1])
    cos, sin = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
    centres = np.stack([poses[:, 0:1] + offsets * cos, poses[:, 1:2] + offsets * sin], axis=-1)
    only = np.ones((len(poses), len(moving)), bool)
    if math.isfinite(within):  # every circle lies within ``reach`` of the middle one
        middle = 0.5 * float(offsets.min() + offsets.max())
        reach = 0.5 * float(offsets.max() - offsets.min()) + radius
        only = moving.may_be_near(poses[:, :2] + middle * np.c_[cos, sin],
                                  np.full(len(poses), reach), times, times, within)
    # per obstacle the body's distance where it is exact, else the circles' (a lower bound)
    body = moving.body_judged if rectangle is not None else np.zeros(len(moving), bool)
    circles = moving.distance(centres, times[:, None], near=within + radius,
                              only=(only & ~body)[:, None, :]).min(axis=-1) - radius
    if rectangle is None or not body.any():
        return circles
    half, centre_x = rectangle
    return np.minimum(circles, moving.body_distance(poses, times, tuple(half), centre_x,
                                                    only=only & body))


def body_rectangle(offsets: np.ndarray, radius: float
                   ) -> tuple[np.ndarray, float] | None:
    """The body rectangle of the n ≥ 2 covering circles at ``offsets`` [m] of radius
    ``radius`` [m] (:class:`mplib.planning.geometry.Footprint`: length = n·spacing, width =
    2·√(r² − (spacing/2)²)): its half sides (along, across) [m] and its centre's offset along
    the body x axis [m]. None for one circle (the rectangle's size is not known from it)."""
    offsets = np.sort(np.asarray(offsets, float))
    if offsets.size < 2:
        return None
    spacing = float(offsets[1] - offsets[0])
    half = np.array([0.5 * spacing * offsets.size,
                     math.sqrt(max(radius ** 2 - (spacing / 2) ** 2, 0.0))])
    return half, float(0.5 * (offsets[0] + offsets[-1]))


def body_cover(offsets: np.ndarray, radius: float, disc_radius: float) -> np.ndarray | None:
    """Centres (K, 2) [m, body frame] of discs of radius ``disc_radius`` whose union covers the
    body rectangle of the n ≥ 2 covering circles at ``offsets`` [m] of radius ``radius`` [m]
    (:class:`mplib.planning.geometry.Footprint`: length = n·spacing, width =
    2·√(r² − (spacing/2)²)); a grid of spacing ≤ √2·ρ, so every point of the rectangle is
    within ρ of a centre. None for one circle (the rectangle's size is not known from it)."""
    rectangle = body_rectangle(offsets, radius)
    if rectangle is None:
        return None
    (length, width), centre_x = 2.0 * rectangle[0], rectangle[1]

    def axis(size: float) -> np.ndarray:
        count = max(1, math.ceil(size / (math.sqrt(2.0) * disc_radius)))
        return (np.arange(count) + 0.5) * (size / count) - size / 2

    bx, by = np.meshgrid(centre_x + axis(length), axis(width), indexing="ij")
    return np.column_stack([bx.ravel(), by.ravel()])


def trapezoid_weights(times: np.ndarray, axis: int = -1) -> np.ndarray:
    """Weights [s] of the trapezoid rule at samples ``times`` along ``axis``: half the
    interval on each side (samples with equal times get none)."""
    times = np.asarray(times, float)
    dt = 0.5 * np.diff(times, axis=axis)
    head = [slice(None)] * times.ndim
    tail = list(head)
    head[axis], tail[axis] = slice(None, -1), slice(1, None)
    weights = np.zeros_like(times)
    weights[tuple(head)] += dt
    weights[tuple(tail)] += dt
    return weights


def _trapezoid(values: np.ndarray, times: np.ndarray, axis: int) -> np.ndarray:
    """Trapezoid rule along ``axis``."""
    return np.sum(values * trapezoid_weights(times, axis), axis=axis)


@dataclass(frozen=True)
class TimedPoints:
    """Where the footprint circles of a batch's actions are over time, in the start frame.

    Attributes
    ----------
    points : ndarray (2, n, N)
        X, Y of the n circle centres at every checked time [m], action after action.
    times : ndarray (N,)
        Time of each from its action's start [s]: every :data:`MOVING_CHECK_DT_S` and the
        action's end.
    counts : ndarray (A,) int
        Checked times of each action.
    step : float
        Largest distance a circle centre or a corner of the body rectangle moves between
        two checked times of an action [m].
    span_starts : ndarray (S,) int
        First checked time of each span: :data:`MOVING_SPAN_SAMPLES` consecutive checked
        times of one action (fewer at its end).
    span_action : ndarray (S,) int
        The action each span belongs to.
    span_centre : ndarray (S, 2)
        Centre of a disc holding every circle centre of the span, in the start frame [m].
    span_radius : ndarray (S,)
        Its radius [m].
    span_from, span_to : ndarray (S,)
        The span's first and last checked time from its action's start [s].
    """

    points: np.ndarray
    times: np.ndarray
    counts: np.ndarray
    step: float
    span_starts: np.ndarray
    span_action: np.ndarray
    span_centre: np.ndarray
    span_radius: np.ndarray
    span_from: np.ndarray
    span_to: np.ndarray
    poses: np.ndarray
    """(N, 3): the pose [X m, Y m, ψ rad] at every checked time, in the start frame (the
    body rectangle's, judged where the circles find an obstacle too close)."""


@dataclass(frozen=True)
class StageBatch:
    """Actions prepared by :meth:`CostModel.batch` for pricing from any start pose.

    What does not depend on the start pose is computed once. The samples of all the actions
    are stored one after another (N in all); action i's start at ``starts[i]``.

    Attributes
    ----------
    actions : list of Action
    starts, last : ndarray (A,) int
        Index of each action's first and last sample.
    points : ndarray (2, P, N)
        X, Y of the footprint circle centres (and of the CoG, if no circle is centred
        there) at every sample, in the start frame [m].
    heading : ndarray (N,)
        Heading relative to the start [rad].
    weights : ndarray (N,)
        Trapezoid weights of the samples within their action [s].
    timed : TimedPoints
        The footprint circle centres at a fine time step, for the moving obstacles.
    body_integral : ndarray (A,)
        The body-velocity part of each action's tracking integral.
    start_velocity : ndarray (A, 2)
        ẋ, ẏ at the first sample [m/s].
    end_heading : ndarray (A,)
        Heading at the end relative to the start [rad].
    alpha_max : ndarray (A,)
        [rad].
    coast : ndarray (A,) bool
    """

    actions: list
    starts: np.ndarray
    last: np.ndarray
    points: np.ndarray
    heading: np.ndarray
    weights: np.ndarray
    timed: TimedPoints
    body_integral: np.ndarray
    start_velocity: np.ndarray
    end_heading: np.ndarray
    alpha_max: np.ndarray
    coast: np.ndarray
