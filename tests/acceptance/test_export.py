"""mplib export json: round trip of the arrays (export nav2: tests/acceptance/test_nav2.py)."""

import json

import numpy as np
from typer.testing import CliRunner

from mplib.cli import app
from mplib.library import read_library
from mplib.resources import shipped

runner = CliRunner()
LIB = shipped("library")["paper_car_mu090"]


def test_json_export_round_trips_every_array():
    res = runner.invoke(app, ["export", "json", "paper_car_mu055"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    lib = read_library(shipped("library")["paper_car_mu055"])
    assert payload["library"] == lib.path.name  # a file name, never a local path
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
