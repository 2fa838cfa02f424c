from mrcascade.stages.simulation import section4_simulation
from mrcascade.workflow_support import run_rule

run_rule(snakemake, section4_simulation)
