"""The DP's target along the paths (dp.ValueProblem.path_targets): a transition that passes
through a goal state reaches it, as the planner meets a goal inside a primitive."""

import numpy as np
import pytest

from mplib.planning import dp
from mplib.planning.actions import Action
from mplib.planning.costs import CostModel, CostWeights
from mplib.planning.fields import NO_OBSTACLE_M, Fields
from mplib.planning.geometry import Footprint, TargetSet

CAR = Footprint(4.508, 1.61)
SPEED = 10.0  # the one trim's speed [m/s]; the reference is 12 m/s, so coasting costs
STRIP = TargetSet((0.3, 1.7), (-2.0, 2.0))  # no grid node inside; the path samples at x = 1
SINK = TargetSet((39.5, 40.5), (-0.5, 0.5))  # the node (40, 0): the target cells


def _coast(tau: float) -> Action:
    t = np.linspace(0.0, tau, round(SPEED * tau) + 1)  # a sample every metre
    path = np.column_stack([SPEED * t, 0 * t, 0 * t])
    body = np.column_stack([np.full(t.size, SPEED), 0 * t, 0 * t])
    return Action("coast", "coast", "straight", "straight", tau, t, path, body,
                  np.zeros((t.size, 2)), 0.0, {"tau": tau})


def _problem(path_targets) -> dp.ValueProblem:
    step = 0.1
    xs, ys = np.arange(-50.0, 50.0 + 1e-9, step), np.arange(-3.0, 3.0 + 1e-9, step)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    data = np.zeros((5, xs.size, ys.size))
    data[0] = np.minimum(2.0 - np.abs(gy), 50.0 - np.abs(gx))  # the road |Y| <= 2 m
    data[1] = NO_OBSTACLE_M
    data[3] = 1.0  # the reference heads along +X
    weights = CostWeights(1.0, 0.0, 1.0, 0.0, 0.1, (1.0, 1.0, 1.0, 1.0))
    costs = CostModel(Fields(np.array([xs[0], ys[0]]), step, data), weights, 12.0,
                      CAR.offsets, CAR.radius)
    x, y = np.arange(-45.0, 45.5, 1.0), np.arange(-1.0, 1.5, 1.0)
    psi = np.radians(np.arange(-180.0, 180.0, 10.0))
    actions = {"straight": [_coast(tau) for tau in (0.5, 1.0, 2.0)]}
    return dp.ValueProblem(x, y, psi, ["straight"], actions, costs, SINK.contains,
                           path_targets=path_targets)


def _J(problem, value, pose) -> float:
    return float(problem.value_at(value.J.astype(float), np.array([pose]), np.array([0]))[0])


def test_a_path_through_a_narrow_goal_reaches_it():
    """Regression (USA_Lanker-2_12, a 2 × 2.5 m goal ±5° met mid-turn): the DP counted a goal
    only at a primitive's end, so a goal no grid node lies in was reached only by detours,
    or not at all. From x = −30 m the strip at x ∈ [0.3, 1.7] is crossed 3.5 s of coasting
    on (−30 → −10 → 0, then a 0.5 s coast through x = 1), where the node at 40 m takes 7 s;
    each coast costs its time × the same rate (a constant speed error)."""
    plain, through = _problem(()), _problem([STRIP])
    v_plain, v_through = dp.solve(plain), dp.solve(through)
    rate = _J(plain, v_plain, (35.0, 0.0, 0.0)) / 0.5  # 35 → 40: one 0.5 s coast
    assert rate > 0
    assert _J(plain, v_plain, (-30.0, 0.0, 0.0)) == pytest.approx(7.0 * rate, rel=1e-6)
    assert _J(through, v_through, (-30.0, 0.0, 0.0)) == pytest.approx(3.5 * rate, rel=1e-6)
    # past the strip nothing changes: the way on is to the node at 40 m
    assert _J(through, v_through, (10.0, 0.0, 0.0)) == pytest.approx(
        _J(plain, v_plain, (10.0, 0.0, 0.0)), rel=1e-9)


def test_path_meets_tests_the_samples_of_the_placed_path():
    """A 1 s coast from x = −8 samples x = −8 … 2: it meets the strip (at x = 1); from
    x = −10.8 its samples end at −0.8 and miss it; heading the other way it never gets there."""
    act = _coast(1.0)
    starts = np.array([[-8.0, 0.0, 0.0], [-10.8, 0.0, 0.0], [-8.0, 0.0, np.pi], [30.0, 0, 0]])
    np.testing.assert_array_equal(dp.path_meets([STRIP], starts, act),
                                  [True, False, False, False])


def test_only_a_scenario_that_asks_counts_paths_through_its_goal():
    """target.along_paths gates the path targets: a shipped scenario (the paper's terminal
    target set) keeps the value function it had before the key, the CommonRoad import's
    scenarios set it."""
    import dataclasses

    from mplib.library import read_library
    from mplib.planning.problem import value_problem
    from mplib.scenario.load import load_scenario
    from tests.paths import ROOT

    loaded = load_scenario(ROOT / "configs" / "scenarios" / "dry_road.yaml")
    lib = read_library(ROOT / "libraries" / "paper_car_mu090.h5", value_functions=())
    assert not loaded.scenario.target.along_paths
    assert value_problem(lib, loaded).path_targets == ()
    target = dataclasses.replace(loaded.scenario.target, along_paths=True)
    along = dataclasses.replace(loaded, scenario=dataclasses.replace(loaded.scenario,
                                                                     target=target))
    assert len(value_problem(lib, along).path_targets) == len(target.states) == 1
