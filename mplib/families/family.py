"""``mplib build``: a library per road friction from a build spec, with an index.

The build is a graph of tasks (:mod:`mplib.families.tasks`): the trim set of each μ, each
maneuver OCP with its duration search, each scenario's DP. Each task starts the moment what
it needs has landed (:class:`_Graph`): a μ's library is written (atomically, with the
existing writers, and checked as a hybrid automaton) when its last maneuver lands, and its
DPs start then, while the other μ's maneuvers still run. Every task's result is cached by
the hash of its inputs (:mod:`mplib.families.cache`), so a rerun skips finished tasks; a
failed task is reported and the others still land. ``DIR/index.json`` lists the libraries.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import heapq
import itertools
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mplib import interrupts
from mplib.config import dump_yaml, to_mapping
from mplib.errors import ConfigError, LibraryError, MplibError, WriteRefused
from mplib.families.cache import Cache, task_key
from mplib.families.executor import Executor, LocalExecutor
from mplib.families.spec import (
    LoadedSpec,
    auto_pairs,
    maneuver_name,
    mu_tag,
    trim_specs,
)
from mplib.families.tasks import (
    dp_task,
    maneuver_from_json,
    maneuver_task,
    trim_from_json,
    trim_set_task,
    warm_up,
)
from mplib.files import write_atomically
from mplib.library import read_library, write_library
from mplib.library.content import primitives_hash
from mplib.library.index import INDEX_FORMAT, FamilyIndex
from mplib.library.reader import value_function_attrs
from mplib.library.schema import SCHEMA_VERSION, VF_FORMAT, VF_FORMAT_VERSION
from mplib.library.writer import atomic_text, check_file_replaceable, is_index_file
from mplib.planning.automaton import Automaton
from mplib.primitives.maneuvers import ManeuversConfig, ManeuverSpec, clothoid_data
from mplib.primitives.trims import TrimsConfig
from mplib.progress import Progress, Step
from mplib.resources import is_shipped
from mplib.scenario.load import LoadedScenario, load_scenario
from mplib.vehicle.model import VehicleModel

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
    started: float = 0.0
    """When it was handed to a worker [s since the build started]."""
    finished: float = 0.0
    """When its result came back [s since the build started]."""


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

    def to_json(self) -> dict[str, Any]:
        """What ``mplib build --json`` prints: the index, the libraries, what was left out,
        every task and the value functions."""
        return {
            "index": str(self.index), "wall_time_s": round(self.wall_time, 3),
            "workers": self.workers, "counts": self.counts(),
            "libraries": [{"path": str(m.path), "mu": m.mu, "trims": m.trims,
                           "maneuvers": m.maneuvers, "cannot_leave": m.cannot_leave,
                           "cannot_reach": m.cannot_reach} for m in self.members],
            "left_out": [{"mu": x.mu, "kind": x.kind, "name": x.name, "reason": x.reason}
                         for x in self.left_out],
            "tasks": [{"name": o.name, "kind": o.kind, "status": o.status,
                       "message": o.message, "wall_time_s": round(o.wall_time, 3),
                       "started_s": round(o.started, 3), "finished_s": round(o.finished, 3)}
                      for o in self.outcomes],
            "value_functions": self.value_functions,
        }

    def counts(self) -> dict[str, int]:
        return {s: sum(o.status == s for o in self.outcomes) for s in ("done", "cached",
                                                                         "failed")}


def build_family(loaded: LoadedSpec, out: str | Path, *, executor: Executor | None = None,
                 workers: int | None = None, cache: str | Path | None = None,
                 force: bool = False, progress: Progress | None = None) -> FamilyBuild:
    """Build one library per μ of a spec into folder ``out`` and write ``out/index.json``.

    Parameters
    ----------
    loaded : LoadedSpec
        From :func:`mplib.families.spec.load_spec`.
    out : path
        Output folder (created if missing).
    executor : Executor, optional
        Where tasks run (default: a :class:`~mplib.families.executor.LocalExecutor` of
        ``workers`` processes, closed at the end).
    cache : path, optional
        Task cache folder (default ``out/.cache``).
    force : bool
        Replace library files and an ``index.json`` in ``out`` that an earlier build did
        not write (never a file of another kind).
    progress : Progress, optional
        Told each ``"tasks"`` :class:`~mplib.progress.Step`: tasks finished (done, cached
        or failed) of all so far, the finished ``TaskOutcome`` (None when tasks are handed
        to workers), and the counts running, cached and failed as the note.

    Raises
    ------
    WriteRefused
        ``out`` is shipped, not a folder, or holds a library file of the same name or an
        ``index.json`` that no earlier build wrote (unless ``force``; checked before any
        work), or another process wrote a member while this build ran.
    """
    t0 = time.perf_counter()
    folder = _output_folder(Path(out))
    index = folder / INDEX_NAME
    check_file_replaceable(index, **_index_kind(force))  # before any work
    store = Cache(cache if cache is not None else folder / CACHE_NAME)
    written = _Written(store.folder)
    own = _previous_members(folder) | written.names(folder)
    paths = {mu: folder / f"{loaded.vehicle.params.name}_{mu_tag(mu)}.h5"
             for mu in loaded.spec.mu}
    for p in paths.values():
        if p.exists() and p.name not in own and not force:
            raise WriteRefused(f"{p}: exists and was not written by a build into {folder}; "
                               "refusing to replace it (use --force to replace it)")
    owned = executor is None
    runner = graph = None
    try:
        if executor is None:
            executor = LocalExecutor(workers, warm_up=warm_up)
        runner = _Runner(executor, store, progress, t0)
        graph = _Graph(loaded, folder, paths, own, force, runner, written)
        graph.run()
        members = [graph.members[mu] for mu in loaded.spec.mu if mu in graph.members]
        atomic_text(index, json.dumps(family_index(loaded, folder, members), indent=2),
                    **_index_kind(force))
        graph.remove_member_indexes()
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: stop the workers now, say what is kept
        if owned and executor is not None:
            with contextlib.suppress(KeyboardInterrupt), interrupts.deferred():
                executor.close(cancel=True)
        raise interrupts.Interrupted(_kept(loaded, index, store, runner, graph)) from None
    finally:
        if owned and executor is not None:
            executor.close()
    return FamilyBuild(index, members, runner.outcomes, graph.left_out,
                       time.perf_counter() - t0, runner.executor.workers,
                       value_functions=graph.value_functions())


def _kept(loaded: LoadedSpec, index: Path, store: Cache, runner: _Runner | None,
          graph: _Graph | None) -> str:
    """What an interrupted build leaves, in words: the complete libraries, the finished
    tasks in the cache (a rerun resumes from them), the stopped ones, and the index."""
    members = sorted(m.path.name for m in graph.members.values()) if graph else []
    outcomes = runner.outcomes if runner else []
    done, cached = (sum(o.status == s for o in outcomes) for s in ("done", "cached"))
    stopped = len(runner.running) if runner else 0
    libraries = (f"the libraries {', '.join(members)} are complete" if members else
                 "no library was complete")
    tasks = (f"{done + cached} finished task(s) are in the cache {store.folder} ({done} "
             f"solved in this run, {cached} before) and a rerun resumes from them"
             if done + cached else "no task had finished")
    listed = "written" if index in interrupts.written() else "not written"
    return (f"{libraries} ({len(members)} of {len(loaded.spec.mu)}); {tasks}; {stopped} "
            f"running task(s) were stopped; {index} was {listed}")


class _Graph:
    """The tasks of one build and what each waits for, each started the moment it can be:
    every μ's trim set at once; a μ's maneuvers when its trim set lands; its library written
    (here) when its last maneuver lands, not waiting for the other μ; the DP of a scenario
    when its member is written and every trim set is in (which settles the member each
    scenario gets: the highest μ not above its own, as at run time)."""

    def __init__(self, loaded: LoadedSpec, folder: Path, paths: dict[float, Path],
                 own: set[str], force: bool, runner: _Runner, written: _Written) -> None:
        self.loaded, self.folder, self.paths, self.own, self.force = (loaded, folder, paths,
                                                                      own, force)
        self.runner, self.written = runner, written
        spec = loaded.spec
        self.settings = {k: to_mapping(getattr(spec, k))
                         for k in ("search", "objective", "feedback", "solver")}
        self.left_out: list[LeftOut] = []
        self.trims_of: dict[float, dict[str, dict]] = {}
        self.inputs_of: dict[float, list[str]] = {}
        self.maneuvers_of: dict[float, list[dict]] = {}
        self.waiting: dict[float, int] = {}
        """Per μ: its maneuver tasks not landed yet."""
        self.queued: dict[float, list[str]] = {}
        self.members: dict[float, Member] = {}
        self.primitives: dict[float, str] = {}
        """Per written member: the hash of its trims and maneuvers."""
        self.trim_sets_left = len(spec.mu)
        self.dps_added: set[float] = set()
        self.member_indexes: list[Path] = []
        self.scenarios, self.unloaded = _load_scenarios(loaded, runner)
        self.own_scenarios = {sc.scenario.name for sc in self.scenarios}
        self.dp_mus = {max((mu for mu in spec.mu if mu <= sc.scenario.mu + 1e-12), default=None)
                       for sc in self.scenarios}
        """The μ whose members the scenarios will get if every trim set lands: their
        maneuvers go first, so that their DPs run while the other μ's maneuvers do."""
        self.reports: dict[int, dict] = {}

    def run(self) -> None:
        vehicle_yaml = self.loaded.vehicle.resolved_yaml
        for mu in self.loaded.spec.mu:
            self.runner.add(_Job(
                f"trims mu={mu:g}", "trims", trim_set_task,
                (vehicle_yaml, mu, [to_mapping(s) for s in trim_specs(self.loaded.spec, mu)]),
                rank=(0,), then=functools.partial(self._trims_done, mu)))
        self.runner.drain()

    def value_functions(self) -> list[dict]:
        return self.unloaded + [self.reports[i] for i in sorted(self.reports)]

    def remove_member_indexes(self) -> None:
        for path in self.member_indexes:
            with contextlib.suppress(OSError):
                path.unlink()

    def _trims_done(self, mu: float, outcome: TaskOutcome) -> None:
        self.trim_sets_left -= 1
        if outcome.result is not None:
            self.trims_of[mu] = {t["name"]: t for t in outcome.result["trims"]}
        if self.trim_sets_left == 0:  # the members are settled
            self._fail_scenarios_below_every_member()
        if outcome.result is not None:
            self._add_maneuvers(mu, outcome)
        if self.trim_sets_left == 0:
            for written_mu in list(self.members):
                self._add_dps(written_mu)

    def _add_maneuvers(self, mu: float, outcome: TaskOutcome) -> None:
        """The maneuver tasks of ``mu`` (its library is written now if it has none)."""
        trims = self.trims_of[mu]
        self.inputs_of[mu] = [outcome.key]
        self.maneuvers_of[mu] = []
        assert outcome.result is not None  # a trim set that solved (or was cached)
        self.left_out += [LeftOut(mu, "trim", x["name"], x["reason"])
                          for x in outcome.result["left_out"]]
        jobs = []
        for a, b in _pairs(self.loaded, mu, trims, self.left_out):
            name = maneuver_name(a, b)
            args = (self.loaded.vehicle.resolved_yaml, mu, name, _end(trims[a]),
                    _end(trims[b]), self.settings)
            # a member with DPs first; then longest first (a drift's or a speed change's
            # search takes ~10x a turn's), so the last tasks to finish are short ones
            jobs.append(_Job(f"{name} mu={mu:g}", "maneuver", maneuver_task, args,
                             rank=(2, mu not in self.dp_mus, -_expected_cost(args)),
                             then=functools.partial(self._maneuver_done, mu, name)))
        jobs.sort(key=lambda job: job.rank)
        self.queued[mu] = [job.args[2] for job in jobs]
        self.waiting[mu] = len(jobs)
        if not jobs:
            self._write_member(mu)
        for job in jobs:
            self.runner.add(job)

    def _maneuver_done(self, mu: float, name: str, outcome: TaskOutcome) -> None:
        self.inputs_of[mu].append(outcome.key if outcome.result is not None else "failed")
        if outcome.result is not None:
            if outcome.result["record"] is None:
                self.left_out.append(LeftOut(mu, "maneuver", name, outcome.result["reason"]))
            else:
                self.maneuvers_of[mu].append(outcome.result["record"])
        self.waiting[mu] -= 1
        if self.waiting[mu] == 0:
            self._write_member(mu)

    def _write_member(self, mu: float) -> None:
        path = self.paths[mu]
        key = task_key("member", (self.loaded.library_hash, sorted(self.inputs_of[mu])))
        kept = self.written.unchanged(path, key)
        if kept is not None:
            member, primitives = kept
        else:
            if path.exists() and path.name not in self.own and not self.force:
                raise WriteRefused(
                    f"{path}: was written by another process while this build ran (another "
                    f"mplib build into {self.folder}?); refusing to replace it (run this "
                    "build again when the other has ended: its finished tasks are cached)")
            if path.name in self.own and not self.force:
                _refuse_losing_value_functions(path, self.own_scenarios)
            # in the order they were queued in, whatever order they finished in
            order = {name: i for i, name in enumerate(self.queued[mu])}
            records = sorted(self.maneuvers_of[mu], key=lambda m: order[m["name"]])
            member, primitives = _write_member(self.loaded, path, mu, self.trims_of[mu],
                                               records, self.force or path.name in self.own)
            self.written.record(member, key, primitives)
        self.members[mu], self.primitives[mu] = member, primitives
        if self.trim_sets_left == 0:
            self._add_dps(mu)

    def _family(self) -> FamilyIndex:
        """The members this build makes (every μ whose trim set landed)."""
        return FamilyIndex(self.folder / INDEX_NAME, self.loaded.hash, SCHEMA_VERSION,
                           [{"path": self.paths[mu], "mu": mu} for mu in self.trims_of])

    def _fail_scenarios_below_every_member(self) -> None:
        for i, sc in enumerate(self.scenarios):
            if not self.trims_of:
                message = f"{self.folder / INDEX_NAME}: the family has no library"
            else:
                try:
                    self._family().member_for(sc.scenario.mu)
                    continue
                except LibraryError as exc:
                    message = str(exc)
            self.runner.fail(f"dp {sc.scenario.name}", "dp", message)
            self.reports[i] = {"scenario": sc.scenario.name, "library": None, "mu": None,
                               "status": "failed", "J_start": None, "reason": message}

    def _add_dps(self, mu: float) -> None:
        """The DP tasks of the scenarios whose member is ``mu``'s; cached by the scenario's
        planning hash, its start and the member's primitives hash (a hit counts only if the
        member still holds that value function). The task reads a one-member index
        (``DIR/.<member>.index.json``), written now: ``index.json`` waits for every member."""
        if mu in self.dps_added:
            return
        self.dps_added.add(mu)
        member = self.members[mu]
        mine = [(i, sc) for i, sc in enumerate(self.scenarios) if i not in self.reports
                and self._family().member_for(sc.scenario.mu)["mu"] == mu]
        if not mine:
            return
        primitives = self.primitives[mu]
        index = self.folder / f".{member.path.stem}.{INDEX_NAME}"
        text = json.dumps(family_index(self.loaded, self.folder, [member]))
        write_atomically(index, lambda temp: temp.write_text(text, encoding="utf-8"))
        self.member_indexes.append(index)
        for i, sc in mine:
            attrs = {"scenario_hash": sc.planning_hash, "primitives_hash": primitives,
                     VF_FORMAT: VF_FORMAT_VERSION}
            self.runner.add(_Job(
                f"dp {sc.scenario.name} mu={mu:g}", "dp", dp_task,
                (str(sc.path.resolve()), str(index.resolve()),
                 None if self.loaded.scenario_vehicle is None
                 else str(self.loaded.scenario_vehicle)), rank=(1, i),
                then=functools.partial(self._dp_done, i, sc, member),
                key=task_key("dp", (sc.planning_hash, primitives,
                                    to_mapping(sc.scenario.start))),
                fresh=functools.partial(_value_function_fresh, member.path,
                                        sc.scenario.name, attrs)))

    def _dp_done(self, i: int, sc: LoadedScenario, member: Member,
                 outcome: TaskOutcome) -> None:
        entry = {"scenario": sc.scenario.name, "library": member.path.name, "mu": member.mu}
        if outcome.result is None:
            entry.update(status="failed", J_start=None, reason=outcome.message)
        else:
            reason = outcome.result["reason"]
            entry.update(status="unreachable" if reason else "solved",
                         J_start=outcome.result["J_start"], reason=reason)
            outcome.message = reason
        self.reports[i] = entry


def _load_scenarios(loaded: LoadedSpec, runner: _Runner
                    ) -> tuple[list[LoadedScenario], list[dict]]:
    """The spec's scenarios; one that does not load is a failed DP task (its report entry
    is the second list). One of another vehicle was refused by :func:`load_spec`, unless
    the spec runs them with its own (``scenarios_vehicle: family``)."""
    out, failed = [], []
    for path in loaded.scenarios:
        try:
            sc = load_scenario(path, loaded.scenario_vehicle)
        except MplibError as exc:
            runner.fail(f"dp {path.stem}", "dp", str(exc))
            failed.append({"scenario": path.stem, "library": None, "mu": None,
                           "status": "failed", "J_start": None, "reason": str(exc)})
            continue
        out.append(sc)
    return out, failed


def _value_function_fresh(path: Path, scenario: str, attrs: dict) -> bool:
    return _value_function_attrs(path, scenario) == attrs


def _value_function_attrs(path: Path, scenario: str) -> dict | None:
    """The ``scenario_hash`` and ``primitives_hash`` a library's value function of
    ``scenario`` was solved for, and its ``format_version`` (None if it has none), from the
    file :func:`~mplib.library.read_library` reads it from."""
    attrs = value_function_attrs(path, scenario)
    if attrs is None:
        return None
    return {k: v for k, v in attrs.items() if k in ("scenario_hash", "primitives_hash",
                                                     VF_FORMAT)}


@dataclass(eq=False)
class _Job:
    """A task waiting to run: ``then`` is called with its outcome (and may add the tasks
    that waited for it)."""

    name: str
    kind: str
    fn: Callable
    args: tuple
    rank: tuple
    """Lower runs first: trim sets, then DPs, then maneuvers (see :class:`_Graph`)."""
    then: Callable[[TaskOutcome], None]
    key: str = ""
    """The cache key (default: the hash of kind and args)."""
    fresh: Callable[[], bool] | None = None
    """A cache hit counts only if this says so (default: always)."""


class _Runner:
    """Runs tasks through the cache and an executor as they become ready: at most
    ``executor.workers`` in flight, so the most urgent ready task takes the next free
    worker, and each task's start and finish are recorded (seconds since ``t0``)."""

    def __init__(self, executor: Executor, cache: Cache, progress: Progress | None,
                 t0: float) -> None:
        self.executor, self.cache, self.progress, self.t0 = executor, cache, progress, t0
        self.outcomes: list[TaskOutcome] = []
        self.counts = {"total": 0, "done": 0, "cached": 0, "failed": 0, "running": 0}
        self._ready: list[tuple[tuple, int, _Job]] = []
        self._order = itertools.count()
        self.running: dict[int, tuple[_Job, float]] = {}
        """The tasks handed to workers, by ticket, with when they started."""

    def add(self, job: _Job) -> None:
        """Queue a task, or finish it at once from the cache."""
        job.key = job.key or task_key(job.kind, job.args)
        self.counts["total"] += 1
        hit = self.cache.get(job.key)
        if hit is not None and (job.fresh is None or job.fresh()):
            now = self._now()
            job.then(self._finish(TaskOutcome(job.name, job.kind, "cached", "", 0.0, hit,
                                              job.key, now, now)))
        else:
            heapq.heappush(self._ready, (job.rank, next(self._order), job))

    def drain(self) -> None:
        """Run until no task is queued or running."""
        while self._ready or self.running:
            while self._ready and len(self.running) < self.executor.workers:
                job = heapq.heappop(self._ready)[2]
                self.running[self.executor.submit(job.fn, job.args)] = (job, self._now())
            self.counts["running"] = len(self.running)
            self._report(None)
            ticket, result, error = self.executor.next_done()
            interrupts.check()
            job, started = self.running.pop(ticket)
            self.counts["running"] = len(self.running)
            if error is not None:
                outcome = TaskOutcome(job.name, job.kind, "failed", error, key=job.key,
                                      started=started, finished=self._now())
            else:
                self.cache.put(job.key, job.name, result)
                outcome = TaskOutcome(job.name, job.kind, "done", "",
                                      result.get("wall_time", 0.0), result, job.key,
                                      started, self._now())
            job.then(self._finish(outcome))

    def fail(self, name: str, kind: str, message: str) -> TaskOutcome:
        """Report a task that failed before it could run."""
        self.counts["total"] += 1
        now = self._now()
        return self._finish(TaskOutcome(name, kind, "failed", message, started=now,
                                        finished=now))

    def _now(self) -> float:
        return time.perf_counter() - self.t0

    def _finish(self, outcome: TaskOutcome) -> TaskOutcome:
        self.outcomes.append(outcome)
        self.counts[outcome.status] += 1
        self._report(outcome)
        return outcome

    def _report(self, outcome: TaskOutcome | None) -> None:
        """Step ``"tasks"``: finished (done, cached or failed) of all, the finished task."""
        if self.progress is None:
            return
        c = self.counts
        self.progress(Step("tasks", c["done"] + c["cached"] + c["failed"], c["total"],
                           item=outcome, note=f"{c['running']} running, {c['cached']} cached, "
                           f"{c['failed']} failed"))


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

    def unchanged(self, path: Path, key: str) -> tuple[Member, str] | None:
        """The member and its primitives hash if ``path`` still holds what the tasks of
        ``key`` made: the same file, or the same primitives (a value function added since by
        ``solve-dp`` is kept)."""
        entry = self.entries.get(str(path.resolve()))
        if not isinstance(entry, dict) or entry.get("key") != key or not path.is_file():
            return None
        if _file_sha256(path) != entry.get("sha256"):
            try:
                held = read_library(path, value_functions=())
                same = primitives_hash(held) == entry.get("primitives")
            except LibraryError:
                same = False
            if not same:
                return None
        fields: dict[str, Any] = dict(entry["member"], path=path)
        return Member(**fields), entry["primitives"]

    def names(self, folder: Path) -> set[str]:
        """File names of the libraries in ``folder`` that builds with this cache wrote."""
        root = folder.resolve()
        return {Path(p).name for p in self.entries if Path(p).parent == root}

    def record(self, member: Member, key: str, primitives: str) -> None:
        fields = dataclasses.asdict(member)
        fields.pop("path")
        self.entries[str(member.path.resolve())] = {
            "key": key, "sha256": _file_sha256(member.path), "primitives": primitives,
            "member": fields}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps(self.entries)
        write_atomically(self.path, lambda temp: temp.write_text(text, encoding="utf-8"))


def _file_sha256(path: Path) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def _expected_cost(args: tuple) -> float:
    """A rough rank of a maneuver task's run time: the change of speed and of sideslip."""
    a, b = args[3], args[4]
    speed = abs(a["body_state"][0] - b["body_state"][0])
    # The sideslip as an angle: finite for a trim at rest (ẋ = 0).
    slip = abs(math.atan2(a["body_state"][1], a["body_state"][0])
               - math.atan2(b["body_state"][1], b["body_state"][0]))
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
                  maneuvers: list[dict], overwrite: bool) -> tuple[Member, str]:
    """Write one library (as ``mplib trims`` + ``mplib maneuvers`` would) and check it;
    returns it as a member and the hash of its primitives. The value-function files beside
    a library it replaces are kept if solved from the same primitives, else deleted (as
    the old library's own value functions are, with it: :func:`write_library`)."""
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
    write_library(path, mu=mu, vehicle_hash=vehicle.hash, configs=configs,
                  vehicle=vehicle.params.flat(), trims=trim_records, maneuvers=maneuver_records,
                  clothoid=clothoid_data(VehicleModel(vehicle.params, mu), spec.clothoid),
                  overwrite=overwrite, inputs=[loaded.path, vehicle.path])
    written = read_library(path, value_functions=())
    now = primitives_hash(written)
    automaton = Automaton.from_library(written)
    speeds = sorted({float(t.body_state[0]) for t in trim_records
                     if t.name.startswith("straight_") and t.name != "straight_slow"})
    return Member(path, mu, speeds, [t.name for t in trim_records],
                  {m.name: {"from": m.from_trim, "to": m.to_trim, "duration": m.duration,
                            "margin": m.extra.get("utilisation_margin"),
                            "utilisation_reached": m.extra.get("front_utilisation_max"),
                            "search_time_s": m.extra.get("search_time_s")}
                   for m in maneuver_records},
                  automaton.cannot_leave, automaton.cannot_reach), now


def _refuse_losing_value_functions(path: Path, own: set[str]) -> None:
    """A library of an earlier build that has value functions since (``solve-dp``) is not
    replaced by one without them, unless ``--force``; those of the spec's own scenarios
    (``own``) are solved again after it is written."""
    try:
        held = [n for n in read_library(path, value_functions=()).value_function_names
                if n not in own]
    except LibraryError:
        return
    if held:
        raise WriteRefused(f"{path}: holds the value functions {', '.join(held)}, which the "
                           "rebuilt library would not keep; refusing to replace it (use "
                           "--force to replace it)")


def family_index(loaded: LoadedSpec, folder: Path, members: list[Member]) -> dict:
    """The content of ``index.json`` (paths relative to the index)."""
    return {
        "format": INDEX_FORMAT,
        "spec_hash": loaded.hash,
        "schema_version": SCHEMA_VERSION,
        "spec": loaded.resolved_yaml,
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
    """File names of the libraries an earlier build listed in ``folder/index.json`` (if
    a build wrote it: a user's file of that name proves nothing)."""
    index = folder / INDEX_NAME
    if not is_index_file(index):
        return set()
    with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
        data = json.loads(index.read_text(encoding="utf-8"))
        return {Path(m["path"]).name for m in data["libraries"]}
    return set()


def _index_kind(force: bool) -> dict:
    """How ``index.json`` may be replaced: an index a build wrote, else only with
    ``--force`` (and never a library, run log or picture)."""
    return {"kind": "a family index written by mplib build", "replaceable": is_index_file,
            "overwrite": force}

