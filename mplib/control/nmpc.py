"""Nonlinear MPC path follower (paper Sec. VI, eq. 14–18).

The prediction model is eq. 3 (the one CasADi definition, ideal slip control), discretised
by RK4 at the control period. Decision variables are the input increments
Δu_k = u_k − u_{k−1} over the control horizon H_u; after H_u the input is held (eq. 16).
Cost (eq. 17), summed over the prediction horizon H_p:

    ‖η_k − η_plan,k‖²_Q + ‖u_k − u_ff,k‖²_R + ‖Δu_k‖²_S

with η = [ẋ, ψ̇, ẏ, e_lat, e_ψ]: the paper's [ẋ, ψ̇, ẏ, Y] with the lateral position taken in
the path-aligned frame of the planned pose (e_lat = the offset normal to the planned heading)
and a heading error sin(ψ − ψ_plan) added — global Y stops meaning "lateral" once the plan
turns a corner. R penalises the deviation from the planner's feed-forward inputs rather than
the inputs themselves (a drift needs σ_r = 0.1, which ‖u‖_R would fight). Constraints: input
bounds (eq. 15d) as linear inequalities on the cumulated increments, rate bounds (eq. 15e)
as bounds on the increments. There are no state constraints, so the QP is always feasible
and needs no slacks.

Solvers (``MPCConfig.solver``):

* ``rti`` (default): one Gauss–Newton SQP iteration per step from the shifted previous
  solution (real-time iteration). ``linearisation: stages`` (default) builds the QP from the
  6 × 8 RK4 sensitivity of each stage, evaluated for all stages in one mapped call and
  condensed in one small function; ``linearisation: horizon`` differentiates the whole
  single-shooting residual (one large expression), the reference — both give the same QP to
  rounding. The condensed QP (2·H_u variables) is solved by a dense active-set solver
  shipped in the CasADi wheel (DAQP by default). The first iteration of a step (feed-forward
  increments, the better warm start, its linearisation, bounds and QP) is one CasADi call
  through fixed numpy buffers, so it costs 0.1 µs of Python instead of ≈ 30 µs a call.
  ``codegen: true`` runs the linearisation as generated C, compiled once per vehicle and
  configuration into a cache folder (:func:`compiled`), with the CasADi VM as the fallback.
* ``ipopt``: the same NLP iterated to convergence by IPOPT, warm-started — the reference
  for side-by-side checks.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from mplib.control.settings import MPCSettings as MPCConfig
from mplib.jsonable import jsonable
from mplib.vehicle.model import VehicleModel

QP_BOUND_TOLERANCE = 2e-3
"""How far past its bounds a QP solution may lie before the step counts as failed."""

REF_NAMES = ("vx", "yaw_rate", "vy", "X", "Y", "psi")
"""Rows of the reference handed to :meth:`NMPC.step` (the plan sampled at the horizon)."""


@dataclass
class MPCStep:
    """Result of one MPC step (cf. ``scipy.optimize.OptimizeResult``).

    Attributes
    ----------
    u : ndarray (2,)
        Input to apply [δ_f rad, σ_r -].
    success : bool
    status : str
    message : str
    iterations : int
        SQP iterations, one QP each (``rti``), or IPOPT iterations (``ipopt``).
    wall_time : float
        [s].
    cost : float
        Objective at the last linearisation point (``rti``) or the solution (``ipopt``).
    predicted : ndarray (H_p + 1, 6)
        Predicted states at the last linearisation point.
    fallback : bool
        The solver failed and the shifted previous solution was applied.
    """

    u: np.ndarray
    success: bool
    status: str
    message: str
    iterations: int
    wall_time: float
    cost: float
    predicted: np.ndarray
    fallback: bool

    def to_json(self) -> dict[str, Any]:
        """Every field as plain JSON data (arrays as lists; :func:`mplib.jsonable.jsonable`)."""
        return jsonable(self)


class NMPC:
    """The path follower for one vehicle model.

    Parameters
    ----------
    model : VehicleModel
        Prediction model (the planner's library vehicle and μ).
    config : MPCConfig
    """

    def __init__(self, model: VehicleModel, config: MPCConfig | None = None) -> None:
        self.model = model
        self.cfg = cfg = config or MPCConfig()
        lim = model.params.limits
        self.u_min = np.array([-lim.max_steer_rad, lim.min_rear_slip])
        self.u_max = np.array([lim.max_steer_rad, lim.max_rear_slip])
        self.du_max = np.array([lim.max_steer_rate_radps, lim.max_rear_slip_rate_ps]) * cfg.dt
        Hu = cfg.control_horizon
        self._nd = 2 * Hu
        self._du_all = np.tile(self.du_max, Hu)
        step = model.rk4(cfg.dt, cfg.substeps)
        self._prep, self._lin = _linearisations(step, cfg)
        if cfg.codegen:
            (self._prep, self._lin), self.codegen_note = compiled((self._prep, self._lin))
        else:
            self.codegen_note = "CasADi VM (codegen off)"
        # input bounds on cumulated increments: A·(dU + d) within [u_min, u_max] − u_prev
        A = np.kron(np.tril(np.ones((Hu, Hu))), np.eye(2))
        self._A = A
        H_sp = ca.Sparsity.dense(self._nd, self._nd)
        self._qp = ca.conic("mpc_qp", cfg.qp_solver, {"h": H_sp, "a": ca.DM(A).sparsity()},
                            {"error_on_fail": False, "print_problem": False}
                            | ({"verbose": False} if cfg.qp_solver != "daqp" else {}))
        if cfg.solver == "ipopt":
            h = _horizon(step, cfg)
            nlp = {"x": h.z, "p": h.params, "f": 0.5 * ca.sumsqr(h.res),
                   "g": ca.mtimes(ca.DM(A), h.z)}
            self._nlp = ca.nlpsol("mpc_nlp", "ipopt", nlp, {
                "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": 1e-8, "ipopt.warm_start_init_point": "yes"})
        self._prep_call, self._lin_call = _Buffered(self._prep), _Buffered(self._lin)
        self._qp_call = _Buffered(self._qp)
        self._qp_call.inputs[2][:] = A.ravel(order="F")
        self._step_call = _Buffered(self._first_iteration())
        self._z = np.zeros(self._nd)
        self._lam: tuple[np.ndarray, np.ndarray] | None = None
        self.u_prev: np.ndarray | None = None

    def reset(self, u_prev: np.ndarray) -> None:
        """Start from rest at input ``u_prev`` (no previous solution)."""
        self._z = np.zeros(self._nd)
        self._lam = None
        self.u_prev = np.asarray(u_prev, float).copy()

    def _params(self, x0, ref, uff, out: np.ndarray | None = None) -> np.ndarray:
        """[x0, u_prev, vec(ref), vec(uff)] (into ``out`` when given)."""
        out = np.empty(self._prep.nnz_in(2)) if out is None else out
        Hp = self.cfg.horizon
        out[:6] = x0
        out[6:8] = self.u_prev
        out[8:8 + 6 * Hp] = np.asarray(ref, float).ravel(order="F")
        out[8 + 6 * Hp:] = np.asarray(uff, float).ravel(order="F")
        return out

    def _feed_forward(self, uff: np.ndarray) -> np.ndarray:
        """Increments that follow the plan's feed-forward from the previous input (rate-clipped).

        On the nominal model they are the optimum; after a disturbance the shifted previous
        solution carries the correction. The prediction model picks the cheaper of the two
        as the warm start (inside ``mpc_prep``).
        """
        Hu = self.cfg.control_horizon
        ff = np.asarray(uff, float)[:, :Hu].copy()
        ff[:, 1:] -= uff[:, :Hu - 1]
        ff[:, 0] -= self.u_prev
        return np.clip(ff.T.ravel(), -self._du_all, self._du_all)

    def _first_iteration(self) -> ca.Function:
        """``mpc_step(z_shift, x0, u_prev, vec(ref), vec(uff)) -> (z, d, worst, data, cost,
        X)``: the feed-forward increments, the better warm start z and its Gauss–Newton data
        (``mpc_prep``), the bounds and the QP's step d — the whole first iteration in one
        call. ``worst`` is d's largest bound violation, ``data`` the sum of the QP's H and g
        (not finite when they are not)."""
        Hp, Hu = self.cfg.horizon, self.cfg.control_horizon
        zs, x0, up = ca.MX.sym("z_shift", self._nd), ca.MX.sym("x0", 6), ca.MX.sym("u_prev", 2)
        ref, uff = ca.MX.sym("ref", 6 * Hp), ca.MX.sym("uff", 2 * Hp)
        U = ca.reshape(uff, 2, Hp)[:, :Hu]
        du = ca.DM(self._du_all)
        z_ff = ca.fmin(ca.fmax(ca.vec(U - ca.horzcat(up, U[:, :Hu - 1])), -du), du)
        z, H, g, cost, X = self._prep(zs, z_ff, ca.vertcat(x0, up, ref, uff))
        A = ca.DM(self._A)
        cum = ca.mtimes(A, z)
        lba = ca.repmat(ca.DM(self.u_min) - up, Hu, 1) - cum
        uba = ca.repmat(ca.DM(self.u_max) - up, Hu, 1) - cum
        lbx, ubx = -du - z, du - z
        d = self._qp(h=H, g=g, a=A, lba=lba, uba=uba, lbx=lbx, ubx=ubx)["x"]
        Ad = ca.mtimes(A, d)
        worst = ca.mmax(ca.vertcat(lbx - d, d - ubx, lba - Ad, Ad - uba))
        data = ca.sum1(ca.sum2(H)) + ca.sum1(g)
        return ca.Function("mpc_step", [zs, x0, up, ref, uff], [z, d, worst, data, cost, X])

    def _bounds(self, z: np.ndarray):
        Hu = self.cfg.control_horizon
        cum = (self._A @ z).reshape(Hu, 2)  # no np.tile: it costs more than the QP's maths
        du = self._du_all
        return (((self.u_min - self.u_prev) - cum).ravel(),
                ((self.u_max - self.u_prev) - cum).ravel(), -du - z, du - z)

    def _qp_step(self, H: np.ndarray, g: np.ndarray, z: np.ndarray
                 ) -> tuple[np.ndarray | None, str]:
        """The QP's step from z, or None when it failed: non-finite data or a result off
        its bounds (the buffered call keeps no solver statistics, so the solution is
        checked instead)."""
        qp = self._qp_call
        bounds = self._bounds(z)
        for i, a in enumerate((H, g, None, *bounds)):
            if a is not None:
                qp.inputs[i][:] = a
        if not (np.isfinite(H).all() and np.isfinite(g).all()):
            return None, "non-finite QP data"
        d = qp()[0].copy()
        lba, uba, lbx, ubx = bounds
        # garbage, not rounding: the first-order solvers (osqp) stop 1e-3 off their bounds
        Ad = self._A @ d
        worst = max((lbx - d).max(), (d - ubx).max(), (lba - Ad).max(), (Ad - uba).max())
        if not worst <= QP_BOUND_TOLERANCE:  # also when NaN
            return None, "QP solution off its bounds"
        return d, "solved"

    def step(self, x0: np.ndarray, ref: np.ndarray, uff: np.ndarray) -> MPCStep:
        """One control step from the measured state.

        Parameters
        ----------
        x0 : array (6,)
            Measured state [X, Y, ψ, ẋ, ẏ, ψ̇].
        ref : array (6, H_p)
            The plan at the horizon's sample times k = 1..H_p: rows ``REF_NAMES``
            (ẋ, ψ̇, ẏ, X, Y, ψ).
        uff : array (2, H_p)
            Feed-forward inputs of the plan at k = 0..H_p − 1.
        """
        t0 = time.perf_counter()
        if self.u_prev is None:
            self.reset(uff[:, 0])
        u_prev = self.u_prev
        assert u_prev is not None  # reset() sets it
        fallback, iterations, status = False, 0, "unknown"
        d: np.ndarray | None
        if self.cfg.solver == "rti":
            first = self._step_call
            for buffer, value in zip(first.inputs, (self._z, x0, u_prev, ref, uff),
                                     strict=True):
                buffer[:] = np.asarray(value, float).ravel(order="F")
            z, d_first, worst, data, cost, X = first()
            z = z.copy()
            p = None
            success, planned = True, self.cfg.iterations
            while iterations < planned:
                if iterations:
                    lin = self._lin_call
                    lin.inputs[0][:] = z
                    if p is None:
                        p = self._params(x0, ref, uff, out=lin.inputs[1])
                    H, g, cost, X = lin()
                    d, status = self._qp_step(H, g, z)
                elif not np.isfinite(data[0]):
                    d, status = None, "non-finite QP data"
                elif not worst[0] <= QP_BOUND_TOLERANCE:  # also when NaN
                    d, status = None, "QP solution off its bounds"
                else:
                    d, status = d_first.copy(), "solved"
                iterations += 1
                if d is None:
                    success = False
                    break
                z = z + d
                # one more when the last step was large: the linearisation it came from
                # was far from the new point (bounded: at most one extra per step)
                if (iterations == planned == self.cfg.iterations
                        and np.max(np.abs(d) / self._du_all) > self.cfg.extra_iteration_above):
                    planned += 1
            z_new = z if success else None
        else:
            prep = self._prep_call
            prep.inputs[0][:] = self._z
            prep.inputs[1][:] = self._feed_forward(uff)
            p = self._params(x0, ref, uff, out=prep.inputs[2])
            z, _, _, cost, X = prep()
            z = z.copy()
            kw: dict[str, np.ndarray] = ({} if self._lam is None else
                                         {"lam_x0": self._lam[0], "lam_g0": self._lam[1]})
            lba, uba, lbx, ubx = self._bounds(np.zeros_like(z))
            sol = self._nlp(x0=z, p=p, lbx=lbx, ubx=ubx, lbg=lba, ubg=uba, **kw)
            stats = self._nlp.stats()
            success = bool(stats["success"])
            status = str(stats["return_status"])
            iterations = int(stats["iter_count"])
            z_new = np.asarray(sol["x"]).ravel() if success else None
            if success:
                self._lam = (np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
        if z_new is None:
            fallback = True
            z_new = self._z  # the shifted previous solution
        u0 = u_prev + z_new[:2]
        u0 = np.clip(u0, self.u_min, self.u_max)
        # shift for the next step: the applied increment leaves, a zero increment enters
        self._z = np.concatenate([z_new[2:], (0.0, 0.0)])
        self.u_prev = u0.copy()
        return MPCStep(u=u0, success=not fallback, status=status,
                       message="fallback: applied the shifted previous solution" if fallback
                       else "ok", iterations=iterations, wall_time=time.perf_counter() - t0,
                       cost=float(cost[0]),
                       predicted=X.reshape(self.cfg.horizon + 1, 6, order="F").copy(),
                       fallback=fallback)


def _inputs(dU, u_prev, Hp: int):
    """Inputs (2, H_p) from increments (2, H_u): cumulated from u_prev, held after H_u."""
    Hu = dU.shape[1]
    U = ca.cumsum(dU, 1) + ca.repmat(u_prev, 1, Hu)
    return ca.horzcat(U, ca.repmat(U[:, -1], 1, Hp - Hu))


def _stage_residual(x, u, r, uff, cfg: MPCConfig):
    """Weighted residuals of eq. 17 at one stage: η of the state reached (rows REF_NAMES
    of the reference) and the input's deviation from the feed-forward."""
    sq = np.sqrt
    c, s = ca.cos(r[5]), ca.sin(r[5])
    e_lat = -s * (x[0] - r[3]) + c * (x[1] - r[4])
    eta = ca.vertcat(x[3] - r[0], x[5] - r[1], x[4] - r[2], e_lat, ca.sin(x[2] - r[5]))
    return ca.vertcat(sq(np.array(cfg.Q)) * eta, sq(np.array(cfg.R)) * (u - uff))


@dataclass
class _Horizon:
    """The NLP's symbols and its residuals with the states eliminated by simulating from x0
    (single shooting)."""

    z: ca.SX        # vec(ΔU) (2·H_u,)
    params: ca.SX   # [x0, u_prev, vec(ref), vec(uff)]
    ref: ca.SX      # (6, H_p)
    uff: ca.SX      # (2, H_p)
    U: ca.SX        # inputs (2, H_p)
    X: ca.SX        # states x_0..x_H_p (6, H_p + 1)
    res: ca.SX      # stacked residuals


def _horizon(step: ca.Function, cfg: MPCConfig) -> _Horizon:
    Hp, Hu = cfg.horizon, cfg.control_horizon
    dU = ca.SX.sym("dU", 2, Hu)
    x0, u_prev = ca.SX.sym("x0", 6), ca.SX.sym("u_prev", 2)
    ref, uff = ca.SX.sym("ref", 6, Hp), ca.SX.sym("uff", 2, Hp)
    U = _inputs(dU, u_prev, Hp)
    x, res, xs = x0, [], [x0]
    for k in range(Hp):
        x = step(x, U[:, k])
        xs.append(x)
        res.append(_stage_residual(x, U[:, k], ref[:, k], uff[:, k], cfg))
    res.append(ca.vec(np.sqrt(np.array(cfg.S))[:, None] * dU))
    return _Horizon(ca.vec(dU), ca.vertcat(x0, u_prev, ca.vec(ref), ca.vec(uff)), ref, uff,
                    U, ca.horzcat(*xs), ca.vertcat(*res))


def _warm_start_prep(sim: ca.Function, gauss_newton, nz: int, n_params: int) -> ca.Function:
    """``mpc_prep(z_shift, z_ff, p)``: of the shifted previous solution and the plan's
    feed-forward, the one that predicts the lower cost, and the Gauss–Newton data there —
    one call per step. ``sim(z, p) -> (X, U, res)``; ``gauss_newton(z, X, U, res, p)``."""
    zs, zf, p = ca.MX.sym("z_shift", nz), ca.MX.sym("z_ff", nz), ca.MX.sym("p", n_params)
    a, b = sim(zs, p), sim(zf, p)
    pick = ca.sumsqr(a[2]) <= ca.sumsqr(b[2])
    chosen = [ca.if_else(pick, u, v) for u, v in zip(a, b, strict=True)]
    z0 = ca.if_else(pick, zs, zf)
    return ca.Function("mpc_prep", [zs, zf, p],
                       [z0, *map(ca.densify, gauss_newton(z0, *chosen, p))])


def _linearisations(step: ca.Function, cfg: MPCConfig) -> tuple[ca.Function, ca.Function]:
    """``mpc_prep`` (see :func:`_warm_start_prep`) and ``mpc_lin(z, p) -> (H, g, cost, X)``,
    the Gauss–Newton Hessian and gradient of the residuals at z, for
    ``cfg.linearisation``:

    ``horizon`` (the reference)
        The exact Jacobian of the single-shooting residuals: one expression differentiated
        through the whole horizon.
    ``stages``
        The horizon is simulated (x_{k+1} = Φ(x_k, u_k)); the 6 × 8 sensitivity
        [A_k B_k] of one RK4 step is evaluated at all stages in one mapped call, and the
        condensing G_{k+1} = A_k G_k + B_k ∂u_k/∂z (G = ∂x/∂z, G_0 = 0) with the Hessian
        JᵀJ and gradient Jᵀr is one small function of them. The trajectory is simulated, so
        it has no gaps and the QP is the reference's to rounding; but no expression spans
        the horizon, and each piece generates as C in seconds.
    """
    h = _horizon(step, cfg)
    Hp, nz, n_params = cfg.horizon, h.z.shape[0], h.params.shape[0]
    sim = ca.Function("mpc_sim", [h.z, h.params], [h.X, h.U, h.res])
    if cfg.linearisation == "horizon":
        Jr = ca.jacobian(h.res, h.z)
        lin = ca.Function("mpc_lin", [h.z, h.params], [ca.densify(e) for e in (
            Jr.T @ Jr, Jr.T @ h.res, 0.5 * ca.sumsqr(h.res), h.X.T)])

        def horizon_gauss_newton(z, X, U, res, p):
            return lin(z, p)
        return _warm_start_prep(sim, horizon_gauss_newton, nz, n_params), lin
    x, u = ca.SX.sym("x", 6), ca.SX.sym("u", 2)
    sens = ca.Function("mpc_stage_sens", [x, u], [ca.jacobian(step(x, u), ca.vertcat(x, u))])
    sens_all = sens.map(Hp)
    AB = ca.SX.sym("AB", 6, 8 * Hp)
    X, U, r = ca.SX.sym("X", 6, Hp + 1), ca.SX.sym("U", 2, Hp), ca.SX.sym("r", h.res.shape[0])
    du_dz = ca.DM(ca.evalf(ca.jacobian(ca.vec(h.U), h.z)))  # constant: 0/1 of the cumsum
    G, rows = ca.SX(6, nz), []
    for k in range(Hp):
        Du = du_dz[2 * k:2 * k + 2, :]
        G = AB[:, 8 * k:8 * k + 6] @ G + AB[:, 8 * k + 6:8 * k + 8] @ Du
        r_k = _stage_residual(X[:, k + 1], U[:, k], h.ref[:, k], h.uff[:, k], cfg)
        rows.append(ca.jacobian(r_k, X[:, k + 1]) @ G + ca.jacobian(r_k, U[:, k]) @ Du)
    rows.append(ca.jacobian(h.res[-nz:], h.z))
    Jr = ca.vertcat(*rows)
    condense = ca.Function("mpc_condense", [AB, X, U, r, h.params],
                           [Jr.T @ Jr, Jr.T @ r, 0.5 * ca.sumsqr(r)])

    def gauss_newton(z, X, U, res, p):
        return (*condense(sens_all(X[:, :Hp], U), X, U, res, p), X.T)
    zm, pm = ca.MX.sym("z", nz), ca.MX.sym("p", n_params)
    Xm, Um, rm = sim(zm, pm)
    lin = ca.Function("mpc_lin", [zm, pm],
                      [ca.densify(e) for e in gauss_newton(zm, Xm, Um, rm, pm)])
    return _warm_start_prep(sim, gauss_newton, nz, n_params), lin


def cache_folder() -> Path:
    """Where generated C is compiled: ``$MPLIB_CACHE/nmpc`` or ``~/.cache/mplib/nmpc``."""
    root = os.environ.get("MPLIB_CACHE") or Path.home() / ".cache" / "mplib"
    return Path(root) / "nmpc"


def compiled(functions: tuple[ca.Function, ...]) -> tuple[tuple[ca.Function, ...], str]:
    """The functions as generated C, compiled once into :func:`cache_folder` under the hash
    of their serialisation (vehicle, μ, horizon and weights are all in it) and the CasADi
    version; the functions themselves (CasADi VM) when no C compiler works.

    Returns the functions to call and a note saying which path was taken.
    """
    version = ca.__version__  # type: ignore[attr-defined]  # casadi's stub lacks it
    blob = b"".join(f.serialize().encode() for f in functions) + version.encode()
    key = hashlib.sha256(blob).hexdigest()[:20]
    lib = cache_folder() / f"mpc_{key}.so"
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    try:
        if not lib.exists():
            if cc is None:
                return functions, "CasADi VM (no C compiler found)"
            lib.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
                cg = ca.CodeGenerator(f"mpc_{key}.c")
                for f in functions:
                    cg.add(f)
                cg.generate(tmp + os.sep)
                out = Path(tmp) / lib.name
                subprocess.run([cc, "-O2", "-fPIC", "-shared", "-o", str(out),
                                str(Path(tmp) / f"mpc_{key}.c"), "-lm"],
                               check=True, capture_output=True)
                out.replace(lib)  # atomic: another process never loads half a file
        return tuple(ca.external(f.name(), str(lib)) for f in functions), f"compiled C ({lib})"
    except (OSError, subprocess.CalledProcessError, RuntimeError) as e:
        return functions, f"CasADi VM (code generation failed: {type(e).__name__})"


class _Buffered:
    """A CasADi Function called through fixed numpy buffers: the numbers are written into
    ``inputs`` and read from ``outputs`` (dense, column-major), with none of the per-call
    conversion of a Python call (≈ 30 µs a call on this machine, 0.1 µs this way)."""

    def __init__(self, f: ca.Function) -> None:
        self.function = f
        self.inputs = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self.outputs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        self._buffer, self._evaluate = f.buffer()
        # casadi's stub asks for a size the binding takes from the memoryview, and numpy's
        # buffer protocol is typed from Python 3.12 only
        for i, a in enumerate(self.inputs):
            self._buffer.set_arg(i, memoryview(a))  # type: ignore[call-arg, arg-type]
        for i, a in enumerate(self.outputs):
            self._buffer.set_res(i, memoryview(a))  # type: ignore[call-arg, arg-type]

    def __call__(self) -> list[np.ndarray]:
        self._evaluate()
        return self.outputs
