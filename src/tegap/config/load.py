"""YAML → `Case`: strict, typed, with messages that name the file, the key path, the value and what is
allowed (and the nearest key on a typo). `--set key.path=value` overrides go through the same checks."""

from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, Union

import yaml

from tegap.config import case_checks, checks, solver_rules
from tegap.config import raw as raw_rules
from tegap.config.overrides import apply_override, parse_override
from tegap.config.schema import YAML_NAMES, Case, DensityLaw, Profile, Sweep, is_finite_number
from tegap.errors import CaseError, nearest

_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def yaml_name(cls: type, name: str) -> str:
    return YAML_NAMES.get((cls, name), name)


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else str(key)


def _describe(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        return " or ".join(_describe(a) for a in typing.get_args(tp) if a is not type(None))
    if origin is tuple:
        return "a list"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return {
        float: "a finite number",
        int: "an integer",
        bool: "true or false",
        str: "a string",
    }.get(tp, str(tp))


def _range_text(meta: typing.Mapping[str, Any], kind: str = "a finite number") -> str | None:
    parts = []
    for key, sym in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤")):
        if meta.get(key) is not None:
            parts.append(f"{sym} {meta[key]:g}")
    return f"{kind} " + " and ".join(parts) if parts else None


def _number(value: Any, path: str, meta: typing.Mapping[str, Any], integer: bool = False) -> Any:
    if isinstance(value, str):  # YAML 1.1 reads "1e-6" as a string: accept numeric strings
        try:
            value = float(value)
        except ValueError:
            pass
    kind = "an integer" if integer else "a finite number"
    if not is_finite_number(value):
        raise CaseError(
            f"must be {kind}",
            path=path,
            value=value,
            has_value=True,
            allowed=_range_text(meta, "a whole number" if integer else kind) or kind,  # QA 16
        )
    if integer:
        if float(value) != int(value):
            raise CaseError(
                "must be an integer",
                path=path,
                value=value,
                has_value=True,
                allowed=_range_text(meta, "a whole number") or "a whole number",
            )
        value = int(value)
    else:
        value = float(value)
    for key, ok in (
        ("gt", lambda b: value > b),
        ("ge", lambda b: value >= b),
        ("lt", lambda b: value < b),
        ("le", lambda b: value <= b),
    ):
        bound = meta.get(key)
        if bound is not None and not ok(bound):
            raise CaseError(
                "out of range", path=path, value=value, has_value=True, allowed=_range_text(meta)
            )
    return value


def convert(tp: Any, value: Any, path: str, meta: typing.Mapping[str, Any] | None = None) -> Any:
    """Convert a raw YAML value to the annotated type `tp`, checking range/choices in `meta`."""
    meta = meta or {}
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            if type(None) in typing.get_args(tp):
                return None
            raise CaseError("must not be empty", path=path, allowed=_describe(tp))
        if len(args) == 1:
            return convert(args[0], value, path, meta)
        # float | Profile: a number or a mapping
        if isinstance(value, dict):
            dc = [a for a in args if dataclasses.is_dataclass(a)]
            return build(dc[0], value, path)
        try:
            return convert(float, value, path, meta)
        except CaseError as exc:  # say the mapping is allowed too (QA 16: initial.eps_e)
            dc = [a.__name__ for a in args if dataclasses.is_dataclass(a)]
            if not dc:
                raise
            allowed = f"{exc.allowed}, or a {dc[0].lower()} mapping"
            raise CaseError(
                exc.reason, path=path, value=value, has_value=True, allowed=allowed
            ) from None
    if tp is float:
        return _number(value, path, meta)
    if tp is int:
        return _number(value, path, meta, integer=True)
    if tp is bool:
        if not isinstance(value, bool):
            raise CaseError(
                "must be true or false",
                path=path,
                value=value,
                has_value=True,
                allowed="true | false",
            )
        return value
    if tp is str:
        if not isinstance(value, str):
            choices = meta.get("choices")
            raise CaseError(
                "must be a string",
                path=path,
                value=value,
                has_value=True,
                allowed=" | ".join(choices) if choices else "a string",
            )
        choices = meta.get("choices")
        if choices and value not in choices:
            raise CaseError(
                "unknown choice",
                path=path,
                value=value,
                has_value=True,
                allowed=" | ".join(choices),
                suggestion=nearest(value, choices),
            )
        return value
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise CaseError(
                "must be a list", path=path, value=value, has_value=True, allowed=_describe(tp)
            )
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(convert(args[0], v, f"{path}[{i}]", meta) for i, v in enumerate(value))
        if len(value) != len(args):
            raise CaseError(
                f"must be a list of {len(args)} items", path=path, value=value, has_value=True
            )
        return tuple(
            convert(a, v, f"{path}[{i}]", meta) for i, (a, v) in enumerate(zip(args, value))
        )
    if dataclasses.is_dataclass(tp):
        return build(tp, value, path)
    if tp is Any:
        return value
    raise TypeError(f"unsupported annotation {tp!r} at {path}")  # a schema bug, not user input


def _preprocess(cls: type, raw: dict, path: str) -> dict:
    raw = dict(raw)
    if cls is Profile and raw.get("type") == "table" and isinstance(raw.get("value"), list):
        raw["values"] = raw.pop("value")
    return raw


def _build_density_table(value: Any, path: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, dict) or not value:
        raise CaseError("must be a mapping {rho2: value}", path=path, value=value, has_value=True)
    pairs = []
    for k, v in value.items():
        rho = _number(k, f"{path}.{k}", {})
        pairs.append((rho, _number(v, f"{path}.{k}", {"gt": 0})))
    return tuple(sorted(pairs))


def _build_sweep(raw: Any, path: str) -> Sweep:
    if not isinstance(raw, dict) or not raw:
        raise CaseError(
            "must be a mapping {key.path: [values...]}", path=path, value=raw, has_value=True
        )
    raw = dict(raw)
    zipped = raw.pop("zip", False)
    if not isinstance(zipped, bool):
        raise CaseError(
            "must be true or false", path=_join(path, "zip"), value=zipped, has_value=True
        )
    params = []
    for key, values in raw.items():
        if not isinstance(values, list) or not values:
            raise CaseError(
                "must be a non-empty list of values",
                path=_join(path, str(key)),
                value=values,
                has_value=True,
            )
        params.append((str(key), tuple(values)))
    if zipped and len({len(v) for _, v in params}) > 1:
        raise CaseError("zip needs lists of equal length", path=path)
    return Sweep(params=tuple(params), zip=zipped)


def _dataclasses_in(tp: Any) -> list[type]:
    """The dataclasses a field's type hint names (through Optional, unions and tuples)."""
    if dataclasses.is_dataclass(tp):
        return [tp]
    return [c for arg in typing.get_args(tp) for c in _dataclasses_in(arg)]


def _nested_home(cls: type, key: str, depth: int = 2) -> str | None:
    """The key path below `cls` (at most `depth` sections down) where `key` is a valid key, if one is:
    a key written at the wrong level gets its right place suggested, not the nearest spelling here."""
    if depth == 0 or not dataclasses.is_dataclass(cls):
        return None
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        for sub in _dataclasses_in(hints.get(f.name)):
            names = {yaml_name(sub, g.name) for g in dataclasses.fields(sub) if g.name != "source"}
            if key in names:
                return _join(yaml_name(cls, f.name), key)
    for f in dataclasses.fields(cls):
        for sub in _dataclasses_in(hints.get(f.name)):
            below = _nested_home(sub, key, depth - 1)
            if below:
                return _join(yaml_name(cls, f.name), below)
    return None


def build(cls: type, raw: Any, path: str = "") -> Any:
    """Build dataclass `cls` from a raw mapping; unknown keys, missing keys and bad values raise."""
    if cls is Sweep:
        return _build_sweep(raw, path)
    if not isinstance(raw, dict):
        raise CaseError(
            "must be a mapping",
            path=path or "<top level>",
            value=raw,
            has_value=True,
            allowed="a mapping of keys: "
            + ", ".join(
                yaml_name(cls, f.name) for f in dataclasses.fields(cls) if f.name != "source"
            ),
        )
    raw = _preprocess(cls, raw, path)
    hints = _hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.name != "source"}
    by_yaml = {yaml_name(cls, n): n for n in fields}
    kwargs: dict[str, Any] = {}
    for key, value in raw.items():
        key = str(key)
        sub = _join(path, key)
        if key not in by_yaml:
            home = _nested_home(cls, key)  # `meso` at the top: material.meso (QA 11c: "time?")
            raise CaseError(
                "unknown key",
                path=sub,
                allowed=", ".join(sorted(by_yaml)),
                suggestion=_join(path, home) if home else nearest(key, by_yaml),
            )
        name = by_yaml[key]
        if cls is DensityLaw and name == "table" and value is not None:
            kwargs[name] = _build_density_table(value, sub)
            continue
        kwargs[name] = convert(hints[name], value, sub, fields[name].metadata)
    for name, f in fields.items():
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if required and name not in kwargs:
            raise CaseError(
                "required key missing",
                path=_join(path, yaml_name(cls, name)),
                allowed=_describe(hints[name]),
            )
    obj = cls(**kwargs)
    checks.check(obj, path)
    return obj


# ------------------------------------------------------------------------------------- overrides
# libyaml's parser when PyYAML was built with it: the pure-Python one took 3 min (profiled) to parse a
# 4 MB case file before refusing its unknown key (QA 7b); the constructors below are the same
_SafeBase = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _UniqueKeyLoader(_SafeBase):
    """safe_load that refuses a key given twice in one mapping (PyYAML keeps the last silently)."""


def _unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen: dict = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *base`: merged by construct_mapping,
            continue  # its keys may be overridden (QA 7b: valid YAML refused as a constructor error)
        key = loader.construct_object(key_node, deep=deep)
        try:
            hashable = key in seen
        except TypeError:
            continue  # an unhashable key: the constructor reports it
        if hashable:
            mark = key_node.start_mark
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"key {key!r} given twice (first at line {seen[key] + 1})",
                mark,
            )
        seen[key] = key_node.start_mark.line
    return _SafeBase.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)


MAX_DEPTH = 64  # nesting of a case file's mappings and lists (the schema's is 5)


def _check_nesting(raw: Any, file: str) -> None:
    """Refuse a recursive alias (`a: &x [*x]`) or nesting deeper than MAX_DEPTH: both made the
    recursive conversions below raise RecursionError ('internal error', exit 1)."""
    stack: list[tuple[Any, int, frozenset]] = [(raw, 0, frozenset())]
    while stack:
        node, depth, above = stack.pop()
        if not isinstance(node, (dict, list)):
            continue
        if id(node) in above:
            raise CaseError("a YAML alias refers to itself (a recursive structure)", file=file)
        if depth > MAX_DEPTH:
            raise CaseError(f"mappings and lists nested deeper than {MAX_DEPTH} levels", file=file)
        children = node.values() if isinstance(node, dict) else node
        inner = above | {id(node)}
        stack.extend((c, depth + 1, inner) for c in children)


def read_yaml(path: str | Path) -> dict:
    path = Path(path)
    try:
        if not path.exists():
            raise CaseError("no such file", file=str(path))
        if path.is_dir():
            raise CaseError("is a directory, not a case file", file=str(path))
        if not path.is_file():  # a FIFO or a device would block the read or never end
            raise CaseError("not a regular file", file=str(path))
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"cannot read the file ({exc})", file=str(path)[:300]) from None
    try:
        raw = yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass
    except RecursionError:
        raise CaseError(
            f"mappings and lists nested deeper than {MAX_DEPTH} levels", file=str(path)
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        kind = "error" if isinstance(exc, yaml.constructor.ConstructorError) else "syntax error"
        raise CaseError(f"YAML {kind} at {where}{problem}", file=str(path)) from None
    if raw is None:
        raise CaseError("the file is empty", file=str(path))
    if not isinstance(raw, dict):
        raise CaseError("the top level must be a mapping of keys", file=str(path))
    _check_nesting(raw, str(path))
    return raw


def case_from_dict(
    raw: dict, source: str | None = None, overrides: typing.Iterable[str] = ()
) -> Case:
    raw = _deep_copy(raw)
    for text in overrides:
        try:
            key, value = parse_override(text)
            apply_override(raw, key, value)
        except CaseError as exc:
            raise exc.with_file(source or "<case>") from None
    try:
        raw = raw_rules.fill_time(raw)
        raw_rules.check_raw(raw)
        case = build(Case, raw, "")
        case_checks.check_case(case)
        case = solver_rules.resolve_defaults(case)
    except CaseError as exc:
        raise exc.with_file(source or "<case>") from None
    return dataclasses.replace(case, source=source)


def load_case(path: str | Path, overrides: typing.Iterable[str] = ()) -> Case:
    """Read, validate and resolve a case file (with `--set` overrides applied first)."""
    return case_from_dict(read_yaml(path), source=str(path), overrides=overrides)


def _deep_copy(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _deep_copy(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_deep_copy(v) for v in x]
    return x


# ---------------------------------------------------------------------------------------- dumping
def to_dict(obj: Any) -> Any:
    """A resolved case (or part) as plain YAML-ready data, with YAML key names."""
    if isinstance(obj, Sweep):
        out: dict[str, Any] = {k: list(v) for k, v in obj.params}
        if obj.zip:
            out["zip"] = True
        return out
    if dataclasses.is_dataclass(obj):
        out = {}
        for f in dataclasses.fields(obj):
            if f.name == "source":
                continue
            value = getattr(obj, f.name)
            key = yaml_name(type(obj), f.name)
            if isinstance(obj, DensityLaw) and f.name == "table":
                out[key] = None if value is None else {a: b for a, b in value}
            elif isinstance(obj, Profile) and f.name == "values" and value is not None:
                out["value"] = list(value)
            else:
                out[key] = to_dict(value)
        if isinstance(obj, Profile):
            out = {k: v for k, v in out.items() if v is not None}
            if "values" in out:
                del out["values"]
        return out
    if isinstance(obj, tuple):
        return [to_dict(v) for v in obj]
    return obj


def dump_case(case: Case, version: str | None = None) -> str:
    data = to_dict(case)
    if version:
        data = {"tegap_version": version, **data}
    # libyaml's emitter where PyYAML has it: the pure-Python one took 20 s for a 4 MB table profile
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return yaml.dump(data, Dumper=dumper, sort_keys=False, allow_unicode=True)
