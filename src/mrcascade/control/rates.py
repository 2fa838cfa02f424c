"""The rates of the closed loops: control steps per model sample, and the law's gains at another rate."""

from __future__ import annotations

import math

import numpy as np

from .triple_step import TripleStepGains, error_poles

__all__ = ["gains_at_rate", "model_rate_factor", "steps_per_period"]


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


def steps_per_period(period_s: float, step_s: float, what: str) -> int:
    """Whole simulation steps of ``step_s`` [s] in one ``period_s`` [s] (>= 1); raises naming ``what``."""
    steps = float(period_s) / float(step_s)
    if not (math.isfinite(steps) and abs(steps - round(steps)) <= 1e-6 * max(1.0, steps) and round(steps) >= 1):
        raise ValueError(f"{what}: its period {period_s:g} s is not a whole number of {step_s:g} s steps")
    return round(steps)


def gains_at_rate(gains: TripleStepGains, form: str, from_rate_Hz: float, to_rate_Hz: float) -> TripleStepGains:
    """Gains whose sampled error dynamics at ``to_rate_Hz`` have the z-plane poles of ``gains`` at ``from_rate_Hz``.

    Every continuous error pole ``s`` of ``gains`` (:func:`~mrcascade.control.triple_step.error_poles`) is
    scaled by ``to_rate_Hz / from_rate_Hz``, so that ``s dt`` and hence ``z = exp(s dt)`` stay the same; the
    gains are recovered from the characteristic polynomial ``s^3 + kd s^2 + kp s + ki`` of the scaled poles.
    For the corrected form (``kp = k0 + 1 + k1 k2``, ``ki = k0 k2``, ``kd = k1 + k2``) ``k2`` is a root of
    ``k2^3 - kd k2^2 + (kp - 1) k2 - ki``; of the roots giving positive gains the one nearest the scaled
    ``k2`` is taken (the design keeps its structure).  See ``docs/triple_step.md``.

    Raises
    ------
    ValueError
        For the printed form, or when no root gives positive gains.
    """
    if form != "corrected":
        raise ValueError(f"gains can be mapped for the corrected form only, got {form!r}")
    ratio = float(to_rate_Hz) / float(from_rate_Hz)
    if not (math.isfinite(ratio) and ratio > 0):
        raise ValueError(f"the rates must be positive and finite, got {from_rate_Hz} and {to_rate_Hz}")
    poly = np.real(np.poly(error_poles(gains, form) * ratio))
    kd, kp, ki = poly[1], poly[2], poly[3]
    candidates = []
    for root in np.roots([1.0, -kd, kp - 1.0, -ki]):
        if abs(root.imag) > 1e-9 * max(1.0, abs(root)):
            continue
        k2 = float(root.real)
        k1, k0 = kd - k2, (ki / k2 if k2 != 0 else -1.0)
        if k0 > 0 and k1 > 0 and k2 > 0:
            candidates.append((abs(k2 - gains.k2 * ratio), TripleStepGains(k0, k1, k2)))
    if not candidates:
        raise ValueError(f"no positive gains have the poles of {gains} at {to_rate_Hz:g} Hz")
    return min(candidates, key=lambda c: c[0])[1]
