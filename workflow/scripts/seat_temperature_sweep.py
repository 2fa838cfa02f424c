from mrcascade.stages.seat import temperature_sweep_study
from mrcascade.workflow_support import run_rule

run_rule(snakemake, temperature_sweep_study)
