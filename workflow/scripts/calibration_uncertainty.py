from mrcascade.stages.testbed import uncertainty
from mrcascade.workflow_support import run_rule

run_rule(snakemake, uncertainty)
