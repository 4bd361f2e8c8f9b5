"""Typed, validated configuration: nested frozen dataclasses <-> plain dicts <-> TOML.

A scenario is a tree of frozen dataclasses. Users change it with TOML tables
and ``--set a.b.c=value``; both arrive here as nested dicts, are merged onto a
base instance, and are checked field by field against the dataclass types and
the bounds that :func:`setting` puts in each field's metadata. Every failure
raises :class:`~smpid_mujoco.errors.InputError` naming the dotted field and
what it allows; nothing a user can type (huge integers, NaN, deep nesting)
escapes as another exception.
"""

from __future__ import annotations

import dataclasses
import json
import math
import reprlib
import tomllib
import typing
from typing import Any, Literal

from .errors import InputError


def setting(
    default: Any,
    unit: str = "",
    doc: str = "",
    *,
    gt: float | None = None,
    ge: float | None = None,
    le: float | None = None,
    max_items: int | None = None,
    max_length: int | None = None,
    source: str | None = None,
) -> Any:
    """A dataclass field with its unit, meaning and allowed range (``gt``/``ge`` below, ``le`` above).

    For an array field the bounds apply to every element. ``source`` says where a
    physical constant comes from.
    """
    meta = {"unit": unit, "doc": doc, "gt": gt, "ge": ge, "le": le, "max_items": max_items, "max_length": max_length}
    if source is not None:
        meta["source"] = source
    if isinstance(default, list | dict | set):
        raise TypeError("settings are immutable: use a tuple")
    return dataclasses.field(default=default, metadata=meta)


def bounds_text(meta: dict) -> str:
    """The allowed range of a number as text, e.g. '> 0 and <= 3600'."""
    parts = []
    for key, op in (("gt", ">"), ("ge", ">="), ("le", "<=")):
        b = meta.get(key)
        if b is not None:  # a whole-number bound as the whole number it is (2**63 - 1, not 9.22337e+18)
            parts.append(f"{op} {b}" if isinstance(b, int) else f"{op} {b:g}")
    return " and ".join(parts)


_show = reprlib.Repr()
_show.maxstring = _show.maxother = 60
_show.maxlevel = 3


def shown(value: Any) -> str:
    """A short, safe rendering of a user's value for an error message (any depth, any size)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int) and abs(value) > 10**15:
        return f"an integer of {len(str(abs(value)))} digits"
    return _show.repr(value)


_HINTS: dict[type, dict[str, Any]] = {}
_PLANS: dict[type, tuple] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _plan(cls: type) -> tuple:
    """``cls``'s fields as (name, type hint, metadata, hint is a dataclass), computed once per class:
    a campaign builds thousands of scenarios, and asking ``dataclasses`` every time was most of it."""
    if cls not in _PLANS:
        hints = _hints(cls)
        _PLANS[cls] = tuple(
            (f.name, hints[f.name], dict(f.metadata), dataclasses.is_dataclass(hints[f.name]))
            for f in dataclasses.fields(cls)
        )
    return _PLANS[cls]


def to_dict(obj: Any) -> Any:
    """A dataclass tree as nested dicts and lists (JSON- and TOML-ready)."""
    if hasattr(type(obj), "__dataclass_fields__"):
        return {name: to_dict(getattr(obj, name)) for name, *_ in _plan(type(obj))}
    if isinstance(obj, tuple | list):
        return [to_dict(v) for v in obj]
    return obj


def _variant_class(cls: type, key: str, tables: dict, where: str):
    """The dataclass of a field that another field selects (``cls.__variants__``), or None for an ordinary one.

    ``Scenario.__variants__ = {"params": ("plant", "model", {"standard": TRMSParams, ...})}``: the
    ``params`` table is of the class that ``plant.model`` names in ``tables`` (nested dicts); with the
    section "" the selector is a field of the same table (``controller.model``: ``name`` picks ``params``).
    """
    variant = getattr(cls, "__variants__", {}).get(key)
    if variant is None:
        return None
    section, field_name, classes = variant
    table = tables.get(section) if section else tables  # section "": the selector is the table's own field
    chosen = table.get(field_name) if isinstance(table, dict) else None
    if chosen not in classes:
        name = f"{section}.{field_name}" if section else field_name
        raise InputError(
            f"{where}.{name}" if where else name, f"must be one of {', '.join(classes)}; got {shown(chosen)}"
        )
    return classes[chosen]


def _selected(tables: dict, section: str, field_name: str):
    """The value of a variant's selector (``section`` "" : a field of the table itself)."""
    table = tables.get(section) if section else tables
    return table.get(field_name) if isinstance(table, dict) else None


def merge(base: dict, changes: dict, cls: type, where: str = "") -> dict:
    """``base`` with ``changes`` laid over it; unknown keys are an InputError.

    A table selected by another field (``__variants__``) is merged after its selector, against the
    class the selector names; when the selection changes, the table starts from that class's defaults.
    """
    out = dict(base)
    names = {f.name: f for f in dataclasses.fields(cls)}
    hints = _hints(cls)
    variants = getattr(cls, "__variants__", {})
    selectors = {section or field_name for section, field_name, _ in variants.values()}
    for key in sorted(changes, key=lambda k: k not in selectors):
        value = changes[key]
        path = f"{where}.{key}" if where else key
        if key not in names:
            raise InputError(path, f"unknown field; allowed: {', '.join(names)}")
        sub = _variant_class(cls, key, out, where) if key in variants else hints[key]
        if dataclasses.is_dataclass(sub):
            if not isinstance(value, dict):
                allowed = ", ".join(f.name for f in dataclasses.fields(sub))
                raise InputError(path, f"must be a table of fields ({allowed})")
            out[key] = merge(out[key], value, sub, path)
        else:
            out[key] = value
        for vkey, (section, field_name, _) in variants.items():
            if (section or field_name) == key and _selected(out, section, field_name) != _selected(
                base, section, field_name
            ):
                out[vkey] = to_dict(_variant_class(cls, vkey, out, where)())
    return out


def _number(value: Any, path: str, meta: dict) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(path, f"must be a number, got {shown(value)}")
    try:
        v = float(value)
    except OverflowError:  # an integer beyond the range of a double
        v = math.inf
    gt, ge, le = meta.get("gt"), meta.get("ge"), meta.get("le")
    finite = math.isfinite(v)
    if finite and not (
        (gt is not None and not v > gt) or (ge is not None and not v >= ge) or (le is not None and not v <= le)
    ):
        return v  # the common case: no message to build
    allowed = bounds_text(meta)
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    if not finite:
        raise InputError(path, f"must be a finite number{' ' + allowed + unit if allowed else ''}, got {shown(value)}")
    raise InputError(path, f"must be {allowed}{unit}, got {v:g}")


def field_rule(cls: type, dotted: str, data: dict) -> tuple[Any, dict]:
    """The type hint and the metadata (unit, allowed range) of the field ``dotted`` of ``cls``, with the
    tables of ``data`` selecting a variant's class (``params`` by ``plant.model``); KeyError where ``cls``
    has no such field."""
    tables = data
    for part in dotted.split("."):
        plan = {name: (hint, meta, is_class) for name, hint, meta, is_class in _plan(cls)}
        hint, meta, is_class = plan[part]
        if part in getattr(cls, "__variants__", {}):
            hint, is_class = _variant_class(cls, part, tables, ""), True
        if is_class:
            cls, tables = hint, tables.get(part, {}) if isinstance(tables, dict) else {}
    return hint, meta


def check_value(value: Any, hint: Any, path: str, meta: dict) -> Any:
    """``value`` as field ``path`` of type ``hint`` takes it, or the InputError that names its allowed range."""
    return _convert(value, hint, path, meta)


def _integer(value: Any, path: str, meta: dict) -> int:
    """A whole number within its bounds, compared exactly (a double cannot hold 2**63 - 1) and said as one."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(path, f"must be a whole number, got {shown(value)}")
    gt, ge, le = meta.get("gt"), meta.get("ge"), meta.get("le")
    outside = (gt is not None and not value > gt) or (ge is not None and not value >= ge)
    if outside or (le is not None and not value <= le):
        unit = f" {meta['unit']}" if meta.get("unit") else ""
        raise InputError(path, f"must be {bounds_text(meta)}{unit}, got {value}")
    return value


def _convert(value: Any, hint: Any, path: str, meta: dict) -> Any:
    if hint is float:
        return _number(value, path, meta)
    if hint is int:
        return _integer(value, path, meta)
    if hint is bool:
        if not isinstance(value, bool):
            raise InputError(path, f"must be true or false, got {shown(value)}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise InputError(path, f"must be a string, got {shown(value)}")
        limit = meta.get("max_length")
        if limit is not None and len(value) > limit:
            raise InputError(path, f"must be at most {limit} characters, got {len(value)}")
        return value
    origin = typing.get_origin(hint)
    if origin is Literal:
        choices = typing.get_args(hint)
        if not isinstance(value, str) or value not in choices:
            raise InputError(path, f"must be one of {', '.join(choices)}; got {shown(value)}")
        return value
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list | tuple):
            raise InputError(path, f"must be an array, got {shown(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            limit = meta.get("max_items")
            if limit is not None and len(value) > limit:
                raise InputError(path, f"must have at most {limit} items, got {len(value)}")
            return tuple(_convert(v, args[0], f"{path}[{i}]", meta) for i, v in enumerate(value))
        if len(value) != len(args):
            raise InputError(path, f"must be an array of {len(args)} numbers, got {len(value)} items")
        return tuple(_convert(v, a, f"{path}[{i}]", meta) for i, (v, a) in enumerate(zip(value, args)))
    raise TypeError(f"unsupported field type {hint!r} at {path}")  # a bug, not bad input


def from_dict(cls: type, data: dict, where: str = "", reuse: dict | None = None) -> Any:
    """Build ``cls`` from a complete nested dict, checking every field.

    ``reuse`` (from :func:`parts`) holds tables already built from these very dict objects: merge()
    passes unchanged tables on by identity, so a campaign builds and checks only what a case changes.
    """
    if reuse is not None:
        known = reuse.get(id(data))
        if known is not None:  # (parts() holds each dict, so no other object has its id meanwhile)
            return known[1]
    kwargs = {}
    variants = getattr(cls, "__variants__", {})
    for name, hint, meta, nested in _plan(cls):
        path = f"{where}.{name}" if where else name
        if name not in data:
            raise InputError(path, "missing")
        value = data[name]
        if name in variants:  # its selector, earlier in field order, is already checked
            section, selector, _ = variants[name]
            chosen = {section: {selector: getattr(kwargs[section], selector)}} if section else kwargs
            hint = _variant_class(cls, name, chosen, where)
            nested = True
        if nested:
            if not isinstance(value, dict):
                allowed = ", ".join(g.name for g in dataclasses.fields(hint))
                raise InputError(path, f"must be a table of fields ({allowed})")
            kwargs[name] = from_dict(hint, value, path, reuse)
        else:
            kwargs[name] = _convert(value, hint, path, meta)
    obj = cls(**kwargs)
    check = getattr(obj, "check", None)
    if check is not None:
        check(where)
    return obj


def parts(data: dict, obj: Any, into: dict | None = None) -> dict:
    """The tables of ``obj`` (built by from_dict from ``data``) by the id of the dict each was built
    from: from_dict's ``reuse``. The dicts are held with them, so no id is reused while it is kept."""
    into = {} if into is None else into
    into[id(data)] = (data, obj)
    for name, _, _, _ in _plan(type(obj)):
        value = getattr(obj, name)
        if hasattr(type(value), "__dataclass_fields__"):
            parts(data[name], value, into)
    return into


def override(obj: Any, changes: dict, where: str = "") -> Any:
    """A copy of the dataclass tree ``obj`` with ``changes`` applied and checked."""
    cls = type(obj)
    return from_dict(cls, merge(to_dict(obj), changes, cls, where), where)


def parse_assignment(text: str) -> dict:
    """``a.b.c=value`` -> {"a": {"b": {"c": value}}}; value is read as TOML, else as a bare string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise InputError("--set", f"expected section.field=value, got {text!r}")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    except RecursionError:
        raise InputError(f"--set {key}", "the value is nested too deeply") from None
    out: dict = {}
    node = out
    parts = key.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    node[parts[-1]] = value
    return out


def nested(flat: dict[str, Any]) -> dict:
    """``{"a.b": x, "a.c": y}`` -> ``{"a": {"b": x, "c": y}}``: dotted field names as a scenario's tables."""
    out: dict = {}
    for key, value in flat.items():
        node = out
        *head, last = key.split(".")
        for part in head:
            node = node.setdefault(part, {})
        node[last] = value
    return out


def deep_update(target: dict, changes: dict) -> dict:
    """Merge nested dicts into ``target`` in place (later --set options win). The tables of ``changes``
    are copied, never linked: a later merge into ``target`` must not write into the caller's dicts."""
    for k, v in changes.items():
        if isinstance(v, dict):
            if not isinstance(target.get(k), dict):
                target[k] = {}
            deep_update(target[k], v)
        else:
            target[k] = v
    return target


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _toml_key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) else json.dumps(k)


def dict_to_toml(data: dict, prefix: str = "") -> str:
    """A plain dict as TOML (tomllib reads it back equal): a dict of plain values is an inline table,
    a dict holding dicts a [table]."""

    def inline(v: Any) -> str:
        if isinstance(v, dict):
            return "{" + ", ".join(f"{_toml_key(k)} = {inline(x)}" for k, x in v.items()) + "}"
        if isinstance(v, list | tuple):
            return "[" + ", ".join(inline(x) for x in v) + "]"
        return _toml_value(v)

    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict) and any(isinstance(x, dict) for x in v.values()):
            name = f"{prefix}.{_toml_key(k)}" if prefix else _toml_key(k)
            tables.append(f"\n[{name}]\n" + dict_to_toml(v, name))
        else:
            lines.append(f"{_toml_key(k)} = {inline(v)}")
    return "\n".join(lines) + ("\n" if lines else "") + "".join(tables)


def to_toml(obj: Any, prefix: str = "") -> str:
    """A dataclass tree as TOML: plain fields first, each with its unit and meaning as a comment."""
    plain, tables = [], []
    hints = _hints(type(obj))
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            tables.append(to_toml(value, f"{prefix}.{f.name}" if prefix else f.name))
            continue
        line = f"{f.name} = {_toml_value(to_dict(value))}"
        unit, doc, allowed = f.metadata.get("unit", ""), f.metadata.get("doc", ""), bounds_text(f.metadata)
        if typing.get_origin(hints[f.name]) is Literal:
            allowed = "one of " + ", ".join(typing.get_args(hints[f.name]))
        note = " ".join(x for x in (f"[{unit}]" if unit else "", doc, f"({allowed})" if allowed else "") if x)
        plain.append(f"{line}  # {note}" if note else line)
    blocks = []
    if plain:
        blocks.append("\n".join(([f"[{prefix}]"] if prefix else []) + plain))
    blocks.extend(t for t in tables if t)
    return "\n\n".join(blocks)
