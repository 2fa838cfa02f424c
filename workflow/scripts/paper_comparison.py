from mrcascade.stages.report import comparison
from mrcascade.workflow_support import run_rule

run_rule(snakemake, comparison)
