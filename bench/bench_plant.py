"""Tracking errors of every shipped scenario on the ideal and on the default plant.

    .venv/bin/python bench/bench_plant.py

Solves each scenario's DP on a copy of its shipped library (in a temporary folder), then
simulates it twice: with ``sim.plant.model: ideal`` (the controller's own model, eq. 3 with
ideal slip, exact measurement) and with the scenario's own plant (by default
``high_fidelity``). Prints a Markdown table (docs/simulation.md#ideal-and-default-plant).
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
import time
from pathlib import Path

from mplib.pipeline import solve_dp
from mplib.scenario.load import load_scenario
from mplib.sim.closed_loop import simulate

SCENARIOS = Path(__file__).resolve().parents[1] / "configs" / "scenarios"


def with_plant_model(loaded, model: str):
    """The scenario with ``sim.plant.model`` replaced."""
    sim = loaded.scenario.sim
    plant = dataclasses.replace(sim.plant, model=model)
    scenario = dataclasses.replace(loaded.scenario, sim=dataclasses.replace(sim, plant=plant))
    return dataclasses.replace(loaded, scenario=scenario)


def _m(value) -> str:
    return "–" if value is None else f"{value:.3f}"


def main() -> None:
    wall0 = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        libs: dict[Path, Path] = {}
        for path in sorted(SCENARIOS.glob("*.yaml")):
            loaded = load_scenario(path)
            lib = libs.get(loaded.library_path)
            if lib is None:
                lib = libs[loaded.library_path] = Path(tmp) / loaded.library_path.name
                shutil.copy(loaded.library_path, lib)
            solve_dp(path, lib)
            ideal = simulate(with_plant_model(loaded, "ideal"), lib).to_json()
            default = simulate(loaded, lib).to_json()
            rows.append((path.stem, ideal, default))
    print("| scenario | ideal max / RMS [m] | default max / RMS [m] | default plant | "
          "expect met (ideal, default) |")
    print("|---|---|---|---|---|")
    for name, ideal, default in rows:
        print(f"| `{name}` | {_m(ideal['max_tracking_error_m'])} / "
              f"{_m(ideal['rms_tracking_error_m'])} | {_m(default['max_tracking_error_m'])} / "
              f"{_m(default['rms_tracking_error_m'])} | {default['plant']['model']}, μ "
              f"{default['plant']['mu']} | {ideal['expect_met']}, {default['expect_met']} |")
    print(f"\n(total {time.perf_counter() - wall0:.0f} s)")


if __name__ == "__main__":
    main()
