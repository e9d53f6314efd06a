"""``mplib inspect``, ``mplib init``, ``mplib scenarios`` and ``mplib schema``: library files,
the shipped examples and the config schemas.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from mplib.cli.base import app
from mplib.cli.render import family_tables, library_tables
from mplib.resources import library_file, shipped
from mplib.shell import (
    guard,
    out,
    print_json,
)


@app.command()
@guard
def inspect(
    file: Annotated[str, typer.Argument(
        help="library file (.h5), or the name of a shipped library")] = "paper_car_mu055",
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
) -> None:
    """Show a library file: provenance, vehicle, trims (and maneuvers, value functions)."""
    from mplib.library import read_library
    from mplib.library.index import is_family_index

    found = library_file(file)
    if is_family_index(found):
        _inspect_family(found, as_json)
        return
    lib = read_library(found)
    if as_json:
        from mplib.planning.automaton import Automaton

        summary = lib.summary()
        summary["automaton"] = Automaton.from_library(lib).summary()
        print_json(json.dumps(summary, indent=2))
        return
    library_tables(lib, found)


def _inspect_family(path: Path, as_json: bool) -> None:
    """A family's index: its members, trims per speed, maneuvers with their durations."""
    from mplib.library.index import read_index

    index = read_index(path)
    if as_json:
        print_json(json.dumps(json.loads(path.read_text(encoding="utf-8")), indent=2))
        return
    family_tables(path, index)


@app.command()
@guard
def init(
    folder: Annotated[Path | None, typer.Argument(
        help="folder for the copy (created if missing; default: the current folder, if it "
        "is empty)")] = None,
) -> None:
    """Write an editable copy of the example configs and libraries into FOLDER."""
    from mplib.workspace import init_workspace

    ws = init_workspace(folder)
    out.print(f"wrote {len(ws.files)} files into [bold]{escape(str(ws.folder))}[/]: "
              "configs/{vehicles,trims,maneuvers,scenarios,families}/ and libraries/")
    out.print("next, the main job (plan and drive the drifting corner on ice):")
    for step in ws.next_steps:
        out.print(f"  {escape(step)}")
    out.print("every shipped scenario: mplib scenarios")


@app.command()
@guard
def scenarios(
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
) -> None:
    """List the shipped scenarios (each runs by name: mplib simulate NAME)."""
    from mplib.config import read_yaml

    rows = []
    for name, path in shipped("scenario").items():
        data, _ = read_yaml(path)
        rows.append({"name": name, "description": str(data.get("description", "")),
                     "mu": data.get("mu"), "library": data.get("library"), "path": str(path)})
    if as_json:
        print_json(json.dumps(rows, indent=2))
        return
    t = Table(title="shipped scenarios")
    for col in ("name", "μ", "library", "description"):
        t.add_column(col)
    for r in rows:
        t.add_row(r["name"], str(r["mu"]), escape(str(r["library"])), escape(r["description"]))
    out.print(t)


@app.command()
@guard
def schema(
    kind: Annotated[str, typer.Argument(
        help="vehicle, trims, maneuvers, scenario or build")],
) -> None:
    """Print the JSON Schema of a config file kind, for editors (completion and checks)."""
    from mplib.families.config_kinds import config_schema

    print_json(json.dumps(config_schema(kind), indent=2))

