from mrcascade.stages.seat import experiments
from mrcascade.workflow_support import run_rule

run_rule(snakemake, experiments)
