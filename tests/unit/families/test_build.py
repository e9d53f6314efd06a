"""mplib build: the spec, automatic trims and durations, the family index, the task cache."""

import json
import math
import os

import numpy as np
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.config import to_mapping
from mplib.errors import ConfigError, WriteRefused
from mplib.families import family
from mplib.families.executor import SerialExecutor
from mplib.families.family import build_family
from mplib.families.spec import auto_pairs, load_spec, trim_specs
from mplib.families.tasks import (
    maneuver_task,
    record_to_json,
    trim_from_json,
    trim_set_task,
)
from mplib.library import read_library
from mplib.vehicle.params import GRAVITY, load_vehicle
from tests.conftest import CONFIGS
from tests.helpers import MANEUVER_TOL, TRIM_TOL, one_line_error, write_family

SMALL = """\
vehicle: {vehicle}
mu: [0.55]
speeds: [11.0]
turns: {{lateral_acceleration: [0.5]}}
"""


@pytest.fixture
def small_spec(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL.format(vehicle=CONFIGS / "vehicles" / "paper_car.yaml"))
    return load_spec(path)


def test_spec_names_a_shipped_vehicle_and_asks_for_the_trims(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("vehicle: paper_car\nmu: [0.3]\nspeeds: [8.0, 8.5]\n"
                    "turns: {lateral_acceleration: [0.3]}\ndrift: {}\nslow: {speed: 5.0}\n")
    loaded = load_spec(path)
    assert loaded.vehicle.params.name == "paper_car"
    specs = {s.name: s for s in trim_specs(loaded.spec, 0.3)}
    assert list(specs) == ["straight_8ms", "left_turn_8ms_a30", "right_turn_8ms_a30",
                           "straight_8p5ms", "left_turn_8p5ms_a30", "right_turn_8p5ms_a30",
                           "drift_left", "drift_right", "straight_slow"]
    # ψ̇ = a_y/ẋ with a_y = 0.3·μ·g
    assert specs["left_turn_8ms_a30"].fix["yaw_rate"] == pytest.approx(0.3 * 0.3 * GRAVITY / 8)
    assert specs["right_turn_8ms_a30"].fix["yaw_rate"] < 0


@pytest.mark.parametrize("text, fragment", [
    ("vehicle: paper_car\nmu: [0.3]\nspeeds: []\n", "speeds"),
    ("vehicle: paper_car\nmu: [0.3, 0.3]\nspeeds: [8.0]\n", "mu: values repeat"),
    ("vehicle: paper_car\nmu: [-1]\nspeeds: [8.0]\n", "mu"),
    ("vehicle: paper_car\nmu: [0.3]\nspeeds: [8.0]\nturns: {lateral_acceleration: [1.2]}\n",
     "lateral_acceleration"),
    ("vehicle: paper_car\nmu: [0.3]\nspeeds: [8.0]\nmaneuvers: some\n", "maneuvers"),
    ("vehicle: paper_car\nmu: [0.3]\nspeeds: [8.0]\ncolour: red\n", "colour"),
    # issue 18 §8: two turns or two pairs of the same name were an internal error
    ("vehicle: paper_car\nmu: [0.3]\nspeeds: [8.0]\n"
     "turns: {lateral_acceleration: [0.3, 0.302]}\n", "same trim name"),
    ("vehicle: paper_car\nmu: [0.3]\nspeeds: [8.0, 11.0]\nmaneuvers: [{from: straight_8ms, "
     "to: straight_11ms}, {from: straight_8ms, to: straight_11ms}]\n",
     "'straight_8ms_to_straight_11ms'"),
])
def test_bad_spec_is_refused_naming_the_key(tmp_path, text, fragment):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=fragment):
        load_spec(path)


def test_trim_set_solves_turns_at_the_asked_lateral_acceleration(paper_vehicle):
    mu = 0.3
    out = trim_set_task(paper_vehicle.resolved_yaml, mu, [
        {"name": "t", "fix": {"vx": 8.0, "yaw_rate": 0.6 * mu * GRAVITY / 8.0},
         "branch": "normal", "turn": "left"},
        {"name": "beyond", "fix": {"vx": 8.0, "yaw_rate": 1.3 * mu * GRAVITY / 8.0},
         "branch": "normal", "turn": "left"},
        {"name": "drift_left", "fix": {"front_steer": 0.0, "rear_slip_ratio": 0.1},
         "branch": "drift", "turn": "left"}])
    trims = {t["name"]: trim_from_json(t) for t in out["trims"]}
    t = trims["t"]
    assert t.residual < 1e-8
    assert t.body_state[0] * t.body_state[2] == pytest.approx(0.6 * mu * GRAVITY)
    # beyond the friction limit: reported and left out, not an error of the set
    assert [x["name"] for x in out["left_out"]] == ["beyond"]
    assert "beyond" in out["left_out"][0]["reason"]
    # both drift roots (left and right) are found; the left one kept
    assert trims["drift_left"].extra["roots_found"] == 2
    assert trims["drift_left"].body_state[2] > 0


def test_records_round_trip_through_json_exactly(paper_vehicle):
    out = trim_set_task(paper_vehicle.resolved_yaml, 0.55, [
        {"name": "s", "fix": {"vx": 11.0, "front_steer": 0.0}, "turn": "straight"}])
    record = trim_from_json(json.loads(json.dumps(out["trims"][0])))
    again = record_to_json(record)
    assert again == out["trims"][0]
    assert record.eigenvalues.dtype.kind == "c"


def _settings(loaded):
    return {k: to_mapping(getattr(loaded.spec, k))
            for k in ("search", "objective", "feedback", "solver")}


def _ends(paper_vehicle, mu, specs):
    out = trim_set_task(paper_vehicle.resolved_yaml, mu, [to_mapping(s) for s in specs])
    return {t["name"]: family._end(t) for t in out["trims"]}


def test_duration_is_the_shortest_that_converges_within_the_margin(paper_vehicle, small_spec):
    ends = _ends(paper_vehicle, 0.55, trim_specs(small_spec.spec, 0.55))
    a, b = ends["straight_11ms"], ends["left_turn_11ms_a50"]
    out = maneuver_task(paper_vehicle.resolved_yaml, 0.55, "m", a, b, _settings(small_spec))
    search = small_spec.spec.search
    record = out["record"]
    duration = record["duration"]
    tries = {d: ok for d, ok, _ in out["tries"]}
    assert tries[duration]
    shorter = round(duration - search.resolution, 6)
    assert duration <= search.min_duration + 1e-9 or tries.get(shorter) is False
    assert out["utilisation_reached"] <= search.margin + 1e-6
    assert record["extra"]["utilisation_margin"] == pytest.approx(search.margin)


def test_a_pair_with_no_feasible_duration_is_left_out(paper_vehicle, small_spec, tmp_path):
    # 8 → 14 m/s within 0.5 s would need ~12 m/s²: beyond any road
    from dataclasses import replace

    from mplib.families.spec import Search

    specs = [s for s in trim_specs(load_spec(_write(tmp_path, "vehicle: paper_car\nmu: [0.55]\n"
                                                    "speeds: [8.0, 14.0]\n")).spec, 0.55)]
    ends = _ends(paper_vehicle, 0.55, specs)
    settings = _settings(small_spec)
    settings["search"] = to_mapping(replace(Search(), min_duration=0.25, max_duration=0.5))
    out = maneuver_task(paper_vehicle.resolved_yaml, 0.55, "m", ends["straight_8ms"],
                        ends["straight_14ms"], settings)
    assert out["record"] is None
    assert "no feasible maneuver up to 0.5 s" in out["reason"]


def _write(tmp_path, text):
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    return path


def test_auto_pairs_connect_every_trim_both_ways(tmp_path):
    loaded = load_spec(_write(tmp_path, "vehicle: paper_car\nmu: [0.55]\nspeeds: [8.0, 11.0]\n"
                              "turns: {}\ndrift: {}\nslow: {speed: 5.0}\n"))
    speeds = {s.name: s.fix.get("vx", 10.0) for s in trim_specs(loaded.spec, 0.55)}
    pairs = auto_pairs(loaded.spec, speeds)
    assert ("straight_8ms", "straight_11ms") in pairs and ("straight_11ms", "straight_8ms") in pairs
    assert ("straight_8ms", "straight_slow") in pairs
    assert ("straight_11ms", "drift_left") in pairs  # the straight nearest the drift's speed
    for trim in speeds:
        assert any(a == trim for a, _ in pairs) and any(b == trim for _, b in pairs), trim
    # a trim that does not exist takes its pairs with it
    del speeds["drift_left"]
    assert not any("drift_left" in p for p in auto_pairs(loaded.spec, speeds))


def test_build_writes_libraries_and_the_index_and_a_rerun_is_cached(small_spec, tmp_path):
    out = tmp_path / "family"
    first = build_family(small_spec, out, executor=SerialExecutor())
    assert first.counts() == {"done": 1 + 4, "cached": 0, "failed": 0}
    index = json.loads((out / "index.json").read_text())
    assert set(index) == {"format", "spec_hash", "schema_version", "spec", "libraries"}
    assert index["spec_hash"] == small_spec.hash
    # the index has the mode of any file the user writes (not a private temp file's 0600)
    umask = os.umask(0)
    os.umask(umask)
    assert (out / "index.json").stat().st_mode & 0o777 == 0o666 & ~umask
    (member,) = index["libraries"]
    assert set(member) == {"path", "mu", "vehicle", "vehicle_hash", "speeds", "trims",
                           "maneuvers"}
    assert member["path"] == "paper_car_mu055.h5" and member["speeds"] == [11.0]
    lib = read_library(out / member["path"])
    assert lib.mu == 0.55 and lib.vehicle_hash == small_spec.vehicle.hash
    assert set(lib.trims) == set(member["trims"]) and set(lib.maneuvers) == set(member["maneuvers"])
    assert {"build", "trims", "maneuvers", "vehicle"} <= set(lib.configs)
    assert first.members[0].cannot_leave == [] and first.members[0].cannot_reach == []
    for name, m in lib.maneuvers.items():
        assert m.duration == member["maneuvers"][name]["duration"] > 0
        assert m.extra["front_utilisation_max"] <= m.extra["utilisation_margin"] + 1e-6
    again = build_family(small_spec, out, executor=SerialExecutor())
    assert again.counts() == {"done": 0, "cached": 5, "failed": 0}
    rebuilt = read_library(out / member["path"])
    for name, t in lib.trims.items():
        np.testing.assert_allclose(rebuilt.trims[name].body_state, t.body_state, atol=TRIM_TOL)
    for name, m in lib.maneuvers.items():
        np.testing.assert_allclose(rebuilt.maneuvers[name].state, m.state, atol=MANEUVER_TOL)


def test_a_failed_task_is_reported_and_the_others_land(small_spec, tmp_path, monkeypatch):
    real = family.maneuver_task

    def flaky(vehicle_yaml, mu, name, a, b, settings):
        if name == "straight_11ms_to_left_turn_11ms_a50":
            raise RuntimeError("worker lost")
        return real(vehicle_yaml, mu, name, a, b, settings)

    monkeypatch.setattr(family, "maneuver_task", flaky)
    out = tmp_path / "family"
    result = build_family(small_spec, out, executor=SerialExecutor())
    (failed,) = result.failed
    assert failed.name.startswith("straight_11ms_to_left_turn_11ms_a50")
    assert failed.status == "failed" and "worker lost" in failed.message
    lib = read_library(out / "paper_car_mu055.h5")
    assert len(lib.maneuvers) == 3
    # the automaton check names the trim that can no longer be reached
    assert result.members[0].cannot_reach == ["left_turn_11ms_a50"]
    # the rerun solves only the failed task
    monkeypatch.setattr(family, "maneuver_task", real)
    again = build_family(small_spec, out, executor=SerialExecutor())
    assert again.counts() == {"done": 1, "cached": 4, "failed": 0}


def test_build_refuses_a_library_it_did_not_write(small_spec, tmp_path):
    out = tmp_path / "family"
    out.mkdir()
    (out / "paper_car_mu055.h5").write_text("mine")
    res = CliRunner().invoke(app, ["build", str(small_spec.path), "--out", str(out)])
    assert res.exit_code == 2
    assert "refusing to replace it" in res.stderr
    assert (out / "paper_car_mu055.h5").read_text() == "mine"


def test_one_and_two_workers_build_the_same_library_bit_for_bit(small_spec, tmp_path):
    runs = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        res = CliRunner().invoke(app, ["build", str(small_spec.path), "--out", str(out),
                                       "--workers", str(workers), "--json"])
        assert res.exit_code == 0, res.stderr
        data = runs[workers] = json.loads(res.stdout)
        assert data["workers"] == workers and data["counts"]["done"] == 5
        assert data["left_out"] == []
        for task in data["tasks"]:
            assert 0.0 <= task["started_s"] <= task["finished_s"], task
    one, two = (read_library(tmp_path / f"w{w}" / "paper_car_mu055.h5") for w in (1, 2))
    assert list(one.trims) == list(two.trims) and list(one.maneuvers) == list(two.maneuvers)
    for name, t in one.trims.items():
        assert np.array_equal(two.trims[name].body_state, t.body_state)
        assert np.array_equal(two.trims[name].input, t.input)
    for name, m in one.maneuvers.items():
        r = two.maneuvers[name]
        assert r.duration == m.duration and math.isfinite(m.duration)
        for field in ("t", "state", "input", "displacement", "feedback_gain"):
            assert np.array_equal(getattr(r, field), getattr(m, field)), (name, field)


@pytest.mark.slow
def test_a_members_dp_runs_while_the_other_members_maneuvers_wait(tmp_path):
    loaded = _dp_spec(tmp_path, {"run_high": 0.95})
    loaded.path.write_text(loaded.path.read_text().replace("mu: [0.55]", "mu: [0.55, 0.9]"))
    result = build_family(load_spec(loaded.path), tmp_path / "family",
                          executor=SerialExecutor())
    assert not result.failed
    # the member with a DP first, its DP the moment it is written, then the other member
    assert [(o.kind, o.name.rsplit(" ", 1)[1]) for o in result.outcomes] == [
        ("trims", "mu=0.55"), ("trims", "mu=0.9"), *[("maneuver", "mu=0.9")] * 4,
        ("dp", "mu=0.9"), *[("maneuver", "mu=0.55")] * 4]
    (vf,) = result.value_functions
    assert vf["library"] == "paper_car_mu090.h5" and vf["status"] == "solved"
    assert not list((tmp_path / "family").glob(".*.index.json"))


def _index(tmp_path, mus):
    return write_family(tmp_path / "fam", {f"car_{i}.h5": mu for i, mu in enumerate(mus)})


def test_a_family_gives_the_member_with_the_highest_mu_not_above_the_scenarios(tmp_path):
    from mplib.errors import LibraryError
    from mplib.library.index import family_member

    index = _index(tmp_path, [0.3, 0.9, 0.55])
    path, note = family_member(index, 0.6)
    assert path.name == "car_2.h5" and "mu = 0.55" in note
    assert family_member(index, 0.9)[0].name == "car_1.h5"
    with pytest.raises(LibraryError, match=r"mu = 0.2 is below .*lowest mu = 0.3"):
        family_member(index, 0.2)
    lib = tmp_path / "lib.h5"
    assert family_member(lib, 0.2) == (lib, None)


@pytest.mark.parametrize("text", ["[]", "{\"libraries\": []}", "not json"])
def test_a_malformed_index_is_refused(tmp_path, text):
    from mplib.errors import LibraryError
    from mplib.library.index import read_index

    path = tmp_path / "index.json"
    path.write_text(text)
    with pytest.raises(LibraryError, match="index"):
        read_index(path)


@pytest.mark.slow
def test_corner_drift_on_a_built_member(tmp_path):
    """The corner of the paper solved, planned and simulated on an automatically built
    library, picked from its family for a scenario μ above the member's."""
    import yaml

    spec = _write(tmp_path, "vehicle: paper_car\nmu: [0.55]\nspeeds: [11.0]\n"
                            "drift: {}\nslow: {speed: 7.0}\n")
    build_family(load_spec(spec), tmp_path / "fam", workers=2)
    data = yaml.safe_load((CONFIGS / "scenarios" / "corner_drift.yaml").read_text())
    data.update(library=str(tmp_path / "fam" / "index.json"), mu=0.6)
    data["start"]["trim"] = "straight_11ms"
    data["primitives"]["exclude"] = ["straight_slow*", "*_to_straight_slow"]
    data["expect"] = {"reached_target": True, "left_road": False, "collision": False}
    scenario = tmp_path / "corner.yaml"
    scenario.write_text(yaml.safe_dump(data))
    runner = CliRunner()
    for command in ("solve-dp", "plan", "simulate"):
        res = runner.invoke(app, [command, str(scenario)])
        assert res.exit_code == 0, (command, res.stderr)
        assert "using the family member paper_car_mu055.h5" in res.stderr


@pytest.mark.slow
def test_a_rebuild_keeps_a_member_with_value_functions(small_spec, tmp_path,
                                                       planning_library):
    """Value functions stored into a member (schema 1.0) and beside it (1.1), then a rerun:
    all cached, both are kept; a rebuild that would drop them is refused without --force,
    and with it drops both (solved from other primitives than the rebuilt member's)."""
    import shutil

    import h5py

    from mplib.library.schema import value_function_file

    out = tmp_path / "family"
    build_family(small_spec, out, executor=SerialExecutor())
    lib = out / "paper_car_mu055.h5"
    solved = value_function_file(planning_library[0], "corner_drift")
    with h5py.File(solved) as src, h5py.File(lib, "a") as f:
        src.copy("value_functions/corner_drift", f, "value_functions/corner")
    value_function_file(lib, "x").parent.mkdir()
    shutil.copy(solved, value_function_file(lib, "corner_drift"))
    again = build_family(small_spec, out, executor=SerialExecutor())
    assert again.counts()["cached"] == 5
    assert {"corner", "corner_drift"} <= set(read_library(lib).value_functions)
    from mplib.families import family as fam

    (out / ".cache" / fam._Written.NAME).unlink()  # forget what was written: must rewrite
    with pytest.raises(WriteRefused, match="value functions corner, corner_drift"):
        build_family(small_spec, out, executor=SerialExecutor())
    build_family(small_spec, out, executor=SerialExecutor(), force=True)
    assert read_library(lib).value_functions == {}
    assert not value_function_file(lib, "corner_drift").exists()


def test_the_shipped_family_spec_loads_without_a_duration(tmp_path):
    loaded = load_spec(CONFIGS / "families" / "paper_car.yaml")
    assert loaded.spec.mu == [0.3, 0.55, 0.9] and loaded.spec.speeds == [8.0, 11.0, 14.0]
    assert loaded.spec.maneuvers == "auto"
    text = (CONFIGS / "families" / "paper_car.yaml").read_text()
    assert " duration:" not in text and "{duration:" not in text  # search bounds only
    # its scenarios: the corner and a lane change on the members for 0.55 and 0.9
    from mplib.scenario.load import load_scenario

    mus = {load_scenario(p).scenario.mu for p in loaded.scenarios}
    assert len(loaded.scenarios) == 4 and mus == {0.55, 0.9}
    assert loaded.library_hash != loaded.hash


def test_schema_of_a_build_spec_names_from_and_to():
    from mplib.families.config_kinds import config_schema

    schema = config_schema("build")
    assert {"vehicle", "mu", "speeds", "maneuvers"} <= set(schema["properties"])
    assert schema["$defs"]["Pair"]["required"] == ["from", "to"]


STRAIGHT_RUN = """\
name: straight_run
vehicle: {vehicle}
mu: {mu}
road:
  left:  [[-10.0, 6.0], [80.0, 6.0]]
  right: [[-10.0, -6.0], [80.0, -6.0]]
start: {{pose: [0.0, 0.0, 0.0], trim: straight_11ms}}
reference: {{kind: lane_center}}
target: {{x: [45.0, 55.0], y: [-3.0, 3.0]}}
grid: {{x: [-5.0, 60.0, 1.0], y: [-6.0, 6.0, 1.0], psi_step_deg: 10.0,
       coast_times: [0.25, 0.5, 1.0]}}
"""


def _dp_spec(tmp_path, scenarios):
    """The small spec with ``scenarios`` (name -> scenario μ, or the file's text) next to it."""
    vehicle = CONFIGS / "vehicles" / "paper_car.yaml"
    for name, mu in scenarios.items():
        text = STRAIGHT_RUN.format(vehicle=vehicle, mu=mu).replace("straight_run", name)
        (tmp_path / f"{name}.yaml").write_text(text)
    path = tmp_path / "small_dp.yaml"
    path.write_text(SMALL.format(vehicle=vehicle)
                    + f"scenarios: [{', '.join(f'{n}.yaml' for n in scenarios)}]\n")
    return load_spec(path)


def test_a_scenario_of_the_spec_is_solved_on_its_member_and_plans(tmp_path):
    loaded = _dp_spec(tmp_path, {"straight_run": 0.6})
    out = tmp_path / "family"
    first = build_family(loaded, out, executor=SerialExecutor())
    assert first.counts() == {"done": 1 + 4 + 1, "cached": 0, "failed": 0}
    (vf,) = first.value_functions
    assert vf == {"scenario": "straight_run", "library": "paper_car_mu055.h5", "mu": 0.55,
                  "status": "solved", "J_start": vf["J_start"], "reason": ""}
    assert math.isfinite(vf["J_start"])
    lib = read_library(out / "paper_car_mu055.h5")
    assert "straight_run" in lib.value_functions
    # the index keeps its documented keys
    index = json.loads((out / "index.json").read_text())
    assert set(index) == {"format", "spec_hash", "schema_version", "spec", "libraries"}
    assert set(index["libraries"][0]) == {"path", "mu", "vehicle", "vehicle_hash", "speeds",
                                          "trims", "maneuvers"}
    res = CliRunner().invoke(app, ["plan", str(tmp_path / "straight_run.yaml"), "--library",
                                   str(out / "index.json"), "--json"])
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["feasible"] is True
    assert "using the family member paper_car_mu055.h5" in res.stderr
    # a rerun is all cached: the DP is not solved again, the library is left as it is
    before = (out / "paper_car_mu055.h5").stat().st_mtime_ns
    again = build_family(loaded, out, executor=SerialExecutor())
    assert again.counts() == {"done": 0, "cached": 6, "failed": 0}
    assert again.value_functions == first.value_functions
    assert (out / "paper_car_mu055.h5").stat().st_mtime_ns == before


def test_listing_a_scenario_does_not_rewrite_the_libraries(small_spec, tmp_path):
    out = tmp_path / "family"
    build_family(small_spec, out, executor=SerialExecutor())
    lib = out / "paper_car_mu055.h5"
    before = lib.stat().st_mtime_ns
    loaded = _dp_spec(tmp_path, {"straight_run": 0.55})
    assert loaded.library_hash == small_spec.library_hash == small_spec.hash
    result = build_family(loaded, out, executor=SerialExecutor())
    assert result.counts() == {"done": 1, "cached": 5, "failed": 0}
    assert "straight_run" in read_library(lib).value_functions
    assert read_library(lib).configs["build"] == small_spec.resolved_yaml
    # not rewritten at all: the DP's store writes its own file beside it
    assert before == lib.stat().st_mtime_ns
    from mplib.library.schema import value_function_file

    assert read_library(lib).value_function_files == {
        "straight_run": value_function_file(lib, "straight_run")}


def test_a_scenario_below_every_member_is_a_failed_task_and_the_others_land(tmp_path):
    loaded = _dp_spec(tmp_path, {"too_slippery": 0.3, "straight_run": 0.55})
    out = tmp_path / "family"
    result = build_family(loaded, out, executor=SerialExecutor())
    (failed,) = result.failed
    assert failed.name == "dp too_slippery" and failed.kind == "dp"
    assert "mu = 0.3 is below every member" in failed.message and "\n" not in failed.message
    assert {v["scenario"]: v["status"] for v in result.value_functions} == {
        "too_slippery": "failed", "straight_run": "solved"}
    assert set(read_library(out / "paper_car_mu055.h5").value_functions) == {"straight_run"}
    res = CliRunner().invoke(app, ["build", str(loaded.path), "--out", str(out), "--json"])
    assert res.exit_code == 1
    data = json.loads(res.stdout)
    assert data["counts"] == {"done": 0, "cached": 6, "failed": 1}
    assert "dp too_slippery" in res.stderr


def test_a_copied_spec_of_another_vehicle_is_refused_at_load_with_the_fix(tmp_path):
    """Issue 18 §11: the shipped spec copied with a changed ``vehicle:`` fails before any
    task, once, in one line that names the scenarios and the keys to change."""
    other = tmp_path / "other_car.yaml"
    other.write_text((CONFIGS / "vehicles" / "paper_car.yaml").read_text().replace(
        "name: paper_car", "name: other_car"))
    shipped = CONFIGS / "families"
    spec = tmp_path / "mine.yaml"
    spec.write_text((shipped / "paper_car.yaml").read_text()
                    .replace("vehicle: ../vehicles/paper_car.yaml", "vehicle: other_car.yaml")
                    .replace("scenarios/", f"{shipped}/scenarios/"))
    with pytest.raises(ConfigError) as exc:
        load_spec(spec)
    for scenario in ("family_corner_mu055", "family_lane_change_mu090"):
        assert scenario in str(exc.value)
    res = CliRunner().invoke(app, ["build", str(spec), "--out", str(tmp_path / "out")])
    line = one_line_error(res)
    assert "'paper_car'" in line and "'other_car'" in line
    assert f"vehicle: {other}" in line and "scenarios:" in line
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").glob("*.h5"))


def test_scenarios_vehicle_family_solves_the_scenarios_with_the_specs_vehicle(tmp_path):
    """Issue 18 §11: the override the refusal points at. A spec of another car runs its
    scenarios with that car (``scenarios_vehicle: family``); the value function is for that
    car, and a copy of the scenario naming it plans on it."""
    paper = CONFIGS / "vehicles" / "paper_car.yaml"
    other = tmp_path / "other_car.yaml"
    other.write_text(paper.read_text().replace("name: paper_car", "name: other_car"))
    (tmp_path / "straight_run.yaml").write_text(STRAIGHT_RUN.format(vehicle=paper, mu=0.55))
    spec = tmp_path / "mine.yaml"
    spec.write_text(SMALL.format(vehicle=other) + "scenarios: [straight_run.yaml]\n")
    out = tmp_path / "family"
    line = one_line_error(CliRunner().invoke(app, ["build", str(spec), "--out", str(out)]))
    assert "set `scenarios_vehicle: family` to solve them with 'other_car'" in line
    spec.write_text(spec.read_text() + "scenarios_vehicle: family\n")
    res = CliRunner().invoke(app, ["build", str(spec), "--out", str(out), "--workers", "1",
                                   "--json"])
    assert res.exit_code == 0, res.output
    (vf,) = json.loads(res.stdout)["value_functions"]
    assert vf["status"] == "solved" and vf["library"] == "other_car_mu055.h5"
    lib = read_library(out / "other_car_mu055.h5")
    assert "straight_run" in lib.value_functions
    assert lib.vehicle_hash == load_vehicle(other).hash != load_vehicle(paper).hash
    index = json.loads((out / "index.json").read_text())
    assert "scenarios_vehicle: family" in index["spec"]
    # the scenario as it is names paper_car: refused, with the fix; a copy naming other_car
    # has the planning hash the value function was solved for, so it plans without a DP
    res = CliRunner().invoke(app, ["plan", str(tmp_path / "straight_run.yaml"), "--library",
                                   str(out / "index.json")])
    assert res.exit_code == 2 and "Traceback" not in res.output
    (line,) = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert "built for vehicle 'other_car'" in line
    assert "set its `vehicle:` to the file of 'other_car'" in line
    copy = tmp_path / "copy" / "straight_run.yaml"
    copy.parent.mkdir()
    copy.write_text(STRAIGHT_RUN.format(vehicle=other, mu=0.55))
    res = CliRunner().invoke(app, ["plan", str(copy), "--library", str(out / "index.json"),
                                   "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["feasible"] is True


def test_the_default_scenarios_vehicle_resolves_as_a_spec_without_the_key(tmp_path):
    """A spec that does not set ``scenarios_vehicle`` hashes as before the key existed (built
    families stay current); setting it changes the family's hash, not its libraries'."""
    plain = _dp_spec(tmp_path, {"straight_run": 0.55})
    assert "scenarios_vehicle" not in plain.resolved_yaml and plain.scenario_vehicle is None
    plain.path.write_text(plain.path.read_text() + "scenarios_vehicle: family\n")
    family_car = load_spec(plain.path)
    assert family_car.scenario_vehicle == plain.vehicle.path
    assert family_car.hash != plain.hash
    assert family_car.library_hash == plain.library_hash


def test_an_unreachable_start_is_reported_without_failing(tmp_path):
    loaded = _dp_spec(tmp_path, {"straight_run": 0.55})
    path = tmp_path / "straight_run.yaml"
    # facing away from the target, with no maneuver that turns it around within the road
    path.write_text(path.read_text().replace("pose: [0.0, 0.0, 0.0]",
                                             "pose: [0.0, 0.0, 3.14159]"))
    result = build_family(loaded, tmp_path / "family", executor=SerialExecutor())
    assert result.failed == []
    (vf,) = result.value_functions
    assert vf["status"] == "unreachable" and vf["J_start"] is None
    assert "unreachable" in vf["reason"] or "outside" in vf["reason"]
    (dp,) = [o for o in result.outcomes if o.kind == "dp"]
    assert dp.status == "done" and dp.message == vf["reason"]


def test_a_missing_scenario_file_is_refused_at_load(tmp_path):
    path = _write(tmp_path, "vehicle: paper_car\nmu: [0.55]\nspeeds: [11.0]\n"
                            "scenarios: [nowhere.yaml]\n")
    with pytest.raises(ConfigError, match=r"scenarios\[0\]: file not found"):
        load_spec(path)


def test_a_rebuild_solves_its_own_scenarios_again_without_force(tmp_path):
    """A member rewritten because its tasks changed drops the value functions of the spec's
    own scenarios without refusing (they are solved again after it is written)."""
    loaded = _dp_spec(tmp_path, {"straight_run": 0.55})
    out = tmp_path / "family"
    build_family(loaded, out, executor=SerialExecutor())
    loaded.path.write_text(loaded.path.read_text() + "search: {margin: 0.9}\n")
    changed = load_spec(loaded.path)
    assert changed.library_hash != loaded.library_hash
    again = build_family(changed, out, executor=SerialExecutor())
    assert again.failed == []
    (dp,) = [o for o in again.outcomes if o.kind == "dp"]
    assert dp.status == "done"
    assert "straight_run" in read_library(out / "paper_car_mu055.h5").value_functions
