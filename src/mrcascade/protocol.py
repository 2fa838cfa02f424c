"""The paper's data protocol (Section 2.1, Table 1) on the virtual testbed.

* Sinusoidal strokes at the Table 1 frequencies and constant currents 0-1 A.
* Random current steps at constant piston speed in both directions, which
  excite the force-response dynamics that the sinusoids cannot reveal.
* The heating run ("1 A for 3 minutes", Section 5(2)), whose final
  temperature starts the hot protocol.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .data import DamperData
from .settings import CurrentStepsProtocol, HeatingSettings, ProtocolSettings, SineProtocol
from .signals import Excitation, current_step_test, sine_stroke
from .testbed.rig import Testbed


def sine_test_id(frequency_Hz: float, current_A: float) -> str:
    return f"sine_f{frequency_Hz:.2f}Hz_i{current_A:.2f}A"


def step_test_id(speed_m_s: float) -> str:
    return f"steps_v{speed_m_s:.3f}ms"


def sine_amplitude_m(frequency_Hz: float, peak_speed_m_s: float, amplitude_mm: float | None) -> float:
    """Stroke amplitude [m]: ``peak_speed/(2 pi f)``, or ``amplitude_mm`` when it is given."""
    if amplitude_mm is None:
        return peak_speed_m_s / (2 * math.pi * frequency_Hz)
    return amplitude_mm * 1e-3


def sine_excitations(sine_cfg: SineProtocol, rate_Hz: float) -> list[Excitation]:
    """The Table 1 tests: every frequency at every current (``protocol.sine`` config block)."""
    out = []
    for f, v in zip(sine_cfg.frequencies_Hz, sine_cfg.peak_speeds_m_s, strict=True):
        amp = sine_amplitude_m(f, v, sine_cfg.amplitude_mm)
        for i in sine_cfg.currents_A:
            out.append(
                sine_stroke(sine_test_id(f, i), f, amp, i, sine_cfg.cycles, rate_Hz, ramp_cycles=sine_cfg.ramp_cycles)
            )
    return out


def current_step_excitations(steps_cfg: CurrentStepsProtocol, rate_Hz: float, seed: int) -> list[Excitation]:
    """Random current steps at each constant piston speed (``protocol.current_steps`` block)."""
    out = []
    for k, v in enumerate(steps_cfg.speeds_m_s):
        rng = np.random.default_rng([seed, 1, k])
        out.append(
            current_step_test(
                step_test_id(v), v, steps_cfg.amplitude_mm * 1e-3, steps_cfg.reversal_s,
                steps_cfg.duration_s, steps_cfg.levels_A, tuple(steps_cfg.hold_s), rate_Hz, rng,
            )
        )  # fmt: skip
    return out


def protocol_excitations(protocol_cfg: ProtocolSettings, rate_Hz: float, seed: int) -> list[Excitation]:
    return sine_excitations(protocol_cfg.sine, rate_Hz) + current_step_excitations(
        protocol_cfg.current_steps, rate_Hz, seed
    )


def generate_protocol(
    testbed: Testbed, protocol_cfg: ProtocolSettings, condition: str, seed: int, initial_temperature_C: float
) -> DamperData:
    """Testbed-like data of the whole protocol; every test starts at ``initial_temperature_C`` [degC]."""
    exc = protocol_excitations(protocol_cfg, testbed.sensors.rate_Hz, seed)
    return testbed.run(exc, condition, seed, initial_temperature_C)


@dataclass(frozen=True)
class HeatingResult:
    data: DamperData
    initial_temperature_C: float
    final_temperature_C: float
    mean_mechanical_power_W: float
    mean_joule_power_W: float

    def state(self, heating_cfg: HeatingSettings) -> dict:
        """JSON-ready summary; its ``final_temperature_C`` [degC] starts the hot protocol."""
        return {
            "initial_temperature_C": self.initial_temperature_C,
            "final_temperature_C": self.final_temperature_C,
            "mean_mechanical_power_W": self.mean_mechanical_power_W,
            "mean_joule_power_W": self.mean_joule_power_W,
            **{k: getattr(heating_cfg, k) for k in ("current_A", "duration_s", "frequency_Hz", "peak_speed_m_s")},
        }


def heating_excitation(heating_cfg: HeatingSettings, rate_Hz: float) -> Excitation:
    f = heating_cfg.frequency_Hz
    amp = heating_cfg.peak_speed_m_s / (2 * math.pi * f)
    cycles = heating_cfg.duration_s * f
    return sine_stroke("heating", f, amp, heating_cfg.current_A, cycles, rate_Hz, kind="heating")


def heat_testbed(testbed: Testbed, heating_cfg: HeatingSettings, seed: int) -> HeatingResult:
    """Run the heating programme from ambient; the temperature follows from the thermal model."""
    exc = heating_excitation(heating_cfg, testbed.sensors.rate_Hz)
    data = testbed.run([exc], "heating", seed, testbed.thermal.ambient_C)
    f = data.frame
    th = testbed.thermal
    T = f["temperature_C"].to_numpy()
    i = f["current_eff_A"].to_numpy()
    r_coil = th.coil_resistance_ohm * (1 + th.coil_temp_coeff_1_K * (T - th.reference_C))
    return HeatingResult(
        data,
        float(T[0]),
        float(T[-1]),
        float(np.mean(f["force_damper_N"].to_numpy() * f["velocity_true_m_s"].to_numpy())),
        float(np.mean(i * i * r_coil)),
    )


# --------------------------------------------------------------------------- Table 1


def sine_fit(t: np.ndarray, x: np.ndarray, frequency_Hz: float) -> float:
    """Amplitude of the least-squares fit ``a sin(wt) + b cos(wt) + c`` to ``x`` (unit of ``x``)."""
    w = 2 * math.pi * frequency_Hz
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, x, rcond=None)
    return float(math.hypot(a, b))


def _reference(ref: pd.DataFrame, key: str) -> float:
    from .tables import reference

    return reference(ref, key)


def table1(room: DamperData, ref: pd.DataFrame, ramp_cycles: float) -> pd.DataFrame:
    """Per stroke frequency: amplitude and maximum piston speed measured on the generated
    sinusoidal tests after their ramp-in (median over the currents), beside Table 1.

    ``amplitude_mm``: half the peak-to-peak measured (encoder) displacement.
    ``max_speed_m_s``: largest |measured velocity|, the filtered derivative of
    the encoder, as the rig reports it (encoder steps add a few mm/s of ripple).
    ``fitted_speed_m_s``: ``2 pi f`` times the amplitude of a sine fitted to the
    measured displacement, the speed of the stroke itself.
    """
    sine = room.frame[room.frame["kind"] == "sine"]
    rows = []
    for f, group in sine.groupby("frequency_Hz", sort=True):
        amps, speeds, fitted = [], [], []
        for _, test in group.groupby("test_id", sort=False):
            test = test[test["time_s"] >= ramp_cycles / f]
            t, x = test["time_s"].to_numpy(), test["displacement_m"].to_numpy()
            amps.append(0.5 * (x.max() - x.min()) * 1e3)
            speeds.append(np.abs(test["velocity_m_s"].to_numpy()).max())
            fitted.append(2 * math.pi * f * sine_fit(t, x, f))
        key = f"f{f:.2f}"
        rows.append(
            {
                "frequency_Hz": f,
                "amplitude_mm": float(np.median(amps)),
                "amplitude_mm_paper": _reference(ref, f"table1_amplitude_{key}"),
                "max_speed_m_s": float(np.median(speeds)),
                "fitted_speed_m_s": float(np.median(fitted)),
                "max_speed_m_s_paper": _reference(ref, f"table1_speed_{key}"),
                "tests": len(amps),
            }
        )
    return pd.DataFrame(rows)
