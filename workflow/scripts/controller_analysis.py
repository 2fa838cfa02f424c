from mrcascade.stages.simulation import controller_analysis
from mrcascade.workflow_support import run_rule

run_rule(snakemake, controller_analysis)
