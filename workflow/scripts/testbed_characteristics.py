from mrcascade.stages.testbed import characteristics
from mrcascade.workflow_support import run_rule

run_rule(snakemake, characteristics)
