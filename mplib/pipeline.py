"""The build pipeline as a Python API: configs in, library files out.

The CLI (:mod:`mplib.cli`) is a thin shell over these functions; each writes its
library atomically, so a failed run leaves the previous file untouched.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mplib.errors import ConfigError, MemoryBudgetError, SolveError, WriteRefused
from mplib.jsonable import jsonable
from mplib.library import (
    Library,
    ManeuverRecord,
    TrimRecord,
    atomic_update,
    check_replaceable,
    config_hash,
    read_library,
    write_group_dict,
    write_library,
    write_maneuver,
)
from mplib.library.content import primitives_hash
from mplib.library.index import family_member
from mplib.library.reader import library_of, stale_value_function_files, value_function_files
from mplib.library.schema import GROUP_VALUE_FUNCTIONS
from mplib.library.value_function import ValueFunctionRecord
from mplib.library.writer import drop_value_function_files
from mplib.planning.dp import ValueFunction, ValueProblem
from mplib.planning.dp import solve as dp_solve
from mplib.planning.problem import is_static, value_problem
from mplib.progress import Progress, Step
from mplib.resources import library_file, working_library
from mplib.scenario.load import LoadedScenario, load_scenario
from mplib.vehicle.params import LoadedConfig, LoadedVehicle, load_vehicle

if TYPE_CHECKING:  # imported where they run: CasADi and SciPy's optimisers cost ~0.7 s to
    # import, which solve-dp and plan (numpy and h5py only) need not pay
    from mplib.primitives.maneuvers import LoadedManeuversConfig, ManeuverResult
    from mplib.primitives.trims import LoadedTrimsConfig, TrimResult
    from mplib.vehicle.model import VehicleModel


def trim_record(result: TrimResult) -> TrimRecord:
    """The library record of a solved trim."""
    return TrimRecord(
        name=result.name,
        body_state=np.asarray(result.body_state, float),
        input=np.asarray(result.input, float),
        eigenvalues=np.asarray(result.eigenvalues, complex),
        stable=bool(result.stable),
        residual=float(result.residual),
        paper_id=result.paper_id,
        extra={
            "sideslip_rad": float(result.sideslip_rad),
            "front_slip_angle_rad": float(result.front_slip_angle_rad),
            "rear_slip_angle_rad": float(result.rear_slip_angle_rad),
            "max_utilisation": float(np.max(result.utilisation)),
        },
    )


@dataclass
class TrimsBuild:
    """What :func:`build_trims` produced."""

    loaded: LoadedTrimsConfig
    model: VehicleModel
    results: list[TrimResult]
    path: Path | None
    dropped: list[str] = field(default_factory=list)
    """The value functions beside the replaced library that went with it (solved from other
    primitives than the new library's; ``overwrite`` only)."""

    def to_json(self) -> dict[str, Any]:
        """What ``mplib trims --json`` prints: the library, μ, the vehicle, each trim and the
        value functions dropped with the library it replaced."""
        return {"library": str(self.path) if self.path else None, "mu": self.loaded.config.mu,
                "vehicle": self.loaded.vehicle.params.name,
                "trims": [r.to_json() for r in self.results],
                "dropped_value_functions": self.dropped}


def build_trims(config: str | Path | LoadedTrimsConfig, out: str | Path | None,
                progress: Progress | None = None, *,
                overwrite: bool = False) -> TrimsBuild:
    """Solve a trims config and (if ``out`` is given) write a new library file.

    Parameters
    ----------
    config : path or LoadedTrimsConfig
        A ``configs/trims/*.yaml`` file, or one already loaded.
    out : path or None
        Library file to write (atomically); ``None`` solves without writing.
    progress : Progress, optional
        See :func:`mplib.primitives.trims.solve_trims`.
    overwrite : bool
        Replace ``out`` even if it holds more than trims (maneuvers, value functions), is a
        file of another kind, or is one of the configs (see
        :func:`~mplib.library.writer.atomic_write`). Shipped files are never replaced.

    Raises
    ------
    ConfigError, SolveError, LibraryError, WriteRefused
    """
    from mplib.primitives.trims import load_trims_config, solve_trims
    from mplib.vehicle.model import VehicleModel

    loaded = config if isinstance(config, LoadedConfig) else load_trims_config(config)
    path = None
    if out is not None:
        path = Path(out)
        check_replaceable(path, kind="library", overwrite=overwrite,
                          inputs=[loaded.path, loaded.vehicle.path])
    model = VehicleModel(loaded.vehicle.params, loaded.config.mu)
    results = solve_trims(loaded, model, progress=progress)
    dropped: list[str] = []
    if path is not None:
        held = set(value_function_files(path))
        write_library(path, mu=loaded.config.mu, vehicle_hash=loaded.vehicle.hash,
                      configs={"vehicle": loaded.vehicle.resolved_yaml,
                               "trims": loaded.resolved_yaml},
                      vehicle=loaded.vehicle.params.flat(),
                      trims=[trim_record(r) for r in results], overwrite=overwrite,
                      inputs=[loaded.path, loaded.vehicle.path])
        dropped = sorted(held - set(value_function_files(path)))
    return TrimsBuild(loaded, model, results, path, dropped)


@dataclass
class ManeuversBuild:
    """What :func:`build_maneuvers` produced."""

    loaded: LoadedManeuversConfig
    model: VehicleModel
    results: list[ManeuverResult]
    lateral_coefficient: float
    path: Path
    note: str | None = None
    """Why ``path`` is not the library that was named (a shipped library's working copy)."""
    dropped: list[str] = field(default_factory=list)
    """The value functions dropped (solved from other primitives; ``overwrite`` only)."""

    @property
    def failed(self) -> list[ManeuverResult]:
        """Maneuvers whose NLP or closed-loop replay failed (not stored)."""
        return [r for r in self.results if not r.success]


def maneuver_record(result: ManeuverResult, duration: float) -> ManeuverRecord:
    """The library record of a solved maneuver."""
    return ManeuverRecord(
        name=result.name, t=result.t, state=result.state, input=result.input,
        displacement=result.displacement, feedback_gain=result.feedback_gain,
        from_trim=result.from_trim, to_trim=result.to_trim, duration=float(duration),
        alpha_max=result.alpha_max, paper_id=result.paper_id,
        landing_error=result.landing_error, status=result.status,
        iterations=result.iterations,
        extra={"input_rate": result.input_rate, "homotopy_steps": result.homotopy_steps,
               "perturbed_landing_errors": np.asarray(result.perturbed_landing_errors, float),
               "tolerated_speed_error_mps": float(result.tolerated_speed_error_mps),
               "solve_time_s": round(result.wall_time, 3), "max_violation": result.max_violation},
    )


def check_library_matches(lib: Library, vehicle: LoadedVehicle, mu: float, config: Path,
                          fix: str = "") -> None:
    """Refuse a library built for another vehicle or μ than ``config`` asks for (naming both;
    ``fix`` is appended to a vehicle mismatch: how to run ``config`` on the library)."""
    if lib.vehicle_hash != vehicle.hash:
        raise ConfigError(
            f"{lib.path}: built for vehicle {lib.vehicle.get('name', '?')!r} "
            f"(hash {lib.vehicle_hash[:12]}), but {config} asks for {vehicle.params.name!r} "
            f"(hash {vehicle.hash[:12]}){fix}"
        )
    if abs(lib.mu - mu) > 1e-12:
        raise ConfigError(f"{lib.path}: built for mu = {lib.mu}, but {config} asks for mu = {mu}")


def build_maneuvers(config: str | Path, library: str | Path, *, keep_going: bool = False,
                    progress: Progress | None = None,
                    overwrite: bool = False) -> ManeuversBuild:
    """Compute every maneuver of a maneuvers config and store them in an existing library.

    The library is rewritten atomically: its trims are kept, ``/maneuvers`` is replaced by
    the maneuvers of this config, ``/clothoid`` gets the eq. 10 coefficient and the (a, L)
    bounds. A value function stays if the new primitives are those it was solved from (its
    ``primitives_hash``); one solved from other primitives is refused, naming it, and
    nothing is written, unless ``overwrite`` (then it is dropped).

    Parameters
    ----------
    config : path
        A ``configs/maneuvers/*.yaml`` file.
    library : path
        A library written by :func:`build_trims` for the same vehicle and μ (or a shipped
        library's name). A shipped library is not written: its working copy in the current
        folder is (see :func:`mplib.resources.working_library`).
    keep_going : bool
        Store the maneuvers that succeeded even when some fail; otherwise the first
        failure raises and nothing is written.
    progress : callable, optional
        Called with each :class:`ManeuverResult` as it is finished.
    overwrite : bool
        Drop the value functions solved from other primitives (``--force``).

    Raises
    ------
    ConfigError
        Vehicle or μ mismatch, or a maneuver whose trim is not in the library.
    SolveError
        A maneuver failed and ``keep_going`` is false.
    WriteRefused
        The new primitives would invalidate value functions and ``overwrite`` is false.
    """
    from mplib.primitives.maneuvers import (
        ManeuverOptimizer,
        Trim,
        check_endpoints,
        clothoid_data,
        load_maneuvers_config,
    )
    from mplib.vehicle.model import VehicleModel

    loaded = load_maneuvers_config(config)
    files = working_library(library_file(library))
    lib = read_library(files.read)
    check_library_matches(lib, loaded.vehicle, loaded.config.mu, loaded.path)
    trims = {n: Trim(n, t.body_state, t.input) for n, t in lib.trims.items()}
    for spec in loaded.config.maneuvers:
        check_endpoints(spec, trims)
    model = VehicleModel(loaded.vehicle.params, loaded.config.mu)
    optimizer = ManeuverOptimizer(model, loaded.config)
    results: list[ManeuverResult] = []
    specs = loaded.config.maneuvers
    if progress is not None:
        progress(Step("maneuvers", 0, len(specs)))
    for spec in specs:
        result = optimizer.solve(spec, trims[spec.from_trim], trims[spec.to_trim])
        results.append(result)
        if progress is not None:
            progress(Step("maneuvers", len(results), len(specs), item=result))
        if not result.success and not keep_going:
            raise SolveError(f"maneuver {spec.name!r} failed (status {result.status}): "
                             f"{result.message}; nothing was written")
    clothoid = clothoid_data(model, loaded.config.clothoid)
    durations = {s.name: s.duration for s in loaded.config.maneuvers}
    configs = dict(lib.configs, maneuvers=loaded.resolved_yaml)
    library = files.for_writing()
    with atomic_update(library) as f:
        if "maneuvers" in f:
            del f["maneuvers"]
        for r in results:
            if r.success:
                write_maneuver(f, maneuver_record(r, durations[r.name]))
        write_group_dict(f, "/clothoid", **clothoid)
        f.attrs["maneuvers_yaml"] = loaded.resolved_yaml
        f.attrs["config_hash"] = config_hash([configs[k_] for k_ in sorted(configs)])
        dropped = _stale_value_functions(f, library, loaded.path, overwrite)
    drop_value_function_files(library, dropped)
    return ManeuversBuild(loaded, model, results, clothoid["attrs"]["k_lateral"],
                          Path(library), files.note, dropped)


def _stale_value_functions(f, library: Path, config: Path, overwrite: bool) -> list[str]:
    """Drop from the file being written the value functions solved from other primitives
    than it now holds (only if ``overwrite``: else refuse, naming them), and name those in
    files of their own beside ``library`` (which the caller deletes once the file is
    installed); returns the names of both, those in the file first."""
    now = primitives_hash(library_of(f))
    group = f.get(GROUP_VALUE_FUNCTIONS)
    held = [] if group is None else [name for name, vf in group.items()
                                     if _text(vf.attrs.get("primitives_hash")) != now]
    stale = list(dict.fromkeys(held + stale_value_function_files(library, now)))
    if stale and not overwrite:
        raise WriteRefused(
            f"{library}: the maneuvers of {config} change the primitives the value functions "
            f"{', '.join(stale)} were solved from; refusing to drop them, nothing was written "
            "(use --force to drop them, or --library another copy)")
    for name in held:
        del group[name]
    if group is not None and not len(group):
        del f[GROUP_VALUE_FUNCTIONS]
    return stale


def _text(value) -> str | None:
    return value.decode() if isinstance(value, bytes) else value


@dataclass
class DPBuild:
    """What :func:`solve_dp` produced."""

    loaded: LoadedScenario
    problem: ValueProblem
    value: ValueFunction
    path: Path | None
    static: tuple[ValueProblem, ValueFunction] | None = None
    """The value function without the pop-up obstacles (if the scenario has any)."""
    note: str | None = None
    """Why ``path`` is not the library that was named (a family's member, a shipped
    library's working copy)."""
    stage_times: dict[str, float] | None = None
    """Seconds per stage, keys :data:`STAGES` (``write`` 0 without writing)."""
    file: Path | None = None
    """The value-function file written beside ``path``
    (:func:`~mplib.library.schema.value_function_file`), None without writing."""

    def to_json(self) -> dict[str, Any]:
        """What ``mplib solve-dp --json`` prints: the grid, the solve (sweeps, residual,
        ``converged``, ``status``), memory and times, and J at the scenario's start."""
        v, p = self.value, self.problem
        start = self.loaded.scenario.start
        j_start, why = start_value(self)
        return jsonable({
            "library": str(self.path), "scenario": self.loaded.scenario.name,
            "value_function_file": None if self.file is None else str(self.file),
            "scenario_hash": self.loaded.planning_hash, "grid": list(p.shape),
            "states_box": math.prod(p.shape), "states_indexed": v.J.size,
            "columns_indexed": p.state_shape[1],
            "grid_axes": {"x": [float(p.x[0]), float(p.x[-1]), float(p.x[1] - p.x[0])],
                          "y": [float(p.y[0]), float(p.y[-1]), float(p.y[1] - p.y[0])],
                          "psi_step_deg": 360.0 / p.psi.size},
            "trims": p.trims, "actions": sum(len(p.actions[q]) for q in p.trims),
            "iterations": v.iterations, "residual": v.residual,
            "converged": v.converged, "status": v.status,
            "free_fraction": v.free_fraction, "reachable_fraction": v.reachable_fraction,
            "peak_memory_mb": v.memory_bytes / 2**20, "solve_s": v.wall_time,
            "stage_times_s": self.stage_times,
            "start": {"pose": start.pose, "trim": start.trim, "J": j_start,
                      "unreachable_reason": why or None},
        })


STAGES = ("import", "rasters", "transitions", "sweeps", "write")
"""The stages of :func:`solve_dp` that it times: reading the scenario, the library and the
vehicle (with the caller's ``import_s``); the problem (the field rasters, the drivable area
and the target check); placing, checking and pricing the actions; value iteration; storing
the value function. With pop-up obstacles each stage sums both value functions."""


DEFAULT_DP_MEMORY_MB = 4096.0
"""Default memory budget of one DP solve [MiB] (``solve-dp --max-memory-mb``)."""


@contextmanager
def _import_hint(loaded: LoadedScenario) -> Iterator[None]:
    """A :class:`MemoryBudgetError` on a CommonRoad import also names the import's remedy:
    ``mplib commonroad import`` sizes the grid to a solve-dp budget (``--dp-budget-s``), so
    only an import made with ``--dp-budget-s inf`` (or edited) gets here; on a user's own
    scenario the grid is the user's, and the error stays as it is."""
    try:
        yield
    except MemoryBudgetError as exc:
        if loaded.scenario.source is None:
            raise
        raise MemoryBudgetError(
            f"{exc}; {loaded.path.name} is a CommonRoad import, whose grid the import sizes "
            "to a solve-dp budget: a smaller `mplib commonroad import --dp-budget-s` "
            "coarsens it") from None


def solve_dp(scenario: str | Path | LoadedScenario, library: str | Path | None = None, *,
             write: bool = True,
             progress: Progress | None = None,
             on_problem: Callable[[ValueProblem, int], None] | None = None,
             max_memory_mb: float | None = DEFAULT_DP_MEMORY_MB, reference: bool = False,
             import_s: float = 0.0) -> DPBuild:
    """Solve eq. 13 for a scenario and store ``/value_functions/<scenario name>`` in its own
    file beside the library (:func:`~mplib.library.schema.value_function_file`).

    Parameters
    ----------
    scenario : path or LoadedScenario
        A ``configs/scenarios/*.yaml`` file, or a scenario already loaded (e.g. a
        CommonRoad file imported in memory).
    library : path, optional
        Default: the scenario's ``library``. A shipped library is not written: its working
        copy in the current folder is (:func:`mplib.resources.working_library`).
    write : bool
        Store the value function in its file beside the library (atomically, under the
        library's lock, without copying or changing the library; refused if the library's
        trims or maneuvers changed while solving).
    progress : Progress, optional
        Told the ``"transitions"`` and ``"sweeps"`` steps of :func:`mplib.planning.dp.solve`,
        counted on across the solves (with pop-up obstacles, a second one without them).
    on_problem : callable, optional
        Called with the problem and the number of solves (2 with pop-up obstacles, else 1)
        before solving.
    max_memory_mb : float or None
        Refuse, before allocating, a grid whose DP needs more [MiB]; None: no limit.
    reference : bool
        Build the problem by today's brute-force methods (see :func:`value_problem`): the
        same J and best actions, slower.
    import_s : float
        Time the caller already spent reading the scenario (a CommonRoad file imported in
        memory) [s], counted in the ``import`` stage (:data:`STAGES`).

    Raises
    ------
    ConfigError
        Scenario invalid, its μ or vehicle differ from the library's, or it cannot give a
        useful value function (an ``allow`` pattern that matches nothing, a target set off
        the road or off the grid, a start off the grid).
    MemoryBudgetError
        The grid is beyond ``max_memory_mb``.
    """
    clock = time.perf_counter()
    loaded = scenario if isinstance(scenario, LoadedScenario) else load_scenario(scenario)
    path, member_note = _scenario_library(loaded, library)
    files = working_library(path)
    lib = read_library(files.read, value_functions=())
    solved_from = primitives_hash(lib)
    vehicle = load_vehicle(loaded.vehicle_path)
    # a family's member has the highest μ not above the scenario's, by its choice
    check_library_matches(lib, vehicle, loaded.scenario.mu if member_note is None else lib.mu,
                          loaded.path, fix=f"; to run the scenario on it, copy it (mplib init "
                          f"copies the shipped ones) and set its `vehicle:` to the file of "
                          f"{lib.vehicle.get('name', '?')!r} the library was built from")
    budget = None if max_memory_mb is None else max_memory_mb * 2**20
    stages = dict.fromkeys(STAGES, 0.0)
    stages["import"] = import_s + time.perf_counter() - clock
    clock = time.perf_counter()
    with _import_hint(loaded):
        problem = value_problem(lib, loaded, max_memory_bytes=budget, reference=reference)
        stages["rasters"] += time.perf_counter() - clock
        popups = not all(is_static(o) for o in loaded.scenario.world.obstacles.items)
        if on_problem is not None:
            on_problem(problem, 2 if popups else 1)
        counted = None if progress is None else _CountedOn(progress, 2 if popups else 1)
        value = dp_solve(problem, progress=counted, max_memory_bytes=budget)
        static = None
        if popups:
            clock = time.perf_counter()
            static_problem = value_problem(lib, loaded, static_only=True, max_memory_bytes=budget,
                                           area=problem.area, reference=reference)
            stages["rasters"] += time.perf_counter() - clock
            if counted is not None:
                counted.next_solve()
            static = (static_problem, dp_solve(static_problem, progress=counted,
                                               max_memory_bytes=budget))
    for solved in [value] + ([static[1]] if static else []):
        for stage, seconds in solved.stage_times.items():
            stages[stage] += seconds
    written = file = None
    if write:
        clock = time.perf_counter()
        written = files.for_writing()
        record = value_function_record(loaded, problem, value, static, solved_from)
        stages["write"] = time.perf_counter() - clock
        file = record.write(written, stage_times=stages,
                     identity=lib.identity if files.read == written else None)
        stages["write"] = time.perf_counter() - clock
    notes = [member_note, files.note if write else None]
    return DPBuild(loaded, problem, value, written, static,
                   "; ".join(n for n in notes if n) or None, stages, file)


class _CountedOn:
    """One progress for the ``solves`` DP solves of a scenario: each stage counts on from
    the earlier solves, its total the sum of theirs."""

    def __init__(self, progress: Progress, solves: int) -> None:
        self.progress, self.solves = progress, solves
        self.base: dict[str, int] = {}
        self.last: dict[str, int] = {}

    def __call__(self, step: Step, /) -> None:
        self.last[step.stage] = step.done
        total = None if step.total is None else step.total * self.solves
        self.progress(replace(step, done=self.base.get(step.stage, 0) + step.done,
                              total=total))

    def next_solve(self) -> None:
        for stage, done in self.last.items():
            self.base[stage] = self.base.get(stage, 0) + done
        self.last = {}


def start_value(build: DPBuild) -> tuple[float, str]:
    """J at the scenario's start, and why it is ∞ ("" when finite).

    The reasons, in the order checked: the start is outside the grid, its footprint is off
    the road or on an obstacle, or too little of its interpolation weight lies on grid
    corners from which the target is reachable (``grid.min_reachable_weight``).
    """
    p, start = build.problem, build.loaded.scenario.start
    q = p.trims.index(start.trim)
    J = build.value.J.astype(float)
    value = float(p.value_at(J, np.asarray([start.pose], float), np.array([q]))[0])
    if np.isfinite(value):
        return value, ""
    where = f"the start {start.pose} in {start.trim}"
    idx, w, inside = p.interpolation(np.asarray([start.pose], float))
    if not inside[0]:
        return value, f"{where} is outside the DP grid (grid.x, grid.y)"
    if not p.costs.body_free(np.asarray([start.pose], float))[0]:
        return value, f"{where}: the footprint leaves the road or touches an obstacle"
    reachable = (idx[0] >= 0) & np.isfinite(J[q].ravel().take(idx[0]))
    share = float(w[0][reachable].sum())
    return value, (
        f"{where} is unreachable: {int(reachable.sum())} of its 8 grid corners reach the "
        f"target, {100 * share:.0f} % of its interpolation weight (grid.min_reachable_weight "
        f"{100 * p.min_reachable_weight:.0f} %); {100 * build.value.reachable_fraction:.1f} % "
        "of the free grid states reach the target")


def plan_scenario(loaded: LoadedScenario, library: str | Path, *, pose=None,
                  trim: str | None = None, exclude: list[str] | None = None,
                  max_expansions: int = 400, time_limit_s: float | None = None):
    """Plan a scenario from its start (or ``pose``, ``trim``) with its stored value function,
    as ``mplib plan`` does: from scenario time 0, around its moving obstacles.

    Parameters
    ----------
    loaded : LoadedScenario
    library : path
        The library file holding the scenario's value function (not an index).
    pose : array (3,), optional
        Start pose [X m, Y m, ψ rad] (default: the scenario's, with its ``start.speed``,
        ``start.yaw_rate`` and ``start.sideslip``: the plan's entry stage starts at them).
    trim : str, optional
        Start trim (default: the scenario's). A given ``pose`` starts in ``trim`` itself.
    exclude : list of str, optional
        Primitives not to use (names or globs), see :meth:`Planner.load`.
    max_expansions : int
        States the search may expand.
    time_limit_s : float, optional
        Wall-time budget of the search in (X, Y, ψ, q, t) [s].

    Returns
    -------
    (Planner, Plan)
        ``Plan.feasible`` false with its ``reason`` when there is no plan.

    Raises
    ------
    LibraryError
        The value function is missing or was solved for another scenario, μ or vehicle.
    """
    from mplib.planning.planner import Planner

    scen = loaded.scenario
    planner = Planner.load(library, scen.name, scenario_hash=loaded.planning_hash, mu=scen.mu,
                           vehicle_hash=load_vehicle(loaded.vehicle_path).hash,
                           exclude=exclude)
    result = planner.plan(list(scen.start.pose if pose is None else pose),
                          scen.start.trim if trim is None else trim,
                          speed=scen.start.speed if pose is None else None,
                          yaw_rate=scen.start.yaw_rate or 0.0,
                          sideslip=scen.start.sideslip or 0.0,
                          max_expansions=max_expansions, t0=0.0, moving=scen.world.moving,
                          time_limit_s=time_limit_s)
    return planner, result


def _scenario_library(loaded: LoadedScenario, library: str | Path | None
                      ) -> tuple[Path, str | None]:
    """The library of a scenario: ``library``, else its ``library`` key; a family's
    ``index.json`` gives its member for the scenario's μ, and a note saying so."""
    if library is None:
        library = loaded.library_path
    if library is None:
        raise ConfigError(f"{loaded.path}: no library given (use --library or the scenario's "
                          "'library' key)")
    return family_member(library, loaded.scenario.mu)



def library_to_read(loaded: LoadedScenario, library: str | Path | None = None
                    ) -> tuple[Path, list[str]]:
    """The library file a reading command (``plan``, ``simulate``) uses, and notes on it.

    ``library``, else the scenario's ``library`` key; a family's ``index.json`` gives its
    member for the scenario's μ; a shipped library gives its working copy in the current
    folder if there is one (:func:`mplib.resources.working_library`). Each choice that is
    not the file as named comes with a note saying so.

    Raises
    ------
    ConfigError
        No library given and the scenario names none.
    """
    path, member_note = _scenario_library(loaded, library)
    notes = [member_note] if member_note else []
    files = working_library(path)
    if files.read != Path(path) and files.note:
        notes.append(files.note)
    return files.read, notes


def value_function_record(loaded: LoadedScenario, problem: ValueProblem,
                          value: ValueFunction,
                          static: tuple[ValueProblem, ValueFunction] | None,
                          solved_from: str) -> ValueFunctionRecord:
    """The ``/value_functions/<scenario>`` record of a solve (see docs/library-format.md).

    ``solved_from`` is the :func:`~mplib.library.content.primitives_hash` of the library the
    value function was solved from; the record is not written if the library's primitives
    differ by then.
    """
    scen = loaded.scenario
    labels = {q: [a.label for a in problem.actions[q]] for q in problem.trims}
    c = problem.costs
    attrs = {
        "scenario": scen.name, "scenario_hash": loaded.planning_hash,
        "primitives_hash": solved_from,
        "scenario_yaml": loaded.resolved_yaml,
        "mu": scen.mu, "trims": ",".join(problem.trims),
        "action_labels": json.dumps(labels), "iterations": value.iterations,
        "residual": value.residual, "reachable_fraction": value.reachable_fraction,
        "free_fraction": value.free_fraction, "memory_bytes": value.memory_bytes,
        "solve_time_s": round(value.wall_time, 3), "reference_speed": c.v_ref,
        "footprint_radius": c.radius, "coast_times": list(scen.grid.coast_times),
        "min_reachable_weight": problem.min_reachable_weight,
        "target_test": scen.grid.target,
        "clothoid_offsets": scen.clothoid.resolved_offsets(scen.world.road),
        "clothoid_lengths": list(scen.clothoid.lengths),
        "allowed_maneuvers": ",".join(n for n in problem.actions_names()),
        "weights": json.dumps(asdict(c.w)),
        "target": json.dumps({**asdict(scen.target),
                              "time_step": None if scen.source is None
                              else scen.source.time_step}),
        "start": json.dumps({"pose": scen.start.pose, "trim": scen.start.trim}),
        "road_blocked": value.road_blocked, "obstacle_blocked": value.obstacle_blocked,
    }
    assert problem.area is not None  # made by ValueProblem.__post_init__
    datasets = {"x": problem.x, "y": problem.y, "psi": problem.psi,
                "columns": problem.area.columns, "J": value.J,
                "best_action": value.best_action, "footprint_offsets": c.offsets,
                **c.fields.to_datasets()}
    if static is not None:
        datasets["J_static"] = static[1].J
        datasets["best_action_static"] = static[1].best_action
        datasets["fields/obstacle_distance_static"] = (
            static[0].costs.fields.data[1].astype(np.float32))
    return ValueFunctionRecord(scen.name, attrs, datasets)
