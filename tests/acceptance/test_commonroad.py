"""CommonRoad import (mplib commonroad import): the five public scenarios, and refusals of bad
or hostile input in one line with nothing written."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from tests import paths
from tests.helpers import needed_speeds_hold, one_line_error

pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad] (commonroad-io)")
pytest.importorskip("defusedxml", reason="needs the extra mplib-agile[commonroad] (defusedxml)")

DATA = paths.DATA / "commonroad"
SCENARIOS = sorted(p.stem for p in DATA.glob("*.xml"))
TUTORIAL = DATA / "ZAM_Tutorial-1_2_T-1.xml"
runner = CliRunner()



def _import(tmp_path, xml, *extra):
    out = tmp_path / f"{Path(xml).stem}.yaml"
    res = runner.invoke(app, ["commonroad", "import", str(xml), "--out", str(out), "--json",
                              *extra])
    return res, out


def test_the_five_scenarios_are_there_with_their_licence():
    assert len(SCENARIOS) == 5
    assert "BSD 3-Clause" in (DATA / "LICENSE-commonroad-io.txt").read_text()


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_imports_into_a_valid_mplib_scenario(tmp_path, name):
    from commonroad.common.file_reader import CommonRoadFileReader

    from mplib.scenario.load import load_scenario

    res, out = _import(tmp_path, DATA / f"{name}.xml")
    assert res.exit_code == 0, res.output
    loaded = load_scenario(out)
    scen = loaded.scenario
    cr, problems = CommonRoadFileReader(DATA / f"{name}.xml").open()
    problem = next(iter(problems.planning_problem_dict.values()))
    # the start is the initial state, on the drivable area
    init = problem.initial_state
    assert scen.start.pose == pytest.approx([*init.position, init.orientation], abs=1e-4)
    road = scen.world.road
    assert road.inside(scen.start.pose[:2])
    # the drivable area is the union of the lanelets: every lanelet's centre is inside
    for lanelet in cr.lanelet_network.lanelets:
        mid = lanelet.center_vertices[len(lanelet.center_vertices) // 2]
        assert road.inside(mid), lanelet.lanelet_id
    # every obstacle, static as a shape, dynamic with one pose per time step
    assert len(scen.obstacles) == len(cr.static_obstacles) + len(cr.dynamic_obstacles)
    moving = [o for o in scen.obstacles if o.moving]
    assert len(moving) == len(cr.dynamic_obstacles)
    for cfg, obstacle in zip(moving, cr.dynamic_obstacles, strict=True):
        assert cfg.trajectory.dt == pytest.approx(cr.dt)
        assert len(cfg.trajectory.poses) == 1 + len(obstacle.prediction.trajectory.state_list)
    # the goal: its time interval in seconds, its shapes as the target polygons
    goal = problem.goal.state_list[0]
    if getattr(goal, "time_step", None) is not None:
        assert scen.target.time == pytest.approx([goal.time_step.start * cr.dt,
                                                  goal.time_step.end * cr.dt])
    if getattr(goal, "position", None) is not None:
        centre = np.mean(scen.target.polygons[0], axis=0)
        assert goal.position.contains_point(centre)
        psi = np.mean(scen.target.psi) if scen.target.psi else 0.0
        assert scen.world.target_contains([*centre, psi])
    summary = json.loads(res.stdout)
    assert summary["moving_obstacles"] == len(cr.dynamic_obstacles)
    # a heading node along the start's heading; the DP's target states are the cells that
    # meet the goal region (a goal polygon is a few grid steps wide)
    off = np.remainder(scen.grid.axes()[2] - scen.start.pose[2] + np.pi, 2 * np.pi) - np.pi
    assert np.min(np.abs(off)) < np.radians(1e-3) and scen.grid.target == "cell"
    # named after the file (ZAM_Tutorial-1_2's file declares 1_1's id), solutions the id
    assert scen.name == name and scen.source.benchmark_id == str(cr.scenario_id)
    # the closed loop replans at the scenario's time step (0.1 or 0.2 s: whole control periods)
    assert scen.sim.replan_dt == pytest.approx(cr.dt)
    assert scen.sim.duration / scen.sim.replan_dt == pytest.approx(
        round(scen.sim.duration / scen.sim.replan_dt))


def test_moving_obstacle_occupancy_follows_its_trajectory(tmp_path):
    from mplib.scenario.load import load_scenario

    res, out = _import(tmp_path, TUTORIAL)
    assert res.exit_code == 0, res.output
    scen = load_scenario(out).scenario
    moving = next(o for o in scen.obstacles if o.moving)
    traj = moving.trajectory
    for k in (0, 5, len(traj.poses) - 1):
        shape = moving.occupancy(traj.t0 + k * traj.dt)
        centre = shape.polygon.vertices.mean(axis=0)
        assert centre == pytest.approx(traj.poses[k][:2], abs=1e-6)
    assert moving.occupancy(traj.t_end + 1.0) is None
    assert len(scen.world.obstacles) == sum(not o.moving for o in scen.obstacles)


def test_a_dynamic_obstacle_without_a_prediction_is_there_at_its_initial_time_only(tmp_path):
    """CommonRoad gives a dynamic obstacle without a prediction an occupancy at its initial
    time step only (US101-3_4 and 4_3 of the dev set have one); the import refused the file."""
    from mplib.scenario.load import load_scenario

    text = TUTORIAL.read_text()
    start, end = text.index("<trajectory>", text.index('<dynamicObstacle id="42">')), None
    end = text.index("</trajectory>", start) + len("</trajectory>")
    xml = tmp_path / "no_prediction.xml"
    xml.write_text(text[:start] + text[end:])
    res, out = _import(tmp_path, xml)
    assert res.exit_code == 0, res.output
    assert "1 dynamic obstacle(s) without a prediction" in " ".join(res.output.split())
    scen = load_scenario(out).scenario
    still = [o for o in scen.obstacles if o.moving and len(o.trajectory.poses) == 1]
    assert len(still) == 1
    assert still[0].occupancy(still[0].trajectory.t0) is not None
    assert still[0].occupancy(still[0].trajectory.t0 + 0.1) is None


def test_a_set_based_prediction_is_moving_discs_that_cover_every_occupancy(tmp_path):
    """A dynamic obstacle with a set-based prediction (USA_US101-1_1_S-1 of the dev set) was
    refused at import; it is now moving discs, one per span of SET_SPAN_STEPS steps, and at
    every time step a disc present then holds every point of the occupancy, so a plan clear
    of the discs is clear of the set; a span's radius is its own, not the whole set's."""
    from commonroad.common.file_reader import CommonRoadFileReader

    from mplib.adapters.commonroad import SET_SPAN_STEPS
    from mplib.scenario.load import load_scenario

    xml = DATA / "dev" / "USA_US101-1_1_S-1.xml"
    res, out = _import(tmp_path, xml)
    assert res.exit_code == 0, res.output
    assert "2 dynamic obstacle(s) with a set-based prediction" in " ".join(res.output.split())
    scen, problems = CommonRoadFileReader(str(xml)).open()
    k0 = int(next(iter(problems.planning_problem_dict.values())).initial_state.time_step)
    dt = float(scen.dt)
    discs = [o for o in load_scenario(out).scenario.obstacles
             if o.moving and o.kind == "circle"]
    sets = [o for o in scen.dynamic_obstacles
            if type(o.prediction).__name__ == "SetBasedPrediction"]
    assert len(sets) == 2 and len(discs) > len(sets)
    assert all(len(d.trajectory.poses) <= SET_SPAN_STEPS + 1 for d in discs)
    assert len({d.radius for d in discs}) > 1  # the spans' own radii
    for o in sets:
        last = max(int(occ.time_step) for occ in o.prediction.occupancy_set)
        for k in range(k0, last + 1):
            shape = o.occupancy_at_time(k).shape
            assert any(
                _farthest(shape, np.asarray(d.trajectory.poses[i][:2])) <= d.radius + 1e-9
                for d in discs
                for i in [round(k - k0 - d.trajectory.t0 / dt)]
                if 0 <= i < len(d.trajectory.poses)), (o.obstacle_id, k)


def test_check_measures_the_clearance_to_a_set_based_occupancy(tmp_path):
    """A set-based prediction's occupancy is a ShapeGroup, which has no shapely geometry of
    its own in commonroad-io: `commonroad check` of any solution on USA_US101-1_1_S-1 ended
    in an internal error. It now measures the clearance to the group's union."""
    from commonroad.common.file_reader import CommonRoadFileReader

    from mplib.adapters.commonroad_solution import check_solution, solution_text
    from mplib.scenario.schema import SourceConfig

    xml = DATA / "dev" / "USA_US101-1_1_S-1.xml"
    scen, problems = CommonRoadFileReader(str(xml)).open()
    (pid, problem), = problems.planning_problem_dict.items()
    init = problem.initial_state
    t = 0.1 * np.arange(11)
    c, s_ = np.cos(init.orientation), np.sin(init.orientation)
    zeros = np.zeros(t.size)
    straight = {"t": t, "X": init.position[0] + c * init.velocity * t,
                "Y": init.position[1] + s_ * init.velocity * t, "psi": zeros + init.orientation,
                "vx": zeros + init.velocity, "vy": zeros, "yaw_rate": zeros,
                "front_steer": zeros}
    path = tmp_path / "solution.xml"
    path.write_text(solution_text([(straight, SourceConfig("commonroad", str(scen.scenario_id),
                                                           pid, 0.1))]))
    (result,) = check_solution(xml, path)
    assert result.min_clearance_m is not None and np.isfinite(result.min_clearance_m)

def _farthest(shape, centre: np.ndarray) -> float:
    """The farthest point [m] of a commonroad-io shape (a group, polygon, rectangle or
    circle) from ``centre``."""
    if hasattr(shape, "shapes"):
        return max(_farthest(s, centre) for s in shape.shapes)
    if hasattr(shape, "radius"):
        return float(np.hypot(*(np.asarray(shape.center) - centre)) + shape.radius)
    return float(np.max(np.hypot(*(np.asarray(shape.vertices) - centre).T)))


def test_a_library_without_trims_near_the_speeds_is_refused_naming_both(tmp_path):
    res, out = _import(tmp_path, TUTORIAL, "--library", "paper_car_mu090")
    line = one_line_error(res)
    assert needed_speeds_hold(line, 22.0) and "7.0-11.0 m/s" in line
    assert not out.exists()


def test_a_library_of_the_right_speeds_gives_the_start_trim(tmp_path):
    res, _ = _import(tmp_path, DATA / "USA_Lanker-1_1_T-1.xml", "--library",
                       "paper_car_mu090")
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["start"]["trim"] == "straight_slow"  # 7.0 m/s, nearest the 7.1 m/s start
    assert summary["library"] == "paper_car_mu090"


def test_the_import_names_the_car_the_library_was_built_for(tmp_path):
    """Regression: the import named ``paper_car`` whatever the library, so solve-dp refused
    every scenario imported for a bmw_320i library (the general family) as another car's."""
    import shutil

    import h5py
    import yaml

    from mplib.library import schema
    from mplib.resources import shipped
    from mplib.vehicle.params import load_vehicle

    lib = tmp_path / "bmw.h5"
    shutil.copy(shipped("library")["paper_car_mu090"], lib)
    with h5py.File(lib, "r+") as h5:  # the library's record of the car it was built for
        h5.attrs[schema.ATTR_VEHICLE_HASH] = load_vehicle(shipped("vehicle")["bmw_320i"]).hash
    xml = DATA / "USA_Lanker-1_1_T-1.xml"
    for library, car in (("paper_car_mu090", "paper_car"), (str(lib), "bmw_320i")):
        res, out = _import(tmp_path, xml, "--library", library, "--force")
        assert res.exit_code == 0, res.output
        assert yaml.safe_load(out.read_text())["vehicle"] == car


def test_a_library_of_another_mu_is_refused(tmp_path):
    res, _ = _import(tmp_path, DATA / "USA_Lanker-1_1_T-1.xml", "--library",
                     "paper_car_mu055")
    assert "mu = 0.55" in one_line_error(res)


BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
<!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">]>
<commonRoad>&lol3;</commonRoad>
"""
EXTERNAL = """<?xml version="1.0"?>
<!DOCTYPE foo [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>
<commonRoad>&xxe;</commonRoad>
"""


@pytest.mark.parametrize(("text", "words"), [
    (BILLION_LAUGHS, "DTD"), (EXTERNAL, "DTD"), ("<commonRoad><unclosed>", "malformed XML"),
    ("not xml at all", "malformed XML"), ("<osm/>", "not a CommonRoad scenario"),
    ('<commonRoad commonRoadVersion="2020a" timeStepSize="x"/>', "commonroad-io cannot read"),
])
def test_bad_or_hostile_xml_is_refused_in_one_line_and_nothing_written(tmp_path, text, words):
    bad = tmp_path / "bad.xml"
    bad.write_text(text)
    res, out = _import(tmp_path, bad)
    assert words in one_line_error(res)
    assert not out.exists()


def _edited(tmp_path, old, new, count=1):
    text = TUTORIAL.read_text()
    assert old in text
    path = tmp_path / "edited.xml"
    path.write_text(text.replace(old, new, count))
    return path


@pytest.mark.parametrize(("old", "new", "words"), [
    ('timeStepSize="0.1"', 'timeStepSize="nan"', "time step dt = nan"),
    ("<x>0.0</x>", "<x>nan</x>", "left vertices is not finite"),
    ("<x>15.0</x>\n          <y>0.0</y>", "<x>nan</x>\n          <y>0.0</y>",
     "initial state is not finite"),
])
def test_a_nan_in_the_road_the_start_or_dt_is_refused_in_one_line(tmp_path, old, new, words):
    """Issue 18 §8: these were internal errors (exit 70)."""
    res, out = _import(tmp_path, _edited(tmp_path, old, new))
    assert words in one_line_error(res)
    assert not out.exists()


@pytest.mark.parametrize(("limit", "words"), [
    ("MAX_LANELETS", "3 lanelets, more than the 2"),
    ("MAX_LANELET_VERTICES", "more than 100 lanelet vertices"),
    ("MAX_OBSTACLES", "3 obstacles, more than the 2"),
])
def test_an_import_beyond_a_bound_is_refused_naming_the_limit(tmp_path, monkeypatch, limit,
                                                             words):
    """Issue 18 §9: the tutorial (3 lanelets, 3 obstacles) against lowered bounds."""
    from mplib.adapters import commonroad

    monkeypatch.setattr(commonroad, limit, {"MAX_LANELETS": 2, "MAX_LANELET_VERTICES": 100,
                                            "MAX_OBSTACLES": 2}[limit])
    res, out = _import(tmp_path, TUTORIAL)
    line = one_line_error(res)
    assert words in line and limit in line
    assert not out.exists()


def test_no_planning_problem_is_refused(tmp_path):
    text = TUTORIAL.read_text()
    start, end = text.index("<planningProblem"), text.index("</planningProblem>")
    path = tmp_path / "none.xml"
    path.write_text(text[:start] + text[end + len("</planningProblem>"):])
    res, out = _import(tmp_path, path)
    assert "no planning problem" in one_line_error(res)
    assert not out.exists()


def test_unknown_planning_problem_id_is_refused_naming_the_ids(tmp_path):
    res, out = _import(tmp_path, TUTORIAL, "--planning-problem", "7")
    line = one_line_error(res)
    assert "no planning problem 7" in line and "100" in line
    assert not out.exists()


def test_a_goal_field_commonroad_io_does_not_know_is_refused_in_one_line(tmp_path):
    goal = "<goalState>"
    path = _edited(tmp_path, goal, goal + "<acceleration><intervalStart>0.0</intervalStart>"
                   "<intervalEnd>1.0</intervalEnd></acceleration>")
    res, out = _import(tmp_path, path)
    line = one_line_error(res)
    assert "commonroad-io cannot read it" in line and "acceleration" in line
    assert not out.exists()


def test_a_goal_of_alternative_states_imports_as_alternatives(tmp_path):
    """Round trip: a second goal state (the first one's, at time steps 10-20) becomes a second
    alternative, each the conversion of its own state; the target box holds both, and a pose
    meets the target when it meets either."""
    from commonroad.common.file_reader import CommonRoadFileReader

    from mplib.scenario.load import load_scenario

    text = TUTORIAL.read_text()
    start, end = text.index("<goalState>"), text.index("</goalState>") + len("</goalState>")
    second = text[start:end].replace("<intervalStart>35</intervalStart>",
                                     "<intervalStart>10</intervalStart>").replace(
        "<intervalEnd>40</intervalEnd>", "<intervalEnd>20</intervalEnd>")
    path = tmp_path / "two_goals.xml"
    path.write_text(text[:end] + second + text[end:])
    res, out = _import(tmp_path, path)
    assert res.exit_code == 0, res.output
    loaded = load_scenario(out)
    target = loaded.scenario.target
    (tmp_path / "one").mkdir()
    one = load_scenario(_import(tmp_path / "one", TUTORIAL)[1]).scenario.target
    _, problems = CommonRoadFileReader(str(path)).open()
    states = next(iter(problems.planning_problem_dict.values())).goal.state_list
    assert [(g.time_step.start, g.time_step.end) for g in states] == [(35, 40), (10, 20)]
    dt = loaded.scenario.source.time_step
    assert len(target.alternatives) == 2 and target.alternatives[0].time == one.time
    assert target.alternatives[1].time == pytest.approx([one.time[0] - 25 * dt,
                                                         one.time[1] - 20 * dt])
    for alt in target.alternatives:
        assert (alt.x, alt.y, alt.psi, alt.polygons) == (one.x, one.y, one.psi, one.polygons)
    assert target.time is None and target.x[0] <= one.x[0] and one.x[1] <= target.x[1]
    inside = [0.5 * sum(one.x), 0.5 * sum(one.y), 0.5 * sum(one.psi)]
    assert loaded.scenario.world.target_contains(inside) and target.alternatives[1].meets(1.5, 0.0)
    assert not target.alternatives[0].meets(1.5, 0.0)


def test_an_earlier_import_is_replaced_other_files_only_with_force(tmp_path):
    res, out = _import(tmp_path, TUTORIAL)
    assert res.exit_code == 0
    res, _ = _import(tmp_path, TUTORIAL)
    assert res.exit_code == 0, res.output
    out.write_text("name: mine\n")
    res, _ = _import(tmp_path, TUTORIAL)
    assert "refusing to replace" in one_line_error(res)
    assert out.read_text() == "name: mine\n"
    res, _ = _import(tmp_path, TUTORIAL, "--force")
    assert res.exit_code == 0


def test_the_core_does_not_import_the_adapter():
    import subprocess
    import sys

    code = ("import sys, mplib.cli, mplib.planning.planner, mplib.pipeline, mplib.sim.closed_loop;"
            "bad = [m for m in sys.modules if m.startswith(('commonroad', 'defusedxml', "
            "'mplib.adapters'))]; assert not bad, bad")
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


# --------------------------------------------------------------------------- solutions


def _straight(y, speed=22.0, steps=41, x0=15.0):
    """A hand-made plan sample: constant speed along Y = y from (x0, y), every 0.1 s."""
    t = 0.1 * np.arange(steps)
    zeros = np.zeros(steps)
    return {"t": t, "X": x0 + speed * t, "Y": np.full(steps, y), "psi": zeros,
            "vx": np.full(steps, speed), "vy": zeros, "yaw_rate": zeros, "front_steer": zeros}


def _check(tmp_path, reference, scenario=TUTORIAL):
    from mplib.adapters.commonroad_solution import check_solution, solution_text
    from mplib.scenario.schema import SourceConfig

    source = SourceConfig("commonroad", "ZAM_Tutorial-1_1_T-1", 100, 0.1)  # the file's id
    path = tmp_path / "solution.xml"
    path.write_text(solution_text([(reference, source)]))
    (result,) = check_solution(scenario, path)
    return result


def test_the_checker_passes_a_clear_lane_and_finds_a_collision(tmp_path):
    clear = _check(tmp_path, _straight(0.0))
    assert clear.passed and clear.min_clearance_m > 1.0 and clear.feasible
    assert (clear.vehicle_model, clear.vehicle_type, clear.states) == ("ST", "BMW_320i", 41)
    blocked = _check(tmp_path, _straight(3.5))  # through the parked car in lane 1
    assert not blocked.collision_free and blocked.first_collision_step is not None
    assert not blocked.passed


def test_check_reports_valid_solution_and_a_start_off_the_initial_speed_is_not_verified(
        tmp_path):
    """The checker's own valid_solution beside its parts: the clear lane at the tutorial's
    22 m/s is valid; the same lane at 19 m/s (3 m/s off the initial speed, beyond the
    checker's 2 m/s tolerance) stays on the road but fails valid_solution's start test, so
    it is not verified, and the start error is reported."""
    clear = _check(tmp_path, _straight(0.0))
    assert clear.valid_solution and clear.passed
    assert clear.start_error == {"position_m": 0.0, "orientation_rad": 0.0,
                                 "velocity_mps": 0.0, "yaw_rate_radps": 0.0,
                                 "slip_angle_rad": 0.0}
    slow = _check(tmp_path, _straight(0.0, speed=19.0, steps=51))
    assert slow.enclosed and slow.boundary_free
    assert slow.valid_solution is False and not slow.passed
    assert "initial_state" in slow.valid_solution_message
    assert "velocity=19.0" in slow.valid_solution_message
    assert slow.start_error["velocity_mps"] == pytest.approx(3.0)


def test_a_path_wholly_beside_the_road_passes_the_boundary_test_but_not_enclosure(tmp_path):
    """The known gap of the checker's boundary test (it sees only a footprint touching the
    edge): the enclosure test in the lanelet union catches it."""
    beside = _check(tmp_path, _straight(-30.0))
    assert beside.boundary_free  # the checker alone would let it pass
    assert not beside.enclosed and len(beside.steps_outside) == beside.states
    on_edge = _check(tmp_path, _straight(-1.75))
    assert not on_edge.boundary_free and not on_edge.enclosed


def test_coasting_continues_the_plan_in_its_trim_until_the_goal_time(tmp_path):
    from types import SimpleNamespace

    from mplib.adapters.commonroad_solution import coast_until

    turn = SimpleNamespace(body_state=np.array([10.0, 0.0, 0.5]), input=np.array([0.1, 0.0]))
    ref = coast_until({}, end_time=0.0, end_pose=[0.0, 0.0, 0.0], trim=turn, dt=0.1,
                      until=2.0)
    assert ref["t"][-1] == pytest.approx(2.0) and len(ref["t"]) == 21
    # on the circle of radius v / r = 20 m about (0, 20): exact, not stepped
    radius = np.hypot(ref["X"], ref["Y"] - 20.0)
    assert radius == pytest.approx(np.full(21, 20.0))
    assert ref["psi"][-1] == pytest.approx(1.0)
    more = coast_until(_straight(0.0, steps=11), end_time=1.0, end_pose=[37.0, 0.0, 0.0],
                       trim=turn, dt=0.1, until=2.0)
    assert np.all(np.diff(more["t"]) == pytest.approx(0.1)) and more["t"][-1] == pytest.approx(2)


def test_a_plan_ending_between_two_time_steps_is_written_to_the_next_step():
    """The checker tests the goal at time steps: a plan that ends at 0.98 s (an entry stage
    cut mid-maneuver) is written up to 1.0 s in its last trim, not cut at 0.9 s before the
    goal (seen on a start at 0.4 m/s: "goal reached: no")."""
    from types import SimpleNamespace

    from mplib.adapters.commonroad_solution import plan_trajectory

    speed = 6.0
    samples = _straight(0.0, speed=speed, steps=10, x0=0.0)  # 0 ... 0.9 s
    trim = SimpleNamespace(body_state=np.array([speed, 0.0, 0.0]), input=np.zeros(2))
    plan = SimpleNamespace(reference=lambda dt: samples, segments=[], start_trim="straight",
                           start_pose=np.zeros(3), final_pose=np.array([0.98 * speed, 0, 0]),
                           start_time=0.0, arrival_time=0.98)
    source = SimpleNamespace(time_step=0.1)
    loaded = SimpleNamespace(scenario=SimpleNamespace(source=source,
                                                      target=SimpleNamespace(time=None)))
    lib = SimpleNamespace(trims={"straight": trim})
    reference, note = plan_trajectory(loaded, plan, lib)
    assert note is None
    assert reference["t"][-1] == pytest.approx(1.0) and len(reference["t"]) == 11
    assert reference["X"][-1] == pytest.approx(speed * 1.0)
    plan.arrival_time = 0.9  # on a time step: written as it is
    assert len(plan_trajectory(loaded, plan, lib)[0]["t"]) == 10


def test_a_stage_shorter_than_the_time_step_is_written_as_the_checker_can_follow(tmp_path):
    """DEU_A9-3_1 (dt 0.2 s, start 28.27 m/s, a time-only goal holding the start): a plan of
    one entry stage that brakes to 28 m/s in 0.089 s (as the general family's cut of its
    30 -> 28 m/s change does) ends between time steps 0 and 1. The step at 0.2 s lies
    0.111 s past the plan's end, in its trim: 5.610 m ahead. Coasting a whole step from the
    sample at 0 put it 28 * 0.2 = 5.600 m ahead, 0.027 m behind constant deceleration over
    the step (the checker allows 0.02 m), and the checker refused the transition."""
    from types import SimpleNamespace

    from commonroad.common.file_reader import CommonRoadFileReader

    from mplib.adapters.commonroad_solution import check_solution, plan_trajectory, solution_text
    from mplib.planning.actions import sampled_action
    from mplib.planning.geometry import compose
    from mplib.planning.planner import Plan, Segment
    from mplib.scenario.schema import SourceConfig

    xml = DATA / "DEU_A9-3_1_T-1.xml"
    _, problems = CommonRoadFileReader(xml).open()
    (pp_id, problem), = problems.planning_problem_dict.items()
    init = problem.initial_state
    v0, v1, tau = float(init.velocity), 28.0, 0.0888  # [m/s], [m/s], [s]
    t = np.linspace(0.0, tau, 10)
    speed = v0 + (v1 - v0) * t / tau
    zeros = np.zeros_like(t)
    state = np.c_[v0 * t + (v1 - v0) * t**2 / (2 * tau), zeros, zeros, speed, zeros, zeros]
    entry = sampled_action("entry", "brake", "straight_30ms", "straight_28ms", t, state,
                           np.zeros((t.size, 2)), 0.0, tau)
    start = np.array([*init.position, init.orientation])
    end = compose(start, entry.path[-1])
    plan = Plan(True, [Segment("entry", "brake", "straight_30ms", "straight_28ms", tau, start,
                               end, 0.0, 0.0, entry)], start, "straight_30ms", end, 0.0, 0.0,
                0.0, start_time=0.0, arrival_time=tau)
    trim = SimpleNamespace(body_state=np.array([v1, 0.0, 0.0]), input=np.zeros(2))
    source = SourceConfig("commonroad", "DEU_A9-3_1_T-1", pp_id, 0.2)
    loaded = SimpleNamespace(scenario=SimpleNamespace(source=source,
                                                      target=SimpleNamespace(time=None)))
    reference, _ = plan_trajectory(loaded, plan, SimpleNamespace(trims={"straight_28ms": trim}))
    assert reference["t"] == pytest.approx([0.0, 0.2])
    ahead = np.hypot(reference["X"][1] - start[0], reference["Y"][1] - start[1])
    assert ahead == pytest.approx(state[-1, 0] + v1 * (0.2 - tau))  # 5.610 m, not 5.600
    path = tmp_path / "solution.xml"
    path.write_text(solution_text([(reference, source)]))
    (result,) = check_solution(xml, path)
    assert result.feasible, result.feasibility_message
    assert result.valid_solution, result.valid_solution_message


def test_hostile_solution_xml_is_refused_in_one_line(tmp_path):
    bad = tmp_path / "solution.xml"
    bad.write_text(EXTERNAL.replace("commonRoad", "CommonRoadSolution"))
    res = runner.invoke(app, ["commonroad", "check", str(TUTORIAL), str(bad)])
    assert "DTD" in one_line_error(res)


@pytest.mark.parametrize(("edit", "words"), [
    (lambda s: s.replace("<x>17.2</x>", "<x>nan</x>", 1), "time step 1: position is not finite"),
    (lambda s: re.sub(r"<stState>.*?</stState>\s*", "", s, flags=re.S), "cannot read"),
    (lambda s: re.sub(r"<stTrajectory.*?</stTrajectory>\s*", "", s, flags=re.S),
     "holds no trajectory"),
])
def test_a_solution_with_nan_or_no_states_is_refused_in_one_line(tmp_path, edit, words):
    """Issue 18 §8: NaN states were an internal error, no trajectory at all exited 0."""
    from mplib.adapters.commonroad_solution import solution_text
    from mplib.scenario.schema import SourceConfig

    text = solution_text([(_straight(0.0, steps=2),
                           SourceConfig("commonroad", "ZAM_Tutorial-1_1_T-1", 100, 0.1))])
    bad = tmp_path / "solution.xml"
    bad.write_text(edit(text))
    res = runner.invoke(app, ["commonroad", "check", str(TUTORIAL), str(bad)])
    assert words in one_line_error(res)


def _solved(tmp_path, xml, library):
    """The scenario imported from ``xml`` and a copy of the shipped ``library`` with its
    value function."""
    import shutil

    from mplib.resources import shipped

    scenario, lib = tmp_path / f"{Path(xml).stem}.yaml", tmp_path / "lib.h5"
    res = runner.invoke(app, ["commonroad", "import", str(xml), "--out", str(scenario),
                              "--library", library])
    assert res.exit_code == 0, res.output
    shutil.copy(shipped("library")[library], lib)
    res = runner.invoke(app, ["solve-dp", str(scenario), "--library", str(lib)])
    assert res.exit_code == 0, res.output
    return scenario, lib


@pytest.mark.slow
def test_retimed_tutorial_is_refused_for_the_car_that_cuts_in(tmp_path):
    """ZAM_Tutorial-1_2 at 22 m/s needs a library at that speed (none is shipped): re-timed
    to the shipped dry library's 11 m/s, the car overtaking on the left at 23 m/s cuts into
    the ego's lane about 1 s in. The search in (X, Y, ψ, q, t) sees it (the static plan of
    the previous mplib drove into it, as the checker found) and finds no plan clear of it
    until the goal's time window: an honest refusal, nothing written."""
    xml = tmp_path / "tutorial_11.xml"
    xml.write_text(TUTORIAL.read_text().replace("<exact>22.0</exact>", "<exact>11.0</exact>"))
    scenario, library = _solved(tmp_path, xml, "paper_car_mu090")
    solution = tmp_path / "solution.xml"
    res = runner.invoke(app, ["plan", str(scenario), "--library", str(library), "--solution",
                              str(solution)])
    assert res.exit_code == 3, res.output
    assert "clear of the moving obstacles until the goal's time window [3.5, 4] s" in (
        " ".join(res.output.split()))
    assert not solution.exists()


@pytest.mark.slow
def test_us101_timed_plan_passes_the_checker(tmp_path):
    """USA_US101-3_3 (12 moving cars; goal: t in [3.0, 3.1] s, speed <= 8.6 m/s): the timed
    plan (brake to the 7 m/s trim, coast) is written as planned, without coasting added,
    and commonroad-drivability-checker finds it collision-free, on the road, at the goal."""
    pytest.importorskip("commonroad_dc", reason="needs commonroad-drivability-checker")
    xml = DATA / "USA_US101-3_3_T-1.xml"
    scenario, library = _solved(tmp_path, xml, "paper_car_mu090")
    solution = tmp_path / "solution.xml"
    res = runner.invoke(app, ["plan", str(scenario), "--library", str(library), "--solution",
                              str(solution)])
    assert res.exit_code == 0, res.output
    assert "inside the goal's time interval" in res.output
    res = runner.invoke(app, ["commonroad", "check", str(xml), str(solution), "--json"])
    assert res.exit_code == 0, res.output
    (result,) = json.loads(res.stdout)
    assert result["collision_free"] and result["goal_reached"] and result["enclosed"]
    assert result["min_clearance_m"] > 0


@pytest.mark.slow
def test_us101_time_only_goal_through_traffic_passes_the_checker(tmp_path):
    """USA_US101-3_4 (dev set): be anywhere on the road, clear of 35 cars, at t = 8 s. It was
    refused at import (an obstacle without a prediction); its goal gives J = 0 everywhere,
    so the search dives to the goal's time. The drivability checker's verdict: every part
    passes, valid_solution included."""
    pytest.importorskip("commonroad_dc", reason="needs commonroad-drivability-checker")
    xml = DATA / "dev" / "USA_US101-3_4_T-1.xml"
    scenario, library = _solved(tmp_path, xml, "paper_car_mu090")
    solution = tmp_path / "solution.xml"
    res = runner.invoke(app, ["plan", str(scenario), "--library", str(library), "--solution",
                              str(solution), "--json"])
    assert res.exit_code == 0, res.output
    plan = json.loads(res.stdout)
    assert plan["arrival_time"] == pytest.approx(8.0) and plan["search"]["expansions"] <= 400
    res = runner.invoke(app, ["commonroad", "check", str(xml), str(solution), "--json"])
    assert res.exit_code == 0, res.output
    (result,) = json.loads(res.stdout)
    assert result["passed"] and result["valid_solution"] and result["min_clearance_m"] > 0


def _first_state_error(xml, solution):
    """|Δposition| [m], |Δheading| [rad], |Δspeed| [m/s] of a solution's first state from the
    planning problem's initial state."""
    from mplib.adapters.commonroad import read_commonroad
    from mplib.adapters.commonroad_solution import read_solution

    (init,) = [p.initial_state for p in read_commonroad(xml).planning_problems
               .planning_problem_dict.values()]
    first = read_solution(solution).planning_problem_solutions[0].trajectory.state_list[0]
    return (float(np.hypot(*(first.position - init.position))),
            abs(first.orientation - init.orientation), abs(first.velocity - init.velocity))


@pytest.mark.slow
def test_us101_plan_and_run_start_at_the_exact_initial_state(tmp_path):
    """USA_US101-3_3 starts at 9.65 m/s, between the 7 and 11 m/s trims of paper_car_mu090:
    the plan's first segment is an entry stage, and the solutions of plan and of simulate
    start at the initial position, heading and speed to 1e-6 (before the entry stage they
    started at 11 m/s); the plan's solution is verified by the checker, valid_solution
    included."""
    pytest.importorskip("commonroad_dc", reason="needs commonroad-drivability-checker")
    xml = DATA / "USA_US101-3_3_T-1.xml"
    scenario, library = _solved(tmp_path, xml, "paper_car_mu090")
    planned, driven = tmp_path / "planned.xml", tmp_path / "driven.xml"
    res = runner.invoke(app, ["plan", str(scenario), "--library", str(library), "--solution",
                              str(planned), "--json"])
    assert res.exit_code == 0, res.output
    first = json.loads(res.stdout[:res.stdout.rindex("}") + 1])["segments"][0]
    assert first["kind"] == "entry" and first["start_speed"] == 9.65
    assert max(_first_state_error(xml, planned)) < 1e-6
    res = runner.invoke(app, ["commonroad", "check", str(xml), str(planned), "--json"])
    assert res.exit_code == 0, res.output
    (result,) = json.loads(res.stdout)
    assert result["valid_solution"] and result["feasible"] and result["passed"]
    res = runner.invoke(app, ["simulate", str(scenario), "--library", str(library),
                              "--solution", str(driven), "--json"])
    assert res.exit_code in (0, 4), res.output
    assert max(_first_state_error(xml, driven)) < 1e-6


@pytest.mark.slow
def test_the_plans_solution_starts_at_the_declared_yaw_rate_and_slip_angle(tmp_path):
    """USA_US101-10_2 (tests/data/commonroad/dev) declares 9.34 m/s, a yaw rate of
    -0.01 rad/s and a slip angle of -0.03 rad. The import carries both into ``start``. The
    plan's entry stage starts at them, integrated from the exact state, and ends in its trim
    within END_TOLERANCE. The solution's first state equals the initial state to 1e-6 in
    all five, and the checker verifies it (feasible, valid_solution). Before, the entry
    stage started straight ahead: 0.01 rad/s and 0.03 rad off."""
    pytest.importorskip("commonroad_dc", reason="needs commonroad-drivability-checker")
    import yaml

    from mplib.planning.entry import END_TOLERANCE

    xml = DATA / "dev" / "USA_US101-10_2_T-1.xml"
    scenario, library = _solved(tmp_path, xml, "paper_car_mu090")
    start = yaml.safe_load(scenario.read_text())["start"]
    assert (start["speed"], start["yaw_rate"], start["sideslip"]) == (9.34, -0.01, -0.03)
    planned = tmp_path / "planned.xml"
    res = runner.invoke(app, ["plan", str(scenario), "--library", str(library), "--solution",
                              str(planned), "--json"])
    assert res.exit_code == 0, res.output
    first = json.loads(res.stdout[:res.stdout.rindex("}") + 1])["segments"][0]
    assert first["kind"] == "entry" and first["exact_start"], first
    assert (first["start_yaw_rate"], first["start_sideslip"]) == (-0.01, -0.03)
    assert first["entry_end_error"] <= END_TOLERANCE
    res = runner.invoke(app, ["commonroad", "check", str(xml), str(planned), "--json"])
    assert res.exit_code == 0, res.output
    (result,) = json.loads(res.stdout)
    assert set(result["start_error"]) == {"position_m", "orientation_rad", "velocity_mps",
                                          "yaw_rate_radps", "slip_angle_rad"}
    assert max(result["start_error"].values()) < 1e-6, result["start_error"]
    assert result["feasible"] and result["valid_solution"] and result["passed"], result


@pytest.mark.slow
def test_a_declared_yaw_rate_and_slip_angle_start_the_run_and_its_solution(tmp_path):
    """USA_US101-3_3 with its initial state yawing at 0.03 rad/s and sliding at 0.01 rad
    (the file declares 0): the import carries both into ``start``, and the solution of
    simulate, the plant's true states, starts with them (1e-6), the position, heading and
    speed still exact (commonroad-io drops both from an initial state without an
    acceleration, as this one is: the import reads them from the XML)."""
    import yaml

    from mplib.adapters.commonroad_solution import read_solution

    text = (DATA / "USA_US101-3_3_T-1.xml").read_text()
    for old, new in [("<yawRate>\n        <exact>-0.0000</exact>",
                      "<yawRate>\n        <exact>0.03</exact>"),
                     ("<slipAngle>\n        <exact>0.0000</exact>",
                      "<slipAngle>\n        <exact>0.01</exact>")]:
        assert text.count(old) == 1
        text = text.replace(old, new)
    xml = tmp_path / "USA_US101-3_3_T-1.xml"
    xml.write_text(text)
    scenario, library = _solved(tmp_path, xml, "paper_car_mu090")
    start = yaml.safe_load(scenario.read_text())["start"]
    assert (start["yaw_rate"], start["sideslip"]) == (0.03, 0.01)
    driven = tmp_path / "driven.xml"
    res = runner.invoke(app, ["simulate", str(scenario), "--library", str(library),
                              "--solution", str(driven), "--json"])
    assert res.exit_code in (0, 4), res.output
    assert max(_first_state_error(xml, driven)) < 1e-6
    first = read_solution(driven).planning_problem_solutions[0].trajectory.state_list[0]
    assert first.yaw_rate == pytest.approx(0.03, abs=1e-6)
    assert first.slip_angle == pytest.approx(0.01, abs=1e-6)


@pytest.mark.slow
def test_simulate_solution_writes_the_executed_trajectory_and_it_round_trips(tmp_path):
    """The re-timed tutorial (as above) driven in the closed loop: the solution file holds the
    plant's true states at the scenario's time step from t = 0 (every second control step),
    read back equal; mplib commonroad check reads it and judges it (a collision may be
    reported: the test asserts the round trip, not the outcome)."""
    import shutil

    import h5py

    from mplib.adapters.commonroad_solution import read_solution
    from mplib.resources import shipped

    xml = tmp_path / "tutorial_11.xml"
    xml.write_text(TUTORIAL.read_text().replace("<exact>22.0</exact>", "<exact>11.0</exact>"))
    scenario, solution = tmp_path / "tutorial_11.yaml", tmp_path / "solution.xml"
    res = runner.invoke(app, ["commonroad", "import", str(xml), "--out", str(scenario),
                              "--library", "paper_car_mu090"])
    assert res.exit_code == 0, res.output
    library, run = tmp_path / "lib.h5", tmp_path / "run.h5"
    shutil.copy(shipped("library")["paper_car_mu090"], library)
    res = runner.invoke(app, ["solve-dp", str(scenario), "--library", str(library)])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["simulate", str(scenario), "--library", str(library),
                              "--solution", str(solution), "--out", str(run), "--json"])
    assert res.exit_code in (0, 4), res.output
    with h5py.File(run, "r") as f:
        t, state = f["log/t"][()], f["log/state"][()]
        steer = f["log/front_steer"][()]
        if len(t) % 2 == 0:  # the state after the last step falls on a time step: it ends it
            t, state = np.r_[t, 0.05 * len(t)], np.vstack([state, f.attrs["final_state"]])
            steer = np.r_[steer, steer[-1]]
    (pps,) = read_solution(solution).planning_problem_solutions
    states = pps.trajectory.state_list
    rows = np.arange(0, len(t), 2)  # time step 0.1 s = 2 control periods of 0.05 s
    assert len(states) == len(rows) > 10
    assert [s.time_step for s in states] == list(range(len(rows)))
    np.testing.assert_allclose(0.1 * np.array([s.time_step for s in states]), t[rows],
                               atol=1e-9)
    np.testing.assert_allclose([s.position for s in states], state[rows, :2], atol=1e-9)
    np.testing.assert_allclose([s.orientation for s in states], np.unwrap(state[rows, 2]),
                               atol=1e-9)
    np.testing.assert_allclose([s.velocity for s in states],
                               np.hypot(state[rows, 3], state[rows, 4]), atol=1e-9)
    np.testing.assert_allclose([s.steering_angle for s in states], steer[rows], atol=1e-9)
    res = runner.invoke(app, ["commonroad", "check", str(xml), str(solution), "--json"])
    assert res.exit_code in (0, 3), res.output
    (checked,) = json.loads(res.stdout)
    assert checked["states"] == len(rows)


def test_simulate_solution_is_refused_before_the_run(tmp_path):
    out = tmp_path / "solution.xml"
    res = runner.invoke(app, ["simulate", "corner_drift", "--solution", str(out)])
    assert "names no CommonRoad source" in one_line_error(res)
    res = runner.invoke(app, ["simulate", "corner_drift", "--solution", str(tmp_path / "s.txt")])
    assert "expected a file name ending in .xml" in one_line_error(res)
    res, scenario = _import(tmp_path, TUTORIAL)  # a time step the control period cannot meet:
    assert res.exit_code == 0, res.output
    scenario.write_text(scenario.read_text().replace("time_step: 0.1}", "time_step: 0.03}"))
    res = runner.invoke(app, ["simulate", str(scenario), "--library", "paper_car_mu090",
                              "--solution", str(out)])
    assert "not a whole multiple of the control period" in one_line_error(res)
    assert not out.exists()


def test_plan_solution_needs_an_imported_scenario_and_says_so_before_planning(tmp_path):
    out = tmp_path / "solution.xml"
    res = runner.invoke(app, ["plan", "corner_drift", "--solution", str(out)])
    assert "names no CommonRoad source" in one_line_error(res)
    assert not out.exists()


def test_several_planning_problems_need_an_id_and_the_id_picks_one(tmp_path):
    text = TUTORIAL.read_text()
    start = text.index('<planningProblem id="100">')
    end = text.index("</planningProblem>") + len("</planningProblem>")
    second = text[start:end].replace('id="100"', 'id="101"').replace(
        "<x>15.0</x>", "<x>20.0</x>", 1)
    path = tmp_path / "two.xml"
    path.write_text(text[:end] + second + text[end:])
    res, out = _import(tmp_path, path)
    assert "2 planning problems (100, 101)" in one_line_error(res)
    assert not out.exists()
    res, out = _import(tmp_path, path, "--planning-problem", "101")
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["planning_problem"] == 101 and summary["start"]["pose"][0] == 20.0


def test_needed_speeds_reach_the_goal_in_its_time():
    """Regression: a scenario's needed speeds were only the initial speed and the goal's
    interval, so a start near rest with a goal 40 m on planned with the trims near rest only
    and could not arrive (USA_Peach-4_6: 1.8 m/s, goal at 6.7 s)."""
    from mplib.adapters.commonroad import LAUNCH_ACCEL_MPS2, needed_speeds

    start, centre = [0.0, 0.0, 0.0], np.array([30.0, 40.0])  # 50 m away
    for v0, t in ((0.0, 10.0), (1.8, 8.0)):
        lo, hi = needed_speeds(v0, {"time": [t, t]}, start, centre)
        assert lo == v0
        # accelerating to hi, then cruising at hi, covers the distance in the time
        assert hi * t - (hi - v0) ** 2 / (2 * LAUNCH_ACCEL_MPS2) == pytest.approx(50.0)
    # a fast start slows to the mean speed; the goal's own interval is kept
    assert needed_speeds(20.0, {"time": [5.0, 10.0]}, start, centre) == (5.0, 20.0)
    assert needed_speeds(3.0, {"speed": [4.0, 9.0]}, start, centre) == (3.0, 9.0)
    # too far for that launch: the constant acceleration over the whole time
    assert needed_speeds(0.0, {"time": [4.0, 4.0]}, start, centre) == (0.0, 25.0)
    # no position, or no time: the goal says nothing about the speed on the way
    assert needed_speeds(7.0, {"time": [0.0, 8.0]}, start, None) == (7.0, 7.0)
    assert needed_speeds(7.0, {}, start, centre) == (7.0, 7.0)


# --- several planning problems in one file (issue 21 §4) --------------------------------

TWO_PROBLEMS = DATA / "synthetic" / "ZAM_LowSpeed-1_1_T-1.xml"
"""Planning problem 1 at rest at (8, 0), 2 at 0.4 m/s at (8, 3.5); see make_low_speed.py."""


def _two_problem_parts(rest_vx=0.0):
    from mplib.scenario.schema import SourceConfig

    at_rest = _straight(0.0, speed=0.0, steps=21, x0=8.0)
    at_rest["vx"] = np.full(21, rest_vx)
    rolling = _straight(3.5, speed=0.4, steps=21, x0=8.0)
    return [(at_rest, SourceConfig("commonroad", "ZAM_LowSpeed-1_1_T-1", 1, 0.1)),
            (rolling, SourceConfig("commonroad", "ZAM_LowSpeed-1_1_T-1", 2, 0.1))]


def test_one_solution_file_holds_every_problem_and_check_reports_each(tmp_path):
    from mplib.adapters.commonroad_solution import read_solution, solution_text

    path = tmp_path / "both.xml"
    path.write_text(solution_text(_two_problem_parts()))
    written = read_solution(path).planning_problem_solutions
    assert [p.planning_problem_id for p in written] == [1, 2]
    assert [p.trajectory.state_list[0].velocity for p in written] == pytest.approx([0.0, 0.4])
    res = runner.invoke(app, ["commonroad", "check", str(TWO_PROBLEMS), str(path), "--json"])
    assert res.exit_code == 3  # neither reaches its goal 30 m ahead in 2 s
    results = json.loads(res.stdout)
    assert [r["planning_problem"] for r in results] == [1, 2]
    for r in results:
        assert r["start_error"] == {"position_m": 0.0, "orientation_rad": 0.0,
                                    "velocity_mps": pytest.approx(0.0, abs=1e-12),
                                    "yaw_rate_radps": 0.0, "slip_angle_rad": 0.0}
        assert r["collision_free"] and r["enclosed"] and not r["goal_reached"]
        assert "All planning problems" not in r["valid_solution_message"]
    assert "no trajectory for planning problem" not in res.stderr


def test_check_names_the_planning_problems_a_solution_lacks(tmp_path):
    from mplib.adapters.commonroad_solution import solution_text

    path = tmp_path / "one.xml"
    path.write_text(solution_text(_two_problem_parts()[1:]))
    res = runner.invoke(app, ["commonroad", "check", str(TWO_PROBLEMS), str(path)])
    assert res.exit_code == 3
    assert "no trajectory for planning problem(s) 1" in " ".join(res.stderr.split())
    assert "--planning-problem all" in res.stderr


def test_a_rest_state_is_written_with_zero_sideslip_not_pi(tmp_path):
    """At rest the plan's ẋ can be -1e-17: atan2 gave β = π, and the checker refused the
    start as another state than the initial one (slip_angle 0 expected)."""
    from mplib.adapters.commonroad_solution import read_solution, solution_text, st_speed

    assert st_speed(-1e-17, 0.0) == (pytest.approx(0.0, abs=1e-16), 0.0)
    assert st_speed(5.0, 0.5) == pytest.approx((np.hypot(5.0, 0.5), np.arctan2(0.5, 5.0)))
    speed, beta = st_speed(-2.0, 0.2)  # rolling backwards: the ST model's v < 0
    assert speed == pytest.approx(-np.hypot(2.0, 0.2)) and beta == pytest.approx(-0.1, abs=1e-3)
    path = tmp_path / "rest.xml"
    path.write_text(solution_text(_two_problem_parts(rest_vx=-1e-17)))
    (rest, _) = read_solution(path).planning_problem_solutions
    assert {s.slip_angle for s in rest.trajectory.state_list} == {0.0}
    res = runner.invoke(app, ["commonroad", "check", str(TWO_PROBLEMS), str(path), "--json"])
    assert "slip_angle" not in json.loads(res.stdout)[0]["valid_solution_message"]


def test_a_solution_of_one_problem_twice_or_of_two_scenarios_is_refused():
    from mplib.adapters.commonroad import CommonRoadError
    from mplib.adapters.commonroad_solution import solution_text
    from mplib.scenario.schema import SourceConfig

    (one, source), _ = _two_problem_parts()
    with pytest.raises(CommonRoadError, match="one of them twice"):
        solution_text([(one, source), (one, source)])
    other = SourceConfig("commonroad", "ZAM_Tutorial-1_1_T-1", 100, 0.1)
    with pytest.raises(CommonRoadError, match="of one scenario"):
        solution_text([(one, source), (one, other)])


@pytest.mark.parametrize(("args", "words"), [
    (["plan", "corner_drift", "--planning-problem", "all"], "only for a CommonRoad .xml"),
    (["plan", str(TWO_PROBLEMS), "--planning-problem", "two", "--library", "x.h5"],
     "expected an id or 'all'"),
    (["plan", str(TWO_PROBLEMS), "--planning-problem", "all", "--from", "1,2,0,straight"],
     "--from: applies to one planning problem"),
    (["simulate", str(TWO_PROBLEMS), "--planning-problem", "all", "--out", "run.h5"],
     "--out: a run file holds one run"),
])
def test_planning_problem_all_is_refused_where_it_has_no_meaning(tmp_path, args, words):
    assert words in one_line_error(runner.invoke(app, args))
