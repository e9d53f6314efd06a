"""Pictures of maneuvers: path, inputs and slip angles (paper Fig. 5 style)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mplib.library import Library, ManeuverRecord, TrimRecord
from mplib.planning.motion import trim_arc
from mplib.plots import save_figure
from mplib.plots.axes import MIN_SPAN, y_span
from mplib.primitives import DRIFT_SIDESLIP_RAD


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def front_slip_angle(slip_angles: np.ndarray) -> np.ndarray:
    """Per row, the slip angle of the wheel with the larger |α| among the first two columns
    (fl, fr: the front axle) — the quantity whose maximum |·| is α_max."""
    a = np.asarray(slip_angles, float)[..., :2]
    pick = np.nanargmax(np.where(np.isnan(a), -np.inf, np.abs(a)), axis=-1)
    return np.take_along_axis(a, pick[..., None], axis=-1)[..., 0]


def plot_maneuver(m: ManeuverRecord, slip_angles: np.ndarray, path: str | Path, *,
                  force: bool = False) -> Path:
    """Path, speeds, inputs and slip angles of one maneuver (a quantity that barely changes,
    such as the steer of a straight braking, is drawn on a least span, not blown up onto its
    rounding noise: :data:`~mplib.plots.axes.MIN_SPAN`).

    Parameters
    ----------
    m : ManeuverRecord
    slip_angles : ndarray (N, 4)
        Slip angles of (fl, fr, rl, rr) along the samples [rad].
    path : path
        PNG to write.
    """
    plt = _plt()
    fig, ax = plt.subplots(1, 4, figsize=(20, 4.5))
    X, Y, psi = m.state[:, 0], m.state[:, 1], m.state[:, 2]
    ax[0].plot(X, Y, "b-")
    step = max(1, len(X) // 12)
    ax[0].quiver(X[::step], Y[::step], np.cos(psi[::step]), np.sin(psi[::step]), width=0.003,
                 color="0.4", label="heading")
    ax[0].set(xlabel="X [m]", ylabel="Y [m]", title=f"{m.name}: {m.from_trim} → {m.to_trim}")
    ax[0].axis("equal")
    ax[0].grid(alpha=0.3)
    ax[1].plot(m.t, m.state[:, 3], label="ẋ [m/s]")
    ax[1].plot(m.t, m.state[:, 4], label="ẏ [m/s]")
    ax[1].set(xlabel="t [s]", ylabel="[m/s]", title="speeds (body frame)")
    y_span(ax[1], m.state[:, 3:5], MIN_SPAN["vx"])
    ax[1].legend()
    ax[1].grid(alpha=0.3)
    ax[2].plot(m.t, m.input[:, 0], label="δ_f [rad]")
    ax[2].plot(m.t, m.input[:, 1], label="σ_r [-]")
    ax[2].set(xlabel="t [s]", title="inputs")
    y_span(ax[2], m.input, MIN_SPAN["input"])
    ax[2].legend()
    ax[2].grid(alpha=0.3)
    deg = np.degrees(slip_angles)
    beta = np.degrees(np.arctan2(m.state[:, 4], m.state[:, 3]))
    ax[3].plot(m.t, front_slip_angle(deg), label="front α (wheel with the larger |α|)")
    ax[3].plot(m.t, front_slip_angle(deg[:, 2:]), label="rear α (wheel with the larger |α|)")
    ax[3].plot(m.t, beta, "k--", label="β")
    title = f"slip angles (α_max {math.degrees(m.alpha_max):.2f}°)"
    ax[3].set(xlabel="t [s]", ylabel="[deg]", title=title)
    y_span(ax[3], np.r_[deg.ravel(), beta], MIN_SPAN["beta_deg"])
    ax[3].legend()
    ax[3].grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, force=force, dpi=110)


def plot_drift_vs_turn(drift: ManeuverRecord, turn: ManeuverRecord,
                       trims: dict[str, TrimRecord], path: str | Path,
                       horizon: float = 4.0, *, force: bool = False) -> Path:
    """Fig. 5: the drift entry beside the sharpest non-drifting turn from the same start.

    Each maneuver is followed by coasting in its target trim until ``horizon`` [s].
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 7))
    for m, colour in ((drift, "r"), (turn, "b")):
        times = np.linspace(0.0, max(horizon - m.duration, 0.0), 60)
        coast = trim_arc(trims[m.to_trim].body_state, m.state[-1, :3], times)
        ax.plot(m.state[:, 0], m.state[:, 1], colour + "-", lw=2.5,
                label=f"{m.name} (α_max {math.degrees(m.alpha_max):.1f}°)")
        ax.plot(coast[:, 0], coast[:, 1], colour + "--", lw=1.5, label=f"then {m.to_trim}")
        for X, Y, psi in coast[:: max(1, len(coast) // 6)]:
            ax.arrow(X, Y, 2 * math.cos(psi), 2 * math.sin(psi), head_width=0.5, color=colour)
    ax.set(xlabel="X [m]", ylabel="Y [m]",
           title=f"Drift vs sharpest turn from the same start, {horizon:.0f} s")
    ax.axis("equal")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return save_figure(fig, path, force=force, dpi=110)


def drift_and_turn(lib: Library) -> tuple[ManeuverRecord, ManeuverRecord] | None:
    """The pair Fig. 5 compares: the first maneuver from ``straight`` into a drift (a target
    trim's sideslip |β| ≥ :data:`~mplib.primitives.DRIFT_SIDESLIP_RAD`) and the sharpest
    other turn from ``straight`` (largest |Δψ|); None if the library lacks either."""
    drifts = [m for m in lib.maneuvers.values() if m.from_trim == "straight"
              and abs(lib.trims[m.to_trim].extra.get("sideslip_rad", 0.0)) >= DRIFT_SIDESLIP_RAD]
    turns = [m for m in lib.maneuvers.values() if m.from_trim == "straight"
             and m not in drifts and m.to_trim != "straight"]
    if not (drifts and turns):
        return None
    return drifts[0], max(turns, key=lambda m: abs(m.displacement[2]))


def plot_library_maneuvers(lib: Library, model, folder: Path, *, force: bool = False
                           ) -> list[Path]:
    """One picture per maneuver of ``lib`` (``NAME.png``) and, if it has a drift and a
    turn (:func:`drift_and_turn`), ``drift_vs_turn.png``, into ``folder``.

    Parameters
    ----------
    lib : Library
        The library whose maneuvers to draw.
    model : mplib.vehicle.model.VehicleModel
        Its vehicle's model (the wheels' slip angles along each maneuver).
    folder : Path
        An existing folder.
    force : bool
        Replace PNG pictures that mplib did not draw.

    Returns
    -------
    list of Path
        The pictures written.
    """
    alpha = model.tire_info.map(1)
    written = []
    for name, m in lib.maneuvers.items():
        slips = np.array([np.asarray(alpha(x[3:6], u)[0]).ravel()
                          for x, u in zip(m.state, m.input, strict=True)])
        written.append(plot_maneuver(m, slips, folder / f"{name}.png", force=force))
    pair = drift_and_turn(lib)
    if pair is not None:
        written.append(plot_drift_vs_turn(*pair, lib.trims, folder / "drift_vs_turn.png",
                                          force=force))
    return written
