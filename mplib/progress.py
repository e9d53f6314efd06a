"""The one shape of a progress callback: every long computation of mplib (trims, maneuvers,
the DP, a closed-loop run, a family build, a Nav2 export) takes ``progress: Progress | None``
and calls it with a :class:`Step`.

A type checker (``make lint``) holds each callback to :class:`Progress`, so a callback
declared with the wrong arguments is found before it runs. The command line draws each
stage as a rich progress bar (:class:`mplib.shell.Bars`); a Python user may pass any
function of one ``Step``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol


@dataclass(frozen=True)
class Step:
    """How far one stage of a computation has got."""

    stage: str
    """What is counted: ``"trims"``, ``"maneuvers"``, ``"transitions"``, ``"sweeps"``,
    ``"steps"``, ``"primitives"`` or ``"tasks"``."""
    done: int
    """Units of the stage finished so far."""
    total: int | None = None
    """Units the stage has, None while unknown (e.g. value-iteration sweeps)."""
    item: Any = None
    """What was just finished, if anything: a TrimResult, ManeuverResult or TaskOutcome."""
    note: str = ""
    """A short status of the stage (a family build's ``"2 running, 1 cached, 0 failed"``)."""


class Progress(Protocol):
    """A callback told each :class:`Step` of a long computation."""

    def __call__(self, step: Step, /) -> None: ...
