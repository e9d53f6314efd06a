"""What each optional model effect and each tyre option does to Table I, beside the paper.

Four studies, printed as Markdown tables:

1. the physics switches (resistance, load transfers) with the default tyre;
2. the tyre options of docs/model.md (combined slip, similarity form, μ^e stiffness, slip-ratio
   definition) with the default switches: q2, the drift q4 with its eigenvalues, k of eq. 10
   and the steady front slip angle at the eq. 10 limit;
3. the paper's Table I trims as residuals of our body dynamics, per tyre option;
4. the front-tyre force and slip angle each paper trim needs (lateral and yaw balance), and
   what our tyre gives at that slip;
5. the α_max cases of a clothoid lane change at 11 m/s: the steady-turn table (what the
   planner uses) against a transient simulation of the model, at the chosen
   ``lane_change_160`` candidate and at the eq. 10 bound, and a tyre fitted to q2;
6. Table II's p6: the largest and smallest heading change a 2 s drift exit (drift_left →
   straight, the library's OCP with Δψ as the objective) can reach, and p5's.

Run: .venv/bin/python bench/table1_switches.py
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import casadi as ca
import numpy as np

from mplib.library import read_library
from mplib.planning.actions import clothoid_alpha_max
from mplib.primitives import clothoid as cl
from mplib.primitives.maneuvers import (
    ManeuverOptimizer,
    Trim,
    front_lateral_coefficient,
    load_maneuvers_config,
)
from mplib.primitives.paper import TABLE_I, TABLE_II
from mplib.primitives.trims import TrimSolver, load_trims_config, steady_front_slip_table
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import GRAVITY, VehicleParams

ROOT = Path(__file__).resolve().parents[1]
K_SPEEDS = [5.0, 8.0, 11.0, 15.0, 20.0]
"""Speeds k of eq. 10 is taken over (configs/maneuvers/default.yaml, clothoid.sample_speeds)."""
LIMIT_SPEED = 11.0
"""Speed of the steady turn at the eq. 10 limit a_y = k·μ·g [m/s] (the straight trim's)."""
CHOSEN = (0.014915254237288136, 15.542372881355933)
"""(a [1/m], L [m]) of the clothoid `mplib plan configs/scenarios/lane_change_160.yaml --json`
picks (the library's /clothoid a_grid[3], L_grid[20])."""
E_084 = math.log(0.84) / math.log(0.5)
"""Stiffness exponent giving 0.84× the dry stiffness at μ = 0.5 (issue 13), ≈ 0.2515."""

TYRE_FORMS = [("norm", "magnitude"), ("norm", "curve"), ("bnp87", "magnitude"),
              ("bnp87", "slip_vector"), ("bnp87", "curve")]
"""(combined_slip, similarity_form) pairs; norm with slip_vector is norm with magnitude."""
ALL_OPTIONS = [
    {k: v for k, v, default in (("combined_slip", c, "norm"), ("similarity_form", f, "magnitude"),
                                ("stiffness_mu_exponent", e, 0.0),
                                ("slip_ratio_definition", d, "drive")) if v != default}
    for d, e, (c, f) in itertools.product(("drive", "falcone"), (0.0, E_084), TYRE_FORMS)
]
"""Every combination of the tyre options (20), the default first."""
RESIDUAL_OPTIONS = [{}, {"similarity_form": "curve"}, {"combined_slip": "bnp87"},
                    {"combined_slip": "bnp87", "similarity_form": "slip_vector"},
                    {"combined_slip": "bnp87", "similarity_form": "curve"},
                    {"stiffness_mu_exponent": E_084}, {"slip_ratio_definition": "falcone"}]
"""The options section 3 evaluates the paper's trims under (one change at a time)."""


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
    for opts in ALL_OPTIONS:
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
    for opts in RESIDUAL_OPTIONS:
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


def transient_front_slip(model: VehicleModel, a: float, L: float, speed: float) -> float:
    """Largest |front slip angle| [rad] driving the clothoid (a, L) open loop from the straight
    trim at ``speed``: kinematic feed-forward steer (a+b)·K(s), s = speed·t, σ_r = 0 (as the
    planner's clothoid action), RK4 at 1 ms, 2 s past the end."""
    p = model.params
    path = cl.lane_change_path(a, L, 2001)
    dt = 0.01
    step = model.rk4(dt, 10)
    x = np.array([0.0, 0.0, 0.0, speed, 0.0, 0.0])
    worst = 0.0
    for t in np.arange(0.0, 4 * L / speed + 2.0, dt):
        delta = p.wheelbase_m * float(np.interp(speed * t, path.s, path.kappa, right=0.0))
        u = np.array([delta, 0.0])
        alpha = np.asarray(model.tire_info(x[3:6], u)[0]).ravel()[:2]
        worst = max(worst, float(np.abs(alpha).max()))
        x = np.asarray(step(x, u)).ravel()
    return worst


def alpha_max_cases(base: VehicleParams, mu: float) -> None:
    lib = read_library(ROOT / "libraries" / "paper_car_mu055.h5")
    model = VehicleModel(base, mu)
    k = float(lib.clothoid["attrs"]["k_lateral"])
    limit = k * mu * GRAVITY
    v = LIMIT_SPEED
    print(f"\n## 5. α_max of clothoid lane changes at {v} m/s (shipped library, k = {k:.3f}, "
          f"k·μ·g = {limit:.3f} m/s²)\n")
    print("Table: the library's steady-turn table (`clothoid_alpha_max`, what the planner "
          "stores); steady: the steady turn solved at that a_y; transient: the model driven "
          "open loop with the kinematic feed-forward steer (largest |α| of the two front "
          "wheels).\n")
    print("| case | a [1/m] | L [m] | peak a_y [m/s²] | table [°] | steady [°] | transient [°] "
          "| transient / table |")
    print("|---|---|---|---|---|---|---|---|")
    cases = [("chosen lane_change_160 clothoid", *CHOSEN)]
    for L in (8.0, CHOSEN[1], 30.0):
        cases.append((f"eq. 10 bound, L = {L:.1f} m", math.sqrt(limit / (2 * v**2 * L)), L))
    for name, a, L in cases:
        ay = float(cl.peak_lateral_acceleration(a, L, v))
        table = float(clothoid_alpha_max(lib, np.float64(a), np.float64(L), v))
        steady = steady_front_slip_table(model, np.array([v]), np.linspace(0, ay, 21))[0, -1]
        trans = transient_front_slip(model, a, L, v)
        print(f"| {name} | {a:.4f} | {L:.2f} | {ay:.3f} | {math.degrees(table):.2f} | "
              f"{math.degrees(steady):.2f} | {math.degrees(trans):.2f} | {trans / table:.3f} |")
    accels = np.linspace(0.0, mu * GRAVITY, 201)
    alpha = steady_front_slip_table(model, np.array([v]), accels)[0]
    ok = np.isfinite(alpha)
    ay37 = float(np.interp(math.radians(3.7), alpha[ok], accels[ok], right=np.nan))
    print(f"\nSteady front slip 3.7° (the paper's α_max) needs a_y = {ay37:.2f} m/s² = "
          f"{ay37 / (mu * GRAVITY):.2f}·μg (eq. 10 allows k = {k:.3f}·μg); the steady turn "
          f"exists up to {accels[ok][-1]:.2f} m/s² (α_f {math.degrees(alpha[ok][-1]):.2f}°).")
    # A tyre fitted to q2: the stiffness exponent at which the front tyre gives q2's need.
    _, xb, u = TABLE_I["q2"]
    need = base.mass_kg * xb[0] * xb[2] * base.cg_to_rear_m / base.wheelbase_m / 2 / math.cos(
        u[0])

    def front_fy(e: float) -> float:
        m = VehicleModel(base.with_tire_options(stiffness_mu_exponent=e), mu)
        return float(np.asarray(m.tire_info(xb, u)[4]).ravel()[:2].mean())

    lo, hi = 0.0, 3.0  # beyond the config's e ≤ 1: a fit, not a physical tyre
    if front_fy(hi) > need:
        print(f"\nq2-fitted tyre: not reachable with e ≤ {hi} (Fy = {front_fy(hi):.0f} N)")
        return
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if front_fy(mid) > need else (lo, mid)
    e = 0.5 * (lo + hi)
    fitted = VehicleModel(base.with_tire_options(stiffness_mu_exponent=e), mu)
    k_fit = front_lateral_coefficient(fitted, K_SPEEDS)
    lim_fit = k_fit * mu * GRAVITY
    steady = steady_front_slip_table(fitted, np.array([v]), np.linspace(0, lim_fit, 21))[0, -1]
    solver = TrimSolver(fitted)
    specs = {s.paper_id: s for s in load_trims_config(
        ROOT / "configs" / "trims" / "default.yaml").config.trims if s.paper_id}
    q2, q4 = solver.solve(specs["q2"]), _solve(solver, specs["q4"])
    c4 = "no drift trim" if q4 is None else ", ".join(f"{x:.3f}" for x in q4.body_state)
    print(f"\nq2-fitted tyre (front Fy = {need:.0f} N at q2's slip): e = {e:.3f} "
          f"(stiffness ×{mu**e:.3f}); k = {k_fit:.3f}; steady α_f at its eq. 10 limit "
          f"{math.degrees(steady):.2f}°; its q2 ẏ, ψ̇ = {q2.body_state[1]:.3f}, "
          f"{q2.body_state[2]:.3f}; its q4 ẋ, ẏ, ψ̇ = {c4}.")


def heading_reach(opt: ManeuverOptimizer, a, b, duration: float, sign: float) -> tuple:
    """Extreme Δψ [rad] of a maneuver a → b in ``duration`` [s]: the library's multiple-shooting
    OCP (same RK4 step, bounds and exact end trims) with −sign·ψ(T) as the objective."""
    cfg, lim = opt.config, opt.model.params.limits
    n = max(2, round(duration / cfg.solver.dt))
    h = duration / n
    X, W = ca.MX.sym("X", 8, n + 1), ca.MX.sym("W", 2, n)
    x0 = np.r_[0.0, 0.0, 0.0, a.body_state, a.input]
    g = ca.vertcat(ca.vec(X[:, 1:] - opt._rk4_aug(h).map(n)(X[:, :-1], W)), X[:, 0] - x0,
                   X[3:8, -1] - np.r_[b.body_state, b.input])
    z = ca.vertcat(ca.vec(X), ca.vec(W))
    solver = ca.nlpsol("reach", "ipopt", {"x": z, "f": -sign * X[2, -1], "g": g},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                        "ipopt.tol": 1e-8, "ipopt.max_iter": 3000})
    big = np.inf
    lbx = np.r_[np.tile([-big] * 6 + [-lim.max_steer_rad, lim.min_rear_slip], n + 1),
                np.tile([-lim.max_steer_rate_radps, -lim.max_rear_slip_rate_ps], n)]
    ubx = np.r_[np.tile([big] * 6 + [lim.max_steer_rad, lim.max_rear_slip], n + 1),
                np.tile([lim.max_steer_rate_radps, lim.max_rear_slip_rate_ps], n)]
    guess = np.clip(opt._initial_guess(a, b, n, h), lbx, ubx)
    r = solver(x0=guess, lbx=lbx, ubx=ubx, lbg=0, ubg=0)
    sol = np.asarray(r["x"]).ravel()
    states = sol[: 8 * (n + 1)].reshape(n + 1, 8)
    return solver.stats()["success"], states[-1, :3]


def p6_reach() -> None:
    loaded = load_maneuvers_config(ROOT / "configs" / "maneuvers" / "default.yaml")
    lib = read_library(ROOT / "libraries" / "paper_car_mu055.h5")
    opt = ManeuverOptimizer(VehicleModel(loaded.vehicle.params, loaded.config.mu),
                            loaded.config)
    trims = {n: Trim(n, t.body_state, t.input) for n, t in lib.trims.items()}
    print("\n## 6. Heading change a 2 s drift entry / exit can reach (library OCP, "
          "exact end trims)\n")
    print("| maneuver | library ΔX, ΔY, Δψ | max Δψ [rad] (ΔX, ΔY) | min Δψ [rad] (ΔX, ΔY) | "
          "paper Δψ |")
    print("|---|---|---|---|---|")
    for pid in ("p5", "p6"):
        spec = next(m for m in loaded.config.maneuvers if m.paper_id == pid)
        a, b = trims[spec.from_trim], trims[spec.to_trim]
        cells = []
        for sign in (1.0, -1.0):
            ok, pose = heading_reach(opt, a, b, spec.duration, sign)
            cells.append(f"{pose[2]:.3f} ({pose[0]:.2f}, {pose[1]:.2f})"
                         + ("" if ok else " not converged"))
        d = lib.maneuvers[spec.name].displacement
        print(f"| {pid} {spec.name} | {d[0]:.2f}, {d[1]:.2f}, {d[2]:.2f} | "
              + " | ".join(cells) + f" | {TABLE_II[pid][3][2]} |")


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
    alpha_max_cases(base, mu)
    p6_reach()


if __name__ == "__main__":
    main()
