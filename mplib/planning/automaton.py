"""The hybrid automaton of paper Fig. 3: trims are discrete states, maneuvers the edges."""

from __future__ import annotations

from dataclasses import dataclass

from mplib.library import Library


@dataclass(frozen=True)
class Automaton:
    """Which trims each maneuver connects, and the trims that are dead ends.

    Attributes
    ----------
    edges : dict[str, tuple[str, str]]
        Maneuver name -> (from trim, to trim).
    outgoing, incoming : dict[str, list[str]]
        Trim name -> maneuvers leaving / entering it.
    cannot_leave, cannot_reach : list[str]
        Trims with no maneuver out of them / into them (self-loops such as lane
        changes count for neither).
    """

    edges: dict[str, tuple[str, str]]
    outgoing: dict[str, list[str]]
    incoming: dict[str, list[str]]
    cannot_leave: list[str]
    cannot_reach: list[str]

    @classmethod
    def from_library(cls, lib: Library) -> Automaton:
        """Build the automaton of a library's trims and maneuvers."""
        edges = {n: (m.from_trim, m.to_trim) for n, m in lib.maneuvers.items()}
        outgoing: dict[str, list[str]] = {t: [] for t in lib.trims}
        incoming: dict[str, list[str]] = {t: [] for t in lib.trims}
        for name, (a, b) in edges.items():
            outgoing[a].append(name)
            incoming[b].append(name)
        leave = [t for t in lib.trims if not any(edges[m][1] != t for m in outgoing[t])]
        reach = [t for t in lib.trims if not any(edges[m][0] != t for m in incoming[t])]
        return cls(edges, outgoing, incoming, leave, reach)

    def summary(self) -> dict:
        """JSON-serialisable form."""
        return {"edges": {k: list(v) for k, v in self.edges.items()},
                "cannot_leave": self.cannot_leave, "cannot_reach": self.cannot_reach}
