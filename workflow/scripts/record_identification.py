from mrcascade.stages.identification import record_predictions
from mrcascade.workflow_support import run_rule

run_rule(snakemake, record_predictions)
