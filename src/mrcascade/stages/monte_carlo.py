"""Stage 5 entry points: the Monte Carlo seeds (one shard of seeds per job), their gathering, and the tables of
Sections 4 and 5 with their statistics over the seeds."""

from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd

from ..control.section4_seeds import five_frequency_seed_rows, table2_seed_rows
from ..data import atomic_write
from ..seat.experiments import PAPER_TABLES, TRACKING_MEASURES, comfort_table, paper_table
from ..seat.seeds import seat_seed_rows, seed_testbeds, sweep_seed_rows
from ..seeds import with_statistics
from ..settings import FiveFrequencySettings, MonteCarloSettings, ReferenceSettings, from_mapping
from ..tables import read_reference_values, reference, write_table
from ..testbed.uncertainty import ParameterUncertainty
from .seat import read_passive_choice, rig_setup, seat_settings, temperatures
from .simulation import tracking_setup

log = logging.getLogger(__name__)

STUDIES: tuple[str, ...] = ("table2", "five_frequency", "seat", "temperature_sweep")
TABLE2_MEASURES = ("max_error_kN", "error_pct", "mse_kN2", "max_error_in_band_kN", "outside_band_pct")
COMFORT_MEASURES = ("wk_rms_accel_m_s2", "vdv_m_s175", "peak_stroke_m", "max_error_kN", "mse_kN2")


def monte_carlo_settings(params) -> MonteCarloSettings:
    return from_mapping(MonteCarloSettings, params.monte_carlo, "monte_carlo")


def shard(input, output, params) -> None:
    """Every seed of shard ``params.shard``: the Section 4 simulations (sensor noise) and the seat experiments and
    temperature sweep (road, noise and testbed drawn per seed), one row of measures per seed and run."""
    mc = monte_carlo_settings(params)
    seeds = mc.shard_seeds(int(params.shard))
    base_seed = int(params.seed)
    sim = params.simulation
    section4 = tracking_setup(input, params)
    references = {n: from_mapping(ReferenceSettings, s, f"simulation.references.{n}")
                  for n, s in sim["references"].items()}  # fmt: skip
    five = from_mapping(FiveFrequencySettings, sim["five_frequency"], "simulation.five_frequency")
    clock = time.perf_counter()
    motion = pd.read_csv(input.section4_motion)
    chosen = motion[motion["chosen"]]
    leads = dict(zip(chosen["signal"], chosen["lead_ms"], strict=True))
    five_leads = pd.read_csv(input.five_frequency).groupby("frequency_Hz")["lead_ms"].first().to_dict()
    rows = [*table2_seed_rows(section4, references, leads, float(sim["noise_N"]), base_seed, seeds),
            *five_frequency_seed_rows(section4, five, five_leads, float(sim["noise_N"]), base_seed, seeds)]  # fmt: skip
    log.info("Section 4 seeds: %.1f s", time.perf_counter() - clock)
    setup = rig_setup(input, params)
    seat = seat_settings(params)
    temps = temperatures(setup.testbed, input.hot_state)
    beds = seed_testbeds(setup.testbed, ParameterUncertainty.load(input.uncertainty), base_seed, seeds)
    rate = float(params.control["rate_Hz"])
    clock = time.perf_counter()
    frames = [pd.DataFrame(rows),
              seat_seed_rows(setup, seat.roads, rate, temps, base_seed, seeds, read_passive_choice(input.passive), beds,
                             seat.demand_definition, mc.batch_runs)]  # fmt: skip
    log.info("seat seeds: %.1f s", time.perf_counter() - clock)
    clock = time.perf_counter()
    name = seat.temperature_sweep.road
    grid = np.linspace(temps["room"], temps["hot"], seat.temperature_sweep.steps)
    frames.append(sweep_seed_rows(setup, name, seat.roads[name], rate, grid, base_seed, seeds, beds,
                                  seat.demand_definition, mc.batch_runs))  # fmt: skip
    log.info("temperature-sweep seeds: %.1f s", time.perf_counter() - clock)
    out = pd.concat(frames, ignore_index=True)
    log.info("shard %s: seeds %s, %d rows", params.shard, seeds, len(out))
    with atomic_write(output[0]) as tmp:
        out.to_parquet(tmp, index=False)


def gather(input, output, params) -> None:
    """Every shard's rows in one table, ordered by study and seed: ``monte_carlo.csv``."""
    mc = pd.concat([pd.read_parquet(p) for p in input.shards], ignore_index=True)
    rank = {s: k for k, s in enumerate(STUDIES)}
    mc = mc.assign(_rank=mc["study"].map(rank)).sort_values(["_rank", "seed"], kind="stable").drop(columns="_rank")
    expected = monte_carlo_settings(params).seeds
    if mc["seed"].nunique() != expected:
        raise ValueError(f"the shards hold {mc['seed'].nunique()} seeds, monte_carlo.seeds is {expected}")
    lead = ["study", "seed", "condition", "road", "signal", "frequency_Hz", "temperature_C", "controller",
            "passive_current_A"]  # fmt: skip
    write_table(mc[[c for c in lead if c in mc] + [c for c in mc if c not in lead]], output[0])


def _with_paper(table: pd.DataFrame, values: dict[str, float | None], measures=("max_error_kN", "mse_kN2")):
    """The paper's values (``paper_<m>``) and the ratio of our median to them (``ratio_<m>``)."""
    for m in measures:
        table[f"paper_{m}"] = values[m]
        table[f"ratio_{m}"] = table[f"{m}_median"] / table[f"paper_{m}"]
    return table


def seed_tables(input, output, params) -> None:
    """Tables 2-6, the five-frequency table, the ride-comfort table and the temperature sweep: the nominal
    values, the median and the 5-95 % range over the seeds, and (Tables 2-6) the paper's values with the ratio
    of our median to them."""
    mc = pd.read_csv(input.monte_carlo)
    ref = read_reference_values(input.reference)
    table2 = with_statistics(pd.read_csv(input.table2), mc, "table2.csv", TABLE2_MEASURES)
    for q in ("max_error_kN", "mse_kN2"):
        table2[f"ratio_{q}"] = table2[f"{q}_median"] / table2[f"paper_{q}"]
    write_table(table2, output.table2)
    write_table(with_statistics(pd.read_csv(input.five_frequency), mc, "five_frequency.csv",
                                ("max_error_kN", "error_pct", "mse_kN2")), output.five_frequency)  # fmt: skip
    rows = pd.read_csv(input.seat)
    roads = list(params.table_roads)
    for key, (condition, lower) in PAPER_TABLES.items():
        table = with_statistics(paper_table(rows, condition, lower, roads), mc, f"{key}.csv", TRACKING_MEASURES, roads)
        paper = {"max_error_kN": [reference(ref, f"{key}_{r}_max_error") for r in table["road"]],
                 "mse_kN2": [reference(ref, f"{key}_{r}_mse") for r in table["road"]]}  # fmt: skip
        write_table(_with_paper(table, paper), getattr(output, key))
    write_table(with_statistics(comfort_table(rows), mc, "ride_comfort.csv", COMFORT_MEASURES), output.comfort)
    write_table(with_statistics(pd.read_csv(input.sweep), mc, "temperature_sweep.csv", ("max_error_kN", "mse_kN2")),
                output.sweep)  # fmt: skip
