from mrcascade.stages.identification import identify_linear_block
from mrcascade.workflow_support import run_rule

run_rule(snakemake, identify_linear_block)
