from mrcascade.stages.identification import forward_model_table
from mrcascade.workflow_support import run_rule

run_rule(snakemake, forward_model_table)
