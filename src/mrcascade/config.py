"""Loading and validating the workflow configuration.

The schema (``workflow/schemas/config.schema.yaml``) is the single statement of
which keys exist, their types and ranges; :func:`validate_config` applies it
and a few cross-field checks, and reports the first problem with the dotted
key that holds it, e.g. ``config key protocol.sine.currents_A[3]: 2.5 is greater
than the maximum of 2``.
"""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path

import jsonschema
import yaml

SCHEMA_PATH = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"


class ConfigError(ValueError):
    """An invalid configuration; the message names the key."""


def dotted(path) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "<top level>"


def load_schema(schema_path: str | os.PathLike = SCHEMA_PATH) -> dict:
    return yaml.safe_load(Path(schema_path).read_text())


@functools.lru_cache(maxsize=8)
def _validator(schema_path: str, mtime_ns: int, section: str | None = None) -> jsonschema.Draft202012Validator:
    """The validator of a schema file, or of its top-level section ``section``; parsed once per version of
    the file (parsing takes 40 ms)."""
    schema = load_schema(schema_path)
    if section is not None:
        schema = {"$defs": schema.get("$defs", {}), **schema["properties"][section]}
    return jsonschema.Draft202012Validator(schema)


def schema_problem(instance, schema_path: str | os.PathLike = SCHEMA_PATH, section: str | None = None) -> str | None:
    """The first problem of ``instance`` against the schema (or the schema of its top-level ``section``,
    e.g. ``"testbed"``), as ``"dotted.key: what is wrong"``, or None; a NaN or infinite number is a problem,
    whatever the schema's bounds."""
    path = Path(schema_path).resolve()
    validator = _validator(str(path), path.stat().st_mtime_ns, section)
    prefix = () if section is None else (section,)
    errors = sorted(
        validator.iter_errors(instance), key=lambda e: (len(e.absolute_path), list(map(str, e.absolute_path)))
    )
    if errors:
        e = errors[0]
        if e.validator == "additionalProperties":
            known = set(e.schema.get("properties", {}))
            unknown = sorted(set(e.instance) - known, key=str)  # YAML keys may be numbers, booleans or null
            where = dotted([*prefix, *e.absolute_path, *map(str, unknown[:1])])
            return f"{where}: unknown key (allowed here: {', '.join(sorted(known))})"
        return f"{dotted([*prefix, *e.absolute_path])}: {e.message}"
    for where, value in _numbers(instance, prefix):  # YAML's .nan and .inf pass every minimum and maximum
        if not math.isfinite(value):
            return f"{dotted(where)}: {value} is not a finite number"
    return None


def validate_config(config: dict, schema_path: str | os.PathLike = SCHEMA_PATH) -> dict:
    """Validate ``config`` against the schema, then the rules between keys (:mod:`mrcascade.settings.checks`,
    on the typed :class:`~mrcascade.settings.Settings`); return it unchanged.

    Raises
    ------
    ConfigError
        Naming the offending key (dotted path) and what is wrong with it.
    """
    from .settings import Settings, SettingsError

    problem = schema_problem(config, schema_path)
    if problem is not None:
        raise ConfigError(f"config key {problem}")
    try:
        Settings.from_config(config)
    except SettingsError as err:
        raise ConfigError(str(err)) from None
    return config


def settings_of(config: dict):
    """The typed settings of a validated ``config`` (:class:`~mrcascade.settings.Settings`)."""
    from .settings import Settings

    return Settings.from_config(config)


def _numbers(node, path=()):
    """``(path, value)`` of every float in a nested config (booleans and integers are always finite)."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _numbers(v, (*path, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            yield from _numbers(v, (*path, k))
    elif isinstance(node, float):
        yield path, node


def read_config_file(path: str | os.PathLike) -> dict:
    """The keys of one YAML config file.

    Raises
    ------
    ConfigError
        Naming the file, and the line and column of a YAML syntax error, when the file is not
        UTF-8 text, not valid YAML, empty, or holds something other than keys at its top level.
    """
    path = Path(path)
    try:
        config = yaml.safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as err:
        raise ConfigError(
            f"{path}: not a UTF-8 text file (byte {err.object[err.start]:#04x} at offset {err.start})"
        ) from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        context = f" ({err.context}, line {err.context_mark.line + 1})" if err.context and err.context_mark else ""
        raise ConfigError(f"{path}: not valid YAML{where}: {err.problem}{context}") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML ({err})") from None
    if config is None:
        raise ConfigError(f"{path}: empty config file (no keys)")
    if not isinstance(config, dict):
        raise ConfigError(f"{path}: a config file holds keys at its top level, this one a {type(config).__name__}")
    return config


def load_config(path: str | os.PathLike, *overrides: str | os.PathLike) -> dict:
    """Read a YAML config, deep-merge override files over it (as Snakemake does), validate."""
    config = read_config_file(path)
    for o in overrides:
        config = deep_merge(config, read_config_file(o))
    return validate_config(config)


def deep_merge(base: dict, update: dict) -> dict:
    out = dict(base)
    for k, v in update.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out
