"""CommonRoad files given to solve-dp, plan and simulate directly (imported in memory), and
the import against a library family's index.json (docs/commonroad.md)."""

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.resources import shipped
from tests import paths
from tests.helpers import left_in, needed_speeds_hold, one_line_error, write_index

pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad] (commonroad-io)")
pytest.importorskip("defusedxml", reason="needs the extra mplib-agile[commonroad] (defusedxml)")

DATA = paths.DATA / "commonroad"
TUTORIAL = DATA / "ZAM_Tutorial-1_2_T-1.xml"
LANKER = DATA / "USA_Lanker-1_1_T-1.xml"
US101 = DATA / "USA_US101-3_3_T-1.xml"
runner = CliRunner()



def _family(tmp_path, members):
    """An index.json listing copies of shipped libraries (name -> its μ), as mplib build
    writes it."""
    folder = tmp_path / "family"
    folder.mkdir()
    for name in members:
        shutil.copy(shipped("library")[name], folder / f"{name}.h5")
    return write_index(folder, {f"{name}.h5": mu for name, mu in members.items()})


def _import(tmp_path, xml, *extra):
    out = tmp_path / f"{Path(xml).stem}.yaml"
    res = runner.invoke(app, ["commonroad", "import", str(xml), "--out", str(out), "--json",
                              *extra])
    return res, out


# --------------------------------------------------------------------- import against a family


def test_import_against_a_family_uses_the_member_for_mu_and_its_start_trim(tmp_path):
    index = _family(tmp_path, {"paper_car_mu055": 0.55, "paper_car_mu090": 0.9})
    res, out = _import(tmp_path, LANKER, "--library", str(index))
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["start"]["trim"] == "straight_slow"  # 7.0 m/s, nearest the 7.1 m/s start
    assert any("paper_car_mu090.h5" in n for n in summary["notes"])
    # at mu = 0.7 the member is the 0.55 one (the highest not above), whatever its trims
    res, _ = _import(tmp_path, LANKER, "--library", str(index), "--mu", "0.7", "--force")
    assert res.exit_code == 0, res.output
    assert any("paper_car_mu055.h5 (mu = 0.55" in n for n in json.loads(res.stdout)["notes"])
    # the written scenario names the index, so plan and simulate pick the same member
    from mplib.scenario.load import load_scenario

    assert load_scenario(out).library_path == index.resolve()
    # a CommonRoad goal is met by any state of the trajectory: the DP counts paths through it
    assert load_scenario(out).scenario.target.along_paths


def test_a_family_without_the_speeds_is_refused_naming_both_ranges_and_the_member(tmp_path):
    index = _family(tmp_path, {"paper_car_mu090": 0.9})
    res, out = _import(tmp_path, TUTORIAL, "--library", str(index))
    line = one_line_error(res)
    assert "member paper_car_mu090.h5" in line
    assert needed_speeds_hold(line, 22.0) and "trims span 7.0-11.0 m/s" in line
    assert not out.exists()


def test_a_family_with_no_member_at_or_below_the_mu_is_refused(tmp_path):
    index = _family(tmp_path, {"paper_car_mu090": 0.9})
    res, out = _import(tmp_path, LANKER, "--library", str(index), "--mu", "0.5")
    assert "below every member" in one_line_error(res)
    assert not out.exists()


# --------------------------------------------------------------------- the .xml directly


@pytest.mark.parametrize("xml", [LANKER, US101], ids=lambda p: p.stem)
def test_the_direct_route_gives_the_scenario_the_written_import_gives(tmp_path, xml):
    """Same name, same planning hash (the value function's key), same start and target as
    the YAML that mplib commonroad import writes."""
    from mplib.adapters.commonroad import load_commonroad
    from mplib.scenario.load import load_scenario

    library = shipped("library")["paper_car_mu090"]
    res, out = _import(tmp_path, xml, "--library", "paper_car_mu090")
    assert res.exit_code == 0, res.output
    written = load_scenario(out)
    direct, _ = load_commonroad(xml, library_path=library)
    assert direct.scenario.name == written.scenario.name
    assert direct.planning_hash == written.planning_hash
    assert direct.scenario.start == written.scenario.start
    assert direct.scenario.target == written.scenario.target
    # another mu is another planning problem: the hash must tell them apart
    other, _ = load_commonroad(xml, library_path=_family(tmp_path, {"paper_car_mu055": 0.55}),
                               mu=0.6)
    assert other.planning_hash != written.planning_hash


@pytest.mark.parametrize("command", ["solve-dp", "plan", "simulate"])
def test_an_xml_without_library_is_refused_in_one_line(tmp_path, command):
    res = runner.invoke(app, [command, str(LANKER)])
    assert "needs --library" in one_line_error(res)


@pytest.mark.parametrize("command", ["solve-dp", "plan", "simulate"])
def test_mu_and_planning_problem_are_refused_for_a_scenario_yaml(command):
    res = runner.invoke(app, [command, "dry_road", "--mu", "0.5", "--planning-problem", "1"])
    assert "only for a CommonRoad .xml" in one_line_error(res)


@pytest.mark.parametrize("command", ["plan", "simulate"])
def test_plan_and_simulate_on_an_xml_look_up_the_imports_value_function(command):
    """The direct route reaches the planner with the import's scenario name (the shipped
    library holds no value function for it)."""
    res = runner.invoke(app, [command, str(LANKER), "--library", "paper_car_mu090"])
    assert res.exit_code == 2, res.output
    assert "no value function for scenario 'USA_Lanker-1_1_T-1'" in res.output
    assert "Traceback" not in res.output


def test_an_xml_against_a_library_without_its_speeds_is_refused_before_solving(tmp_path):
    res = runner.invoke(app, ["solve-dp", str(TUTORIAL), "--library", "paper_car_mu090"])
    assert "no trims near the speeds" in one_line_error(res)


def test_an_unknown_planning_problem_of_a_direct_xml_is_refused(tmp_path):
    res = runner.invoke(app, ["plan", str(LANKER), "--library", "paper_car_mu090",
                              "--planning-problem", "7"])
    assert "no planning problem 7" in one_line_error(res)


@pytest.mark.slow
def test_solve_dp_on_the_xml_is_found_by_plan_on_the_xml_and_on_the_yaml(tmp_path):
    """The tutorial re-timed to 11 m/s: solve-dp FILE.xml stores the value function; plan
    FILE.xml finds it (and, honestly, no plan: the car overtaking at 23 m/s cuts in about
    1 s in, and no 11 m/s primitive escapes it); plan on the written import finds the same
    value function (equal hashes) with the same answer, and nothing else is written."""
    xml = tmp_path / "tutorial_11.xml"
    xml.write_text(TUTORIAL.read_text().replace("<exact>22.0</exact>", "<exact>11.0</exact>"))
    library = tmp_path / "lib.h5"
    shutil.copy(shipped("library")["paper_car_mu090"], library)
    res = runner.invoke(app, ["solve-dp", str(xml), "--library", str(library), "--json"])
    assert res.exit_code == 0, res.output
    stored = json.loads(res.stdout)
    solution = tmp_path / "solution.xml"
    res = runner.invoke(app, ["plan", str(xml), "--library", str(library), "--json",
                              "--solution", str(solution)])
    assert res.exit_code == 3, res.output
    direct = json.loads(res.stdout)
    assert "moving obstacles" in direct["reason"] and direct["search"]["expansions"] > 0
    # the value function's own file beside the library, and nothing else
    assert left_in(tmp_path) == ["lib.h5", "lib.h5.vf", "tutorial_11.xml"]
    assert left_in(tmp_path / "lib.h5.vf") == [f"{stored['scenario']}.h5"]
    res, out = _import(tmp_path, xml, "--library", str(library))
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["plan", str(out), "--library", str(library), "--json"])
    assert res.exit_code == 3, res.output
    assert json.loads(res.stdout)["reason"] == direct["reason"]
    from mplib.scenario.load import load_scenario

    written = load_scenario(out)
    assert written.scenario.name == stored["scenario"]
    assert written.planning_hash == stored["scenario_hash"]


@pytest.mark.slow
def test_a_tiny_highway_family_is_built_and_the_tutorial_imports_against_it(tmp_path):
    """One speed (22 m/s), straight only, the clothoid lane change: mplib build writes the
    family, and ZAM_Tutorial-1_2 (22 m/s, refused by the shipped libraries) imports against
    its index with the start trim straight_22ms."""
    spec = tmp_path / "tiny.yaml"
    spec.write_text("vehicle: paper_car\nmu: [0.9]\nspeeds: [22.0]\nmaneuvers: auto\n"
                    "clothoid: {sample_speeds: [20.0, 22.0, 24.0]}\n")
    res = runner.invoke(app, ["build", str(spec), "--out", str(tmp_path / "fam"),
                              "--workers", "1", "--json"])
    assert res.exit_code == 0, res.output
    index = tmp_path / "fam" / "index.json"
    (member,) = json.loads(index.read_text())["libraries"]
    assert member["trims"] == ["straight_22ms"]
    from mplib.library import read_library

    lib = read_library(tmp_path / "fam" / member["path"])
    assert 22.0 in list(lib.clothoid["datasets"]["k_sample_speeds"])
    res, _ = _import(tmp_path, TUTORIAL, "--library", str(index))
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["start"]["trim"] == "straight_22ms"
    # and mplib's solution of it, from the .xml, passes the field's checker
    res = runner.invoke(app, ["solve-dp", str(TUTORIAL), "--library", str(index), "--json"])
    assert res.exit_code == 0, res.output
    solution = tmp_path / "solution.xml"
    res = runner.invoke(app, ["plan", str(TUTORIAL), "--library", str(index), "--json",
                              "--solution", str(solution)])
    assert res.exit_code == 0, res.output
    plan = json.loads(res.stdout)
    assert 3.5 <= plan["arrival_time"] <= 4.0  # the goal's time interval
    res = runner.invoke(app, ["commonroad", "check", str(TUTORIAL), str(solution), "--json"])
    assert res.exit_code == 0, res.output
    (verdict,) = json.loads(res.stdout)  # one planning problem
    assert verdict["passed"] and verdict["min_clearance_m"] > 0


@pytest.mark.parametrize(("xml", "family"), [
    ("ZAM_Tutorial-1_1_T-1", "commonroad_highway"), ("ZAM_Tutorial-1_2_T-1", "commonroad_highway"),
    ("DEU_A9-3_1_T-1", "commonroad_highway"), ("USA_US101-3_3_T-1", "commonroad_urban"),
    ("USA_Lanker-1_1_T-1", "commonroad_urban")])
def test_the_shipped_commonroad_specs_have_a_straight_trim_near_each_initial_speed(xml, family):
    """At the import's μ, each scenario's spec has a straight speed within the import's
    tolerance of the initial speed (the start trim), and trims reaching into the goal's
    velocity interval."""
    from commonroad.common.file_reader import CommonRoadFileReader

    from mplib.adapters.commonroad import DEFAULT_MU, SPEED_TOLERANCE, import_scenario
    from mplib.families.spec import load_spec
    from mplib.resources import data_root

    spec = load_spec(data_root() / "configs" / "families" / f"{family}.yaml").spec
    assert DEFAULT_MU in spec.mu
    _, problems = CommonRoadFileReader(DATA / f"{xml}.xml").open()
    v0 = float(next(iter(problems.planning_problem_dict.values())).initial_state.velocity)
    assert min(abs(v - v0) for v in spec.speeds) <= SPEED_TOLERANCE
    speeds = [*spec.speeds, *([spec.slow.speed] if spec.slow else [])]
    lo, hi = import_scenario(DATA / f"{xml}.xml").speeds_needed
    assert lo <= max(speeds) + SPEED_TOLERANCE and hi >= min(speeds) - SPEED_TOLERANCE
