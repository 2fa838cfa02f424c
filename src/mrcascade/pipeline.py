"""File-level entry points, one per workflow rule.

Each function reads its inputs, calls the science in the package, and writes
its outputs atomically; the workflow's scripts only unpack Snakemake's
objects and call one of these.  They are usable (and tested) without Snakemake.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

import pandas as pd

from . import figures, tables
from .data import atomic_write, read_measured_files, read_parquet, write_parquet
from .protocol import generate_protocol, heat_testbed
from .recording import write_recording
from .testbed.calibration import CalibrationSettings, calibrate
from .testbed.params import as_dict
from .testbed.rig import Testbed

log = logging.getLogger(__name__)


def _write_json(obj: dict, path: str | os.PathLike) -> None:
    with atomic_write(path) as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n")


def calibrate_testbed(
    files: list[str], testbed_cfg: dict, calibration_cfg: dict,
    testbed_out: str, table_out: str, md_out: str, fit_out: str,
) -> None:  # fmt: skip
    """Fit the testbed's damper to the measured files; write testbed, table and fit series."""
    data = read_measured_files(files)
    base = Testbed.from_config(testbed_cfg)
    settings = CalibrationSettings.from_mapping(calibration_cfg)
    log.info("calibrating %s on %d files", settings.parameters, len(data.test_ids))
    result = calibrate(base, data, settings)
    table = result.table
    summary = {
        "files": len(table),
        "nrmse_median": float(table["nrmse"].median()),
        "nrmse_max": float(table["nrmse"].max()),
        "fitted_parameters": list(settings.parameters),
        "initial_damper": as_dict(result.initial),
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
    testbed = Testbed.load(testbed_path)
    result = heat_testbed(testbed, heating_cfg, seed)
    state = result.state(heating_cfg)
    log.info("heating: %s", state)
    write_parquet(result.data, data_out)
    _write_json(state, state_out)


def generate(testbed_path: str, hot_state_path: str | None, protocol_cfg: dict, condition: str, seed: int, out: str):
    """Generate the protocol's data at ``condition`` (room: ambient start; hot: heated start)."""
    testbed = Testbed.load(testbed_path)
    if condition == "hot":
        if hot_state_path is None:
            raise ValueError("the hot condition needs the hot state of the heating run")
        T0 = json.loads(Path(hot_state_path).read_text())["final_temperature_C"]
    else:
        T0 = testbed.thermal.ambient_C
    data = generate_protocol(testbed, protocol_cfg, condition, seed, T0)
    log.info(
        "%s: %d tests, %d samples, start temperature %.2f degC", condition, len(data.test_ids), len(data.frame), T0
    )
    write_parquet(data, out)


def record(data_path: str, views: dict, out: str) -> None:
    """Write every channel of a data set to a rerun recording with an embedded blueprint."""
    data = read_parquet(data_path)
    write_recording(data.frame, out, application_id=f"mrcascade-{Path(out).stem}", views=views)


def validate_measured(testbed_path: str, files: list[str], calibration_files: list[str], csv: str, md: str):
    """Free-run NRMSE of the calibrated testbed on every file of the validation folder."""
    testbed = Testbed.load(testbed_path)
    data = read_measured_files(files)
    table = tables.measured_validation(testbed, data, calibration_files)
    held_out = table[~table["in_calibration"]]
    notes = (
        f"{len(table)} files; {len(held_out)} not used by the calibration. "
        f"Median NRMSE {table['nrmse_testbed'].median():.2%}, worst {table['nrmse_testbed'].max():.2%}."
    )
    tables.write_table(table, csv, md, "Testbed against measured validation data", notes)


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
    testbed = Testbed.load(testbed_path)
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
    data_path: str, cfg: dict, model_out: str, errors_csv: str, errors_md: str, by_test_csv: str, predictions_out: str
) -> None:
    """Train the forward static network (one-step, then free-run LM); write it and its error tables."""
    # Imported here: torch takes seconds to import, and the other rules' jobs do not need it.
    from .identification.forward import forward_errors, free_run_by_test, identify_forward, predictions

    ident = identify_forward(read_parquet(data_path), cfg)
    for label, r in (("one-step", ident.one_step), ("free-run", ident.free_run)):
        log.info("%s LM: %d epochs, %.1f s, stop: %s, train %.3g, val %s",
                 label, r.epochs, r.wall_time_s, r.stop_reason, r.train_mse, r.val_mse)  # fmt: skip
    ident.free_run.save(model_out)
    errors = forward_errors(ident)
    test_free = errors[(errors["network"] == "free-run trained") & (errors["mode"] == "free-run")
                       & (errors["part"] == "test")]  # fmt: skip
    tables.write_table(
        errors, errors_csv, errors_md, "Forward static network: one-step and free-run errors",
        f"{len(ident.data.test_ids)} sinusoidal tests at {1000 / cfg['decimate']:g} Hz (DAQ 1 kHz / "
        f"{cfg['decimate']}); contiguous {cfg['train_fraction']:.0%}/{1 - cfg['train_fraction']:.0%} split in "
        f"{cfg['split_blocks']} blocks per test. Free run: each segment from its first measured force, then the "
        f"network's own output. The model is judged by the free-run test error "
        f"(NRMSE {float(test_free['nrmse'].iloc[0]):.2%}).",
    )  # fmt: skip
    tables.write_table(free_run_by_test(ident), by_test_csv)
    with atomic_write(predictions_out) as tmp:
        predictions(ident).to_parquet(tmp, index=False)


def fig05(predictions_path: str, frequency_Hz: float, currents_A: list[float], paths: list[str]) -> None:
    figures.fig05(pd.read_parquet(predictions_path), frequency_Hz, currents_A, paths)
