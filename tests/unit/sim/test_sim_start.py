"""The closed loop starts the plant at the declared initial state (issue 21 §3): a start's
yaw rate and sideslip, not only its pose and speed."""

import dataclasses
import math
import shutil

import pytest

from mplib.pipeline import solve_dp
from mplib.scenario.load import load_scenario
from mplib.sim.closed_loop import simulate
from tests.conftest import CONFIGS

DRY_ROAD = CONFIGS / "scenarios" / "dry_road.yaml"


@pytest.mark.slow
def test_the_plant_starts_turning_and_sliding_as_declared(tmp_path):
    """dry_road with a start yawing at 0.05 rad/s and sliding at 0.02 rad: the first logged
    state is that state (1e-9), the trim's speed kept, and the loop still reaches the
    target clear of the stopped car."""
    lib = tmp_path / "lib.h5"
    loaded = load_scenario(DRY_ROAD)
    shutil.copy(loaded.library_path, lib)
    solve_dp(DRY_ROAD, lib)
    start = dataclasses.replace(loaded.scenario.start, yaw_rate=0.05, sideslip=0.02)
    scenario = dataclasses.replace(loaded.scenario, start=start)
    result = simulate(dataclasses.replace(loaded, scenario=scenario), lib)
    first = result.log.arrays()["state"][0]
    trim = result.planner.lib.trims[start.trim].body_state
    assert first[:3].tolist() == pytest.approx(start.pose, abs=1e-9)
    assert first[5] == pytest.approx(0.05, abs=1e-9)
    assert math.atan2(first[4], first[3]) == pytest.approx(0.02, abs=1e-9)
    assert math.hypot(first[3], first[4]) == pytest.approx(math.hypot(*trim[:2]), abs=1e-9)
    s = result.summary
    assert s.reached_target and not s.collision and not s.left_road
