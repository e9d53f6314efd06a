"""Pictures of a Nav2 lattice file (the adapter's output): one heading's primitives, and a chained
sequence."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mplib.adapters.nav2 import chain_mplib, chain_nav2, default_chain


def plot_lattice(doc: dict[str, Any], path: str | Path, heading_index: int = 1,
                 names: list[str] | None = None) -> Path:
    """All primitives from bin ``heading_index`` (left), and ``names`` (default:
    :func:`~mplib.adapters.nav2.default_chain`) chained by Nav2 and by mplib (right).

    Both panels are in metres; grid points near the ends are drawn as dots.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    meta = doc["lattice_metadata"]
    names = default_chain(doc) if names is None else names
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13, 6))
    for p in doc["primitives"]:
        if p["start_angle_index"] == heading_index:
            poses = np.array(p["poses"])
            ax1.plot(np.r_[0.0, poses[:, 0]], np.r_[0.0, poses[:, 1]], lw=1,
                     label=f"{p['mplib']['name']} → bin {p['end_angle_index']}")
            ax1.plot(*poses[-1, :2], "k.", ms=4)
    angle = meta["heading_angles"][heading_index]
    ax1.set_title(f"{meta['number_of_trajectories']} primitives; those from bin "
                  f"{heading_index} ({np.degrees(angle):.1f}°), {meta['mplib']['speed_mps']:g} "
                  f"m/s, grid {meta['grid_resolution']:g} m")
    ax1.legend(fontsize=7, loc="best")
    nav2, own = chain_nav2(doc, names), chain_mplib(doc, names)
    for a, b, name in zip(nav2, own, names, strict=True):
        ax2.plot(a[:, 0], a[:, 1], lw=2.5, alpha=0.5, label=f"Nav2: {name}")
        ax2.plot(b[:, 0], b[:, 1], "k--", lw=0.8)
    gap = float(np.hypot(*(nav2[-1][-1, :2] - own[-1][-1, :2])))
    ax2.plot([], [], "k--", lw=0.8, label="mplib's own chaining")
    ax2.set_title(f"chained from bin 0: ends {gap:.1e} m apart")
    ax2.legend(fontsize=7, loc="best")
    for ax in (ax1, ax2):
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
