"""A run's summary held to its scenario's ``expect:`` block (docs/scenarios.md#expect)."""

from __future__ import annotations

import dataclasses

from mplib.sim.settings import ExpectConfig
from mplib.sim.summary import ExpectMiss, SimSummary

_BOUNDS = {"_min": ("≥", lambda got, bound: got >= bound),
           "_max": ("≤", lambda got, bound: got <= bound)}


def _figure(key: str) -> str:
    """The :class:`SimSummary` field an ``expect:`` key checks: ``<name>_min`` and
    ``<name>_max`` bound ``<name>``, every other key checks the field of its own name."""
    return key[:-4] if key[-4:] in _BOUNDS else key


def check_expect(expect: ExpectConfig, summary: SimSummary) -> list[ExpectMiss]:
    """The expectations a run's summary misses.

    A boolean key compares with the summary's field of the same name; ``<name>_min`` and
    ``<name>_max`` bound the summary's ``<name>``; ``plan_alpha_max_deg`` is an interval.
    A figure the run does not have (``None``, e.g. no plan followed) misses any bound.
    """
    misses = []
    expected: bool | list[float] | str
    for f in dataclasses.fields(expect):
        want = getattr(expect, f.name)
        if want is None:
            continue
        got = getattr(summary, _figure(f.name))
        if isinstance(want, bool):
            ok, expected = got is want, want
        elif isinstance(want, list):
            ok, expected = got is not None and want[0] <= got <= want[1], list(want)
        else:
            sign, holds = _BOUNDS[f.name[-4:]]
            ok, expected = got is not None and holds(got, want), f"{sign} {want}"
        if not ok:
            misses.append(ExpectMiss(f.name, expected, got))
    return misses
