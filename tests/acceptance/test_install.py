"""A new user's first hour (issue 9, sections 1 and 4): the README runs as written, and the
installed wheel works from an empty folder outside the checkout."""

import hashlib
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from mplib import __version__
from mplib.resources import data_root
from tests.conftest import ROOT

BIN = Path(sys.executable).parent
README = (ROOT / "README.md").read_text(encoding="utf-8")


def blocks(language: str, section: str | None = None) -> list[str]:
    """The fenced blocks of a language, in the whole README or in one '## ' section."""
    text = README
    if section is not None:
        text = text.split(f"\n## {section}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def shipped_digests() -> dict[str, str]:
    return {str(p.relative_to(data_root())): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(data_root().rglob("*")) if p.is_file() and p.suffix != ".pyc"}


def commands(block: str) -> list[tuple[str, int]]:
    """The commands of a sh block with the exit status each is documented to give."""
    found = []
    for line in block.splitlines():
        command, _, comment = line.partition("  #")
        if not command.strip():
            continue
        status = re.search(r"exit (\d+)", comment)
        found.append((command.strip(), int(status[1]) if status else 0))
    return found


def run(command: str, cwd: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", command], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=900)


def test_readme_opens_with_the_two_commands_and_ci_runs_the_test_one():
    first = commands(blocks("sh")[0])
    assert [c for c, _ in first] == ["make demo", "make test"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"^make test$", ci, flags=re.M), ".ci/run must call the README's test command"


@pytest.mark.slow
def test_make_demo_runs_the_main_job(tmp_path):
    before = shipped_digests()
    res = subprocess.run(["make", "demo", f"OUT={tmp_path}", f"VENV={BIN.parent}"], cwd=ROOT,
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-2000:]
    demo = tmp_path / "demo"
    assert (demo / "corner_drift_plan.png").read_bytes()[:4] == b"\x89PNG"
    assert (demo / "corner_drift_run.h5").is_file()
    assert sorted(p.name for p in (demo / "corner_drift").iterdir())
    assert "target set reached" in res.stdout
    assert shipped_digests() == before


@pytest.mark.slow
def test_readme_quick_start_and_python_snippet_run_as_written(tmp_path):
    """Every Quick-start line in order, in a folder made by mplib init, then the Python."""
    before = shipped_digests()
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}"}
    work = tmp_path / "work"
    assert run(f"mplib init {work}", tmp_path, env).returncode == 0
    (quick,) = blocks("sh", "Quick start")
    for command, status in commands(quick):
        res = run(command, work, env)
        assert res.returncode == status, f"{command}: exit {res.returncode}\n{res.stderr[-1500:]}"
        assert "Traceback" not in res.stderr, command
    for python in blocks("python", "Quick start"):
        res = subprocess.run([sys.executable, "-c", python], cwd=work, capture_output=True,
                             text=True, timeout=600)
        assert res.returncode == 0, res.stderr[-2000:]
    assert shipped_digests() == before


@pytest.mark.slow
def test_installed_wheel_runs_from_an_empty_folder(tmp_path):
    """Build the wheel, install it into a new venv, and run the main job outside the repo."""
    dist = tmp_path / "dist"
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                          str(dist), str(ROOT)], capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-2000:]
    (wheel,) = dist.glob("mplib_agile-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.endswith("licenses/LICENSE") for n in names), names
    for resource in ("mplib/data/libraries/paper_car_mu055.h5",
                     "mplib/data/configs/scenarios/corner_drift.yaml",
                     "mplib/data/configs/vehicles/paper_car.yaml"):
        assert resource in names
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    pip = subprocess.run([venv / "bin" / "pip", "install", "-q", "--disable-pip-version-check",
                          str(wheel)], capture_output=True, text=True, timeout=1200)
    assert pip.returncode == 0, pip.stderr[-2000:]
    empty = tmp_path / "elsewhere"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env['PATH']}"

    def ok(command: str, cwd: Path = empty) -> str:
        res = run(command, cwd, env)
        assert res.returncode == 0, f"{command}: {res.stderr[-1500:]}"
        assert "Traceback" not in res.stderr
        return res.stdout

    assert ok("mplib --version").strip() == f"mplib {__version__}"
    where = ok("python -c 'import mplib; print(mplib.__file__)'")
    assert str(venv) in where and str(ROOT) not in where
    assert "corner_drift" in ok("mplib scenarios")
    assert "drift_left" in ok("mplib inspect")
    printed = ok("mplib init demo")
    steps = [line.strip() for line in printed.splitlines() if line.startswith("  ")]
    assert steps[0] == "cd demo"
    for step in steps[1:]:
        ok(step, empty / "demo")
    assert (empty / "demo" / "corner_drift_plan.png").is_file()
    # a shipped scenario by name: the shipped library is worked on as a copy in the cwd
    ok("mplib solve-dp corner_drift")
    assert (empty / "paper_car_mu055.h5").is_file()
    assert "target set reached" in ok("mplib simulate corner_drift")
    again = run("mplib init demo", empty, env)
    assert again.returncode == 2 and "never overwrites" in again.stderr


def test_init_copies_every_example_and_points_it_at_the_copies(tmp_path):
    """Nested example folders (the family spec's scenarios) are copied too, and each copied
    scenario's vehicle and library resolve inside the copy."""
    from mplib.scenario.load import load_scenario
    from mplib.workspace import init_workspace

    ws = init_workspace(tmp_path / "ws")
    shipped = sorted(p.relative_to(data_root()) for p in data_root().rglob("*")
                     if p.suffix in (".yaml", ".h5"))
    assert sorted(p.relative_to(ws.folder) for p in ws.files) == shipped
    for scenario in ws.folder.rglob("scenarios/*.yaml"):
        loaded = load_scenario(scenario)
        assert loaded.vehicle_path.is_relative_to(ws.folder), scenario
        if loaded.library_path is not None:
            assert loaded.library_path.is_relative_to(ws.folder), scenario
