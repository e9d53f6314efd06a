"""A closed-loop run's summary: the typed record behind ``mplib simulate --json``.

:class:`SimSummary` is what :func:`~mplib.sim.closed_loop.simulate` returns as
``SimResult.summary``; its fields are the keys of docs/run-format.md#summary, in the same
order. :meth:`SimSummary.to_json` gives the object ``--json`` prints and the run file's
``summary_json`` holds; :meth:`SimSummary.from_json` reads it back (``mplib plot``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from mplib.jsonable import jsonable

QUERY_STATUSES = ("planned", "kept previous plan", "braking", "not followed")
"""What a query led to: a new plan followed; no plan within the time limit, the previous one
followed on; no feasible plan, braking (or braking on); a plan not followed (before a
takeover, or infeasible without braking recovery)."""


@dataclass(frozen=True)
class ObstacleAt:
    """A moving obstacle at one logged step: ``{obstacle, t_s}`` of the summary."""

    obstacle: int
    """Its index in the scenario's ``obstacles`` list."""
    t_s: float
    """The step's time [s]."""

    @classmethod
    def from_json(cls, data: dict[str, Any] | None) -> ObstacleAt | None:
        return None if data is None else cls(data["obstacle"], data["t_s"])


@dataclass(frozen=True)
class MovingObstaclesSummary:
    """The summary's ``moving_obstacles``: clearance to them where they are at the same time,
    measured as the planner and the CommonRoad checker judge them: the body rectangle's exact
    distance to a rectangle or a disc (the covering circles' to any other polygon); run
    files before 1.5 hold the covering circles' distance."""

    count: int
    min_clearance_m: float | None
    """Smallest clearance [m] to a moving obstacle; None if none existed during the run."""
    nearest: ObstacleAt | None
    """Where :attr:`min_clearance_m` is."""
    collision: bool
    first_collision: ObstacleAt | None
    """The first step at which the body overlaps a moving obstacle."""

    @classmethod
    def from_json(cls, data: dict[str, Any] | None) -> MovingObstaclesSummary | None:
        if data is None:
            return None
        return cls(data["count"], data["min_clearance_m"],
                   ObstacleAt.from_json(data["nearest"]), data["collision"],
                   ObstacleAt.from_json(data["first_collision"]))


@dataclass(frozen=True)
class QueryRecord:
    """One planner query of the closed loop (an item of the summary's ``queries.items``)."""

    t_s: float
    """Scenario time of the query [s]."""
    status: str
    """One of :data:`QUERY_STATUSES`."""
    time_s: float
    """Wall time of the search [s]."""
    expansions: int
    passes: int
    hit_limit: bool
    """The query's time limit stopped the search."""
    incumbent: str = "none"
    """The plan followed until then, from the query's state, as the search's first plan:
    ``none`` (none given: the first query, braking, a maneuver in progress, a pop-up
    obstacle), ``blocked`` (no longer clear, or no longer ending in the goal), ``improved``
    (the search found a cheaper plan) or ``kept`` (it is the plan: the query's status is
    ``kept previous plan``, and the car follows it from where it is)."""

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> QueryRecord:
        return cls(**{f.name: data[f.name] for f in fields(cls) if f.name in data})


@dataclass(frozen=True)
class QueryStatistics:
    """The summary's ``queries``: every query and the replanning queries' times."""

    time_limit_s: float
    """The limit of each replanning query [s] (``sim.plan_time_limit_s`` or its default)."""
    count: int
    hit_limit: int
    """How many queries the limit stopped."""
    replan_ms_median: float | None
    """Median time [ms] of the replanning queries (those after the first); None if none."""
    replan_ms_p95: float | None
    replan_ms_max: float | None
    first_ms: float | None
    """Time [ms] of the first query (the offline plan, without a time limit)."""
    statuses: dict[str, int]
    """How many queries had each status of :data:`QUERY_STATUSES`."""
    items: tuple[QueryRecord, ...]

    @classmethod
    def from_json(cls, data: dict[str, Any] | None) -> QueryStatistics | None:
        if data is None:
            return None
        figures = {f.name: data[f.name] for f in fields(cls)}
        return cls(**{**figures, "statuses": dict(data["statuses"]),
                      "items": tuple(QueryRecord.from_json(q) for q in data["items"])})


@dataclass(frozen=True)
class ExpectMiss:
    """An ``expect:`` key the run missed (an item of the summary's ``expect_misses``)."""

    key: str
    """The ``expect:`` key, e.g. ``min_clearance_m_min``."""
    expected: bool | list[float] | str
    """The boolean, the interval, or the bound as text (``"≥ 0.5"``)."""
    got: Any
    """The run's figure (None where the run has none)."""

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> ExpectMiss:
        return cls(data["key"], data["expected"], data["got"])


@dataclass(frozen=True)
class SimSummary:
    """A closed-loop run's figures (keys, units and meaning in docs/run-format.md#summary).

    The fields read back from a run file of an older 1.x format that did not record them
    are None: ``time_limit_reached`` (before 1.4) and ``queries`` (before 1.3).
    """

    scenario: str
    driver: str
    reached_target: bool
    time_to_target_s: float | None
    time_limit_reached: bool | None
    plan_arrival_time_s: float | None
    left_road: bool
    collision: bool
    min_clearance_m: float | None
    moving_obstacles: MovingObstaclesSummary | None
    max_tracking_error_m: float | None
    rms_tracking_error_m: float | None
    max_front_slip_deg: float | None
    max_sideslip_deg: float | None
    drift_time_s: float
    takeover: bool
    takeover_time_s: float | None
    plan_alpha_max_deg: float | None
    braked: bool
    mpc_ms_median: float
    mpc_ms_p99: float
    mpc_ms_max: float
    mpc_failures: int
    realtime_factor: float | None
    steps: int
    wall_time_s: float
    queries: QueryStatistics | None
    events: tuple[tuple[float, str], ...]
    """``(t [s], text)`` in time order."""
    library_mu: float
    plant: dict[str, Any]
    """The simulated car's settings (:meth:`mplib.sim.plant.Plant.describe`)."""
    expect_met: bool
    expect_misses: tuple[ExpectMiss, ...]

    def to_json(self) -> dict[str, Any]:
        """What ``mplib simulate --json`` prints (NaN and ±∞ as null)."""
        return jsonable(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> SimSummary:
        """The summary of :meth:`to_json` (a run file's ``summary_json``) read back; keys a
        later 1.x format adds are ignored.

        Raises
        ------
        KeyError
            A key every 1.1 run file has is missing.
        """
        nested: dict[str, Any] = {
            "time_limit_reached": data.get("time_limit_reached"),
            "plan_arrival_time_s": data.get("plan_arrival_time_s"),
            "moving_obstacles": MovingObstaclesSummary.from_json(data.get("moving_obstacles")),
            "queries": QueryStatistics.from_json(data.get("queries")),
            "events": tuple((t, text) for t, text in data["events"]),
            "expect_misses": tuple(ExpectMiss.from_json(m) for m in data["expect_misses"]),
        }
        return cls(**{f.name: nested[f.name] if f.name in nested else data[f.name]
                      for f in fields(cls)})
