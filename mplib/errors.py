"""Exceptions that the CLI turns into a one-line message and a non-zero exit."""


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
