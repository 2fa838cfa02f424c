"""Stage 1 entry points: the testbed's calibration on measured data, heating, the data protocol."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from ..data import atomic_write, read_measured_files, read_parquet, write_parquet
from ..protocol import generate_protocol, heat_testbed, table1
from ..recording import write_recording
from ..settings import CharacteristicsSettings, HeatingSettings, ProtocolSettings, TestbedSettings, from_mapping
from ..tables import read_reference_values, write_table
from ..testbed import params as testbed_params
from ..testbed.calibration import CalibrationSettings, calibrate
from ..testbed.characteristics import testbed_characteristics
from ..testbed.rig import Testbed
from ..testbed.uncertainty import calibration_uncertainty

log = logging.getLogger(__name__)


def write_json(obj: dict, path) -> None:
    with atomic_write(path) as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n")


def calibrate_testbed(input, output, params) -> None:
    """Fit the testbed's damper to the measured files (``input``: the files); write the testbed
    (``output.testbed``), the per-file table (``output.table``) and the fit's series (``output.fit``)."""
    data = read_measured_files(list(input))
    base = Testbed.from_settings(from_mapping(TestbedSettings, params.testbed, "testbed"))
    settings = CalibrationSettings.from_mapping(params.calibration)
    log.info("calibrating %s on %d files", settings.parameters, len(data.test_ids))
    result = calibrate(base, data, settings)
    table = result.table
    summary = {
        "files": len(table), "nrmse_median": float(table["nrmse"].median()), "nrmse_max": float(table["nrmse"].max()),
        "fitted_parameters": list(settings.parameters), "initial_damper": testbed_params.as_dict(result.initial),
        "starts": [{"overrides": f.start, "cost_initial": f.cost_initial, "cost_final": f.cost_final,
                    "evaluations": f.nfev, "message": f.message} for f in result.starts],
    }  # fmt: skip
    log.info("calibration summary (%.1f s): %s; before: median NRMSE %.2f %%", result.wall_time_s, summary,
             100 * table["nrmse_initial"].median())  # fmt: skip
    result.testbed.save(output.testbed, {"calibration": summary})
    write_table(table, output.table)
    with atomic_write(output.fit) as tmp:
        result.fit.to_parquet(tmp, index=False)


def heat(input, output, params) -> None:
    """Run the heating programme; write its data (``output.data``) and the hot state (``output.state``)."""
    testbed = Testbed.load(input.testbed)
    heating = from_mapping(HeatingSettings, params.heating, "protocol.heating")
    result = heat_testbed(testbed, heating, params.seed)
    state = result.state(heating)
    log.info("heating: %s", state)
    write_parquet(result.data, output.data)
    write_json(state, output.state)


def generate(input, output, params) -> None:
    """The protocol's data at ``params.condition`` (room: ambient start; hot: from ``input.hot_state``)."""
    testbed = Testbed.load(input.testbed)
    if params.condition == "hot":
        hot_state = getattr(input, "hot_state", None)
        if hot_state is None:
            raise ValueError("the hot condition needs the hot state of the heating run")
        T0 = json.loads(Path(hot_state).read_text())["final_temperature_C"]
    else:
        T0 = testbed.thermal.ambient_C
    protocol = from_mapping(ProtocolSettings, params.protocol, "protocol")
    data = generate_protocol(testbed, protocol, params.condition, params.seed, T0)
    log.info("%s: %d tests, %d samples, start temperature %.2f degC", params.condition, len(data.test_ids),
             len(data.frame), T0)  # fmt: skip
    write_parquet(data, output[0])


def record_data(input, output, params) -> None:
    """Every channel of a data set as a rerun recording with an embedded blueprint."""
    data = read_parquet(input[0])
    write_recording(data.frame, output[0], application_id=f"mrcascade-{Path(output[0]).stem}", units=params.units,
                    views=params.views, conditions=params.conditions)  # fmt: skip


def table_1(input, output, params) -> None:
    """Table 1, measured on the generated room-temperature data (``input.data``)."""
    table = table1(read_parquet(input.data), read_reference_values(input.reference), params.ramp_cycles)
    write_table(table, output.csv)


def characteristics(input, output, params) -> None:
    """The calibrated testbed at the paper's operating point."""
    testbed = Testbed.load(input.testbed)
    heating = json.loads(Path(input.hot_state).read_text())
    cfg = from_mapping(CharacteristicsSettings, params.characteristics, "characteristics")
    table = testbed_characteristics(
        testbed, heating, read_parquet(input.room), cfg, read_reference_values(input.reference)
    )
    write_table(table, output.csv)


def uncertainty(input, output, params) -> None:
    """The calibrated damper parameters' covariance on the calibration files (``input.files``) at the calibrated
    testbed (``input.testbed``): the file the Monte Carlo draws testbeds from, and its table."""
    testbed = Testbed.load(input.testbed)
    data = read_measured_files(list(input.files))
    result = calibration_uncertainty(testbed, data, CalibrationSettings.from_mapping(params.calibration),
                                     params.inflation)  # fmt: skip
    log.info("calibration uncertainty: inflation %.3g (lag-one autocorrelation %.4f of %d residuals), held %s",
             result.inflation, result.residual_lag1, result.samples, result.held)  # fmt: skip
    result.save(output.uncertainty)
    write_table(result.table(testbed.damper), output.table)
