from mrcascade.stages.monte_carlo import seed_tables
from mrcascade.workflow_support import run_rule

run_rule(snakemake, seed_tables)
