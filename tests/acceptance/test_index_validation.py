"""A family's index.json is untrusted input (issue 18, item 5): every tampering found by
fuzzing is refused in one line with exit 2 by the real commands, and a valid index still
works."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from mplib.cli import app
from tests.conftest import CONFIGS
from tests.helpers import one_line_error, write_family

runner = CliRunner()


@pytest.fixture()
def family(tmp_path) -> Path:
    return write_family(tmp_path / "fam", {"car_055.h5": 0.55, "car_090.h5": 0.9})


def _edit(index: Path, change) -> None:
    data = json.loads(index.read_text())
    change(data)
    index.write_text(json.dumps(data))


def _inspect_refused(index: Path) -> str:
    return one_line_error(runner.invoke(app, ["inspect", str(index)]), 2)


def test_a_valid_index_is_inspected(family):
    res = runner.invoke(app, ["inspect", str(family)])
    assert res.exit_code == 0, res.output
    assert "car_055.h5" in res.output and "car_090.h5" in res.output


@pytest.mark.parametrize("where", ["parent", "absolute", "symlink"])
def test_a_member_outside_the_folder_is_refused_and_never_written(family, tmp_path, where):
    victim = tmp_path / "outside" / "victim.h5"
    victim.parent.mkdir()
    victim.write_bytes((family.parent / "car_055.h5").read_bytes())
    path = {"parent": "../outside/victim.h5", "absolute": str(victim),
            "symlink": "link.h5"}[where]
    if where == "symlink":
        os.symlink(victim, family.parent / "link.h5")
    _edit(family, lambda d: d["libraries"][0].update(path=path))
    line = _inspect_refused(family)
    assert "libraries[0]" in line and ("outside" in line or "relative" in line)
    # solve-dp would write its value function into the victim: refused before any work
    scenario = tmp_path / "corner.yaml"
    data = yaml.safe_load((CONFIGS / "scenarios" / "corner_drift.yaml").read_text())
    data.update(library=str(family))
    scenario.write_text(yaml.safe_dump(data))
    before = hashlib.sha256(victim.read_bytes()).hexdigest()
    for command in ("solve-dp", "plan"):
        line = one_line_error(runner.invoke(app, [command, str(scenario)]), 2)
        assert "libraries[0]" in line
    assert hashlib.sha256(victim.read_bytes()).hexdigest() == before


def test_a_missing_or_non_hdf5_member_fails_inspect(family):
    (family.parent / "car_090.h5").unlink()
    assert "car_090.h5: library file not found" in _inspect_refused(family)
    (family.parent / "car_090.h5").write_text("not a library")
    assert "not an HDF5 file" in _inspect_refused(family)


def test_a_changed_spec_hash_is_noticed(family):
    _edit(family, lambda d: d.update(spec_hash="0" * 64))
    assert "spec_hash does not match" in _inspect_refused(family)
    _edit(family, lambda d: d.update(spec="spec: edited\n"))
    assert "spec_hash does not match" in _inspect_refused(family)


def test_a_member_of_another_mu_or_a_duplicate_mu_is_refused(family):
    _edit(family, lambda d: d["libraries"][1].update(mu=0.55))
    line = _inspect_refused(family)
    assert "libraries[1]" in line and "mu = 0.55" in line


def test_a_path_that_is_not_a_string_is_bad_input_not_an_internal_error(family):
    _edit(family, lambda d: d["libraries"][0].update(path=5))
    line = _inspect_refused(family)
    assert "libraries.0.path" in line and "internal error" not in line


def test_a_huge_index_is_refused_by_its_size(tmp_path):
    index = tmp_path / "index.json"
    with open(index, "wb") as f:
        f.truncate(200 * 2**20)  # sparse: 200 MB on paper, nothing on disk
    assert "larger than 1 MiB" in _inspect_refused(index)


def test_a_fifo_index_is_refused_without_blocking(tmp_path):
    index = tmp_path / "index.json"
    os.mkfifo(index)
    # no writer ever opens the fifo: without the check the command would block for ever
    # (the timeout only ends a test that failed)
    code = ("import sys\nfrom mplib.cli import main\n"
            f"sys.argv = ['mplib', 'inspect', {str(index)!r}]\nmain()\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 2, res.stderr
    assert "pipe" in res.stderr and "Traceback" not in res.stderr


def test_an_index_without_its_format_says_how_to_rebuild_it(family):
    _edit(family, lambda d: d.pop("format"))
    assert "rebuild it with mplib build" in _inspect_refused(family)
