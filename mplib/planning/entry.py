"""The entry stage: from a start speed that is no trim's into a trim of the library (numpy only).

A CommonRoad planning problem starts at any speed v0 [m/s]; the library's trims hold a few.
The plan's first stage is then cut from a stored straight speed change a → b whose speed
passes v0 (a slower and b faster, or the reverse): the maneuver from the first instant t*
its speed ‖(ẋ, ẏ)‖ equals v0 on. It starts at the start pose, heading and speed exactly,
and the rest of it is the stored optimal maneuver, so it ends in trim b as the maneuver
does. Every such cut is offered to the planner at the start node (a braking one and an
accelerating one where both exist); the search picks. A start speed within
:data:`SPEED_MATCH_MPS` of a trim's starts in that trim, with no entry stage.

docs/planning.md says why this design (and not an online OCP from the exact state).
"""

from __future__ import annotations

import math

import numpy as np

from mplib.library import Library
from mplib.planning.actions import Action, is_straight, sampled_action

SPEED_MATCH_MPS = 1e-6
"""A start speed this close [m/s] to a straight trim's speed starts in that trim."""

STRAIGHT_TOL = 1e-3
"""A speed change is straight when its lateral displacement [m] and heading change [rad] are
below this."""

ENTRY_KIND = "entry"
"""The ``kind`` of an entry action (a plan's first segment, ``kind: entry``)."""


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


def entry_actions(lib: Library, speed: float, maneuvers: list[str]) -> list[Action]:
    """Every entry stage at start speed ``speed`` [m/s]: the straight speed changes among
    ``maneuvers`` (names in ``lib``) whose speed passes ``speed``, each cut at the first such
    instant (:func:`cut_at_speed`)."""
    out = []
    for name in maneuvers:
        m = lib.maneuvers[name]
        if m.from_trim == m.to_trim or not (is_straight(lib.trims[m.from_trim].body_state)
                                            and is_straight(lib.trims[m.to_trim].body_state)):
            continue
        if abs(m.displacement[1]) > STRAIGHT_TOL or abs(m.displacement[2]) > STRAIGHT_TOL:
            continue
        cut = cut_at_speed(lib, name, speed)
        if cut is not None:
            out.append(cut)
    return out


def cut_at_speed(lib: Library, name: str, speed: float) -> Action | None:
    """Maneuver ``name`` from the first instant t* [s] its speed ‖(ẋ, ẏ)‖ equals ``speed``
    [m/s] on, as an action from the pose (0, 0, 0) at t* (None if its speed never does).

    The state at t* is interpolated linearly between the two stored samples around it, its
    body velocity (ẋ, ẏ) scaled to the norm ``speed`` exactly (a relative change of the
    order of the interpolation error). ``params``: ``maneuver`` (the stored one),
    ``start_speed`` [m/s] and ``cut_time`` t* [s]; the action's ``from_trim`` is the
    maneuver's (the stage is its tail).
    """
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
    return sampled_action(ENTRY_KIND, name, m.from_trim, m.to_trim, t, state, inputs,
                          float(m.alpha_max), float(m.duration) - t_cut,
                          {"maneuver": name, "start_speed": float(speed), "cut_time": t_cut})


__all__ = ["ENTRY_KIND", "SPEED_MATCH_MPS", "cut_at_speed", "entry_actions", "speed_range",
           "start_trim", "straight_speeds"]
