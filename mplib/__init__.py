"""mplib: motion-primitive planning for agile ground vehicles.

The front door, as scipy's: ``mplib.solve_dp``, ``mplib.Planner``, ``mplib.simulate`` and
``mplib.read_library`` are loaded on first use (a module ``__getattr__``, PEP 562). So
``import mplib`` stays light (no CasADi, SciPy or matplotlib, not even numpy), and
``mplib.read_library`` with ``mplib.Planner`` load numpy and h5py only: the runtime planner
needs nothing else.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_LAZY = {
    "solve_dp": "mplib.pipeline",
    "Planner": "mplib.planning.planner",
    "simulate": "mplib.sim.closed_loop",
    "read_library": "mplib.library",
}
"""Each name of the front door and the module that defines it."""

__all__ = ["Planner", "__version__", "read_library", "simulate", "solve_dp"]

if TYPE_CHECKING:  # type checkers and editors see the names; nothing is imported at run time
    from mplib.library import read_library
    from mplib.pipeline import solve_dp
    from mplib.planning.planner import Planner
    from mplib.sim.closed_loop import simulate


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'mplib' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # loaded once: later look-ups do not come here
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
