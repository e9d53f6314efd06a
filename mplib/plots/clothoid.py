"""Fig. 4 of Gray et al. (ACC 2012): four-clothoid lane changes and their curvature profiles."""

from __future__ import annotations

from pathlib import Path

from mplib.errors import ConfigError
from mplib.plots import save_figure
from mplib.primitives.clothoid import (
    STANDARD_GRAVITY,
    curvature_limit,
    is_feasible,
    lane_change_path,
)


def plot_lane_changes(
    params: list[tuple[float, float]],
    speed: float,
    mu: float,
    k: float,
    path: str | Path,
    g: float = STANDARD_GRAVITY,
) -> Path:
    """Draw lane-change paths (upper axes) and curvature vs arc length (lower axes) to a PNG.

    The lower axes carry the eq. 10 curvature limit ±k·μ·g/ẋ² as dashed black lines; the
    legend gives a, L and whether each lane change is feasible at ``speed`` (infeasible ones
    are drawn dash-dotted).

    Parameters
    ----------
    params : list of (float, float)
        (a [1/m], L [m]) of each lane change; at least one.
    speed : float
        Travel speed ẋ, > 0 [m/s].
    mu : float
        Road friction coefficient, > 0 [-].
    k : float
        Available fraction of μ·m·g as lateral force, > 0 [-] (the paper: 0.46).
    path : str or Path
        Output PNG file.
    g : float
        Gravitational acceleration, > 0 [m/s²].

    Returns
    -------
    Path
        The written file.
    """
    if not params:
        raise ConfigError("plot_lane_changes needs at least one (a, L) pair")
    limit = float(curvature_limit(k, mu, speed, g))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_path, ax_kappa) = plt.subplots(2, 1, figsize=(8.0, 7.0))
    try:
        for a, L in params:
            p = lane_change_path(a, L)
            ok = bool(is_feasible(a, L, k, mu, speed, g))
            label = f"a = {a:.4g} 1/m, L = {L:.4g} m ({'feasible' if ok else 'infeasible'})"
            (line,) = ax_path.plot(p.X, p.Y, label=label, linestyle="-" if ok else "-.")
            ax_kappa.plot(p.s, p.kappa, color=line.get_color(), linestyle=line.get_linestyle())
        ax_kappa.axhline(
            limit, color="k", linestyle="--", label=f"eq. 10 limit ±kμg/ẋ² = ±{limit:.4g} 1/m"
        )
        ax_kappa.axhline(-limit, color="k", linestyle="--")
        ax_path.set_xlabel("X [m]")
        ax_path.set_ylabel("Y [m]")
        ax_path.set_title(f"Four-clothoid lane changes, ẋ = {speed:g} m/s, μ = {mu:g}, k = {k:g}")
        ax_path.legend(fontsize="small")
        ax_path.grid(True, alpha=0.3)
        ax_kappa.set_xlabel("arc length s [m]")
        ax_kappa.set_ylabel("curvature κ [1/m]")
        ax_kappa.legend(fontsize="small")
        ax_kappa.grid(True, alpha=0.3)
        fig.tight_layout()
    except BaseException:
        plt.close(fig)
        raise
    # the user named this file (--png FILE): any PNG there is replaced, nothing else
    return save_figure(fig, path, force=True, dpi=120)
