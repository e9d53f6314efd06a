"""Run commonroad-reactive-planner (the peer) on one CommonRoad scenario; print one JSON line.

Runs with the Python of the peer's own environment (it pins its own commonroad packages;
bench/bench_commonroad.py makes it: ``out/peer-venv``):

    out/peer-venv/bin/python bench/peer_reactive_planner.py SCENARIO.xml --solution OUT.xml

The peer as released (2025.1), driven by its own example loop: the loop of the repository's
``run_planner.py`` / ``reactive_planner_easy_api.py`` (route planner's shortest reference path
as ``create_initial_ref_path`` makes it, the default coordinate system of
``create_coordinate_system``, replanning every ``replanning_frequency`` steps and following
the last optimal trajectory in between) with the settings of its example configurations
(``configurations/ZAM_Over-1_1.yaml``: a 2 s horizon, replanning every 3 steps, vehicle
type 2 = BMW 320i, multiprocessing) at the scenario's time step. ``--horizon-s`` and
``--no-multiproc`` are the documented setting changes; nothing of the peer is patched.

The driven states (what ``record_state_list`` holds, also after a crash) are written as a
CommonRoad solution with the peer's own ``create_full_solution_trajectory`` (which shifts the
positions from the rear axle, ``wb_rear_axle`` = 1.42 m behind the centre, to the vehicle
centre, as CommonRoad and the checker's footprint need) and ``create_planning_problem_solution``
(vehicle model KS, vehicle type BMW_320i, cost function JB1), dumped by commonroad-io's
``CommonRoadSolutionWriter``. A crash is reported with its type, message and the peer's
file:line, and with the geometry that explains the known failures (``diagnosis``).
"""

from __future__ import annotations

import argparse
import json
import math
import traceback
from pathlib import Path

EXAMPLE_HORIZON_S = 2.0
"""[s] ``planning_horizon`` of the peer's example configurations."""
EXAMPLE_REPLANNING_FREQUENCY = 3
"""[time steps] ``replanning_frequency`` of the peer's example configurations."""


def along(path, point) -> float:
    """[m] Arc length of ``point``'s projection on the polyline ``path``, negative before
    its first point (measured along the first segment's direction)."""
    import numpy as np
    from shapely.geometry import LineString, Point

    p0, p1 = np.asarray(path[0]), np.asarray(path[1])
    tangent = (p1 - p0) / np.linalg.norm(p1 - p0)
    before = float(np.dot(np.asarray(point) - p0, tangent))
    s = LineString(path).project(Point(point))
    return before if s == 0.0 and before < 0.0 else float(s)


def path_length(path) -> float:
    """[m] Length of a polyline."""
    import numpy as np

    return float(np.sum(np.hypot(*np.diff(np.asarray(path), axis=0).T)))


def diagnosis(config, reference, coordinate_system) -> dict:
    """The geometry behind the known failures: where the start (centre and rear axle) lies on
    the reference path, how far the horizon reaches, and what RouteExtendor makes of the
    path."""
    from commonroad_route_planner.frenet_tools.route_extendor import RouteExtendor

    start = config.planning_problem.initial_state
    centre = start.position
    rear = (centre[0] - config.vehicle.wb_rear_axle * math.cos(start.orientation),
            centre[1] - config.vehicle.wb_rear_axle * math.sin(start.orientation))
    smoothed = coordinate_system.reference
    out = {
        "reference_path_m": round(path_length(reference.reference_path), 2),
        "smoothed_path_m": round(path_length(smoothed), 2),
        "start_centre_s_m": round(along(smoothed, centre), 2),
        "start_rear_axle_s_m": round(along(smoothed, rear), 2),
        "horizon_reach_m": round(float(start.velocity) * config.planning.planning_horizon, 2),
    }
    try:
        extendor = RouteExtendor(reference)
        extendor.extend_reference_path_at_start()
        extendor.extend_reference_path_at_end()
        out["route_extendor_path_m"] = round(
            path_length(extendor.reference_path.reference_path), 2)
    except Exception as exc:  # the peer's own code: report how it fails
        out["route_extendor_path_m"] = f"{type(exc).__name__}: {str(exc)[:120]}"
    return out


def write_solution(config, states, path: Path) -> int:
    """The driven states as a CommonRoad solution file, through the peer's own converters."""
    from commonroad.common.solution import CommonRoadSolutionWriter
    from commonroad_rp.utility.evaluation import (
        create_full_solution_trajectory,
        create_planning_problem_solution,
    )

    trajectory = create_full_solution_trajectory(config, states)
    solution = create_planning_problem_solution(config, trajectory, config.scenario,
                                                config.planning_problem)
    path.write_text(CommonRoadSolutionWriter(solution).dump())
    return len(trajectory.state_list)


def run(xml: Path, solution: Path, horizon_s: float, multiproc: bool) -> dict:
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad_route_planner.reference_path_planner import ReferencePathPlanner
    from commonroad_route_planner.route_planner import RoutePlanner
    from commonroad_rp.reactive_planner import ReactivePlanner
    from commonroad_rp.utility.config import ReactivePlannerConfiguration
    from commonroad_rp.utility.utils_coordinate_system import create_coordinate_system

    scenario, problems = CommonRoadFileReader(str(xml)).open()
    problem = next(iter(problems.planning_problem_dict.values()))
    config = ReactivePlannerConfiguration()
    config.planning.dt = scenario.dt
    config.planning.time_steps_computation = round(horizon_s / scenario.dt)
    # the planner samples over dt * time_steps_computation; planning_horizon is only set from
    # them when the configuration is made
    config.planning.planning_horizon = scenario.dt * config.planning.time_steps_computation
    config.planning.replanning_frequency = EXAMPLE_REPLANNING_FREQUENCY
    config.debug.multiproc = multiproc
    config.update(scenario=scenario, planning_problem=problem)
    row: dict = {"horizon_s": config.planning.planning_horizon, "multiproc": multiproc}
    # what the example's create_initial_ref_path does (utils_coordinate_system.py), keeping the
    # ReferencePath object that the diagnosis's RouteExtendor needs
    reference = ReferencePathPlanner(
        scenario.lanelet_network, problem,
        RoutePlanner(scenario.lanelet_network, problem).plan_routes(),
    ).plan_shortest_reference_path()
    coordinate_system = create_coordinate_system(reference.reference_path)
    row["diagnosis"] = diagnosis(config, reference, coordinate_system)
    goal_time = getattr(problem.goal.state_list[0], "time_step", None)
    max_steps = (int(goal_time.end) - int(problem.initial_state.time_step)
                 if goal_time is not None else 400)
    planner = ReactivePlanner(config)
    planner.set_reference_path(coordinate_system=coordinate_system)
    planner.record_state_and_input(planner.x_0)
    try:
        row["result"] = drive(planner, config, max_steps)
    except Exception as exc:  # the peer as released: report how it fails
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        row["result"] = f"crashed: {type(exc).__name__}: {str(exc)[:200]}"
        row["where"] = f"{frame.filename.split('site-packages/')[-1]}:{frame.lineno}"
    states = planner.record_state_list
    # the driven states sit on the rear axle: where the last one lies on the path, and how far
    # the horizon reaches from it at its speed
    row["diagnosis"]["last_rear_axle_s_m"] = round(
        along(coordinate_system.reference, states[-1].position), 2)
    row["diagnosis"]["last_horizon_reach_m"] = round(
        float(states[-1].velocity) * config.planning.planning_horizon, 2)
    row["steps"] = len(states) - 1
    row["planning_s"] = round(sum(planner.planning_times), 3)
    row["cycles"] = len(planner.planning_times)
    row["solution_states"] = write_solution(config, states, solution)
    return row


def drive(planner, config, max_steps: int) -> str:
    """The example loop: replan every ``replanning_frequency`` steps, else follow the last
    optimal trajectory; stop at the goal, when no trajectory is found, or once the goal's
    time interval is over (``max_steps``)."""
    frequency = config.planning.replanning_frequency
    optimal = None
    while not planner.goal_reached():
        k = len(planner.record_state_list) - 1
        if k >= max_steps:
            return f"goal not reached by the goal's last time step ({max_steps})"
        if k % frequency == 0:
            planner.set_desired_velocity(current_speed=planner.x_0.velocity)
            optimal = planner.plan()
            if not optimal:
                return f"no trajectory found at step {k}"
        j = 1 + k % frequency
        planner.record_state_and_input(optimal[0].state_list[j])
        planner.reset(initial_state_cart=planner.record_state_list[-1],
                      initial_state_curv=(optimal[1][j], optimal[2][j]),
                      collision_checker=planner.collision_checker,
                      coordinate_system=planner.coordinate_system)
    return "goal reached"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path, help="CommonRoad scenario (.xml)")
    parser.add_argument("--solution", type=Path, required=True,
                        help="CommonRoad solution file to write (the driven states)")
    parser.add_argument("--horizon-s", type=float, default=EXAMPLE_HORIZON_S,
                        help="[s] planning horizon (the example's: 2 s)")
    parser.add_argument("--no-multiproc", action="store_true",
                        help="check the sampled trajectories in the main process")
    args = parser.parse_args()
    try:
        row = run(args.scenario, args.solution, args.horizon_s, not args.no_multiproc)
    except Exception as exc:  # set-up of the peer (reading, route, coordinate system)
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        row = {"result": f"crashed in set-up: {type(exc).__name__}: {str(exc)[:200]}",
               "where": f"{frame.filename.split('site-packages/')[-1]}:{frame.lineno}"}
    print(json.dumps(row))


if __name__ == "__main__":
    main()
