"""The typed closed-loop summary: its JSON is what ``simulate --json`` printed before it was
typed, it reads back from a run file, and ``expect:`` checks it by key name."""

import dataclasses
import json
import re

import h5py
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.errors import LibraryError
from mplib.scenario.load import load_scenario
from mplib.scenario.runfile import RUN_FORMAT_VERSION, read_run
from mplib.sim.expect import check_expect
from mplib.sim.settings import ExpectConfig
from mplib.sim.summary import ExpectMiss, QueryRecord, SimSummary
from tests.conftest import CONFIGS, ROOT
from tests.helpers import SUMMARY_JSON, sample_summary


def test_to_json_gives_back_the_printed_summary_key_for_key_in_order():
    """A real ``--json`` summary (from before the typed summary) read and written again is
    the same text: same keys, same order, same values, at every depth."""
    printed = json.loads(SUMMARY_JSON.read_text())
    summary = SimSummary.from_json(printed)
    assert json.dumps(summary.to_json()) == json.dumps(printed)
    assert summary.moving_obstacles.nearest.obstacle == 0
    assert isinstance(summary.queries.items[0], QueryRecord)
    assert summary.events[-1] == (summary.time_to_target_s, "target set reached")


def test_the_fields_are_the_documented_keys_in_their_order():
    """docs/run-format.md#summary lists exactly the summary's keys, in the order it prints them."""
    text = (ROOT / "docs" / "run-format.md").read_text()
    table = text.split("## Summary", 1)[1].split("Renamed in", 1)[0]
    documented = re.findall(r"^\| `(\w+)` \|", table, flags=re.M)
    assert documented == [f.name for f in dataclasses.fields(SimSummary)]


def test_every_expect_key_checks_its_summary_figure():
    """Each ``expect:`` key set to what the run did not do is one miss, named by the key and
    with the run's figure: a key pointing at a wrong or missing field fails here."""
    run = dataclasses.replace(sample_summary(), mpc_failures=3)
    expect = ExpectConfig(
        reached_target=not run.reached_target, collision=not run.collision,
        left_road=not run.left_road, takeover=not run.takeover, braked=not run.braked,
        drift_time_s_min=run.drift_time_s + 1.0, plan_alpha_max_deg=[90.0, 91.0],
        max_tracking_error_m_max=run.max_tracking_error_m / 2, mpc_failures_max=2,
        min_clearance_m_min=run.min_clearance_m + 1.0)
    misses = check_expect(expect, run)
    assert [m.key for m in misses] == [f.name for f in dataclasses.fields(ExpectConfig)]
    got = {m.key: m.got for m in misses}
    assert got["mpc_failures_max"] == 3 and got["min_clearance_m_min"] == run.min_clearance_m
    assert got["plan_alpha_max_deg"] == run.plan_alpha_max_deg
    assert check_expect(ExpectConfig(collision=run.collision, mpc_failures_max=3), run) == []


def test_a_summary_with_misses_round_trips():
    run = sample_summary()
    misses = check_expect(ExpectConfig(braked=True, drift_time_s_min=9.0), run)
    missed = dataclasses.replace(run, expect_met=False, expect_misses=tuple(misses))
    data = json.loads(json.dumps(missed.to_json()))
    assert data["expect_misses"] == [{"key": "braked", "expected": True, "got": False},
                                     {"key": "drift_time_s_min", "expected": "≥ 9.0",
                                      "got": run.drift_time_s}]
    back = SimSummary.from_json(data)
    assert back == missed and back.expect_misses[0] == ExpectMiss("braked", True, False)


def test_an_older_run_files_summary_reads_with_the_figures_it_lacks_as_none():
    """Format 1.3 had no time_limit_reached / plan_arrival_time_s, 1.2 no queries: mplib plot
    reads such files (None: not recorded); a key of a later 1.x is ignored."""
    data = json.loads(SUMMARY_JSON.read_text())
    for key in ("time_limit_reached", "plan_arrival_time_s", "queries"):
        del data[key]
    data["added_in_a_later_minor"] = 1
    old = SimSummary.from_json(data)
    assert old.time_limit_reached is None and old.queries is None
    assert old.plan_arrival_time_s is None and old.reached_target


def _run_file(path, summary: dict) -> None:
    """A run file with a shipped scenario, no steps and the given summary."""
    loaded = load_scenario(CONFIGS / "scenarios" / "corner_drift.yaml")
    with h5py.File(path, "w") as f:
        f.attrs.update(format="mplib-run", format_version=RUN_FORMAT_VERSION,
                       scenario_yaml=loaded.resolved_yaml, summary_json=json.dumps(summary),
                       vehicle_length_m=4.5, vehicle_width_m=1.8,
                       front_slip_linear_limit_rad=0.1)
        f.create_group("log")
        f.create_group("plans")


def test_a_run_file_without_a_readable_summary_is_refused_in_one_line(tmp_path):
    data = json.loads(SUMMARY_JSON.read_text())
    _run_file(tmp_path / "good.h5", data)
    assert read_run(tmp_path / "good.h5").summary == SimSummary.from_json(data)
    del data["collision"]
    _run_file(tmp_path / "bad.h5", data)
    with pytest.raises(LibraryError, match=r"summary_json: not a run summary.*collision"):
        read_run(tmp_path / "bad.h5")
    res = CliRunner().invoke(app, ["plot", str(tmp_path / "bad.h5"), "--png",
                                   str(tmp_path / "png")])
    assert res.exit_code != 0 and "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1, res.output
