from mrcascade.pipeline import generate
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
generate(
    snakemake.input.testbed,
    snakemake.input.get("hot_state"),
    snakemake.params.protocol,
    snakemake.wildcards.condition,
    snakemake.params.seed,
    snakemake.output[0],
)
