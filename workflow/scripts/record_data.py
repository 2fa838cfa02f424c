from mrcascade.stages.testbed import record_data
from mrcascade.workflow_support import run_rule

run_rule(snakemake, record_data)
