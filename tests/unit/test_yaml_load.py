"""libyaml's parser (mplib.config._CLoader) gives the data of PyYAML's pure-Python one, and
every refusal stays the pure-Python loader's, in its words (issue 20: the import stage's
YAML parsing)."""

import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mplib import config
from mplib.errors import ConfigError
from mplib.resources import data_root
from tests.paths import DATA

needs_libyaml = pytest.mark.skipif(config._CLoader is None, reason="PyYAML without libyaml")


def same(a: object, b: object) -> bool:
    """Equal and of the same types all the way down (1 == 1.0 == True is not enough)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(same(a[k], b[k]) for k in a)  # type: ignore[index]
    if isinstance(a, list):
        return len(a) == len(b) and all(map(same, a, b))  # type: ignore[arg-type]
    if isinstance(a, float) and math.isnan(a):
        return math.isnan(b)  # type: ignore[arg-type]
    return a == b


def outcome(text: str, loader: type | None) -> tuple[str, object]:
    """What parse_yaml makes of ``text`` with ``loader`` as the libyaml loader (None: the
    pure-Python loader alone): ("data", value) or ("refused", message)."""
    saved = config._CLoader
    config._CLoader = loader
    try:
        return "data", config.parse_yaml(text, "f.yaml:")
    except ConfigError as exc:
        return "refused", str(exc)
    finally:
        config._CLoader = saved


def yaml_files() -> list[Path]:
    return sorted([*(data_root() / "configs").rglob("*.yaml"), *DATA.rglob("*.yaml")])


@needs_libyaml
@pytest.mark.parametrize("path", yaml_files(), ids=lambda p: p.name)
def test_libyaml_parses_every_shipped_config_and_test_file_as_the_pure_python_loader(path):
    text = path.read_text(encoding="utf-8")
    fast = yaml.load(text, Loader=config._CLoader)
    assert same(fast, yaml.load(text, Loader=config._Loader))
    assert same(config.parse_yaml(text, "f:"), fast)


@needs_libyaml
def test_libyaml_parses_the_commonroad_imports_as_the_pure_python_loader(tmp_path):
    pytest.importorskip("commonroad", reason="needs the extra mplib-agile[commonroad]")
    from tests.unit.test_yaml_dump import import_texts

    texts = {k: v for k, v in import_texts(tmp_path / "imports").items() if k.endswith(":import")}
    assert len(texts) >= 5
    for name, text in texts.items():
        assert same(yaml.load(text, Loader=config._CLoader),
                    yaml.load(text, Loader=config._Loader)), name


@needs_libyaml
def test_a_valid_text_is_parsed_by_libyaml_alone(monkeypatch):
    """The pure-Python loader is not run on a text libyaml accepts (the speed-up is real)."""

    class Refuses(config._Loader):
        def __init__(self, stream: str) -> None:
            raise AssertionError("the pure-Python loader ran")

    data = {"name": "x", "road": {"area": [[[1.5, -2.0], [3.0, 4.25]]] * 20}, "ok": True}
    text = config.dump_yaml(data)  # as mplib writes it (a CommonRoad import, say)
    monkeypatch.setattr(config, "_Loader", Refuses)
    assert same(config.parse_yaml(text, "f:"), data)


BAD = {
    "duplicate key": "a: 1\nb:\n  c: 2\n  c: 3\n",
    "duplicate key after a malformed one": "a:\n  b: 1\n  b: 2\nc: [1\n",
    "alias bomb": "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n"
        for i in range(5)),
    "deep nesting": "a: " + "[" * (config.MAX_DEPTH + 1) + "]" * (config.MAX_DEPTH + 1) + "\n",
    "deep through aliases": "a: &a [[[[[[[[1]]]]]]]]\n" + "".join(
        f"k{i}: &k{i} [[[[[[[[*{'a' if i == 0 else f'k{i - 1}'}]]]]]]]]\n" for i in range(8)),
    "recursive alias": "a: &a [1, *a]\n",
    "too many nodes without aliases": "a: [" + "1, " * config.MAX_NODES + "]\n",
    "unclosed flow": "vehicle: VEH\nmu: [0.5\n",
    "bad indentation": "a:\n  b: 1\n c: 2\n",
    "tab": "a:\n\tb: 1\n",
    "unknown alias": "a: *nope\n",
    "two documents": "a: 1\n---\nb: 2\n",
    "unbuildable date": "a: 2001-13-45\n",
    "unbuildable int": "a: !!int 0x\n",
    "empty int (an IndexError in PyYAML)": "a: !!int _\n",
    "empty float (an IndexError in PyYAML)": "a: [!!float '']\n",
    "empty bool (a KeyError in PyYAML)": "a: {b: !!bool ''}\n",
    "empty timestamp (an AttributeError in PyYAML)": "a: !!timestamp ''\n",
    "python tag": "a: !!python/object:os.system x\n",
    "control character": "a: b\x07c\n",
    "mapping in a plain scalar": "a: b: c\n",
    "version 2": "%YAML 2.0\n---\na: 1\n",
}


@needs_libyaml
@pytest.mark.parametrize("text", BAD.values(), ids=BAD.keys())
def test_every_refusal_is_the_pure_python_loaders(text):
    fast, slow = outcome(text, config._CLoader), outcome(text, None)
    assert slow[0] == "refused", slow
    assert fast == slow


@needs_libyaml
def test_what_only_libyaml_refuses_is_read_as_the_pure_python_loader_reads_it():
    text = "a: 1\n\ufeffb: 2\n"  # a byte order mark inside the text: part of a key
    with pytest.raises(yaml.YAMLError):
        yaml.load(text, Loader=config._CLoader)
    assert outcome(text, config._CLoader) == outcome(text, None) == (
        "data", {"a": 1, "\ufeffb": 2})


@needs_libyaml
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(["corner_drift", "lane_change_140"]), data=st.data())
def test_damaged_texts_get_the_pure_python_loaders_outcome(name, data):
    """Byte-level damage to a shipped scenario: data equal to the bit or the same refusal,
    whichever parser reads it first (libyaml accepting what PyYAML refuses would break it)."""
    text = (data_root() / "configs" / "scenarios" / f"{name}.yaml").read_text(encoding="utf-8")
    alphabet = st.sampled_from(list(" \t\n\r:-[]{},&*!|>'\"#%@`?\\.01e+~\ufeff\x85\u2028\xa0é"))
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        i = data.draw(st.integers(0, len(text) - 1), label="at")
        text = text[:i] + data.draw(st.text(alphabet, max_size=3), label="chars") + text[i + 1:]
    fast, slow = outcome(text, config._CLoader), outcome(text, None)
    assert fast[0] == slow[0] and (same(fast[1], slow[1]) if fast[0] == "data"
                                   else fast[1] == slow[1]), (fast, slow)


def test_without_libyaml_the_pure_python_loader_reads_and_refuses():
    code = ("import sys\nsys.modules['yaml._yaml'] = None\nimport mplib.config as c\n"
            "print(c._CLoader, c.parse_yaml('a: [1.5, x]', 'f:'))\n"
            "try:\n    c.parse_yaml('a: 1\\na: 2\\n', 'f:')\n"
            "except c.ConfigError as e:\n    print(e, end='')")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout == ("None {'a': [1.5, 'x']}\n"
                           "f: refused YAML: duplicate key 'a' at line 2")


@pytest.mark.parametrize("loader", [config._CLoader, None], ids=["libyaml", "python"])
def test_nodes_are_counted_as_the_alias_walk_counts_them(loader):
    """Without aliases the nodes are counted as composed (no second walk of the tree): the
    root, the key, the list and its items make MAX_NODES at most, one more is refused."""
    fits = "a: [" + "1, " * (config.MAX_NODES - 3) + "]\n"
    assert outcome(fits, loader)[0] == "data"
    assert outcome(fits.replace("[", "[1, ", 1), loader) == (
        "refused", f"f.yaml: refused YAML: expands to more than {config.MAX_NODES} nodes "
        "(through aliases)")


@pytest.mark.parametrize(("text", "what"), [
    ("a: !!int _\n", "!!int '_'"), ("a: [!!float '']\n", "!!float ''"),
    ("a: {b: !!bool ''}\n", "!!bool ''"), ("a: !!timestamp ''\n", "!!timestamp ''")])
def test_a_tagged_scalar_pyyaml_fails_on_is_one_line_not_a_traceback(text, what):
    """PyYAML's constructor fails on these with an IndexError, KeyError or AttributeError,
    which came through parse_yaml as a traceback."""
    assert outcome(text, config._CLoader) == outcome(text, None) == (
        "refused", f"f.yaml: malformed YAML: a value cannot be read ({what})")
