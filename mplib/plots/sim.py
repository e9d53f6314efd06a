"""Pictures of a closed-loop run (paper Fig. 6, 7, 9, 11, 12)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mplib.plots.planning import draw_footprint, draw_scene, frame_road


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_run(result, folder: str | Path) -> list[Path]:
    """Trajectory over the road, states and inputs, slip angles, MPC solve time."""
    plt = _plt()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    log, planner = result.log, result.planner
    a = log.arrays()
    name = result.scenario.scenario.name
    out = []

    fig, ax = plt.subplots(figsize=(10, 7))
    planner.use("all")
    draw_scene(ax, planner.costs.fields, planner.target)  # every obstacle, pop-ups included
    for t, plan in log.followed:
        ref = plan.reference(0.05)
        if ref:
            ax.plot(ref["X"], ref["Y"], "--", lw=1.2, label=f"plan at t = {t:.1f} s")
    ax.plot(a["state"][:, 0], a["state"][:, 1], "k-", lw=2, label="vehicle")
    take = np.flatnonzero(a["takeover"])
    if take.size and result.scenario.scenario.sim.driver != "autonomous":
        k = take[0]
        ax.plot(*a["state"][k, :2], "r*", ms=14, label=f"takeover t = {a['t'][k]:.2f} s")
    brake = np.flatnonzero(a["mode"] == 2)
    if brake.size:
        ax.plot(a["state"][brake, 0], a["state"][brake, 1], "o", color="orange", ms=3,
                label="braking")
    lib = planner.lib
    for k in range(0, a["t"].size, max(1, round(0.5 / (a["t"][1] - a["t"][0])))):
        draw_footprint(ax, a["state"][k, :3], float(lib.vehicle["length_m"]),
                       float(lib.vehicle["width_m"]), "0.3")
    s = result.summary
    ax.set(xlabel="X [m]", ylabel="Y [m]",
           title=f"{name}: target {'reached' if s['reached_target'] else 'NOT reached'}, "
                 f"left road {s['left_road']}, collision {s['collision']}")
    frame_road(ax, planner.costs.fields)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    out.append(_save(fig, folder / f"{name}_trajectory.png", plt))

    t = a["t"]
    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    labels = ("ẋ [m/s]", "ẏ [m/s]", "ψ̇ [rad/s]")
    for i, (j, r) in enumerate(((3, 0), (4, 2), (5, 1))):
        axes[i, 0].plot(t, a["state"][:, j], label="vehicle")
        axes[i, 0].plot(t, a["reference"][:, r], "--", label="plan")
        axes[i, 0].set_ylabel(labels[i])
        axes[i, 0].grid(alpha=0.3)
    axes[0, 0].legend()
    for i, label in enumerate(("δ_f [rad]", "σ_r [-]")):
        axes[i, 1].plot(t, a["input"][:, i], label="applied")
        axes[i, 1].plot(t, a["controller_input"][:, i], ":", label="controller")
        axes[i, 1].plot(t, a["driver_input"][:, i], ":", label="driver")
        axes[i, 1].plot(t, a["reference_input"][:, i], "--", label="feed-forward")
        axes[i, 1].set_ylabel(label)
        axes[i, 1].grid(alpha=0.3)
    axes[0, 1].legend(fontsize=7)
    beta = np.degrees(np.arctan2(a["state"][:, 4], a["state"][:, 3]))
    axes[2, 1].plot(t, beta, label="β [deg]")
    axes[2, 1].plot(t, 100 * a["blend"], label="controller share [%]")
    axes[2, 1].grid(alpha=0.3)
    axes[2, 1].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"{name}: states and inputs")
    out.append(_save(fig, folder / f"{name}_states.png", plt))

    fig, ax = plt.subplots(figsize=(9, 4.5))
    alpha = np.degrees(a["slip_angles"])
    ax.plot(t, alpha[:, :2].mean(axis=1), label="front α")
    ax.plot(t, alpha[:, 2:].mean(axis=1), label="rear α")
    limit = math.degrees(linear_limit(lib))
    for sign in (1, -1):
        ax.axhline(sign * limit, color="k", ls="--", lw=1,
                   label="linear-region limit" if sign > 0 else None)
    ax.set(xlabel="t [s]", ylabel="slip angle [deg]",
           title=f"{name}: slip angles vs the tire's linear region (Fig. 6)")
    ax.grid(alpha=0.3)
    ax.legend()
    out.append(_save(fig, folder / f"{name}_slip.png", plt))

    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t, a["mpc_ms"], ".-", ms=3)
    ax.axhline(1e3 * (t[1] - t[0]), color="r", ls="--", label="control period")
    ax.set(xlabel="t [s]", ylabel="MPC step [ms]", yscale="log",
           title=f"{name}: MPC solve time per step (median {s['mpc_ms_median']:.2f} ms)")
    ax.grid(alpha=0.3)
    ax.legend()
    out.append(_save(fig, folder / f"{name}_mpc_time.png", plt))
    return out


def linear_limit(lib) -> float:
    """Slip angle [rad] where the front tire's force falls 10 % below its linear growth.

    From the library's steady-turn table at the reference speed: the lateral acceleration
    is proportional to α in the linear region; the limit is the first α where a_y/α drops
    below 90 % of its initial slope.
    """
    d = lib.clothoid["datasets"]
    alpha = np.asarray(d["alpha_front"])[len(d["k_sample_speeds"]) // 2]
    ay = np.asarray(d["alpha_lateral_accels"])
    ok = np.isfinite(alpha) & (alpha > 0)
    slope = ay[ok] / alpha[ok]
    below = np.flatnonzero(slope < 0.9 * slope[0])
    return float(alpha[ok][below[0]] if below.size else alpha[ok][-1])


def _save(fig, path: Path, plt) -> Path:
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
