"""Every bad input the pipeline rejects, in one table, each tried through the real entry point.

:data:`BAD_INPUTS` lists what is bad, where (the config key, file or column
the message names), how the bad input is made, a fragment of the message, the
recipe that makes it and the entry point that must refuse it.

Configuration and measured-data cases (entry :data:`LOADING`) are checked in
process: in a temporary work folder (as in ``tests/test_workflow.py``) whose
``results/`` already holds files, the config files are read and merged with
Snakemake's own functions in Snakemake's order, then the checks the workflow
runs while it loads are called: ``check_config_file`` (the Snakefile, before
its ``configfile:``) and ``check_inputs`` (``workflow/rules/common.smk``:
``validate_config`` with ``workflow/schemas/config.schema.yaml`` and
``check_measured_dir`` on both folders), through the same
``stop_on_input_error`` wrapper.  The loading must stop with the message and
leave ``results/`` as it was (content and modification time).  The case's id
names its failure class (``config-``: a value against the schema, ``cross-``:
a rule between keys, ``yaml-``: a config file that does not read, ``folder-``:
a measured-data folder, ``measured-``: a measured file), and the class is
checked independently of the message; :data:`END_TO_END` names one case per
class that also runs ``snakemake -n``, whose output must hold the in-process
message.  Two measured-file encodings are accepted, not refused (message
None): they must load and read as the clean file.

Results-file cases (entry: a stage entry point of :mod:`mrcascade.stages`) spoil a
file of a ``results/`` tree (a network's ``.npz`` or ``.json`` sidecar, the
linear block, the calibrated testbed, a Parquet data set); its loader must
refuse it, and the entry point that consumes it must raise the same error
before it writes, replaces or leaves a temporary of any output in ``results/``.

In a message fragment ``...`` stands for any text, and ``{name}`` for a path,
pattern or line number of the case: ``{file}``, ``{folder}``, ``{target}`` (of
a link), ``{pattern}``, ``{line}`` and ``{next}`` (line numbers of
config/config.yaml) from the recipe, and for the results tree ``{weights}``
and ``{sidecar}`` (``models/forward.npz`` and ``.json``), ``{inverse}`` and
``{inverse_sidecar}``, ``{linear}`` (``models/linear_block.json``),
``{testbed}`` (``testbed/calibrated_testbed.json``) and ``{data}``
(``data/room.parquet``).
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import json
import os
import re
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np
import pandas as pd
import pytest
from snakemake.common.configfile import load_configfile
from snakemake.exceptions import WorkflowError
from snakemake.utils import update_config

from mrcascade.config import ConfigError, schema_problem, validate_config
from mrcascade.data import DamperData, DataError, measured_files, read_measured_file, read_parquet, write_parquet
from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.features import FORWARD_INPUTS
from mrcascade.identification.hammerstein import load_linear_block, save_linear_block
from mrcascade.identification.inverse import INVERSE_INPUTS
from mrcascade.identification.linear_block import SecondOrder
from mrcascade.stages import identification, simulation
from mrcascade.stages import testbed as testbed_stage
from mrcascade.testbed.rig import Testbed
from mrcascade.workflow_support import check_config_file, check_inputs

from .conftest import MEASURED, ROOT
from .test_workflow import TEST_CONFIG, make_workdir, snakemake, snapshot

LOADING = "workflow loading"  # Snakemake's config merge, check_config_file, check_inputs (in process)
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
GOOD_FILE = MEASURED / "calibration" / "5mm3Hz1A.txt"  # 4 columns, 1 kHz, 4.56 mm peak; matches .test's pattern


@dataclass(frozen=True)
class BadInput:
    what: str  # what is bad (for an accepted input: the decision and why)
    where: str  # the config key, file or column the message names
    how: str  # how the bad input is made
    message: str | None  # expected message fragment; None: accepted, read as the clean input
    make: Callable  # builds it (see the recipes below)
    entry: str = LOADING  # where it is tried: the workflow's loading, or a stage entry point (ENTRIES)


# --------------------------------------------------------------------------- recipes: loading cases
# A loading recipe is called with the work folder and a scratch folder and returns the config files to add
# after .test/config.yaml and the names ({file}, {folder}, ...) the message holds.


def override(text: str) -> Callable:
    def make(work: Path, tmp: Path):
        path = tmp / "override.yaml"
        path.write_text(text)
        return [path], {}

    return make


def config_file(edit: Callable[[str], tuple[str, dict]]) -> Callable:
    """The work folder's config/config.yaml replaced by ``edit`` of the repository's (text, names)."""

    def make(work: Path, tmp: Path):
        text, names = edit((ROOT / "config" / "config.yaml").read_text())
        (work / "config").unlink()  # a link to the repository's config/ in make_workdir
        (work / "config").mkdir()
        (work / "config" / "config.yaml").write_text(text)
        return [], names

    return make


def without_line(line_start: str):
    def edit(text):
        lines = text.splitlines(keepends=True)
        kept = [ln for ln in lines if not ln.startswith(line_start)]
        assert len(kept) == len(lines) - 1, line_start
        return "".join(kept), {}

    return edit


def unclosed_list(line_start: str):
    """``line_start value`` becomes ``line_start [value``: YAML sees the error on the next line."""

    def edit(text):
        lines = text.splitlines(keepends=True)
        k = next(k for k, ln in enumerate(lines) if ln.startswith(line_start))
        lines[k] = lines[k].replace(line_start, line_start + "[", 1)
        return "".join(lines), {"line": str(k + 1), "next": str(k + 2)}

    return edit


def measured_dir(key: str, folder: Path) -> Path:
    path = folder.parent / f"{folder.name}.yaml"
    path.write_text(f"measured:\n  {key}: {folder}\n")
    return path


def measured_bytes(edit: Callable[[bytes], bytes]) -> Callable:
    """measured.calibration_dir set to a folder holding 5mm3Hz1A.txt with its bytes edited by ``edit``."""

    def make(work: Path, tmp: Path):
        folder = tmp / "measured"
        folder.mkdir()
        path = folder / GOOD_FILE.name
        path.write_bytes(edit(GOOD_FILE.read_bytes()))
        return [measured_dir("calibration_dir", folder)], {"file": str(path)}

    return make


def measured(edit: Callable[[list[str]], list[str]]) -> Callable:
    """measured.calibration_dir set to a folder holding 5mm3Hz1A.txt with its lines edited by ``edit``."""
    return measured_bytes(lambda blob: "".join(ln + "\n" for ln in edit(blob.decode().splitlines())).encode())


def measured_folder(*copies: str, key: str = "calibration_dir", **renamed: str) -> Callable:
    """measured.<key> set to a folder holding copies of the named calibration files, and of the files
    ``renamed`` maps names to (the last such name is ``{file}``)."""

    def make(work: Path, tmp: Path):
        folder = tmp / "measured"
        folder.mkdir()
        names = {"folder": str(folder)}
        for name, source in {**{c: c for c in copies}, **renamed}.items():
            shutil.copy(MEASURED / "calibration" / source, folder / name)
            names["file"] = str(folder / name)
        return [measured_dir(key, folder)], names

    return make


def missing_folder(key: str) -> Callable:
    def make(work: Path, tmp: Path):
        return [measured_dir(key, tmp / "nowhere")], {"folder": str(tmp / "nowhere")}

    return make


def pattern(text: str) -> Callable:
    """measured.pattern set to ``text``; the folder named is .test's calibration folder (relative)."""

    def make(work: Path, tmp: Path):
        path = tmp / "pattern.yaml"
        path.write_text(f"measured:\n  pattern: {json.dumps(text)}\n")
        return [path], {"folder": "resources/mr-damper-measured/calibration", "pattern": text}

    return make


def linked(target: Callable[[Path], Path]) -> Callable:
    """measured.calibration_dir set to a folder holding a good copy of 5mm3Hz0A.txt and 5mm3Hz1A.txt as a
    symbolic link to ``target(scratch folder)``."""

    def make(work: Path, tmp: Path):
        folder = tmp / "measured"
        folder.mkdir()
        shutil.copy(MEASURED / "calibration" / "5mm3Hz0A.txt", folder)
        link, to = folder / GOOD_FILE.name, target(tmp)
        link.symlink_to(to)
        return [measured_dir("calibration_dir", folder)], {"file": str(link), "folder": str(folder),
                                                           "target": str(to)}  # fmt: skip

    return make


def folder_with_one_broken_file(edit: Callable[[list[str]], list[str]]) -> Callable:
    """measured.calibration_dir set to a copy of the whole calibration folder, 5mm3Hz1A.txt edited."""

    def make(work: Path, tmp: Path):
        folder = tmp / "measured"
        shutil.copytree(MEASURED / "calibration", folder)
        broken = folder / GOOD_FILE.name
        broken.write_text("".join(ln + "\n" for ln in edit(broken.read_text().splitlines())))
        return [measured_dir("calibration_dir", folder)], {"file": str(broken)}

    return make


def drop_column(k: int, line: int | None = None):
    def drop(ln):
        return " ".join(ln.split()[:k] + ln.split()[k + 1 :])

    return lambda lines: [drop(ln) if line in (None, n) else ln for n, ln in enumerate(lines, start=1)]


def set_entry(line: int, column: int, text: str):
    def edit(lines):
        parts = lines[line - 1].split()
        parts[column - 1] = text
        return [*lines[: line - 1], " ".join(parts), *lines[line:]]

    return edit


def repeat_line(line: int):
    return lambda lines: [*lines[:line], lines[line - 1], *lines[line:]]


def scale_columns(**factors: float):
    """Multiply columns (``c2=1e-3``: column 2) by the given factors."""
    scale = np.ones(4)
    for key, factor in factors.items():
        scale[int(key[1:]) - 1] = factor
    return lambda lines: [" ".join(f"{v:.7e}" for v in np.array(ln.split(), dtype=float) * scale) for ln in lines]


# --------------------------------------------------------------------------- recipes: results-file cases
# A results recipe is called with the results/ tree of the fixture ``results_tree`` and a folder holding
# another forward network of the same architecture (other.npz, other.json), and spoils one file of the tree.

FILES = {  # the placeholders of the results tree
    "weights": "models/forward.npz", "sidecar": "models/forward.json", "inverse": "models/inverse.npz",
    "inverse_sidecar": "models/inverse.json", "linear": "models/linear_block.json",
    "testbed": "testbed/calibrated_testbed.json", "data": "data/room.parquet",
}  # fmt: skip


def edit_json(name: str, change: Callable[[dict], None]) -> Callable:
    def make(results: Path, other: Path):
        path = results / FILES[name]
        doc = json.loads(path.read_text())
        change(doc)
        path.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")  # NaN and inf as JSON's extensions

    return make


def copy_from_other(suffix: str) -> Callable:
    def make(results: Path, other: Path):
        shutil.copy((other / "other.npz").with_suffix(suffix), (results / FILES["weights"]).with_suffix(suffix))

    return make


def pair_of_the_inverse(results: Path, other: Path):
    """forward.npz and forward.json replaced by the consistent pair of the inverse network (4 inputs too)."""
    BPNetwork.load(results / FILES["inverse"]).save(results / FILES["weights"])


def inverse_with_nan_weights(results: Path, other: Path):
    """inverse.npz and inverse.json replaced by a consistent pair whose W1 holds a NaN (a diverged run)."""
    net = BPNetwork.load(results / FILES["inverse"])
    W1 = net.W1.copy()
    W1[1, 2] = np.nan
    dataclasses.replace(net, W1=W1).save(results / FILES["inverse"])


def flip_byte(name: str) -> Callable:
    def make(results: Path, other: Path):
        path = results / FILES[name]
        blob = bytearray(path.read_bytes())
        blob[len(blob) // 2] ^= 0x01
        path.write_bytes(bytes(blob))

    return make


def truncate(name: str) -> Callable:
    def make(results: Path, other: Path):
        path = results / FILES[name]
        path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])

    return make


def delete(name: str) -> Callable:
    def make(results: Path, other: Path):
        (results / FILES[name]).unlink()

    return make


def replace_by_other_table(results: Path, other: Path):
    """room.parquet replaced by a Parquet file of another table (the Hammerstein predictions' columns)."""
    pd.DataFrame({"test_id": ["a"] * 3, "time_s": [0.0, 0.1, 0.2], "hammerstein_N": [1.0, 2.0, 3.0]}).to_parquet(
        results / FILES["data"], index=False
    )


def set_in(*path, value) -> Callable[[dict], None]:
    def change(doc):
        node = doc
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return change


def delete_in(*path) -> Callable[[dict], None]:
    def change(doc):
        node = doc
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]

    return change


# --------------------------------------------------------------------------- the table

COLUMNS = "'time [s]', 'displacement [mm]', 'velocity [mm/s]', 'force [N]'"
MODEL, INVERSE, HEAT, TRAINING = "hammerstein_validation", "five_frequency_study", "heat", "train_forward_model"
BAD_INPUTS = [
    # configuration values against the schema (config/config.yaml merged with .test/config.yaml and an override)
    pytest.param(BadInput(
        "config value of the wrong type", "config key testbed.damper.k0", "override k0: fifty",
        "config key testbed.damper.k0: 'fifty' is not of type 'number'",
        override("testbed:\n  damper:\n    k0: fifty\n"),
    ), id="config-wrong-type"),
    pytest.param(BadInput(
        "config value out of range", "config key protocol.sine.currents_A[1]", "override currents_A: [0.0, 2.5]",
        "config key protocol.sine.currents_A[1]: 2.5 is greater than the maximum of 2",
        override("protocol:\n  sine:\n    currents_A: [0.0, 2.5]\n"),
    ), id="config-out-of-range"),
    pytest.param(BadInput(
        "config value below its minimum (a negative frequency)", "config key protocol.sine.frequencies_Hz[0]",
        "override frequencies_Hz: [-0.38, 1.66]",
        "config key protocol.sine.frequencies_Hz[0]: -0.38 is less than or equal to the minimum of 0",
        override("protocol:\n  sine:\n    frequencies_Hz: [-0.38, 1.66]\n"),
    ), id="config-negative-frequency"),
    pytest.param(BadInput(
        "config value not a number (YAML .nan)", "config key testbed.damper.k0", "override k0: .nan",
        "config key testbed.damper.k0: nan is not a finite number",
        override("testbed:\n  damper:\n    k0: .nan\n"),
    ), id="config-nan"),
    pytest.param(BadInput(
        "config value infinite (YAML .inf)", "config key testbed.damper.f0", "override f0: .inf (f0 has no bounds)",
        "config key testbed.damper.f0: inf is not a finite number",
        override("testbed:\n  damper:\n    f0: .inf\n"),
    ), id="config-inf"),
    pytest.param(BadInput(
        "duration above its sane maximum", "config key protocol.heating.duration_s",
        "override heating duration_s: 86400 (a day; the maximum is an hour)",
        "config key protocol.heating.duration_s: 86400 is greater than the maximum of 3600",
        override("protocol:\n  heating:\n    duration_s: 86400\n"),
    ), id="config-duration-above-maximum"),
    pytest.param(BadInput(
        "epochs above their sane maximum", "config key identification.forward.one_step.max_epochs",
        "override one_step max_epochs: 1000000",
        "config key identification.forward.one_step.max_epochs: 1000000 is greater than the maximum of 10000",
        override("identification:\n  forward:\n    one_step:\n      max_epochs: 1000000\n"),
    ), id="config-epochs-above-maximum"),
    pytest.param(BadInput(
        "rate above its sane maximum", "config key testbed.sensors.rate_Hz", "override rate_Hz: 1.0e+6",
        "config key testbed.sensors.rate_Hz: 1000000.0 is greater than the maximum of 100000",
        override("testbed:\n  sensors:\n    rate_Hz: 1.0e+6\n"),
    ), id="config-rate-above-maximum"),
    pytest.param(BadInput(
        "count above its sane maximum", "config key calibration.max_nfev", "override max_nfev: 1000000",
        "config key calibration.max_nfev: 1000000 is greater than the maximum of 10000",
        override("calibration:\n  max_nfev: 1000000\n"),
    ), id="config-count-above-maximum"),
    pytest.param(BadInput(
        "sample time <= 0", "config key identification.measured.sample_time_s", "override sample_time_s: -0.005",
        "config key identification.measured.sample_time_s: -0.005 is less than or equal to the minimum of 0",
        override("identification:\n  measured:\n    sample_time_s: -0.005\n"),
    ), id="config-sample-time-negative"),
    pytest.param(BadInput(
        "control rate of 0 Hz", "config key control.rate_Hz", "override control rate_Hz: 0",
        "config key control.rate_Hz: 0 is less than the minimum of 100",
        override("control:\n  rate_Hz: 0\n"),
    ), id="config-rate-zero"),
    pytest.param(BadInput(
        "duplicate currents", "config key protocol.sine.currents_A", "override currents_A: [0.0, 0.5, 0.5]",
        "config key protocol.sine.currents_A: [0.0, 0.5, 0.5] has non-unique elements",
        override("protocol:\n  sine:\n    currents_A: [0.0, 0.5, 0.5]\n"),
    ), id="config-duplicate-currents"),
    pytest.param(BadInput(
        "duplicate frequencies", "config key protocol.sine.frequencies_Hz",
        "override frequencies_Hz: [0.38, 0.38] (peak_speeds_m_s: [0.131, 0.131])",
        "config key protocol.sine.frequencies_Hz: [0.38, 0.38] has non-unique elements",
        override("protocol:\n  sine:\n    frequencies_Hz: [0.38, 0.38]\n    peak_speeds_m_s: [0.131, 0.131]\n"),
    ), id="config-duplicate-frequencies"),
    pytest.param(BadInput(
        "duplicate speeds", "config key protocol.current_steps.speeds_m_s", "override speeds_m_s: [0.131, 0.131]",
        "config key protocol.current_steps.speeds_m_s: [0.131, 0.131] has non-unique elements",
        override("protocol:\n  current_steps:\n    speeds_m_s: [0.131, 0.131]\n"),
    ), id="config-duplicate-speeds"),
    pytest.param(BadInput(
        "unknown config key (misspelt)", "config key testbed.dampr", "override testbed.dampr: {}",
        "config key testbed.dampr: unknown key (allowed here: ",
        override("testbed:\n  dampr: {}\n"),
    ), id="config-unknown-key"),
    pytest.param(BadInput(
        "missing config key", "config key testbed.damper (k0)", "line 'k0: 4690.0' deleted from config/config.yaml",
        "config key testbed.damper: 'k0' is a required property",
        config_file(without_line("    k0: ")),
    ), id="config-missing-key"),
    # rules between config keys
    pytest.param(BadInput(
        "validation speed of no generated test", "config key identification.validation.peak_speed_m_s",
        "override peak_speed_m_s: 0.3 (the tests run at 0.131 and 0.524 m/s)",
        "config key identification.validation.peak_speed_m_s: 0.3 is not the peak speed of a protocol.sine test",
        override("identification:\n  validation:\n    peak_speed_m_s: 0.3\n"),
    ), id="cross-validation-speed"),
    pytest.param(BadInput(
        "figure of a test that is not generated", "config key figures.fig09_test",
        "override fig09_test: sine_f0.50Hz_i1.00A (0.5 Hz is not in protocol.sine.frequencies_Hz)",
        "config key figures.fig09_test: 'sine_f0.50Hz_i1.00A' is not a test of protocol.sine",
        override("figures:\n  fig09_test: sine_f0.50Hz_i1.00A\n"),
    ), id="cross-figure-test"),
    pytest.param(BadInput(
        "figure current that is not generated", "config key figures.fig05_currents_A",
        "override fig05_currents_A: [0.3] (currents generated: 0, 0.5, 1 A)",
        "config key figures.fig05_currents_A: [0.3] not in protocol.sine.currents_A",
        override("figures:\n  fig05_currents_A: [0.3]\n"),
    ), id="cross-figure-current"),
    pytest.param(BadInput(
        "distinct frequencies that give tests of one id", "config key protocol.sine.frequencies_Hz",
        "override frequencies_Hz: [0.381, 0.384] (both sine_f0.38Hz_...)",
        "config key protocol.sine.frequencies_Hz: 0.381 and 0.384 give tests of one id (test ids keep 2 decimals)",
        override("protocol:\n  sine:\n    frequencies_Hz: [0.381, 0.384]\n"),
    ), id="cross-same-test-id"),
    # config files that do not read (config/config.yaml of the work folder)
    pytest.param(BadInput(
        "YAML syntax error in a config file", "config/config.yaml, line {next}",
        "'k0: 4690.0' made 'k0: [4690.0' (a list never closed) in config/config.yaml",
        "config/config.yaml: not valid YAML, line {next}, column 5: expected ',' or ']', but got '<scalar>' "
        "(while parsing a flow sequence, line {line})",
        config_file(unclosed_list("    k0: ")),
    ), id="yaml-syntax-error"),
    pytest.param(BadInput(
        "empty config file", "config/config.yaml", "config/config.yaml emptied",
        "config/config.yaml: empty config file (no keys)",
        config_file(lambda text: ("", {})),
    ), id="yaml-empty-file"),
    # measured-data folders
    pytest.param(BadInput(
        "measured folder with no matching files", "{folder}, config key measured.pattern",
        "a folder holding only 5mm3Hz0x5A.txt, which .test's pattern *Hz[01]A.txt does not match",
        "{folder}: no files matching '*Hz[01]A.txt' (config key measured.pattern)",
        measured_folder("5mm3Hz0x5A.txt"),
    ), id="folder-no-matching-files"),
    pytest.param(BadInput(
        "missing validation folder", "{folder}, config key measured.validation_dir",
        "override validation_dir: a folder that does not exist",
        "{folder}: measured-data folder does not exist (config key measured.validation_dir)",
        missing_folder("validation_dir"),
    ), id="folder-missing-validation-dir"),
    pytest.param(BadInput(
        "pattern that leaves the data folder ('..')", "{folder}, config key measured.pattern",
        "override pattern: ../validation/*Hz[01]A.txt",
        "{folder}: file pattern '../validation/*Hz[01]A.txt' leaves the folder (config key measured.pattern)",
        pattern("../validation/*Hz[01]A.txt"),
    ), id="folder-pattern-parent"),
    pytest.param(BadInput(
        "absolute pattern (was NotImplementedError from pathlib)", "{folder}, config key measured.pattern",
        "override pattern: the absolute path of the validation folder's *Hz[01]A.txt",
        "{folder}: file pattern '{pattern}' leaves the folder (config key measured.pattern)",
        pattern(str(MEASURED / "validation" / "*Hz[01]A.txt")),
    ), id="folder-pattern-absolute"),
    pytest.param(BadInput(
        "symbolic link out of the data folder", "{file}, config key measured.calibration_dir",
        "5mm3Hz1A.txt in the folder a link to the repository's copy",
        "{file}: a symbolic link to {target}, outside the measured-data folder {folder} "
        "(config key measured.calibration_dir); copy the file into the folder",
        linked(lambda tmp: GOOD_FILE.resolve()),
    ), id="folder-link-outside"),
    pytest.param(BadInput(
        "dangling symbolic link", "{file}", "5mm3Hz1A.txt in the folder a link to a file that does not exist",
        "{file}: a symbolic link to {target}, which does not exist",
        linked(lambda tmp: tmp / "deleted.txt"),
    ), id="folder-dangling-link"),
    # measured files (measured.calibration_dir set to a folder holding an edited copy of 5mm3Hz1A.txt)
    pytest.param(BadInput(
        "measured file with a missing column", "{file}, line 1 (4 columns expected)", "force column deleted",
        f"{{file}}: line 1 has 3 column(s), expected 4 ({COLUMNS})",
        measured(drop_column(3)),
    ), id="measured-missing-column"),
    pytest.param(BadInput(
        "one line without its force column, among good files", "{file}, line 21 (4 columns expected)",
        "a copy of the whole calibration folder; the force column of line 21 of 5mm3Hz1A.txt deleted",
        "{file}: line 21 has 3 column(s), expected 4",
        folder_with_one_broken_file(drop_column(3, line=21)),
    ), id="measured-missing-column-mid-file"),
    pytest.param(BadInput(
        "fifth column (refused: a column of unknown meaning is not dropped silently)",
        "{file}, line 7 (4 columns expected)", "' 0.0' appended to line 7",
        f"{{file}}: line 7 has 5 column(s), expected 4 ({COLUMNS})",
        measured(lambda lines: [*lines[:6], lines[6] + " 0.0", *lines[7:]]),
    ), id="measured-fifth-column"),
    pytest.param(BadInput(
        "header line (refused: the format has none, a header means another layout)", "{file}, line 1",
        "'time[s] displacement[mm] velocity[mm/s] force[N]' inserted as line 1",
        "{file}: line 1 is a header line ('time[s] displacement[mm] velocity[mm/s] force[N]'); a measured file has "
        "no header",
        measured(lambda lines: ["time[s] displacement[mm] velocity[mm/s] force[N]", *lines]),
    ), id="measured-header-line"),
    pytest.param(BadInput(
        "comma decimals (refused: reading them would guess a locale)", "{file}, line 1, column 1 'time [s]'",
        "every decimal point made a comma",
        "{file}: line 1 has a decimal comma '0,0000000e+00' in column 1 'time [s]'; write a decimal point",
        measured(lambda lines: [ln.replace(".", ",") for ln in lines]),
    ), id="measured-comma-decimals"),
    pytest.param(BadInput(
        "UTF-16 export (refused: not UTF-8 text)", "{file}", "the file re-encoded as UTF-16 (with its BOM)",
        "{file}: not a UTF-8 text file (byte 0xff at offset 0)",
        measured_bytes(lambda blob: blob.decode().encode("utf-16")),
    ), id="measured-utf16"),
    pytest.param(BadInput(
        "CRLF line endings (accepted: an encoding a user's tool writes, the same numbers)", "{file}",
        "every LF made CRLF", None,
        measured_bytes(lambda blob: blob.replace(b"\n", b"\r\n")),
    ), id="measured-crlf"),
    pytest.param(BadInput(
        "UTF-8 byte-order mark (accepted: an encoding a user's tool writes, the same numbers)", "{file}",
        "EF BB BF put before the first line", None,
        measured_bytes(lambda blob: b"\xef\xbb\xbf" + blob),
    ), id="measured-bom"),
    pytest.param(BadInput(
        "badly named file in the validation folder", "{file}",
        "a copy of 5mm3Hz1A.txt named run3Hz1A.txt (matches *Hz[01]A.txt) as measured.validation_dir",
        "{file}: file name does not follow '{{amplitude}}mm{{frequency}}Hz{{current}}A.txt'",
        measured_folder(key="validation_dir", **{"run3Hz1A.txt": GOOD_FILE.name}),
    ), id="measured-bad-name"),
    pytest.param(BadInput(
        "NaN in a column", "{file}, column 4 'force [N]'", "force on line 10 replaced by nan",
        "{file}: column 4 'force [N]' has NaN or infinite value(s) (first at line 10)",
        measured(set_entry(10, 4, "nan")),
    ), id="measured-nan"),
    pytest.param(BadInput(
        "non-increasing time", "{file}, column 1 'time [s]'", "line 100 repeated after itself",
        "{file}: column 1 'time [s]' is not strictly increasing (line 101)",
        measured(repeat_line(100)),
    ), id="measured-time-not-increasing"),
    pytest.param(BadInput(
        "metres where millimetres are expected", "{file}, column 2 'displacement [mm]'",
        "displacement and velocity columns times 1e-3 (m, m/s)",
        "{file}: column 2 'displacement [mm]' peaks at ..., outside the plausible range [0.2, 500] for that unit "
        "(wrong units?)",
        measured(scale_columns(c2=1e-3, c3=1e-3)),
    ), id="measured-metres"),
    pytest.param(BadInput(
        "centimetres where millimetres are expected", "{file}, column 2 'displacement [mm]'",
        "displacement and velocity columns times 0.1 (cm, cm/s: in the range for mm, a tenth of the name's 5 mm)",
        "{file}: column 2 'displacement [mm]' peaks at ..., not within a factor 2 of the 5 mm amplitude in the "
        "file name (wrong units?)",
        measured(scale_columns(c2=0.1, c3=0.1)),
    ), id="measured-centimetres"),
    pytest.param(BadInput(
        "kN where N are expected", "{file}, column 4 'force [N]'", "force column times 1e-3 (kN)",
        "{file}: column 4 'force [N]' peaks at ..., outside the plausible range [5, 100000] for that unit "
        "(wrong units?)",
        measured(scale_columns(c4=1e-3)),
    ), id="measured-kilonewtons"),
    pytest.param(BadInput(
        "empty measured file", "{file}", "every line removed",
        "{file}: empty file",
        measured(lambda lines: []),
    ), id="measured-empty"),
    pytest.param(BadInput(
        "non-numeric entry", "{file}, line 4, column 2 'displacement [mm]'", "line 4, column 2 replaced by abc",
        "{file}: line 4 has a non-numeric entry 'abc' in column 2 'displacement [mm]'",
        measured(set_entry(4, 2, "abc")),
    ), id="measured-non-numeric"),
    pytest.param(BadInput(
        "sample time that does not divide the model's", "{file}, column 1 'time [s]'",
        "time column times 3 (every 3 ms: the 5 ms of identification.measured.sample_time_s is no multiple)",
        "{file}: column 1 'time [s]' steps by 0.003 s, which does not divide "
        "identification.measured.sample_time_s = 0.005 s",
        measured(scale_columns(c1=3.0, c3=1.0 / 3.0)),
    ), id="measured-sample-time"),
    # forward network: forward.npz and its sidecar forward.json, consumed by hammerstein_validation
    pytest.param(BadInput(
        "edited sidecar: hidden-layer size", "{sidecar}", "n_hidden 4 -> 5 in forward.json",
        "{sidecar}: n_inputs=4, n_hidden=5 imply W1 of shape (5, 4), but forward.npz holds shape (4, 4)",
        edit_json("sidecar", set_in("n_hidden", value=5)), MODEL,
    ), id="model-sidecar-n-hidden"),
    pytest.param(BadInput(
        "edited sidecar: input scaling", "{sidecar}", "upper bound of input 1 doubled in forward.json",
        "{sidecar}: scaler bound input_upper differs from the one in forward.npz",
        edit_json("sidecar", lambda m: m["input_scaler"]["upper"].__setitem__(1, 2 * m["input_scaler"]["upper"][1])),
        MODEL,
    ), id="model-sidecar-scaler"),
    pytest.param(BadInput(
        "weights from another network", "{weights}", "forward.npz replaced by the .npz of another 4-4-1 network",
        "{weights}: SHA-256 ... differs from ... in forward.json",
        copy_from_other(".npz"), MODEL,
    ), id="model-other-weights"),
    pytest.param(BadInput(
        "sidecar of another network", "{weights}", "forward.json replaced by the .json of another 4-4-1 network",
        "{weights}: SHA-256 ... differs from ... in forward.json",
        copy_from_other(".json"), MODEL,
    ), id="model-other-sidecar"),
    pytest.param(BadInput(
        "a consistent pair of files of another network", "{sidecar}",
        "forward.npz and forward.json replaced by the pair of the inverse network",
        "{sidecar}: a network of the inputs ['displacement_m', 'velocity_m_s', 'force_N', 'current_prev_A'], "
        "expected ['current_cmd_A', 'displacement_m', 'velocity_m_s', 'force_prev_N']",
        pair_of_the_inverse, MODEL,
    ), id="model-other-network-pair"),
    pytest.param(BadInput(
        "corrupted weights", "{weights}", "one bit of forward.npz flipped",
        "{weights}: SHA-256 ... differs from ... in forward.json",
        flip_byte("weights"), MODEL,
    ), id="model-corrupted-weights"),
    pytest.param(BadInput(
        "missing sidecar", "{sidecar}", "forward.json deleted",
        "No such file or directory: '{sidecar}'",
        delete("sidecar"), MODEL,
    ), id="model-missing-sidecar"),
    # inverse network: inverse.npz and inverse.json, consumed by five_frequency_study (with the forward network)
    pytest.param(BadInput(
        "missing weights of a network, its sidecar present", "{inverse}", "inverse.npz deleted",
        "No such file or directory: '{inverse}'",
        delete("inverse"), INVERSE,
    ), id="inverse-missing-weights"),
    pytest.param(BadInput(
        "truncated sidecar (malformed JSON)", "{inverse_sidecar}", "inverse.json cut to half its length",
        "{inverse_sidecar}: not valid JSON (",
        truncate("inverse_sidecar"), INVERSE,
    ), id="inverse-truncated-sidecar"),
    pytest.param(BadInput(
        "sidecar without a key", "{inverse_sidecar}, key output_scaler", "output_scaler deleted from inverse.json",
        "{inverse_sidecar}: malformed sidecar (key output_scaler missing)",
        edit_json("inverse_sidecar", delete_in("output_scaler")), INVERSE,
    ), id="inverse-sidecar-key-missing"),
    pytest.param(BadInput(
        "network with a NaN weight (a consistent pair)", "{inverse}", "W1[1, 2] of the inverse network NaN, saved",
        "{inverse}: weights W1 hold NaN or infinite values",
        inverse_with_nan_weights, INVERSE,
    ), id="inverse-nan-weights"),
    # linear block: linear_block.json, consumed by hammerstein_validation
    pytest.param(BadInput(
        "linear block: malformed JSON", "{linear}", "linear_block.json cut to half its length",
        "{linear}: not a linear-block file (",
        truncate("linear"), MODEL,
    ), id="linear-malformed-json"),
    pytest.param(BadInput(
        "linear block without a coefficient", "{linear}, key linear_block.dc_gain",
        "dc_gain deleted from linear_block.json",
        "{linear}: not a linear-block file (key linear_block.dc_gain missing)",
        edit_json("linear", delete_in("linear_block", "dc_gain")), MODEL,
    ), id="linear-missing-key"),
    pytest.param(BadInput(
        "linear block with an infinite coefficient", "{linear}, key linear_block.natural_frequency_rad_s",
        "natural_frequency_rad_s: Infinity in linear_block.json",
        "{linear}: key linear_block.natural_frequency_rad_s: inf is not a finite positive number",
        edit_json("linear", set_in("linear_block", "natural_frequency_rad_s", value=float("inf"))), MODEL,
    ), id="linear-infinite"),
    pytest.param(BadInput(
        "linear block with a negative coefficient", "{linear}, key linear_block.dc_gain",
        "dc_gain: -0.99983 in linear_block.json (was accepted: only finiteness was checked)",
        "{linear}: key linear_block.dc_gain: -0.99983 is not a finite positive number",
        edit_json("linear", set_in("linear_block", "dc_gain", value=-0.99983)), MODEL,
    ), id="linear-negative"),
    # calibrated testbed: calibrated_testbed.json, consumed by heat (and every other testbed step)
    pytest.param(BadInput(
        "testbed file: malformed JSON", "{testbed}", "calibrated_testbed.json cut to half its length",
        "{testbed}: not a testbed file (",
        truncate("testbed"), HEAT,
    ), id="testbed-malformed-json"),
    pytest.param(BadInput(
        "testbed file without a parameter", "{testbed}, key testbed.damper (k0)",
        "k0 deleted from calibrated_testbed.json",
        "{testbed}: key testbed.damper: 'k0' is a required property",
        edit_json("testbed", delete_in("testbed", "damper", "k0")), HEAT,
    ), id="testbed-missing-parameter"),
    pytest.param(BadInput(
        "testbed parameter out of range", "{testbed}, key testbed.force_dynamics.damping_ratio",
        "damping_ratio: -0.4409 in calibrated_testbed.json (was accepted)",
        "{testbed}: key testbed.force_dynamics.damping_ratio: -0.4409 is less than or equal to the minimum of 0",
        edit_json("testbed", set_in("testbed", "force_dynamics", "damping_ratio", value=-0.4409)), HEAT,
    ), id="testbed-out-of-range"),
    pytest.param(BadInput(
        "testbed parameter not a number", "{testbed}, key testbed.damper.gamma",
        "gamma: NaN in calibrated_testbed.json (was accepted)",
        "{testbed}: key testbed.damper.gamma: nan is not a finite number",
        edit_json("testbed", set_in("testbed", "damper", "gamma", value=float("nan"))), HEAT,
    ), id="testbed-nan"),
    # Parquet data sets: room.parquet, consumed by train_forward_model
    pytest.param(BadInput(
        "corrupt Parquet file (truncated)", "{data}", "room.parquet cut to half its length",
        "{data}: not a readable Parquet file (",
        truncate("data"), TRAINING,
    ), id="parquet-truncated"),
    pytest.param(BadInput(
        "garbled Parquet file (one bit flipped in a data page)", "{data}", "one bit in the middle of room.parquet "
        "flipped (was read as other numbers: no page checksums were written)",
        "{data}: not a readable Parquet file (",
        flip_byte("data"), TRAINING,
    ), id="parquet-garbled"),
    pytest.param(BadInput(
        "Parquet file of another table", "{data}", "room.parquet replaced by a table of three other columns",
        "{data}: missing column(s) ['condition', 'kind', ",
        replace_by_other_table, TRAINING,
    ), id="parquet-other-table"),
]  # fmt: skip

CLASSES = {  # the failure classes of the loading cases (the prefix of their ids)
    "config": "a value against the schema", "cross": "a rule between config keys",
    "yaml": "a config file that does not read", "folder": "a measured-data folder", "measured": "a measured file",
}  # fmt: skip
END_TO_END = {  # one case of each class, also run as `snakemake -n`
    "config": "config-wrong-type", "cross": "cross-validation-speed", "yaml": "yaml-syntax-error",
    "folder": "folder-no-matching-files", "measured": "measured-missing-column-mid-file",
}  # fmt: skip
LOADING_CASES = [pytest.param(p.id.split("-")[0], *p.values, id=p.id) for p in BAD_INPUTS
                 if p.values[0].entry == LOADING and p.values[0].message is not None]  # fmt: skip
ACCEPTED_CASES = [p for p in BAD_INPUTS if p.values[0].message is None]
END_TO_END_CASES = [pytest.param(*p.values, id=p.id, marks=pytest.mark.workflow)
                    for p in BAD_INPUTS if p.id in END_TO_END.values()]  # fmt: skip
RESULTS_CASES = [p for p in BAD_INPUTS if p.values[0].entry != LOADING]


def expected(case: BadInput, names: dict[str, str]) -> re.Pattern:
    """The message fragment as a pattern: paths filled in, ``...`` any text."""
    return re.compile(".*?".join(re.escape(part.format(**names)) for part in case.message.split("...")))


def test_the_table_covers_every_kind_of_bad_input_and_names_where():
    whats = [p.values[0].what for p in BAD_INPUTS]
    assert len(set(whats)) == len(whats) and len({p.id for p in BAD_INPUTS}) == len(BAD_INPUTS)
    for word in ("wrong type", "out of range", "below its minimum", "NaN", "infinite", "duration above",
                 "epochs above", "rate above", "count above", "sample time <= 0", "rate of 0", "duplicate currents",
                 "duplicate frequencies", "duplicate speeds", "unknown config key", "missing config key",
                 "tests of one id", "YAML syntax error", "empty config file", "no matching files",
                 "missing validation folder", "pattern that leaves", "absolute pattern", "link out of",
                 "dangling", "missing column", "fifth column", "header line", "comma decimals", "UTF-16",
                 "CRLF", "byte-order mark", "badly named", "non-increasing time", "metres", "kN", "empty measured",
                 "non-numeric", "edited sidecar", "weights from another network", "missing weights",
                 "malformed JSON", "without a key", "NaN weight", "linear block", "testbed", "corrupt Parquet",
                 "garbled Parquet", "Parquet file of another table"):  # fmt: skip
        assert any(word in w for w in whats), word
    for p in BAD_INPUTS:
        case = p.values[0]
        if case.message is None:  # accepted: the decision is in `what`
            assert "(accepted: " in case.what, p.id
            continue
        named = re.findall(r"config key [\w.\[\]]+|column \d '[^']+'|\{\w+\}|config/config\.yaml", case.where)
        assert named, p.id
        for thing in named:
            assert thing in case.message, (p.id, thing)
        assert case.entry == LOADING or case.entry in ENTRIES, p.id


def test_one_case_of_each_failure_class_runs_end_to_end():
    loading_ids = {p.id for p in BAD_INPUTS if p.values[0].entry == LOADING}
    assert {i.split("-")[0] for i in loading_ids} == set(CLASSES) == set(END_TO_END)
    for klass, case_id in END_TO_END.items():
        assert case_id in loading_ids and case_id.startswith(f"{klass}-"), case_id


# --------------------------------------------------------------------------- the workflow's loading, in process


def merged_config(configfiles: list[Path]) -> dict:
    """In the current folder (the work folder), the config that ``snakemake --configfile
    .test/config.yaml *configfiles`` builds, in Snakemake's order and with its functions: the command
    line's files read and merged before the Snakefile is read (snakemake.settings.types.ConfigSettings),
    then the Snakefile's check of config/config.yaml and its ``configfile:`` directive
    (snakemake.workflow.Workflow.configfile: the file merged over the command line's, then those again)."""
    overwrite = {}
    for path in (TEST_CONFIG, *configfiles):
        update_config(overwrite, load_configfile(path))
    check_config_file("config/config.yaml")
    config = copy.deepcopy(overwrite)
    update_config(config, load_configfile("config/config.yaml"))
    update_config(config, overwrite)
    return config


def load_as_the_workflow(configfiles: list[Path]) -> tuple[list[str], list[str]]:
    """Everything the workflow checks while it loads, in process: the calibration and validation files."""
    return check_inputs(merged_config(configfiles), SCHEMA)


def failure_class(configfiles: list[Path]) -> str:
    """Which check stops the loading, found without reading the message: the config files, the schema
    (with NaN and infinity), the rules between keys, a measured-data folder, or else a measured file."""
    try:
        config = merged_config(configfiles)
    except WorkflowError:
        return "yaml"
    if schema_problem(config, SCHEMA) is not None:
        return "config"
    try:
        validate_config(config, SCHEMA)
    except ConfigError:
        return "cross"
    for key in ("calibration_dir", "validation_dir"):
        try:
            measured_files(config["measured"][key], config["measured"]["pattern"])
        except DataError:
            return "folder"
    return "measured"


def populate_results(work: Path) -> dict[str, tuple[str, int]]:
    """A few files in ``work/results`` from an earlier run (old modification times); their snapshot."""
    files = {
        "tables/table1.csv": "frequency_Hz,max_speed_m_s\n0.38,0.131\n",
        "tables/table1.md": "| frequency_Hz | max_speed_m_s |\n",
        "testbed/calibrated_testbed.json": '{"damper": {}}\n',
        "models/forward.npz": "not really a network",
    }
    for name, text in files.items():
        path = work / "results" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        os.utime(path, ns=(1_600_000_000_000_000_000, 1_600_000_000_000_000_000))
    return snapshot(work / "results")


def test_the_snapshot_sees_a_rewritten_or_touched_file(tmp_path):
    """The check that results/ is left alone can fail: the same bytes written again, or only touched, differ."""
    work = make_workdir(tmp_path / "work")
    before = populate_results(work)
    table = work / "results/tables/table1.csv"
    table.write_bytes(table.read_bytes())
    assert snapshot(work / "results") != before
    before = populate_results(work)
    os.utime(table)
    assert snapshot(work / "results") != before


@pytest.mark.parametrize(("klass", "case"), LOADING_CASES)
def test_bad_input_stops_the_workflow_while_it_loads(tmp_path, klass, case):
    work = make_workdir(tmp_path / "work")
    before = populate_results(work)
    configfiles, names = case.make(work, tmp_path)
    with contextlib.chdir(work):
        with pytest.raises(WorkflowError) as loading:
            load_as_the_workflow(configfiles)
        stopped_by = failure_class(configfiles)
    message = str(loading.value)
    assert message.startswith("invalid input, nothing was run: "), message  # stop_on_input_error's wrapping
    assert expected(case, names).search(message), message
    assert stopped_by == klass, (stopped_by, CLASSES[klass])
    assert snapshot(work / "results") == before


@pytest.mark.parametrize("case", END_TO_END_CASES)
def test_one_bad_input_of_each_class_stops_snakemake_itself(tmp_path, case):
    """``snakemake -n`` prints the in-process message and stops while the workflow loads."""
    work = make_workdir(tmp_path / "work")
    before = populate_results(work)
    configfiles, names = case.make(work, tmp_path)
    with contextlib.chdir(work), pytest.raises(WorkflowError) as loading:
        load_as_the_workflow(configfiles)
    proc = snakemake(work, "-n", "--configfile", str(TEST_CONFIG), *map(str, configfiles), check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0, out[-2000:]
    assert str(loading.value) in out, out[-2000:]  # the message the user sees is the in-process one
    assert expected(case, names).search(out), out[-2000:]
    assert snapshot(work / "results") == before
    assert not (work / "logs").exists() and not (work / "paper_figs").exists()


@pytest.mark.parametrize("case", ACCEPTED_CASES)
def test_an_accepted_encoding_loads_and_reads_as_the_clean_file(tmp_path, case):
    work = make_workdir(tmp_path / "work")
    before = populate_results(work)
    configfiles, names = case.make(work, tmp_path)
    assert Path(names["file"]).read_bytes() != GOOD_FILE.read_bytes()  # the encoding is really there
    with contextlib.chdir(work):
        calibration, _ = load_as_the_workflow(configfiles)
    assert calibration == [names["file"]]
    pd.testing.assert_frame_equal(read_measured_file(names["file"]).frame, read_measured_file(GOOD_FILE).frame)
    assert snapshot(work / "results") == before


# --------------------------------------------------------------------------- results files


def sine_tests() -> DamperData:
    """Two sinusoidal tests at the validation peak speed of the default config (0.131 m/s, 0.38 Hz), 1 kHz."""
    f, v = 0.38, 0.131
    w, amp = 2 * np.pi * f, v / (2 * np.pi * f)
    t = np.arange(1500) * 1e-3
    frames = [
        pd.DataFrame({
            "test_id": f"sine_f{f:.2f}Hz_i{i:.2f}A", "condition": "room", "kind": "sine", "frequency_Hz": f,
            "amplitude_m": amp, "current_level_A": i, "time_s": t, "displacement_m": amp * np.sin(w * t),
            "velocity_m_s": v * np.cos(w * t), "current_cmd_A": i,
            "force_N": (200 + 800 * i) * np.tanh(v * np.cos(w * t) / 0.02),
        })
        for i in (0.5, 1.0)
    ]  # fmt: skip
    return DamperData.from_frames(frames, "two sine tests")


OUTPUTS = {  # the outputs of each entry point, already present from an earlier run
    MODEL: {"csv": "tables/hammerstein_validation.csv",
            "predictions": "identification/hammerstein_predictions.parquet"},
    INVERSE: {"table": "tables/five_frequency.csv", "series": "simulation/five_frequency.parquet"},
    HEAT: {"data": "data/heating.parquet", "state": "testbed/hot_state.json"},
    TRAINING: {"model": "models/forward.npz", "errors": "identification/forward_errors.csv",
               "by_test": "tables/forward_model_by_test.csv",
               "predictions": "identification/forward_predictions.parquet",
               "ablation": "tables/forward_ablation.csv",
               "ablation_predictions": "identification/forward_ablation_predictions.parquet"},
}  # fmt: skip
ENTRIES = {  # the stage entry point of each case
    MODEL: identification.hammerstein_validation, INVERSE: simulation.five_frequency, HEAT: testbed_stage.heat,
    TRAINING: identification.train_forward_model,
}  # fmt: skip


@pytest.fixture
def results_tree(tmp_path, random_net, default_config):
    """A results/ tree holding the inputs of the entry points (a forward network 4-4-1, an inverse network,
    the linear block, the calibrated testbed, a data set) and their outputs from an earlier run, all with
    old modification times; and a folder holding another forward network."""
    results = tmp_path / "results"
    data = sine_tests()
    write_parquet(data, results / FILES["data"])
    random_net(data.frame, 4, 1).save(results / FILES["weights"])
    inverse = random_net(data.frame, 4, 3)
    dataclasses.replace(inverse, input_names=INVERSE_INPUTS, output_name="current_A").save(results / FILES["inverse"])
    random_net(data.frame, 4, 2).save(tmp_path / "other" / "other.npz")
    save_linear_block(SecondOrder(761.51, 0.4409, 0.99983), results / FILES["linear"])
    Testbed.from_config(default_config["testbed"]).save(results / FILES["testbed"])
    for out in (name for names in OUTPUTS.values() for name in names.values() if not name.endswith(".npz")):
        path = results / out
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"{path.name} of an earlier run\n")
    for path in results.rglob("*"):
        os.utime(path, ns=(1_600_000_000_000_000_000, 1_600_000_000_000_000_000))
    return results, tmp_path / "other"


def run_entry(entry: str, results: Path, config: dict) -> None:
    """The stage entry point of ``entry`` on the results tree, with the named inputs, outputs and params its
    workflow rule gives it."""
    files = {name: str(results / path) for name, path in FILES.items()}
    output = NS(**{key: str(results / name) for key, name in OUTPUTS[entry].items()})
    ident = config["identification"]
    reference = str(ROOT / "resources/reference_values.csv")
    if entry == MODEL:
        inp = NS(data=files["data"], forward=files["weights"], linear=files["linear"], reference=reference)
        params = NS(identification={"decimate": 5, "validation": {"peak_speed_m_s": 0.131}})
    elif entry == INVERSE:
        inp = NS(forward=files["weights"], inverse=files["inverse"], linear=files["linear"])
        control = {k: config["control"][k] for k in ("gains", "law", "rate_Hz")}
        params = NS(control=control, simulation=config["simulation"], model_sample_time_s=0.005)
    elif entry == HEAT:
        inp = NS(testbed=files["testbed"])
        params = NS(heating=config["protocol"]["heating"], seed=config["seed"])
    elif entry == TRAINING:
        inp = NS(data=files["data"])
        keys = ("decimate", "training_kinds", "train_fraction", "validation_fraction", "split_blocks", "forward")
        params = NS(identification={k: ident[k] for k in keys})
    else:
        raise AssertionError(entry)
    ENTRIES[entry](inp, output, params)


LOADERS = {  # the loader of each results file, as the entry points call it
    "weights": lambda r: BPNetwork.load(r / FILES["weights"], inputs=FORWARD_INPUTS),
    "inverse": lambda r: BPNetwork.load(r / FILES["inverse"], inputs=INVERSE_INPUTS),
    "linear": lambda r: load_linear_block(r / FILES["linear"]),
    "testbed": lambda r: Testbed.load(r / FILES["testbed"]),
    "data": lambda r: read_parquet(r / FILES["data"]),
}
LOADERS["sidecar"], LOADERS["inverse_sidecar"] = LOADERS["weights"], LOADERS["inverse"]


def test_the_unspoilt_results_files_load(results_tree):
    """The control of the cases below: every loader accepts the files of the unspoilt tree."""
    results, _ = results_tree
    for name, load in LOADERS.items():
        assert load(results) is not None, name


@pytest.mark.parametrize("case", RESULTS_CASES)
def test_a_spoilt_results_file_is_refused_before_any_output_is_written(results_tree, default_config, case):
    results, other = results_tree
    names = {name: str(results / path) for name, path in FILES.items()}
    case.make(results, other)
    before = snapshot(results)
    spoilt = re.match(r"\{(\w+)\}", case.where)[1]
    with pytest.raises((ValueError, OSError)) as loading:
        LOADERS[spoilt](results)  # the file's own loader refuses it
    assert expected(case, names).search(str(loading.value)), str(loading.value)
    with pytest.raises(type(loading.value)) as running:
        run_entry(case.entry, results, default_config)
    assert str(running.value) == str(loading.value)
    assert snapshot(results) == before  # no output written, replaced or left as a temporary


def test_the_unspoilt_model_files_give_the_validation_outputs(results_tree, default_config):
    """The control of the hammerstein_validation cases: the unspoilt tree runs through and replaces the outputs."""
    results, _ = results_tree
    run_entry(MODEL, results, default_config)
    table = pd.read_csv(results / OUTPUTS[MODEL]["csv"])
    assert table["current_A"].tolist() == [0.5, 1.0]
    assert len(pd.read_parquet(results / OUTPUTS[MODEL]["predictions"])) == 2 * 300  # 1.5 s at 1 kHz, every 5th sample
