from mrcascade.pipeline import heat
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
heat(
    snakemake.input.testbed,
    snakemake.params.heating,
    snakemake.params.seed,
    snakemake.output.data,
    snakemake.output.state,
)
