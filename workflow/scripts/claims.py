from mrcascade.stages.report import claims
from mrcascade.workflow_support import run_rule

run_rule(snakemake, claims)
