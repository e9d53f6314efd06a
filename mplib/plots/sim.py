"""Pictures of closed-loop runs (paper Fig. 6–9, 11, 12), from a run or a run file.

Every function takes :class:`~mplib.scenario.runfile.RunFile` views (``read_run`` of a saved run,
``run_view`` of a fresh one), so ``mplib simulate --png`` and ``mplib plot`` draw the same.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mplib.planning.geometry import Polyline
from mplib.plots import check_pictures, save_figure
from mplib.plots.axes import MIN_SPAN, y_span
from mplib.plots.maneuvers import front_slip_angle
from mplib.plots.moving import draw_moving, obstacle_patch
from mplib.plots.planning import draw_footprint
from mplib.scenario.runfile import RunFile
from mplib.sim.closed_loop import (
    MIN_SLIP_SPEED_MPS,
    MODES,
    masked_slip_angles,
    sideslip,
    time_limit_text,
)
from mplib.sim.summary import SimSummary

RUN_PICTURES = ("trajectory", "states", "slip", "mpc_time")
"""The pictures of one run: ``<scenario>_<kind>.png``."""


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def road_outline(road) -> np.ndarray:
    """The road's boundary polygon (K, 2) [m]; a corridor's drawn with mitre corners (the
    planner's corridor rounds its outer corners)."""
    if road.polygon is not None:
        return road.polygon.vertices
    half = road.width / 2
    return np.concatenate([road.centerline.offset(half).vertices,
                           road.centerline.offset(-half).vertices[::-1]])


def draw_road(ax, scenario, events: Sequence[tuple[float, str]] | None = None) -> None:
    """Road, lane markings, obstacles (pop-ups hatched; labelled with when they appeared
    if the run's ``events`` are given), target set."""
    from matplotlib.patches import Polygon, Rectangle

    road = scenario.world.road
    ax.add_patch(Polygon(road_outline(road), closed=True, facecolor="0.82",
                         edgecolor="0.3", lw=1.2, zorder=0))
    for i in range(road.lanes - 1):
        mark = road.lane_center(i).offset(road.lane_width / 2).vertices
        ax.plot(mark[:, 0], mark[:, 1], color="white", ls=(0, (6, 6)), lw=1.5, zorder=0.5)
    appeared = [t for t, text in events or () if "appeared" in text]
    static = [cfg for cfg in scenario.obstacles if not cfg.moving]
    for o, cfg in zip(scenario.world.obstacles.items, static, strict=True):
        popup = cfg.appear_time is not None or cfg.appear_distance is not None
        label = None
        if popup and events is not None:
            label = (f"pop-up obstacle, appeared at t = {appeared.pop(0):.2f} s" if appeared
                     else "pop-up obstacle, never appeared")
        style = {"facecolor": "#d62728", "alpha": 0.5 if popup else 0.85, "zorder": 2,
                 "hatch": "//" if popup else None, "edgecolor": "#7f0000", "label": label}
        ax.add_patch(obstacle_patch(o, **style))
    t = scenario.target
    ax.add_patch(Rectangle((t.x[0], t.y[0]), t.x[1] - t.x[0], t.y[1] - t.y[0], color="#2ca02c",
                           alpha=0.25, label="target set", zorder=0.6))


def _frame(ax, runs: list[RunFile], margin_m: float = 6.0) -> None:
    """Equal aspect, framed on the driven paths and the road around them."""
    xy = np.concatenate([r.log["state"][:, :2] for r in runs])
    road = road_outline(runs[0].scenario.world.road)
    lo, hi = xy.min(axis=0) - margin_m, xy.max(axis=0) + margin_m
    near = (road[:, 0] >= lo[0] - 50) & (road[:, 0] <= hi[0] + 50)
    if near.any() and np.ptp(xy[:, 1]) < 20:  # a straight road: frame its width
        lo[1] = min(xy[:, 1].min(), road[near, 1].min()) - 1.0
        hi[1] = max(xy[:, 1].max(), road[near, 1].max()) + 1.0
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.ticklabel_format(useOffset=False, style="plain")


def _trajectory_figure(plt, runs: list[RunFile]):
    xy = np.concatenate([r.log["state"][:, :2] for r in runs])
    width_m, height_m = np.ptp(xy, axis=0) + 12.0
    width_in = 16.0 if width_m > 1.5 * height_m else 9.0
    height_in = min(9.0, max(2.4, width_in * height_m / width_m + 1.4))
    return plt.subplots(figsize=(width_in, height_in))


def _outcome(summary: SimSummary, duration: float) -> str:
    parts = ["reached the target" if summary.reached_target else "did NOT reach the target"]
    if summary.time_limit_reached:  # None in run files before 1.4.0
        parts[0] = time_limit_text(duration, summary.plan_arrival_time_s)
    if summary.collision:
        parts.append("COLLIDED")
    if summary.left_road:
        parts.append("LEFT THE ROAD")
    if summary.braked:
        parts.append("braked")
    if summary.takeover_time_s is not None:
        parts.append(f"takeover at {summary.takeover_time_s:.2f} s")
    return ", ".join(parts)


def plot_run(run: RunFile, folder: str | Path, *, force: bool = False) -> list[Path]:
    """Trajectory over the road, states and inputs, slip angles, MPC solve time.

    No file in ``folder`` that mplib did not draw is replaced, unless ``force`` (and then
    only a PNG): see :func:`mplib.plots.save_figure`; all four are checked before drawing.
    """
    plt = _plt()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    a, s = run.log, run.summary
    name = run.scenario.name
    check_pictures([folder / f"{name}_{kind}.png" for kind in RUN_PICTURES], force=force)
    driver = run.scenario.sim.driver != "autonomous"
    t = a["t"]
    out = []

    fig, ax = _trajectory_figure(plt, [run])
    draw_road(ax, run.scenario, s.events)
    _draw_moving(ax, plt, run)
    for k in range(0, t.size, max(1, round(0.5 / (t[1] - t[0])))):
        draw_footprint(ax, a["state"][k, :3], run.vehicle_length_m, run.vehicle_width_m, "0.45")
    ax.plot(a["state"][:, 0], a["state"][:, 1], "k-", lw=2.5, label="vehicle", zorder=3)
    if driver:
        lane = run.scenario.world.reference_path
        if lane is not None:
            _draw_intended(ax, lane, a["state"][0, :2], float(np.ptp(a["state"][:, 0])))
    _draw_followed(ax, plt, run.followed)
    _mark_events(ax, a, s.events)
    ax.set(xlabel="X [m]", ylabel="Y [m]",
           title=f"{name}: {_outcome(s, run.scenario.sim.duration)}")
    _frame(ax, [run])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    out.append(_save(fig, folder / f"{name}_trajectory.png", force))

    out.append(_states_figure(plt, run, folder / f"{name}_states.png", force))

    fig, ax = plt.subplots(figsize=(9, 4.5))
    alpha = np.degrees(masked_slip_angles(a["state"], a["slip_angles"]))
    ax.plot(t, front_slip_angle(alpha), label="front α (the front wheel with the larger |α|)")
    ax.plot(t, front_slip_angle(alpha[:, 2:]), label="rear α (the rear wheel with the larger |α|)")
    limit = math.degrees(run.front_slip_linear_limit_rad)
    for sign in (1, -1):
        ax.axhline(sign * limit, color="k", ls="--", lw=1,
                   label="front tyre's linear-region limit" if sign > 0 else None)
    ax.set(xlabel="t [s]", ylabel="slip angle [deg]",
           title=f"{name}: slip angles vs the tyre's linear region (Fig. 6); "
                 f"masked below {MIN_SLIP_SPEED_MPS:g} m/s")
    y_span(ax, alpha, MIN_SPAN["beta_deg"])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    out.append(_save(fig, folder / f"{name}_slip.png", force))

    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t, a["mpc_ms"], ".-", ms=3, label="MPC step")
    failed = ~a["mpc_success"].astype(bool)
    if failed.any():
        ax.plot(t[failed], a["mpc_ms"][failed], "rx", ms=8, mew=2,
                label=f"failed step ({int(failed.sum())}): previous solution applied")
    ax.axhline(1e3 * (t[1] - t[0]), color="r", ls="--", label="control period")
    ax.set(xlabel="t [s]", ylabel="MPC step [ms]", yscale="log",
           title=f"{name}: MPC solve time per step (median {s.mpc_ms_median:.2f} ms, "
                 f"{s.mpc_failures} failures)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    out.append(_save(fig, folder / f"{name}_mpc_time.png", force))
    return out


GROUP_PLANS = 4
"""Above this many plans followed, the legend gets one entry for all of them."""


def _draw_followed(ax, plt, followed: list) -> None:
    """The plans the controller followed (dashed, one colour each): one legend entry each,
    or one for all (with their count and first and last times) when there are more than
    :data:`GROUP_PLANS`."""
    colours = plt.cm.tab10(np.arange(10))
    grouped = len(followed) > GROUP_PLANS
    for i, (tp, path) in enumerate(followed):
        label: str | None = f"plan followed from t = {tp:.2f} s"
        if grouped:
            label = None if i else (f"{len(followed)} plans followed, from t = {tp:.2f} s to "
                                    f"{followed[-1][0]:.2f} s")
        ax.plot(path[:, 0], path[:, 1], "--", color=colours[(i + 1) % 10], lw=1.6, zorder=4,
                label=label)


def _draw_moving(ax, plt, run: RunFile) -> None:
    """The moving obstacles over the run (:func:`~mplib.plots.moving.draw_moving`, the
    vehicle where it was), and the closest one where it came closest."""
    moving = run.scenario.world.moving
    if not len(moving):
        return
    t, state = run.log["t"], run.log["state"]

    def pose(when: float) -> np.ndarray:
        return state[min(int(np.searchsorted(t, when - 1e-9)), t.size - 1), :3]

    draw_moving(ax, plt, moving, 0.0, float(t[-1]), pose, run.vehicle_length_m,
                run.vehicle_width_m)
    summary = run.summary.moving_obstacles
    if summary is not None and summary.nearest is not None:
        nearest = summary.nearest
        j = [i for i, cfg in enumerate(run.scenario.obstacles) if cfg.moving].index(
            nearest.obstacle)
        there = moving.items[j].at(nearest.t_s)
        ax.add_patch(obstacle_patch(there, fill=False, edgecolor="r", lw=2.0, ls="--",
                                    zorder=5, label=f"closest moving obstacle: "
                                    f"{summary.min_clearance_m:.2f} m at t = "
                                    f"{nearest.t_s:.2f} s"))


def _draw_intended(ax, lane: Polyline, start_xy: np.ndarray, length_m: float) -> None:
    """The driver's intended path (Fig. 9): the lane the lane keeper holds, ahead of the start."""
    s0 = float(lane.project(start_xy).station)
    pts, _ = lane.point_at(np.linspace(s0, min(lane.length, s0 + length_m + 10), 200))
    ax.plot(pts[:, 0], pts[:, 1], color="#1f77b4", ls=":", lw=2, zorder=3,
            label="driver's intended path (lane keeping)")


def _mark_events(ax, a: dict, events: Sequence[tuple[float, str]]) -> None:
    """Where the vehicle was at the takeover, the pop-up and while braking."""
    t = a["t"]
    for when, text in events:
        k = min(int(np.searchsorted(t, when)), t.size - 1)
        xy = a["state"][k, :2]
        if text.startswith("takeover"):
            ax.plot(*xy, "r*", ms=14, zorder=5, label=f"takeover at t = {when:.2f} s")
        elif "appeared" in text:
            ax.plot(*xy, "mD", ms=8, zorder=5, label=f"obstacle appears at t = {when:.2f} s")
    brake = a["mode"] == MODES["braking"]
    if brake.any():
        ax.plot(a["state"][brake, 0], a["state"][brake, 1], "o", color="orange", ms=3, zorder=4,
                label="braking recovery")


def _states_figure(plt, run: RunFile, path: Path, force: bool) -> Path:
    a = run.log
    t = a["t"]
    driver = run.scenario.sim.driver != "autonomous"
    fig, axes = plt.subplots(4, 2, figsize=(12, 11), sharex=True)
    rows = (("vx", "ẋ [m/s]", 3, 0), ("vy", "ẏ [m/s]", 4, 2), ("yaw_rate", "ψ̇ [rad/s]", 5, 1))
    for i, (key, label, j, r) in enumerate(rows):
        axes[i, 0].plot(t, a["state"][:, j], label="vehicle")
        axes[i, 0].plot(t, a["reference"][:, r], "--", label="plan")
        axes[i, 0].set_ylabel(label)
        y_span(axes[i, 0], np.r_[a["state"][:, j], a["reference"][:, r]], MIN_SPAN[key])
    axes[0, 0].legend(fontsize=8)
    beta = np.degrees(sideslip(a["state"]))
    axes[3, 0].plot(t, beta, color="k")
    axes[3, 0].axhspan(-5, 5, color="0.9", zorder=0, label="|β| < 5°: not drifting")
    axes[3, 0].set_ylabel("sideslip β [deg]")
    axes[3, 0].legend(fontsize=8)
    y_span(axes[3, 0], beta, MIN_SPAN["beta_deg"])
    for i, (key, label) in enumerate((("front_steer", "δ_f [rad]"),
                                      ("rear_slip", "σ_r [-]"))):
        ax = axes[i, 1]
        ax.plot(t, a["input"][:, i], label="applied (command)")
        if driver:
            ax.plot(t, a["controller_input"][:, i], ":", label="controller")
            ax.plot(t, a["driver_input"][:, i], ":", label="driver")
        ax.plot(t, a["reference_input"][:, i], "--", label="feed-forward")
        if key == "rear_slip":
            ax.plot(t, a["rear_slip"], "-", lw=0.8, label="achieved at the wheels")
        ax.set_ylabel(label)
        y_span(ax, np.r_[a["input"][:, i], a["reference_input"][:, i]], MIN_SPAN[key])
        ax.legend(fontsize=7)
    ax = axes[2, 1]
    err = np.hypot(a["state"][:, 0] - a["reference"][:, 3], a["state"][:, 1] - a["reference"][:, 4])
    ax.plot(t, err)
    ax.set_ylabel("tracking error [m]")
    y_span(ax, err, MIN_SPAN["error_m"])
    ax = axes[3, 1]
    ax.plot(t, 100 * a["blend"], color="tab:purple")
    ax.set_ylabel("controller share of the input [%]")
    ax.set_ylim(-5, 105)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"{run.scenario.name}: states and inputs ({run.summary.plant['model']} plant)")
    fig.tight_layout()
    return _save(fig, path, force)


def plot_runs(runs: list[RunFile], path: str | Path, *, force: bool = False) -> Path:
    """Several runs of one road overlaid: trajectories and tracking errors (Fig. 8, Fig. 9;
    default against ideal plant)."""
    plt = _plt()
    extent = np.ptp(np.concatenate([r.log["state"][:, :2] for r in runs]), axis=0)
    if extent[0] > 1.5 * extent[1]:  # a long road: the trajectories above the errors
        fig = plt.figure(figsize=(14, 7))
        top, bottom = fig.add_gridspec(2, 1, height_ratios=[1, 1.2]).subplots()
    else:
        fig = plt.figure(figsize=(15, 6.5))
        top, bottom = fig.add_gridspec(1, 2, width_ratios=[1, 1.3]).subplots()
    draw_road(top, runs[0].scenario)
    colours = plt.cm.tab10(np.arange(10))
    labels = _run_labels(runs)
    for i, (run, label) in enumerate(zip(runs, labels, strict=True)):
        a, c = run.log, colours[i % 10]
        top.plot(a["state"][:, 0], a["state"][:, 1], "-", color=c, lw=2, label=label)
        for _, p in run.followed[:1]:
            top.plot(p[:, 0], p[:, 1], "--", color="k", dashes=(2, 2), lw=0.9, zorder=4,
                     label="first plan of each run" if i == 0 else None)
        err = np.hypot(a["state"][:, 0] - a["reference"][:, 3],
                       a["state"][:, 1] - a["reference"][:, 4])
        bottom.plot(a["t"], err, color=c, label=f"{label}: max "
                    f"{_fmt(run.summary.max_tracking_error_m)} m")
    if any(r.scenario.sim.driver != "autonomous" for r in runs):
        lane = runs[0].scenario.world.reference_path
        if lane is not None:
            _draw_intended(top, lane, runs[0].log["state"][0, :2],
                           float(np.ptp(runs[0].log["state"][:, 0])))
    _frame(top, runs)
    top.set(xlabel="X [m]", ylabel="Y [m]", title="trajectories")
    top.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    bottom.set(xlabel="t [s]", ylabel="tracking error [m]",
               title="distance from the followed plan (while tracking)")
    bottom.ticklabel_format(useOffset=False, style="plain")
    bottom.legend(fontsize=8)
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, Path(path), force)


def _run_labels(runs: list[RunFile]) -> list[str]:
    """Scenario name, with the plant model and driver where the runs differ in them."""
    out = []
    plants = {r.summary.plant["model"] for r in runs}
    for r in runs:
        label = r.scenario.name
        if len(plants) > 1:
            label += f" ({r.summary.plant['model']} plant)"
        out.append(label)
    return out


def _fmt(v) -> str:
    return "–" if v is None else f"{v:.3f}"


def _save(fig, path: Path, force: bool) -> Path:
    return save_figure(fig, path, force=force, dpi=110, bbox_inches="tight")
