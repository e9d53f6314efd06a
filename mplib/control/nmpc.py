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
  solution (real-time iteration). The linearisation of the single-shooting residuals is one
  CasADi Function (exact Jacobian); the condensed QP (2·H_u variables) is solved by a dense
  active-set solver shipped in the CasADi wheel (DAQP by default).
* ``ipopt``: the same NLP iterated to convergence by IPOPT, warm-started — the reference
  for side-by-side checks.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mplib.planning.scenario import MPCSettings as MPCConfig
from mplib.vehicle.model import VehicleModel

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
        Hp, Hu = cfg.horizon, cfg.control_horizon
        self._nd = 2 * Hu
        step = model.rk4(cfg.dt, cfg.substeps)
        dU = ca.SX.sym("dU", 2, Hu)
        x0 = ca.SX.sym("x0", 6)
        u_prev = ca.SX.sym("u_prev", 2)
        ref = ca.SX.sym("ref", 6, Hp)
        uff = ca.SX.sym("uff", 2, Hp)
        U = ca.cumsum(dU, 1) + ca.repmat(u_prev, 1, Hu)
        U = ca.horzcat(U, ca.repmat(U[:, -1], 1, Hp - Hu))
        xs, x = [x0], x0
        res = []
        sq = np.sqrt
        for k in range(Hp):
            x = step(x, U[:, k])
            xs.append(x)
            r = ref[:, k]
            c, s = ca.cos(r[5]), ca.sin(r[5])
            e_lat = -s * (x[0] - r[3]) + c * (x[1] - r[4])
            eta = ca.vertcat(x[3] - r[0], x[5] - r[1], x[4] - r[2], e_lat, ca.sin(x[2] - r[5]))
            res.append(sq(np.array(cfg.Q)) * eta)
            res.append(sq(np.array(cfg.R)) * (U[:, k] - uff[:, k]))
        res.append(ca.vec(sq(np.array(cfg.S))[:, None] * dU))
        res = ca.vertcat(*res)
        params = ca.vertcat(x0, u_prev, ca.vec(ref), ca.vec(uff))
        z = ca.vec(dU)
        Jr = ca.jacobian(res, z)
        lin = ca.Function("mpc_lin", [z, params], [Jr.T @ Jr, Jr.T @ res, 0.5 * ca.sumsqr(res),
                                                   ca.horzcat(*xs).T])
        cost = ca.Function("mpc_cost", [z, params], [0.5 * ca.sumsqr(res)])
        # warm start: the shifted previous solution or the plan's feed-forward, whichever
        # predicts the lower cost, then the Gauss-Newton data there — one call per iteration
        z_shift, z_ff = ca.SX.sym("z_shift", z.shape[0]), ca.SX.sym("z_ff", z.shape[0])
        z0 = ca.if_else(cost(z_shift, params) <= cost(z_ff, params), z_shift, z_ff)
        self._prep = ca.Function("mpc_prep", [z_shift, z_ff, params], [z0, *lin(z0, params)])
        self._lin = lin
        # input bounds on cumulated increments: A·(dU + d) within [u_min, u_max] − u_prev
        A = np.kron(np.tril(np.ones((Hu, Hu))), np.eye(2))
        self._A = A
        H_sp = ca.Sparsity.dense(self._nd, self._nd)
        self._qp = ca.conic("mpc_qp", cfg.qp_solver, {"h": H_sp, "a": ca.DM(A).sparsity()},
                            {"error_on_fail": False, "print_problem": False}
                            | ({"verbose": False} if cfg.qp_solver != "daqp" else {}))
        if cfg.solver == "ipopt":
            nlp = {"x": z, "p": params, "f": 0.5 * ca.sumsqr(res),
                   "g": ca.mtimes(ca.DM(A), z)}
            self._nlp = ca.nlpsol("mpc_nlp", "ipopt", nlp, {
                "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": 1e-8, "ipopt.warm_start_init_point": "yes"})
        self._z = np.zeros(self._nd)
        self._lam = None
        self.u_prev: np.ndarray | None = None

    def reset(self, u_prev: np.ndarray) -> None:
        """Start from rest at input ``u_prev`` (no previous solution)."""
        self._z = np.zeros(self._nd)
        self._lam = None
        self.u_prev = np.asarray(u_prev, float).copy()

    def _params(self, x0, ref, uff) -> np.ndarray:
        return np.concatenate([np.asarray(x0, float), self.u_prev,
                               np.asarray(ref, float).ravel(order="F"),
                               np.asarray(uff, float).ravel(order="F")])

    def _feed_forward(self, uff: np.ndarray) -> np.ndarray:
        """Increments that follow the plan's feed-forward from the previous input (rate-clipped).

        On the nominal model they are the optimum; after a disturbance the shifted previous
        solution carries the correction. The prediction model picks the cheaper of the two
        as the warm start (inside ``mpc_prep``).
        """
        Hu = self.cfg.control_horizon
        ff = np.diff(np.c_[self.u_prev, uff[:, :Hu]], axis=1)
        return np.clip(ff, -self.du_max[:, None], self.du_max[:, None]).ravel(order="F")

    def _bounds(self, z: np.ndarray):
        Hu = self.cfg.control_horizon
        cum = self._A @ z
        du = np.tile(self.du_max, Hu)
        return (np.tile(self.u_min - self.u_prev, Hu) - cum,
                np.tile(self.u_max - self.u_prev, Hu) - cum, -du - z, du - z)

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
        p = self._params(x0, ref, uff)
        z, H, g, cost, X = self._prep(self._z, self._feed_forward(uff), p)
        z = np.asarray(z).ravel()
        fallback, iterations, status = False, 0, "unknown"
        if self.cfg.solver == "rti":
            success = True
            for it in range(self.cfg.iterations):
                if it:
                    H, g, cost, X = self._lin(z, p)
                lba, uba, lbx, ubx = self._bounds(z)
                sol = self._qp(h=H, g=g, a=self._A, lba=lba, uba=uba, lbx=lbx, ubx=ubx)
                stats = self._qp.stats()
                d = np.asarray(sol["x"]).ravel()
                status = str(stats.get("return_status", "unknown"))
                iterations += 1
                if not (stats.get("success", False) and np.all(np.isfinite(d))):
                    success = False
                    break
                z = z + d
            z_new = z if success else None
        else:
            kw = {} if self._lam is None else {"lam_x0": self._lam[0], "lam_g0": self._lam[1]}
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
        u0 = self.u_prev + z_new[:2]
        u0 = np.clip(u0, self.u_min, self.u_max)
        # shift for the next step: the applied increment leaves, a zero increment enters
        self._z = np.r_[z_new[2:], 0.0, 0.0]
        self.u_prev = u0.copy()
        return MPCStep(u=u0, success=not fallback, status=status,
                       message="fallback: applied the shifted previous solution" if fallback
                       else "ok", iterations=iterations, wall_time=time.perf_counter() - t0,
                       cost=float(cost), predicted=np.asarray(X), fallback=fallback)
