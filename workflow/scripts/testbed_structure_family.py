from mrcascade.stages.structures import testbed_family
from mrcascade.workflow_support import run_rule

run_rule(snakemake, testbed_family)
