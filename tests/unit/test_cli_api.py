"""The logic the command line hands to the Python API: input resolution, the clothoid
report, the maneuvers Fig. 5 compares, export files. Each is called here without the CLI."""

from __future__ import annotations

import json
import math
import shutil

import pytest

from mplib.adapters.commonroad import library_key
from mplib.adapters.nav2 import library_json, nav2_targets, write_export
from mplib.errors import ConfigError, MplibError, WriteRefused
from mplib.library import read_library
from mplib.pipeline import library_to_read
from mplib.plots.maneuvers import drift_and_turn
from mplib.primitives import DRIFT_SIDESLIP_RAD
from mplib.primitives import clothoid as cl
from mplib.resources import existing_library_file, scenario_file, shipped
from mplib.scenario.load import load_scenario
from tests.helpers import write_family

LIBRARY = "paper_car_mu055"


@pytest.mark.parametrize("a, L, speed, mu", [(0.03, 12.0, 11.0, 0.55), (0.06, 20.0, 25.0, 0.3)])
def test_clothoid_report_agrees_with_the_formulas_it_reports(a, L, speed, mu):
    r = cl.lane_change_report(a, L, speed, mu)
    assert r["k"] == cl.PAPER_K_LATERAL
    dX, dY = cl.lane_change_displacement(a, L)
    assert r["displacement"] == pytest.approx([float(dX), float(dY), 0.0])
    assert r["peak_curvature"] == pytest.approx(2 * a * a * L)
    assert r["max_heading"] == pytest.approx(2 * a * a * L * L)
    assert r["duration"] == pytest.approx(4 * L / speed)
    assert r["curvature_limit"] == pytest.approx(r["k"] * mu * cl.STANDARD_GRAVITY / speed**2)
    assert r["feasible"] == bool(cl.is_feasible(a, L, r["k"], mu, speed))
    json.dumps(r, allow_nan=False)  # what --json prints


def test_clothoid_report_flips_at_the_eq10_limit():
    a, L, speed, mu = 0.03, 12.0, 11.0, 0.55
    k_edge = 2 * a * a * L * speed**2 / (mu * cl.STANDARD_GRAVITY)
    assert cl.lane_change_report(a, L, speed, mu, k=1.001 * k_edge)["feasible"]
    assert not cl.lane_change_report(a, L, speed, mu, k=0.999 * k_edge)["feasible"]
    with pytest.raises(ConfigError):
        cl.lane_change_report(-a, L, speed, mu)


def test_drift_and_turn_picks_a_drift_entry_and_the_sharpest_other_turn():
    lib = read_library(shipped("library")[LIBRARY])
    drift, turn = drift_and_turn(lib)
    assert drift.from_trim == turn.from_trim == "straight"
    assert abs(lib.trims[drift.to_trim].extra["sideslip_rad"]) > math.radians(4.9)
    assert abs(lib.trims[turn.to_trim].extra.get("sideslip_rad", 0.0)) < DRIFT_SIDESLIP_RAD
    others = [m for m in lib.maneuvers.values() if m.from_trim == "straight"
              and m.to_trim != "straight" and m is not drift
              and abs(lib.trims[m.to_trim].extra.get("sideslip_rad", 0.0)) < DRIFT_SIDESLIP_RAD]
    assert all(abs(m.displacement[2]) <= abs(turn.displacement[2]) for m in others)


def test_drift_and_turn_is_none_without_a_drift():
    lib = read_library(shipped("library")[LIBRARY])
    for name in [n for n, m in lib.maneuvers.items()
                 if abs(lib.trims[m.to_trim].extra.get("sideslip_rad", 0.0)) >= DRIFT_SIDESLIP_RAD]:
        del lib.maneuvers[name]
    assert drift_and_turn(lib) is None


def test_library_to_read_prefers_the_working_copy_and_says_so(tmp_path, monkeypatch):
    loaded = load_scenario(scenario_file("corner_drift"))
    monkeypatch.chdir(tmp_path)
    path, notes = library_to_read(loaded)
    assert (path, notes) == (loaded.library_path, [])  # read as shipped: nothing to say
    shutil.copyfile(loaded.library_path, tmp_path / loaded.library_path.name)
    path, notes = library_to_read(loaded)
    assert path == tmp_path / loaded.library_path.name
    assert "working copy" in notes[0]
    mine = tmp_path / "mine.h5"
    shutil.copyfile(loaded.library_path, mine)
    assert library_to_read(loaded, mine) == (mine, [])


def test_existing_library_file_refuses_a_missing_one(tmp_path):
    assert existing_library_file(LIBRARY) == shipped("library")[LIBRARY].resolve()
    with pytest.raises(MplibError, match=f"--library {tmp_path}/no.h5: no such file.*{LIBRARY}"):
        existing_library_file(tmp_path / "no.h5")


def test_library_key_is_relative_to_the_scenario_folder(tmp_path):
    assert library_key(None, tmp_path / "s.yaml") == (None, None)
    assert library_key(LIBRARY, tmp_path / "s.yaml") == (
        LIBRARY, shipped("library")[LIBRARY].resolve())
    lib = tmp_path / "libs" / "mine.h5"
    lib.parent.mkdir()
    shutil.copyfile(shipped("library")[LIBRARY], lib)
    (tmp_path / "scen").mkdir()
    key, found = library_key(str(lib), tmp_path / "scen" / "s.yaml")
    assert (tmp_path / "scen" / key).resolve() == found == lib.resolve()


def test_write_export_replaces_only_its_own_kind(tmp_path):
    payload = library_json(read_library(shipped("library")[LIBRARY]))
    out = tmp_path / "lib.json"
    write_export(out, payload, "json")
    write_export(out, payload, "json")  # an earlier export of the same kind
    assert json.loads(out.read_text())["format"] == "mplib-library-json"
    with pytest.raises(WriteRefused):
        write_export(out, payload, "nav2")
    with pytest.raises(ConfigError, match=r"ending in \.json"):
        write_export(tmp_path / "lib.txt", payload, "json")


def test_nav2_targets_one_file_per_library_or_per_member(tmp_path):
    assert nav2_targets(LIBRARY, tmp_path / "l.json") == [
        (shipped("library")[LIBRARY], tmp_path / "l.json")]
    with pytest.raises(ConfigError, match=r"ending in \.json"):
        nav2_targets(LIBRARY, tmp_path / "l.yaml")
    index = write_family(tmp_path, {"a.h5": 0.55, "b.h5": 0.9})
    out = tmp_path / "lattices"
    assert [t.name for _, t in nav2_targets(str(index), out)] == ["a.json", "b.json"]
    assert out.is_dir()
    assert [s.name for s, _ in nav2_targets(str(index), out, mu=0.9)] == ["b.h5"]
    for bad, match in (({"mu": 0.3}, "no member"), ({"picture": True}, "one lattice")):
        with pytest.raises(ConfigError, match=match):
            nav2_targets(str(index), out, **bad)
    with pytest.raises(ConfigError, match="expected a folder"):
        nav2_targets(str(index), tmp_path / "x.json")


def test_the_value_function_pipeline_imports_no_optimiser():
    """Issue 20: ``mplib solve-dp`` paid ~0.7 s to import CasADi and SciPy's optimisers,
    which only the trims and maneuvers builds use; the pipeline imports them where those
    run."""
    import subprocess
    import sys

    code = ("import sys; from mplib.pipeline import solve_dp, build_trims, build_maneuvers; "
            "print([m for m in ('casadi', 'scipy.optimize') if m in sys.modules])")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip() == "[]"
