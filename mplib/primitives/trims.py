"""Trim equilibria (paper Sec. III, eq. 4, Table I).

A trim is a constant body state ξ_b = [ẋ, ẏ, ψ̇] with constant input u = [δ_f, σ_r]
at which the body dynamics (eq. 2a–2c) are in equilibrium. Of the five quantities a
trim spec fixes exactly two and :func:`solve_trim` finds the other three by Newton's
method with the exact CasADi Jacobian, started from a grid of initial guesses (all
starts advance together in one vectorised call), then polishes and clusters the
roots and returns the one on the requested branch. A least-squares fallback reports
the smallest residual reached when no root exists.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import casadi as ca
import numpy as np
from scipy.optimize import least_squares

from mplib.config import (
    NAME_PATTERN,
    bounded,
    check_unique_names,
)
from mplib.errors import SolveError
from mplib.jsonable import jsonable
from mplib.primitives import DRIFT_SIDESLIP_RAD
from mplib.primitives.paper import TABLE_I
from mplib.progress import Progress, Step
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import LoadedConfig, load_with_vehicle

QUANTITIES = ("vx", "vy", "yaw_rate", "front_steer", "rear_slip_ratio")
"""Trim quantities in solver order: ẋ [m/s], ẏ [m/s], ψ̇ [rad/s], δ_f [rad], σ_r [-]."""

RESIDUAL_TOL = 1e-10
"""Newton convergence tolerance on ‖f_b‖ [SI]; every returned trim is below 1e-8."""

_STEP_LIMIT = np.array([2.0, 1.0, 0.2, 0.05, 0.02])  # per-iteration Newton step caps
_BOUNDS_LO = np.array([0.5, -20.0, -3.0, -0.6, -0.9])
_BOUNDS_HI = np.array([60.0, 20.0, 3.0, 0.6, 0.9])


@dataclass(frozen=True)
class TrimSpec:
    """What a trim fixes and which equilibrium branch it wants.

    ``fix`` maps exactly two of ``vx`` [m/s], ``vy`` [m/s], ``yaw_rate`` [rad/s],
    ``front_steer`` [rad], ``rear_slip_ratio`` [-] to values. ``branch`` is
    ``normal`` (smallest sideslip), ``drift`` (|β| ≥ 5°, ψ̇·β < 0) or ``any``;
    ``turn`` optionally requires the sign of the yaw rate.
    """

    name: str = bounded(doc="trim name: the group /trims/<name>", pattern=NAME_PATTERN)
    fix: dict[str, float]  # type: ignore[misc]  # required: mypy takes bounded() for a default
    branch: Literal["normal", "drift", "any"] = "normal"
    turn: Literal["left", "right", "straight", "either"] = "either"
    paper_id: str = ""

    def __post_init__(self) -> None:
        unknown = sorted(set(self.fix) - set(QUANTITIES))
        if unknown:
            raise ValueError(
                f"trim {self.name!r}: fix: unknown quantity {unknown[0]!r} "
                f"(expected among {', '.join(QUANTITIES)})"
            )
        if len(self.fix) != 2:
            raise ValueError(
                f"trim {self.name!r}: fix: a trim fixes exactly 2 of the 5 quantities "
                f"({', '.join(QUANTITIES)}) and solves 3 equations for the rest; "
                f"found {len(self.fix)} ({', '.join(self.fix) or 'none'})"
            )


@dataclass(frozen=True)
class TrimsConfig:
    """A ``configs/trims/*.yaml`` file: vehicle, road friction and the trim specs."""

    vehicle: str
    mu: float = bounded(doc="road friction coefficient μ [-]", gt=0.0, le=2.0)
    trims: list[TrimSpec] = field(default_factory=list)

    def __post_init__(self) -> None:
        check_unique_names(self.trims, "trim")


LoadedTrimsConfig = LoadedConfig[TrimsConfig]


def load_trims_config(path: str | Path) -> LoadedTrimsConfig:
    """Load a trims config and the vehicle it names (path relative to the config file).

    Raises
    ------
    ConfigError
        On any invalid file, key or value, in the trims config or in its vehicle.
    """
    return load_with_vehicle(path, TrimsConfig)


@dataclass
class TrimResult:
    """A solved trim (cf. ``scipy.optimize.OptimizeResult``).

    Attributes
    ----------
    name, paper_id : str
        Trim name and the paper's id (``q1`` ...), or ``""``.
    body_state : ndarray (3,)
        [ẋ m/s, ẏ m/s, ψ̇ rad/s].
    input : ndarray (2,)
        [δ_f rad, σ_r -].
    residual : float
        ‖f_b(ξ_b, u)‖ at the solution [SI].
    eigenvalues : ndarray (3,) complex
        Eigenvalues of ∂f_b/∂ξ_b [1/s].
    stable : bool
        All eigenvalues have a non-positive real part (≤ 1e-9).
    sideslip_rad, front_slip_angle_rad, rear_slip_angle_rad : float
        β = atan(ẏ/ẋ) and the axle-mean slip angles [rad].
    utilisation : ndarray (4,)
        ‖F‖/(μ·D) per wheel (fl, fr, rl, rr) [-].
    success : bool
    message : str
    iterations : int
        Newton iterations of the batch.
    n_roots : int
        Distinct equilibria found for this spec (all branches).
    wall_time : float
        Solve time [s].
    """

    name: str
    paper_id: str
    body_state: np.ndarray
    input: np.ndarray
    residual: float
    eigenvalues: np.ndarray
    stable: bool
    sideslip_rad: float
    front_slip_angle_rad: float
    rear_slip_angle_rad: float
    utilisation: np.ndarray
    success: bool
    message: str
    iterations: int
    n_roots: int
    wall_time: float

    def to_json(self) -> dict[str, Any]:
        """What ``mplib trims --json`` prints for this trim, with the paper's Table I values
        (``paper``) where it has the trim."""
        d = {
            "name": self.name, "paper_id": self.paper_id, "body_state": self.body_state,
            "input": self.input, "residual": self.residual, "stable": self.stable,
            "eigenvalues": self.eigenvalues, "sideslip_rad": self.sideslip_rad,
            "front_slip_angle_rad": self.front_slip_angle_rad,
            "rear_slip_angle_rad": self.rear_slip_angle_rad, "utilisation": self.utilisation,
            "n_roots": self.n_roots, "solve_ms": 1e3 * self.wall_time,
        }
        ref = TABLE_I.get(self.paper_id)
        if ref is not None:
            d["paper"] = {"body_state": ref[1], "input": ref[2]}
        return jsonable(d)


class TrimSolver:
    """Vectorised multi-start Newton solver for trims of one model.

    Parameters
    ----------
    model : VehicleModel
        The model whose body dynamics define the equilibria.
    """

    def __init__(self, model: VehicleModel) -> None:
        self.model = model
        z = ca.SX.sym("z", 5)
        fb = model.f_body(z[0:3], z[3:5])
        # Called with a (5, n) matrix, a CasADi Function evaluates all n columns at once.
        self._res_jac = ca.Function("res_jac", [z], [fb, ca.jacobian(fb, z)])

    # --------------------------------------------------------------- guesses
    @staticmethod
    def _guesses(spec: TrimSpec) -> np.ndarray:
        fixed = spec.fix
        vx_list = [fixed["vx"]] if "vx" in fixed else [4.0, 8.0, 12.0, 18.0]
        beta_list = np.radians([-30, -20, -12, -6, -2, 0, 2, 6, 12, 20, 30])
        yaw_list = [-0.8, -0.4, -0.15, 0.0, 0.15, 0.4, 0.8]
        steer_list = [fixed.get("front_steer", s) for s in (-0.15, 0.0, 0.15)]
        slip_list = [fixed.get("rear_slip_ratio", s) for s in (0.0, 0.08)]
        rows = []
        for vx in vx_list:
            for beta in beta_list:
                for r in yaw_list:
                    for d in dict.fromkeys(steer_list):
                        for s in dict.fromkeys(slip_list):
                            rows.append([vx, vx * math.tan(beta), r, d, s])
        z = np.array(rows, float)
        for i, q in enumerate(QUANTITIES):
            if q in fixed:
                z[:, i] = fixed[q]
        return np.unique(z, axis=0)

    def _eval(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residuals (n, 3) and Jacobians (n, 3, 5) at the rows of ``z`` (n, 5)."""
        res, jac = self._res_jac(z.T)
        n = z.shape[0]
        jac = np.asarray(jac).reshape(3, n, 5).transpose(1, 0, 2)
        return np.asarray(res).T, jac

    def _newton(self, z: np.ndarray, free: np.ndarray, iters: int) -> tuple[np.ndarray, int]:
        """Damped Newton on the free columns of every row of ``z``; converged rows stop."""
        active = np.arange(z.shape[0])
        for k in range(iters):
            res, jac = self._eval(z[active])
            norm = np.linalg.norm(res, axis=1)
            moving = norm >= RESIDUAL_TOL
            active, res, jac = active[moving], res[moving], jac[moving]
            if active.size == 0:
                return z, k
            Jf = jac[:, :, free]
            ok = np.abs(np.linalg.det(Jf)) > 1e-14
            step = np.zeros((active.size, free.size))
            step[ok] = np.linalg.solve(Jf[ok], -res[ok][:, :, None])[:, :, 0]
            scale = np.max(np.abs(step) / _STEP_LIMIT[free], axis=1, initial=1.0)
            zz = z[active]
            # Only the free columns are bounded: a fixed ẋ = 0 (a trim at rest) stays.
            zz[:, free] = np.clip(zz[:, free] + step / scale[:, None], _BOUNDS_LO[free],
                                  _BOUNDS_HI[free])
            z[active] = zz
            active = active[ok]
        return z, iters

    # ---------------------------------------------------------------- public
    def all_roots(self, spec: TrimSpec) -> tuple[np.ndarray, int]:
        """Every distinct equilibrium (rows of [ẋ, ẏ, ψ̇, δ_f, σ_r]) of a spec.

        Returns
        -------
        roots : ndarray (k, 5)
        iterations : int
        """
        free = np.array([i for i, q in enumerate(QUANTITIES) if q not in spec.fix])
        z0 = self._guesses(spec)
        z, iters = self._newton(z0, free, 40)
        res, _ = self._eval(z)
        good = np.linalg.norm(res, axis=1) < 1e-9
        inside = np.all((z[:, free] > _BOUNDS_LO[free] + 1e-9)
                        & (z[:, free] < _BOUNDS_HI[free] - 1e-9), axis=1)
        roots = list(z[good & inside])
        unique: list[np.ndarray] = []
        for r in roots:
            if not any(np.allclose(r, u, atol=1e-6, rtol=0) for u in unique):
                unique.append(r)
        return np.array(unique).reshape(-1, 5), iters

    def _fallback_residual(self, spec: TrimSpec) -> float:
        free = [i for i, q in enumerate(QUANTITIES) if q not in spec.fix]
        z = self._guesses(spec)
        res, _ = self._eval(z)
        best = z[int(np.argmin(np.linalg.norm(res, axis=1)))]

        def fun(v: np.ndarray) -> np.ndarray:
            zz = best.copy()
            zz[free] = v
            return np.asarray(self._res_jac(zz)[0]).ravel()

        sol = least_squares(fun, best[free], bounds=(_BOUNDS_LO[free], _BOUNDS_HI[free]))
        return float(np.linalg.norm(sol.fun))

    def solve(self, spec: TrimSpec) -> TrimResult:
        """Solve one trim spec and return the equilibrium on its branch.

        Raises
        ------
        SolveError
            If no equilibrium on the requested branch exists; the message names the
            trim and the smallest residual a least-squares solve reached.
        """
        t0 = time.perf_counter()
        roots, iters = self.all_roots(spec)
        chosen = select_branch(roots, spec)
        if chosen is None:
            found = ", ".join(
                f"β={math.degrees(math.atan2(r[1], r[0])):.1f}° ψ̇={r[2]:.3f}" for r in roots
            ) or "none"
            smallest = self._fallback_residual(spec) if roots.size == 0 else 0.0
            raise SolveError(
                f"trim {spec.name!r}: no equilibrium on branch {spec.branch!r} "
                f"(turn {spec.turn}); equilibria found: {found}; smallest residual reached "
                f"{smallest:.3g}"
            )
        return self.describe(spec.name, spec.paper_id, chosen[0:3], chosen[3:5],
                             iterations=iters, n_roots=len(roots),
                             wall_time=time.perf_counter() - t0)

    def describe(self, name: str, paper_id: str, body_state: np.ndarray, inp: np.ndarray,
                 *, iterations: int = 0, n_roots: int = 1, wall_time: float = 0.0) -> TrimResult:
        """Residual, eigenvalues, slip angles and utilisation of a candidate trim."""
        m = self.model
        xb = np.asarray(body_state, float)
        u = np.asarray(inp, float)
        residual = float(np.linalg.norm(np.asarray(m.f_body(xb, u)).ravel()))
        A = np.asarray(m.jac_body(xb, u)[0])
        eig = np.linalg.eigvals(A)
        eig = eig[np.lexsort((eig.imag, eig.real))]
        info = m.tire_info(xb, u)
        alpha = np.asarray(info[0]).ravel()
        util = np.asarray(info[5]).ravel()
        return TrimResult(
            name=name, paper_id=paper_id, body_state=xb, input=u, residual=residual,
            eigenvalues=eig, stable=bool(np.max(eig.real) <= 1e-9),
            sideslip_rad=math.atan2(xb[1], xb[0]),
            front_slip_angle_rad=float(alpha[0:2].mean()),
            rear_slip_angle_rad=float(alpha[2:4].mean()),
            utilisation=util, success=residual < 1e-8,
            message="converged" if residual < 1e-8 else "residual above 1e-8",
            iterations=iterations, n_roots=n_roots, wall_time=wall_time,
        )


def select_branch(roots: np.ndarray, spec: TrimSpec) -> np.ndarray | None:
    """The root of ``roots`` (rows [ẋ, ẏ, ψ̇, δ_f, σ_r]) on the spec's branch, or None.

    ``turn`` filters by the sign of ψ̇ (``straight``: |ψ̇| < 1e-6). ``normal`` then
    takes the smallest |β|; ``drift`` keeps |β| ≥ 5° with ψ̇·β < 0 and takes the one
    with the smallest |β| (the drift equilibrium nearest the normal branch).
    """
    if roots.size == 0:
        return None
    beta = np.arctan2(roots[:, 1], roots[:, 0])
    r = roots[:, 2]
    keep = np.ones(len(roots), bool)
    if spec.turn == "left":
        keep &= r > 1e-6
    elif spec.turn == "right":
        keep &= r < -1e-6
    elif spec.turn == "straight":
        keep &= np.abs(r) <= 1e-6
    if spec.branch == "drift":
        keep &= (np.abs(beta) >= DRIFT_SIDESLIP_RAD) & (r * beta < 0)
    if not np.any(keep):
        return None
    idx = np.flatnonzero(keep)
    return roots[idx[np.argmin(np.abs(beta[idx]))]]


def solve_trims(loaded: LoadedTrimsConfig, model: VehicleModel | None = None,
                progress: Progress | None = None) -> list[TrimResult]:
    """Solve every trim of a config (in order).

    Parameters
    ----------
    loaded : LoadedTrimsConfig
    model : VehicleModel, optional
        Reuse an existing model (default: one for the config's vehicle and μ).
    progress : Progress, optional
        Told each ``"trims"`` :class:`~mplib.progress.Step`: trims solved of all, the
        ``TrimResult`` just solved.

    Raises
    ------
    SolveError
        On the first spec without an equilibrium on its branch.
    """
    if model is None:
        model = VehicleModel(loaded.vehicle.params, loaded.config.mu)
    solver = TrimSolver(model)
    results: list[TrimResult] = []
    specs = loaded.config.trims
    if progress is not None:
        progress(Step("trims", 0, len(specs)))
    for spec in specs:
        results.append(solver.solve(spec))
        if progress is not None:
            progress(Step("trims", len(results), len(specs), item=results[-1]))
    return results


def equilibrium_sweep(model: VehicleModel, vx: float, steer_grid_rad: np.ndarray
                      ) -> dict[str, np.ndarray]:
    """All equilibria at fixed speed ``vx`` [m/s] for each front steer on a grid [rad].

    For each δ_f the multi-start solver finds every root (ẏ, ψ̇, σ_r) — the normal
    branch and the drift branches — and labels it by the eigenvalues of ∂f_b/∂ξ_b.

    Returns
    -------
    dict
        Arrays (one entry per equilibrium) ``front_steer``, ``beta``, ``yaw_rate``,
        ``rear_slip_ratio``, ``max_real_eig``.
    """
    solver = TrimSolver(model)
    rows = []
    for delta in steer_grid_rad:
        spec = TrimSpec(name="sweep", fix={"vx": vx, "front_steer": float(delta)}, branch="any")
        roots, _ = solver.all_roots(spec)
        for z in roots:
            eig = np.linalg.eigvals(np.asarray(model.jac_body(z[:3], z[3:])[0]))
            rows.append([z[3], math.atan2(z[1], z[0]), z[2], z[4], float(np.max(eig.real))])
    arr = np.array(rows).reshape(-1, 5)
    keys = ("front_steer", "beta", "yaw_rate", "rear_slip_ratio", "max_real_eig")
    return {k: arr[:, i] for i, k in enumerate(keys)}


def steady_front_slip_table(model: VehicleModel, speeds: np.ndarray, lateral_accels: np.ndarray
                            ) -> np.ndarray:
    """Front slip angle [rad] of the steady turn at each (speed, lateral acceleration): the
    larger |α| of the two front wheels, the definition of α_max (as a maneuver's).

    For speed ẋ and lateral acceleration a_y the turn trim has ψ̇ = a_y/ẋ; the normal branch
    is solved for (ẏ, δ_f, σ_r) by batched Newton (all speeds at once), continued in a_y
    from the straight trim. From the first a_y a speed cannot reach (the tires' capability),
    its entries are NaN. The planner uses this table (numpy only) to give a clothoid lane
    change its α_max.

    Returns
    -------
    ndarray (len(speeds), len(lateral_accels))
    """
    solver = TrimSolver(model)
    speeds = np.asarray(speeds, float)
    z = np.stack([speeds, *np.zeros((4, speeds.size))], axis=1)
    out = np.full((speeds.size, len(lateral_accels)), np.nan)
    alive = np.ones(speeds.size, bool)
    for j, ay in enumerate(np.asarray(lateral_accels, float)):
        z[:, 2] = ay / speeds
        z, _ = solver._newton(z, np.array([1, 3, 4]), 60)
        res, _ = solver._eval(z)
        alpha = np.asarray(model.tire_info.map(z.shape[0])(z[:, :3].T, z[:, 3:].T)[0])
        steer_ok = np.abs(z[:, 3]) <= model.params.limits.max_steer_rad
        alive &= (np.linalg.norm(res, axis=1) < 1e-8) & steer_ok
        out[alive, j] = np.abs(alpha[:2]).max(axis=0)[alive]  # α_max: the larger front |α|
    return out
