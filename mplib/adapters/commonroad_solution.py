"""CommonRoad solution files: a trajectory of mplib's (a plan's, or a closed-loop run's
executed one) written with commonroad-io's solution writer, and any solution checked with
commonroad-drivability-checker (docs/commonroad.md).

Needs the optional extra ``mplib-agile[commonroad]``.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplib.adapters.commonroad import (
    CommonRoadError,
    checked_xml,
    drivable_area,
    read_commonroad,
    shapely_shape,
)
from mplib.errors import clip

VEHICLE_MODEL = "ST"
"""The declared CommonRoad vehicle model: single track, whose state (CoG position, steer,
speed, heading, yaw rate, sideslip) holds what an mplib plan has, drift included."""

VEHICLE_TYPE = "BMW_320i"
"""The declared CommonRoad vehicle type: the passenger car nearest the paper's car."""

COST_FUNCTION = "JB1"
"""A cost function the solution must name; mplib's own costs are not CommonRoad's."""


def solution_text(parts: Sequence[tuple[dict[str, np.ndarray], Any]], *,
                  computation_time: float | None = None) -> str:
    """The CommonRoad solution XML of trajectories sampled at the scenario's time step, one
    per planning problem of one scenario (commonroad-io's ``Solution`` holds a list of
    ``PlanningProblemSolution``).

    Parameters
    ----------
    parts : sequence of (dict, SourceConfig)
        Per planning problem, in the order to write them: the trajectory, samples every
        dt = ``source.time_step`` from time step 0: ``t`` [s], ``X``, ``Y`` [m], ``psi``
        [rad], ``vx``, ``vy`` [m/s], ``yaw_rate`` [rad/s], ``front_steer`` [rad] — a
        plan's ``Plan.reference(dt)``, or a run's executed states
        (``SimResult.sampled(dt)``); and the imported scenario's ``source`` (the benchmark
        id, the same for every part, the planning problem and the time step).
    computation_time : float, optional
        Time spent computing the solution [s].

    Raises
    ------
    CommonRoadError
        No part, parts of different scenarios or of one planning problem twice, or a
        trajectory of fewer than two time steps.
    """
    from commonroad.common.solution import (
        CommonRoadSolutionWriter,
        CostFunction,
        PlanningProblemSolution,
        Solution,
        VehicleModel,
        VehicleType,
    )
    from commonroad.scenario.scenario import ScenarioID
    from commonroad.scenario.state import STState
    from commonroad.scenario.trajectory import Trajectory

    if not parts:
        raise CommonRoadError("no trajectory to write")
    if len({source.benchmark_id for _, source in parts}) > 1:
        raise CommonRoadError("one solution file holds the planning problems of one scenario")
    ids = [source.planning_problem for _, source in parts]
    if len(set(ids)) < len(ids):
        raise CommonRoadError(f"planning problems {ids}: one of them twice")
    solved = []
    for trajectory, source in parts:
        if not trajectory or len(trajectory["t"]) < 2:
            raise CommonRoadError(
                f"planning problem {source.planning_problem}: the trajectory has fewer than "
                "two time steps (a plan whose start is already in the target set, or a run "
                "shorter than one time step); a CommonRoad solution is a trajectory")
        psi = np.unwrap(trajectory["psi"])
        states = []
        for k, (x, y, p, vx, vy, r, d) in enumerate(zip(
                trajectory["X"], trajectory["Y"], psi, trajectory["vx"], trajectory["vy"],
                trajectory["yaw_rate"], trajectory["front_steer"], strict=True)):
            speed, beta = st_speed(float(vx), float(vy))
            states.append(STState(time_step=k, position=np.array([x, y]),
                                  steering_angle=float(d), velocity=speed,
                                  orientation=float(p), yaw_rate=float(r), slip_angle=beta))
        solved.append(PlanningProblemSolution(
            source.planning_problem, VehicleModel[VEHICLE_MODEL], VehicleType[VEHICLE_TYPE],
            CostFunction[COST_FUNCTION], Trajectory(0, states)))
    solution = Solution(ScenarioID.from_benchmark_id(parts[0][1].benchmark_id, "2020a"),
                        solved, computation_time=computation_time)
    return CommonRoadSolutionWriter(solution).dump()


def combined_solution_text(paths: Sequence[str | os.PathLike[str]]) -> str:
    """One CommonRoad solution XML holding every planning-problem solution of ``paths``
    (solution files of one scenario, each read by commonroad-io), in their order; its
    computation time is their sum where each file states one.

    Raises
    ------
    CommonRoadError
        No file, an unreadable one, files of different scenarios or one planning problem
        twice.
    """
    from commonroad.common.solution import CommonRoadSolutionWriter, Solution

    if not paths:
        raise CommonRoadError("no solution file to combine")
    solutions = [read_solution(p) for p in paths]
    if len({str(s.scenario_id) for s in solutions}) > 1:
        raise CommonRoadError("one solution file holds the planning problems of one scenario")
    parts = [pps for s in solutions for pps in s.planning_problem_solutions]
    ids = [pps.planning_problem_id for pps in parts]
    if len(set(ids)) < len(ids):
        raise CommonRoadError(f"planning problems {ids}: one of them twice")
    times = [s.computation_time for s in solutions]
    return CommonRoadSolutionWriter(Solution(
        solutions[0].scenario_id, parts,
        computation_time=None if None in times else sum(times))).dump()


def st_speed(vx: float, vy: float) -> tuple[float, float]:
    """The single-track model's speed v [m/s] and sideslip β [rad] of the body velocity
    (ẋ, ẏ) [m/s]: |β| ≤ π/2, and v < 0 when the car rolls backwards (CommonRoad's ST model
    allows reversing). At rest, a velocity of -1e-17 m/s is v ≈ 0 and β = 0, not β = π, which
    the checker refuses as a start other than the initial state."""
    beta = math.atan2(vy, vx)
    speed = math.hypot(vx, vy)
    if abs(beta) > math.pi / 2:
        return -speed, beta - math.copysign(math.pi, beta)
    return speed, beta


def plan_trajectory(loaded, plan, lib) -> tuple[dict[str, np.ndarray], str | None]:
    """The trajectory of a plan that its CommonRoad solution holds, and a note on its time.

    ``plan.reference(dt)`` at the scenario's time step. A plan that ends between two time
    steps (an entry stage cut mid-maneuver shifts every later time off the grid) is
    continued by :func:`coast_until` in its last trim, from its own end, to the next step:
    the checker tests the goal at time steps only, so the plan's last step short of its end
    is not in the goal. A plan that arrives before the goal's time interval (from a value
    function solved before the interval reached the planner) is continued in its last trim
    until the interval begins. The note says which (None without a goal time).

    Parameters
    ----------
    loaded : mplib.scenario.load.LoadedScenario
        An imported scenario (it has a CommonRoad ``source``).
    plan : mplib.planning.planner.Plan
        A feasible plan.
    lib : mplib.library.Library
        The library it was planned on (its trims).
    """
    source, target = loaded.scenario.source, loaded.scenario.target
    dt = source.time_step
    last = plan.segments[-1].to_trim if plan.segments else plan.start_trim
    end = plan.arrival_time - plan.start_time  # [s] from the plan's start
    coast = {"end_time": end, "end_pose": plan.final_pose, "trim": lib.trims[last], "dt": dt}
    reference = coast_until(plan.reference(dt), until=math.ceil(end / dt - 1e-9) * dt,
                            **coast)
    if target.time is None:
        return reference, None
    window = f"[{target.time[0]:g}, {target.time[1]:g}] s"
    if plan.arrival_time >= target.time[0]:
        return reference, (f"the plan arrives at {plan.arrival_time:.2f} s, inside the goal's "
                           f"time interval {window}; written as planned")
    reference = coast_until(reference, until=target.time[0], **coast)
    return reference, (f"the plan arrives at {plan.arrival_time:.1f} s, before the goal's time "
                       f"interval {window} (its value function does not record it: re-run "
                       f"mplib solve-dp); it is continued in trim {last} until "
                       f"{target.time[0]:g} s")


def coast_until(reference: dict[str, np.ndarray], *, end_time: float, end_pose, trim,
                dt: float, until: float) -> dict[str, np.ndarray]:
    """The plan's samples continued by coasting in its last trim up to time ``until`` [s].

    The plan ends at ``end_time`` [s] (from its start) in pose ``end_pose`` [X, Y, ψ] and
    in ``trim``; ``reference`` holds its samples every ``dt`` [s] up to its end, the last
    at t_k ≤ ``end_time`` ({} for a plan without segments, which ends at 0 in its start
    pose). The samples after t_k, every ``dt`` up to ``until``, are the trim's motion from
    the plan's end, over t − ``end_time``: where the plan ends between two time steps, the
    next one lies that far past its end, not a whole step past t_k (which would drop the
    plan's motion from t_k to its end and put a jump of the speed change times that time
    into the written trajectory). ``trim`` is a library trim record (body state [ẋ, ẏ, ψ̇],
    input [δ_f, σ_r]); the pose integrates exactly: X + iY grows by
    (ẋ + iẏ)·(e^{iψ(t)} − e^{iψ0}) / (iψ̇), ψ(t) = ψ0 + ψ̇·t.
    """
    ref = {k: np.asarray(v, dtype=float) for k, v in reference.items()} if reference else {}
    t_last = float(ref["t"][-1]) if ref else 0.0
    steps = math.floor((until - t_last) / dt + 1e-9)
    if steps <= 0:
        return reference
    vx, vy, r = (float(v) for v in trim.body_state)
    x0, y0, psi0 = (float(v) for v in end_pose)
    if ref:  # the heading continues the samples' (unwrapped) one
        psi0 = float(ref["psi"][-1]) + math.remainder(psi0 - float(ref["psi"][-1]),
                                                      2 * math.pi)
    t = t_last + dt * np.arange(0 if not ref else 1, steps + 1)
    tau = t - end_time
    psi = psi0 + r * tau
    v = complex(vx, vy)
    if abs(r) < 1e-9:
        z = complex(x0, y0) + v * tau * np.exp(1j * psi0)
    else:
        z = complex(x0, y0) + v * (np.exp(1j * psi) - np.exp(1j * psi0)) / (1j * r)
    more = {"t": t, "X": z.real, "Y": z.imag, "psi": psi,
            "vx": np.full(t.size, vx), "vy": np.full(t.size, vy),
            "yaw_rate": np.full(t.size, r), "front_steer": np.full(t.size,
                                                                   float(trim.input[0]))}
    if not ref:
        return more
    return {k: np.concatenate([ref[k], more[k]]) for k in more}


def is_solution_file(path: Path) -> bool:
    """Whether ``path`` looks like a CommonRoad solution file (may be replaced)."""
    try:
        with open(path, "rb") as f:
            return b"<CommonRoadSolution" in f.read(4096)
    except OSError:
        return False


@dataclass
class CheckResult:
    """What commonroad-drivability-checker and the enclosure test found for one planning
    problem's solution."""

    planning_problem: int
    vehicle_model: str
    vehicle_type: str
    states: int
    duration_s: float
    length_m: float
    collision_free: bool
    first_collision_step: int | None
    boundary_free: bool
    """The checker's road-boundary test (obb_rectangles): no footprint touches the edge."""
    enclosed: bool
    """Every footprint lies inside the union of the lanelets (the boundary test misses a
    path wholly beside the road)."""
    steps_outside: list[int]
    goal_reached: bool
    min_clearance_m: float | None
    feasible: bool | None
    """Kinematic feasibility against the declared model and type (the checker's
    ``trajectory_feasibility``)."""
    feasibility_message: str
    check_s: float
    start_error: dict
    """How far the first state lies from the planning problem's initial state:
    ``position_m``, ``orientation_rad``, ``velocity_mps`` and, for a solution whose states
    have them (ST), ``yaw_rate_radps`` and ``slip_angle_rad`` against the declared values
    (read from the XML; 0 where absent). mplib's standard is 1e-6 in each; the checker's
    tolerances are 0.1 and 2 m/s, and it does not test the last two."""
    valid_solution: bool | None = None
    """The drivability checker's own overall verdict on the whole solution file
    (``commonroad_dc.feasibility.solution_checker.valid_solution``: every planning problem
    solved, goals, start states, collisions, road boundary, kinematic feasibility)."""
    valid_solution_message: str = ""
    notes: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Verified: every part passes — collision-free, on the road (both tests), at the
        goal, kinematically feasible, and the checker's ``valid_solution``."""
        return bool(self.collision_free and self.boundary_free and self.enclosed
                    and self.goal_reached and self.feasible and self.valid_solution)

    def to_json(self) -> dict:
        d = dict(self.__dict__)
        d["passed"] = self.passed
        return d


def read_solution(path: str | os.PathLike[str]) -> Any:
    """A CommonRoad solution file, read by commonroad-io after the defusedxml check."""
    from commonroad.common.solution import CommonRoadSolutionReader

    path = Path(path)
    data = checked_xml(path, "CommonRoadSolution", "a CommonRoad solution")
    try:
        return CommonRoadSolutionReader.fromstring(data.decode("utf-8"))
    except Exception as exc:  # the reader lets anything escape
        raise CommonRoadError(f"{path}: commonroad-io cannot read the solution "
                              f"({type(exc).__name__}: {clip(str(exc), 200)})") from None


def check_solution(scenario_path: str | os.PathLike[str],
                   solution_path: str | os.PathLike[str]) -> list[CheckResult]:
    """Check every planning-problem solution of a solution file against its scenario.

    Raises
    ------
    CommonRoadError
        On unreadable files, a solution for another scenario or an unknown planning problem,
        a solution with no trajectory, or a state that is not finite.
    """
    cr = read_commonroad(scenario_path)
    solution = read_solution(solution_path)
    if str(solution.scenario_id) != str(cr.scenario.scenario_id):
        raise CommonRoadError(f"{solution_path}: a solution for {solution.scenario_id}, not for "
                              f"{cr.scenario.scenario_id}")
    problems = cr.planning_problems.planning_problem_dict
    if not solution.planning_problem_solutions:
        raise CommonRoadError(f"{solution_path}: holds no trajectory; nothing to check")
    for pps in solution.planning_problem_solutions:
        if pps.planning_problem_id not in problems:
            raise CommonRoadError(f"{solution_path}: no planning problem "
                                  f"{pps.planning_problem_id} in {cr.path}")
        _check_states(Path(solution_path), pps)
    results = [_check_one(cr, problems[pps.planning_problem_id], pps)
               for pps in solution.planning_problem_solutions]
    valid, message = _valid_solution(cr, solution, all(r.boundary_free for r in results))
    for r in results:
        r.valid_solution, r.valid_solution_message = valid, message
    return results


def _check_states(path: Path, pps) -> None:
    """Refuse a state value that is not finite (shapely and the checker fail on it with no
    useful message). A trajectory with no states commonroad-io's reader already refuses."""
    for state in pps.trajectory.state_list:
        for name in state.used_attributes:
            value = getattr(state, name)
            if isinstance(value, int | float | np.ndarray) and not np.isfinite(
                    np.asarray(value, dtype=float)).all():
                raise CommonRoadError(
                    f"{path}: planning problem {pps.planning_problem_id}: time step "
                    f"{state.time_step}: {name} is not finite ({value})")


def _valid_solution(cr, solution, boundary_free: bool) -> tuple[bool, str]:
    """The checker's ``valid_solution`` on the whole solution, and its message where it
    fails (it raises on the first failing test). Its road-boundary test triangulates the
    road with the non-free ``triangle`` package; without it, the checker's other tests of
    ``valid_solution`` are run one by one, in its order, and the road boundary is
    ``boundary_free`` (our obb_rectangles test of every planning problem), as the message
    says."""
    from commonroad_dc.feasibility import solution_checker as sc

    problems = cr.planning_problems
    try:
        import triangle  # noqa: F401  (what valid_solution's boundary test needs)
    except ImportError:
        try:
            valid = (sc.solved_all_problems(problems, solution)
                     and sc.goal_reached(cr.scenario, problems, solution)
                     and sc.starts_at_correct_state(solution, problems)
                     and not sc.obstacle_collision(cr.scenario, problems, solution)
                     and not sc.ego_collision(cr.scenario, problems, solution)
                     and all(r[0] for r in sc.solution_feasible(
                         solution, cr.scenario.dt, problems).values()))
        except Exception as exc:  # SolutionCheckerException, or what its parts let escape
            return False, _failure(exc)
        why = ("" if boundary_free else "; the road boundary (obb_rectangles) is touched")
        return bool(valid and boundary_free), (
            "valid_solution's tests with the road boundary by obb_rectangles (the package "
            f"triangle its own boundary test needs is not installed){why}")
    try:
        valid, _ = sc.valid_solution(cr.scenario, problems, solution)
    except Exception as exc:
        return False, _failure(exc)
    return bool(valid), "" if valid else "a planning problem's solution is not feasible"


def _failure(exc: Exception) -> str:
    text = " ".join(str(exc).split()) or repr(exc.__cause__)
    return f"{type(exc).__name__}: {clip(text, 200)}"


def _check_one(cr, problem, pps) -> CheckResult:
    from commonroad.geometry.shape import Rectangle
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad_dc.boundary.boundary import create_road_boundary_obstacle
    from commonroad_dc.collision.collision_detection.pycrcc_collision_dispatch import (
        create_collision_checker,
        create_collision_object,
    )
    from commonroad_dc.feasibility.feasibility_checker import trajectory_feasibility
    from commonroad_dc.feasibility.vehicle_dynamics import VehicleDynamics
    from shapely.geometry import Polygon as ShapelyPolygon

    t0 = time.perf_counter()
    notes: list[str] = []
    traj, dt = pps.trajectory, float(cr.scenario.dt)
    dynamics = VehicleDynamics.from_model(pps.vehicle_model, pps.vehicle_type)
    length, width = float(dynamics.parameters.l), float(dynamics.parameters.w)
    if pps.vehicle_model.name == "KS":
        notes.append("KS: the footprint is centred on each state's position, as the "
                     "checker's collision check places it (a file holding rear-axle positions, "
                     "the KS model's reference point, is checked that far behind the car)")
    shape = Rectangle(length, width)
    ego = create_collision_object(TrajectoryPrediction(traj, shape))
    checker = create_collision_checker(cr.scenario)
    collision_free = not checker.collide(ego)
    first = None
    footprints = []
    for state in traj.state_list:
        footprints.append(shape.rotate_translate_local(state.position, state.orientation))
        if first is None and not collision_free:
            one = create_collision_object(footprints[-1])
            if checker.time_slice(state.time_step).collide(one):
                first = int(state.time_step)
    _, boundary = create_road_boundary_obstacle(cr.scenario, method="obb_rectangles")
    boundary_free = not boundary.collide(ego)
    _, area = drivable_area(cr.scenario.lanelet_network)
    area = area.buffer(1e-6)
    polygons = [ShapelyPolygon(f.vertices) for f in footprints]
    outside = [int(s.time_step) for s, p in zip(traj.state_list, polygons, strict=True)
               if not area.covers(p)]
    goal, _ = problem.goal_reached(traj)
    clearance = None
    for state, poly in zip(traj.state_list, polygons, strict=True):
        for obstacle in cr.scenario.obstacles:
            occ = obstacle.occupancy_at_time(state.time_step)
            if occ is not None:
                d = poly.distance(shapely_shape(occ.shape))
                clearance = d if clearance is None else min(clearance, d)
    try:
        feasible, _ = trajectory_feasibility(traj, dynamics, dt)
        message = "" if feasible else "a state transition is not reachable with the model"
    except Exception as exc:  # the checker raises for states outside the model's bounds
        feasible, message = False, f"{type(exc).__name__}: {clip(str(exc), 160)}"
    xy = np.array([s.position for s in traj.state_list])
    state0, init = traj.state_list[0], problem.initial_state
    start_error = {
        "position_m": float(np.hypot(*(np.asarray(state0.position) - init.position))),
        "orientation_rad": abs(math.remainder(float(state0.orientation) - init.orientation,
                                              2 * math.pi)),
        "velocity_mps": abs(float(getattr(state0, "velocity", 0.0))
                            - float(getattr(init, "velocity", 0.0)))}
    declared = dict(zip(("yaw_rate", "slip_angle"), cr.initial_turning.get(
        int(pps.planning_problem_id), (0.0, 0.0)), strict=True))
    for name, unit in (("yaw_rate", "radps"), ("slip_angle", "rad")):
        if getattr(state0, name, None) is not None:  # the ST model's; KS has neither
            start_error[f"{name}_{unit}"] = abs(float(getattr(state0, name)) - declared[name])
    return CheckResult(
        planning_problem=int(pps.planning_problem_id), vehicle_model=pps.vehicle_model.name,
        vehicle_type=pps.vehicle_type.name, states=len(traj.state_list),
        duration_s=dt * (len(traj.state_list) - 1),
        length_m=float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0,
        collision_free=collision_free, first_collision_step=first,
        boundary_free=boundary_free, enclosed=not outside, steps_outside=outside,
        goal_reached=bool(goal), min_clearance_m=clearance, feasible=bool(feasible),
        feasibility_message=message, check_s=time.perf_counter() - t0,
        start_error=start_error, notes=notes)
