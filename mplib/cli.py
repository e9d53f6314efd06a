"""The ``mplib`` command line: a thin shell over :mod:`mplib.pipeline` and friends.

It parses arguments, calls the Python API, and prints rich tables or JSON. Every
:class:`~mplib.errors.MplibError` becomes one line on stderr and a non-zero exit.
"""

from __future__ import annotations

import functools
import json
import math
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from mplib.errors import MplibError

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_TRIMS = ROOT / "configs" / "trims" / "default.yaml"
DEFAULT_MANEUVERS = ROOT / "configs" / "maneuvers" / "default.yaml"
DEFAULT_LIBRARY = ROOT / "libraries" / "paper_car_mu055.h5"

app = typer.Typer(
    add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
    help="Motion-primitive planning for agile ground vehicles (Gray et al., ACC 2012).",
)
# Piped output gets a wide page instead of rich's 80-column default, so tables stay whole.
out = Console(width=None if sys.stdout.isatty() else 160)
err = Console(stderr=True)


def _guard(fn):
    """Turn user-facing errors into one line on stderr and a non-zero exit."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except MplibError as exc:
            err.print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            err.print("[bold red]interrupted[/]: nothing was written")
            raise typer.Exit(130) from None

    return wrapper


def _num(x: float, digits: int = 3) -> str:
    """Fixed-point text without a '-0.000' for round-off values."""
    return f"{x if abs(x) >= 0.5 * 10**-digits else 0.0:.{digits}f}"


def _deg(x: float) -> str:
    return _num(math.degrees(x), 2)


def _progress():
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(TextColumn("{task.description}"), BarColumn(),
                    TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                    console=err, transient=True)


@app.command()
@_guard
def trims(
    config: Annotated[Path, typer.Argument(help="trims config YAML")] = DEFAULT_TRIMS,
    out_path: Annotated[Path | None, typer.Option("--out", help="library file to write")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
    png: Annotated[Path | None, typer.Option("--png", help="draw the equilibrium branches")] = None,
) -> None:
    """Solve the trim equilibria of a trims config (Table I) and write a library."""
    from mplib.pipeline import build_trims
    from mplib.primitives.paper import TABLE_I
    from mplib.primitives.trims import load_trims_config

    loaded = load_trims_config(config)
    with _progress() as bar:
        task = bar.add_task("trims", total=len(loaded.config.trims))
        build = build_trims(loaded, out_path, progress=lambda name: bar.advance(task))
    if png is not None:
        from mplib.plots.trims import plot_branches

        plot_branches(build.model, build.results, png)
    results = build.results
    if as_json:
        payload = {
            "library": str(build.path) if build.path else None,
            "mu": build.loaded.config.mu,
            "vehicle": build.loaded.vehicle.params.name,
            "trims": [_trim_json(r, TABLE_I.get(r.paper_id)) for r in results],
        }
        print(json.dumps(payload, indent=2))
        return
    vehicle, mu = build.loaded.vehicle.params.name, build.loaded.config.mu
    table = Table(title=f"Trims of {vehicle} at μ = {mu}")
    for col in ("trim", "paper", "ẋ [m/s]", "ẏ [m/s]", "ψ̇ [rad/s]", "δ_f [rad]", "σ_r [-]",
                "β [deg]", "α_f [deg]", "α_r [deg]", "util", "residual", "max Re λ [1/s]", "stable",
                "ms"):
        table.add_column(escape(col), justify="right" if col not in ("trim", "paper") else "left")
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
    for col in ("trim", "ẋ", "ẏ", "ψ̇", "δ_f", "σ_r"):
        cmp.add_column(col, justify="left" if col == "trim" else "right")
    for r in results:
        ref = TABLE_I.get(r.paper_id)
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
    if build.path:
        out.print(f"wrote [bold]{build.path}[/]")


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
@_guard
def maneuvers(
    config: Annotated[Path, typer.Argument(help="maneuvers config YAML")] = DEFAULT_MANEUVERS,
    library: Annotated[Path, typer.Option("--library", help="library to add the maneuvers to")] = (
        DEFAULT_LIBRARY),
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
    keep_going: Annotated[bool, typer.Option(
        "--keep-going", help="store the maneuvers that succeed even if some fail")] = False,
    png: Annotated[Path | None, typer.Option("--png", help="folder for maneuver pictures")] = None,
) -> None:
    """Optimise the maneuvers of a config (Table II) and store them in a library."""
    from mplib.pipeline import build_maneuvers
    from mplib.primitives.maneuvers import load_maneuvers_config
    from mplib.primitives.paper import TABLE_II

    total = len(load_maneuvers_config(config).config.maneuvers)
    with _progress() as bar:
        task = bar.add_task("maneuvers", total=total)

        def advance(r):
            mark = "[green]ok[/]" if r.success else "[red]FAILED[/]"
            err.print(f"  {r.name:<28} {mark} {r.wall_time:6.2f} s  {r.iterations:4d} it")
            bar.advance(task)

        build = build_maneuvers(config, library, keep_going=keep_going, progress=advance)
    if png is not None:
        _maneuver_pictures(build, png)
    if as_json:
        print(json.dumps({
            "library": str(build.path), "k_lateral": build.lateral_coefficient,
            "maneuvers": [_maneuver_json(r, TABLE_II.get(r.paper_id)) for r in build.results],
        }, indent=2))
    else:
        _maneuver_tables(build, TABLE_II)
    if build.failed:
        names = ", ".join(f"{r.name} ({r.status}: {r.message})" for r in build.failed)
        err.print(f"[bold red]error:[/] {len(build.failed)} maneuver(s) failed and were not "
                  f"stored: {names}", highlight=False, soft_wrap=True)
        raise typer.Exit(1)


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
    t = Table(title=f"Maneuvers in {build.path} (ours / paper Table II, difference)")
    for col in ("maneuver", "paper", "from → to", "τ [s]", "ΔX [m]", "ΔY [m]", "Δψ [rad]",
                "α_max [deg]", "it", "solve [s]", "landing err", "status"):
        t.add_column(escape(col), justify="left" if col in ("maneuver", "from → to") else "right")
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


def _maneuver_pictures(build, folder: Path) -> None:
    import numpy as np

    from mplib.library import read_library
    from mplib.plots.maneuvers import plot_drift_vs_turn, plot_maneuver

    folder.mkdir(parents=True, exist_ok=True)
    lib = read_library(build.path)
    alpha = build.model.tire_info.map(1)
    for name, m in lib.maneuvers.items():
        slips = np.array([np.asarray(alpha(x[3:6], u)[0]).ravel()
                          for x, u in zip(m.state, m.input, strict=True)])
        plot_maneuver(m, slips, folder / f"{name}.png")
    drifts = [m for m in lib.maneuvers.values() if m.from_trim == "straight"
              and abs(lib.trims[m.to_trim].extra.get("sideslip_rad", 0.0)) > 0.087]
    turns = [m for m in lib.maneuvers.values() if m.from_trim == "straight"
             and m not in drifts and m.to_trim != "straight"]
    if drifts and turns:
        sharpest = max(turns, key=lambda m: abs(m.displacement[2]))
        plot_drift_vs_turn(drifts[0], sharpest, lib.trims, folder / "drift_vs_turn.png")
    out.print(f"pictures in [bold]{folder}[/]")


@app.command()
@_guard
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

    if k is None:
        if library is not None:
            from mplib.library import read_library

            lib = read_library(library)
            if lib.clothoid is None:
                raise MplibError(f"{library}: no /clothoid group (run mplib maneuvers first)")
            k = float(lib.clothoid["attrs"]["k_lateral"])
        else:
            k = 0.46
    dX, dY = cl.lane_change_displacement(a, L)
    kappa = float(cl.peak_curvature(a, L))
    limit = float(cl.curvature_limit(k, mu, speed))
    result = {
        "a": a, "L": L, "speed": speed, "mu": mu, "k": k,
        "displacement": [float(dX), float(dY), 0.0], "peak_curvature": kappa,
        "max_heading": float(cl.max_heading(a, L)), "length": float(cl.total_length(L)),
        "duration": float(cl.duration(L, speed)),
        "peak_lateral_acceleration": float(cl.peak_lateral_acceleration(a, L, speed)),
        "curvature_limit": limit, "feasible": bool(kappa <= limit),
    }
    if png is not None:
        from mplib.plots.clothoid import plot_lane_changes

        offsets = [(a, L), (a, 0.75 * L), (a, 1.25 * L), (0.8 * a, L), (1.2 * a, L)]
        plot_lane_changes(offsets, speed, mu, k, png)
    if as_json:
        print(json.dumps(result, indent=2))
        return
    t = Table(title="four-clothoid lane change (p10)", show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_row("ΔX, ΔY [m]", f"{dX:.3f}, {dY:.3f}")
    t.add_row("length 4L [m] / duration [s]", f"{result['length']:.2f} / {result['duration']:.2f}")
    t.add_row("peak curvature 2a²L [1/m]", f"{kappa:.5f}")
    t.add_row("max heading 2a²L² [deg]", f"{math.degrees(result['max_heading']):.2f}")
    t.add_row("peak lateral acceleration [m/s²]", f"{result['peak_lateral_acceleration']:.3f}")
    t.add_row(f"eq. 10 limit k·μ·g/ẋ² [1/m] (k = {k:.3f})", f"{limit:.5f}")
    t.add_row("feasible", "[green]yes[/]" if result["feasible"] else "[red]no[/]")
    out.print(t)


@app.command("solve-dp")
@_guard
def solve_dp_cmd(
    scenario: Annotated[Path, typer.Argument(help="scenario YAML")],
    library: Annotated[Path | None, typer.Option(
        "--library", help="library (default: the scenario's 'library')")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
) -> None:
    """Solve the DP of eq. 13 for a scenario and store its value function in the library;
    exit 3 (after storing it) if the target cannot be reached from the scenario's start."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from mplib.pipeline import solve_dp, start_value

    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}"),
                  TimeElapsedColumn(), console=err, transient=True) as bar:
        tasks: dict[str, int] = {}

        def sized(problem, configurations: int) -> None:
            n = configurations * sum(len(problem.actions[q]) for q in problem.trims)
            tasks["transitions"] = bar.add_task("placing and checking actions", total=n)
            tasks["sweeps"] = bar.add_task("value iteration sweeps", total=None)

        build = solve_dp(scenario, library, on_problem=sized,
                         progress=lambda stage, k: bar.advance(tasks[stage], k))
    v, p = build.value, build.problem
    start = build.loaded.scenario.start
    j_start, why = start_value(build)
    summary = {
        "library": str(build.path), "scenario": build.loaded.scenario.name,
        "scenario_hash": build.loaded.planning_hash, "grid": list(v.J.shape),
        "grid_axes": {"x": [float(p.x[0]), float(p.x[-1]), float(p.x[1] - p.x[0])],
                      "y": [float(p.y[0]), float(p.y[-1]), float(p.y[1] - p.y[0])],
                      "psi_step_deg": 360.0 / p.psi.size},
        "trims": p.trims, "actions": sum(len(p.actions[q]) for q in p.trims),
        "iterations": v.iterations, "residual": v.residual,
        "free_fraction": v.free_fraction, "reachable_fraction": v.reachable_fraction,
        "memory_mb": v.memory_bytes / 2**20, "solve_s": v.wall_time,
        "start": {"pose": start.pose, "trim": start.trim,
                  "J": j_start if math.isfinite(j_start) else None,
                  "unreachable_reason": why or None},
    }
    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        _value_table(summary, build, j_start)
    if why:
        err.print(f"[bold red]error:[/] {escape(why)} (value function stored)", highlight=False,
                  soft_wrap=True)
        raise typer.Exit(3)


def _value_table(summary: dict, build, j_start: float) -> None:
    v, p, start = build.value, build.problem, build.loaded.scenario.start
    t = Table(title=f"value function {summary['scenario']} → {build.path}", show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_row("grid (trims × X × Y × ψ)", " × ".join(str(n) for n in v.J.shape)
              + f" = {v.J.size:,} states")
    t.add_row("trims / actions", f"{len(p.trims)} / {summary['actions']}")
    t.add_row("value-iteration sweeps / residual", f"{v.iterations} / {v.residual:.1e}")
    t.add_row("free states (footprint on road, clear)", f"{100 * v.free_fraction:.1f} %")
    t.add_row("reachable (of free states)", f"{100 * v.reachable_fraction:.1f} %")
    t.add_row("memory (transitions + values)", f"{summary['memory_mb']:.1f} MiB")
    t.add_row("solve time", f"{v.wall_time:.2f} s")
    t.add_row(f"J at the start {start.pose} in {start.trim}", f"{j_start:.3f}")
    out.print(t)


@app.command()
@_guard
def plan(
    scenario: Annotated[Path, typer.Argument(help="scenario YAML")],
    library: Annotated[Path | None, typer.Option(
        "--library", help="library (default: the scenario's 'library')")] = None,
    start: Annotated[str | None, typer.Option(
        "--from", help="start state X,Y,PSI,TRIM in m, m, rad and a trim name (default: the "
        "scenario's)")] = (
        None),
    exclude: Annotated[str | None, typer.Option(
        "--exclude", help="primitives not to use: names or globs, comma-separated")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
    png: Annotated[Path | None, typer.Option("--png", help="draw the plan")] = None,
) -> None:
    """Plan with a solved value function; exit 0 if a feasible plan exists, 3 if none does."""
    from mplib.planning.planner import Planner
    from mplib.planning.scenario import load_scenario
    from mplib.vehicle.params import load_vehicle

    loaded = load_scenario(scenario)
    scen = loaded.scenario
    path = library if library is not None else loaded.library_path
    if path is None:
        raise MplibError(f"{scenario}: no library given (use --library or the scenario's "
                         "'library' key)")
    pose, trim = list(scen.start.pose), scen.start.trim
    if start is not None:
        parts = start.split(",")
        try:
            pose, trim = [float(v) for v in parts[:3]], parts[3].strip()
        except (ValueError, IndexError):
            raise MplibError(f"--from: expected X,Y,PSI,TRIM (e.g. 10,0,0,straight), "
                             f"found {start!r}") from None
    patterns = [p.strip() for p in exclude.split(",") if p.strip()] if exclude else None
    planner = Planner.load(path, scen.name, scenario_hash=loaded.planning_hash, mu=scen.mu,
                           vehicle_hash=load_vehicle(loaded.vehicle_path).hash,
                           exclude=patterns)
    result = planner.plan(pose, trim)
    if png is not None:
        from mplib.plots.planning import plot_plan

        plot_plan(planner, result, png, scen)
    if as_json:
        payload = result.to_json()
        payload["excluded"] = planner.excluded
        print(json.dumps(payload, indent=2))
    else:
        _plan_table(planner, result)
    if not result.feasible:
        err.print(f"[bold red]no feasible plan:[/] {result.reason}", highlight=False)
        raise typer.Exit(3)


def _plan_table(planner, result) -> None:
    start = ", ".join(f"{v:.2f}" for v in result.start_pose)
    t = Table(title=escape(f"plan for {planner.scenario} from ({start}) in {result.start_trim}"))
    for col in ("#", "kind", "name", "from → to", "duration [s]", "end pose [m, m, rad]",
                "cost", "α_max [deg]"):
        t.add_column(escape(col))
    for i, s in enumerate(result.segments):
        name = s.name + (f" (a={s.params['a']:.4f}, L={s.params['L']:.1f})"
                         if s.kind == "clothoid" else "")
        t.add_row(str(i + 1), s.kind, name, f"{s.from_trim} → {s.to_trim}", f"{s.duration:.2f}",
                  ", ".join(f"{v:.2f}" for v in s.end_pose), f"{s.cost:.3f}",
                  _deg(s.alpha_max) if s.kind != "trim" else "")
    out.print(t)
    if planner.excluded:
        out.print(f"excluded: {', '.join(planner.excluded)} (value function re-solved in "
                  f"{planner.resolve_time:.1f} s)")
    out.print(f"feasible: {'[green]yes[/]' if result.feasible else '[red]no[/]'}; cost "
              f"{result.cost:.3f} (DP estimate at the start {result.predicted_cost:.3f}); "
              f"α_max {_deg(result.alpha_max)}°; query {1e3 * result.wall_time:.2f} ms")


@app.command()
@_guard
def simulate(
    scenario: Annotated[Path, typer.Argument(help="scenario YAML")],
    library: Annotated[Path | None, typer.Option(
        "--library", help="library with the scenario's value function (default: the "
        "scenario's 'library')")] = None,
    out_path: Annotated[Path | None, typer.Option("--out", help="HDF5 run file to write")] = None,
    png: Annotated[Path | None, typer.Option("--png", help="folder for the pictures")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the summary as JSON")] = False,
) -> None:
    """Run the closed loop: planner + NMPC on the simulated car (paper Sec. VII); exit 4 if
    the run misses its scenario's ``expect:``."""
    from mplib.planning.scenario import load_scenario
    from mplib.sim.closed_loop import simulate as run

    loaded = load_scenario(scenario)
    path = library if library is not None else loaded.library_path
    if path is None:
        raise MplibError(f"{scenario}: no library given (use --library or the scenario's "
                         "'library' key)")
    steps = round(loaded.scenario.sim.duration / loaded.scenario.sim.control_dt)
    with _progress() as bar:
        task = bar.add_task(f"simulating {loaded.scenario.name}", total=steps)
        result = run(loaded, path, progress=lambda n: bar.advance(task, n))
    if out_path is not None:
        from mplib.sim.runfile import write_run

        write_run(out_path, result)
    if png is not None:
        from mplib.plots.sim import plot_run
        from mplib.sim.runfile import run_view

        plot_run(run_view(result), png)
    s = result.summary
    if as_json:
        print(json.dumps(s, indent=2))
        _expect_exit(s)
        return
    t = Table(title=escape(f"closed loop {s['scenario']} ({s['driver']})"), show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")

    def fmt(v, unit="", digits=3):
        return "-" if v is None else f"{v:.{digits}f}{unit}"

    yes = {True: "[green]yes[/]", False: "[red]no[/]"}
    bad = {True: "[red]yes[/]", False: "[green]no[/]"}
    t.add_row("reached target set", yes[s["reached_target"]] + (
        f" at {s['time_to_target_s']:.2f} s" if s["reached_target"] else ""))
    t.add_row("left the road", bad[s["left_road"]])
    t.add_row("collided", bad[s["collision"]])
    t.add_row("min obstacle clearance", fmt(s["min_clearance_m"], " m", 2))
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
    if out_path is not None:
        out.print(f"run log: [bold]{out_path}[/]")
    _expect_exit(s)


def _expect_exit(summary: dict) -> None:
    """Exit 4 when the run missed its scenario's ``expect:`` (one stderr line per miss)."""
    for miss in summary["expect_misses"]:
        err.print(f"[bold red]expect missed:[/] {miss['key']}: expected {miss['expected']}, "
                  f"got {miss['got']}", highlight=False)
    if not summary["expect_met"]:
        raise typer.Exit(4)


@app.command()
@_guard
def inspect(
    file: Annotated[Path, typer.Argument(help="library file (.h5)")] = DEFAULT_LIBRARY,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
) -> None:
    """Show a library file: provenance, vehicle, trims (and maneuvers, value functions)."""
    from mplib.library import read_library

    lib = read_library(file)
    if as_json:
        from mplib.planning.automaton import Automaton

        summary = lib.summary()
        summary["automaton"] = Automaton.from_library(lib).summary()
        print(json.dumps(summary, indent=2))
        return
    prov = Table(title=f"{file}", show_header=False)
    prov.add_column("key")
    prov.add_column("value")
    for key in ("schema_version", "mplib_version", "created_utc", "mu", "vehicle_hash",
                "config_hash"):
        prov.add_row(key, str(getattr(lib, key)))
    prov.add_row("vehicle", str(lib.vehicle.get("name", "?")))
    prov.add_row("configs", ", ".join(sorted(lib.configs)))
    out.print(prov)
    t = Table(title="trims")
    for col in ("trim", "paper", "ẋ [m/s]", "ẏ [m/s]", "ψ̇ [rad/s]", "δ_f [rad]", "σ_r [-]",
                "residual", "stable"):
        t.add_column(escape(col))
    for name, tr in lib.trims.items():
        t.add_row(name, tr.paper_id or "-", *[_num(v, 4) for v in tr.body_state],
                  *[_num(v, 4) for v in tr.input], f"{tr.residual:.1e}",
                  "yes" if tr.stable else "no")
    out.print(t)
    if lib.maneuvers:
        m = Table(title="maneuvers")
        for col in ("maneuver", "paper", "from", "to", "τ [s]", "ΔX [m]", "ΔY [m]", "Δψ [rad]",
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
        out.print("value functions: " + ", ".join(lib.value_functions))


def _automaton_table(lib) -> None:
    from mplib.planning.automaton import Automaton

    auto = Automaton.from_library(lib)
    t = Table(title="hybrid automaton (paper Fig. 3): trims and the maneuvers between them")
    for col in ("trim", "maneuvers out", "maneuvers in"):
        t.add_column(col)
    for trim in lib.trims:
        t.add_row(trim, ", ".join(auto.outgoing[trim]) or "[red]none[/]",
                  ", ".join(auto.incoming[trim]) or "[red]none[/]")
    out.print(t)
    if auto.cannot_leave:
        out.print(f"[yellow]trims that cannot be left:[/] {', '.join(auto.cannot_leave)}")
    if auto.cannot_reach:
        out.print(f"[yellow]trims that cannot be reached:[/] {', '.join(auto.cannot_reach)}")


@app.command("plot")
@_guard
def plot_cmd(
    runs: Annotated[list[Path], typer.Argument(help="run files of mplib simulate --out")],
    png: Annotated[Path, typer.Option("--png", help="folder for the pictures")] = Path("."),
) -> None:
    """Redraw every picture of a saved run; several runs: one overlay of their trajectories
    and tracking errors (e.g. default against ideal plant, attentive against distracted)."""
    from mplib.plots.sim import plot_run, plot_runs
    from mplib.sim.runfile import read_run

    views = [read_run(p) for p in runs]
    if len(views) == 1:
        written = plot_run(views[0], png)
    else:
        names = "_".join(dict.fromkeys(v.scenario.name for v in views))
        png.mkdir(parents=True, exist_ok=True)
        written = [plot_runs(views, png / f"overlay_{names}.png")]
    for p in written:
        out.print(str(p))


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except SystemExit as exc:
        sys.exit(exc.code)
