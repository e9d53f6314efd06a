"""Equilibrium-branch picture of the trims (drift-equilibrium analysis style)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mplib.plots import save_figure
from mplib.primitives import DRIFT_SIDESLIP_RAD
from mplib.primitives.trims import TrimResult, equilibrium_sweep
from mplib.vehicle.model import VehicleModel


def plot_branches(model: VehicleModel, trims: list[TrimResult], path: str | Path,
                  speed: float | None = None) -> Path:
    """Draw ψ̇ and σ_r of every equilibrium against sideslip β, for a sweep of δ_f.

    At a fixed speed each δ_f on the sweep has several equilibria (the normal branch
    and drift branches, found by the multi-start solver). Each is a dot coloured by
    δ_f, filled where stable and hollow (red edge) where unstable; the trims are
    marked with black symbols.

    Parameters
    ----------
    model : VehicleModel
    trims : list of TrimResult
        Marked on the plot (● at the plotted speed, × at other speeds).
    path : path
        PNG file to write.
    speed : float, optional
        ẋ [m/s] of the sweep; default the speed of the first drift trim (else 8 m/s).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if speed is None:
        drift = [t for t in trims if abs(t.sideslip_rad) >= DRIFT_SIDESLIP_RAD]
        speed = float(drift[0].body_state[0]) if drift else 8.0
    sw = equilibrium_sweep(model, speed, np.linspace(-0.25, 0.25, 51))
    fig, axes = plt.subplots(2, 1, figsize=(8, 8), sharex=True)
    beta_deg = np.degrees(sw["beta"])
    stable = sw["max_real_eig"] <= 1e-9
    for ax, key, label in zip(axes, ("yaw_rate", "rear_slip_ratio"),
                              ("yaw rate ψ̇ [rad/s]", "rear slip ratio σ_r [-]"), strict=True):
        y = sw[key]
        sc = ax.scatter(beta_deg[stable], y[stable], c=sw["front_steer"][stable], cmap="coolwarm",
                        vmin=-0.25, vmax=0.25, s=18, label="stable")
        ax.scatter(beta_deg[~stable], y[~stable], facecolors="none", edgecolors="r", s=18,
                   label="unstable")
        for t in trims:
            at_speed = abs(t.body_state[0] - speed) < 1e-6
            value = t.body_state[2] if key == "yaw_rate" else t.input[1]
            ax.plot(math.degrees(t.sideslip_rad), value, "o" if at_speed else "x",
                    color="k", ms=8, mfc="none")
            ax.annotate(t.name, (math.degrees(t.sideslip_rad), value), fontsize=7,
                        xytext=(4, 4), textcoords="offset points")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    fig.colorbar(sc, ax=axes, label="front steer δ_f [rad]", shrink=0.6)
    axes[0].legend(loc="lower left")
    axes[-1].set_xlabel("sideslip β [deg]")
    fig.suptitle(f"Equilibria at ẋ = {speed:.2f} m/s, μ = {model.mu} "
                 "(trims: ● at this speed, × at others)")
    # the user named this file (--png FILE): any PNG there is replaced, nothing else
    return save_figure(fig, path, force=True, dpi=120)
