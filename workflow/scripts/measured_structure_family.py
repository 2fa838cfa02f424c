from mrcascade.stages.structures import measured_family
from mrcascade.workflow_support import run_rule

run_rule(snakemake, measured_family)
