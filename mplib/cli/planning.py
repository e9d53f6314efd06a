"""``mplib solve-dp`` and ``mplib plan``: the value function and the plans from it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from mplib.cli.base import app
from mplib.cli.commonroad import check_solution_option, write_trajectory_solution
from mplib.cli.options import (
    CommonRoadMu,
    PlanningProblems,
    ScenarioArg,
    positive,
    reading_library,
    scenario_inputs,
)
from mplib.cli.render import plan_table, value_table
from mplib.errors import ExitStatus, MplibError
from mplib.shell import (
    Bars,
    err,
    fail,
    guard,
    note,
    picture_file,
    print_json,
)
from mplib.shell import progress as _progress


@app.command("solve-dp", short_help="Solve the dynamic program (eq. 13) of a scenario into "
             "its library.")
@guard
def solve_dp_cmd(
    scenario: ScenarioArg,
    library: Annotated[Path | None, typer.Option(
        "--library", help="library (default: the scenario's 'library'; a shipped library is "
        "never written, its working copy in the current folder is)")] = None,
    max_memory_mb: Annotated[float, typer.Option(
        "--max-memory-mb", help="refuse a grid whose DP needs more memory [MiB]")] = 4096.0,
    mu: CommonRoadMu = None,
    planning_problem: PlanningProblems = None,
    reference: Annotated[bool, typer.Option(
        "--reference", help="build the rasters and the target test by the brute-force "
        "reference methods (the same value function, slower)")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
) -> None:
    """Solve the dynamic program (eq. 13) of a scenario; store its value function in the
    library. Exit 3 (after storing it) if the target cannot be reached from the start.
    With --planning-problem all, each planning problem of a CommonRoad file in turn."""
    from mplib.pipeline import solve_dp, start_value

    positive(**{"--max-memory-mb": max_memory_mb})
    inputs = scenario_inputs(scenario, library, mu, planning_problem)
    summaries, unreachable = [], []
    for loaded, lib, import_s in inputs:
        with _progress(counted=False) as bar:
            bars = Bars(bar)

            def sized(problem, solves: int, bars=bars) -> None:
                both = ("" if solves == 1
                        else f" ({solves} solves: every obstacle, static ones only)")
                bars.labels.update(transitions=f"placing and checking actions{both}",
                                   sweeps=f"value iteration sweeps{both}")

            build = solve_dp(loaded, lib, on_problem=sized, progress=bars,
                             max_memory_mb=max_memory_mb, reference=reference,
                             import_s=import_s)
        note(build.note)
        for value in (build.value, *(build.static[1:] if build.static else ())):
            if not value.converged:
                note(f"value iteration {value.message}")
        summary = build.to_json()
        j_start, why = start_value(build)
        if as_json:
            summaries.append(_for_problem(summary, loaded, len(inputs)))
        else:
            value_table(summary, build, j_start)
        if why:
            unreachable.append(why if len(inputs) == 1 else f"{_problem(loaded)}: {why}")
    if as_json:
        print_json(json.dumps(summaries if len(inputs) > 1 else summaries[0], indent=2))
    if unreachable:
        raise fail(f"{'; '.join(unreachable)} (value function stored)",
                   ExitStatus.NOT_FEASIBLE)


@app.command()
@guard
def plan(
    scenario: ScenarioArg,
    library: Annotated[Path | None, typer.Option(
        "--library", help="library (default: the scenario's 'library')")] = None,
    start: Annotated[str | None, typer.Option(
        "--from", help="start state X,Y,PSI,TRIM in m, m, rad and a trim name (default: the "
        "scenario's)")] = (
        None),
    exclude: Annotated[str | None, typer.Option(
        "--exclude", help="primitives not to use: names or globs, comma-separated")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
    png: Annotated[Path | None, typer.Option("--png", help="picture file (.png) of the plan")] = (
        None),
    solution: Annotated[Path | None, typer.Option(
        "--solution", help="CommonRoad solution file (.xml) of a feasible plan (a scenario "
        "imported with mplib commonroad import, or a CommonRoad .xml; needs "
        "mplib-agile[commonroad])")] = None,
    mu: CommonRoadMu = None,
    planning_problem: PlanningProblems = None,
    max_expansions: Annotated[int, typer.Option(
        "--max-expansions", help="states the search may expand")] = 400,
    time_limit: Annotated[float | None, typer.Option(
        "--time-limit", help="wall-time budget of the search in (X, Y, ψ, q, t) [s]")] = None,
) -> None:
    """Plan with a solved value function; exit 0 if a feasible plan exists, 3 if none does.

    With moving obstacles, or a target time or speed interval, the plan comes from the
    search in (X, Y, ψ, q, t) from scenario time 0 (docs/planning.md). With
    --planning-problem all, every planning problem of a CommonRoad file is planned, and
    --solution holds them all (written only if every one has a plan)."""
    from mplib.pipeline import plan_scenario

    picture_file(png)
    if planning_problem == "all":
        for name, value in (("--from", start), ("--png", png)):
            if value is not None:
                raise MplibError(f"{name}: applies to one planning problem, not to "
                                 "--planning-problem all")
    inputs = [(loaded, lib) for loaded, lib, _ in
              scenario_inputs(scenario, library, mu, planning_problem)]
    pose, trim = None, None
    if start is not None:
        pose, trim = _parse_start(start)
    patterns = [p.strip() for p in exclude.split(",") if p.strip()] if exclude else None
    if max_expansions < 1:
        raise MplibError(f"--max-expansions: expected an integer >= 1, found {max_expansions}")
    if time_limit is not None:
        positive(**{"--time-limit": time_limit})
    plans = []
    for loaded, lib in inputs:
        path = reading_library(loaded, lib)
        check_solution_option(solution, loaded)
        planner, result = plan_scenario(loaded, path, pose=pose, trim=trim, exclude=patterns,
                                        max_expansions=max_expansions, time_limit_s=time_limit)
        plans.append((loaded, path, planner, result))
    if png is not None:
        from mplib.plots.planning import plot_plan

        _, _, planner, result = plans[0]
        plot_plan(planner, result, png, plans[0][0].scenario)
    payloads = []
    for loaded, _, planner, result in plans:
        if as_json:
            payload = result.to_json()
            payload["excluded"] = planner.excluded
            stages = planner.attrs.get("stage_times_s")
            payload["solve_dp_stage_times_s"] = (None if stages is None
                                                 else json.loads(str(stages)))
            payloads.append(_for_problem(payload, loaded, len(plans)))
        else:
            plan_table(planner, result)
    if as_json:
        print_json(json.dumps(payloads if len(plans) > 1 else payloads[0], indent=2))
    failed = [(loaded, result) for loaded, _, _, result in plans if not result.feasible]
    for loaded, result in failed:
        which = "" if len(plans) == 1 else f" ({_problem(loaded)})"
        err.print(f"[bold red]no feasible plan{escape(which)}:[/] {escape(result.reason)}",
                  soft_wrap=True)
    if failed:
        if solution is not None:
            note(f"no solution written to {solution}")
        raise typer.Exit(ExitStatus.NOT_FEASIBLE)
    if solution is not None:
        _write_solution(solution, plans)


def _problem(loaded) -> str:
    return f"planning problem {loaded.scenario.source.planning_problem}"


def _for_problem(payload: dict, loaded, count: int) -> dict:
    """A command's JSON for one scenario, led by its planning problem when it is one of
    several (``--planning-problem all``)."""
    if count == 1:
        return payload
    return {"planning_problem": loaded.scenario.source.planning_problem,
            "scenario": loaded.scenario.name, **payload}


def _parse_start(text: str) -> tuple[list[float], str]:
    """``--from X,Y,PSI,TRIM`` as a finite pose [m, m, rad] and a trim name."""
    parts = [p.strip() for p in text.split(",")]
    try:
        if len(parts) != 4:
            raise ValueError
        pose = [float(v) for v in parts[:3]]
    except ValueError:
        raise MplibError(f"--from: expected X,Y,PSI,TRIM (e.g. 10,0,0,straight), found "
                         f"{text[:80]!r}") from None
    if not all(math.isfinite(v) for v in pose):
        raise MplibError(f"--from: X, Y and PSI must be finite numbers, found {text[:80]!r}")
    return pose, parts[3]


def _write_solution(solution: Path, plans: list) -> None:
    """One solution file of the plans ``(loaded, library, planner, plan)``."""
    from mplib.adapters.commonroad_solution import plan_trajectory

    parts, inputs = [], []
    for loaded, path, planner, result in plans:
        reference, how = plan_trajectory(loaded, result, planner.lib)
        if how:
            note(how if len(plans) == 1 else f"{_problem(loaded)}: {how}")
        parts.append((reference, loaded.scenario.source))
        inputs += [loaded.path, path]
    write_trajectory_solution(solution, parts, sum(p[3].wall_time for p in plans), inputs)

