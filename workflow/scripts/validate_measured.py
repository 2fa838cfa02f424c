from mrcascade.stages.identification import validate_measured
from mrcascade.workflow_support import run_rule

run_rule(snakemake, validate_measured)
