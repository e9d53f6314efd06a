"""docs/cli.md is generated from the typer app (:mod:`mplib.cli.docs`): stale docs fail here."""

from __future__ import annotations

from typing import Annotated

import pytest
import typer

from mplib.cli import app, docs
from mplib.errors import ExitStatus, MplibError, SolveError
from tests.paths import ROOT

CLI_MD = ROOT / "docs" / "cli.md"


def _prose() -> str:
    return docs.PROSE.read_text(encoding="utf-8")


def test_docs_cli_md_is_what_the_generator_writes():
    assert CLI_MD.read_text(encoding="utf-8") == docs.generate(app, _prose()), (
        "docs/cli.md is stale: edit docs/cli.prose.md, then run "
        "python -m mplib.cli.docs > docs/cli.md")


def test_every_command_and_option_has_its_line():
    text = CLI_MD.read_text(encoding="utf-8")
    for path, cmd in docs.commands(app).items():
        assert f"## `mplib {path}" in text, path
        for p in cmd.params:
            if p.param_type_name == "option" and not p.hidden:
                assert f"* `{p.opts[0]}" in text.split(f"## `mplib {path}", 1)[1], (path, p.opts)


def _toy_app(with_option: bool) -> typer.Typer:
    toy = typer.Typer()

    @toy.callback()
    def root() -> None:
        """A toy command line."""

    @toy.command()
    def solve(speed: Annotated[float, typer.Option("--speed", help="speed [m/s]")] = 1.0) -> None:
        """Solve something."""

    if with_option:
        @toy.command()
        def draw(png: Annotated[str, typer.Option("--png", help="picture file")]) -> None:
            """Draw something."""

    return toy


def test_a_new_command_or_option_changes_the_generated_docs():
    prose = "# toy\n\n## mplib solve\n\nWhat solve does.\n"
    before, after = docs.generate(_toy_app(False), prose), docs.generate(_toy_app(True), prose)
    assert "* `--speed FLOAT`: speed [m/s] [default: 1.0]\n" in before
    assert "What solve does." in before and "--png" not in before
    assert "## `mplib draw --png STR`" in after
    assert "* `--png STR`: picture file [required]" in after


def test_a_heading_naming_no_command_is_refused():
    with pytest.raises(ValueError, match="names no command"):
        docs.generate(_toy_app(False), "## mplib sovle\n")


def test_exit_statuses_are_listed_once_from_the_enum():
    text = CLI_MD.read_text(encoding="utf-8")
    for status in ExitStatus:
        assert text.count(f"* {int(status)} (`{status.name}`): {status.meaning}\n") == 1
    assert MplibError.exit_code is ExitStatus.BAD_INPUT
    assert SolveError.exit_code is ExitStatus.SOLVE_FAILED
