"""``mplib commonroad ...``, and the CommonRoad solution files that ``plan`` and ``simulate``
write. The adapter (:mod:`mplib.adapters.commonroad`) needs the optional extra
mplib[commonroad]; it is imported inside the commands only, so the rest of the command line
never needs it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape

from mplib.cli.base import app
from mplib.cli.options import (
    CommonRoadMu,
    DpBudget,
    Force,
    PlanningProblem,
    SchedulerTimeout,
    planning_problem_choice,
    positive,
    run_tasks,
)
from mplib.cli.render import check_tables, import_table, solve_table
from mplib.errors import ExitStatus, MplibError
from mplib.resources import existing_library_file
from mplib.shell import (
    err,
    guard,
    note,
    out,
    print_json,
)

if TYPE_CHECKING:
    from mplib.scenario.schema import SourceConfig

commonroad_app = typer.Typer(
    no_args_is_help=True, rich_markup_mode=None,
    help="CommonRoad scenarios (needs pip install 'mplib-agile[commonroad]').")


app.add_typer(commonroad_app, name="commonroad")


@commonroad_app.command("import")
@guard
def commonroad_import(
    file: Annotated[Path, typer.Argument(help="CommonRoad scenario (.xml)")],
    out_path: Annotated[Path, typer.Option("--out", help="mplib scenario YAML to write")],
    mu: CommonRoadMu = None,
    library: Annotated[str | None, typer.Option(
        "--library", help="library (file, shipped name, or a family's index.json: its member "
        "for μ) the scenario will use: its trims must cover the speeds needed; the start "
        "trim is taken from it")] = None,
    planning_problem: PlanningProblem = None,
    dp_budget: DpBudget = None,
    force: Force = False,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
) -> None:
    """Write an mplib scenario from a CommonRoad file: the lanelets' drivable area, the
    planning problem's start and goal, static and moving obstacles."""
    from mplib.adapters.commonroad import (
        DEFAULT_DP_BUDGET_S,
        DEFAULT_MU,
        import_scenario,
        import_summary,
        is_imported_scenario,
        library_key,
    )
    from mplib.library.writer import atomic_text

    positive(**{"--mu": mu})
    mu = DEFAULT_MU if mu is None else mu
    if out_path.suffix.lower() not in (".yaml", ".yml"):
        raise MplibError(f"--out {out_path}: expected a file name ending in .yaml or .yml")
    key, lib_file = library_key(library, out_path)
    result = import_scenario(file, mu=mu, library=key, library_path=lib_file,
                             planning_problem=planning_problem, out=out_path,
                             dp_budget_s=DEFAULT_DP_BUDGET_S if dp_budget is None else dp_budget)
    inputs = [file, *([lib_file] if lib_file else [])]
    atomic_text(out_path, result.text, kind="an mplib scenario imported from CommonRoad",
                replaceable=is_imported_scenario, overwrite=force, inputs=inputs)
    summary = import_summary(result, out_path, file)
    if as_json:
        print_json(json.dumps(summary, indent=2))
        return
    import_table(summary, file, out_path)
    for text in result.notes:
        note(text)
    if summary["moving_obstacles"] or {"time", "speed"} & set(result.mapping["target"]):
        note("mplib plan and mplib simulate plan around the moving obstacles and for the "
             "target's time and speed (mplib commonroad check tests them)")
    out.print(f"wrote [bold]{escape(str(out_path))}[/]")


def check_solution_option(solution: Path | None, loaded) -> None:
    """Check ``--solution`` before planning: an .xml name, a scenario with a CommonRoad
    source, the extra installed."""
    if solution is None:
        return
    from mplib.library.writer import check_file_replaceable

    if solution.suffix.lower() != ".xml":
        raise MplibError(f"--solution {solution}: expected a file name ending in .xml")
    if loaded.scenario.source is None or loaded.scenario.source.format != "commonroad":
        raise MplibError(f"--solution: {loaded.path} names no CommonRoad source (import the "
                         "scenario with mplib commonroad import)")
    from mplib.adapters.commonroad import require

    require()
    check_file_replaceable(solution, **solution_kind([]))  # before the work, not after


def solution_kind(inputs: list[Path]) -> dict:
    """How ``--solution`` may be replaced: an earlier solution only (no --force for it)."""
    from mplib.adapters.commonroad_solution import is_solution_file

    return {"kind": "a CommonRoad solution", "replaceable": is_solution_file,
            "inputs": inputs, "forceable": False}


def write_trajectory_solution(solution: Path, parts: list[tuple[dict, SourceConfig]],
                               computation_time: float, inputs: list[Path]) -> None:
    """Write trajectories sampled at the scenario's time step, ``(trajectory, source)`` per
    planning problem, as one CommonRoad solution file."""
    from mplib.adapters.commonroad_solution import VEHICLE_MODEL, VEHICLE_TYPE, solution_text
    from mplib.library.writer import atomic_text

    text = solution_text(parts, computation_time=computation_time)
    atomic_text(solution, text, **solution_kind(inputs))
    ids = ", ".join(str(source.planning_problem) for _, source in parts)
    which = f"planning problem{'s' if len(parts) > 1 else ''} {ids}"
    note(f"wrote the CommonRoad solution {solution} ({which}; vehicle model {VEHICLE_MODEL}, "
         f"type {VEHICLE_TYPE}, dt {parts[0][1].time_step:g} s)")


@commonroad_app.command("check")
@guard
def commonroad_check(
    file: Annotated[Path, typer.Argument(help="CommonRoad scenario (.xml)")],
    solution: Annotated[Path, typer.Argument(help="CommonRoad solution (.xml)")],
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
) -> None:
    """Check a solution with commonroad-drivability-checker: collisions over time, the road
    boundary and enclosure in the lanelets, the goal, kinematic feasibility, and the
    checker's own valid_solution. Exit 0 if every part passes (verified), 3 if not."""
    from mplib.adapters.commonroad_batch import planning_problem_ids
    from mplib.adapters.commonroad_solution import check_solution

    results = check_solution(file, solution)
    if as_json:
        print_json(json.dumps([r.to_json() for r in results], indent=2))
    else:
        check_tables(results, file, solution)
    solved = {r.planning_problem for r in results}
    missing = [pp for pp in planning_problem_ids(file) if pp not in solved]
    if missing:
        note(f"{solution} has no trajectory for planning problem(s) "
             f"{', '.join(map(str, missing))} of {file}, so valid_solution fails (plan or "
             "simulate --planning-problem all writes one file for every problem)")
    if not all(r.passed for r in results):
        raise typer.Exit(ExitStatus.NOT_FEASIBLE)


@commonroad_app.command("solve")
@guard
def commonroad_solve(
    files: Annotated[list[Path], typer.Argument(
        help="CommonRoad scenarios (.xml) and folders of them (their *.xml)")],
    library: Annotated[str, typer.Option(
        "--library", help="library (file, shipped name, or a family's index.json: its member "
        "for mu); the value functions are stored beside it, <library>.vf/")],
    out_dir: Annotated[Path, typer.Option(
        "--out", help="folder for the solutions, results.json and results.csv (created if "
        "missing)")],
    planning_problem: Annotated[str | None, typer.Option(
        "--planning-problem", help="planning-problem id to solve in every file, or 'all' "
        "(default: each file's only one)")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", help="local worker processes (default: the number of cores)")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="run the tasks on a running Dask cluster, tcp://HOST:PORT "
        "(needs mplib-agile[cluster]; its workers must see the files, the library and --out)")] = (
        None),
    scheduler_timeout: SchedulerTimeout = None,
    time_limit: Annotated[float | None, typer.Option(
        "--time-limit", help="wall-time budget of each plan's search [s]")] = None,
    dp_budget: DpBudget = None,
    mu: CommonRoadMu = None,
    as_json: Annotated[bool, typer.Option("--json", help="print results.json instead of a "
                                          "table")] = False,
) -> None:
    """Solve a whole folder: each planning problem imported, solve-dp, planned, written as a
    solution and checked, as tasks on local processes or a Dask cluster. Exit 0 when every
    task ran, whatever its verdict (the summary says how many are verified)."""
    from mplib.adapters.commonroad_batch import solve_batch

    pp = planning_problem_choice(planning_problem)
    result = run_tasks(scheduler, workers, scheduler_timeout, lambda executor, progress:
                       solve_batch(files, existing_library_file(library), out_dir,
                                   planning_problem=pp, mu=mu, time_limit_s=time_limit,
                                   dp_budget_s=dp_budget,
                                   executor=executor, workers=workers, progress=progress))
    if as_json:
        print_json(json.dumps(result.to_json(), indent=2))
    else:
        solve_table(result)
    err.print(escape(f"{result.summary} (results.json, results.csv in {result.out})"),
              soft_wrap=True)

