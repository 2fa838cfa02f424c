"""Linear analysis of the triple-step law on the identified linear block: poles and the control rate.

Both tables are computed with python-control from the law and the plant (3) with exact
states; they show why the corrected law is the default and why the loop must run well above
the 1 kHz DAQ rate (ERRATA.md, E21).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import control
import numpy as np
import pandas as pd

from .closed_loops import closed_loop, sampled_closed_loop
from .triple_step import FORMS, OUTPUT_GAINS, PlantModel, TripleStepGains, TripleStepLaw


def _fmt_poles(poles: np.ndarray) -> str:
    return " ".join(f"{complex(p).real:.6g}{complex(p).imag:+.6g}j" for p in sorted(poles, key=lambda z: z.real))


def _gains_text(gains: TripleStepGains) -> str:
    return f"k0={gains.k0:.6g} k1={gains.k1:.6g} k2={gains.k2:.6g}"


def pole_table(plant: PlantModel, gains: TripleStepGains, designs: Mapping[str, TripleStepGains] | None = None,
               ) -> pd.DataFrame:  # fmt: skip
    """Continuous closed-loop poles [rad/s] of the plant under every variant of the law with the paper's
    ``gains``, and under the corrected law with each further design of ``designs`` (name -> gains).

    Columns: ``design`` (``paper`` or the name), ``gains``, ``form`` and ``output_gain`` (corrected or printed),
    ``poles`` (sorted by real part), ``max_real_part_rad_s`` and ``stable``.
    """
    cases = [("paper", gains, form, out) for form in FORMS for out in OUTPUT_GAINS]
    cases += [(name, g, "corrected", "corrected") for name, g in (designs or {}).items()]
    rows = []
    for name, g, form, out in cases:
        poles = np.asarray(control.poles(closed_loop(plant, g, form, out)))
        rows.append({
            "design": name, "gains": _gains_text(g), "form": form, "output_gain": out, "poles": _fmt_poles(poles),
            "max_real_part_rad_s": float(poles.real.max()), "stable": bool(poles.real.max() < 0),
        })  # fmt: skip
    return pd.DataFrame(rows)


def reference_signals(t: np.ndarray, amplitude_N: float, frequency_Hz: float) -> np.ndarray:
    """``y* = A sin(2 pi f t)`` and its first two derivatives, shape (3, n) [N, N/s, N/s^2]."""
    w = 2 * np.pi * frequency_Hz
    return np.vstack(
        [amplitude_N * np.sin(w * t), amplitude_N * w * np.cos(w * t), -amplitude_N * w**2 * np.sin(w * t)]
    )


def rate_table(
    plant: PlantModel, gains: TripleStepGains, rates_Hz: Sequence[float], *, amplitude_N: float, frequency_Hz: float,
    duration_s: float, settle_s: float, form: str = "corrected", output_gain: str = "corrected", design: str = "paper",
) -> pd.DataFrame:  # fmt: skip
    """The sampled law (zero-order hold, exact states) on the plant at each control rate.

    Columns: ``design`` (the name of ``gains``), ``rate_Hz``, ``spectral_radius`` (largest closed-loop pole
    magnitude, < 1 when stable), ``stable``, and for a stable loop the largest tracking error [N] of the
    sinusoidal reference after ``settle_s`` [s], from rest (NaN when unstable).
    """
    rows = []
    for rate in rates_Hz:
        law = TripleStepLaw(plant=plant, gains=gains, dt=1.0 / rate, form=form, output_gain=output_gain)
        sys = sampled_closed_loop(law)
        radius = float(np.abs(np.asarray(control.poles(sys))).max())
        err = np.nan
        if radius < 1.0:
            t = np.arange(round(duration_s * rate)) / rate
            resp = control.forced_response(sys, T=t, U=reference_signals(t, amplitude_N, frequency_Hz))
            e1 = np.asarray(resp.outputs)[1]
            err = float(np.max(np.abs(e1[t >= settle_s])))
        rows.append({"design": design, "rate_Hz": float(rate), "spectral_radius": radius, "stable": radius < 1.0,
                     "max_error_N": err})  # fmt: skip
    return pd.DataFrame(rows)


__all__ = ["pole_table", "rate_table", "reference_signals"]
