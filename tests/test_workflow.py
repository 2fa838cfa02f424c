"""The reduced-configuration DAG end to end, its outputs, and bad input stopping it cleanly.

The workflow runs in a temporary working folder (``snakemake --directory``)
holding links to the repository's config, resources and matplotlibrc, so the
tests never touch the repository's own ``results/``.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mrcascade.control.lower import registered, tracking_controllers
from mrcascade.data import read_parquet
from mrcascade.recording import read_recording
from mrcascade.recording_blueprint import read_layout
from mrcascade.recording_layout import leaf_tabs
from mrcascade.regeneration import STUDY_RESULTS

from .conftest import ROOT
from .test_recording import assert_readable, leaves

# The first test of the module also builds the reduced DAG (its module fixture: 2-3 minutes on two cores, each
# Snakemake call bounded by its own subprocess timeout), hence the longer limit than the suite's 300 s.
pytestmark = [pytest.mark.workflow, pytest.mark.timeout(900)]

SNAKEMAKE = Path(sys.executable).parent / "snakemake"
TEST_CONFIG = ROOT / ".test" / "config.yaml"


def make_workdir(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    for name in ("config", "resources", "matplotlibrc", "ERRATA.md"):
        (path / name).symlink_to(ROOT / name)
    return path


def snakemake(workdir: Path, *args: str, check: bool = True, timeout: float = 600) -> subprocess.CompletedProcess:
    # --configfile takes every following word up to the next option: --cores after it, so that targets in
    # ``args`` stay targets
    cmd = [str(SNAKEMAKE), "--snakefile", str(ROOT / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(TEST_CONFIG), "--cores", "2", *args]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


def snakemake_default(workdir: Path, *args: str, timeout: float) -> subprocess.CompletedProcess:
    """Snakemake on the default configuration (no test override), as ``workflow/run.py replicate`` runs it."""
    cmd = [str(SNAKEMAKE), "--snakefile", str(ROOT / "Snakefile"), "--directory", str(workdir),
           "--profile", str(ROOT / "profiles" / "default"), *args]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise AssertionError(f"snakemake failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


def snapshot(folder: Path) -> dict[str, tuple[str, int]]:
    """Content hash and modification time of every file under ``folder``."""
    return {
        str(p.relative_to(folder)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    workdir = make_workdir(tmp_path_factory.mktemp("dag") / "work")
    snakemake(workdir)
    return workdir


EXPECTED = [
    "results/tables/testbed_calibration.csv",
    "results/tables/testbed_calibration.md",
    "results/tables/measured_validation.csv",
    "results/tables/table1.csv",
    "results/tables/table1.md",
    "results/tables/testbed_characteristics.csv",
    "results/testbed/calibrated_testbed.json",
    "results/testbed/hot_state.json",
    "results/data/room.parquet",
    "results/data/hot.parquet",
    "results/data/heating.parquet",
    "results/recordings/room.rrd",
    "results/recordings/hot.rrd",
    "results/recordings/heating.rrd",
    "results/figures/calibration_fit.png",
    "paper_figs/fig02.pdf",
    "paper_figs/fig02.png",
    "logs/testbed/calibrate_testbed.log",
    "results/models/forward.npz",
    "results/models/forward.json",
    "results/tables/forward_model.csv",
    "results/tables/forward_model.md",
    "results/identification/forward_errors.csv",
    "results/identification/forward_withheld_errors.csv",
    "results/tables/forward_model_by_test.csv",
    "results/identification/forward_predictions.parquet",
    "paper_figs/fig05.pdf",
    "paper_figs/fig05.png",
    "results/tables/forward_ablation.csv",
    "results/tables/hidden_layer_study.csv",
    "results/figures/hidden_layer_study.png",
    "paper_figs/fig06.pdf",
    "paper_figs/fig06.png",
    "results/models/linear_block.json",
    "results/tables/linear_block.csv",
    "results/tables/linear_block.md",
    "results/tables/linear_block_orders.csv",
    "results/tables/hammerstein_validation.csv",
    "paper_figs/fig07.pdf",
    "paper_figs/fig07.png",
    "results/models/measured_forward.npz",
    "results/tables/measured_forward_model.csv",
    "results/recordings/identification_forward.rrd",
    "results/recordings/identification_ablation.rrd",
    "results/recordings/identification_hammerstein.rrd",
    "results/recordings/identification_inverse.rrd",
    "results/models/inverse.npz",
    "results/models/inverse.json",
    "results/tables/inverse_model.csv",
    "results/tables/inverse_tracking.csv",
    "results/tables/inverse_tracking.md",
    "paper_figs/fig09.pdf",
    "paper_figs/fig09.png",
    "results/tables/controller_poles.csv",
    "results/tables/control_rate.csv",
    "results/tables/table2.csv",
    "results/tables/table2.md",
    "results/tables/section4_motion.csv",
    "results/tables/section4_variants.csv",
    "results/simulation/section4.parquet",
    "results/tables/five_frequency.csv",
    "results/simulation/five_frequency.parquet",
    "paper_figs/fig11.pdf",
    "paper_figs/fig11.png",
    "paper_figs/fig12.pdf",
    "paper_figs/fig12.png",
    "results/figures/five_frequency.png",
    "results/recordings/simulation_section4.rrd",
    "results/recordings/simulation_five_frequency.rrd",
    *(f"results/tables/table{k}.csv" for k in (3, 4, 5, 6)),
    *(f"results/tables/table{k}.md" for k in (3, 4, 5, 6)),
    "results/tables/ride_comfort.csv",
    "results/tables/temperature_sweep.csv",
    "results/figures/temperature_sweep.png",
    "results/experiments/seat.parquet",
    *(f"paper_figs/fig{k}.{ext}" for k in (14, 15, 16, 17) for ext in ("pdf", "png")),
    "results/recordings/seat_experiments.rrd",
    "results/tables/passive_sweep.csv",
    "results/figures/passive_sweep.png",
    "results/experiments/seat_nominal.csv",
    "results/testbed/calibration_uncertainty.json",
    "results/tables/calibration_uncertainty.csv",
    "results/monte_carlo/shard_0.parquet",
    "results/monte_carlo/shard_1.parquet",  # .test/config.yaml: 3 seeds, 2 per shard
    "results/tables/monte_carlo.csv",
    "results/figures/monte_carlo.png",
    "results/tables/paper_comparison.csv",
    "results/tables/paper_comparison.md",
    "results/figures/paper_comparison.png",
    "results/figures/paper_comparison.pdf",
    "results/tables/claims.csv",
    "results/tables/claims.md",
    "results/REPLICATION.md",
]


def test_dag_produces_every_target(run):
    missing = [p for p in EXPECTED if not (run / p).is_file() or (run / p).stat().st_size == 0]
    assert not missing
    assert not list(run.rglob("*.tmp-*")), "a temporary file was left behind"


def test_everything_is_up_to_date_after_the_run(run):
    proc = snakemake(run, "-n")
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_generated_data_follow_the_schema_and_the_protocol(run, default_config):
    room = read_parquet(run / "results/data/room.parquet")  # validates the schema
    hot = read_parquet(run / "results/data/hot.parquet")
    # .test/config.yaml: 2 frequencies x 3 currents of sinusoids and one current-step test
    assert len(room.test_ids) == 7 and room.test_ids == hot.test_ids
    assert set(room.frame["kind"]) == {"sine", "current_steps"}
    assert set(room.frame["condition"]) == {"room"} and set(hot.frame["condition"]) == {"hot"}
    dt = np.diff(room.test(room.test_ids[0])["time_s"].to_numpy())
    np.testing.assert_allclose(dt, 1.0 / default_config["testbed"]["sensors"]["rate_Hz"], rtol=1e-9)
    # Every test of the hot set starts at the temperature the heating run reached.
    state = json.loads((run / "results/testbed/hot_state.json").read_text())
    starts = hot.frame.groupby("test_id")["temperature_C"].first()
    np.testing.assert_allclose(starts, state["final_temperature_C"])
    assert state["final_temperature_C"] > default_config["testbed"]["thermal"]["ambient_C"] + 1.0
    # Heating lowers the force of the same test.
    test_id = "sine_f0.38Hz_i1.00A"
    assert np.abs(hot.test(test_id)["force_true_N"]).max() < np.abs(room.test(test_id)["force_true_N"]).max()


def test_recording_holds_the_data_file_values(run):
    data = read_parquet(run / "results/data/room.parquet")
    series = read_recording(run / "results/recordings/room.rrd")
    for test_id in data.test_ids:
        rows = data.test(test_id)
        for channel in ("force_N", "force_true_N", "displacement_m", "velocity_m_s", "current_cmd_A", "temperature_C"):
            t, v = series[f"/{test_id}/{channel}"]
            np.testing.assert_allclose(t, rows["time_s"].to_numpy(), atol=1e-9)
            np.testing.assert_array_equal(v, rows[channel].to_numpy())
    verify = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify",
                             str(run / "results/recordings/room.rrd")], capture_output=True, text=True)  # fmt: skip
    assert verify.returncode == 0, verify.stderr


def test_simulation_recordings_hold_the_simulated_series(run, default_config):
    """Every run of the Section 4 and seat series is in its recording, thinned to the configured sample time."""
    import rerun as rr

    every = default_config["simulation"]["record_every"]
    section4 = ("force_ref_N", "error_N", "u2_N", "current_A", "x1_hat_Ns2", "band_low_N")
    cases = [("results/simulation/section4.parquet", "results/recordings/simulation_section4.rrd", every, section4),
             ("results/simulation/five_frequency.parquet", "results/recordings/simulation_five_frequency.rrd", 1,
              section4),
             ("results/experiments/seat.parquet", "results/recordings/seat_experiments.rrd", 1,
              ("road_m", "force_desired_N", "force_N", "current_cmd_A", "temperature_C", "stroke_m"))]  # fmt: skip
    for data, rec, step, channels in cases:  # the five-frequency and seat files are stored thinned already
        frame = pd.read_parquet(run / data)
        series = read_recording(run / rec)
        for test_id, rows in frame.groupby("test_id"):
            for channel in channels:
                t, v = series[f"/{rr.escape_entity_path_part(test_id)}/{channel}"]
                np.testing.assert_allclose(t, rows["time_s"].to_numpy()[::step], atol=1e-9)
                np.testing.assert_array_equal(v, rows[channel].to_numpy()[::step])
        verify = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify", str(run / rec)],
                                capture_output=True, text=True)  # fmt: skip
        assert verify.returncode == 0, verify.stderr


RECORDINGS = [  # recording, the results file it is made from, the config key of its views
    ("room", "results/data/room.parquet", "views"),
    ("hot", "results/data/hot.parquet", "views"),
    ("heating", "results/data/heating.parquet", "views"),
    *((f"identification_{name}", f"results/identification/{name}_predictions.parquet", "identification_views")
      for name in ("forward", "ablation", "hammerstein", "inverse")),
    ("simulation_section4", "results/simulation/section4.parquet", "simulation_views"),
    ("simulation_five_frequency", "results/simulation/five_frequency.parquet", "simulation_views"),
    ("seat_experiments", "results/experiments/seat.parquet", "seat_views"),
]  # fmt: skip


@pytest.mark.parametrize(("name", "source", "views_key"), RECORDINGS, ids=[r[0] for r in RECORDINGS])
def test_every_recording_verifies_and_holds_its_results_file(run, default_config, name, source, views_key):
    """Every series of the recording equals its column of the results file (every n-th sample where the
    recording is thinned), every run is recorded with every numeric column but the test conditions (static
    values instead), ``rerun rrd verify`` accepts the file, and its blueprint has one tab per scenario whose
    views each show one unit, the configured ones visible."""
    import rerun as rr

    rec = run / f"results/recordings/{name}.rrd"
    verify = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify", str(rec)],
                            capture_output=True, text=True)  # fmt: skip
    assert verify.returncode == 0, verify.stderr
    frame = pd.read_parquet(run / source)
    series = read_recording(rec)
    cfg = default_config["recordings"]
    constant = frame.groupby("test_id")[[c for c in cfg["conditions"] if c in frame.columns]].nunique() <= 1
    conditions = [c for c in constant.columns if constant[c].all()]
    numeric = [c for c in frame.columns
               if c not in ("test_id", "time_s", *conditions) and pd.api.types.is_numeric_dtype(frame[c])]  # fmt: skip
    checked = 0
    for test_id, rows in frame.groupby("test_id", sort=False):
        entity = f"/{rr.escape_entity_path_part(str(test_id))}"
        channels = {key.rsplit("/", 1)[1]: tv for key, tv in series.items() if key.rsplit("/", 1)[0] == entity}
        assert set(channels) == {c for c in numeric if rows[c].notna().any()}, f"{name}: {test_id}"
        for channel, (t, v) in channels.items():
            step = round(len(rows) / len(t))
            col = rows[channel].to_numpy(dtype=float)[::step]
            np.testing.assert_allclose(t, rows["time_s"].to_numpy()[::step], atol=1e-9)
            np.testing.assert_array_equal(v, col, err_msg=f"{name}: {test_id}/{channel}")
            checked += 1
    assert len({k.rsplit("/", 1)[0] for k in series}) == frame["test_id"].nunique()
    assert checked >= frame["test_id"].nunique()
    tree = assert_readable(rec, cfg["units"])
    assert len(leaves(tree)) == len({str(t).rpartition("/")[0] or str(t) for t in frame["test_id"].unique()})
    for tab in leaf_tabs(read_layout(rec)[1]):
        visible = [v["quantity"] for v in tab["views"] if v["visible"]]
        assert visible and set(visible) <= set(cfg[views_key]), f"{name}: {tab['scenario']}"


def test_tables_have_the_promised_columns(run):
    cal = pd.read_csv(run / "results/tables/testbed_calibration.csv")
    assert list(cal.columns[:5]) == ["file", "amplitude_mm", "frequency_Hz", "current_A", "nrmse"]
    assert len(cal) == 8 and cal["nrmse"].between(0, 1).all()
    val = pd.read_csv(run / "results/tables/measured_validation.csv")
    assert list(val.columns[:1]) == ["file"] and {"current_A", "nrmse_testbed"} <= set(val.columns)
    assert val[["nrmse_hammerstein_one_step", "nrmse_hammerstein_free_run"]].notna().all().all()
    lin = pd.read_csv(run / "results/tables/linear_block.csv")
    assert lin["model"].tolist()[:2] == ["paper, Eq. (1)", "testbed (true)"]
    np.testing.assert_allclose(lin.loc[0, ["numerator", "den_s1", "den_s0"]].astype(float), [579800, 671.5, 579900])
    ham = pd.read_csv(run / "results/tables/hammerstein_validation.csv")
    assert sorted(ham["current_A"]) == [0.0, 0.5, 1.0]
    assert (ham["paper_max_error_kN"] == 0.05).all()
    study = pd.read_csv(run / "results/tables/hidden_layer_study.csv")
    assert study["n_hidden"].tolist() == [3, 12] and study["selected"].sum() == 1
    best = study.loc[study["nrmse_free_run_trained_free_run_validation"].idxmin(), "n_hidden"]
    assert study.loc[study["selected"], "n_hidden"].item() == best  # selected on validation, not on test
    fwd = pd.read_csv(run / "results/tables/forward_model.csv")
    assert set(fwd["part"]) == {"train", "validation", "test", "test_withheld_frequency"}
    held = fwd[fwd["part"] == "test_withheld_frequency"]
    assert set(held["network"]) == {"free-run trained, 1.66 Hz withheld"} and len(held) == 2
    assert set(pd.read_csv(run / "results/tables/inverse_model.csv")["part"]) == {"train", "validation", "test"}
    t2 = pd.read_csv(run / "results/tables/table2.csv")
    controllers = tracking_controllers(("cascade", "olc_im"))  # the paper's two, then the registered baselines
    assert list(zip(t2["signal"], t2["controller"], strict=True)) == [(s, c) for s in ("fig11", "fig12")
                                                                      for c in controllers]  # fmt: skip
    cas = t2[t2["controller"] == "cascade"]
    np.testing.assert_allclose(cas["paper_max_error_kN"], [0.0725, 0.0536])
    ratio = cas["mse_kN2_median"] / cas["paper_mse_kN2"]  # the median over the seeds against the paper (%.6g)
    np.testing.assert_allclose(cas["ratio_mse_kN2"], ratio, rtol=1e-5)
    assert t2["outside_band_pct"].between(0, 100).all() and (t2["max_error_kN"] > 0).all()
    motion = pd.read_csv(run / "results/tables/section4_motion.csv")
    assert motion.groupby("signal")["chosen"].sum().tolist() == [1, 1]
    ff = pd.read_csv(run / "results/tables/five_frequency.csv")
    assert sorted(set(ff["frequency_Hz"])) == [2.5, 10.0] and list(ff["controller"].unique()) == controllers
    for k in (3, 4, 5, 6):
        t = pd.read_csv(run / f"results/tables/table{k}.csv")
        assert t["road"].tolist() == ["sine", "random"]
        assert t["paper_max_error_kN"].notna().all() and (t["max_error_kN"] > 0).all()
    comfort = pd.read_csv(run / "results/tables/ride_comfort.csv")
    controllers_seat = [*registered(), "passive_best"]  # every controller, and the passive seat at its best current
    assert len(comfort) == 2 * 4 * len(controllers_seat) and list(comfort["controller"].unique()) == controllers_seat
    assert (comfort["wk_rms_accel_m_s2"] > 0).all() and (comfort["piston_speed_max_m_s"] > 0).all()
    claims = pd.read_csv(run / "results/tables/claims.csv").set_index("id")
    seat = claims[claims.index.str.startswith("seat_")]
    assert len(seat) == 10 and set(seat["verdict"]) <= {"holds", "does not hold", "undecided"}
    assert (seat["seeds"] == 3).all() and seat["seeds_holding"].between(0, 3).all()
    assert (seat["ci_low"] <= seat["seeds_holding"] / 3).all() and (seat["seeds_holding"] / 3 <= seat["ci_high"]).all()
    mc = pd.read_csv(run / "results/tables/monte_carlo.csv")
    assert sorted(mc["seed"].unique()) == [0, 1, 2]
    assert set(mc["study"]) == {"table2", "five_frequency", "seat", "temperature_sweep"}
    t3 = pd.read_csv(run / "results/tables/table3.csv")
    for m in ("max_error_kN", "mse_kN2", "mse_raw_kN2", "mse_projected_kN2", "mse_shaped_kN2"):
        assert (t3[f"{m}_p05"] <= t3[f"{m}_median"]).all() and (t3[f"{m}_median"] <= t3[f"{m}_p95"]).all()
    assert (t3["mse_kN2"] == t3["mse_shaped_kN2"]).all()  # the headline is seat.demand_definition: shaped
    passive = pd.read_csv(run / "results/tables/passive_sweep.csv")
    assert sorted(passive["current_A"].unique()) == [0.0, 0.3, 1.0] and passive["fixed_setting"].sum() == 8
    sweep = pd.read_csv(run / "results/tables/temperature_sweep.csv")
    assert len(sweep) == len(tracking_controllers()) * 3 and sweep["temperature_C"].iloc[0] == 25.0
    comparison = pd.read_csv(run / "results/tables/paper_comparison.csv")
    mapped = pd.read_csv(ROOT / "resources/paper_comparison.csv")
    assert comparison["id"].tolist() == mapped["id"].tolist()
    absent = comparison.set_index("id").loc["table1_speed_f0.16"]  # not in the reduced protocol
    assert np.isnan(absent["ours"]) and not absent["within_tolerance"]
    t2_cell = comparison.set_index("id").loc["table2_fig11_max_error", "ours"]
    assert t2_cell == pytest.approx(t2.loc[0, "max_error_kN_median"], rel=1e-5)  # the median over the seeds
    t1 = pd.read_csv(run / "results/tables/table1.csv")
    assert list(t1["frequency_Hz"]) == [0.38, 1.66]
    np.testing.assert_allclose(t1["max_speed_m_s"], [0.131, 0.524], rtol=0.03)


# every Section 4 simulation and seat experiment is repeated over the seeds, and Tables 2-6, the five-frequency and
# temperature-sweep tables carry their statistics (so their figures are redrawn)
MONTE_CARLO_RULES = {"monte_carlo_shard", "monte_carlo", "seed_tables", "fig_monte_carlo", "fig_five_frequency",
                     "fig_temperature_sweep", "table_markdown"}  # fmt: skip
SIMULATION_RULES = {
    "section4_simulation", "five_frequency_study", "fig11", "fig12", "fig_five_frequency", "record_simulation",
    "table_markdown", *MONTE_CARLO_RULES,
}  # fmt: skip
REPORT_RULES = {"paper_comparison", "fig_paper_comparison", "claims", "replication_summary", "table_markdown"}
SEAT_RULES = {
    "passive_sweep", "fig_passive_sweep", "seat_experiments", "seat_temperature_sweep", "fig14", "fig15", "fig16",
    "fig17", "fig_temperature_sweep", "record_seat", *MONTE_CARLO_RULES, *REPORT_RULES,
}  # fmt: skip
FIGURE_RULES = {
    "fig02", "calibration_fit_figure", "fig05", "fig06", "fig07", "fig09", "fig_hidden_layer", "fig11", "fig12",
    "fig_five_frequency", "fig14", "fig15", "fig16", "fig17", "fig_temperature_sweep", "fig_paper_comparison",
    "fig_monte_carlo", "fig_passive_sweep",
}  # fmt: skip


@pytest.mark.parametrize(
    ("override", "allowed", "required"),
    [
        ("figures:\n  fig02_currents_A: [0.0, 1.0]\n", {"fig02"}, {"fig02"}),
        (
            "identification:\n  linear_block:\n    settle_s: 0.04\n",
            {
                "identify_linear_block",
                "hammerstein_validation",
                "fig07",
                "record_identification",
                "validate_measured",
                "controller_analysis",
                *SIMULATION_RULES,
                *SEAT_RULES,
            },
            {"identify_linear_block"},
        ),
        (
            "identification:\n  forward:\n    one_step:\n      max_epochs: 150\n",
            {
                "train_forward_model",
                "train_forward_withheld",
                "forward_model_table",
                "train_measured_forward",
                "hidden_layer_trial",
                "hidden_layer_study",
                "fig_hidden_layer",
                "fig05",
                "fig06",
                "hammerstein_validation",
                "fig07",
                "record_identification",
                "validate_measured",
                "train_inverse_model",
                "fig09",
                *SIMULATION_RULES,
                *SEAT_RULES,
            },
            {"train_forward_model", "train_forward_withheld", "train_measured_forward", "hidden_layer_trial"},
        ),
        (
            "control:\n  gains: {k0: 3000.0, k1: 2496.0, k2: 2000.0}\n",
            {"controller_analysis", *SIMULATION_RULES, *SEAT_RULES},
            {"controller_analysis", "section4_simulation", "five_frequency_study", "seat_experiments"},
        ),
        (
            "simulation:\n  motion:\n    peak_speed_m_s: 0.3\n",
            SIMULATION_RULES | REPORT_RULES,
            {"section4_simulation", "five_frequency_study"},
        ),
        (
            "simulation:\n  five_frequency:\n    cycles: 5\n",
            {
                "five_frequency_study",
                "fig_five_frequency",
                "record_simulation",
                "table_markdown",
                "claims",
                "replication_summary",
                *MONTE_CARLO_RULES,
                "paper_comparison",
                "fig_paper_comparison",
            },  # the seeds repeat the five-frequency study; the baseline claims read its table
            {"five_frequency_study"},
        ),
        (
            "seat:\n  smc:\n    gains: {lam: 4.0, eps: 0.3, kbar: 50.0}\n",
            SEAT_RULES,
            {"seat_experiments", "seat_temperature_sweep"},
        ),
        ("seat:\n  fig17_road: bump10\n", {"fig17"}, {"fig17"}),
    ],
    ids=[
        "figure",
        "linear-block",
        "forward-training",
        "controller-gains",
        "piston-motion",
        "five-frequency",
        "seat-smc",
        "seat-figure",
    ],
)
def test_a_changed_setting_reruns_only_what_it_touches(run, tmp_path, override, allowed, required):
    path = tmp_path / "override.yaml"
    path.write_text(override)
    proc = snakemake(run, "--configfile", str(TEST_CONFIG), str(path), "-n", "--quiet", "rules")
    jobs = {m[1] for m in re.finditer(r"^(\w+)\s+\d+$", proc.stdout, re.MULTILINE)} - {"total", "all"}
    assert required <= jobs <= allowed, proc.stdout


def test_a_changed_plotting_style_redraws_only_the_figures(run):
    """Every figure rule reads matplotlibrc; a new style reruns the figures, nothing else (not even the
    summary page, which links the figures without reading them)."""
    style = run / "matplotlibrc"
    style.unlink()
    try:
        style.write_text((ROOT / "matplotlibrc").read_text() + "font.size: 11\n")
        proc = snakemake(run, "-n", "--quiet", "rules")
    finally:
        style.unlink()
        style.symlink_to(ROOT / "matplotlibrc")
    jobs = {m[1] for m in re.finditer(r"^(\w+)\s+\d+$", proc.stdout, re.MULTILINE)} - {"total", "all"}
    assert jobs == FIGURE_RULES, proc.stdout


def _without_wall_times(node):
    if isinstance(node, dict):
        return {k: _without_wall_times(v) for k, v in node.items() if k != "wall_time_s"}
    if isinstance(node, list):
        return [_without_wall_times(v) for v in node]
    return node


def test_a_run_killed_during_training_reruns_to_the_clean_result(run, tmp_path):
    """Kill the whole run (SIGKILL: no cleanup) while the forward network trains; every output that
    exists then is complete (equal to the clean run's); the rerun, as a user would type it after a crash
    (``--unlock``, then the run; the profile reruns incomplete jobs), completes and equals the clean run."""
    work = make_workdir(tmp_path / "killed")
    cmd = [str(SNAKEMAKE), "--snakefile", str(ROOT / "Snakefile"), "--directory", str(work),
           "--profile", str(ROOT / "profiles" / "default"), "--configfile", str(TEST_CONFIG)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    training_log = work / "logs/identification/train_forward_model.log"
    deadline = time.monotonic() + 300
    while not (training_log.exists() and "python" in training_log.read_text()) and proc.poll() is None:
        assert time.monotonic() < deadline, "the forward training did not start"
        time.sleep(0.2)
    time.sleep(1.0)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (work / "results/models/forward.npz").exists(), "killed during training: no network yet"
    deterministic = [p for p in (work / "results").rglob("*") if p.suffix in (".csv", ".json", ".npz")]
    assert deterministic, "nothing was written before the kill"
    for p in deterministic:
        assert p.read_bytes() == (run / p.relative_to(work)).read_bytes(), f"{p.name} is truncated or differs"

    subprocess.run([*cmd, "--unlock"], check=True, capture_output=True, timeout=120)
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    for table in sorted((run / "results/tables").glob("*.csv")):
        assert (work / "results/tables" / table.name).read_bytes() == table.read_bytes(), table.name
    for model in sorted((run / "results/models").glob("*")):
        again = work / "results/models" / model.name
        if model.suffix == ".json":  # the sidecars also record how long the training took
            assert _without_wall_times(json.loads(again.read_text())) == _without_wall_times(
                json.loads(model.read_text())), model.name  # fmt: skip
        else:
            assert again.read_bytes() == model.read_bytes(), model.name
    leftovers = [p.name for p in (work / "results").rglob("*") if ".tmp-" in p.name]
    assert not leftovers, f"temporary files left in results/: {leftovers}"


def test_the_summary_page_holds_the_comparison_the_claims_the_figures_and_the_whole_ledger(run):
    page = (run / "results/REPLICATION.md").read_text()
    comparison = pd.read_csv(run / "results/tables/paper_comparison.csv")
    claims = pd.read_csv(run / "results/tables/claims.csv")
    counted = comparison[comparison["kind"] != "alternative_reading"]  # another reading is not another number
    within = int(counted["within_tolerance"].sum())
    assert f"{within} of {int(counted['ours'].notna().sum())} numbers the paper reports" in page
    paper = claims[claims["section"].astype(str) != "baseline"]
    assert f"Of the paper's {len(paper)} qualitative claims: {int((paper['verdict'] == 'holds').sum())} holds" in page
    for quantity in comparison["quantity"]:
        assert quantity in page
    for claim in claims["claim"]:
        assert claim.replace("|", "\\|") in page
    for entry in re.findall(r"^### (E\d+)\.", (ROOT / "ERRATA.md").read_text(), flags=re.M):
        assert f"#### {entry}." in page, entry
    links = re.findall(r"^- \[\w+\]\(([^)]+)\)$", page, flags=re.M)
    assert len(links) == 18  # the paper's figures and ours, the Monte Carlo and the passive sweep among them
    assert all((run / "results" / link).resolve().is_file() for link in links)


def test_the_report_holds_every_table_and_figure_with_a_caption(run, tmp_path):
    report = tmp_path / "report.html"
    snakemake(run, "--report", str(report))
    html = report.read_text(errors="replace")
    rules = "".join(p.read_text() for p in sorted((ROOT / "workflow/rules").glob("*.smk")))
    items = re.findall(r'report\(\s*"([^"]+)",\s*caption="\.\./report/(\w+)\.rst"', rules)
    assert len(items) >= 40
    tables = {Path(p).name for p in (run / "results/tables").glob("*.csv")}
    assert tables <= {Path(p).name for p, _ in items}, "a table without a report entry"
    for path, caption in items:
        if path in STUDY_TARGETS:  # beyond the default DAG: in the report of a run of the study targets
            continue
        assert Path(path).name in html, path
        first_words = " ".join((ROOT / "workflow/report" / f"{caption}.rst").read_text().split()[:4])
        assert first_words in html, caption


# The study targets, beyond the default DAG (``results/tables/hidden_layer_seeds.csv`` and STUDY_RESULTS), built
# on the reduced configuration in the default DAG's working folder after it (about 3 minutes on two quiet cores).
STUDY_TARGETS = ["results/tables/hidden_layer_seeds.csv", *STUDY_RESULTS]
STUDY_TIMEOUT_S = 1500  # the default DAG and the study targets, if a study test is the first of the module to run
FAMILIES = ["paper", "paper_study", "narx", "latent", "gru"]
TESTBED_SETS = ["paper_test", "informative_test", "small_strokes_test", "current_steps", "withheld_frequency"]


@pytest.fixture(scope="module")
def study(run) -> Path:
    snakemake(run, *STUDY_TARGETS, timeout=STUDY_TIMEOUT_S)
    return run


def finite(frame: pd.DataFrame) -> bool:
    return bool(np.isfinite(frame.to_numpy(dtype=float)).all())


@pytest.mark.timeout(STUDY_TIMEOUT_S)
def test_study_targets_are_built_and_up_to_date_after_their_run(study):
    missing = [p for p in STUDY_TARGETS if not (study / p).is_file() or (study / p).stat().st_size == 0]
    assert not missing
    assert not list(study.rglob("*.tmp-*")), "a temporary file was left behind"
    proc = snakemake(study, "-n", *STUDY_TARGETS)
    assert "Nothing to be done" in proc.stdout + proc.stderr


@pytest.mark.timeout(STUDY_TIMEOUT_S)
def test_hidden_layer_seeds_has_one_row_per_size_over_both_seeds(study):
    seeds = pd.read_csv(study / "results/tables/hidden_layer_seeds.csv")
    stats = [f"nrmse_free_run_{part}_{s}" for part in ("validation", "test") for s in ("mean", "std", "min", "max")]
    assert list(seeds.columns) == ["n_hidden", "seeds", "seeds_selected", *stats]
    assert seeds["n_hidden"].tolist() == [3, 12] and (seeds["seeds"] == 2).all()
    assert seeds["seeds_selected"].sum() == 2  # each seed selects exactly one size
    assert finite(seeds[stats]) and (seeds[stats] > 0).all().all()
    for part in ("validation", "test"):
        low, mean, high = (seeds[f"nrmse_free_run_{part}_{s}"] for s in ("min", "mean", "max"))
        assert ((low <= mean + 1e-12) & (mean <= high + 1e-12)).all()


@pytest.mark.timeout(STUDY_TIMEOUT_S)
def test_identification_study_sets_both_models_side_by_side_open_and_closed_loop(study):
    table = pd.read_csv(study / "results/tables/identification_study.csv")
    models = ["paper_protocol", "informative_protocol"]
    assert list(table.columns) == ["group", "case", "measure", "unit", *models, "ratio", "lower"]
    assert set(table["group"]) == {"open loop", "closed loop, Table 2 (Hammerstein model)",
                                   "closed loop, seat rig (testbed)"}  # fmt: skip
    assert not table.duplicated(["group", "case", "measure"]).any()
    assert finite(table[[*models, "ratio"]]) and (table[models] > 0).all().all()
    np.testing.assert_allclose(table["ratio"], table["informative_protocol"] / table["paper_protocol"], rtol=1e-5)
    lower = np.where(table["informative_protocol"] < table["paper_protocol"], "informative", "paper")
    differ = ~np.isclose(table["informative_protocol"], table["paper_protocol"], rtol=1e-5)
    assert (table["lower"][differ] == lower[differ]).all()
    opened = table[table["group"] == "open loop"]
    assert {"paper protocol, test segments", "informative protocol, test segments",
            "informative protocol, small strokes, test segments", "current-step tests (whole)",
            "withheld stroke frequency, test segments"} == set(opened["case"])  # fmt: skip
    seat = table[table["group"] == "closed loop, seat rig (testbed)"]["case"]
    for name in ("table3 (cascade, room)", "table4 (olc_im, room)", "table5 (cascade, hot)", "table6 (olc_im, hot)"):
        assert seat.str.startswith(name).any(), name
    assert (table["group"] == "closed loop, Table 2 (Hammerstein model)").sum() >= 4


@pytest.mark.timeout(STUDY_TIMEOUT_S)
def test_study_model_structures_select_each_family_on_validation_and_score_only_the_pick(study):
    table = pd.read_csv(study / "results/tables/model_structures.csv")
    scores = ["validation_score", "validation_free_run", "validation_worst"]
    tests = ["test_free_run", "test_worst"]
    sets = [f"{s}_{m}" for s in TESTBED_SETS for m in ("free_run", "worst")]
    heldout = ["heldout_files_free_run", "heldout_files_median", "heldout_files_worst"]
    assert list(table.columns) == ["data", "family", "structure", "n_parameters", "selected", *scores,
                                   "validation_one_step", *tests, "test_one_step", *sets, *heldout, "epochs",
                                   "training_time_s"]  # fmt: skip
    assert set(table["data"]) == {"testbed", "measured"}
    for (data, family), rows in table.groupby(["data", "family"]):
        assert rows["selected"].sum() == 1, (data, family)
        pick = rows.loc[rows["selected"]].iloc[0]
        assert pick["validation_score"] == rows["validation_score"].min(), (data, family)  # on validation only
        assert rows.loc[~rows["selected"], [*tests, *sets, *heldout]].isna().all().all(), (data, family)
    for data in ("testbed", "measured"):
        assert table.loc[table["data"] == data, "family"].drop_duplicates().tolist() == FAMILIES
    for data in ("testbed", "measured"):
        rows = table[table["data"] == data].groupby("family").size()
        assert (rows[["narx", "latent"]] == 2).all() and (rows[["paper", "paper_study", "gru"]] == 1).all()
    picked = table[table["selected"]]
    assert finite(table[scores]) and finite(picked[tests])
    assert finite(picked.loc[picked["data"] == "testbed", sets])
    assert finite(picked.loc[picked["data"] == "measured", heldout])
    assert (table["training_time_s"] > 0).all() and (table["epochs"] >= 1).all() and (table["n_parameters"] > 0).all()


@pytest.mark.timeout(STUDY_TIMEOUT_S)
def test_study_measured_validation_structures_add_each_familys_pick(study):
    base = pd.read_csv(study / "results/tables/measured_validation.csv")
    table = pd.read_csv(study / "results/tables/measured_validation_structures.csv")
    added = [f"nrmse_{f}_free_run" for f in FAMILIES]
    assert list(table.columns) == [*base.columns, *added]
    pd.testing.assert_frame_equal(table[base.columns], base)
    assert len(table) == 2 and finite(table[added]) and (table[added] > 0).all().all()
    picks = pd.read_csv(study / "results/tables/model_structures.csv")
    picks = picks[(picks["data"] == "measured") & picks["selected"]].set_index("family")
    np.testing.assert_allclose(table[added].max().to_numpy(), picks.loc[FAMILIES, "heldout_files_worst"], rtol=1e-5)


@pytest.mark.timeout(STUDY_TIMEOUT_S)
def test_study_learning_curve_retrains_the_best_measured_structure(study):
    curve = pd.read_csv(study / "results/tables/measured_learning_curve.csv")
    base = pd.read_csv(study / "results/tables/measured_validation.csv")
    files = [f"nrmse_{Path(f).stem}" for f in base["file"]]
    measures = ["heldout_free_run", "heldout_median", "heldout_worst"]
    assert list(curve.columns) == ["axis", "step", "structure", "tests", "samples", *measures, *files]
    assert curve["axis"].tolist() == ["conditions"] * 3 + ["duration"] * 3 + ["both"]
    structures = pd.read_csv(study / "results/tables/model_structures.csv")
    measured = structures[structures["data"] == "measured"]
    best = measured.loc[measured["validation_score"].idxmin(), "structure"]
    assert (curve["structure"] == best).all()  # the lowest validation score over every family
    assert curve.loc[curve["axis"] == "conditions", "tests"].tolist() == [2, 4, 6]  # two currents per condition
    assert (curve.loc[curve["axis"] != "conditions", "tests"] == 8).all()
    for axis in ("conditions", "duration"):
        assert curve.loc[curve["axis"] == axis, "samples"].is_monotonic_increasing
    assert curve["samples"].iloc[-1] == curve["samples"].max()
    assert finite(curve[[*measures, *files]]) and (curve[measures] > 0).all().all()
    np.testing.assert_allclose(curve["heldout_worst"], curve[files].max(axis=1), rtol=1e-5)
