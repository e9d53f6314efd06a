"""The command line's machinery: the typer app, and :func:`main` and :func:`run`, which turn
every ending into an exit status (:class:`mplib.errors.ExitStatus`) and at most one line.
"""

from __future__ import annotations

from typing import Annotated

import typer
from rich.markup import escape
from typer.core import TyperGroup

from mplib import __version__
from mplib.errors import ExitStatus
from mplib.shell import (
    err,
    fail,
)

COMMANDS = ("trims", "maneuvers", "build", "clothoid", "solve-dp", "plan", "simulate",
            "inspect", "init", "scenarios", "schema", "plot", "commonroad", "export")
"""The order in which ``mplib --help`` lists the commands: that of the work, not that in
which their modules register them (a command not named here comes last)."""


class _Commands(TyperGroup):
    def list_commands(self, ctx) -> list[str]:
        return sorted(super().list_commands(ctx),
                      key=lambda n: COMMANDS.index(n) if n in COMMANDS else len(COMMANDS))


app = typer.Typer(
    cls=_Commands, add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
    rich_markup_mode=None,
    help="Motion-primitive planning for agile ground vehicles (Gray et al., ACC 2012).",
)


def _version(value: bool) -> None:
    if value:
        print(f"mplib {__version__}")
        raise typer.Exit(ExitStatus.OK)


@app.callback()
def _root(version: Annotated[bool, typer.Option(
        "--version", callback=_version, is_eager=True, help="print the version and exit")] = (
        False)) -> None:
    """Motion-primitive planning for agile ground vehicles (Gray et al., ACC 2012)."""


def main() -> None:
    """Console-script entry point: every ending is an exit status and at most one line on
    stderr (usage errors included)."""
    import os
    import sys

    from mplib.interrupts import held_back
    from mplib.shell import interrupt_message, setup

    setup()
    try:
        code = run(sys.argv[1:])
    except BrokenPipeError:  # stdout closed early (`mplib ... | head`): end quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = ExitStatus.BROKEN_PIPE
    if held_back() and code != ExitStatus.INTERRUPTED:
        err.print(f"[bold red]{escape(interrupt_message())}[/]", soft_wrap=True)
        code = ExitStatus.INTERRUPTED
    sys.exit(code)


def run(args: list[str]) -> int:
    """Run the command line on ``args``; the exit status of whatever ending it comes to
    (what :func:`main` exits with, usage errors printed in one line)."""
    from typer.exceptions import TyperException

    try:
        code = app(args=args, standalone_mode=False, prog_name="mplib")
        code = code if isinstance(code, int) else ExitStatus.OK
    except TyperException as exc:  # a usage error: one line, not click's four
        message = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        if type(exc).__name__ == "NoArgsIsHelpError":  # bare `mplib`: the help, on stdout
            print(message)
            return 0
        commands = {c.name or getattr(c.callback, "__name__", "") for c in app.registered_commands}
        named = [a for a in args[:1] if a in commands]
        hint = f" (see mplib {named[0]} --help)" if named else " (see mplib --help)"
        code = getattr(exc, "exit_code", ExitStatus.BAD_INPUT)
        fail(f"{message}{hint}", code)
    except SystemExit as exc:
        code = exc.code
    except KeyboardInterrupt:  # between the commands' own handling and the exit
        code = ExitStatus.INTERRUPTED
    return code

