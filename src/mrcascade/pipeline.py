"""File-level entry points, one per workflow rule.

Each function reads its inputs, calls the science in the package, and writes
its outputs atomically; the workflow's scripts only unpack Snakemake's
objects and call one of these.  They are usable (and tested) without Snakemake.
"""

from __future__ import annotations

import importlib
import json
import logging
import os
from pathlib import Path

import pandas as pd

from .data import atomic_write, read_measured_files, read_parquet, write_parquet

log = logging.getLogger(__name__)


class _LazyModule:
    """A module imported on first attribute access: each workflow job imports only what its entry point
    uses (a figure job does not load scipy.signal, the testbed or torch)."""

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attr: str):
        return getattr(importlib.import_module(self._name, __package__), attr)


figures = _LazyModule(".figures")
tables = _LazyModule(".tables")
_protocol = _LazyModule(".protocol")
_recording = _LazyModule(".recording")
_calibration = _LazyModule(".testbed.calibration")
_params = _LazyModule(".testbed.params")
_rig = _LazyModule(".testbed.rig")


def _free_run_test_nrmse(errors: pd.DataFrame) -> float:
    """The free-run test NRMSE of the free-run-trained network in a :func:`forward_errors` table."""
    row = errors[
        (errors["network"] == "free-run trained") & (errors["mode"] == "free-run") & (errors["part"] == "test")
    ]
    return float(row["nrmse"].iloc[0])


def _forward_network(path: str):
    """The forward network of ``path``, refused when the files hold another network."""
    from .identification.bpnet import BPNetwork
    from .identification.features import FORWARD_INPUTS

    return BPNetwork.load(path, inputs=FORWARD_INPUTS)


def _inverse_network(path: str):
    """The inverse network of ``path``, refused when the files hold another network."""
    from .identification.bpnet import BPNetwork
    from .identification.inverse import INVERSE_INPUTS

    return BPNetwork.load(path, inputs=INVERSE_INPUTS)


def _one_folder(paths: list[str], what: str) -> str:
    """The folder all ``paths`` are in (the tables a summary reads are found there by name)."""
    dirs = {str(Path(p).parent) for p in paths}
    if len(dirs) != 1:
        raise ValueError(f"{what} must share one folder, got {sorted(dirs)}")
    return dirs.pop()


def _write_json(obj: dict, path: str | os.PathLike) -> None:
    with atomic_write(path) as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n")


def calibrate_testbed(
    files: list[str], testbed_cfg: dict, calibration_cfg: dict,
    testbed_out: str, table_out: str, md_out: str, fit_out: str,
) -> None:  # fmt: skip
    """Fit the testbed's damper to the measured files; write testbed, table and fit series."""
    data = read_measured_files(files)
    base = _rig.Testbed.from_config(testbed_cfg)
    settings = _calibration.CalibrationSettings.from_mapping(calibration_cfg)
    log.info("calibrating %s on %d files", settings.parameters, len(data.test_ids))
    result = _calibration.calibrate(base, data, settings)
    table = result.table
    summary = {
        "files": len(table),
        "nrmse_median": float(table["nrmse"].median()),
        "nrmse_max": float(table["nrmse"].max()),
        "fitted_parameters": list(settings.parameters),
        "initial_damper": _params.as_dict(result.initial),
        "starts": [
            {
                "overrides": f.start,
                "cost_initial": f.cost_initial,
                "cost_final": f.cost_final,
                "evaluations": f.nfev,
                "message": f.message,
            }
            for f in result.starts
        ],
    }
    log.info("calibration summary (%.1f s): %s", result.wall_time_s, summary)
    result.testbed.save(testbed_out, {"calibration": summary})
    notes = (
        f"Free-run force NRMSE = RMS(force error)/RMS(measured force) per file; median "
        f"{summary['nrmse_median']:.2%}, worst {summary['nrmse_max']:.2%} over {summary['files']} files "
        f"(before calibration: median {table['nrmse_initial'].median():.2%})."
    )
    tables.write_table(table, table_out, md_out, "Testbed calibration on measured data", notes)
    with atomic_write(fit_out) as tmp:
        result.fit.to_parquet(tmp, index=False)


def heat(testbed_path: str, heating_cfg: dict, seed: int, data_out: str, state_out: str) -> None:
    """Run the heating programme; write its data and the hot state (temperature reached)."""
    testbed = _rig.Testbed.load(testbed_path)
    result = _protocol.heat_testbed(testbed, heating_cfg, seed)
    state = result.state(heating_cfg)
    log.info("heating: %s", state)
    write_parquet(result.data, data_out)
    _write_json(state, state_out)


def generate(testbed_path: str, hot_state_path: str | None, protocol_cfg: dict, condition: str, seed: int, out: str):
    """Generate the protocol's data at ``condition`` (room: ambient start; hot: heated start)."""
    testbed = _rig.Testbed.load(testbed_path)
    if condition == "hot":
        if hot_state_path is None:
            raise ValueError("the hot condition needs the hot state of the heating run")
        T0 = json.loads(Path(hot_state_path).read_text())["final_temperature_C"]
    else:
        T0 = testbed.thermal.ambient_C
    data = _protocol.generate_protocol(testbed, protocol_cfg, condition, seed, T0)
    log.info(
        "%s: %d tests, %d samples, start temperature %.2f degC", condition, len(data.test_ids), len(data.frame), T0
    )
    write_parquet(data, out)


def record(data_path: str, views: dict, out: str) -> None:
    """Write every channel of a data set to a rerun recording with an embedded blueprint."""
    data = read_parquet(data_path)
    _recording.write_recording(data.frame, out, application_id=f"mrcascade-{Path(out).stem}", views=views)


def validate_measured(
    testbed_path: str, files: list[str], calibration_files: list[str], csv: str, md: str,
    forward_path: str | None = None, linear_path: str | None = None, sample_time_s: float = 0.005,
) -> None:  # fmt: skip
    """Free-run NRMSE of the calibrated testbed on every file of the validation folder, and with
    ``forward_path`` (a forward network trained on the measured calibration files) and
    ``linear_path`` the one-step and free-run NRMSE of the Hammerstein model on the same files."""
    testbed = _rig.Testbed.load(testbed_path)
    data = read_measured_files(files)
    table = tables.measured_validation(testbed, data, calibration_files)
    held_out = table[~table["in_calibration"]]
    notes = (
        f"{len(table)} files; {len(held_out)} not used by the calibration. "
        f"Testbed: median NRMSE {table['nrmse_testbed'].median():.2%}, worst {table['nrmse_testbed'].max():.2%}."
    )
    if forward_path is not None:
        from .identification.forward import at_sample_time, model_data
        from .identification.hammerstein import HammersteinModel, load_linear_block

        frame = model_data(at_sample_time(data, sample_time_s), 1).frame
        model = HammersteinModel(_forward_network(forward_path), load_linear_block(linear_path))
        errs = tables.hammerstein_nrmse(model, frame)
        table = table.merge(errs, on="file", how="left", validate="one_to_one")
        notes += (f" Hammerstein model trained on the measured calibration files: free-run median NRMSE "
                  f"{table['nrmse_hammerstein_free_run'].median():.2%}, "
                  f"worst {table['nrmse_hammerstein_free_run'].max():.2%}.")  # fmt: skip
    tables.write_table(table, csv, md, "Testbed and Hammerstein model against measured validation data", notes)


def train_measured_forward(files: list[str], cfg: dict, model_out: str, errors_csv: str, errors_md: str) -> None:
    """Train the forward network on measured damper files with the same code as on the testbed, every file
    brought to the sample time ``cfg["sample_time_s"]`` first."""
    from .identification.bpnet import data_fingerprint
    from .identification.forward import at_sample_time, forward_errors, identify_forward

    data = at_sample_time(read_measured_files(files), cfg["sample_time_s"])
    cfg = {**cfg, "decimate": 1}
    ident = identify_forward(data, cfg)
    ident.free_run.save(model_out, data_fingerprint(ident.data.frame, ident.data.source))
    errors = forward_errors(ident)
    tables.write_table(
        errors, errors_csv, errors_md, "Forward network trained on the measured damper: one-step and free-run errors",
        f"{len(ident.data.test_ids)} measured files, each at {1 / cfg['sample_time_s']:g} Hz; contiguous "
        f"{cfg['train_fraction']:.0%}/{1 - cfg['train_fraction']:.0%} split in {cfg['split_blocks']} blocks per "
        f"file. Free-run test NRMSE {_free_run_test_nrmse(errors):.2%}.",
    )  # fmt: skip


def table1(data_path: str, reference_path: str, ramp_cycles: float, csv: str, md: str) -> None:
    room = read_parquet(data_path)
    table = tables.table1(room, tables.read_reference_values(reference_path), ramp_cycles)
    tables.write_table(
        table, csv, md, "Table 1: input signals",
        "Measured on the generated room-temperature data after the ramp-in (median over currents): "
        "amplitude from the encoder, max_speed from the filtered velocity channel, fitted_speed from a sine "
        "fitted to the encoder displacement; *_paper: as printed in the paper's Table 1.",
    )  # fmt: skip


def testbed_characteristics(testbed_path: str, hot_state_path: str, room_path: str, reference_path: str,
                            cfg: dict, csv: str, md: str) -> None:  # fmt: skip
    testbed = _rig.Testbed.load(testbed_path)
    heating = json.loads(Path(hot_state_path).read_text())
    table = tables.testbed_characteristics(
        testbed, heating, read_parquet(room_path), cfg, tables.read_reference_values(reference_path)
    )
    tables.write_table(table, csv, md, "Calibrated testbed at the paper's operating point")


def fig02(data_path: str, frequency_Hz: float, currents_A: list[float], paths: list[str]) -> None:
    figures.fig02(read_parquet(data_path), frequency_Hz, currents_A, paths)


def calibration_fit_figure(fit_path: str, table_path: str, paths: list[str]) -> None:
    figures.calibration_fit(pd.read_parquet(fit_path), pd.read_csv(table_path), paths)


def train_forward_model(
    data_path: str, cfg: dict, model_out: str, errors_out: str, by_test_csv: str, predictions_out: str,
    ablation_csv: str, ablation_md: str, ablation_predictions_out: str,
) -> None:  # fmt: skip
    """Train the forward networks (one-step, 3-input, free-run LM); write the model used downstream, its
    errors (``errors_out``, joined into ``forward_model.csv`` by :func:`forward_model_table`), and the
    3-input network's (Fig. 6(a)) errors and predictions."""
    # Imported here: torch takes seconds to import, and the other rules' jobs do not need it.
    from .identification.bpnet import data_fingerprint
    from .identification.forward import (
        ablation_errors,
        ablation_predictions,
        forward_errors,
        free_run_by_test,
        identify_forward,
        predictions,
    )  # fmt: skip

    ident = identify_forward(read_parquet(data_path), cfg)
    for label, r in (("one-step", ident.one_step), ("3-input", ident.static), ("free-run", ident.free_run)):
        log.info("%s LM: %d epochs, %.1f s, stop: %s, train %.3g, val %s",
                 label, r.epochs, r.wall_time_s, r.stop_reason, r.train_mse, r.val_mse)  # fmt: skip
    ident.free_run.save(model_out, data_fingerprint(ident.data.frame, ident.data.source))
    tables.write_table(forward_errors(ident), errors_out)
    tables.write_table(free_run_by_test(ident), by_test_csv)
    with atomic_write(predictions_out) as tmp:
        predictions(ident).to_parquet(tmp, index=False)
    tables.write_table(
        ablation_errors(ident), ablation_csv, ablation_md, "Forward network without the previous-force input",
        "Same data, split and one-step training as the 4-input network (results/tables/forward_model.csv); "
        "without feedback the one-step output is also the free-run output.",
    )  # fmt: skip
    with atomic_write(ablation_predictions_out) as tmp:
        ablation_predictions(ident).to_parquet(tmp, index=False)


def train_forward_withheld(data_path: str, cfg: dict, frequency_Hz: float, errors_out: str) -> None:
    """Train the forward networks as :func:`train_forward_model` does, without the tests at the stroke
    frequency ``frequency_Hz`` [Hz]; write the downstream network's errors in and out of distribution."""
    from .identification.forward import identify_forward, model_data, split_frequency, withheld_frequency_errors

    kept, withheld = split_frequency(read_parquet(data_path), frequency_Hz)
    ident = identify_forward(kept, cfg)
    log.info("trained without %g Hz on %d tests, free-run LM %d epochs, %.1f s", frequency_Hz,
             len(ident.data.test_ids), ident.free_run.epochs, ident.free_run.wall_time_s)  # fmt: skip
    held = model_data(withheld, cfg["decimate"], cfg.get("training_kinds", ("sine",)))
    tables.write_table(withheld_frequency_errors(ident, held, frequency_Hz, cfg), errors_out)


def forward_model_table(errors_path: str, withheld_path: str, cfg: dict, frequency_Hz: float, csv: str, md: str):
    """``forward_model.csv``: the errors of the forward networks, and of the network trained with one stroke
    frequency withheld (parts ``train``, ``validation``, ``test``, ``test_withheld_frequency``)."""
    errors = pd.concat([pd.read_csv(errors_path), pd.read_csv(withheld_path)], ignore_index=True)
    fr = errors[errors["mode"] == "free-run"].set_index(["network", "part"])["nrmse"]
    held = f"free-run trained, {frequency_Hz:g} Hz withheld"
    start = cfg["forward"].get("free_run_start", "static").replace("_", "-")
    val = cfg["validation_fraction"]
    tables.write_table(
        errors, csv, md, "Forward static network: one-step and free-run errors",
        f"Sinusoidal tests at {1000 / cfg['decimate']:g} Hz (DAQ 1 kHz / {cfg['decimate']}); each test in "
        f"{cfg['split_blocks']} contiguous blocks, each block's first {cfg['train_fraction']:.0%} for training (of "
        f"which the last {val:.0%} validation: early stopping) and the rest test, scored once. Free run: each "
        f"segment from its first measured force, then the network's own output. The free-run training starts from "
        f"the {start} network (ERRATA.md, E15). The model is judged by the free-run test error (NRMSE "
        f"{fr[('free-run trained', 'test')]:.2%}). Retrained without the {frequency_Hz:g} Hz tests, its free-run "
        f"NRMSE is {fr[(held, 'test')]:.2%} on its own test segments and {fr[(held, 'test_withheld_frequency')]:.2%} "
        f"on the test segments of the withheld frequency.",
    )  # fmt: skip


def fig05(predictions_path: str, frequency_Hz: float, currents_A: list[float], paths: list[str]) -> None:
    figures.fig05(pd.read_parquet(predictions_path), frequency_Hz, currents_A, paths)


def identify_linear_block(
    data_path: str, testbed_path: str, reference_path: str, cfg: dict,
    model_out: str, csv: str, md: str, orders_csv: str, orders_md: str,
) -> None:  # fmt: skip
    """Identify G(s) from the current-step tests; write it and the comparison and order-trial tables."""
    from .identification.hammerstein import save_linear_block
    from .identification.linear_block import QuasiStaticSettings
    from .identification.linear_block import identify_linear_block as identify

    frame = read_parquet(data_path).frame
    steps = frame[frame["kind"] == "current_steps"]
    if steps.empty:
        raise ValueError(f"{data_path}: no current-step tests to identify the linear block on")
    ident = identify(steps, QuasiStaticSettings.from_mapping(cfg), tuple(cfg["orders"]))
    truth = _rig.Testbed.load(testbed_path).force_dynamics
    log.info("linear block: %s from %d legs; static-map RMS %s", ident.model, len(ident.records.records),
             ident.records.map_rms_N)  # fmt: skip
    save_linear_block(ident.model, model_out, {
        "identified_from": str(data_path), "legs": len(ident.records.records),
        "static_map_rms_N": ident.records.map_rms_N, "settings": dict(cfg),
        "arx_order_2": {"a": ident.arx.a.tolist(), "b": ident.arx.b.tolist(), "dt_s": ident.arx.dt},
    })  # fmt: skip
    table = tables.linear_block(ident, truth, tables.read_reference_values(reference_path))
    used = table.iloc[-1]
    tables.write_table(
        table, csv, md, "Linear dynamic block G(s) = numerator / (s^2 + den_s1 s + den_s0)",
        f"Identified on {len(ident.records.records)} constant-speed legs of the current-step tests (static block's "
        "output reconstructed from the settled force, ERRATA.md E16). Used downstream: the output-error model, "
        f"wn {used['wn_rel_error_vs_testbed']:+.2%} and zeta {used['zeta_rel_error_vs_testbed']:+.2%} from the "
        "testbed's true values. State-space form (2): x1' = x2, x2' = ss_a x1 + ss_b x2 + u, y = ss_c x1.",
    )  # fmt: skip
    tables.write_table(
        tables.linear_block_orders(ident), orders_csv, orders_md, "Linear block: ARX order trial",
        "ARX models fitted on alternate legs, errors on the other legs. AIC on the training one-step residuals. "
        f"The trial prefers order {ident.preferred_order} (smallest free-run error); order 2 is used.",
    )  # fmt: skip


def hammerstein_validation(
    data_path: str, forward_path: str, linear_path: str, reference_path: str, cfg: dict,
    csv: str, md: str, predictions_out: str,
) -> None:  # fmt: skip
    """Free run of the composed model on the tests at the validation peak speed (Section 2.3, Fig. 7)."""
    from .identification.forward import model_data
    from .identification.hammerstein import HammersteinModel, load_linear_block, peak_speed_tests, validation_errors

    frame = peak_speed_tests(model_data(read_parquet(data_path), cfg["decimate"]).frame,
                             cfg["validation"]["peak_speed_m_s"])  # fmt: skip
    model = HammersteinModel(_forward_network(forward_path), load_linear_block(linear_path))
    resp = model.simulate(frame)
    errors = validation_errors(frame, resp)
    ref = tables.read_reference_values(reference_path)
    errors["paper_max_error_kN"] = tables.reference(ref, "fig7_max_error")
    errors["paper_mse_kN2"] = tables.reference(ref, "fig7_mse")
    worst = errors[errors["current_A"] >= 0.2 - 1e-9]["nrmse"].max()
    tables.write_table(
        errors, csv, md, "Hammerstein model against the testbed, free run (Section 2.3, Fig. 7)",
        f"Tests at {cfg['validation']['peak_speed_m_s']} m/s peak speed, whole tests at the model rate "
        f"{1000 / cfg['decimate']:g} Hz, each from its first measured force. nrmse_static: the static block alone. "
        f"Largest NRMSE from 0.2 A up: {worst:.2%}.",
    )  # fmt: skip
    out = frame[["test_id", "current_level_A", "time_s", "displacement_m", "velocity_m_s", "force_N"]].copy()
    out["static_N"], out["hammerstein_N"] = resp.static_N, resp.force_N
    with atomic_write(predictions_out) as tmp:
        out.to_parquet(tmp, index=False)


def hidden_layer_trial(
    data_path: str, cfg: dict, free_run_settings: dict, decimate: int, n_hidden: int, out: str
) -> None:  # fmt: skip
    """Train the forward network with ``n_hidden`` neurons (the paper's trial of q) at the model rate
    DAQ / ``decimate``; write its errors."""
    from .identification.forward import forward_errors, identify_forward

    trial_cfg = {**cfg, "decimate": int(decimate),
                 "forward": {**cfg["forward"], "n_hidden": int(n_hidden), "free_run": free_run_settings}}  # fmt: skip
    ident = identify_forward(read_parquet(data_path), trial_cfg)
    errors = forward_errors(ident)
    errors.insert(0, "n_hidden", int(n_hidden))
    errors["model_rate_Hz"] = 1000.0 / int(decimate)
    # wall times go to the log only: tables must be identical from run to run
    log.info("q = %d: one-step %.1f s, 3-input %.1f s, free-run %.1f s", n_hidden, ident.one_step.wall_time_s,
             ident.static.wall_time_s, ident.free_run.wall_time_s)  # fmt: skip
    tables.write_table(errors, out)


def hidden_layer_study(trial_paths: list[str], csv: str, md: str) -> None:
    """One row per hidden-layer size: one-step and free-run errors of both networks on the test segments
    (columns ``nrmse_*``) and on the validation segments (``*_validation``); the size is selected on the
    validation errors only (``selected``)."""
    trials = pd.concat([pd.read_csv(p) for p in trial_paths], ignore_index=True)
    parts = []
    for part, suffix in (("test", ""), ("validation", "_validation")):
        rows = trials[trials["part"] == part]
        wide = rows.pivot_table(index="n_hidden", columns=["network", "mode"], values="nrmse")
        wide.columns = [f"nrmse_{'free_run_trained' if n.startswith('free') else 'one_step_trained'}_"
                        f"{m.replace('-', '_')}{suffix}" for n, m in wide.columns]  # fmt: skip
        nmse = rows[(rows["network"] == "one-step trained") & (rows["mode"] == "one-step")].set_index("n_hidden")
        wide[f"normalised_mse_one_step{suffix}"] = nmse["normalised_mse"]
        parts.append(wide)
    wide = pd.concat(parts, axis=1)
    wide["model_rate_Hz"] = trials.groupby("n_hidden")["model_rate_Hz"].first()
    wide = wide.reset_index().sort_values("n_hidden")
    best = int(wide.loc[wide["nrmse_free_run_trained_free_run_validation"].idxmin(), "n_hidden"])
    wide["selected"] = wide["n_hidden"] == best
    tables.write_table(
        wide, csv, md, "Hidden-layer study: errors against the number of hidden neurons q",
        "nrmse_*: test segments; *_validation: validation segments (carved from the training blocks). One-step: "
        "the measured previous force as input; free run: the network's own output. Selected on the validation "
        f"segments only: the smallest free-run validation NRMSE (free-run-trained network) is at q = {best}.",
    )  # fmt: skip


def fig_hidden_layer(study_path: str, paths: list[str]) -> None:
    figures.hidden_layer_study(pd.read_csv(study_path), paths)


def fig06(ablation_path: str, forward_path: str, frequency_Hz: float, current_A: float, paths: list[str]) -> None:
    figures.fig06(pd.read_parquet(ablation_path), pd.read_parquet(forward_path), frequency_Hz, current_A, paths)


def fig07(predictions_path: str, paths: list[str]) -> None:
    figures.fig07(pd.read_parquet(predictions_path), paths)


def _present_views(views: dict, frame: pd.DataFrame) -> dict:
    """The views with only the channels ``frame`` has (a views list names every model's channels); empty
    views dropped."""
    present = {title: [c for c in cols if c in frame.columns] for title, cols in views.items()}
    return {title: cols for title, cols in present.items() if cols}


def record_predictions(path: str, views: dict, out: str) -> None:
    """Write a predictions file (long format, one row per sample) to a rerun recording."""
    frame = pd.read_parquet(path)
    _recording.write_recording(frame, out, application_id=f"mrcascade-{Path(out).stem}",
                               views=_present_views(views, frame))  # fmt: skip


def train_inverse_model(
    data_path: str, forward_path: str, cfg: dict, model_out: str, errors_csv: str, errors_md: str,
    tracking_csv: str, tracking_md: str, predictions_out: str,
) -> None:  # fmt: skip
    """Train the inverse network on the forward network (Section 3.1) and track a desired force with the two
    in series (Fig. 9); write the model, the current-error and force-tracking tables and the time series."""
    from .identification.bpnet import data_fingerprint
    from .identification.features import contiguous_split
    from .identification.forward import model_data
    from .identification.inverse import identification_errors, identify_inverse, track_force, tracking_errors

    inv_cfg = cfg["inverse"]
    md = model_data(read_parquet(data_path), cfg["decimate"])
    split = contiguous_split(md, cfg["train_fraction"], cfg["split_blocks"], cfg["validation_fraction"])
    forward = _forward_network(forward_path)
    ident = identify_inverse(forward, *(split.segments(md, part) for part in ("train", "validation", "test")),
                             inv_cfg, profile_seed=inv_cfg["profile_seed"])  # fmt: skip
    for label, r in (("one-step", ident.one_step), ("free-run", ident.free_run)):
        log.info("inverse %s LM: %d epochs, %.1f s, stop: %s", label, r.epochs, r.wall_time_s, r.stop_reason)
    ident.free_run.save(model_out, data_fingerprint(ident.train.frame(), f"{data_path} through {forward_path}"))
    errors = identification_errors(ident)
    tables.write_table(
        errors, errors_csv, errors_md, "Inverse network: current error",
        "Inputs: displacement, velocity, force at this sample, current at the previous sample; output: current. "
        "Trained on the forward network driven by random current steps (ERRATA.md, E19), early-stopped on "
        "validation segments carved from the training blocks; test: held-out segments with a fresh current "
        "profile, scored once. Free run: the network's previous output, clipped to "
        f"{list(inv_cfg['levels_A'])} A, fed back.",
    )  # fmt: skip
    desired = ident.test.frame()
    track = track_force(forward, ident.network, desired, desired["force_N"].to_numpy(), ident.current_range_A)
    tracking = tracking_errors(track)
    tables.write_table(tracking, tracking_csv)
    overall = tracking[tracking["test_id"] == "all"]
    with atomic_write(tracking_md) as tmp:
        tmp.write_text(tables.to_markdown(
            overall, "Forward network in series with the inverse network: force tracking (Fig. 9)",
            f"Desired force: the forward network's force under a random current profile, on {len(tracking) - 1} "
            "held-out segments; all samples together (per segment in the CSV).",
        ))  # fmt: skip
    out = track.frame()
    out["current_true_A"] = desired["current_cmd_A"].to_numpy()
    with atomic_write(predictions_out) as tmp:
        out.to_parquet(tmp, index=False)


def fig09(predictions_path: str, test_id: str, paths: list[str]) -> None:
    figures.fig09(pd.read_parquet(predictions_path), test_id, paths)


def controller_analysis(
    linear_path: str, gains_cfg: dict, law_cfg: dict, study_cfg: dict, poles_csv: str, poles_md: str,
    rate_csv: str, rate_md: str,
) -> None:  # fmt: skip
    """Poles of every variant of the triple-step law, and the sampled law at several rates, on the linear block."""
    from .control.analysis import pole_table, rate_table
    from .control.triple_step import PlantModel, TripleStepGains
    from .identification.hammerstein import load_linear_block

    plant = PlantModel.from_second_order(load_linear_block(linear_path))
    gains = TripleStepGains.from_mapping(gains_cfg)
    poles = pole_table(plant, gains)
    tables.write_table(
        poles, poles_csv, poles_md, "Triple-step law on the identified linear block: closed-loop poles [rad/s]",
        f"Gains k0 = {gains.k0:g}, k1 = {gains.k1:g}, k2 = {gains.k2:g}; plant a = {plant.a:.6g}, "
        f"b = {plant.b:.6g}, c = {plant.c:.6g}; exact states, continuous time (ERRATA.md, E21).",
    )  # fmt: skip
    rate = rate_table(
        plant, gains, study_cfg["rates_Hz"], amplitude_N=study_cfg["reference_amplitude_N"],
        frequency_Hz=study_cfg["reference_frequency_Hz"], duration_s=study_cfg["duration_s"],
        settle_s=study_cfg["settle_s"], form=law_cfg["form"], output_gain=law_cfg["output_gain"],
    )  # fmt: skip
    log.info("rate study:\n%s", rate.to_string())
    tables.write_table(
        rate, rate_csv, rate_md, "Triple-step law sampled at several control rates",
        f"Law: form {law_cfg['form']}, output gain {law_cfg['output_gain']}; reference "
        f"{study_cfg['reference_amplitude_N']:g} N at {study_cfg['reference_frequency_Hz']:g} Hz from rest, error "
        f"after {study_cfg['settle_s']:g} s; zero-order hold, exact states. Unstable rates have no error.",
    )  # fmt: skip


def _tracking_setup(forward_path: str, inverse_path: str, linear_path: str, control_cfg: dict, sim_cfg: dict,
                    model_sample_time_s: float):  # fmt: skip
    from .control.rates import model_rate_factor
    from .control.section4 import TrackingSetup
    from .control.triple_step import PlantModel, TripleStepLaw
    from .identification.hammerstein import load_linear_block

    linear = load_linear_block(linear_path)
    law = TripleStepLaw.from_mapping(PlantModel.from_second_order(linear), control_cfg)
    factor = model_rate_factor(model_sample_time_s, control_cfg["rate_Hz"])
    return TrackingSetup(_forward_network(forward_path), _inverse_network(inverse_path), linear, law, factor, sim_cfg)


def section4_simulation(
    forward_path: str, inverse_path: str, linear_path: str, reference_path: str, control_cfg: dict, sim_cfg: dict,
    model_sample_time_s: float, seed: int, table2_csv: str, table2_md: str, motion_csv: str, motion_md: str,
    variants_csv: str, variants_md: str, series_out: str,
) -> None:  # fmt: skip
    """Table 2: the paper's two references tracked on the Hammerstein model by the cascade and by OLC-IM,
    with the piston motion chosen per reference, the cascade's variants and every time series."""
    from .control.section4 import track_reference, variant_rows

    setup = _tracking_setup(forward_path, inverse_path, linear_path, control_cfg, sim_cfg, model_sample_time_s)
    ref = tables.read_reference_values(reference_path)
    base = float(sim_cfg["percent_base_N"])
    rows, candidates, variants, frames = [], [], [], []
    for signal, spec in sim_cfg["references"].items():
        cases, cand = track_reference(setup, signal, spec, spec["duration_s"], spec["settle_s"])
        chosen = cand[cand["chosen"]].iloc[0]
        log.info("%s: lead %.1f ms, reference outside the band on %.2f %% of the window", signal,
                 chosen["lead_ms"], chosen["outside_band_pct"])  # fmt: skip
        candidates.append(cand)
        for case in cases:
            m = case.metrics(base)
            row = {"signal": signal, "controller": case.controller, **m}
            if case.controller == "cascade":
                row.update({
                    "paper_max_error_kN": tables.reference(ref, f"table2_{signal}_max_error"),
                    "paper_error_pct": tables.reference(ref, f"table2_{signal}_error_pct"),
                    "paper_mse_kN2": tables.reference(ref, f"table2_{signal}_mse"),
                })  # fmt: skip
            rows.append(row)
            frames.append(case.frame())
        variants += variant_rows(setup, cases[0], spec, float(sim_cfg["noise_N"]), seed)
    table = pd.DataFrame(rows)
    for q in ("max_error_kN", "mse_kN2"):
        table[f"ratio_{q}"] = table[q] / table[f"paper_{q}"]
    log.info("Table 2:\n%s", table.to_string())
    opts = setup.engine_options
    tables.write_table(
        table, table2_csv, table2_md, "Table 2: force tracking on the Hammerstein model",
        f"Plant: the identified Hammerstein model; control rate {control_cfg['rate_Hz']:g} Hz, networks updated "
        f"'{opts['network_update']}', band limit {opts['band_limit']} (ERRATA.md, E22). Measures after each "
        f"reference's settle time; error_pct = max error / {base:g} N (E24). outside_band_pct: share of those "
        "samples where no current in the range could produce the reference along the chosen piston motion "
        "(E23); max_error_in_band_kN: the largest error on the other samples. Paper values beside the cascade.",
    )  # fmt: skip
    tables.write_table(
        pd.concat(candidates, ignore_index=True), motion_csv, motion_md, "Piston motion of the Section 4 runs",
        "Velocity proportional to the reference, earlier by the lead; the chosen lead has the smallest share of "
        "samples outside the achievable force band (ERRATA.md, E23).",
    )  # fmt: skip
    tables.write_table(
        pd.DataFrame(variants), variants_csv, variants_md, "The cascade on the Table 2 references, one option changed",
        "default: as Table 2. exact states: the plant's states instead of the observer's. sensor noise: white "
        "Gaussian noise on the measured force. no band limit: the inverse network fed the law's output as is. "
        "networks held: networks evaluated at the model rate only, outputs held (ERRATA.md, E22). NaN: diverged.",
    )  # fmt: skip
    with atomic_write(series_out) as tmp:
        pd.concat(frames, ignore_index=True).to_parquet(tmp, index=False)


def five_frequency_study(
    forward_path: str, inverse_path: str, linear_path: str, control_cfg: dict, sim_cfg: dict,
    model_sample_time_s: float, csv: str, md: str, series_out: str,
) -> None:  # fmt: skip
    """The sinusoidal reference at several frequencies, cascade against OLC-IM (every run one engine call)."""
    from .control.section4 import track_reference

    setup = _tracking_setup(forward_path, inverse_path, linear_path, control_cfg, sim_cfg, model_sample_time_s)
    study = sim_cfg["five_frequency"]
    base = float(sim_cfg["percent_base_N"])
    keep = int(sim_cfg["record_every"])
    rows, frames = [], []
    for f in study["frequencies_Hz"]:
        spec = {"kind": "sine", "amplitude_N": float(study["amplitude_N"]), "frequency_Hz": float(f)}
        cases, cand = track_reference(setup, f"sine_{f:g}Hz", spec, study["cycles"] / f, study["settle_cycles"] / f)
        chosen = cand[cand["chosen"]].iloc[0]
        for case in cases:
            rows.append({"frequency_Hz": float(f), "controller": case.controller, **case.metrics(base),
                         "lead_ms": chosen["lead_ms"], "peak_speed_m_s": case.motion.peak_speed_m_s,
                         "stroke_mm": 1e3 * case.motion.stroke_m})  # fmt: skip
            frames.append(case.frame().iloc[::keep])
    table = pd.DataFrame(rows)
    log.info("five-frequency study:\n%s", table.to_string())
    tables.write_table(
        table, csv, md, "Sinusoidal reference at several frequencies: cascade and OLC-IM",
        f"Amplitude {study['amplitude_N']:g} N, {study['cycles']} cycles, measured over the last "
        f"{study['cycles'] - study['settle_cycles']}; piston motion chosen per frequency as in Table 2 (ERRATA.md, "
        "E23); at low frequencies the stroke limit lowers the piston speed and with it the achievable force.",
    )  # fmt: skip
    with atomic_write(series_out) as tmp:
        pd.concat(frames, ignore_index=True).to_parquet(tmp, index=False)


def fig_tracking(series_path: str, signal: str, title: str, paths: list[str]) -> None:
    figures.tracking(pd.read_parquet(series_path), signal, title, paths)


def fig_five_frequency(table_path: str, paths: list[str]) -> None:
    figures.five_frequency(pd.read_csv(table_path), paths)


def record_simulation(path: str, views: dict, sample_time_s: float, out: str) -> None:
    """Write simulation time series (long format, ``test_id`` per run) to a rerun recording, thinned to
    about ``sample_time_s`` [s] per sample (every n-th sample; n = 1 when the file is already that coarse)."""
    frame = pd.read_parquet(path)
    dt = float(frame.groupby("test_id", sort=False)["time_s"].apply(lambda t: t.diff().median()).min())
    every = max(1, round(sample_time_s / dt))
    frame = frame[frame.groupby("test_id", sort=False).cumcount() % every == 0]
    present = _present_views(views, frame)
    log.info("%s: every %d-th sample of %d runs", path, every, frame["test_id"].nunique())
    _recording.write_recording(frame, out, application_id=f"mrcascade-{Path(out).stem}", views=present)


def _rig_setup(testbed_path, forward_path, inverse_path, linear_path, control_cfg, seat_cfg, sim_cfg,
               model_sample_time_s):  # fmt: skip
    from .identification.hammerstein import load_linear_block
    from .seat.experiments import RigSetup

    return RigSetup.build(
        _rig.Testbed.load(testbed_path), _forward_network(forward_path), _inverse_network(inverse_path),
        load_linear_block(linear_path), control_cfg, seat_cfg, sim_cfg, model_sample_time_s,
    )  # fmt: skip


def _temperatures(testbed, hot_state_path: str) -> dict[str, float]:
    hot = json.loads(Path(hot_state_path).read_text())["final_temperature_C"]
    return {"room": float(testbed.thermal.ambient_C), "hot": float(hot)}


def seat_experiments(
    testbed_path: str, hot_state_path: str, forward_path: str, inverse_path: str, linear_path: str,
    reference_path: str, control_cfg: dict, seat_cfg: dict, sim_cfg: dict, model_sample_time_s: float, seed: int,
    table_paths: list[str], comfort_csv: str, comfort_md: str, claims_csv: str, claims_md: str, series_out: str,
) -> None:  # fmt: skip
    """Section 5: every road at room and high temperature with every lower level on the testbed rig;
    Tables 3-6 (``table_paths``: csv, md for each of the four), the ride-comfort table, the claims and
    the time series (every ``seat.record_every``-th step)."""
    from .seat.experiments import build_roads, claims_table, comfort_table, paper_table, run_experiments

    setup = _rig_setup(testbed_path, forward_path, inverse_path, linear_path, control_cfg, seat_cfg, sim_cfg,
                       model_sample_time_s)  # fmt: skip
    temps = _temperatures(setup.testbed, hot_state_path)
    roads = build_roads(seat_cfg["roads"], float(control_cfg["rate_Hz"]), seed)
    runs = run_experiments(setup, roads, temps, seed)
    settle = {name: float(r["settle_s"]) for name, r in seat_cfg["roads"].items()}
    ref = tables.read_reference_values(reference_path)
    table_roads = list(seat_cfg["table_roads"])
    specs = [("table3", "room", "cascade", "cascaded control, room temperature"),
             ("table4", "room", "olc_im", "OLC-IM, room temperature"),
             ("table5", "hot", "cascade", "cascaded control, high temperature"),
             ("table6", "hot", "olc_im", "OLC-IM, high temperature")]  # fmt: skip
    made = []
    for k, (key, cond, lower, title) in enumerate(specs):
        t = paper_table(runs, cond, lower, table_roads, settle, ref, key)
        made.append(t)
        tables.write_table(
            t, table_paths[2 * k], table_paths[2 * k + 1], f"{key.capitalize()}: force tracking, {title}",
            f"Seat rig on the virtual testbed at {temps[cond]:.1f} degC at the start; desired force: the barrier "
            f"SMC's, limited to the models' force band (ERRATA.md, E26-E28); after each road's settle time.",
        )  # fmt: skip
        log.info("%s:\n%s", key, t.to_string())
    comfort = comfort_table(runs, settle)
    tables.write_table(
        comfort, comfort_csv, comfort_md, "Ride comfort and piston motion of every seat experiment",
        "RMS and ISO 2631-1 Wk-weighted RMS seat acceleration, VDV (Wk), peak and RMS stroke; the piston "
        "velocity range against the trained range (up to 0.524 m/s); force tracking as in Tables 3-6.",
    )  # fmt: skip
    claims = claims_table(
        *made,
        comfort,
        seat_cfg["comfort_claim_road"],
        {**{f"table{k}": table_paths[2 * (k - 3)] for k in (3, 4, 5, 6)}, "comfort": comfort_csv},
    )
    tables.write_table(claims, claims_csv, claims_md, "The paper's Section 5 claims, checked on our results")
    log.info("claims:\n%s", claims.to_string())
    every = int(seat_cfg["record_every"])
    frames = []
    for (cond, road, lower), f in runs.items():
        f = f.iloc[::every].copy()
        f.insert(0, "test_id", f"{cond}/{road}/{lower}")
        frames.append(f)
    with atomic_write(series_out) as tmp:
        pd.concat(frames, ignore_index=True).to_parquet(tmp, index=False)


def seat_temperature_sweep(
    testbed_path: str, hot_state_path: str, forward_path: str, inverse_path: str, linear_path: str,
    control_cfg: dict, seat_cfg: dict, sim_cfg: dict, model_sample_time_s: float, seed: int, csv: str, md: str,
) -> None:  # fmt: skip
    """Force tracking of OLC-IM and the cascade as the damper temperature rises from ambient to hot."""
    import numpy as np

    from .seat.experiments import build_roads, temperature_sweep

    setup = _rig_setup(testbed_path, forward_path, inverse_path, linear_path, control_cfg, seat_cfg, sim_cfg,
                       model_sample_time_s)  # fmt: skip
    temps = _temperatures(setup.testbed, hot_state_path)
    sweep = seat_cfg["temperature_sweep"]
    name = sweep["road"]
    road = build_roads({name: seat_cfg["roads"][name]}, float(control_cfg["rate_Hz"]), seed)[name]
    grid = np.linspace(temps["room"], temps["hot"], int(sweep["steps"]))
    table = temperature_sweep(setup, road, grid, float(seat_cfg["roads"][name]["settle_s"]), seed)
    tables.write_table(
        table, csv, md, f"Force tracking against damper temperature, {name} road",
        f"Damper temperature at the start of each run, from ambient to the hot state ({temps['hot']:.1f} degC); "
        "models as trained at room temperature.",
    )  # fmt: skip


def fig_seat_tracking(series_path: str, roads: list[str], condition: str, title: str, paths: list[str]) -> None:
    figures.seat_tracking(pd.read_parquet(series_path), roads, condition, title, paths)


def fig_seat_bumps(series_path: str, road: str, condition: str, title: str, paths: list[str]) -> None:
    figures.seat_bumps(pd.read_parquet(series_path), road, condition, title, paths)


def fig_temperature_sweep(table_path: str, paths: list[str]) -> None:
    figures.temperature_sweep(pd.read_csv(table_path), paths)


def paper_comparison(reference_path: str, map_path: str, table_paths: list[str], csv: str, md: str) -> None:
    """Every paper number beside ours (``resources/paper_comparison.csv`` says where ours is)."""
    folder = _one_folder(table_paths, "the compared tables")
    table = tables.paper_comparison(tables.read_reference_values(reference_path),
                                    tables.read_comparison_map(map_path), folder)  # fmt: skip
    n_in = int(table["within_tolerance"].sum())
    log.info("%d of %d paper numbers within their tolerance band", n_in, len(table))
    tables.write_table(
        table, csv, md, "The paper's numbers beside ours",
        f"ratio = ours / paper; within_tolerance: paper / f <= ours <= paper f with f = tolerance_factor, or "
        f"ours <= paper f where the paper states an upper bound (the bands are data: "
        f"resources/paper_comparison.csv). {n_in} of {len(table)} within their band.",
    )  # fmt: skip


def claims(spec_path: str, table_paths: list[str], seat_path: str, csv: str, md: str) -> None:
    """Every qualitative claim of the paper with our verdict (``resources/claims.csv`` says how to check it)."""
    from . import claims as claims_mod

    folder = _one_folder([*table_paths, seat_path], "the claims' tables")
    spec = claims_mod.read_claims_spec(spec_path)
    table = claims_mod.evaluate_claims(spec, folder, seat_claims=pd.read_csv(seat_path))
    counts = table["verdict"].value_counts()
    log.info("claims: %s", ", ".join(f"{int(counts.get(v, 0))} {v}" for v in claims_mod.VERDICTS))
    tables.write_table(
        table, csv, md, "The paper's qualitative claims, checked on our results",
        "verdict: holds, does not hold, or not testable here (evidence says why). The checks are data: "
        f"{spec_path}; the Section 5 claims come from {seat_path}.",
    )  # fmt: skip
