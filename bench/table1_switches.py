"""What each optional model effect does to Table I (printed beside the paper's numbers).

Run: .venv/bin/python bench/table1_switches.py
"""

from __future__ import annotations

import itertools
from pathlib import Path

from mplib.primitives.paper import TABLE_I
from mplib.primitives.trims import TrimSolver, load_trims_config
from mplib.vehicle.model import VehicleModel

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    loaded = load_trims_config(ROOT / "configs" / "trims" / "default.yaml")
    base = loaded.vehicle.params
    specs = [s for s in loaded.config.trims if s.paper_id]
    print(f"{'switches':<34} {'trim':<11} {'vx':>7} {'vy':>7} {'r':>7} {'delta':>7} "
          f"{'sigma':>8} {'stable':>7}")
    for pid, (desc, xb, u) in TABLE_I.items():
        print(f"{'paper Table I':<34} {pid + ' ' + desc[:7]:<11} {xb[0]:7.3f} {xb[1]:7.3f} "
              f"{xb[2]:7.3f} {u[0]:7.3f} {u[1]:8.4f} {'':>7}")
    for res, lon, lat in itertools.product((False, True), repeat=3):
        params = base.with_switches(resistance=res, longitudinal=lon, lateral=lat)
        solver = TrimSolver(VehicleModel(params, loaded.config.mu))
        label = ",".join(n for n, on in (("resistance", res), ("long. load", lon),
                                          ("lat. load", lat)) if on) or "none (default)"
        for spec in specs:
            try:
                r = solver.solve(spec)
            except Exception as exc:  # report, keep going: this is a study, not a build
                print(f"{label:<34} {spec.paper_id + ' ' + spec.name[:7]:<11} no solution: "
                      f"{str(exc)[:60]}")
                continue
            print(f"{label:<34} {spec.paper_id + ' ' + spec.name[:7]:<11} {r.body_state[0]:7.3f} "
                  f"{r.body_state[1]:7.3f} {r.body_state[2]:7.3f} {r.input[0]:7.3f} "
                  f"{r.input[1]:8.4f} {r.stable!s:>7}")


if __name__ == "__main__":
    main()
