"""``mplib build``: a library family from a build spec.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from mplib.cli.base import app
from mplib.cli.options import Force, SchedulerTimeout, run_tasks
from mplib.cli.render import build_tables
from mplib.errors import ExitStatus
from mplib.shell import (
    fail,
    guard,
    print_json,
)


@app.command()
@guard
def build(
    spec: Annotated[Path, typer.Argument(help="build spec YAML (see docs/build.md)")],
    out_dir: Annotated[Path, typer.Option("--out", help="folder for the libraries and "
                                          "index.json (created if missing)")],
    workers: Annotated[int | None, typer.Option(
        "--workers", help="local worker processes (default: the number of cores)")] = None,
    cache: Annotated[Path | None, typer.Option(
        "--cache", help="task cache folder (default: OUT/.cache)")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="run the tasks on a running Dask cluster, tcp://HOST:PORT "
        "(needs mplib-agile[cluster])")] = None,
    scheduler_timeout: SchedulerTimeout = None,
    force: Force = False,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
) -> None:
    """Build a library per road friction from a build spec, with no hand-set durations."""
    from mplib.families.family import build_family
    from mplib.families.spec import load_spec

    loaded = load_spec(spec)
    result = run_tasks(scheduler, workers, scheduler_timeout, lambda executor, progress:
                       build_family(loaded, out_dir, executor=executor, workers=workers,
                                    cache=cache, force=force, progress=progress))
    if as_json:
        print_json(json.dumps(result.to_json(), indent=2))
    else:
        build_tables(result)
    if result.failed:
        names = "; ".join(f"{o.name}: {o.message}" for o in result.failed)
        raise fail(f"{len(result.failed)} task(s) failed (the others landed): {names}",
                   ExitStatus.SOLVE_FAILED)

