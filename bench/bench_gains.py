"""What the stored TVLQR gains do from perturbed starts, with the inputs clipped to the limits.

    .venv/bin/python bench/bench_gains.py [LIBRARY]   (default: libraries/paper_car_mu055.h5)

Each maneuver of the library is replayed on the ideal model (eq. 3, RK4 with 10 steps per
stored interval) from its start trim with one body-state component perturbed — the set
:data:`PERTURBATIONS` — with the stored feedback u = u_ref − K_k·(ξ − ξ_ref,k) held per
interval and clipped to the vehicle's input bounds (δ_f, σ_r; rates not limited), and once
without feedback (K = 0) for comparison. Printed per maneuver: the landing error
‖ξ_b(T) − ξ_b^to‖ (the library's ``landing_error`` definition) for each perturbation, and the
largest ẋ perturbation of the set from which the gains still land within the library's
landing tolerance (0.05). Results are not stored in the library (docs/simulation.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from mplib.library import read_library
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import vehicle_from_yaml_text

ROOT = Path(__file__).resolve().parents[1]
SUBSTEPS = 10
TOLERANCE = 0.05
PERTURBATIONS = [("vx", 3, d) for d in (-0.5, -0.3, -0.1, 0.1, 0.3, 0.5)] + [
    ("vy", 4, d) for d in (-0.2, 0.2)] + [("yaw_rate", 5, d) for d in (-0.05, 0.05)]
"""(name, state index, perturbation [m/s or rad/s]) added to the start state."""


def replay_clipped(step, m, x0: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                   feedback: bool) -> tuple[np.ndarray, float]:
    """Final state and the largest |input| excess over the bounds before clipping."""
    x, excess = x0.copy(), 0.0
    for k in range(m.state.shape[0] - 1):
        du = -m.feedback_gain[k] @ (x - m.state[k]) if feedback else np.zeros(2)
        for j in range(SUBSTEPS):
            s = (j + 0.5) / SUBSTEPS
            u = (1 - s) * m.input[k] + s * m.input[k + 1] + du
            excess = max(excess, float(np.max(np.maximum(u - hi, lo - u))))
            x = np.asarray(step(x, np.clip(u, lo, hi))).ravel()
    return x, excess


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "libraries" / "paper_car_mu055.h5"
    lib = read_library(path)
    params = vehicle_from_yaml_text(lib.configs["vehicle"], str(path))
    model = VehicleModel(params, lib.mu)
    lim = params.limits
    lo = np.array([-lim.max_steer_rad, lim.min_rear_slip])
    hi = np.array([lim.max_steer_rad, lim.max_rear_slip])
    head = "  ".join(f"{n}{d:+g}" for n, _, d in PERTURBATIONS)
    print(f"{path.name}: landing error ‖ξ_b(T) − ξ_b^to‖ from perturbed starts, gains (no "
          f"feedback in brackets); inputs clipped to |δ_f| ≤ {lim.max_steer_rad}, σ_r in "
          f"[{lim.min_rear_slip}, {lim.max_rear_slip}]")
    print(f"{'maneuver':<28} {'largest |Δẋ| landing':>22}  {head}")
    for name, m in lib.maneuvers.items():
        step = model.rk4(float(m.t[1] - m.t[0]) / SUBSTEPS)
        target = lib.trims[m.to_trim].body_state
        cells, missed = [], []
        for what, i, d in PERTURBATIONS:
            x0 = m.state[0].copy()
            x0[i] += d
            (x_fb, excess), (x_open, _) = (replay_clipped(step, m, x0, lo, hi, fb)
                                           for fb in (True, False))
            err = float(np.linalg.norm(x_fb[3:6] - target))
            err_open = float(np.linalg.norm(x_open[3:6] - target))
            cells.append(f"{err:.3f}({err_open:.2f}){'*' if excess > 0 else ' '}")
            if what == "vx" and err > TOLERANCE:
                missed.append(abs(d))
        within = [abs(d) for w, _, d in PERTURBATIONS if w == "vx" and abs(d) < min(
            missed, default=np.inf)]
        best = f"{max(within):.1f} m/s" if within else "none of the set"
        print(f"{name:<28} {best:>22}  " + "  ".join(cells))
    print("* the gains asked for an input beyond its bound (clipped); largest |Δẋ|: every ẋ "
          f"perturbation of the set up to it, both signs, lands within {TOLERANCE}")


if __name__ == "__main__":
    main()
