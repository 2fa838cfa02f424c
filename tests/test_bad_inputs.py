"""Every bad input the pipeline rejects, in one table, each tried through the real entry point.

:data:`BAD_INPUTS` lists what is bad, where (the config key, file or column
the message names), how the bad input is made, and a fragment of the message.
Configuration and measured-data cases run ``snakemake -n`` in a temporary
work folder (as in ``tests/test_workflow.py``) whose ``results/`` already
holds files: the run must stop while the workflow loads, print the message,
and leave ``results/`` as it was (content and modification time).  Model-file
cases load a forward network whose ``.npz`` and ``.json`` sidecar do not
match, through :meth:`BPNetwork.load` and through
:func:`mrcascade.pipeline.hammerstein_validation`, which must raise before
writing its outputs.

In a message fragment ``...`` stands for any text, and ``{file}``,
``{folder}``, ``{weights}`` (``forward.npz``) and ``{sidecar}``
(``forward.json``) for the paths of the case.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mrcascade import pipeline
from mrcascade.data import DamperData, write_parquet
from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.features import FORWARD_INPUTS
from mrcascade.identification.hammerstein import save_linear_block
from mrcascade.identification.inverse import INVERSE_INPUTS
from mrcascade.identification.linear_block import SecondOrder

from .conftest import MEASURED, ROOT
from .test_workflow import TEST_CONFIG, make_workdir, snakemake, snapshot

WORKFLOW = "snakemake -n"
MODEL = "hammerstein_validation"
GOOD_FILE = MEASURED / "calibration" / "5mm3Hz1A.txt"  # 4 columns, 1 kHz, 4.56 mm peak; matches .test's pattern


@dataclass(frozen=True)
class BadInput:
    what: str  # what is bad
    where: str  # the config key, file or column the message names
    how: str  # how the bad input is made
    message: str  # expected message fragment
    make: Callable  # builds it (see the recipes below)
    entry: str = WORKFLOW  # where it is tried: the workflow's dry run, or a function that consumes forward.npz


# --------------------------------------------------------------------------- recipes: workflow cases
# A workflow recipe is called with the work folder and a scratch folder and returns the config files to add
# after .test/config.yaml and the paths the message names.


def override(text: str) -> Callable:
    def make(work: Path, tmp: Path):
        path = tmp / "override.yaml"
        path.write_text(text)
        return [path], {}

    return make


def config_without(line_start: str) -> Callable:
    """The work folder's config/config.yaml without the line starting with ``line_start``."""

    def make(work: Path, tmp: Path):
        text = (ROOT / "config" / "config.yaml").read_text().splitlines(keepends=True)
        kept = [ln for ln in text if not ln.startswith(line_start)]
        assert len(kept) == len(text) - 1, line_start
        (work / "config").unlink()  # a link to the repository's config/ in make_workdir
        (work / "config").mkdir()
        (work / "config" / "config.yaml").write_text("".join(kept))
        return [], {}

    return make


def calibration_dir(folder: Path) -> Path:
    path = folder.parent / "measured.yaml"
    path.write_text(f"measured:\n  calibration_dir: {folder}\n")
    return path


def measured(edit: Callable[[list[str]], list[str]]) -> Callable:
    """measured.calibration_dir set to a folder holding 5mm3Hz1A.txt with its lines edited by ``edit``."""

    def make(work: Path, tmp: Path):
        folder = tmp / "measured"
        folder.mkdir()
        path = folder / GOOD_FILE.name
        path.write_text("".join(ln + "\n" for ln in edit(GOOD_FILE.read_text().splitlines())))
        return [calibration_dir(folder)], {"file": str(path)}

    return make


def measured_folder(*names: str) -> Callable:
    """measured.calibration_dir set to a folder holding copies of the named measured files."""

    def make(work: Path, tmp: Path):
        folder = tmp / "measured"
        folder.mkdir()
        for name in names:
            shutil.copy(MEASURED / "calibration" / name, folder / name)
        return [calibration_dir(folder)], {"folder": str(folder)}

    return make


def drop_column(k: int):
    return lambda lines: [" ".join(ln.split()[:k] + ln.split()[k + 1 :]) for ln in lines]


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


# --------------------------------------------------------------------------- recipes: model-file cases
# A model recipe is called with the saved forward.npz (sidecar forward.json beside it) and another saved
# network of the same architecture (other.npz, other.json), and spoils the first.


def edit_sidecar(change: Callable[[dict], None]) -> Callable:
    def make(weights: Path, other: Path):
        side = weights.with_suffix(".json")
        meta = json.loads(side.read_text())
        change(meta)
        side.write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")

    return make


def copy_from_other(suffix: str) -> Callable:
    def make(weights: Path, other: Path):
        shutil.copy(other.with_suffix(suffix), weights.with_suffix(suffix))

    return make


def pair_of_the_inverse(weights: Path, other: Path):
    """forward.npz and forward.json replaced by a consistent pair of an inverse network (4 inputs too)."""
    net = BPNetwork.load(other)
    dataclasses.replace(net, input_names=INVERSE_INPUTS, output_name="current_A").save(weights)


def flip_byte(weights: Path, other: Path):
    blob = bytearray(weights.read_bytes())
    blob[len(blob) // 2] ^= 0x01
    weights.write_bytes(bytes(blob))


def delete_sidecar(weights: Path, other: Path):
    weights.with_suffix(".json").unlink()


def set_in(*path, value) -> Callable[[dict], None]:
    def change(meta):
        node = meta
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return change


# --------------------------------------------------------------------------- the table

COLUMNS = "'time [s]', 'displacement [mm]', 'velocity [mm/s]', 'force [N]'"
BAD_INPUTS = [
    # configuration (config/config.yaml merged with .test/config.yaml and an override)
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
        "config value not a number (YAML .nan)", "config key testbed.damper.k0", "override k0: .nan",
        "config key testbed.damper.k0: nan is not a finite number",
        override("testbed:\n  damper:\n    k0: .nan\n"),
    ), id="config-nan"),
    pytest.param(BadInput(
        "unknown config key (misspelt)", "config key testbed.dampr", "override testbed.dampr: {}",
        "config key testbed.dampr: unknown key (allowed here: ",
        override("testbed:\n  dampr: {}\n"),
    ), id="config-unknown-key"),
    pytest.param(BadInput(
        "missing config key", "config key testbed.damper (k0)", "line 'k0: 4690.0' deleted from config/config.yaml",
        "config key testbed.damper: 'k0' is a required property",
        config_without("    k0: "),
    ), id="config-missing-key"),
    pytest.param(BadInput(
        "validation speed of no generated test", "config key identification.validation.peak_speed_m_s",
        "override peak_speed_m_s: 0.3 (the tests run at 0.131 and 0.524 m/s)",
        "config key identification.validation.peak_speed_m_s: 0.3 is not the peak speed of a protocol.sine test",
        override("identification:\n  validation:\n    peak_speed_m_s: 0.3\n"),
    ), id="config-validation-speed"),
    pytest.param(BadInput(
        "figure of a test that is not generated", "config key figures.fig09_test",
        "override fig09_test: sine_f0.50Hz_i1.00A (0.5 Hz is not in protocol.sine.frequencies_Hz)",
        "config key figures.fig09_test: 'sine_f0.50Hz_i1.00A' is not a test of protocol.sine",
        override("figures:\n  fig09_test: sine_f0.50Hz_i1.00A\n"),
    ), id="config-figure-test"),
    pytest.param(BadInput(
        "figure current that is not generated", "config key figures.fig05_currents_A",
        "override fig05_currents_A: [0.3] (currents generated: 0, 0.5, 1 A)",
        "config key figures.fig05_currents_A: [0.3] not in protocol.sine.currents_A",
        override("figures:\n  fig05_currents_A: [0.3]\n"),
    ), id="config-figure-current"),
    # measured files (measured.calibration_dir set to a folder holding one edited copy of 5mm3Hz1A.txt)
    pytest.param(BadInput(
        "measured file with a missing column", "{file}, line 1 (4 columns expected)", "force column deleted",
        f"{{file}}: line 1 has 3 column(s), expected 4 ({COLUMNS})",
        measured(drop_column(3)),
    ), id="measured-missing-column"),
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
    pytest.param(BadInput(
        "measured folder with no matching files", "{folder}, config key measured.pattern",
        "a folder holding only 5mm3Hz0x5A.txt, which .test's pattern *Hz[01]A.txt does not match",
        "{folder}: no files matching '*Hz[01]A.txt' (config key measured.pattern)",
        measured_folder("5mm3Hz0x5A.txt"),
    ), id="measured-no-matching-files"),
    # model files: forward.npz and its sidecar forward.json, consumed by hammerstein_validation
    pytest.param(BadInput(
        "edited sidecar: hidden-layer size", "{sidecar}", "n_hidden 4 -> 5 in forward.json",
        "{sidecar}: n_inputs=4, n_hidden=5 imply W1 of shape (5, 4), but forward.npz holds shape (4, 4)",
        edit_sidecar(set_in("n_hidden", value=5)), MODEL,
    ), id="model-sidecar-n-hidden"),
    pytest.param(BadInput(
        "edited sidecar: input scaling", "{sidecar}", "upper bound of input 1 doubled in forward.json",
        "{sidecar}: scaler bound input_upper differs from the one in forward.npz",
        edit_sidecar(lambda meta: meta["input_scaler"]["upper"].__setitem__(1, 2 * meta["input_scaler"]["upper"][1])),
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
        "forward.npz and forward.json replaced by the pair of an inverse network",
        "{sidecar}: a network of the inputs ['displacement_m', 'velocity_m_s', 'force_N', 'current_prev_A'], "
        "expected ['current_cmd_A', 'displacement_m', 'velocity_m_s', 'force_prev_N']",
        pair_of_the_inverse, MODEL,
    ), id="model-other-network-pair"),
    pytest.param(BadInput(
        "corrupted weights", "{weights}", "one bit of forward.npz flipped",
        "{weights}: SHA-256 ... differs from ... in forward.json",
        flip_byte, MODEL,
    ), id="model-corrupted-weights"),
    pytest.param(BadInput(
        "missing sidecar", "{sidecar}", "forward.json deleted",
        "No such file or directory: '{sidecar}'",
        delete_sidecar, MODEL,
    ), id="model-missing-sidecar"),
]  # fmt: skip

WORKFLOW_CASES = [pytest.param(*p.values, id=p.id, marks=pytest.mark.workflow)
                  for p in BAD_INPUTS if p.values[0].entry == WORKFLOW]  # fmt: skip
MODEL_CASES = [p for p in BAD_INPUTS if p.values[0].entry == MODEL]


def expected(case: BadInput, names: dict[str, str]) -> re.Pattern:
    """The message fragment as a pattern: paths filled in, ``...`` any text."""
    return re.compile(".*?".join(re.escape(part.format(**names)) for part in case.message.split("...")))


def test_the_table_covers_every_kind_of_bad_input_and_names_where():
    whats = [p.values[0].what for p in BAD_INPUTS]
    assert len(set(whats)) == len(whats) and len({p.id for p in BAD_INPUTS}) == len(BAD_INPUTS)
    for word in ("wrong type", "out of range", "unknown config key", "missing config key", "missing column",
                 "NaN", "non-increasing time", "metres", "kN", "empty", "non-numeric", "no matching files",
                 "edited sidecar", "weights from another network"):  # fmt: skip
        assert any(word in w for w in whats), word
    for p in BAD_INPUTS:
        case = p.values[0]
        named = re.findall(r"config key [\w.\[\]]+|column \d '[^']+'|\{\w+\}", case.where)
        assert named, p.id
        for thing in named:
            assert thing in case.message, (p.id, thing)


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


@pytest.mark.parametrize("case", WORKFLOW_CASES)
def test_bad_input_stops_the_workflow_while_it_loads(tmp_path, case):
    work = make_workdir(tmp_path / "work")
    before = populate_results(work)
    configfiles, names = case.make(work, tmp_path)
    proc = snakemake(work, "-n", "--configfile", str(TEST_CONFIG), *map(str, configfiles), check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0, out[-2000:]
    assert "invalid input, nothing was run: " in out, out[-2000:]  # raised while the workflow loads
    assert expected(case, names).search(out), out[-2000:]
    assert snapshot(work / "results") == before
    assert not (work / "logs").exists() and not (work / "paper_figs").exists()


# --------------------------------------------------------------------------- model files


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


@pytest.fixture
def model_inputs(tmp_path, random_net):
    """The inputs of hammerstein_validation (forward network 4-4-1, another one beside it) and its outputs,
    already present from an earlier run."""
    data = sine_tests()
    paths = {"data": write_parquet(data, tmp_path / "results/data/room.parquet")}
    paths["weights"] = random_net(data.frame, 4, 1).save(tmp_path / "results/models/forward.npz")
    paths["other"] = random_net(data.frame, 4, 2).save(tmp_path / "other/other.npz")
    paths["linear"] = save_linear_block(SecondOrder(761.51, 0.4409, 0.99983),
                                        tmp_path / "results/models/linear_block.json")  # fmt: skip
    outputs = [tmp_path / "results/tables/hammerstein_validation.csv",
               tmp_path / "results/tables/hammerstein_validation.md",
               tmp_path / "results/identification/hammerstein_predictions.parquet"]  # fmt: skip
    for out in outputs:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(f"{out.name} of an earlier run\n")
        os.utime(out, ns=(1_600_000_000_000_000_000, 1_600_000_000_000_000_000))
    return paths, outputs


def run_validation(paths, outputs) -> None:
    pipeline.hammerstein_validation(
        str(paths["data"]), str(paths["weights"]), str(paths["linear"]), str(ROOT / "resources/reference_values.csv"),
        {"decimate": 5, "validation": {"peak_speed_m_s": 0.131}}, *map(str, outputs),
    )  # fmt: skip


@pytest.mark.parametrize("case", MODEL_CASES)
def test_mismatched_model_files_are_rejected_before_any_output_is_written(model_inputs, case):
    paths, outputs = model_inputs
    weights = paths["weights"]
    names = {"weights": str(weights), "sidecar": str(weights.with_suffix(".json"))}
    case.make(weights, paths["other"])
    with pytest.raises((ValueError, OSError)) as loading:
        BPNetwork.load(weights, inputs=FORWARD_INPUTS)  # as the pipeline loads the forward network
    assert expected(case, names).search(str(loading.value)), str(loading.value)
    before = {out: (out.read_bytes(), out.stat().st_mtime_ns) for out in outputs}
    with pytest.raises(type(loading.value)) as running:
        run_validation(paths, outputs)
    assert str(running.value) == str(loading.value)
    assert {out: (out.read_bytes(), out.stat().st_mtime_ns) for out in outputs} == before
    assert sorted(p.name for p in outputs[0].parent.iterdir()) == sorted(p.name for p in outputs[:2])  # no temporary


def test_the_unspoilt_model_files_give_the_validation_outputs(model_inputs):
    """The control: the same inputs with matching model files run through and replace the outputs."""
    paths, outputs = model_inputs
    run_validation(paths, outputs)
    table = pd.read_csv(outputs[0])
    assert table["current_A"].tolist() == [0.5, 1.0]
    assert len(pd.read_parquet(outputs[2])) == 2 * 300  # 1.5 s at 1 kHz, every 5th sample
