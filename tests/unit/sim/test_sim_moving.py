"""The closed loop with moving obstacles: their clearance at the same time in the summary and
the expectations, the pictures and the run file, and a car crossing the ego's lane that a
planner seeing it avoids and a blind one hits (tests/data/moving_crossing.yaml)."""

import math
import shutil
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from mplib.pipeline import solve_dp
from mplib.planning.geometry import Footprint
from mplib.planning.moving import MovingObstacle, MovingObstacles
from mplib.plots.moving import snapshot_times
from mplib.resources import shipped
from mplib.scenario.load import load_scenario
from mplib.sim.closed_loop import (
    RunLog,
    SimResult,
    _moving_summary,
    moving_clearances,
    simulate,
    steps_per,
)
from mplib.sim.expect import check_expect
from mplib.sim.settings import ExpectConfig
from mplib.sim.summary import ObstacleAt
from tests.helpers import sample_summary
from tests.paths import DATA

CROSSING = DATA / "moving_crossing.yaml"
SQUARE = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])


def test_moving_clearance_is_the_body_distance_at_the_same_time():
    """A 2 m square coming at 3 m/s along X towards a 4.8 m body parked at the origin: its
    near edge at 13 − 1 − 3(t − 1), the body's front at 2.4 m (its covering circles reach
    1.6 + 1.24 m, 0.44 m further: that is not the measure)."""
    fp = Footprint(4.8, 1.9)
    square = MovingObstacle(SQUARE, 0.0, 1.0, 1.0, np.array([[13.0, 0.0, 0.0],
                                                              [10.0, 0.0, 0.0],
                                                              [7.0, 0.0, 0.0]]))
    times = np.array([0.5, 1.0, 1.5, 2.0, 3.5])
    clear = moving_clearances(np.zeros((5, 3)), times, MovingObstacles([square]), fp)
    edge = 13.0 - 1.0 - 3.0 * (times - 1.0)
    expected = np.where((times >= 1.0) & (times <= 3.0), edge - 2.4, np.inf)
    assert clear.shape == (5, 1)
    np.testing.assert_allclose(clear[:, 0], expected, atol=1e-12)


def test_moving_clearance_is_shapelys_distance_of_the_body_to_rectangles_and_discs():
    """Random body poses against a turned rectangle and a disc, each at its own pose: the
    clearance equals shapely's distance between the body polygon and the obstacle's where
    they are apart, and is ≤ 0 exactly where they intersect. Against a polygon that is no
    rectangle it is the covering circles' distance, a lower bound of shapely's."""
    shapely = pytest.importorskip("shapely")
    from shapely.affinity import rotate, translate

    fp = Footprint(4.5, 1.6)
    rng = np.random.default_rng(7)
    poses = np.c_[rng.uniform(-8, 8, (400, 2)), rng.uniform(-np.pi, np.pi, 400)]
    times = np.zeros(len(poses))
    box = MovingObstacle(np.array([[-2.0, -0.9], [2.5, -0.9], [2.5, 0.9], [-2.0, 0.9]]), 0.0,
                         0.0, 1.0, np.array([[0.5, -0.3, 0.6]]))
    disc = MovingObstacle(np.array([[0.4, 0.0]]), 1.1, 0.0, 1.0, np.array([[-1.0, 2.0, 1.0]]))
    triangle = MovingObstacle(np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 2.0]]), 0.0, 0.0, 1.0,
                              np.array([[1.0, 1.0, 0.3]]))

    def placed(shape, pose):
        return translate(rotate(shape, pose[2], origin=(0, 0), use_radians=True), *pose[:2])

    body = shapely.box(-fp.length / 2, -fp.width / 2, fp.length / 2, fp.width / 2)
    for obstacle, shape in [(box, shapely.Polygon(box.vertices)),
                            (disc, shapely.Point(disc.vertices[0]).buffer(disc.radius, 2048))]:
        clear = moving_clearances(poses, times, MovingObstacles([obstacle]), fp)[:, 0]
        there = placed(shape, obstacle.poses[0])
        truth = np.array([placed(body, p).distance(there) for p in poses])
        hit = np.array([placed(body, p).intersects(there) for p in poses])
        assert hit.any() and (~hit).any()
        np.testing.assert_array_equal(clear <= 0, hit)
        # the disc is a 2048-gon for shapely: within its chord error
        np.testing.assert_allclose(clear[~hit], truth[~hit], atol=1e-5)
    clear = moving_clearances(poses, times, MovingObstacles([triangle]), fp)[:, 0]
    there = placed(shapely.Polygon(triangle.vertices), triangle.poses[0])
    circles = np.array([there.exterior.distance(shapely.Point(c)) *
                        (-1 if there.contains(shapely.Point(c)) else 1)
                        for c in fp.circle_centres(poses).reshape(-1, 2)]).reshape(-1, fp.n)
    np.testing.assert_allclose(clear, circles.min(axis=1) - fp.radius, atol=1e-9)
    truth = np.array([placed(body, p).distance(there) for p in poses])
    assert np.all(clear <= truth + 1e-9)


def test_moving_summary_names_the_nearest_and_the_first_colliding_obstacle():
    clear = np.array([[5.0, np.inf], [0.3, 2.0], [-0.1, -0.4], [-0.2, 1.0]])
    times = np.array([0.0, 0.1, 0.2, 0.3])
    s = _moving_summary(clear, times, [2, 5])  # the scenario's obstacles 2 and 5 move
    assert s.count == 2 and s.collision
    assert s.min_clearance_m == -0.4 and s.nearest == ObstacleAt(obstacle=5, t_s=0.2)
    assert s.first_collision == ObstacleAt(obstacle=2, t_s=0.2)
    never = _moving_summary(np.full((3, 1), np.inf), times[:3], [0])  # never present
    assert never.min_clearance_m is None and not never.collision
    assert _moving_summary(np.empty((3, 0)), times[:3], []) is None


def test_a_collision_with_a_moving_obstacle_misses_the_no_collision_expectation():
    clear = np.array([[1.0], [-0.05]])
    moving = _moving_summary(clear, np.array([0.0, 0.05]), [0])
    summary = replace(sample_summary(), collision=moving.collision,
                      min_clearance_m=moving.min_clearance_m, moving_obstacles=moving)
    misses = check_expect(ExpectConfig(collision=False, min_clearance_m_min=0.0), summary)
    assert [m.key for m in misses] == ["collision", "min_clearance_m_min"]


def test_sampled_takes_the_states_at_the_time_steps_and_refuses_other_steps():
    def row(k):
        return np.r_[k, 2.0 * k, 0.1 * k, 11.0, 0.0, 0.01 * k]

    log = RunLog()
    for k in range(6):  # steps at 0, 0.05, …, 0.25 s; the state after the last at 0.3 s
        log.t.append(0.05 * k)
        log.state.append(row(k))
        log.front_steer.append(0.001 * k)
    log.final_state = row(6)
    scenario = SimpleNamespace(scenario=SimpleNamespace(sim=SimpleNamespace(control_dt=0.05)))
    result = SimResult(log, {}, scenario, Path("lib.h5"), None)
    out = result.sampled(0.1)
    np.testing.assert_allclose(out["t"], [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(out["X"], [0, 2, 4, 6])  # the final state ends it
    np.testing.assert_allclose(out["Y"], [0, 4, 8, 12])
    np.testing.assert_allclose(out["front_steer"], [0, 0.002, 0.004, 0.005])
    np.testing.assert_allclose(result.sampled(0.15)["X"], [0, 3, 6])
    np.testing.assert_allclose(result.sampled(0.2)["X"], [0, 4])  # 0.3 s is no time step
    assert steps_per(0.2, 0.05) == 4
    for bad in (0.04, 0.125):
        with pytest.raises(ValueError, match="not a whole multiple"):
            result.sampled(bad)


@pytest.mark.parametrize("t_end, expected", [(3.2, [0, 1, 2, 3]), (0.3, [0.0, 0.1, 0.2, 0.3]),
                                             (11.0, [0, 2, 4, 6, 8, 10])])
def test_snapshot_times_are_a_round_step_apart_from_zero(t_end, expected):
    np.testing.assert_allclose(snapshot_times(t_end), expected)


# --------------------------------------------------------------------------- closed loop


@pytest.fixture(scope="module")
def crossing(tmp_path_factory):
    """The crossing-car scenario, solved on a copy of the dry library, run twice: with the
    planner given the moving car, and with a planner blind to it."""
    lib = tmp_path_factory.mktemp("moving") / "lib.h5"
    shutil.copy(shipped("library")["paper_car_mu090"], lib)
    solve_dp(CROSSING, lib)
    loaded = load_scenario(CROSSING)
    return {"seeing": simulate(loaded, lib),
            "blind": simulate(loaded, lib, planner_sees_moving=False), "library": lib}


def _exact_clearances(result) -> tuple[np.ndarray, np.ndarray]:
    """Independently of the summary: for every logged step, shapely's distance between the
    body rectangle at the logged true pose and the moving car where it is then
    (``MovingObstacle.at``), and whether they intersect; ∞ and False while it is absent."""
    shapely = pytest.importorskip("shapely")
    scen = result.scenario.scenario
    (car,) = scen.world.moving.items
    vehicle = result.planner.lib.vehicle
    length, width = float(vehicle["length_m"]), float(vehicle["width_m"])
    log = result.log.arrays()
    exact, hit = np.full(len(log["t"]), np.inf), np.zeros(len(log["t"]), bool)
    half = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * [length / 2, width / 2]
    for k, (t, pose) in enumerate(zip(log["t"], log["state"][:, :3], strict=True)):
        there = car.at(float(t))
        if there is None:
            continue
        c, s = math.cos(pose[2]), math.sin(pose[2])
        body = shapely.Polygon(pose[:2] + half @ np.array([[c, s], [-s, c]]))
        other = shapely.Polygon(there.polygon.vertices)
        exact[k], hit[k] = body.distance(other), body.intersects(other)
    return exact, hit


@pytest.mark.slow
def test_a_planner_blind_to_the_crossing_car_hits_it_and_the_summary_says_so(crossing):
    s = crossing["blind"].summary
    assert s.collision and s.moving_obstacles.collision
    hit = s.moving_obstacles.first_collision
    assert hit.obstacle == 0 and 3.0 <= hit.t_s <= 4.0  # when it is in the ego's lane
    assert not s.expect_met
    assert {m.key for m in s.expect_misses} == {"collision", "min_clearance_m_min"}
    _, touching = _exact_clearances(crossing["blind"])
    assert touching.any()  # the bodies themselves overlap


@pytest.mark.slow
def test_the_timed_planner_avoids_the_crossing_car(crossing):
    """The planner judges the moving car with the body rectangle where the covering circles
    find it too close (issue 21), and the summary measures it so too: the scenario's
    ``expect:`` (no collision, clearance ≥ 0.05 m) holds, and the body, checked
    independently at every logged step, never touches the car."""
    s = crossing["seeing"].summary
    assert s.reached_target and not s.left_road
    assert s.expect_met, s.expect_misses
    exact, touching = _exact_clearances(crossing["seeing"])
    assert not touching.any() and exact.min() >= 0.05


@pytest.mark.slow
@pytest.mark.parametrize("run", ["seeing", "blind"])
def test_the_summary_clearance_is_an_independent_check_of_the_body(crossing, run):
    """The summary's moving-obstacle clearance is shapely's distance of the logged body to
    the car where they are apart, at the step it names; its first collision is the first
    step at which shapely finds them intersecting."""
    result = crossing[run]
    moving = result.summary.moving_obstacles
    exact, touching = _exact_clearances(result)
    clear = moving_clearances(result.log.arrays()["state"][:, :3], result.log.arrays()["t"],
                              result.scenario.scenario.world.moving, result.scenario.scenario
                              .build_footprint(*(float(result.planner.lib.vehicle[key])
                                                 for key in ("length_m", "width_m"))))[:, 0]
    np.testing.assert_array_equal(clear <= 0, touching)
    np.testing.assert_allclose(clear[~touching], exact[~touching], atol=1e-9)
    if touching.any():
        first = int(np.flatnonzero(touching)[0])
        assert moving.first_collision.t_s == pytest.approx(result.log.t[first])
        assert moving.min_clearance_m <= 0
    else:
        assert moving.first_collision is None
        assert moving.min_clearance_m == pytest.approx(exact.min(), abs=1e-9)
        k = int(np.argmin(exact))
        assert moving.nearest.t_s == pytest.approx(result.log.t[k])


@pytest.mark.slow
def test_the_run_file_keeps_the_moving_car_and_the_picture_draws_it(crossing, tmp_path):
    from mplib.plots.sim import plot_run
    from mplib.scenario.runfile import read_run, write_run

    result = crossing["blind"]
    path = write_run(tmp_path / "run.h5", result)
    back = read_run(path)
    (car,) = back.scenario.world.moving.items
    (original,) = result.scenario.scenario.world.moving.items
    np.testing.assert_array_equal(car.poses, original.poses)
    assert (car.t0, car.dt) == (original.t0, original.dt)
    assert back.summary.moving_obstacles == result.summary.moving_obstacles
    np.testing.assert_array_equal(back.log["front_steer"], result.log.arrays()["front_steer"])
    pictures = plot_run(back, tmp_path / "png")
    assert all(p.stat().st_size > 0 for p in pictures)


@pytest.mark.slow
def test_a_run_that_starts_in_a_time_only_goal_still_drives_its_plan(tmp_path):
    """A time-only goal whose interval holds t = 0 over the whole road (DEU_A9's): the
    plan has a stage, and the run ends only when the plan it follows ends (not at its first
    step), so its trajectory is a CommonRoad solution of several time steps."""
    import yaml

    data = yaml.safe_load(CROSSING.read_text())
    data.update(name="start_in_goal", obstacles=[],
                target={"x": [100.0, 300.0], "y": [-1.0, 4.5], "time": [0.0, 2.0]})
    data["sim"] = {**data.get("sim", {}), "duration": 3.0}
    scenario = tmp_path / "start_in_goal.yaml"
    scenario.write_text(yaml.safe_dump(data))
    lib = tmp_path / "lib.h5"
    shutil.copy(shipped("library")["paper_car_mu090"], lib)
    solve_dp(scenario, lib)
    result = simulate(load_scenario(scenario), lib)
    s = result.summary
    shortest = min(t for t in data["grid"]["coast_times"] if t > 0)
    assert s.reached_target and shortest - 1e-9 <= s.time_to_target_s <= 2.0
    assert len(result.sampled(0.1)["t"]) >= 1 + round(shortest / 0.1)
