"""The ``mplib`` command line: a thin shell over :mod:`mplib.pipeline` and friends.

It parses arguments, calls the Python API, and prints rich tables or JSON. Every
:class:`~mplib.errors.MplibError` becomes one line on stderr and a non-zero exit
(:class:`~mplib.errors.ExitStatus`).

Laid out as pip's: :mod:`~mplib.cli.base` holds the app, :func:`main` and :func:`run`;
:mod:`~mplib.cli.options` what several commands share; one module per group of commands
(:mod:`~mplib.cli.primitives`, :mod:`~mplib.cli.build`, :mod:`~mplib.cli.planning`,
:mod:`~mplib.cli.sim`, :mod:`~mplib.cli.library`, :mod:`~mplib.cli.commonroad`,
:mod:`~mplib.cli.export`); :mod:`~mplib.cli.render` the tables; :mod:`~mplib.cli.docs`
writes docs/cli.md from the app.
"""

# importing a command module registers its commands on the app
from mplib.cli import build, commonroad, export, library, planning, primitives, sim  # noqa: F401
from mplib.cli.base import app, main, run

__all__ = ["app", "main", "run"]
