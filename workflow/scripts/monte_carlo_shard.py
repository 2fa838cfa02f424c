from mrcascade.stages.monte_carlo import shard
from mrcascade.workflow_support import run_rule

run_rule(snakemake, shard)
