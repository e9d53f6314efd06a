"""The planner's action set, built from a library (numpy only).

An :class:`Action` is one stage of eq. 13 from a trim: coasting in the trim for a time τ
from the coasting-time grid (eq. 5), a stored maneuver (eq. 7), or a clothoid lane change
p10 with its (a, L) (eq. 8–10). Each carries its path sampled in the frame of its start
pose — the planner places it with the SE(2) group action — and the body velocities along
it, so the costs of eq. 11–12 are integrated along the actual trajectory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mplib.errors import LibraryError
from mplib.library import Library
from mplib.planning.motion import trim_arc
from mplib.primitives import clothoid as cl

CLOTHOID_NAME = "clothoid_lane_change"
"""Name of the parameterised lane change p10 in allow/exclude lists."""

SAMPLE_SPACING_M = 1.0
"""Target spacing of path samples for collision checks and cost integrals [m]."""
MAX_SAMPLE_STEP_S = 0.1
"""Longest time between the samples of a stored maneuver [s]: a launch or a stop drives less
than a metre, and a written trajectory interpolates its position between samples (one
sample per metre put a stop from 2 m/s at constant speed, which the checker's kinematic
feasibility refuses)."""


@dataclass(frozen=True)
class Action:
    """One planner stage from trim ``from_trim`` to trim ``to_trim``.

    Attributes
    ----------
    kind : str
        ``coast``, ``maneuver`` or ``clothoid``.
    name : str
        Maneuver name, ``coast`` or ``clothoid_lane_change``.
    from_trim, to_trim : str
    duration : float
        [s].
    times : ndarray (S,)
        Sample times from 0 to ``duration`` [s].
    path : ndarray (S, 3)
        Poses [X, Y, ψ] at the samples, relative to the start pose (0, 0, 0).
    body : ndarray (S, 3)
        Body velocities [ẋ, ẏ, ψ̇] at the samples.
    inputs : ndarray (S, 2)
        Feed-forward inputs [δ_f, σ_r] at the samples.
    alpha_max : float
        Largest front slip angle along the action [rad] (0 for coasting: not costed).
    params : dict
        ``tau`` for coasting; ``a``, ``L`` for clothoids.
    """

    kind: str
    name: str
    from_trim: str
    to_trim: str
    duration: float
    times: np.ndarray
    path: np.ndarray
    body: np.ndarray
    inputs: np.ndarray
    alpha_max: float
    params: dict = field(default_factory=dict)

    @property
    def displacement(self) -> np.ndarray:
        """[ΔX, ΔY, Δψ] in the start pose's frame."""
        return self.path[-1]

    @property
    def label(self) -> str:
        """Short human-readable description."""
        if self.kind == "coast":
            return f"coast {self.params['tau']:g} s in {self.from_trim}"
        if self.kind == "clothoid":
            side = "right" if self.params.get("mirror") else "left"
            return f"clothoid {side} a={self.params['a']:.4f} L={self.params['L']:.1f}"
        return self.name


def _resample(times: np.ndarray, values: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(times[0], times[-1], n)
    return t, np.stack([np.interp(t, times, values[:, i]) for i in range(values.shape[1])], 1)


def is_straight(body_state: np.ndarray) -> bool:
    """A trim with no yaw rate and no lateral velocity (where p10 may start and end)."""
    return abs(body_state[1]) < 1e-6 and abs(body_state[2]) < 1e-6


def coast_action(lib: Library, trim: str, tau: float) -> Action:
    """Coasting for ``tau`` [s] in ``trim`` (eq. 5, exact arc)."""
    t = lib.trims[trim]
    n = max(2, math.ceil(abs(t.body_state[0]) * tau / SAMPLE_SPACING_M) + 1)
    times = np.linspace(0.0, tau, n)
    path = trim_arc(t.body_state, np.zeros(3), times)
    return Action("coast", "coast", trim, trim, float(tau), times, path,
                  np.tile(t.body_state, (n, 1)), np.tile(t.input, (n, 1)), 0.0, {"tau": tau})


def maneuver_action(lib: Library, name: str) -> Action:
    """A stored maneuver, resampled to about one sample per metre."""
    m = lib.maneuvers[name]
    return sampled_action("maneuver", name, m.from_trim, m.to_trim, m.t, m.state, m.input,
                          float(m.alpha_max), float(m.duration))


def sampled_action(kind: str, name: str, from_trim: str, to_trim: str, t: np.ndarray,
                   state: np.ndarray, inputs: np.ndarray, alpha_max: float, duration: float,
                   params: dict | None = None) -> Action:
    """An action of ``duration`` [s] from samples at ``t`` [s] from 0, ``state`` (N, 6)
    [X, Y, ψ, ẋ, ẏ, ψ̇] from the pose (0, 0, 0) and ``inputs`` (N, 2) [δ_f, σ_r], resampled to
    about one sample per metre and at least one every :data:`MAX_SAMPLE_STEP_S`."""
    length = float(np.sum(np.hypot(*np.diff(state[:, :2], axis=0).T)))
    n = max(2, math.ceil(length / SAMPLE_SPACING_M) + 1,
            math.ceil((t[-1] - t[0]) / MAX_SAMPLE_STEP_S) + 1)
    times, states = _resample(t, np.c_[state, inputs], n)
    return Action(kind, name, from_trim, to_trim, duration, times,
                  states[:, :3], states[:, 3:6], states[:, 6:8], alpha_max, params or {})


def clothoid_alpha_max(lib: Library, a: float | np.ndarray, L: float | np.ndarray,
                       speed: float) -> np.ndarray:
    """α_max of clothoid lane changes at ``speed`` [m/s] from the library's steady-turn table.

    The peak lateral acceleration ẋ²·2a²L is looked up in ``/clothoid/alpha_front``
    (front slip angle of the steady turn, interpolated in speed and acceleration); NaN
    beyond the tires' capability.

    Raises
    ------
    LibraryError
        The library has no ``/clothoid`` group.
    """
    if lib.clothoid is None:
        raise LibraryError(f"{lib.path}: no /clothoid group (run mplib maneuvers first)")
    d = lib.clothoid["datasets"]
    speeds, accels, table = d["k_sample_speeds"], d["alpha_lateral_accels"], d["alpha_front"]
    ay = cl.peak_lateral_acceleration(a, L, speed)
    if speed <= speeds[0]:
        row = table[0]
    elif speed >= speeds[-1]:
        row = table[-1]
    else:  # linear in the table, so blending the two speeds' rows first is exact
        j = int(np.searchsorted(speeds, speed)) - 1
        w = (speed - speeds[j]) / (speeds[j + 1] - speeds[j])
        row = (1 - w) * table[j] + w * table[j + 1]
    return np.interp(ay, accels, row, right=np.nan)


def clothoid_action(lib: Library, trim: str, a: float, L: float) -> Action:
    """The four-clothoid lane change (a, L) tracked at ``trim``'s speed, back into ``trim``."""
    t = lib.trims[trim]
    speed = float(t.body_state[0])
    n = max(5, math.ceil(4 * L / SAMPLE_SPACING_M) + 1)
    p = cl.lane_change_path(a, L, n)
    times = p.s / speed
    body = np.stack([np.full(n, speed), np.zeros(n), speed * p.kappa], axis=1)
    inputs = np.tile(t.input, (n, 1))
    inputs[:, 0] += lib_wheelbase(lib) * p.kappa  # kinematic feed-forward steer
    alpha = float(clothoid_alpha_max(lib, np.float64(a), np.float64(L), speed))
    return Action("clothoid", CLOTHOID_NAME, trim, trim, float(times[-1]), times,
                  np.stack([p.X, p.Y, p.psi], axis=1), body, inputs, alpha,
                  {"a": float(a), "L": float(L)})


def lib_wheelbase(lib: Library) -> float:
    """a + b of the library's vehicle [m]."""
    return float(lib.vehicle["cg_to_front_m"]) + float(lib.vehicle["cg_to_rear_m"])


def build_actions(lib: Library, allowed, coast_times: list[float],
                  clothoid_offsets: list[float], clothoid_lengths: list[float],
                  trims: list[str] | None = None) -> dict[str, list[Action]]:
    """Every action per trim: coasting times, allowed maneuvers, and DP clothoids.

    Parameters
    ----------
    lib : Library
    allowed : callable
        ``allowed(name) -> bool`` for maneuver names and ``clothoid_lane_change``.
    coast_times : list of float
        The coasting-time grid τ_q [s]; 0 is skipped (a maneuver starts right away).
    clothoid_offsets : list of float
        Lateral offsets ΔY [m] of the clothoid lane changes offered to the DP.
    clothoid_lengths : list of float
        Piece lengths L [m]; for each (ΔY, L) the a that gives ΔY is solved, and pairs that
        are out of reach or violate eq. 10 at the trim's speed are dropped.
    trims : list of str, optional
        Trims to plan in (default: every trim reachable through allowed maneuvers).

    Returns
    -------
    dict
        Trim name -> its actions.
    """
    names = [n for n in lib.maneuvers if allowed(n)]
    if trims is None:
        ends = [lib.maneuvers[n].from_trim for n in names] + [lib.maneuvers[n].to_trim
                                                              for n in names]
        trims = list(dict.fromkeys(ends))
    actions: dict[str, list[Action]] = {q: [] for q in trims}
    k = float(lib.clothoid["attrs"]["k_lateral"]) if lib.clothoid else None
    for q in trims:
        actions[q] += [coast_action(lib, q, tau) for tau in coast_times if tau > 0]
        actions[q] += [maneuver_action(lib, n) for n in names
                       if lib.maneuvers[n].from_trim == q and lib.maneuvers[n].to_trim in actions]
        body = lib.trims[q].body_state
        # a lane change at rest moves nowhere (and eq. 10's speed bound needs ẋ > 0)
        if k is None or not allowed(CLOTHOID_NAME) or not is_straight(body) or body[0] <= 0:
            continue
        for dy in clothoid_offsets:
            for L in clothoid_lengths:
                a = float(cl.solve_a_for_offset(L, abs(dy)))
                if not math.isfinite(a) or not cl.is_feasible(a, L, k, lib.mu, body[0]):
                    continue
                act = clothoid_action(lib, q, a, L)
                if dy < 0:
                    act = mirrored(act)
                if math.isfinite(act.alpha_max):
                    actions[q].append(act)
    return actions


def mirrored(act: Action) -> Action:
    """The mirror image (Y, ψ, ẏ, ψ̇, δ_f negated) of an action."""
    flip3 = np.array([1.0, -1.0, -1.0])
    params = dict(act.params)
    if "a" in params:
        params["mirror"] = True
    return Action(act.kind, act.name, act.from_trim, act.to_trim, act.duration, act.times,
                  act.path * flip3, act.body * flip3, act.inputs * np.array([-1.0, 1.0]),
                  act.alpha_max, params)
