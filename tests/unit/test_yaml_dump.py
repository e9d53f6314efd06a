"""libyaml's emitter (mplib.config.YAML_DUMPER) writes the same YAML text as PyYAML's
pure-Python one: the resolved texts and the hashes taken over them (a config's hash, a
scenario's planning hash, a family's spec hash, an import's text) do not depend on which is
installed (issue 20: the import's dumps)."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from mplib import config
from mplib.families.spec import load_spec
from mplib.primitives.maneuvers import load_maneuvers_config
from mplib.primitives.trims import load_trims_config
from mplib.resources import data_root
from mplib.scenario.load import load_scenario
from mplib.vehicle.params import load_vehicle
from tests.paths import DATA


def scenario_texts(path: Path) -> dict[str, str]:
    loaded = load_scenario(path)
    return {"text": loaded.resolved_yaml, "hash": loaded.hash,
            "planning_hash": loaded.planning_hash}


def shipped_texts() -> dict[str, str]:
    """Every resolved text and hash of the shipped configs, by file and key."""
    texts = {}
    for path in sorted((data_root() / "configs").rglob("*.yaml")):
        kind = path.relative_to(data_root() / "configs").parts[0]
        if kind == "vehicles":
            got = {"text": load_vehicle(path).resolved_yaml}
        elif kind == "trims":
            got = {"text": load_trims_config(path).resolved_yaml}
        elif kind == "maneuvers":
            got = {"text": load_maneuvers_config(path).resolved_yaml}
        elif kind == "families" and path.parent.name == "families":
            spec = load_spec(path)
            got = {"text": spec.resolved_yaml, "library": spec.library_yaml, "hash": spec.hash}
        else:
            got = scenario_texts(path)
        texts.update({f"{path.name}:{key}": value for key, value in got.items()})
    return texts


def import_texts(folder: Path) -> dict[str, str]:
    """The import's text of each CommonRoad file of the test data, and the hashes of the
    scenario it makes."""
    from mplib.adapters.commonroad import import_scenario
    from mplib.adapters.commonroad_batch import planning_problem_ids

    folder.mkdir()
    texts = {}
    for xml in sorted((DATA / "commonroad").rglob("*.xml")):
        for problem in planning_problem_ids(xml):
            result = import_scenario(xml, planning_problem=problem)
            name = f"{xml.stem}_{problem}"
            path = folder / f"{name}.yaml"
            path.write_text(result.text, encoding="utf-8")
            texts[f"{name}:import"] = result.text
            texts.update({f"{name}:{k}": v for k, v in scenario_texts(path).items()})
    return texts


@pytest.mark.skipif(not yaml.__with_libyaml__, reason="PyYAML without libyaml")
def test_libyaml_writes_the_text_of_the_pure_python_dumper(tmp_path, monkeypatch):
    assert config.YAML_DUMPER is yaml.CSafeDumper
    fast = shipped_texts()
    monkeypatch.setattr(config, "YAML_DUMPER", yaml.SafeDumper)
    slow = shipped_texts()
    assert len(fast) > 20 and fast.keys() == slow.keys()
    for key, text in fast.items():
        assert text == slow[key], key


@pytest.mark.skipif(not yaml.__with_libyaml__, reason="PyYAML without libyaml")
def test_libyaml_writes_the_commonroad_imports_of_the_pure_python_dumper(tmp_path,
                                                                          monkeypatch):
    pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad]")
    fast = import_texts(tmp_path / "libyaml")
    monkeypatch.setattr(config, "YAML_DUMPER", yaml.SafeDumper)
    slow = import_texts(tmp_path / "python")
    assert len(fast) >= 4 * 5 and fast.keys() == slow.keys()
    for key, text in fast.items():
        assert text == slow[key], key


def test_without_libyaml_the_pure_python_dumper_is_used():
    code = ("import yaml\ndel yaml.CSafeDumper\nimport mplib.config as c\n"
            "print(c.YAML_DUMPER.__name__, c.dump_yaml({'a': [1.5, 'é']}), end='')")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout == "SafeDumper a:\n- 1.5\n- é\n"


def whole_dumps(path: Path) -> tuple[str, str, str, str]:
    """A scenario's resolved text and planning hash as load_scenario gives them, and as
    dumped whole, one mapping each (as before config.entry_texts)."""
    loaded = load_scenario(path)
    scenario = loaded.scenario
    planning = {k: v for k, v in config.to_mapping(scenario).items()
                if k not in ("description", "sim", "library", "start", "expect", "source")}
    planning["vehicle"] = load_vehicle(loaded.vehicle_path).hash
    if scenario.target.alternatives is None:
        del planning["target"]["alternatives"]
    if not scenario.target.along_paths:
        del planning["target"]["along_paths"]
    return (loaded.resolved_yaml, loaded.planning_hash, config.dump_yaml(scenario),
            config.text_hash(config.dump_yaml(planning)))


def test_a_scenarios_texts_joined_from_its_entries_are_its_whole_dumps(tmp_path):
    """The resolved text and the planning hash are joined from one dump of each top-level
    entry (the obstacles' dumped once, not twice): the same texts as dumping each mapping
    whole, on every shipped scenario and (with commonroad-io) the test data's imports."""
    paths = sorted((data_root() / "configs").glob("**/scenarios/*.yaml"))
    try:
        import_texts(tmp_path / "imports")
        paths += sorted((tmp_path / "imports").glob("*.yaml"))
    except ImportError:
        pass
    assert len(paths) >= 9
    for path in paths:
        text, planning_hash, whole_text, whole_hash = whole_dumps(path)
        assert text == whole_text and planning_hash == whole_hash, path.name


def test_entry_texts_refuse_an_empty_mapping():
    with pytest.raises(ValueError):
        config.entry_texts({})
    assert "".join(config.entry_texts({"a": [1.5, {"b": "é"}], "c": None}).values()) == (
        config.yaml_text({"a": [1.5, {"b": "é"}], "c": None}, **config.DUMP_STYLE))
