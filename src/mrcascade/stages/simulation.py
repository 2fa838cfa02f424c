"""Stage 3 entry points: the triple-step law on the linear block, and the Section 4 simulations on the
identified Hammerstein model (Table 2, the five-frequency study) with their recordings."""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from ..control.analysis import pole_table, rate_table
from ..control.rates import gains_at_rate, model_rate_factor
from ..control.section4 import TrackingSetup, five_frequency_study, table2_study
from ..control.triple_step import PlantModel, TripleStepGains, TripleStepLaw
from ..data import atomic_write
from ..identification.hammerstein import load_linear_block
from ..recording import write_recording
from ..settings import (
    ControllerSettings,
    FiveFrequencySettings,
    LawSettings,
    LoopSettings,
    MotionSettings,
    RateStudySettings,
    ReferenceSettings,
    from_mapping,
    pick,
)
from ..tables import read_reference_values, write_table
from .identification import forward_network, inverse_network

log = logging.getLogger(__name__)


def controller_analysis(input, output, params) -> None:
    """Poles of every variant of the triple-step law, and the sampled law at several rates, on the linear
    block (``input.linear``): the paper's gains, and the 1 kHz cascade's gains mapped from them."""
    plant = PlantModel.from_second_order(load_linear_block(input.linear))
    gains = TripleStepGains.from_mapping(params.gains)
    law = from_mapping(LawSettings, params.law, "control.law")
    own_rate = float(params.lower_levels["cascade_1kHz"]["rate_Hz"])
    mapped = gains_at_rate(gains, law.form, float(params.rate_Hz), own_rate)
    write_table(pole_table(plant, gains, {"cascade_1kHz": mapped}), output.poles)
    study = from_mapping(RateStudySettings, params.rate_study, "control.rate_study")
    kwargs = {"amplitude_N": study.reference_amplitude_N, "frequency_Hz": study.reference_frequency_Hz,
              "duration_s": study.duration_s, "settle_s": study.settle_s, "form": law.form,
              "output_gain": law.output_gain}  # fmt: skip
    rate = pd.concat([rate_table(plant, gains, list(study.rates_Hz), **kwargs),
                      rate_table(plant, mapped, list(study.rates_Hz), design="cascade_1kHz", **kwargs)],
                     ignore_index=True)  # fmt: skip
    log.info("rate study:\n%s", rate.to_string())
    write_table(rate, output.rate)


def tracking_setup(input, params) -> TrackingSetup:
    """The networks, the linear block and the law of ``input`` and ``params`` (``control``,
    ``simulation``, ``model_sample_time_s``), with the typed settings built from the params."""
    control = from_mapping(ControllerSettings, params.control, "control")
    sim = params.simulation
    linear = load_linear_block(input.linear)
    law = TripleStepLaw.from_settings(PlantModel.from_second_order(linear), control)
    factor = model_rate_factor(params.model_sample_time_s, control.rate_Hz)
    return TrackingSetup(
        forward_network(input.forward), inverse_network(input.inverse), linear, law, factor,
        pick(LoopSettings, sim, "simulation"), from_mapping(MotionSettings, sim["motion"], "simulation.motion"),
        sim["network_update"], float(sim["percent_base_N"]), control.lower_levels,
    )  # fmt: skip


def section4_simulation(input, output, params) -> None:
    """Table 2: the paper's two references tracked on the Hammerstein model, with the piston motion chosen
    per reference, the cascade's variants and every time series."""
    setup = tracking_setup(input, params)
    references = {name: from_mapping(ReferenceSettings, spec, f"simulation.references.{name}")
                  for name, spec in params.simulation["references"].items()}  # fmt: skip
    result = table2_study(setup, references, read_reference_values(input.reference),
                          float(params.simulation["noise_N"]), params.seed)  # fmt: skip
    log.info("Table 2:\n%s", result.table2.to_string())
    write_table(result.table2, output.table2)
    write_table(result.motion, output.motion)
    write_table(result.variants, output.variants)
    with atomic_write(output.series) as tmp:
        result.series.to_parquet(tmp, index=False)


def five_frequency(input, output, params) -> None:
    """The sinusoidal reference at several frequencies, on the Hammerstein model."""
    study = from_mapping(FiveFrequencySettings, params.simulation["five_frequency"], "simulation.five_frequency")
    table, series = five_frequency_study(tracking_setup(input, params), study, int(params.simulation["record_every"]))
    log.info("five-frequency study:\n%s", table.to_string())
    write_table(table, output.table)
    with atomic_write(output.series) as tmp:
        series.to_parquet(tmp, index=False)


def record_simulation(input, output, params) -> None:
    """Simulation time series (long format, ``test_id`` per run) as a rerun recording, thinned to about
    ``params.sample_time_s`` [s] per sample (every n-th sample; n = 1 when the file is that coarse)."""
    frame = pd.read_parquet(input[0])
    dt = float(frame.groupby("test_id", sort=False)["time_s"].apply(lambda t: t.diff().median()).min())
    every = max(1, round(params.sample_time_s / dt))
    frame = frame[frame.groupby("test_id", sort=False).cumcount() % every == 0]
    log.info("%s: every %d-th sample of %d runs", input[0], every, frame["test_id"].nunique())
    write_recording(frame, output[0], application_id=f"mrcascade-{Path(output[0]).stem}", units=params.units,
                    views=params.views, conditions=params.conditions)  # fmt: skip
