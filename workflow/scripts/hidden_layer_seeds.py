from mrcascade.stages.identification import hidden_layer_seeds
from mrcascade.workflow_support import run_rule

run_rule(snakemake, hidden_layer_seeds)
