"""Exceptions that the CLI turns into a one-line message and a non-zero exit."""


class MplibError(Exception):
    """Base class: a user-facing error whose ``str`` is one complete line."""

    exit_code = 2


class ConfigError(MplibError):
    """A configuration file is missing, malformed or has an invalid value."""


class LibraryError(MplibError):
    """A library file is unreadable, malformed, or of an unsupported schema."""


class SolveError(MplibError):
    """A numerical problem (trim, maneuver, ...) has no acceptable solution."""

    exit_code = 1
