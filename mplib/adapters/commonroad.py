"""CommonRoad scenarios (commonroad-io) as mplib scenarios (docs/commonroad.md).

:func:`read_commonroad` reads a CommonRoad XML file safely: the bytes are parsed once with
``defusedxml`` (a DTD, entity declarations and external references are refused, so entity
expansion and external entities never happen) and only then handed to commonroad-io's
reader. :func:`import_scenario` converts one planning problem into the mapping of an mplib
scenario file ([scenarios.md](scenarios.md)) and says, in :attr:`ImportResult.notes`, what
it converted only approximately or left out.

Needs the optional extra ``mplib-agile[commonroad]`` (commonroad-io, defusedxml, shapely).
"""

from __future__ import annotations

import math
import os
import re
from collections import deque
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from mplib.config import DUMP_STYLE, yaml_text
from mplib.errors import MplibError, clip

if TYPE_CHECKING:
    from mplib.scenario.load import LoadedScenario

IMPORT_STYLE: dict[str, Any] = {**DUMP_STYLE, "default_flow_style": None, "width": 100}
"""The style of an imported scenario's YAML text: lists of numbers on one line each, lines
folded at 100 characters."""

MAX_XML_BYTES = 64 << 20
"""Largest CommonRoad file read [bytes] (the A9 motorway scenario is 0.5 MiB)."""

DEFAULT_MU = 0.9
"""Road friction when none is given: CommonRoad has no μ; 0.9 is a dry road."""

MAX_LANELETS = 2000
"""Most lanelets an import reads (the largest shipped or dev scenario has 116)."""

MAX_LANELET_VERTICES = 200_000
"""Most lanelet vertices (left, right and centre lines together) an import reads (the
largest dev scenario has about 8,500)."""

MAX_OBSTACLES = 2000
"""Most obstacles, static and dynamic, an import reads (US101-3_3 has 12)."""

SPEED_TOLERANCE = 1.0
"""How far [m/s] the goal's speed interval may lie outside the library's trim speeds (the
initial speed must lie inside the straight trims' range: an entry stage connects it)."""

GAP_CLOSING_M = 0.05
"""Gaps narrower than twice this [m] between adjacent lanelets are closed in the union."""

GRID_MARGIN_M = 20.0
"""Margin [m] of the DP grid around the start and the target box (within the road)."""

GRID_STEPS_M = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0)
"""Position steps of an imported scenario's DP grid [m], finest first: the import takes the
first whose :func:`work_estimate` is within the budget (the last if none is)."""

DEFAULT_DP_BUDGET_S = 20.0
"""Default budget of an imported scenario's solve-dp [s] (``--dp-budget-s``), as estimated
by :func:`work_estimate`: the issue's 30 s on 2 cores, with room for the estimate's scatter
(docs/planning.md, "The work estimate")."""

DP_MEMORY_BUDGET_MIB = 1024.0
"""Largest :func:`~mplib.planning.dp.memory_estimate` an import's grid may have [MiB]."""

SECONDS_PER_PLACEMENT = 6.0e-6
"""solve-dp's CPU time per estimated placement (one action from one free cell) [s],
transitions and sweeps together: the upper end of 2-10 µs measured on the dev set
(docs/planning.md, "The work estimate and the budget")."""


SUPPORTED_GOAL = ("position", "orientation", "time_step", "velocity")
"""Goal-state attributes the import converts; any other is refused, by name."""

HEADER = "# mplib scenario imported from CommonRoad by mplib commonroad import"
"""First line of an imported scenario file (an earlier import may be replaced)."""

_NAME_BAD = re.compile(r"[^A-Za-z0-9_-]")


class CommonRoadError(MplibError):
    """A CommonRoad file that mplib refuses, or a missing ``mplib-agile[commonroad]`` extra."""


def require() -> None:
    """Refuse in one line when the ``mplib-agile[commonroad]`` extra is not installed."""
    missing = []
    for module, package in (("commonroad", "commonroad-io"), ("defusedxml", "defusedxml"),
                            ("shapely", "shapely")):
        try:
            __import__(module)
        except ImportError:
            missing.append(package)
    if missing:
        raise CommonRoadError(f"the CommonRoad adapter needs {', '.join(missing)}: "
                              "pip install 'mplib-agile[commonroad]'")


@dataclass
class CommonRoadFile:
    """A CommonRoad file as commonroad-io read it."""

    path: Path
    scenario: Any
    """``commonroad.scenario.scenario.Scenario``."""
    planning_problems: Any
    """``commonroad.planning.planning_problem.PlanningProblemSet``."""
    initial_turning: dict[int, tuple[float, float]] = field(default_factory=dict)
    """Per planning problem id, the initial state's declared yaw rate [rad/s] and slip angle
    [rad] (0 where absent), read from the XML: commonroad-io 2024.3 drops both from an
    initial state without an ``acceleration`` (its state matcher stops at the first
    attribute missing and fills the rest with 0), and no dev-set file has one."""


def read_commonroad(path: str | os.PathLike[str]) -> CommonRoadFile:
    """Read a CommonRoad XML file, refusing hostile or malformed XML in one line.

    Raises
    ------
    CommonRoadError
        On a file too large, XML with a DTD, entity declarations or external references,
        malformed XML, or a file commonroad-io cannot read.
    """
    path = Path(path)
    data = checked_xml(path, "commonRoad", "a CommonRoad scenario")
    from commonroad.common.file_reader import CommonRoadFileReader, FileFormat

    try:  # the bytes checked above, never the file again (it may have changed)
        scenario, problems = CommonRoadFileReader(data, file_format=FileFormat.XML).open()
    except Exception as exc:  # commonroad-io validates with assert and lets anything escape
        raise CommonRoadError(f"{path}: commonroad-io cannot read it ({type(exc).__name__}: "
                              f"{clip(str(exc), 240)})") from None
    return CommonRoadFile(path, scenario, problems, _initial_turning(data))


def _initial_turning(data: bytes) -> dict[int, tuple[float, float]]:
    """Each planning problem's initial ``yawRate`` and ``slipAngle`` (exact values; 0 where
    absent) from the XML ``data`` that :func:`checked_xml` has checked."""
    from defusedxml.ElementTree import fromstring

    def exact(node, tag: str) -> float:
        value = node.find(f"{tag}/exact")
        if value is None or value.text is None:
            return 0.0
        try:
            return float(value.text)
        except ValueError:  # refused by the import as not finite, naming the state
            return math.nan

    out = {}
    for problem in fromstring(data).iter("planningProblem"):
        init = problem.find("initialState")
        if init is not None and problem.get("id", "").lstrip("-").isdigit():
            out[int(problem.get("id"))] = (exact(init, "yawRate"), exact(init, "slipAngle"))
    return out


def checked_xml(path: Path, root_tag: str, what: str) -> bytes:
    """The bytes of an XML file whose root is ``<root_tag>``, parsed once with defusedxml
    (no DTD, no entities, no external references), for the reader to parse again.

    Raises
    ------
    CommonRoadError
    """
    require()
    from defusedxml import DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden
    from defusedxml.ElementTree import ParseError, fromstring

    with open(path, "rb") as f:
        data = f.read(MAX_XML_BYTES + 1)
    if len(data) > MAX_XML_BYTES:
        raise CommonRoadError(f"{path}: larger than {MAX_XML_BYTES >> 20} MiB; not read")
    try:
        root = fromstring(data, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except (DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden) as exc:
        raise CommonRoadError(f"{path}: refused XML with a DTD, entity declarations or "
                              f"external references ({type(exc).__name__}); a CommonRoad "
                              "file has none") from None
    except (ParseError, ValueError) as exc:
        raise CommonRoadError(f"{path}: malformed XML: {clip(str(exc), 120)}") from None
    if root.tag != root_tag:
        raise CommonRoadError(f"{path}: not {what} (root element <{clip(root.tag, 40)}>, "
                              f"expected <{root_tag}>)")
    return data


@dataclass
class ImportResult:
    """An imported scenario: the mapping of the scenario file, its text, and what the
    import could express only approximately or not at all."""

    mapping: dict[str, Any]
    text: str
    planning_problem_id: int
    speeds_needed: tuple[float, float]
    """Speeds [m/s] the scenario needs: the initial one and the goal's interval."""
    notes: list[str] = field(default_factory=list)
    work: WorkEstimate | None = None
    """solve-dp's :func:`work_estimate` on the grid written (None without a library)."""


def import_scenario(path: str | os.PathLike[str], *, mu: float = DEFAULT_MU,
                    library: str | None = None, library_path: Path | None = None,
                    planning_problem: int | None = None,
                    out: Path | None = None,
                    dp_budget_s: float | None = DEFAULT_DP_BUDGET_S) -> ImportResult:
    """Convert a planning problem of a CommonRoad file into an mplib scenario mapping.

    Parameters
    ----------
    path : path
        The CommonRoad XML file.
    mu : float
        Road friction μ [-] (CommonRoad has none; default 0.9, dry).
    library : str or None
        The ``library`` key to write: a shipped library's name or a path relative to the
        scenario file (``out``).
    library_path : Path or None
        The library file itself, or a family's ``index.json`` (then its member for ``mu``,
        the highest μ not above it, as ``plan`` and ``simulate`` pick it): a library file's
        μ must be ``mu``; the initial speed must lie in its straight trims' speed range (the
        plan enters a trim from it by an entry stage) and the goal's speed interval within
        :data:`SPEED_TOLERANCE` of its trims; the start trim is the straight trim nearest
        the initial speed. Without it the start trim is ``straight`` and no speed is
        checked. ``start.speed`` is the initial speed either way.
    planning_problem : int or None
        Planning-problem id (default: the only one; refused if there are several).
    out : Path or None
        Where the scenario will be written (only used to name the library relative to it).
    dp_budget_s : float or None
        solve-dp's budget [s] (with a library): where :func:`work_estimate` of the 1 m grid
        exceeds it, or its memory :data:`DP_MEMORY_BUDGET_MIB`, the grid takes the first
        step of :data:`GRID_STEPS_M` within both, and a note says so. None or ∞: the 1 m
        grid whatever it costs.

    Raises
    ------
    CommonRoadError
        On every refusal, in one line (nothing is written by this function).
    """
    if not (math.isfinite(mu) and 0 < mu <= 2):
        raise CommonRoadError(f"--mu: expected 0 < mu <= 2, found {mu}")
    if dp_budget_s is not None and not dp_budget_s > 0:
        raise CommonRoadError(f"--dp-budget-s: expected a time > 0 s (inf: the full grid), "
                              f"found {dp_budget_s}")
    cr = read_commonroad(path)
    scen = cr.scenario
    notes: list[str] = []
    problems = cr.planning_problems.planning_problem_dict
    if not problems:
        raise CommonRoadError(f"{cr.path}: has no planning problem")
    if planning_problem is None:
        if len(problems) > 1:
            raise CommonRoadError(f"{cr.path}: has {len(problems)} planning problems "
                                  f"({_ids(problems)}); choose one with --planning-problem")
        planning_problem = next(iter(problems))
    if planning_problem not in problems:
        raise CommonRoadError(f"{cr.path}: no planning problem {planning_problem} (it has "
                              f"{_ids(problems)})")
    problem = problems[planning_problem]
    _check_inputs(cr.path, scen)
    dt = float(scen.dt)
    init = problem.initial_state
    k0 = int(init.time_step)
    start = [float(init.position[0]), float(init.position[1]), float(init.orientation)]
    v0 = float(getattr(init, "velocity", 0.0) or 0.0)
    # the closed loop's plant starts turning and sliding as declared (absent: 0)
    yaw_rate, sideslip = cr.initial_turning.get(planning_problem, (0.0, 0.0))
    if not all(math.isfinite(x) for x in (*start, v0, yaw_rate, sideslip)):
        raise CommonRoadError(f"{cr.path}: planning problem {planning_problem}: the initial "
                              f"state is not finite (position, orientation, velocity, yaw "
                              f"rate, slip angle: {_rounded(start)}, {v0}, {yaw_rate}, "
                              f"{sideslip})")
    if abs(sideslip) > math.pi / 2:
        raise CommonRoadError(f"{cr.path}: planning problem {planning_problem}: the initial "
                              f"slip angle {sideslip:.4f} rad is outside [-pi/2, pi/2] (a car "
                              f"rolling backwards: mplib plans forwards only)")

    net = scen.lanelet_network
    start_lanelet = _lanelet_at(net, start[:2])
    if start_lanelet is None:
        raise CommonRoadError(f"{cr.path}: the initial state ({start[0]:.2f}, {start[1]:.2f}) "
                              "lies on no lanelet")
    car = declared_car()
    rings, bounds, road = _drivable_area(net, notes)
    target, goal_centre = _target(cr.path, problem, dt, k0, bounds)
    chain = _lanelet_chain(net, start_lanelet, goal_centre, problem)
    centerline = _chain_centerline(net, chain, start)
    lane_width = _mean_width(net.find_lanelet_by_id(start_lanelet))
    offsets = _lane_change_offsets(net, start_lanelet, lane_width)

    goal_speed = target.get("speed")
    needed = needed_speeds(v0, target, start, goal_centre)
    leader = _leader_speed(scen, net, chain, start, v0, k0, dt, target)
    if leader is not None and leader[0] < needed[0]:
        needed = (leader[0], needed[1])
        notes.append(f"obstacle {leader[1]} ahead in the start's lane slows to "
                     f"{leader[0]:.1f} m/s before the goal's time: the speeds needed reach "
                     "down to it (to follow it)")
    trim, allow, vehicle, brake, fastest, lib = "straight", None, "paper_car", None, None, None
    if library_path is not None:
        trim, allow, vehicle, brake, fastest, lib = _check_library(library_path, mu, v0,
                                                                   goal_speed, needed, notes)
    else:
        notes.append("no --library: start trim 'straight' assumed and the speeds needed "
                     f"({needed[0]:.1f}-{needed[1]:.1f} m/s) not checked against any trims")

    obstacles = _obstacles(cr.path, scen, k0, dt, notes)
    notes.append(f"planned with the declared car's body {car[0]:g} x {car[1]:g} m ({car[2]}); "
                 "the dynamics are the library's vehicle's")
    notes.append(start_footprint_text(scen, start, k0, car[:2]))
    duration = target["time"][1] if "time" in target else max(
        [10.0, *(o["trajectory"]["t0"] + o["trajectory"]["dt"] * (len(
            o["trajectory"]["poses"]) - 1) for o in obstacles if "trajectory" in o)])
    name = _NAME_BAD.sub("_", str(scen.scenario_id)) or "commonroad"
    stem = _NAME_BAD.sub("_", Path(cr.path).stem)
    if stem and stem != name:  # a value function per file, not one for two files
        notes.append(f"the file declares benchmark id {scen.scenario_id}: the scenario is "
                     f"named {stem} after the file (its solutions name {scen.scenario_id})")
        name = stem
    if len(problems) > 1:  # a value function per planning problem
        name = f"{name}_pp{planning_problem}"
    grid = _grid(start, target, bounds, _reach(target, fastest, car[0]), notes)
    circles = footprint_circles(road, centerline, start, grid, car[:2], notes)
    mapping: dict[str, Any] = {
        "name": name,
        "description": f"CommonRoad {scen.scenario_id}, planning problem {planning_problem}, "
                       f"dt {dt:g} s, imported by mplib commonroad import",
        "vehicle": vehicle,
        "mu": float(mu),
        "library": library,
        "road": {"area": rings, "centerline": centerline, "lanes": 1,
                 "lane_width": round(lane_width, 3)},
        "start": {"pose": [float(v) for v in start], "trim": trim, "speed": v0,
                  "yaw_rate": yaw_rate, "sideslip": sideslip},
        "reference": {"kind": "lane_center", "lane": 0},
        "obstacles": obstacles,
        # a CommonRoad goal is met by any state of the trajectory, mid-primitive too
        "target": {**target, "along_paths": True},
        **({"primitives": {"allow": allow}} if allow else {}),
        "grid": grid,
        "footprint": {"length_m": car[0], "width_m": car[1],
                      **({"n": circles} if circles is not None else {})},
        "clothoid": {"offsets": offsets} if offsets else {},
        "sim": {**_sim(duration, dt), **({"brake_to_trim": brake} if brake else {})},
        "source": {"format": "commonroad", "benchmark_id": str(scen.scenario_id),
                   "planning_problem": int(planning_problem), "time_step": dt},
    }
    if not offsets:
        mapping.pop("clothoid")
    scenario = _validate(cr.path, mapping)
    work = None
    if lib is not None:
        budget = math.inf if dp_budget_s is None else dp_budget_s
        mapping["grid"], work = _grid_within_budget(mapping["grid"], scenario, target, lib,
                                                    road, car[1] / 2, budget, notes)
    text = f"{HEADER}\n# source: {cr.path.name}\n" + "".join(f"# note: {n}\n" for n in notes) + (
        yaml_text(mapping, **IMPORT_STYLE))
    return ImportResult(mapping, text, planning_problem, needed, notes, work)


def _check_inputs(path: Path, scen) -> None:
    """Refuse in one line what commonroad-io reads but the import cannot use: a time step
    that is not finite and positive, a lanelet vertex that is not finite, more lanelets,
    lanelet vertices or obstacles than the import bounds (each limit named)."""
    dt = float(scen.dt)
    if not (math.isfinite(dt) and dt > 0):
        raise CommonRoadError(f"{path}: the time step dt = {dt} is not a positive number")
    lanelets = scen.lanelet_network.lanelets
    if len(lanelets) > MAX_LANELETS:
        raise CommonRoadError(f"{path}: {len(lanelets)} lanelets, more than the "
                              f"{MAX_LANELETS} an import reads (MAX_LANELETS); not imported")
    vertices = 0
    for lanelet in lanelets:
        for side in ("left_vertices", "right_vertices", "center_vertices"):
            points = np.asarray(getattr(lanelet, side), dtype=float)
            vertices += len(points)
            if vertices > MAX_LANELET_VERTICES:
                raise CommonRoadError(
                    f"{path}: more than {MAX_LANELET_VERTICES} lanelet vertices, the most an "
                    "import reads (MAX_LANELET_VERTICES); not imported")
            if not np.isfinite(points).all():
                raise CommonRoadError(f"{path}: lanelet {lanelet.lanelet_id}: a vertex of "
                                      f"its {side.replace('_', ' ')} is not finite")
    if len(scen.obstacles) > MAX_OBSTACLES:
        raise CommonRoadError(f"{path}: {len(scen.obstacles)} obstacles, more than the "
                              f"{MAX_OBSTACLES} an import reads (MAX_OBSTACLES); not imported")


def load_commonroad(path: str | os.PathLike[str], *, library_path: Path,
                    mu: float = DEFAULT_MU, planning_problem: int | None = None,
                    dp_budget_s: float | None = DEFAULT_DP_BUDGET_S
                    ) -> tuple[LoadedScenario, ImportResult]:
    """Import a planning problem in memory, as ``plan``, ``solve-dp`` and ``simulate`` do
    for a ``.xml``: the scenario :func:`import_scenario` makes (``library`` left unset),
    loaded as :func:`~mplib.scenario.load.load_scenario` loads the file that import
    writes, so its name and planning hash are that file's. Nothing is written.

    Parameters
    ----------
    path : path
        The CommonRoad XML file.
    library_path : Path
        The library file or family ``index.json`` the scenario will use (the speeds are
        checked against it and the start trim taken from it).
    mu : float
        Road friction μ [-].
    planning_problem : int or None
        Planning-problem id (default: the only one).
    dp_budget_s : float or None
        solve-dp's budget [s] (see :func:`import_scenario`).

    Raises
    ------
    CommonRoadError, MplibError
    """
    from mplib.scenario.load import scenario_from_mapping

    result = import_scenario(path, mu=mu, library_path=library_path,
                             planning_problem=planning_problem, dp_budget_s=dp_budget_s)
    return scenario_from_mapping(result.mapping, Path(path)), result


def load_commonroad_input(path: str | os.PathLike[str], library: str | Path, *,
                          mu: float = DEFAULT_MU, planning_problem: int | None = None
                          ) -> tuple[LoadedScenario, Path, list[str]]:
    """A CommonRoad ``.xml`` given where an mplib scenario goes (``solve-dp``, ``plan``,
    ``simulate``): imported in memory by :func:`load_commonroad` against ``library`` (a
    file, a shipped library's name or a family's ``index.json``).

    Returns
    -------
    (LoadedScenario, Path, list of str)
        The scenario; the library file to use (for an index, the member the import chose
        for the scenario's μ); the import's notes.
    """
    from mplib.library.index import family_member
    from mplib.resources import existing_library_file

    library = existing_library_file(library)
    loaded, result = load_commonroad(path, library_path=library, mu=mu,
                                     planning_problem=planning_problem)
    member, _ = family_member(library, loaded.scenario.mu)
    return loaded, member, [f"import: {text}" for text in result.notes]


def import_summary(result: ImportResult, out: Path, source: Path) -> dict:
    """What ``mplib commonroad import`` reports (``--json``) of the import ``result`` of the
    CommonRoad file ``source`` written to ``out``: the scenario's name, planning problem,
    μ, library, start, counts of road rings, obstacles and target polygons, the target,
    the speeds needed [m/s], the notes and ``dp_work``: solve-dp's :class:`WorkEstimate` on
    the grid written (None without a library)."""
    m = result.mapping
    moving = sum(1 for o in m["obstacles"] if "trajectory" in o)
    return {
        "scenario": str(out), "name": m["name"], "source": str(source),
        "planning_problem": result.planning_problem_id, "mu": m["mu"],
        "library": m["library"], "start": m["start"],
        "road_rings": len(m["road"]["area"]),
        "static_obstacles": len(m["obstacles"]) - moving, "moving_obstacles": moving,
        "target": {k: v for k, v in m["target"].items() if k != "polygons"},
        "target_polygons": len(m["target"].get("polygons") or []),
        "speeds_needed": list(result.speeds_needed), "notes": result.notes,
        "dp_work": None if result.work is None else asdict(result.work),
    }


def library_key(library: str | None, out: Path) -> tuple[str | None, Path | None]:
    """The ``library`` key an imported scenario written to ``out`` gets for ``library`` (a
    file: its path relative to ``out``'s folder; a shipped library: its name), and the
    library's file (None, None without a library)."""
    from mplib.resources import existing_library_file

    if library is None:
        return None, None
    found = existing_library_file(library)
    if Path(library).is_file():
        return os.path.relpath(found, out.parent.resolve()), found
    return library, found


DECLARED_VEHICLE_TYPE = 2
"""The CommonRoad vehicle type a solution declares (2: BMW 320i; see
``mplib.adapters.commonroad_solution.VEHICLE_TYPE``): the car the checker tests."""


def declared_car() -> tuple[float, float, str]:
    """Length and width [m] of the declared car, and where they come from: the shipped
    vehicle config ``bmw_320i`` where there is one, else CommonRoad's own parameters of
    vehicle type 2 (commonroad-vehicle-models, which the drivability checker uses)."""
    from mplib.resources import shipped

    found = shipped("vehicle").get("bmw_320i")
    if found is not None:
        data = yaml.safe_load(found.read_text())
        return float(data["length_m"]), float(data["width_m"]), f"vehicle config {found.name}"
    try:
        from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
    except ImportError:
        raise CommonRoadError("the CommonRoad adapter needs commonroad-vehicle-models for the "
                              "declared car's size: pip install 'mplib[commonroad]'") from None
    p = parameters_vehicle2()
    return float(p.l), float(p.w), "CommonRoad vehicle type 2, commonroad-vehicle-models"


def start_footprint_text(scen, start, k0: int, size: tuple[float, float]) -> str:
    """How the declared car's true footprint (no covering circles, no grid) lies at the
    initial state: on the road and clear (with its margins), or which obstacles it overlaps
    and by what area, and how far [m] and by what area it leaves the road."""
    from shapely.geometry import Point

    length, width = size
    body = body_polygon(start, size)
    _, area = drivable_area(scen.lanelet_network)
    corners = [Point(c) for c in list(body.exterior.coords)[:4]]
    parts = []
    beyond = max(area.distance(c) for c in corners)
    if beyond > 1e-6:
        parts.append(f"leaves the road by {beyond:.2f} m ({body.difference(area).area:.2f} m² "
                     "outside the lanelets)")
    edge = area.boundary.distance(body)
    nearest = None
    for o in scen.obstacles:
        occ = o.occupancy_at_time(k0)
        if occ is None:
            continue
        shape = shapely_shape(occ.shape)
        overlap = shape.intersection(body).area if shape.intersects(body) else 0.0
        if overlap > 1e-9:
            parts.append(f"overlaps obstacle {o.obstacle_id} by {overlap:.2f} m² "
                         f"({100 * overlap / body.area:.0f} % of the footprint)")
        else:
            d = shape.distance(body)
            if nearest is None or d < nearest[1]:
                nearest = (o.obstacle_id, d)
    where = f"the declared car's footprint ({length:g} x {width:g} m) at t = 0"
    if parts:
        return f"{where} {'; '.join(parts)}"
    near = "no obstacle" if nearest is None else (f"nearest obstacle {nearest[0]} at "
                                                  f"{nearest[1]:.2f} m")
    return f"{where} is on the road and clear: {edge:.2f} m from the road edge, {near}"


def is_imported_scenario(path: Path) -> bool:
    """Whether ``path`` is an earlier output of :func:`import_scenario` (may be replaced)."""
    try:
        with open(path, "rb") as f:
            return f.read(len(HEADER)) == HEADER.encode()
    except OSError:
        return False


# --------------------------------------------------------------------------- pieces


def _ids(problems: dict) -> str:
    return ", ".join(str(i) for i in problems)


def _rounded(values, digits: int = 4) -> list:
    return [round(float(v), digits) for v in values]


def drivable_area(net) -> tuple[Any, Any]:
    """The union of the lanelet polygons (shapely), as is and with the gaps narrower than
    2 × :data:`GAP_CLOSING_M` between adjacent lanelets closed."""
    from shapely.geometry import Polygon as ShapelyPolygon
    from shapely.ops import unary_union

    polygons = [ShapelyPolygon(lanelet.polygon.vertices).buffer(0) for lanelet in net.lanelets]
    if not polygons:
        raise CommonRoadError("the lanelet network has no lanelets (no road)")
    union = unary_union(polygons)
    closed = union.buffer(GAP_CLOSING_M, join_style="mitre").buffer(
        -GAP_CLOSING_M, join_style="mitre")
    return union, closed


def _drivable_area(net, notes: list[str]) -> tuple[list, tuple[float, float, float, float], Any]:
    """The union of the lanelet polygons as rings (even-odd rule), its bounds and itself
    (shapely)."""
    union, closed = drivable_area(net)
    parts = list(getattr(closed, "geoms", [closed]))
    holes_before = sum(len(p.interiors) for p in getattr(union, "geoms", [union]))
    holes_after = sum(len(p.interiors) for p in parts)
    if holes_before != holes_after:
        notes.append(f"{holes_before - holes_after} gap(s) narrower than "
                     f"{2 * GAP_CLOSING_M:g} m between lanelets closed in the drivable area")
    rings = []
    for part in parts:
        for ring in [part.exterior, *part.interiors]:
            rings.append(_ring(np.asarray(ring.coords)))
    if len(parts) > 1:
        notes.append(f"the drivable area has {len(parts)} separate parts")
    x_min, y_min, x_max, y_max = (float(b) for b in closed.bounds)
    return rings, (x_min, y_min, x_max, y_max), closed


def _ring(points: np.ndarray) -> list:
    """The corners rounded to 0.1 mm, without repeats (nor a repeated first corner)."""
    out: list = []
    for p in points:
        q = _rounded(p)
        if not out or q != out[-1]:
            out.append(q)
    while len(out) > 1 and out[-1] == out[0]:
        out.pop()
    return out


def body_polygon(pose, size: tuple[float, float]):
    """The rectangle (shapely) of a car of ``size`` (length, width) [m] centred at ``pose``
    [X m, Y m, ψ rad]."""
    from shapely.affinity import rotate, translate
    from shapely.geometry import box

    length, width = size
    return translate(rotate(box(-length / 2, -width / 2, length / 2, width / 2), pose[2],
                            origin=(0, 0), use_radians=True), pose[0], pose[1])


def _lanelet_at(net, xy) -> int | None:
    found = net.find_lanelet_by_position([np.asarray(xy, dtype=float)])[0]
    return int(found[0]) if found else None


def _lanelet_chain(net, start: int, goal_centre, problem) -> list[int]:
    """Lanelet ids from the start's lanelet along successors: the shortest chain to a goal
    lanelet (or one containing the goal's centre) if there is one, else first successors."""
    goals: set[int] = set()
    lanelets_of_goal = problem.goal.lanelets_of_goal_position or {}
    for ids in lanelets_of_goal.values():
        goals.update(int(i) for i in ids)
    if goal_centre is not None:
        found = _lanelet_at(net, goal_centre)
        if found is not None:
            goals.add(found)
    parent: dict[int, int | None] = {start: None}
    queue = deque([start])
    while queue:
        lid = queue.popleft()
        if lid in goals:
            chain = [lid]
            while (up := parent[chain[-1]]) is not None:
                chain.append(up)
            return chain[::-1]
        for nxt in net.find_lanelet_by_id(lid).successor:
            if nxt not in parent:
                parent[nxt] = lid
                queue.append(nxt)
    chain = [start]
    while len(chain) < 100:
        successors = [s for s in net.find_lanelet_by_id(chain[-1]).successor if s not in chain]
        if not successors:
            break
        chain.append(successors[0])
    return chain


def _chain_centerline(net, chain: list[int], start) -> list:
    """The centre line of the chain, from the point nearest the start on (≥ 2 points)."""
    points = np.concatenate([net.find_lanelet_by_id(i).center_vertices for i in chain])
    keep = np.r_[True, np.hypot(*np.diff(points, axis=0).T) > 1e-6]
    points = points[keep]
    return [_rounded(p) for p in points]


MAX_CIRCLES = 10
"""Most covering circles an import chooses for a narrow lane: past about 8 a circle more
narrows the declared car's reach (:meth:`~mplib.planning.geometry.Footprint.lateral_reach`)
by less than 1 cm while every check costs a circle more."""

CROSS_SECTION_STEP_M = 1.0
"""Spacing [m] of the road's cross-sections measured along the route for its narrowest
lane (:func:`route_sections`): the DP grid's position step."""


@dataclass
class RouteSections:
    """The drivable area's cross-sections along the route (:func:`route_sections`)."""

    points: np.ndarray
    """Where each is measured, on the route's centre line (K, 2) [m]."""
    width: np.ndarray
    """The cut's width (K,) [m]."""
    curvature: np.ndarray
    """The centre line's curvature (K,) [1/m], its mean over the car's length."""


def route_sections(area, centerline: list, start, grid: dict, length: float) -> RouteSections:
    """The drivable area across the route, every :data:`CROSS_SECTION_STEP_M`.

    ``area`` is the drivable area (shapely, gaps closed: :func:`drivable_area`). The route
    is the ``centerline`` of the start's lanelet chain (:func:`_chain_centerline`) from the
    point nearest the start on, inside the DP ``grid``'s box (past the goal's centre too:
    a goal region is often a whole lanelet, its centre next to the start, and a timed goal
    makes the car drive on). Each section is the piece, through the sample, of the drivable
    area's cut along the centre line's normal there: a lanelet beside the route, in either
    direction, widens it (the DP checks the circles against the union of the lanelets, as
    this does); a lane's end does not narrow it (the cut is sideways). The curvature is the
    turn of the centre line's heading over the car's ``length`` [m] about the sample.
    """
    from shapely.geometry import LineString, Point

    line = np.asarray(centerline, dtype=float)
    rows: list[tuple[float, float, float, float]] = []
    route = LineString(line) if len(line) >= 2 else None
    if route is not None:
        (x_lo, x_hi, _), (y_lo, y_hi, _) = grid["x"], grid["y"]
        reach = 2 * (x_hi - x_lo + y_hi - y_lo)  # longer than any cut inside the box

        def heading(s: float) -> float:
            a, b = route.interpolate(max(s - 0.5, 0.0)), route.interpolate(s + 0.5)
            return math.atan2(b.y - a.y, b.x - a.x)

        for s in np.arange(route.project(Point(start[:2])), route.length + 1e-9,
                           CROSS_SECTION_STEP_M):
            p = route.interpolate(s)
            if not (x_lo <= p.x <= x_hi and y_lo <= p.y <= y_hi) or not area.covers(p):
                continue
            psi = heading(s)
            nx, ny = -math.sin(psi) * reach, math.cos(psi) * reach
            cut = LineString([(p.x - nx, p.y - ny), (p.x + nx, p.y + ny)]).intersection(area)
            piece = min(getattr(cut, "geoms", [cut]), key=lambda g: g.distance(p))
            lo, hi = max(s - length / 2, 0.0), min(s + length / 2, route.length)
            turn = math.remainder(heading(hi) - heading(lo), 2 * math.pi)
            rows.append((p.x, p.y, piece.length, turn / max(hi - lo, 1e-9)))
    data = np.asarray(rows, dtype=float).reshape(-1, 4)
    return RouteSections(data[:, :2], data[:, 2], data[:, 3])


def footprint_circles(area, centerline: list, start, grid: dict, size: tuple[float, float],
                      notes: list[str]) -> int | None:
    """The number of covering circles for the declared car on this route, or None for the
    default ⌈length/width⌉ (:class:`~mplib.planning.geometry.Footprint`).

    The smallest n ≥ ⌈length/width⌉, up to :data:`MAX_CIRCLES`, whose circles fit every
    cross-section of the route (:func:`route_sections`) that some n fits, with the car in
    the middle of the cut, turned up to half the DP's heading step off the lane (the DP's
    heading nodes lie up to that far from it) on a line of the lane's curvature there, each
    circle checked with the DP's raster margin (:data:`~mplib.planning.problem.RASTER_MARGIN_M`):
    width/2 ≥ :meth:`~mplib.planning.geometry.Footprint.lateral_reach` + margin; what is
    left over is the stated clearance. Fewer circles stick out further beside the body (3
    circles of a 4.508 × 1.61 m car are 2.20 m across), more cost a check each. A section
    that no n fits (a turn too tight for the car's ends, a lane narrower than the car plus
    the margins) cannot choose n: ``notes`` names the narrowest; where the default fits every
    other section it stays (None), and nothing is noted unless n changes or a section fits
    no n.
    """
    from mplib.planning.geometry import Footprint
    from mplib.planning.problem import RASTER_MARGIN_M

    sections = route_sections(area, centerline, start, grid, size[0])
    if sections.points.size == 0:
        return None
    heading = math.radians(grid["psi_step_deg"] / 2)
    default = Footprint(*size)
    assert default.n is not None  # __post_init__ sets it

    def room(n: int) -> np.ndarray:  # clearance [m] at each section beyond reach and margin
        fp = Footprint(*size, n)
        reach = np.array([fp.lateral_reach(heading, k) for k in sections.curvature])
        return sections.width / 2 - reach - RASTER_MARGIN_M

    candidates = range(default.n, MAX_CIRCLES + 1)
    rooms = np.array([room(n) for n in candidates])
    fittable = (rooms >= 0).any(axis=0)
    chosen = next((n for n, r in zip(candidates, rooms, strict=True)
                   if (r[fittable] >= 0).all()), default.n)

    def where(k: int) -> str:
        x, y = sections.points[k]
        return (f"{sections.width[k]:.2f} m wide at ({x:.1f}, {y:.1f}), curvature "
                f"{sections.curvature[k]:.3f} 1/m")

    if not fittable.all():
        k = int(np.flatnonzero(~fittable)[np.argmin(rooms[-1][~fittable])])
        why = ("narrower than the car plus the margins"
               if sections.width[k] < size[1] + 2 * RASTER_MARGIN_M else
               f"short by {-rooms[-1][k]:.2f} m even with {MAX_CIRCLES} circles")
        notes.append(f"{int((~fittable).sum())} of the route's {fittable.size} cross-sections "
                     f"fit no covering circles {grid['psi_step_deg'] / 2:g}° off the lane's "
                     f"heading; the worst is {where(k)} ({why}): the DP may find no plan "
                     "through it")
    if chosen == default.n:
        return None
    worst = room(default.n)
    k = int(np.argmin(np.where(fittable, worst, np.inf)))
    clear = float(room(chosen)[fittable].min())
    fp = Footprint(*size, chosen)
    along = float(np.min((sections.width / 2 - RASTER_MARGIN_M - np.array(
        [fp.lateral_reach(0.0, c) for c in sections.curvature]))[fittable]))
    notes.append(f"the route is {where(k)}: the car's {default.n} covering circles "
                 f"({default.radius:.2f} m radius) with the DP's margin "
                 f"{RASTER_MARGIN_M:.2f} m do not fit it {grid['psi_step_deg'] / 2:g}° off "
                 f"the lane's heading: {chosen} circles ({fp.radius:.2f} m radius), at least "
                 f"{clear:.2f} m clear of the edge 5° off the lane (the car's centre has a "
                 f"strip as narrow as {2 * clear:.2f} m across the lane to be in, "
                 f"{2 * along:.2f} m along its heading: a grid {grid['x'][2]:g} m apart has "
                 "nodes in it only in places)")
    return chosen


def _mean_width(lanelet) -> float:
    return float(np.mean(np.hypot(*(lanelet.left_vertices - lanelet.right_vertices).T)))


def _lane_change_offsets(net, lid: int, width: float) -> list[float]:
    """±lane width [m] towards each adjacent lanelet driven in the same direction."""
    lanelet = net.find_lanelet_by_id(lid)
    offsets = []
    if lanelet.adj_left is not None and lanelet.adj_left_same_direction:
        offsets.append(round(width, 3))
    if lanelet.adj_right is not None and lanelet.adj_right_same_direction:
        offsets.append(-round(width, 3))
    return offsets


def shapely_shape(shape):
    """The shapely geometry of a commonroad-io shape; a ShapeGroup (a set-based
    prediction's occupancy) has none of its own in commonroad-io: the union of its shapes'."""
    if type(shape).__name__ == "ShapeGroup":
        from shapely.ops import unary_union

        return unary_union([shapely_shape(s) for s in shape.shapes])
    return shape.shapely_object


def _shape_polygons(shape, where: str) -> list[np.ndarray]:
    """The polygons (K, 2) of a commonroad-io shape; a circle as its inscribed 32-gon."""
    kind = type(shape).__name__
    if kind == "ShapeGroup":
        return [p for s in shape.shapes for p in _shape_polygons(s, where)]
    if kind in ("Rectangle", "Polygon"):
        v = np.asarray(shape.vertices, dtype=float)
        return [v[:-1] if np.allclose(v[0], v[-1]) else v]
    if kind == "Circle":
        a = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
        return [np.asarray(shape.center) + shape.radius * np.c_[np.cos(a), np.sin(a)]]
    raise CommonRoadError(f"{where}: shape {kind} is not supported (rectangle, polygon, circle "
                          "and groups of them are)")


LAUNCH_ACCEL_MPS2 = 2.0
"""The acceleration [m/s²] assumed from a start slower than the goal needs, for the speeds a
scenario needs (our estimate of a comfortable launch; the library's maneuvers set the real
one)."""


def needed_speeds(v0: float, target: dict, start, goal_centre) -> tuple[float, float]:
    """The speeds [m/s] a scenario needs: the initial speed ``v0``, the goal's speed interval,
    and, for a goal with a position and a time, the cruise speed that reaches the goal's
    centre in its time window (accelerating from ``v0`` at :data:`LAUNCH_ACCEL_MPS2` where
    that is below it). A start at rest with a goal 40 m away in 8 s needs 6.2 m/s, not
    only the trims near 0 m/s."""
    lo, hi = v0, v0
    if "speed" in target:
        lo, hi = min(lo, target["speed"][0]), max(hi, target["speed"][1])
    if goal_centre is not None and "time" in target:
        distance = float(np.hypot(goal_centre[0] - start[0], goal_centre[1] - start[1]))
        for t in target["time"]:
            if t > 0:
                v = _cruise_speed(v0, distance, t)
                lo, hi = min(lo, v), max(hi, v)
    return lo, hi


def _leader_speed(scen, net, chain: list[int], start, v0: float, k0: int, dt: float,
                  target: dict) -> tuple[float, int] | None:
    """The slowest speed [m/s] (and its obstacle's id) that a dynamic obstacle ahead of the
    start on the road ahead drives at from the initial time until the goal's time window
    closes (its whole trajectory for a goal without time): in traffic the ego may have to
    follow it that slowly, so the trims down to it are needed. None without such an
    obstacle. The road ahead: the lanelets of ``chain`` and those reached from the start's
    lanelet by successors and same-direction neighbours; an obstacle is on it if it is on
    one of them at the initial time, in front of the start's heading and no farther than
    the start speed ``v0`` [m/s] (at least 1 m/s) covers by the goal's time (any distance
    without one)."""
    lanes = set(chain) | _lanes_ahead(net, chain[0])
    heading = np.array([math.cos(start[2]), math.sin(start[2])])
    k_end = k0 + round(target["time"][1] / dt) if "time" in target else math.inf
    reach = max(v0, 1.0) * target["time"][1] if "time" in target else math.inf
    best: tuple[float, int] | None = None
    for o in scen.dynamic_obstacles:
        prediction = getattr(o, "prediction", None)
        states = [o.initial_state, *getattr(getattr(prediction, "trajectory", None),
                                            "state_list", [])]
        now = [s for s in states if int(s.time_step) >= k0]
        # exact states only (an uncertain position is a shape, a speed an interval)
        if not now or not isinstance(now[0].position, np.ndarray):
            continue
        position = np.asarray(now[0].position, float)
        if not 0 < float((position - np.asarray(start[:2])) @ heading) <= reach:
            continue
        found = net.find_lanelet_by_position([position])[0]
        if not lanes.intersection(int(i) for i in found):
            continue
        speeds = [abs(float(s.velocity)) for s in now if int(s.time_step) <= k_end
                  and isinstance(getattr(s, "velocity", None), int | float)]
        if speeds and (best is None or min(speeds) < best[0]):
            best = (min(speeds), int(o.obstacle_id))
    return best


def _lanes_ahead(net, start: int, limit: int = 200) -> set[int]:
    """The lanelets reached from ``start`` by successors and same-direction left and right
    neighbours (at most ``limit``): the road ahead of the start, every lane of it."""
    seen, queue = {start}, [start]
    while queue and len(seen) < limit:
        lanelet = net.find_lanelet_by_id(queue.pop())
        nearby = [*lanelet.successor,
                  *([lanelet.adj_left] if lanelet.adj_left and lanelet.adj_left_same_direction
                    else []),
                  *([lanelet.adj_right] if lanelet.adj_right
                    and lanelet.adj_right_same_direction else [])]
        for n in nearby:
            if n not in seen:
                seen.add(n)
                queue.append(n)
    return seen


def _cruise_speed(v0: float, distance: float, duration: float) -> float:
    """The speed v [m/s] of accelerating from ``v0`` at :data:`LAUNCH_ACCEL_MPS2` to v, then
    cruising, that covers ``distance`` [m] in ``duration`` [s]: the mean speed where ``v0``
    is already above it (a slower car slows down); where that acceleration is too gentle,
    the end speed of a constant acceleration over the whole time, 2·mean − v0."""
    mean = distance / duration
    if v0 >= mean:
        return mean
    a = LAUNCH_ACCEL_MPS2
    # d = v·t − (v − v0)²/(2a)  ⇔  v² − 2(v0 + a·t)·v + v0² + 2a·d = 0, the smaller root
    b = v0 + a * duration
    disc = b * b - v0 * v0 - 2 * a * distance
    return b - math.sqrt(disc) if disc >= 0 else 2 * mean - v0


def _target(path: Path, problem, dt: float, k0: int, bounds) -> tuple[dict, Any]:
    """The mplib target of the planning problem's goal, and the goal's centre (or None): one
    goal state as the target itself; several as its ``alternatives``, inside the box that
    holds them all, the centre the first one's that has a position."""
    states = [_goal_state(path, goal, dt, k0, bounds) for goal in problem.goal.state_list]
    if len(states) == 1:
        return states[0]
    alternatives = [state for state, _ in states]
    box = {k: _rounded([min(a[k][0] for a in alternatives), max(a[k][1] for a in alternatives)])
           for k in ("x", "y")}
    centre = next((c for _, c in states if c is not None), None)
    return {**box, "alternatives": alternatives}, centre


def _goal_state(path: Path, goal, dt: float, k0: int, bounds) -> tuple[dict, Any]:
    """The mplib goal state of one CommonRoad goal state, and its centre (or None)."""
    given = [a for a in goal.attributes if getattr(goal, a, None) is not None]
    unsupported = [a for a in given if a not in SUPPORTED_GOAL]
    if unsupported:
        raise CommonRoadError(f"{path}: goal type not supported: {', '.join(unsupported)} "
                              f"(mplib converts {', '.join(SUPPORTED_GOAL)})")
    target: dict[str, Any] = {}
    centre = None
    if "position" in given:
        polygons = _shape_polygons(goal.position, f"{path}: goal position")
        allv = np.concatenate(polygons)
        lo, hi = allv.min(axis=0), allv.max(axis=0)
        target["x"], target["y"] = _rounded([lo[0], hi[0]]), _rounded([lo[1], hi[1]])
        target["polygons"] = [_ring(poly) for poly in polygons]
        centre = 0.5 * (lo + hi)
    else:  # anywhere on the road
        target["x"], target["y"] = _rounded(bounds[0::2]), _rounded(bounds[1::2])
    if "orientation" in given:
        lo, hi = float(goal.orientation.start), float(goal.orientation.end)
        if hi - lo < 2 * np.pi - 1e-9:
            if not lo < hi:
                raise CommonRoadError(f"{path}: goal orientation interval [{lo}, {hi}] is "
                                      "empty or a single angle; mplib needs lo < hi")
            target["psi"] = _rounded([lo, hi], 6)
    if "time_step" in given:
        ts = goal.time_step
        target["time"] = _rounded([max(0.0, (ts.start - k0) * dt), (ts.end - k0) * dt], 6)
    if "velocity" in given:
        target["speed"] = _rounded([max(0.0, goal.velocity.start), goal.velocity.end], 6)
    return target, centre


def _obstacles(path: Path, scen, k0: int, dt: float, notes: list[str]) -> list[dict]:
    """Static obstacles as polygons and circles; dynamic ones with their trajectories."""
    items: list[dict] = []
    for o in scen.static_obstacles:
        shape = o.occupancy_at_time(o.initial_state.time_step).shape
        items += [_shape_item(p) for p in _shape_polygons(shape, f"{path}: obstacle "
                                                                f"{o.obstacle_id}")]
    skipped = uncertain = still = sets = 0
    for o in scen.dynamic_obstacles:
        prediction = o.prediction
        kind = type(prediction).__name__
        if kind == "SetBasedPrediction":
            discs = _occupancy_discs(path, o, k0, dt)
            items += discs
            sets += bool(discs)
            skipped += not discs
            continue
        if prediction is not None and kind != "TrajectoryPrediction":
            raise CommonRoadError(f"{path}: dynamic obstacle {o.obstacle_id}: prediction "
                                  f"{kind} is not supported (a trajectory or a set-based "
                                  "occupancy is)")
        # without a prediction CommonRoad gives it an occupancy at its initial time only
        still += prediction is None
        states = [o.initial_state, *(prediction.trajectory.state_list if prediction else [])]
        states = [s for s in states if s.time_step >= k0]
        if not states:
            skipped += 1
            continue
        steps = [int(s.time_step) for s in states]
        if steps != list(range(steps[0], steps[0] + len(steps))):
            raise CommonRoadError(f"{path}: dynamic obstacle {o.obstacle_id}: its trajectory "
                                  "skips time steps")
        poses = [_pose(s) for s in states]
        if any(not isinstance(s.position, np.ndarray) or not isinstance(
                s.orientation, int | float) for s in states):
            uncertain += 1
        for poly in _shape_polygons(o.obstacle_shape, f"{path}: obstacle {o.obstacle_id}"):
            item = _shape_item(poly)
            item["trajectory"] = {"t0": round((steps[0] - k0) * dt, 6), "dt": dt,
                                  "poses": poses}
            items.append(item)
    if uncertain:
        notes.append(f"{uncertain} dynamic obstacle(s) with uncertain states (a position "
                     "shape, an orientation interval) taken at the shape's centre and the "
                     "interval's middle")
    if skipped:
        notes.append(f"{skipped} dynamic obstacle(s) gone before the initial time left out")
    if still:
        notes.append(f"{still} dynamic obstacle(s) without a prediction: present at their "
                     "initial time step only, as CommonRoad's occupancy has them")
    if sets:
        notes.append(f"{sets} dynamic obstacle(s) with a set-based prediction: each as moving "
                     f"discs over {SET_SPAN_STEPS} time steps apiece that cover its occupancy at "
                     "every step")
    others = len(scen.obstacles) - len(scen.static_obstacles) - len(scen.dynamic_obstacles)
    if others:
        notes.append(f"{others} environment or phantom obstacle(s) left out")
    return items


SET_SPAN_STEPS = 5
"""Time steps each moving disc of a set-based prediction spans (see :func:`_occupancy_discs`):
its radius is its span's largest, so an occupancy that grows over time is not taken at its
largest from the start."""


def _occupancy_discs(path: Path, o, k0: int, dt: float) -> list[dict]:
    """A dynamic obstacle with a set-based prediction (an occupancy shape per time step) as
    moving discs: at each step from ``k0`` the centre of the occupancy's bounding box; the
    steps cut into spans of :data:`SET_SPAN_STEPS` that share their end steps, each a disc
    whose radius is the farthest vertex from its step's centre over the span, so that at
    every step some disc covers the occupancy (a circle's inscribed 32-gon has its vertices
    on the circle). Conservative: the car keeps clear of all of the set. Empty when it is
    gone before ``k0``."""
    where = f"{path}: obstacle {o.obstacle_id}"
    steps = sorted({int(occ.time_step) for occ in o.prediction.occupancy_set}
                   | {int(o.initial_state.time_step)})
    steps = [k for k in steps if k >= k0]
    if not steps:
        return []
    if steps != list(range(steps[0], steps[0] + len(steps))):
        raise CommonRoadError(f"{where}: its set-based prediction skips time steps")
    centres, reach = [], []
    for k in steps:
        points = np.concatenate(_shape_polygons(o.occupancy_at_time(k).shape, where))
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        reach.append(float(np.max(np.hypot(*(points - centre).T))))
        centres.append([float(centre[0]), float(centre[1]), 0.0])
    discs = []
    for lo in range(0, max(len(steps) - 1, 1), SET_SPAN_STEPS):
        hi = min(lo + SET_SPAN_STEPS, len(steps) - 1)
        discs.append({"kind": "circle", "center": [0.0, 0.0], "radius": max(reach[lo:hi + 1]),
                      "trajectory": {"t0": round((steps[lo] - k0) * dt, 6), "dt": dt,
                                     "poses": centres[lo:hi + 1]}})
    return discs


def _pose(state) -> list[float]:
    """[X, Y, ψ] of an obstacle state; an uncertain position (a shape) at its centre, an
    orientation interval at its middle."""
    position, orientation = state.position, state.orientation
    if not isinstance(position, np.ndarray):
        position = np.asarray(position.center, dtype=float)
    if not isinstance(orientation, int | float):
        orientation = 0.5 * (float(orientation.start) + float(orientation.end))
    return [*_rounded(position), round(float(orientation), 6)]


def _shape_item(polygon: np.ndarray) -> dict:
    return {"kind": "polygon", "vertices": _ring(polygon)}


PSI_STEP_DEG = 10.0
"""Heading step of an imported scenario's DP grid [deg]."""


REACH_MARGIN_M = 10.0
"""Added to the distance a timed goal lets the car drive, for the DP grid [m] (see
:func:`_reach`): J near the grid's edge comes from paths that may leave and come back."""


def _reach(target: dict, fastest: float | None, length: float) -> float | None:
    """How far [m] from the start a plan can drive before the goal's time window closes: the
    window's end × the top speed of the trims the DP plans with, plus half the car's length
    and :data:`REACH_MARGIN_M`; None where a goal state has no time or the speed is unknown
    (no library)."""
    states = target.get("alternatives") or [target]
    if fastest is None or any("time" not in g for g in states):
        return None
    return max(g["time"][1] for g in states) * fastest + length / 2 + REACH_MARGIN_M


@dataclass(frozen=True)
class WorkEstimate:
    """What solve-dp will do on an imported scenario's grid, estimated before any raster
    (:func:`work_estimate`): every node on the road the footprint can reach is a column;
    every heading of it a free cell (an upper bound); each free cell outside the target
    places every planned action."""

    step_m: float
    """Position step of the grid [m]."""
    columns: int
    """(X, Y) nodes on the road the footprint can reach (the DP's indexed columns)."""
    free_cells: int
    """(X, Y, ψ) cells: every heading of each column."""
    placements: int
    """Free cells outside the target × the actions summed over the planned trims (× 2
    with pop-up obstacles: a second value function without them)."""
    memory_bytes: int
    """:func:`~mplib.planning.dp.memory_estimate` of the grid [bytes]."""
    seconds: float
    """``placements`` × :data:`SECONDS_PER_PLACEMENT` [s]."""


def work_estimate(road_area_m2: float, start_area_m2: float, step_m: float, n_psi: int,
                  n_trims: int, n_actions: int, solves: int = 1,
                  box_m: tuple[float, float] = (0.0, 0.0)) -> WorkEstimate:
    """The :class:`WorkEstimate` of a grid of position step ``step_m`` [m] and ``n_psi``
    headings over ``road_area_m2`` [m²] of road the footprint can reach, of which
    ``start_area_m2`` [m²] lies outside the target, with ``n_trims`` trims whose actions sum
    to ``n_actions``; ``solves`` value functions (2 with pop-up obstacles); ``box_m`` the
    grid box's width and height [m] (its column map). The bytes are
    :func:`mplib.planning.dp.memory_estimate`'s (one definition of the DP's memory)."""
    from mplib.planning.dp import memory_estimate

    columns = math.ceil(road_area_m2 / step_m**2)
    starts = math.ceil(start_area_m2 / step_m**2) * n_psi
    placements = solves * starts * n_actions
    nodes = math.prod(math.ceil(side / step_m - 1e-9) + 1 for side in box_m)
    memory = memory_estimate((n_trims, columns, n_psi), n_actions, starts, nodes)
    return WorkEstimate(step_m, columns, columns * n_psi, placements, memory,
                        placements * SECONDS_PER_PLACEMENT)


def _target_area(target: dict, road) -> float:
    """Area [m²] of ``road`` (shapely) whose cells are target cells, heading-weighted: per
    goal state its region (its polygons, else its box) on the road, times the share of
    headings its orientation interval holds (all without one), summed over the states (at
    most the road's area)."""
    from shapely.geometry import Polygon as ShapelyPolygon
    from shapely.geometry import box

    area = 0.0
    for state in target.get("alternatives") or [target]:
        polygons = state.get("polygons")
        shapes = ([ShapelyPolygon(p).buffer(0) for p in polygons] if polygons
                  else [box(state["x"][0], state["y"][0], state["x"][1], state["y"][1])])
        share = 1.0 if "psi" not in state else (state["psi"][1] - state["psi"][0]) / (2 * math.pi)
        area += sum(road.intersection(shape).area for shape in shapes) * min(share, 1.0)
    return min(area, road.area)


def _grid(start, target: dict, bounds, reach: float | None, notes: list[str]) -> dict:
    """The DP grid: the box around the start and the target box, with a margin, within the
    road's bounds and (a timed goal) within ``reach`` [m] of the start (:func:`_reach`: no
    plan arrives in time from further); 1 m and 10°, with a heading node along the start's
    heading (an urban lane leaves the footprint too little room to drive 5° off it); a goal
    region is often only a few steps wide (a 2 × 2.5 m polygon, ±5°), so the DP's target
    states are the cells that meet it (``target: cell``)."""
    lo_x = max(bounds[0], min(start[0], target["x"][0]) - GRID_MARGIN_M)
    hi_x = min(bounds[2], max(start[0], target["x"][1]) + GRID_MARGIN_M)
    lo_y = max(bounds[1], min(start[1], target["y"][0]) - GRID_MARGIN_M)
    hi_y = min(bounds[3], max(start[1], target["y"][1]) + GRID_MARGIN_M)
    box = (lo_x, lo_y, hi_x, hi_y)
    if reach is not None:
        near = (max(lo_x, start[0] - reach), max(lo_y, start[1] - reach),
                min(hi_x, start[0] + reach), min(hi_y, start[1] + reach))
        # kept only where the target box still lies on it (else the goal is out of reach
        # and the planner says so)
        if (near[0] <= target["x"][1] and target["x"][0] <= near[2]
                and near[1] <= target["y"][1] and target["y"][0] <= near[3]) and near != box:
            notes.append(f"the DP grid ends {reach:.0f} m from the start: no plan drives "
                         "further before the goal's time window closes")
            box = near
    lo_x, lo_y, hi_x, hi_y = box
    return {"x": [math.floor(lo_x), math.ceil(hi_x), 1.0],
            "y": [math.floor(lo_y), math.ceil(hi_y), 1.0], "psi_step_deg": PSI_STEP_DEG,
            "psi_offset_deg": round(math.degrees(start[2]) % PSI_STEP_DEG, 3),
            "target": "cell"}


def _grid_within_budget(imported: dict, scenario, target: dict, lib, road, half_width: float,
                        budget_s: float, notes: list[str]) -> tuple[dict, WorkEstimate]:
    """The ``imported`` grid (``scenario``'s) and its estimate: the grid as it is where
    :func:`work_estimate` of it is within ``budget_s`` [s] and :data:`DP_MEMORY_BUDGET_MIB`
    (or ``budget_s`` is ∞), else the same box at the first position step of
    :data:`GRID_STEPS_M` within both (the coarsest if none is), with a note. The road the
    estimate counts is the part of ``road`` (shapely) inside the grid's box that the
    footprint's centre can reach: the road shrunk by ``half_width`` [m] (the declared car's)
    or by what a covering circle needs, whichever is more; less the ``target``'s part
    (:func:`_target_area`)."""
    from shapely.geometry import box

    from mplib.planning.actions import build_actions
    from mplib.planning.problem import RASTER_MARGIN_M, is_static

    grid = scenario.grid
    (x0, x1, _), (y0, y1, _) = grid.x, grid.y
    fp = scenario.build_footprint(float(lib.vehicle["length_m"]), float(lib.vehicle["width_m"]))
    # a footprint on the road has its centre at least half the body's width from the edge,
    # and a circle at |o| from it with the clearance ρ (see mplib.planning.dp.drivable_area)
    inset = max(half_width, fp.radius + RASTER_MARGIN_M - float(np.abs(fp.offsets).min()))
    reached = road.buffer(-inset).intersection(box(x0, y0, x1, y1))
    area = reached.area
    start_area = area - _target_area(target, reached)
    world = scenario.world
    actions = build_actions(lib, scenario.primitives.allowed, grid.coast_times,
                            scenario.clothoid.resolved_offsets(world.road),
                            scenario.clothoid.lengths)
    solves = 1 if all(is_static(o) for o in world.obstacles.items) else 2
    n_psi = round(360.0 / grid.psi_step_deg)
    memory = DP_MEMORY_BUDGET_MIB * 2**20

    def estimate(step: float) -> WorkEstimate:
        return work_estimate(area, start_area, step, n_psi, len(actions),
                             sum(len(a) for a in actions.values()), solves, (x1 - x0, y1 - y0))

    full = estimate(GRID_STEPS_M[0])
    chosen = full if math.isinf(budget_s) else next(
        (e for e in map(estimate, GRID_STEPS_M)
         if e.seconds <= budget_s and e.memory_bytes <= memory), estimate(GRID_STEPS_M[-1]))
    if chosen.step_m == full.step_m:
        return imported, full
    step = chosen.step_m
    notes.append(
        f"the DP grid's position step is {step:g} m, not {full.step_m:g} m: solve-dp is "
        f"estimated at {full.seconds:.0f} s and {full.memory_bytes / 2**20:,.0f} MiB on the "
        f"{full.step_m:g} m grid ({full.placements:,} placements), over the budget of "
        f"{budget_s:g} s (--dp-budget-s) and {DP_MEMORY_BUDGET_MIB:g} MiB; "
        f"{chosen.seconds:.0f} s and {chosen.memory_bytes / 2**20:,.0f} MiB at {step:g} m")
    return {**imported, "x": [x0, x0 + step * math.ceil((x1 - x0) / step - 1e-9), step],
            "y": [y0, y0 + step * math.ceil((y1 - y0) / step - 1e-9), step]}, chosen


def _sim(duration: float, dt: float) -> dict[str, float]:
    """``sim``: replanning at the scenario's time step ``dt`` [s] (rounded up to whole
    control periods), for a simulated time ``duration`` [s] of whole replanning periods."""
    from mplib.sim.settings import SimConfig

    control_dt = SimConfig().control_dt
    replan = control_dt * max(1, math.ceil(dt / control_dt - 1e-9))
    return {"duration": round(max(replan, math.ceil(duration / replan - 1e-9) * replan), 9),
            "replan_dt": round(replan, 9)}


def _check_library(path: Path, mu: float, v0: float, goal_speed, needed,
                   notes: list[str]) -> tuple[str, list[str] | None, str, str | None, float, Any]:
    """Refuse a library of another μ (a family: with no member for μ) or without trims near
    the speeds needed; the straight trim nearest the initial speed, the maneuvers the DP
    may use (:func:`planned_maneuvers`; None: all), the vehicle the scenario names
    (:func:`_library_vehicle`), the braking recovery's trim for a library without the
    default ``straight_slow`` (a built family: its slowest straight trim that moves, else
    None), the top speed ‖(ẋ, ẏ)‖ of the trims the DP plans with [m/s] and the library
    (its member for ``mu``)."""
    from mplib.library import read_library
    from mplib.library.index import family_member

    member, member_note = family_member(path, mu)
    lib = read_library(member, value_functions=())
    shown = str(path)  # the library as the messages name it
    if member_note is not None:
        notes.append(member_note)
        shown = f"{path} (member {member.name})"
    elif abs(lib.mu - mu) > 1e-9:
        raise CommonRoadError(f"{shown}: the library is built for mu = {lib.mu:g}, the scenario "
                              f"has mu = {mu:g} (use --mu {lib.mu:g} or another library)")
    from mplib.planning.entry import SPEED_MATCH_MPS, straight_speeds

    if not lib.trims:
        raise CommonRoadError(f"{shown}: the library has no trims")
    straight = straight_speeds(lib, list(lib.trims))
    if not straight:
        raise CommonRoadError(f"{shown}: the library has no straight trim (ẏ = ψ̇ = 0) to start in")
    speeds = [float(np.hypot(*t.body_state[:2])) for t in lib.trims.values()]
    lo, hi = min(straight.values()), max(straight.values())
    tol, eps = SPEED_TOLERANCE, SPEED_MATCH_MPS
    near = lo - eps <= v0 <= hi + eps and (goal_speed is None or (
        goal_speed[0] <= max(speeds) + tol and goal_speed[1] >= min(speeds) - tol))
    if not near:
        goal = "" if goal_speed is None else (f", goal {goal_speed[0]:.1f}-{goal_speed[1]:.1f}"
                                              " m/s")
        raise CommonRoadError(
            f"{shown}: no trims near the speeds the scenario needs: needed {needed[0]:.1f}-"
            f"{needed[1]:.1f} m/s (initial state {v0:.2f} m/s{goal}), the library's straight "
            f"trims span {lo:.1f}-{hi:.1f} m/s (the initial speed must lie in that range, the "
            f"goal's within ±{tol:g} m/s of the trims); a library built for these speeds is "
            "needed")
    allow = planned_maneuvers(lib, needed, notes)
    from mplib.families.spec import REST_SPEED_MPS
    from mplib.sim.settings import SimConfig

    moving = {n: v for n, v in straight.items() if v > REST_SPEED_MPS}
    brake = (None if SimConfig().brake_to_trim in lib.trims or not moving
             else min(moving, key=moving.__getitem__))
    fastest = max(float(np.hypot(*lib.trims[q].body_state[:2]))
                  for q in planned_trims(lib, needed)[0])
    return (min(straight, key=lambda n: abs(straight[n] - v0)), allow, _library_vehicle(lib),
            brake, fastest, lib)


def _library_vehicle(lib) -> str:
    """The shipped vehicle the library was built for (its vehicle hash), so that the
    imported scenario plans on the library as it is; ``paper_car`` if no shipped vehicle
    is (then solve-dp names both cars and how to run the scenario on the library)."""
    from mplib.resources import shipped
    from mplib.vehicle.params import load_vehicle

    for name, file in shipped("vehicle").items():
        if load_vehicle(file).hash == lib.vehicle_hash:
            return name
    return "paper_car"


def planned_maneuvers(lib, needed: tuple[float, float], notes: list[str]) -> list[str] | None:
    """The maneuvers (and the clothoid lane change) among the trims the scenario needs, or
    None where that is all of them.

    The straight trims whose speed lies in ``needed`` [m/s] (the initial speed and the
    goal's interval) and the nearest one below and above it (so an entry stage brackets the
    start speed, and the band's edges are reachable); every other trim goes with the
    straight trim nearest its speed ‖(ẋ, ẏ)‖ (turns and drifts at that speed). A general
    family's DP then holds a few speeds, not all of them."""
    from mplib.planning.actions import CLOTHOID_NAME

    trims, lo, hi = planned_trims(lib, needed)
    if len(trims) == len(lib.trims):
        return None
    allow = [n for n, m in lib.maneuvers.items() if m.from_trim in trims and m.to_trim in trims]
    notes.append(f"the DP plans with {len(trims)} of the library's {len(lib.trims)} trims "
                 f"(straight {lo:g}-{hi:g} m/s: the speeds needed and a neighbour on each "
                 f"side, with their turns): {len(allow)} of {len(lib.maneuvers)} maneuvers")
    return [*allow, CLOTHOID_NAME]


def planned_trims(lib, needed: tuple[float, float]) -> tuple[list[str], float, float]:
    """The trims the DP plans with for the speeds ``needed`` [m/s] (see
    :func:`planned_maneuvers`), and the lowest and highest speed of their straight trims."""
    from mplib.planning.entry import straight_speeds

    straight = straight_speeds(lib, list(lib.trims))
    below = [v for v in straight.values() if v < needed[0]]
    above = [v for v in straight.values() if v > needed[1]]
    lo = max(below) if below else needed[0]
    hi = min(above) if above else needed[1]
    kept_speeds = {q for q, v in straight.items() if lo - 1e-9 <= v <= hi + 1e-9}

    def kept(q: str) -> bool:
        speed = float(np.hypot(*lib.trims[q].body_state[:2]))
        return min(straight, key=lambda n: abs(straight[n] - speed)) in kept_speeds

    return [q for q in lib.trims if kept(q)], lo, hi


def _validate(path: Path, mapping: dict):
    """The mapping as ``load_scenario`` would check it (minus files), else a refusal; the
    :class:`~mplib.scenario.schema.Scenario` it makes."""
    from mplib.config import from_mapping
    from mplib.errors import ConfigError
    from mplib.scenario.schema import Scenario

    try:
        scenario = from_mapping(Scenario, mapping, f"{path}: imported scenario:")
    except ConfigError as exc:
        raise CommonRoadError(str(exc)) from None
    if not scenario.world.road.inside(scenario.start.pose[:2]):
        raise CommonRoadError(f"{path}: the initial state lies outside the drivable area")
    return scenario
