"""Run commonroad-reactive-planner (the peer) on one CommonRoad scenario; print one JSON line.

Run with the Python of an environment where commonroad-reactive-planner is installed (its own:
it pins its own commonroad packages), e.g.
    /tmp/peer-venv/bin/python bench/peer_reactive_planner.py tests/data/commonroad/X.xml
bench/bench_commonroad.py calls it with --peer-python.

The loop follows the planner's own example loop as released (default configuration, the
route planner's shortest reference path, replanning every `replanning_frequency` steps); a
crash is reported with its type and message, not worked around.
"""

from __future__ import annotations

import json
import sys
import time
import traceback


def main(path: str) -> dict:
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad_route_planner.reference_path_planner import ReferencePathPlanner
    from commonroad_route_planner.route_planner import RoutePlanner
    from commonroad_rp.reactive_planner import ReactivePlanner
    from commonroad_rp.utility.config import ReactivePlannerConfiguration
    from commonroad_rp.utility.utils_coordinate_system import create_coordinate_system

    scenario, problems = CommonRoadFileReader(path).open()
    problem = next(iter(problems.planning_problem_dict.values()))
    config = ReactivePlannerConfiguration()
    config.planning.dt = scenario.dt
    config.update(scenario=scenario, planning_problem=problem)
    routes = RoutePlanner(scenario.lanelet_network, problem).plan_routes()
    reference = ReferencePathPlanner(scenario.lanelet_network, problem,
                                     routes).plan_shortest_reference_path().reference_path
    planner = ReactivePlanner(config)
    # set_reference_path(reference) builds its coordinate system without CLCS parameters and
    # crashes in the release; the package's own helper gives the default ones
    planner.set_reference_path(coordinate_system=create_coordinate_system(reference))
    planner.record_state_and_input(planner.x_0)
    t0, steps, last = time.perf_counter(), 0, None
    limit = int(problem.goal.state_list[0].time_step.end) if hasattr(
        problem.goal.state_list[0], "time_step") else 400
    while not planner.goal_reached() and steps < limit:
        if steps % config.planning.replanning_frequency == 0 or last is None:
            planner.set_desired_velocity(current_speed=planner.x_0.velocity)
            last = planner.plan()
            if not last or last[0] is None:
                return {"result": "no trajectory found", "steps": steps}
            k = 1
        else:
            k += 1
        state = last[0].state_list[k]
        planner.record_state_and_input(state)
        planner.reset(initial_state_cart=planner.record_state_list[-1],
                      initial_state_curv=(last[1][k], last[2][k]),
                      collision_checker=planner.collision_checker,
                      coordinate_system=planner.coordinate_system)
        steps += 1
    return {"result": "goal reached" if planner.goal_reached() else "time limit",
            "steps": steps, "planning_s": round(time.perf_counter() - t0, 2)}


if __name__ == "__main__":
    try:
        row = main(sys.argv[1])
    except Exception as exc:  # the peer as released: report how it fails
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        row = {"result": f"crashed: {type(exc).__name__}: {str(exc)[:160]}",
               "where": f"{frame.filename.split('site-packages/')[-1]}:{frame.lineno}"}
    print(json.dumps(row))
