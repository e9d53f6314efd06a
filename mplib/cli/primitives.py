"""``mplib trims``, ``mplib maneuvers`` and ``mplib clothoid``: the motion primitives.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from mplib.cli.base import app
from mplib.cli.options import SHIPPED_CONFIGS, Force, positive, shipped_config
from mplib.cli.render import clothoid_table, maneuver_tables, trims_tables
from mplib.errors import ExitStatus, MplibError
from mplib.progress import Step
from mplib.resources import library_file
from mplib.shell import (
    Bars,
    err,
    fail,
    guard,
    note,
    out,
    picture_file,
    picture_folder,
    print_json,
)
from mplib.shell import progress as _progress


@app.command()
@guard
def trims(
    config: Annotated[Path | None, typer.Argument(
        help=f"trims config YAML (default: {SHIPPED_CONFIGS} trims/default.yaml)")] = None,
    out_path: Annotated[Path | None, typer.Option("--out", help="library file to write")] = None,
    force: Force = False,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
    png: Annotated[Path | None, typer.Option(
        "--png", help="picture file (.png) of the equilibrium branches")] = None,
) -> None:
    """Solve the trim equilibria of a trims config (Table I) and write a library."""
    from mplib.pipeline import build_trims
    from mplib.primitives.paper import TABLE_I
    from mplib.primitives.trims import load_trims_config

    picture_file(png)
    loaded = load_trims_config(config or shipped_config("trims"))
    with _progress() as bar:
        build = build_trims(loaded, out_path, progress=Bars(bar), overwrite=force)
    if png is not None:
        from mplib.plots.trims import plot_branches

        plot_branches(build.model, build.results, png)
    if build.path is None:
        note("no --out: the trims were solved and no library was written")
    if build.dropped:
        note(f"dropped the value functions {', '.join(build.dropped)} with the library it "
             "replaced (solved from other primitives; re-run mplib solve-dp)")
    if as_json:
        print_json(json.dumps(build.to_json(), indent=2))
        return
    trims_tables(build, TABLE_I)
    if build.path:
        out.print(f"wrote [bold]{escape(str(build.path))}[/]")


@app.command()
@guard
def maneuvers(
    config: Annotated[Path | None, typer.Argument(
        help=f"maneuvers config YAML (default: {SHIPPED_CONFIGS} maneuvers/default.yaml)")] = (
        None),
    library: Annotated[Path | None, typer.Option(
        "--library", help="library to add the maneuvers to (default: a working copy of the "
        "shipped paper_car_mu055 in the current folder)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
    keep_going: Annotated[bool, typer.Option(
        "--keep-going", help="store the maneuvers that succeed even if some fail")] = False,
    png: Annotated[Path | None, typer.Option("--png", help="folder for maneuver pictures")] = None,
    force: Annotated[bool, typer.Option(
        "--force", help="drop the value functions that the new maneuvers invalidate, and "
        "replace PNG pictures in --png that mplib did not draw")] = False,
) -> None:
    """Optimise the maneuvers of a config (Table II) and store them in a library; its value
    functions stay if the primitives are unchanged (refused otherwise, unless --force)."""
    from mplib.pipeline import build_maneuvers
    from mplib.primitives.paper import TABLE_II

    picture_folder(png)
    config = config or shipped_config("maneuvers")
    with _progress() as bar:

        def solved(step: Step) -> None:
            r = step.item
            mark = "[green]ok[/]" if r.success else "[red]FAILED[/]"
            err.print(f"  {r.name:<28} {mark} {r.wall_time:6.2f} s  {r.iterations:4d} it")

        build = build_maneuvers(config, library_file(library or "paper_car_mu055"),
                                keep_going=keep_going, progress=Bars(bar, on_item=solved),
                                overwrite=force)
    note(build.note)
    if build.dropped:
        note(f"dropped the value functions {', '.join(build.dropped)} (solved from other "
             "primitives; re-run mplib solve-dp)")
    if png is not None:
        _maneuver_pictures(build, png, force)
    if as_json:
        print_json(json.dumps({
            "library": str(build.path), "k_lateral": build.lateral_coefficient,
            "maneuvers": [r.to_json() for r in build.results],
        }, indent=2))
    else:
        maneuver_tables(build, TABLE_II)
    if build.failed:
        names = ", ".join(f"{r.name} ({r.status}: {r.message})" for r in build.failed)
        raise fail(f"{len(build.failed)} maneuver(s) failed and were not stored: {names}",
                   ExitStatus.SOLVE_FAILED)


def _maneuver_pictures(build, folder: Path, force: bool) -> None:
    from mplib.library import read_library
    from mplib.plots.maneuvers import plot_library_maneuvers

    plot_library_maneuvers(read_library(build.path), build.model, folder, force=force)
    out.print(f"pictures in [bold]{escape(str(folder))}[/]")


@app.command()
@guard
def clothoid(
    a: Annotated[float, typer.Option("--a", help="clothoid sharpness a [1/m]")],
    L: Annotated[float, typer.Option("--L", help="length of each of the 4 pieces [m]")],
    speed: Annotated[float, typer.Option("--speed", help="longitudinal speed ẋ [m/s]")],
    mu: Annotated[float, typer.Option("--mu", help="road friction μ [-]")] = 0.55,
    k: Annotated[float | None, typer.Option(
        "--k", help="eq. 10 coefficient (default: from --library, else the paper's 0.46)")] = None,
    library: Annotated[Path | None, typer.Option(
        "--library", help="library whose k_lateral to use")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
    png: Annotated[Path | None, typer.Option("--png", help="draw Fig. 4 (paths, curvature)")] = (
        None),
) -> None:
    """The four-clothoid lane change p10: displacement, curvature and eq. 10 feasibility."""
    from mplib.primitives import clothoid as cl

    positive(**{"--a": a, "--L": L, "--speed": speed, "--mu": mu, "--k": k})
    picture_file(png)
    if k is None:
        if library is not None:
            from mplib.library import read_library

            lib = read_library(library_file(library))
            if lib.clothoid is None:
                raise MplibError(f"{library}: no /clothoid group (run mplib maneuvers first)")
            k = float(lib.clothoid["attrs"]["k_lateral"])
        else:
            k = cl.PAPER_K_LATERAL
    try:
        result = cl.lane_change_report(a, L, speed, mu, k)
    except ValueError as exc:
        raise MplibError(f"--a {a} --L {L}: {exc}") from None
    if png is not None:
        from mplib.plots.clothoid import plot_lane_changes

        offsets = [(a, L), (a, 0.75 * L), (a, 1.25 * L), (0.8 * a, L), (1.2 * a, L)]
        plot_lane_changes(offsets, speed, mu, k, png)
    if as_json:
        print_json(json.dumps(result, indent=2))
        return
    clothoid_table(result)

