"""What the stored TVLQR gains do from perturbed starts, with the inputs clipped to the limits.

    .venv/bin/python bench/bench_gains.py [LIBRARY]   (default: libraries/paper_car_mu055.h5)

Every maneuver stores the result of its gain check (``ManeuverOptimizer.gain_check``): the
maneuver replayed on the ideal model (eq. 3, RK4) from its start trim with one body-state
component perturbed — the set ``GAIN_CHECK_PERTURBATIONS`` — with the stored feedback
u = u_ref − K_k·(ξ − ξ_ref,k) held per interval and clipped to the vehicle's bounds on δ_f
and σ_r (rates not limited). This prints, per maneuver, the stored landing errors
‖ξ_b(T) − ξ_b^to‖ (in brackets: the same replay without feedback, computed here) and the
stored largest ẋ perturbation from which the gains still land within the tolerance.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from mplib.library import read_library
from mplib.primitives.maneuvers import (
    GAIN_CHECK_PERTURBATIONS,
    ManeuverOptimizer,
    maneuvers_config_from_yaml_text,
)
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import vehicle_from_yaml_text

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "libraries" / "paper_car_mu055.h5"
    lib = read_library(path)
    params = vehicle_from_yaml_text(lib.configs["vehicle"], str(path))
    config = maneuvers_config_from_yaml_text(lib.configs["maneuvers"], f"{path}: maneuvers_yaml")
    optimizer = ManeuverOptimizer(VehicleModel(params, lib.mu), config)
    lim = params.limits
    bounds = (np.array([-lim.max_steer_rad, lim.min_rear_slip]),
              np.array([lim.max_steer_rad, lim.max_rear_slip]))
    head = "  ".join(f"{n}{d:+g}" for n, _, d in GAIN_CHECK_PERTURBATIONS)
    print(f"{path.name}: landing error ‖ξ_b(T) − ξ_b^to‖ from perturbed starts with the stored "
          f"gains (without feedback in brackets); inputs clipped to |δ_f| ≤ "
          f"{lim.max_steer_rad}, σ_r in [{lim.min_rear_slip}, {lim.max_rear_slip}]")
    print(f"{'maneuver':<28} {'largest |Δẋ| landing':>22}  {head}")
    for name, m in lib.maneuvers.items():
        stored = m.extra.get("perturbed_landing_errors")
        if stored is None:
            print(f"{name:<28} (no gain check stored: library built by an older mplib)")
            continue
        starts = np.tile(m.state[0], (len(GAIN_CHECK_PERTURBATIONS), 1))
        for row, (_, index, delta) in enumerate(GAIN_CHECK_PERTURBATIONS):
            starts[row, index] += delta
        h = float(m.t[1] - m.t[0])
        open_loop = optimizer.replay(m.state, m.input, np.zeros_like(m.feedback_gain), h,
                                     optimizer.config.solver.replay_substeps, starts, bounds)[-1]
        open_err = np.linalg.norm(open_loop[:, 3:6] - lib.trims[m.to_trim].body_state, axis=1)
        cells = "  ".join(f"{e:.3f}({o:.2f})" for e, o in zip(stored, open_err, strict=True))
        print(f"{name:<28} {m.extra['tolerated_speed_error_mps']:>18.1f} m/s  {cells}")


if __name__ == "__main__":
    main()
