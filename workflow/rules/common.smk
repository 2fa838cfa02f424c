# Loaded first: validates the configuration and the measured data before any
# job is scheduled, and names the targets of every stage.

import csv
from pathlib import Path

from mrcascade.claims import read_claims_spec, referenced_tables
from mrcascade.config import settings_of
from mrcascade.workflow_support import check_inputs

CALIBRATION_FILES, VALIDATION_FILES = check_inputs(
    config, Path(workflow.current_basedir).parent / "schemas" / "config.schema.yaml"
)
SETTINGS = settings_of(config)  # typed, checked once; the derived quantities below come from it

CONDITIONS = config["protocol"]["conditions"]
DATASETS = CONDITIONS + ["heating"]


wildcard_constraints:
    condition="|".join(["room", "hot"]),
    dataset="|".join(["room", "hot", "heating"]),


def generation_inputs(wildcards):
    """The calibrated testbed, and for the hot condition the state reached by heating."""
    inputs = {"testbed": "results/testbed/calibrated_testbed.json"}
    if wildcards.condition == "hot":
        inputs["hot_state"] = "results/testbed/hot_state.json"
    return inputs


def identification_data(wildcards):
    """The data set the Hammerstein model is identified on (config identification.data)."""
    return f"results/data/{config['identification']['data']}.parquet"


def all_targets():
    return [
        "results/tables/testbed_calibration.csv",
        "results/tables/measured_validation.csv",
        "results/tables/table1.csv",
        "results/tables/testbed_characteristics.csv",
        "paper_figs/fig02.pdf",
        "paper_figs/fig05.pdf",
        "results/figures/calibration_fit.png",
        "results/tables/forward_model.csv",
        "results/tables/forward_ablation.csv",
        "results/tables/hidden_layer_study.csv",
        "results/figures/hidden_layer_study.png",
        "paper_figs/fig06.pdf",
        "results/tables/linear_block.csv",
        "results/tables/hammerstein_validation.csv",
        "results/tables/measured_forward_model.csv",
        "paper_figs/fig07.pdf",
        "results/tables/inverse_model.csv",
        "results/tables/inverse_tracking.csv",
        "paper_figs/fig09.pdf",
        "results/tables/controller_poles.csv",
        "results/tables/control_rate.csv",
        "results/tables/table2.csv",
        "results/tables/section4_variants.csv",
        "results/tables/five_frequency.csv",
        "paper_figs/fig11.pdf",
        "paper_figs/fig12.pdf",
        "results/figures/five_frequency.png",
        *expand("results/recordings/simulation_{name}.rrd", name=["section4", "five_frequency"]),
        *expand("results/tables/table{k}.csv", k=[3, 4, 5, 6]),
        "results/tables/ride_comfort.csv",
        "results/tables/temperature_sweep.csv",
        "results/figures/temperature_sweep.png",
        "results/tables/passive_sweep.csv",
        "results/figures/passive_sweep.png",
        "results/tables/calibration_uncertainty.csv",
        "results/tables/monte_carlo.csv",
        "results/figures/monte_carlo.png",
        *expand("paper_figs/fig{k}.pdf", k=[14, 15, 16, 17]),
        "results/recordings/seat_experiments.rrd",
        "results/tables/paper_comparison.csv",
        "results/figures/paper_comparison.png",
        "results/tables/claims.csv",
        "results/REPLICATION.md",
        *expand("results/recordings/identification_{name}.rrd", name=["forward", "ablation", "hammerstein", "inverse"]),
        *expand("results/data/{condition}.parquet", condition=CONDITIONS),
        *expand("results/recordings/{dataset}.rrd", dataset=DATASETS),
        *expand("results/tables/{name}.md", name=TABLES),
    ]


# Every table (results/tables/NAME.csv), each with a Markdown view (results/tables/NAME.md) made of its rows and
# its report caption (workflow/report/NAME.rst, unless named here).
TABLES = [
    "testbed_calibration", "measured_validation", "table1", "testbed_characteristics", "forward_model",
    "forward_model_by_test", "forward_ablation", "hidden_layer_study", "linear_block", "linear_block_orders",
    "hammerstein_validation", "measured_forward_model", "inverse_model", "inverse_tracking", "controller_poles",
    "control_rate", "table2", "section4_motion", "section4_variants", "five_frequency", "table3", "table4", "table5",
    "table6", "ride_comfort", "temperature_sweep", "passive_sweep", "calibration_uncertainty", "monte_carlo",
    "paper_comparison", "claims",
]  # fmt: skip
TABLE_CAPTIONS = {f"table{k}": "table3_6" for k in (3, 4, 5, 6)}
REPORT_DIR = str(Path(workflow.basedir) / "workflow" / "report")  # the captions, beside the Snakefile


# Every figure the DAG draws (PNG; each also has a PDF where the paper has the figure).
FIGURES = [
    *(f"paper_figs/fig{k:02d}.png" for k in (2, 5, 6, 7, 9, 11, 12, 14, 15, 16, 17)),
    *(f"results/figures/{name}.png" for name in ("calibration_fit", "hidden_layer_study", "five_frequency",
                                                "temperature_sweep", "paper_comparison", "passive_sweep",
                                                "monte_carlo")),
]  # fmt: skip


def subset(mapping, *keys):
    """The entries of ``mapping`` named by ``keys``: a rule's params carry only the settings it uses,
    so that changing another setting does not rerun it."""
    return {k: mapping[k] for k in keys}


FORWARD_SETTINGS = subset(
    config["identification"], "decimate", "training_kinds", "train_fraction", "validation_fraction", "split_blocks",
    "forward",
)
WITHHELD_FREQUENCY_HZ = config["identification"]["withheld_frequency_Hz"]
MEASURED_FORWARD_SETTINGS = {
    **subset(config["identification"], "train_fraction", "validation_fraction", "split_blocks", "forward"),
    "sample_time_s": config["identification"]["measured"]["sample_time_s"],
}
HIDDEN_SIZES = config["identification"]["hidden_study"]["sizes"]
MODEL_SAMPLE_TIME_S = SETTINGS.model_sample_time_s
CONTROL_SETTINGS = subset(config["control"], "gains", "law", "rate_Hz", "lower_levels")
_SIMULATION_COMMON = ("network_update", "band_limit", "observer_pole_factor", "current_range_A", "percent_base_N",
                      "motion")  # fmt: skip
SECTION4_SETTINGS = subset(config["simulation"], *_SIMULATION_COMMON, "noise_N", "references")
FIVE_FREQUENCY_SETTINGS = subset(config["simulation"], *_SIMULATION_COMMON, "record_every", "five_frequency")
RECORDING_SAMPLE_TIME_S = SETTINGS.simulation_recording_sample_time_s
with open("resources/paper_comparison.csv", newline="") as _f:
    COMPARED_TABLES = sorted({f"results/tables/{row['table']}" for row in csv.DictReader(_f)})
CLAIM_TABLES = [f"results/tables/{name}" for name in referenced_tables(read_claims_spec("resources/claims.csv"))]
SEAT_SETTINGS = subset(config["seat"], *(k for k in config["seat"] if k not in ("fig16_road", "fig17_road")))
SEAT_SWEEP_SETTINGS = subset(
    config["seat"], *(k for k in config["seat"] if k not in ("fig16_road", "fig17_road", "record_every", "table_roads"))
)
SEAT_SIMULATION_SETTINGS = subset(config["simulation"], "band_limit", "current_range_A", "observer_pole_factor")
MONTE_CARLO_SIMULATION_SETTINGS = subset(config["simulation"], *_SIMULATION_COMMON, "noise_N", "references",
                                         "five_frequency")  # fmt: skip
SEAT_RECORDING_SAMPLE_TIME_S = SETTINGS.seat_recording_sample_time_s
