"""The Section 4 simulations repeated over Monte Carlo seeds.

Section 4's plant is the identified Hammerstein model itself, so a seed has only one source of randomness
here: the force sensor's noise (``simulation.noise_N``, the testbed's load cell).  Each reference keeps the
piston motion chosen for the nominal run (its velocity lead, ``leads_ms``); every controller tracks it once
per seed, the seeds of one controller in one batched engine call (``docs/monte_carlo.md``).
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence

import numpy as np

from ..settings import FiveFrequencySettings, ReferenceSettings
from .lower import tracking_controllers
from .section4 import PAPER_ORDER, TrackingCase, TrackingSetup, achievable_band, piston_motion

__all__ = ["five_frequency_seed_rows", "table2_seed_rows"]


def _stream(*names) -> int:
    return zlib.crc32("/".join(str(n) for n in names).encode())


def _reference_rows(setup: TrackingSetup, signal: str, spec: Mapping, duration_s: float, settle_s: float,
                    lead_ms: float, noise_N: float, base_seed: int, seeds: Sequence[int],
                    controllers: Sequence[str]) -> list[dict]:  # fmt: skip
    """One row per seed and controller: the Table 2 measures of one reference under that seed's noise, along
    the nominal run's piston motion (velocity lead ``lead_ms`` [ms])."""
    t = np.arange(round(duration_s / setup.law.dt)) * setup.law.dt
    m = setup.motion_settings
    motion = piston_motion(spec, t, peak_speed_m_s=float(m.peak_speed_m_s), lead_s=1e-3 * float(lead_ms),
                           max_stroke_m=float(m.max_stroke_m))  # fmt: skip
    opts = setup.engine_options
    lo, hi = achievable_band(setup.forward_net, setup.linear, setup.law, setup.model_rate_factor, motion,
                             i_range_A=opts["i_range_A"], network_update=opts["network_update"])  # fmt: skip
    window = t >= settle_s
    base = float(setup.percent_base_N)
    rows = []
    for controller in controllers:
        noise = np.vstack([float(noise_N) * np.random.default_rng(_stream(base_seed, "section4", signal, controller, s))
                           .standard_normal(t.size) for s in seeds])  # fmt: skip
        resp = setup.run(spec, t, motion, controller, noise_N=noise)
        case = TrackingCase(signal, controller, t, motion, lo, hi, resp, window)
        for j, s in enumerate(seeds):
            rows.append({"seed": int(s), "controller": controller, **case.metrics(base, run=j)})
    return rows


def table2_seed_rows(setup: TrackingSetup, references: Mapping[str, ReferenceSettings], leads_ms: Mapping[str, float],
                     noise_N: float, base_seed: int, seeds: Sequence[int]) -> list[dict]:  # fmt: skip
    """Table 2 per seed: ``study = "table2"``, ``seed``, ``signal``, ``controller`` and the measures (``leads_ms``:
    the nominal run's lead of each reference)."""
    controllers = tracking_controllers(PAPER_ORDER)
    rows = []
    for signal, r in references.items():
        for row in _reference_rows(setup, signal, r.spec(), r.duration_s, r.settle_s, leads_ms[signal], noise_N,
                                   base_seed, seeds, controllers):  # fmt: skip
            rows.append({"study": "table2", "signal": signal, **row})
    return rows


def five_frequency_seed_rows(setup: TrackingSetup, study: FiveFrequencySettings, leads_ms: Mapping[float, float],
                             noise_N: float, base_seed: int, seeds: Sequence[int]) -> list[dict]:  # fmt: skip
    """The five-frequency study per seed: ``study = "five_frequency"``, ``seed``, ``frequency_Hz``,
    ``controller`` and the measures (``leads_ms``: the nominal run's lead at each frequency)."""
    controllers = tracking_controllers(PAPER_ORDER)
    rows = []
    for f in study.frequencies_Hz:
        spec = {"kind": "sine", "amplitude_N": float(study.amplitude_N), "frequency_Hz": float(f)}
        for row in _reference_rows(setup, f"sine_{f:g}Hz", spec, study.cycles / f, study.settle_cycles / f,
                                   leads_ms[float(f)], noise_N, base_seed, seeds, controllers):  # fmt: skip
            rows.append({"study": "five_frequency", "frequency_Hz": float(f), **row})
    return rows
