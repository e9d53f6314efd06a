"""A run's summary held to its scenario's ``expect:`` block (docs/scenarios.md#expect)."""

from __future__ import annotations

import dataclasses

from mplib.planning.scenario import ExpectConfig

_BOUNDS = {"_min": ("≥", lambda got, bound: got >= bound),
           "_max": ("≤", lambda got, bound: got <= bound)}


def check_expect(expect: ExpectConfig, summary: dict) -> list[dict]:
    """The expectations a run's summary misses, each ``{key, expected, got}``.

    A boolean key compares with the summary's key of the same name; ``<name>_min`` and
    ``<name>_max`` bound the summary's ``<name>``; ``plan_alpha_max_deg`` is an interval.
    A figure the run does not have (``null``, e.g. no plan followed) misses any bound.
    """
    misses = []
    expected: bool | list[float] | str
    for f in dataclasses.fields(expect):
        want = getattr(expect, f.name)
        if want is None:
            continue
        if isinstance(want, bool):
            got = summary[f.name]
            ok, expected = got is want, want
        elif isinstance(want, list):
            got = summary[f.name]
            ok, expected = got is not None and want[0] <= got <= want[1], list(want)
        else:
            sign, holds = _BOUNDS[f.name[-4:]]
            got = summary[f.name[:-4]]
            ok, expected = got is not None and holds(got, want), f"{sign} {want}"
        if not ok:
            misses.append({"key": f.name, "expected": expected, "got": got})
    return misses
