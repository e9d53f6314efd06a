"""Axis helpers shared by the pictures."""

from __future__ import annotations

import numpy as np

MIN_SPAN = {"vx": 0.5, "vy": 0.1, "yaw_rate": 0.05, "front_steer": 0.02, "rear_slip": 0.02,
            "beta_deg": 1.0, "error_m": 0.05, "input": 0.02}
"""Smallest y-range drawn per quantity (in its unit): a nearly constant signal is not
blown up onto its noise."""


def y_span(ax, values, span: float) -> None:
    """Plain tick labels (no offset), and at least ``span`` of y-range around the data."""
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size:
        lo, hi = float(v.min()), float(v.max())
        if hi - lo < span:
            mid = 0.5 * (lo + hi)
            ax.set_ylim(mid - span / 2, mid + span / 2)
