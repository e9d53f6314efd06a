"""The rich tables the commands print (``--json`` prints the API's records instead).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

from rich.markup import escape
from rich.table import Table

from mplib.shell import (
    note,
    out,
)

if TYPE_CHECKING:
    from mplib.sim.summary import SimSummary


def num(x: float, digits: int = 3) -> str:
    """Fixed-point text without a '-0.000' for round-off values."""
    return f"{x if abs(x) >= 0.5 * 10**-digits else 0.0:.{digits}f}"


def name_column(table: Table, header: str, names) -> None:
    """A table column of names (trims, maneuvers) that a narrow terminal never cuts: the
    other columns wrap instead."""
    table.add_column(escape(header), no_wrap=True,
                     min_width=max((len(str(n)) for n in names), default=0))


def deg(x: float) -> str:
    return num(math.degrees(x), 2)


def trims_tables(build, table_i) -> None:
    results = build.results
    vehicle, mu = build.loaded.vehicle.params.name, build.loaded.config.mu
    table = Table(title=escape(f"Trims of {vehicle} at μ = {mu}"))
    name_column(table, "trim", [r.name for r in results])
    for col in ("paper", "ẋ [m/s]", "ẏ [m/s]", "ψ̇ [rad/s]", "δ_f [rad]", "σ_r [-]",
                "β [deg]", "α_f [deg]", "α_r [deg]", "util", "residual", "max Re λ [1/s]", "stable",
                "ms"):
        table.add_column(escape(col), justify="right" if col != "paper" else "left")
    for r in results:
        table.add_row(
            r.name, r.paper_id or "-", *[num(v) for v in r.body_state],
            *[num(v, 4) for v in r.input],
            deg(r.sideslip_rad), deg(r.front_slip_angle_rad), deg(r.rear_slip_angle_rad),
            f"{max(r.utilisation):.2f}", f"{r.residual:.1e}", f"{max(r.eigenvalues.real):+.3f}",
            "[green]yes[/]" if r.stable else "[red]no[/]", f"{1e3 * r.wall_time:.1f}",
        )
    out.print(table)
    cmp = Table(title="Ours vs the paper's Table I (ours / paper, difference)")
    name_column(cmp, "trim", [f"{r.name} ({r.paper_id})" for r in results if r.paper_id])
    for col in ("ẋ", "ẏ", "ψ̇", "δ_f", "σ_r"):
        cmp.add_column(col, justify="right")
    for r in results:
        ref = table_i.get(r.paper_id)
        if ref is None:
            continue
        ours = [*r.body_state, *r.input]
        paper = [*ref[1], *ref[2]]
        cells = [f"{num(o, d)} / {num(p, d)} ({o - p:+.{d}f})"
                 for o, p, d in zip(ours, paper, (3, 3, 3, 3, 4), strict=True)]
        cmp.add_row(f"{r.name} ({r.paper_id})", *cells)
    out.print(cmp)
    out.print("Differences come from the model, not from tuning: see docs/trims.md. "
              "Quantities a spec fixes agree by construction.")


def maneuver_tables(build, table_ii) -> None:
    t = Table(title=escape(f"Maneuvers in {build.path} (ours / paper Table II, difference)"))
    name_column(t, "maneuver", [r.name for r in build.results])
    for col in ("paper", "from → to", "τ [s]", "ΔX [m]", "ΔY [m]", "Δψ [rad]",
                "α_max [deg]", "it", "solve [s]", "landing err", "status"):
        t.add_column(escape(col), justify="left" if col == "from → to" else "right")
    for r in build.results:
        ref = table_ii.get(r.paper_id)
        disp = [f"{num(o, 2)}" if ref is None else f"{num(o, 2)} / {p:.2f} ({o - p:+.2f})"
                for o, p in zip(r.displacement, ref[3] if ref else (0, 0, 0), strict=True)]
        tau = f"{r.t[-1]:.1f}" + ("" if ref is None else f" / {ref[4]:.1f}")
        status = "[green]ok[/]" if r.success else f"[red]{escape(r.status)}[/]"
        t.add_row(r.name, r.paper_id or "-", f"{r.from_trim} → {r.to_trim}", tau, *disp,
                  deg(r.alpha_max), str(r.iterations), f"{r.wall_time:.2f}",
                  f"{r.landing_error:.1e}", status)
    out.print(t)
    out.print(f"eq. 10 coefficient k = {build.lateral_coefficient:.3f} (paper: 0.46); "
              "differences from Table II: see docs/maneuvers.md")


def build_tables(result) -> None:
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


def clothoid_table(result: dict) -> None:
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


def value_table(summary: dict, build, j_start: float) -> None:
    v, p, start = build.value, build.problem, build.loaded.scenario.start
    t = Table(title=escape(f"value function {summary['scenario']} → {build.file or build.path}"),
              show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_row("grid box (trims × X × Y × ψ)", " × ".join(str(n) for n in p.shape)
              + f" = {summary['states_box']:,} states")
    t.add_row("indexed (drivable area)", f"{p.area.n_columns:,} (X, Y) columns, "
              f"{v.J.size:,} states")
    t.add_row("trims / actions", f"{len(p.trims)} / {summary['actions']}")
    t.add_row("states placed (the others cannot reach the target)",
              f"{v.states_placed:,} of {v.states_placeable:,}")
    t.add_row("value-iteration sweeps / residual", f"{v.iterations} / {v.residual:.1e} "
              f"({v.status})")
    if build.static is not None:  # pop-up obstacles: a second solve without them
        sv = build.static[1]
        t.add_row("and without the pop-up obstacles", f"{summary['actions']} actions, "
                  f"{sv.states_placed:,} of {sv.states_placeable:,} states placed, "
                  f"{sv.iterations} sweeps / {sv.residual:.1e} ({sv.status})")
    t.add_row("free states (footprint on road, clear)", f"{100 * v.free_fraction:.1f} %")
    t.add_row("reachable (of free states)", f"{100 * v.reachable_fraction:.1f} %")
    t.add_row("peak memory (measured)", f"{summary['peak_memory_mb']:.1f} MiB")
    t.add_row("solve time", f"{v.wall_time:.2f} s")
    t.add_row("stages", ", ".join(f"{k} {s:.2f} s" for k, s in summary["stage_times_s"].items()))
    t.add_row(escape(f"J at the start {start.pose} in {start.trim}"), f"{j_start:.3f}")
    out.print(t)


def plan_table(planner, result) -> None:
    start = ", ".join(f"{v:.2f}" for v in result.start_pose)
    first = result.segments[0] if result.segments else None
    state = f"in {result.start_trim}"
    if first is not None and first.kind == "entry":
        p = first.params
        state = (f"at {p['start_speed']:.2f} m/s, {p['start_yaw_rate']:g} rad/s, "
                 f"{p['start_sideslip']:g} rad (entry stage from the exact state)"
                 if p.get("exact_start") else
                 f"at {p['start_speed']:.2f} m/s (entry stage: the stored cut, straight ahead)")
    t = Table(title=escape(f"plan for {planner.scenario} from ({start}) {state}"))
    names = [s.name + (f" (a={s.params['a']:.4f}, L={s.params['L']:.1f})"
                       if s.kind == "clothoid" else "") for s in result.segments]
    t.add_column("#")
    t.add_column("kind")
    name_column(t, "name", names)
    for col in ("from → to", "duration [s]", "end pose [m, m, rad]", "cost", "α_max [deg]"):
        t.add_column(escape(col))
    for i, (s, name) in enumerate(zip(result.segments, names, strict=True)):
        t.add_row(str(i + 1), s.kind, name, f"{s.from_trim} → {s.to_trim}", f"{s.duration:.2f}",
                  ", ".join(f"{v:.2f}" for v in s.end_pose), f"{s.cost:.3f}",
                  deg(s.alpha_max) if s.kind != "trim" else "")
    out.print(t)
    if planner.excluded:
        out.print(escape(f"excluded: {', '.join(planner.excluded)} (value function re-solved "
                         f"in {planner.resolve_time:.1f} s)"))
    out.print(f"feasible: {'[green]yes[/]' if result.feasible else '[red]no[/]'}; cost "
              f"{result.cost:.3f} (DP estimate at the start {result.predicted_cost:.3f}); "
              f"α_max {deg(result.alpha_max)}°; query {1e3 * result.wall_time:.2f} ms")
    s = result.search
    if s:
        bound = "none" if s["weight"] is None else f"w = {s['weight']:g}"
        arrival = ("" if result.arrival_time is None
                   else f"; arrival at {result.arrival_time:.2f} s")
        out.print(escape(f"search: {s['method']}, {s['expansions']} expansions in "
                         f"{1e3 * s['time_s']:.1f} ms, {s['passes']} pass(es), bound reached "
                         f"{bound}{arrival}"))


def run_table(s: SimSummary, duration: float) -> None:
    """The closed loop's summary ``s`` of a run of ``duration`` [s], and its events."""
    from mplib.sim.closed_loop import time_limit_text

    t = Table(title=escape(f"closed loop {s.scenario} ({s.driver})"), show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")

    def fmt(v, unit="", digits=3):
        return "-" if v is None else f"{v:.{digits}f}{unit}"

    yes = {True: "[green]yes[/]", False: "[red]no[/]"}
    bad = {True: "[red]yes[/]", False: "[green]no[/]"}
    t.add_row("reached target set", yes[s.reached_target] + (
        f" at {s.time_to_target_s:.2f} s" if s.reached_target else
        f": {escape(time_limit_text(duration, s.plan_arrival_time_s))}"))
    t.add_row("left the road", bad[s.left_road])
    t.add_row("collided", bad[s.collision])
    t.add_row("min obstacle clearance", fmt(s.min_clearance_m, " m", 2))
    moving = s.moving_obstacles
    if moving is not None:
        near, hit = moving.nearest, moving.first_collision
        t.add_row("moving obstacles: closest", "-" if near is None else (
            f"{moving.min_clearance_m:.2f} m to obstacles[{near.obstacle}] at "
            f"{near.t_s:.2f} s"))
        t.add_row("moving obstacles: first collision", "[green]none[/]" if hit is None else (
            f"[red]obstacles[{hit.obstacle}] at {hit.t_s:.2f} s[/]"))
    t.add_row("tracking error max / RMS", f"{fmt(s.max_tracking_error_m, ' m')} / "
              f"{fmt(s.rms_tracking_error_m, ' m')}")
    t.add_row("max front slip angle / max sideslip", f"{fmt(s.max_front_slip_deg, '°', 2)} / "
              f"{fmt(s.max_sideslip_deg, '°', 2)}")
    t.add_row("time drifting (|β| ≥ 5°)", f"{s.drift_time_s:.2f} s")
    if s.driver != "autonomous":
        t.add_row("takeover at", fmt(s.takeover_time_s, " s", 2))
    t.add_row("α_max of the followed plan", fmt(s.plan_alpha_max_deg, "°", 2))
    t.add_row("braking recovery", "yes" if s.braked else "no")
    t.add_row("MPC step median / p99 / max", f"{s.mpc_ms_median:.2f} / "
              f"{s.mpc_ms_p99:.2f} / {s.mpc_ms_max:.2f} ms")
    t.add_row("MPC failures", str(s.mpc_failures))
    t.add_row("real-time factor", fmt(s.realtime_factor, "×", 1))
    t.add_row("plant", escape(json.dumps(s.plant)))
    out.print(t)
    for when, text in s.events:
        out.print(f"  t = {when:6.2f} s  {escape(text)}")


def family_tables(path: Path, index) -> None:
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
        name_column(mt, "maneuver", m.get("maneuvers", {}))
        for col in ("τ [s]", "margin", "front util reached", "build [s]"):
            mt.add_column(escape(col))
        for name, x in m.get("maneuvers", {}).items():
            mt.add_row(escape(name), f"{x['duration']:.2f}", opt(x.get("margin")),
                       opt(x.get("utilisation_reached")), opt(x.get("search_time_s"), 1))
        out.print(mt)


def library_tables(lib, found: Path) -> None:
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
    name_column(t, "trim", lib.trims)
    for col in ("paper", "ẋ [m/s]", "ẏ [m/s]", "ψ̇ [rad/s]", "δ_f [rad]", "σ_r [-]",
                "residual", "stable"):
        t.add_column(escape(col))
    for name, tr in lib.trims.items():
        t.add_row(name, tr.paper_id or "-", *[num(v, 4) for v in tr.body_state],
                  *[num(v, 4) for v in tr.input], f"{tr.residual:.1e}",
                  "yes" if tr.stable else "no")
    out.print(t)
    if lib.maneuvers:
        m = Table(title="maneuvers")
        name_column(m, "maneuver", lib.maneuvers)
        for col in ("paper", "from", "to", "τ [s]", "ΔX [m]", "ΔY [m]", "Δψ [rad]",
                    "α_max [deg]", "landing err", "status"):
            m.add_column(escape(col))
        for name, mr in lib.maneuvers.items():
            m.add_row(name, mr.paper_id or "-", mr.from_trim, mr.to_trim, f"{mr.duration:.2f}",
                      *[f"{v:.2f}" for v in mr.displacement], deg(mr.alpha_max),
                      f"{mr.landing_error:.1e}", mr.status)
        out.print(m)
    if lib.maneuvers:
        automaton_table(lib)
    if lib.clothoid is not None:
        attrs = lib.clothoid["attrs"]
        out.print(f"clothoid p10: k = {attrs['k_lateral']:.3f}, a ∈ [{attrs['a_min']}, "
                  f"{attrs['a_max']}] 1/m, L ∈ [{attrs['L_min']}, {attrs['L_max']}] m")
    if lib.value_functions:
        beside = [n for n in lib.value_functions if lib.value_function_files.get(n) != lib.path]
        inside = [n for n in lib.value_functions if n not in beside]
        if inside:
            out.print("value functions in the library: " + escape(", ".join(inside)))
        if beside:
            folder = lib.value_function_files[beside[0]].parent
            out.print(f"value functions in {escape(str(folder))}/: "
                      + escape(", ".join(beside)))


def opt(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def automaton_table(lib) -> None:
    from mplib.planning.automaton import Automaton

    auto = Automaton.from_library(lib)
    t = Table(title="hybrid automaton (paper Fig. 3): trims and the maneuvers between them")
    name_column(t, "trim", lib.trims)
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


def import_table(summary: dict, file: Path, out_path: Path) -> None:
    t = Table(title=escape(f"CommonRoad {file.name} → {out_path}"), show_header=False)
    t.add_column("quantity")
    t.add_column("value")
    for k, v in summary.items():
        if k != "notes":
            t.add_row(k, escape(json.dumps(v) if not isinstance(v, str) else v))
    out.print(t)


def check_tables(results, file: Path, solution: Path) -> None:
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
        turning = "".join(f", {e[k]:.2g} {unit}" for k, unit in (
            ("yaw_rate_radps", "rad/s yaw rate"), ("slip_angle_rad", "rad slip angle")) if k in e)
        t.add_row("first state − initial state", f"{e['position_m']:.2g} m, "
                  f"{e['orientation_rad']:.2g} rad, {e['velocity_mps']:.2g} m/s{turning}")
        t.add_row("states / duration / length", f"{r.states} / {r.duration_s:.1f} s / "
                  f"{r.length_m:.1f} m")
        t.add_row("smallest clearance", "-" if r.min_clearance_m is None
                  else f"{r.min_clearance_m:.2f} m")
        t.add_row("verified (every part passes)", yes[r.passed])
        out.print(t)
        for text in r.notes:
            note(text)


def solve_table(result) -> None:
    t = Table(title=escape(f"CommonRoad solve → {result.out}"))
    for col in ("scenario", "pp", "status", "stage", "dp [s]", "plan [s]", "check [s]",
                "reason"):
        t.add_column(col)
    style = {"verified": "green", "not verified": "yellow"}
    for r in result.rows:
        t.add_row(escape(r["scenario"]), str(r["planning_problem"] or "-"),
                  f"[{style.get(r['status'], 'red')}]{r['status']}[/]", r["stage"] or "-",
                  *(format_seconds(r.get(k)) for k in ("solve_dp_s", "plan_s", "check_s")),
                  escape(r["reason"]))
    out.print(t)
    c = result.counts
    out.print(f"tasks: {c['tasks']}, {c['cached']} cached; {c['solved']} solved, "
              f"{c['refused']} refused, {c['failed']} failed; {result.wall_time:.1f} s with "
              f"{result.workers} worker(s)")


def format_seconds(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"

