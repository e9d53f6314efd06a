"""What each optional model effect and each tyre option does to Table I, beside the paper.

Four studies, printed as Markdown tables:

1. the physics switches (resistance, load transfers) with the default tyre;
2. the tyre options of docs/model.md (combined slip, similarity form, μ^e stiffness, slip-ratio
   definition) with the default switches: q2, the drift q4 with its eigenvalues, k of eq. 10
   and the steady front slip angle at the eq. 10 limit;
3. the paper's Table I trims as residuals of our body dynamics, per tyre option;
4. the front-tyre force and slip angle each paper trim needs (lateral and yaw balance), and
   what our tyre gives at that slip.

Run: .venv/bin/python bench/table1_switches.py
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np

from mplib.primitives.maneuvers import front_lateral_coefficient
from mplib.primitives.paper import TABLE_I
from mplib.primitives.trims import TrimSolver, load_trims_config, steady_front_slip_table
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import GRAVITY, VehicleParams

ROOT = Path(__file__).resolve().parents[1]
K_SPEEDS = [5.0, 8.0, 11.0, 15.0, 20.0]
"""Speeds k of eq. 10 is taken over (configs/maneuvers/default.yaml, clothoid.sample_speeds)."""
LIMIT_SPEED = 11.0
"""Speed of the steady turn at the eq. 10 limit a_y = k·μ·g [m/s] (the straight trim's)."""
E_084 = math.log(0.84) / math.log(0.5)
"""Stiffness exponent giving 0.84× the dry stiffness at μ = 0.5 (issue 13), ≈ 0.2515."""

TYRE_OPTIONS = [
    {},  # the default: norm, magnitude, e = 0, drive
    {"similarity_form": "curve"},
    {"combined_slip": "bnp87"},
    {"combined_slip": "bnp87", "similarity_form": "slip_vector"},
    {"combined_slip": "bnp87", "similarity_form": "curve"},
    {"stiffness_mu_exponent": E_084},
    {"combined_slip": "bnp87", "stiffness_mu_exponent": E_084},
    {"slip_ratio_definition": "falcone"},
    {"combined_slip": "bnp87", "slip_ratio_definition": "falcone"},
    {"combined_slip": "bnp87", "stiffness_mu_exponent": E_084,
     "slip_ratio_definition": "falcone"},
    {"combined_slip": "bnp87", "similarity_form": "curve", "stiffness_mu_exponent": E_084,
     "slip_ratio_definition": "falcone"},
]


def _label(opts: dict) -> str:
    if not opts:
        return "default (norm, magnitude, e=0, drive)"
    return ", ".join(f"e={v:.3f}" if k == "stiffness_mu_exponent" else str(v)
                     for k, v in opts.items())


def _eig(values: np.ndarray) -> str:
    out = []
    for z in sorted(values, key=lambda z: z.real):
        if abs(z.imag) < 1e-9:
            out.append(f"{z.real:+.2f}")
        elif z.imag > 0:
            out.append(f"{z.real:+.2f}±{z.imag:.2f}i")
    return ", ".join(out)


def _solve(solver: TrimSolver, spec):
    try:
        return solver.solve(spec)
    except Exception as exc:  # report, keep going: this is a study, not a build
        print(f"<!-- {spec.name}: no solution: {str(exc)[:80]} -->")
        return None


def physics_switches(base: VehicleParams, mu: float, specs) -> None:
    print("\n## 1. Physics switches (default tyre)\n")
    print("| switches | q2 ẏ, ψ̇, σ_r | q4 ẋ, ẏ, ψ̇ | q4 eigenvalues [1/s] |")
    print("|---|---|---|---|")
    for res, lon, lat in itertools.product((False, True), repeat=3):
        params = base.with_switches(resistance=res, longitudinal=lon, lateral=lat)
        solver = TrimSolver(VehicleModel(params, mu))
        label = ", ".join(n for n, on in (("resistance", res), ("long. load", lon),
                                           ("lat. load", lat)) if on) or "none (default)"
        q2, q4 = _solve(solver, specs["q2"]), _solve(solver, specs["q4"])
        c2 = "–" if q2 is None else (f"{q2.body_state[1]:.3f}, {q2.body_state[2]:.3f}, "
                                     f"{q2.input[1]:.4f}")
        c4 = "–" if q4 is None else ", ".join(f"{v:.3f}" for v in q4.body_state)
        print(f"| {label} | {c2} | {c4} | {'' if q4 is None else _eig(q4.eigenvalues)} |")
    paper2, paper4 = TABLE_I["q2"], TABLE_I["q4"]
    print(f"| paper Table I | {paper2[1][1]}, {paper2[1][2]}, {paper2[2][1]} | "
          f"{', '.join(str(v) for v in paper4[1])} | |")


def tyre_options(base: VehicleParams, mu: float, specs) -> None:
    print("\n## 2. Tyre options (default switches)\n")
    print(f"k: eq. 10 coefficient over {K_SPEEDS} m/s; α_f lim: steady front slip angle at "
          f"a_y = k·μ·g and {LIMIT_SPEED} m/s.\n")
    print("| options | q2 ẏ, ψ̇, σ_r | q4 ẋ, ẏ, ψ̇ | q4 β [°] | q4 eigenvalues [1/s] | k | "
          "α_f lim [°] |")
    print("|---|---|---|---|---|---|---|")
    for opts in TYRE_OPTIONS:
        model = VehicleModel(base.with_tire_options(**opts), mu)
        solver = TrimSolver(model)
        q2, q4 = _solve(solver, specs["q2"]), _solve(solver, specs["q4"])
        k = front_lateral_coefficient(model, K_SPEEDS)
        accels = np.linspace(0.0, k * mu * GRAVITY, 21)
        alpha = steady_front_slip_table(model, np.array([LIMIT_SPEED]), accels)[0, -1]
        c2 = "–" if q2 is None else (f"{q2.body_state[1]:.3f}, {q2.body_state[2]:.3f}, "
                                     f"{q2.input[1]:.4f}")
        c4 = "–" if q4 is None else ", ".join(f"{v:.3f}" for v in q4.body_state)
        beta = "–" if q4 is None else f"{math.degrees(q4.sideslip_rad):.2f}"
        eig = "" if q4 is None else _eig(q4.eigenvalues)
        print(f"| {_label(opts)} | {c2} | {c4} | {beta} | {eig} | {k:.3f} | "
              f"{math.degrees(alpha):.2f} |")
    paper2, paper4 = TABLE_I["q2"], TABLE_I["q4"]
    print(f"| paper Table I | {paper2[1][1]}, {paper2[1][2]}, {paper2[2][1]} | "
          f"{', '.join(str(v) for v in paper4[1])} | "
          f"{math.degrees(math.atan2(paper4[1][1], paper4[1][0])):.2f} | | 0.46 | 3.7 (eq. 10) |")


def paper_residuals(base: VehicleParams, mu: float) -> None:
    print("\n## 3. The paper's Table I trims as residuals of our model "
          "[v̇x m/s², v̇y m/s², ψ̈ rad/s²]\n")
    ids = list(TABLE_I)
    print("| options | " + " | ".join(f"{i} {TABLE_I[i][0]}" for i in ids) + " |")
    print("|---|" + "---|" * len(ids))
    for opts in TYRE_OPTIONS:
        model = VehicleModel(base.with_tire_options(**opts), mu)
        cells = []
        for i in ids:
            _, xb, u = TABLE_I[i]
            r = np.asarray(model.f_body(xb, u)).ravel()
            cells.append(", ".join(f"{v:+.3f}" for v in r))
        print(f"| {_label(opts)} | " + " | ".join(cells) + " |")


def front_tyre_needs(base: VehicleParams, mu: float) -> None:
    """Lateral and yaw balance of each paper trim (bicycle, Fx yaw moments neglected):
    front axle body-frame force m·ẋ·ψ̇·b/(a+b); per tyre in the wheel frame ÷ (2·cos δ_f)."""
    p = base
    a, b, m = p.cg_to_front_m, p.cg_to_rear_m, p.mass_kg
    fz_f = p.static_loads_N()[0]
    print("\n## 4. Front tyre force each paper trim needs, and what our tyre gives there\n")
    print(f"Static front load {fz_f:.0f} N per tyre. Needed: m·ẋ·ψ̇·b/(a+b)/(2·cos δ_f); "
          "α_f: axle mean of the two front wheels' slip angles at the paper's state (our model's "
          "kinematics); ours: Fy of the front tyres there (model's tire_info, mean of fl, fr).\n")
    print("| trim | needed Fy per front tyre [N] (without cos δ) | α_f [°] | ours μ=0.55 [N] | "
          "ours μ=0.50 [N] | ours bnp87 μ=0.55 [N] | ours e=0.25 μ=0.55 [N] |")
    print("|---|---|---|---|---|---|---|")
    variants = [({}, mu), ({}, 0.5), ({"combined_slip": "bnp87"}, mu),
                ({"stiffness_mu_exponent": E_084}, mu)]
    models = [VehicleModel(base.with_tire_options(**o), m_) for o, m_ in variants]
    for pid in ("q2", "q4"):
        _, xb, u = TABLE_I[pid]
        need0 = m * xb[0] * xb[2] * b / (a + b) / 2
        need = need0 / math.cos(u[0])
        info = models[0].tire_info(xb, u)
        alpha_f = float(np.asarray(info[0]).ravel()[:2].mean())
        ours = [float(np.asarray(mod.tire_info(xb, u)[4]).ravel()[:2].mean()) for mod in models]
        print(f"| {pid} | {need:.0f} ({need0:.0f}) | {math.degrees(alpha_f):.2f} | "
              + " | ".join(f"{v:.0f}" for v in ours) + " |")


def main() -> None:
    loaded = load_trims_config(ROOT / "configs" / "trims" / "default.yaml")
    base, mu = loaded.vehicle.params, loaded.config.mu
    specs = {s.paper_id: s for s in loaded.config.trims if s.paper_id}
    print(f"# Table I switch study (μ = {mu}, configs/trims/default.yaml)\n")
    print("| paper Table I | ẋ | ẏ | ψ̇ | δ_f | σ_r |")
    print("|---|---|---|---|---|---|")
    for pid, (desc, xb, u) in TABLE_I.items():
        print(f"| {pid} {desc} | {xb[0]} | {xb[1]} | {xb[2]} | {u[0]} | {u[1]} |")
    physics_switches(base, mu, specs)
    tyre_options(base, mu, specs)
    paper_residuals(base, mu)
    front_tyre_needs(base, mu)


if __name__ == "__main__":
    main()
