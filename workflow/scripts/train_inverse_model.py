from mrcascade.pipeline import train_inverse_model
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
train_inverse_model(
    snakemake.input.data,
    snakemake.input.forward,
    snakemake.params.identification,
    snakemake.output.model,
    snakemake.output.errors,
    snakemake.output.errors_md,
    snakemake.output.tracking,
    snakemake.output.tracking_md,
    snakemake.output.predictions,
)
