"""Figures for the tracking stage: NMPC step time and tracking error, beside IPOPT-based solvers.

Run: .venv/bin/python bench/bench_mpc.py [--runs N] [--no-dompc]
Targets (issue 12), measured inside the ``corner_drift`` closed loop on the 2-core machine:
MPC step median ≤ 0.5 ms, p99 ≤ 1 ms, max ≤ 10 ms; do-mpc ÷ ours ≥ 40× and Opti + IPOPT ÷
ours ≥ 70× in the tracking loop of the same run; tracking RMS within 10 % of the converged
IPOPT solution of the same NLP.

Two parts:

1. The same tracking loop for every controller (the one of the prototype): plan the corner
   from the scenario's start, sample the plan every 0.05 s, and track it with the vehicle
   model itself as the plant (eq. 3, RK4 with 50 substeps per control period), starting in
   the straight trim. Controllers:

   a. ours, ``NMPC(model, MPCSettings(codegen=True))`` (real-time iteration as generated C),
      then the same in the CasADi VM (the default) and with ``linearisation="horizon"`` (the
      single-shooting Jacobian of before issue 12);
   b. ours with ``MPCSettings(solver="ipopt")``: the same NLP converged by IPOPT, warm-started
      — the reference;
   c. CasADi ``Opti`` + IPOPT: the same NLP written with ``casadi.Opti`` (input increments
      over H_u as decision variables, inputs held after, single shooting with RK4 and the same
      substeps, the same Q, R, S and outputs η), parameters set with ``opti.set_value`` and
      warm-started with ``opti.set_initial`` from the shifted previous solution (primal and
      constraint multipliers);
   d. do-mpc (benchmark-only dependency, pip-installed into the venv on first use): the same
      model (``model.f`` inside a ``do_mpc.model.Model``), reference as time-varying
      parameters, the same horizon, weights and bounds; its own orthogonal collocation
      (Radau) replaces RK4, and the rate bounds and the input hold after H_u are added as
      extra NLP constraints (``prepare_nlp``/``create_nlp``) since do-mpc has no option for
      them.

2. Ours inside the real closed loop, ``mplib.sim.closed_loop.simulate`` (wheel-spin plant,
   noise, replanning), ``--runs`` times; the figures are the medians over the runs.
"""

from __future__ import annotations

import argparse
import importlib
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).parent / "mplib")
SCENARIO = ROOT / "configs" / "scenarios" / "corner_drift.yaml"
LIBRARY = ROOT / "libraries" / "paper_car_mu055.h5"
PLANT_SUBSTEPS = 50
TARGETS_MS = {"median": 0.5, "p99": 1.0, "max": 10.0}
RMS_TOLERANCE = 0.10


@dataclass
class Run:
    """One controller's pass through the tracking loop."""

    name: str
    times: list[float] = field(default_factory=list)
    errors: list[float] = field(default_factory=list)
    failures: int = 0
    reached: float | None = None
    note: str = ""
    skipped: str = ""

    def ms(self, what: str) -> float:
        t = 1e3 * np.asarray(self.times)
        return float({"median": np.median, "p99": lambda a: np.percentile(a, 99),
                      "max": np.max}[what](t))

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(np.square(self.errors))))

    @property
    def max_err(self) -> float:
        return float(np.max(self.errors))


# ----------------------------------------------------------------------------- the problem
@dataclass
class Problem:
    """The corner plan sampled at the control period and what every controller needs."""

    model: object
    planner: object
    cfg: object
    R: np.ndarray  # (6, N) rows REF_NAMES
    U: np.ndarray  # (2, N) feed-forward inputs
    x_start: np.ndarray
    u_start: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    du_max: np.ndarray

    @property
    def n(self) -> int:
        return self.R.shape[1]

    def window(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The reference rows at k+1..k+H_p and the inputs at k..k+H_p−1 (held past the end)."""
        hp = self.cfg.horizon
        idx = np.minimum(np.arange(k + 1, k + 1 + hp), self.n - 1)
        idu = np.minimum(np.arange(k, k + hp), self.n - 1)
        return self.R[:, idx], self.U[:, idu]


def make_problem(lib: Path) -> Problem:
    from mplib.control.nmpc import REF_NAMES
    from mplib.control.settings import MPCSettings
    from mplib.planning.planner import Planner
    from mplib.vehicle.model import VehicleModel
    from mplib.vehicle.params import vehicle_from_yaml_text

    planner = Planner.load(lib, "corner_drift")
    start = planner.start
    plan = planner.plan(start["pose"], start["trim"])
    if not plan.feasible:
        raise SystemExit(f"the corner plan is infeasible: {plan.reason}")
    cfg = MPCSettings()
    params = vehicle_from_yaml_text(planner.lib.configs["vehicle"])
    model = VehicleModel(params, planner.lib.mu)
    ref = plan.reference(cfg.dt)
    trim = planner.lib.trims[start["trim"]]
    lim = params.limits
    return Problem(
        model=model, planner=planner, cfg=cfg,
        R=np.stack([ref[k] for k in REF_NAMES]),
        U=np.stack([ref["front_steer"], ref["rear_slip_ratio"]]),
        x_start=np.r_[np.asarray(start["pose"], float), trim.body_state],
        u_start=np.asarray(trim.input, float),
        u_min=np.array([-lim.max_steer_rad, lim.min_rear_slip]),
        u_max=np.array([lim.max_steer_rad, lim.max_rear_slip]),
        du_max=np.array([lim.max_steer_rate_radps, lim.max_rear_slip_rate_ps]) * cfg.dt)


def track(prob: Problem, name: str, controller) -> Run:
    """The prototype's loop: ``controller(k, x, ref, uff) -> (u, success)``, timed per call."""
    plant = prob.model.rk4(prob.cfg.dt, PLANT_SUBSTEPS)
    x = prob.x_start.copy()
    run = Run(name)
    for k in range(prob.n - 1):
        ref, uff = prob.window(k)
        t0 = time.perf_counter()
        u, ok = controller(k, x, ref, uff)
        run.times.append(time.perf_counter() - t0)
        run.failures += not ok
        x = np.asarray(plant(x, u)).ravel()
        run.errors.append(float(np.hypot(x[0] - prob.R[3, k + 1], x[1] - prob.R[4, k + 1])))
        if run.reached is None and bool(prob.planner.in_target(x[:3])):
            run.reached = (k + 1) * prob.cfg.dt
    return run


# ----------------------------------------------------------------------------- controllers
def ours(prob: Problem, **settings):
    """Our NMPC with ``MPCSettings(**settings)``; ``step.note`` says VM or compiled C."""
    from mplib.control.nmpc import NMPC
    from mplib.control.settings import MPCSettings

    mpc = NMPC(prob.model, MPCSettings(**settings))
    mpc.reset(prob.u_start)

    def step(k, x, ref, uff):
        st = mpc.step(x, ref, uff)
        return st.u, st.success

    step.note = mpc.codegen_note
    return step


def _eta(x, r):
    """η − η_plan of nmpc.py: [ẋ, ψ̇, ẏ, e_lat, sin(ψ − ψ_plan)] against rows REF_NAMES."""
    c, s = ca.cos(r[5]), ca.sin(r[5])
    e_lat = -s * (x[0] - r[3]) + c * (x[1] - r[4])
    return ca.vertcat(x[3] - r[0], x[5] - r[1], x[4] - r[2], e_lat, ca.sin(x[2] - r[5]))


IPOPT_OPTS = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
              "ipopt.tol": 1e-8, "ipopt.warm_start_init_point": "yes"}
"""The IPOPT options of ``NMPC(solver="ipopt")``, used for Opti and do-mpc too."""


def opti(prob: Problem):
    """The NLP of nmpc.py written with casadi.Opti (single shooting in the increments)."""
    cfg = prob.cfg
    hp, hu = cfg.horizon, cfg.control_horizon
    Q, R, S = (ca.DM(w) for w in (cfg.Q, cfg.R, cfg.S))
    rk4 = prob.model.rk4(cfg.dt, cfg.substeps)
    op = ca.Opti()
    dU = op.variable(2, hu)
    x0, u_prev = op.parameter(6), op.parameter(2)
    ref, uff = op.parameter(6, hp), op.parameter(2, hp)
    U = ca.cumsum(dU, 1) + ca.repmat(u_prev, 1, hu)
    J, x = 0, x0
    for k in range(hp):
        u = U[:, min(k, hu - 1)]
        x = rk4(x, u)
        J += ca.dot(Q, _eta(x, ref[:, k]) ** 2) + ca.dot(R, (u - uff[:, k]) ** 2)
    J += ca.sum2(ca.dot(ca.repmat(S, 1, hu), dU**2))
    op.minimize(0.5 * J)
    du = ca.repmat(ca.DM(prob.du_max), 1, hu)
    op.subject_to(op.bounded(-du, dU, du))
    op.subject_to(op.bounded(ca.repmat(ca.DM(prob.u_min), 1, hu), U,
                             ca.repmat(ca.DM(prob.u_max), 1, hu)))
    op.solver("ipopt", {"expand": True, **IPOPT_OPTS})
    # Opti builds its nlpsol (and expands the graph) at the first solve(): do that here, on
    # the first window, so that it counts as setup; the loop then starts from a cold guess.
    r0, uf0 = prob.window(0)
    for par, val in ((x0, prob.x_start), (u_prev, prob.u_start), (ref, r0), (uff, uf0)):
        op.set_value(par, val)
    op.solve()
    state = {"z": np.zeros((2, hu)), "lam": None, "u": prob.u_start.copy()}

    def step(k, xk, r, uf):
        op.set_value(x0, xk)
        op.set_value(u_prev, state["u"])
        op.set_value(ref, r)
        op.set_value(uff, uf)
        op.set_initial(dU, state["z"])
        if state["lam"] is not None:
            op.set_initial(op.lam_g, state["lam"])
        try:
            sol = op.solve()
            z = np.asarray(sol.value(dU)).reshape(2, hu)
            state["lam"] = sol.value(op.lam_g)
            ok = True
        except RuntimeError:  # not converged: apply the shifted previous solution
            z, ok = state["z"], False
        u = np.clip(state["u"] + z[:, 0], prob.u_min, prob.u_max)
        state["z"] = np.c_[z[:, 1:], np.zeros(2)]
        state["u"] = u
        return u, ok

    return step


def _quiet_import(name: str):
    with warnings.catch_warnings():  # do-mpc warns about each optional feature it lacks
        warnings.simplefilter("ignore", UserWarning)
        return importlib.import_module(name)


def _import_dompc():
    """do-mpc, pip-installed into this venv if missing; (module, None) or (None, why)."""
    try:
        return _quiet_import("do_mpc"), None
    except ImportError:
        pass
    print("do-mpc is not installed: pip install do-mpc (benchmark-only, not in pyproject) ...",
          flush=True)
    res = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet",
                          "--disable-pip-version-check", "do-mpc"],
                         capture_output=True, text=True)
    if res.returncode != 0:
        tail = (res.stderr or res.stdout).strip().splitlines()[-3:]
        return None, "pip install do-mpc failed: " + " | ".join(tail)
    importlib.invalidate_caches()
    try:
        return _quiet_import("do_mpc"), None
    except Exception as e:  # installed but unusable
        return None, f"do-mpc installed but import failed: {type(e).__name__}: {e}"


DOMPC_COLLOCATION = {"collocation_type": "radau", "collocation_deg": 2, "collocation_ni": 1}
"""do-mpc's default discretisation (one Radau element of degree 2 per control period)."""


def dompc(prob: Problem, do_mpc):
    cfg = prob.cfg
    hp, hu = cfg.horizon, cfg.control_horizon
    Q, R, S = (np.asarray(w, float) for w in (cfg.Q, cfg.R, cfg.S))
    m = do_mpc.model.Model("continuous", "SX")
    m.set_variable("_x", "xi", shape=(6, 1))
    m.set_variable("_u", "steer")
    m.set_variable("_u", "slip")
    m.set_variable("_tvp", "ref", shape=(6, 1))
    m.set_variable("_tvp", "uff", shape=(2, 1))
    m.set_rhs("xi", prob.model.f(m.x["xi"], ca.vertcat(m.u["steer"], m.u["slip"])))
    m.setup()
    # after setup, expressions must use the model's own symbols
    xi, r, uf = m.x["xi"], m.tvp["ref"], m.tvp["uff"]
    u = ca.vertcat(m.u["steer"], m.u["slip"])
    mpc = do_mpc.controller.MPC(m)
    mpc.settings.n_horizon = hp
    mpc.settings.t_step = cfg.dt
    mpc.settings.store_full_solution = False
    mpc.settings.store_lagr_multiplier = False
    mpc.settings.store_solver_stats = []
    for key, val in DOMPC_COLLOCATION.items():
        setattr(mpc.settings, key, val)
    mpc.settings.nlpsol_opts.update(IPOPT_OPTS)
    # do-mpc's stage cost l(x_k, u_k, tvp_k) runs over k = 0..H_p−1 and the terminal cost over
    # x_{H_p}; with tvp_k = the plan at t + k·dt this is nmpc.py's η over x_1..x_{H_p} (η at the
    # fixed x_0 is a constant) and R over u_0..u_{H_p−1}.
    state_cost = 0.5 * ca.dot(ca.DM(Q), _eta(xi, r) ** 2)
    mpc.set_objective(mterm=state_cost,
                      lterm=state_cost + 0.5 * ca.dot(ca.DM(R), (u - uf) ** 2))
    mpc.set_rterm(steer=0.5 * S[0], slip=0.5 * S[1])  # Δu_k penalty, k = 0..H_p−1
    for i, nm in enumerate(("steer", "slip")):
        mpc.bounds["lower", "_u", nm] = prob.u_min[i]
        mpc.bounds["upper", "_u", nm] = prob.u_max[i]
    tvp = mpc.get_tvp_template()
    clock = {"k": 0}

    def tvp_fun(t_now):
        k = clock["k"]
        for j in range(hp + 1):
            idx = min(k + j, prob.n - 1)
            tvp["_tvp", j, "ref"] = prob.R[:, idx]
            tvp["_tvp", j, "uff"] = prob.U[:, idx]
        return tvp

    mpc.set_tvp_fun(tvp_fun)
    # eq. 15e and eq. 16, which do-mpc has no setting for: rate bounds on the increments over
    # H_u and the input held after H_u, as extra constraints of its NLP.
    mpc.prepare_nlp()
    ox, op = mpc.opt_x, mpc.opt_p
    for k in range(hp):
        prev = op["_u_prev"] if k == 0 else ox["_u", k - 1, 0]
        d = ox["_u", k, 0] - prev
        lim = prob.du_max if k < hu else np.zeros(2)
        mpc.nlp_cons.append(d)
        mpc.nlp_cons_lb.append(-lim)
        mpc.nlp_cons_ub.append(lim)
    mpc.create_nlp()
    mpc.x0 = prob.x_start
    mpc.u0 = prob.u_start
    mpc.set_initial_guess()

    def step(k, x, ref, uff):
        clock["k"] = k
        u = np.asarray(mpc.make_step(np.asarray(x, float).reshape(6, 1))).ravel()
        ok = bool(mpc.solver_stats["success"])
        return u, ok

    return step


# ----------------------------------------------------------------------------- closed loop
def closed_loop(lib: Path, runs: int, **mpc_settings) -> list[dict]:
    """The real corner_drift closed loop (replanning, plant), our MPC's settings changed by
    ``mpc_settings`` (e.g. ``solver="ipopt"``, ``codegen=True``)."""
    import dataclasses

    from mplib.scenario.load import load_scenario
    from mplib.sim.closed_loop import simulate

    loaded = load_scenario(SCENARIO)
    sim = loaded.scenario.sim
    scenario = dataclasses.replace(loaded.scenario, sim=dataclasses.replace(
        sim, mpc=dataclasses.replace(sim.mpc, **mpc_settings)))
    loaded = dataclasses.replace(loaded, scenario=scenario)
    return [simulate(loaded, lib).to_json() for _ in range(runs)]


# ----------------------------------------------------------------------------- output
def _verdict(value: float, target: float) -> str:
    return "ok" if value <= target else "MISSED"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="closed-loop runs (default 3)")
    ap.add_argument("--no-dompc", action="store_true",
                    help="skip do-mpc (and do not pip-install it when missing)")
    args = ap.parse_args()
    command = " ".join(shlex.quote(a) for a in [
        str(Path(sys.executable).relative_to(ROOT)) if Path(sys.executable).is_relative_to(ROOT)
        else sys.executable, str(Path(__file__).resolve().relative_to(ROOT)), *sys.argv[1:]])
    wall0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        lib = Path(tmp) / "paper_car_mu055.h5"
        shutil.copy(LIBRARY, lib)
        t0 = time.perf_counter()
        subprocess.run([MPLIB, "solve-dp", str(SCENARIO), "--library", str(lib), "--json"],
                       check=True, capture_output=True, text=True)
        print(f"library: copy of {LIBRARY.relative_to(ROOT)} + mplib solve-dp corner_drift "
              f"({time.perf_counter() - t0:.1f} s)", flush=True)

        prob = make_problem(lib)
        cfg = prob.cfg
        print(f"corner plan: {prob.n} samples at dt = {cfg.dt} s ({(prob.n - 1) * cfg.dt:.2f} s); "
              f"H_p = {cfg.horizon}, H_u = {cfg.control_horizon}, prediction RK4 x"
              f"{cfg.substeps}, plant RK4 x{PLANT_SUBSTEPS}; Q = {cfg.Q}, R = {cfg.R}, "
              f"S = {cfg.S}", flush=True)

        runs: list[Run] = []
        specs = [("ours (rti, C code)", lambda: ours(prob, codegen=True)),
                 ("ours (rti, VM, default)", lambda: ours(prob)),
                 ("ours (rti, horizon Jacobian)", lambda: ours(prob, linearisation="horizon")),
                 ("ours (ipopt, reference)", lambda: ours(prob, solver="ipopt")),
                 ("CasADi Opti + IPOPT", lambda: opti(prob))]
        for name, build in specs:
            t0 = time.perf_counter()
            ctrl = build()
            run = track(prob, name, ctrl)
            run.note = (f"setup {time.perf_counter() - t0 - sum(run.times):.1f} s"
                        + (f"; {ctrl.note}" if hasattr(ctrl, "note") else ""))
            runs.append(run)
            print(f"  {name}: done ({sum(run.times):.1f} s of solves)", flush=True)
        name = "do-mpc (collocation) + IPOPT"
        mod, why = (None, "--no-dompc") if args.no_dompc else _import_dompc()
        if mod is None:
            runs.append(Run(name, skipped=why))
            print(f"  NOTE: {name} skipped — {why}", flush=True)
        else:
            try:
                t0 = time.perf_counter()
                with warnings.catch_warnings():  # do-mpc's setup calls numpy on casadi values
                    warnings.simplefilter("ignore", FutureWarning)
                    ctrl = dompc(prob, mod)
                run = track(prob, name, ctrl)
                run.note = (f"setup {time.perf_counter() - t0 - sum(run.times):.1f} s; "
                            f"do-mpc {getattr(mod, '__version__', '?')}")
                runs.append(run)
                print(f"  {name}: done ({sum(run.times):.1f} s of solves)", flush=True)
            except Exception as e:
                why = f"{type(e).__name__}: {e}"
                runs.append(Run(name, skipped=why))
                print(f"  NOTE: {name} failed — {why}", flush=True)

        loops = {"C code (codegen: true)": closed_loop(lib, args.runs, codegen=True),
                 "VM (default)": closed_loop(lib, args.runs)}
        reference = closed_loop(lib, 1, solver="ipopt")[0]
        print(f"  closed loop: {args.runs} runs each done, and one with solver: ipopt",
              flush=True)

    # ------------------------------------------------------------------ the table
    base = runs[0]
    ref_run = next(r for r in runs if r.name == "ours (ipopt, reference)")
    print()
    print(f"Tracking loop (same plan, model as plant, {prob.n - 1} steps; step time = wall "
          "time of one controller call: parameters in, solve, input out):")
    head = (f"{'controller':<30} {'median ms':>9} {'p99 ms':>8} {'max ms':>8} {'× ours':>7} "
            f"{'RMS err m':>9} {'max err m':>9} {'fails':>5} {'target':>9}")
    print(head)
    print("-" * len(head))
    for r in runs:
        if r.skipped:
            print(f"{r.name:<30} {'skipped':>9}  ({r.skipped})")
            continue
        ratio = r.ms("median") / base.ms("median")
        reached = f"{r.reached:.2f} s" if r.reached is not None else "no"
        print(f"{r.name:<30} {r.ms('median'):9.2f} {r.ms('p99'):8.2f} {r.ms('max'):8.2f} "
              f"{ratio:6.1f}× {r.rms:9.4f} {r.max_err:9.4f} {r.failures:5d} {reached:>9}")
    print()
    for r in runs[1:]:
        if not r.skipped:
            print(f"  {r.name} is {r.ms('median') / base.ms('median'):.1f}× slower than "
                  f"{base.name} "
                  f"(median; p99 {r.ms('p99') / base.ms('p99'):.1f}×, "
                  f"max {r.ms('max') / base.ms('max'):.1f}×)   [{r.note}]")
    rel = base.rms / ref_run.rms - 1
    print(f"  tracking RMS, ours (rti) vs the converged IPOPT solution: {base.rms:.4f} m vs "
          f"{ref_run.rms:.4f} m ({100 * rel:+.0f} %)   [target within "
          f"{100 * RMS_TOLERANCE:.0f} %: {_verdict(abs(rel), RMS_TOLERANCE)}]")
    print("  'target' = time the pose first entered the corner's target set (no = never).")
    print("  Opti: expand=True (MX graph expanded to SX), same IPOPT options as ours "
          "(tol 1e-8, warm_start_init_point), warm start = shifted previous solution + lam_g.")
    print(f"  do-mpc differs from ours in: orthogonal collocation ({DOMPC_COLLOCATION}) "
          "instead of RK4 x2 single shooting (states are decision variables); inputs u_k "
          "instead of increments as variables, its rterm S on Δu_k, and the rate bounds and the "
          "hold after H_u added as extra NLP constraints; warm start = its own unshifted "
          "previous solution and multipliers; step time includes its Python bookkeeping "
          "(make_step).")

    for label, summaries in loops.items():
        med = _closed_loop_table(label, summaries)
    rel = med["rms_tracking_error_m"] / reference["rms_tracking_error_m"] - 1
    print(f"  same closed loop with solver: ipopt (converged, reference): RMS "
          f"{reference['rms_tracking_error_m']:.4f} m, "
          f"max {reference['max_tracking_error_m']:.4f} m, "
          f"MPC median {reference['mpc_ms_median']:.1f} ms; ours (VM) RMS {100 * rel:+.1f} %   "
          f"[target within {100 * RMS_TOLERANCE:.0f} %: {_verdict(abs(rel), RMS_TOLERANCE)}]")
    print()
    print(f"command: {command}   (total {time.perf_counter() - wall0:.0f} s)")


def _closed_loop_table(label: str, summaries: list[dict]) -> dict:
    """Print one path's closed-loop runs and their median; returns the medians."""
    print()
    print(f"Ours, {label}, inside the closed loop (mplib.sim.closed_loop.simulate, corner_drift, "
          f"{len(summaries)} runs; median over runs):")
    keys = ["mpc_ms_median", "mpc_ms_p99", "mpc_ms_max", "rms_tracking_error_m",
            "max_tracking_error_m", "realtime_factor"]
    head = "  ".join(f"{k:>18}" for k in keys)
    print(f"{'':<8}{head}")
    for i, s in enumerate(summaries):
        print(f"{'run ' + str(i + 1):<8}" + "  ".join(f"{s[k]:18.3f}" for k in keys))
    med = {k: statistics.median(s[k] for s in summaries) for k in keys}
    print(f"{'median':<8}" + "  ".join(f"{med[k]:18.3f}" for k in keys))
    reached = [s["reached_target"] for s in summaries]
    fails = [s["mpc_failures"] for s in summaries]
    print(f"  reached target: {reached}; MPC failures: {fails}; steps {summaries[0]['steps']}")
    for what in ("median", "p99", "max"):
        v = med[f"mpc_ms_{what}"]
        print(f"  MPC step {what}: {v:.2f} ms   [target ≤ {TARGETS_MS[what]:g} ms: "
              f"{_verdict(v, TARGETS_MS[what])}]")
    return med


if __name__ == "__main__":
    main()
