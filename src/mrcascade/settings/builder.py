"""Dataclasses from config mappings and back: :func:`from_mapping` (by the fields' type hints) and
:func:`as_params` (plain data, as a rule's params hold it)."""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping

__all__ = ["SettingsError", "as_params", "from_mapping", "pick"]


class SettingsError(ValueError):
    """A setting that does not fit its type or another setting; the message names the key."""


def _build(tp, value, where: str):
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(tp)
        if value is None and type(None) in options:
            return None
        return _build(next(o for o in options if o is not type(None)), value, where)
    if dataclasses.is_dataclass(tp):
        return from_mapping(tp, value, where)
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, list | tuple):
            raise SettingsError(f"config key {where}: expected a list, got {value!r}")
        inner = args[0] if len(args) == 2 and args[1] is Ellipsis else None
        return tuple(_build(inner or args[k], v, f"{where}[{k}]") for k, v in enumerate(value))
    if origin in (Mapping, dict) or tp is Mapping:
        args = typing.get_args(tp) or (str, typing.Any)
        if not isinstance(value, Mapping):
            raise SettingsError(f"config key {where}: expected keys, got {value!r}")
        return types.MappingProxyType({k: _build(args[1], v, f"{where}.{k}") for k, v in value.items()})
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SettingsError(f"config key {where}: expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SettingsError(f"config key {where}: expected an integer, got {value!r}")
        return value
    if tp is bool and not isinstance(value, bool):
        raise SettingsError(f"config key {where}: expected true or false, got {value!r}")
    if tp is str and not isinstance(value, str):
        raise SettingsError(f"config key {where}: expected text, got {value!r}")
    return value


def from_mapping(cls, mapping, where: str = ""):
    """An instance of the dataclass ``cls`` from ``mapping`` (a config section or subset), field by field
    from its type hints; a class with its own ``from_mapping`` builds itself.  :class:`SettingsError` names
    an unknown or missing key, or a value of the wrong type."""
    if isinstance(mapping, cls):
        return mapping
    if not isinstance(mapping, Mapping):
        raise SettingsError(f"config key {where or cls.__name__}: expected keys, got {mapping!r}")
    if "from_mapping" in vars(cls):
        return cls.from_mapping(mapping)
    hints = typing.get_type_hints(cls)
    names = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(mapping) - set(names))
    if unknown:
        raise SettingsError(f"config key {where + '.' if where else ''}{unknown[0]}: unknown key of {cls.__name__}")
    kwargs = {}
    for name, f in names.items():
        key = f"{where}.{name}" if where else name
        if name in mapping:
            kwargs[name] = _build(hints[name], mapping[name], key)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise SettingsError(f"config key {key}: missing")
    return cls(**kwargs)


def pick(cls, mapping, where: str = ""):
    """:func:`from_mapping` of the keys of ``mapping`` that are fields of ``cls`` (a view of a larger
    section)."""
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    return from_mapping(cls, {k: v for k, v in mapping.items() if k in names}, where)


def as_params(obj):
    """``obj`` (settings, tuples, mappings) as plain YAML-like data: dicts, lists, numbers, text."""
    if dataclasses.is_dataclass(obj):
        return {f.name: as_params(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {k: as_params(v) for k, v in obj.items()}
    if isinstance(obj, tuple | list):
        return [as_params(v) for v in obj]
    return obj
