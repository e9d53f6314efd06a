"""solve-dp stores the value function in its own file beside the library (issue 20): the
planner reads back what was solved, the library's bytes never change, and a library of
schema 1.0 that holds its value functions itself still plans."""

import hashlib
import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.library import read_library
from mplib.library.schema import value_function_file, value_function_folder
from mplib.library.value_function import ValueFunctionRecord
from mplib.pipeline import solve_dp
from mplib.resources import shipped
from tests.conftest import CONFIGS

SCENARIO = CONFIGS / "scenarios" / "corner_drift.yaml"
runner = CliRunner()


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """A copy of the shipped library, its digest before solve-dp, and the solve."""
    lib = tmp_path_factory.mktemp("vf") / "lib.h5"
    shutil.copy(shipped("library")["paper_car_mu055"], lib)
    before = digest(lib)
    return lib, before, solve_dp(SCENARIO, lib)


def plan_json(lib: Path) -> dict:
    res = runner.invoke(app, ["plan", str(SCENARIO), "--library", str(lib), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    return {k: data[k] for k in ("feasible", "cost", "predicted_cost", "arrival_time")} | {
        "segments": [s["name"] for s in data["segments"]]}


def test_solve_dp_leaves_the_library_byte_identical_and_plan_reads_what_it_solved(solved):
    lib, before, build = solved
    assert digest(lib) == before
    assert build.file == value_function_file(lib, "corner_drift") and build.file.is_file()
    assert build.to_json()["value_function_file"] == str(build.file)
    stored = ValueFunctionRecord.read(read_library(lib, value_functions=["corner_drift"]),
                                      "corner_drift")
    np.testing.assert_array_equal(stored.datasets["J"], build.value.J)
    np.testing.assert_array_equal(stored.datasets["best_action"], build.value.best_action)
    assert plan_json(lib)["feasible"]


def test_a_library_holding_its_value_function_itself_still_plans_the_same(solved, tmp_path):
    """A schema-1.0 library (the value function inside it, no folder beside it) plans as
    the same value function stored beside the library does."""
    lib, _, _ = solved
    old = tmp_path / "old.h5"
    shutil.copy(lib, old)
    with h5py.File(value_function_file(lib, "corner_drift")) as src, h5py.File(old, "a") as f:
        src.copy("value_functions/corner_drift", f, "value_functions/corner_drift")
        f.attrs["schema_version"] = "1.0.0"
    assert not value_function_folder(old).exists()
    assert read_library(old).value_function_files == {"corner_drift": old}
    assert plan_json(old) == plan_json(lib)


def test_a_second_solve_supersedes_the_value_function_inside_the_library(solved, tmp_path):
    """solve-dp on a schema-1.0 library writes the file beside it, which is read from then on;
    the library itself is not rewritten."""
    lib, _, build = solved
    old = tmp_path / "old.h5"
    shutil.copy(lib, old)
    with h5py.File(value_function_file(lib, "corner_drift")) as src, h5py.File(old, "a") as f:
        src.copy("value_functions/corner_drift", f, "value_functions/corner_drift")
        f["value_functions/corner_drift/J"][0, 0, 0] += 1.0  # tell the two apart
    before = digest(old)
    again = solve_dp(SCENARIO, old)
    assert digest(old) == before
    read = read_library(old, value_functions=["corner_drift"])
    assert read.value_function_files["corner_drift"] == again.file
    np.testing.assert_array_equal(read.value_functions["corner_drift"]["datasets"]["J"],
                                  build.value.J)
