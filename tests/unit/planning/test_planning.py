"""Costs, DP and runtime planner: Bellman optimality, feasibility along paths, acceptance."""

import itertools
import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.library import read_library
from mplib.planning.actions import Action, coast_action, maneuver_action
from mplib.planning.costs import CostModel, trapezoid_weights
from mplib.planning.dp import interpolate
from mplib.planning.geometry import Footprint, place_path
from mplib.planning.planner import CANDIDATE_SAMPLES, PlanError, Planner, score_clothoids
from mplib.primitives import clothoid as cl
from mplib.scenario.load import load_scenario
from tests.conftest import CONFIGS

SCEN = CONFIGS / "scenarios"


def _planner(planning_library, name, **kw):
    return Planner.load(planning_library[0], name, **kw)


def _exact_checks(name, plan):
    """Check a plan against the exact scenario geometry (not the raster the planner used)."""
    scen = load_scenario(SCEN / f"{name}.yaml").scenario
    lib = read_library(CONFIGS.parent / "libraries" / "paper_car_mu055.h5")
    fp = Footprint(float(lib.vehicle["length_m"]), float(lib.vehicle["width_m"]))
    ref = plan.reference(0.02)
    poses = np.stack([ref["X"], ref["Y"], ref["psi"]], axis=1)
    on_road = scen.world.road.footprint_on_road(poses, fp)
    collide = scen.world.obstacles.footprint_collides(poses, fp)
    return bool(np.all(on_road)), bool(np.any(collide)), bool(scen.world.target_contains(poses[-1]))


def test_corner_plan_drifts_and_stays_on_the_road(planning_library):
    plan = _planner(planning_library, "corner_drift").plan([10.0, 0.0, 0.0], "straight")
    assert plan.feasible
    kinds = [(s.kind, s.name) for s in plan.segments if s.kind != "trim" or "drift" in s.name]
    assert kinds == [("maneuver", "straight_to_drift_left"), ("trim", "drift_left"),
                     ("maneuver", "drift_left_to_straight")]
    on_road, collide, in_target = _exact_checks("corner_drift", plan)
    assert on_road and not collide and in_target


def test_corner_without_drift_is_infeasible(planning_library):
    plan = _planner(planning_library, "corner_drift", exclude=["drift*"]).plan(
        [10.0, 0.0, 0.0], "straight")
    assert not plan.feasible and "leaves the road" in plan.reason


def test_sharpest_non_drifting_turn_leaves_the_road(planning_library):
    """Every straight -> left turn -> straight sequence from the start leaves the road."""
    p = _planner(planning_library, "corner_drift")
    lib = p.lib
    turn_in, turn_out = (maneuver_action(lib, n) for n in ("straight_to_left_turn",
                                                            "left_turn_to_straight"))
    for tau1 in np.arange(0.0, 2.01, 0.25):
        start = np.array([10.0 + 11.0 * tau1, 0.0, 0.0])
        _, ok, end, _ = p.costs.evaluate(start, turn_in)
        reached = False
        for tau2 in np.arange(0.25, 6.0, 0.25):
            _, ok2, end2, _ = p.costs.evaluate(end, coast_action(lib, "left_turn", tau2))
            _, ok3, end3, _ = p.costs.evaluate(end2, turn_out)
            reached |= bool(ok and ok2 and ok3 and abs(end3[0, 2] - math.pi / 2) < 0.3)
        assert not reached, tau1


@pytest.mark.parametrize("x0", [120, 140, 160])
def test_lane_change_plans_avoid_the_obstacle(planning_library, x0):
    name = f"lane_change_{x0}"
    plan = _planner(planning_library, name).plan([float(x0), 0.0, 0.0], "straight")
    assert plan.feasible
    on_road, collide, in_target = _exact_checks(name, plan)
    assert on_road and not collide and in_target
    assert any(s.kind == "clothoid" for s in plan.segments)


def test_alpha_max_grows_as_the_vehicle_starts_closer(planning_library):
    alpha = [_planner(planning_library, f"lane_change_{x0}").plan(
        [float(x0), 0.0, 0.0], "straight").alpha_max for x0 in (120, 140, 160)]
    assert alpha[0] < alpha[1] < alpha[2]


def test_bellman_equation_holds_on_the_grid(planning_library):
    """J(s) = min_a [c(s, a) + J(s')] for every reachable state, J = 0 on the target."""
    build = planning_library[1]["corner_drift"]
    from mplib.planning.dp import build_transitions

    tr, free = build_transitions(build.problem)
    J = build.value.J.astype(float).ravel()
    best = np.full(J.size, np.inf)
    np.minimum.at(best, tr.src, tr.cost + interpolate(J, tr.corners, tr.weights,
                                                    build.problem.min_reachable_weight))
    target = np.tile(build.problem.target_cells() & free.ravel(), len(build.problem.trims))
    assert np.all(J[target] == 0)
    check = np.isfinite(J) & ~target
    np.testing.assert_allclose(J[check], best[check], rtol=1e-5, atol=1e-5)
    assert np.all(J[np.isfinite(J)] >= 0)
    assert np.all(~np.isfinite(best[~np.isfinite(J) & ~target]))


def test_path_through_an_obstacle_is_infeasible_even_if_its_ends_are_free(planning_library):
    """A transition is checked along its whole placed path, not only at its end points."""
    p = _planner(planning_library, "lane_change_120")
    coast = coast_action(p.lib, "straight", 2.0)  # 22 m straight
    start = np.array([188.0, 0.0, 0.0])  # the car at 200..204.5 lies between start and end
    _, ok, end, hit = p.costs.evaluate(start, coast)
    assert bool(p.costs.pose_free(start)) and bool(p.costs.pose_free(end[0]))
    assert not ok[0] and hit[0]


def test_placement_is_the_group_action(planning_library):
    """An action placed at heading ψ is the stored path rotated by ψ (not plain addition)."""
    p = _planner(planning_library, "corner_drift")
    m = maneuver_action(p.lib, "straight_to_drift_left")
    pose = np.array([3.0, -2.0, 0.7])
    world = place_path(pose, m.path)
    c, s = math.cos(0.7), math.sin(0.7)
    expect = pose[:2] + m.path[:, :2] @ np.array([[c, s], [-s, c]])
    np.testing.assert_allclose(world[:, :2], expect, atol=1e-12)
    np.testing.assert_allclose(world[:, 2], 0.7 + m.path[:, 2], atol=1e-12)


def test_maneuver_cost_includes_aggressiveness(planning_library):
    p = _planner(planning_library, "corner_drift")
    m = maneuver_action(p.lib, "straight_to_drift_left")
    start = np.array([15.0, 0.0, 0.0])
    c1, *_ = p.costs.evaluate(start, m)
    w = p.costs.w
    integral = (c1[0] - w.K_p_m * m.alpha_max) / w.K_r_m
    assert integral > 0 and c1[0] == pytest.approx(w.K_r_m * integral + w.K_p_m * m.alpha_max)


def _oracle(planner, pose, trim, depth=2, taus=np.arange(0.0, 2.01, 0.25)):
    """Exhaustive search: [coast τ] → maneuver → ... → [coast τ] into the target (exact costs)."""
    lib, costs = planner.lib, planner.costs
    best = math.inf
    coast = {}

    def coast_to(p, q, tau):
        if tau == 0:
            return 0.0, True, p
        key = (q, tau)
        if key not in coast:
            coast[key] = coast_action(lib, q, tau)
        c, ok, end, _ = costs.evaluate(p, coast[key])
        return c[0], ok[0], end[0]

    def go(p, q, g, d):
        nonlocal best
        for tau in taus:
            c, ok, end = coast_to(p, q, tau)
            if not ok or g + c >= best:
                continue
            if planner.in_target(end):
                best = min(best, g + c)
                continue
            if d == depth:
                continue
            for a in planner.actions[q]:
                if a.kind == "coast":
                    continue
                c2, ok2, end2, _ = costs.evaluate(end, a)
                if ok2[0]:
                    go(end2[0], a.to_trim, g + c + c2[0], d + 1)

    go(np.asarray(pose, float), trim, 0.0, 0)
    return best


def test_dp_plan_is_within_grid_error_of_exhaustive_search(planning_library):
    planner = _planner(planning_library, "corner_drift")
    plan = planner.plan([10.0, 0.0, 0.0], "straight")
    optimum = _oracle(planner, [10.0, 0.0, 0.0], "straight")
    assert math.isfinite(optimum)
    # the plan's coasting times lie on the oracle's grid, so it cannot beat the oracle
    assert plan.cost >= optimum - 1e-9
    assert plan.cost <= 1.05 * optimum  # grid error of the interpolated J: a few percent
    assert abs(plan.predicted_cost - plan.cost) <= 0.1 * plan.cost


def test_reference_is_time_parameterised(planning_library):
    plan = _planner(planning_library, "corner_drift").plan([10.0, 0.0, 0.0], "straight")
    ref = plan.reference(0.05)
    assert ref["t"][0] == 0 and np.allclose(np.diff(ref["t"]), 0.05)
    total = sum(s.duration for s in plan.segments)
    assert ref["t"][-1] == pytest.approx(total, abs=0.05)
    # the world speed along the reference matches the body velocities (kinematic consistency)
    v = np.hypot(np.diff(ref["X"]), np.diff(ref["Y"])) / 0.05
    speed = np.hypot(ref["vx"], ref["vy"])[:-1]
    assert np.median(np.abs(v - speed)) < 0.2


def test_value_function_refused_for_another_scenario_hash(planning_library):
    with pytest.raises(PlanError, match=r"scenario hash \w+.*hash deadbeef"):
        _planner(planning_library, "corner_drift", scenario_hash="deadbeef" * 8)
    with pytest.raises(PlanError, match=r"mu = 0.55.*mu = 0.9"):
        _planner(planning_library, "corner_drift", mu=0.9)
    with pytest.raises(PlanError, match="no value function for scenario 'nowhere'"):
        _planner(planning_library, "nowhere")


runner = CliRunner()


def test_plan_cli_exit_codes_and_json(planning_library, tmp_path):
    lib = str(planning_library[0])
    res = runner.invoke(app, ["plan", str(SCEN / "corner_drift.yaml"), "--library", lib,
                              "--json"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert payload["feasible"] is True
    assert set(payload) >= {"feasible", "segments", "final_pose", "cost", "alpha_max"}
    assert {"kind", "name", "duration"} <= set(payload["segments"][0])
    # issue 18 §15: no 5e-26 m rounding noise in the poses (1 nm / 1 nrad grid, no -0.0)
    poses = [payload["final_pose"], payload["start_pose"],
             *(p for s in payload["segments"] for p in (s["start_pose"], s["end_pose"]))]
    for v in (v for pose in poses for v in pose):
        assert v == round(v, 9) and (v != 0 or math.copysign(1, v) > 0), poses
    res = runner.invoke(app, ["plan", str(SCEN / "corner_drift.yaml"), "--library", lib,
                              "--exclude", "drift*"])
    assert res.exit_code == 3 and "leaves the road" in res.output
    res = runner.invoke(app, ["plan", str(SCEN / "corner_drift.yaml"), "--library", lib,
                              "--from", "1,2"])
    assert res.exit_code == 2 and "--from" in res.output
    png = tmp_path / "plan.png"
    res = runner.invoke(app, ["plan", str(SCEN / "corner_drift.yaml"), "--library", lib,
                              "--png", str(png)])
    assert res.exit_code == 0 and png.read_bytes()[:4] == b"\x89PNG"


def test_changed_scenario_is_refused_by_plan(planning_library, tmp_path):
    cfg = tmp_path / "corner_drift.yaml"
    text = (SCEN / "corner_drift.yaml").read_text().replace("../", str(SCEN.parent) + "/")
    cfg.write_text(text.replace("K_p_m: 10.0", "K_p_m: 11.0"))
    res = runner.invoke(app, ["plan", str(cfg), "--library", str(planning_library[0])])
    assert res.exit_code == 2 and "scenario hash" in res.output


def test_solve_dp_writes_a_readable_value_function(planning_library, tmp_path):
    from tests.helpers import copy_library

    path = copy_library(planning_library[0], tmp_path / "lib.h5")
    lib = read_library(path)
    vf = lib.value_functions["corner_drift"]
    build = planning_library[1]["corner_drift"]
    np.testing.assert_array_equal(vf["datasets"]["J"], build.value.J)
    assert vf["attrs"]["scenario_hash"] == build.loaded.planning_hash
    assert 0 < vf["attrs"]["reachable_fraction"] <= 1
    assert set(itertools.chain(vf["attrs"]["trims"].split(","))) >= {"straight", "drift_left"}


@pytest.mark.parametrize(("pose", "sign", "circles"),
                         [((140.0, 0.0, 0.0), 1.0, None), ((150.0, 1.0, 0.05), -1.0, None),
                          ((140.0, 0.0, 0.0), 1.0, (-1.2, 1.2))])
def test_clothoid_screen_agrees_with_exact_pricing(planning_library, pose, sign, circles):
    """The fast screen (float32, nearest raster node) against the bilinear float64 pricing of
    the same samples: same verdict wherever the footprint's margin exceeds the lookup error
    h·√2, the same end pose, and costs within 2 % (for the car's footprint, and for one
    without a circle at the CoG)."""
    p = _planner(planning_library, "lane_change_140")
    model = p.costs if circles is None else CostModel(p.costs.fields, p.costs.w,
                                                      p.costs.v_ref, np.array(circles), 1.1)
    d = p.lib.clothoid["datasets"]
    A, L = (g.ravel() for g in np.meshgrid(d["a_grid"], d["L_grid"], indexing="ij"))
    keep = A * L <= cl.T_MAX
    A, L = A[keep], L[keep]
    pose, speed = np.array(pose), 11.0
    screened = score_clothoids(model, p.lib, pose, A, L, speed, sign)
    tol = model.fields.step * math.sqrt(2)
    verdicts = set()
    for i in range(0, A.size, 7):
        q = cl.lane_change_path(A[i], L[i], CANDIDATE_SAMPLES)
        rel = np.stack([q.X, sign * q.Y, sign * q.psi], axis=-1)
        body = np.stack([np.full(q.s.size, speed), np.zeros(q.s.size), sign * speed * q.kappa],
                        axis=-1)
        same = Action("clothoid", "clothoid_lane_change", "straight", "straight",
                      float(q.s[-1] / speed), q.s / speed, rel, body, np.zeros((q.s.size, 2)),
                      float(screened.alpha_max[i]))
        cost, ok, end = (v[0] for v in model.price(model.batch([same]), pose))
        world = place_path(pose, rel)
        assert np.allclose(end, screened.end[i], atol=1e-3)
        if not math.isfinite(screened.alpha_max[i]):  # beyond the tires: refused either way
            assert not screened.feasible[i]
            continue
        f = model.fields.sample(model.centres(world), slice(0, 2))
        margin = float(np.min(np.minimum(f[0], f[1]))) - model.radius
        if abs(margin) > tol:
            assert bool(screened.feasible[i]) == bool(ok) == (margin > 0), (i, margin)
            verdicts.add(bool(ok))
        if ok and screened.feasible[i]:
            assert screened.cost[i] == pytest.approx(float(cost), rel=0.02)
    assert verdicts == {True, False}  # both verdicts were exercised


def test_nearest_node_and_off_raster_points(planning_library):
    fields = _planner(planning_library, "lane_change_140").costs.fields
    nx, ny = fields.data.shape[1:]
    u = np.array([3.4, 3.6, -50.0, nx + 50.0, 10.0])
    v = np.array([7.6, 7.4, 10.0, 10.0, ny + 3.0])
    node = fields.nearest_node(u, v)
    assert node[:2].tolist() == [3 * ny + 8, 4 * ny + 7]
    free = fields.screen_rasters().free
    assert np.all(np.isneginf(free[node[2:]]))  # clipped onto the off-road border
    assert free[node[0]] == pytest.approx(min(fields.data[0, 3, 8], fields.data[1, 3, 8]))


def test_batched_pricing_matches_the_dp_evaluation(planning_library):
    """The planner's look-ahead (StageBatch + price) checks and prices every action exactly
    as the DP's per-action evaluation does: same verdicts, costs and end poses."""
    p = _planner(planning_library, "corner_drift")
    # the car's footprint has a circle at the CoG; one without has the CoG looked up apart
    two_circles = CostModel(p.costs.fields, p.costs.w, p.costs.v_ref, np.array([-1.2, 1.2]),
                            1.1)
    verdicts = set()
    for model, pose in itertools.product(
            (p.costs, two_circles), [(10.0, 0.0, 0.0), (14.0, 1.5, 0.3), (30.0, 20.0, 1.4),
                                     (33.0, 5.0, -2.9), (20.0, -1.0, 0.1)]):
        for q, actions in p.actions.items():
            cost, ok, end = model.price(model.batch(actions), np.array(pose))
            for i, action in enumerate(actions):
                c, f, e, _ = model.evaluate(np.array(pose), action)
                assert bool(ok[i]) == bool(f[0]), (pose, q, action.label)
                np.testing.assert_allclose(end[i], e[0], atol=1e-9)
                if f[0]:
                    assert cost[i] == pytest.approx(float(c[0]), rel=1e-9)
                verdicts.add(bool(f[0]))
    assert verdicts == {True, False}  # both verdicts were exercised


def test_trapezoid_weights_integrate_linear_functions_exactly():
    t = np.array([0.0, 0.1, 0.35, 0.35, 0.9, 1.6])  # uneven, with a repeated sample
    w = trapezoid_weights(t)
    assert w.sum() == pytest.approx(t[-1] - t[0])
    assert np.sum(w * (2.0 * t + 1.0)) == pytest.approx(t[-1] ** 2 + t[-1])
    tt = np.stack([t, 2 * t])
    assert np.allclose(trapezoid_weights(tt.T, axis=0).T, trapezoid_weights(tt))


@pytest.mark.parametrize("name", ["corner_drift", "lane_change_140"])
def test_compact_value_iteration_matches_the_reference_jacobi_solve(planning_library, name):
    """The default solve (int32 indices, successors' positions in their cells, only changed
    transitions swept) gives the reference's J (int64, every transition every sweep) and
    best actions bit for bit: the weights are recomputed exactly, so no successor crosses
    the min_reachable_weight threshold it sits on when it is grid-aligned."""
    from mplib.planning.dp import build_transitions, solve

    build = planning_library[1][name]
    wide, _ = build_transitions(build.problem, compact=False)
    ref = solve(build.problem, method="jacobi", transitions=wide)
    new = build.value
    assert new.iterations == ref.iterations
    assert np.array_equal(new.J, ref.J)
    assert np.array_equal(new.best_action, ref.best_action)


def test_sweeping_changed_transitions_is_jacobi(planning_library):
    """Re-evaluating only the transitions with a changed corner repeats Jacobi exactly."""
    from mplib.planning.dp import build_transitions, solve

    problem = planning_library[1]["corner_drift"].problem
    tr, _ = build_transitions(problem)
    jacobi = solve(problem, method="jacobi", transitions=tr)
    changed = solve(problem, method="changed", transitions=tr)
    assert changed.iterations == jacobi.iterations
    assert np.array_equal(changed.J, jacobi.J)
    assert np.array_equal(changed.best_action, jacobi.best_action)
    with pytest.raises(ValueError, match="method"):
        solve(problem, method="gauss", transitions=tr)


def test_value_iteration_says_whether_it_converged(planning_library):
    """Issue 19: the sweeps stopped at max_iterations without saying so. A solve cut short
    says it did not converge, with its residual; the full solve says it converged."""
    from mplib.planning.dp import build_transitions, solve
    from mplib.progress import Step

    build = planning_library[1]["corner_drift"]
    full = build.value
    assert full.converged and full.status == "converged" and full.residual <= 1e-6
    assert f"converged in {full.iterations} sweeps" in full.message
    tr, _ = build_transitions(build.problem)
    steps: list[Step] = []
    cut = solve(build.problem, max_iterations=2, transitions=tr, progress=steps.append)
    assert cut.iterations == 2 < full.iterations
    assert not cut.converged and cut.status == "max_iterations"
    assert "stopped at max_iterations = 2" in cut.message
    assert [s.done for s in steps if s.stage == "sweeps"] == [1, 2]
    assert build.to_json()["converged"] is True and build.to_json()["status"] == "converged"


def test_grid_aligned_successors_keep_their_reachability():
    """Regression: float32 interpolation weights moved grid-aligned successors of
    ice_mismatch_braking across min_reachable_weight (141 states changed their best action,
    some their reachability, and the closed loop then collided); the default solve must give
    the reference's J there bit for bit."""
    from mplib.planning.dp import solve
    from mplib.planning.problem import value_problem

    lib = read_library(CONFIGS.parent / "libraries" / "paper_car_mu055.h5")
    problem = value_problem(lib, load_scenario(SCEN / "ice_mismatch_braking.yaml"))
    ref = solve(problem, method="jacobi", compact=False)
    new = solve(problem)
    assert np.array_equal(new.J, ref.J)
    assert np.array_equal(new.best_action, ref.best_action)


@pytest.mark.parametrize("name", ["corner_drift", "lane_change_140"])
def test_drivable_area_dp_is_the_box_dp(planning_library, name):
    """Indexing only the columns where the footprint can be on the road gives the DP over
    the whole grid box bit for bit (J, best actions, sweeps): a corner off the area is what
    it was in the box, a cell that is not free, whose J is ∞."""
    from dataclasses import replace

    from mplib.planning.dp import GridArea, cells_where, solve

    build = planning_library[1][name]
    p = build.problem
    box = replace(p, area=GridArea.box(p.x.size, p.y.size))
    ref = solve(box)
    new = build.value
    assert p.area.n_columns < box.area.n_columns
    assert new.iterations == ref.iterations
    grid = (p.x.size, p.y.size, p.psi.size)
    for q in range(len(p.trims)):  # the box area numbers the columns as the box does
        assert np.array_equal(p.area.to_box(new.J[q], np.inf), ref.J[q].reshape(grid))
        assert np.array_equal(p.area.to_box(new.best_action[q], -1),
                              ref.best_action[q].reshape(grid))
    # the clearance bound drops no column with a footprint on the road at some heading
    on_road = cells_where(box, box.area, p.costs.pose_on_road, 16384).any(axis=1)
    assert np.array_equal(p.area.columns >= 0, on_road.reshape(p.x.size, p.y.size))
    # and the planner's value is the same at successors anywhere on the grid, off-area too
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(p.x[0], p.x[-1], 500),
                             rng.uniform(p.y[0], p.y[-1], 500), rng.uniform(-np.pi, np.pi, 500)])
    trims = rng.integers(0, len(p.trims), 500)
    assert np.array_equal(p.value_at(new.J.astype(float), poses, trims),
                          box.value_at(ref.J.astype(float), poses, trims))


def test_memory_budget_counts_the_indexed_states():
    """A budget below the box's lower bound but above the drivable area's accepts the grid."""
    from mplib.errors import MemoryBudgetError
    from mplib.planning.dp import check_memory, memory_estimate
    from mplib.planning.problem import value_problem

    lib = read_library(CONFIGS.parent / "libraries" / "paper_car_mu055.h5")
    loaded = load_scenario(SCEN / "lane_change_140.yaml")
    p = value_problem(lib, loaded)
    n_actions = sum(len(p.actions[q]) for q in p.trims)
    nq, nx, ny, npsi = p.shape
    box = memory_estimate((nq, nx * ny, npsi), n_actions, box_columns=nx * ny)
    indexed = memory_estimate(p.state_shape, n_actions, box_columns=nx * ny)
    assert indexed < box
    budget = (indexed + box) / 2
    with pytest.raises(MemoryBudgetError):
        check_memory((nq, nx * ny, npsi), n_actions, budget)
    assert value_problem(lib, loaded, max_memory_bytes=budget).state_shape == p.state_shape


def test_a_target_over_the_whole_road_needs_no_transition(planning_library):
    """Regression: a target set holding every free cell (A9's time-only goal) left no start
    to place and the transitions could not be joined; J is then 0 on every free cell."""
    from dataclasses import replace

    from mplib.planning.dp import free_cells, solve

    p = replace(planning_library[1]["lane_change_140"].problem,
                target=lambda poses: np.ones(len(poses), bool))
    v = solve(p)
    free = free_cells(p)
    assert np.all(v.J[:, free] == 0) and np.all(np.isinf(v.J[:, ~free]))
    assert np.all(v.best_action == -1)


def test_cell_target_marks_exactly_the_nodes_whose_cell_meets_the_target():
    """grid.target: cell — a node is a target state when a point of its cell (± half a step)
    lies in the target set; a node test on a 1.2 m goal of a 1 m grid finds one node or none."""
    from mplib.planning.dp import cell_target
    from mplib.planning.geometry import target_set_contains

    x, y = np.arange(0.0, 10.0 + 1e-9, 1.0), np.arange(0.0, 6.0 + 1e-9, 1.0)
    psi = -np.pi + 2 * np.pi * np.arange(1, 37) / 36
    box, heading = ([4.3, 5.5], [2.2, 3.4]), [0.05, 0.12]  # between two 10° nodes

    def contains(poses):
        return target_set_contains(*box, heading, None, poses)

    X, Y, PSI = np.meshgrid(x, y, psi, indexing="ij")
    nodes = np.stack([X, Y, PSI], axis=-1)
    assert not contains(nodes).any()  # no node at all: the node test leaves no target
    marked = cell_target(contains, x, y, psi)(nodes)
    # the cells meeting [4.3, 5.5] x [2.2, 3.4] x [0.05, 0.12] rad: X nodes 4, 5, 6 (cells
    # reach ±0.5 m), Y nodes 2, 3, and the two headings 0 and 10° around the interval
    want = np.zeros_like(marked)
    for i in (4, 5, 6):
        for j in (2, 3):
            for k in np.flatnonzero(np.abs(psi - 0.085) < np.radians(10.0)):
                want[i, j, k] = True
    np.testing.assert_array_equal(marked, want)
