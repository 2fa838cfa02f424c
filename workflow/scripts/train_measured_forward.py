from mrcascade.pipeline import train_measured_forward
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
train_measured_forward(
    list(snakemake.input.files),
    snakemake.params.identification,
    snakemake.output.model,
    snakemake.output.errors,
    snakemake.output.errors_md,
)
