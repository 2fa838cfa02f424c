"""The rules between configuration keys that a schema cannot state, each naming the key it concerns.

:func:`check` runs them all on a :class:`~mrcascade.settings.Settings` (the schema has already checked
every key alone); the first rule broken raises :class:`~mrcascade.settings.builder.SettingsError`.
"""

from __future__ import annotations

import math

from ..control.rates import model_rate_factor, steps_per_period
from ..recording_layout import check_views
from .builder import SettingsError


def _has(values, x: float, tol: float = 1e-12) -> bool:
    return any(abs(x - v) < tol for v in values)


def check_protocol(s) -> None:
    sine, steps = s.protocol.sine, s.protocol.current_steps
    for key, values, decimals in (  # test ids keep this many decimals: mrcascade.protocol.sine_test_id, step_test_id
        ("protocol.sine.frequencies_Hz", sine.frequencies_Hz, 2),
        ("protocol.sine.currents_A", sine.currents_A, 2),
        ("protocol.current_steps.speeds_m_s", steps.speeds_m_s, 3),
    ):
        seen = {}
        for v in values:
            rounded = f"{v:.{decimals}f}"
            if rounded in seen:
                raise SettingsError(f"config key {key}: {seen[rounded]} and {v} give tests of one id (test ids keep "
                                    f"{decimals} decimals)")  # fmt: skip
            seen[rounded] = v
    if len(sine.frequencies_Hz) != len(sine.peak_speeds_m_s):
        raise SettingsError(
            "config key protocol.sine.peak_speeds_m_s: needs one speed per entry of protocol.sine.frequencies_Hz "
            f"({len(sine.peak_speeds_m_s)} given, {len(sine.frequencies_Hz)} frequencies)"
        )
    if steps.hold_s[0] > steps.hold_s[1]:
        raise SettingsError("config key protocol.current_steps.hold_s: the first (shortest hold) exceeds the second")


def check_figures(s) -> None:
    sine, figs = s.protocol.sine, s.figures
    for key in ("fig02_frequency_Hz", "fig05_frequency_Hz", "fig06_frequency_Hz"):
        if not _has(sine.frequencies_Hz, getattr(figs, key)):
            raise SettingsError(f"config key figures.{key}: {getattr(figs, key)} is not one of "
                                "protocol.sine.frequencies_Hz")  # fmt: skip
    for key in ("fig02_currents_A", "fig05_currents_A", "fig06_current_A"):
        value = getattr(figs, key)
        missing = [i for i in (value if isinstance(value, tuple) else (value,)) if not _has(sine.currents_A, i)]
        if missing:
            raise SettingsError(f"config key figures.{key}: {missing} not in protocol.sine.currents_A")
    ids = sine.test_ids
    if figs.fig09_test not in ids:
        raise SettingsError(f"config key figures.fig09_test: {figs.fig09_test!r} is not a test of protocol.sine "
                            f"(e.g. {min(ids)!r})")  # fmt: skip


def check_identification(s) -> None:
    sine, ident = s.protocol.sine, s.identification
    if not _has(sine.frequencies_Hz, ident.withheld_frequency_Hz):
        raise SettingsError(f"config key identification.withheld_frequency_Hz: {ident.withheld_frequency_Hz} is not "
                            "one of protocol.sine.frequencies_Hz")  # fmt: skip
    if len(sine.frequencies_Hz) < 2:
        raise SettingsError("config key identification.withheld_frequency_Hz: protocol.sine.frequencies_Hz needs a "
                            "second frequency to train on when one is withheld")  # fmt: skip
    peak, speeds = ident.validation["peak_speed_m_s"], sine.speeds_m_s
    if not any(abs(peak - v) <= 0.03 * abs(v) for v in speeds):  # the tolerance of hammerstein.peak_speed_tests
        raise SettingsError(f"config key identification.validation.peak_speed_m_s: {peak} is not the peak speed of a "
                            f"protocol.sine test ({', '.join(f'{v:.4g}' for v in speeds)} m/s)")  # fmt: skip


def check_identification_study(s) -> None:
    study = s.identification_study
    proto = study.protocol
    for group, needed in (("strokes", proto.STROKE_NEEDED), ("currents", proto.CURRENT_NEEDED)):
        for name, spec in getattr(proto, group).items():
            key = f"identification_study.protocol.{group}.{name}"
            missing = [k for k in needed[spec["kind"]] if k not in spec]
            if missing:
                raise SettingsError(f"config key {key}: a {spec['kind']} entry needs {missing}")
            for pair in ("band_Hz", "hold_s", "range_A"):
                if pair in spec and spec[pair][0] >= spec[pair][1]:
                    raise SettingsError(f"config key {key}.{pair}: the first value must be below the second")
    if proto.ramp_s >= proto.duration_s:
        raise SettingsError("config key identification_study.protocol.ramp_s: must be below its duration_s")
    gru = study.structures.gru
    if gru.check_every > gru.epochs:
        raise SettingsError("config key identification_study.structures.gru.check_every: must not exceed its epochs")


def check_simulation(s) -> None:
    sim = s.simulation
    if sim.current_range_A[0] >= sim.current_range_A[1]:
        raise SettingsError("config key simulation.current_range_A: the first (lowest current) must be below the "
                            "second")  # fmt: skip
    for name, ref in sim.references.items():
        if ref.settle_s >= ref.duration_s:
            raise SettingsError(f"config key simulation.references.{name}.settle_s: must be below its duration_s")
    if sim.five_frequency.settle_cycles >= sim.five_frequency.cycles:
        raise SettingsError("config key simulation.five_frequency.settle_cycles: must be below its cycles")


def check_seat(s) -> None:
    seat = s.seat
    for key in ("table_roads", "fig16_road", "fig17_road"):
        value = getattr(seat, key)
        unknown = [n for n in (value if isinstance(value, tuple) else (value,)) if n not in seat.roads]
        if unknown:
            raise SettingsError(f"config key seat.{key}: {unknown} not in seat.roads")
    if seat.temperature_sweep.road not in seat.roads:
        raise SettingsError(f"config key seat.temperature_sweep.road: {seat.temperature_sweep.road!r} not in "
                            "seat.roads")  # fmt: skip
    for name, road in seat.roads.items():
        missing = [k for k in road.NEEDED[road.kind] if getattr(road, k) is None]
        if missing:
            raise SettingsError(f"config key seat.roads.{name}: a {road.kind} road needs {missing}")
        if road.settle_s >= road.duration_s:
            raise SettingsError(f"config key seat.roads.{name}.settle_s: must be below its duration_s")
    lo, hi = s.simulation.current_range_A
    outside = [i for i in seat.passive.sweep_currents_A if not lo <= i <= hi]
    if outside:
        raise SettingsError(f"config key seat.passive.sweep_currents_A: {outside} outside simulation.current_range_A "
                            f"[{lo:g}, {hi:g}] A")  # fmt: skip


def check_rates(s) -> None:
    try:
        model_rate_factor(s.model_sample_time_s, s.control.rate_Hz)
    except ValueError as err:
        raise SettingsError(f"config key control.rate_Hz: {err} (model sample time = identification.decimate / "
                            "testbed.sensors.rate_Hz)") from None  # fmt: skip
    step = 1.0 / s.control.rate_Hz
    for name, cfg in s.control.lower_levels.items():
        if "rate_Hz" not in cfg:
            continue
        key = f"control.lower_levels.{name}.rate_Hz"
        try:
            n = steps_per_period(1.0 / float(cfg["rate_Hz"]), step, key)
        except ValueError:
            raise SettingsError(f"config key {key}: {cfg['rate_Hz']:g} Hz is not a whole number of control.rate_Hz "
                                f"steps ({s.control.rate_Hz:g} Hz)") from None  # fmt: skip
        periods = {
            "the model period": s.model_sample_time_s / step,
            "the DAQ period": s.control.rate_Hz / s.daq_rate_Hz,
        }
        bad = [what for what, m in periods.items() if abs(m / n - round(m / n)) > 1e-9]
        if bad:
            raise SettingsError(f"config key {key}: {' and '.join(bad)} must be a whole number of its periods")
    if not math.isfinite(s.model_sample_time_s):
        raise SettingsError("config key identification.decimate: the model sample time is not finite")


def check_recordings(s) -> None:
    rec = s.recordings
    for key in ("views", "identification_views", "simulation_views", "seat_views"):
        try:
            check_views(getattr(rec, key), rec.units, where=f"config key recordings.{key}")
        except ValueError as err:  # names a channel without a unit, a view of two units, a channel in two views
            raise SettingsError(f"{err} (units: recordings.units)") from None


CHECKS = (
    check_protocol,
    check_figures,
    check_identification,
    check_identification_study,
    check_simulation,
    check_seat,
    check_rates,
    check_recordings,
)


def check(settings) -> None:
    """Every rule between keys, in the order of the configuration's sections."""
    for rule in CHECKS:
        rule(settings)
