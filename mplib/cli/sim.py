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
    PlanningProblem,
    ScenarioArg,
    reading_library,
    scenario_input,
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
    planning_problem: PlanningProblem = None,
) -> None:
    """Run the closed loop: planner + NMPC on the simulated car (paper Sec. VII); exit 4 if
    the run misses its scenario's 'expect:'."""
    from mplib.library import check_replaceable
    from mplib.sim.closed_loop import simulate as run
    from mplib.sim.closed_loop import steps_per

    picture_folder(png)
    loaded, library = scenario_input(scenario, library, mu, planning_problem)
    path = reading_library(loaded, library)
    inputs = [loaded.path, path, loaded.vehicle_path]
    if out_path is not None:
        check_replaceable(out_path, kind="run", overwrite=force, inputs=inputs)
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
    if solution is not None:
        source = loaded.scenario.source
        write_trajectory_solution(solution, result.sampled(source.time_step), source,
                                   result.summary.wall_time_s, inputs)
    s = result.summary
    if as_json:
        print_json(json.dumps(result.to_json(), indent=2))
        expect_exit(s)
        return
    run_table(s, loaded.scenario.sim.duration)
    if out_path is not None:
        out.print(f"run log: [bold]{escape(str(out_path))}[/]")
    expect_exit(s)


def expect_exit(summary: SimSummary) -> None:
    """Exit 4 when the run missed its scenario's ``expect:`` (one stderr line per miss)."""
    for miss in summary.expect_misses:
        err.print(f"[bold red]expect missed:[/] {escape(str(miss.key))}: expected "
                  f"{escape(str(miss.expected))}, got {escape(str(miss.got))}",
                  soft_wrap=True)
    if not summary.expect_met:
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

