"""``mplib simulate`` and ``mplib plot``: the closed loop and its pictures.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape
from typer.core import TyperArgument, TyperCommand

from mplib.cli.base import app
from mplib.cli.commonroad import check_solution_option, write_trajectory_solution
from mplib.cli.options import (
    CommonRoadMu,
    Force,
    PlanningProblems,
    ScenarioArg,
    reading_library,
    scenario_inputs,
)
from mplib.cli.render import run_table
from mplib.errors import ExitStatus, MplibError
from mplib.shell import (
    Bars,
    err,
    guard,
    out,
    picture_folder,
    print_json,
)
from mplib.shell import progress as _progress

if TYPE_CHECKING:
    from mplib.sim.summary import SimSummary


@app.command()
@guard
def simulate(
    scenario: ScenarioArg,
    library: Annotated[Path | None, typer.Option(
        "--library", help="library with the scenario's value function (default: the "
        "scenario's 'library')")] = None,
    out_path: Annotated[Path | None, typer.Option("--out", help="HDF5 run file to write")] = None,
    force: Force = False,
    png: Annotated[Path | None, typer.Option("--png", help="folder for the pictures")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the summary as JSON")] = False,
    solution: Annotated[Path | None, typer.Option(
        "--solution", help="CommonRoad solution file (.xml) of the executed trajectory (a "
        "scenario imported with mplib commonroad import, or a CommonRoad .xml; needs "
        "mplib-agile[commonroad])")] = None,
    mu: CommonRoadMu = None,
    planning_problem: PlanningProblems = None,
) -> None:
    """Run the closed loop: planner + NMPC on the simulated car (paper Sec. VII); exit 4 if
    the run misses its scenario's 'expect:'. With --planning-problem all, one run per
    planning problem of a CommonRoad file, and --solution holds every executed trajectory."""
    from mplib.library import check_replaceable
    from mplib.sim.closed_loop import simulate as run
    from mplib.sim.closed_loop import steps_per

    picture_folder(png)
    if out_path is not None and planning_problem == "all":
        raise MplibError("--out: a run file holds one run, not those of --planning-problem "
                         "all (simulate each planning problem with its own --out)")
    runs = []
    for loaded, lib, _ in scenario_inputs(scenario, library, mu, planning_problem):
        path = reading_library(loaded, lib)
        runs.append((loaded, path, [loaded.path, path, loaded.vehicle_path]))
    if out_path is not None:
        check_replaceable(out_path, kind="run", overwrite=force, inputs=runs[0][2])
    for loaded, _, _ in runs:
        if png is not None:  # before the run, not after it
            from mplib.plots import check_pictures
            from mplib.plots.sim import RUN_PICTURES

            check_pictures([png / f"{loaded.scenario.name}_{k}.png" for k in RUN_PICTURES],
                           force=force)
        check_solution_option(solution, loaded)
        if solution is not None:
            try:
                steps_per(loaded.scenario.source.time_step, loaded.scenario.sim.control_dt)
            except ValueError as exc:
                raise MplibError(f"--solution: {loaded.path}: the scenario's {exc}") from None
    results = []
    for loaded, path, inputs in runs:
        with _progress() as bar:
            result = run(loaded, path,
                         progress=Bars(bar, {"steps": f"simulating {loaded.scenario.name}"}))
        if out_path is not None:
            from mplib.scenario.runfile import write_run

            write_run(out_path, result, overwrite=force, inputs=inputs)
        if png is not None:
            from mplib.plots.sim import plot_run
            from mplib.scenario.runfile import run_view

            plot_run(run_view(result), png, force=force)
        results.append(result)
    if solution is not None:
        parts = [(result.sampled(loaded.scenario.source.time_step), loaded.scenario.source)
                 for (loaded, _, _), result in zip(runs, results, strict=True)]
        write_trajectory_solution(solution, parts,
                                  sum(r.summary.wall_time_s for r in results),
                                  [p for _, _, inputs in runs for p in inputs])
    if as_json:
        data = [r.to_json() for r in results]
        if len(runs) > 1:
            data = [{"planning_problem": loaded.scenario.source.planning_problem,
                     "scenario": loaded.scenario.name, **d}
                    for (loaded, _, _), d in zip(runs, data, strict=True)]
        print_json(json.dumps(data if len(runs) > 1 else data[0], indent=2))
    else:
        for (loaded, _, _), result in zip(runs, results, strict=True):
            run_table(result.summary, loaded.scenario.sim.duration)
        if out_path is not None:
            out.print(f"run log: [bold]{escape(str(out_path))}[/]")
    expect_exit([r.summary for r in results])


def expect_exit(summaries: list[SimSummary]) -> None:
    """Exit 4 when a run missed its scenario's ``expect:`` (one stderr line per miss)."""
    for summary in summaries:
        for miss in summary.expect_misses:
            err.print(f"[bold red]expect missed:[/] {escape(str(miss.key))}: expected "
                      f"{escape(str(miss.expected))}, got {escape(str(miss.got))}",
                      soft_wrap=True)
    if not all(summary.expect_met for summary in summaries):
        raise typer.Exit(ExitStatus.EXPECT_MISSED)


class _PathsCommand(TyperCommand):
    """A command whose list-of-paths argument reads ``RUN_FILE <path>...`` in its help, not
    typer's ``<list[Path]>``."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        for param in self.params:
            if isinstance(param, TyperArgument) and param.nargs == -1:
                param.display_type = lambda ctx: "<path>..."  # type: ignore[method-assign]


@app.command("plot", cls=_PathsCommand)
@guard
def plot_cmd(
    runs: Annotated[list[Path], typer.Argument(metavar="RUN_FILE",
                                               help="one or more run files of mplib "
                                               "simulate --out")],
    png: Annotated[Path, typer.Option("--png", help="folder for the pictures")] = Path("."),
    force: Annotated[bool, typer.Option(
        "--force", help="replace PNG pictures that mplib did not draw")] = False,
) -> None:
    """Redraw every picture of a saved run; several runs: one overlay of their trajectories
    and tracking errors (e.g. default against ideal plant, attentive against distracted)."""
    from mplib.plots.sim import plot_run, plot_runs
    from mplib.scenario.runfile import read_run

    picture_folder(png)
    views = [read_run(p) for p in runs]
    if len(views) == 1:
        written = plot_run(views[0], png, force=force)
    else:
        names = "_".join(dict.fromkeys(v.scenario.name for v in views))
        written = [plot_runs(views, png / f"overlay_{names}.png", force=force)]
    for p in written:
        out.print(str(p))

