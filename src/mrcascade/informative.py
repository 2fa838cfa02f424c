"""An informative identification protocol (ours, not the paper's): what the controllers ask of the models.

The paper's tests hold the current constant over +-52 mm sinusoidal strokes.  Under control the current
changes every sample, and on the seat the piston moves a few millimetres, mostly slower than 0.1 m/s, near
lock-up.  Every test here is one piston stroke (a small or large sinusoid, a constant-speed stroke with
reversals, or a band-limited random stroke like a seat's) under one current programme (random steps, or a
random-phase multisine within the driver's bandwidth), every stroke with every programme, all generated on
the virtual testbed through the same data-acquisition chain as the paper's protocol.  Each stroke starts at
rest: the sinusoids and the random stroke at mid-stroke with their amplitude ramped in, the constant-speed
strokes at a turning point (as the current-step tests).  Random draws are seeded from the configured seed
and the test id (the stroke's from its name).  The tests' ``kind`` is ``informative``.  See
``docs/identification_study.md``.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .data import DamperData
from .settings import InformativeProtocolSettings
from .signals import Excitation, constant_speed_stroke, ramped_sine, sample_times
from .testbed.rig import Testbed

__all__ = ["CurrentProgramme", "InformativeProtocol", "Stroke", "generate_informative", "informative_excitations"]

KIND = "informative"


@dataclass(frozen=True)
class Stroke:
    """A piston stroke: ``sine`` (``amplitude_mm``, ``frequency_Hz``), ``constant_speed`` (``amplitude_mm``,
    ``speed_m_s``, ``reversal_s``) or ``random`` (``rms_mm``, ``band_Hz``: a flat-spectrum multisine)."""

    name: str
    kind: str
    amplitude_mm: float | None = None
    frequency_Hz: float | None = None
    speed_m_s: float | None = None
    reversal_s: float = 0.02
    rms_mm: float | None = None
    band_Hz: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        needed = InformativeProtocolSettings.STROKE_NEEDED
        if self.kind not in needed:
            raise ValueError(f"stroke {self.name!r}: kind must be one of {sorted(needed)}, got {self.kind!r}")
        missing = [k for k in needed[self.kind] if getattr(self, k) is None]
        if missing:
            raise ValueError(f"stroke {self.name!r}: a {self.kind} stroke needs {missing}")


@dataclass(frozen=True)
class CurrentProgramme:
    """A current command: ``steps`` (a level uniform in ``range_A``, held for a time uniform in ``hold_s``) or
    ``multisine`` (``lines`` random-phase sines of equal amplitude spread log-evenly over ``band_Hz`` about
    the middle of ``range_A``, its peak 1.25 times the half-range, clipped to the range: the command
    saturates now and then, as under control)."""

    name: str
    kind: str
    range_A: tuple[float, float] = (0.0, 1.0)
    hold_s: tuple[float, float] | None = None
    band_Hz: tuple[float, float] | None = None
    lines: int = 30

    def __post_init__(self) -> None:
        needed = InformativeProtocolSettings.CURRENT_NEEDED
        if self.kind not in needed:
            raise ValueError(f"current programme {self.name!r}: kind must be steps or multisine, got {self.kind!r}")
        missing = [k for k in needed[self.kind] if getattr(self, k) is None]
        if missing:
            raise ValueError(f"current programme {self.name!r}: a {self.kind} programme needs {missing}")


@dataclass(frozen=True)
class InformativeProtocol:
    """Every stroke under every current programme, each test ``duration_s`` long, the stroke's amplitude
    ramped in over ``ramp_s``."""

    duration_s: float
    ramp_s: float
    strokes: tuple[Stroke, ...]
    currents: tuple[CurrentProgramme, ...]

    @classmethod
    def from_settings(cls, s: InformativeProtocolSettings) -> InformativeProtocol:
        """From the typed ``identification_study.protocol`` settings (mappings per stroke and programme)."""

        def spec(m) -> dict:
            return {k: tuple(v) if isinstance(v, list | tuple) else v for k, v in m.items()}

        strokes = tuple(Stroke(name, **spec(m)) for name, m in s.strokes.items())
        currents = tuple(CurrentProgramme(name, **spec(m)) for name, m in s.currents.items())
        return cls(float(s.duration_s), float(s.ramp_s), strokes, currents)


def test_id(stroke: Stroke, current: CurrentProgramme) -> str:
    return f"info_{stroke.name}_{current.name}"


def _envelope(t: np.ndarray, ramp_s: float) -> tuple[np.ndarray, np.ndarray]:
    env, denv = np.ones_like(t), np.zeros_like(t)
    if ramp_s > 0:
        m = t < ramp_s
        phase = 0.5 * math.pi * t[m] / ramp_s
        env[m] = np.sin(phase) ** 2
        denv[m] = math.pi / ramp_s * np.sin(phase) * np.cos(phase)
    return env, denv


def multisine(t: np.ndarray, band_Hz: Sequence[float], lines: int, rng: np.random.Generator):
    """A zero-mean multisine of ``lines`` equal sines log-evenly over ``band_Hz`` with random phases, scaled to
    unit RMS, and its time derivative [1/s]."""
    f = np.geomspace(float(band_Hz[0]), float(band_Hz[1]), int(lines))
    phase = rng.uniform(0, 2 * math.pi, f.size)
    arg = 2 * math.pi * f[None, :] * t[:, None] + phase
    s, ds = np.sin(arg).sum(axis=1), (2 * math.pi * f * np.cos(arg)).sum(axis=1)
    scale = 1.0 / math.sqrt(f.size / 2.0)
    return s * scale, ds * scale


def stroke_motion(stroke: Stroke, t: np.ndarray, ramp_s: float, rng: np.random.Generator):
    """Displacement [m] and velocity [m/s] of ``stroke`` at the times ``t`` [s]."""
    if stroke.kind == "sine":
        return ramped_sine(t, stroke.amplitude_mm * 1e-3, stroke.frequency_Hz, ramp_s)
    if stroke.kind == "constant_speed":  # from rest at the bottom turning point, as the current-step tests (E12)
        return constant_speed_stroke(t, stroke.speed_m_s, stroke.amplitude_mm * 1e-3, stroke.reversal_s)
    s, ds = multisine(t, stroke.band_Hz, 30, rng)
    env, denv = _envelope(t, ramp_s)
    a = stroke.rms_mm * 1e-3
    return a * env * s, a * (denv * s + env * ds)


def current_command(prog: CurrentProgramme, t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The current command [A] of ``prog`` at the times ``t`` [s]."""
    lo, hi = (float(v) for v in prog.range_A)
    if prog.kind == "multisine":
        s, _ = multisine(t, prog.band_Hz, prog.lines, rng)
        return np.clip(0.5 * (lo + hi) + 0.5 * (hi - lo) * s / max(np.abs(s).max(), 1e-12) * 1.25, lo, hi)
    out = np.empty_like(t)
    k = 0
    while k < t.size:
        end = max(int(np.searchsorted(t, t[k] + rng.uniform(*prog.hold_s))), k + 1)
        out[k:end] = rng.uniform(lo, hi)
        k = end
    return out


def informative_excitations(protocol: InformativeProtocol, rate_Hz: float, seed: int) -> list[Excitation]:
    """Every stroke under every current programme (``test_id`` ``info_{stroke}_{programme}``)."""
    t = sample_times(protocol.duration_s, rate_Hz)
    out = []
    for stroke in protocol.strokes:
        for prog in protocol.currents:
            tid = test_id(stroke, prog)
            rng = np.random.default_rng([seed, 6, zlib.crc32(tid.encode())])
            x, v = stroke_motion(stroke, t, protocol.ramp_s, np.random.default_rng([seed, 7, zlib.crc32(
                stroke.name.encode())]))  # the same stroke under every programme  # fmt: skip
            amp = stroke.amplitude_mm * 1e-3 if stroke.amplitude_mm is not None else math.nan
            freq = stroke.frequency_Hz if stroke.kind == "sine" else math.nan
            meta = {"frequency_Hz": freq, "amplitude_m": amp, "current_level_A": math.nan}
            out.append(Excitation(tid, KIND, t.copy(), x, v, current_command(prog, t, rng), meta))
    return out


def generate_informative(testbed: Testbed, protocol: InformativeProtocol, seed: int) -> DamperData:
    """The informative protocol's data at room temperature (every test from ambient), measured as the
    paper's protocol is."""
    exc = informative_excitations(protocol, testbed.sensors.rate_Hz, seed)
    return testbed.run(exc, "room", seed, testbed.thermal.ambient_C)
