# Replication of Yu, Guo, Xu, Zhang, Lin (2024), "A cascaded control strategy
# for magneto-rheological dampers based on Hammerstein model", MSSP,
# doi:10.1016/j.ymssp.2024.111748.  This file is a table of contents: one
# include per stage; the science lives in src/mrcascade.
#
# Stages (rule files under workflow/rules/):
#   common.smk          config validation, input checks, target lists
#   data.smk            testbed calibration on measured data, the paper's data
#                       protocol at room and high temperature, Table 1, Fig. 2,
#                       recordings
#   identification.smk  Hammerstein model: forward and inverse networks, linear
#                       block, validation (Figs. 5-7, 9), the measured damper
#   simulation.smk      triple-step cascaded controller: its poles, the control
#                       rate, the Section 4 simulations (Table 2, Figs. 11-12)
#   experiments.smk     seat-suspension experiments, Section 5 (Figs. 14-17), the
#                       passive sweep
#   monte_carlo.smk     every Section 4 and 5 run repeated over seeds (shards of
#                       seeds), Tables 2-6 with their statistics over the seeds
#   report.smk          the paper's numbers and claims against ours, the
#                       one-page summary results/REPLICATION.md
#   identification_study.smk  ours, not in the default DAG: an informative
#                       protocol and the models trained on it, model
#                       structures on the testbed and the measured damper

from snakemake.utils import min_version

from mrcascade.workflow_support import check_config_file

min_version("9.0")
check_config_file("config/config.yaml")  # Snakemake's message for a broken or empty file names neither


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/data.smk"
include: "workflow/rules/identification.smk"
include: "workflow/rules/simulation.smk"
include: "workflow/rules/experiments.smk"
include: "workflow/rules/monte_carlo.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/identification_study.smk"


rule all:
    input:
        all_targets(),
    default_target: True
