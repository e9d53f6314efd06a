"""The entry stage: from the exact initial state, whose speed is no trim's, into a trim of the
library (numpy only).

A CommonRoad planning problem starts at any speed v0 [m/s], yaw rate ψ̇0 [rad/s] and sideslip
β0 [rad]; the library's trims hold a few speeds, straight ahead. The plan's first stage is
built from a stored straight speed change a → b whose speed passes v0 (a slower and b
faster, or the reverse), cut at the first instant t* its speed ‖(ẋ, ẏ)‖ equals v0
(:func:`cut_at_speed`), then integrated on the library's own vehicle model (the numpy form
of :mod:`mplib.vehicle.dynamics`) from the whole initial state (ẋ0 = v0·cos β0,
ẏ0 = v0·sin β0, ψ̇0) with the cut's inputs and a correction of them found by Gauss-Newton
so that the stage ends in trim b (:func:`exact_entry`).
It starts at the start pose, heading, speed, yaw rate and sideslip exactly, and ends in
trim b's body state within :data:`END_TOLERANCE`. Where the correction does not get there,
the stored cut is used as it is (it starts straight ahead at v0), and the stage's
``params`` say so (``exact_start`` false, ``entry_note``). Every such stage is offered to
the planner at the start node (a braking one and an accelerating one where both exist); the
search picks. A start speed within :data:`SPEED_MATCH_MPS` of a trim's starts in that trim,
with no entry stage.

docs/planning.md says why this design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mplib.library import Library
from mplib.planning.actions import Action, is_straight, sampled_action
from mplib.vehicle.dynamics import Dynamics, library_params

SPEED_MATCH_MPS = 1e-6
"""A start speed this close [m/s] to a straight trim's speed starts in that trim."""

STRAIGHT_TOL = 1e-3
"""A speed change is straight when its lateral displacement [m] and heading change [rad] are
below this."""

ENTRY_KIND = "entry"
"""The ``kind`` of an entry action (a plan's first segment, ``kind: entry``)."""

END_TOLERANCE = 1e-3
"""How close [m/s, m/s, rad/s, Euclidean] the stage's end body state (ẋ, ẏ, ψ̇) must come
to its trim's: the next stage starts in the trim exactly, so the written trajectory's speed
jumps there by at most this, which moves a state 0.1 s later by 1e-4 m, 200 times under
the drivability checker's 0.02 m (and the stored maneuvers' own landing error is 3.5e-4)."""

MAX_ITERATIONS = 8
"""Gauss-Newton iterations of the input correction before the stored cut is used instead."""

MAX_STEP_S = 0.01
"""The longest RK4 step of the stage's integration [s] (the stored samples are 0.05 s
apart; the body dynamics' time constants are ≥ 0.02 s)."""

RATE_MARGIN = 0.05
"""How far [-, relative] the stage's input rates may exceed the vehicle's rate bounds
(``limits.max_steer_rate_radps``, ``limits.max_rear_slip_rate_ps``, eq. 15e) before the
stored cut is used instead. The stored maneuvers ride those bounds, so any correction on top
of them passes them a little; the rates are measured between samples 0.05 s apart, and the
NMPC and the plant enforce the bounds themselves."""

HOLD_SAMPLE_S = 0.05
"""The sample spacing [s] of the trim that follows a cut within the entry stage."""

FINITE_DIFFERENCE = 1e-5
"""The input perturbation [rad, -] of the finite-difference sensitivities."""


def straight_speeds(lib: Library, trims: list[str]) -> dict[str, float]:
    """The speed ẋ [m/s] of each straight trim of ``trims``."""
    return {q: float(lib.trims[q].body_state[0]) for q in trims
            if is_straight(lib.trims[q].body_state)}


def start_trim(lib: Library, trims: list[str], speed: float) -> str | None:
    """The straight trim whose speed is ``speed`` [m/s] (within :data:`SPEED_MATCH_MPS`), or
    None where the start needs an entry stage."""
    for q, v in straight_speeds(lib, trims).items():
        if abs(v - speed) <= SPEED_MATCH_MPS:
            return q
    return None


def speed_range(lib: Library, trims: list[str]) -> tuple[float, float] | None:
    """The lowest and highest straight trim speed [m/s] (None without a straight trim): the
    start speeds an entry stage can connect."""
    speeds = straight_speeds(lib, trims).values()
    return (min(speeds), max(speeds)) if speeds else None


def entry_actions(lib: Library, speed: float, maneuvers: list[str], *,
                  yaw_rate: float = 0.0, sideslip: float = 0.0,
                  exact: bool = True) -> list[Action]:
    """Every entry stage at start speed ``speed`` [m/s], yaw rate ``yaw_rate`` [rad/s] and
    sideslip ``sideslip`` [rad]: the straight speed changes among ``maneuvers`` (names in
    ``lib``) whose speed passes ``speed``, each cut at the first such instant and integrated
    from the exact state (:func:`exact_entry`). Where at least one reaches its trim, only
    those are offered; where none does, the stored cuts (:func:`cut_at_speed`). With
    ``exact`` false, the stored cuts (the planner's second try where no plan leaves the
    exact stages)."""
    cuts = []
    for name in maneuvers:
        m = lib.maneuvers[name]
        if m.from_trim == m.to_trim or not (is_straight(lib.trims[m.from_trim].body_state)
                                            and is_straight(lib.trims[m.to_trim].body_state)):
            continue
        if abs(m.displacement[1]) > STRAIGHT_TOL or abs(m.displacement[2]) > STRAIGHT_TOL:
            continue
        cut = stored_cut(lib, name, speed)
        if cut is not None:
            cuts.append(cut)
    if not cuts:
        return []
    if not exact:
        note = ("no plan from the stages that start at the exact state within the search's "
                "limits: the stored cut, straight ahead")
        return [_action(lib, cut, {"start_yaw_rate": float(yaw_rate),
                                   "start_sideslip": float(sideslip), "exact_start": False,
                                   "entry_iterations": 0, "entry_end_error": None,
                                   "entry_note": note}) for cut in cuts]
    stages = [exact_entry(lib, cut, yaw_rate, sideslip) for cut in cuts]
    reached = [a for a in stages if a.params["exact_start"]]
    return reached or stages


@dataclass(frozen=True)
class StoredCut:
    """A stored maneuver from the instant t* its speed is the start's on, in the frame of its
    pose at t*: ``t`` [s] from t*, ``state`` (N, 6), ``inputs`` (N, 2)."""

    name: str
    speed: float
    cut_time: float
    t: np.ndarray
    state: np.ndarray
    inputs: np.ndarray


def cut_at_speed(lib: Library, name: str, speed: float) -> Action | None:
    """Maneuver ``name`` from the first instant t* [s] its speed ‖(ẋ, ẏ)‖ equals ``speed``
    [m/s] on, as an action from the pose (0, 0, 0) at t* (None if its speed never does): the
    stored cut, straight ahead at ``speed``.

    The state at t* is interpolated linearly between the two stored samples around it, its
    body velocity (ẋ, ẏ) scaled to the norm ``speed`` exactly (a relative change of the
    order of the interpolation error). ``params``: ``maneuver`` (the stored one),
    ``start_speed`` [m/s] and ``cut_time`` t* [s]; the action's ``from_trim`` is the
    maneuver's (the stage is its tail).
    """
    cut = stored_cut(lib, name, speed)
    return None if cut is None else _action(lib, cut, {})


def stored_cut(lib: Library, name: str, speed: float) -> StoredCut | None:
    """The data of :func:`cut_at_speed` (None where it has none): the warm start of
    :func:`exact_entry`."""
    m = lib.maneuvers[name]
    v = np.hypot(m.state[:, 3], m.state[:, 4])
    crossing = [k for k in np.flatnonzero((v[:-1] - speed) * (v[1:] - speed) <= 0.0)
                if v[k] != v[k + 1] or v[k] == speed]
    if not crossing:
        return None
    k = int(crossing[0])
    f = 0.0 if v[k] == v[k + 1] else (speed - v[k]) / (v[k + 1] - v[k])
    if k + 1 == len(v) - 1 and f >= 1.0 - 1e-12:
        return None  # it reaches the speed only at its end: the start is in its end trim
    if f >= 1.0 - 1e-12:  # at the next sample: cut there (no interval of length 0)
        k, f = k + 1, 0.0
    first = (1.0 - f) * m.state[k] + f * m.state[k + 1]
    first[3:5] *= speed / math.hypot(first[3], first[4])
    u_first = (1.0 - f) * m.input[k] + f * m.input[k + 1]
    t_cut = float((1.0 - f) * m.t[k] + f * m.t[k + 1])
    state = np.vstack([first, m.state[k + 1:]])
    inputs = np.vstack([u_first, m.input[k + 1:]])
    t = np.r_[t_cut, m.t[k + 1:]] - t_cut
    if t[-1] <= 0.0:
        return None
    c, s = math.cos(first[2]), math.sin(first[2])
    dx, dy = state[:, 0] - first[0], state[:, 1] - first[1]
    state[:, 0], state[:, 1] = c * dx + s * dy, -s * dx + c * dy
    state[:, 2] = state[:, 2] - first[2]
    return StoredCut(name, float(speed), t_cut, t, state, inputs)


def _action(lib: Library, cut: StoredCut, extra: dict, result: EntryResult | None = None
            ) -> Action:
    """The entry action of ``cut`` as stored, or of its integration ``result``."""
    m = lib.maneuvers[cut.name]
    params = {"maneuver": cut.name, "start_speed": cut.speed, "cut_time": cut.cut_time,
              **extra}
    if result is None:
        return sampled_action(ENTRY_KIND, cut.name, m.from_trim, m.to_trim, cut.t, cut.state,
                              cut.inputs, float(m.alpha_max), float(cut.t[-1]), params)
    return sampled_action(ENTRY_KIND, cut.name, m.from_trim, m.to_trim, result.t,
                          result.state, result.inputs, result.alpha_max, float(result.t[-1]),
                          params)


@dataclass(frozen=True)
class EntryResult:
    """What :func:`integrate_entry` found: ``success`` (the end body state within
    :data:`END_TOLERANCE` of the trim's and the inputs within the vehicle's bounds and rate
    limits), ``message``, ``iterations``, ``end_error`` [SI, Euclidean over (ẋ, ẏ, ψ̇)], the
    stage's sample times ``t`` [s] (the cut's, then its trim's up to the maneuver's whole
    duration), its ``state`` (N, 6) and applied ``inputs`` (N, 2) there, and ``alpha_max``
    (its largest front slip angle [rad])."""

    success: bool
    message: str
    iterations: int
    end_error: float
    t: np.ndarray
    state: np.ndarray
    inputs: np.ndarray
    alpha_max: float
    input_rates: np.ndarray
    """The largest |δ̇_f| [rad/s] and |σ̇_r| [1/s] between samples."""


def exact_entry(lib: Library, cut: StoredCut, yaw_rate: float, sideslip: float) -> Action:
    """The entry stage of ``cut`` from the exact initial state: speed ``cut.speed`` [m/s],
    ``yaw_rate`` [rad/s], ``sideslip`` [rad] (:func:`integrate_entry`), or the stored cut
    where that does not reach the trim or the start is below the library's kinematic blend
    speed (``low_speed.kinematic_below_mps``: there the model's ẏ and ψ̇ follow the steer, a
    sideslip is not a state of it, and the stage stays as today's).

    ``params`` adds ``start_yaw_rate``, ``start_sideslip``, ``exact_start`` (whether the
    stage starts at them), ``entry_iterations``, ``entry_end_error`` and, for the stored
    cut, ``entry_note`` (why).
    """
    flat = lib.vehicle
    below = flat.get("low_speed.kinematic_below_mps")
    declared = {"start_yaw_rate": float(yaw_rate), "start_sideslip": float(sideslip)}
    if below is not None and cut.speed <= float(below):
        return _action(lib, cut, {
            **declared, "exact_start": False, "entry_iterations": 0,
            "entry_end_error": None, "entry_note": (
                f"start speed {cut.speed:.3f} m/s at or below the kinematic blend speed "
                f"{float(below):g} m/s: the stored cut, straight ahead")})
    result = integrate_entry(lib, cut, yaw_rate, sideslip)
    info = {**declared, "exact_start": result.success, "entry_iterations": result.iterations,
            "entry_end_error": result.end_error,
            "entry_input_rates": [float(r) for r in result.input_rates]}
    if not result.success:
        return _action(lib, cut, {**info, "entry_note": result.message})
    return _action(lib, cut, info, result)


def integrate_entry(lib: Library, cut: StoredCut, yaw_rate: float, sideslip: float
                    ) -> EntryResult:
    """Integrate ``cut`` on the library's vehicle model from ẋ0 = v0·cos β0, ẏ0 = v0·sin β0,
    ψ̇0 (v0 = ``cut.speed`` [m/s], β0 = ``sideslip`` [rad], ψ̇0 = ``yaw_rate`` [rad/s]) at the
    pose (0, 0, 0), and correct its inputs so that it ends in its trim.

    The input on the stage is the cut's (linear between samples) plus a correction that
    decays to 0 at the end, Δδ_f = c0·(1 − s) + c1·4s(1 − s), Δσ_r = c2·(1 − s) +
    c3·4s(1 − s), s = t/T, clipped to the vehicle's bounds. (Not the maneuver's stored TVLQR
    feedback: it steers back onto the cut's path as well, at steer rates up to 1.6 rad/s on
    the general family's speed changes, where this needs 0.13 rad/s at most.) RK4, steps of
    at most :data:`MAX_STEP_S`.
    Gauss-Newton on c (the least-norm step of the 3 × 4 finite-difference Jacobian of the
    end body-state error, all perturbations integrated at once) for at most
    :data:`MAX_ITERATIONS` iterations, until the error is within :data:`END_TOLERANCE`.
    """
    m = lib.maneuvers[cut.name]
    cut = _held(lib, cut)
    dynamics = Dynamics(library_params(lib.vehicle), lib.mu)
    flat = lib.vehicle
    lower = np.array([-float(flat["limits.max_steer_rad"]), float(flat["limits.min_rear_slip"])])
    upper = np.array([float(flat["limits.max_steer_rad"]), float(flat["limits.max_rear_slip"])])
    rate_limit = np.array([float(flat["limits.max_steer_rate_radps"]),
                           float(flat["limits.max_rear_slip_rate_ps"])])
    target = np.asarray(lib.trims[m.to_trim].body_state, dtype=float)
    x0 = np.array([0.0, 0.0, 0.0, cut.speed * math.cos(sideslip),
                   cut.speed * math.sin(sideslip), float(yaw_rate)])
    eye = FINITE_DIFFERENCE * np.eye(4)
    c, iterations = np.zeros(4), 0
    while True:  # the nominal stage (column 0) and its four perturbations, integrated at once
        states, inputs = _simulate(dynamics, cut, x0, np.vstack([c, c + eye]), lower, upper)
        ends = states[-1, 3:6, :] - target[:, None]  # (3, 5)
        error = ends[:, 0]
        if np.linalg.norm(error) <= END_TOLERANCE or iterations == MAX_ITERATIONS:
            break
        jacobian = (ends[:, 1:] - ends[:, :1]) / FINITE_DIFFERENCE
        c = c - np.linalg.lstsq(jacobian, error, rcond=None)[0]
        iterations += 1
    state, applied = states[:, :, 0], inputs[:, :, 0]
    norm = float(np.linalg.norm(error))
    alpha = float(np.max(np.abs(dynamics.front_slip_angles(state[:, 3:6].T, applied.T))))
    rates = np.max(np.abs(np.diff(applied, axis=0)) / np.diff(cut.t)[:, None], axis=0)
    if norm > END_TOLERANCE:
        message = (f"the stage from the exact state ends {norm:.2g} from trim {m.to_trim}'s "
                   f"body state after {iterations} iterations (tolerance {END_TOLERANCE:g}): "
                   "the stored cut, straight ahead")
    elif np.any(rates > (1.0 + RATE_MARGIN) * rate_limit):
        message = (f"the stage from the exact state needs input rates {rates.round(3)} over "
                   f"the limits {rate_limit} (+{RATE_MARGIN:.0%}): the stored cut, straight ahead")
    else:
        message = ""
    return EntryResult(not message, message, iterations, norm, cut.t, state, applied,
                       alpha, rates)


def _held(lib: Library, cut: StoredCut) -> StoredCut:
    """``cut`` followed by its end trim, so that it lasts as long as the whole stored maneuver
    (samples every :data:`HOLD_SAMPLE_S` at most, in the trim's input): the correction from
    the exact state then has the maneuver's whole duration, whatever the cut left of it, and
    its input rates stay of the order of the maneuver's own."""
    m = lib.maneuvers[cut.name]
    hold = float(m.duration) - float(cut.t[-1])
    if hold <= 1e-9:
        return cut
    n = math.ceil(hold / HOLD_SAMPLE_S - 1e-9)
    tau = hold * np.arange(1, n + 1) / n
    trim = lib.trims[m.to_trim]
    vx, vy, r = (float(v) for v in trim.body_state)
    end = cut.state[-1]
    psi = end[2] + r * tau  # a straight trim: ψ̇ = 0, the arc is a line
    more = np.c_[end[0] + (vx * np.cos(end[2]) - vy * np.sin(end[2])) * tau,
                 end[1] + (vx * np.sin(end[2]) + vy * np.cos(end[2])) * tau, psi,
                 np.tile(trim.body_state, (n, 1))]
    return StoredCut(cut.name, cut.speed, cut.cut_time, np.r_[cut.t, cut.t[-1] + tau],
                np.vstack([cut.state, more]), np.vstack([cut.inputs, np.tile(trim.input, (n, 1))]))


def _simulate(dynamics: Dynamics, cut: StoredCut, x0: np.ndarray, corrections: np.ndarray,
              lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The stage from ``x0`` (6,) under each row of ``corrections`` (M, 4) at once: states
    (N, 6, M) and the inputs applied at each sample (N, 2, M) (see :func:`integrate_entry`)."""
    t, total = cut.t, float(cut.t[-1])
    x = np.repeat(x0[:, None], corrections.shape[0], axis=1)

    def applied(tau: float, u_ref: np.ndarray) -> np.ndarray:
        s = tau / total
        delta = corrections @ np.array([1.0 - s, 4.0 * s * (1.0 - s), 0.0, 0.0])
        sigma = corrections @ np.array([0.0, 0.0, 1.0 - s, 4.0 * s * (1.0 - s)])
        u = u_ref[:, None] + np.vstack([delta, sigma])
        return np.clip(u, lower[:, None], upper[:, None])

    states, inputs = [x], []
    for k in range(t.size - 1):
        inputs.append(applied(float(t[k]), cut.inputs[k]))
        n = max(1, math.ceil((t[k + 1] - t[k]) / MAX_STEP_S - 1e-9))
        h = (t[k + 1] - t[k]) / n
        for j in range(n):
            s = (j + 0.5) / n  # the input at the step's middle, held over the step
            u = applied(float(t[k] + s * (t[k + 1] - t[k])),
                        (1.0 - s) * cut.inputs[k] + s * cut.inputs[k + 1])
            k1 = dynamics.rate(x, u)
            k2 = dynamics.rate(x + h / 2 * k1, u)
            k3 = dynamics.rate(x + h / 2 * k2, u)
            k4 = dynamics.rate(x + h * k3, u)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        states.append(x)
    inputs.append(applied(total, cut.inputs[-1]))
    return np.array(states), np.array(inputs)


__all__ = ["END_TOLERANCE", "ENTRY_KIND", "SPEED_MATCH_MPS", "EntryResult", "StoredCut",
           "cut_at_speed", "entry_actions", "exact_entry", "integrate_entry", "speed_range",
           "start_trim", "stored_cut", "straight_speeds"]
