from mrcascade.stages.testbed import heat
from mrcascade.workflow_support import run_rule

run_rule(snakemake, heat)
