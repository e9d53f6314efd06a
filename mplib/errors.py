"""Exceptions that the CLI turns into a one-line message and a non-zero exit, and the exit
statuses themselves (:class:`ExitStatus`)."""

from enum import IntEnum

REPR_LIMIT = 80
"""Longest echo of a user value in an error message [characters]."""




class ExitStatus(IntEnum):
    """The exit statuses of the ``mplib`` command line (docs/cli.md lists them)."""

    OK = 0
    """Success."""
    SOLVE_FAILED = 1
    """A numerical problem had no acceptable solution (a trim, a maneuver's NLP, a build
    task)."""
    BAD_INPUT = 2
    """Bad input: a missing or malformed file, a bad value, a refused write, a usage error."""
    NOT_FEASIBLE = 3
    """No feasible plan, a target unreachable from the start, a solution that fails its
    check."""
    EXPECT_MISSED = 4
    """A simulation ran but missed its scenario's ``expect:``."""
    INTERNAL_ERROR = 70
    """An unexpected exception (EX_SOFTWARE): a bug, reported in one line."""
    INTERRUPTED = 130
    """Ctrl-C (128 + SIGINT)."""
    BROKEN_PIPE = 141
    """stdout was closed early (128 + SIGPIPE), ``mplib ... | head``."""


class MplibError(Exception):
    """Base class: a user-facing error whose ``str`` is one complete line."""

    exit_code = ExitStatus.BAD_INPUT


class ConfigError(MplibError):
    """A configuration file is missing, malformed or has an invalid value."""


class LibraryError(MplibError):
    """A library file is unreadable, malformed, or of an unsupported schema."""


class WriteRefused(MplibError):
    """Writing would replace a file that holds data the command does not write (or an input)."""


class MemoryBudgetError(MplibError):
    """A computation would need more memory than its budget (checked before allocating)."""


class SolveError(MplibError):
    """A numerical problem (trim, maneuver, ...) has no acceptable solution."""

    exit_code = ExitStatus.SOLVE_FAILED


def clip(text: str, limit: int) -> str:
    """``text`` on one line (whitespace runs collapsed), cut to ``limit`` characters."""
    line = " ".join(text.split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def short_repr(value: object, limit: int = REPR_LIMIT) -> str:
    """A one-line ``repr`` of at most ``limit`` characters, for error messages."""
    return clip(repr(value), limit)
