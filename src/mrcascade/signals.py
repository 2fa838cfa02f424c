"""Excitation signals: piston strokes and coil-current programmes.

An :class:`Excitation` is what a test rig imposes on the damper at the DAQ
rate: piston displacement and velocity (true, not measured) and the current
command.  Later stages add force references and road profiles here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Excitation:
    """Imposed motion and current of one test, sampled at the DAQ rate.

    Attributes
    ----------
    test_id : str
        Identifier, unique within a data set.
    kind : str
        ``"sine"``, ``"current_steps"`` or ``"heating"``.
    time_s, displacement_m, velocity_m_s, current_cmd_A : numpy.ndarray
        Time [s], piston displacement [m] and velocity [m/s], current command [A].
    meta : dict
        ``frequency_Hz``, ``amplitude_m``, ``current_level_A`` (NaN where not applicable).
    """

    test_id: str
    kind: str
    time_s: np.ndarray
    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    current_cmd_A: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.time_s)
        if n < 2:
            raise ValueError(f"{self.test_id}: an excitation needs at least 2 samples, got {n}")
        for name in ("displacement_m", "velocity_m_s", "current_cmd_A"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{self.test_id}: {name} has {len(getattr(self, name))} samples, time has {n}")


def sample_times(duration_s: float, rate_Hz: float) -> np.ndarray:
    """Sample instants ``0, 1/rate, ...`` up to and including ``duration_s`` [s]."""
    n = round(duration_s * rate_Hz) + 1
    return np.arange(n) / rate_Hz


def ramped_sine(t: np.ndarray, amplitude: float, frequency_Hz: float, ramp_s: float) -> tuple[np.ndarray, np.ndarray]:
    """``A e(t) sin(2 pi f t)`` and its exact time derivative, the envelope ``e`` rising as
    ``sin(pi t / (2 T_r))**2`` over the first ``ramp_s`` = ``T_r`` seconds and 1 afterwards.

    Parameters
    ----------
    t : numpy.ndarray
        Time [s].
    amplitude : float
        ``A``, in the signal's unit (e.g. [m]).
    frequency_Hz : float
        ``f`` [Hz].
    ramp_s : float
        Ramp-in duration [s]; 0 starts at full amplitude.

    Returns
    -------
    tuple of numpy.ndarray
        The signal and its derivative [unit, unit/s].
    """
    w = 2 * math.pi * frequency_Hz
    env, denv = np.ones_like(t), np.zeros_like(t)
    if ramp_s > 0:
        m = t < ramp_s
        phase = 0.5 * math.pi * t[m] / ramp_s
        env[m] = np.sin(phase) ** 2
        denv[m] = math.pi / ramp_s * np.sin(phase) * np.cos(phase)
    return amplitude * env * np.sin(w * t), amplitude * (denv * np.sin(w * t) + env * w * np.cos(w * t))


def sine_stroke(
    test_id: str,
    frequency_Hz: float,
    amplitude_m: float,
    current_A: float,
    cycles: float,
    rate_Hz: float,
    kind: str = "sine",
    ramp_cycles: float = 0.0,
) -> Excitation:
    """Sinusoidal stroke ``x = A e(t) sin(2 pi f t)`` from mid-stroke at a constant current.

    The envelope ``e`` rises as ``sin(pi t / (2 T_r))**2`` over the first
    ``ramp_cycles`` cycles ``T_r`` and is 1 afterwards, so the piston starts at
    rest (a real actuator cannot jump to full speed); ``cycles`` full-amplitude
    cycles follow the ramp.

    Parameters
    ----------
    frequency_Hz : float
        Stroke frequency [Hz].
    amplitude_m : float
        Stroke amplitude [m]; the peak speed is ``2 pi f A`` [m/s].
    current_A : float
        Constant current command [A].
    cycles : float
        Number of stroke cycles [-].
    rate_Hz : float
        Sample rate [Hz].
    ramp_cycles : float
        Duration of the amplitude ramp-in, in stroke cycles [-]; 0 starts at full speed.
    """
    t = sample_times((cycles + ramp_cycles) / frequency_Hz, rate_Hz)
    x, v = ramped_sine(t, amplitude_m, frequency_Hz, ramp_cycles / frequency_Hz)
    return Excitation(
        test_id,
        kind,
        t,
        x,
        v,
        np.full_like(t, current_A),
        {"frequency_Hz": frequency_Hz, "amplitude_m": amplitude_m, "current_level_A": current_A},
    )


def constant_speed_stroke(
    t: np.ndarray, speed_m_s: float, amplitude_m: float, reversal_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Back-and-forth stroke at constant speed between ``-A`` and ``+A`` with smooth reversals.

    The velocity is ``+speed`` or ``-speed`` and reverses along a half cosine
    lasting ``reversal_s`` [s] (finite actuator acceleration, peak
    ``pi*speed/reversal_s``).  Starts at rest at the bottom turning point.

    Returns
    -------
    displacement_m, velocity_m_s : numpy.ndarray
    """
    # One period: reversal at the bottom, constant rise, reversal at the top, constant fall.
    # Travel of a half-cosine reversal from -v to +v is zero, so each constant-speed
    # leg covers the full 2A.
    leg = 2 * amplitude_m / speed_m_s
    period = 2 * (leg + reversal_s)
    tau = np.mod(t + 0.5 * reversal_s, period)  # t = 0 in the middle of a bottom reversal: at rest
    v = np.empty_like(t)
    # bottom reversal, [0, reversal_s): -v -> +v
    m = tau < reversal_s
    v[m] = -speed_m_s * np.cos(math.pi * tau[m] / reversal_s)
    m = (tau >= reversal_s) & (tau < reversal_s + leg)
    v[m] = speed_m_s
    m = (tau >= reversal_s + leg) & (tau < 2 * reversal_s + leg)
    v[m] = speed_m_s * np.cos(math.pi * (tau[m] - reversal_s - leg) / reversal_s)
    m = tau >= 2 * reversal_s + leg
    v[m] = -speed_m_s
    # Exact displacement of that velocity profile.
    x = np.empty_like(t)
    a = amplitude_m
    r = reversal_s
    m = tau < r
    # the bottom reversal spans [-A - d, -A] around the turning point; d = v r / pi
    d = speed_m_s * r / math.pi
    x[m] = -a - d * np.sin(math.pi * tau[m] / r)
    m = (tau >= r) & (tau < r + leg)
    x[m] = -a + speed_m_s * (tau[m] - r)
    m = (tau >= r + leg) & (tau < 2 * r + leg)
    x[m] = a + d * np.sin(math.pi * (tau[m] - r - leg) / r)
    m = tau >= 2 * r + leg
    x[m] = a - speed_m_s * (tau[m] - 2 * r - leg)
    return x, v


def random_current_steps(
    t: np.ndarray,
    levels_A: np.ndarray,
    hold_range_s: tuple[float, float],
    rng: np.random.Generator,
) -> np.ndarray:
    """Piecewise-constant current command: levels drawn from ``levels_A`` [A], each held for
    a time drawn uniformly from ``hold_range_s`` [s]; consecutive levels differ."""
    levels = np.asarray(levels_A, dtype=float)
    out = np.empty_like(t)
    k = 0
    current = levels[rng.integers(len(levels))]
    while k < len(t):
        hold = rng.uniform(*hold_range_s)
        end = np.searchsorted(t, t[k] + hold)
        end = max(end, k + 1)
        out[k:end] = current
        k = end
        if len(levels) > 1:
            choices = levels[levels != current]
            current = choices[rng.integers(len(choices))]
    return out


def current_step_test(
    test_id: str,
    speed_m_s: float,
    amplitude_m: float,
    reversal_s: float,
    duration_s: float,
    levels_A,
    hold_range_s: tuple[float, float],
    rate_Hz: float,
    rng: np.random.Generator,
) -> Excitation:
    """Random current steps while the piston moves at constant speed in both directions.

    This excites the force-response dynamics (the 0.16-1.66 Hz sinusoids cannot
    reveal a mode near 120 Hz); each current step is a step input to the
    force lag on a constant-speed leg.
    """
    t = sample_times(duration_s, rate_Hz)
    x, v = constant_speed_stroke(t, speed_m_s, amplitude_m, reversal_s)
    i = random_current_steps(t, np.asarray(levels_A), hold_range_s, rng)
    return Excitation(
        test_id, "current_steps", t, x, v, i,
        {"frequency_Hz": math.nan, "amplitude_m": amplitude_m, "current_level_A": math.nan},
    )  # fmt: skip
