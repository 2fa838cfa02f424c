from mrcascade.stages.seat import passive
from mrcascade.workflow_support import run_rule

run_rule(snakemake, passive)
