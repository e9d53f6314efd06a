"""Pictures of plans: road, obstacles, target set, planned path and footprints (Fig. 5/7/8/10)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_scene(ax, fields, target: dict) -> None:
    """Road (grey), obstacles (red) and the target set (green) from the planner's fields."""
    nx, ny = fields.data.shape[1:]
    xs = fields.origin[0] + fields.step * np.arange(nx)
    ys = fields.origin[1] + fields.step * np.arange(ny)
    road, obst = fields.data[0].T, fields.data[1].T
    ax.contourf(xs, ys, road, levels=[0, np.inf], colors=["0.88"])
    ax.contour(xs, ys, road, levels=[0], colors=["0.3"], linewidths=1.2)
    if np.any(obst <= 0):
        ax.contourf(xs, ys, obst, levels=[-np.inf, 0], colors=["#d62728"], alpha=0.8)
    (x0, x1), (y0, y1) = target["x"], target["y"]
    ax.add_patch(_rect(x0, x1, y0, y1, "#2ca02c"))


def frame_road(ax, fields, margin: float = 2.0) -> None:
    """Axis limits around the road; equal aspect unless the road is long and straight."""
    on_road = np.argwhere(fields.data[0] >= 0)
    lo = fields.origin + fields.step * on_road.min(axis=0) - margin
    hi = fields.origin + fields.step * on_road.max(axis=0) + margin
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    if (hi[0] - lo[0]) < 4 * (hi[1] - lo[1]):  # long straight roads are drawn stretched
        ax.set_aspect("equal")


def _rect(x0, x1, y0, y1, colour):
    from matplotlib.patches import Rectangle

    return Rectangle((x0, y0), x1 - x0, y1 - y0, fill=True, alpha=0.25, color=colour,
                     label="target set")


def draw_footprint(ax, pose, length: float, width: float, colour: str) -> None:
    """The body rectangle at a pose."""
    from matplotlib.patches import Polygon

    c, s = math.cos(pose[2]), math.sin(pose[2])
    corners = np.array([[length / 2, width / 2], [length / 2, -width / 2],
                        [-length / 2, -width / 2], [-length / 2, width / 2]])
    pts = pose[:2] + corners @ np.array([[c, s], [-s, c]])
    ax.add_patch(Polygon(pts, closed=True, fill=False, edgecolor=colour, lw=0.8))


def plot_plan(planner, plan, path: str | Path, scenario=None, every_s: float = 0.5) -> Path:
    """Draw a plan over its scenario (and the clothoid candidates considered, Fig. 10)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 7))
    draw_scene(ax, planner.costs.fields, planner.target)
    for cand in plan.candidates:
        every = max(1, cand.feasible.size // 150)
        for world, feasible in zip(cand.paths(every), cand.feasible[::every], strict=True):
            ax.plot(world[:, 0], world[:, 1], color="0.55" if feasible else "#f4a6a6",
                    lw=0.4, zorder=1)
    length = float(planner.lib.vehicle["length_m"])
    width = float(planner.lib.vehicle["width_m"])
    ref = plan.reference(0.05)
    colours = plt.cm.tab10(np.arange(10))
    if ref:
        for k, seg in enumerate(plan.segments):
            m = ref["segment"] == k
            idx = np.flatnonzero(m)
            if idx.size and idx[-1] + 1 < ref["t"].size:
                idx = np.r_[idx, idx[-1] + 1]
            label = seg.name if seg.kind != "trim" else f"{seg.name} {seg.duration:.2f} s"
            ax.plot(ref["X"][idx], ref["Y"][idx], color=colours[k % 10], lw=2.5, label=label)
        step = max(1, round(every_s / 0.05))
        for i in range(0, ref["t"].size, step):
            pose = np.array([ref["X"][i], ref["Y"][i], ref["psi"][i]])
            draw_footprint(ax, pose, length, width, colours[ref["segment"][i] % 10])
    ax.plot(*plan.start_pose[:2], "ko", ms=5)
    status = "feasible" if plan.feasible else f"infeasible: {plan.reason}"
    ax.set(xlabel="X [m]", ylabel="Y [m]",
           title=f"{planner.scenario}: {status}; cost {plan.cost:.2f}, "
                 f"α_max {math.degrees(plan.alpha_max):.2f}°")
    frame_road(ax, planner.costs.fields)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
