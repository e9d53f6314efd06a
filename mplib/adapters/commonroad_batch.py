"""A whole folder of CommonRoad scenarios at once: ``mplib commonroad solve``.

Every scenario file, and with ``planning_problem="all"`` each of its planning problems, is a
task on the executors of ``mplib build`` (:mod:`mplib.families.executor`, a local process
pool, or :mod:`mplib.families.dask_cluster`), run through its task cache
(:mod:`mplib.families.cache`). :func:`solve_task` is the task: a pure module-level function
of JSON-able inputs returning a JSON-able row, so it runs the same in this process, in a
worker process or on a Dask worker. It calls the Python API, in the order a user would run
the commands:

1. import: :func:`mplib.adapters.commonroad.load_commonroad` (in memory);
2. solve_dp: :func:`mplib.pipeline.solve_dp`, stored in the library's member for μ, and
   skipped when the member already holds the value function solved for this scenario's
   planning hash and the member's primitives (as ``mplib build`` skips it);
3. plan: :func:`mplib.pipeline.plan_scenario`;
4. solution: the plan's CommonRoad solution file
   (:func:`mplib.adapters.commonroad_solution.plan_trajectory`, ``solution_text``);
5. check: :func:`mplib.adapters.commonroad_solution.check_solution`, the drivability
   checker, as ``mplib commonroad check``.

A refusal (any :class:`~mplib.errors.MplibError`: a file commonroad-io cannot read, a start
speed outside the library's, no feasible plan) ends the task with its stage and reason; an
unexpected exception ends it too, as the executor reports it. Neither stops the batch.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from mplib import interrupts
from mplib.errors import MplibError, WriteRefused
from mplib.progress import Progress

TASK_KIND = "commonroad-solve"
"""The cache kind of :func:`solve_task`'s results."""

STAGES = ("import", "solve_dp", "plan", "solution", "check")
"""The stages of a task, in order; each row times every stage it ran (``<stage>_s``)."""

RESULTS_JSON, RESULTS_CSV = "results.json", "results.csv"
RESULTS_FORMAT = "mplib-commonroad-solve"
"""The ``format`` key of ``results.json`` (and the marker that lets a rerun replace it)."""
RESULTS_VERSION = 1

CHECK_KEYS = ("collision_free", "boundary_free", "enclosed", "goal_reached", "feasible",
              "valid_solution")
"""The checker's parts each row carries (None where the task did not reach the check)."""

CSV_COLUMNS = ("file", "scenario", "planning_problem", "status", "verified", "stage",
               "reason", "solution", *CHECK_KEYS, "value_function", "cached",
               *(f"{s}_s" for s in STAGES), "total_s", "solve_dp_peak_mib", "combined_solution")
"""The columns of ``results.csv``, one row a task, as in ``results.json``'s ``rows``."""


def warm_up() -> None:
    """Import what the tasks use (each local worker runs it as it starts)."""
    import mplib.adapters.commonroad_solution
    import mplib.pipeline  # noqa: F401 (the tasks import both when they run)


def solve_task(xml: str, library: str, planning_problem: int | None, settings: dict,
               solution: str) -> dict:
    """Import, solve, plan, write and check one planning problem of a CommonRoad file.

    Parameters
    ----------
    xml : str
        The CommonRoad scenario file.
    library : str
        A library file or a family's ``index.json`` (the member for ``settings["mu"]``).
    planning_problem : int or None
        Planning-problem id (None: the file's only one).
    settings : dict
        ``{"mu"`` [-], ``"max_expansions"``, ``"time_limit_s"`` [s] or None, ``"dp_budget_s"``
        [s]``}``.
    solution : str
        The solution file to write (replacing only an earlier solution).

    Returns
    -------
    dict
        A row: ``file``, ``scenario``, ``planning_problem``, ``status`` (``verified``,
        ``not verified``: written and checked, some part fails; ``refused``: stopped at
        ``stage`` for ``reason``), ``verified``, ``stage`` (the last stage run),
        ``reason``, ``solution`` (None if none was written), the checker's parts
        (:data:`CHECK_KEYS`), ``value_function`` (``solved`` or ``cached``), the seconds of
        each stage (``<stage>_s``), ``total_s`` and ``solve_dp_peak_mib``: the peak memory
        the value-function solve took, measured (:class:`mplib.memory.PeakMemory`) [MiB];
        None where it did not run (a value function already stored, or a refusal before it).
    """
    row = _row(xml, planning_problem, "refused")
    t0 = time.perf_counter()
    try:
        _run_stages(row, xml, library, planning_problem, settings, Path(solution))
    except MplibError as exc:
        row["reason"] = " ".join(str(exc).split())
    row["total_s"] = round(time.perf_counter() - t0, 3)
    return row


def _row(xml: str, planning_problem: int | None, status: str, reason: str = "") -> dict:
    """A task's row before any stage has run."""
    return {"file": xml, "scenario": Path(xml).stem, "planning_problem": planning_problem,
            "status": status, "verified": False, "stage": "", "reason": reason,
            "solution": None, **dict.fromkeys(CHECK_KEYS), "value_function": None,
            "solve_dp_peak_mib": None, "combined_solution": None}


def _run_stages(row: dict, xml: str, library: str, planning_problem: int | None,
                settings: dict, solution: Path) -> None:
    from mplib.adapters.commonroad import load_commonroad
    from mplib.adapters.commonroad_solution import (
        check_solution,
        is_solution_file,
        plan_trajectory,
        solution_text,
    )
    from mplib.library.index import family_member
    from mplib.library.writer import atomic_text
    from mplib.pipeline import plan_scenario, solve_dp
    from mplib.resources import working_library

    def stage(name: str):
        row["stage"] = name
        return _Timer(row, f"{name}_s")

    with stage("import"):
        loaded, _ = load_commonroad(xml, library_path=Path(library), mu=settings["mu"],
                                    planning_problem=planning_problem,
                                    dp_budget_s=settings["dp_budget_s"])
    source = loaded.scenario.source
    assert source is not None  # an imported scenario always names its source
    row["planning_problem"] = source.planning_problem
    with stage("solve_dp"):
        member, _ = family_member(library, loaded.scenario.mu)
        stored = working_library(member).read
        if value_function_fresh(stored, loaded):
            row["value_function"] = "cached"
        else:
            solved = solve_dp(loaded, library)
            assert solved.path is not None  # solve_dp always writes into the library it used
            stored = solved.path
            row["value_function"] = "solved"
            row["solve_dp_peak_mib"] = round(solved.value.memory_bytes / 2**20, 1)
    with stage("plan"):
        planner, plan = plan_scenario(loaded, stored, max_expansions=settings["max_expansions"],
                                      time_limit_s=settings["time_limit_s"])
    if not plan.feasible:
        row["reason"] = f"no feasible plan: {plan.reason}"
        return
    with stage("solution"):
        trajectory, _ = plan_trajectory(loaded, plan, planner.lib)
        atomic_text(solution, solution_text([(trajectory, source)],
                                            computation_time=plan.wall_time),
                    kind="a CommonRoad solution", replaceable=is_solution_file,
                    inputs=[xml, member], forceable=False)
        row["solution"] = str(solution)
    with stage("check"):
        verdicts = [r for r in check_solution(xml, solution)
                    if r.planning_problem == source.planning_problem]
    verdict = verdicts[0].to_json()
    row.update({k: verdict.get(k) for k in CHECK_KEYS})
    row["verified"] = bool(verdict["passed"])
    row["status"] = "verified" if row["verified"] else "not verified"
    if not row["verified"]:
        failed = [k for k in CHECK_KEYS if verdict.get(k) is False]
        row["reason"] = f"the checker fails: {', '.join(failed)}"
        if failed == ["valid_solution"] and len(planning_problem_ids(Path(xml))) > 1:
            row["reason"] += (" (it wants every planning problem of the file in one solution: "
                              "with --planning-problem all the batch writes one when every "
                              "problem has a plan)")


class _Timer:
    """Records the seconds of a ``with`` block in ``row[key]`` (also when it raises)."""

    def __init__(self, row: dict, key: str) -> None:
        self.row, self.key = row, key

    def __enter__(self) -> None:
        self.t0 = time.perf_counter()

    def __exit__(self, *exc) -> None:
        self.row[self.key] = round(time.perf_counter() - self.t0, 3)


def value_function_fresh(library: Path, loaded) -> bool:
    """Whether ``library`` holds the value function of ``loaded`` solved for its planning
    hash and the library's present primitives (then ``solve_dp`` would store the same)."""
    from mplib.families.family import _value_function_attrs
    from mplib.library import read_library
    from mplib.library.content import primitives_hash

    attrs = _value_function_attrs(library, loaded.scenario.name)
    return (attrs is not None and attrs.get("scenario_hash") == loaded.planning_hash
            and attrs.get("primitives_hash")
            == primitives_hash(read_library(library, value_functions=())))


# --------------------------------------------------------------------------- the batch


@dataclass
class BatchResult:
    """What :func:`solve_batch` produced."""

    out: Path
    rows: list[dict]
    """One row a task, in the order of the files and planning problems (see
    :func:`solve_task`; a task whose worker raised has status ``failed``)."""
    counts: dict[str, int]
    """``tasks``, ``verified``, ``solved`` (a solution written), ``refused``, ``failed``,
    ``cached`` (tasks taken from the cache)."""
    wall_time: float
    workers: int
    notes: list[str] = field(default_factory=list)

    @property
    def summary(self) -> str:
        """``N/M solved and verified``."""
        return f"{self.counts['verified']}/{self.counts['tasks']} solved and verified"

    def to_json(self) -> dict:
        return {"format": RESULTS_FORMAT, "version": RESULTS_VERSION, "out": str(self.out),
                "summary": self.summary, "counts": self.counts,
                "wall_time_s": round(self.wall_time, 3), "workers": self.workers,
                "rows": self.rows}


def scenario_files(paths: Sequence[str | Path]) -> list[Path]:
    """The CommonRoad files given: files as they are, a folder's ``*.xml`` (not recursive),
    in order, each once.

    Raises
    ------
    MplibError
        A path that does not exist, a folder without ``.xml`` files, no file at all, or two
        files of the same name (their solutions would share a file).
    """
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(x for x in p.glob("*.xml") if x.is_file())
            if not found:
                raise MplibError(f"{p}: a folder without CommonRoad files (*.xml)")
            files += found
        elif p.is_file():
            files.append(p)
        else:
            raise MplibError(f"{p}: no such file or folder")
    files = list(dict.fromkeys(f.resolve() for f in files))
    if not files:
        raise MplibError("no CommonRoad file given")
    stems: dict[str, Path] = {}
    for f in files:
        if f.stem in stems:
            raise MplibError(f"{stems[f.stem]} and {f}: two files named {f.stem}; their "
                             "solutions would share a file (solve them into two --out folders)")
        stems[f.stem] = f
    return files


def planning_problem_ids(xml: Path) -> list[int]:
    """The planning-problem ids of a CommonRoad file, from its XML (defusedxml)."""
    from defusedxml.ElementTree import fromstring

    from mplib.adapters.commonroad import checked_xml

    root = fromstring(checked_xml(xml, "commonRoad", "a CommonRoad scenario"))
    ids = []
    for element in root.iter("planningProblem"):
        try:
            ids.append(int(element.get("id", "")))
        except ValueError:
            raise MplibError(f"{xml}: a planning problem's id is not an integer: "
                             f"{element.get('id')!r}") from None
    return ids


def solve_batch(paths: Sequence[str | Path], library: str | Path, out: str | Path, *,
                planning_problem: int | str | None = None, mu: float | None = None,
                max_expansions: int = 400, time_limit_s: float | None = None,
                dp_budget_s: float | None = None, executor=None, workers: int | None = None,
                progress: Progress | None = None) -> BatchResult:
    """Solve every planning problem of many CommonRoad files; write their solutions, checks,
    ``results.json`` and ``results.csv`` into ``out``.

    Parameters
    ----------
    paths : list of paths
        CommonRoad files and folders of them (see :func:`scenario_files`).
    library : path
        A library file, a shipped library's name or a family's ``index.json``. Value
        functions are stored in it (its member for μ; a shipped library's working copy in
        the current folder), so the workers must see it, as they must see the scenario
        files and ``out``.
    out : path
        Output folder (created if missing); its ``.cache`` holds the finished tasks.
    planning_problem : int, "all" or None
        None: each file's only planning problem (a file with several is a refused row);
        an id: that one in every file; ``"all"``: each planning problem of each file.
    mu : float, optional
        Road friction μ [-] (default 0.9, dry).
    max_expansions : int
        States each plan's search may expand.
    time_limit_s : float, optional
        Wall-time budget of each plan's search [s].
    dp_budget_s : float, optional
        The import's solve-dp budget [s] (default
        :data:`~mplib.adapters.commonroad.DEFAULT_DP_BUDGET_S`; ∞: the 1 m grid).
    executor : Executor, optional
        Where the tasks run (default: a local pool of ``workers`` processes, closed at the
        end).
    progress : Progress, optional
        Told each ``"tasks"`` :class:`~mplib.progress.Step` (the finished task its item), as
        :func:`~mplib.families.family.build_family` is.

    Raises
    ------
    MplibError
        Bad input (files, library, options, ``out``), before any task runs.
    """
    from mplib.adapters.commonroad import DEFAULT_DP_BUDGET_S, DEFAULT_MU, require
    from mplib.families.cache import Cache, task_key
    from mplib.families.executor import LocalExecutor
    from mplib.families.family import _Job, _Runner
    from mplib.resources import library_file

    require()
    t0 = time.perf_counter()
    mu = DEFAULT_MU if mu is None else float(mu)
    if not (math.isfinite(mu) and 0 < mu <= 2):
        raise MplibError(f"--mu: expected 0 < mu <= 2, found {mu}")
    if max_expansions < 1:
        raise MplibError(f"--max-expansions: expected an integer >= 1, found {max_expansions}")
    if time_limit_s is not None and not (math.isfinite(time_limit_s) and time_limit_s > 0):
        raise MplibError(f"--time-limit: expected a finite number > 0, found {time_limit_s}")
    dp_budget_s = DEFAULT_DP_BUDGET_S if dp_budget_s is None else float(dp_budget_s)
    if not dp_budget_s > 0:
        raise MplibError(f"--dp-budget-s: expected a time > 0 s (inf: the full grid), found "
                         f"{dp_budget_s}")
    if isinstance(planning_problem, str) and planning_problem != "all":
        raise MplibError(f"--planning-problem: expected an id or 'all', found "
                         f"{planning_problem!r}")
    files = scenario_files(paths)
    library = library_file(library).resolve()
    library_hash = _library_hash(library, mu)
    folder = _output_folder(Path(out)).resolve()
    settings = {"mu": mu, "max_expansions": int(max_expansions), "time_limit_s": time_limit_s,
                "dp_budget_s": dp_budget_s}
    rows: dict[tuple[int, int], dict] = {}
    jobs = []
    for i, xml in enumerate(files):
        problems: list[int | None] = ([None] if isinstance(planning_problem, str)
                                      else [planning_problem])
        if planning_problem == "all":
            try:
                problems = list(planning_problem_ids(xml)) or [None]
            except MplibError:  # the task reads the file again and says why in its row
                problems = [None]
        for j, pp in enumerate(problems):
            solution = folder / (f"{xml.stem}_solution.xml" if planning_problem is None
                                 else f"{xml.stem}_pp{pp}_solution.xml")
            args = (str(xml), str(library), pp, settings, str(solution))
            key = task_key(TASK_KIND, (_file_sha256(xml), library_hash, pp, settings))
            jobs.append(_Job(f"{xml.stem}" + ("" if pp is None else f" pp {pp}"), TASK_KIND,
                             solve_task, args, rank=(i, j),
                             then=_collect(rows, (i, j), args), key=key,
                             fresh=_solution_kept(Cache(folder / CACHE_NAME), key)))
    owned = executor is None
    runner = None
    try:
        if owned:
            executor = LocalExecutor(workers, warm_up=warm_up)
        runner = _Runner(executor, Cache(folder / CACHE_NAME), progress, t0)
        # each planning problem has its own value function (a file of several problems
        # names one per problem), so every task may run at once
        for job in jobs:
            runner.add(job)
        runner.drain()
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: stop the workers now, say what is kept
        if owned and executor is not None:
            with contextlib.suppress(KeyboardInterrupt), interrupts.deferred():
                executor.close(cancel=True)
        finished = sum(o.status in ("done", "cached") for o in runner.outcomes) if runner else 0
        raise interrupts.Interrupted(
            f"{finished} of {len(jobs)} task(s) had finished and are in the cache "
            f"{folder / CACHE_NAME} (a rerun resumes from them); {RESULTS_JSON} and "
            f"{RESULTS_CSV} were not written") from None
    finally:
        if owned and executor is not None:
            executor.close()
    if planning_problem == "all":
        for i, xml in enumerate(files):
            _combine(xml, [rows[k] for k in sorted(rows) if k[0] == i], folder)
    ordered = [rows[k] for k in sorted(rows)]
    cached = sum(o.status == "cached" for o in runner.outcomes)
    result = BatchResult(folder, ordered, _counts(ordered, cached), time.perf_counter() - t0,
                         executor.workers)
    write_results(result)
    return result


CACHE_NAME = ".cache"
"""The task cache folder inside ``out``."""


def _collect(rows: dict, where: tuple[int, int], args: tuple):
    """The ``then`` of a task: its row (a worker's exception as a ``failed`` row)."""
    xml, _, pp, _, _ = args

    def landed(outcome) -> None:
        if outcome.result is not None:
            rows[where] = dict(outcome.result, cached=outcome.status == "cached")
            return
        rows[where] = dict(_row(xml, pp, "failed", " ".join(outcome.message.split())),
                           cached=False)

    return landed


def _combine(xml: Path, rows: list[dict], folder: Path) -> None:
    """A file of several planning problems, each with a solution: write them into one file,
    ``<stem>_solution.xml`` (what the benchmark submits and the checker's ``valid_solution``
    judges as a whole), check it, and give each row that file's verdict for its problem
    (``combined_solution``; ``verified``, ``status``, the checker's parts and ``reason``
    from it). Rows keep their own file in ``solution``, and the task cache its own row."""
    from mplib.adapters.commonroad_solution import (
        check_solution,
        combined_solution_text,
        is_solution_file,
    )
    from mplib.library.writer import atomic_text

    for row in rows:
        row["combined_solution"] = None
    if len(rows) < 2 or any(r["solution"] is None for r in rows):
        return  # one problem: its own file is the whole solution; else nothing to submit
    combined = folder / f"{xml.stem}_solution.xml"
    try:
        atomic_text(combined, combined_solution_text([r["solution"] for r in rows]),
                    kind="a CommonRoad solution", replaceable=is_solution_file,
                    inputs=[xml], forceable=False)
        verdicts = {v.planning_problem: v.to_json() for v in check_solution(xml, combined)}
    except MplibError as exc:
        for row in rows:
            row["reason"] = f"the combined solution: {' '.join(str(exc).split())}"
        return
    for row in rows:
        verdict = verdicts[row["planning_problem"]]
        row.update({k: verdict.get(k) for k in CHECK_KEYS}, combined_solution=str(combined),
                   verified=bool(verdict["passed"]))
        row["status"] = "verified" if row["verified"] else "not verified"
        failed = [k for k in CHECK_KEYS if verdict.get(k) is False]
        row["reason"] = (f"the checker fails on {combined.name}: {', '.join(failed)}"
                         if failed else "")


def _solution_kept(cache, key: str):
    """A cached row counts only while the solution it names is still there."""
    def fresh() -> bool:
        row = cache.get(key)
        return row is not None and (row["solution"] is None or Path(row["solution"]).is_file())

    return fresh


def _counts(rows: list[dict], cached: int) -> dict[str, int]:
    return {"tasks": len(rows), "verified": sum(r["verified"] for r in rows),
            "solved": sum(r["solution"] is not None for r in rows),
            "refused": sum(r["status"] == "refused" for r in rows),
            "failed": sum(r["status"] == "failed" for r in rows), "cached": cached}


def _library_hash(library: Path, mu: float) -> str:
    """The primitives hash of the library's member for μ: a task's result depends on the
    trims and maneuvers, not on the value functions stored beside them."""
    from mplib.library import read_library
    from mplib.library.content import primitives_hash
    from mplib.library.index import family_member

    if not library.is_file():
        raise MplibError(f"--library {library}: no such file")
    member, _ = family_member(library, mu)
    return primitives_hash(read_library(member, value_functions=()))


def _file_sha256(path: Path) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def _output_folder(folder: Path) -> Path:
    from mplib.resources import is_shipped

    if folder.exists() and not folder.is_dir():
        raise MplibError(f"--out {folder}: exists and is not a folder")
    if is_shipped(folder.resolve()):
        raise WriteRefused(f"--out {folder}: is shipped with mplib and never written")
    if not folder.parent.is_dir():
        raise MplibError(f"--out {folder}: folder {folder.parent} does not exist")
    folder.mkdir(exist_ok=True)
    return folder


def write_results(result: BatchResult) -> None:
    """``results.json`` and ``results.csv`` in ``result.out``, atomically, each replacing
    only an earlier one."""
    from mplib.library.writer import atomic_text

    text = json.dumps(result.to_json(), indent=1, allow_nan=False)
    atomic_text(result.out / RESULTS_JSON, text + "\n", kind="the results of mplib "
                "commonroad solve", replaceable=_is_results_json, forceable=False)
    atomic_text(result.out / RESULTS_CSV, results_csv(result.rows),
                kind="the results of mplib commonroad solve", replaceable=_is_results_csv,
                forceable=False)


def results_csv(rows: list[dict]) -> str:
    """The rows as CSV (:data:`CSV_COLUMNS`; empty where a row has no value)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, CSV_COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if row.get(k) is None else row[k] for k in CSV_COLUMNS})
    return buffer.getvalue()


def _is_results_json(path: Path) -> bool:
    with open(path, "rb") as f:
        return f'"format": "{RESULTS_FORMAT}"'.encode() in f.read(256)


def _is_results_csv(path: Path) -> bool:
    """Our results.csv, of this version or an earlier one (whose header is a prefix of
    :data:`CSV_COLUMNS`: columns are only ever added at the end)."""
    with open(path, "rb") as f:
        header = f.readline().decode("utf-8", "replace").strip().split(",")
    return len(header) >= 4 and tuple(header) == CSV_COLUMNS[:len(header)]
