from mrcascade.stages.simulation import record_simulation
from mrcascade.workflow_support import run_rule

run_rule(snakemake, record_simulation)
