"""The calibrated testbed at the paper's operating point: peak forces, heating, force drops (Remark 3, Fig. 2)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..data import DamperData
from ..protocol import sine_amplitude_m
from ..settings import CharacteristicsSettings
from ..signals import sine_stroke
from ..tables import reference
from .rig import Testbed

__all__ = ["testbed_characteristics"]


def _last_cycle_peaks(testbed: Testbed, cfg: CharacteristicsSettings, temperature_C: float) -> tuple[float, float]:
    f = cfg.frequency_Hz
    amp = sine_amplitude_m(f, cfg.peak_speed_m_s, None)
    exc = sine_stroke("characteristic", f, amp, cfg.current_A, cfg.cycles, testbed.sensors.rate_Hz)
    frame = testbed.respond([exc], temperature_C).frame
    last = frame[frame["time_s"] >= frame["time_s"].iloc[-1] - 1.0 / f]
    force = last["force_true_N"].to_numpy()
    return float(force.max()), float(force.min())


def testbed_characteristics(
    testbed: Testbed, heating: dict, room: DamperData, cfg: CharacteristicsSettings, ref: pd.DataFrame
) -> pd.DataFrame:
    """Operating-point figures of the calibrated testbed beside the paper and the literature.

    ``heating`` is the hot state written by the heating rule (``final_temperature_C``...).
    Peak forces are noise-free, over the last stroke cycle, each test starting at
    the stated temperature; force drops are relative falls of the positive peak.
    """
    f, v, i = cfg.frequency_Hz, cfg.peak_speed_m_s, cfg.current_A
    T_room = testbed.thermal.ambient_C
    T_hot = float(heating["final_temperature_C"])
    T_ref = float(cfg.hot_reference_C)
    room_pos, room_neg = _last_cycle_peaks(testbed, cfg, T_room)
    hot_pos, _ = _last_cycle_peaks(testbed, cfg, T_hot)
    ref_pos, _ = _last_cycle_peaks(testbed, cfg, T_ref)
    generated = room.frame[
        (room.frame["kind"] == "sine")
        & np.isclose(room.frame["frequency_Hz"], f)
        & np.isclose(room.frame["current_level_A"], i)
    ]
    at = f"{v:g} m/s ({f:g} Hz), {i:g} A"
    peak_ref = reference(ref, "remark3_peak_force")
    rows = [
        ("peak force, positive", at + ", room", "N", room_pos, peak_ref, "paper: Remark 3, Fig. 2"),
        ("peak force, negative", at + ", room", "N", room_neg, -peak_ref, "paper: Remark 3, Fig. 2"),
        ("peak |measured force| in the generated data", at + ", room", "N",
         float(np.abs(generated["force_N"]).max()) if len(generated) else math.nan, math.nan, "sensor noise included"),
        ("temperature after heating", f"{heating['current_A']:g} A for {heating['duration_s']:g} s", "degC",
         T_hot, math.nan, "paper: 'felt by touch', not measured"),
        ("force drop when hot", at + f", {T_hot:.1f} degC", "-", 1 - hot_pos / room_pos, math.nan, ""),
        ("force drop at the literature temperature", at + f", {T_ref:g} degC", "-", 1 - ref_pos / room_pos,
         reference(ref, "lit_force_drop_125C"), "Kariganaur, Kumar, Arun 2022: about 66 %"),
    ]  # fmt: skip
    return pd.DataFrame(rows, columns=["quantity", "condition", "unit", "ours", "reference", "reference_source"])
