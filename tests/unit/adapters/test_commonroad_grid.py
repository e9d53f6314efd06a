"""The import's DP grid (mplib.adapters.commonroad): no larger than what the car can drive
before a timed goal's window closes, and no finer than solve-dp's budget allows."""

import math

import numpy as np
import pytest

pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad] (commonroad-io)")

from mplib.adapters.commonroad import (
    DEFAULT_DP_BUDGET_S,
    GRID_STEPS_M,
    _grid,
    _reach,
    import_scenario,
    load_commonroad,
)
from mplib.resources import shipped
from tests import paths


def test_the_grid_ends_where_no_plan_arrives_in_time():
    """A goal that closes at 3 s, at most 10 m/s: no plan gets further than 30 m (plus half the
    car and the margin) from the start, so the grid stops there; the target box still lies
    on it. Without a time, or without the speeds (no library), the box is as before."""
    start, bounds = [0.0, 0.0, 0.0], (-500.0, -500.0, 500.0, 500.0)
    target = {"x": [20.0, 400.0], "y": [-2.0, 2.0], "time": [1.0, 3.0]}
    reach = _reach(target, 10.0, 4.0)
    assert reach == pytest.approx(30.0 + 2.0 + 10.0)
    notes = []
    grid = _grid(start, target, bounds, reach, notes)
    assert grid["x"][:2] == [-20, 42] and grid["y"][:2] == [-22, 22]
    assert "42 m" in notes[0]
    wide = _grid(start, target, bounds, None, [])
    assert wide["x"][:2] == [-20, 420]
    assert _reach({k: v for k, v in target.items() if k != "time"}, 10.0, 4.0) is None
    assert _reach(target, None, 4.0) is None
    # alternatives: the latest window counts; one without a time lifts the bound
    alt = {"x": [0, 1], "y": [0, 1], "alternatives": [{"time": [0, 2]}, {"time": [0, 5]}]}
    assert _reach(alt, 10.0, 4.0) == pytest.approx(50.0 + 12.0)
    assert _reach({**alt, "alternatives": [{"time": [0, 2]}, {}]}, 10.0, 4.0) is None


def test_a_target_out_of_reach_keeps_the_box():
    """Where even the reach box misses the target box, the grid stays the old box (the
    planner then says the window cannot be met, rather than the load refusing a target
    off the grid)."""
    start, bounds = [0.0, 0.0, 0.0], (-500.0, -500.0, 500.0, 500.0)
    target = {"x": [300.0, 310.0], "y": [-2.0, 2.0], "time": [1.0, 3.0]}
    grid = _grid(start, target, bounds, _reach(target, 10.0, 4.0), [])
    assert grid["x"][1] >= 310


# ------------------------------------------------------------- the work estimate and budget

LANKER = paths.DATA / "commonroad" / "USA_Lanker-1_1_T-1.xml"
US101 = paths.DATA / "commonroad" / "USA_US101-3_3_T-1.xml"
TIME_ONLY = paths.DATA / "commonroad" / "dev" / "USA_US101-3_4_T-1.xml"
LIBRARY = shipped("library")["paper_car_mu090"]


@pytest.mark.parametrize("xml", [LANKER, US101, TIME_ONLY], ids=lambda p: p.stem)
def test_the_work_estimate_bounds_the_real_counts_within_a_stated_factor(xml):
    """The import's estimate against the problem solve-dp builds on the same grid: the
    columns within 10 % (the road the footprint reaches), the placements (free cells
    outside the target × actions) at least the real ones and at most 1.5× on these multi-lane
    roads (docs/planning.md states 1.2-1.6× on the dev set's, more on single narrow lanes),
    0 where the goal is time only (every cell is a target), and the bytes an upper bound of
    the solve's own memory estimate with the real counts (so solve-dp's check passes)."""
    from mplib.library import read_library
    from mplib.planning.dp import free_cells, memory_estimate
    from mplib.planning.problem import value_problem

    loaded, result = load_commonroad(xml, library_path=LIBRARY, dp_budget_s=math.inf)
    work = result.work
    problem = value_problem(read_library(LIBRARY, value_functions=()), loaded)
    free = free_cells(problem).ravel()
    starts = int((free & ~problem.target_cells()).sum())
    n_actions = sum(len(problem.actions[q]) for q in problem.trims)
    real = starts * n_actions
    assert work.step_m == 1.0
    assert work.columns == pytest.approx(problem.indexed_area.n_columns, rel=0.10)
    assert work.free_cells >= free.sum()
    if real == 0:
        assert work.placements == 0
    else:
        assert real <= work.placements <= 1.5 * real
    assert work.memory_bytes >= memory_estimate(problem.state_shape, n_actions, starts)


def test_over_the_budget_the_grid_is_coarser_and_a_note_says_why():
    """A budget under the 1 m grid's estimate: the first step of GRID_STEPS_M whose
    estimate is within it, the same box, a note with both estimates; the scenario loads,
    and its estimate is within the budget. A budget no grid meets takes the coarsest."""
    from mplib.scenario.load import scenario_from_mapping

    full = import_scenario(LANKER, library_path=LIBRARY, dp_budget_s=math.inf)
    budget = full.work.seconds / 3
    coarse = import_scenario(LANKER, library_path=LIBRARY, dp_budget_s=budget)
    step = coarse.mapping["grid"]["x"][2]
    assert step == coarse.mapping["grid"]["y"][2] == coarse.work.step_m > 1.0
    assert coarse.work.seconds <= budget
    # the first step within the budget: the one before it was over
    before = GRID_STEPS_M[GRID_STEPS_M.index(step) - 1]
    assert full.work.seconds / before**2 > budget
    grid, old = coarse.mapping["grid"], full.mapping["grid"]
    assert grid["x"][0] == old["x"][0] and grid["x"][1] >= old["x"][1]
    assert grid["x"][1] - grid["x"][0] == pytest.approx(
        step * round((grid["x"][1] - grid["x"][0]) / step))
    assert [n for n in coarse.notes if f"position step is {step:g} m" in n
            and "--dp-budget-s" in n]
    x, _, _ = scenario_from_mapping(coarse.mapping, LANKER).scenario.grid.axes()
    assert x[1] - x[0] == pytest.approx(step)
    tiny = import_scenario(LANKER, library_path=LIBRARY, dp_budget_s=1e-9)
    assert tiny.work.step_m == GRID_STEPS_M[-1]


def test_under_the_budget_the_scenario_is_the_full_grid_byte_for_byte():
    """Within the default budget the import writes what the 1 m grid gives, unchanged:
    no note, the same text as with an unlimited budget."""
    default = import_scenario(US101, library_path=LIBRARY)
    assert default.work.seconds <= DEFAULT_DP_BUDGET_S
    assert default.text == import_scenario(US101, library_path=LIBRARY,
                                           dp_budget_s=math.inf).text
    assert not [n for n in default.notes if "position step" in n]


@pytest.mark.parametrize("budget", [0.0, -1.0, math.nan])
def test_a_budget_that_is_no_time_is_refused(budget):
    from mplib.adapters.commonroad import CommonRoadError

    with pytest.raises(CommonRoadError, match="--dp-budget-s: expected a time > 0 s"):
        import_scenario(US101, library_path=LIBRARY, dp_budget_s=budget)


def test_a_memory_refusal_names_the_imports_remedy_only_on_an_import(tmp_path, monkeypatch):
    """solve-dp refused for memory on a CommonRoad import says that the import coarsens the
    grid; on a scenario of the user's own (corner_drift) the refusal stays as it was."""
    from typer.testing import CliRunner

    from mplib.cli import app
    from tests.helpers import one_line_error

    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    res = runner.invoke(app, ["solve-dp", str(LANKER), "--library", str(LIBRARY),
                              "--max-memory-mb", "1"])
    assert res.exit_code == 2 and "Traceback" not in res.output
    line = res.output.strip().splitlines()[-1]  # after the import's notes
    assert line.startswith("error:") and "budget of 1 MiB" in line
    assert "is a CommonRoad import" in line and "--dp-budget-s" in line
    res = runner.invoke(app, ["solve-dp", "corner_drift", "--max-memory-mb", "1"])
    line = one_line_error(res, 2)
    assert "budget of 1 MiB" in line and "CommonRoad" not in line


@pytest.mark.parametrize("command", ["import", "solve"])
def test_the_commands_refuse_a_budget_that_is_no_time_in_one_line(tmp_path, command):
    """`commonroad import` and `commonroad solve` refuse --dp-budget-s 0 before anything
    runs or is written: one line, exit 2."""
    from typer.testing import CliRunner

    from mplib.cli import app
    from tests.helpers import one_line_error

    out = tmp_path / ("x.yaml" if command == "import" else "res")
    args = ["commonroad", command, str(US101), "--library", str(LIBRARY), "--out", str(out),
            "--dp-budget-s", "0"]
    line = one_line_error(CliRunner().invoke(app, args), 2)
    assert "--dp-budget-s: expected a time > 0 s" in line
    assert not out.exists()
    if command == "import":  # a budget that is a time: the estimate is in the JSON summary
        import json

        res = CliRunner().invoke(app, [*args[:-1], "5", "--json"])
        assert res.exit_code == 0, res.output
        work = json.loads(res.stdout)["dp_work"]
        assert work["seconds"] <= 5 and work["step_m"] > 1


def test_the_feasible_share_is_the_share_of_placements_that_stay_on_the_road():
    """On a 100 × 4 m strip, a straight path of length d along the strip stays on it from a
    share (100 − d)/100 of the starts; across it (heading 90°) from a share (4 − d)/4, and
    never when d > 4; the share of a mix is their mean. From a fixed seed."""
    from types import SimpleNamespace

    from shapely.geometry import box

    from mplib.adapters.commonroad import feasible_share

    strip = box(0.0, 0.0, 100.0, 4.0)

    def straight(length: float) -> SimpleNamespace:
        s = np.linspace(0.0, length, 21)
        return SimpleNamespace(path=np.c_[s, np.zeros_like(s), np.zeros_like(s)])

    along = np.array([0.0])
    assert feasible_share(strip, [straight(20.0)], along) == pytest.approx(0.8, abs=0.03)
    assert feasible_share(strip, [straight(2.0)], np.array([np.pi / 2])) == pytest.approx(
        0.5, abs=0.04)
    assert feasible_share(strip, [straight(5.0)], np.array([np.pi / 2])) == 0.0
    mixed = feasible_share(strip, [straight(20.0), straight(60.0)], along)
    assert mixed == pytest.approx(0.6, abs=0.04)
    assert mixed == feasible_share(strip, [straight(20.0), straight(60.0)], along)
