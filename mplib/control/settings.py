"""The NMPC's settings (the ``sim.mpc`` section of a scenario file)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from mplib.config import bounded, check_length


@dataclass(frozen=True)
class MPCSettings:
    """The NMPC path follower (paper eq. 15–18); see :mod:`mplib.control.nmpc`.

    Weights are per horizon step: ``Q`` on η = [ẋ, ψ̇, ẏ, e_lat, e_ψ], ``R`` on the deviation
    of [δ_f, σ_r] from the plan's feed-forward, ``S`` on the increments Δu.
    """

    horizon: int = bounded(20, doc="prediction horizon H_p [steps]", ge=1)
    control_horizon: int = bounded(10, doc="control horizon H_u [steps]", ge=1)
    dt: float = bounded(0.05, doc="control period [s]", gt=0.0)
    substeps: int = bounded(1, doc="RK4 steps per control period in the prediction", ge=1)
    Q: list[float] = field(default_factory=lambda: [1.0, 5.0, 1.0, 4.0, 20.0])
    R: list[float] = field(default_factory=lambda: [1.0, 10.0])
    S: list[float] = field(default_factory=lambda: [50.0, 200.0])
    solver: Literal["rti", "ipopt"] = "rti"
    iterations: int = bounded(1, doc="Gauss-Newton SQP iterations per step (rti)", ge=1)
    extra_iteration_above: float = bounded(
        1e9, doc="one more Gauss-Newton iteration when an increment of the last step "
        "exceeds this share of its rate bound (rti; default: never)", gt=0.0)
    qp_solver: Literal["daqp", "qpoases", "qrqp", "osqp"] = "daqp"
    linearisation: Literal["stages", "horizon"] = "stages"
    """How ``rti`` builds its Gauss–Newton QP: ``stages`` (per-stage RK4 sensitivities,
    condensed) or ``horizon`` (the exact Jacobian through the horizon, the reference); see
    :func:`mplib.control.nmpc._linearisations`."""
    codegen: bool = False
    """Generate C for the step's functions, compiled once into a cache folder keyed by their
    hash (``MPLIB_CACHE`` or ``~/.cache/mplib``); the CasADi VM when no compiler works."""

    def __post_init__(self) -> None:
        if self.control_horizon > self.horizon:
            raise ValueError("control_horizon: expected at most the horizon")
        check_length(self.Q, 5, "Q", "[vx, yaw_rate, vy, e_lat, e_psi]")
        check_length(self.R, 2, "R", "[front_steer, rear_slip_ratio]")
        check_length(self.S, 2, "S", "[front_steer, rear_slip_ratio]")
        if min(self.Q + self.R + self.S) < 0:
            raise ValueError("Q, R, S: expected weights >= 0")
