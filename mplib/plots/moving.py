"""Moving obstacles in a picture: their paths, and at a few labelled times each obstacle and
the vehicle together, one colour per time (the closed-loop and the plan pictures alike)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mplib.planning.geometry import CircleObstacle
from mplib.planning.moving import MovingObstacles
from mplib.plots.planning import draw_footprint


def obstacle_patch(obstacle, **style):
    """A matplotlib patch of a static :mod:`~mplib.planning.geometry` obstacle."""
    from matplotlib.patches import Circle, Polygon

    if isinstance(obstacle, CircleObstacle):
        return Circle(obstacle.centre, obstacle.radius, **style)
    return Polygon(obstacle.polygon.vertices, closed=True, **style)


def snapshot_times(t_end: float, count: int = 6, t_start: float = 0.0) -> np.ndarray:
    """At most ``count`` + 1 times [s] from ``t_start`` to ``t_end``, multiples of a round
    step (0.5, 1, 2, 5 s, …), at which the moving obstacles are drawn."""
    steps = [m * 10.0**e for e in range(-1, 4) for m in (1.0, 2.0, 5.0)]
    step = next((h for h in steps if (t_end - t_start) / h <= count), steps[-1])
    first = np.ceil(t_start / step - 1e-9) + 0.0  # not -0.0
    return step * np.arange(first, np.floor(t_end / step + 1e-9) + 1)


def draw_moving(ax, plt, moving: MovingObstacles, t_start: float, t_end: float,
                vehicle_pose: Callable[[float], np.ndarray], length_m: float,
                width_m: float) -> None:
    """Draw ``moving`` over scenario times [t_start, t_end] [s]: each obstacle's centre path,
    and at :func:`snapshot_times` the obstacles (filled, their time written on them) and the
    vehicle's footprint at ``vehicle_pose(t)`` [m, m, rad] (outline), in one colour per
    time. The legend gets one entry for the paths and one (short) per time."""
    if not len(moving):
        return
    span = np.linspace(t_start, t_end, 200)
    for i, o in enumerate(moving.items):
        here = span[o.present(span)]
        if here.size:
            xy = o.poses_at(here)[:, :2]
            ax.plot(xy[:, 0], xy[:, 1], ":", color="#7f0000", lw=1.2, zorder=1.5,
                    label="moving obstacles' paths (centre)" if i == 0 else None)
    times = snapshot_times(t_end, t_start=t_start)
    colours = plt.cm.plasma(np.linspace(0.0, 0.85, max(len(times), 1)))
    first = True
    for when, c in zip(times, colours, strict=False):
        drawn = False
        for o in moving.items:
            there = o.at(float(when))
            if there is None:
                continue
            ax.add_patch(obstacle_patch(there, facecolor=c, alpha=0.35, edgecolor=c, lw=1.2,
                                        zorder=2.2))
            centre = o.poses_at(np.array([when]))[0, :2]
            ax.annotate(f"{when:g} s", centre, fontsize=7, ha="center", va="center",
                        color="k", zorder=6)
            drawn = True
        if drawn:
            draw_footprint(ax, vehicle_pose(float(when)), length_m, width_m, c, lw=2.0)
            ax.plot([], [], "s", color=c, alpha=0.6, label=f"t = {when:g} s" + (
                ": moving obstacles (filled) and the vehicle (outline)" if first else ""))
            first = False
