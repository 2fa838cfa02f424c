from mrcascade.pipeline import hammerstein_validation
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
hammerstein_validation(
    snakemake.input.data,
    snakemake.input.forward,
    snakemake.input.linear,
    snakemake.input.reference,
    snakemake.params.identification,
    snakemake.output.csv,
    snakemake.output.md,
    snakemake.output.predictions,
)
