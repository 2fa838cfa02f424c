from mrcascade.stages.testbed import generate
from mrcascade.workflow_support import run_rule

run_rule(snakemake, generate)
