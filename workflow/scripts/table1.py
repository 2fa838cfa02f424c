from mrcascade.stages.testbed import table_1
from mrcascade.workflow_support import run_rule

run_rule(snakemake, table_1)
