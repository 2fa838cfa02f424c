from mrcascade.stages.structures import model_structures_table
from mrcascade.workflow_support import run_rule

run_rule(snakemake, model_structures_table)
