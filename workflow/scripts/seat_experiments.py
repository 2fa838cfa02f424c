from mrcascade.stages.seat import experiments_stage
from mrcascade.workflow_support import run_rule

run_rule(snakemake, experiments_stage)
