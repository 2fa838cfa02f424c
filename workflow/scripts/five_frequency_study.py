from mrcascade.stages.simulation import five_frequency
from mrcascade.workflow_support import run_rule

run_rule(snakemake, five_frequency)
