"""The two rates of the closed loop: the control rate and the model rate the networks were trained at."""

from __future__ import annotations

import math

__all__ = ["model_rate_factor"]


def model_rate_factor(model_sample_time_s: float, control_rate_Hz: float) -> int:
    """Control steps per model sample, ``N = dt_m f_c`` [-]; raises unless it is a whole number >= 1.

    Parameters
    ----------
    model_sample_time_s : float
        Sample time the networks were trained at, ``dt_m`` [s].
    control_rate_Hz : float
        Control rate ``f_c`` [Hz].
    """
    steps = float(model_sample_time_s) * float(control_rate_Hz)
    if not (math.isfinite(steps) and abs(steps - round(steps)) <= 1e-6 and round(steps) >= 1):
        raise ValueError(
            f"the model sample time {model_sample_time_s:g} s must be a whole number of control steps at "
            f"{control_rate_Hz:g} Hz"
        )
    return round(steps)
