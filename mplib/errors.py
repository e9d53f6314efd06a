"""Exceptions that the CLI turns into a one-line message and a non-zero exit."""

REPR_LIMIT = 80
"""Longest echo of a user value in an error message [characters]."""


class MplibError(Exception):
    """Base class: a user-facing error whose ``str`` is one complete line."""

    exit_code = 2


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

    exit_code = 1


def clip(text: str, limit: int) -> str:
    """``text`` on one line (whitespace runs collapsed), cut to ``limit`` characters."""
    line = " ".join(text.split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def short_repr(value: object, limit: int = REPR_LIMIT) -> str:
    """A one-line ``repr`` of at most ``limit`` characters, for error messages."""
    return clip(repr(value), limit)
