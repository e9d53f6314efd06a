"""Exceptions that the CLI turns into a one-line message and a non-zero exit, and the exit
statuses themselves (:class:`ExitStatus`)."""

from __future__ import annotations

from enum import IntEnum

REPR_LIMIT = 80
"""Longest echo of a user value in an error message [characters]."""




class ExitStatus(IntEnum):
    """The exit statuses of the ``mplib`` command line, each with its ``meaning`` (the list
    in docs/cli.md is generated from them)."""

    meaning: str

    def __new__(cls, value: int, meaning: str) -> ExitStatus:
        member = int.__new__(cls, value)
        member._value_ = value
        member.meaning = meaning
        return member

    OK = 0, "success"
    SOLVE_FAILED = 1, ("a numerical problem had no acceptable solution (a trim with no "
                       "equilibrium on its branch, a maneuver whose NLP failed, a failed build "
                       "task)")
    BAD_INPUT = 2, ("bad input (missing or malformed file, unknown key, wrong type, "
                    "non-finite or out-of-range value, unsupported library schema, unwritable "
                    "output, a refused overwrite, a grid beyond the memory budget, a value "
                    "function that is missing or does not match the scenario or the library's "
                    "primitives, a usage error)")
    NOT_FEASIBLE = 3, ("`mplib plan` found no feasible plan, `mplib solve-dp` found that the "
                       "target cannot be reached from the scenario's start, or a solution "
                       "failed `mplib commonroad check`")
    EXPECT_MISSED = 4, "`mplib simulate` ran but missed its scenario's `expect:`"
    INTERNAL_ERROR = 70, ("an internal error (a bug: please report it; `MPLIB_DEBUG=1` "
                          "prints its traceback)")
    INTERRUPTED = 130, "interrupted (Ctrl-C)"
    BROKEN_PIPE = 141, "stdout was closed early (`mplib … | head`)"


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
