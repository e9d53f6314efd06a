"""Typed, validated configuration loading (YAML -> frozen dataclasses).

Every config class is a frozen dataclass whose fields carry their type; bounds are given in
the field metadata by :func:`bounded` (``ge``, ``gt``, ``le``, ``lt``, ``pattern``,
``allow_inf_nan``). :func:`from_mapping` validates with pydantic: each dataclass becomes a
strict ``TypedDict`` (no ``"1"`` -> 1, no bool as a number, no unknown key, every float
finite unless the field says ``allow_inf_nan=True``), and the dataclass is then built, so its
``__post_init__`` cross-field checks run too. Every error of a file is collected and reported
on one line that names the file and each key. pydantic is imported on the first validation
only: importing this module stays cheap.

:func:`read_yaml` refuses what is not a small UTF-8 YAML text: fifos and devices (without
blocking on them), binary files, files over
:data:`MAX_BYTES`, duplicate keys, alias expansion beyond :data:`MAX_NODES` nodes and nesting
deeper than :data:`MAX_DEPTH`.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import types
import typing
from pathlib import Path
from typing import (
    Any,
    Literal,
    NotRequired,
    Required,
    TypeVar,
    get_args,
    get_origin,
    get_type_hints,
)

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import Resolver
from yaml.scanner import Scanner

try:
    from yaml._yaml import CParser
except ImportError:  # PyYAML built without libyaml: the pure-Python loader alone
    CParser = None

from mplib.errors import ConfigError, clip, short_repr
from mplib.files import read_small_file
from mplib.resources import NAME

T = TypeVar("T")

NAME_PATTERN = f"^{NAME.pattern}$"
"""``bounded(pattern=NAME_PATTERN)``: a name of letters, digits, ``_`` and ``-`` (it becomes an
HDF5 group name or a file name, so no ``/``, ``.`` or space)."""

MAX_BYTES = 1 << 20
"""Largest config file read [bytes] (1 MiB; the shipped ones are below 10 KiB)."""

MAX_NODES = 100_000
"""Most YAML nodes in a file, counting each alias as the whole subtree it repeats."""

MAX_DEPTH = 64
"""Deepest nesting of YAML lists and mappings (aliases included)."""

MAX_LISTED = 10
"""Most errors listed in one message (the count gives the rest)."""

_ITEM_LIMIT = 200  # characters of one error in a message

_LIMITS = ("ge", "gt", "le", "lt", "pattern", "allow_inf_nan")


def bounded(default: Any = dataclasses.MISSING, *, doc: str = "", **limits: Any) -> Any:
    """A dataclass field with documented bounds.

    Parameters
    ----------
    default : Any
        Default value; omit for a required field.
    doc : str
        One-line description with the unit, shown in error messages and the JSON Schema.
    **limits
        Any of ``ge``, ``gt``, ``le``, ``lt`` (numeric bounds), ``pattern`` (a regular
        expression a string must match, e.g. :data:`NAME_PATTERN`) and ``allow_inf_nan``
        (``True`` to accept ``.inf`` and ``.nan``; document why in ``doc``). On a list
        field the limits hold for each item.
    """
    unknown = sorted(set(limits) - set(_LIMITS))
    if unknown:
        raise TypeError(f"bounded(): unknown limit {unknown[0]!r}")  # a programming error
    meta = {"doc": doc, **limits}
    if isinstance(default, list | dict):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


# --- validation ---------------------------------------------------------------------------------


def from_mapping(cls: type[T], data: Any, where: str, *, also: list[str] | None = None) -> T:
    """Build the dataclass ``cls`` from a mapping, rejecting unknown keys.

    Parameters
    ----------
    cls : type
        A dataclass type.
    data : Any
        The parsed YAML value (must be a mapping; ``None`` is an empty one).
    where : str
        Location prefix for error messages, e.g. ``"configs/vehicles/car.yaml:"``.
    also : list of str, optional
        Problems the caller found in ``data`` itself (``"key: problem"``), reported with the
        others.

    Raises
    ------
    ConfigError
        On unknown or missing keys, wrong types, values out of bounds or not finite, failed
        ``__post_init__`` checks and ``also``: all of them, in one line.
    """
    from pydantic import ValidationError

    target: type = cls
    try:
        result = _adapter(target).validate_python({} if data is None else data)
    except ValidationError as exc:
        items = [_error_text(cls, e) for e in exc.errors(include_url=False)]
        raise ConfigError(_report([*items, *(also or [])], where)) from None
    if also:
        raise ConfigError(_report(also, where))
    return result


def json_schema(cls: type) -> dict[str, Any]:
    """The JSON Schema of config dataclass ``cls`` (for editors: completion and checks)."""
    schema = _adapter(cls).json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    return schema


@functools.cache
def _adapter(cls: type) -> Any:
    from pydantic import TypeAdapter

    return TypeAdapter(_pydantic_type(cls))


def _pydantic_type(tp: Any, limits: typing.Mapping[str, Any] | None = None) -> Any:
    """The pydantic type validating values of the annotation ``tp`` (bounds on its scalars).

    The types are built at run time, which a type checker cannot follow (hence the ignores).
    """
    from pydantic import AfterValidator, Field

    origin, args = get_origin(tp), get_args(tp)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return typing.Annotated[_typed_dict(tp), AfterValidator(lambda kw: tp(**kw))]
    if origin in (types.UnionType, typing.Union):
        members = tuple(_pydantic_type(a, limits) for a in args)
        return typing.Union[members]  # noqa: UP007
    if origin is list:  # bounds apply to each item
        return list[_pydantic_type(args[0], limits)] if args else list  # type: ignore[misc]
    if origin is tuple:  # YAML has lists only
        item = _pydantic_type(args[0]) if args else Any
        return typing.Annotated[list[item], AfterValidator(tuple)]  # type: ignore[valid-type]
    if origin is dict:
        return dict[_pydantic_type(args[0]), _pydantic_type(args[1])] if args else dict  # type: ignore[misc]
    constraints = {k: v for k, v in (limits or {}).items() if k in _LIMITS}
    if constraints and tp is not type(None):
        return typing.Annotated[tp, Field(**constraints)]
    return tp


@functools.cache
def _typed_dict(cls: type) -> Any:
    """A strict TypedDict with the fields of dataclass ``cls`` (validated input -> kwargs)."""
    from pydantic import ConfigDict, Field
    from typing_extensions import TypedDict  # pydantic needs it before Python 3.12

    hints = get_type_hints(cls)
    members: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        info: dict[str, Any] = {"description": f.metadata.get("doc") or None}
        default = _default(f)
        if default is not dataclasses.MISSING:
            info["json_schema_extra"] = {"default": default}
        annotated = typing.Annotated[  # type: ignore[valid-type]
            _pydantic_type(hints[f.name], f.metadata), Field(**info)]
        required = default is dataclasses.MISSING
        members[f.name] = Required[annotated] if required else NotRequired[annotated]
    td = TypedDict(cls.__name__, members)  # type: ignore[misc]
    td.__doc__ = cls.__doc__
    td.__pydantic_config__ = ConfigDict(  # type: ignore[attr-defined]
        extra="forbid", strict=True, allow_inf_nan=False)
    return td


def _default(f: dataclasses.Field) -> Any:
    """The YAML form of a field's default, or MISSING for a required field."""
    if f.default is not dataclasses.MISSING:
        return to_mapping(f.default)
    if f.default_factory is not dataclasses.MISSING:
        return to_mapping(f.default_factory())
    return dataclasses.MISSING


def _report(problems: list[str], where: str) -> str:
    """One line: ``where`` then every ``key: problem`` (each once: unions repeat a key)."""
    items = list(dict.fromkeys(clip(p, _ITEM_LIMIT) for p in problems))
    if len(items) == 1:
        return _at(where, items[0])
    listed = "; ".join(items[:MAX_LISTED])
    more = f"; and {len(items) - MAX_LISTED} more" if len(items) > MAX_LISTED else ""
    return _at(where, f"{len(items)} errors: {listed}{more}")


def _error_text(cls: type, error: typing.Mapping[str, Any]) -> str:
    """``key.path: problem`` for one pydantic error."""
    kind, loc = error["type"], tuple(error["loc"])
    if kind in ("extra_forbidden", "invalid_key") and loc:
        parent, _, path = _locate(cls, loc[:-1])
        known = [f.name for f in dataclasses.fields(parent)] if dataclasses.is_dataclass(
            parent) else []
        expected = f" (expected one of: {', '.join(known)})" if known else ""
        return _at(path, f"unknown key {short_repr(loc[-1])}{expected}")
    tp, meta, path = _locate(cls, loc)
    return _at(path, _problem(kind, error, tp, meta))


_BOUNDS = {"greater_than": ("gt", ">"), "greater_than_equal": ("ge", ">="),
           "less_than": ("lt", "<"), "less_than_equal": ("le", "<=")}


def _problem(kind: str, error: typing.Mapping[str, Any], tp: Any,
             meta: typing.Mapping[str, Any]) -> str:
    """What is wrong, for one pydantic error of type ``kind`` on a value of type ``tp``."""
    found = short_repr(error.get("input"))
    doc = f" ({meta['doc']})" if meta.get("doc") else ""
    if kind == "missing":
        return "missing required key"
    if kind == "value_error":  # a __post_init__ check
        return str(error["ctx"]["error"])
    if kind in _BOUNDS:
        key, sym = _BOUNDS[kind]
        return f"expected a value {sym} {error['ctx'][key]}{doc}, found {found}"
    if kind == "finite_number":
        return f"expected a finite number{doc}, found {found}"
    if kind == "string_pattern_mismatch":
        pattern = error["ctx"]["pattern"]
        what = ("a name of letters, digits, '_' and '-'" if pattern == NAME_PATTERN
                else f"text matching {pattern}")
        return f"expected {what}{doc}, found {found}"
    if tp is not None:
        return f"expected {_describe(tp)}, found {found}"
    return f"{error['msg']}, found {found}"


def _locate(cls: type, loc: tuple[Any, ...]) -> tuple[Any, typing.Mapping[str, Any], str]:
    """Follow a pydantic error location through the annotations of ``cls``.

    Returns the annotation at ``loc`` (None if it leaves them), the field metadata of the
    last field on the way and the location as text (``obstacles[0].radius``).
    """
    tp: Any = cls
    meta: typing.Mapping[str, Any] = {}
    text = ""
    for item in loc:
        tp = _non_null(tp)
        origin = get_origin(tp)
        if dataclasses.is_dataclass(tp) and item in {f.name for f in dataclasses.fields(tp)}:
            meta = next(f.metadata for f in dataclasses.fields(tp) if f.name == item)
            tp = get_type_hints(tp)[item]
            text = f"{text}.{item}" if text else str(item)
        elif origin in (list, tuple) and isinstance(item, int):  # the field's bounds hold
            tp, text = (get_args(tp) or (None,))[0], f"{text}[{item}]"
        elif origin is dict and item == "[key]":
            tp, meta, text = str, {}, f"{text} (a key)"
        elif origin is dict:
            tp, meta, text = get_args(tp)[1] if get_args(tp) else None, {}, f"{text}.{item}"
        elif origin in (types.UnionType, typing.Union):
            continue  # pydantic names the union member tried; the key stays the same
        else:
            tp, text = None, f"{text}.{item}" if text else str(item)
    return _non_null(tp), meta, text


def _non_null(tp: Any) -> Any:
    """``X`` for ``X | None``, else ``tp``."""
    if get_origin(tp) in (types.UnionType, typing.Union):
        options = [a for a in get_args(tp) if a is not type(None)]
        if len(options) == 1:
            return options[0]
    return tp


_SCALARS = {float: "a number", int: "an integer", bool: "true or false", str: "a string",
            type(None): "null"}


def _describe(tp: Any) -> str:
    """What a value of annotation ``tp`` looks like in YAML, for messages."""
    origin = get_origin(tp)
    if origin is Literal:
        return " or ".join(repr(a) for a in get_args(tp))
    if origin in (list, tuple):
        args = get_args(tp)
        return f"a list of {_plural(args[0])}" if args else "a list"
    if origin in (types.UnionType, typing.Union):
        return " or ".join(_describe(a) for a in get_args(tp))
    if dataclasses.is_dataclass(tp) or origin is dict:
        return "a mapping"
    return _SCALARS.get(tp, getattr(tp, "__name__", str(tp)))


def _plural(tp: Any) -> str:
    """``_describe`` for several: "numbers", "lists of numbers", "'a' or 'b'"."""
    text = _describe(tp)
    if text.startswith(("a ", "an ")):
        head, _, rest = text.partition(" ")[2].partition(" ")
        return f"{head}s {rest}".rstrip() if rest else f"{head}s"
    return text


def _at(where: str, message: str) -> str:
    """``where`` and ``message`` joined by one colon (``where`` may already end in one)."""
    if not where:
        return message
    return f"{where} {message}" if where.endswith(":") else f"{where}: {message}"


def check_unique_names(items: list[Any], what: str) -> None:
    """Raise ValueError on an empty list or a repeated ``.name`` (for ``__post_init__``)."""
    if not items:
        raise ValueError(f"{what}s: expected at least one {what}")
    names = [item.name for item in items]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"{what}s: duplicate {what} name {dup[0]!r}")


def check_length(values: list[Any], n: int, key: str, what: str) -> None:
    """Raise ValueError unless ``values`` has ``n`` items (``what`` says what they are)."""
    if len(values) != n:
        raise ValueError(f"{key}: expected {what}, found {values!r}")


def check_interval(values: list[float], key: str) -> None:
    """Raise ValueError unless ``values`` is an interval [lo, hi] with lo < hi."""
    check_length(values, 2, key, "an interval [lo, hi]")
    if not values[0] < values[1]:
        raise ValueError(f"{key}: expected lo < hi, found {values!r}")


# --- YAML ---------------------------------------------------------------------------------------


class _LimitError(yaml.YAMLError):
    """A YAML text beyond what a config may hold (one line, without a parser mark)."""


class _Limits(Composer):
    """PyYAML's composer refusing duplicate keys, deep nesting and alias bombs, on the events
    of either parser (:class:`_Loader`, :class:`_CLoader`)."""

    def __init__(self) -> None:
        super().__init__()
        self._depth = 0
        self._nodes = 0
        self._aliases = False

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        if self._depth > MAX_DEPTH:
            line = self.peek_event().start_mark.line + 1
            raise _LimitError(f"nested deeper than {MAX_DEPTH} levels at line {line}")
        self._nodes += 1
        self._aliases = self._aliases or self.check_event(yaml.AliasEvent)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_mapping_node(self, anchor: Any) -> Any:
        node = super().compose_mapping_node(anchor)
        seen: set[tuple[str, str]] = set()
        for key, _ in node.value:
            if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                if (key.tag, key.value) in seen:
                    raise _LimitError(f"duplicate key {short_repr(key.value)} at line "
                                      f"{key.start_mark.line + 1}")
                seen.add((key.tag, key.value))
        return node

    def compose_document(self) -> Any:
        node = super().compose_document()
        # without aliases the tree is as composed: its nodes counted, its depth checked
        nodes, depth = _expanded_size(node, {}, set()) if self._aliases else (self._nodes, 0)
        if nodes > MAX_NODES:
            raise _LimitError(f"expands to more than {MAX_NODES} nodes (through aliases)")
        if depth > MAX_DEPTH:
            raise _LimitError(f"nested deeper than {MAX_DEPTH} levels (through aliases)")
        return node


class _Constructor(SafeConstructor):
    """PyYAML's safe constructor, whose failures on a tagged scalar it cannot build
    (``!!int _``, ``!!float ""``, ``!!bool ""``, ``!!timestamp ""``: an IndexError, KeyError
    or AttributeError inside PyYAML) are a ValueError naming the tag and the text."""

    def construct_object(self, node: Any, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except (LookupError, AttributeError, TypeError):
            tag = str(node.tag).replace("tag:yaml.org,2002:", "!!")
            raise ValueError(f"{tag} {short_repr(node.value)}") from None


class _Loader(Reader, Scanner, Parser, _Limits, _Constructor, Resolver):
    """PyYAML's pure-Python safe loader with the limits of :class:`_Limits`: the reference,
    whose words every refusal is given in (:func:`parse_yaml`)."""

    def __init__(self, stream: str) -> None:
        Reader.__init__(self, stream)
        Scanner.__init__(self)
        Parser.__init__(self)
        _Limits.__init__(self)
        _Constructor.__init__(self)
        Resolver.__init__(self)


def _expanded_size(node: yaml.Node, memo: dict[int, tuple[int, int]], open_: set[int]
                   ) -> tuple[int, int]:
    """(nodes, depth) of ``node`` with every alias expanded; a node seen twice costs its size
    twice but is counted once (``memo``), so an alias bomb is measured without expanding it."""
    key = id(node)
    if key in memo:
        return memo[key]
    if key in open_:
        raise _LimitError("an alias refers to a node that contains it (a recursive structure)")
    open_.add(key)
    if isinstance(node, yaml.SequenceNode):
        children = node.value
    elif isinstance(node, yaml.MappingNode):
        children = [n for pair in node.value for n in pair]
    else:
        children = []
    nodes, depth = 1, 0
    for child in children:
        n, d = _expanded_size(child, memo, open_)
        nodes, depth = nodes + n, max(depth, d)
        if nodes > MAX_NODES:
            break
    open_.discard(key)
    memo[key] = (nodes, depth + 1)
    return memo[key]


_CLoader: type | None = None
"""The loader of :class:`_Loader` with libyaml's scanner and parser (C) in place of PyYAML's
pure-Python ones: the same composer, limits, constructor and resolver on the same events, at
about a fifth of the CPU on a CommonRoad import's YAML; None where PyYAML lacks libyaml."""

if CParser is not None:
    class _LibyamlLoader(_Limits, CParser, _Constructor, Resolver):
        """:data:`_CLoader`."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            _Limits.__init__(self)
            _Constructor.__init__(self)
            Resolver.__init__(self)

    _CLoader = _LibyamlLoader


def parse_yaml(text: str, where: str) -> Any:
    """Parse a YAML text (with the limits of :func:`read_yaml`).

    Raises
    ------
    ConfigError
        If ``text`` is not valid YAML or beyond a limit; the message starts with ``where``.
    """
    try:
        return _load(text)
    except _LimitError as exc:
        raise ConfigError(_at(where, f"refused YAML: {exc}")) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ConfigError(_at(where, clip(f"malformed YAML{line}: {problem}", _ITEM_LIMIT))
                          ) from None
    except (ValueError, OverflowError) as exc:  # a scalar PyYAML cannot build: 2001-13-45
        raise ConfigError(_at(where, clip(f"malformed YAML: a value cannot be read ({exc})",
                                          _ITEM_LIMIT))) from None


_PYTHON_ONLY = "\t?|>\ufeff!&*%@`\\"
"""Characters of the YAML syntax libyaml is not held to here: a text holding any is read by
the pure-Python loader alone. libyaml accepts texts PyYAML refuses with a tab, with ``?``
inside a flow collection's plain scalar, with ``>#`` or ``|#`` (a block scalar's header and a
comment without a space) and with a byte order mark inside the text; the rest (tags,
anchors, aliases, directives, reserved indicators, escapes) are rare in a config and absent
from the YAML mplib writes, where the two are held equal (tests/unit/test_yaml_load.py:
the shipped configs, the CommonRoad imports, and damaged texts)."""


def _load(text: str) -> Any:
    """The data of a YAML text, parsed by libyaml where PyYAML has it (:data:`_CLoader`) and
    the text holds none of :data:`_PYTHON_ONLY`. Whatever libyaml refuses, or fails on, is
    parsed again by the pure-Python :class:`_Loader`, so every refusal is the pure-Python
    loader's, in its words (libyaml's messages and marks differ)."""
    if _CLoader is not None and not any(c in text for c in _PYTHON_ONLY):
        try:
            return yaml.load(text, Loader=_CLoader)
        except (yaml.YAMLError, ValueError, OverflowError):
            pass
    return yaml.load(text, Loader=_Loader)


def read_yaml(path: str | Path) -> tuple[Any, str]:
    """Read a YAML file, returning ``(data, text)``.

    Raises
    ------
    ConfigError
        If the file is missing, unreadable or not a regular file (a fifo, a device),
        larger than :data:`MAX_BYTES`, binary, not UTF-8, or not valid YAML within the
        limits (duplicate keys, aliases, nesting).
    """
    path = Path(path)
    raw = read_small_file(path, MAX_BYTES, what="a YAML file", kind="a config file",
                          error=ConfigError)
    if b"\0" in raw:
        hint = " (an HDF5 file: a library?)" if raw.startswith(b"\x89HDF") else ""
        raise ConfigError(f"{path}: not a YAML text file: binary content{hint}")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text: byte 0x{raw[exc.start]:02x} at offset "
                          f"{exc.start}") from None
    return parse_yaml(text, f"{path}:"), text


def to_mapping(obj: Any) -> Any:
    """Inverse of :func:`from_mapping`: a dataclass tree as plain YAML-able data."""
    if dataclasses.is_dataclass(obj):
        # A field marked ``omit_if_none`` (an option added later) is left out while unset,
        # so the resolved text, its hash and the libraries made from it stay as they were.
        return {f.name: to_mapping(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not (f.metadata.get("omit_if_none") and getattr(obj, f.name) is None)}
    if isinstance(obj, list | tuple):
        return [to_mapping(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_mapping(v) for k, v in obj.items()}
    return obj


YAML_DUMPER: type = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
"""The dumper of every YAML text mplib writes or hashes: libyaml's emitter (``CSafeDumper``)
where PyYAML was built with it, else the pure-Python ``SafeDumper``. Both use the same
representer (the scalars' text); the emitters give the same text for every shipped config
and CommonRoad import (tests/unit/test_yaml_dump.py, bench/bench_yaml_dump.py), so the
hashes taken over it do not depend on which one is installed; libyaml's takes about a third
of the CPU."""

DUMP_STYLE: dict[str, Any] = {"sort_keys": False, "allow_unicode": True}
"""The style of a resolved config's text: keys in field order, UTF-8 as it is."""


def yaml_text(data: Any, **style: Any) -> str:
    """``yaml.safe_dump(data, **style)``, emitted by :data:`YAML_DUMPER`."""
    return yaml.dump(data, Dumper=YAML_DUMPER, **style)


def dump_yaml(obj: Any) -> str:
    """The resolved config (all defaults filled in) as YAML text, keys in field order."""
    return yaml_text(to_mapping(obj), **DUMP_STYLE)


def entry_texts(data: dict[str, Any]) -> dict[str, str]:
    """The text of each top-level entry of the mapping ``data`` as ``data``'s own resolved
    text (:data:`DUMP_STYLE`) holds it: ``"".join(entry_texts(data).values()) ==
    yaml_text(data, **DUMP_STYLE)``. A block mapping's entries are emitted one after the other
    from column 0, and a :func:`to_mapping` tree shares no list or mapping an anchor could
    name across two entries; so the text of a mapping with some of these entries left out
    or replaced is joined from them, without emitting the others again (a scenario's
    planning text, :func:`mplib.scenario.load.scenario_from_mapping`)."""
    if not data:
        raise ValueError("entry_texts: an empty mapping has no entries")  # a programming error
    return {key: yaml_text({key: value}, **DUMP_STYLE) for key, value in data.items()}


def text_hash(text: str) -> str:
    """Hex sha256 of a resolved config's YAML text."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
