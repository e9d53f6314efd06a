"""``mplib build``: a library family from a build spec.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from mplib.cli.base import app
from mplib.cli.options import Force
from mplib.cli.render import build_tables
from mplib.errors import ExitStatus, MplibError
from mplib.shell import err, fail, guard, print_json, say
from mplib.shell import progress as _progress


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
    scheduler_timeout: Annotated[float | None, typer.Option(
        "--scheduler-timeout", help="with --scheduler: seconds to wait for a first worker "
        "at a scheduler that has none (default 60)")] = None,
    force: Force = False,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
) -> None:
    """Build a library per road friction from a build spec, with no hand-set durations."""
    from mplib.families.family import build_family
    from mplib.families.spec import load_spec

    if workers is not None and workers < 1:
        raise MplibError(f"--workers: expected an integer ≥ 1, found {workers}")
    if scheduler_timeout is not None:
        if scheduler is None:
            raise MplibError("--scheduler-timeout: applies to --scheduler only")
        if not math.isfinite(scheduler_timeout) or scheduler_timeout <= 0:
            raise MplibError("--scheduler-timeout: expected a number of seconds > 0, found "
                             f"{scheduler_timeout:g}")
    loaded = load_spec(spec)
    executor = None
    if scheduler is not None:
        from mplib.families.dask_cluster import WORKER_TIMEOUT_S, DaskExecutor

        executor = DaskExecutor.connect(scheduler, scheduler_timeout or WORKER_TIMEOUT_S)
    try:
        with _progress(eta=True) as bar:
            task = bar.add_task("tasks", total=None)

            def show(outcome, counts):
                bar.update(task, total=counts["total"], completed=counts["done"]
                           + counts["cached"] + counts["failed"],
                           description=f"tasks: {counts['running']} running, "
                           f"{counts['cached']} cached, {counts['failed']} failed")
                if outcome is not None and outcome.status == "failed":
                    err.print(f"  {escape(outcome.name)} [red]failed[/]: "
                              f"{escape(outcome.message)}", soft_wrap=True)
                elif outcome is not None and not err.is_terminal:  # a log: every task
                    say(f"  {outcome.name}: {outcome.status} ({counts['done']} done, "
                        f"{counts['cached']} cached of {counts['total']} so far)")

            result = build_family(loaded, out_dir, executor=executor, workers=workers,
                                  cache=cache, force=force, progress=show)
    finally:
        if executor is not None:
            executor.close()
    if as_json:
        print_json(json.dumps(_build_json(result), indent=2))
    else:
        build_tables(result)
    if result.failed:
        names = "; ".join(f"{o.name}: {o.message}" for o in result.failed)
        raise fail(f"{len(result.failed)} task(s) failed (the others landed): {names}",
                   ExitStatus.SOLVE_FAILED)


def _build_json(result) -> dict:
    return {
        "index": str(result.index), "wall_time_s": round(result.wall_time, 3),
        "workers": result.workers, "counts": result.counts(),
        "libraries": [{"path": str(m.path), "mu": m.mu, "trims": m.trims,
                       "maneuvers": m.maneuvers, "cannot_leave": m.cannot_leave,
                       "cannot_reach": m.cannot_reach} for m in result.members],
        "left_out": [{"mu": x.mu, "kind": x.kind, "name": x.name, "reason": x.reason}
                     for x in result.left_out],
        "tasks": [{"name": o.name, "kind": o.kind, "status": o.status, "message": o.message,
                   "wall_time_s": round(o.wall_time, 3), "started_s": round(o.started, 3),
                   "finished_s": round(o.finished, 3)} for o in result.outcomes],
        "value_functions": result.value_functions,
    }

