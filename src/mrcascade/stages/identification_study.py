"""Entry points of the identification study (ours): the informative protocol, the models trained on it, both
models' open- and closed-loop results side by side (``identification_study.csv``)."""

from __future__ import annotations

import json
import logging
from pathlib import Path
from types import SimpleNamespace

import pandas as pd

from ..control.section4 import table2_study
from ..data import DamperData, atomic_write, read_parquet, write_parquet
from ..identification.features import contiguous_split
from ..identification.forward import (
    forward_errors,
    identify_forward,
    model_data,
    split_frequency,
    withheld_frequency_errors,
)
from ..identification.inverse import identification_errors, identify_inverse
from ..identification.network_io import data_fingerprint
from ..identification.study import closed_loop_rows, evaluation_sets, open_loop_rows, study_table
from ..informative import InformativeProtocol, generate_informative
from ..seat.experiments import CONDITIONS, Experiment, build_roads, comfort_table, paper_tables, run_experiments
from ..settings import (
    ForwardTraining,
    InformativeProtocolSettings,
    InverseNetwork,
    ReferenceSettings,
    SplitSettings,
    from_mapping,
    pick,
)
from ..tables import read_reference_values, write_table
from ..testbed.rig import Testbed
from .identification import forward_network
from .seat import rig_setup, seat_settings, temperatures
from .simulation import tracking_setup

log = logging.getLogger(__name__)

SMALL_STROKES = ("lockup", "small", "slow_legs")  # the informative strokes of at most 5 mm, where the seat works
TRACKING_LOWER = ("cascade", "olc_im")  # the lower levels of Tables 3-6, the study's closed loop on the seat rig


def generate_informative_data(input, output, params) -> None:
    """The informative protocol (``params.protocol``) on the calibrated testbed (``input.testbed``)."""
    protocol = InformativeProtocol.from_settings(
        from_mapping(InformativeProtocolSettings, params.protocol, "identification_study.protocol")
    )
    data = generate_informative(Testbed.load(input.testbed), protocol, params.seed)
    log.info("informative protocol: %d tests, %d samples", len(data.test_ids), len(data.frame))
    write_parquet(data, output[0])


def study_data(input) -> DamperData:
    """The paper protocol's data (``input.room``) and the informative protocol's (``input.informative``)."""
    room, info = read_parquet(input.room), read_parquet(input.informative)
    return DamperData.from_frames([room.frame, info.frame], f"{input.room}+{input.informative}")


def _training(params) -> ForwardTraining:
    return from_mapping(ForwardTraining, {**params.identification, "training_kinds": list(params.training_kinds)},
                        "identification")  # fmt: skip


def train_informative_forward(input, output, params) -> None:
    """The forward network trained as :func:`~.identification.train_forward_model` trains it, on the paper's
    sinusoids and the informative tests (``params.training_kinds``); its errors on its own split."""
    cfg = _training(params)
    ident = identify_forward(study_data(input), cfg)
    log.info("informative-protocol forward network: free-run LM %d epochs, %.1f s", ident.free_run.epochs,
             ident.free_run.wall_time_s)  # fmt: skip
    ident.free_run.save(output.model, data_fingerprint(ident.data.frame, ident.data.source))
    write_table(forward_errors(ident), output.errors)


def train_informative_withheld(input, output, params) -> None:
    """As :func:`train_informative_forward` without the sinusoids at ``params.frequency_Hz``; its errors in and
    out of distribution (:func:`~mrcascade.identification.forward.withheld_frequency_errors`)."""
    cfg, f = _training(params), params.frequency_Hz
    kept, withheld = split_frequency(study_data(input), f)
    ident = identify_forward(kept, cfg)
    held = model_data(withheld, cfg.decimate, cfg.training_kinds)
    write_table(withheld_frequency_errors(ident, held, f, cfg.split), output[0])


def train_informative_inverse(input, output, params) -> None:
    """The inverse network trained on the informative-protocol forward network (``input.forward``) as
    :func:`~.identification.train_inverse_model` trains it, on the piston motion of both protocols."""
    cfg = params.identification
    inv = from_mapping(InverseNetwork, cfg["inverse"], "identification.inverse")
    s = pick(SplitSettings, cfg, "identification")
    md = model_data(study_data(input), int(cfg["decimate"]), tuple(params.training_kinds))
    split = contiguous_split(md, s.train_fraction, s.split_blocks, s.validation_fraction)
    forward = forward_network(input.forward)
    ident = identify_inverse(forward, *(split.segments(md, part) for part in ("train", "validation", "test")), inv,
                             profile_seed=inv.profile_seed)  # fmt: skip
    ident.free_run.save(output.model, data_fingerprint(ident.train.frame(), f"{md.source} through {input.forward}"))
    write_table(identification_errors(ident), output.errors)


def study_closed_loop(input, output, params) -> None:
    """One model's closed loop: Table 2 on its Hammerstein model (cascade and OLC-IM) and the seat experiments
    on the testbed (the cascade and OLC-IM at both temperatures on the table roads: Tables 3-6 and the cascade's
    ride comfort), single runs."""
    setup = tracking_setup(input, params)
    references = {name: from_mapping(ReferenceSettings, spec, f"simulation.references.{name}")
                  for name, spec in params.simulation["references"].items()}  # fmt: skip
    ref = read_reference_values(input.reference)
    t2 = table2_study(setup, references, ref, float(params.simulation["noise_N"]), params.seed,
                      controllers=("cascade", "olc_im")).table2  # fmt: skip
    rig = rig_setup(input, SimpleNamespace(control=params.control, seat=params.seat,
                                           simulation=params.seat_simulation,
                                           model_sample_time_s=params.model_sample_time_s))  # fmt: skip
    seat = seat_settings(params)
    roads = {name: seat.roads[name] for name in seat.table_roads}
    todo = [Experiment(condition, road, lower) for condition in CONDITIONS for lower in TRACKING_LOWER
            for road in seat.table_roads]  # fmt: skip
    _, runs = run_experiments(rig, build_roads(roads, float(params.control["rate_Hz"]), params.seed),
                              temperatures(rig.testbed, input.hot_state), params.seed, todo,
                              {name: r.settle_s for name, r in roads.items()}, seat.demand_definition)  # fmt: skip
    rows = closed_loop_rows(params.model, t2[["signal", "controller", "max_error_kN", "mse_kN2"]],
                            paper_tables(runs, list(seat.table_roads)), comfort_table(runs))  # fmt: skip
    write_table(pd.DataFrame(rows), output[0])


def identification_study_table(input, output, params) -> None:
    """``identification_study.csv``: both models open loop (:func:`open_loop_rows`) and closed loop (the rows
    of :func:`study_closed_loop`), side by side."""
    cfg = pick(SplitSettings, params.identification, "identification")
    decimate = int(params.identification["decimate"])
    room = read_parquet(input.room)
    info = read_parquet(input.informative)
    sets = evaluation_sets(model_data(room, decimate).frame, model_data(info, decimate, ("informative",)).frame,
                           model_data(room, decimate, ("current_steps",)).frame, cfg, SMALL_STROKES)  # fmt: skip
    rows = []
    models = (("paper", input.paper_forward, input.paper_withheld),
              ("informative", input.informative_forward, input.informative_withheld))  # fmt: skip
    for model, net_path, withheld in models:
        rows += open_loop_rows(model, forward_network(net_path), sets, pd.read_csv(withheld))
    for path in (input.paper_closed_loop, input.informative_closed_loop):
        rows += pd.read_csv(path).to_dict("records")
    table = study_table(rows)
    log.info("identification study:\n%s", table.to_string())
    write_table(table, output.csv)
    summary = {"evaluation_sets": {k: int(v["test_id"].nunique()) for k, v in sets.items()}}
    with atomic_write(output.summary) as tmp:
        Path(tmp).write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
