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

from .control.rates import model_rate_factor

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
    """Validate ``config`` against the schema and cross-field rules; return it unchanged.

    Raises
    ------
    ConfigError
        Naming the offending key (dotted path) and what is wrong with it.
    """
    problem = schema_problem(config, schema_path)
    if problem is not None:
        raise ConfigError(f"config key {problem}")
    sine = config["protocol"]["sine"]
    for key, values, decimals in (  # test ids keep this many decimals: mrcascade.protocol.sine_test_id, step_test_id
        ("protocol.sine.frequencies_Hz", sine["frequencies_Hz"], 2),
        ("protocol.sine.currents_A", sine["currents_A"], 2),
        ("protocol.current_steps.speeds_m_s", config["protocol"]["current_steps"]["speeds_m_s"], 3),
    ):
        seen = {}
        for v in values:
            rounded = f"{v:.{decimals}f}"
            if rounded in seen:
                raise ConfigError(
                    f"config key {key}: {seen[rounded]} and {v} give tests of one id (test ids keep {decimals} "
                    "decimals)"
                )
            seen[rounded] = v
    if len(sine["frequencies_Hz"]) != len(sine["peak_speeds_m_s"]):
        raise ConfigError(
            "config key protocol.sine.peak_speeds_m_s: needs one speed per entry of protocol.sine.frequencies_Hz "
            f"({len(sine['peak_speeds_m_s'])} given, {len(sine['frequencies_Hz'])} frequencies)"
        )
    lo, hi = config["protocol"]["current_steps"]["hold_s"]
    if lo > hi:
        raise ConfigError("config key protocol.current_steps.hold_s: the first (shortest hold) exceeds the second")
    fig_f = config["figures"]["fig02_frequency_Hz"]
    if not any(abs(fig_f - f) < 1e-12 for f in sine["frequencies_Hz"]):
        raise ConfigError(f"config key figures.fig02_frequency_Hz: {fig_f} is not one of protocol.sine.frequencies_Hz")
    missing = [
        i for i in config["figures"]["fig02_currents_A"] if not any(abs(i - c) < 1e-12 for c in sine["currents_A"])
    ]
    if missing:
        raise ConfigError(f"config key figures.fig02_currents_A: {missing} not in protocol.sine.currents_A")
    figs = config["figures"]
    for key in ("fig05_frequency_Hz", "fig06_frequency_Hz"):
        if not any(abs(figs[key] - f) < 1e-12 for f in sine["frequencies_Hz"]):
            raise ConfigError(f"config key figures.{key}: {figs[key]} is not one of protocol.sine.frequencies_Hz")
    for key in ("fig05_currents_A", "fig06_current_A"):
        wanted = figs[key] if isinstance(figs[key], list) else [figs[key]]
        missing = [i for i in wanted if not any(abs(i - c) < 1e-12 for c in sine["currents_A"])]
        if missing:
            raise ConfigError(f"config key figures.{key}: {missing} not in protocol.sine.currents_A")
    sine_ids = {f"sine_f{f:.2f}Hz_i{i:.2f}A" for f in sine["frequencies_Hz"] for i in sine["currents_A"]}
    if figs["fig09_test"] not in sine_ids:  # the ids of mrcascade.protocol.sine_test_id
        raise ConfigError(
            f"config key figures.fig09_test: {figs['fig09_test']!r} is not a test of protocol.sine "
            f"(e.g. {min(sine_ids)!r})"
        )
    withheld = config["identification"]["withheld_frequency_Hz"]
    if not any(abs(withheld - f) < 1e-12 for f in sine["frequencies_Hz"]):
        raise ConfigError(
            f"config key identification.withheld_frequency_Hz: {withheld} is not one of protocol.sine.frequencies_Hz"
        )
    if len(sine["frequencies_Hz"]) < 2:
        raise ConfigError(
            "config key identification.withheld_frequency_Hz: protocol.sine.frequencies_Hz needs a second frequency "
            "to train on when one is withheld"
        )
    peak = config["identification"]["validation"]["peak_speed_m_s"]
    amp_mm = sine["amplitude_mm"]
    speeds = [v if amp_mm is None else 2 * math.pi * f * amp_mm * 1e-3
              for f, v in zip(sine["frequencies_Hz"], sine["peak_speeds_m_s"], strict=True)]  # fmt: skip
    if not any(abs(peak - v) <= 0.03 * abs(v) for v in speeds):  # the tolerance of hammerstein.peak_speed_tests
        raise ConfigError(
            f"config key identification.validation.peak_speed_m_s: {peak} is not the peak speed of a "
            f"protocol.sine test ({', '.join(f'{v:.4g}' for v in speeds)} m/s)"
        )
    sim = config["simulation"]
    i_lo, i_hi = sim["current_range_A"]
    if i_lo >= i_hi:
        raise ConfigError("config key simulation.current_range_A: the first (lowest current) must be below the second")
    for name, ref in sim["references"].items():
        if ref["settle_s"] >= ref["duration_s"]:
            raise ConfigError(f"config key simulation.references.{name}.settle_s: must be below its duration_s")
    ff = sim["five_frequency"]
    if ff["settle_cycles"] >= ff["cycles"]:
        raise ConfigError("config key simulation.five_frequency.settle_cycles: must be below its cycles")
    seat = config["seat"]
    roads = seat["roads"]
    for key in ("table_roads", "fig16_road", "fig17_road"):
        names = seat[key] if isinstance(seat[key], list) else [seat[key]]
        unknown = [n for n in names if n not in roads]
        if unknown:
            raise ConfigError(f"config key seat.{key}: {unknown} not in seat.roads")
    if seat["temperature_sweep"]["road"] not in roads:
        raise ConfigError(
            f"config key seat.temperature_sweep.road: {seat['temperature_sweep']['road']!r} not in seat.roads"
        )
    needed = {"sine": ("frequency_Hz", "amplitude_m"), "iso8608": ("speed_m_s", "gd_n0_m3"),
              "bumps": ("speed_km_h", "heights_m", "length_m", "spacing_m", "start_m")}  # fmt: skip
    for name, road in roads.items():
        missing_keys = [k for k in needed[road["kind"]] if k not in road]
        if missing_keys:
            raise ConfigError(f"config key seat.roads.{name}: a {road['kind']} road needs {missing_keys}")
        if road["settle_s"] >= road["duration_s"]:
            raise ConfigError(f"config key seat.roads.{name}.settle_s: must be below its duration_s")
    model_dt = config["identification"]["decimate"] / config["testbed"]["sensors"]["rate_Hz"]
    try:
        model_rate_factor(model_dt, config["control"]["rate_Hz"])
    except ValueError as err:
        raise ConfigError(
            f"config key control.rate_Hz: {err} (model sample time = identification.decimate / testbed.sensors.rate_Hz)"
        ) from None
    return config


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
