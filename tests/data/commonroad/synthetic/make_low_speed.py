"""Writes ZAM_LowSpeed-1_1_T-1.xml with commonroad-io: a synthetic scenario of mplib's tests
(issue 21 §2 and §4) with two planning problems that start slow. A straight road of two
lanes in one direction, 3.5 m wide and 90 m long, no obstacles, dt 0.1 s.

* planning problem 1: at rest in the right lane at x = 8 m;
* planning problem 2: at 0.4 m/s in the left lane at x = 8 m.

Each must reach a 10 m stretch of its own lane 30-40 m ahead between 2 s and 10 s.
Run ``python tests/data/commonroad/synthetic/make_low_speed.py`` to write it next to this
file.
"""

from pathlib import Path

import numpy as np
from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
from commonroad.common.util import Interval
from commonroad.geometry.shape import Rectangle
from commonroad.planning.goal import GoalRegion
from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
from commonroad.scenario.lanelet import Lanelet
from commonroad.scenario.scenario import Scenario, ScenarioID, Tag
from commonroad.scenario.state import CustomState, InitialState

LANE_WIDTH_M = 3.5
ROAD_LENGTH_M = 90.0
START_X_M = 8.0
GOAL_X_M = (38.0, 48.0)
GOAL_STEPS = (20, 100)
"""The goals' time interval [time steps of 0.1 s]."""
STARTS = {1: (0.0, 0.0), 2: (LANE_WIDTH_M, 0.4)}
"""Per planning problem: its lane's centre y [m] and its initial speed [m/s]."""


def _lane(lanelet_id: int, y: float, **adjacent) -> Lanelet:
    x = np.linspace(0.0, ROAD_LENGTH_M, 10)
    line = lambda dy: np.column_stack([x, np.full_like(x, y + dy)])  # noqa: E731
    return Lanelet(line(LANE_WIDTH_M / 2), line(0.0), line(-LANE_WIDTH_M / 2), lanelet_id,
                   **adjacent)


def main() -> Path:
    scenario = Scenario(0.1, ScenarioID(country_id="ZAM", map_name="LowSpeed", map_id=1,
                                        configuration_id=1, obstacle_behavior="T",
                                        prediction_id=1),
                        author="mplib tests", affiliation="mplib", source="synthetic",
                        tags={Tag.SIMULATED, Tag.MULTI_LANE})
    scenario.add_objects([
        _lane(1, STARTS[1][0], adjacent_left=2, adjacent_left_same_direction=True),
        _lane(2, STARTS[2][0], adjacent_right=1, adjacent_right_same_direction=True)])
    problems = PlanningProblemSet()
    for pid, (y, speed) in STARTS.items():
        goal = CustomState(time_step=Interval(*GOAL_STEPS),
                           position=Rectangle(GOAL_X_M[1] - GOAL_X_M[0], LANE_WIDTH_M - 0.5,
                                              np.array([sum(GOAL_X_M) / 2, y]), 0.0))
        problems.add_planning_problem(PlanningProblem(
            pid, InitialState(time_step=0, position=np.array([START_X_M, y]), orientation=0.0,
                              velocity=speed, acceleration=0.0, yaw_rate=0.0, slip_angle=0.0),
            GoalRegion([goal])))
    out = Path(__file__).with_name(f"{scenario.scenario_id}.xml")
    CommonRoadFileWriter(scenario, problems, author=scenario.author,
                         affiliation=scenario.affiliation, source=scenario.source
                         ).write_to_file(str(out), OverwriteExistingFile.ALWAYS)
    return out


if __name__ == "__main__":
    print(main())
