"""The lazy front door (issue 19, section 5): ``mplib.solve_dp``, ``mplib.Planner``,
``mplib.simulate`` and ``mplib.read_library`` load on first use; ``import mplib`` stays light."""

import json
import subprocess
import sys

import pytest

import mplib

HEAVY = ("casadi", "scipy", "matplotlib", "numpy", "h5py", "yaml", "pydantic", "typer", "rich")


def loaded_after(statement: str) -> list[str]:
    """The heavy top-level packages a fresh interpreter holds after ``statement``."""
    code = (f"import sys; {statement}; import json; "
            f"print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & {set(HEAVY)!r})))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    return json.loads(result.stdout)


def test_import_mplib_loads_no_dependency():
    assert loaded_after("import mplib") == []


def test_the_runtime_front_door_needs_numpy_and_h5py_only():
    assert loaded_after("import mplib; mplib.read_library; mplib.Planner") == ["h5py", "numpy"]


@pytest.mark.parametrize(("name", "module"), [
    ("solve_dp", "mplib.pipeline"),
    ("Planner", "mplib.planning.planner"),
    ("simulate", "mplib.sim.closed_loop"),
    ("read_library", "mplib.library"),
])
def test_each_name_is_the_object_its_module_defines(name, module):
    assert getattr(mplib, name) is getattr(sys.modules[module], name)
    assert name in dir(mplib) and name in mplib.__all__


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'solve'"):
        mplib.solve  # noqa: B018
