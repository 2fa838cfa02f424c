"""The passive seat at every constant current, and the two passive baselines chosen from that sweep.

:func:`passive_sweep` runs the passive damper at each current of ``seat.passive.sweep_currents_A`` on every road
at both temperatures (the nominal experiment).  :func:`passive_choice` reads two baselines off it by criteria
stated in the configuration before the run (``seat.passive``, ERRATA.md E29): the current of lowest
Wk-weighted RMS seat acceleration for each road and temperature (``passive_best``), and one fixed setting for
every road (the registered ``passive``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..roads import RoadProfile
from .experiments import CONDITIONS, MEASURE_OUTPUTS, RigSetup, run_measures, stream

__all__ = ["FIXED_CRITERIA", "PassiveChoice", "passive_choice", "passive_sweep"]

FIXED_CRITERIA: dict[str, str] = {
    # criterion -> what the fixed passive setting minimises
    "room_mean_wk_rms": "the mean over the roads of the Wk-weighted RMS seat acceleration at room temperature",
    "mean_wk_rms": "the mean over the roads and both temperatures of the Wk-weighted RMS seat acceleration",
}
SWEEP_MEASURES: tuple[str, ...] = ("rms_accel_m_s2", "wk_rms_accel_m_s2", "vdv_m_s175", "peak_stroke_m",
                                   "rms_stroke_m", "piston_speed_max_m_s")  # fmt: skip


def passive_sweep(setup: RigSetup, roads: dict[str, RoadProfile], temperatures: Mapping[str, float], seed: int,
                  currents_A: Sequence[float], settle: Mapping[str, float]) -> pd.DataFrame:  # fmt: skip
    """One row per condition, road and current [A]: the ride comfort and stroke of the passive seat (one batched
    call per condition and road, one run per current)."""
    currents = [float(i) for i in currents_A]
    rows = []
    for condition in CONDITIONS:
        for name, road in roads.items():
            base = setup.base_motion(road)
            noise = setup.noise([stream(str(seed), "passive", condition, name, f"{i:.6g}") for i in currents],
                                base.time_s.size)  # fmt: skip
            resp = setup.run([base] * len(currents), "passive", temperatures[condition], noise,
                             passive_current_A=currents, outputs=MEASURE_OUTPUTS)  # fmt: skip
            for i, m in zip(currents, run_measures(resp, settle[name], "shaped"), strict=True):
                rows.append({"condition": condition, "road": name, "current_A": i, **{q: m[q] for q in SWEEP_MEASURES}})
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class PassiveChoice:
    """The passive baselines: the fixed current [A] and the best current of each (condition, road) [A]."""

    fixed_A: float
    best_A: Mapping[tuple[str, str], float]


def passive_choice(sweep: pd.DataFrame, criterion: str) -> tuple[PassiveChoice, pd.DataFrame]:
    """The baselines of ``sweep`` (:func:`passive_sweep`) and the sweep with the columns ``best_for_road`` and
    ``fixed_setting`` (ties go to the lower current)."""
    if criterion not in FIXED_CRITERIA:
        raise ValueError(f"seat.passive.fixed_criterion must be one of {sorted(FIXED_CRITERIA)}, got {criterion!r}")
    table = sweep.sort_values(["condition", "road", "current_A"], kind="stable")
    best = {}
    for (condition, road), group in table.groupby(["condition", "road"], sort=False):
        best[(condition, road)] = float(group["current_A"].to_numpy()[np.argmin(group["wk_rms_accel_m_s2"].to_numpy())])
    pool = sweep[sweep["condition"] == "room"] if criterion == "room_mean_wk_rms" else sweep
    mean = pool.groupby("current_A")["wk_rms_accel_m_s2"].mean().sort_index()
    fixed = float(mean.index[int(np.argmin(mean.to_numpy()))])
    out = sweep.copy()
    out["best_for_road"] = [best[(c, r)] == i for c, r, i in zip(out["condition"], out["road"], out["current_A"],
                                                                   strict=True)]  # fmt: skip
    out["fixed_setting"] = out["current_A"] == fixed
    return PassiveChoice(fixed, best), out
