"""The import's DP grid (mplib.adapters.commonroad): no larger than what the car can drive
before a timed goal's window closes."""

import pytest

pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad] (commonroad-io)")

from mplib.adapters.commonroad import _grid, _reach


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
