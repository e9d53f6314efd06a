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
def inspect(
    file: Annotated[Path, typer.Argument(help="library file (.h5)")] = DEFAULT_LIBRARY,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
) -> None:
    """Show a library file: provenance, vehicle, trims (and maneuvers, value functions)."""
    from mplib.library import read_library

    lib = read_library(file)
    if as_json:
        print(json.dumps(lib.summary(), indent=2))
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
    if lib.value_functions:
        out.print("value functions: " + ", ".join(lib.value_functions))


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except SystemExit as exc:
        sys.exit(exc.code)
