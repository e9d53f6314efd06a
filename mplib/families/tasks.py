"""The units of work of ``mplib build``: pure functions of JSON-able inputs.

Each task takes plain data (the vehicle's resolved YAML text, μ, trim states, settings) and
returns a JSON-able dict, so it runs the same in this process, in a process pool or on a
Dask worker, and its result can be cached on disk by the hash of its inputs
(:mod:`mplib.families.cache`).

* :func:`trim_set_task`: every trim of one condition (vehicle, μ); a trim with no
  equilibrium on its branch (beyond the friction limit, a drift with no root) is reported
  and left out.
* :func:`maneuver_task`: one maneuver OCP with its duration search — the shortest duration
  (on a grid of ``search.resolution``) at which the OCP converges with the front tires'
  utilisation at most the margin; a pair with none up to ``search.max_duration`` is
  reported and left out.
* :func:`dp_task`: the DP (eq. 13) of one scenario on one member of the family, solved and
  stored in that member as ``mplib solve-dp`` does (:func:`mplib.pipeline.solve_dp`). It
  takes the paths of the scenario and of the family's ``index.json``, so its workers must
  see the output folder (the other tasks need no file).
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from mplib.config import from_mapping
from mplib.errors import SolveError
from mplib.jsonable import jsonable
from mplib.library import ManeuverRecord, TrimRecord
from mplib.primitives.maneuvers import (
    ManeuverOptimizer,
    ManeuverResult,
    ManeuversConfig,
    ManeuverSpec,
    Trim,
)
from mplib.primitives.trims import TrimSolver, TrimSpec
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import vehicle_from_yaml_text

TASK_VERSION = "2"
"""Part of every task's cache key: bump it when a task's result for the same inputs changes."""

FRONT = slice(0, 2)
"""The front wheels (fl, fr) in the per-wheel order of ``tire_info``."""


def warm_up() -> None:
    """Import everything the tasks use (run by each local worker as it starts, so that its
    first task does not pay for the imports)."""
    import mplib.pipeline  # noqa: F401 (the tasks import it when they run)


def trim_set_task(vehicle_yaml: str, mu: float, specs: list[dict]) -> dict:
    """Solve every trim spec (``TrimSpec`` fields as a dict) at road friction ``mu``.

    Returns
    -------
    dict
        ``{"trims": [record], "left_out": [{"name", "reason"}], "wall_time"}``, each record
        a :func:`record_to_json` of a :class:`~mplib.library.TrimRecord`.
    """
    from mplib.pipeline import trim_record

    t0 = time.perf_counter()
    model = VehicleModel(vehicle_from_yaml_text(vehicle_yaml), mu)
    solver = TrimSolver(model)
    limit = model.params.limits.max_steer_rad
    trims, left_out = [], []
    for fields in specs:
        spec = TrimSpec(**fields)
        try:
            result = solver.solve(spec)
        except SolveError as exc:
            left_out.append({"name": spec.name, "reason": str(exc)})
            continue
        if abs(result.input[0]) > limit:
            left_out.append({"name": spec.name, "reason": (
                f"trim {spec.name!r}: needs front steer {result.input[0]:.3f} rad, beyond "
                f"the steering limit {limit} rad")})
            continue
        record = trim_record(result)
        record.extra["roots_found"] = int(result.n_roots)
        record.extra["utilisation"] = np.asarray(result.utilisation, float)
        trims.append(record_to_json(record))
    return {"trims": trims, "left_out": left_out, "wall_time": time.perf_counter() - t0}


def maneuver_task(vehicle_yaml: str, mu: float, name: str, a: dict, b: dict,
                  settings: dict) -> dict:
    """Find the shortest feasible duration of the maneuver from trim ``a`` to trim ``b``.

    Parameters
    ----------
    vehicle_yaml : str
        The vehicle's resolved YAML text.
    mu : float
        Road friction [-].
    name : str
        Maneuver name.
    a, b : dict
        ``{"name", "body_state", "input", "utilisation"}`` of the end trims (lists).
    settings : dict
        ``{"search", "objective", "feedback", "solver"}`` of the build spec (YAML form).

    Returns
    -------
    dict
        ``{"record": ... or None, "reason", "tries": [[duration, success, status]],
        "wall_time", "margin", "utilisation_reached"}``. The search first brackets: from
        ``max(1 s, min_duration)`` it halves down while solves succeed, or doubles up to
        ``max_duration`` until one does; then it bisects between the longest failure and
        the shortest success down to ``resolution``.
    """
    from mplib.families.spec import Search
    from mplib.pipeline import maneuver_record

    t0 = time.perf_counter()
    model = VehicleModel(vehicle_from_yaml_text(vehicle_yaml), mu)
    search = from_mapping(Search, settings["search"], "search:")
    config = from_mapping(ManeuversConfig, {
        "vehicle": "-", "mu": mu, "objective": settings["objective"],
        "feedback": settings["feedback"], "solver": settings["solver"],
        "maneuvers": [{"name": name, "from_trim": a["name"], "to_trim": b["name"],
                       "duration": search.max_duration}]}, "build:")
    optimizer = ManeuverOptimizer(model, config)
    ta = Trim(a["name"], np.asarray(a["body_state"]), np.asarray(a["input"]))
    tb = Trim(b["name"], np.asarray(b["body_state"]), np.asarray(b["input"]))
    front_limit = max(search.margin, *a["utilisation"][FRONT], *b["utilisation"][FRONT])
    bound = [front_limit, front_limit, math.inf, math.inf]
    solved: dict[float, ManeuverResult] = {}
    tries = []

    def on_grid(duration: float) -> float:
        duration = min(search.max_duration, max(search.min_duration, duration))
        steps = max(1, round(duration / search.resolution))
        return float(f"{min(search.max_duration, steps * search.resolution):.6g}")

    def attempt(duration: float) -> bool:
        if duration not in solved:
            spec = ManeuverSpec(name=name, from_trim=a["name"], to_trim=b["name"],
                                duration=duration)
            r = optimizer.solve(spec, ta, tb, max_utilisation=bound)
            solved[duration] = r
            tries.append([duration, bool(r.success), r.status])
        return solved[duration].success

    good, bad = _bracket(attempt, on_grid, search)
    if good is None:
        last = solved[max(solved)]
        return {"record": None, "tries": tries, "wall_time": time.perf_counter() - t0,
                "margin": front_limit, "utilisation_reached": None,
                "reason": (f"no feasible maneuver up to {search.max_duration:g} s (front "
                           f"utilisation ≤ {front_limit:.3g}); last try: {last.status}: "
                           f"{last.message}")}
    while bad is not None:
        mid = on_grid((good + bad) / 2)
        if mid in (good, bad):
            break
        if attempt(mid):
            good = mid
        else:
            bad = mid
    result = solved[good]
    info = model.tire_info.map(result.state.shape[0])(result.state[:, 3:6].T, result.input.T)
    util = np.asarray(info[5]).max(axis=1)
    record = maneuver_record(result, good)
    record.extra.update({
        "utilisation_margin": float(front_limit),
        "front_utilisation_max": float(util[FRONT].max()),
        "rear_utilisation_max": float(util[2:].max()),
        "duration_tries": len(tries),
        "search_time_s": round(time.perf_counter() - t0, 3),
    })
    return {"record": record_to_json(record), "tries": tries, "reason": "",
            "wall_time": time.perf_counter() - t0, "margin": float(front_limit),
            "utilisation_reached": float(util[FRONT].max())}


def dp_task(scenario: str, index: str, vehicle: str | None = None) -> dict:
    """Solve the DP of a scenario on the family member for its μ and store its value function.

    Parameters
    ----------
    scenario : str
        The scenario file.
    index : str
        The family's ``index.json``: the member is chosen from it as at run time (the
        highest μ not above the scenario's), and written as ``solve-dp`` writes (atomically,
        under its lock, refused if its primitives changed while solving).
    vehicle : str, optional
        A vehicle file that takes the place of the scenario's own (``scenarios_vehicle:
        family``).

    Returns
    -------
    dict
        ``{"scenario", "library" (the member's file), "J_start" (None if ∞), "reason" (""
        if the start reaches the target, else :func:`mplib.pipeline.start_value`'s),
        "iterations", "reachable_fraction", "solve_time_s", "wall_time"}``.
    """
    from mplib.pipeline import solve_dp, start_value
    from mplib.scenario.load import load_scenario

    t0 = time.perf_counter()
    build = solve_dp(load_scenario(scenario, None if vehicle is None else Path(vehicle)),
                     index)
    j, reason = start_value(build)
    return {"scenario": build.loaded.scenario.name, "library": str(build.path),
            "J_start": j if math.isfinite(j) else None, "reason": reason,
            "iterations": int(build.value.iterations),
            "reachable_fraction": float(build.value.reachable_fraction),
            "solve_time_s": round(float(build.value.wall_time), 3),
            "wall_time": time.perf_counter() - t0}


def _bracket(attempt, on_grid, search) -> tuple[float | None, float | None]:
    """(shortest success found, longest failure below it or None), or (None, _) when no
    duration up to ``search.max_duration`` succeeds."""
    good = on_grid(max(1.0, search.min_duration))
    if attempt(good):
        while True:
            d = on_grid(good / 2)
            if d == good:
                return good, None
            if not attempt(d):
                return good, d
            good = d
    bad = good
    while bad < search.max_duration:
        d = on_grid(bad * 2)
        if attempt(d):
            return d, bad
        bad = d
    return None, bad


# --- JSON form of library records -------------------------------------------------------


def record_to_json(record: TrimRecord | ManeuverRecord) -> dict:
    """A library record as JSON-able data (arrays as nested lists; complex as [re, im];
    floats round-trip exactly through ``json``)."""
    out = {}
    for f in dataclasses.fields(record):
        out[f.name] = _tagged(getattr(record, f.name))
    return out


def _tagged(value):
    """The cache's encoding: an array as ``{"array": ...}`` or ``{"complex": [[re, im], ...]}``
    (so it decodes back to an array), non-finite floats kept."""
    if isinstance(value, np.ndarray):
        return {"complex" if np.iscomplexobj(value) else "array": jsonable(value, finite=False)}
    if isinstance(value, dict):
        return {k: _tagged(v) for k, v in value.items()}
    return jsonable(value, finite=False)


def _from_jsonable(value):
    if isinstance(value, dict):
        if set(value) == {"array"}:
            return np.asarray(value["array"], float)
        if set(value) == {"complex"}:
            pairs = np.asarray(value["complex"], float)
            return pairs[..., 0] + 1j * pairs[..., 1]
        return {k: _from_jsonable(v) for k, v in value.items()}
    return value


def trim_from_json(data: dict) -> TrimRecord:
    """Inverse of :func:`record_to_json` for a trim."""
    return TrimRecord(**{k: _from_jsonable(v) for k, v in data.items()})


def maneuver_from_json(data: dict) -> ManeuverRecord:
    """Inverse of :func:`record_to_json` for a maneuver."""
    return ManeuverRecord(**{k: _from_jsonable(v) for k, v in data.items()})
