from mrcascade.stages.monte_carlo import gather
from mrcascade.workflow_support import run_rule

run_rule(snakemake, gather)
