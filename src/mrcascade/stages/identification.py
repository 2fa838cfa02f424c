"""Stage 2 entry points: the Hammerstein model (forward and inverse networks, linear block), its validation,
the hidden-layer trial and the network trained on the measured damper."""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from ..data import atomic_write, read_measured_files, read_parquet
from ..identification.bpnet import BPNetwork
from ..identification.features import FORWARD_INPUTS, contiguous_split
from ..identification.forward import (
    ablation_errors,
    ablation_predictions,
    at_sample_time,
    forward_errors,
    free_run_by_test,
    hidden_layer_seed_table,
    hidden_layer_table,
    identify_forward,
    model_data,
    predictions,
    split_frequency,
    withheld_frequency_errors,
)
from ..identification.hammerstein import (
    HammersteinModel,
    hammerstein_nrmse,
    load_linear_block,
    peak_speed_tests,
    save_linear_block,
    validation_errors,
)
from ..identification.inverse import INVERSE_INPUTS, identification_errors, identify_inverse
from ..identification.inverse_tracking import track_force, tracking_errors
from ..identification.linear_block import (
    QuasiStaticSettings,
    linear_block_orders,
    linear_block_table,
)
from ..identification.linear_block import identify_linear_block as identify_block
from ..identification.network_io import data_fingerprint
from ..recording import write_recording
from ..settings import ForwardTraining, InverseNetwork, LinearBlockSettings, SplitSettings, from_mapping, pick
from ..tables import read_reference_values, reference, write_table
from ..testbed.calibration import measured_validation
from ..testbed.rig import Testbed

log = logging.getLogger(__name__)


def forward_network(path) -> BPNetwork:
    """The forward network of ``path``, refused when the files hold another network."""
    return BPNetwork.load(path, inputs=FORWARD_INPUTS)


def inverse_network(path) -> BPNetwork:
    """The inverse network of ``path``, refused when the files hold another network."""
    return BPNetwork.load(path, inputs=INVERSE_INPUTS)


def train_forward_model(input, output, params) -> None:
    """Train the forward networks (one-step, 3-input, free-run LM) on ``input.data``; write the model used
    downstream, its errors (joined into ``forward_model.csv`` by :func:`forward_model_table`), the per-test
    table and predictions, and the 3-input network's (Fig. 6(a)) errors and predictions."""
    cfg = from_mapping(ForwardTraining, params.identification, "identification")
    ident = identify_forward(read_parquet(input.data), cfg)
    for label, r in (("one-step", ident.one_step), ("3-input", ident.static), ("free-run", ident.free_run)):
        log.info("%s LM: %d epochs, %.1f s, stop: %s, train %.3g, val %s",
                 label, r.epochs, r.wall_time_s, r.stop_reason, r.train_mse, r.val_mse)  # fmt: skip
    ident.free_run.save(output.model, data_fingerprint(ident.data.frame, ident.data.source))
    write_table(forward_errors(ident), output.errors)
    write_table(free_run_by_test(ident), output.by_test)
    with atomic_write(output.predictions) as tmp:
        predictions(ident).to_parquet(tmp, index=False)
    write_table(ablation_errors(ident), output.ablation)
    with atomic_write(output.ablation_predictions) as tmp:
        ablation_predictions(ident).to_parquet(tmp, index=False)


def train_forward_withheld(input, output, params) -> None:
    """Train as :func:`train_forward_model` does without the tests at ``params.frequency_Hz``; write the
    downstream network's errors in and out of distribution."""
    cfg, f = from_mapping(ForwardTraining, params.identification, "identification"), params.frequency_Hz
    kept, withheld = split_frequency(read_parquet(input.data), f)
    ident = identify_forward(kept, cfg)
    log.info("trained without %g Hz on %d tests, free-run LM %d epochs, %.1f s", f, len(ident.data.test_ids),
             ident.free_run.epochs, ident.free_run.wall_time_s)  # fmt: skip
    held = model_data(withheld, cfg.decimate, cfg.training_kinds)
    write_table(withheld_frequency_errors(ident, held, f, cfg.split), output[0])


def forward_model_table(input, output, params) -> None:
    """``forward_model.csv``: the forward networks' errors and those of the network trained without one
    stroke frequency (parts ``train``, ``validation``, ``test``, ``test_withheld_frequency``)."""
    errors = pd.concat([pd.read_csv(input.errors), pd.read_csv(input.withheld)], ignore_index=True)
    write_table(errors, output.csv)


def train_measured_forward(input, output, params) -> None:
    """Train the forward network on the measured damper files (``input.files``) with the same code as on the
    testbed, every file brought to the sample time ``params.identification["sample_time_s"]`` first."""
    sample_time_s = float(params.identification["sample_time_s"])
    cfg = pick(ForwardTraining, {**params.identification, "decimate": 1}, "identification")
    data = at_sample_time(read_measured_files(list(input.files)), sample_time_s)
    ident = identify_forward(data, cfg)
    ident.free_run.save(output.model, data_fingerprint(ident.data.frame, ident.data.source))
    write_table(forward_errors(ident), output.errors)


def validate_measured(input, output, params) -> None:
    """Free-run NRMSE of the calibrated testbed on every measured validation file, and the one-step and
    free-run NRMSE of the Hammerstein model trained on the measured calibration files."""
    testbed = Testbed.load(input.testbed)
    data = read_measured_files(list(input.files))
    table = measured_validation(testbed, data, list(input.calibration_files))
    frame = model_data(at_sample_time(data, params.sample_time_s), 1).frame
    model = HammersteinModel(forward_network(input.forward), load_linear_block(input.linear))
    table = table.merge(hammerstein_nrmse(model, frame), on="file", how="left", validate="one_to_one")
    log.info("testbed: median NRMSE %.2f %%, Hammerstein model: median free-run NRMSE %.2f %%",
             100 * table["nrmse_testbed"].median(), 100 * table["nrmse_hammerstein_free_run"].median())  # fmt: skip
    write_table(table, output.csv)


def identify_linear_block(input, output, params) -> None:
    """Identify G(s) from the current-step tests of ``input.data``; write it and the comparison and
    order-trial tables."""
    cfg = from_mapping(LinearBlockSettings, params.linear_block, "identification.linear_block")
    frame = read_parquet(input.data).frame
    steps = frame[frame["kind"] == "current_steps"]
    if steps.empty:
        raise ValueError(f"{input.data}: no current-step tests to identify the linear block on")
    ident = identify_block(steps, QuasiStaticSettings.from_mapping(cfg.quasi_static), cfg.orders)
    truth = Testbed.load(input.testbed).force_dynamics
    log.info("linear block: %s from %d legs; static-map RMS %s; the trial prefers order %d", ident.model,
             len(ident.records.records), ident.records.map_rms_N, ident.preferred_order)  # fmt: skip
    save_linear_block(ident.model, output.model, {
        "identified_from": str(input.data), "legs": len(ident.records.records),
        "static_map_rms_N": ident.records.map_rms_N, "settings": params.linear_block,
        "arx_order_2": {"a": ident.arx.a.tolist(), "b": ident.arx.b.tolist(), "dt_s": ident.arx.dt},
    })  # fmt: skip
    write_table(linear_block_table(ident, truth, read_reference_values(input.reference)), output.csv)
    write_table(linear_block_orders(ident), output.orders_csv)


def hammerstein_validation(input, output, params) -> None:
    """The composed model in free run and one step ahead on the tests at the validation peak speed (Section 2.3,
    Fig. 7; the paper does not say which, ERRATA.md E34)."""
    cfg = params.identification
    frame = peak_speed_tests(model_data(read_parquet(input.data), cfg["decimate"]).frame,
                             cfg["validation"]["peak_speed_m_s"])  # fmt: skip
    model = HammersteinModel(forward_network(input.forward), load_linear_block(input.linear))
    resp, one_step = model.simulate(frame), model.one_step(frame)
    errors = validation_errors(frame, resp, one_step)
    ref = read_reference_values(input.reference)
    errors["paper_max_error_kN"] = reference(ref, "fig7_max_error")
    errors["paper_mse_kN2"] = reference(ref, "fig7_mse")
    write_table(errors, output.csv)
    out = frame[["test_id", "current_level_A", "time_s", "displacement_m", "velocity_m_s", "force_N"]].copy()
    out["static_N"], out["hammerstein_N"], out["one_step_N"] = resp.static_N, resp.force_N, one_step
    with atomic_write(output.predictions) as tmp:
        out.to_parquet(tmp, index=False)


def hidden_layer_trial(input, output, params) -> None:
    """Train the forward network with ``params.n_hidden`` neurons (the paper's trial of q) at the model rate
    DAQ / ``params.decimate``; write its errors."""
    cfg, n_hidden, decimate = params.identification, int(params.n_hidden), int(params.decimate)
    seed = getattr(params, "weight_seed", None)  # the repeated trial's seed; the study's own: forward.seed
    forward = {**cfg["forward"], "n_hidden": n_hidden, "free_run": params.free_run}
    if seed is not None:
        forward["seed"] = int(seed)
    trial = {**cfg, "decimate": decimate, "forward": forward}
    ident = identify_forward(read_parquet(input.data), from_mapping(ForwardTraining, trial, "identification"))
    errors = forward_errors(ident)
    errors.insert(0, "n_hidden", n_hidden)
    if seed is not None:
        errors.insert(0, "seed", int(seed))
    errors["model_rate_Hz"] = 1000.0 / decimate
    # wall times go to the log only: tables must be identical from run to run
    log.info("q = %d: one-step %.1f s, 3-input %.1f s, free-run %.1f s", n_hidden, ident.one_step.wall_time_s,
             ident.static.wall_time_s, ident.free_run.wall_time_s)  # fmt: skip
    write_table(errors, output[0])


def hidden_layer_study(input, output, params) -> None:
    """One row per hidden-layer size (:func:`~mrcascade.identification.forward.hidden_layer_table`)."""
    table = hidden_layer_table(pd.concat([pd.read_csv(p) for p in input], ignore_index=True))
    log.info("selected on validation: q = %d", int(table.loc[table["selected"], "n_hidden"].iloc[0]))
    write_table(table, output.csv)


def hidden_layer_seeds(input, output, params) -> None:
    """The hidden-layer trial over initial-weight seeds, one row per size
    (:func:`~mrcascade.identification.forward.hidden_layer_seed_table`)."""
    trials = pd.concat([pd.read_csv(p) for p in input], ignore_index=True)
    table = hidden_layer_seed_table(trials)
    log.info("sizes selected on validation, per seed:\n%s", table[["n_hidden", "seeds_selected"]].to_string())
    write_table(table, output.csv)


def train_inverse_model(input, output, params) -> None:
    """Train the inverse network on the forward network (Section 3.1) and track a desired force with the two
    in series (Fig. 9); write the model, the current-error and force-tracking tables and the time series."""
    cfg = params.identification
    inv = from_mapping(InverseNetwork, cfg["inverse"], "identification.inverse")
    s = pick(SplitSettings, cfg, "identification")
    md = model_data(read_parquet(input.data), int(cfg["decimate"]))
    split = contiguous_split(md, s.train_fraction, s.split_blocks, s.validation_fraction)
    forward = forward_network(input.forward)
    ident = identify_inverse(forward, *(split.segments(md, part) for part in ("train", "validation", "test")), inv,
                             profile_seed=inv.profile_seed)  # fmt: skip
    for label, r in (("one-step", ident.one_step), ("free-run", ident.free_run)):
        log.info("inverse %s LM: %d epochs, %.1f s, stop: %s", label, r.epochs, r.wall_time_s, r.stop_reason)
    ident.free_run.save(output.model, data_fingerprint(ident.train.frame(), f"{input.data} through {input.forward}"))
    write_table(identification_errors(ident), output.errors)
    desired = ident.test.frame()
    track = track_force(forward, ident.network, desired, desired["force_N"].to_numpy(), ident.current_range_A)
    write_table(tracking_errors(track), output.tracking)
    out = track.frame()
    out["current_true_A"] = desired["current_cmd_A"].to_numpy()
    with atomic_write(output.predictions) as tmp:
        out.to_parquet(tmp, index=False)


def record_predictions(input, output, params) -> None:
    """A predictions file (long format, one row per sample) as a rerun recording."""
    frame = pd.read_parquet(input[0])
    write_recording(frame, output[0], application_id=f"mrcascade-{Path(output[0]).stem}", units=params.units,
                    views=params.views, conditions=params.conditions)  # fmt: skip
