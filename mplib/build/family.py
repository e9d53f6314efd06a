"""``mplib build``: a library per road friction from a build spec, with an index.

The build runs in two phases of tasks (:mod:`mplib.build.tasks`): the trim set of each μ,
then each maneuver OCP with its duration search. Every task's result is cached by the hash
of its inputs (:mod:`mplib.build.cache`), so a rerun skips finished tasks; a failed task is
reported and the others still land. Then each library is written (atomically, with the
existing writers), checked as a hybrid automaton, and ``DIR/index.json`` lists them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from mplib import interrupts
from mplib.build.cache import Cache, task_key, write_text_atomic
from mplib.build.executor import Executor, LocalExecutor
from mplib.build.spec import (
    LoadedSpec,
    auto_pairs,
    maneuver_name,
    mu_tag,
    trim_specs,
)
from mplib.build.tasks import (
    dp_task,
    maneuver_from_json,
    maneuver_task,
    trim_from_json,
    trim_set_task,
)
from mplib.config import dump_yaml, to_mapping
from mplib.errors import ConfigError, LibraryError, MplibError, WriteRefused
from mplib.library import (
    atomic_write,
    config_hash,
    read_library,
    write_group_dict,
    write_maneuver,
    write_root,
    write_trim,
)
from mplib.library.content import primitives_hash
from mplib.library.family import read_index
from mplib.library.schema import SCHEMA_VERSION, VF_FORMAT, VF_FORMAT_VERSION
from mplib.planning.automaton import Automaton
from mplib.planning.scenario import LoadedScenario, load_scenario
from mplib.primitives.maneuvers import ManeuversConfig, ManeuverSpec
from mplib.primitives.trims import TrimsConfig
from mplib.resources import is_shipped
from mplib.vehicle.model import VehicleModel
from mplib.vehicle.params import load_vehicle

INDEX_NAME = "index.json"
"""The family index in the output folder."""

CACHE_NAME = ".cache"
"""The task cache in the output folder (unless ``--cache`` names another)."""


@dataclass
class TaskOutcome:
    """How one task ended: ``status`` is ``done``, ``cached`` or ``failed``."""

    name: str
    kind: str
    status: str
    message: str = ""
    wall_time: float = 0.0
    result: dict | None = None
    key: str = ""
    """The cache key: the hash of the task's inputs."""


@dataclass
class LeftOut:
    """A trim or maneuver the build left out (it does not exist, or no duration worked)."""

    mu: float
    kind: str
    name: str
    reason: str


@dataclass
class Member:
    """One library of the family."""

    path: Path
    mu: float
    speeds: list[float]
    trims: list[str]
    maneuvers: dict[str, dict]
    cannot_leave: list[str]
    cannot_reach: list[str]


@dataclass
class FamilyBuild:
    """What :func:`build_family` produced."""

    index: Path
    members: list[Member]
    outcomes: list[TaskOutcome]
    left_out: list[LeftOut]
    wall_time: float
    workers: int
    notes: list[str] = field(default_factory=list)
    value_functions: list[dict] = field(default_factory=list)
    """Per scenario of the spec: ``{"scenario", "library", "mu", "status" (solved,
    unreachable, failed), "J_start", "reason"}``."""

    @property
    def failed(self) -> list[TaskOutcome]:
        return [o for o in self.outcomes if o.status == "failed"]

    def counts(self) -> dict[str, int]:
        return {s: sum(o.status == s for o in self.outcomes) for s in ("done", "cached",
                                                                         "failed")}


Progress = Callable[[TaskOutcome | None, dict[str, int]], None]
"""Called with each finished task (None when a phase starts) and the counts so far:
``total``, ``done``, ``cached``, ``failed``, ``running``."""


def build_family(loaded: LoadedSpec, out: str | Path, *, executor: Executor | None = None,
                 workers: int | None = None, cache: str | Path | None = None,
                 force: bool = False, progress: Progress | None = None) -> FamilyBuild:
    """Build one library per μ of a spec into folder ``out`` and write ``out/index.json``.

    Parameters
    ----------
    loaded : LoadedSpec
        From :func:`mplib.build.spec.load_spec`.
    out : path
        Output folder (created if missing).
    executor : Executor, optional
        Where tasks run (default: a :class:`~mplib.build.executor.LocalExecutor` of
        ``workers`` processes, closed at the end).
    cache : path, optional
        Task cache folder (default ``out/.cache``).
    force : bool
        Replace library files in ``out`` that an earlier build did not write.
    progress : callable, optional
        See :data:`Progress`.

    Raises
    ------
    WriteRefused
        ``out`` is shipped, not a folder, or holds a library file of the same name that
        no earlier build wrote (unless ``force``).
    """
    t0 = time.perf_counter()
    folder = _output_folder(Path(out))
    own = _previous_members(folder)
    paths = {mu: folder / f"{loaded.vehicle.params.name}_{mu_tag(mu)}.h5"
             for mu in loaded.spec.mu}
    for p in paths.values():
        if p.exists() and p.name not in own and not force:
            raise WriteRefused(f"{p}: exists and was not written by a build into {folder}; "
                               "refusing to replace it (use --force to replace it)")
    store = Cache(cache if cache is not None else folder / CACHE_NAME)
    owned = executor is None
    executor = executor or LocalExecutor(workers)
    runner = _Runner(executor, store, progress)
    spec, vehicle_yaml = loaded.spec, loaded.vehicle.resolved_yaml
    left_out: list[LeftOut] = []
    try:
        trim_sets = runner.run([
            (f"trims mu={mu:g}", "trims", trim_set_task,
             (vehicle_yaml, mu, [to_mapping(s) for s in trim_specs(spec, mu)]))
            for mu in spec.mu])
        trims_of, inputs_of = {}, {}
        for mu, outcome in zip(spec.mu, trim_sets, strict=True):
            if outcome.result is None:
                continue
            inputs_of[mu] = [outcome.key]
            trims_of[mu] = {t["name"]: t for t in outcome.result["trims"]}
            left_out += [LeftOut(mu, "trim", x["name"], x["reason"])
                         for x in outcome.result["left_out"]]
        jobs, where = [], []
        settings = {k: to_mapping(getattr(spec, k))
                    for k in ("search", "objective", "feedback", "solver")}
        for mu, trims in trims_of.items():
            for a, b in _pairs(loaded, mu, trims, left_out):
                name = maneuver_name(a, b)
                jobs.append((f"{name} mu={mu:g}", "maneuver", maneuver_task,
                             (vehicle_yaml, mu, name, _end(trims[a]), _end(trims[b]),
                              settings)))
                where.append((mu, name))
        # longest first (a drift's or a speed change's search takes ~10x a turn's), so the
        # last tasks to finish are short ones and no worker idles behind a long one
        order = sorted(range(len(jobs)), key=lambda i: -_expected_cost(jobs[i][3]))
        jobs, where = [jobs[i] for i in order], [where[i] for i in order]
        maneuvers_of: dict[float, list[dict]] = {mu: [] for mu in trims_of}
        for (mu, name), outcome in zip(where, runner.run(jobs), strict=True):
            inputs_of[mu].append(outcome.key if outcome.result is not None else "failed")
            if outcome.result is None:
                continue
            if outcome.result["record"] is None:
                left_out.append(LeftOut(mu, "maneuver", name, outcome.result["reason"]))
            else:
                maneuvers_of[mu].append(outcome.result["record"])
        scenarios, unloaded = _load_scenarios(loaded, runner)
        own_scenarios = {sc.scenario.name for sc in scenarios}
        written = _Written(store.folder)
        members = []
        for mu in trims_of:
            key = task_key("member", (loaded.library_hash, sorted(inputs_of[mu])))
            member = written.unchanged(paths[mu], key)
            if member is None:
                if paths[mu].name in own and not force:
                    _refuse_losing_value_functions(paths[mu], own_scenarios)
                member = _write_member(loaded, paths[mu], mu, trims_of[mu], maneuvers_of[mu],
                                       force or paths[mu].name in own)
                written.record(member, key)
            members.append(member)
        index = folder / INDEX_NAME
        write_text_atomic(index, json.dumps(family_index(loaded, folder, members), indent=2))
        interrupts.record_written(index)
        value_functions = unloaded + _solve_scenarios(scenarios, index, members, runner)
    finally:
        if owned:
            executor.close()
    return FamilyBuild(index, members, runner.outcomes, left_out, time.perf_counter() - t0,
                       executor.workers, value_functions=value_functions)


def _load_scenarios(loaded: LoadedSpec, runner: _Runner
                    ) -> tuple[list[LoadedScenario], list[dict]]:
    """The spec's scenarios; one that does not load, or is of another vehicle, is a failed
    DP task (its report entry is the second list)."""
    out, failed = [], []
    for path in loaded.scenarios:
        try:
            sc = load_scenario(path)
            if load_vehicle(sc.vehicle_path).hash != loaded.vehicle.hash:
                raise ConfigError(f"{path}: vehicle: {sc.scenario.vehicle!r} is not the "
                                  f"family's vehicle ({loaded.vehicle.params.name}, "
                                  f"{loaded.vehicle.path})")
        except MplibError as exc:
            runner.fail(f"dp {path.stem}", "dp", str(exc))
            failed.append({"scenario": path.stem, "library": None, "mu": None,
                           "status": "failed", "J_start": None, "reason": str(exc)})
            continue
        out.append(sc)
    return out, failed


def _solve_scenarios(scenarios: list[LoadedScenario], index: Path, members: list[Member],
                     runner: _Runner) -> list[dict]:
    """One DP task per scenario, on the member the family gives for its μ (as at run time),
    after that member is written; cached by the scenario's planning hash, its start and the
    member's primitives hash (a hit counts only if the member still holds that value
    function). Returns the ``value_functions`` of the report."""
    family = read_index(index)
    by_path = {m.path.resolve(): m for m in members}
    report, jobs, where, hashes = [], [], [], {}
    for sc in scenarios:
        name = sc.scenario.name
        try:
            chosen = family.member_for(sc.scenario.mu)
        except LibraryError as exc:
            runner.fail(f"dp {name}", "dp", str(exc))
            report.append({"scenario": name, "library": None, "mu": None,
                           "status": "failed", "J_start": None, "reason": str(exc)})
            continue
        member = by_path[Path(chosen["path"]).resolve()]
        if member.path not in hashes:
            hashes[member.path] = primitives_hash(read_library(member.path))
        primitives = hashes[member.path]
        jobs.append((f"dp {name} mu={member.mu:g}", "dp", dp_task,
                     (str(sc.path.resolve()), str(index.resolve()))))
        where.append((sc, member, primitives, task_key("dp", (
            sc.planning_hash, primitives, to_mapping(sc.scenario.start)))))

    def fresh(i: int) -> bool:
        sc, member, primitives, _ = where[i]
        return _value_function_attrs(member.path, sc.scenario.name) == {
            "scenario_hash": sc.planning_hash, "primitives_hash": primitives,
            VF_FORMAT: VF_FORMAT_VERSION}

    outcomes = runner.run(jobs, keys=[w[3] for w in where], fresh=fresh)
    for (sc, member, _, _), outcome in zip(where, outcomes, strict=True):
        entry = {"scenario": sc.scenario.name, "library": member.path.name, "mu": member.mu}
        if outcome.result is None:
            entry.update(status="failed", J_start=None, reason=outcome.message)
        else:
            reason = outcome.result["reason"]
            entry.update(status="unreachable" if reason else "solved",
                         J_start=outcome.result["J_start"], reason=reason)
            outcome.message = reason
        report.append(entry)
    return report


def _value_function_attrs(path: Path, scenario: str) -> dict | None:
    """The ``scenario_hash`` and ``primitives_hash`` a library's value function of
    ``scenario`` was solved for, and its ``format_version`` (None if it holds none)."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            group = f.get(f"value_functions/{scenario}")
            if group is None:
                return None
            return {k: (v.decode() if isinstance(v, bytes) else v)
                    for k, v in group.attrs.items() if k in ("scenario_hash",
                                                             "primitives_hash", VF_FORMAT)}
    except OSError:
        return None


class _Runner:
    """Runs a list of tasks through the cache and an executor, reporting progress."""

    def __init__(self, executor: Executor, cache: Cache, progress: Progress | None) -> None:
        self.executor, self.cache, self.progress = executor, cache, progress
        self.outcomes: list[TaskOutcome] = []
        self.counts = {"total": 0, "done": 0, "cached": 0, "failed": 0, "running": 0}

    def run(self, jobs: list[tuple[str, str, Callable, tuple]], keys: list[str] | None = None,
            fresh: Callable[[int], bool] | None = None) -> list[TaskOutcome]:
        """Run ``(name, kind, fn, args)`` jobs; ``keys`` are their cache keys (default: the
        hash of kind and args); a cache hit counts only if ``fresh(i)`` (default: always)."""
        results: list[TaskOutcome | None] = [None] * len(jobs)
        if keys is None:
            keys = [task_key(kind, args) for _, kind, _, args in jobs]
        self.counts["total"] += len(jobs)
        todo = []
        for i, ((name, kind, _, _), key) in enumerate(zip(jobs, keys, strict=True)):
            hit = self.cache.get(key)
            if hit is not None and (fresh is None or fresh(i)):
                results[i] = self._finish(TaskOutcome(name, kind, "cached", "", 0.0, hit,
                                                      key))
            else:
                todo.append(i)
        self.counts["running"] = min(len(todo), self.executor.workers)
        if self.progress is not None:
            self.progress(None, dict(self.counts))
        calls = [(jobs[i][2], jobs[i][3]) for i in todo]
        left = len(todo)
        for j, result, error in self.executor.run(calls):
            interrupts.check()
            i = todo[j]
            name, kind = jobs[i][0], jobs[i][1]
            left -= 1
            self.counts["running"] = min(left, self.executor.workers)
            if error is not None:
                outcome = TaskOutcome(name, kind, "failed", error, key=keys[i])
            else:
                self.cache.put(keys[i], name, result)
                outcome = TaskOutcome(name, kind, "done", "", result.get("wall_time", 0.0),
                                      result, keys[i])
            results[i] = self._finish(outcome)
        return results

    def fail(self, name: str, kind: str, message: str) -> TaskOutcome:
        """Report a task that failed before it could run."""
        self.counts["total"] += 1
        return self._finish(TaskOutcome(name, kind, "failed", message))

    def _finish(self, outcome: TaskOutcome) -> TaskOutcome:
        self.outcomes.append(outcome)
        self.counts[outcome.status] += 1
        if self.progress is not None:
            self.progress(outcome, dict(self.counts))
        return outcome


class _Written:
    """What this cache's builds wrote: per library file, the hash of the tasks it was made
    of, the file's sha256 and its :class:`Member`, so a rerun with every task cached leaves
    an unchanged library as it is instead of writing it again."""

    NAME = "members.json"

    def __init__(self, folder: Path) -> None:
        self.path = folder / self.NAME
        try:
            self.entries = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            self.entries = {}

    def unchanged(self, path: Path, key: str) -> Member | None:
        """The member if ``path`` still holds what the tasks of ``key`` made: the same file,
        or the same primitives (a value function added since by ``solve-dp`` is kept)."""
        entry = self.entries.get(str(path.resolve()))
        if not isinstance(entry, dict) or entry.get("key") != key or not path.is_file():
            return None
        if _file_sha256(path) != entry.get("sha256"):
            try:
                same = primitives_hash(read_library(path)) == entry.get("primitives")
            except LibraryError:
                same = False
            if not same:
                return None
        fields = dict(entry["member"], path=path)
        return Member(**fields)

    def record(self, member: Member, key: str) -> None:
        fields = dataclasses.asdict(member)
        fields.pop("path")
        self.entries[str(member.path.resolve())] = {
            "key": key, "sha256": _file_sha256(member.path),
            "primitives": primitives_hash(read_library(member.path)), "member": fields}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(self.path, json.dumps(self.entries))


def _file_sha256(path: Path) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def _expected_cost(args: tuple) -> float:
    """A rough rank of a maneuver task's run time: the change of speed and of sideslip."""
    a, b = args[3], args[4]
    speed = abs(a["body_state"][0] - b["body_state"][0])
    slip = abs(a["body_state"][1] / a["body_state"][0] - b["body_state"][1] / b["body_state"][0])
    return speed + 20.0 * slip


def _end(trim: dict) -> dict:
    """The part of a trim record a maneuver task needs."""
    t = trim_from_json(trim)
    return {"name": t.name, "body_state": t.body_state.tolist(), "input": t.input.tolist(),
            "utilisation": list(map(float, t.extra["utilisation"]))}


def _pairs(loaded: LoadedSpec, mu: float, trims: dict[str, dict],
           left_out: list[LeftOut]) -> list[tuple[str, str]]:
    spec = loaded.spec
    if spec.maneuvers == "auto":
        speeds = {n: trim_from_json(t).body_state[0] for n, t in trims.items()}
        return auto_pairs(spec, speeds)
    asked = [t.name for t in trim_specs(spec, mu)]
    pairs = []
    for p in spec.maneuvers:
        for end in (p.from_trim, p.to_trim):
            if end not in asked:
                raise ConfigError(f"{loaded.path}: maneuvers: trim {end!r} is not one the "
                                  f"spec builds (it builds: {', '.join(asked)})")
        missing = [e for e in (p.from_trim, p.to_trim) if e not in trims]
        if missing:
            left_out.append(LeftOut(mu, "maneuver", maneuver_name(p.from_trim, p.to_trim),
                                    f"trim {missing[0]!r} does not exist at mu = {mu:g}"))
        else:
            pairs.append((p.from_trim, p.to_trim))
    return pairs


def _write_member(loaded: LoadedSpec, path: Path, mu: float, trims: dict[str, dict],
                  maneuvers: list[dict], overwrite: bool) -> Member:
    """Write one library (as ``mplib trims`` + ``mplib maneuvers`` would) and check it."""
    from mplib.pipeline import clothoid_data

    spec, vehicle = loaded.spec, loaded.vehicle
    trim_records = [trim_from_json(t) for t in trims.values()]
    maneuver_records = [maneuver_from_json(m) for m in maneuvers]
    kept = set(trims)
    trims_config = TrimsConfig(vehicle=str(vehicle.path), mu=mu, trims=[
        s for s in trim_specs(spec, mu) if s.name in kept])
    configs = {"vehicle": vehicle.resolved_yaml, "build": loaded.library_yaml,
               "trims": dump_yaml(trims_config)}
    if maneuver_records:
        configs["maneuvers"] = dump_yaml(ManeuversConfig(
            vehicle=str(vehicle.path), mu=mu, objective=spec.objective,
            feedback=spec.feedback, solver=spec.solver, clothoid=spec.clothoid,
            maneuvers=[ManeuverSpec(name=m.name, from_trim=m.from_trim, to_trim=m.to_trim,
                                    duration=m.duration) for m in maneuver_records]))
    clothoid = clothoid_data(VehicleModel(vehicle.params, mu), spec.clothoid)
    with atomic_write(path, overwrite=overwrite, inputs=[loaded.path, vehicle.path]) as f:
        write_root(f, mu=mu, vehicle_hash=vehicle.hash,
                   config_hash=config_hash([configs[k] for k in sorted(configs)]),
                   configs=configs, vehicle=vehicle.params.flat())
        for t in trim_records:
            write_trim(f, t)
        for m in maneuver_records:
            write_maneuver(f, m)
        write_group_dict(f, "/clothoid", **clothoid)
    automaton = Automaton.from_library(read_library(path))
    speeds = sorted({float(t.body_state[0]) for t in trim_records
                     if t.name.startswith("straight_") and t.name != "straight_slow"})
    return Member(path, mu, speeds, [t.name for t in trim_records],
                  {m.name: {"from": m.from_trim, "to": m.to_trim, "duration": m.duration,
                            "margin": m.extra.get("utilisation_margin"),
                            "utilisation_reached": m.extra.get("front_utilisation_max"),
                            "search_time_s": m.extra.get("search_time_s")}
                   for m in maneuver_records},
                  automaton.cannot_leave, automaton.cannot_reach)


def _refuse_losing_value_functions(path: Path, own: set[str]) -> None:
    """A library of an earlier build that has value functions since (``solve-dp``) is not
    replaced by one without them, unless ``--force``; those of the spec's own scenarios
    (``own``) are solved again after it is written."""
    try:
        held = [n for n in read_library(path).value_functions if n not in own]
    except LibraryError:
        return
    if held:
        raise WriteRefused(f"{path}: holds the value functions {', '.join(held)}, which the "
                           "rebuilt library would not keep; refusing to replace it (use "
                           "--force to replace it)")


def family_index(loaded: LoadedSpec, folder: Path, members: list[Member]) -> dict:
    """The content of ``index.json`` (paths relative to the index)."""
    return {
        "spec_hash": loaded.hash,
        "schema_version": SCHEMA_VERSION,
        "libraries": [{
            "path": m.path.relative_to(folder).as_posix(), "mu": m.mu,
            "vehicle": loaded.vehicle.params.name, "vehicle_hash": loaded.vehicle.hash,
            "speeds": m.speeds, "trims": m.trims, "maneuvers": m.maneuvers,
        } for m in members],
    }


def _output_folder(folder: Path) -> Path:
    if is_shipped(folder):
        raise WriteRefused(f"{folder}: is shipped with mplib and never written")
    if folder.exists() and not folder.is_dir():
        raise WriteRefused(f"{folder}: exists and is not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _previous_members(folder: Path) -> set[str]:
    """File names of the libraries an earlier build listed in ``folder/index.json``."""
    with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
        data = json.loads((folder / INDEX_NAME).read_text(encoding="utf-8"))
        return {Path(m["path"]).name for m in data["libraries"]}
    return set()

