from mrcascade.stages.testbed import calibrate_testbed
from mrcascade.workflow_support import run_rule

run_rule(snakemake, calibrate_testbed)
