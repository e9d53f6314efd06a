"""Assertions shared by several test modules."""

import re
from pathlib import Path

import numpy as np
import pytest

from tests.paths import DATA

# Trims are roots polished to 1e-10 (1e-9 on values); maneuvers are IPOPT solutions at tol
# 1e-9, identical on one machine and within 1e-6 across BLAS builds.
TRIM_TOL, MANEUVER_TOL = 1e-9, 1e-6


def copy_library(source: Path, target: Path) -> Path:
    """Copy a library and the folder of its value-function files (``<name>.vf``) to
    ``target``, as a user copies both."""
    import shutil

    from mplib.library.schema import value_function_folder

    shutil.copy(source, target)
    if value_function_folder(source).is_dir():
        shutil.copytree(value_function_folder(source), value_function_folder(target))
    return target


def left_in(folder: Path) -> list[str]:
    """The names in ``folder`` but the writers' lock files ``.<name>.lock``, sorted: these stay
    on purpose (deleting a lock file that a waiter holds open breaks the lock)."""
    return sorted(p.name for p in folder.iterdir() if not re.fullmatch(r"\..+\.lock", p.name))


def assert_libraries_match(shipped, rebuilt) -> None:
    """A shipped library equals its rebuild from the same configs within the tolerances."""
    assert shipped.vehicle_hash == rebuilt.vehicle_hash
    assert shipped.config_hash == rebuilt.config_hash, "configs changed: run `make library`"
    assert list(shipped.trims) == list(rebuilt.trims)
    for name, t in shipped.trims.items():
        r = rebuilt.trims[name]
        np.testing.assert_allclose(t.body_state, r.body_state, atol=TRIM_TOL, err_msg=name)
        np.testing.assert_allclose(t.input, r.input, atol=TRIM_TOL, err_msg=name)
        assert t.stable == r.stable
    assert list(shipped.maneuvers) == list(rebuilt.maneuvers)
    for name, m in shipped.maneuvers.items():
        r = rebuilt.maneuvers[name]
        for field in ("t", "state", "input", "displacement"):
            np.testing.assert_allclose(getattr(m, field), getattr(r, field), atol=MANEUVER_TOL,
                                       err_msg=f"{name}.{field}")
        assert m.alpha_max == pytest.approx(r.alpha_max, abs=MANEUVER_TOL)
    assert shipped.clothoid["attrs"]["k_lateral"] == pytest.approx(
        rebuilt.clothoid["attrs"]["k_lateral"], abs=1e-12)


def one_line_error(res, code: int = 2) -> str:
    """A CLI result that failed with ``code`` and printed exactly one line, ``error: …``, and
    no traceback; returns that line."""
    assert res.exit_code == code, res.output
    assert "Traceback" not in res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), res.output
    return lines[0]


def write_index(folder, members: dict, spec: str = "spec: test\n"):
    """A valid ``index.json`` in ``folder`` over its library files ``{file name: mu}``, as
    ``mplib build`` writes one; returns its path."""
    import json

    from mplib.library import SCHEMA_VERSION, read_library
    from mplib.library.index import INDEX_FORMAT, spec_hash

    entries, vehicle_yaml = [], None
    for name, mu in members.items():
        lib = read_library(folder / name)
        vehicle_yaml = lib.configs["vehicle"]
        entries.append({"path": name, "mu": mu, "vehicle": lib.vehicle["name"],
                        "vehicle_hash": lib.vehicle_hash})
    index = folder / "index.json"
    index.write_text(json.dumps({
        "format": INDEX_FORMAT, "spec_hash": spec_hash(spec, vehicle_yaml),
        "schema_version": SCHEMA_VERSION, "spec": spec, "libraries": entries}, indent=2))
    return index


def write_family(folder, members: dict):
    """:func:`write_index` over copies of the shipped ``paper_car_mu055`` library, one per
    ``{file name: mu}`` (its root ``mu`` set to it)."""
    import shutil

    import h5py

    from mplib.resources import shipped

    folder.mkdir(parents=True, exist_ok=True)
    for name, mu in members.items():
        shutil.copy(shipped("library")["paper_car_mu055"], folder / name)
        with h5py.File(folder / name, "r+") as f:
            f.attrs["mu"] = float(mu)
    return write_index(folder, members)


def needed_speeds_hold(line: str, speed: float) -> bool:
    """A speed refusal names the band of speeds the scenario needs ("needed LO-HI m/s", the
    start's and those that reach the goal in its time), and that band holds ``speed`` [m/s]."""
    import re

    found = re.search(r"needed (\d+(?:\.\d+)?)-(\d+(?:\.\d+)?) m/s", line)
    return found is not None and float(found[1]) <= speed <= float(found[2])


SUMMARY_JSON = DATA / "sim" / "summary_moving_crossing.json"
"""``mplib simulate tests/data/moving_crossing.yaml --json`` as main printed it before the
summary was typed (8282064, on a copy of paper_car_mu090 after ``solve-dp``)."""


def sample_summary():
    """A real run's :class:`~mplib.sim.summary.SimSummary` (:data:`SUMMARY_JSON`)."""
    import json

    from mplib.sim.summary import SimSummary

    return SimSummary.from_json(json.loads(SUMMARY_JSON.read_text()))
