"""mplib export nav2 / json: invariants of the Nav2 lattice file, round trip of the arrays."""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.library import read_library
from mplib.resources import shipped

runner = CliRunner()
LIB = shipped("library")["paper_car_mu090"]


@pytest.fixture(scope="module")
def lattice(tmp_path_factory):
    out = tmp_path_factory.mktemp("nav2") / "lattice.json"
    res = runner.invoke(app, ["export", "nav2", "paper_car_mu090", "--out", str(out),
                              "--headings", "8"])
    assert res.exit_code == 0, res.output
    return json.loads(out.read_text())


def test_nav2_file_has_its_version_metadata_and_every_primitive_at_every_heading(lattice):
    lib = read_library(LIB)
    meta = lattice["lattice_metadata"]
    assert lattice["version"] == 1.0 and lattice["date_generated"]
    assert meta["num_of_headings"] == 8 and len(meta["heading_angles"]) == 8
    per_heading = len(lib.trims) + len(lib.maneuvers)
    assert meta["number_of_trajectories"] == len(lattice["primitives"]) == 8 * per_heading
    ids = [p["trajectory_id"] for p in lattice["primitives"]]
    assert ids == list(range(len(ids)))


def test_nav2_poses_start_at_the_origin_with_headings_in_range(lattice):
    headings = lattice["lattice_metadata"]["heading_angles"]
    for p in lattice["primitives"]:
        poses = np.array(p["poses"])
        assert poses[0, :2] == pytest.approx([0.0, 0.0], abs=1e-9)
        assert poses[0, 2] == pytest.approx(headings[p["start_angle_index"]])
        assert np.all((poses[:, 2] >= 0) & (poses[:, 2] < 2 * math.pi))
        assert 0 <= p["end_angle_index"] < len(headings)
        length = np.sum(np.hypot(*np.diff(poses[:, :2], axis=0).T))
        assert p["trajectory_length"] == pytest.approx(length)
        assert abs(p["mplib"]["end_heading_error_rad"]) <= math.pi / len(headings) + 1e-9


def test_nav2_maneuver_ends_where_the_library_says(lattice):
    lib = read_library(LIB)
    for p in lattice["primitives"]:
        if p["start_angle_index"] != 0 or p["mplib"]["kind"] != "maneuver":
            continue
        end = np.array(p["poses"][-1])
        disp = lib.maneuvers[p["mplib"]["name"]].displacement
        assert end[:2] == pytest.approx(disp[:2], abs=1e-6)
        assert math.remainder(end[2] - disp[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_json_export_round_trips_every_array():
    res = runner.invoke(app, ["export", "json", "paper_car_mu055"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    lib = read_library(shipped("library")["paper_car_mu055"])
    assert set(payload["trims"]) == set(lib.trims)
    assert set(payload["maneuvers"]) == set(lib.maneuvers)
    for name, m in lib.maneuvers.items():
        got = payload["maneuvers"][name]
        for key in ("t", "state", "input", "displacement", "feedback_gain"):
            np.testing.assert_array_equal(np.array(got[key]), getattr(m, key))
    for name, t in lib.trims.items():
        pairs = np.array(payload["trims"][name]["eigenvalues"])
        np.testing.assert_array_equal(pairs[:, 0] + 1j * pairs[:, 1], t.eigenvalues)
        np.testing.assert_array_equal(payload["trims"][name]["body_state"], t.body_state)


def test_export_refuses_to_replace_another_file_without_force(tmp_path):
    out = tmp_path / "mine.json"
    out.write_text('{"mine": true}')
    res = runner.invoke(app, ["export", "json", "paper_car_mu055", "--out", str(out)])
    assert res.exit_code == 2 and "refusing to replace" in res.output
    assert out.read_text() == '{"mine": true}'
    res = runner.invoke(app, ["export", "json", "paper_car_mu055", "--out", str(out),
                              "--force"])
    assert res.exit_code == 0 and json.loads(out.read_text())["format"] == "mplib-library-json"
