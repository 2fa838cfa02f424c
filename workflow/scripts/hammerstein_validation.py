from mrcascade.stages.identification import hammerstein_validation
from mrcascade.workflow_support import run_rule

run_rule(snakemake, hammerstein_validation)
