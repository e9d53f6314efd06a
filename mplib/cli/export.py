"""``mplib export ...``: a library's primitives for other tools.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from mplib.cli.base import app
from mplib.cli.options import Force, positive
from mplib.errors import MplibError
from mplib.resources import library_file
from mplib.shell import (
    Bars,
    guard,
    out,
    picture_file,
    print_json,
)
from mplib.shell import progress as _progress

export_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None,
                         help="Write a library's primitives for other tools.")


app.add_typer(export_app, name="export")


LibraryArg = Annotated[str, typer.Argument(
    help="library file (.h5), or the name of a shipped library")]


def _export_library(file: str):
    from mplib.library import read_library

    return read_library(library_file(file))


def _export_write(out_path: Path | None, payload: dict, kind: str, force: bool,
                  inputs: list[Path]) -> None:
    """The export to --out (:func:`mplib.adapters.nav2.write_export`), or to stdout."""
    from mplib.adapters.nav2 import export_text, write_export

    if out_path is None:
        print_json(export_text(payload))
        return
    write_export(out_path, payload, kind, overwrite=force, inputs=inputs)
    out.print(f"wrote [bold]{escape(str(out_path))}[/]")


@export_app.command("nav2")
@guard
def export_nav2(
    library: Annotated[str, typer.Argument(
        help="library file (.h5), shipped library's name, or a family index (.json)")],
    speed: Annotated[float, typer.Option("--speed", help="trim speed of the lattice [m/s]")],
    grid_resolution: Annotated[float, typer.Option(
        "--grid-resolution", help="costmap resolution Nav2 will use [m]")],
    headings: Annotated[int, typer.Option(
        "--headings", help="number of lattice headings (a multiple of 8)")],
    out_path: Annotated[Path, typer.Option(
        "--out", help="lattice file (.json) to write; for an index, a folder")],
    mu: Annotated[float | None, typer.Option(
        "--mu", help="road friction of the library (checked; selects an index's members)")
    ] = None,
    drift: Annotated[bool, typer.Option(
        "--drift", help="also the drift entry/hold/exit primitives")] = False,
    coast_time: Annotated[float, typer.Option(
        "--coast-time", help="about how long the straight primitive coasts [s]")] = 1.0,
    png: Annotated[Path | None, typer.Option(
        "--png", help="picture (.png) of the lattice: one heading's primitives and a "
                      "chained sequence")] = None,
    force: Force = False,
) -> None:
    """One Nav2 State Lattice file per library: its trims of one speed, every primitive on
    Nav2's grid and heading bins."""
    from mplib.adapters.nav2 import heading_offsets, nav2_lattice, nav2_targets

    positive(**{"--speed": speed, "--grid-resolution": grid_resolution,
                 "--coast-time": coast_time, "--mu": mu})
    heading_offsets(headings)
    picture_file(png)
    jobs = nav2_targets(library, out_path, mu=mu, picture=png is not None)
    for source, target in jobs:
        lib = _export_library(str(source))
        if mu is not None and abs(lib.mu - mu) > 1e-9:
            raise MplibError(f"--mu {mu:g}: {library} is a library for mu = {lib.mu:g}")
        with _progress() as bar:
            payload = nav2_lattice(
                lib, speed=speed, grid_resolution=grid_resolution, num_of_headings=headings,
                drift=drift, coast_time=coast_time, source=lib.path.name,
                progress=Bars(bar, {"primitives": f"nav2 {lib.path.name}"}))
        _export_write(target, payload, "nav2", force, [lib.path])
        if png is not None:
            from mplib.adapters.nav2_plot import plot_lattice

            plot_lattice(payload, png)
            out.print(f"wrote [bold]{escape(str(png))}[/]")


@export_app.command("json")
@guard
def export_json(
    library: LibraryArg,
    out_path: Annotated[Path | None, typer.Option("--out", help="JSON file to write (default: "
                                                  "stdout)")] = None,
    force: Force = False,
) -> None:
    """Every trim and maneuver of a library as JSON, arrays included."""
    from mplib.adapters.nav2 import library_json

    lib = _export_library(library)
    _export_write(out_path, library_json(lib), "json", force, [lib.path])

