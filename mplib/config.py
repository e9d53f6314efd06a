"""Typed, validated configuration loading (YAML -> frozen dataclasses).

Every config class is a frozen dataclass whose fields carry their type; bounds are
given in the field metadata (``ge``, ``gt``, ``le``, ``lt``, ``choices``). A bad
file fails at load with one line naming the file, the key and what was expected.
"""

from __future__ import annotations

import dataclasses
import hashlib
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin, get_type_hints

import yaml

from mplib.errors import ConfigError

T = TypeVar("T")


def bounded(default: Any = dataclasses.MISSING, *, doc: str = "", **limits: Any) -> Any:
    """A dataclass field with documented bounds.

    Parameters
    ----------
    default : Any
        Default value; omit for a required field.
    doc : str
        One-line description with the unit, shown in error messages.
    **limits
        Any of ``ge``, ``gt``, ``le``, ``lt`` (numeric bounds).
    """
    meta = {"doc": doc, **limits}
    if isinstance(default, list | dict):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _describe(tp: Any) -> str:
    origin = get_origin(tp)
    if origin is Literal:
        return " or ".join(repr(a) for a in get_args(tp))
    if origin in (list, tuple):
        args = get_args(tp)
        return f"a list of {_describe(args[0])}" if args else "a list"
    if origin in (types.UnionType, typing.Union):
        return " or ".join(_describe(a) for a in get_args(tp))
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    if tp is type(None):
        return "null"
    return getattr(tp, "__name__", str(tp))


def _convert(value: Any, tp: Any, where: str) -> Any:
    origin = get_origin(tp)
    if origin in (types.UnionType, typing.Union):
        options = [a for a in get_args(tp) if a is not type(None)]
        if value is None and len(options) < len(get_args(tp)):
            return None
        if len(options) == 1:  # Optional[X]: report X's own, more precise error
            return _convert(value, options[0], where)
        for arg in options:
            try:
                return _convert(value, arg, where)
            except ConfigError:
                continue
        raise ConfigError(f"{where}: expected {_describe(tp)}, found {value!r}")
    if tp is type(None):
        if value is None:
            return None
        raise ConfigError(f"{where}: expected null, found {value!r}")
    if origin is Literal:
        if value in get_args(tp):
            return value
        raise ConfigError(f"{where}: expected {_describe(tp)}, found {value!r}")
    if origin in (list, tuple):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where}: expected {_describe(tp)}, found {value!r}")
        (item_tp, *_rest) = get_args(tp) or (Any,)
        items = [_convert(v, item_tp, f"{where}[{i}]") for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a mapping, found {value!r}")
        _, val_tp = get_args(tp)
        return {str(k): _convert(v, val_tp, f"{where}.{k}") for k, v in value.items()}
    if dataclasses.is_dataclass(tp):
        return from_mapping(tp, value, where)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where}: expected a number, found {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, found {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, found {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, found {value!r}")
        return value
    if tp is Any:
        return value
    raise TypeError(f"unsupported config type {tp!r}")  # a programming error, not user input


def _check_bounds(value: Any, meta: typing.Mapping[str, Any], where: str) -> None:
    if not isinstance(value, int | float) or isinstance(value, bool):
        return
    doc = f" ({meta['doc']})" if meta.get("doc") else ""
    checks = {
        "gt": (lambda v, b: v > b, ">"),
        "ge": (lambda v, b: v >= b, ">="),
        "lt": (lambda v, b: v < b, "<"),
        "le": (lambda v, b: v <= b, "<="),
    }
    for key, (ok, sym) in checks.items():
        if key in meta and not ok(value, meta[key]):
            raise ConfigError(f"{where}: expected a value {sym} {meta[key]}{doc}, found {value!r}")


def _at(where: str, message: str) -> str:
    """``where`` and ``message`` joined by one colon (``where`` may already end in one)."""
    return f"{where} {message}" if where.endswith(":") else f"{where}: {message}"


def from_mapping(cls: type[T], data: Any, where: str) -> T:
    """Build the dataclass ``cls`` from a mapping, rejecting unknown keys.

    Parameters
    ----------
    cls : type
        A dataclass type.
    data : Any
        The parsed YAML value (must be a mapping).
    where : str
        Location prefix for error messages, e.g. ``"configs/vehicles/car.yaml: tire"``.

    Raises
    ------
    ConfigError
        On an unknown or missing key, a wrong type, or a value out of bounds.
    """
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(_at(where, f"expected a mapping, found {data!r}"))
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(
            _at(where, f"unknown key {unknown[0]!r} (expected one of: {', '.join(fields)})")
        )
    kwargs = {}
    for name, field in fields.items():
        key_where = f"{where}.{name}" if not where.endswith(":") else f"{where} {name}"
        if name not in data:
            no_default = (
                field.default is dataclasses.MISSING
                and field.default_factory is dataclasses.MISSING
            )
            if no_default:
                raise ConfigError(f"{key_where}: missing required key")
            continue
        value = _convert(data[name], hints[name], key_where)
        _check_bounds(value, field.metadata, key_where)
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except ValueError as exc:  # __post_init__ cross-field checks
        raise ConfigError(_at(where, str(exc))) from None


def check_unique_names(items: list[Any], what: str) -> None:
    """Raise ValueError on an empty list or a repeated ``.name`` (for ``__post_init__``)."""
    if not items:
        raise ValueError(f"{what}s: expected at least one {what}")
    names = [item.name for item in items]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"{what}s: duplicate {what} name {dup[0]!r}")


def read_yaml(path: str | Path) -> tuple[Any, str]:
    """Read a YAML file, returning ``(data, text)``.

    Raises
    ------
    ConfigError
        If the file is missing, unreadable or not valid YAML.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ConfigError(f"{path}: malformed YAML{line}: {problem}") from None
    return data, text


def to_mapping(obj: Any) -> Any:
    """Inverse of :func:`from_mapping`: a dataclass tree as plain YAML-able data."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_mapping(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, list | tuple):
        return [to_mapping(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_mapping(v) for k, v in obj.items()}
    return obj


def dump_yaml(obj: Any) -> str:
    """The resolved config (all defaults filled in) as YAML text, keys in field order."""
    return yaml.safe_dump(to_mapping(obj), sort_keys=False, allow_unicode=True)


def text_hash(text: str) -> str:
    """Hex sha256 of a resolved config's YAML text."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
