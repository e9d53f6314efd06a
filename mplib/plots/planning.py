"""Pictures of plans: road, obstacles, target set, planned path and footprints (Fig. 5/7/8/10)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mplib.planning.geometry import place_path
from mplib.plots import save_figure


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


def road_extent(fields, margin: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """The corners (X, Y) [m] of the box around the road, ``margin`` [m] wide."""
    on_road = np.argwhere(fields.data[0] >= 0)
    return (fields.origin + fields.step * on_road.min(axis=0) - margin,
            fields.origin + fields.step * on_road.max(axis=0) + margin)


def frame_road(ax, fields, margin: float = 2.0) -> None:
    """Axis limits around the road, at equal aspect (a long road makes a wide picture:
    :func:`plan_figure`)."""
    lo, hi = road_extent(fields, margin)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.ticklabel_format(useOffset=False, style="plain")


def plan_figure(plt, fields):
    """A figure whose axes fit the road at equal aspect: 16 in wide for a long road, 9 in
    otherwise, as high as the road's proportions ask (2.4-9 in)."""
    lo, hi = road_extent(fields)
    width_m, height_m = hi - lo
    width_in = 16.0 if width_m > 1.5 * height_m else 9.0
    height_in = min(9.0, max(2.4, width_in * height_m / width_m + 1.4))
    return plt.subplots(figsize=(width_in, height_in))


GROUP_SEGMENTS = 8
"""Above this many segments, a plan's legend has one entry per kind of segment."""

KIND_COLOURS = {"maneuver": "#1f77b4", "trim": "#ff7f0e", "clothoid": "#2ca02c"}
KIND_LABELS = {"maneuver": "maneuvers", "trim": "coasting in a trim",
               "clothoid": "clothoid lane changes"}


def _rect(x0, x1, y0, y1, colour):
    from matplotlib.patches import Rectangle

    return Rectangle((x0, y0), x1 - x0, y1 - y0, fill=True, alpha=0.25, color=colour,
                     label="target set")


def draw_footprint(ax, pose, length: float, width: float, colour: str,
                   lw: float = 0.8) -> None:
    """The body rectangle at a pose [m, m, rad] (length, width [m]; outline width lw [pt])."""
    from matplotlib.patches import Polygon

    c, s = math.cos(pose[2]), math.sin(pose[2])
    corners = np.array([[length / 2, width / 2], [length / 2, -width / 2],
                        [-length / 2, -width / 2], [-length / 2, width / 2]])
    pts = pose[:2] + corners @ np.array([[c, s], [-s, c]])
    ax.add_patch(Polygon(pts, closed=True, fill=False, edgecolor=colour, lw=lw))


def plot_plan(planner, plan, path: str | Path, scenario=None, every_s: float = 0.5) -> Path:
    """Draw a plan over its scenario, the clothoid candidates considered coloured by cost
    (Fig. 10), and for an infeasible plan why: the best partial plans tried, where each one
    fails, and the grid states from which the target is reachable."""
    plt = _plt()
    fig, ax = plan_figure(plt, planner.costs.fields)
    draw_scene(ax, planner.costs.fields, planner.target)
    _draw_candidates(ax, plt, plan.candidates)
    if not plan.feasible:
        draw_infeasible(ax, planner, plan)
    length = float(planner.lib.vehicle["length_m"])
    width = float(planner.lib.vehicle["width_m"])
    ref = plan.reference(0.05)
    grouped = len(plan.segments) > GROUP_SEGMENTS
    tab10 = plt.cm.tab10(np.arange(10))
    colours = [KIND_COLOURS[s.kind] if grouped else tab10[k % 10]
               for k, s in enumerate(plan.segments)]
    if ref:
        counts = {kind: sum(s.kind == kind for s in plan.segments) for kind in KIND_LABELS}
        for k, seg in enumerate(plan.segments):
            m = ref["segment"] == k
            idx = np.flatnonzero(m)
            if idx.size and idx[-1] + 1 < ref["t"].size:
                idx = np.r_[idx, idx[-1] + 1]
            if grouped:
                first = next(s for s in plan.segments if s.kind == seg.kind) is seg
                label = f"{KIND_LABELS[seg.kind]} ({counts[seg.kind]})" if first else None
            else:
                label = seg.name if seg.kind != "trim" else f"{seg.name} {seg.duration:.2f} s"
            ax.plot(ref["X"][idx], ref["Y"][idx], color=colours[k], lw=2.5, label=label)
        step = max(1, round(every_s / 0.05))
        for i in range(0, ref["t"].size, step):
            pose = np.array([ref["X"][i], ref["Y"][i], ref["psi"][i]])
            draw_footprint(ax, pose, length, width, colours[ref["segment"][i]])
        if scenario is not None:
            _draw_plan_moving(ax, plt, scenario, plan, ref, length, width)
    ax.plot(*plan.start_pose[:2], "ko", ms=5, label="start")
    status = "feasible" if plan.feasible else f"infeasible: {plan.reason}"
    ax.set(xlabel="X [m]", ylabel="Y [m]",
           title=f"{planner.scenario}: {status}; cost {plan.cost:.2f}, "
                 f"α_max {math.degrees(plan.alpha_max):.2f}°")
    frame_road(ax, planner.costs.fields)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    # the user named this file (--png FILE): any PNG there is replaced, nothing else
    return save_figure(fig, path, force=True, dpi=110, bbox_inches="tight")


def _draw_plan_moving(ax, plt, scenario, plan, ref: dict, length: float,
                      width: float) -> None:
    """The scenario's moving obstacles over the plan's time, with the planned vehicle at the
    same labelled times (:func:`mplib.plots.moving.draw_moving`)."""
    from mplib.plots.moving import draw_moving

    t = plan.start_time + ref["t"]

    def pose(when: float) -> np.ndarray:
        k = min(int(np.searchsorted(t, when - 1e-9)), t.size - 1)
        return np.array([ref["X"][k], ref["Y"][k], ref["psi"][k]])

    draw_moving(ax, plt, scenario.world.moving, float(t[0]), float(t[-1]), pose, length,
                width)


def _draw_candidates(ax, plt, candidates) -> None:
    """Fig. 10: every online clothoid candidate, feasible ones coloured by their cost (stage
    cost + J at the end), infeasible ones light red."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize

    feasible, costs, infeasible = [], [], []
    for cand in candidates:
        every = max(1, cand.feasible.size // 150)
        total = cand.cost if cand.total is None else cand.total
        for world, ok, c in zip(cand.paths(every), cand.feasible[::every], total[::every],
                                strict=True):
            if ok and np.isfinite(c):
                feasible.append(world[:, :2])
                costs.append(c)
            else:
                infeasible.append(world[:, :2])
    if infeasible:
        ax.add_collection(LineCollection(infeasible, colors="#f4a6a6", lw=0.4, zorder=1,
                                         label="infeasible candidate (off road, collision "
                                               "or beyond eq. 10)"))
    if feasible:
        norm = Normalize(float(np.min(costs)), float(np.max(costs)))
        lines = LineCollection(feasible, array=np.asarray(costs), cmap="viridis_r", norm=norm,
                               lw=0.5, zorder=1, label="feasible candidate (colour: cost)")
        ax.add_collection(lines)
        plt.colorbar(lines, ax=ax, orientation="horizontal", pad=0.1, fraction=0.04,
                     label="clothoid candidate cost: stage cost + J at its end [-]")


PARTIAL_DEPTH = 3
"""Stages of the partial plans drawn for an infeasible plan."""
PARTIAL_BEAM = 6
"""Partial plans kept per stage (those ending nearest the target set)."""


def draw_infeasible(ax, planner, plan) -> None:
    """Why no plan exists: the grid (X, Y) cells from which the target is reachable (in some
    trim and heading), and the best partial plans from the start — the action sequences that
    get nearest the target set, up to :data:`PARTIAL_DEPTH` stages, kept
    :data:`PARTIAL_BEAM` per stage — each drawn up to where its footprint first leaves the
    road (orange ×) or hits an obstacle (red ×). Sequences that end free in the target set
    (green) show a plan the grid's interpolation misses (``grid`` in docs/scenarios.md)."""
    from matplotlib.colors import ListedColormap

    reach = planner.area.to_box(np.isfinite(planner.J).any(axis=(0, 2)), False)
    if reach.any():
        ax.pcolormesh(planner.x, planner.y, np.ma.masked_where(~reach.T, reach.T),
                      cmap=ListedColormap(["#9ecae1"]), shading="nearest", alpha=0.6,
                      zorder=1.5)
        ax.fill([], [], color="#9ecae1", alpha=0.6,
                label="grid states that reach the target (some trim, heading)")
    t = planner.target
    goal = np.array([np.mean(t["x"]), np.mean(t["y"])])
    Beam = list[tuple[np.ndarray, str, list[np.ndarray]]]  # (pose, trim, paths so far)
    beam: Beam = [(np.asarray(plan.start_pose, float), plan.start_trim, [])]
    failed: list[tuple[list[np.ndarray], str]] = []
    arrived: list[list[np.ndarray]] = []
    for _ in range(PARTIAL_DEPTH):
        grown: Beam = []
        for pose, trim, pieces in beam:
            for action in planner.actions.get(trim, []):
                world = place_path(pose, action.path)
                k, why = first_failure(planner.costs, world)
                if why is None and bool(planner.in_target(world[-1])):
                    arrived.append([*pieces, world])
                elif why is None:
                    grown.append((world[-1], action.to_trim, [*pieces, world]))
                else:
                    failed.append(([*pieces, world[:k + 1]], why))
        grown.sort(key=lambda g: float(np.linalg.norm(g[0][:2] - goal)))
        beam = grown[:PARTIAL_BEAM]
    for i, pieces in enumerate(arrived[:PARTIAL_BEAM]):
        xy = np.concatenate(pieces)[:, :2]
        ax.plot(xy[:, 0], xy[:, 1], color="#2ca02c", lw=1.5, zorder=3, label=None if i else
                "free and in the target (between grid nodes the DP does not count)")
    failed.sort(key=lambda f: float(np.linalg.norm(f[0][-1][-1, :2] - goal)))
    marks = {"off road": ("orange", "fails: off the road"),
             "collision": ("#d62728", "fails: collision")}
    shown: set[str | None] = set()
    for pieces, why in failed[:2 * PARTIAL_BEAM]:
        xy = np.concatenate(pieces)[:, :2]
        ax.plot(xy[:, 0], xy[:, 1], color="0.2", lw=1, zorder=3,
                label=None if shown else "best partial plans tried")
        colour, label = marks[why]
        ax.plot(*xy[-1], "x", color=colour, ms=9, mew=2.5, zorder=4,
                label=None if why in shown else label)
        shown |= {why, None}


def first_failure(costs, world: np.ndarray) -> tuple[int, str | None]:
    """First sample of a placed path (S, 3) whose footprint is not free, and why (``off road``
    or ``collision``); (S, None) if the whole path is free."""
    f = costs.fields.sample(costs.centres(world), slice(0, 2))
    on_road = (f[0] >= costs.radius).all(axis=-1)
    clear = (f[1] >= costs.radius).all(axis=-1)
    bad = np.flatnonzero(~(on_road & clear))
    if not bad.size:
        return world.shape[0], None
    k = int(bad[0])
    return k, "off road" if not on_road[k] else "collision"
