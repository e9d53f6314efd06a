"""mplib export nav2: a lattice Nav2's loader reads as meant (tests/nav2_loader.py), ends on
its cells and bins, one trim at every node, refusals of what Nav2 would misread."""

import copy
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from mplib.adapters.nav2 import chain_mplib, chain_nav2, default_chain, heading_angles
from mplib.cli import app
from mplib.library import read_library
from mplib.resources import shipped
from tests.helpers import one_line_error, write_index
from tests.nav2_loader import loader_problems
from tests.paths import DATA

runner = CliRunner()
LIB = shipped("library")["paper_car_mu090"]
SAMPLE = DATA / "nav2" / "sample_ackermann_1m_output.json"
RES = 0.05


def _export(tmp: Path, headings: int, *extra: str) -> dict:
    out = tmp / f"lattice_{headings}.json"
    res = runner.invoke(app, ["export", "nav2", str(LIB), "--speed", "11", "--grid-resolution",
                              str(RES), "--headings", str(headings), "--out", str(out), *extra])
    assert res.exit_code == 0, res.output
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def index_export(tmp_path_factory):
    """The 8-heading lattice of the μ 0.9 library, exported through a family index."""
    tmp = tmp_path_factory.mktemp("nav2")
    shutil.copy(LIB, tmp / LIB.name)
    write_index(tmp, {LIB.name: read_library(LIB).mu})
    res = runner.invoke(app, ["export", "nav2", str(tmp / "index.json"), "--speed", "11",
                              "--mu", "0.9", "--grid-resolution", str(RES), "--headings", "8",
                              "--out", str(tmp / "lattices")])
    assert res.exit_code == 0, res.output
    return tmp / "lattices"


@pytest.fixture(scope="module")
def lattice(index_export):
    return json.loads((index_export / f"{LIB.stem}.json").read_text())


def test_nav2s_own_sample_passes_the_loader_checks():
    assert loader_problems(json.loads(SAMPLE.read_text())) == []


@pytest.mark.parametrize("break_it, expected", [
    (lambda d: d["primitives"][3]["poses"][-1].__setitem__(0, 0.56), "off the grid"),
    (lambda d: d["primitives"][3]["poses"][-1].__setitem__(2, 0.5), "is not bin"),
    (lambda d: d["primitives"][2]["poses"][1].__setitem__(2, 2 * math.pi), "yaw outside"),
    (lambda d: d["primitives"].insert(0, d["primitives"].pop(7)), "runs"),
    (lambda d: d.__setitem__("primitives", [p for p in d["primitives"]
                                            if p["start_angle_index"] != 5]), "runs"),
    (lambda d: d["primitives"][3].__setitem__("arc_length", 0.0), "costs a turning"),
    (lambda d: d["primitives"][3].__setitem__("left_turn", 1), "wrong type"),
    (lambda d: d["primitives"][2].__setitem__("poses", d["primitives"][2]["poses"][::2]),
     "apart"),
    (lambda d: d["primitives"][2].__setitem__("trajectory_length", 0.6), "trajectory_length"),
    (lambda d: d["lattice_metadata"].__setitem__("num_of_headings", 15), "num_of_headings"),
])
def test_the_loader_checks_catch_what_nav2_would_misread(break_it, expected):
    doc = json.loads(SAMPLE.read_text())
    doc["lattice_metadata"]["number_of_trajectories"] = len(doc["primitives"])
    break_it(doc)
    doc["lattice_metadata"]["number_of_trajectories"] = len(doc["primitives"])
    problems = loader_problems(doc)
    assert problems and any(expected in p for p in problems), problems


def test_heading_set_is_nav2s_generators():
    sample = json.loads(SAMPLE.read_text())["lattice_metadata"]["heading_angles"]
    assert heading_angles(16) == pytest.approx(sample, abs=1e-15)
    for n in (8, 16, 32):
        angles = heading_angles(n)
        assert len(angles) == n and angles == sorted(angles) and 0 <= min(angles)
        assert max(angles) < 2 * math.pi
        # every heading is the angle of an integer offset within N/8 cells (straight lines
        # through grid points), and the set is symmetric under quarter turns
        h = n // 8
        for a in angles:
            i, j = (round(v * h / max(abs(math.cos(a)), abs(math.sin(a))))
                    for v in (math.cos(a), math.sin(a)))
            assert math.atan2(j, i) % (2 * math.pi) == pytest.approx(a, abs=1e-12)
        assert np.mod(np.add(angles[: n // 4], math.pi / 2), 2 * math.pi) == pytest.approx(
            angles[n // 4: n // 2], abs=1e-12)


def test_export_passes_the_loader_checks_and_keeps_one_trim_at_every_node(lattice):
    assert loader_problems(lattice) == []
    meta = lattice["lattice_metadata"]["mplib"]
    trims = {p["mplib"]["start_trim"] for p in lattice["primitives"]}
    trims |= {p["mplib"]["end_trim"] for p in lattice["primitives"]}
    assert trims == {meta["base_trim"]} == {"straight"}
    assert meta["allow_reverse_expansion"] is False
    # the file's trims are the library's trims of that speed and the one held in each turn
    lib = read_library(LIB)
    for name, t in meta["trims"].items():
        np.testing.assert_array_equal(t["body_state"], lib.trims[name].body_state)


def test_every_primitive_ends_on_a_cell_and_a_bin(lattice):
    meta = lattice["lattice_metadata"]
    assert meta["mplib"]["max_end_position_error_m"] < 1e-6
    assert meta["mplib"]["max_end_heading_error_rad"] < 1e-6
    kinds = {p["mplib"]["kind"] for p in lattice["primitives"]}
    assert kinds == {"straight", "turn", "lane_change"}  # no drift without --drift
    for p in lattice["primitives"]:
        assert p["mplib"]["end_position_error_m"] < 1e-6
        end = np.array(p["poses"][-1])
        np.testing.assert_allclose(end[:2], np.array(p["mplib"]["end_cell"]) * RES, atol=1e-12)
        if p["mplib"]["kind"] == "turn":  # turns change the bin the way they turn
            assert p["end_angle_index"] != p["start_angle_index"]
            turn = math.remainder(end[2] - meta["heading_angles"][p["start_angle_index"]],
                                  2 * math.pi)
            assert (turn > 0) == p["left_turn"]


def test_poses_start_one_step_out_at_the_start_heading_and_are_a_cell_apart(lattice):
    angles = lattice["lattice_metadata"]["heading_angles"]
    for p in lattice["primitives"]:
        poses = np.array(p["poses"])
        steps = np.hypot(*np.diff(np.r_[[[0.0, 0.0]], poses[:, :2]], axis=0).T)
        assert steps.max() <= RES * (1 + 1e-9) and steps.min() >= RES / 2
        # a trim starts moving along its heading: the first pose's yaw is the start bin's
        first = math.remainder(poses[0, 2] - angles[p["start_angle_index"]], 2 * math.pi)
        assert abs(first) < 0.01


def test_lane_changes_are_costed_for_their_turning(lattice):
    lane = [p for p in lattice["primitives"] if p["mplib"]["kind"] == "lane_change"]
    assert lane
    for p in lane:
        assert p["start_angle_index"] == p["end_angle_index"]
        assert p["arc_length"] > 0.5 * p["trajectory_length"] and p["trajectory_radius"] > 0
        assert p["left_turn"] == (p["mplib"]["name"] == "lane_change_left")
    for p in lattice["primitives"]:
        if p["mplib"]["kind"] == "straight":
            assert p["arc_length"] == 0 and p["left_turn"] is True


def test_nav2s_chaining_ends_where_mplibs_own_chaining_ends(lattice):
    names = default_chain(lattice)
    assert len(names) >= 5
    nav2, own = chain_nav2(lattice, names), chain_mplib(lattice, names)
    for a, b in zip(nav2, own, strict=True):
        np.testing.assert_allclose(a[[0, -1], :2], b[[0, -1], :2], atol=1e-6)
    # an end heading off its bin by 0.05 rad is what Nav2 would snap: the chains part
    moved = copy.deepcopy(lattice)
    for p in moved["primitives"]:
        if p["mplib"]["kind"] == "turn":
            p["poses"][-1][2] += 0.05
    gap = chain_nav2(moved, names)[-1][-1, :2] - chain_mplib(moved, names)[-1][-1, :2]
    assert np.hypot(*gap) > 0.01


def test_file_holds_no_local_path(lattice, index_export):
    text = (index_export / f"{LIB.stem}.json").read_text()
    assert str(LIB.parent) not in text and str(index_export) not in text
    assert lattice["lattice_metadata"]["mplib"]["library"] == LIB.name


@pytest.mark.parametrize("args, expected", [
    (["--headings", "15"], "odd"),
    (["--headings", "12"], "multiple of 8"),
    (["--speed", "9"], "no straight trim at that speed"),
    (["--mu", "0.5"], "mu = 0.9"),
    (["--grid-resolution", "0"], "--grid-resolution"),
    (["--mu", "nan"], "--mu"),
    (["--out", "lattice.txt"], ".json"),
])
def test_export_refuses_what_nav2_would_misread(tmp_path, args, expected):
    base = {"--speed": "11", "--grid-resolution": "0.05", "--headings": "8",
            "--out": str(tmp_path / "x.json")}
    for key, value in zip(args[::2], args[1::2], strict=True):
        base[key] = value
    argv = ["export", "nav2", str(LIB)] + [v for kv in base.items() for v in kv]
    assert expected in one_line_error(runner.invoke(app, argv))
    assert not (tmp_path / "x.json").exists()


@pytest.mark.slow
@pytest.mark.parametrize("headings", [16, 32])
def test_export_passes_the_loader_checks_at_more_headings(tmp_path, headings):
    doc = _export(tmp_path, headings)
    assert loader_problems(doc) == []
    assert doc["lattice_metadata"]["mplib"]["max_end_position_error_m"] < 1e-6


@pytest.mark.slow
def test_drift_lattice_keeps_the_trims_and_draws_its_picture(tmp_path):
    png = tmp_path / "lattice.png"
    doc = _export(tmp_path, 16, "--drift", "--png", str(png))
    assert loader_problems(doc) == []
    drifts = [p for p in doc["primitives"] if p["mplib"]["kind"] == "drift"]
    assert drifts and {tuple(p["mplib"]["trims"]) for p in drifts} == {
        ("straight", "drift_left", "straight"), ("straight", "drift_right", "straight")}
    # yaw is the body heading: along a drift it leaves the course by the trim's sideslip
    trims = doc["lattice_metadata"]["mplib"]["trims"]
    for p in drifts:
        vx, vy, _ = trims[p["mplib"]["trims"][1]]["body_state"]
        poses = np.array(p["poses"])
        course = np.arctan2(*np.diff(poses[:, :2], axis=0).T[::-1])
        sideslip = np.abs(np.remainder(poses[1:, 2] - course + math.pi, 2 * math.pi) - math.pi)
        assert sideslip.max() >= 0.9 * abs(math.atan2(vy, vx))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_end_pose_constraint_puts_the_maneuver_end_on_the_asked_pose():
    from mplib.primitives.maneuvers import (
        ManeuverOptimizer,
        ManeuverSpec,
        Trim,
        maneuvers_config_from_yaml_text,
    )
    from mplib.vehicle.model import VehicleModel
    from mplib.vehicle.params import vehicle_from_yaml_text

    lib = read_library(LIB)
    model = VehicleModel(vehicle_from_yaml_text(lib.configs["vehicle"]), lib.mu)
    opt = ManeuverOptimizer(model, maneuvers_config_from_yaml_text(lib.configs["maneuvers"],
                                                                   "test"))
    m = lib.maneuvers["lane_change_right_1"]
    a, b = (Trim(n, lib.trims[n].body_state, lib.trims[n].input) for n in (m.from_trim,
                                                                            m.to_trim))
    spec = ManeuverSpec(name="x", from_trim=a.name, to_trim=b.name, duration=m.duration)
    target = m.displacement + np.array([0.03, -0.02, 0.001])
    free = opt.solve(spec, a, b)
    assert np.abs(free.displacement - target).max() > 0.01
    r = opt.solve(spec, a, b, end_pose=target)
    assert r.success, r.message
    np.testing.assert_allclose(r.displacement, target, atol=1e-8)
    np.testing.assert_allclose(r.state[-1, 3:6], b.body_state, atol=1e-8)
