"""solve-dp's fast paths (issue 20) give today's values bit for bit: the target test that
tests each position once, the tiled road-clearance raster, and the stage times recorded."""

import json

import numpy as np
import pytest

from mplib.library.schema import value_function_file
from mplib.planning import geometry
from mplib.planning.dp import cell_target, product_cell_target
from mplib.planning.fields import rasterise
from mplib.planning.geometry import (
    Obstacles,
    Polygon,
    Region,
    Road,
    TargetSet,
    raster_signed_distance,
    target_set_contains,
)
from tests import paths

OUTER = [[0.0, 0.0], [30.0, 0.0], [30.0, 4.0], [12.0, 9.0], [12.0, 20.0], [8.0, 20.0],
         [8.0, 6.0], [0.0, 6.0]]
HOLE = [[2.0, 2.0], [5.0, 2.0], [5.0, 4.0], [2.0, 4.0]]
ISLAND = [[20.0, 10.0], [24.0, 10.0], [22.0, 14.0]]


def _count_pairs(monkeypatch) -> list[int]:
    """Record the (point, edge) pairs every distance and crossing test evaluates."""
    pairs = [0]
    closest, crossings = geometry._closest_on_segments, geometry._crossings

    def counted_closest(points, a, *rest):
        pairs[0] += len(points) * len(a)
        return closest(points, a, *rest)

    def counted_crossings(points, a, b):
        pairs[0] += len(points) * len(a)
        return crossings(points, a, b)

    monkeypatch.setattr(geometry, "_closest_on_segments", counted_closest)
    monkeypatch.setattr(geometry, "_crossings", counted_crossings)
    return pairs


@pytest.mark.parametrize("tile", [1, 3, 8, 32])
def test_tiled_clearance_equals_the_brute_force_distance_bit_for_bit(tile):
    region = Region([OUTER, HOLE, ISLAND])
    # nodes on the vertices and along the edges (x = 0, 2, 5, 8, 12, 30; y = 0, 2, 4, 6, 20):
    # the boundary cases of the crossing test and of the nearest edge
    xs, ys = np.arange(-2.0, 32.01, 0.25), np.arange(-3.0, 23.01, 0.25)
    pts = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    assert np.array_equal(raster_signed_distance(region.rings, xs, ys, tile),
                          region.signed_distance(pts))


def test_tiled_clearance_tests_far_fewer_pairs_than_every_node_against_every_edge(monkeypatch):
    region = Region([OUTER, HOLE, ISLAND])
    xs, ys = np.arange(-2.0, 32.01, 0.1), np.arange(-3.0, 23.01, 0.1)
    pairs = _count_pairs(monkeypatch)
    raster_signed_distance(region.rings, xs, ys)
    brute = 2 * xs.size * ys.size * sum(len(r.vertices) for r in region.rings)
    assert pairs[0] < brute / 3


def test_rasterise_of_an_area_road_equals_the_brute_force_fields():
    road = Road.from_area([OUTER, HOLE], [[0.5, 1.0], [29.0, 1.0]])
    args = (road, Obstacles(), road.centerline, np.array([-3.0, -3.0]),
            np.array([33.0, 23.0]), 0.2)
    fast, brute = rasterise(*args), rasterise(*args, brute_force=True)
    assert np.array_equal(fast.data, brute.data)
    assert np.array_equal(fast.origin, brute.origin)


def _cell_poses():
    x, y, psi = np.arange(0.0, 20.0, 1.0), np.arange(0.0, 10.0, 1.0), np.radians(
        np.arange(-180.0, 180.0, 10.0))[1:]
    poses = np.stack(np.meshgrid(x, y, psi, indexing="ij"), axis=-1).reshape(-1, 3)
    return x, y, psi, poses


def test_the_cell_target_test_equals_the_reference_and_tests_each_position_once(monkeypatch):
    x, y, psi, poses = _cell_poses()
    polygons = [[[4.0, 2.0], [9.5, 2.5], [9.0, 6.0], [4.5, 5.5]], HOLE]
    box, heading = ([2.0, 12.0], [0.0, 8.0]), [-0.5, 1.0]

    reference = cell_target(lambda p: target_set_contains(*box, heading, polygons, p,
                                                          reference=True), x, y, psi)(poses)
    tested = [0]
    contains = Polygon.contains

    def counted(self, points):
        tested[0] += np.asarray(points).reshape(-1, 2).shape[0]
        return contains(self, points)

    monkeypatch.setattr(Polygon, "contains", counted)
    fast = product_cell_target(TargetSet(*box, heading, polygons), x, y, psi)(poses)
    assert np.array_equal(fast, reference) and 0 < fast.sum() < fast.size
    # 3 × 3 positions per column at most, each tested once per polygon (27 × 35 asked)
    assert tested[0] <= len(polygons) * 9 * x.size * y.size
    node = target_set_contains(*box, heading, polygons, poses)
    assert np.array_equal(node, target_set_contains(*box, heading, polygons, poses,
                                                    reference=True))


def test_a_target_set_of_a_single_pose_keeps_its_shape():
    inside = target_set_contains([0.0, 1.0], [0.0, 1.0], None, [[[0, 0], [1, 0], [0, 1]]],
                                 [0.2, 0.2, 0.0])
    assert inside.shape == () and bool(inside)


DATA = paths.DATA / "commonroad"


@pytest.fixture(scope="module")
def lanker(tmp_path_factory):
    """USA_Lanker-1_1 (an area road with a goal polygon) imported for the shipped
    paper_car_mu090, and that library."""
    pytest.importorskip("commonroad", reason="needs the extra mplib[commonroad]")
    from typer.testing import CliRunner

    from mplib.cli import app
    from mplib.library import read_library
    from mplib.resources import shipped
    from mplib.scenario.load import load_scenario

    out = tmp_path_factory.mktemp("lanker") / "lanker.yaml"
    res = CliRunner().invoke(app, ["commonroad", "import", str(DATA / "USA_Lanker-1_1_T-1.xml"),
                                   "--out", str(out), "--library", "paper_car_mu090"])
    assert res.exit_code == 0, res.output
    return load_scenario(out), read_library(shipped("library")["paper_car_mu090"])


def test_commonroad_problem_fast_equals_reference(lanker):
    from mplib.planning.dp import free_cells
    from mplib.planning.fields import measured_reach
    from mplib.planning.problem import value_problem

    loaded, lib = lanker
    assert loaded.scenario.target.polygons  # the cell test goes through the polygon path
    fast, reference = (value_problem(lib, loaded, reference=r) for r in (False, True))
    # the fast rasters measure the tiles the footprint can reach; the others hold a bound
    data, whole = fast.costs.fields.data, reference.costs.fields.data
    measured = ~np.isnan(data[1])
    assert 0.1 < 1 - measured.mean() < 0.9
    assert np.array_equal(data[:, measured], whole[:, measured])
    reach = measured_reach(fast.costs.offsets, fast.costs.fields.step)
    bound = data[0, ~measured]
    assert np.all(bound >= whole[0, ~measured]) and np.all(bound < -reach)
    assert np.isnan(data[2:, ~measured]).all()
    assert np.array_equal(fast.area.columns, reference.area.columns)
    assert np.array_equal(free_cells(fast), free_cells(reference))
    targets = fast.target_cells()
    assert np.array_equal(targets, reference.target_cells()) and targets.any()


@pytest.mark.slow
def test_commonroad_value_function_fast_equals_reference_and_records_its_stages(lanker,
                                                                                tmp_path):
    import shutil

    import h5py

    from mplib.pipeline import STAGES, solve_dp
    from mplib.resources import shipped

    loaded, _ = lanker
    library = tmp_path / "lib.h5"
    shutil.copy(shipped("library")["paper_car_mu090"], library)
    fast = solve_dp(loaded, library)
    reference = solve_dp(loaded, library, reference=True, write=False)
    assert np.array_equal(fast.value.J, reference.value.J)
    assert np.array_equal(fast.value.best_action, reference.value.best_action)
    assert list(fast.stage_times) == list(STAGES) and all(
        s > 0 for s in fast.stage_times.values())
    with h5py.File(value_function_file(library, loaded.scenario.name)) as f:
        stored = json.loads(f[f"value_functions/{loaded.scenario.name}"].attrs["stage_times_s"])
    assert list(stored) == list(STAGES)
    assert stored["sweeps"] == round(fast.stage_times["sweeps"], 3)


def test_evaluate_placing_only_the_live_placements_equals_placing_every_sample(lanker):
    """evaluate places each chunk of samples only for the placements still alive; the
    numbers must be those of placing every sample of every start and checking them all."""
    from mplib.planning.geometry import place_path, wrap_angle
    from mplib.planning.problem import value_problem

    loaded, lib = lanker
    problem = value_problem(lib, loaded)
    costs = problem.costs
    cells = np.random.default_rng(3).choice(problem.n_cells, 3000, replace=False)
    starts = problem.cell_poses(cells)
    checked = 0
    for q in problem.trims:
        for action in problem.actions[q][::3]:
            cost, feasible, end, _ = costs.evaluate(starts, action)
            world = place_path(starts, action.path)
            f = costs.fields.sample(costs.centres(world), slice(0, 2))
            ok = np.all((f[0] >= costs.radius) & (f[1] >= costs.radius), axis=(1, 2))
            assert np.array_equal(feasible, ok)
            assert np.array_equal(end[:, :2], world[:, -1, :2])
            assert np.array_equal(end[:, 2], wrap_angle(world[:, -1, 2]))
            assert np.all(np.isinf(cost[~ok]))
            if not ok.any():
                continue
            w = world[ok]
            ref = costs.fields.sample(w[..., :2], slice(1, 5))
            expected = costs._stage_cost(w, action.body, action.times, ref[1:], ref[0, :, 0],
                                         np.float64(action.alpha_max),
                                         np.bool_(action.kind == "coast"))
            assert np.array_equal(cost[ok], expected)
            checked += int(ok.sum())
    assert checked > 0


def test_a_goal_of_alternative_states_gives_the_reference_cell_target():
    from types import SimpleNamespace

    from mplib.planning.problem import dp_target
    from mplib.scenario.schema import GoalStateConfig, ReferenceConfig, TargetConfig
    from mplib.scenario.world import World

    target = TargetConfig(x=[0.0, 20.0], y=[0.0, 10.0], alternatives=[
        GoalStateConfig(x=[2.0, 6.0], y=[1.0, 5.0], psi=[-0.3, 0.3]),
        GoalStateConfig(x=[10.0, 16.0], y=[3.0, 9.0],
                        polygons=[[[10.0, 3.0], [16.0, 4.0], [12.0, 9.0]]])])
    world = World(None, None, None, ReferenceConfig(kind="none"), target)
    scen = SimpleNamespace(grid=SimpleNamespace(target="cell"), target=target, world=world)
    x, y, psi, poses = _cell_poses()
    fast = dp_target(scen, x, y, psi)(poses)
    assert np.array_equal(fast, dp_target(scen, x, y, psi, reference=True)(poses))
    assert 0 < fast.sum() < fast.size


# a reference path with sharp and shallow corners, a reversal of curvature and a vertex on
# raster nodes (x = 8, 14, y = 2): ties between segments at the bisectors of its corners
REFERENCE = [[0.0, 1.0], [8.0, 2.0], [14.0, 2.0], [18.0, 9.0], [16.0, 15.0], [25.0, 17.5]]


@pytest.mark.parametrize("tile", [1, 3, 8, 32])
def test_tiled_projection_equals_projecting_every_node_bit_for_bit(tile):
    line = geometry.Polyline(REFERENCE)
    xs, ys = np.arange(-4.0, 30.01, 0.25), np.arange(-5.0, 22.01, 0.25)
    pts = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    brute, covered = line.project(pts), np.zeros(pts.shape[:2], int)
    for cells, tiled in geometry.raster_projection(line, xs, ys, tile):
        covered[cells] += 1
        for name in geometry.Projection._fields:
            assert np.array_equal(getattr(tiled, name), getattr(brute, name)[cells]), name
    assert np.all(covered == 1)


def _obstacles() -> Obstacles:
    """Overlapping and nested discs and polygons, one far away, one with a vertex on a node."""
    return Obstacles([
        geometry.CircleObstacle([6.0, 5.0], 1.5),
        geometry.CircleObstacle([6.5, 5.5], 0.4),
        geometry.PolygonObstacle([[5.0, 4.0], [9.0, 4.5], [8.0, 8.0]]),
        geometry.PolygonObstacle([[20.0, 2.0], [24.0, 2.0], [24.0, 6.0], [20.0, 6.0]],
                                 appear_time=3.0),
        geometry.CircleObstacle([900.0, -700.0], 2.0),
    ])


@pytest.mark.parametrize("tile", [1, 3, 8, 32])
@pytest.mark.parametrize("cap", [2.5, 6.0, 1e3])
def test_tiled_obstacle_distance_equals_every_node_against_every_obstacle(tile, cap):
    obstacles = _obstacles()
    xs, ys = np.arange(-4.0, 30.01, 0.25), np.arange(-5.0, 22.01, 0.25)
    pts = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    brute = np.minimum(obstacles.distance(pts), cap)
    tiled = geometry.raster_obstacle_distance(obstacles, cap, xs, ys, tile)
    assert np.array_equal(tiled, brute)
    assert (brute < 0).any()  # nodes inside an obstacle
    assert (brute == cap).any() == (cap < 10.0)  # and beyond the cap
    assert np.array_equal(geometry.raster_obstacle_distance(Obstacles(), cap, xs, ys),
                          np.full(brute.shape, cap))


def test_tiled_obstacle_distance_measures_few_obstacles_per_tile(monkeypatch):
    obstacles = Obstacles([geometry.CircleObstacle([20.0 * k, 20.0 * m], 0.5)
                           for k in range(10) for m in range(10)])
    measured = [0]
    distance = geometry.CircleObstacle.signed_distance

    def counted(self, points):
        measured[0] += len(points)
        return distance(self, points)

    monkeypatch.setattr(geometry.CircleObstacle, "signed_distance", counted)
    xs = ys = np.arange(-5.0, 185.01, 0.25)
    geometry.raster_obstacle_distance(obstacles, 1e3, xs, ys)
    assert 0 < measured[0] < xs.size * ys.size * len(obstacles) / 10


def test_tiled_projection_measures_few_segments_per_node(monkeypatch):
    line = geometry.Polyline(np.stack([np.linspace(0, 300, 200),
                                       10 * np.sin(np.linspace(0, 12, 200))], axis=-1))
    pairs = _count_pairs(monkeypatch)
    xs, ys = np.arange(0.0, 300.01, 0.2), np.arange(-20.0, 20.01, 0.2)
    for _ in geometry.raster_projection(line, xs, ys):
        pass
    assert 0 < pairs[0] < xs.size * ys.size * 199 / 5


def test_rasterise_with_obstacles_and_a_bent_reference_equals_the_brute_force_fields():
    road = Road.from_area([OUTER, HOLE], [[0.5, 1.0], [29.0, 1.0]])
    args = (road, _obstacles(), geometry.Polyline(REFERENCE), np.array([-3.0, -3.0]),
            np.array([33.0, 23.0]), 0.2)
    assert np.array_equal(rasterise(*args).data, rasterise(*args, brute_force=True).data)
    corridor = Road(geometry.Polyline(REFERENCE), 7.0, None, 2, None)
    args = (corridor, _obstacles(), None, *args[3:])
    assert np.array_equal(rasterise(*args).data, rasterise(*args, brute_force=True).data)


@pytest.fixture(scope="module")
def lanker_transitions(lanker):
    """USA_Lanker-1_1's problem with every second action (a CommonRoad road, goal and grid,
    solved in seconds) and its transitions."""
    from mplib.planning.dp import build_transitions
    from mplib.planning.problem import value_problem

    loaded, lib = lanker
    problem = value_problem(lib, loaded)
    problem.actions = {q: problem.actions[q][::2] for q in problem.trims}
    return problem, build_transitions(problem)[0]


def test_the_sweep_index_finds_exactly_the_transitions_that_read_a_state(lanker_transitions):
    """A state's readers are the transitions with a corner of nonzero weight there; a corner
    of weight 0 (successors on a cell face are common) adds 0 to the interpolation. Before
    the reverse index is built, the scan of every corner finds those with weight 0 too."""
    from mplib.planning.dp import SweepIndex

    problem, tr = lanker_transitions
    weights = tr.weights
    assert np.any(weights == 0) and np.any(tr.corners < 0)
    n_states = len(problem.trims) * problem.n_cells
    sources, src = np.unique(tr.src, return_inverse=True)
    scan = SweepIndex.build(src.astype(np.int32), sources.size)
    index = scan.with_readers(tr, n_states)
    states = np.random.default_rng(7).choice(np.unique(tr.corners[tr.corners >= 0]), 40)
    for group in (states[:1], states[1:5], states):
        corners = np.isin(tr.corners, group)
        assert np.array_equal(index.reading(tr, group, n_states),
                              np.flatnonzero((corners & (weights != 0)).any(axis=1)))
        assert np.array_equal(scan.reading(tr, group, n_states),
                              np.flatnonzero(corners.any(axis=1)))
    at = np.arange(sources.size)
    total = np.random.default_rng(8).random(tr.src.size)
    expected = np.full(sources.size, np.inf)
    np.minimum.at(expected, src, total)
    assert np.array_equal(index.minimum(total, at), expected)


@pytest.fixture(scope="module")
def lanker_jacobi(lanker_transitions):
    from mplib.planning.dp import solve

    problem, tr = lanker_transitions
    return solve(problem, method="jacobi", transitions=tr)


@pytest.mark.parametrize("readers_after", [0, 3, 10**6])
def test_sweeps_through_the_index_are_jacobi_on_a_commonroad_problem(
        lanker_transitions, lanker_jacobi, readers_after, monkeypatch):
    """Issue 20: a sweep re-evaluates only the transitions that read a state changed in the
    previous one (by scanning the corners, then through the reverse index from sweep
    ``readers_after`` on) and takes the minimum only at their sources; the sweeps, J and the
    best actions are Jacobi's (every transition, every sweep) to the bit, on a fraction of
    the work."""
    from mplib.planning import dp

    problem, tr = lanker_transitions
    jacobi = lanker_jacobi
    evaluated = []
    update = dp._update_totals

    def counted(total, tr, values, finite, which, min_weight):
        evaluated.append(which.size)
        update(total, tr, values, finite, which, min_weight)

    monkeypatch.setattr(dp, "_update_totals", counted)
    monkeypatch.setattr(dp, "READERS_AFTER_SWEEPS", readers_after)
    changed = dp.solve(problem, method="changed", transitions=tr)
    assert jacobi.converged and changed.iterations == jacobi.iterations > 5
    assert np.isfinite(changed.J).any()
    assert np.array_equal(changed.J, jacobi.J)
    assert np.array_equal(changed.best_action, jacobi.best_action)
    # the first sweep sees every transition, the later ones (and the best actions' pass) fewer
    assert sum(evaluated[1:-1]) < 0.5 * (changed.iterations - 1) * tr.src.size


def test_every_corner_of_a_placed_action_is_read_by_its_predecessors(lanker_transitions):
    """Issue 20 (lazy placement): :class:`~mplib.planning.dp.Predecessors` finds the states
    an action may read from, from the grid's offsets alone; every corner of every placed
    transition must list the transition's source among its possible readers, or a state
    would be placed too late and the sweeps would no longer be Jacobi's."""
    from mplib.planning.dp import Predecessors

    problem, tr = lanker_transitions
    predecessors = Predecessors.of(problem)
    # (not the paths through a goal, whose 8 corners are the sink: the next test's)
    through = (tr.corners == tr.corners[:, :1]).all(axis=1)
    assert 0 < through.sum() < tr.src.size
    pick = np.random.default_rng(3).choice(np.flatnonzero(~through), 1000, replace=False)
    weights = tr.weights
    for t in pick:
        for corner in tr.corners[t][(tr.corners[t] >= 0) & (weights[t] != 0)]:
            readers = np.concatenate(list(predecessors.readers(problem, np.array([corner]))))
            assert tr.src[t] in readers
    # and not everything: a corner's readers are a few dozen of the states
    one = np.concatenate(list(predecessors.readers(problem, tr.corners[pick[:1], 0])))
    assert 0 < np.unique(one).size < 0.01 * len(problem.trims) * problem.n_cells


def test_every_path_through_a_goal_starts_at_a_state_placed_first(lanker_transitions):
    """A transition through a goal state (``path_targets``) reads the target at once, so
    its source must be in the first placement round: the box-and-heading superset of
    :meth:`LazyStarts._through_goals` holds every start that :func:`dp.path_meets` finds."""
    from mplib.planning import dp

    problem, _ = lanker_transitions
    starts = dp.Starts.of(problem)
    assert problem.path_targets and starts.sink is not None
    through = dp.LazyStarts(problem, starts)._through_goals()
    assert through is not None
    first = np.zeros(starts.placeable.size, bool)
    first[through] = True
    states = np.flatnonzero(starts.placeable)
    poses = problem.cell_poses(states % problem.n_cells)
    met = np.zeros(starts.placeable.size, bool)
    for qi, q in enumerate(problem.trims):
        mine = states // problem.n_cells == qi
        for action in problem.actions[q]:
            met[states[mine][dp.path_meets(problem.path_targets, poses[mine], action)]] = True
    assert met.any() and not (met & ~first).any()
    assert np.count_nonzero(first & starts.placeable) < 0.5 * states.size


@pytest.mark.parametrize("share", [0.0, 0.5, 2.0])
def test_lazy_placement_gives_jacobi_and_places_only_what_the_sweeps_need(
        lanker_transitions, lanker_jacobi, share, monkeypatch):
    """Issue 20: ``method="lazy"`` places a state's actions only once a successor of it
    may read a state that has just become finite: the same sweeps, J and best actions as
    Jacobi on every transition, whether it places all the rest at once early (share 0),
    at the default share, or never (2.0: placing round by round to the end)."""
    from mplib.planning import dp

    problem, _ = lanker_transitions
    placed = []
    place = dp.Starts.place

    def counted(self, states, progress=None):
        placed.append(states.size)
        return place(self, states, progress)

    monkeypatch.setattr(dp.Starts, "place", counted)
    monkeypatch.setattr(dp, "LAZY_SHARE", share)
    lazy = dp.solve(problem)
    jacobi = lanker_jacobi
    assert lazy.iterations == jacobi.iterations and lazy.residual == jacobi.residual
    assert np.array_equal(lazy.J, jacobi.J)
    assert np.array_equal(lazy.best_action, jacobi.best_action)
    assert lazy.reachable_fraction == jacobi.reachable_fraction
    n_placeable = int(np.count_nonzero(dp.Starts.of(problem).placeable))
    if share == 0.0:
        assert placed == [n_placeable]
    if share == 2.0:
        assert len(placed) > 2 and sum(placed) < n_placeable


def _road_only_and_whole(reach: float):
    """The fields of an area road with obstacles and a reference on a box reaching far off
    the road (the tiles a lanelet network's box holds), measured only within ``reach`` of
    the road, and on the whole raster."""
    road = Road.from_area([OUTER, HOLE, ISLAND], [[0.5, 1.0], [29.0, 1.0]])
    args = (road, _obstacles(), geometry.Polyline(REFERENCE), np.array([-25.0, -25.0]),
            np.array([55.0, 45.0]), 0.2)
    return rasterise(*args, measured_within=reach), rasterise(*args)


def test_rasters_measured_near_the_road_decide_every_check_as_the_whole_raster():
    """The check "clearance ≥ t" for any t above −reach + h·√2 decides every point as on the
    whole raster, and where the footprint's circles can pass, every field is the whole
    raster's to the bit; the tiles wholly farther off the road are not measured."""
    reach = 1.5
    near, whole = _road_only_and_whole(reach)
    unmeasured = np.isnan(near.data[1])
    assert 0.5 < unmeasured.mean() < 1.0
    assert np.array_equal(near.data[:, ~unmeasured], whole.data[:, ~unmeasured])
    # off the road by more than the reach (an upper bound on the clearance there)
    assert np.all(near.data[0, unmeasured] >= whole.data[0, unmeasured])
    assert np.all(near.data[0, unmeasured] < -reach)
    rng = np.random.default_rng(7)
    points = rng.uniform([-26.0, -26.0], [56.0, 46.0], (200_000, 2))
    got, want = near.sample(points), whole.sample(points)
    lowest = -reach + near.step * np.sqrt(2) + 1e-9
    for t in (lowest, -0.5, 0.0, 0.3, 1.0):
        assert np.array_equal(got[0] >= t, want[0] >= t)
    # within reach − 2h·√2 of the road every cell's nodes are measured
    inside = want[0] >= -(reach - 2 * near.step * np.sqrt(2))
    assert inside.sum() > 10_000
    assert np.array_equal(got[:, inside], want[:, inside])


def test_rasters_measured_near_the_road_measure_few_pairs_off_it(monkeypatch):
    pairs = _count_pairs(monkeypatch)
    road = Road.from_area([OUTER, HOLE, ISLAND], [[0.5, 1.0], [29.0, 1.0]])
    args = (road, Obstacles([]), None, np.array([-25.0, -25.0]), np.array([55.0, 45.0]), 0.2)
    rasterise(*args)
    whole, pairs[0] = pairs[0], 0
    rasterise(*args, measured_within=1.5)
    assert pairs[0] < whole / 2


def _points_near(polygon: Polygon, rng, n: int) -> np.ndarray:
    """Random points over the polygon's box, on its edges (±1e-9 m), at its corners and
    1e-7 m off them: where a look-up that skipped the crossing test would err."""
    v = polygon.vertices
    lo, hi = v.min(axis=0) - 2.0, v.max(axis=0) + 2.0
    k = rng.integers(0, len(v), n)
    t = rng.uniform(0.0, 1.0, (n, 1))
    on_edges = v[k] + t * (np.roll(v, -1, axis=0)[k] - v[k]) + rng.normal(0, 1e-9, (n, 2))
    return np.concatenate([rng.uniform(lo, hi, (n, 2)), on_edges, v, v + 1e-7, v - 1e-7])


@pytest.mark.parametrize("corners", [OUTER, HOLE, ISLAND])
def test_polygon_cells_answer_as_the_crossing_test(corners):
    polygon = Polygon(corners)
    cells = geometry.PolygonCells(polygon, cells_per_side=64)
    points = _points_near(polygon, np.random.default_rng(5), 20000)
    inside = polygon.contains(points)
    assert np.array_equal(cells.contains(points), inside) and 0 < inside.mean() < 1
    # most points are answered from their cell, not edge by edge
    assert (cells._state == 2).mean() < 0.25


def test_an_indexed_target_set_is_the_target_set(monkeypatch):
    polygons = [OUTER, ISLAND]
    points = np.concatenate([_points_near(Polygon(p), np.random.default_rng(6), 5000)
                             for p in polygons])
    plain = TargetSet((-1.0, 31.0), (-1.0, 21.0), None, polygons)
    indexed = TargetSet((-1.0, 31.0), (-1.0, 21.0), None, polygons, indexed=True)
    tested = []
    monkeypatch.setattr(Polygon, "contains", lambda self, p: tested.append(len(p))
                        or geometry._crossings(np.asarray(p).reshape(-1, 2), self._a,
                                               self._b) % 2 == 1)
    expected = plain.position(points)
    edge_by_edge = sum(tested)
    tested.clear()
    assert np.array_equal(indexed.position(points), expected)
    assert sum(tested) < 0.5 * edge_by_edge


def test_evaluate_with_the_prefilter_equals_interpolating_every_centre(lanker):
    """The stencil and the cell-least test (CostModel(prefilter=True), solve-dp's default)
    give evaluate's numbers bit for bit, and spare most of the interpolations."""
    from mplib.planning import fields as fields_module
    from mplib.planning.problem import value_problem

    loaded, lib = lanker
    problem = value_problem(lib, loaded)
    costs = problem.costs
    cells = np.random.default_rng(4).choice(problem.n_cells, 3000, replace=False)
    starts = problem.cell_poses(cells)
    interpolated = {True: 0, False: 0}
    sample_coords = fields_module.Fields.sample_coords

    def counted(self, xy, fields=slice(None)):
        if fields == slice(0, 2):
            interpolated[costs.prefilter] += xy[0].size
        return sample_coords(self, xy, fields)

    vouched = feasible = 0
    for q in problem.trims:
        for action in problem.actions[q][::2]:
            results = {}
            for prefilter in (False, True):
                costs.prefilter = prefilter
                with pytest.MonkeyPatch.context() as m:
                    m.setattr(fields_module.Fields, "sample_coords", counted)
                    results[prefilter] = costs.evaluate(starts, action)
            for fast, whole in zip(results[True], results[False], strict=True):
                assert np.array_equal(fast, whole)
            feasible += int(results[True][1].sum())
            vouched += int(costs._stencil(starts, action.path)(
                np.arange(len(starts)), np.arange(action.path.shape[0])).sum())
    costs.prefilter = True
    assert vouched > 0 and feasible > 0
    assert interpolated[True] < 0.5 * interpolated[False]


def test_the_stencil_vouches_only_for_free_circles(lanker):
    """Where the stencil vouches for a placement's chunk, every circle centre of it,
    interpolated, is on the road and clear; it vouches for many."""
    from mplib.planning.geometry import place_path
    from mplib.planning.problem import value_problem

    loaded, lib = lanker
    problem = value_problem(lib, loaded)
    costs = problem.costs
    starts = problem.cell_poses(np.random.default_rng(8).choice(problem.n_cells, 2000,
                                                                replace=False))
    vouched = checked = 0
    for q in problem.trims:
        for action in problem.actions[q][::4]:
            part = np.arange(action.path.shape[0])
            ok = costs._stencil(starts, action.path)(np.arange(len(starts)), part)
            f = costs.fields.sample(costs.centres(place_path(starts[ok], action.path)),
                                    slice(0, 2))
            assert np.all(f >= costs.radius)
            vouched += int(ok.sum())
            checked += ok.size
    assert vouched > 0.05 * checked
