"""Maneuvers: offline-optimised finite-time transitions between trims (paper Sec. III–IV).

Each maneuver is an optimal control problem on the four-wheel model (eq. 3), solved by
direct multiple shooting with RK4 and IPOPT:

* states: ξ = [X, Y, ψ, ẋ, ẏ, ψ̇] augmented with the input u = [δ_f, σ_r]; the decision
  "controls" are the input *rates* w = u̇ (piecewise constant), so the inputs are
  continuous and rate bounds (eq. 15e) are simple bounds;
* start: exactly the trim q_from (pose (0, 0, 0), body state and input);
* end: exactly the trim q_to (body state and input); lane changes also fix the final
  lateral offset ΔY and heading Δψ = 0;
* bounds: |δ_f| ≤ δ_max, σ_min ≤ σ_r ≤ σ_max, |δ̇_f| ≤ δ̇_max, |σ̇_r| ≤ σ̇_max;
* objective (per second of maneuver): w_δ̇·δ̇² + w_σ̇·σ̇² (input rates) + w_α·Σα_i²
  (tire-slip aggressiveness, all four wheels) + w_v·(ẋ − ẋ_ref(t))² (keep the speed
  near the blend of the two trim speeds, so lane changes do not speed up to gain
  ground).

The drift trim is unstable. If the exact problem does not converge from the
interpolated initial guess, a homotopy is run: the terminal constraint is replaced
by a penalty of growing weight, each solve warm-starting the next, and the exact
problem is solved last from the final penalised solution.

After the solve a time-varying discrete LQR gain is computed along the trajectory, and
the maneuver is replayed closed-loop on the model with a finer integrator; the body-state
error at the end is the maneuver's ``landing_error``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg

from mplib import interrupts
from mplib.config import (
    NAME_PATTERN,
    bounded,
    check_unique_names,
    from_mapping,
    parse_yaml,
)
from mplib.errors import ConfigError
from mplib.jsonable import jsonable
from mplib.primitives.paper import TABLE_II
from mplib.primitives.trims import steady_front_slip_table
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import LoadedConfig, load_with_vehicle


@dataclass(frozen=True)
class ManeuverSpec:
    """One maneuver of a maneuvers config.

    ``lateral_offset`` [m] (lane changes only) fixes the final ΔY and Δψ = 0.
    """

    name: str = bounded(doc="maneuver name: the group /maneuvers/<name>", pattern=NAME_PATTERN)
    from_trim: str = bounded(doc="trim the maneuver starts in", pattern=NAME_PATTERN)
    to_trim: str = bounded(doc="trim the maneuver ends in", pattern=NAME_PATTERN)
    duration: float = bounded(doc="maneuver duration τ_p [s]", gt=0.0, le=60.0)
    paper_id: str = ""
    lateral_offset: float | None = None


@dataclass(frozen=True)
class Objective:
    """Weights of the maneuver objective (per second of maneuver)."""

    steer_rate: float = bounded(1.0, doc="weight on δ̇_f² [s²/rad²]", ge=0.0)
    slip_rate: float = bounded(10.0, doc="weight on σ̇_r² [s²]", ge=0.0)
    slip_angle: float = bounded(1.0, doc="weight on Σ α_i² [1/rad²]", ge=0.0)
    speed: float = bounded(0.1, doc="weight on (ẋ − ẋ_ref)² [s²/m²]", ge=0.0)


@dataclass(frozen=True)
class Feedback:
    """Weights of the time-varying LQR (state [X, Y, ψ, ẋ, ẏ, ψ̇], input [δ_f, σ_r])."""

    Q: list[float] = field(default_factory=lambda: [1.0, 1.0, 10.0, 1.0, 1.0, 10.0])
    R: list[float] = field(default_factory=lambda: [50.0, 50.0])

    def __post_init__(self) -> None:
        if len(self.Q) != 6 or len(self.R) != 2 or min(self.Q) < 0 or min(self.R) <= 0:
            raise ValueError("feedback: expected Q of 6 weights ≥ 0 and R of 2 weights > 0")


@dataclass(frozen=True)
class SolverOptions:
    """IPOPT and discretisation settings."""

    dt: float = bounded(0.05, doc="shooting interval [s]", gt=0.0, le=0.5)
    tol: float = bounded(1e-9, doc="IPOPT tolerance [-]", gt=0.0)
    max_iter: int = bounded(1000, doc="IPOPT iteration limit", gt=0)
    time_limit: float = bounded(30.0, doc="wall-time limit per maneuver [s]", gt=0.0)
    homotopy_weights: list[float] = field(default_factory=lambda: [1e2, 1e4])
    replay_substeps: int = bounded(10, doc="RK4 substeps per interval in the replay", ge=1)
    landing_tolerance: float = bounded(
        0.05, doc="largest accepted landing error (body-state norm) [SI]", gt=0.0)


@dataclass(frozen=True)
class ClothoidBounds:
    """The (a, L) grid of the parameterised lane change p10 stored with the library."""

    a_min: float = bounded(0.005, doc="smallest sharpness a [1/m]", gt=0.0)
    a_max: float = bounded(0.2, doc="largest sharpness a [1/m]", gt=0.0)
    L_min: float = bounded(3.0, doc="shortest piece length L [m]", gt=0.0)
    L_max: float = bounded(40.0, doc="longest piece length L [m]", gt=0.0)
    n_a: int = bounded(60, doc="grid points in a", ge=2)
    n_L: int = bounded(60, doc="grid points in L", ge=2)
    sample_speeds: list[float] = field(default_factory=lambda: [5.0, 8.0, 11.0, 15.0, 20.0])


@dataclass(frozen=True)
class ManeuversConfig:
    """A ``configs/maneuvers/*.yaml`` file."""

    vehicle: str
    mu: float = bounded(doc="road friction μ the library must have [-]", gt=0.0, le=2.0)
    maneuvers: list[ManeuverSpec] = field(default_factory=list)
    objective: Objective = field(default_factory=Objective)
    feedback: Feedback = field(default_factory=Feedback)
    solver: SolverOptions = field(default_factory=SolverOptions)
    clothoid: ClothoidBounds = field(default_factory=ClothoidBounds)

    def __post_init__(self) -> None:
        check_unique_names(self.maneuvers, "maneuver")


LoadedManeuversConfig = LoadedConfig[ManeuversConfig]


def load_maneuvers_config(path: str | Path) -> LoadedManeuversConfig:
    """Load a maneuvers config and its vehicle (path relative to the config file).

    Raises
    ------
    ConfigError
    """
    return load_with_vehicle(path, ManeuversConfig, _rename_all_endpoints)


def maneuvers_config_from_yaml_text(text: str, where: str) -> ManeuversConfig:
    """A maneuvers config from its YAML text (e.g. a library's ``maneuvers_yaml``).

    Raises
    ------
    ConfigError
    """
    return from_mapping(ManeuversConfig, _rename_all_endpoints(parse_yaml(text, f"{where}:")),
                        f"{where}:")


def _rename_all_endpoints(data: object) -> object:
    # YAML keys `from`/`to` read better than from_trim/to_trim; `from` is a Python keyword.
    if isinstance(data, dict) and isinstance(data.get("maneuvers"), list):
        data = dict(data)
        data["maneuvers"] = [_rename_endpoints(m) for m in data["maneuvers"]]
    return data


def _rename_endpoints(m: object) -> object:
    if not isinstance(m, dict):
        return m
    m = dict(m)
    for key in ("from", "to"):
        if key in m:
            m[f"{key}_trim"] = m.pop(key)
    return m


@dataclass
class Trim:
    """The part of a trim a maneuver needs: body state [ẋ, ẏ, ψ̇] and input [δ_f, σ_r]."""

    name: str
    body_state: np.ndarray
    input: np.ndarray


@dataclass
class ManeuverResult:
    """A solved (or failed) maneuver (cf. ``scipy.optimize.OptimizeResult``).

    Attributes
    ----------
    name, paper_id, from_trim, to_trim : str
    success : bool
        IPOPT converged and the closed-loop replay landed within tolerance.
    status : str
        IPOPT return status of the final solve.
    message : str
        Human-readable outcome, with the worst constraint violations on failure.
    iterations : int
        IPOPT iterations, summed over homotopy steps.
    homotopy_steps : int
        Extra penalised solves used (0 if the exact problem converged directly).
    wall_time : float
        [s].
    t : ndarray (N,)
        Sample times [s].
    state : ndarray (N, 6)
        [X, Y, ψ, ẋ, ẏ, ψ̇] starting at pose (0, 0, 0).
    input : ndarray (N, 2)
        [δ_f rad, σ_r -], linear between samples.
    input_rate : ndarray (N-1, 2)
        [δ̇_f rad/s, σ̇_r 1/s] on each interval.
    displacement : ndarray (3,)
        [ΔX m, ΔY m, Δψ rad] in the start pose's frame.
    alpha_max : float
        Largest |front slip angle| along the samples [rad].
    feedback_gain : ndarray (N, 2, 6)
        TVLQR gains K_k; the closed-loop input is u = u_ref(t) − K_k·(ξ − ξ_ref,k).
    landing_error : float
        ‖ξ_b(T) − ξ_b^to‖ after the closed-loop replay [SI].
    max_violation : float
        Largest constraint violation of the returned solution.
    perturbed_landing_errors : ndarray (10,)
        Landing errors of the gains from the perturbed starts of
        :data:`GAIN_CHECK_PERTURBATIONS`, inputs clipped [SI].
    tolerated_speed_error_mps : float
        Largest ẋ perturbation of that set from which the gains still land within the
        landing tolerance, both signs [m/s].
    """

    name: str
    paper_id: str
    from_trim: str
    to_trim: str
    success: bool
    status: str
    message: str
    iterations: int
    homotopy_steps: int
    wall_time: float
    t: np.ndarray
    state: np.ndarray
    input: np.ndarray
    input_rate: np.ndarray
    displacement: np.ndarray
    alpha_max: float
    feedback_gain: np.ndarray
    landing_error: float
    max_violation: float
    perturbed_landing_errors: np.ndarray
    tolerated_speed_error_mps: float

    def to_json(self) -> dict[str, Any]:
        """What ``mplib maneuvers --json`` prints for this maneuver, with the paper's Table II
        values (``paper``) where it has the maneuver."""
        d = {"name": self.name, "paper_id": self.paper_id, "from": self.from_trim,
             "to": self.to_trim, "success": self.success, "status": self.status,
             "message": self.message, "iterations": self.iterations,
             "homotopy_steps": self.homotopy_steps, "solve_s": self.wall_time,
             "duration": self.t[-1], "displacement": self.displacement,
             "alpha_max": self.alpha_max, "landing_error": self.landing_error,
             "max_violation": self.max_violation}
        ref = TABLE_II.get(self.paper_id)
        if ref is not None:
            d["paper"] = {"displacement": ref[3], "duration": ref[4]}
        return jsonable(d)


class ManeuverOptimizer:
    """Builds and solves the maneuver OCPs of one model.

    Parameters
    ----------
    model : VehicleModel
    config : ManeuversConfig
        Objective, feedback and solver settings (the maneuver list is not used here).
    """

    def __init__(self, model: VehicleModel, config: ManeuversConfig) -> None:
        self.model = model
        self.config = config
        x = ca.SX.sym("x", 8)
        w = ca.SX.sym("w", 2)
        self._f_aug = ca.Function("f_aug", [x, w], [ca.vertcat(model.f(x[:6], x[6:]), w)])
        xb = ca.SX.sym("xb", 3)
        u = ca.SX.sym("u", 2)
        alpha = model.tire_info(xb, u)[0]
        self._alpha = ca.Function("alpha", [xb, u], [alpha])

    def _rk4_aug(self, h: float) -> ca.Function:
        x = ca.SX.sym("x", 8)
        w = ca.SX.sym("w", 2)
        f = self._f_aug
        k1 = f(x, w)
        k2 = f(x + h / 2 * k1, w)
        k3 = f(x + h / 2 * k2, w)
        k4 = f(x + h * k3, w)
        return ca.Function("rk4_aug", [x, w], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])

    def _initial_guess(self, a: Trim, b: Trim, n: int, h: float) -> np.ndarray:
        s = np.linspace(0.0, 1.0, n + 1)[:, None]
        body = (1 - s) * np.r_[a.body_state, a.input] + s * np.r_[b.body_state, b.input]
        pose = np.zeros((n + 1, 3))
        for k in range(n):
            vx, vy, r = body[k, :3]
            psi = pose[k, 2]
            c, sn = math.cos(psi), math.sin(psi)
            pose[k + 1] = pose[k] + h * np.array([vx * c - vy * sn, vx * sn + vy * c, r])
        rates = np.tile((b.input - a.input) / (n * h), (n, 1))
        return np.concatenate([np.c_[pose, body].ravel(), rates.ravel()])

    def solve(self, spec: ManeuverSpec, a: Trim, b: Trim, *,
              max_utilisation: float | Sequence[float] | None = None,
              end_pose: Sequence[float] | np.ndarray | None = None) -> ManeuverResult:
        """Solve one maneuver from trim ``a`` to trim ``b``; never raises on solver failure.

        ``end_pose`` = [X m, Y m, ψ rad], if given, adds the final pose (in the start pose's
        frame) to the terminal constraints (e.g. to end on a planner's lattice).

        ``max_utilisation`` [-], if given (one bound, or one per wheel in :data:`WHEELS`
        order; ``inf`` leaves a wheel free), constrains the tires' utilisation ‖F‖/(μ·D(Fz))
        (:attr:`~mplib.vehicle.model.VehicleModel.tire_info`) at every sample (as its
        square, which is smooth where a tire makes no force).
        """
        t0 = time.perf_counter()
        cfg, lim = self.config, self.model.params.limits
        n = max(2, round(spec.duration / cfg.solver.dt))
        h = spec.duration / n
        # MX with mapped SX kernels: the NLP graph stays small and builds in milliseconds.
        X = ca.MX.sym("X", 8, n + 1)
        W = ca.MX.sym("W", 2, n)
        soft = ca.MX.sym("soft")  # 0: exact terminal constraint; > 0: penalty weight
        x0 = np.r_[0.0, 0.0, 0.0, a.body_state, a.input]
        terminal = X[3:8, -1] - np.r_[b.body_state, b.input]
        if spec.lateral_offset is not None:
            terminal = ca.vertcat(terminal, X[1, -1] - spec.lateral_offset, X[2, -1])
        if end_pose is not None:
            terminal = ca.vertcat(terminal, X[:3, -1] - np.asarray(end_pose, dtype=float))
        step = self._rk4_aug(h).map(n)
        dyn = ca.vec(X[:, 1:] - step(X[:, :-1], W))
        alpha_sq = ca.sum1(self._alpha.map(n + 1)(X[3:6, :], X[6:8, :]) ** 2)
        vx_ref = np.linspace(a.body_state[0], b.body_state[0], n + 1)
        ob = cfg.objective
        J = h * (ob.steer_rate * ca.sumsqr(W[0, :]) + ob.slip_rate * ca.sumsqr(W[1, :])
                 + ob.slip_angle * ca.sum2(alpha_sq)
                 + ob.speed * ca.sumsqr(X[3, :] - vx_ref[None, :]))
        J += soft * ca.sumsqr(terminal)
        g = ca.vertcat(dyn, X[:, 0] - x0, terminal)
        n_util = 0
        if max_utilisation is not None:
            util_sq = ca.vec(self.model.utilisation_squared.map(n + 1)(X[3:6, :], X[6:8, :]))
            n_util = util_sq.shape[0]
            g = ca.vertcat(g, util_sq)
        z = ca.vertcat(ca.vec(X), ca.vec(W))
        nlp: dict[str, Any] = {"x": z, "f": J, "g": g, "p": soft}  # MX: the stub wants SX
        opts: dict[str, Any] = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": cfg.solver.tol, "ipopt.max_iter": cfg.solver.max_iter,
                "ipopt.max_wall_time": cfg.solver.time_limit}
        solver = ca.nlpsol(f"maneuver_{spec.name}", "ipopt", nlp, opts)
        big = np.inf
        lbx = np.concatenate([
            np.tile([-big] * 6 + [-lim.max_steer_rad, lim.min_rear_slip], n + 1),
            np.tile([-lim.max_steer_rate_radps, -lim.max_rear_slip_rate_ps], n)])
        ubx = np.concatenate([
            np.tile([big] * 6 + [lim.max_steer_rad, lim.max_rear_slip], n + 1),
            np.tile([lim.max_steer_rate_radps, lim.max_rear_slip_rate_ps], n)])
        n_term = terminal.shape[0]
        n_eq = g.shape[0] - n_util - n_term
        util_lo = -big * np.ones(n_util)
        util_hi = np.tile(np.broadcast_to(np.square(max_utilisation or 0.0), 4), n_util // 4)
        lbg_exact = np.r_[np.zeros(n_eq + n_term), util_lo]
        ubg_exact = np.r_[np.zeros(n_eq + n_term), util_hi]
        # penalised solves leave the terminal rows free
        lbg_soft = np.r_[np.zeros(n_eq), -big * np.ones(n_term), util_lo]
        ubg_soft = np.r_[np.zeros(n_eq), big * np.ones(n_term), util_hi]
        guess = np.clip(self._initial_guess(a, b, n, h), lbx, ubx)

        def run(x_init, weight, exact):
            lbg, ubg = (lbg_exact, ubg_exact) if exact else (lbg_soft, ubg_soft)
            r = solver(x0=x_init, p=weight, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            stats = solver.stats()
            # IPOPT may catch Ctrl-C and return a failed solve: never fall back past it
            if stats["return_status"] == "User_Requested_Stop":
                raise KeyboardInterrupt
            interrupts.check()
            return np.asarray(r["x"]).ravel(), stats

        sol, stats = run(guess, 0.0, True)
        iterations, homotopy = stats["iter_count"], 0
        if not stats["success"]:
            warm = guess
            for weight in cfg.solver.homotopy_weights:
                warm, st = run(warm, weight, False)
                iterations += st["iter_count"]
                homotopy += 1
            sol, stats = run(warm, 0.0, True)
            iterations += stats["iter_count"]
        g_val = np.asarray(ca.Function("g", [z], [g])(sol)).ravel()
        violation = np.maximum(np.maximum(lbg_exact - g_val, g_val - ubg_exact), 0.0)
        bound_violation = np.maximum(np.maximum(lbx - sol, sol - ubx), 0.0)
        max_violation = float(max(violation.max(), bound_violation.max()))
        states = sol[: 8 * (n + 1)].reshape(n + 1, 8)
        rates = sol[8 * (n + 1):].reshape(n, 2)
        t = np.linspace(0.0, spec.duration, n + 1)
        state, inp = states[:, :6], states[:, 6:]
        alpha = np.asarray(self._alpha.map(n + 1)(state[:, 3:6].T, inp.T))
        gain = self.tvlqr(state, inp, h)
        landing = self.replay(state, inp, gain, h, cfg.solver.replay_substeps)
        landing_error = float(np.linalg.norm(landing[-1, 3:6] - b.body_state))
        perturbed, tolerated = self.gain_check(state, inp, gain, h, b.body_state)
        converged = bool(stats["success"])
        ok = converged and landing_error <= cfg.solver.landing_tolerance
        if ok:
            message = "converged" + (f" after {homotopy} homotopy steps" if homotopy else "")
        elif converged:
            message = (f"closed-loop replay landed {landing_error:.3g} from {b.name!r} "
                       f"(tolerance {cfg.solver.landing_tolerance})")
        else:
            message = _violation_report(violation, n, n_term, spec.duration)
        return ManeuverResult(
            name=spec.name, paper_id=spec.paper_id, from_trim=a.name, to_trim=b.name,
            success=ok, status=str(stats["return_status"]), message=message,
            iterations=int(iterations), homotopy_steps=homotopy,
            wall_time=time.perf_counter() - t0, t=t, state=state, input=inp, input_rate=rates,
            displacement=state[-1, :3].copy(), alpha_max=float(np.max(np.abs(alpha[:2]))),
            feedback_gain=gain, landing_error=landing_error, max_violation=max_violation,
            perturbed_landing_errors=perturbed, tolerated_speed_error_mps=tolerated,
        )

    def tvlqr(self, state: np.ndarray, inp: np.ndarray, h: float) -> np.ndarray:
        """Time-varying discrete LQR gains along a trajectory, (N, 2, 6).

        The step map is the model's RK4 over ``h`` with the input held; its exact
        Jacobians come from CasADi. The terminal cost solves the discrete Riccati
        equation at the final sample (the q_to trim) when it is stabilisable, else 10·Q.
        """
        fb = self.config.feedback
        Q, R = np.diag(fb.Q), np.diag(fb.R)
        step = self.model.rk4(h)
        xs, us = ca.SX.sym("x", 6), ca.SX.sym("u", 2)
        xn = step(xs, us)
        lin = ca.Function("lin", [xs, us], [ca.jacobian(xn, xs), ca.jacobian(xn, us)])
        n = state.shape[0]
        A_all, B_all = lin.map(n)(state.T, inp.T)
        A_all = np.asarray(A_all).reshape(6, n, 6).transpose(1, 0, 2)
        B_all = np.asarray(B_all).reshape(6, n, 2).transpose(1, 0, 2)
        try:
            P = scipy.linalg.solve_discrete_are(A_all[-1], B_all[-1], Q, R)
        except (np.linalg.LinAlgError, ValueError):
            P = 10.0 * Q
        K = np.zeros((n, 2, 6))
        K[-1] = np.linalg.solve(R + B_all[-1].T @ P @ B_all[-1], B_all[-1].T @ P @ A_all[-1])
        for k in range(n - 2, -1, -1):
            A, B = A_all[k], B_all[k]
            K[k] = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
            P = Q + A.T @ P @ (A - B @ K[k])
            P = 0.5 * (P + P.T)
        return K

    def replay(self, state: np.ndarray, inp: np.ndarray, gain: np.ndarray, h: float,
               substeps: int, starts: np.ndarray | None = None,
               bounds: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Closed-loop forward simulation of a stored maneuver on the model.

        On each interval the input is the stored input (linear in time) plus the feedback
        −K_k·(ξ − ξ_ref,k) computed at the start of the interval and held, clipped to
        ``bounds`` = (lower, upper) if given; RK4 with ``substeps`` steps per interval.
        Starts exactly at ``state[0]`` and returns the states at the sample times, (N, 6);
        with ``starts`` (M, 6), from each of them at once, (N, M, 6).
        """
        x = (state[:1] if starts is None else np.asarray(starts, float)).T.copy()  # (6, M)
        step = self.model.rk4(h / substeps).map(x.shape[1])
        out = [x.T.copy()]
        for k in range(state.shape[0] - 1):
            du = -gain[k] @ (x - state[k][:, None])  # (2, M)
            for j in range(substeps):
                s = (j + 0.5) / substeps
                u = ((1 - s) * inp[k] + s * inp[k + 1])[:, None] + du
                if bounds is not None:
                    u = np.clip(u, bounds[0][:, None], bounds[1][:, None])
                x = np.asarray(step(x, u))
            out.append(x.T.copy())
        sim = np.array(out)
        return sim[:, 0] if starts is None else sim

    def gain_check(self, state: np.ndarray, inp: np.ndarray, gain: np.ndarray, h: float,
                   target: np.ndarray) -> tuple[np.ndarray, float]:
        """What the TVLQR gains do from perturbed starts (:data:`GAIN_CHECK_PERTURBATIONS`),
        with the inputs clipped to the vehicle's bounds on δ_f and σ_r.

        Returns the landing errors ‖ξ_b(T) − ξ_b^to‖, one per perturbation [SI], and the
        largest ẋ perturbation of the set up to which every one (both signs) lands within
        the landing tolerance [m/s] (0 if not even the smallest does).
        """
        lim = self.model.params.limits
        bounds = (np.array([-lim.max_steer_rad, lim.min_rear_slip]),
                  np.array([lim.max_steer_rad, lim.max_rear_slip]))
        starts = np.tile(state[0], (len(GAIN_CHECK_PERTURBATIONS), 1))
        for row, (_, index, delta) in enumerate(GAIN_CHECK_PERTURBATIONS):
            starts[row, index] += delta
        final = self.replay(state, inp, gain, h, self.config.solver.replay_substeps, starts,
                            bounds)[-1]
        errors = np.linalg.norm(final[:, 3:6] - target, axis=1)
        tolerance = self.config.solver.landing_tolerance
        speeds = [(abs(d), e) for (what, _, d), e in zip(GAIN_CHECK_PERTURBATIONS, errors,
                                                          strict=True) if what == "vx"]
        missed = min((d for d, e in speeds if e > tolerance), default=np.inf)
        return errors, max((d for d, _ in speeds if d < missed), default=0.0)


GAIN_CHECK_PERTURBATIONS = tuple([("vx", 3, d) for d in (-0.5, -0.3, -0.1, 0.1, 0.3, 0.5)]
                                 + [("vy", 4, d) for d in (-0.2, 0.2)]
                                 + [("yaw_rate", 5, d) for d in (-0.05, 0.05)])
"""The perturbation set of :meth:`ManeuverOptimizer.gain_check`: (state, index into ξ_b of
[X, Y, ψ, ẋ, ẏ, ψ̇], perturbation added to the start [m/s or rad/s]); stored with each
maneuver's results (docs/library-format.md)."""


WHEELS = ("fl", "fr", "rl", "rr")
"""Wheel order of the per-wheel quantities (``tire_info``)."""


def _violation_report(violation: np.ndarray, n: int, n_term: int, duration: float) -> str:
    """The three worst constraint rows, named (dynamics at t, initial, terminal, the
    utilisation of a wheel at t)."""
    names = []
    for idx in np.argsort(violation)[::-1][:3]:
        if idx < 8 * n:
            k, comp = divmod(int(idx), 8)
            label = f"dynamics[{comp}] at t={k * duration / n:.2f}s"
        elif idx < 8 * n + 8:
            label = f"initial[{idx - 8 * n}]"
        elif idx < 8 * n + 8 + n_term:
            label = f"terminal[{idx - 8 * n - 8}]"
        else:
            k, wheel = divmod(int(idx) - 8 * n - 8 - n_term, 4)
            label = f"utilisation[{WHEELS[wheel]}] at t={k * duration / n:.2f}s"
        names.append(f"{label}={violation[idx]:.2g}")
    return "worst constraint violations: " + ", ".join(names)


def front_lateral_coefficient(model: VehicleModel, speeds: list[float],
                              steer_max: float | None = None) -> float:
    """k of eq. 10: front-axle lateral force available at the start of a turn, / (μ·m·g).

    At ẏ = 0 and ψ̇ = 0 only the front tires make lateral force. For each speed the steer
    is swept over [0, δ_max] and the largest body-frame front lateral force taken; k is the
    smallest over the speeds (conservative), as a fraction of μ·m·g.
    """
    steer_max = model.params.limits.max_steer_rad if steer_max is None else steer_max
    xb, u = ca.SX.sym("xb", 3), ca.SX.sym("u", 2)
    info = model.tire_info(xb, u)
    fy_body = info[4] * ca.cos(u[0])  # front wheels: Fx = 0 (free rolling)
    f = ca.Function("front_fy", [xb, u], [fy_body[0] + fy_body[1]])
    steer = np.linspace(0.0, steer_max, 2001)
    best = []
    for v in speeds:
        vals = np.asarray(f.map(steer.size)(np.tile([[v], [0.0], [0.0]], steer.size),
                                            np.vstack([steer, np.zeros_like(steer)]))).ravel()
        best.append(vals.max())
    p = model.params
    return float(min(best) / (model.mu * p.mass_kg * 9.81))


def clothoid_data(model: VehicleModel, cb: ClothoidBounds) -> dict:
    """``{"attrs", "datasets"}`` of a library's ``/clothoid`` group: the eq. 10 coefficient k,
    the (a, L) grid and the steady-turn front slip table (see docs/library-format.md)."""
    k = front_lateral_coefficient(model, cb.sample_speeds)
    lateral_accels = np.linspace(0.0, model.mu * 9.81, 41)
    alpha_table = steady_front_slip_table(model, np.asarray(cb.sample_speeds), lateral_accels)
    return {
        "attrs": {"k_lateral": k, "a_min": cb.a_min, "a_max": cb.a_max, "L_min": cb.L_min,
                  "L_max": cb.L_max, "symbol": "k of eq. 10: 2a²L ≤ k·μ·g/ẋ²",
                  "units": "a: 1/m; L: m; k: -"},
        "datasets": {"a_grid": np.linspace(cb.a_min, cb.a_max, cb.n_a),
                     "L_grid": np.linspace(cb.L_min, cb.L_max, cb.n_L),
                     "k_sample_speeds": np.asarray(cb.sample_speeds, float),
                     "alpha_lateral_accels": lateral_accels,
                     "alpha_front": alpha_table},
    }


def check_endpoints(spec: ManeuverSpec, trims: dict[str, Trim]) -> None:
    """Refuse a maneuver whose trims are not in the library (naming both)."""
    for role, name in (("from", spec.from_trim), ("to", spec.to_trim)):
        if name not in trims:
            raise ConfigError(
                f"maneuver {spec.name!r}: {role} trim {name!r} is not in the library "
                f"(it has: {', '.join(trims) or 'no trims'})"
            )
