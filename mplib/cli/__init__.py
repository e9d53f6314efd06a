"""The ``mplib`` command line: a thin shell over :mod:`mplib.pipeline` and friends.

It parses arguments, calls the Python API, and prints rich tables or JSON. Every
:class:`~mplib.errors.MplibError` becomes one line on stderr and a non-zero exit.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table
from typer.core import TyperArgument, TyperCommand

from mplib import __version__
from mplib.errors import MplibError
from mplib.resources import library_file, scenario_file, shipped
from mplib.shell import err, fail, guard, note, out, picture_file, picture_folder, print_json, say
from mplib.shell import progress as _progress

app = typer.Typer(
    add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
    rich_markup_mode=None,
    help="Motion-primitive planning for agile ground vehicles (Gray et al., ACC 2012).",
)

SHIPPED_CONFIGS = "the shipped example"
ScenarioArg = Annotated[str, typer.Argument(
    help="scenario YAML, the name of a shipped scenario (see mplib scenarios), or a "
    "CommonRoad .xml (imported in memory, as mplib commonroad import would; needs --library "
    "and mplib-agile[commonroad])")]
CommonRoadMu = Annotated[float | None, typer.Option(
    "--mu", help="road friction μ [-] of a CommonRoad .xml (CommonRoad has none; default "
    "0.9, dry)")]
PlanningProblem = Annotated[int | None, typer.Option(
    "--planning-problem", help="planning-problem id of a CommonRoad .xml (default: the "
    "only one)")]
Force = Annotated[bool, typer.Option(
    "--force", help="replace an output file of the same kind even if it holds more than "
    "this command writes (never one of its inputs, nor a file of another kind)")]


def _version(value: bool) -> None:
    if value:
        print(f"mplib {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(version: Annotated[bool, typer.Option(
        "--version", callback=_version, is_eager=True, help="print the version and exit")] = (
        False)) -> None:
    """Motion-primitive planning for agile ground vehicles (Gray et al., ACC 2012)."""


def _shipped_config(kind: str) -> Path:
    from mplib.resources import data_root

    return data_root() / "configs" / kind / "default.yaml"


def _positive(**values: float | None) -> None:
    """Refuse a numeric option that is not a finite number > 0 (None: not given)."""
    for name, v in values.items():
        if v is not None and not (math.isfinite(v) and v > 0):
            raise MplibError(f"{name}: expected a finite number > 0, found {v}")


def _num(x: float, digits: int = 3) -> str:
    """Fixed-point text without a '-0.000' for round-off values."""
    return f"{x if abs(x) >= 0.5 * 10**-digits else 0.0:.{digits}f}"


def _name_column(table: Table, header: str, names) -> None:
    """A table column of names (trims, maneuvers) that a narrow terminal never cuts: the
    other columns wrap instead."""
    table.add_column(escape(header), no_wrap=True,
                     min_width=max((len(str(n)) for n in names), default=0))


def _deg(x: float) -> str:
    return _num(math.degrees(x), 2)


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
    loaded = load_trims_config(config or _shipped_config("trims"))
    with _progress() as bar:
        task = bar.add_task("trims", total=len(loaded.config.trims))
        build = build_trims(loaded, out_path, progress=lambda name: bar.advance(task),
                            overwrite=force)
    if png is not None:
        from mplib.plots.trims import plot_branches

        plot_branches(build.model, build.results, png)
    if build.path is None:
        note("no --out: the trims were solved and no library was written")
    results = build.results
    if as_json:
        payload = {
            "library": str(build.path) if build.path else None,
            "mu": build.loaded.config.mu,
            "vehicle": build.loaded.vehicle.params.name,
            "trims": [_trim_json(r, TABLE_I.get(r.paper_id)) for r in results],
        }
        print_json(json.dumps(payload, indent=2))
        return
    _trims_tables(build, TABLE_I)
    if build.path:
        out.print(f"wrote [bold]{escape(str(build.path))}[/]")


def _trims_tables(build, table_i) -> None:
    results = build.results
    vehicle, mu = build.loaded.vehicle.params.name, build.loaded.config.mu
    table = Table(title=escape(f"Trims of {vehicle} at μ = {mu}"))
    _name_column(table, "trim", [r.name for r in results])
    for col in ("paper", "ẋ [m/s]", "ẏ [m/s]", "ψ̇ [rad/s]", "δ_f [rad]", "σ_r [-]",
                "β [deg]", "α_f [deg]", "α_r [deg]", "util", "residual", "max Re λ [1/s]", "stable",
                "ms"):
        table.add_column(escape(col), justify="right" if col != "paper" else "left")
    for r in results:
        table.add_row(
            r.name, r.paper_id or "-", *[_num(v) for v in r.body_state],
            *[_num(v, 4) for v in r.input],
            _deg(r.sideslip_rad), _deg(r.front_slip_angle_rad), _deg(r.rear_slip_angle_rad),
            f"{max(r.utilisation):.2f}", f"{r.residual:.1e}", f"{max(r.eigenvalues.real):+.3f}",
            "[green]yes[/]" if r.stable else "[red]no[/]", f"{1e3 * r.wall_time:.1f}",
        )
    out.print(table)
    cmp = Table(title="Ours vs the paper's Table I (ours / paper, difference)")
    _name_column(cmp, "trim", [f"{r.name} ({r.paper_id})" for r in results if r.paper_id])
    for col in ("ẋ", "ẏ", "ψ̇", "δ_f", "σ_r"):
        cmp.add_column(col, justify="right")
    for r in results:
        ref = table_i.get(r.paper_id)
        if ref is None:
            continue
        ours = [*r.body_state, *r.input]
        paper = [*ref[1], *ref[2]]
        cells = [f"{_num(o, d)} / {_num(p, d)} ({o - p:+.{d}f})"
                 for o, p, d in zip(ours, paper, (3, 3, 3, 3, 4), strict=True)]
        cmp.add_row(f"{r.name} ({r.paper_id})", *cells)
    out.print(cmp)
    out.print("Differences come from the model, not from tuning: see docs/trims.md. "
              "Quantities a spec fixes agree by construction.")


def _trim_json(r, ref) -> dict:
    d = {
        "name": r.name, "paper_id": r.paper_id,
        "body_state": [float(v) for v in r.body_state], "input": [float(v) for v in r.input],
        "residual": r.residual, "stable": r.stable,
        "eigenvalues": [[float(e.real), float(e.imag)] for e in r.eigenvalues],
        "sideslip_rad": r.sideslip_rad, "front_slip_angle_rad": r.front_slip_angle_rad,
        "rear_slip_angle_rad": r.rear_slip_angle_rad,
        "utilisation": [float(v) for v in r.utilisation], "n_roots": r.n_roots,
        "solve_ms": 1e3 * r.wall_time,
    }
    if ref is not None:
        d["paper"] = {"body_state": list(ref[1]), "input": list(ref[2])}
    return d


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
    from mplib.primitives.maneuvers import load_maneuvers_config
    from mplib.primitives.paper import TABLE_II

    picture_folder(png)
    config = config or _shipped_config("maneuvers")
    total = len(load_maneuvers_config(config).config.maneuvers)
    with _progress() as bar:
        task = bar.add_task("maneuvers", total=total)

        def advance(r):
            mark = "[green]ok[/]" if r.success else "[red]FAILED[/]"
            err.print(f"  {r.name:<28} {mark} {r.wall_time:6.2f} s  {r.iterations:4d} it")
            bar.advance(task)

        build = build_maneuvers(config, library_file(library or "paper_car_mu055"),
                                keep_going=keep_going, progress=advance, overwrite=force)
    note(build.note)
    if build.dropped:
        note(f"dropped the value functions {', '.join(build.dropped)} (solved from other "
             "primitives; re-run mplib solve-dp)")
    if png is not None:
        _maneuver_pictures(build, png, force)
    if as_json:
        print_json(json.dumps({
            "library": str(build.path), "k_lateral": build.lateral_coefficient,
            "maneuvers": [_maneuver_json(r, TABLE_II.get(r.paper_id)) for r in build.results],
        }, indent=2))
    else:
        _maneuver_tables(build, TABLE_II)
    if build.failed:
        names = ", ".join(f"{r.name} ({r.status}: {r.message})" for r in build.failed)
        raise fail(f"{len(build.failed)} maneuver(s) failed and were not stored: {names}", 1)


def _maneuver_json(r, ref) -> dict:
    d = {"name": r.name, "paper_id": r.paper_id, "from": r.from_trim, "to": r.to_trim,
         "success": r.success, "status": r.status, "message": r.message,
         "iterations": r.iterations, "homotopy_steps": r.homotopy_steps,
         "solve_s": r.wall_time, "duration": float(r.t[-1]),
         "displacement": [float(v) for v in r.displacement], "alpha_max": r.alpha_max,
         "landing_error": r.landing_error, "max_violation": r.max_violation}
    if ref is not None:
        d["paper"] = {"displacement": list(ref[3]), "duration": ref[4]}
    return d


def _maneuver_tables(build, table_ii) -> None:
    t = Table(title=escape(f"Maneuvers in {build.path} (ours / paper Table II, difference)"))
    _name_column(t, "maneuver", [r.name for r in build.results])
    for col in ("paper", "from → to", "τ [s]", "ΔX [m]", "ΔY [m]", "Δψ [rad]",
                "α_max [deg]", "it", "solve [s]", "landing err", "status"):
        t.add_column(escape(col), justify="left" if col == "from → to" else "right")
    for r in build.results:
        ref = table_ii.get(r.paper_id)
        disp = [f"{_num(o, 2)}" if ref is None else f"{_num(o, 2)} / {p:.2f} ({o - p:+.2f})"
                for o, p in zip(r.displacement, ref[3] if ref else (0, 0, 0), strict=True)]
        tau = f"{r.t[-1]:.1f}" + ("" if ref is None else f" / {ref[4]:.1f}")
        status = "[green]ok[/]" if r.success else f"[red]{escape(r.status)}[/]"
        t.add_row(r.name, r.paper_id or "-", f"{r.from_trim} → {r.to_trim}", tau, *disp,
                  _deg(r.alpha_max), str(r.iterations), f"{r.wall_time:.2f}",
                  f"{r.landing_error:.1e}", status)
    out.print(t)
    out.print(f"eq. 10 coefficient k = {build.lateral_coefficient:.3f} (paper: 0.46); "
              "differences from Table II: see docs/maneuvers.md")


def _maneuver_pictures(build, folder: Path, force: bool) -> None:
    from mplib.library import read_library
    from mplib.plots.maneuvers import plot_library_maneuvers

    plot_library_maneuvers(read_library(build.path), build.model, folder, force=force)
    out.print(f"pictures in [bold]{escape(str(folder))}[/]")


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
        _build_tables(result)
    if result.failed:
        names = "; ".join(f"{o.name}: {o.message}" for o in result.failed)
        raise fail(f"{len(result.failed)} task(s) failed (the others landed): {names}", 1)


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


def _build_tables(result) -> None:
    t = Table(title=escape(f"libraries in {result.index}"))
    for col in ("library", "μ", "trims", "maneuvers", "dead ends"):
        t.add_column(escape(col))
    for m in result.members:
        gaps = ", ".join([*(f"{n} (cannot leave)" for n in m.cannot_leave),
                          *(f"{n} (cannot reach)" for n in m.cannot_reach)]) or "none"
        t.add_row(escape(m.path.name), f"{m.mu:g}", str(len(m.trims)), str(len(m.maneuvers)),
                  escape(gaps))
    out.print(t)
    if result.left_out:
        lo = Table(title="left out")
        for col in ("μ", "kind", "name", "reason"):
            lo.add_column(col)
        for x in result.left_out:
            lo.add_row(f"{x.mu:g}", x.kind, escape(x.name), escape(x.reason))
        out.print(lo)
    if result.value_functions:
        vf = Table(title="value functions (DP of the spec's scenarios)")
        for col in ("scenario", "library", "status", "J at the start", "reason"):
            vf.add_column(col)
        for v in result.value_functions:
            status = {"solved": "[green]solved[/]", "unreachable": "[yellow]unreachable[/]"
                      }.get(v["status"], "[red]failed[/]")
            j = "-" if v["J_start"] is None else f"{v['J_start']:.3f}"
            vf.add_row(escape(v["scenario"]), escape(v["library"] or "-"), status, j,
                       escape(v["reason"]))
        out.print(vf)
    c = result.counts()
    out.print(f"tasks: {c['done']} done, {c['cached']} cached, {c['failed']} failed; "
              f"{result.wall_time:.1f} s with {result.workers} worker(s)")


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

    _positive(**{"--a": a, "--L": L, "--speed": speed, "--mu": mu, "--k": k})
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
    _clothoid_table(result)


def _clothoid_table(result: dict) -> None:
    (dX, dY, _), kappa, limit, k = (result["displacement"], result["peak_curvature"],
                                    result["curvature_limit"], result["k"])
    t = Table(title="four-clothoid lane change (p10)", show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    rows = [("ΔX, ΔY [m]", f"{dX:.3f}, {dY:.3f}"),
            ("length 4L [m] / duration [s]",
             f"{result['length']:.2f} / {result['duration']:.2f}"),
            ("peak curvature 2a²L [1/m]", f"{kappa:.5f}"),
            ("max heading 2a²L² [deg]", f"{math.degrees(result['max_heading']):.2f}"),
            ("peak lateral acceleration [m/s²]", f"{result['peak_lateral_acceleration']:.3f}"),
            (f"eq. 10 limit k·μ·g/ẋ² [1/m] (k = {k:.3f})", f"{limit:.5f}")]
    for quantity, value in rows:  # escaped: rich would take "[m]" for a style
        t.add_row(escape(quantity), value)
    t.add_row("feasible", "[green]yes[/]" if result["feasible"] else "[red]no[/]")
    out.print(t)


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
    planning_problem: PlanningProblem = None,
    reference: Annotated[bool, typer.Option(
        "--reference", help="build the rasters and the target test by the brute-force "
        "reference methods (the same value function, slower)")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
) -> None:
    """Solve the dynamic program (eq. 13) of a scenario; store its value function in the
    library. Exit 3 (after storing it) if the target cannot be reached from the start."""
    from mplib.pipeline import solve_dp, start_value

    _positive(**{"--max-memory-mb": max_memory_mb})
    clock = time.perf_counter()
    loaded, library = _load_scenario(scenario, library, mu, planning_problem)
    import_s = time.perf_counter() - clock
    with _progress(counted=False) as bar:
        tasks: dict[str, int] = {}

        def sized(problem, configurations: int) -> None:
            n = configurations * sum(len(problem.actions[q]) for q in problem.trims)
            both = ("" if configurations == 1 else
                    f" ({configurations} solves: every obstacle, static ones only)")
            tasks["transitions"] = bar.add_task(f"placing and checking actions{both}", total=n)
            tasks["sweeps"] = bar.add_task(f"value iteration sweeps{both}", total=None)

        build = solve_dp(loaded, library, on_problem=sized,
                         progress=lambda stage, k: bar.advance(tasks[stage], k),
                         max_memory_mb=max_memory_mb, reference=reference, import_s=import_s)
    note(build.note)
    v, p = build.value, build.problem
    start = build.loaded.scenario.start
    j_start, why = start_value(build)
    summary = {
        "library": str(build.path), "scenario": build.loaded.scenario.name,
        "scenario_hash": build.loaded.planning_hash, "grid": list(p.shape),
        "states_box": math.prod(p.shape), "states_indexed": v.J.size,
        "columns_indexed": p.area.n_columns,
        "grid_axes": {"x": [float(p.x[0]), float(p.x[-1]), float(p.x[1] - p.x[0])],
                      "y": [float(p.y[0]), float(p.y[-1]), float(p.y[1] - p.y[0])],
                      "psi_step_deg": 360.0 / p.psi.size},
        "trims": p.trims, "actions": sum(len(p.actions[q]) for q in p.trims),
        "iterations": v.iterations, "residual": v.residual,
        "free_fraction": v.free_fraction, "reachable_fraction": v.reachable_fraction,
        "peak_memory_mb": v.memory_bytes / 2**20, "solve_s": v.wall_time,
        "stage_times_s": build.stage_times,
        "start": {"pose": start.pose, "trim": start.trim,
                  "J": j_start if math.isfinite(j_start) else None,
                  "unreachable_reason": why or None},
    }
    if as_json:
        print_json(json.dumps(summary, indent=2))
    else:
        _value_table(summary, build, j_start)
    if why:
        raise fail(f"{why} (value function stored)", 3)


def _value_table(summary: dict, build, j_start: float) -> None:
    v, p, start = build.value, build.problem, build.loaded.scenario.start
    t = Table(title=escape(f"value function {summary['scenario']} → {build.path}"),
              show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_row("grid box (trims × X × Y × ψ)", " × ".join(str(n) for n in p.shape)
              + f" = {summary['states_box']:,} states")
    t.add_row("indexed (drivable area)", f"{p.area.n_columns:,} (X, Y) columns, "
              f"{v.J.size:,} states")
    t.add_row("trims / actions", f"{len(p.trims)} / {summary['actions']}")
    t.add_row("value-iteration sweeps / residual", f"{v.iterations} / {v.residual:.1e}")
    if build.static is not None:  # pop-up obstacles: a second solve without them
        sv = build.static[1]
        t.add_row("and without the pop-up obstacles", f"{summary['actions']} actions, "
                  f"{sv.iterations} sweeps / {sv.residual:.1e}")
    t.add_row("free states (footprint on road, clear)", f"{100 * v.free_fraction:.1f} %")
    t.add_row("reachable (of free states)", f"{100 * v.reachable_fraction:.1f} %")
    t.add_row("peak memory (measured)", f"{summary['peak_memory_mb']:.1f} MiB")
    t.add_row("solve time", f"{v.wall_time:.2f} s")
    t.add_row("stages", ", ".join(f"{k} {s:.2f} s" for k, s in summary["stage_times_s"].items()))
    t.add_row(escape(f"J at the start {start.pose} in {start.trim}"), f"{j_start:.3f}")
    out.print(t)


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
    planning_problem: PlanningProblem = None,
    max_expansions: Annotated[int, typer.Option(
        "--max-expansions", help="states the search may expand")] = 400,
    time_limit: Annotated[float | None, typer.Option(
        "--time-limit", help="wall-time budget of the search in (X, Y, ψ, q, t) [s]")] = None,
) -> None:
    """Plan with a solved value function; exit 0 if a feasible plan exists, 3 if none does.

    With moving obstacles, or a target time or speed interval, the plan comes from the
    search in (X, Y, ψ, q, t) from scenario time 0 (docs/planning.md)."""
    from mplib.planning.planner import Planner
    from mplib.vehicle.params import load_vehicle

    picture_file(png)
    loaded, library = _load_scenario(scenario, library, mu, planning_problem)
    scen = loaded.scenario
    path = _read_library_path(loaded, library)
    _solution_file(solution, loaded)
    pose, trim, speed = list(scen.start.pose), scen.start.trim, scen.start.speed
    if start is not None:
        (pose, trim), speed = _parse_start(start), None
    patterns = [p.strip() for p in exclude.split(",") if p.strip()] if exclude else None
    if max_expansions < 1:
        raise MplibError(f"--max-expansions: expected an integer >= 1, found {max_expansions}")
    if time_limit is not None:
        _positive(**{"--time-limit": time_limit})
    planner = Planner.load(path, scen.name, scenario_hash=loaded.planning_hash, mu=scen.mu,
                           vehicle_hash=load_vehicle(loaded.vehicle_path).hash,
                           exclude=patterns)
    result = planner.plan(pose, trim, speed=speed, max_expansions=max_expansions, t0=0.0,
                          moving=scen.build_moving(), time_limit_s=time_limit)
    if png is not None:
        from mplib.plots.planning import plot_plan

        plot_plan(planner, result, png, scen)
    if as_json:
        payload = result.to_json()
        payload["excluded"] = planner.excluded
        stages = planner.attrs.get("stage_times_s")
        payload["solve_dp_stage_times_s"] = None if stages is None else json.loads(str(stages))
        print_json(json.dumps(payload, indent=2))
    else:
        _plan_table(planner, result)
    if not result.feasible:
        err.print(f"[bold red]no feasible plan:[/] {escape(result.reason)}", soft_wrap=True)
        if solution is not None:
            note(f"no solution written to {solution}")
        raise typer.Exit(3)
    if solution is not None:
        _write_solution(solution, loaded, result, planner.lib, inputs=[loaded.path, path])


def _load_scenario(scenario: str, library: Path | None, mu: float | None,
                   planning_problem: int | None):
    """The scenario of solve-dp, plan and simulate, and their library: a scenario YAML (or a
    shipped name) as it is; a CommonRoad .xml imported in memory against ``--library`` (a
    file or a shipped name, resolved to the file), as ``mplib commonroad import`` would
    write it."""
    if Path(scenario).suffix.lower() != ".xml":
        from mplib.planning.scenario import load_scenario

        given = [name for name, v in (("--mu", mu), ("--planning-problem", planning_problem))
                 if v is not None]
        if given:
            raise MplibError(f"{' and '.join(given)}: only for a CommonRoad .xml ({scenario} "
                             "is an mplib scenario, which sets its own)")
        return load_scenario(scenario_file(scenario)), library
    if library is None:
        raise MplibError(f"{scenario}: a CommonRoad file needs --library (a library file, a "
                         "shipped library's name or a family's index.json)")
    from mplib.adapters.commonroad import DEFAULT_MU, load_commonroad_input

    _positive(**{"--mu": mu})
    loaded, member, notes = load_commonroad_input(
        Path(scenario), str(library), mu=DEFAULT_MU if mu is None else mu,
        planning_problem=planning_problem)
    for text in notes:
        note(text)
    return loaded, member


def _read_library_path(loaded, library: Path | None) -> Path:
    """The library a reading command uses (:func:`mplib.pipeline.library_to_read`)."""
    from mplib.pipeline import library_to_read

    path, notes = library_to_read(loaded, library)
    for text in notes:
        note(text)
    return path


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


def _plan_table(planner, result) -> None:
    start = ", ".join(f"{v:.2f}" for v in result.start_pose)
    first = result.segments[0] if result.segments else None
    state = (f"at {first.params['start_speed']:.2f} m/s (entry stage)"
             if first is not None and first.kind == "entry" else f"in {result.start_trim}")
    t = Table(title=escape(f"plan for {planner.scenario} from ({start}) {state}"))
    names = [s.name + (f" (a={s.params['a']:.4f}, L={s.params['L']:.1f})"
                       if s.kind == "clothoid" else "") for s in result.segments]
    t.add_column("#")
    t.add_column("kind")
    _name_column(t, "name", names)
    for col in ("from → to", "duration [s]", "end pose [m, m, rad]", "cost", "α_max [deg]"):
        t.add_column(escape(col))
    for i, (s, name) in enumerate(zip(result.segments, names, strict=True)):
        t.add_row(str(i + 1), s.kind, name, f"{s.from_trim} → {s.to_trim}", f"{s.duration:.2f}",
                  ", ".join(f"{v:.2f}" for v in s.end_pose), f"{s.cost:.3f}",
                  _deg(s.alpha_max) if s.kind != "trim" else "")
    out.print(t)
    if planner.excluded:
        out.print(escape(f"excluded: {', '.join(planner.excluded)} (value function re-solved "
                         f"in {planner.resolve_time:.1f} s)"))
    out.print(f"feasible: {'[green]yes[/]' if result.feasible else '[red]no[/]'}; cost "
              f"{result.cost:.3f} (DP estimate at the start {result.predicted_cost:.3f}); "
              f"α_max {_deg(result.alpha_max)}°; query {1e3 * result.wall_time:.2f} ms")
    s = result.search
    if s:
        bound = "none" if s["weight"] is None else f"w = {s['weight']:g}"
        arrival = ("" if result.arrival_time is None
                   else f"; arrival at {result.arrival_time:.2f} s")
        out.print(escape(f"search: {s['method']}, {s['expansions']} expansions in "
                         f"{1e3 * s['time_s']:.1f} ms, {s['passes']} pass(es), bound reached "
                         f"{bound}{arrival}"))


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
    loaded, library = _load_scenario(scenario, library, mu, planning_problem)
    path = _read_library_path(loaded, library)
    inputs = [loaded.path, path, loaded.vehicle_path]
    if out_path is not None:
        check_replaceable(out_path, kind="run", overwrite=force, inputs=inputs)
    if png is not None:  # before the run, not after it
        from mplib.plots import check_pictures
        from mplib.plots.sim import RUN_PICTURES

        check_pictures([png / f"{loaded.scenario.name}_{k}.png" for k in RUN_PICTURES],
                       force=force)
    _solution_file(solution, loaded)
    if solution is not None:
        try:
            steps_per(loaded.scenario.source.time_step, loaded.scenario.sim.control_dt)
        except ValueError as exc:
            raise MplibError(f"--solution: {loaded.path}: the scenario's {exc}") from None
    steps = round(loaded.scenario.sim.duration / loaded.scenario.sim.control_dt)
    with _progress() as bar:
        task = bar.add_task(f"simulating {loaded.scenario.name}", total=steps)
        result = run(loaded, path, progress=lambda n: bar.advance(task, n))
    if out_path is not None:
        from mplib.sim.runfile import write_run

        write_run(out_path, result, overwrite=force, inputs=inputs)
    if png is not None:
        from mplib.plots.sim import plot_run
        from mplib.sim.runfile import run_view

        plot_run(run_view(result), png, force=force)
    if solution is not None:
        source = loaded.scenario.source
        _write_trajectory_solution(solution, result.sampled(source.time_step), source,
                                   result.summary["wall_time_s"], inputs)
    s = result.summary
    if as_json:
        print_json(json.dumps(s, indent=2))
        _expect_exit(s)
        return
    _run_table(s, loaded.scenario.sim.duration)
    if out_path is not None:
        out.print(f"run log: [bold]{escape(str(out_path))}[/]")
    _expect_exit(s)


def _run_table(s: dict, duration: float) -> None:
    """The closed loop's summary ``s`` of a run of ``duration`` [s], and its events."""
    from mplib.sim.closed_loop import time_limit_text

    t = Table(title=escape(f"closed loop {s['scenario']} ({s['driver']})"), show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")

    def fmt(v, unit="", digits=3):
        return "-" if v is None else f"{v:.{digits}f}{unit}"

    yes = {True: "[green]yes[/]", False: "[red]no[/]"}
    bad = {True: "[red]yes[/]", False: "[green]no[/]"}
    t.add_row("reached target set", yes[s["reached_target"]] + (
        f" at {s['time_to_target_s']:.2f} s" if s["reached_target"] else
        f": {escape(time_limit_text(duration, s['plan_arrival_time_s']))}"))
    t.add_row("left the road", bad[s["left_road"]])
    t.add_row("collided", bad[s["collision"]])
    t.add_row("min obstacle clearance", fmt(s["min_clearance_m"], " m", 2))
    moving = s["moving_obstacles"]
    if moving is not None:
        near, hit = moving["nearest"], moving["first_collision"]
        t.add_row("moving obstacles: closest", "-" if near is None else (
            f"{moving['min_clearance_m']:.2f} m to obstacles[{near['obstacle']}] at "
            f"{near['t_s']:.2f} s"))
        t.add_row("moving obstacles: first collision", "[green]none[/]" if hit is None else (
            f"[red]obstacles[{hit['obstacle']}] at {hit['t_s']:.2f} s[/]"))
    t.add_row("tracking error max / RMS", f"{fmt(s['max_tracking_error_m'], ' m')} / "
              f"{fmt(s['rms_tracking_error_m'], ' m')}")
    t.add_row("max front slip angle / max sideslip", f"{fmt(s['max_front_slip_deg'], '°', 2)} / "
              f"{fmt(s['max_sideslip_deg'], '°', 2)}")
    t.add_row("time drifting (|β| ≥ 5°)", f"{s['drift_time_s']:.2f} s")
    if s["driver"] != "autonomous":
        t.add_row("takeover at", fmt(s["takeover_time_s"], " s", 2))
    t.add_row("α_max of the followed plan", fmt(s["plan_alpha_max_deg"], "°", 2))
    t.add_row("braking recovery", "yes" if s["braked"] else "no")
    t.add_row("MPC step median / p99 / max", f"{s['mpc_ms_median']:.2f} / "
              f"{s['mpc_ms_p99']:.2f} / {s['mpc_ms_max']:.2f} ms")
    t.add_row("MPC failures", str(s["mpc_failures"]))
    t.add_row("real-time factor", f"{s['realtime_factor']:.1f}×")
    t.add_row("plant", escape(json.dumps(s["plant"])))
    out.print(t)
    for when, text in s["events"]:
        out.print(f"  t = {when:6.2f} s  {escape(text)}")


def _expect_exit(summary: dict) -> None:
    """Exit 4 when the run missed its scenario's ``expect:`` (one stderr line per miss)."""
    for miss in summary["expect_misses"]:
        err.print(f"[bold red]expect missed:[/] {escape(str(miss['key']))}: expected "
                  f"{escape(str(miss['expected']))}, got {escape(str(miss['got']))}",
                  soft_wrap=True)
    if not summary["expect_met"]:
        raise typer.Exit(4)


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
    _library_tables(lib, found)

def _inspect_family(path: Path, as_json: bool) -> None:
    """A family's index: its members, trims per speed, maneuvers with their durations."""
    from mplib.library.index import read_index

    index = read_index(path)
    if as_json:
        print_json(json.dumps(json.loads(path.read_text(encoding="utf-8")), indent=2))
        return
    _family_tables(path, index)


def _family_tables(path: Path, index) -> None:
    """A family's index read from ``path``: its members, then each one's maneuvers."""
    t = Table(title=escape(f"family {path} (spec {index.spec_hash[:12]}, schema "
                           f"{index.schema_version})"))
    for col in ("library", "μ", "vehicle", "speeds [m/s]", "trims", "maneuvers"):
        t.add_column(escape(col))
    for m in index.libraries:
        t.add_row(escape(m["path"].name), f"{m['mu']:g}", escape(str(m.get("vehicle", "?"))),
                  ", ".join(f"{v:g}" for v in m.get("speeds", [])),
                  escape(", ".join(m.get("trims", []))), str(len(m.get("maneuvers", {}))))
    out.print(t)
    for m in index.libraries:
        mt = Table(title=escape(f"maneuvers of {m['path'].name} (μ = {m['mu']:g})"))
        _name_column(mt, "maneuver", m.get("maneuvers", {}))
        for col in ("τ [s]", "margin", "front util reached", "build [s]"):
            mt.add_column(escape(col))
        for name, x in m.get("maneuvers", {}).items():
            mt.add_row(escape(name), f"{x['duration']:.2f}", _opt(x.get("margin")),
                       _opt(x.get("utilisation_reached")), _opt(x.get("search_time_s"), 1))
        out.print(mt)


def _library_tables(lib, found: Path) -> None:
    """A library read from ``found``: provenance, trims, maneuvers, automaton, the rest."""
    prov = Table(title=escape(str(found)), show_header=False)
    prov.add_column("key")
    prov.add_column("value")
    for key in ("schema_version", "mplib_version", "created_utc", "mu", "vehicle_hash",
                "config_hash"):
        prov.add_row(key, escape(str(getattr(lib, key))))
    prov.add_row("vehicle", escape(str(lib.vehicle.get("name", "?"))))
    prov.add_row("configs", escape(", ".join(sorted(lib.configs))))
    out.print(prov)
    t = Table(title="trims")
    _name_column(t, "trim", lib.trims)
    for col in ("paper", "ẋ [m/s]", "ẏ [m/s]", "ψ̇ [rad/s]", "δ_f [rad]", "σ_r [-]",
                "residual", "stable"):
        t.add_column(escape(col))
    for name, tr in lib.trims.items():
        t.add_row(name, tr.paper_id or "-", *[_num(v, 4) for v in tr.body_state],
                  *[_num(v, 4) for v in tr.input], f"{tr.residual:.1e}",
                  "yes" if tr.stable else "no")
    out.print(t)
    if lib.maneuvers:
        m = Table(title="maneuvers")
        _name_column(m, "maneuver", lib.maneuvers)
        for col in ("paper", "from", "to", "τ [s]", "ΔX [m]", "ΔY [m]", "Δψ [rad]",
                    "α_max [deg]", "landing err", "status"):
            m.add_column(escape(col))
        for name, mr in lib.maneuvers.items():
            m.add_row(name, mr.paper_id or "-", mr.from_trim, mr.to_trim, f"{mr.duration:.2f}",
                      *[f"{v:.2f}" for v in mr.displacement], _deg(mr.alpha_max),
                      f"{mr.landing_error:.1e}", mr.status)
        out.print(m)
    if lib.maneuvers:
        _automaton_table(lib)
    if lib.clothoid is not None:
        attrs = lib.clothoid["attrs"]
        out.print(f"clothoid p10: k = {attrs['k_lateral']:.3f}, a ∈ [{attrs['a_min']}, "
                  f"{attrs['a_max']}] 1/m, L ∈ [{attrs['L_min']}, {attrs['L_max']}] m")
    if lib.value_functions:
        out.print("value functions: " + escape(", ".join(lib.value_functions)))


def _opt(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _automaton_table(lib) -> None:
    from mplib.planning.automaton import Automaton

    auto = Automaton.from_library(lib)
    t = Table(title="hybrid automaton (paper Fig. 3): trims and the maneuvers between them")
    _name_column(t, "trim", lib.trims)
    for col in ("maneuvers out", "maneuvers in"):
        t.add_column(col)
    for trim in lib.trims:
        t.add_row(trim, ", ".join(auto.outgoing[trim]) or "[red]none[/]",
                  ", ".join(auto.incoming[trim]) or "[red]none[/]")
    out.print(t)
    if auto.cannot_leave:
        out.print(f"[yellow]trims that cannot be left:[/] {', '.join(auto.cannot_leave)}")
    if auto.cannot_reach:
        out.print(f"[yellow]trims that cannot be reached:[/] {', '.join(auto.cannot_reach)}")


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
    from mplib.pipeline import config_schema

    print_json(json.dumps(config_schema(kind), indent=2))


class _PathsCommand(TyperCommand):
    """A command whose list-of-paths argument reads ``RUN_FILE <path>...`` in its help, not
    typer's ``<list[Path]>``."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        for param in self.params:
            if isinstance(param, TyperArgument) and param.nargs == -1:
                param.display_type = lambda ctx: "<path>..."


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
    from mplib.sim.runfile import read_run

    picture_folder(png)
    views = [read_run(p) for p in runs]
    if len(views) == 1:
        written = plot_run(views[0], png, force=force)
    else:
        names = "_".join(dict.fromkeys(v.scenario.name for v in views))
        written = [plot_runs(views, png / f"overlay_{names}.png", force=force)]
    for p in written:
        out.print(str(p))


def main() -> None:
    """Console-script entry point: every ending is an exit status and at most one line on
    stderr (usage errors included)."""
    import os
    import sys

    from mplib.interrupts import held_back
    from mplib.shell import interrupt_message, setup

    setup()
    try:
        code = run(sys.argv[1:])
    except BrokenPipeError:  # stdout closed early (`mplib ... | head`): end quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 141
    if held_back() and code != 130:
        err.print(f"[bold red]{escape(interrupt_message())}[/]", soft_wrap=True)
        code = 130
    sys.exit(code)


def run(args: list[str]) -> int:
    """Run the command line on ``args``; the exit status of whatever ending it comes to
    (what :func:`main` exits with, usage errors printed in one line)."""
    from typer.exceptions import TyperException

    try:
        code = app(args=args, standalone_mode=False, prog_name="mplib")
        code = code if isinstance(code, int) else 0
    except TyperException as exc:  # a usage error: one line, not click's four
        message = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        if type(exc).__name__ == "NoArgsIsHelpError":  # bare `mplib`: the help, on stdout
            print(message)
            return 0
        commands = {c.name or c.callback.__name__ for c in app.registered_commands}
        named = [a for a in args[:1] if a in commands]
        hint = f" (see mplib {named[0]} --help)" if named else " (see mplib --help)"
        code = getattr(exc, "exit_code", 2)
        fail(f"{message}{hint}", code)
    except SystemExit as exc:
        code = exc.code
    except KeyboardInterrupt:  # between the commands' own handling and the exit
        code = 130
    return code


# --------------------------------------------------------------------------- CommonRoad
# The adapter (mplib.adapters.commonroad) needs the optional extra mplib-agile[commonroad]; it is
# imported inside the commands only, so the rest of the command line never needs it.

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
    force: Force = False,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
) -> None:
    """Write an mplib scenario from a CommonRoad file: the lanelets' drivable area, the
    planning problem's start and goal, static and moving obstacles."""
    from mplib.adapters.commonroad import (
        DEFAULT_MU,
        import_scenario,
        import_summary,
        is_imported_scenario,
        library_key,
    )
    from mplib.library.writer import atomic_text

    _positive(**{"--mu": mu})
    mu = DEFAULT_MU if mu is None else mu
    if out_path.suffix.lower() not in (".yaml", ".yml"):
        raise MplibError(f"--out {out_path}: expected a file name ending in .yaml or .yml")
    key, lib_file = library_key(library, out_path)
    result = import_scenario(file, mu=mu, library=key, library_path=lib_file,
                             planning_problem=planning_problem, out=out_path)
    inputs = [file, *([lib_file] if lib_file else [])]
    atomic_text(out_path, result.text, kind="an mplib scenario imported from CommonRoad",
                replaceable=is_imported_scenario, overwrite=force, inputs=inputs)
    summary = import_summary(result, out_path, file)
    if as_json:
        print_json(json.dumps(summary, indent=2))
        return
    _import_table(summary, file, out_path)
    for text in result.notes:
        note(text)
    if summary["moving_obstacles"] or {"time", "speed"} & set(result.mapping["target"]):
        note("mplib plan and mplib simulate plan around the moving obstacles and for the "
             "target's time and speed (mplib commonroad check tests them)")
    out.print(f"wrote [bold]{escape(str(out_path))}[/]")


def _import_table(summary: dict, file: Path, out_path: Path) -> None:
    t = Table(title=escape(f"CommonRoad {file.name} → {out_path}"), show_header=False)
    t.add_column("quantity")
    t.add_column("value")
    for k, v in summary.items():
        if k != "notes":
            t.add_row(k, escape(json.dumps(v) if not isinstance(v, str) else v))
    out.print(t)


def _solution_file(solution: Path | None, loaded) -> None:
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
    check_file_replaceable(solution, **_solution_kind([]))  # before the work, not after


def _solution_kind(inputs: list[Path]) -> dict:
    """How ``--solution`` may be replaced: an earlier solution only (no --force for it)."""
    from mplib.adapters.commonroad_solution import is_solution_file

    return {"kind": "a CommonRoad solution", "replaceable": is_solution_file,
            "inputs": inputs, "forceable": False}


def _write_solution(solution: Path, loaded, result, lib, inputs: list[Path]) -> None:
    from mplib.adapters.commonroad_solution import coast_until

    source, target = loaded.scenario.source, loaded.scenario.target
    reference = result.reference(source.time_step)
    if target.time is not None and result.arrival_time < target.time[0]:
        # a value function solved before the target's time reached the planner
        last = result.segments[-1].to_trim if result.segments else result.start_trim
        reference = coast_until(reference, result.start_pose, lib.trims[last],
                                source.time_step, target.time[0])
        note(f"the plan arrives at {result.arrival_time:.1f} s, before the goal's time "
             f"interval [{target.time[0]:g}, {target.time[1]:g}] s (its value function does "
             f"not record it: re-run mplib solve-dp); it is continued in trim {last} until "
             f"{target.time[0]:g} s")
    elif target.time is not None:
        note(f"the plan arrives at {result.arrival_time:.1f} s, inside the goal's time "
             f"interval [{target.time[0]:g}, {target.time[1]:g}] s; written as planned")
    _write_trajectory_solution(solution, reference, source, result.wall_time, inputs)


def _write_trajectory_solution(solution: Path, trajectory: dict, source,
                               computation_time: float, inputs: list[Path]) -> None:
    """Write a trajectory sampled at the scenario's time step as a CommonRoad solution."""
    from mplib.adapters.commonroad_solution import VEHICLE_MODEL, VEHICLE_TYPE, solution_text
    from mplib.library.writer import atomic_text

    text = solution_text(trajectory, source, computation_time=computation_time)
    atomic_text(solution, text, **_solution_kind(inputs))
    note(f"wrote the CommonRoad solution {solution} (vehicle model {VEHICLE_MODEL}, type "
         f"{VEHICLE_TYPE}, dt {source.time_step:g} s)")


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
    from mplib.adapters.commonroad_solution import check_solution

    results = check_solution(file, solution)
    if as_json:
        print_json(json.dumps([r.to_json() for r in results], indent=2))
    else:
        _check_tables(results, file, solution)
    if not all(r.passed for r in results):
        raise typer.Exit(3)


def _check_tables(results, file: Path, solution: Path) -> None:
    """One table per planning problem of a solution's check, and its notes."""
    yes = {True: "[green]yes[/]", False: "[red]no[/]", None: "-"}
    for r in results:
        t = Table(title=escape(f"{solution.name} on {file.name}, planning problem "
                               f"{r.planning_problem} ({r.vehicle_model}, {r.vehicle_type})"),
                  show_header=False)
        t.add_column("check")
        t.add_column("result")
        t.add_row("collision-free (every obstacle, every step)", yes[r.collision_free] + (
            "" if r.first_collision_step is None else f" (first at step "
            f"{r.first_collision_step})"))
        t.add_row("road boundary not touched (checker)", yes[r.boundary_free])
        t.add_row("inside the lanelets (enclosure)", yes[r.enclosed] + (
            f" ({len(r.steps_outside)} steps outside)" if r.steps_outside else ""))
        t.add_row("goal reached", yes[r.goal_reached])
        t.add_row("kinematically feasible", yes[r.feasible] + (
            f" ({escape(r.feasibility_message)})" if r.feasibility_message else ""))
        t.add_row("valid_solution (the checker's own verdict)", yes[r.valid_solution] + (
            f" ({escape(r.valid_solution_message)})" if r.valid_solution_message else ""))
        e = r.start_error
        t.add_row("first state − initial state", f"{e['position_m']:.2g} m, "
                  f"{e['orientation_rad']:.2g} rad, {e['velocity_mps']:.2g} m/s")
        t.add_row("states / duration / length", f"{r.states} / {r.duration_s:.1f} s / "
                  f"{r.length_m:.1f} m")
        t.add_row("smallest clearance", "-" if r.min_clearance_m is None
                  else f"{r.min_clearance_m:.2f} m")
        t.add_row("verified (every part passes)", yes[r.passed])
        out.print(t)
        for text in r.notes:
            note(text)


# --------------------------------------------------------------------------- exports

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

    _positive(**{"--speed": speed, "--grid-resolution": grid_resolution,
                 "--coast-time": coast_time, "--mu": mu})
    heading_offsets(headings)
    picture_file(png)
    jobs = nav2_targets(library, out_path, mu=mu, picture=png is not None)
    for source, target in jobs:
        lib = _export_library(str(source))
        if mu is not None and abs(lib.mu - mu) > 1e-9:
            raise MplibError(f"--mu {mu:g}: {library} is a library for mu = {lib.mu:g}")
        with _progress() as bar:
            task = bar.add_task(f"nav2 {lib.path.name}", total=None)
            payload = nav2_lattice(
                lib, speed=speed, grid_resolution=grid_resolution, num_of_headings=headings,
                drift=drift, coast_time=coast_time, source=lib.path.name,
                progress=lambda done, total, task=task: bar.update(task, completed=done,
                                                                   total=total))
        _export_write(target, payload, "nav2", force, [lib.path])
        if png is not None:
            from mplib.plots.lattice import plot_lattice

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
