"""The seat experiments and the temperature sweep repeated over Monte Carlo seeds.

Seed ``s`` draws its own random-road realisation, its own load-cell noise and its own testbed: the calibrated
damper's parameters drawn from the calibration's uncertainty (:mod:`mrcascade.testbed.uncertainty`), while the
models stay the ones identified on the nominal testbed.  The runs of one experiment go through the rig in
batches over the seeds; every run gives one row of measures (``docs/monte_carlo.md``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from ..settings import RoadSettings
from ..testbed.rig import Testbed
from ..testbed.uncertainty import ParameterUncertainty
from .experiments import MEASURE_OUTPUTS, TRACKING_MEASURES, RigSetup, build_roads, experiments, run_measures, stream
from .passive import PassiveChoice

__all__ = ["SWEEP_CONTROLLERS", "seat_seed_rows", "seed_testbeds", "sweep_seed_rows"]

SWEEP_CONTROLLERS: tuple[str, ...] = ("olc_im", "cascade")  # the temperature sweep's seeds: the paper's two


def seed_testbeds(nominal: Testbed, uncertainty: ParameterUncertainty | None, base_seed: int,
                  seeds: Sequence[int]) -> dict[int, Testbed]:  # fmt: skip
    """The testbed of each seed: the nominal one with its damper drawn from ``uncertainty`` (None: nominal)."""
    if uncertainty is None:
        return dict.fromkeys(seeds, nominal)
    return {s: uncertainty.draw(nominal, np.random.default_rng(stream(str(base_seed), "testbed", str(s))))
            for s in seeds}  # fmt: skip


def _chunks(items: Sequence, size: int):
    for k in range(0, len(items), size):
        yield items[k : k + size]


def seat_seed_rows(setup: RigSetup, roads: Mapping[str, RoadSettings], rate_Hz: float,
                   temperatures: Mapping[str, float], base_seed: int, seeds: Sequence[int], choice: PassiveChoice,
                   testbeds: Mapping[int, Testbed], headline: str, batch_runs: int) -> pd.DataFrame:  # fmt: skip
    """One row per seed and experiment (:func:`~mrcascade.seat.experiments.experiments`): ``study = "seat"``,
    ``seed``, ``condition``, ``road``, ``controller``, ``passive_current_A`` and the measures of
    :func:`~mrcascade.seat.experiments.run_measures`."""
    realisations = {s: build_roads(roads, rate_Hz, base_seed, draw=s) for s in seeds}
    bases = {(s, name): setup.base_motion(road) for s, rr in realisations.items() for name, road in rr.items()}
    rows = []
    for e in experiments(list(roads), choice.fixed_A, choice.best_A):
        n = realisations[seeds[0]][e.road].time_s.size
        for chunk in _chunks(list(seeds), batch_runs):
            noise = setup.noise([stream(str(base_seed), "seed", str(s), e.condition, e.road, e.controller)
                                 for s in chunk], n)  # fmt: skip
            resp = setup.run([bases[(s, e.road)] for s in chunk], e.lower, temperatures[e.condition], noise,
                             testbeds=[testbeds[s] for s in chunk], passive_current_A=e.passive_current_A,
                             outputs=MEASURE_OUTPUTS)  # fmt: skip
            for s, m in zip(chunk, run_measures(resp, roads[e.road].settle_s, headline), strict=True):
                rows.append({"study": "seat", "seed": int(s), "condition": e.condition, "road": e.road,
                             "controller": e.controller, "passive_current_A": e.passive_current_A, **m})  # fmt: skip
    return pd.DataFrame(rows)


def sweep_seed_rows(setup: RigSetup, road_name: str, road: RoadSettings, rate_Hz: float, temperatures_C,
                    base_seed: int, seeds: Sequence[int], testbeds: Mapping[int, Testbed], headline: str,
                    batch_runs: int) -> pd.DataFrame:  # fmt: skip
    """The temperature sweep per seed: one row per seed, temperature and each of the paper's two lower levels
    (OLC-IM and the cascade, the controllers its claims compare; ``study = "temperature_sweep"``) with the
    tracking measures."""
    temps = [float(T) for T in np.asarray(temperatures_C, dtype=float)]
    bases = {s: setup.base_motion(build_roads({road_name: road}, rate_Hz, base_seed, draw=s)[road_name]) for s in seeds}
    cases = [(s, T) for s in seeds for T in temps]
    n = bases[seeds[0]].time_s.size
    rows = []
    for lower in SWEEP_CONTROLLERS:
        for chunk in _chunks(cases, batch_runs):
            noise = setup.noise([stream(str(base_seed), "sweep-seed", str(s), f"{T:.6g}", lower) for s, T in chunk], n)
            resp = setup.run([bases[s] for s, _ in chunk], lower, [T for _, T in chunk], noise,
                             testbeds=[testbeds[s] for s, _ in chunk], outputs=MEASURE_OUTPUTS)  # fmt: skip
            for (s, T), m in zip(chunk, run_measures(resp, road.settle_s, headline), strict=True):
                rows.append({"study": "temperature_sweep", "seed": int(s), "temperature_C": T, "controller": lower,
                             **{q: m[q] for q in TRACKING_MEASURES}})  # fmt: skip
    return pd.DataFrame(rows)
