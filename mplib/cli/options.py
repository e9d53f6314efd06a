"""What several commands share: their common arguments and options, and the resolution of a
scenario argument and its library (by the Python API).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from mplib.errors import MplibError
from mplib.progress import Step
from mplib.resources import scenario_file
from mplib.shell import (
    Bars,
    err,
    note,
    say,
)

SHIPPED_CONFIGS = "the shipped example"


ScenarioArg = Annotated[str, typer.Argument(
    help="scenario YAML, the name of a shipped scenario (see mplib scenarios), or a "
    "CommonRoad .xml (imported in memory, as mplib commonroad import would; needs --library "
    "and mplib-agile[commonroad])")]


CommonRoadMu = Annotated[float | None, typer.Option(
    "--mu", help="road friction μ [-] of a CommonRoad .xml (CommonRoad has none; default "
    "0.9, dry)")]


DpBudget = Annotated[float | None, typer.Option(
    "--dp-budget-s", help="solve-dp's budget [s] as the import estimates it: over it, the DP "
    "grid's position step is coarsened (1 -> 1.5 -> 2 m ...; default 25 s, inf: the 1 m grid "
    "whatever it costs)")]


PlanningProblem = Annotated[int | None, typer.Option(
    "--planning-problem", help="planning-problem id of a CommonRoad .xml (default: the "
    "only one)")]


PlanningProblems = Annotated[str | None, typer.Option(
    "--planning-problem", help="planning-problem id of a CommonRoad .xml, or 'all': each of "
    "its planning problems in turn, and one --solution file holding them all (default: the "
    "only one)")]


def planning_problem_choice(value: str | None) -> int | str | None:
    """``--planning-problem`` as an id, ``"all"`` or None (not given)."""
    if value is None or value == "all":
        return value
    try:
        return int(value)
    except ValueError:
        raise MplibError(f"--planning-problem: expected an id or 'all', found "
                         f"{value!r}") from None


Force = Annotated[bool, typer.Option(
    "--force", help="replace an output file of the same kind even if it holds more than "
    "this command writes (never one of its inputs, nor a file of another kind)")]


SchedulerTimeout = Annotated[float | None, typer.Option(
    "--scheduler-timeout", help="with --scheduler: seconds to wait for a first worker at a "
    "scheduler that has none (default 60)")]


def shipped_config(kind: str) -> Path:
    from mplib.resources import data_root

    return data_root() / "configs" / kind / "default.yaml"


def positive(**values: float | None) -> None:
    """Refuse a numeric option that is not a finite number > 0 (None: not given)."""
    for name, v in values.items():
        if v is not None and not (math.isfinite(v) and v > 0):
            raise MplibError(f"{name}: expected a finite number > 0, found {v}")


def task_progress(bar) -> Bars:
    """The progress of tasks on an executor (``build``, ``commonroad solve``): the counts on
    the bar, and a line for each task that failed (without a terminal, for every task)."""

    def finished(step: Step) -> None:
        outcome = step.item
        if outcome.status == "failed":
            err.print(f"  {escape(outcome.name)} [red]failed[/]: "
                      f"{escape(outcome.message)}", soft_wrap=True)
        elif not err.is_terminal:  # a log: every task
            say(f"  {outcome.name}: {outcome.status} ({step.done} of {step.total} "
                f"finished so far; {step.note})")

    return Bars(bar, labels={"tasks": "tasks"}, on_item=finished)


def make_executor(scheduler: str | None, workers: int | None, scheduler_timeout: float | None):
    """The Dask executor of ``--scheduler`` (None: the local pool), after checking
    ``--workers`` and ``--scheduler-timeout``."""
    if workers is not None and workers < 1:
        raise MplibError(f"--workers: expected an integer ≥ 1, found {workers}")
    if scheduler_timeout is not None:
        if scheduler is None:
            raise MplibError("--scheduler-timeout: applies to --scheduler only")
        if not math.isfinite(scheduler_timeout) or scheduler_timeout <= 0:
            raise MplibError("--scheduler-timeout: expected a number of seconds > 0, found "
                             f"{scheduler_timeout:g}")
    if scheduler is None:
        return None
    from mplib.families.dask_cluster import WORKER_TIMEOUT_S, DaskExecutor

    return DaskExecutor.connect(scheduler, scheduler_timeout or WORKER_TIMEOUT_S)


def run_tasks(scheduler: str | None, workers: int | None, scheduler_timeout: float | None,
              run):
    """``run(executor, progress)`` on the executor of ``--scheduler``/``--workers`` (see
    :func:`make_executor`) with the tasks' progress bar (``build``, ``commonroad solve``);
    the executor is closed whatever happens."""
    from mplib.shell import progress

    executor = make_executor(scheduler, workers, scheduler_timeout)
    try:
        with progress(eta=True) as bar:
            return run(executor, task_progress(bar))
    finally:
        if executor is not None:
            executor.close()


def scenario_inputs(scenario: str, library: Path | None, mu: float | None,
                    planning_problem: str | None) -> list[tuple]:
    """The scenarios of solve-dp, plan and simulate, each with its library and the seconds
    its import took, by :func:`scenario_input`: one, or with ``--planning-problem all`` one
    per planning problem of a CommonRoad .xml, in the file's order (all read before any
    work, so that a refusal comes first)."""
    choice = planning_problem_choice(planning_problem)
    ids: list[int | str | None] = [choice]
    if choice == "all" and Path(scenario).suffix.lower() == ".xml":
        from mplib.adapters.commonroad_batch import planning_problem_ids

        ids = list(planning_problem_ids(Path(scenario)))
        if not ids:
            raise MplibError(f"{scenario}: has no planning problem")
    out = []
    for pp in ids:  # 'all' for a YAML is refused by scenario_input
        clock = time.perf_counter()
        loaded, library_path = scenario_input(scenario, library, mu, pp)
        out.append((loaded, library_path, time.perf_counter() - clock))
    return out


def scenario_input(scenario: str, library: Path | None, mu: float | None,
                   planning_problem: int | str | None):
    """The scenario of solve-dp, plan and simulate, and their library: a scenario YAML (or a
    shipped name) as it is; a CommonRoad .xml imported in memory against ``--library`` (a
    file or a shipped name, resolved to the file), as ``mplib commonroad import`` would
    write it. ``planning_problem`` is an id (None: the only one); any other value is
    refused for a YAML, as an id is."""
    if Path(scenario).suffix.lower() != ".xml":
        from mplib.scenario.load import load_scenario

        given = [name for name, v in (("--mu", mu), ("--planning-problem", planning_problem))
                 if v is not None]
        if given:
            raise MplibError(f"{' and '.join(given)}: only for a CommonRoad .xml ({scenario} "
                             "is an mplib scenario, which sets its own)")
        return load_scenario(scenario_file(scenario)), library
    if library is None:
        raise MplibError(f"{scenario}: a CommonRoad file needs --library (a library file, a "
                         "shipped library's name or a family's index.json)")
    if isinstance(planning_problem, str):  # scenario_inputs takes 'all' apart
        raise MplibError(f"--planning-problem: expected an id, found {planning_problem!r}")
    from mplib.adapters.commonroad import DEFAULT_MU, load_commonroad_input

    positive(**{"--mu": mu})
    loaded, member, notes = load_commonroad_input(
        Path(scenario), str(library), mu=DEFAULT_MU if mu is None else mu,
        planning_problem=planning_problem)
    for text in notes:
        note(text)
    return loaded, member


def reading_library(loaded, library: Path | None) -> Path:
    """The library a reading command uses (:func:`mplib.pipeline.library_to_read`)."""
    from mplib.pipeline import library_to_read

    path, notes = library_to_read(loaded, library)
    for text in notes:
        note(text)
    return path

