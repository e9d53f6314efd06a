"""mplib commonroad solve: a folder of CommonRoad files as tasks on the build's executors
(docs/commonroad.md#a-whole-folder-mplib-commonroad-solve)."""

import csv
import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.errors import MplibError
from mplib.resources import shipped
from tests.helpers import one_line_error

pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad] (commonroad-io)")
pytest.importorskip("defusedxml", reason="needs the extra mplib-agile[commonroad] (defusedxml)")

from mplib.adapters import commonroad_batch
from mplib.adapters.commonroad_batch import CSV_COLUMNS, solve_batch
from mplib.families.executor import SerialExecutor
from tests import paths

DATA = paths.DATA / "commonroad"
US101 = DATA / "USA_US101-3_3_T-1.xml"  # 9.7 m/s: within paper_car_mu090's 7-11 m/s
TUTORIAL = DATA / "ZAM_Tutorial-1_1_T-1.xml"  # 22 m/s: refused by paper_car_mu090
runner = CliRunner()


def _folder(tmp_path, *files, broken: bool = True) -> Path:
    """A folder with copies of ``files`` and, if ``broken``, a truncated CommonRoad file."""
    folder = tmp_path / "in"
    folder.mkdir()
    for f in files:
        shutil.copy(f, folder / f.name)
    if broken:
        (folder / "broken.xml").write_text(TUTORIAL.read_text()[:2000])
    return folder


def _library(tmp_path, name: str = "lib.h5") -> Path:
    path = tmp_path / name
    shutil.copy(shipped("library")["paper_car_mu090"], path)
    return path


def _rows(out: Path) -> dict[str, dict]:
    return {r["scenario"]: r for r in json.loads((out / "results.json").read_text())["rows"]}


def test_broken_and_refused_files_are_rows_and_the_batch_goes_on(tmp_path):
    folder = _folder(tmp_path, TUTORIAL)
    (folder / "not_commonroad.xml").write_text("<html><body/></html>")
    out = tmp_path / "out"
    result = solve_batch([folder], _library(tmp_path), out, executor=SerialExecutor())
    assert result.summary == "0/3 solved and verified"
    rows = _rows(out)
    assert set(rows) == {"broken", "not_commonroad", "ZAM_Tutorial-1_1_T-1"}
    for r in rows.values():
        assert (r["status"], r["stage"], r["solution"]) == ("refused", "import", None)
    assert "malformed XML" in rows["broken"]["reason"]
    assert "root element <html>" in rows["not_commonroad"]["reason"]
    assert "no trims near the speeds" in rows["ZAM_Tutorial-1_1_T-1"]["reason"]
    with open(out / "results.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert tuple(table[0]) == CSV_COLUMNS
    assert {r["scenario"]: r["reason"] for r in table} == {
        k: r["reason"] for k, r in rows.items()}


def test_a_rerun_skips_the_finished_tasks_and_reruns_a_changed_file(tmp_path):
    folder = _folder(tmp_path, TUTORIAL)
    lib, out = _library(tmp_path), tmp_path / "out"
    first = solve_batch([folder], lib, out, executor=SerialExecutor())
    assert first.counts["cached"] == 0
    again = solve_batch([folder], lib, out, executor=SerialExecutor())
    assert again.counts["cached"] == 2 and again.rows == [
        dict(r, cached=True) for r in first.rows]
    # the cache key is the file's bytes: a changed file is solved again
    (folder / "broken.xml").write_text(TUTORIAL.read_text()[:1000])
    assert solve_batch([folder], lib, out, executor=SerialExecutor()).counts["cached"] == 1


def test_a_task_that_raises_becomes_its_row_and_is_not_cached(tmp_path, monkeypatch):
    folder = _folder(tmp_path, TUTORIAL)
    lib, out = _library(tmp_path), tmp_path / "out"
    real = commonroad_batch.solve_task

    def flaky(xml, *args):
        if Path(xml).stem == "broken":
            raise RuntimeError("worker lost\nmid-task")
        return real(xml, *args)

    monkeypatch.setattr(commonroad_batch, "solve_task", flaky)
    result = solve_batch([folder], lib, out, executor=SerialExecutor())
    rows = _rows(out)
    assert rows["broken"]["status"] == "failed"
    assert rows["broken"]["reason"] == "RuntimeError: worker lost mid-task"  # one line
    assert rows["ZAM_Tutorial-1_1_T-1"]["status"] == "refused"  # the other task still ran
    assert result.counts["failed"] == 1
    monkeypatch.setattr(commonroad_batch, "solve_task", real)
    again = solve_batch([folder], lib, out, executor=SerialExecutor())
    assert again.counts["cached"] == 1  # the failed task runs again
    assert _rows(out)["broken"]["status"] == "refused"


def test_all_planning_problems_name_each_solution_by_its_id(tmp_path):
    folder = _folder(tmp_path, TUTORIAL, broken=False)
    ids = commonroad_batch.planning_problem_ids(folder / TUTORIAL.name)
    result = solve_batch([folder], _library(tmp_path), tmp_path / "out",
                         planning_problem="all", executor=SerialExecutor())
    assert [r["planning_problem"] for r in result.rows] == ids and ids


@pytest.mark.parametrize("args, words", [
    (["nowhere.xml"], "nowhere.xml: no such file or folder"),
    (["EMPTY"], "a folder without CommonRoad files"),
    (["IN", "--planning-problem", "first"], "--planning-problem: expected an id or 'all'"),
    (["IN", "--workers", "0"], "--workers: expected an integer"),
    (["IN", "--time-limit", "-1"], "--time-limit: expected a finite number > 0"),
    (["IN", "--out", "FILE"], "exists and is not a folder"),
    (["IN", "--library", "nolib.h5"], "--library nolib.h5: no such file"),
    (["IN", "--scheduler", "localhost:8786"], "--scheduler"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, words):
    folder = _folder(tmp_path, TUTORIAL)
    (tmp_path / "empty").mkdir()
    (tmp_path / "file").write_text("x")
    subs = {"IN": str(folder), "EMPTY": str(tmp_path / "empty"), "FILE": str(tmp_path / "file")}
    args = [subs.get(a, a) for a in args]
    extra = [] if "--library" in args else ["--library", str(_library(tmp_path))]
    if "--out" not in args:
        extra += ["--out", str(tmp_path / "out")]
    res = runner.invoke(app, ["commonroad", "solve", *args, *extra])
    assert words in one_line_error(res)
    assert not (tmp_path / "out" / "results.json").exists()


def _solve(tmp_path, folder, lib, out, workers):
    res = runner.invoke(app, ["commonroad", "solve", str(folder), "--library", str(lib),
                              "--out", str(out), "--workers", str(workers), "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


VERDICT = ("status", "verified", "stage", "planning_problem", "collision_free",
           "boundary_free", "enclosed", "goal_reached", "feasible", "valid_solution")


@pytest.mark.slow
def test_a_folder_is_solved_verified_and_workers_do_not_change_the_results(tmp_path):
    from mplib.adapters.commonroad_solution import check_solution

    folder = _folder(tmp_path, US101, TUTORIAL)
    lib1, lib2 = _library(tmp_path, "lib1.h5"), _library(tmp_path, "lib2.h5")
    one = _solve(tmp_path, folder, lib1, tmp_path / "one", 1)
    two = _solve(tmp_path, folder, lib2, tmp_path / "two", 2)
    assert one["summary"] == two["summary"] == "1/3 solved and verified"
    for a, b in zip(one["rows"], two["rows"], strict=True):
        assert {k: a[k] for k in VERDICT} == {k: b[k] for k in VERDICT}
        assert a["reason"].replace(str(lib1), "LIB") == b["reason"].replace(str(lib2), "LIB")
    us101 = _rows(tmp_path / "one")["USA_US101-3_3_T-1"]
    assert us101["value_function"] == "solved" and us101["solve_dp_s"] > 0
    assert 1 < us101["solve_dp_peak_mib"] < 4096  # measured, and within the default budget
    (verdict,) = check_solution(US101, us101["solution"])  # the checker, independently
    assert verdict.passed and us101["verified"]
    # a rerun takes every task from the cache; a lost solution is solved again, from the
    # value function the library now holds
    assert _solve(tmp_path, folder, lib1, tmp_path / "one", 1)["counts"]["cached"] == 3
    Path(us101["solution"]).unlink()
    again = _solve(tmp_path, folder, lib1, tmp_path / "one", 1)
    assert again["counts"]["cached"] == 2
    assert _rows(tmp_path / "one")["USA_US101-3_3_T-1"]["value_function"] == "cached"
    assert _rows(tmp_path / "one")["USA_US101-3_3_T-1"]["solve_dp_peak_mib"] is None
    assert Path(us101["solution"]).is_file()


def test_through_a_dask_scheduler_the_rows_equal_the_serial_ones(tmp_path):
    distributed = pytest.importorskip("distributed")
    folder = _folder(tmp_path, TUTORIAL)
    lib = _library(tmp_path)
    serial = solve_batch([folder], lib, tmp_path / "serial", executor=SerialExecutor())
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        res = runner.invoke(app, ["commonroad", "solve", str(folder), "--library", str(lib),
                                  "--out", str(tmp_path / "dask"), "--json", "--scheduler",
                                  cluster.scheduler_address])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)["rows"]
    keep = ("scenario", "status", "stage", "reason", "solution")
    assert [{k: r[k] for k in keep} for r in rows] == [
        {k: r[k] for k in keep} for r in serial.rows]


def test_results_of_an_earlier_version_are_replaced_and_a_users_csv_is_not(tmp_path):
    """results.csv only ever gains columns at the end: an earlier version's header (a
    prefix of today's) is ours to replace; a file of other columns is refused, untouched."""
    folder = _folder(tmp_path, TUTORIAL)
    lib, out = _library(tmp_path), tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text(",".join(CSV_COLUMNS[:-2]) + "\nold,row\n")
    solve_batch([folder], lib, out, executor=SerialExecutor())
    assert (out / "results.csv").read_text().splitlines()[0] == ",".join(CSV_COLUMNS)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "results.csv").write_text("name,score\nalice,3\n")
    with pytest.raises(MplibError, match=r"results\.csv"):
        solve_batch([folder], lib, mine, executor=SerialExecutor())
    assert (mine / "results.csv").read_text() == "name,score\nalice,3\n"
