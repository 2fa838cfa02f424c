from mrcascade.stages.identification import train_inverse_model
from mrcascade.workflow_support import run_rule

run_rule(snakemake, train_inverse_model)
