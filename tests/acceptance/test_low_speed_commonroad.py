"""Issue 21 §2 and §4 end to end, with the real commands: a start at rest and one at 0.4 m/s
each plan and drive (``simulate --solution``, closed loop) on a bmw_320i family, and
``--planning-problem all`` writes one solution file for both (``commonroad solve`` too),
which the drivability checker verifies for each problem (kinematic feasibility and
``valid_solution`` included).

The general family takes 7 min to build; these tests build a tiny one
(``tests/data/families/bmw_low_speed.yaml``, 0-6 m/s), cached in pytest's cache folder by the
hash of its spec and of mplib's code and configs (see :func:`low_speed_family`).
"""

import hashlib
import json
import os
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mplib.cli import app
from tests import paths

pytest.importorskip("commonroad_dc", reason="needs the extra mplib-agile[commonroad]")

SPEC = paths.DATA / "families" / "bmw_low_speed.yaml"
LOW_SPEED = paths.DATA / "commonroad" / "synthetic" / "ZAM_LowSpeed-1_1_T-1.xml"
"""Two planning problems: 1 at rest, 2 at 0.4 m/s (see make_low_speed.py beside it)."""
START_SPEEDS_MPS = {1: 0.0, 2: 0.4}
runner = CliRunner()


BUILT_FROM = ("vehicle", "primitives", "families", "library", "config.py",
              "data/configs/vehicles")
"""What a family is made of, in the mplib package: the model, the trim and maneuver solvers,
the build and its tasks, the library writer, config validation and the shipped vehicles."""


def _family_key() -> str:
    """sha256 of the spec and of the files of :data:`BUILT_FROM`: a family built from other
    code is not reused (a change to the planner or the command line does not rebuild it)."""
    digest = hashlib.sha256(SPEC.read_bytes())
    package = paths.ROOT / "mplib"
    for part in BUILT_FROM:
        folder = package / part
        for path in sorted(folder.rglob("*.py")) + sorted(folder.rglob("*.yaml")) or [folder]:
            digest.update(str(path.relative_to(package)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


@pytest.fixture(scope="session")
def low_speed_family(request, tmp_path_factory) -> Path:
    """``index.json`` of a copy of the tiny bmw_320i family (the copy takes the tests' value
    functions; the cached family stays as built). Built once into pytest's cache folder
    (``.pytest_cache/d/mplib-low-speed-family/<key>``, the families of other keys removed),
    or into a temporary folder when the cache is off (``-p no:cacheprovider``)."""
    from mplib.families.family import build_family
    from mplib.families.spec import load_spec

    key = _family_key()
    cache = getattr(request.config, "cache", None)  # None with -p no:cacheprovider
    root = (cache.mkdir("mplib-low-speed-family") if cache is not None
            else tmp_path_factory.mktemp("low-speed-build"))
    built = root / key
    if not (built / "index.json").is_file():
        building = root / f".{key}.{os.getpid()}"
        result = build_family(load_spec(SPEC), building, workers=2)
        assert result.failed == [], [o.message for o in result.failed]
        for old in root.iterdir():
            if old != building:
                shutil.rmtree(old, ignore_errors=True)
        building.rename(built)  # complete, or not there at all
    copy = tmp_path_factory.mktemp("low-speed-family") / "family"
    shutil.copytree(built, copy, ignore=shutil.ignore_patterns(".cache", ".*.lock"))
    return copy / "index.json"


def _check(solution: Path, xml: Path = LOW_SPEED) -> list[dict]:
    res = runner.invoke(app, ["commonroad", "check", str(xml), str(solution), "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


@pytest.mark.slow
def test_starts_at_rest_and_at_0_4_mps_plan_and_drive_and_the_checker_verifies_both(
        low_speed_family, tmp_path):
    """Every planning problem solved, planned and driven with --planning-problem all; each
    command writes ONE solution file holding both problems, which starts at the exact
    initial states and passes every part of the check."""
    from mplib.adapters.commonroad_solution import read_solution

    library = ["--library", str(low_speed_family)]
    res = runner.invoke(app, ["solve-dp", str(LOW_SPEED), "--planning-problem", "all",
                              *library, "--json"])
    assert res.exit_code == 0, res.output
    assert [v["scenario"] for v in json.loads(res.stdout)] == [
        "ZAM_LowSpeed-1_1_T-1_pp1", "ZAM_LowSpeed-1_1_T-1_pp2"]
    for command in ("plan", "simulate"):
        solution = tmp_path / f"{command}.xml"
        res = runner.invoke(app, [command, str(LOW_SPEED), "--planning-problem", "all",
                                  *library, "--solution", str(solution)])
        assert res.exit_code == 0, res.output
        assert "planning problems 1, 2" in res.stderr
        written = read_solution(solution).planning_problem_solutions
        starts = {p.planning_problem_id: p.trajectory.state_list[0].velocity for p in written}
        assert starts == pytest.approx(START_SPEEDS_MPS, abs=1e-6)
        results = _check(solution)
        assert [r["planning_problem"] for r in results] == [1, 2]
        for r in results:
            assert r["feasible"] and r["valid_solution"] and r["passed"], (command, r)
            error = r["start_error"]
            # the standard: position, heading and speed exact to 1e-6; yaw rate and
            # slip angle are the stored cut's below the kinematic blend speed (2 m/s), where
            # the sideslip is undefined (docs/planning.md, "The entry stage"): small, not exact
            assert max(error[k] for k in ("position_m", "orientation_rad", "velocity_mps")
                       ) < 1e-6, (command, error)
            assert error["yaw_rate_radps"] < 1e-3 and error["slip_angle_rad"] < 1e-2, error
            assert r["goal_reached"] and r["length_m"] > 25.0  # to a goal 30-40 m ahead


@pytest.mark.slow
def test_commonroad_solve_all_writes_a_file_per_problem_and_one_that_holds_them_all(
        low_speed_family, tmp_path):
    """``commonroad solve --planning-problem all`` keeps a file (and a row) per problem, and
    writes the file the benchmark submits, both problems in one; each row carries that
    file's verdict, which the checker gives independently, ``valid_solution`` included (a
    file of one problem fails it: it wants every problem of the scenario)."""
    from mplib.adapters.commonroad_solution import check_solution, read_solution

    out = tmp_path / "batch"
    res = runner.invoke(app, ["commonroad", "solve", str(LOW_SPEED), "--library",
                              str(low_speed_family), "--out", str(out), "--planning-problem",
                              "all", "--workers", "1", "--json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)["rows"]
    assert [r["planning_problem"] for r in rows] == [1, 2]
    combined = out / "ZAM_LowSpeed-1_1_T-1_solution.xml"
    written = read_solution(combined).planning_problem_solutions
    assert [p.planning_problem_id for p in written] == [1, 2]
    for r, verdict in zip(rows, _check(combined), strict=True):
        own = Path(r["solution"])
        assert own.name == f"ZAM_LowSpeed-1_1_T-1_pp{r['planning_problem']}_solution.xml"
        assert own.is_file()
        (alone,) = check_solution(LOW_SPEED, own)
        assert alone.valid_solution is False and "must be solved" in alone.valid_solution_message
        assert r["combined_solution"] == str(combined)
        assert verdict["passed"] and verdict["valid_solution"]
        assert r["verified"] and r["status"] == "verified" and r["reason"] == ""
        assert r["valid_solution"] is True and r["goal_reached"] and r["feasible"]


GENERAL_FAMILY = paths.ROOT / "out" / "commonroad_dry"
"""The general family (configs/families/commonroad_dry.yaml, 7 min to build on 2 cores)."""
US101_STOP = paths.DATA / "commonroad" / "dev" / "USA_US101-4_3_T-1.xml"


@pytest.mark.slow
@pytest.mark.skipif(not (GENERAL_FAMILY / "index.json").is_file(),
                    reason="needs the general family: mplib build configs/families/"
                           "commonroad_dry.yaml --out out/commonroad_dry")
def test_us101_4_3_closed_loop_stops_without_rolling_back_and_passes_the_checker(
        tmp_path, monkeypatch):
    """Regression (issue 21 §2): with the search clock fixed at 0.01 s a reading, the closed
    loop of USA_US101-4_3 follows a plan that stops, and at rest the plant's brake turned the
    rear wheels backwards: the car rolled back to −0.17 m/s and the checker refused those
    transitions (kinematic feasibility). Now the car comes to rest, never below −1 mm/s, and
    every part of the checker's verdict passes."""
    import h5py

    from mplib.planning import planner as planners

    search = planners.timed_search

    def fixed_clock(*a, clock=None, **k):
        ticks = iter(range(10**9))
        return search(*a, clock=lambda: 0.01 * next(ticks), **k)

    monkeypatch.setattr(planners, "timed_search", fixed_clock)
    family = tmp_path / "family"
    shutil.copytree(GENERAL_FAMILY, family, ignore=shutil.ignore_patterns(".cache", ".*.lock"))
    (lib,) = family.glob("*.h5")
    scenario, solution, run = tmp_path / "us101.yaml", tmp_path / "S.xml", tmp_path / "run.h5"
    for args in (["commonroad", "import", str(US101_STOP), "--library",
                  str(family / "index.json"), "--out", str(scenario)],
                 ["solve-dp", str(scenario), "--library", str(lib)],
                 ["simulate", str(scenario), "--library", str(lib), "--solution",
                  str(solution), "--out", str(run)]):
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.output
    with h5py.File(run, "r") as f:
        speed = f["log/state"][:, 3]
    assert speed.min() >= -1e-3
    assert (abs(speed) <= 1e-3).sum() >= 20  # at rest for at least 1 s of the 0.05 s log
    (result,) = _check(solution, US101_STOP)
    assert result["feasible"] and result["valid_solution"] and result["passed"], result
